"""Planner benchmark: our compiled A* vs pyastar2d (C++) vs python-pathfinding, same problems, one process.

Over the Moving AI maps in ``../shared/data/movingai`` it prints, per map, the median time
per problem of

* ``A*``       -- :func:`astarlab.planners.astar` with ``heuristic="octile"`` (exact),
* ``A*-euc``   -- the same with the paper's default ``h = Euclid`` (exact, more expansions),
* ``JPS``      -- ``astar(..., jump_points=True, heuristic="octile")``: the same graph and optimal
  lengths, jump point search with 64-cell bitset scans,
* ``pyastar2d`` -- ``pyastar2d.astar_path(weights, start, goal, allow_diagonal=True)``, float32
  weights with ``inf`` walls. C++, and INEXACT here: diagonals cost 1 and corners are cut (its
  share of optimal lengths, measured with sqrt(2) diagonals, is printed as ``pya ok``),
* ``pathfinding`` -- python-pathfinding's ``AStarFinder(DiagonalMovement.only_when_no_obstacle)``
  (exact, pure Python, very slow: only ``--pf-per-map`` short-to-median problems per map, on
  maps of at most ``--pf-max-cells`` cells -- its node objects take ~170 MB on 512 x 512; the
  ``A*/pf`` ratio is computed on that subsample),

the ratios A*/pyastar2d and JPS/pyastar2d (ratios of the medians) and the share of our
lengths equal to the ``.scen`` optimum (all three of our variants; 1e-6, 0.005 on
AcrosstheCape whose file rounds them). Problems are spread evenly over each ``.scen`` file
(every length bucket) and the methods run interleaved problem by problem, so machine load
hits them alike. Times are wall-clock ``perf_counter`` around the public call (Python
overhead included), best of ``--repeats``.

Then on a 400 x 280 grid with ~20 % random rectangles: one A* search (and pyastar2d's on the same
problems, for a ratio that does not depend on the machine's speed), ``loop_optimize`` on the
corner-to-corner A* paths, the whole improved plan, ``merge_turns`` on the improved paths (against
``loop_optimize`` in the same process); and the first plan in a fresh process
(subprocess, numba cache warm), next to the floor numba itself sets there (the first call of
any cached kernel initialises numba's compiler context).

Last, Theta* against A* (both ``h = Euclid``) on the same problems, interleaved, warm (compiled, the
grid's clearance map built once and cached; its build time is printed apart): 2000 x 2000 and
4000 x 4000 random grids (random rectangles and random cells, ~20 % blocked, three long problems each)
and ``--theta-per-map`` problems of every Moving AI map, with the ratio of the total times (goal <= 3)
and the worst per-problem ratio, and beside them Theta* on the binary heap (``open_list="heap"``, basic
Theta*'s expansion order) as the in-process peer of the default bucket open list. Only that part:
``--skip-movingai --skip-lab --skip-anyangle``.

Usage: ``python benchmarks/planners.py [--per-map 100] [--pf-per-map 3] [--maps den312d ...]``
"""

from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

from astarlab.planners import (
    OccupancyGrid,
    any_angle_shortest_path,
    astar,
    geodesic_distance,
    loop_optimize,
    merge_turns,
    plan,
    theta_star,
)

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "movingai"
SQRT2 = math.sqrt(2.0)


def read_scen(path: Path) -> list[tuple[int, int, int, int, float]]:
    rows = []
    for line in path.read_text().splitlines():
        p = line.split("\t")
        if len(p) >= 9:
            rows.append((int(p[4]), int(p[5]), int(p[6]), int(p[7]), float(p[8])))
    return rows


def best_of(fn, repeats: int):
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def octile_cost(path: np.ndarray) -> float:
    d = np.abs(np.diff(np.asarray(path), axis=0)).sum(axis=1)
    return float((d == 1).sum() + SQRT2 * (d == 2).sum())


def bench_movingai(args) -> list[dict]:
    import pyastar2d

    try:
        from pathfinding.core.grid import Grid as PFGrid
    except ImportError:  # pragma: no cover
        PFGrid = None
    names = args.maps or sorted(p.name[:-4] for p in DATA.glob("*.map"))
    rows = []
    print(f"\nMoving AI maps: {args.per_map} problems per map spread over the .scen file, best of "
          f"{args.repeats}; times in ms (median per problem)")
    head = (f"{'map':<15} {'size':>9} {'n':>4} {'A*':>8} {'A*-euc':>8} {'JPS':>8} {'pyastar2d':>9} "
            f"{'A*/pya':>6} {'JPS/pya':>7} {'exact':>6} {'pya ok':>6} {'pf':>8} {'A*/pf':>7}")
    print(head)
    print("-" * len(head))
    for name in names:
        grid = OccupancyGrid.from_movingai(DATA / f"{name}.map")
        scen = read_scen(DATA / f"{name}.map.scen")
        step = max(1, len(scen) // args.per_map)
        probs = scen[::step][: args.per_map]
        tol = 0.005 if name == "AcrosstheCape" else 1e-6
        t, exact, pya_ok, exp_oct = _time_problems(pyastar2d, grid, probs, tol, args.repeats)
        med = {k: statistics.median(v) for k, v in t.items()}
        pf_med = ours_pf = math.nan
        n_pf = 0
        if PFGrid is not None and args.pf_per_map > 0 and grid.occupied.size <= args.pf_max_cells:
            pf_med, ours_pf, n_pf = _bench_pathfinding(grid, probs, t, tol, args.pf_per_map)
        must, budget = _must_expand(grid, probs, t, args.must_per_map)
        row = dict(name=name, size=f"{grid.width}x{grid.height}", n=len(probs), **med,
                   exp=statistics.median(exp_oct),
                   ns_exp=statistics.median([a / b for a, b in zip(t["oct"], exp_oct)]) * 1e9,
                   must=statistics.median(must) if must else math.nan,
                   budget=statistics.median(budget) * 1e9 if budget else math.nan,
                   exact=exact / (3 * len(probs)), pya_ok=pya_ok / len(probs), pf=pf_med, ours_pf=ours_pf,
                   n_pf=n_pf)
        rows.append(row)
        pf_txt = f"{pf_med * 1e3:>8.1f} {ours_pf:>7.4f}" if n_pf else f"{'-':>8} {'-':>7}"
        print(f"{name:<15} {row['size']:>9} {row['n']:>4} {med['oct'] * 1e3:>8.3f} {med['euc'] * 1e3:>8.3f} "
              f"{med['jps'] * 1e3:>8.3f} {med['pya'] * 1e3:>9.3f} {med['oct'] / med['pya']:>6.2f} "
              f"{med['jps'] / med['pya']:>7.2f} {row['exact']:>6.1%} {row['pya_ok']:>6.1%} {pf_txt}",
              flush=True)
    _print_movingai_summary(args, rows)
    return rows


def _time_problems(pyastar2d, grid, probs, tol, repeats):
    """Best-of-``repeats`` times of our three A* variants and pyastar2d on every problem; returns
    ``(times per variant, exact lengths, optimal pyastar2d paths, octile A* expansions)``."""
    weights = np.where(grid.occupied, np.inf, 1.0).astype(np.float32)
    t = {"oct": [], "euc": [], "jps": [], "pya": []}
    exact, pya_ok = 0, 0
    exp_oct = []
    for sx, sy, gx, gy, opt in probs:
        s, g = (sy, sx), (gy, gx)
        calls = (
            ("oct", lambda s=s, g=g, grid=grid: astar(grid, s, g, heuristic="octile")),
            ("euc", lambda s=s, g=g, grid=grid: astar(grid, s, g)),
            ("jps", lambda s=s, g=g, grid=grid: astar(grid, s, g, heuristic="octile", jump_points=True)),
            ("pya", lambda s=s, g=g, w=weights: pyastar2d.astar_path(w, s, g, allow_diagonal=True)),
        )
        for key, fn in calls:
            dt, out = best_of(fn, repeats)
            t[key].append(dt)
            if key == "pya":
                pya_ok += out is not None and abs(octile_cost(out) - opt) <= tol
            else:
                exact += abs(out.length - opt) <= tol
                if key == "oct":
                    exp_oct.append(out.expansions)
    return t, exact, pya_ok, exp_oct


def _bench_pathfinding(grid, probs, t, tol, pf_per_map):
    """python-pathfinding on short-to-median problems: ``(its median time, our octile A* / it, n)``."""
    from pathfinding.core.diagonal_movement import DiagonalMovement
    from pathfinding.core.grid import Grid as PFGrid
    from pathfinding.finder.a_star import AStarFinder

    pfg = PFGrid(matrix=(~grid.occupied).astype(np.int8))
    finder = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle,
                         time_limit=math.inf, max_runs=math.inf)
    idx = np.unique(np.linspace(0.1, 0.5, pf_per_map) * (len(probs) - 1)).round().astype(int)
    t_pf, t_sub = [], []
    for i in idx:
        sx, sy, gx, gy, opt = probs[i]
        t0 = time.perf_counter()
        path, _ = finder.find_path(pfg.node(sx, sy), pfg.node(gx, gy), pfg)  # (x, y) order
        t_pf.append(time.perf_counter() - t0)
        assert abs(octile_cost([(n.y, n.x) for n in path]) - opt) <= tol
        t_sub.append(t["oct"][i])
    n_pf = len(idx)
    pf_med = statistics.median(t_pf)
    ours_pf = statistics.median(t_sub) / pf_med
    return pf_med, ours_pf, n_pf


def _must_expand(grid, probs, t, must_per_map):
    # the nodes ANY A* with the (consistent) octile heuristic must expand on this exact graph:
    # those with g*(n) + h(n) < C* (Dechter & Pearl); counted with a full Dijkstra from the start
    must, budget = [], []
    n_sub = min(len(probs), must_per_map)
    sub = np.unique(np.linspace(0, len(probs) - 1, n_sub).round().astype(int)) if n_sub > 0 else []
    for i in sub:
        sx, sy, gx, gy, opt = probs[i]
        gstar = geodesic_distance(grid, (sy, sx))
        rr, cc = np.indices(gstar.shape)
        dr, dc = np.abs(rr - gy), np.abs(cc - gx)
        hh = np.maximum(dr, dc) + (SQRT2 - 1.0) * np.minimum(dr, dc)
        m = int(np.count_nonzero(gstar + hh < opt - 1e-6))
        must.append(m)
        budget.append(t["pya"][i] / max(m, 1))
    return must, budget


def _print_movingai_summary(args, rows) -> None:
    print("exact: share of our lengths (A*, A*-euc, JPS) equal to the .scen optimum; pya ok: pyastar2d paths "
          "of optimal length under sqrt(2) diagonals;\npf: python-pathfinding on "
          f"{args.pf_per_map} short-to-median problems of maps with <= {args.pf_max_cells} cells "
          "('-' = skipped)")
    if args.must_per_map > 0:
        print(f"\nper-node cost and the floor set by the graph ({args.must_per_map} problems per map for "
              "'must'): exp = A* (octile) expansions, median; ns/exp = our time per expansion;\n"
              "must = nodes with g*+h < C*, which every exact A* with this heuristic expands; "
              "budget = pyastar2d's time / must, the ns per node an exact A* would need to tie it")
        print(f"  {'map':<15} {'exp':>8} {'ns/exp':>7} {'must':>8} {'budget ns':>9}")
        for r in rows:
            print(f"  {r['name']:<15} {r['exp']:>8.0f} {r['ns_exp']:>7.0f} {r['must']:>8.0f} "
                  f"{r['budget']:>9.0f}")
    worst = max(rows, key=lambda r: r["oct"] / r["pya"]) if rows else None
    if worst:
        met_a = "met" if all(r["oct"] <= r["pya"] for r in rows) else "NOT met"
        met_j = "met" if all(r["jps"] <= r["pya"] for r in rows) else "NOT met"
        print(f"goal ratio <= 1.0 on every map: A* {met_a}"
              f" (worst {worst['name']} {worst['oct'] / worst['pya']:.2f}); JPS "
              f"{met_j} (worst "
              f"{max(r['jps'] / r['pya'] for r in rows):.2f})")


def rect_grid(seed: int = 0, fill: float = 0.20) -> OccupancyGrid:
    """400 x 280 (10 m x 7 m at 0.025 m, the lab frame) with random rectangles covering ~fill."""
    rng = np.random.default_rng(seed)
    h, w = 400, 280
    occ = np.zeros((h, w), bool)
    while occ.mean() < fill:
        rh, rw = rng.integers(6, 40, size=2)
        r, c = rng.integers(0, h - rh), rng.integers(0, w - rw)
        occ[r:r + rh, c:c + rw] = True
    for r, c in ((0, 0), (0, w - 1), (h - 1, 0), (h - 1, w - 1)):
        occ[max(0, r - 8):r + 9, max(0, c - 8):c + 9] = False  # free corners
    return OccupancyGrid.from_array(occ, resolution=0.025, origin=(-2.4, -4.6))


FIRST_PLAN = textwrap.dedent("""
    import sys, time
    t0 = time.perf_counter()
    import numpy as np
    from astarlab.planners import OccupancyGrid, plan
    from astarlab.planners import _kernels_los
    t1 = time.perf_counter()
    occ = np.zeros((400, 280), bool)
    occ[100:300, 60:200] = True
    grid = OccupancyGrid.from_array(occ, resolution=0.025, origin=(-2.4, -4.6))
    t2 = time.perf_counter()
    if sys.argv[1] == "floor":  # any first numba call pays the compiler-context set-up
        _kernels_los.polyline_length(np.zeros(2, np.int64), np.zeros(2, np.int64))
    t3 = time.perf_counter()
    res = plan(grid, (0, 0), (399, 279), method="improved")
    t4 = time.perf_counter()
    assert res.found
    print(t1 - t0, t3 - t2, t4 - t3)
""")


def _time_merge(grid, cells, repeats):
    """``(best time, nodes in, nodes out)`` of ``merge_turns`` at the lab robot's stop cost."""
    dt, out = best_of(lambda: merge_turns(grid, cells, vertex_cost=0.42), repeats)
    return dt, len(cells), len(out)


def _print_merge(merged, loop_median: float) -> None:
    t = [dt for dt, _, _ in merged]
    print(f"  merge_turns (vertex_cost 0.42 m) on the improved path: median {statistics.median(t) * 1e3:.3f} "
          f"ms, max {max(t) * 1e3:.3f} ms; {statistics.median(t) / loop_median:.2f}x loop_optimize's median; "
          f"nodes {sum(m[1] for m in merged)} -> {sum(m[2] for m in merged)} over the {len(merged)} paths")


def bench_lab(args) -> None:
    print("\n400 x 280 grid (lab frame, 0.025 m), ~20 % random rectangles (seeds 0-2), 4 corner-to-corner "
          "problems each; times in ms")
    keys = ("A* octile", "A* euclid (paper)", "JPS octile")
    kw = ({"heuristic": "octile"}, {}, {"heuristic": "octile", "jump_points": True})
    import pyastar2d

    t = {k: [] for k in keys}
    t_loop, t_plan, nodes = {k: [] for k in keys}, {k: [] for k in keys}, []
    t_pya, merged = [], []
    for seed in range(3):
        grid = rect_grid(seed)
        h, w = grid.shape
        weights = np.where(grid.occupied, np.inf, 1.0).astype(np.float32)
        for s, g in (((0, 0), (h - 1, w - 1)), ((h - 1, w - 1), (0, 0)), ((0, w - 1), (h - 1, 0)),
                     ((h - 1, 0), (0, w - 1))):
            pya = best_of(lambda s=s, g=g, w=weights: pyastar2d.astar_path(w, s, g, allow_diagonal=True),
                          args.repeats)
            t_pya.append(pya[0])
            lengths = []
            for key, opts in zip(keys, kw):
                dt, r = best_of(lambda s=s, g=g, grid=grid, opts=opts: astar(grid, s, g, **opts),
                                args.repeats)
                t[key].append(dt)
                lengths.append(r.length)
                dt, layers = best_of(lambda r=r, grid=grid: loop_optimize(grid, r.cells), args.repeats)
                t_loop[key].append(dt)
                nodes.append((len(r.cells), [len(x) for x in layers]))
                if key == "A* euclid (paper)":  # the improved path: the paper's A*, then loop_optimize
                    merged.append(_time_merge(grid, layers[-1], args.repeats))
                t_plan[key].append(best_of(lambda s=s, g=g, grid=grid, opts=opts: plan(grid, s, g, **opts),
                                           args.repeats)[0])
            assert max(lengths) - min(lengths) < 1e-9
    med = statistics.median
    print(f"  {'':<20} {'A* search':>18} {'loop_optimize':>18} {'plan(improved)':>18}")
    print(f"  {'':<20} {'median':>8} {'max':>9} {'median':>8} {'max':>9} {'median':>8} {'max':>9}")
    for key in keys:
        print(f"  {key:<20} {med(t[key]) * 1e3:>8.3f} {max(t[key]) * 1e3:>9.3f} "
              f"{med(t_loop[key]) * 1e3:>8.3f} {max(t_loop[key]) * 1e3:>9.3f} "
              f"{med(t_plan[key]) * 1e3:>8.3f} {max(t_plan[key]) * 1e3:>9.3f}")
    print(f"  {'pyastar2d (peer)':<20} {med(t_pya) * 1e3:>8.3f} {max(t_pya) * 1e3:>9.3f}")
    print("  A* / pyastar2d, ratio of the medians: " + ", ".join(
        f"{key} {med(t[key]) / med(t_pya):.2f}" for key in keys))
    print(f"  (loop_optimize input -> layers, node counts, e.g. {nodes[0][0]} -> {nodes[0][1]}, "
          f"{nodes[1][0]} -> {nodes[1][1]})")
    _print_merge(merged, med(t_loop["A* euclid (paper)"]))

    for mode in ("direct", "floor"):
        runs = []
        for _ in range(args.fresh_runs):
            out = subprocess.run([sys.executable, "-c", FIRST_PLAN, mode], capture_output=True, text=True,
                                 check=True)
            runs.append(tuple(float(v) for v in out.stdout.split()))
        imp, floor, first = (med([r[i] for r in runs]) for i in range(3))
        if mode == "direct":
            print(f"  fresh process, numba cache warm ({args.fresh_runs} runs, medians): "
                  f"import astarlab.planners {imp:.3f} s; first plan('improved') {first:.3f} s")
        else:
            print(f"    of which numba's own set-up (first call of a trivial cached kernel) {floor:.3f} s; "
                  f"first plan after it {first:.3f} s")


def bench_anyangle(args) -> None:
    """The exact any-angle optimum on the lab map: time per query and the planners' excess over it."""
    from astarlab.envs.scenarios import TABLE2_PAIRS, lab_map

    lab = lab_map()
    for radius in (0.2, 0.3):
        grid = lab.inflate(radius)
        print(f"\nlab map inflated by {radius} m ({grid.shape[0]} x {grid.shape[1]}): exact any-angle "
              "optimum (any_angle_shortest_path) per TABLE2 pair; length ratios to it")
        print(f"  {'pair':<32} {'ms':>7} {'/A* ms':>7} {'corners':>8} {'checks':>7} {'opt m':>8} "
              f"{'astar':>7} {'improved':>9} {'theta*':>7}")
        for s_xy, g_xy in TABLE2_PAIRS:
            s = tuple(int(v) for v in lab.world_to_cell(s_xy))
            g = tuple(int(v) for v in lab.world_to_cell(g_xy))
            dt, opt = best_of(lambda s=s, g=g, grid=grid: any_angle_shortest_path(grid, s, g), args.repeats)
            dt_a, _ = best_of(lambda s=s, g=g, grid=grid: plan(grid, s, g, method="astar"), args.repeats)
            ratios = [plan(grid, s, g, method=m).length / opt.length
                      for m in ("astar", "improved", "theta_star")]
            print(f"  {str((s_xy, g_xy)):<32} {dt * 1e3:>7.2f} {dt / dt_a:>7.2f} {opt.corners:>8} "
                  f"{opt.checks:>7} {opt.length:>8.4f} {ratios[0]:>7.4f} {ratios[1]:>9.4f} {ratios[2]:>7.4f}")


def random_rect_grid(n: int, seed: int = 0, fill: float = 0.20) -> OccupancyGrid:
    """``n x n`` with random axis-aligned rectangles (sides ``n/200`` to ``n/20`` cells) covering ~``fill``,
    the four corner regions kept free: long open stretches between obstacles, where Theta*'s line of sight
    checks are long."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((n, n), bool)
    lo, hi = max(2, n // 200), max(3, n // 20)
    while occ.mean() < fill:
        sides = rng.integers(lo, hi, size=(64, 2))
        for (rh, rw), (r, c) in zip(sides, rng.random((64, 2))):
            r0, c0 = int(r * (n - rh)), int(c * (n - rw))
            occ[r0:r0 + rh, c0:c0 + rw] = True
    k = max(8, n // 100)
    for r, c in ((0, 0), (0, n - k), (n - k, 0), (n - k, n - k)):
        occ[r:r + k, c:c + k] = False
    return OccupancyGrid.from_array(occ)


def random_cell_grid(n: int, seed: int = 0, fill: float = 0.20) -> OccupancyGrid:
    """``n x n`` with every cell blocked with probability ``fill`` (corner cells free): short lines of
    sight, many small detours -- here the open list, not the line of sight, costs Theta* most."""
    occ = np.random.default_rng(seed).random((n, n)) < fill
    occ[0, 0] = occ[0, n - 1] = occ[n - 1, 0] = occ[n - 1, n - 1] = False
    return OccupancyGrid.from_array(occ)


def _theta_vs_astar(grid, probs, repeats):
    """Best-of-``repeats`` times of A* (the paper's Euclidean h, the one Theta* uses), Theta* (its default
    bucket open list) and Theta* on the heap (basic Theta*'s order) on each problem, interleaved; returns
    ``(A* times, Theta* times, heap Theta* times, Theta*/A* lengths, Theta*/heap Theta* lengths)``."""
    t_a, t_t, t_h, lr, lh = [], [], [], [], []
    for s, g in probs:
        dt_a, a = best_of(lambda s=s, g=g: astar(grid, s, g), repeats)
        dt_t, t = best_of(lambda s=s, g=g: theta_star(grid, s, g), repeats)
        dt_h, hp = best_of(lambda s=s, g=g: theta_star(grid, s, g, open_list="heap"), repeats)
        assert a.found == t.found == hp.found
        t_a.append(dt_a)
        t_t.append(dt_t)
        t_h.append(dt_h)
        if a.found and a.length > 0:
            lr.append(t.length / a.length)
            lh.append(t.length / hp.length)
    return t_a, t_t, t_h, lr, lh


def _theta_row(label, size, grid, probs, repeats, clear_ms=None) -> float:
    t_a, t_t, t_h, lr, lh = _theta_vs_astar(grid, probs, repeats)
    ratio = sum(t_t) / sum(t_a)
    worst = max(b / a for a, b in zip(t_a, t_t))
    clr = f"{clear_ms:>7.1f}" if clear_ms is not None else f"{'-':>7}"
    mean = statistics.mean if lr else (lambda _: math.nan)
    print(f"  {label:<22} {size:>9} {len(probs):>3} {sum(t_a) * 1e3:>10.1f} {sum(t_t) * 1e3:>10.1f} "
          f"{ratio:>6.2f} {worst:>6.2f} {sum(t_h) / sum(t_a):>6.2f} {clr} {mean(lr):>7.4f} {mean(lh):>8.5f}",
          flush=True)
    return ratio


def bench_theta(args) -> None:
    """Theta* against A* on the same problems: big random grids and the Moving AI maps."""
    print(f"\nTheta* vs A* (h = Euclid for both), same problems, interleaved, best of {args.theta_repeats} "
          "(warm: compiled, the grid's clearance map cached); times in ms, summed over the problems")
    print(f"  {'grid':<22} {'size':>9} {'n':>3} {'A* ms':>10} {'theta* ms':>10} {'ratio':>6} {'worst':>6} "
          f"{'heap':>6} {'clr ms':>7} {'len/A*':>7} {'len/heap':>8}")
    ratios = []
    for n in args.theta_sizes:
        for label, make in (("random rectangles 20%", random_rect_grid),
                            ("random cells 20%", random_cell_grid)):
            grid = make(n)
            t0 = time.perf_counter()
            theta_star(grid, (0, 0), (0, 0))  # builds and caches the clearance map (timed here, not below)
            clear_ms = (time.perf_counter() - t0) * 1e3
            probs = [((0, 0), (n - 1, n - 1)), ((n - 1, 0), (0, n - 1)), ((0, n // 2), (n - 1, n // 3))]
            probs = [(s, g) for s, g in probs if not (grid.occupied[s] or grid.occupied[g])]
            ratios.append(_theta_row(label, f"{n}x{n}", grid, probs, args.theta_repeats, clear_ms))
    if DATA.is_dir() and args.theta_per_map > 0:
        for name in args.maps or sorted(p.name[:-4] for p in DATA.glob("*.map")):
            grid = OccupancyGrid.from_movingai(DATA / f"{name}.map")
            scen = read_scen(DATA / f"{name}.map.scen")
            step = max(1, len(scen) // args.theta_per_map)
            probs = [((sy, sx), (gy, gx)) for sx, sy, gx, gy, _ in scen[::step][: args.theta_per_map]]
            theta_star(grid, probs[0][0], probs[0][0])
            ratios.append(_theta_row(name, f"{grid.width}x{grid.height}", grid, probs, args.theta_repeats))
    print("  ratio = total Theta* time / total A* time; worst = the largest per-problem ratio; heap = the "
          "same ratio for Theta* on the binary heap (open_list='heap',\n  basic Theta*'s order); clr ms = "
          "one build of the clearance map Theta*'s line of sight uses (once per grid, then cached);\n"
          "  len/A* = mean Theta* length over A*'s; len/heap = mean Theta* length over the heap Theta*'s")
    met = "met" if all(r <= 3.0 for r in ratios) else "NOT met"
    print(f"  goal Theta* within 3x of A*: {met} (largest ratio {max(ratios):.2f})")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-map", type=int, default=100, help="problems per Moving AI map")
    ap.add_argument("--pf-per-map", type=int, default=3, help="python-pathfinding problems per map (0: skip)")
    ap.add_argument("--pf-max-cells", type=int, default=300_000,
                    help="skip python-pathfinding on larger maps")
    ap.add_argument("--repeats", type=int, default=3, help="best of this many timings per problem")
    ap.add_argument("--must-per-map", type=int, default=10,
                    help="problems per map for the must-expand count (full Dijkstra each; 0: skip)")
    ap.add_argument("--maps", nargs="*", help="map names (default: every map in the shared folder)")
    ap.add_argument("--fresh-runs", type=int, default=3, help="fresh-process first-plan timings")
    ap.add_argument("--skip-movingai", action="store_true")
    ap.add_argument("--skip-lab", action="store_true", help="skip the 400 x 280 grid part")
    ap.add_argument("--skip-anyangle", action="store_true", help="skip the exact any-angle part (lab map)")
    ap.add_argument("--skip-theta", action="store_true", help="skip the Theta*-vs-A* part")
    ap.add_argument("--theta-sizes", type=int, nargs="*", default=[2000, 4000],
                    help="sides of the random grids of the Theta* part")
    ap.add_argument("--theta-per-map", type=int, default=20, help="Theta* part: problems per Moving AI map")
    ap.add_argument("--theta-repeats", type=int, default=2, help="Theta* part: best of this many timings")
    args = ap.parse_args(argv)

    # warm numba's cache (compiles on a cold cache) before timing anything
    warm = OccupancyGrid.from_array(np.zeros((8, 8), bool))
    plan(warm, (0, 0), (7, 7))
    plan(warm, (0, 0), (7, 7), method="theta_star")
    plan(warm, (0, 0), (7, 7), jump_points=True)
    any_angle_shortest_path(warm, (0, 0), (7, 7))
    merge_turns(warm, [(0, 0), (0, 3), (1, 5), (3, 6), (6, 6)], vertex_cost=0.1)
    if not args.skip_movingai:
        if DATA.is_dir():
            bench_movingai(args)
        else:
            print(f"Moving AI data not found at {DATA}: skipping the map benchmark")
    if not args.skip_lab:
        bench_lab(args)
    if not args.skip_anyangle:
        bench_anyangle(args)
    if not args.skip_theta:
        bench_theta(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
