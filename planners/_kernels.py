"""Compiled kernels behind :mod:`astarlab.planners.search` (private).

Everything hot lives here, in ONE module, so that numba's on-disk cache
(``cache=True``) can never hold a stale copy of a helper that another file changed.

Conventions shared by the kernels:

* the grid is a flat ``uint8`` array ``occ`` of ``H * W`` cells, row-major, 1 = occupied;
  cell ``(r, c)`` is node ``r * W + c``;
* costs are in *cell* units (straight step 1, diagonal sqrt(2)); the Python layer
  multiplies by the resolution;
* per-node search state is reused across calls (no full-size array is cleared): ``g``
  (float64) and ``sp`` (int64) packing a generation stamp in the high 32 bits and the
  parent node in the low 32 bits; stamp ``2*gen`` = open with a valid ``g``,
  ``2*gen + 1`` = closed, anything else = unseen in this search;
* the open list has lazy deletion (duplicates are skipped when popped closed). A* with
  weight <= 1 uses a bucket queue (see :func:`astar_kernel`); weighted A*, jump point
  search, Theta* and Dijkstra use binary min-heaps. When an open list would overflow its
  preallocated capacity the kernel returns status ``-1`` and the caller retries with doubled
  buffers (rare);
* the search kernels allocate nothing and are compiled without numba's runtime
  (``_nrt=False``); the Python layer reads the path out of ``sp`` afterwards.

Order keys (one int64; the heap keys of weighted A* and jump point search, and what the
bucket A* compares to choose among equally good parents): ``f = g + h`` (paper Eq. 1) rounded
to a multiple of ``1 / fscale`` (2**-20 cells unless the grid is enormous) in the high bits,
and a coarse ``g`` in the low ``tb`` bits inverted, so that among equal ``f`` the node with the
LARGER ``g`` (the deeper one) comes first; remaining ties follow the fixed operation order, so
every search is deterministic. The rounding only merges f values closer than about 1e-6
cells: two different path costs ``a + b*sqrt(2)`` on a grid differ by far more
(``|p - q*sqrt(2)| > 1/(3q)`` for integers, with q bounded by the path size), so the search
stays exact, while float noise in sums of 1 and sqrt(2) can no longer split genuine ties.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SQRT2 = math.sqrt(2.0)
G_EPS = 1e-9  # a g must improve by more than this to count (absorbs float noise)
HIGH = np.int64(-4294967296)  # ~0xFFFFFFFF: the stamp half of sp
LOW = np.int64(4294967295)  # 0xFFFFFFFF: the parent half of sp

HEUR_EUCLID = 0
HEUR_OCTILE = 1
LOS_BRESENHAM = 0
LOS_CORNER_SAFE = 1

STATUS_NOT_FOUND = 0
STATUS_FOUND = 1
STATUS_HEAP_FULL = -1


# ---------------------------------------------------------------- binary heaps
@njit(inline="always")
def heap_push(hk, hn, size, key, node):
    """Insert ``(key, node)`` into the min-heap ``hk``/``hn``. Returns the new size."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        pk = hk[p]
        if pk <= key:
            break
        hk[i] = pk
        hn[i] = hn[p]
        i = p
    hk[i] = key
    hn[i] = node
    return size + 1


@njit(inline="always")
def heap_pop(hk, hn, size):
    """Remove the root (read ``hn[0]`` first). Returns the new size."""
    size -= 1
    if size <= 0:
        return 0
    key = hk[size]
    node = hn[size]
    i = 0
    half = size >> 1
    while i < half:
        c = 2 * i + 1
        ck = hk[c]
        if c + 1 < size:
            rk = hk[c + 1]
            if rk < ck:
                c += 1
                ck = rk
        if key <= ck:
            break
        hk[i] = ck
        hn[i] = hn[c]
        i = c
    hk[i] = key
    hn[i] = node
    return size


# ------------------------------------------------------------ bucket queue
# The A* open list for weight <= 1 (see astar_kernel). Entry e holds a node (bn[e]) and the next
# entry of its bucket (bx[e]); freed entries go on a free list, so the pool never needs more entries
# than are queued at once. A bucket is a LIFO stack; heads[s] is its top entry (-1: empty).
BUCKET_QUANTUM = 16.0  # buckets per cell of f: entries whose f agree within 1/16 cell share a bucket
N_BUCKETS = 64  # circular window of 4 cells of f; one expansion raises f by at most 2*sqrt(2) < 4


@njit(inline="always")
def _bucket_push(heads, bn, bx, free, top, b, node):
    """Queue ``node`` in absolute bucket ``b``. Returns the new ``(free, top)`` of the entry pool."""
    if free >= 0:
        e = free
        free = np.int64(bx[e])
    else:
        e = top
        top += 1
    bn[e] = node
    s = b & (heads.shape[0] - 1)
    bx[e] = heads[s]
    heads[s] = e
    return free, top


@njit(inline="always")
def _push2(hf, hg, hn, size, f, g, node):
    """Two-key heap (Theta*): smaller ``f`` first, then larger ``g``."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        pf = hf[p]
        if pf < f or (pf == f and hg[p] >= g):
            break
        hf[i] = pf
        hg[i] = hg[p]
        hn[i] = hn[p]
        i = p
    hf[i] = f
    hg[i] = g
    hn[i] = node
    return size + 1


@njit(inline="always")
def _pop2(hf, hg, hn, size):
    size -= 1
    if size <= 0:
        return 0
    f = hf[size]
    g = hg[size]
    node = hn[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        r = c + 1
        if r < size and (hf[r] < hf[c] or (hf[r] == hf[c] and hg[r] > hg[c])):
            c = r
        cf = hf[c]
        if f < cf or (f == cf and g >= hg[c]):
            break
        hf[i] = cf
        hg[i] = hg[c]
        hn[i] = hn[c]
        i = c
    hf[i] = f
    hg[i] = g
    hn[i] = node
    return size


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


@njit(cache=True)
def los(occ, W, r0, c0, r1, c1, mode):
    if mode == LOS_BRESENHAM:
        return los_bresenham(occ, W, r0, c0, r1, c1)
    return los_corner_safe(occ, W, r0, c0, r1, c1)


# ---------------------------------------------------------------------- A*
@njit(inline="always")
def _heuristic(nr, nc, gr, gc, hmode, weight):
    """Paper Eq. 2: h = D * Euclid (D = weight); or weight * octile distance."""
    dr = abs(nr - gr)
    dc = abs(nc - gc)
    if hmode == HEUR_EUCLID:
        return weight * math.sqrt(dr * dr + dc * dc)
    if dr > dc:
        return weight * (dr + (SQRT2 - 1.0) * dc)
    return weight * (dc + (SQRT2 - 1.0) * dr)


@njit(inline="always")
def _relax(nb, nr, nc, ng, cur, g, sp, opk, clk, gr, gc, hmode, weight, fscale, tb, tmask, tscale,
           hk, hn, size):
    st = sp[nb] & HIGH
    if st == clk:
        return size
    if st == opk and ng + G_EPS >= g[nb]:
        return size
    g[nb] = ng
    sp[nb] = opk | cur
    f = ng + _heuristic(nr, nc, gr, gc, hmode, weight)  # Eq. 1: f = g + h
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
    """:func:`_relax` for the bucket queue: a closed node reached with a smaller ``g`` is reopened, and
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
    f = ng + _heuristic(nr, nc, gr, gc, hmode, weight)  # Eq. 1: f = g + h
    if f >= gbest - G_EPS:
        return size, free, top
    g[nb] = ng
    sp[nb] = opk | cur
    b = np.int64(f * qs)
    if b < curb:  # only float noise: f never falls below the bucket being expanded
        b = curb
    free, top = _bucket_push(heads, bn, bx, free, top, b, nb)
    return size + 1, free, top


@njit(inline="always")
def _relax_any(bucketed, nb, nr, nc, ng, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode, weight, qs, curb,
               gbest, heads, bx, fscale, tb, tmask, tscale, hk, hn, size, free, top):
    """One edge of an A* expansion into whichever open list ``bucketed`` (a compile-time constant) picks."""
    if bucketed:
        return _relax_bucket(nb, nr, nc, ng, cur, kcur, kk, g, sp, opk, clk, gr, gc, hmode, weight, qs, curb,
                             gbest, heads, hn, bx, size, free, top)
    return (_relax(nb, nr, nc, ng, cur, g, sp, opk, clk, gr, gc, hmode, weight, fscale, tb, tmask, tscale,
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
    atomic incref/decref pair per call."""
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
        curb = np.int64(_heuristic(sr, start - sr * W, gr, gc, hmode, weight) * qs)
        free, top = _bucket_push(heads, hn, bx, free, top, curb, start)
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
            heads[s] = bx[e]
            cur = np.int64(hn[e])
            bx[e] = free
            free = np.int64(e)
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
            fcur = gcur + _heuristic(r, c, gr, gc, hmode, weight)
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
    return _relax(nb, nr, nc, ng, cur, g, sp, opk, clk, gr, gc, hmode, weight, fscale, tb, tmask, tscale,
                  hk, hn, size)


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


# ------------------------------------------------------------------ Theta*
@njit(inline="always")
def _relax_theta(nb, nr, nc, cur, gcur, mc, pp, pr, pc, occ, W, los_mode, g, sp, opk, clk, gr, gc,
                 weight, hf, hg, hn, size):
    st = sp[nb] & HIGH
    if st == clk:
        return size
    # path 2 (any-angle): straight from the parent of cur when it sees nb
    if pp != cur and los(occ, W, pr, pc, nr, nc, los_mode):
        dr = nr - pr
        dc = nc - pc
        ng = g[pp] + math.sqrt(dr * dr + dc * dc)
        par = pp
    else:  # path 1: the grid edge cur -> nb
        ng = gcur + mc
        par = cur
    if st == opk and ng + G_EPS >= g[nb]:
        return size
    g[nb] = ng
    sp[nb] = opk | par
    er = nr - gr
    ec = nc - gc
    return _push2(hf, hg, hn, size, ng + weight * math.sqrt(er * er + ec * ec), ng, nb)


@njit(cache=True, _nrt=False)
def theta_star_kernel(occ, H, W, start, goal, weight, los_mode, g, sp, gen, hf, hg, hn):
    """Theta* (Nash et al. 2007) on the 8-connected grid without corner cutting, with the
    line of sight ``los_mode``. Same return layout as :func:`astar_kernel` (full-precision
    ``f`` keys here: Theta* costs are sums of arbitrary square roots); the waypoints are the
    parent chain, read by :func:`extract_path`."""
    opk = np.int64(2 * gen) << 32
    clk = np.int64(2 * gen + 1) << 32
    cap = hf.shape[0]
    gr = goal // W
    gc = goal - gr * W
    g[start] = 0.0
    sp[start] = opk | start
    sr = start // W
    sc = start - sr * W
    h0 = weight * math.sqrt((sr - gr) ** 2 + (sc - gc) ** 2)
    size = _push2(hf, hg, hn, 0, h0, 0.0, start)
    expansions = 0
    status = STATUS_NOT_FOUND
    while size > 0:
        cur = np.int64(hn[0])
        size = _pop2(hf, hg, hn, size)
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
        pp = v & LOW
        pr = pp // W
        pc = pp - pr * W
        up = r + 1 < H and occ[cur + W] == 0
        dn = r > 0 and occ[cur - W] == 0
        rt = c + 1 < W and occ[cur + 1] == 0
        lt = c > 0 and occ[cur - 1] == 0
        if up:
            size = _relax_theta(cur + W, r + 1, c, cur, gcur, 1.0, pp, pr, pc, occ, W, los_mode, g, sp,
                                opk, clk, gr, gc, weight, hf, hg, hn, size)
        if dn:
            size = _relax_theta(cur - W, r - 1, c, cur, gcur, 1.0, pp, pr, pc, occ, W, los_mode, g, sp,
                                opk, clk, gr, gc, weight, hf, hg, hn, size)
        if rt:
            size = _relax_theta(cur + 1, r, c + 1, cur, gcur, 1.0, pp, pr, pc, occ, W, los_mode, g, sp,
                                opk, clk, gr, gc, weight, hf, hg, hn, size)
        if lt:
            size = _relax_theta(cur - 1, r, c - 1, cur, gcur, 1.0, pp, pr, pc, occ, W, los_mode, g, sp,
                                opk, clk, gr, gc, weight, hf, hg, hn, size)
        if up and rt and occ[cur + W + 1] == 0:
            size = _relax_theta(cur + W + 1, r + 1, c + 1, cur, gcur, SQRT2, pp, pr, pc, occ, W, los_mode, g,
                                sp, opk, clk, gr, gc, weight, hf, hg, hn, size)
        if up and lt and occ[cur + W - 1] == 0:
            size = _relax_theta(cur + W - 1, r + 1, c - 1, cur, gcur, SQRT2, pp, pr, pc, occ, W, los_mode, g,
                                sp, opk, clk, gr, gc, weight, hf, hg, hn, size)
        if dn and rt and occ[cur - W + 1] == 0:
            size = _relax_theta(cur - W + 1, r - 1, c + 1, cur, gcur, SQRT2, pp, pr, pc, occ, W, los_mode, g,
                                sp, opk, clk, gr, gc, weight, hf, hg, hn, size)
        if dn and lt and occ[cur - W - 1] == 0:
            size = _relax_theta(cur - W - 1, r - 1, c - 1, cur, gcur, SQRT2, pp, pr, pc, occ, W, los_mode, g,
                                sp, opk, clk, gr, gc, weight, hf, hg, hn, size)
    if status == STATUS_FOUND:
        return status, g[goal], expansions
    return status, np.inf, expansions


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
            nk = np.empty(cap, np.float64)
            nn = np.empty(cap, np.int32)
            nk[:size] = hk[:size]
            nn[:size] = hn[:size]
            hk = nk
            hn = nn
        d = dist[cur]
        r = cur // W
        c = cur - r * W
        up = r + 1 < H and occ[cur + W] == 0
        dn = r > 0 and occ[cur - W] == 0
        rt = c + 1 < W and occ[cur + 1] == 0
        lt = c > 0 and occ[cur - 1] == 0
        if corner_cut:
            ne = r + 1 < H and c + 1 < W
            nw = r + 1 < H and c > 0
            se = r > 0 and c + 1 < W
            sw = r > 0 and c > 0
        else:
            ne = up and rt
            nw = up and lt
            se = dn and rt
            sw = dn and lt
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


# ----------------------------------------------- loop iterative optimization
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
