"""Jump point search (Harabor & Grastien, without corner cutting), compiled (private).

See :mod:`._kernels_heap` for the shared conventions and the note on numba's cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels_astar import relax
from ._kernels_heap import HIGH, LOW, SQRT2, STATUS_FOUND, STATUS_HEAP_FULL, STATUS_NOT_FOUND, heap_pop

# ------------------------------------------------------ jump point search
ONE = np.uint64(1)
ALL = np.uint64(0xFFFFFFFFFFFFFFFF)
U63 = np.uint64(63)
U6 = np.uint64(6)


@njit(cache=True)
def build_bitsets(occ, H, W):
    """Blocked-cell bitsets for jump point search: ``rb[r + 1]`` holds row r (bit c = cell
    (r, c) blocked), ``cb[c + 1]`` column c (bit r); lines -1 and H (W) and every bit past
    the end of a line are blocked, so scans stop at the border."""
    nwr = W // 64 + 1
    nwc = H // 64 + 1
    rb = np.zeros((H + 2, nwr), np.uint64)
    cb = np.zeros((W + 2, nwc), np.uint64)
    rb[0, :] = ALL
    rb[H + 1, :] = ALL
    cb[0, :] = ALL
    cb[W + 1, :] = ALL
    for r in range(H):
        base = r * W
        for c in range(W):
            if occ[base + c]:
                rb[r + 1, c >> 6] |= ONE << np.uint64(c & 63)
                cb[c + 1, r >> 6] |= ONE << np.uint64(r & 63)
    for r in range(1, H + 1):
        for x in range(W, nwr * 64):
            rb[r, x >> 6] |= ONE << np.uint64(x & 63)
    for c in range(1, W + 1):
        for x in range(H, nwc * 64):
            cb[c, x >> 6] |= ONE << np.uint64(x & 63)
    return rb, cb


@njit(inline="always")
def _lowest_bit(v):
    return np.int64(math.log2(float(v & (~v + ONE))))  # a power of two converts exactly


@njit(inline="always")
def _highest_bit(v):
    v |= v >> np.uint64(1)
    v |= v >> np.uint64(2)
    v |= v >> np.uint64(4)
    v |= v >> np.uint64(8)
    v |= v >> np.uint64(16)
    v |= v >> np.uint64(32)
    return np.int64(math.log2(float(v ^ (v >> np.uint64(1)))))


@njit(inline="always")
def _scan_forward(bb, li, pos, goalpos):
    """Steps from ``pos`` towards higher positions on line ``li`` of the bitsets ``bb`` to the
    next jump point (0 if a blocked cell comes first).

    Position x (> pos) stops the scan when it is blocked, or when it is "forced": a side
    line is free at x but blocked at x - 1 (without corner cutting that side cell cannot be
    reached diagonally from x - 1). 64 cells per step."""
    x0 = pos + 1
    w = x0 >> 6
    first = True
    while True:
        b0 = bb[li, w]
        bu = bb[li + 1, w]
        bd = bb[li - 1, w]
        pu = bu << ONE
        pd = bd << ONE
        if w > 0:
            pu |= bb[li + 1, w - 1] >> U63
            pd |= bb[li - 1, w - 1] >> U63
        stop = b0 | (~bu & pu) | (~bd & pd)
        if first:
            stop &= ALL << np.uint64(x0 & 63)
            first = False
        if stop != 0:
            xb = _lowest_bit(stop)
            x = w * 64 + xb
            if goalpos > pos and goalpos <= x:
                return goalpos - pos
            if (b0 >> np.uint64(xb)) & ONE:
                return 0
            return x - pos
        w += 1


@njit(inline="always")
def _scan_backward(bb, li, pos, goalpos):
    """As :func:`_scan_forward`, towards lower positions (forced: side free at x, blocked at x + 1)."""
    if pos == 0:
        return 0
    x0 = pos - 1
    w = x0 >> 6
    nw = bb.shape[1]
    first = True
    while w >= 0:
        b0 = bb[li, w]
        bu = bb[li + 1, w]
        bd = bb[li - 1, w]
        pu = bu >> ONE
        pd = bd >> ONE
        if w + 1 < nw:
            pu |= bb[li + 1, w + 1] << U63
            pd |= bb[li - 1, w + 1] << U63
        stop = b0 | (~bu & pu) | (~bd & pd)
        if first:
            sh = np.uint64(63 - (x0 & 63))
            stop &= ALL >> sh
            first = False
        if stop != 0:
            xb = _highest_bit(stop)
            x = w * 64 + xb
            if 0 <= goalpos < pos and goalpos >= x:
                return pos - goalpos
            if (b0 >> np.uint64(xb)) & ONE:
                return 0
            return pos - x
        w -= 1
    if 0 <= goalpos < pos:
        return pos - goalpos
    return 0  # position -1 is the border


@njit(inline="always")
def _jump_straight(rb, cb, r, c, dr, dc, gr, gc):
    """Steps from (r, c) along the straight direction (dr, dc) to the next jump point, 0 if none."""
    if dr == 0:
        goalpos = gc if gr == r else -1
        if dc > 0:
            return _scan_forward(rb, r + 1, c, goalpos)
        return _scan_backward(rb, r + 1, c, goalpos)
    goalpos = gr if gc == c else -1
    if dr > 0:
        return _scan_forward(cb, c + 1, r, goalpos)
    return _scan_backward(cb, c + 1, r, goalpos)


@njit(inline="always")
def _free(occ, H, W, r, c):
    return 0 <= r < H and 0 <= c < W and occ[r * W + c] == 0


@njit(inline="always")
def _jump_diag(occ, rb, cb, H, W, r, c, dr, dc, gr, gc):
    """Steps along the diagonal (dr, dc) to the next jump point, 0 if none. Without corner
    cutting a diagonal move has no forced neighbours: a cell is a jump point when one of the
    two straight scans from it finds one (or it is the goal)."""
    k = 0
    while True:
        if not (_free(occ, H, W, r + dr, c) and _free(occ, H, W, r, c + dc)
                and _free(occ, H, W, r + dr, c + dc)):
            return 0
        r += dr
        c += dc
        k += 1
        if r == gr and c == gc:
            return k
        if _jump_straight(rb, cb, r, c, dr, 0, gr, gc) > 0:
            return k
        if _jump_straight(rb, cb, r, c, 0, dc, gr, gc) > 0:
            return k


@njit(cache=True)
def extract_jump_path(sp, start, goal, W, ox, oy, res):
    """Parent links between jump points are straight or diagonal runs: fill in every cell."""
    n = 1
    v = goal
    while v != start:
        p = sp[v] & LOW
        vr = v // W
        pr = p // W
        n += max(abs(vr - pr), abs((v - vr * W) - (p - pr * W)))
        v = p
    cells = np.empty((n, 2), np.int64)
    pts = np.empty((n, 2), np.float64)
    i = n - 1
    v = goal
    r = v // W
    c = v - r * W
    cells[i, 0] = r
    cells[i, 1] = c
    while v != start:
        p = sp[v] & LOW
        pr = p // W
        pc = p - pr * W
        sr = (pr > r) - (pr < r)
        sc = (pc > c) - (pc < c)
        while r != pr or c != pc:
            r += sr
            c += sc
            i -= 1
            cells[i, 0] = r
            cells[i, 1] = c
        v = p
    for i in range(n):
        pts[i, 0] = ox + (cells[i, 1] + 0.5) * res
        pts[i, 1] = oy + (cells[i, 0] + 0.5) * res
    return cells, pts


@njit(inline="always")
def _relax_jump(r, c, sr, sc, k, cur, gcur, g, sp, opk, clk, W, gr, gc, hmode, weight, fscale, tb, tmask,
                tscale, hk, hn, size):
    nr = r + k * sr
    nc = c + k * sc
    nb = nr * W + nc
    ng = gcur + (k * SQRT2 if sr != 0 and sc != 0 else float(k))
    return relax(nb, nr, nc, ng, cur, g, sp, opk, clk, gr, gc, hmode, weight, fscale, tb, tmask, tscale,
                 hk, hn, size)


@njit(inline="always")
def _directions(occ, H, W, r, c, dr, dc, dirs):
    """The directions to scan from (r, c), reached moving (dr, dc) (0, 0 at the start), into
    ``dirs``; returns how many. Straight moves add the forced sides and their forward diagonals."""
    nd = 0
    if dr == 0 and dc == 0:  # the start: every direction
        for a in range(-1, 2):
            for b in range(-1, 2):
                if a != 0 or b != 0:
                    dirs[nd, 0] = a
                    dirs[nd, 1] = b
                    nd += 1
    elif dr != 0 and dc != 0:  # diagonal: its two straight components and itself
        dirs[0, 0] = dr
        dirs[0, 1] = 0
        dirs[1, 0] = 0
        dirs[1, 1] = dc
        dirs[2, 0] = dr
        dirs[2, 1] = dc
        nd = 3
    elif dr == 0:  # horizontal: ahead, plus forced sides (and their forward diagonals)
        dirs[0, 0] = 0
        dirs[0, 1] = dc
        nd = 1
        for s in (1, -1):
            if _free(occ, H, W, r + s, c) and not _free(occ, H, W, r + s, c - dc):
                dirs[nd, 0] = s
                dirs[nd, 1] = 0
                dirs[nd + 1, 0] = s
                dirs[nd + 1, 1] = dc
                nd += 2
    else:  # vertical
        dirs[0, 0] = dr
        dirs[0, 1] = 0
        nd = 1
        for s in (1, -1):
            if _free(occ, H, W, r, c + s) and not _free(occ, H, W, r - dr, c + s):
                dirs[nd, 0] = 0
                dirs[nd, 1] = s
                dirs[nd + 1, 0] = dr
                dirs[nd + 1, 1] = s
                nd += 2
    return nd


@njit(cache=True, _nrt=False)
def jps_kernel(occ, rb, cb, H, W, start, goal, hmode, weight, g, sp, gen, hk, hn, fscale, tb, tscale, dirs):
    """A* over jump points (Harabor & Grastien's JPS, the variant without corner cutting).

    The same optimal lengths as :func:`astar_kernel` on the same graph; only jump points
    enter the open list. Straight scans run 64 cells at a time on the bitsets of
    :func:`build_bitsets` (``rb`` rows, ``cb`` columns). ``dirs`` is an (8, 2) int64 scratch
    array. Same return layout (no runtime, as :func:`astar_kernel`); the path between jump
    points is filled in by :func:`extract_jump_path`."""
    opk = np.int64(2 * gen) << 32
    clk = np.int64(2 * gen + 1) << 32
    tmask = (np.int64(1) << tb) - 1
    cap = hk.shape[0]
    gr = goal // W
    gc = goal - gr * W
    g[start] = 0.0
    sp[start] = opk | start
    hk[0] = 0
    hn[0] = start
    size = 1
    expansions = 0
    status = STATUS_NOT_FOUND
    while size > 0:
        cur = np.int64(hn[0])
        size = heap_pop(hk, hn, size)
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
        gcur = g[cur]
        r = cur // W
        c = cur - r * W
        par = v & LOW
        pr = par // W
        pc = par - pr * W
        dr = (r > pr) - (r < pr)
        dc = (c > pc) - (c < pc)
        nd = _directions(occ, H, W, r, c, dr, dc, dirs)
        for i in range(nd):
            sr = dirs[i, 0]
            sc = dirs[i, 1]
            if sr != 0 and sc != 0:
                k = _jump_diag(occ, rb, cb, H, W, r, c, sr, sc, gr, gc)
            else:
                k = _jump_straight(rb, cb, r, c, sr, sc, gr, gc)
            if k > 0:
                size = _relax_jump(r, c, sr, sc, k, cur, gcur, g, sp, opk, clk, W, gr, gc, hmode, weight,
                                   fscale, tb, tmask, tscale, hk, hn, size)
    if status == STATUS_FOUND:
        return status, g[goal], expansions
    return status, np.inf, expansions

