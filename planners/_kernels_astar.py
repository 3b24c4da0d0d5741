"""A* and weighted A* (paper Section 2.1) and the geodesic Dijkstra, compiled (private).

See :mod:`._kernels_heap` for the shared conventions (state layout, order keys) and the note on
numba's cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels_heap import (
    G_EPS,
    HEUR_EUCLID,
    HIGH,
    LOW,
    SQRT2,
    STATUS_FOUND,
    STATUS_HEAP_FULL,
    STATUS_NOT_FOUND,
    bucket_push,
    bucket_take,
    heap_pop,
    heap_push,
)


# ---------------------------------------------------------------------- A*
@njit(inline="always")
def heuristic(nr, nc, gr, gc, hmode, weight):
    """Paper Eq. 2: h = D * Euclid (D = weight); or weight * octile distance."""
    dr = abs(nr - gr)
    dc = abs(nc - gc)
    if hmode == HEUR_EUCLID:
        return weight * math.sqrt(dr * dr + dc * dc)
    if dr > dc:
        return weight * (dr + (SQRT2 - 1.0) * dc)
    return weight * (dc + (SQRT2 - 1.0) * dr)


@njit(inline="always")
def relax(nb, nr, nc, ng, cur, g, sp, opk, clk, gr, gc, hmode, weight, fscale, tb, tmask, tscale,
          hk, hn, size):
    st = sp[nb] & HIGH
    if st == clk:
        return size
    if st == opk and ng + G_EPS >= g[nb]:
        return size
    g[nb] = ng
    sp[nb] = opk | cur
    f = ng + heuristic(nr, nc, gr, gc, hmode, weight)  # Eq. 1: f = g + h
    t = np.int64(ng * tscale)
    if t > tmask:
        t = tmask
    key = (np.int64(f * fscale + 0.5) << tb) | (tmask - t)
    return heap_push(hk, hn, size, key, nb)


@njit(cache=True)
def extract_path(sp, start, goal, W, ox, oy, res):
    """Follow the parent links from ``goal`` back to ``start``: cells and world points."""
    n = 1
    v = goal
    while v != start:
        v = sp[v] & LOW
        n += 1
    cells = np.empty((n, 2), np.int64)
    pts = np.empty((n, 2), np.float64)
    v = goal
    for i in range(n - 1, -1, -1):
        r = v // W
        c = v - r * W
        cells[i, 0] = r
        cells[i, 1] = c
        pts[i, 0] = ox + (c + 0.5) * res
        pts[i, 1] = oy + (r + 0.5) * res
        v = sp[v] & LOW
    return cells, pts


@njit(inline="always")
def _key(gv, f, fscale, tb, tmask, tscale):
    """The int64 order key of a node with cost-to-come ``gv`` and ``f = gv + h`` (see the module notes)."""
    t = np.int64(gv * tscale)
    if t > tmask:
        t = tmask
    return (np.int64(f * fscale + 0.5) << tb) | (tmask - t)


@njit(inline="always")
def _relax_bucket(nb, nr, nc, ng, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode, weight, qs, curb, gbest,
                  heads, bn, bx, size, free, top):
    """:func:`relax` for the bucket queue: a closed node reached with a smaller ``g`` is reopened, and
    a node whose ``f`` cannot beat the best goal cost found so far is not queued. Reached with an equal
    ``g`` (within ``G_EPS``), it takes ``cur`` as its parent if ``cur``'s key ``kcur`` is smaller than
    its parent's (``kk``, the keys nodes were expanded with): the parent is then the optimal one that
    exact key order would have expanded first, so the path does not depend on the order inside a
    bucket."""
    st = sp[nb] & HIGH
    if st == opk or st == clk:
        gn = g[nb]
        if ng + G_EPS >= gn:
            if ng - G_EPS <= gn and kcur < kk[sp[nb] & LOW]:
                sp[nb] = st | cur
            return size, free, top
    f = ng + heuristic(nr, nc, gr, gc, hmode, weight)  # Eq. 1: f = g + h
    if f >= gbest - G_EPS:
        return size, free, top
    g[nb] = ng
    sp[nb] = opk | cur
    b = np.int64(f * qs)
    if b < curb:  # only float noise: f never falls below the bucket being expanded
        b = curb
    free, top = bucket_push(heads, bn, bx, free, top, b, nb)
    return size + 1, free, top


@njit(inline="always")
def _relax_any(bucketed, nb, nr, nc, ng, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode, weight, qs, curb,
               gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top):
    """One edge of an A* expansion into whichever open list ``bucketed`` (a compile-time constant) picks."""
    if bucketed:
        return _relax_bucket(nb, nr, nc, ng, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode, weight, qs, curb,
                             gbest, heads, hn, bx, size, free, top)
    return (relax(nb, nr, nc, ng, cur, g, sp, opk, clk, gr, gc, hmode, weight, fscale, tb, tmask, tscale,
                  hk, hn, size), free, top)


@njit(inline="always")
def _astar_search(bucketed, occ, H, W, start, goal, hmode, weight, corner_cut, g, sp, kk, gen, hk, hn, bx,
                  heads, qs, fscale, tb, tscale):
    """8-connected A* (paper Section 2.1).

    Two open lists; :func:`astar_kernel` and :func:`wastar_kernel` compile this body with ``bucketed``
    a constant, so neither pays for the other's branches:

    * ``bucketed`` (weight <= 1, the exact case): a bucket queue. ``f`` is cut into buckets of
      ``1 / qs`` cells; the lowest non-empty bucket is expanded, last in first out (the newest, usually
      deepest, node first). With a consistent heuristic ``f`` never decreases along an edge and rises
      by at most ``2 * sqrt(2)``, so a circular window of ``len(heads)`` buckets holds every queued
      entry, and a push and a pop cost O(1) instead of a heap's O(log n). Inside a bucket the order is
      not exact, so a node can be expanded before its best ``g`` is known; it is then reopened when
      that ``g`` arrives. The search stops once the lowest bucket starts at or above the best goal
      cost found, and nothing with ``f`` at or above that cost is queued or expanded: the result is
      an optimal path, and the expanded set is the nodes with ``f < C*`` (which every A* with this
      heuristic must expand) plus the few of the goal's bucket and the rare reopenings. Which of
      several equally short paths is returned does not depend on the order inside a bucket: a node
      reached again with an equal ``g`` takes the parent with the smaller expansion key (``kk``
      holds the key each node was expanded with), i.e. the one an exact-order heap A* would have
      expanded first -- the same paths as the heap kernel this replaced, except where keys tie
      exactly (common with the octile heuristic, rare with the paper's Euclidean one).
    * not ``bucketed`` (weight > 1, bounded-suboptimal): the binary heap with the int64 keys described
      above; a closed node stays closed and the first goal popped is returned.

    ``hn`` holds the heap's nodes or the bucket entries' nodes, ``bx`` the entries' links; either
    pool holds ``min(len(hn), len(bx))`` entries, and when full the kernel returns status ``-1``.

    Returns ``(status, length_cells, expansions)``; on success the caller reads the path out of the
    parent links with :func:`extract_path`. Compiled without numba's reference-counting runtime
    (``_nrt=False``: it allocates nothing): with it, the inlined helpers that take arrays paid an
    atomic incref/decref pair per call.

    Long on purpose: this is the hot loop of every grid search, and the eight neighbour relaxations
    are written out so that each compiles to straight-line code with the open-list state (``size``,
    ``free``, ``top``) kept in the loop; splitting the loop into called functions would add a call
    and the passing of some twenty arguments per expansion or per edge."""
    opk = np.int64(2 * gen) << 32
    clk = np.int64(2 * gen + 1) << 32
    tmask = (np.int64(1) << tb) - 1
    inv_w = 1.0 / W
    cap = min(hn.shape[0], bx.shape[0])
    nbk = heads.shape[0]
    bmask = np.int64(nbk - 1)
    gr = goal // W
    gc = goal - gr * W
    g[start] = 0.0
    sp[start] = opk | start
    free = np.int64(-1)
    top = np.int64(0)
    curb = np.int64(0)
    gbest = np.inf  # best goal cost found (bucket queue)
    gstop = np.inf  # ... times qs: stop when the lowest bucket index reaches it
    if bucketed:
        for i in range(nbk):
            heads[i] = -1
        sr = start // W
        curb = np.int64(heuristic(sr, start - sr * W, gr, gc, hmode, weight) * qs)
        free, top = bucket_push(heads, hn, bx, free, top, curb, start)
    else:
        hk[0] = 0
        hn[0] = start
    size = 1
    expansions = 0
    status = STATUS_NOT_FOUND
    while size > 0:
        if bucketed:
            s = curb & bmask
            e = heads[s]
            if e < 0:
                curb += 1
                continue
            if curb >= gstop:
                break  # every queued f is >= the best goal cost: it is optimal
            cur, free = bucket_take(heads, hn, bx, free, s, e)
            size -= 1
        else:
            cur = np.int64(hn[0])
            size = heap_pop(hk, hn, size)
        v = sp[cur]
        if (v & HIGH) == clk:
            continue  # a stale duplicate (lazy deletion)
        gcur = g[cur]
        r = np.int64((cur + 0.5) * inv_w)  # exact: cur = r*W + c with 0 <= c < W
        c = cur - r * W
        kcur = np.int64(0)
        if bucketed:
            fcur = gcur + heuristic(r, c, gr, gc, hmode, weight)
            if fcur >= gbest - G_EPS:
                continue  # queued before a goal cost this good was found: cannot improve it
            kcur = _key(gcur, fcur, fscale, tb, tmask, tscale)
            kk[cur] = kcur
        sp[cur] = (v & LOW) | clk
        expansions += 1
        if cur == goal:
            status = STATUS_FOUND
            if not bucketed:
                break
            gbest = gcur
            gstop = gcur * qs
            continue
        if size + 8 > cap:
            status = STATUS_HEAP_FULL
            break
        up = r + 1 < H and occ[cur + W] == 0
        dn = r > 0 and occ[cur - W] == 0
        rt = c + 1 < W and occ[cur + 1] == 0
        lt = c > 0 and occ[cur - 1] == 0
        gs = gcur + 1.0
        gd = gcur + SQRT2
        if up:
            size, free, top = _relax_any(
                bucketed, cur + W, r + 1, c, gs, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode,
                weight, qs, curb, gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top)
        if dn:
            size, free, top = _relax_any(
                bucketed, cur - W, r - 1, c, gs, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode,
                weight, qs, curb, gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top)
        if rt:
            size, free, top = _relax_any(
                bucketed, cur + 1, r, c + 1, gs, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode,
                weight, qs, curb, gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top)
        if lt:
            size, free, top = _relax_any(
                bucketed, cur - 1, r, c - 1, gs, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode,
                weight, qs, curb, gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top)
        if corner_cut:
            # any diagonal move into a free cell
            ne = r + 1 < H and c + 1 < W and occ[cur + W + 1] == 0
            nw = r + 1 < H and c > 0 and occ[cur + W - 1] == 0
            se = r > 0 and c + 1 < W and occ[cur - W + 1] == 0
            sw = r > 0 and c > 0 and occ[cur - W - 1] == 0
        else:
            # Moving AI rule: a diagonal needs both orthogonal neighbours it passes free
            ne = up and rt and occ[cur + W + 1] == 0
            nw = up and lt and occ[cur + W - 1] == 0
            se = dn and rt and occ[cur - W + 1] == 0
            sw = dn and lt and occ[cur - W - 1] == 0
        if ne:
            size, free, top = _relax_any(
                bucketed, cur + W + 1, r + 1, c + 1, gd, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode,
                weight, qs, curb, gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top)
        if nw:
            size, free, top = _relax_any(
                bucketed, cur + W - 1, r + 1, c - 1, gd, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode,
                weight, qs, curb, gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top)
        if se:
            size, free, top = _relax_any(
                bucketed, cur - W + 1, r - 1, c + 1, gd, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode,
                weight, qs, curb, gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top)
        if sw:
            size, free, top = _relax_any(
                bucketed, cur - W - 1, r - 1, c - 1, gd, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode,
                weight, qs, curb, gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top)
    if status == STATUS_FOUND:
        return status, g[goal], expansions
    return status, np.inf, expansions


@njit(cache=True, _nrt=False)
def astar_kernel(occ, H, W, start, goal, hmode, weight, corner_cut, g, sp, kk, gen, hk, hn, bx, heads, qs,
                 fscale, tb, tscale):
    """A* with the bucket open list (weight <= 1): :func:`_astar_search`."""
    return _astar_search(True, occ, H, W, start, goal, hmode, weight, corner_cut, g, sp, kk, gen, hk, hn, bx,
                         heads, qs, fscale, tb, tscale)


@njit(cache=True, _nrt=False)
def wastar_kernel(occ, H, W, start, goal, hmode, weight, corner_cut, g, sp, kk, gen, hk, hn, bx, heads, qs,
                  fscale, tb, tscale):
    """Weighted A* (weight > 1) on the binary heap: :func:`_astar_search`."""
    return _astar_search(False, occ, H, W, start, goal, hmode, weight, corner_cut, g, sp, kk, gen, hk, hn,
                         bx, heads, qs, fscale, tb, tscale)



@njit(inline="always")
def _grown(hk, hn, size, cap):
    """The heap arrays copied into new ones of capacity ``cap``."""
    nk = np.empty(cap, np.float64)
    nn = np.empty(cap, np.int32)
    nk[:size] = hk[:size]
    nn[:size] = hn[:size]
    return nk, nn


@njit(inline="always")
def _diagonals(H, W, r, c, up, dn, rt, lt, corner_cut):
    """Which diagonal moves from (r, c) may be tried (the target cell is tested by the caller): any
    inside the grid with corner cutting, else only those whose two orthogonal neighbours are free."""
    if corner_cut:
        return r + 1 < H and c + 1 < W, r + 1 < H and c > 0, r > 0 and c + 1 < W, r > 0 and c > 0
    return up and rt, up and lt, dn and rt, dn and lt


# -------------------------------------------------------- geodesic Dijkstra
@njit(cache=True)
def dijkstra_kernel(occ, H, W, goal, corner_cut):
    """Dijkstra from ``goal`` over the 8-connected grid; distances in cells (inf unreachable).

    Exact float keys (no rounding): every output is the float sum along a shortest path."""
    n = H * W
    dist = np.full(n, np.inf)
    done = np.zeros(n, np.uint8)
    cap = 1024
    hk = np.empty(cap, np.float64)
    hn = np.empty(cap, np.int32)
    dist[goal] = 0.0
    size = heap_push(hk, hn, 0, 0.0, goal)
    while size > 0:
        cur = np.int64(hn[0])
        size = heap_pop(hk, hn, size)
        if done[cur]:
            continue
        done[cur] = 1
        if size + 8 > cap:
            cap *= 2
            hk, hn = _grown(hk, hn, size, cap)
        d = dist[cur]
        r = cur // W
        c = cur - r * W
        up = r + 1 < H and occ[cur + W] == 0
        dn = r > 0 and occ[cur - W] == 0
        rt = c + 1 < W and occ[cur + 1] == 0
        lt = c > 0 and occ[cur - 1] == 0
        ne, nw, se, sw = _diagonals(H, W, r, c, up, dn, rt, lt, corner_cut)
        for k in range(8):
            if k == 0:
                ok, nb, mc = up, cur + W, 1.0
            elif k == 1:
                ok, nb, mc = dn, cur - W, 1.0
            elif k == 2:
                ok, nb, mc = rt, cur + 1, 1.0
            elif k == 3:
                ok, nb, mc = lt, cur - 1, 1.0
            elif k == 4:
                ok, nb, mc = ne, cur + W + 1, SQRT2
            elif k == 5:
                ok, nb, mc = nw, cur + W - 1, SQRT2
            elif k == 6:
                ok, nb, mc = se, cur - W + 1, SQRT2
            else:
                ok, nb, mc = sw, cur - W - 1, SQRT2
            if not ok or occ[nb] != 0 or done[nb]:
                continue
            nd = d + mc
            if nd < dist[nb]:
                dist[nb] = nd
                size = heap_push(hk, hn, size, nd, nb)
    return dist

