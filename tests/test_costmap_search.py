"""The cost-map searches (astarlab.planners.costmap): against scipy's Dijkstra on the same graph,
against a plain-Python transcription of the people router's former private A* (same heap, same
ties: the routes must not change), and every documented error."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from grid_reference import SQRT2, STEPS, grid_edges
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from astarlab.planners import costmap_astar, walk_distance


def _reference(free, cost, start):
    """scipy Dijkstra from ``start``: ``(cost-map distances, walking distances)`` per cell."""
    H, W = free.shape
    e = grid_edges(free)
    u = np.array([a for a, _, _ in e], dtype=np.int64)
    v = np.array([b for _, b, _ in e], dtype=np.int64)
    length = np.array([d for _, _, d in e])
    flat = cost.reshape(-1)
    w = length * 0.5 * (flat[u] + flat[v])
    n = H * W
    s = start[0] * W + start[1]
    dc = dijkstra(csr_matrix((w, (u, v)), shape=(n, n)), indices=s)
    dw = dijkstra(csr_matrix((length, (u, v)), shape=(n, n)), indices=s)
    return dc.reshape(H, W), dw.reshape(H, W)


def _path_cost(path, cost):
    total = 0.0
    for (r0, c0), (r1, c1) in zip(path[:-1], path[1:]):
        step = SQRT2 if (r0 != r1 and c0 != c1) else 1.0
        total += step * 0.5 * (cost[r0, c0] + cost[r1, c1])
    return total


def _assert_valid_path(path, free, start, goal):
    assert tuple(path[0]) == start and tuple(path[-1]) == goal
    assert all(free[r, c] for r, c in path)
    for (r0, c0), (r1, c1) in zip(path[:-1], path[1:]):
        dr, dc = r1 - r0, c1 - c0
        assert max(abs(dr), abs(dc)) == 1
        if dr and dc:
            assert free[r0, c1] and free[r1, c0], "corner cut"


def _random_case(rng):
    H, W = int(rng.integers(1, 13)), int(rng.integers(1, 13))
    free = rng.random((H, W)) > rng.uniform(0.0, 0.45)
    cost = 1.0 + rng.random((H, W)) * rng.choice([0.0, 1.0, 5.0])
    cells = np.argwhere(free)
    if len(cells) == 0:
        free[0, 0] = True
        cells = np.argwhere(free)
    s = tuple(int(t) for t in cells[rng.integers(len(cells))])
    g = tuple(int(t) for t in cells[rng.integers(len(cells))])
    return free, cost, s, g


def test_costmap_astar_is_cheapest_on_random_grids():
    rng = np.random.default_rng(12)
    found = 0
    for _ in range(300):
        free, cost, s, g = _random_case(rng)
        ref, _ = _reference(free, cost, s)
        path = costmap_astar(free, cost, s, g)
        if not np.isfinite(ref[g]):
            assert path.shape == (0, 2)
            continue
        found += 1
        assert path.dtype == np.int64 and path.ndim == 2 and path.shape[1] == 2
        _assert_valid_path(path, free, s, g)
        assert _path_cost(path, cost) == pytest.approx(ref[g], rel=1e-12, abs=1e-12)
    assert found > 150


def test_costmap_astar_cost_limit():
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(200):
        free, cost, s, g = _random_case(rng)
        ref, _ = _reference(free, cost, s)
        if s == g or not np.isfinite(ref[g]):
            continue
        checked += 1
        best = ref[g]
        assert costmap_astar(free, cost, s, g, cost_limit=best * (1 - 1e-9) - 1e-9).shape == (0, 2)
        path = costmap_astar(free, cost, s, g, cost_limit=best + 1e-6)
        assert _path_cost(path, cost) == pytest.approx(best, rel=1e-12)
    assert checked > 50


def test_walk_distance_matches_scipy_with_and_without_limit():
    rng = np.random.default_rng(5)
    for _ in range(200):
        free, cost, s, _ = _random_case(rng)
        _, ref = _reference(free, cost, s)
        d = walk_distance(free, s)
        assert d.shape == free.shape and d.dtype == np.float64
        assert np.array_equal(np.isfinite(d), np.isfinite(ref))
        fin = np.isfinite(ref)
        assert np.allclose(d[fin], ref[fin], rtol=1e-12, atol=1e-12)
        limit = float(rng.uniform(0.0, 8.0))
        dl = walk_distance(free, s, limit=limit)
        inside = ref <= limit - 1e-9
        outside = ref > limit + 1e-9
        assert np.allclose(dl[inside], ref[inside], rtol=1e-12, atol=1e-12)
        assert np.all(np.isinf(dl[outside]))


# ------------------------------------------------ the router's former A*, transcribed
def _former_route_astar(free, cost, sr, sc, gr, gc, limit):
    """envs/people/router.py's ``_route_astar`` before it moved into planners, in plain Python."""
    H, W = free.shape
    n = H * W
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=bool)
    start, goal = sr * W + sc, gr * W + gc
    g[start] = 0.0
    ar, ac = abs(sr - gr), abs(sc - gc)
    heap = [(float(max(ar, ac)) + (SQRT2 - 1.0) * min(ar, ac), start)]
    while heap:
        f, u = heapq.heappop(heap)
        if f > limit:
            break
        if closed[u]:
            continue
        closed[u] = True
        if u == goal:
            break
        ur, uc = divmod(u, W)
        for dr, dc in STEPS:
            vr, vc = ur + dr, uc + dc
            if vr < 0 or vc < 0 or vr >= H or vc >= W or not free[vr, vc]:
                continue
            diag = dr != 0 and dc != 0
            if diag and not (free[ur, vc] and free[vr, uc]):
                continue
            v = vr * W + vc
            if closed[v]:
                continue
            ng = g[u] + (SQRT2 if diag else 1.0) * 0.5 * (cost[ur, uc] + cost[vr, vc])
            if ng < g[v]:
                g[v] = ng
                parent[v] = u
                ar, ac = abs(vr - gr), abs(vc - gc)
                heapq.heappush(heap, (ng + float(max(ar, ac)) + (SQRT2 - 1.0) * min(ar, ac), v))
    if not closed[goal]:
        return np.zeros((0, 2), dtype=np.int64)
    cells = [goal]
    while cells[-1] != start:
        cells.append(int(parent[cells[-1]]))
    return np.array([divmod(u, W) for u in reversed(cells)], dtype=np.int64)


def test_costmap_astar_keeps_the_former_router_paths():
    """Equal-cost ties included (unit costs make many): the same cells as before the move."""
    rng = np.random.default_rng(7)
    for i in range(300):
        free, cost, s, g = _random_case(rng)
        if i % 3 == 0:
            cost = np.ones_like(cost)
        limit = math.inf if i % 2 else float(rng.uniform(0.0, 30.0))
        want = _former_route_astar(free, cost, s[0], s[1], g[0], g[1], limit)
        got = costmap_astar(free, cost, s, g, cost_limit=limit)
        assert np.array_equal(got, want), (i, s, g)


# ---------------------------------------------------------------------- errors
def test_bad_inputs_raise_clear_errors():
    free = np.ones((3, 4), bool)
    free[1, 1] = False
    cost = np.ones((3, 4))
    with pytest.raises(ValueError, match="free must be a 2-D boolean array, got 2-D int64"):
        costmap_astar(free.astype(np.int64), cost, (0, 0), (2, 3))
    with pytest.raises(ValueError, match="free must be a 2-D boolean array, got 1-D bool"):
        walk_distance(np.ones(4, bool), (0,))
    with pytest.raises(ValueError, match="free must not be empty"):
        walk_distance(np.ones((0, 3), bool), (0, 0))
    with pytest.raises(ValueError, match=r"cost must have the shape of free \(3, 4\), got \(4, 3\)"):
        costmap_astar(free, np.ones((4, 3)), (0, 0), (2, 3))
    with pytest.raises(ValueError, match="cost must be an array of numbers"):
        costmap_astar(free, np.full((3, 4), "a"), (0, 0), (2, 3))
    for bad in (0.5, math.nan, math.inf):
        c = cost.copy()
        c[2, 2] = bad
        with pytest.raises(ValueError, match=r"cost must be >= 1 \(and finite\) on every free cell"):
            costmap_astar(free, c, (0, 0), (2, 3))
    c = cost.copy()
    c[1, 1] = 0.0  # an occupied cell's cost is never used
    assert costmap_astar(free, c, (0, 0), (2, 3)).shape[0] > 0
    with pytest.raises(ValueError, match=r"start must be a \(row, col\) pair of integers, got \(0\.5, 1\)"):
        costmap_astar(free, cost, (0.5, 1), (2, 3))
    with pytest.raises(ValueError, match=r"goal cell \(3, 0\) is outside the grid \(rows 0..2, cols 0..3\)"):
        costmap_astar(free, cost, (0, 0), (3, 0))
    with pytest.raises(ValueError, match=r"goal cell \(1, 1\) is not free"):
        costmap_astar(free, cost, (0, 0), (1, 1))
    with pytest.raises(ValueError, match=r"start cell \(1, 1\) is not free"):
        walk_distance(free, (1, 1))
    for bad in (-1.0, math.nan, -math.inf, "3", True, None):
        with pytest.raises(ValueError, match=r"cost_limit must be a finite number >= 0, got "):
            costmap_astar(free, cost, (0, 0), (2, 3), cost_limit=bad)
        with pytest.raises(ValueError, match=r"limit must be a finite number >= 0, got "):
            walk_distance(free, (0, 0), limit=bad)


def test_start_equals_goal_and_non_contiguous_inputs():
    free = np.ones((4, 6), bool)[:, ::2]  # a strided view
    cost = np.ones((4, 6))[:, ::2]
    assert np.array_equal(costmap_astar(free, cost, (1, 1), (1, 1)), [[1, 1]])
    assert walk_distance(free, (0, 0))[3, 2] == pytest.approx(1 + 2 * SQRT2)
