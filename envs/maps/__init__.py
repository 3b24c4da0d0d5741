"""Maps of the envs and their per-grid caches: the lab, the crossing room, ROS maps, inflations.

The grids returned here are shared and read-only (``occupied`` is not writeable); the
env, the renderer and the scenario generators all load maps through this module.

* :func:`lab_map` -- the paper's 10 m x 7 m lab (``lab.yaml`` beside this file, written
  by ``scripts/make_lab.py``), loaded once.
* :func:`crossing_map` -- the 10 m x 6 m room of the ``"crossing"`` scenario, built once.
* :func:`random_map` -- a procedural floor (corridor, rooms, doors, clutter) of the
  ``"random"`` scenario, from a seeded generator.
* :func:`ros_map` -- any ROS ``map_server`` YAML, cached per (resolved path, file mtime).
* :func:`grid_cache` -- a dict of derived data for one grid object (inflations, components,
  distance fields, ...), dropped when the grid is garbage-collected.
* :func:`inflated` -- ``grid.inflate(radius)``, cached per grid object.

Importing this module is cheap (numpy only); the planners load on first use.
"""

from __future__ import annotations

import weakref
from pathlib import Path

import numpy as np

__all__ = ["crossing_map", "freeze", "grid_cache", "inflated", "lab_map", "random_map", "ros_map"]

_LAB_GRID = None
_CROSSING_GRID = None
_ROS_GRIDS: dict = {}
# per-grid derived data (inflations, components, people's coarse grid), keyed by id(grid);
# OccupancyGrid defines __eq__ and so is unhashable, hence ids plus a finalizer.
_CACHE: dict[int, tuple[weakref.ref, dict]] = {}


def freeze(grid):
    """Make ``grid.occupied`` read-only (shared grids); returns ``grid``."""
    grid.occupied.flags.writeable = False
    return grid


def lab_map():
    """The lab's :class:`~astarlab.planners.OccupancyGrid` (loaded once; arrays read-only)."""
    global _LAB_GRID
    if _LAB_GRID is None:
        from astarlab.planners import OccupancyGrid

        path = Path(__file__).resolve().parent / "lab.yaml"
        _LAB_GRID = freeze(OccupancyGrid.from_ros_yaml(path))
    return _LAB_GRID


def ros_map(path_str: str):
    """The ROS ``map_server`` map at ``path_str`` (a YAML path; ``~`` expanded), cached per
    (resolved path, modification time) -- at most 9 maps, then the cache is cleared.

    Raises ``ValueError`` (``"scenario 'ros:<path>': ..."``) when the YAML or its image
    cannot be read."""
    from astarlab.planners import OccupancyGrid

    path = Path(path_str).expanduser()
    try:
        key = (str(path.resolve()), path.stat().st_mtime_ns)
    except OSError as exc:
        raise ValueError(f"scenario 'ros:{path_str}': cannot read the map YAML ({exc})") from exc
    grid = _ROS_GRIDS.get(key)
    if grid is None:
        try:
            grid = OccupancyGrid.from_ros_yaml(path)
        except (OSError, ValueError) as exc:
            raise ValueError(f"scenario 'ros:{path_str}': unreadable map: {exc}") from exc
        if len(_ROS_GRIDS) > 8:
            _ROS_GRIDS.clear()
        grid = _ROS_GRIDS.setdefault(key, freeze(grid))
    return grid


def grid_cache(grid) -> dict:
    """The cache dict of derived data for ``grid`` (this grid object; dropped with it)."""
    key = id(grid)
    hit = _CACHE.get(key)
    if hit is not None and hit[0]() is grid:
        return hit[1]
    c: dict = {}
    _CACHE[key] = (weakref.ref(grid), c)
    weakref.finalize(grid, _CACHE.pop, key, None)
    return c


def inflated(grid, radius: float):
    """``grid.inflate(radius)``, cached per grid object (read-only result)."""
    c = grid_cache(grid)
    key = ("inflate", round(float(radius), 9))
    if key not in c:
        c[key] = freeze(grid.inflate(radius))
    return c[key]


def crossing_map():
    """The 10 m x 6 m crossing room (0.05 m cells, origin (-5, -3)): walls, shelves and
    cabinets along the walls and two pillars well off the robot's route."""
    global _CROSSING_GRID
    if _CROSSING_GRID is None:
        from astarlab.planners import OccupancyGrid

        res = 0.05
        H, W = 120, 200
        ox, oy = -5.0, -3.0
        xc = ox + (np.arange(W) + 0.5) * res
        yc = oy + (np.arange(H) + 0.5) * res
        occ = np.zeros((H, W), dtype=bool)
        rects = [
            (-5.0, -3.0, 5.0, -2.9),
            (-5.0, 2.9, 5.0, 3.0),
            (-5.0, -3.0, -4.9, 3.0),
            (4.9, -3.0, 5.0, 3.0),
            (-4.9, 2.6, -2.6, 2.9),  # shelves on the north wall
            (2.2, 2.6, 4.9, 2.9),
            (-4.9, -2.9, -3.4, -2.6),  # cabinets on the south wall
            (2.8, -2.9, 4.9, -2.6),
            (-4.9, -1.2, -4.6, -0.6),  # radiators by the robot's start
            (-4.9, 0.6, -4.6, 1.2),
        ]
        for x0, y0, x1, y1 in rects:
            occ[np.ix_((yc >= y0 - 1e-9) & (yc <= y1 + 1e-9), (xc >= x0 - 1e-9) & (xc <= x1 + 1e-9))] = True
        yy, xx = np.meshgrid(yc, xc, indexing="ij")
        for px, py, pr in ((-2.5, -1.6, 0.2), (3.2, 1.2, 0.2)):
            occ |= (xx - px) ** 2 + (yy - py) ** 2 <= pr * pr
        _CROSSING_GRID = freeze(OccupancyGrid.from_array(occ, res, (ox, oy)))
    return _CROSSING_GRID


_RANDOM_RES = 0.05


def random_map(rng, robot_radius: float = 0.2, safety_margin: float = 0.1):
    """A procedural floor: a corridor across the map, rooms on both sides with doors to it
    (and sometimes to their neighbour), clutter kept only if every door stays reachable
    after inflation by ``robot_radius + safety_margin``."""
    from scipy import ndimage

    from astarlab.planners import OccupancyGrid

    res = _RANDOM_RES
    width = float(rng.uniform(8.0, 12.0))
    height = float(rng.uniform(6.0, 9.0))
    H, W = int(round(height / res)), int(round(width / res))
    occ = np.zeros((H, W), dtype=bool)
    t = 2  # wall thickness, cells (0.1 m)
    occ[:t, :] = occ[-t:, :] = True
    occ[:, :t] = occ[:, -t:] = True

    def m2c(v):
        return int(round(v / res))

    cw = float(rng.uniform(1.2, 1.8))
    yc = float(rng.uniform(0.42, 0.58)) * height
    c_lo, c_hi = m2c(yc - cw / 2), m2c(yc + cw / 2)
    occ[c_lo - t : c_lo, :] = True  # corridor walls
    occ[c_hi : c_hi + t, :] = True
    anchors = [((c_lo + c_hi) // 2, t + 9), ((c_lo + c_hi) // 2, W - t - 10)]
    rooms = []  # (r0, r1, c0, c1) interiors
    for side in ("below", "above"):
        r0, r1 = (t, c_lo - t) if side == "below" else (c_hi + t, H - t)
        x = 0.0
        walls_x = [0.0]
        while x < width - 2.0:
            x += float(rng.uniform(2.0, 3.5))
            if x > width - 1.8:
                x = width
            walls_x.append(min(x, width))
        walls_x[-1] = width
        for k in range(len(walls_x) - 1):
            c0 = max(m2c(walls_x[k]), t) if k == 0 else m2c(walls_x[k])
            c1 = min(m2c(walls_x[k + 1]), W - t)
            if k > 0:
                occ[r0:r1, c0 : c0 + t] = True  # dividing wall
                c0 += t
            rooms.append((r0, r1, c0, c1))
            # door to the corridor
            dw = m2c(float(rng.uniform(0.8, 1.1)))
            lo_c, hi_c = c0 + m2c(0.2), c1 - m2c(0.2) - dw
            dc = int(rng.integers(lo_c, max(lo_c + 1, hi_c)))
            wall_rows = slice(c_lo - t, c_lo) if side == "below" else slice(c_hi, c_hi + t)
            occ[wall_rows, dc : dc + dw] = False
            mid = dc + dw // 2
            inside = (c_lo - t - 9) if side == "below" else (c_hi + t + 9)
            anchors.append((int(inside), int(mid)))
            # door to the previous room, sometimes
            if k > 0 and rng.random() < 0.5:
                dh = m2c(float(rng.uniform(0.8, 1.0)))
                lo_r, hi_r = r0 + m2c(0.2), r1 - m2c(0.2) - dh
                if hi_r > lo_r:
                    dr = int(rng.integers(lo_r, hi_r))
                    occ[dr : dr + dh, c0 - t : c0] = False
    radius = robot_radius + safety_margin
    anchors_arr = np.array(anchors)
    # clutter is tested incrementally: inflation distributes over unions, so the map
    # inflated with an item is the inflated map OR the item dilated by the same disc
    # (cells whose centre is within ``radius`` of an item cell's centre, as
    # OccupancyGrid.inflate)
    rc = int(radius / res + 1e-9)
    off = np.arange(-rc, rc + 1)
    disc = np.sqrt(off[:, None] ** 2 + off[None, :] ** 2) * res <= radius + 1e-9 * max(1.0, radius)
    infl = OccupancyGrid.from_array(occ, res, (0.0, 0.0)).inflate(radius).occupied

    def connected(inflated_occ):
        free = ~inflated_occ
        if not free[anchors_arr[:, 0], anchors_arr[:, 1]].all():
            return False
        labels, _ = ndimage.label(free)
        return len(np.unique(labels[anchors_arr[:, 0], anchors_arr[:, 1]])) == 1

    if not connected(infl):  # doors too close to something; should not happen
        raise RuntimeError("random_map: the room layout is not connected")

    def try_add(r0, c0, mask):
        nonlocal infl
        r1, c1 = r0 + mask.shape[0], c0 + mask.shape[1]
        R0, R1, C0, C1 = max(0, r0 - rc), min(H, r1 + rc), max(0, c0 - rc), min(W, c1 + rc)
        big = np.zeros((R1 - R0, C1 - C0), dtype=bool)
        big[r0 - R0 : r1 - R0, c0 - C0 : c1 - C0] = mask
        trial = infl.copy()
        trial[R0:R1, C0:C1] |= ndimage.binary_dilation(big, structure=disc)
        if connected(trial):
            occ[r0:r1, c0:c1] |= mask
            infl = trial

    corridor = (c_lo, c_hi, t, W - t)
    for r0, r1, c0, c1 in [*rooms, corridor]:
        is_corridor = (r0, r1, c0, c1) == corridor
        n_items = int(rng.integers(1, 3)) if is_corridor else int(rng.integers(2, 5))
        for _ in range(n_items):
            kind = (
                "pillar" if is_corridor else str(rng.choice(["desk", "shelf", "pillar"], p=[0.5, 0.25, 0.25]))
            )
            if kind == "pillar":
                rad = float(rng.uniform(0.1, 0.2))
                cy = float(rng.uniform(r0, r1)) * res
                cx = float(rng.uniform(c0, c1)) * res
                pr0, pc0 = max(0, int(cy / res - rad / res) - 1), max(0, int(cx / res - rad / res) - 1)
                pr1, pc1 = min(H, int(cy / res + rad / res) + 2), min(W, int(cx / res + rad / res) + 2)
                yy = (np.arange(pr0, pr1)[:, None] + 0.5) * res - cy
                xx = (np.arange(pc0, pc1)[None, :] + 0.5) * res - cx
                try_add(pr0, pc0, yy**2 + xx**2 <= rad * rad)
            else:
                if kind == "desk":
                    a, b = m2c(float(rng.uniform(0.6, 1.4))), m2c(float(rng.uniform(0.4, 0.8)))
                else:
                    a, b = m2c(float(rng.uniform(0.8, 1.6))), m2c(0.4)
                if rng.random() < 0.5:
                    a, b = b, a
                if r1 - r0 <= b + 1 or c1 - c0 <= a + 1:
                    continue
                if kind == "shelf":  # against a wall
                    if a > b:
                        rr = r0 if rng.random() < 0.5 else r1 - b
                        cc = int(rng.integers(c0, c1 - a))
                    else:
                        cc = c0 if rng.random() < 0.5 else c1 - a
                        rr = int(rng.integers(r0, r1 - b))
                else:
                    rr = int(rng.integers(r0, r1 - b))
                    cc = int(rng.integers(c0, c1 - a))
                try_add(rr, cc, np.ones((b, a), dtype=bool))
    return OccupancyGrid.from_array(occ, res, (0.0, 0.0))
