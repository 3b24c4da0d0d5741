"""Line of sight and the loop iterative optimization (paper Sections 2.2-2.3), compiled (private).

See :mod:`._kernels_heap` for the shared conventions and the note on numba's cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels_heap import LOS_BRESENHAM


# ------------------------------------------------------------- line of sight
@njit(cache=True)
def los_bresenham(occ, W, r0, c0, r1, c1):
    """The paper's Bresenham check (Section 2.3, Eq. 3-6), generalised to all eight octants.

    x is the column, y the row. For the driving ("major") axis with |dx| >= |dy| (the
    other case swaps the roles of x and y):

    * Eq. 3: the ideal line y = k*x + b, k = dy/dx, and at column x_k + 1 the distances
      d1 = y - y_k (to the lower candidate) and d2 = (y_k + 1) - y (to the upper one);
    * Eq. 4: the decision variable p_k = dx * (d1 - d2) = 2*dy*x_k - 2*dx*y_k + const,
      an integer with the sign of d1 - d2;
    * Eq. 5: p_{k+1} = p_k + 2*dy - 2*dx*(y_{k+1} - y_k): step the minor axis iff p_k >= 0;
    * Eq. 6: p_0 = 2*dy - dx.

    Signs are handled by stepping ``sx``/``sy`` = +-1 with |dx|, |dy| in the recurrence
    (the eight-octant generalisation). The visited cell of each major step is tested;
    one occupied cell (endpoints included) blocks the line. This is the plain check:
    it can slip through a corner and through cells the segment only clips.
    """
    dx = c1 - c0
    dy = r1 - r0
    sx = 1 if dx >= 0 else -1
    sy = 1 if dy >= 0 else -1
    ax = abs(dx)
    ay = abs(dy)
    x = c0
    y = r0
    if occ[y * W + x]:
        return False
    if ax >= ay:
        p = 2 * ay - ax  # Eq. 6
        for _ in range(ax):
            x += sx
            if p >= 0:  # Eq. 5, y_{k+1} = y_k + 1
                y += sy
                p += 2 * ay - 2 * ax
            else:  # Eq. 5, y_{k+1} = y_k
                p += 2 * ay
            if occ[y * W + x]:
                return False
    else:
        p = 2 * ax - ay  # Eq. 6 with x and y exchanged
        for _ in range(ay):
            y += sy
            if p >= 0:
                x += sx
                p += 2 * ax - 2 * ay
            else:
                p += 2 * ax
            if occ[y * W + x]:
                return False
    return True


@njit(cache=True)
def los_corner_safe(occ, W, r0, c0, r1, c1):
    """Exact, conservative line of sight between two cell centres (closed supercover).

    Walks every cell whose square the segment (r0+.5, c0+.5)-(r1+.5, c1+.5) enters, in
    order, with the same integer decision-variable idea as Bresenham: after ix column
    crossings and iy row crossings the next crossing is a column one iff
    (1 + 2*ix) * |dy| < (1 + 2*iy) * |dx| (compare the segment parameters
    (ix + 1/2)/|dx| and (iy + 1/2)/|dy| without division). When they are equal the
    segment passes exactly through a cell corner and touches all four cells around it:
    that diagonal step is refused unless BOTH side cells are free. A segment between
    cell centres cannot run along a grid line, so these are the only cells whose closed
    squares it meets: a True answer means the segment meets no point of any occupied
    cell, and in particular never squeezes between two diagonally touching occupied
    cells (the Nav2 Theta* bug, navigation2 issue #5863 / PR #5908).
    """
    dx = c1 - c0
    dy = r1 - r0
    sx = 1 if dx >= 0 else -1
    sy = 1 if dy >= 0 else -1
    nx = abs(dx)
    ny = abs(dy)
    x = c0
    y = r0
    if occ[y * W + x]:
        return False
    ix = 0
    iy = 0
    while ix < nx or iy < ny:
        d = (1 + 2 * ix) * ny - (1 + 2 * iy) * nx
        if d == 0:
            # exactly through a corner: both side cells are touched too
            if occ[y * W + x + sx] or occ[(y + sy) * W + x]:
                return False
            x += sx
            y += sy
            ix += 1
            iy += 1
        elif d < 0:
            x += sx
            ix += 1
        else:
            y += sy
            iy += 1
        if occ[y * W + x]:
            return False
    return True


CLEAR_CAP = 65535  # clearance values saturate here (uint16); a smaller value only means shorter jumps


@njit(cache=True)
def clearance_kernel(occ, H, W, out):
    """Chessboard distance of every cell to the nearest occupied cell, into the flat ``uint16`` ``out``.

    ``out[n] = min over occupied o of max(|row - row_o|, |col - col_o|)`` (0 on occupied cells),
    saturated at :data:`CLEAR_CAP` (also the value of every cell of a grid without obstacles):
    every cell within chessboard distance ``out[n] - 1`` of ``n`` is free. The two raster passes
    with the 3 x 3 unit mask (Rosenfeld & Pfaltz) compute this metric exactly; cells outside the
    grid do not count as obstacles.
    """
    for r in range(H):
        for c in range(W):
            n = r * W + c
            if occ[n]:
                out[n] = 0
                continue
            best = CLEAR_CAP
            if c > 0:
                best = min(best, out[n - 1] + 1)
            if r > 0:
                best = min(best, out[n - W] + 1)
                if c > 0:
                    best = min(best, out[n - W - 1] + 1)
                if c + 1 < W:
                    best = min(best, out[n - W + 1] + 1)
            out[n] = min(best, CLEAR_CAP)
    for r in range(H - 1, -1, -1):
        for c in range(W - 1, -1, -1):
            n = r * W + c
            best = np.int64(out[n])
            if best <= 1:
                continue
            if c + 1 < W:
                best = min(best, out[n + 1] + 1)
            if r + 1 < H:
                best = min(best, out[n + W] + 1)
                if c + 1 < W:
                    best = min(best, out[n + W + 1] + 1)
                if c > 0:
                    best = min(best, out[n + W - 1] + 1)
            out[n] = best


@njit(inline="always")
def _skip_free(clr, W, nx, ny, x, y, ix, iy):
    """The walk state of :func:`los_corner_safe` after the longest run of steps from ``(x, y)`` (after
    ``ix`` column and ``iy`` row crossings) that stays within the free square around ``(x, y)``
    that ``clr`` guarantees; returns ``(ix, iy, done)`` (``done``: the rest of the segment is free).

    With ``k = clr - 1``, every cell within chessboard distance ``k`` is free, so the walk may
    take, unchecked, every crossing before the first one that would leave that square: column
    crossing ``ix + k`` or row crossing ``iy + k``, whichever the segment meets first (column
    crossing ``j`` lies at parameter ``(2j + 1) / (2 nx)``, row crossing ``i`` at
    ``(2i + 1) / (2 ny)``; a tie is one diagonal step through a corner, left out whole). The
    other axis then counts its crossings strictly before that one, in integers."""
    k = np.int64(clr[y * W + x]) - 1
    jc = ix + k
    ir = iy + k
    if jc < nx and (ir >= ny or (2 * jc + 1) * ny <= (2 * ir + 1) * nx):
        m = ((2 * jc + 1) * ny - 1) // nx  # odd m = 2i + 1 with m * nx < (2 jc + 1) * ny
        return jc, (m + 1) // 2, False
    if ir < ny:
        m = ((2 * ir + 1) * nx - 1) // ny
        return (m + 1) // 2, ir, False
    return nx, ny, True


@njit(cache=True)
def los_corner_safe_clear(clr, W, r0, c0, r1, c1):
    """:func:`los_corner_safe` (the same answer for every segment) on the clearance map ``clr`` of
    :func:`clearance_kernel` instead of the cells (``clr == 0`` exactly on occupied cells): where the
    current cell is more than 3 cells from every obstacle the walk jumps, unchecked, to the last cell
    it would visit inside the free square around it (:func:`_skip_free`), so a segment through open
    space costs a few jumps instead of one step per cell. Near obstacles it takes the same single
    checked steps as :func:`los_corner_safe`."""
    dx = c1 - c0
    dy = r1 - r0
    sx = 1 if dx >= 0 else -1
    sy = 1 if dy >= 0 else -1
    nx = abs(dx)
    ny = abs(dy)
    x = c0
    y = r0
    if clr[y * W + x] == 0:
        return False
    ix = 0
    iy = 0
    while ix < nx or iy < ny:
        if clr[y * W + x] > 3:
            ix, iy, done = _skip_free(clr, W, nx, ny, x, y, ix, iy)
            if done:
                return True
            x = c0 + sx * ix
            y = r0 + sy * iy
            continue
        d = (1 + 2 * ix) * ny - (1 + 2 * iy) * nx
        if d == 0:
            if clr[y * W + x + sx] == 0 or clr[(y + sy) * W + x] == 0:
                return False
            x += sx
            y += sy
            ix += 1
            iy += 1
        elif d < 0:
            x += sx
            ix += 1
        else:
            y += sy
            iy += 1
        if clr[y * W + x] == 0:
            return False
    return True


_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)


@njit(inline="always")
def _span_free(bb, li, a, b):
    """Whether bits ``a..b`` (``a <= b``) of line ``li`` of the packed bitsets ``bb`` are all 0 (free)."""
    wa = a >> 6
    wb = b >> 6
    lo = np.uint64(a & 63)
    if wa == wb:
        return (bb[li, wa] & ((_ALL >> np.uint64(63 - (b - a))) << lo)) == 0
    if bb[li, wa] & (_ALL << lo):
        return False
    for k in range(wa + 1, wb):
        if bb[li, k]:
            return False
    return (bb[li, wb] & (_ALL >> np.uint64(63 - (b & 63)))) == 0


@njit(inline="always")
def _runs_free(bb, l0, sl, p0, sp, nmaj, nmin):
    """The cells of :func:`los_corner_safe`'s walk, checked one run at a time: the walk advances
    ``nmaj`` steps along the lines of ``bb`` (rows of ``rb`` or columns of ``cb``) and ``nmin``
    (``<= nmaj``) across them; line ``l0 + sl * i`` is met at positions ``p0 + sp * [lo_i, hi_i]``.

    With ``den = 2 * nmin``, the walk leaves line ``i`` after the major step ``e_i``, the smallest
    ``e`` with ``(2e + 1) * nmin >= (2i + 1) * nmaj`` (``e_i = ((2i + 1) * nmaj + nmin - 1) // den``,
    kept as quotient and remainder); equality (remainder ``den - 1``) is an exact corner, where the
    walk also checks the cell one further on the same line (``hi_i = e_i + 1``), else ``hi_i = e_i``;
    the next line is entered at ``lo_{i+1} = e_i`` (the corner's other side cell, or the cell the
    minor step lands on). The last line runs to ``nmaj``."""
    if nmin == 0:
        a = p0
        b = p0 + sp * nmaj
        return _span_free(bb, l0, min(a, b), max(a, b))
    den = 2 * nmin
    num = nmaj + nmin - 1
    e = num // den
    rem = num - e * den
    q = (2 * nmaj) // den
    r = 2 * nmaj - q * den
    lo = 0
    for i in range(nmin):
        hi = e + 1 if rem == den - 1 else e
        a = p0 + sp * lo
        b = p0 + sp * hi
        if not _span_free(bb, l0 + sl * i, min(a, b), max(a, b)):
            return False
        lo = e
        e += q
        rem += r
        if rem >= den:
            rem -= den
            e += 1
    a = p0 + sp * lo
    b = p0 + sp * nmaj
    return _span_free(bb, l0 + sl * nmin, min(a, b), max(a, b))


@njit(cache=True)
def los_corner_safe_bits(rb, cb, r0, c0, r1, c1):
    """:func:`los_corner_safe` (the same answer for every segment) on the packed blocked-cell bitsets of
    jump point search (``rb[r + 1]`` row ``r``, ``cb[c + 1]`` column ``c``, see ``build_bitsets``): the
    cells the walk visits on one row (a mostly horizontal segment) or one column (a mostly vertical one)
    form a run, tested with a few 64-bit masks, so a segment costs one step per row (column) it crosses
    instead of one per cell."""
    dx = c1 - c0
    dy = r1 - r0
    sx = 1 if dx >= 0 else -1
    sy = 1 if dy >= 0 else -1
    nx = abs(dx)
    ny = abs(dy)
    if nx >= ny:
        return _runs_free(rb, r0 + 1, sy, c0, sx, nx, ny)
    return _runs_free(cb, c0 + 1, sx, r0, sy, ny, nx)


@njit(cache=True)
def los(occ, W, r0, c0, r1, c1, mode):
    if mode == LOS_BRESENHAM:
        return los_bresenham(occ, W, r0, c0, r1, c1)
    return los_corner_safe(occ, W, r0, c0, r1, c1)



# ----------------------------------------------- loop iterative optimization
@njit(inline="always")
def _layer(occ, W, cur_r, cur_c, m, nxt_r, nxt_c, los_mode):
    """One layer of :func:`loop_optimize_kernel` (steps 1-5) from the path ``cur[:m]`` into ``nxt``;
    returns its node count."""
    k = 0
    nxt_r[0] = cur_r[0]
    nxt_c[0] = cur_c[0]
    k = 1
    ls = 0  # index of Local_start
    while ls < m - 1:
        last = ls + 1  # Last_local_goal
        lg = ls + 2  # Local_goal
        r0 = cur_r[ls]
        c0 = cur_c[ls]
        while lg < m and los(occ, W, r0, c0, cur_r[lg], cur_c[lg], los_mode):
            last = lg
            lg += 1
        nxt_r[k] = cur_r[last]
        nxt_c[k] = cur_c[last]
        k += 1
        ls = last
    return k


@njit(cache=True)
def loop_optimize_kernel(occ, W, rows, cols, max_iterations, los_mode):
    """The paper's loop iterative optimization (Section 2.2, Fig. 1-2), all layers at once.

    One iteration (one "layer") over the current path P[0..m-1]:

    1. Local_start = P[0] (committed).
    2. Last_local_goal = the node after Local_start (consecutive path nodes are joined
       by construction); Local_goal = the node after that.
    3. While Local_goal exists and the line of sight Local_start -> Local_goal holds,
       Last_local_goal = Local_goal and Local_goal advances one node along the path.
    4. Commit Last_local_goal (the last visible node): it becomes the new Local_start.
    5. Repeat 2-4 until Local_start is the global Goal; the committed nodes are the layer.

    The layer is the next iteration's input. Iterations stop when the node count no
    longer decreases (that repeated layer is not stored, except that layer 1 always is)
    or after ``max_iterations``. Returns ``(rows, cols, counts)``: the layers
    concatenated and the node count of each.
    """
    m = rows.shape[0]
    cur_r = rows.copy()
    cur_c = cols.copy()
    nxt_r = np.empty(m, np.int64)
    nxt_c = np.empty(m, np.int64)
    cap = 2 * m
    out_r = np.empty(cap, np.int64)
    out_c = np.empty(cap, np.int64)
    counts = np.empty(max_iterations, np.int64)
    n_layers = 0
    total = 0
    for _it in range(max_iterations):
        k = _layer(occ, W, cur_r, cur_c, m, nxt_r, nxt_c, los_mode)
        if n_layers > 0 and k >= m:
            break  # node count no longer decreases: converged
        if total + k > cap:
            cap = max(2 * cap, total + k)
            tr = np.empty(cap, np.int64)
            tc = np.empty(cap, np.int64)
            tr[:total] = out_r[:total]
            tc[:total] = out_c[:total]
            out_r = tr
            out_c = tc
        out_r[total:total + k] = nxt_r[:k]
        out_c[total:total + k] = nxt_c[:k]
        total += k
        counts[n_layers] = k
        n_layers += 1
        if k >= m:
            break  # layer 1 did not shorten the input: nothing more to gain
        m = k
        cur_r[:m] = nxt_r[:m]
        cur_c[:m] = nxt_c[:m]
    return out_r[:total], out_c[:total], counts[:n_layers]


@njit(cache=True)
def polyline_length(rows, cols):
    """Sum of the Euclidean segment lengths of a cell polyline, in cells."""
    s = 0.0
    for i in range(rows.shape[0] - 1):
        dr = rows[i + 1] - rows[i]
        dc = cols[i + 1] - cols[i]
        s += math.sqrt(dr * dr + dc * dc)
    return s
