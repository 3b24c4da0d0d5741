"""Shared state layout, constants and binary heaps of the compiled grid searches (private).

The grid-search kernels live in five private modules of :mod:`astarlab.planners`:
``_kernels_heap`` (this one: constants and the heaps), ``_kernels_los`` (line of sight, the
loop iterative optimization), ``_kernels_astar`` (A*, weighted A*, Dijkstra), ``_kernels_jps``
(jump point search) and ``_kernels_theta`` (Theta*). numba's on-disk cache (``cache=True``)
watches only the source file of the kernel it compiled, not the files of the helpers inlined
into it: after editing a helper here (or in ``_kernels_los`` / ``_kernels_astar``), delete
``planners/__pycache__/*.nbi`` and ``*.nbc`` (or set ``NUMBA_CACHE_DIR`` to a fresh folder)
so that no kernel keeps a stale copy.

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
  weight <= 1 and Theta* with weight <= 1 use a bucket queue (:func:`bucket_push`; see
  ``astar_kernel`` and ``_theta_search``); weighted A*, weighted Theta*, jump point search and
  Dijkstra use binary min-heaps. When an open list would overflow its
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


# ------------------------------------------------------------ bucket queue
# The open list of A* and Theta* for weight <= 1 (see _kernels_astar.astar_kernel). Entry e holds a
# node (bn[e]) and the next entry of its bucket (bx[e]); freed entries go on a free list, so the pool
# never needs more entries than are queued at once. A bucket is a LIFO stack; heads[s] is its top
# entry (-1: empty).
BUCKET_QUANTUM = 16.0  # buckets per cell of f: entries whose f agree within 1/16 cell share a bucket
N_BUCKETS = 64  # circular window of 4 cells of f; one expansion (A*, Theta*) raises f by <= 2*sqrt(2) < 4


@njit(inline="always")
def bucket_push(heads, bn, bx, free, top, b, node):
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
def bucket_take(heads, bn, bx, free, s, e):
    """Unqueue entry ``e``, the top of bucket slot ``s``, and free it. Returns ``(node, free)``."""
    heads[s] = bx[e]
    node = np.int64(bn[e])
    bx[e] = free
    return node, np.int64(e)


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

