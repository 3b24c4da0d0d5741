"""Demo: traditional A* vs the paper's improved A* (loop iterative optimization) vs Theta*.

Run as ``python scripts/planner_demo.py [--out results/demo_planners.png]`` from the repo root
(a script, not part of the installed library). It plans on a real ROS map when the shared
data is present (``../shared/data/rosmaps/depot.yaml`` by default, inflated by the robot
radius -- the paper's "binarized and corroded" map), otherwise on a generated 400 x 280 lab
grid, draws the paths and every optimization layer, writes the PNG and prints a table of
length, nodes and inflection points (paper Table 1 style).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from astarlab.planners import OccupancyGrid, geodesic_distance, path_metrics, plan_world

DEFAULT_MAP = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "rosmaps" / "depot.yaml"


def generated_grid(seed: int = 0) -> OccupancyGrid:
    """A 400 x 280 grid (10 m x 7 m at 0.025 m) with a wall frame and random rectangles."""
    rng = np.random.default_rng(seed)
    h, w = 400, 280
    occ = np.zeros((h, w), bool)
    occ[:4, :] = occ[-4:, :] = occ[:, :4] = occ[:, -4:] = True
    while occ.mean() < 0.18:
        rh, rw = rng.integers(8, 60, size=2)
        r, c = rng.integers(0, h - rh), rng.integers(0, w - rw)
        occ[r:r + rh, c:c + rw] = True
    return OccupancyGrid.from_array(occ, resolution=0.025, origin=(-2.4, -4.6))


def pick_endpoints(inflated: OccupancyGrid) -> tuple[np.ndarray, np.ndarray]:
    """A free cell near the lower-left of the largest free region, and the reachable cell farthest from it."""
    from scipy import ndimage

    labels, n = ndimage.label(~inflated.occupied, structure=np.ones((3, 3)))
    if n == 0:
        raise ValueError("the inflated map has no free cell")
    sizes = np.bincount(labels.ravel())[1:]
    cells = np.argwhere(labels == 1 + int(np.argmax(sizes)))
    a = cells[np.argmin(cells.sum(axis=1))]
    field = geodesic_distance(inflated, tuple(a))
    field[~np.isfinite(field)] = -1.0
    b = np.array(np.unravel_index(int(np.argmax(field)), field.shape))
    return a, b


def _plot(grid, inflated, results, start_xy, goal_xy, title, out) -> None:
    """Draw the map, the three paths and the improved A*'s layers into the PNG ``out``."""
    improved = results["improved A*"][0]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(11, 11 * grid.height / grid.width * 0.9 + 1.2))
    img = np.where(grid.occupied, 0.0, np.where(inflated.occupied, 0.72, 1.0))
    ax.imshow(img, cmap="gray", vmin=0, vmax=1, origin="lower", extent=grid.extent, interpolation="nearest")
    astar_res = results["traditional A*"][0]
    ax.plot(*astar_res.points.T, color="tab:blue", lw=1.2, label=_label("traditional A*", astar_res))
    colors = plt.cm.autumn(np.linspace(0.15, 0.75, max(1, len(improved.layers) - 1)))
    for i, layer in enumerate(improved.layers[:-1]):
        pts = grid.cell_to_world(layer)
        ax.plot(*pts.T, ls="--", lw=1.0, color=colors[i],
                label=f"improved, layer {i + 1} ({len(layer)} nodes)")
    ax.plot(*improved.points.T, color="tab:red", lw=2.2, marker="o", ms=4,
            label=_label(f"improved A* (layer {len(improved.layers)})", improved))
    theta = results["Theta*"][0]
    ax.plot(*theta.points.T, color="tab:green", lw=1.4, ls=":", label=_label("Theta*", theta))
    ax.plot(*start_xy, "k^", ms=9, label="start")
    ax.plot(*goal_xy, "k*", ms=12, label="goal")
    ax.set_title(f"Traditional vs improved A* -- {title}")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=8, frameon=False)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130, bbox_inches="tight")
    plt.close(fig)
    print(f"wrote {out}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/demo_planners.png", help="PNG to write")
    ap.add_argument("--map", default=str(DEFAULT_MAP), help="ROS map YAML (falls back to a generated grid)")
    ap.add_argument("--robot-radius", type=float, default=0.2, help="inflation radius in metres")
    ap.add_argument("--seed", type=int, default=0, help="seed of the generated grid")
    args = ap.parse_args(argv)

    map_path = Path(args.map)
    if map_path.exists():
        grid = OccupancyGrid.from_ros_yaml(map_path)
        title = f"{map_path.name} ({grid.width} x {grid.height} cells, {grid.resolution} m)"
    else:
        print(f"map {map_path} not found: using a generated 400 x 280 grid", file=sys.stderr)
        grid = generated_grid(args.seed)
        title = f"generated grid ({grid.width} x {grid.height} cells, {grid.resolution} m)"
    inflated = grid.inflate(args.robot_radius)
    a, b = pick_endpoints(inflated)
    start_xy, goal_xy = grid.cell_to_world(a), grid.cell_to_world(b)

    results = {}
    for label, method in (("traditional A*", "astar"), ("improved A*", "improved"), ("Theta*", "theta_star")):
        plan_world(grid, start_xy, goal_xy, method=method, robot_radius=args.robot_radius)  # warm-up
        t0 = time.perf_counter()
        res = plan_world(grid, start_xy, goal_xy, method=method, robot_radius=args.robot_radius)
        results[label] = (res, time.perf_counter() - t0)
        if not res.found:
            raise SystemExit(f"{label}: no path between {start_xy} and {goal_xy}")

    print(f"{title}; robot radius {args.robot_radius} m; "
          f"start {np.round(start_xy, 3)} goal {np.round(goal_xy, 3)}")
    print(f"{'method':<16} {'length [m]':>10} {'nodes':>6} {'inflections':>11} {'turning [rad]':>13} "
          f"{'expansions':>10} {'time [ms]':>9}")
    for label, (res, dt) in results.items():
        m = path_metrics(res.points)
        print(f"{label:<16} {m['length']:>10.3f} {m['nodes']:>6d} {m['inflection_points']:>11d} "
              f"{m['turning_angle']:>13.3f} {res.expansions:>10d} {dt * 1e3:>9.1f}")
    improved = results["improved A*"][0]
    for i, layer in enumerate(improved.layers, 1):
        m = path_metrics(grid.cell_to_world(layer))
        print(f"  layer {i}: {m['nodes']} nodes, length {m['length']:.3f} m, "
              f"{m['inflection_points']} inflections")

    _plot(grid, inflated, results, start_xy, goal_xy, title, args.out)
    return 0


def _label(name: str, res) -> str:
    m = path_metrics(res.points)
    return f"{name}: {m['length']:.2f} m, {m['nodes']} nodes, {m['inflection_points']} inflections"


if __name__ == "__main__":
    raise SystemExit(main())
