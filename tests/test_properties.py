"""Property tests of the planners against independent references.

References written here, independent of the implementation:

* an exact segment-versus-closed-square test in rational arithmetic (Liang-Barsky clipping
  with ``Fraction``), plus an explicit "squeezes between diagonally touching occupied
  cells" test;
* a straightforward rational Bresenham (sample the ideal line at every major-axis step and
  round half towards the end point) for ``mode="bresenham"``;
* scipy.sparse.csgraph Dijkstra on an explicitly built 8-connected graph for A*'s lengths
  and :func:`geodesic_distance`;
* a re-implementation of the paper's loop iteration (Section 2.2) on top of the exact
  visibility test, which the compiled :func:`loop_optimize` must reproduce layer by layer.

Hypothesis runs derandomized (fixed examples) with modest example counts.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from astarlab.planners import (
    OccupancyGrid,
    astar,
    geodesic_distance,
    line_of_sight,
    loop_optimize,
    plan,
    theta_star,
)
from astarlab.planners import _kernels_los as KL

settings.register_profile(
    "astarlab-planners",
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=120,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
PROFILE = settings.get_profile("astarlab-planners")
SQRT2 = math.sqrt(2.0)
HALF = Fraction(1, 2)


# ----------------------------------------------------------- references
def centre(cell):
    """Exact world-free centre (x, y) = (col + 1/2, row + 1/2) of a (row, col) cell."""
    return (Fraction(2 * int(cell[1]) + 1, 2), Fraction(2 * int(cell[0]) + 1, 2))


def segment_meets_square(p0, p1, row, col) -> bool:
    """Does the closed segment p0-p1 meet the closed unit square of cell (row, col)?"""
    t0, t1 = Fraction(0), Fraction(1)
    for p, q, lo, hi in ((p0[0], p1[0], col, col + 1), (p0[1], p1[1], row, row + 1)):
        d = q - p
        if d == 0:
            if p < lo or p > hi:
                return False
            continue
        a, b = (lo - p) / d, (hi - p) / d
        if a > b:
            a, b = b, a
        t0, t1 = max(t0, a), min(t1, b)
        if t0 > t1:
            return False
    return True


def exact_clear(occ: np.ndarray, a, b) -> bool:
    """No occupied closed cell square meets the segment between the centres of a and b."""
    p0, p1 = centre(a), centre(b)
    r_lo, r_hi = sorted((int(a[0]), int(b[0])))
    c_lo, c_hi = sorted((int(a[1]), int(b[1])))
    # a square outside the cell bounding box cannot meet a segment between centres
    for r in range(r_lo, r_hi + 1):
        for c in range(c_lo, c_hi + 1):
            if occ[r, c] and segment_meets_square(p0, p1, r, c):
                return False
    return True


def squeezes(occ: np.ndarray, a, b) -> bool:
    """Does the segment pass through a lattice point where two diagonally touching occupied cells meet?"""
    (x0, y0), (x1, y1) = centre(a), centre(b)
    if x0 == x1:
        return False  # x = col + 1/2 is never an integer
    h, w = occ.shape

    def occupied(r, c):
        return 0 <= r < h and 0 <= c < w and bool(occ[r, c])

    for X in range(math.ceil(min(x0, x1)), math.floor(max(x0, x1)) + 1):
        t = (X - x0) / (x1 - x0)
        Y = y0 + t * (y1 - y0)
        if Y.denominator != 1:
            continue
        Y = int(Y)
        if (occupied(Y - 1, X - 1) and occupied(Y, X)) or (occupied(Y - 1, X) and occupied(Y, X - 1)):
            return True
    return False


def bresenham_cells(a, b) -> list[tuple[int, int]]:
    """Rational reference: the ideal line sampled at each major-axis step, rounded half towards b."""
    (r0, c0), (r1, c1) = (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))
    dx, dy = c1 - c0, r1 - r0
    sx, sy = (1 if dx >= 0 else -1), (1 if dy >= 0 else -1)
    n = max(abs(dx), abs(dy))
    cells = []
    for i in range(n + 1):
        if abs(dx) >= abs(dy):
            off = math.floor(Fraction(abs(dy) * i, abs(dx)) + HALF) if dx else 0
            cells.append((r0 + sy * off, c0 + sx * i))
        else:
            off = math.floor(Fraction(abs(dx) * i, abs(dy)) + HALF)
            cells.append((r0 + sy * i, c0 + sx * off))
    return cells


def grid_graph(occ: np.ndarray, corner_cutting: bool = False) -> csr_matrix:
    """The 8-connected move graph, built edge by edge."""
    h, w = occ.shape
    src, dst, cost = [], [], []
    for r in range(h):
        for c in range(w):
            if occ[r, c]:
                continue
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    nr, nc = r + dr, c + dc
                    if (dr, dc) == (0, 0) or not (0 <= nr < h and 0 <= nc < w) or occ[nr, nc]:
                        continue
                    if dr and dc and not corner_cutting and (occ[r + dr, c] or occ[r, c + dc]):
                        continue
                    src.append(r * w + c)
                    dst.append(nr * w + nc)
                    cost.append(SQRT2 if dr and dc else 1.0)
    return csr_matrix((cost, (src, dst)), shape=(h * w, h * w))


def reference_layers(occ: np.ndarray, cells: np.ndarray, max_iterations: int = 10) -> list[list[tuple]]:
    """Section 2.2 / Fig. 2 re-implemented on the exact visibility test."""
    path = [tuple(int(v) for v in p) for p in cells]
    layers = []
    for _ in range(max_iterations):
        out = [path[0]]
        local_start = 0
        while local_start < len(path) - 1:
            last_local_goal = local_start + 1
            local_goal = local_start + 2
            while local_goal < len(path) and exact_clear(occ, path[local_start], path[local_goal]):
                last_local_goal = local_goal
                local_goal += 1
            out.append(path[last_local_goal])
            local_start = last_local_goal
        if layers and len(out) >= len(path):
            break
        layers.append(out)
        if len(out) >= len(path):
            break
        path = out
    return layers


def polyline(cells: np.ndarray) -> float:
    d = np.diff(np.asarray(cells, dtype=float), axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())


# ------------------------------------------------------------ strategies
@st.composite
def problems(draw, max_side: int = 14, densities=(0.0, 0.1, 0.2, 0.3, 0.4)):
    """A random grid (numpy from a drawn seed), a free start and a free goal."""
    h = draw(st.integers(2, max_side))
    w = draw(st.integers(2, max_side))
    density = draw(st.sampled_from(densities))
    seed = draw(st.integers(0, 2**32 - 1))
    occ = np.random.default_rng(seed).random((h, w)) < density
    s = draw(st.integers(0, h * w - 1))
    g = draw(st.integers(0, h * w - 1))
    start, goal = divmod(s, w), divmod(g, w)
    occ[start] = occ[goal] = False
    res = draw(st.sampled_from([1.0, 0.05, 0.25]))
    origin = (draw(st.sampled_from([0.0, -2.4, 3.5])), draw(st.sampled_from([0.0, -4.6, 1.25])))
    return OccupancyGrid.from_array(occ, resolution=res, origin=origin), start, goal


def assert_valid_grid_path(grid: OccupancyGrid, cells: np.ndarray, corner_cutting: bool = False) -> None:
    occ = grid.occupied
    assert cells.dtype == np.int64 and cells.ndim == 2 and cells.shape[1] == 2
    assert not occ[cells[:, 0], cells[:, 1]].any()
    steps = np.diff(cells, axis=0)
    assert np.all(np.abs(steps) <= 1) and np.all(np.abs(steps).sum(axis=1) >= 1)
    if not corner_cutting:
        for (r, c), (dr, dc) in zip(cells[:-1], steps):
            if dr and dc:
                assert not occ[r + dr, c] and not occ[r, c + dc], "diagonal step cuts a corner"


# ---------------------------------------------------------------- tests
@PROFILE
@given(problems(), st.sampled_from(["euclidean", "octile"]), st.booleans(), st.booleans())
def test_astar_length_equals_csgraph_dijkstra(problem, heuristic, corner_cutting, jump_points):
    grid, start, goal = problem
    occ = grid.occupied
    h, w = occ.shape
    jump_points = jump_points and not corner_cutting
    dist = dijkstra(grid_graph(occ, corner_cutting), indices=start[0] * w + start[1])
    ref = dist[goal[0] * w + goal[1]] * grid.resolution
    res = astar(grid, start, goal, heuristic=heuristic, corner_cutting=corner_cutting,
                jump_points=jump_points)
    if not np.isfinite(ref):
        assert not res.found and math.isinf(res.length)
        assert res.cells.shape == (0, 2) and res.points.shape == (0, 2)
        return
    assert res.found
    assert res.length == pytest.approx(ref, rel=1e-12, abs=1e-12)
    assert tuple(res.cells[0]) == start and tuple(res.cells[-1]) == goal
    assert_valid_grid_path(grid, res.cells, corner_cutting)
    assert polyline(res.cells) * grid.resolution == pytest.approx(res.length, rel=1e-12, abs=1e-12)
    np.testing.assert_allclose(res.points, grid.cell_to_world(res.cells))


@PROFILE
@given(problems(max_side=48, densities=(0.0, 0.1, 0.2, 0.3)), st.sampled_from([1.0, 0.5, 0.0]))
def test_astar_path_takes_the_parent_exact_f_order_expands_first(problem, weight):
    """A*'s bucket open list orders ``f`` only to 1/16 cell, but among equally good parents a node keeps
    the one an exact-order A* expands first, the smallest ``f``. Checked on every step of the path
    against csgraph distances from the start: the predecessor is an optimal parent, and no optimal
    parent that any A* must expand (``f < C*``) has a smaller ``f``."""
    grid, start, goal = problem
    occ = grid.occupied
    h, w = occ.shape
    res = astar(grid, start, goal, weight=weight)
    dist = dijkstra(grid_graph(occ), indices=start[0] * w + start[1]).reshape(h, w)
    assert res.found == bool(np.isfinite(dist[goal]))
    if not res.found:
        return
    cstar = dist[goal]

    def f(r, c):
        return dist[r, c] + weight * math.hypot(r - goal[0], c - goal[1])

    for (pr, pc), (nr, nc) in zip(res.cells[:-1].tolist(), res.cells[1:].tolist()):
        step = SQRT2 if pr != nr and pc != nc else 1.0
        assert dist[pr, pc] + step == pytest.approx(dist[nr, nc], abs=1e-9)
        best = math.inf
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                qr, qc = nr + dr, nc + dc
                if (dr, dc) == (0, 0) or not (0 <= qr < h and 0 <= qc < w) or occ[qr, qc]:
                    continue
                if dr and dc and (occ[qr, nc] or occ[nr, qc]):
                    continue
                cost = SQRT2 if dr and dc else 1.0
                if abs(dist[qr, qc] + cost - dist[nr, nc]) < 1e-9 and f(qr, qc) < cstar - 1e-6:
                    best = min(best, f(qr, qc))
        if best < math.inf:
            assert f(pr, pc) <= best + 1e-6, ((pr, pc), (nr, nc), f(pr, pc), best)


@PROFILE
@given(problems(max_side=16, densities=(0.1, 0.2, 0.3, 0.35)))
def test_improved_paths_are_exactly_clear_and_shorter(problem):
    grid, start, goal = problem
    occ = grid.occupied
    base = astar(grid, start, goal)
    assume(base.found)
    res = plan(grid, start, goal, method="improved")
    assert res.found and res.method == "improved"
    assert tuple(res.cells[0]) == tuple(base.cells[0]) == start
    assert tuple(res.cells[-1]) == tuple(base.cells[-1]) == goal
    assert res.length <= base.length + 1e-9
    assert np.array_equal(res.cells, res.layers[-1])
    assert res.length == pytest.approx(polyline(res.cells) * grid.resolution, rel=1e-12, abs=1e-12)
    counts = [len(base.cells)] + [len(layer) for layer in res.layers]
    assert all(b <= a for a, b in zip(counts, counts[1:])), counts
    assert all(b < a for a, b in zip(counts[1:], counts[2:])), counts  # layers 2.. strictly shrink
    for layer in res.layers:
        for a, b in zip(layer[:-1], layer[1:]):
            assert line_of_sight(grid, a, b)
            assert exact_clear(occ, a, b), f"segment {a}->{b} meets an occupied cell"
            assert not squeezes(occ, a, b), f"segment {a}->{b} squeezes between touching cells"


@PROFILE
@given(problems(max_side=16, densities=(0.1, 0.2, 0.3)), st.integers(1, 4))
def test_loop_optimize_matches_reference_iteration(problem, max_iterations):
    grid, start, goal = problem
    base = astar(grid, start, goal)
    assume(base.found)
    layers = loop_optimize(grid, base.cells, max_iterations=max_iterations)
    ref = reference_layers(grid.occupied, base.cells, max_iterations)
    assert [[tuple(int(v) for v in p) for p in layer] for layer in layers] == ref


@PROFILE
@given(problems(max_side=16, densities=(0.0, 0.1, 0.2, 0.3)))
def test_theta_star_between_euclid_and_astar(problem):
    grid, start, goal = problem
    occ = grid.occupied
    base = astar(grid, start, goal)
    res = theta_star(grid, start, goal)
    assert res.found == base.found
    if not base.found:
        return
    euclid = math.dist(start, goal) * grid.resolution
    assert euclid - 1e-9 <= res.length <= base.length + 1e-9
    assert tuple(res.cells[0]) == start and tuple(res.cells[-1]) == goal
    assert res.length == pytest.approx(polyline(res.cells) * grid.resolution, rel=1e-12, abs=1e-12)
    for a, b in zip(res.cells[:-1], res.cells[1:]):
        assert exact_clear(occ, a, b) and not squeezes(occ, a, b)


@PROFILE
@given(problems(), st.booleans())
def test_geodesic_distance_equals_csgraph(problem, corner_cutting):
    grid, _, goal = problem
    h, w = grid.shape
    ref = dijkstra(grid_graph(grid.occupied, corner_cutting), indices=goal[0] * w + goal[1]).reshape(h, w)
    ref = ref * grid.resolution
    got = geodesic_distance(grid, goal, corner_cutting=corner_cutting)
    assert got.shape == (h, w) and got.dtype == np.float64
    assert np.array_equal(np.isinf(got), np.isinf(ref))
    finite = np.isfinite(ref)
    np.testing.assert_allclose(got[finite], ref[finite], rtol=1e-12, atol=1e-12)
    assert np.isinf(got[grid.occupied]).all()


@PROFILE
@given(problems(max_side=20, densities=(0.1, 0.3, 0.5)), st.integers(0, 10**6), st.integers(0, 10**6))
def test_line_of_sight_modes_against_references(problem, i, j):
    grid, _, _ = problem
    occ = grid.occupied
    h, w = occ.shape
    a, b = divmod(i % (h * w), w), divmod(j % (h * w), w)
    expected_bres = all(not occ[r, c] for r, c in bresenham_cells(a, b))
    assert line_of_sight(grid, a, b, mode="bresenham") == expected_bres
    safe = line_of_sight(grid, a, b, mode="corner_safe")
    assert safe == exact_clear(occ, a, b)
    assert safe == line_of_sight(grid, b, a, mode="corner_safe")
    if safe:
        assert expected_bres and not squeezes(occ, a, b)


@pytest.mark.parametrize("shape", [(1, 200), (200, 1), (2, 129), (129, 3), (65, 64), (64, 65), (130, 70)])
def test_jump_point_search_across_bitset_words(shape):
    """JPS scans 64 cells per step: grids straddling word boundaries, against csgraph Dijkstra."""
    h, w = shape
    rng = np.random.default_rng([h, w])
    for density in (0.0, 0.15, 0.3):
        occ = rng.random(shape) < density
        grid = OccupancyGrid.from_array(occ)
        graph = grid_graph(occ)
        free = np.argwhere(~occ)
        for _ in range(6):
            start, goal = (tuple(int(v) for v in free[i]) for i in rng.integers(0, len(free), 2))
            ref = dijkstra(graph, indices=start[0] * w + start[1])[goal[0] * w + goal[1]]
            res = astar(grid, start, goal, jump_points=True, heuristic="octile")
            if not np.isfinite(ref):
                assert not res.found
                continue
            assert res.found and res.length == pytest.approx(ref, rel=1e-12, abs=1e-12)
            assert tuple(res.cells[0]) == start and tuple(res.cells[-1]) == goal
            assert_valid_grid_path(grid, res.cells)
            assert polyline(res.cells) == pytest.approx(res.length, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("source", [(5, 5), (0, 0), (10, 3), (2, 9)])
def test_line_of_sight_single_obstacle_all_octants(source):
    """Exhaustive: every target cell (all eight octants, axes, diagonals, ties) x every occupied cell."""
    h = w = 11
    targets = [(r, c) for r in range(h) for c in range(w)]
    grid = OccupancyGrid.from_array(np.zeros((h, w), bool))
    for target in targets:
        ref_cells = set(bresenham_cells(source, target))
        p0, p1 = centre(source), centre(target)
        for cell in targets:
            grid.occupied[:] = False
            grid.occupied[cell] = True
            assert line_of_sight(grid, source, target, mode="bresenham") == (cell not in ref_cells), (
                source, target, cell)
            meets = segment_meets_square(p0, p1, cell[0], cell[1])
            safe = line_of_sight(grid, source, target, mode="corner_safe")
            assert safe == (not meets), (source, target, cell)


def test_corner_safe_refuses_what_plain_bresenham_accepts():
    """The Nav2 Theta* failure (navigation2 #5863): squeezing through a touching corner, clipping a cell."""
    occ = np.zeros((4, 4), bool)
    occ[1, 2] = occ[2, 1] = True  # two cells touching at the corner point (2, 2)
    grid = OccupancyGrid.from_array(occ)
    assert line_of_sight(grid, (1, 1), (2, 2), mode="bresenham")
    assert not line_of_sight(grid, (1, 1), (2, 2), mode="corner_safe")
    assert squeezes(occ, (1, 1), (2, 2))
    # a cell the segment (0,0)->(2,4) clips but the Bresenham cells skip
    supercover = {(r, c) for r in range(3) for c in range(5)
                  if segment_meets_square(centre((0, 0)), centre((2, 4)), r, c)}
    skipped = sorted(supercover - set(bresenham_cells((0, 0), (2, 4))))
    assert skipped
    for cell in skipped:
        occ2 = np.zeros((3, 5), bool)
        occ2[cell] = True
        grid2 = OccupancyGrid.from_array(occ2)
        assert line_of_sight(grid2, (0, 0), (2, 4), mode="bresenham")
        assert not line_of_sight(grid2, (0, 0), (2, 4), mode="corner_safe")


def rooms_grid(rng, h: int, w: int) -> np.ndarray:
    """A few random rectangles (and sometimes scattered cells) on an ``h x w`` grid: wide open areas,
    where Theta*'s clearance line of sight jumps, next to walls, corners and narrow gaps."""
    occ = np.zeros((h, w), bool)
    for _ in range(int(rng.integers(0, 7))):
        r, c = rng.integers(0, h), rng.integers(0, w)
        occ[r:r + rng.integers(1, 15), c:c + rng.integers(1, 15)] = True
    if rng.random() < 0.3:
        occ |= rng.random((h, w)) < 0.02
    return occ


def test_clearance_map_is_the_chessboard_distance_to_the_nearest_obstacle():
    rng = np.random.default_rng(3)
    for _ in range(40):
        h, w = (int(v) for v in rng.integers(1, 40, size=2))
        occ = rooms_grid(rng, h, w)
        clr = np.empty(h * w, np.uint16)
        KL.clearance_kernel(occ.ravel().view(np.uint8), h, w, clr)
        rr, cc = np.indices((h, w))
        ref = np.full((h, w), KL.CLEAR_CAP)  # no obstacle at all: saturated everywhere
        for r, c in np.argwhere(occ):
            ref = np.minimum(ref, np.maximum(abs(rr - r), abs(cc - c)))
        assert np.array_equal(clr.reshape(h, w), ref)


def test_clearance_line_of_sight_equals_the_plain_walk_and_the_exact_reference():
    """Theta*'s jumping line of sight gives the plain corner-safe walk's answer on every segment (many
    random segments on open, walled and cluttered grids), and the exact rational reference's on a sample."""
    rng = np.random.default_rng(11)
    checked = jumped = 0
    for trial in range(60):
        h, w = (int(v) for v in rng.integers(2, 70, size=2))
        occ = rooms_grid(rng, h, w)
        flat = occ.ravel().view(np.uint8)
        clr = np.empty(h * w, np.uint16)
        KL.clearance_kernel(flat, h, w, clr)
        ends = np.stack([rng.integers(0, h, 400), rng.integers(0, w, 400), rng.integers(0, h, 400),
                         rng.integers(0, w, 400)], axis=1)
        for k, (r0, c0, r1, c1) in enumerate(ends):
            fast = KL.los_corner_safe_clear(clr, w, r0, c0, r1, c1)
            assert fast == KL.los_corner_safe(flat, w, r0, c0, r1, c1), (trial, (r0, c0), (r1, c1))
            jumped += clr[r0 * w + c0] > 3
            if k < 15:
                assert fast == exact_clear(occ, (r0, c0), (r1, c1))
            checked += 1
    assert checked == 24000 and jumped > 3000  # the jumps are exercised, not only the single steps


def test_bitset_line_of_sight_equals_the_plain_walk():
    """Theta*'s run-by-run line of sight on the bitsets gives the plain corner-safe walk's answer on
    every segment: random segments in all octants on random grids up to 200 cells a side (rows and
    columns spanning several 64-bit words), segments along the borders, of length 0 and 1, and the
    exact rational reference's on a sample."""
    from astarlab.planners import _kernels_jps as KJ

    rng = np.random.default_rng(23)
    checked, blocked, octants = 0, 0, set()
    for trial in range(80):
        h, w = (int(v) for v in rng.integers(1, 200, size=2))
        occ = rooms_grid(rng, h, w) if trial % 2 else rng.random((h, w)) < [0.01, 0.05, 0.2, 0.4][trial % 4]
        flat = occ.ravel().view(np.uint8)
        rb, cb = KJ.build_bitsets(flat, h, w)
        n = 400
        r0, r1 = rng.integers(0, h, n), rng.integers(0, h, n)
        c0, c1 = rng.integers(0, w, n), rng.integers(0, w, n)
        k = n // 8  # along the borders, then length 0, then length 1
        r0[:k], r1[:k] = 0, np.where(rng.random(k) < 0.5, 0, h - 1)
        c0[k:2 * k], c1[k:2 * k] = w - 1, np.where(rng.random(k) < 0.5, w - 1, 0)
        r1[2 * k:3 * k], c1[2 * k:3 * k] = r0[2 * k:3 * k], c0[2 * k:3 * k]
        r1[3 * k:4 * k] = np.clip(r0[3 * k:4 * k] + rng.integers(-1, 2, k), 0, h - 1)
        c1[3 * k:4 * k] = np.clip(c0[3 * k:4 * k] + rng.integers(-1, 2, k), 0, w - 1)
        for i in range(n):
            a, b = (int(r0[i]), int(c0[i])), (int(r1[i]), int(c1[i]))
            fast = KL.los_corner_safe_bits(rb, cb, a[0], a[1], b[0], b[1])
            assert fast == KL.los_corner_safe(flat, w, a[0], a[1], b[0], b[1]), (trial, h, w, a, b)
            if i % 40 == 0:
                assert fast == exact_clear(occ, a, b)
            dr, dc = b[0] - a[0], b[1] - a[1]
            octants.add((dr > 0, dc > 0, abs(dr) > abs(dc)))
            blocked += not fast
            checked += 1
    assert checked == 32000 and len(octants) == 8 and 3000 < blocked < checked - 3000
