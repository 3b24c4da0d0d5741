"""Compiled kernel behind :func:`astarlab.planners.turns.merge_turns` (private).

Uses the line-of-sight kernels of :mod:`._kernels_los`; numba's on-disk cache (``cache=True``)
watches only this file, so after editing those kernels clear the cache as
:mod:`._kernels_heap`'s docstring says.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels_los import los


@njit(cache=True)
def _turn(r0, c0, r1, c1, r2, c2):
    """Signed direction change at node 1 (radians; 0 when collinear, +-pi on a reversal)."""
    ax = c1 - c0
    ay = r1 - r0
    bx = c2 - c1
    by = r2 - r1
    return math.atan2(ax * by - ay * bx, ax * bx + ay * by)


@njit(cache=True)
def _best_corner(occ, H, W, rows, cols, i, j, radius, los_mode):
    """The free cell ``q`` within ``radius`` (Chebyshev) of the intersection of the lines of the
    run's outer segments ``i -> i+1`` and ``j -> j-1`` that minimises ``|i q| + |q j|`` with line of
    sight ``i -> q`` and ``q -> j``: ``(length, row, col)``; ``(inf, -1, -1)`` when the lines do not
    meet ahead of both segments or no cell qualifies."""
    ar = float(rows[i])
    ac = float(cols[i])
    d1r = float(rows[i + 1]) - ar
    d1c = float(cols[i + 1]) - ac
    br = float(rows[j])
    bc = float(cols[j])
    d2r = float(rows[j - 1]) - br
    d2c = float(cols[j - 1]) - bc
    den = d1c * d2r - d1r * d2c  # a + t d1 = b + u d2
    if abs(den) < 1e-12:
        return math.inf, -1, -1
    er = br - ar
    ec = bc - ac
    t = (ec * d2r - er * d2c) / den
    u = (ec * d1r - er * d1c) / den
    if t <= 0.0 or u <= 0.0:
        return math.inf, -1, -1
    pr = int(math.floor(ar + t * d1r + 0.5))
    pc = int(math.floor(ac + t * d1c + 0.5))
    best = math.inf
    qr = -1
    qc = -1
    for r in range(pr - radius, pr + radius + 1):
        if r < 0 or r >= H:
            continue
        for c in range(pc - radius, pc + radius + 1):
            if c < 0 or c >= W or occ[r * W + c]:
                continue
            L = math.hypot(r - ar, c - ac) + math.hypot(br - r, bc - c)
            if L >= best:
                continue
            if los(occ, W, rows[i], cols[i], r, c, los_mode) and los(
                    occ, W, r, c, rows[j], cols[j], los_mode):
                best = L
                qr = r
                qc = c
    return best, qr, qc


@njit(cache=True)
def merge_turns_kernel(occ, H, W, rows, cols, vertex_cost, max_run_turn, radius, los_mode):
    """Dynamic programme of :func:`~astarlab.planners.turns.merge_turns` (lengths in cells).

    ``cost[k]`` is the least ``length + vertex_cost * interior vertices`` of a path from node 0
    to node ``k`` made of the moves *keep the segment k-1 -> k* and *replace the interior nodes
    i+1 .. j-1 (>= 2 of them, every turn of the run in one direction, their sum within
    max_run_turn) by one corner cell* (:func:`_best_corner`). Returns the kept rows and cols.
    """
    n = rows.shape[0]
    cost = np.full(n, np.inf)
    prev = np.full(n, -1, np.int64)
    cr = np.full(n, -1, np.int64)
    cc = np.full(n, -1, np.int64)
    cost[0] = 0.0
    for i in range(n - 1):
        if not math.isfinite(cost[i]):
            continue
        end = vertex_cost if i + 1 < n - 1 else 0.0
        c = cost[i] + math.hypot(rows[i + 1] - rows[i], cols[i + 1] - cols[i]) + end
        if c < cost[i + 1]:
            cost[i + 1] = c
            prev[i + 1] = i
            cr[i + 1] = -1
        total = 0.0
        for j in range(i + 2, n):
            tj = _turn(rows[j - 2], cols[j - 2], rows[j - 1], cols[j - 1], rows[j], cols[j])
            if tj == 0.0 or abs(tj) >= math.pi or (total != 0.0 and (tj > 0.0) != (total > 0.0)):
                break  # a straight node, a reversal or a turn the other way ends the run
            total += tj
            if abs(total) > max_run_turn:
                break
            if j < i + 3:
                continue  # one interior node: nothing to merge
            L, qr, qc = _best_corner(occ, H, W, rows, cols, i, j, radius, los_mode)
            if not math.isfinite(L):
                continue
            end = vertex_cost if j < n - 1 else 0.0
            c = cost[i] + L + vertex_cost + end
            if c < cost[j]:
                cost[j] = c
                prev[j] = i
                cr[j] = qr
                cc[j] = qc
    out_r = np.empty(2 * n, np.int64)
    out_c = np.empty(2 * n, np.int64)
    m = 0
    k = n - 1
    while k > 0:
        out_r[m] = rows[k]
        out_c[m] = cols[k]
        m += 1
        if cr[k] >= 0:
            out_r[m] = cr[k]
            out_c[m] = cc[k]
            m += 1
        k = prev[k]
    out_r[m] = rows[0]
    out_c[m] = cols[0]
    m += 1
    return out_r[:m][::-1].copy(), out_c[:m][::-1].copy()
