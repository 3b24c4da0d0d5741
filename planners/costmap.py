"""Searches on a cost map: the entry points of planners that weigh each cell (like Nav2's costmap planners).

* :func:`costmap_astar` -- the cheapest 8-connected cell path on a boolean free mask with a
  per-cell traversal cost (a step costs its length times the mean cost of its two cells), with
  an optional cost limit.
* :func:`walk_distance` -- the 8-connected walking distance (steps of 1 and sqrt 2 cells) from
  one cell to every free cell, up to a limit.

Both search the same graph as :func:`~astarlab.planners.astar` with ``corner_cutting=False``: the
cells of ``free`` that are ``True``, each joined to its eight neighbours, a diagonal step only
when both orthogonal cells it passes are free (the Moving AI rule). Cells are ``(row, col)``;
lengths and costs are in cells. The people router (:mod:`astarlab.envs.people.router`) routes
people with them. The kernels are compiled with numba (``cache=True``); they are
self-contained, so numba's on-disk cache watches everything they run.
"""

from __future__ import annotations

import heapq
import math
import operator

import numpy as np
from numba import njit

from .checks import check_number

__all__ = ["costmap_astar", "walk_distance"]

_SQRT2 = math.sqrt(2.0)


@njit(cache=True)
def _costmap_astar_kernel(free, cost, sr, sc, gr, gc, limit):
    """A* on ``free[row, col]``, 8-connected without corner cutting; a step costs its length
    (cells) times the mean ``cost`` of its two cells (``cost >= 1``, so the octile distance
    is an admissible heuristic). Returns the cells ``(N, 2)`` from start to goal, or ``(0, 2)``
    when there is none of cost ``<= limit``. The open list is numba's ``heapq`` on ``(f, node)``
    tuples: equal ``f`` go to the smaller node index, which decides among equally cheap paths."""
    H, W = free.shape
    n = H * W
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=np.bool_)
    start = sr * W + sc
    goal = gr * W + gc
    g[start] = 0.0
    drs = (-1, -1, -1, 0, 0, 1, 1, 1)
    dcs = (-1, 0, 1, -1, 1, -1, 0, 1)
    ar, ac = abs(sr - gr), abs(sc - gc)
    heap = [(float(max(ar, ac)) + (_SQRT2 - 1.0) * min(ar, ac), start)]
    while len(heap) > 0:
        f, u = heapq.heappop(heap)
        if f > limit:
            break
        if closed[u]:
            continue
        closed[u] = True
        if u == goal:
            break
        ur = u // W
        uc = u - ur * W
        for k in range(8):
            vr = ur + drs[k]
            vc = uc + dcs[k]
            if vr < 0 or vc < 0 or vr >= H or vc >= W or not free[vr, vc]:
                continue
            diag = drs[k] != 0 and dcs[k] != 0
            if diag and not (free[ur, vc] and free[vr, uc]):
                continue
            v = vr * W + vc
            if closed[v]:
                continue
            ng = g[u] + (_SQRT2 if diag else 1.0) * 0.5 * (cost[ur, uc] + cost[vr, vc])
            if ng < g[v]:
                g[v] = ng
                parent[v] = u
                ar, ac = abs(vr - gr), abs(vc - gc)
                heapq.heappush(heap, (ng + float(max(ar, ac)) + (_SQRT2 - 1.0) * min(ar, ac), v))
    if not closed[goal]:
        return np.zeros((0, 2), dtype=np.int64)
    return _parent_chain(parent, start, goal, W)


@njit(inline="always")
def _parent_chain(parent, start, goal, W):
    """The cells ``(N, 2)`` of the parent links from ``start`` to ``goal``."""
    m = 1
    u = goal
    while u != start:
        u = parent[u]
        m += 1
    out = np.empty((m, 2), dtype=np.int64)
    u = goal
    for q in range(m - 1, -1, -1):
        out[q, 0] = u // W
        out[q, 1] = u - (u // W) * W
        u = parent[u]
    return out


@njit(cache=True)
def _walk_distance_kernel(free, sr, sc, limit):
    """Dijkstra from ``(sr, sc)`` on ``free`` (8-connected, no corner cutting, steps of length
    1 and sqrt 2) up to ``limit`` cells; ``inf`` beyond and where unreachable."""
    H, W = free.shape
    dist = np.full((H, W), np.inf)
    dist[sr, sc] = 0.0
    drs = (-1, -1, -1, 0, 0, 1, 1, 1)
    dcs = (-1, 0, 1, -1, 1, -1, 0, 1)
    heap = [(0.0, sr * W + sc)]
    while len(heap) > 0:
        du, u = heapq.heappop(heap)
        ur = u // W
        uc = u - ur * W
        if du > dist[ur, uc]:
            continue
        for k in range(8):
            vr = ur + drs[k]
            vc = uc + dcs[k]
            if vr < 0 or vc < 0 or vr >= H or vc >= W or not free[vr, vc]:
                continue
            diag = drs[k] != 0 and dcs[k] != 0
            if diag and not (free[ur, vc] and free[vr, uc]):
                continue
            nd = du + (_SQRT2 if diag else 1.0)
            if nd <= limit and nd < dist[vr, vc]:
                dist[vr, vc] = nd
                heapq.heappush(heap, (nd, vr * W + vc))
    return dist


# --------------------------------------------------------------- validation
def _free_mask(free) -> np.ndarray:
    arr = np.asarray(free)
    if arr.ndim != 2 or arr.dtype != np.bool_:
        raise ValueError(f"free must be a 2-D boolean array, got {arr.ndim}-D {arr.dtype}")
    if arr.size == 0:
        raise ValueError(f"free must not be empty, got shape {arr.shape}")
    return np.ascontiguousarray(arr)


def _cell(free: np.ndarray, cell, name: str) -> tuple[int, int]:
    try:
        r, c = cell
        r = operator.index(r)
        c = operator.index(c)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (row, col) pair of integers, got {cell!r}") from None
    h, w = free.shape
    if not (0 <= r < h and 0 <= c < w):
        raise ValueError(f"{name} cell ({r}, {c}) is outside the grid (rows 0..{h - 1}, cols 0..{w - 1})")
    if not free[r, c]:
        raise ValueError(f"{name} cell ({r}, {c}) is not free")
    return r, c


def _limit(limit, name: str) -> float:
    """``limit`` as a float: a number >= 0, or ``inf`` for none (``check_number`` admits no inf)."""
    if isinstance(limit, (float, np.floating)) and limit == math.inf:
        return math.inf
    return check_number(name, limit, minimum=0)


def _cost_map(cost, free: np.ndarray) -> np.ndarray:
    arr = np.asarray(cost)
    if arr.shape != free.shape:
        raise ValueError(f"cost must have the shape of free {free.shape}, got {arr.shape}")
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ValueError(f"cost must be an array of numbers, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    on_free = arr[free]
    if not np.all(np.isfinite(on_free)) or not np.all(on_free >= 1.0):
        raise ValueError("cost must be >= 1 (and finite) on every free cell (the octile heuristic "
                         "assumes a step costs at least its length)")
    return arr


# ---------------------------------------------------------------- entry points
def costmap_astar(free, cost, start, goal, *, cost_limit: float = math.inf) -> np.ndarray:
    """The cheapest 8-connected path from ``start`` to ``goal`` on a cost map (A*).

    A step between neighbouring free cells ``u`` and ``v`` costs its length (1 or sqrt 2 cells)
    times ``(cost[u] + cost[v]) / 2``; diagonal steps need both orthogonal cells they pass free.
    The heuristic is the octile distance, admissible because every cost is at least 1, so the
    path is the cheapest one. Among equally cheap paths the choice is deterministic.

    Args:
        free: ``H x W`` boolean array, ``True`` where the path may go.
        cost: ``H x W`` numbers, the traversal cost of each cell; finite and ``>= 1`` on free cells.
        start, goal: free cells ``(row, col)``.
        cost_limit: give up when no path costs at most this much (``f = g + h`` above it is not
            expanded); ``inf`` (default) for no limit.

    Returns:
        The path cells, an ``N x 2`` int64 array from ``start`` to ``goal`` (one row when they
        are equal), or an empty ``(0, 2)`` array when no path costs ``<= cost_limit``.

    Raises:
        ValueError: ``free`` not a non-empty 2-D boolean array; ``cost`` of another shape, not
            numeric, or below 1 / not finite on a free cell; ``start`` / ``goal`` not an integer
            pair, outside the grid or not free; ``cost_limit`` not a number ``>= 0``.
    """
    mask = _free_mask(free)
    costs = _cost_map(cost, mask)
    sr, sc = _cell(mask, start, "start")
    gr, gc = _cell(mask, goal, "goal")
    limit = _limit(cost_limit, "cost_limit")
    return _costmap_astar_kernel(mask, costs, sr, sc, gr, gc, limit)


def walk_distance(free, start, *, limit: float = math.inf) -> np.ndarray:
    """The 8-connected walking distance (cells) from ``start`` to every cell (Dijkstra).

    Steps join neighbouring free cells and cost 1 (straight) or sqrt 2 (diagonal; both
    orthogonal cells it passes must be free). Cells farther than ``limit``, unreachable or not
    free are ``inf``; ``start`` is 0.

    Args:
        free: ``H x W`` boolean array, ``True`` where one may walk.
        start: a free cell ``(row, col)``.
        limit: the search stops at this distance (cells); ``inf`` (default) for none.

    Returns:
        ``H x W`` float64 distances.

    Raises:
        ValueError: ``free`` not a non-empty 2-D boolean array; ``start`` not an integer pair,
            outside the grid or not free; ``limit`` not a number ``>= 0``.
    """
    mask = _free_mask(free)
    sr, sc = _cell(mask, start, "start")
    return _walk_distance_kernel(mask, sr, sc, _limit(limit, "limit"))
