"""Compiled kernels behind :mod:`astarlab.planners.anyangle` (private).

Self-contained except for the two binary-heap helpers of :mod:`._kernels_heap`: numba's
on-disk cache (``cache=True``) watches only this file, so after editing those helpers clear the
cache as that module's docstring says.

Conventions:

* points are in DOUBLED integer grid coordinates ``X = 2 * x``, ``Y = 2 * y`` with
  ``x = col``, ``y = row`` in cell units: lattice point (cell corner) ``(i, j)`` is
  ``(2j, 2i)``, the centre of cell ``(r, c)`` is ``(2c + 1, 2r + 1)``. Every geometric
  decision below is then exact integer arithmetic (lengths are floats, in doubled units);
* the grid is ``occp``, the occupancy padded with one ring of occupied cells (outside the
  grid counts as occupied), flattened row-major with row length ``Wp = W + 2``: cell
  ``(r, c)`` (``-1 <= r <= H``, ``-1 <= c <= W``) is ``occp[(r + 1) * Wp + c + 1]``;
* a convex corner has exactly one occupied cell among its four; ``qx, qy`` (+-1) point from
  the corner to that cell (``qx = +1``: the cell is on the right, ``qy = +1``: above).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels_heap import heap_pop as _hpop  # the binary heap of the grid searches (float keys here)
from ._kernels_heap import heap_push as _hpush

STATUS_NOT_FOUND = 0
STATUS_FOUND = 1


@njit(inline="always")
def _occ(occp, Wp, r, c):
    return occp[(r + 1) * Wp + c + 1] != 0


@njit(inline="always")
def _axis_segment_free(occp, Wp, X0, Y0, X1, Y1, DX, DY):
    """:func:`segment_free` for an axis-parallel segment (``DX == 0`` or ``DY == 0``, not both)
    starting at ``(X0, Y0)``: along a grid line (even coordinate) or through a row/column of cells."""
    if DX == 0:
        lo = min(Y0, Y1)
        hi = max(Y0, Y1)
        fixed = X0
    else:
        lo = min(X0, X1)
        hi = max(X0, X1)
        fixed = Y0
    k0 = lo // 2  # first unit piece / cell along the segment
    k1 = -((-hi) // 2) - 1  # last one
    if fixed % 2 == 0:
        j = fixed // 2
        for k in range(k0, k1 + 1):
            if DX == 0:
                a = _occ(occp, Wp, k, j - 1)
                b = _occ(occp, Wp, k, j)
            else:
                a = _occ(occp, Wp, j - 1, k)
                b = _occ(occp, Wp, j, k)
            if a and b:  # an edge between two occupied cells
                return False
        for k in range(k0 + 1, k1 + 1):  # lattice points strictly inside the segment
            if DX == 0:
                sw = _occ(occp, Wp, k - 1, j - 1)
                se = _occ(occp, Wp, k - 1, j)
                nw = _occ(occp, Wp, k, j - 1)
                ne = _occ(occp, Wp, k, j)
            else:
                sw = _occ(occp, Wp, j - 1, k - 1)
                se = _occ(occp, Wp, j - 1, k)
                nw = _occ(occp, Wp, j, k - 1)
                ne = _occ(occp, Wp, j, k)
            # the pieces on both sides have a free side, so a diagonal pair is a pinch
            if (sw and ne) or (se and nw):
                return False
    else:
        j = fixed // 2
        for k in range(k0, k1 + 1):
            if DX == 0:
                if _occ(occp, Wp, k, j):
                    return False
            elif _occ(occp, Wp, j, k):
                return False
    return True


@njit(cache=True)
def segment_free(occp, Wp, X0, Y0, X1, Y1):
    """Whether the closed segment ``(X0, Y0)-(X1, Y1)`` (doubled coordinates, endpoints free
    or on obstacle boundaries) is a limit of free paths under the corner-safe pinch rule.

    True iff the segment meets the interior of no occupied cell, does not run along a grid
    edge shared by two occupied cells, and has no lattice point where two diagonally
    opposite occupied cells touch in its relative interior. Touching obstacle boundaries
    (running along an edge with a free cell on the other side, grazing a corner) is allowed.

    Walks the cells the open segment passes through (the integer decision-variable walk
    of ``los_corner_safe``, in doubled units so endpoints may be cell centres or corners):
    the next grid line crossed is a column line iff ``ax * ny < ay * nx`` where ``ax``/``ay``
    are the doubled distances to the next column/row line. Equality is a lattice point:
    the diagonal step is refused iff both side cells are occupied (the pinch).
    """
    DX = X1 - X0
    DY = Y1 - Y0
    if DX == 0 and DY == 0:
        return True
    if DX == 0 or DY == 0:
        return _axis_segment_free(occp, Wp, X0, Y0, X1, Y1, DX, DY)
    sx = 1 if DX > 0 else -1
    sy = 1 if DY > 0 else -1
    nx = abs(DX)
    ny = abs(DY)
    even_x = X0 % 2 == 0
    even_y = Y0 % 2 == 0
    col = X0 // 2
    if even_x and sx < 0:
        col -= 1
    row = Y0 // 2
    if even_y and sy < 0:
        row -= 1
    ax = 2 if even_x else 1  # doubled distance to the next column line
    ay = 2 if even_y else 1
    while True:
        if _occ(occp, Wp, row, col):
            return False
        if ax >= nx and ay >= ny:
            return True
        d = ax * ny - ay * nx
        if d == 0:
            if _occ(occp, Wp, row, col + sx) and _occ(occp, Wp, row + sy, col):
                return False  # the squeeze between two diagonally touching cells
            col += sx
            row += sy
            ax += 2
            ay += 2
        elif d < 0:
            col += sx
            ax += 2
        else:
            row += sy
            ay += 2


@njit(inline="always")
def _tangent(dx, dy, qx, qy):
    """Whether the line through a convex corner in direction ``(dx, dy)`` only touches its
    occupied cell (it neither enters it nor leaves straight away from it)."""
    return dx * dy * qx * qy <= 0


@njit(inline="always")
def _taut(ax, ay, bx, by, qx, qy):
    """Whether a path ``p -> v -> w`` bending at the convex corner ``v`` is locally shortest:
    ``a = p - v``, ``b = w - v``; the occupied cell (quadrant ``q``) must lie inside the
    wedge of angle <= 180 degrees between ``a`` and ``b`` (both its boundary rays ``(qx, 0)``
    and ``(0, qy)`` inside). Straight through (``a``, ``b`` opposite) is accepted."""
    cr = ax * by - ay * bx
    if cr == 0:
        return ax * bx + ay * by < 0
    s = 1 if cr > 0 else -1
    return (s * (-ay * qx) >= 0 and s * (qx * by) >= 0
            and s * (ax * qy) >= 0 and s * (-qy * bx) >= 0)


@njit(cache=True)
def visibility_astar(occp, Wp, X, Y, QX, QY, ub):
    """A* over the visibility graph of the corners ``0 .. n-1`` plus the start (vertex ``n``)
    and the goal (vertex ``n + 1``), all in doubled coordinates ``X``, ``Y``.

    Edges are evaluated lazily: the open list holds EDGES ``(v, w)`` keyed by
    ``g(v) + |vw| + |w goal|``; when one is popped and ``w`` is still open, the segment is
    checked (:func:`segment_free`) and, if free, closes ``w`` with that ``g``. With the
    consistent Euclidean heuristic this is A* on the graph of the free edges, so the first
    closing of every vertex is optimal -- exact, while only edges below the optimum's key
    are ever checked. Edges pushed from a closed corner ``v`` (reached from ``p``) are the
    taut ones (``p -> v -> w`` wraps around ``v``'s cell) that end tangent at a corner
    ``w``: a shortest path bends only like that, and a non-taut bend can always be shortened
    strictly, so no shortest path is lost. Keys above ``ub`` (doubled units; a known
    feasible length, or inf) are not queued.

    Returns ``(status, g_goal, parent, expansions, checks)`` (``parent`` over the
    ``n + 2`` vertices, -1 for unreached; ``checks`` = segments tested).

    Long on purpose: the expand and pop phases alternate in one compiled loop over one open
    list that the expand phase may reallocate; split into helpers, the growing heap arrays and
    the per-vertex state would have to be passed in and returned on every expansion.
    """
    n = X.shape[0] - 2
    s = n
    t = n + 1
    nv = n + 2
    g = np.full(nv, np.inf)
    parent = np.full(nv, -1, np.int64)
    closed = np.zeros(nv, np.uint8)
    hgoal = np.empty(nv, np.float64)
    gx = X[t]
    gy = Y[t]
    for k in range(nv):
        ex = X[k] - gx
        ey = Y[k] - gy
        hgoal[k] = math.sqrt(ex * ex + ey * ey)
    tol = 1e-9 * (1.0 + hgoal[s])
    lim = ub + tol
    cap = 1024
    hk = np.empty(cap, np.float64)
    hv = np.empty(cap, np.int64)
    size = 0
    g[s] = 0.0
    closed[s] = 1
    u = s
    expansions = 1
    checks = 0
    while True:
        # ---- expand u: queue its taut, tangent edges to open vertices
        ux = X[u]
        uy = Y[u]
        gu = g[u]
        corner = u < n
        pax = 0
        pay = 0
        qx = 0
        qy = 0
        if corner:
            p = parent[u]
            pax = X[p] - ux
            pay = Y[p] - uy
            qx = QX[u]
            qy = QY[u]
        if size + nv > cap:
            while size + nv > cap:
                cap *= 2
            nk = np.empty(cap, np.float64)
            nvv = np.empty(cap, np.int64)
            nk[:size] = hk[:size]
            nvv[:size] = hv[:size]
            hk = nk
            hv = nvv
        for w in range(nv):
            if closed[w]:
                continue
            bx = X[w] - ux
            by = Y[w] - uy
            if corner and not _taut(pax, pay, bx, by, qx, qy):
                continue
            if w < n and not _tangent(bx, by, QX[w], QY[w]):
                continue
            f = gu + math.sqrt(bx * bx + by * by) + hgoal[w]
            if f > lim:
                continue
            size = _hpush(hk, hv, size, f, (u << 32) | w)
        # ---- pop edges until one closes a vertex
        u = -1
        while size > 0:
            val = hv[0]
            size = _hpop(hk, hv, size)
            w = val & 0xFFFFFFFF
            if closed[w]:
                continue
            v = val >> 32
            checks += 1
            if not segment_free(occp, Wp, X[v], Y[v], X[w], Y[w]):
                continue
            ex = X[w] - X[v]
            ey = Y[w] - Y[v]
            g[w] = g[v] + math.sqrt(ex * ex + ey * ey)
            parent[w] = v
            closed[w] = 1
            expansions += 1
            u = w
            break
        if u < 0:
            return STATUS_NOT_FOUND, np.inf, parent, expansions, checks
        if u == t:
            return STATUS_FOUND, g[t], parent, expansions, checks
