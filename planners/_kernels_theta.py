"""Theta* (Nash et al. 2007), compiled (private).

See :mod:`._kernels_heap` for the shared conventions (state layout, the int64 order keys) and the note
on numba's cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels_heap import (
    G_EPS,
    HIGH,
    LOS_BRESENHAM,
    LOW,
    SQRT2,
    STATUS_FOUND,
    STATUS_HEAP_FULL,
    STATUS_NOT_FOUND,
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
def _relax_theta(nb, nr, nc, cur, gcur, mc, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g, sp, opk, clk, gr,
                 gc, weight, hf, hn, size):
    st = sp[nb] & HIGH
    if st == clk:
        return size
    ng1 = gcur + mc  # path 1: the grid edge cur -> nb
    dr = nr - pr
    dc = nc - pc
    ng2 = g[pp] + math.sqrt(dr * dr + dc * dc)  # path 2 (any-angle): straight from the parent of cur
    if st == opk and ng1 + G_EPS >= g[nb] and ng2 + G_EPS >= g[nb]:
        return size  # neither path improves nb, whatever the line of sight says: skip the check
    if pp != cur and _sees(occ, clr, rb, cb, W, pr, pc, nr, nc, los_mode):
        ng = ng2
        par = pp
    else:
        ng = ng1
        par = cur
    if st == opk and ng + G_EPS >= g[nb]:
        return size
    g[nb] = ng
    sp[nb] = opk | par
    er = nr - gr
    ec = nc - gc
    return _push(hf, hn, g, size, ng + weight * math.sqrt(er * er + ec * ec), ng, nb)


@njit(inline="always")
def _expand_theta(occ, clr, rb, cb, H, W, cur, v, los_mode, g, sp, opk, clk, gr, gc, weight, hf, hn,
                  size):
    """Relax the eight neighbours of the closed node ``cur`` (stamp and parent ``v``), no corner cutting."""
    gcur = g[cur]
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
        size = _relax_theta(cur + W, r + 1, c, cur, gcur, 1.0, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g,
                            sp, opk, clk, gr, gc, weight, hf, hn, size)
    if dn:
        size = _relax_theta(cur - W, r - 1, c, cur, gcur, 1.0, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g,
                            sp, opk, clk, gr, gc, weight, hf, hn, size)
    if rt:
        size = _relax_theta(cur + 1, r, c + 1, cur, gcur, 1.0, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g,
                            sp, opk, clk, gr, gc, weight, hf, hn, size)
    if lt:
        size = _relax_theta(cur - 1, r, c - 1, cur, gcur, 1.0, pp, pr, pc, occ, clr, rb, cb, W, los_mode, g,
                            sp, opk, clk, gr, gc, weight, hf, hn, size)
    if up and rt and occ[cur + W + 1] == 0:
        size = _relax_theta(cur + W + 1, r + 1, c + 1, cur, gcur, SQRT2, pp, pr, pc, occ, clr, rb, cb, W,
                            los_mode, g, sp, opk, clk, gr, gc, weight, hf, hn, size)
    if up and lt and occ[cur + W - 1] == 0:
        size = _relax_theta(cur + W - 1, r + 1, c - 1, cur, gcur, SQRT2, pp, pr, pc, occ, clr, rb, cb, W,
                            los_mode, g, sp, opk, clk, gr, gc, weight, hf, hn, size)
    if dn and rt and occ[cur - W + 1] == 0:
        size = _relax_theta(cur - W + 1, r - 1, c + 1, cur, gcur, SQRT2, pp, pr, pc, occ, clr, rb, cb, W,
                            los_mode, g, sp, opk, clk, gr, gc, weight, hf, hn, size)
    if dn and lt and occ[cur - W - 1] == 0:
        size = _relax_theta(cur - W - 1, r - 1, c - 1, cur, gcur, SQRT2, pp, pr, pc, occ, clr, rb, cb, W,
                            los_mode, g, sp, opk, clk, gr, gc, weight, hf, hn, size)
    return size


@njit(cache=True, _nrt=False)
def theta_star_kernel(occ, clr, rb, cb, H, W, start, goal, weight, los_mode, g, sp, gen, hf, hn):
    """Theta* (Nash et al. 2007) on the 8-connected grid without corner cutting, with the
    line of sight ``los_mode`` (corner-safe: ``clr`` the clearance map, ``rb``/``cb`` the bitsets).
    Same return layout as :func:`astar_kernel` (full-precision ``f`` keys here: Theta* costs are sums
    of arbitrary square roots; ties to the larger ``g``, see :func:`_push`); the waypoints are the
    parent chain, read by :func:`extract_path`."""
    opk = np.int64(2 * gen) << 32
    clk = np.int64(2 * gen + 1) << 32
    cap = min(hf.shape[0], hn.shape[0])
    gr = goal // W
    gc = goal - gr * W
    g[start] = 0.0
    sp[start] = opk | start
    hf[0] = 0.0
    hn[0] = start
    size = 1
    expansions = 0
    status = STATUS_NOT_FOUND
    while size > 0:
        cur = np.int64(hn[0])
        size = _pop(hf, hn, g, size)
        v = sp[cur]
        if (v & HIGH) == clk:
            continue
        sp[cur] = (v & LOW) | clk
        expansions += 1
        if cur == goal:
            status = STATUS_FOUND
            break
        if size + 8 > cap:
            status = STATUS_HEAP_FULL
            break
        size = _expand_theta(occ, clr, rb, cb, H, W, cur, v, los_mode, g, sp, opk, clk, gr, gc, weight, hf,
                             hn, size)
    if status == STATUS_FOUND:
        return status, g[goal], expansions
    return status, np.inf, expansions
