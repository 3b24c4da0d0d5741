"""Path analysis for the paper's Table 1: how much an inflection count depends on tie-breaking,
and the 4-connected grid path as an alternative "traditional A*" baseline.

* :func:`inflection_range` -- among *all* optimal 8-connected paths (no corner cutting) between
  two cells, the fewest and the most inflection points. Equal-length optimal paths differ only
  in the order of their straight and diagonal moves, and that order is decided by the search's
  tie-breaking, so an A* inflection count means little without its tie-break; this gives the
  whole range.
* :func:`four_connected_path` -- a shortest 4-connected path (unit steps). Breadth-first
  search; every optimal 4-connected A* returns a path of this length.

Both are compiled (numba, ``cache=True``) and run in time linear in the grid size.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .cells import check_cell, check_grid
from .grid import OccupancyGrid
from .metrics import geodesic_distance

__all__ = ["four_connected_path", "inflection_range"]

_DR = np.array([-1, -1, -1, 0, 0, 1, 1, 1], dtype=np.int64)
_DC = np.array([-1, 0, 1, -1, 1, -1, 0, 1], dtype=np.int64)
_BIG = 1 << 40


def _cells(grid: OccupancyGrid, start, goal) -> tuple[tuple[int, int], tuple[int, int], np.ndarray]:
    """Validated ``(row, col)`` start and goal (as the planners check them), and the flat uint8 occupancy."""
    check_grid(grid)
    s, g = check_cell(grid, start, "start"), check_cell(grid, goal, "goal")
    return s, g, np.ascontiguousarray(grid.occupied, dtype=bool).reshape(-1).view(np.uint8)


@nb.njit(cache=True)
def _inflection_dp(occ, h, w, order, ds, dg, total, tol, dr, dc, goal):
    """Min/max direction changes over the DAG of optimal moves (nodes visited in ``order``,
    increasing distance from the start; ``ds``/``dg`` distances from start / to goal)."""
    n = h * w
    mn = np.full((n, 8), _BIG, dtype=np.int64)
    mx = np.full((n, 8), -1, dtype=np.int64)
    start = order[0]
    for k in range(order.shape[0]):
        u = order[k]
        ur, uc = u // w, u % w
        for d in range(8):
            vr, vc = ur + dr[d], uc + dc[d]
            if vr < 0 or vr >= h or vc < 0 or vc >= w or occ[vr * w + vc]:
                continue
            diag = dr[d] != 0 and dc[d] != 0
            if diag and (occ[ur * w + vc] or occ[vr * w + uc]):
                continue  # no corner cutting
            v = vr * w + vc
            step = math.sqrt(2.0) if diag else 1.0
            if abs(ds[u] + step + dg[v] - total) > tol:
                continue  # not on an optimal path
            if u == start:
                lo, hi = 0, 0
            else:
                lo, hi = _BIG, -1
                for e in range(8):
                    if mx[u, e] < 0:
                        continue
                    turn = 0 if e == d else 1
                    lo = min(lo, mn[u, e] + turn)
                    hi = max(hi, mx[u, e] + turn)
                if hi < 0:
                    continue
            mn[v, d] = min(mn[v, d], lo)
            mx[v, d] = max(mx[v, d], hi)
    lo, hi = _BIG, -1
    for e in range(8):
        if mx[goal, e] >= 0:
            lo = min(lo, mn[goal, e])
            hi = max(hi, mx[goal, e])
    return lo, hi


def inflection_range(grid: OccupancyGrid, start, goal) -> tuple[int, int]:
    """Fewest and most inflection points over all optimal 8-connected paths ``start -> goal``.

    The graph is :func:`~astarlab.planners.astar`'s (straight 1, diagonal sqrt 2, no corner
    cutting); an inflection point is an interior node where the move direction changes (as in
    :func:`~astarlab.planners.path_metrics`). Dynamic programming over the directed acyclic graph
    of moves that lie on some optimal path (``d_start(u) + step + d_goal(v) = C*``), with the
    incoming direction as state.

    Returns:
        ``(min, max)``; ``(0, 0)`` for ``start == goal``.

    Raises:
        ValueError: start or goal outside the grid or occupied, or no path between them.
    """
    s, g, occ = _cells(grid, start, goal)
    if s == g:
        return 0, 0
    h, w = grid.occupied.shape
    ds = geodesic_distance(grid, s).ravel() / grid.resolution
    dg = geodesic_distance(grid, g).ravel() / grid.resolution
    total = float(dg[s[0] * w + s[1]])
    if not math.isfinite(total):
        raise ValueError(f"no 8-connected path from {s} to {g}")
    tol = 1e-7 * max(1.0, total)
    on = np.flatnonzero(np.abs(ds + dg - total) <= tol)
    order = on[np.argsort(ds[on], kind="stable")].astype(np.int64)
    lo, hi = _inflection_dp(occ, h, w, order, ds, dg, total, tol, _DR, _DC, g[0] * w + g[1])
    return int(lo), int(hi)


@nb.njit(cache=True)
def _bfs4(occ, h, w, start, goal):
    parent = np.full(h * w, -1, dtype=np.int64)
    queue = np.empty(h * w, dtype=np.int64)
    parent[start] = start
    queue[0] = start
    head, tail = 0, 1
    while head < tail:
        u = queue[head]
        head += 1
        if u == goal:
            break
        ur, uc = u // w, u % w
        for d in range(4):
            vr = ur + (-1 if d == 0 else (1 if d == 1 else 0))
            vc = uc + (-1 if d == 2 else (1 if d == 3 else 0))
            if vr < 0 or vr >= h or vc < 0 or vc >= w:
                continue
            v = vr * w + vc
            if occ[v] or parent[v] >= 0:
                continue
            parent[v] = u
            queue[tail] = v
            tail += 1
    if parent[goal] < 0:
        return np.empty(0, dtype=np.int64)
    n = 1
    v = goal
    while v != start:
        v = parent[v]
        n += 1
    out = np.empty(n, dtype=np.int64)
    v = goal
    for i in range(n - 1, -1, -1):
        out[i] = v
        v = parent[v]
    return out


def four_connected_path(grid: OccupancyGrid, start, goal) -> np.ndarray:
    """A shortest 4-connected path (up/down/left/right, unit steps) as ``(N, 2)`` cells.

    Breadth-first search, neighbours in the order down, up, left, right (rows); empty when the
    goal cannot be reached.

    Raises:
        ValueError: start or goal outside the grid or occupied.
    """
    s, g, occ = _cells(grid, start, goal)
    h, w = grid.occupied.shape
    flat = _bfs4(occ, h, w, s[0] * w + s[1], g[0] * w + g[1])
    return np.stack([flat // w, flat % w], axis=1).astype(np.int64)

