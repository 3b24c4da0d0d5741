"""Theta* (Nash et al. 2007), compiled (private).

See :mod:`._kernels_heap` for the shared conventions (state layout, the int64 order keys) and the note
on numba's cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels_heap import (
    BUCKET_QUANTUM,
    G_EPS,
    HIGH,
    LOS_BRESENHAM,
    LOW,
    SQRT2,
    STATUS_FOUND,
    STATUS_HEAP_FULL,
    STATUS_NOT_FOUND,
    bucket_push,
    bucket_take,
)
from ._kernels_los import los_bresenham, los_corner_safe_bits, los_corner_safe_clear

BITS_MAX_LINES = 20  # corner-safe LOS: the bitset walk only while the minor axis crosses <= this many lines


# ------------------------------------------------------------------ Theta*
@njit(inline="always")
def _push(hf, hn, g, size, f, gv, node):
    """Insert ``node`` with ``f`` into the min-heap ``hf``/``hn``: smaller ``f`` first, then the larger
    ``g`` -- read from ``g[node]`` (``gv`` for the new entry) rather than stored: only exactly equal
    ``f`` compare it, and an entry whose node has since got a smaller ``g`` is stale (its ``f`` is
    larger than the fresh entry's, so it is popped after its node is closed, and skipped)."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        pf = hf[p]
        if pf < f or (pf == f and g[hn[p]] >= gv):
            break
        hf[i] = pf
        hn[i] = hn[p]
        i = p
    hf[i] = f
    hn[i] = node
    return size + 1


@njit(inline="always")
def _pop(hf, hn, g, size):
    """Remove the root of :func:`_push`'s heap (read ``hn[0]`` first). Returns the new size."""
    size -= 1
    if size <= 0:
        return 0
    f = hf[size]
    node = hn[size]
    gl = g[node]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        r = c + 1
        if r < size and (hf[r] < hf[c] or (hf[r] == hf[c] and g[hn[r]] > g[hn[c]])):
            c = r
        cf = hf[c]
        if f < cf or (f == cf and gl >= g[hn[c]]):
            break
        hf[i] = cf
        hn[i] = hn[c]
        i = c
    hf[i] = f
    hn[i] = node
    return size


@njit(inline="always")
def _sees(occ, clr, rb, cb, W, r0, c0, r1, c1, los_mode):
    """The line of sight ``los_mode``; corner-safe (the same answer either way, only the cost differs):
    the clearance walk (it jumps through free squares) from a cell more than 3 cells from every obstacle
    or for a segment crossing more than :data:`BITS_MAX_LINES` rows and columns each, else the
    row/column runs on the bitsets (one masked test per line crossed, best for short or near-axis
    segments). Theta*'s parents sit at obstacle corners, so the start cell alone chose the bitsets for
    most long segments, whose clearance walk is several times cheaper (measured: 1.8x less LOS time
    on the 2000^2 random rectangles, 1.4x on AcrosstheCape, equal on the mazes)."""
    if los_mode == LOS_BRESENHAM:
        return los_bresenham(occ, W, r0, c0, r1, c1)
    if clr[r0 * W + c0] > 3 or min(abs(r1 - r0), abs(c1 - c0)) > BITS_MAX_LINES:
        return los_corner_safe_clear(clr, W, r0, c0, r1, c1)
    return los_corner_safe_bits(rb, cb, r0, c0, r1, c1)


@njit(inline="always")
def _queue(bucketed, hf, hn, bx, heads, g, size, free, top, f, gv, node, curb):
    """Queue ``node`` with ``f`` (cost-to-come ``gv``) in the open list ``bucketed`` picks (a
    compile-time constant): the bucket queue of :func:`._kernels_heap.bucket_push` (bucket
    ``f * BUCKET_QUANTUM``, never below the bucket being expanded) or :func:`_push`'s heap. Returns
    ``(size, free, top)``."""
    if bucketed:
        b = np.int64(f * BUCKET_QUANTUM)
        if b < curb:  # any-angle f may fall a little below the expanded bucket: it goes next
            b = curb
        free, top = bucket_push(heads, hn, bx, free, top, b, node)
        return size + 1, free, top
    return _push(hf, hn, g, size, f, gv, node), free, top


@njit(inline="always")
def _relax_theta(bucketed, nb, nr, nc, cur, mc, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp, opk, gr,
                 gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top):
    """Relax the edge ``cur -> nb`` (Theta*'s two paths: the grid edge, or straight from ``cur``'s
    parent ``pp`` when it sees ``nb``). Returns ``(size, free, top)``. (At most 30 arguments: CPython
    passes a call with more as ``*args``, which numba cannot inline.)"""
    st = sp[nb] & HIGH
    ng1 = g[cur] + mc  # path 1: the grid edge cur -> nb
    if st == opk + (np.int64(1) << 32):  # closed: reopened (buckets) only if the grid edge improves it
        if not bucketed or ng1 + G_EPS >= g[nb]:
            return size, free, top
        st = opk
    dr = nr - pr
    dc = nc - pc
    ng2 = g[pp] + math.sqrt(dr * dr + dc * dc)  # path 2 (any-angle): straight from the parent of cur
    if st == opk and ng1 + G_EPS >= g[nb] and ng2 + G_EPS >= g[nb]:
        return size, free, top  # neither path improves nb, whatever the line of sight says: skip the check
    if pp != cur and _sees(occ, clr, rb, cb, W, pr, pc, nr, nc, los_mode):
        ng = ng2
        par = pp
    else:
        ng = ng1
        par = cur
    if st == opk and ng + G_EPS >= g[nb]:
        return size, free, top
    er = nr - gr
    ec = nc - gc
    f = ng + weight * math.sqrt(er * er + ec * ec)
    if f >= gbest - G_EPS:
        return size, free, top  # cannot lead to a goal cost better than the one found
    g[nb] = ng
    sp[nb] = opk | par
    return _queue(bucketed, hf, hn, bx, heads, g, size, free, top, f, ng, nb, curb)


@njit(inline="always")
def _expand_theta(bucketed, occ, clr, rb, cb, H, W, cur, v, los_mode, g, sp, opk, gr, gc, weight, gbest, curb,
                  hf, hn, bx, heads, size, free, top):
    """Relax the eight neighbours of the closed node ``cur`` (stamp and parent ``v``), no corner cutting.
    Returns ``(size, free, top)``."""
    r = cur // W
    c = cur - r * W
    pp = v & LOW
    pr = pp // W
    pc = pp - pr * W
    up = r + 1 < H and occ[cur + W] == 0
    dn = r > 0 and occ[cur - W] == 0
    rt = c + 1 < W and occ[cur + 1] == 0
    lt = c > 0 and occ[cur - 1] == 0
    if up:
        size, free, top = _relax_theta(
            bucketed, cur + W, r + 1, c, cur, 1.0, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp,
            opk, gr, gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top)
    if dn:
        size, free, top = _relax_theta(
            bucketed, cur - W, r - 1, c, cur, 1.0, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp,
            opk, gr, gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top)
    if rt:
        size, free, top = _relax_theta(
            bucketed, cur + 1, r, c + 1, cur, 1.0, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp,
            opk, gr, gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top)
    if lt:
        size, free, top = _relax_theta(
            bucketed, cur - 1, r, c - 1, cur, 1.0, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp,
            opk, gr, gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top)
    if up and rt and occ[cur + W + 1] == 0:
        size, free, top = _relax_theta(
            bucketed, cur + W + 1, r + 1, c + 1, cur, SQRT2, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp,
            opk, gr, gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top)
    if up and lt and occ[cur + W - 1] == 0:
        size, free, top = _relax_theta(
            bucketed, cur + W - 1, r + 1, c - 1, cur, SQRT2, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp,
            opk, gr, gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top)
    if dn and rt and occ[cur - W + 1] == 0:
        size, free, top = _relax_theta(
            bucketed, cur - W + 1, r - 1, c + 1, cur, SQRT2, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp,
            opk, gr, gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top)
    if dn and lt and occ[cur - W - 1] == 0:
        size, free, top = _relax_theta(
            bucketed, cur - W - 1, r - 1, c - 1, cur, SQRT2, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp,
            opk, gr, gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top)
    return size, free, top


@njit(inline="always")
def _theta_search(bucketed, occ, clr, rb, cb, H, W, start, goal, weight, los_mode, g, sp, gen, hf, hn, bx,
                  heads):
    """Theta* (Nash et al. 2007) on the 8-connected grid without corner cutting, with the line of sight
    ``los_mode`` (corner-safe: ``clr`` the clearance map, ``rb``/``cb`` the bitsets). Same return layout
    as :func:`._kernels_astar.astar_kernel`; the waypoints are the parent chain, read by
    :func:`._kernels_astar.extract_path`. Two open lists, as for A* (:func:`theta_star_kernel` and
    :func:`theta_star_heap_kernel` compile this body with ``bucketed`` a constant):

    * ``bucketed`` (weight <= 1): A*'s bucket queue (``f`` in buckets of ``1 / BUCKET_QUANTUM`` cells,
      the lowest non-empty bucket expanded last in first out; a push and a pop O(1) instead of a heap's
      O(log n)). One expansion raises ``f`` by at most ``2 * sqrt(2)`` (both of Theta*'s paths to a
      neighbour cost at most the grid edge more than ``cur``'s ``g``), so the circular window holds
      every entry; an any-angle ``f`` below the expanded bucket is queued in it. The goal stays
      open when popped: the search goes on until the lowest bucket starts at or above the best goal
      cost found, and nothing with ``f`` at or above that cost is queued or expanded. So, as with
      the heap, every node with ``f`` below the returned cost has been expanded: the length never
      exceeds the optimal 8-connected one (with the corner-safe check), although inside a bucket
      the order (hence which of Theta*'s near-equal parents a node keeps) differs from the heap's.
    * not ``bucketed`` (weight > 1, or asked for): :func:`_push`'s binary heap on full-precision ``f``
      (ties to the larger ``g``); the first goal popped is returned.

    Long on purpose: the loop keeps the open-list state (``size``, ``free``, ``top``) and the bucket
    scan in registers; the expansion is inlined (:func:`_expand_theta`)."""
    opk = np.int64(2 * gen) << 32
    clk = np.int64(2 * gen + 1) << 32
    cap = min(hn.shape[0], bx.shape[0]) if bucketed else min(hf.shape[0], hn.shape[0])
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
    gstop = np.inf  # ... times BUCKET_QUANTUM
    if bucketed:
        for i in range(nbk):
            heads[i] = -1
        sr = start // W
        sc = start - sr * W
        curb = np.int64(weight * math.sqrt((sr - gr) * (sr - gr) + (sc - gc) * (sc - gc)) * BUCKET_QUANTUM)
        free, top = bucket_push(heads, hn, bx, free, top, curb, start)
    else:
        hf[0] = 0.0
        hn[0] = start
    size = 1
    expansions = 0
    while size > 0:
        if bucketed:
            s = curb & bmask
            e = heads[s]
            if e < 0:
                curb += 1
                continue
            if curb >= gstop:
                break  # every queued f is >= the best goal cost
            cur, free = bucket_take(heads, hn, bx, free, s, e)
            size -= 1
        else:
            cur = np.int64(hn[0])
            size = _pop(hf, hn, g, size)
        v = sp[cur]
        if (v & HIGH) == clk:
            continue  # a stale duplicate (lazy deletion)
        if bucketed:
            r = cur // W
            er = r - gr
            ec = cur - r * W - gc
            if g[cur] + weight * math.sqrt(er * er + ec * ec) >= gbest - G_EPS:
                continue  # queued before a goal cost this good was found: cannot improve it
        expansions += 1
        if cur == goal:
            gbest = g[cur]
            if not bucketed:
                break
            gstop = gbest * BUCKET_QUANTUM  # the goal stays open: a better parent may still reach it
            continue
        sp[cur] = (v & LOW) | clk
        if size + 8 > cap:
            return STATUS_HEAP_FULL, np.inf, expansions
        size, free, top = _expand_theta(bucketed, occ, clr, rb, cb, H, W, cur, v, los_mode, g, sp, opk, gr,
                                        gc, weight, gbest, curb, hf, hn, bx, heads, size, free, top)
    if gbest < np.inf:
        return STATUS_FOUND, gbest, expansions
    return STATUS_NOT_FOUND, np.inf, expansions


@njit(cache=True, _nrt=False)
def theta_star_kernel(occ, clr, rb, cb, H, W, start, goal, weight, los_mode, g, sp, gen, hf, hn, bx, heads):
    """Theta* with the bucket open list (weight <= 1): :func:`_theta_search`."""
    return _theta_search(True, occ, clr, rb, cb, H, W, start, goal, weight, los_mode, g, sp, gen, hf, hn, bx,
                         heads)


@njit(cache=True, _nrt=False)
def theta_star_heap_kernel(occ, clr, rb, cb, H, W, start, goal, weight, los_mode, g, sp, gen, hf, hn, bx,
                           heads):
    """Theta* on the binary heap (weight > 1): :func:`_theta_search`."""
    return _theta_search(False, occ, clr, rb, cb, H, W, start, goal, weight, los_mode, g, sp, gen, hf, hn, bx,
                         heads)
