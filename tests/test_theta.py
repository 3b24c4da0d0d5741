"""Theta* (``astarlab.planners.theta_star``) against transcriptions of its two searches: basic Theta* on
the binary heap and the bucket-queue search, both exactly (paths, lengths, expansion counts); its
reported length; the ``open_list`` choice and its errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from astarlab.planners import OccupancyGrid, theta_star
from astarlab.planners import _kernels_los as KL
from astarlab.planners import search as S

SQRT2 = math.sqrt(2.0)


def grid_from(rows: list[str]) -> OccupancyGrid:
    return OccupancyGrid.from_array(np.array([[ch == "#" for ch in row] for row in rows]))


# ------------------------------------------------- Theta* against a transcription
def _push(heap, g, f, node):
    """The kernel's binary heap (smaller f first, then the larger g, read from ``g`` -- the current costs,
    so a stale entry compares with its node's new g), transcribed: same ties."""
    heap.append(None)
    i = len(heap) - 1
    while i > 0:
        p = (i - 1) >> 1
        pf, pn = heap[p]
        if pf < f or (pf == f and g[pn] >= g[node]):
            break
        heap[i] = heap[p]
        i = p
    heap[i] = (f, node)


def _pop(heap, g):
    top, last = heap[0], heap.pop()
    size = len(heap)
    if size:
        f, gl = last[0], g[last[1]]
        i = 0
        while 2 * i + 1 < size:
            c = 2 * i + 1
            if c + 1 < size and (heap[c + 1][0] < heap[c][0] or
                                 (heap[c + 1][0] == heap[c][0] and g[heap[c + 1][1]] > g[heap[c][1]])):
                c += 1
            if f < heap[c][0] or (f == heap[c][0] and gl >= g[heap[c][1]]):
                break
            heap[i] = heap[c]
            i = c
        heap[i] = last
    return top[1]


def _moves(occ, r, c):
    """The kernel's neighbour order from cell ``(r, c)``: the four straight moves into free cells, then the
    diagonals whose two orthogonal neighbours are free (no corner cutting); ``((dr, dc), cost)`` pairs."""
    h, w = occ.shape
    free = {d: 0 <= r + d[0] < h and 0 <= c + d[1] < w and not occ[r + d[0], c + d[1]]
            for d in ((1, 0), (-1, 0), (0, 1), (0, -1))}
    moves = [(d, 1.0) for d in ((1, 0), (-1, 0), (0, 1), (0, -1)) if free[d]]
    return moves + [((dr, dc), SQRT2) for dr, dc in ((1, 1), (1, -1), (-1, 1), (-1, -1))
                    if free[(dr, 0)] and free[(0, dc)] and not occ[r + dr, c + dc]]


def _theta_parent(flat, w, mode, g, pp, cur, nb, mc):
    """Theta*'s relaxation of neighbour ``nb`` of ``cur`` (parent ``pp``, grid step cost ``mc``): path 2
    through ``pp`` when it sees ``nb``, else path 1 through ``cur``. Returns ``(g, parent)``."""
    if pp != cur and KL.los(flat, w, pp[0], pp[1], nb[0], nb[1], mode):
        return g[pp] + math.sqrt((nb[0] - pp[0]) ** 2 + (nb[1] - pp[1]) ** 2), pp
    return g[cur] + mc, cur


def reference_theta_star(grid, start, goal, los_mode):
    """Basic Theta*: a line of sight check (the plain walk of :func:`line_of_sight`) for every relaxed
    neighbour, in the kernel's neighbour order, float operations and heap ties. Returns
    ``(cells, length in cells, expansions)``."""
    occ = grid.occupied
    h, w = occ.shape
    flat, mode = occ.ravel().view(np.uint8), S.LOS_MODES[los_mode]
    g, parent, closed, heap = {start: 0.0}, {start: start}, set(), []

    def hdist(n):
        return math.sqrt((n[0] - goal[0]) ** 2 + (n[1] - goal[1]) ** 2)

    _push(heap, g, hdist(start), start)
    expansions = 0
    while heap:
        cur = _pop(heap, g)
        if cur in closed:
            continue
        closed.add(cur)
        expansions += 1
        if cur == goal:
            chain = [goal]
            while chain[-1] != start:
                chain.append(parent[chain[-1]])
            return np.array(chain[::-1]), g[goal], expansions
        (r, c), pp = cur, parent[cur]
        for (dr, dc), mc in _moves(occ, r, c):
            nb = (r + dr, c + dc)
            if nb in closed:
                continue
            ng, par = _theta_parent(flat, w, mode, g, pp, cur, nb, mc)
            if nb in g and ng + 1e-9 >= g[nb]:
                continue
            g[nb], parent[nb] = ng, par
            _push(heap, g, ng + hdist(nb), nb)
    return np.empty((0, 2), np.int64), math.inf, expansions


def reference_theta_star_buckets(grid, start, goal, los_mode):
    """Theta* on the bucket queue, transcribed: f in buckets of 1/16 cell (a Python list per bucket, last
    in first out), the goal kept open until no queued f is below the best goal cost, nothing at or
    above that cost queued or expanded, and a closed node reopened when the grid edge improves it. A
    line of sight for every relaxed neighbour (the plain walk), in the kernel's neighbour order.
    Returns ``(cells, length in cells, expansions)``."""
    occ = grid.occupied
    h, w = occ.shape
    flat, mode = occ.ravel().view(np.uint8), S.LOS_MODES[los_mode]
    q = 16.0

    def hdist(n):
        return math.sqrt((n[0] - goal[0]) ** 2 + (n[1] - goal[1]) ** 2)

    g, parent, closed, buckets = {start: 0.0}, {start: start}, set(), {}
    curb = int(hdist(start) * q)
    buckets.setdefault(curb, []).append(start)
    size, expansions, gbest, gstop = 1, 0, math.inf, math.inf
    while size:
        if not buckets.get(curb):
            curb += 1
            continue
        if curb >= gstop:
            break
        cur = buckets[curb].pop()
        size -= 1
        if cur in closed or g[cur] + hdist(cur) >= gbest - 1e-9:
            continue
        expansions += 1
        if cur == goal:
            gbest, gstop = g[cur], g[cur] * q
            continue
        closed.add(cur)
        (r, c), pp = cur, parent[cur]
        for (dr, dc), mc in _moves(occ, r, c):
            nb = (r + dr, c + dc)
            if nb in closed and g[cur] + mc + 1e-9 >= g[nb]:
                continue
            ng, par = _theta_parent(flat, w, mode, g, pp, cur, nb, mc)
            if nb in g and ng + 1e-9 >= g[nb]:
                continue
            f = ng + hdist(nb)
            if f >= gbest - 1e-9:
                continue
            g[nb], parent[nb] = ng, par
            closed.discard(nb)
            buckets.setdefault(max(int(f * q), curb), []).append(nb)
            size += 1
    if gbest == math.inf:
        return np.empty((0, 2), np.int64), math.inf, expansions
    chain = [goal]
    while chain[-1] != start:
        chain.append(parent[chain[-1]])
    return np.array(chain[::-1]), gbest, expansions


def _theta_problems(seed, trials=24):
    """Random small grids (rectangles plus 0 / 5 / 20 % scattered cells) and two start/goal pairs each."""
    rng = np.random.default_rng(seed)
    for trial in range(trials):
        h, w = (int(v) for v in rng.integers(8, 30, size=2))
        occ = np.zeros((h, w), bool)
        for _ in range(int(rng.integers(0, 8))):
            r, c = rng.integers(0, h), rng.integers(0, w)
            occ[r:r + rng.integers(1, 10), c:c + rng.integers(1, 10)] = True
        occ |= rng.random((h, w)) < [0.0, 0.05, 0.2][trial % 3]
        free = np.argwhere(~occ)
        if len(free) < 2:
            continue
        grid = OccupancyGrid.from_array(occ)
        for _ in range(2):
            s, t = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2, replace=False))
            yield trial, grid, s, t


@pytest.mark.parametrize("los_mode", ["corner_safe", "bresenham"])
@pytest.mark.parametrize("open_list", ["heap", "buckets"])
def test_theta_star_equals_its_transcription(los_mode, open_list):
    """The compiled Theta* (line of sight skipped where neither path could improve the neighbour, the
    clearance-map jumps, the bitset runs) returns exactly the transcription's path, length and expansion
    count: basic Theta* for the heap, the bucket search above for the default open list."""
    ref = reference_theta_star if open_list == "heap" else reference_theta_star_buckets
    found = 0
    for trial, grid, s, t in _theta_problems(5):
        cells, length, expansions = ref(grid, s, t, los_mode)
        res = theta_star(grid, s, t, los_mode=los_mode, open_list=open_list)
        assert res.found == (len(cells) > 0) and res.expansions == expansions, (trial, s, t)
        assert np.array_equal(res.cells, cells.reshape(-1, 2)) and res.length == length
        found += res.found
    assert found > 30


@pytest.mark.parametrize("open_list", ["heap", "buckets"])
def test_theta_star_length_is_its_polylines(open_list):
    """The reported length is the returned waypoints' polyline length (for the bucket search also where a
    reopened node left a descendant's g above its chain's length)."""
    found = 0
    for trial, grid, s, t in _theta_problems(9, trials=60):
        res = theta_star(grid, s, t, open_list=open_list)
        if res.found:
            poly = float(np.hypot(*np.diff(res.points, axis=0).T).sum()) if len(res.points) > 1 else 0.0
            assert res.length == pytest.approx(poly, rel=1e-12, abs=1e-12), (trial, s, t)
            found += 1
    assert found > 80


def test_theta_star_open_list_choice():
    grid = grid_from(["....", ".#..", "...."])
    default, buckets = theta_star(grid, (0, 0), (2, 3)), theta_star(grid, (0, 0), (2, 3), open_list="buckets")
    assert default.length == buckets.length and default.expansions == buckets.expansions
    assert theta_star(grid, (0, 0), (2, 3), weight=2.0).found  # weight > 1: the heap
    with pytest.raises(ValueError, match=r"open_list='buckets' needs weight <= 1 \(a consistent heuristic\)"):
        theta_star(grid, (0, 0), (2, 3), weight=2.0, open_list="buckets")
    with pytest.raises(ValueError, match=r"open_list must be 'buckets', 'heap' or None, got 'fifo'"):
        theta_star(grid, (0, 0), (2, 3), open_list="fifo")
