"""Tests of astarlab.planners.anyangle: the exact any-angle shortest path.

The yardstick is checked against an INDEPENDENT brute force: every lattice point is a vertex
(a pinch point -- two diagonally touching occupied cells -- as two vertices, one per free
quadrant, so no path can pass through it by ending one edge there and starting the next),
segments are tested against each closed occupied square by interval clipping in numpy
(plus the edges between two occupied cells and the pinch points), and scipy's csgraph
Dijkstra finds the shortest path.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from astarlab.planners import (
    AnyAngleResult,
    OccupancyGrid,
    PlanResult,
    any_angle_shortest_path,
    any_angle_shortest_path_world,
    line_of_sight,
    plan,
    plan_world,
)
from astarlab.planners import _kernels_anyangle as KA
from astarlab.planners import anyangle as A

SQRT2 = math.sqrt(2.0)


def grid_from(rows: list[str], resolution: float = 1.0, origin=(0.0, 0.0)) -> OccupancyGrid:
    """'#' = occupied; rows[0] is grid row 0 (the lowest y)."""
    return OccupancyGrid.from_array(np.array([[ch == "#" for ch in r] for r in rows]), resolution, origin)


# ------------------------------------------------------------ the reference
def _t_interval(p, d, lo, hi):
    """Parameters t (any real) with lo < p + t*d < hi, as an open interval (tlo, thi)."""
    dsafe = np.where(d == 0, 1.0, d)
    t1 = (lo - p) / dsafe
    t2 = (hi - p) / dsafe
    inside = (lo < p) & (p < hi)
    tlo = np.where(d == 0, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    thi = np.where(d == 0, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return tlo, thi


def _pinches(occ: np.ndarray):
    """Pinch lattice points ``(x, y)`` and their two free quadrants ``(qx, qy)`` each."""
    pad = np.pad(occ, 1, constant_values=True)
    sw, se, nw, ne = pad[:-1, :-1], pad[:-1, 1:], pad[1:, :-1], pad[1:, 1:]
    out = []
    for kind, quads in (((sw & ne & ~se & ~nw), ((-1, 1), (1, -1))),
                        ((se & nw & ~sw & ~ne), ((-1, -1), (1, 1)))):
        for i, j in zip(*np.nonzero(kind)):
            out.append((float(j), float(i), quads))
    return out


def ref_valid(occ: np.ndarray, P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Whether each segment P[k]-Q[k] ((x, y) in cell units, x = col, y = row) is a limit of
    free paths: it meets no open occupied square (the grid ringed by occupied cells), runs
    along no edge between two occupied cells and has no pinch point strictly inside it."""
    P = np.asarray(P, float).reshape(-1, 2)
    Q = np.asarray(Q, float).reshape(-1, 2)
    pad = np.pad(occ, 1, constant_values=True)
    pr, pc = np.nonzero(pad)
    ys, xs = (pr - 1).astype(float), (pc - 1).astype(float)  # lower-left corners of occupied cells
    px, py = P[:, :1], P[:, 1:]
    dx, dy = Q[:, :1] - px, Q[:, 1:] - py
    lox, hix = _t_interval(px, dx, xs[None, :], xs[None, :] + 1)
    loy, hiy = _t_interval(py, dy, ys[None, :], ys[None, :] + 1)
    lo, hi = np.maximum(lox, loy), np.minimum(hix, hiy)
    bad = ((lo < hi) & (lo < 1) & (hi > 0)).any(axis=1)
    # edges shared by two occupied cells: vertical ones (x = e, y in (r, r+1)) and horizontal ones
    ylo, yhi = np.minimum(P[:, 1], Q[:, 1]), np.maximum(P[:, 1], Q[:, 1])
    xlo, xhi = np.minimum(P[:, 0], Q[:, 0]), np.maximum(P[:, 0], Q[:, 0])
    r, c = np.nonzero(pad[:, :-1] & pad[:, 1:])  # cells (r-1, c-1) and (r-1, c): x = c
    ex, ey = c.astype(float), (r - 1).astype(float)
    on = (P[:, :1] == ex) & (Q[:, :1] == ex)
    bad |= (on & (np.maximum(ylo[:, None], ey) < np.minimum(yhi[:, None], ey + 1))).any(axis=1)
    r, c = np.nonzero(pad[:-1, :] & pad[1:, :])  # cells (r-1, c-1) and (r, c-1): y = r
    ey, ex = r.astype(float), (c - 1).astype(float)
    on = (P[:, 1:] == ey) & (Q[:, 1:] == ey)
    bad |= (on & (np.maximum(xlo[:, None], ex) < np.minimum(xhi[:, None], ex + 1))).any(axis=1)
    # pinch points strictly inside the segment
    for lx, ly, _ in _pinches(occ):
        ux, uy = lx - P[:, 0], ly - P[:, 1]
        cross = dx[:, 0] * uy - dy[:, 0] * ux
        dot = dx[:, 0] * ux + dy[:, 0] * uy
        bad |= (cross == 0) & (dot > 0) & (dot < dx[:, 0] ** 2 + dy[:, 0] ** 2)
    return ~bad


def reference_length(occ: np.ndarray, start, goal) -> float:
    """Brute-force optimum (cell units) over ALL lattice points, csgraph Dijkstra."""
    if tuple(start) == tuple(goal):
        return 0.0
    h, w = occ.shape
    pts = [(start[1] + 0.5, start[0] + 0.5), (goal[1] + 0.5, goal[0] + 0.5)]
    quad = [(0, 0), (0, 0)]
    pinch = {(lx, ly): quads for lx, ly, quads in _pinches(occ)}
    for i in range(h + 1):
        for j in range(w + 1):
            for q in pinch.get((float(j), float(i)), ((0, 0),)):
                pts.append((float(j), float(i)))
                quad.append(q)
    pts = np.array(pts)
    quad = np.array(quad)
    a, b = np.triu_indices(len(pts), k=1)
    d = pts[b] - pts[a]
    length = np.hypot(d[:, 0], d[:, 1])
    # a pinch copy only takes edges leaving into its own free quadrant
    ok = (length > 0)
    ok &= (d[:, 0] * quad[a, 0] >= 0) & (d[:, 1] * quad[a, 1] >= 0)
    ok &= (-d[:, 0] * quad[b, 0] >= 0) & (-d[:, 1] * quad[b, 1] >= 0)
    idx = np.nonzero(ok)[0]
    idx = idx[ref_valid(occ, pts[a[idx]], pts[b[idx]])]
    n = len(pts)
    m = csr_matrix((length[idx], (a[idx], b[idx])), shape=(n, n))
    return float(dijkstra(m, directed=False, indices=0)[1])


def random_problem(rng, hmin=3, hmax=8):
    h, w = (int(v) for v in rng.integers(hmin, hmax + 1, size=2))
    occ = rng.random((h, w)) < rng.uniform(0.0, 0.5)
    free = np.argwhere(~occ)
    if len(free) == 0:
        occ[0, 0] = False
        free = np.argwhere(~occ)
    s, g = (tuple(int(v) for v in free[k]) for k in rng.integers(0, len(free), size=2))
    return occ, s, g


# --------------------------------------------------- 1. against the reference
def test_reference_closed_forms():
    """The reference itself on the hand cases below (it must be trustworthy to judge)."""
    occ = np.zeros((5, 5), bool)
    occ[2, 2] = True
    assert reference_length(occ, (0, 0), (4, 4)) == pytest.approx(math.sqrt(34.0), abs=1e-12)
    occ = np.zeros((4, 4), bool)
    occ[1, 1] = occ[2, 2] = True
    assert reference_length(occ, (1, 2), (2, 1)) == pytest.approx(2 + SQRT2, abs=1e-12)
    assert not ref_valid(occ, [(2.5, 1.5)], [(1.5, 2.5)])[0]  # through the pinch
    assert ref_valid(occ, [(2.5, 1.5)], [(2.0, 1.0)])[0]
    # along a grid line through a pinch (cells (0, 1) below and (1, 2) above the line y = 1)
    occ = np.zeros((2, 4), bool)
    occ[0, 1] = occ[1, 2] = True
    assert not ref_valid(occ, [(1.0, 1.0)], [(3.0, 1.0)])[0]
    assert ref_valid(occ, [(0.0, 1.0)], [(2.0, 1.0)])[0]  # along the top of cell (0, 1), ends there
    # along an edge between two occupied cells
    occ = np.zeros((3, 3), bool)
    occ[1, 0] = occ[1, 1] = True
    assert not ref_valid(occ, [(1.0, 1.0)], [(1.0, 2.0)])[0]
    assert ref_valid(occ, [(2.0, 1.0)], [(2.0, 2.0)])[0]
    assert not ref_valid(occ, [(0.5, 0.5)], [(0.5, 2.5)])[0]


@pytest.mark.parametrize("chunk", range(8))
def test_matches_brute_force_reference(chunk):
    rng = np.random.default_rng(1000 + chunk)
    for _ in range(130):  # 8 x 130 = 1040 random grids
        occ, s, g = random_problem(rng)
        grid = OccupancyGrid.from_array(occ)
        ref = reference_length(occ, s, g)
        for components in (True, False):
            res = A._solve(grid, s, g, components=components)
            msg = f"grid {occ.astype(int).tolist()} start {s} goal {g} components={components}"
            assert res.found == math.isfinite(ref), msg
            if res.found:
                assert res.length == pytest.approx(ref, abs=1e-9), msg
            else:
                assert res.length == math.inf and res.points.shape == (0, 2), msg


# ------------------------------------------------------------- 2. properties
@pytest.mark.parametrize("seed", range(4))
def test_properties_on_random_grids(seed):
    rng = np.random.default_rng(77 + seed)
    for _ in range(60):
        occ, s, g = random_problem(rng, 4, 24)
        res_m = float(rng.choice([1.0, 0.05]))
        grid = OccupancyGrid.from_array(occ, resolution=res_m, origin=(-1.0, 2.0))
        opt = any_angle_shortest_path(grid, s, g)
        assert isinstance(opt, AnyAngleResult) and isinstance(opt, PlanResult)
        assert opt.method == "any_angle" and opt.cells.shape == (0, 2)
        for m in ("astar", "improved", "theta_star"):
            other = plan(grid, s, g, method=m)
            assert other.found == opt.found
            if other.found:
                assert opt.length <= other.length + 1e-9
        if not opt.found:
            assert opt.length == math.inf and opt.points.shape == (0, 2) and opt.vertices.shape == (0, 2)
            continue
        straight = math.hypot(s[0] - g[0], s[1] - g[1]) * res_m
        assert opt.length >= straight - 1e-9
        if line_of_sight(grid, s, g, mode="corner_safe"):
            assert opt.length == pytest.approx(straight, abs=1e-9)
        v = opt.vertices
        assert opt.nodes == v.shape[0] == opt.points.shape[0]
        assert tuple(v[0]) == (s[0] + 0.5, s[1] + 0.5) and tuple(v[-1]) == (g[0] + 0.5, g[1] + 0.5)
        assert np.all(v[1:-1] == np.round(v[1:-1]))  # interior vertices are lattice points
        np.testing.assert_allclose(opt.points, grid.cell_to_world(v - 0.5), atol=1e-12)
        seg = np.diff(opt.points, axis=0)
        assert np.hypot(seg[:, 0], seg[:, 1]).sum() == pytest.approx(opt.length, abs=1e-9)
        assert ref_valid(occ, v[:-1, ::-1], v[1:, ::-1]).all()


# ------------------------------------------------------------- 3. hand cases
def test_empty_grid_straight_line():
    grid = OccupancyGrid.from_array(np.zeros((5, 7), bool), resolution=0.5, origin=(1.0, -2.0))
    res = any_angle_shortest_path(grid, (0, 0), (4, 6))
    assert res.found and res.nodes == 2 and res.layers == []
    assert res.length == pytest.approx(math.hypot(4, 6) * 0.5, abs=1e-12)
    np.testing.assert_allclose(res.points, [[1.25, -1.75], [4.25, 0.25]])


def test_single_block_bends_at_its_corner():
    occ = np.zeros((5, 5), bool)
    occ[2, 2] = True
    res = any_angle_shortest_path(OccupancyGrid.from_array(occ), (0, 0), (4, 4))
    # (0.5, 0.5) -> corner (2, 3) or (3, 2) -> (4.5, 4.5): two legs of sqrt(1.5^2 + 2.5^2)
    assert res.found and res.length == pytest.approx(math.sqrt(34.0), abs=1e-12)
    assert res.nodes == 3 and tuple(res.vertices[1]) in {(2.0, 3.0), (3.0, 2.0)}


def test_diagonal_pinch_is_not_passed():
    occ = np.zeros((4, 4), bool)
    occ[1, 1] = occ[2, 2] = True  # touching at the lattice point (2, 2)
    grid = OccupancyGrid.from_array(occ)
    res = any_angle_shortest_path(grid, (1, 2), (2, 1))
    # round either cell: centre -> corner (1/sqrt 2), two sides (1 + 1), corner -> centre (1/sqrt 2)
    assert res.found and res.length == pytest.approx(2 + SQRT2, abs=1e-12)
    assert res.nodes == 5
    assert not any(tuple(p) == (2.0, 2.0) for p in res.vertices)


def test_pinch_along_a_grid_line():
    # cells (0, 1) and (1, 2) touch at the lattice point (x=2, y=1): the line y = 1 runs along the
    # top of one and the bottom of the other, and a path may not switch sides there.
    grid = grid_from([".#..", "..#."])
    assert not any_angle_shortest_path(grid, (1, 1), (0, 2)).found
    grid = grid_from([".#..", "..#.", "...."])
    res = any_angle_shortest_path(grid, (1, 1), (0, 2))
    # over the top of cell (1, 2): centre -> corner (1/sqrt 2), two sides, corner -> centre
    assert res.found and res.length == pytest.approx(2 + SQRT2, abs=1e-12)
    occp = np.pad(grid.occupied, 1, constant_values=True).reshape(-1).view(np.uint8)
    assert not KA.segment_free(occp, 6, 2, 2, 6, 2)  # (x=1, y=1) -> (x=3, y=1), doubled
    assert KA.segment_free(occp, 6, 0, 2, 4, 2)  # (x=0, y=1) -> (x=2, y=1): ends at the pinch


@pytest.mark.parametrize("seed", range(2))
def test_segment_predicate_matches_reference(seed):
    """The kernel's segment test against the reference on random segments between lattice
    points and cell centres (grid lines, axis-parallel and diagonal ones included)."""
    rng = np.random.default_rng(500 + seed)
    for _ in range(150):
        occ, _, _ = random_problem(rng)
        h, w = occ.shape
        occp = np.pad(occ, 1, constant_values=True).reshape(-1).view(np.uint8)
        pts = np.array([(x, y) for x in range(2 * w + 1) for y in range(2 * h + 1)
                        if x % 2 == y % 2])  # doubled: corners (even, even) and centres (odd, odd)
        k = rng.integers(0, len(pts), size=(200, 2))
        a, b = pts[k[:, 0]], pts[k[:, 1]]
        centre_ok = np.ones(len(k), bool)
        for end in (a, b):  # a centre endpoint must be a free cell
            odd = end[:, 0] % 2 == 1
            centre_ok[odd] &= ~occ[end[odd, 1] // 2, end[odd, 0] // 2]
        a, b = a[centre_ok], b[centre_ok]
        want = ref_valid(occ, a / 2.0, b / 2.0)
        got = np.array([KA.segment_free(occp, w + 2, *map(int, p), *map(int, q)) for p, q in zip(a, b)])
        bad = np.nonzero(got != want)[0]
        assert bad.size == 0, (occ.astype(int).tolist(), a[bad[:3]], b[bad[:3]], want[bad[:3]])


def test_no_path_wall_and_diagonal_wall():
    grid = grid_from(["..#..", "..#..", "..#..", "..#..", "..#.."])
    for components in (True, False):
        res = A._solve(grid, (2, 0), (2, 4), components=components)
        assert not res.found and res.length == math.inf
        assert res.points.shape == (0, 2) and res.vertices.shape == (0, 2) and res.nodes == 0
    grid = grid_from(["#...", ".#..", "..#.", "...#"])  # a wall of pinches only
    for components in (True, False):
        assert not A._solve(grid, (0, 3), (3, 0), components=components).found
    assert not plan(grid, (0, 3), (3, 0), method="astar").found


def test_start_equals_goal():
    grid = grid_from(["...", ".#.", "..."], resolution=0.2, origin=(1.0, 1.0))
    res = any_angle_shortest_path(grid, (2, 1), (2, 1))
    assert res.found and res.length == 0.0 and res.nodes == 1
    np.testing.assert_allclose(res.points, [[1.3, 1.5]])


def test_errors_like_plan():
    grid = grid_from(["...", ".#.", "..."])
    with pytest.raises(ValueError, match="start cell \\(1, 1\\) is occupied"):
        any_angle_shortest_path(grid, (1, 1), (0, 0))
    with pytest.raises(ValueError, match="goal cell \\(3, 0\\) is outside the grid"):
        any_angle_shortest_path(grid, (0, 0), (3, 0))
    with pytest.raises(ValueError, match="start must be a \\(row, col\\) pair"):
        any_angle_shortest_path(grid, (0.5, 0), (0, 0))
    with pytest.raises(TypeError):
        any_angle_shortest_path(grid.occupied, (0, 0), (2, 2))


def test_world_version_mirrors_plan_world():
    occ = np.zeros((20, 30), bool)
    occ[5:15, 12:16] = True
    grid = OccupancyGrid.from_array(occ, resolution=0.1, origin=(-1.0, -0.5))
    s, g = (-0.85, 0.45), (1.85, 0.55)
    res = any_angle_shortest_path_world(grid, s, g, robot_radius=0.2)
    inflated = grid.inflate(0.2)
    cs = tuple(int(v) for v in grid.world_to_cell(s))
    cg = tuple(int(v) for v in grid.world_to_cell(g))
    ref = any_angle_shortest_path(inflated, cs, cg)
    assert res.found and res.length == pytest.approx(ref.length, abs=1e-12)
    np.testing.assert_allclose(res.points, ref.points)
    assert res.length <= plan_world(grid, s, g, method="improved", robot_radius=0.2).length + 1e-9
    with pytest.raises(ValueError, match="outside the map"):
        any_angle_shortest_path_world(grid, (5.0, 0.0), g)
    with pytest.raises(ValueError, match="lies in an occupied cell"):
        any_angle_shortest_path_world(grid, (0.35, 0.5), g)
    with pytest.raises(ValueError, match="within robot_radius"):
        any_angle_shortest_path_world(grid, (0.1, 0.5), g, robot_radius=0.2)
    with pytest.raises(ValueError, match="robot_radius"):
        any_angle_shortest_path_world(grid, s, g, robot_radius=-1.0)
    with pytest.raises(ValueError, match="finite"):
        any_angle_shortest_path_world(grid, (math.nan, 0.0), g)


# ----------------------------------------------------------------- 4. the lab
def test_lab_map_planners_are_not_shorter_than_the_optimum():
    from astarlab.envs.scenarios import TABLE2_PAIRS, lab_map

    lab = lab_map()
    for s, g in TABLE2_PAIRS:
        opt = any_angle_shortest_path_world(lab, s, g, robot_radius=0.2)
        assert opt.found
        straight = math.dist(opt.points[0], opt.points[-1])
        assert opt.length >= straight - 1e-9
        for m in ("astar", "improved"):
            ratio = plan_world(lab, s, g, method=m, robot_radius=0.2).length / opt.length
            assert 1.0 - 1e-12 <= ratio < 1.25, (m, s, g, ratio)
