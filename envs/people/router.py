"""People's routes: :class:`PeopleRouter`, a compiled A* on a cost map of the places a person fits.

:class:`PeopleRouter` plans the routes: A* on a 0.1 m cost map of the positions a person's
centre can take (the map inflated by the person radius), with a step cost that grows as the
clearance from the walls falls below ``clearance`` (0.3 m) -- the planners' cost-map entry
point :func:`astarlab.planners.costmap_astar` -- then string pulling that keeps the straight
legs at least as clear as the cells they replace. Routes run down the middle of doors and
narrow corridors and keep ``clearance`` from walls elsewhere, so every waypoint can be
reached. (The people's own cost map, not the robot's planning grid.)
"""

from __future__ import annotations

import math
import weakref

import numpy as np
from numba import njit

__all__ = ["PeopleRouter", "people_router", "polyline_distance"]

_SQRT2 = math.sqrt(2.0)


@njit(cache=True, inline="always")
def _lookup(dist, ox, oy, res, x, y):
    c = int(math.floor((x - ox) / res))
    r = int(math.floor((y - oy) / res))
    H, W = dist.shape
    if r < 0 or c < 0 or r >= H or c >= W:
        return 0.0
    return dist[r, c]


@njit(cache=True)
def _leg_ok(dist, ox, oy, res, pts, pdist, i, j, want, floor, tol):
    """Whether the straight leg ``pts[i] -> pts[j]`` keeps, at every half-cell sample, the
    clearance of the cell path it replaces there: ``dist >= max(floor, min(want, c) - tol)``
    with ``c`` the smallest ``pdist`` of the path points around the same fraction of the way
    (so a door on the path does not license cutting a corner elsewhere on the leg)."""
    ax, ay, bx, by = pts[i, 0], pts[i, 1], pts[j, 0], pts[j, 1]
    L = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2)
    m = int(math.ceil(L / (0.5 * res))) + 1
    for q in range(m + 1):
        t = q / m
        k = i + t * (j - i)
        k0 = max(int(math.floor(k)) - 1, i)
        k1 = min(int(math.ceil(k)) + 1, j)
        c = np.inf
        for kk in range(k0, k1 + 1):
            c = min(c, pdist[kk])
        need = max(floor, min(want, c) - tol)
        if _lookup(dist, ox, oy, res, ax + t * (bx - ax), ay + t * (by - ay)) < need:
            return False
    return True


@njit(cache=True)
def _string_pull(pts, pdist, dist, ox, oy, res, want, floor, tol):
    """Indices of ``pts`` kept as waypoints: from each kept point, the farthest later point
    whose straight leg passes :func:`_leg_ok`."""
    n = pts.shape[0]
    keep = np.empty(n, dtype=np.int64)
    keep[0] = 0
    nk = 1
    i = 0
    while i < n - 1:
        best = i + 1
        for j in range(i + 2, n):
            if _leg_ok(dist, ox, oy, res, pts, pdist, i, j, want, floor, tol):
                best = j
            else:
                break
        keep[nk] = best
        nk += 1
        i = best
    return keep[:nk].copy()


@njit(cache=True)
def _close_discs(free, blocks, ox, oy, cs):
    """Close (in place) the cells of ``free`` whose centre lies in a disc of ``blocks`` (B, 3)."""
    H, W = free.shape
    for q in range(blocks.shape[0]):
        bx, by, br = blocks[q, 0], blocks[q, 1], blocks[q, 2]
        c0 = max(int(math.floor((bx - br - ox) / cs)), 0)
        c1 = min(int(math.floor((bx + br - ox) / cs)), W - 1)
        r0 = max(int(math.floor((by - br - oy) / cs)), 0)
        r1 = min(int(math.floor((by + br - oy) / cs)), H - 1)
        for r in range(r0, r1 + 1):
            dy = oy + (r + 0.5) * cs - by
            for c in range(c0, c1 + 1):
                dx = ox + (c + 0.5) * cs - bx
                if dx * dx + dy * dy <= br * br:
                    free[r, c] = False


@njit(cache=True)
def _nearest_cell(points, cell_labels, label, x, y):
    """Index of the point nearest ``(x, y)`` (among those of component ``label``; -1: any)."""
    best = np.inf
    out = -1
    for q in range(points.shape[0]):
        if label >= 0 and cell_labels[q] != label:
            continue
        d = (points[q, 0] - x) ** 2 + (points[q, 1] - y) ** 2
        if d < best:
            best = d
            out = q
    return out


@njit(cache=True)
def _route_points(cells, cox, coy, cs, dist, ox, oy, res, want, floor, tol):
    """World waypoints of a coarse cell path (centres), string-pulled (:func:`_string_pull`)."""
    n = cells.shape[0]
    pts = np.empty((n, 2))
    pdist = np.empty(n)
    for q in range(n):
        pts[q, 0] = cox + (cells[q, 1] + 0.5) * cs
        pts[q, 1] = coy + (cells[q, 0] + 0.5) * cs
        pdist[q] = _lookup(dist, ox, oy, res, pts[q, 0], pts[q, 1])
    keep = _string_pull(pts, pdist, dist, ox, oy, res, want, floor, tol)
    out = np.empty((keep.shape[0], 2))
    for q in range(keep.shape[0]):
        out[q, 0] = pts[keep[q], 0]
        out[q, 1] = pts[keep[q], 1]
    return out


class PeopleRouter:
    """Routes for people that keep clear of walls (see the module docstring).

    Args:
        grid: the map (:class:`~astarlab.planners.OccupancyGrid`); the map's border counts
            as a wall.
        radius: person radius (m): a coarse cell is free when every fine cell in it is
            farther than ``radius`` from every occupied cell (the map inflated by it).
        cell: coarse cell size (m), a multiple of the map resolution.
        clearance: wanted gap (m) between a person's surface and the walls.
        penalty: step cost multiplier ``1 + penalty (1 - gap / clearance)^2`` for gaps
            below ``clearance``.

    Attributes: ``grid`` (the coarse :class:`OccupancyGrid`, occupied = not free),
    ``free``, ``labels``/``sizes`` (4-connected components of the free cells), ``cells``
    and ``points`` (the free coarse cells and their centres), ``gap`` (the wall gap of a
    person standing at each of ``points``), ``dist`` (the fine map's distance field, m, from
    each cell centre to the nearest occupied cell centre or the border).
    """

    def __init__(
        self, grid, radius: float, *, cell: float = 0.1, clearance: float = 0.3, penalty: float = 4.0
    ):
        from scipy import ndimage

        from astarlab.planners import OccupancyGrid

        res = float(grid.resolution)
        occ = np.asarray(grid.occupied, dtype=bool)
        H, W = occ.shape
        pad = np.ones((H + 2, W + 2), dtype=bool)
        pad[1:-1, 1:-1] = occ
        dist = ndimage.distance_transform_edt(~pad)[1:-1, 1:-1] * res
        self.dist = np.ascontiguousarray(dist)
        self.radius = float(radius)
        self.clearance = float(clearance)
        self.res = res
        self.origin = (float(grid.origin[0]), float(grid.origin[1]))
        k = max(1, int(round(cell / res)))
        Hc, Wc = -(-H // k), -(-W // k)
        block = np.zeros((Hc * k, Wc * k))
        block[:H, :W] = dist
        dmin = block.reshape(Hc, k, Wc, k).min(axis=(1, 3))
        self.free = np.ascontiguousarray(dmin > radius + 1e-9 * max(1.0, radius))
        self.grid = OccupancyGrid.from_array(~self.free, res * k, self.origin)
        self.k = k
        self.labels, n = ndimage.label(self.free)
        self.sizes = np.bincount(self.labels.ravel(), minlength=n + 1)
        self.sizes[0] = 0
        self.cells = np.argwhere(self.free)
        self.points = self.grid.cell_to_world(self.cells)
        self.cell_labels = self.labels[self.cells[:, 0], self.cells[:, 1]]
        centre = self.grid.cell_to_world(np.argwhere(np.ones((Hc, Wc), dtype=bool))).reshape(Hc, Wc, 2)
        dc = self._dist_at(centre.reshape(-1, 2)).reshape(Hc, Wc)
        self._cdist = dc
        gap = np.clip(dc - radius, 0.0, None)
        short = np.clip(1.0 - gap / clearance, 0.0, None) if clearance > 0 else np.zeros_like(gap)
        self.cost = np.ascontiguousarray(1.0 + penalty * short**2)
        self.gap = np.clip(dc[self.cells[:, 0], self.cells[:, 1]] - radius, 0.0, None)

    def _dist_at(self, pts) -> np.ndarray:
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        c = np.floor((pts[:, 0] - self.origin[0]) / self.res).astype(np.int64)
        r = np.floor((pts[:, 1] - self.origin[1]) / self.res).astype(np.int64)
        H, W = self.dist.shape
        ok = (r >= 0) & (c >= 0) & (r < H) & (c < W)
        out = np.zeros(len(pts))
        out[ok] = self.dist[r[ok], c[ok]]
        return out

    def nearest_free(self, xy, label: int | None = None) -> tuple[int, int] | None:
        """The free coarse cell containing ``xy``, else the nearest one (in component ``label``)."""
        cs = self.grid.resolution
        x, y = float(xy[0]), float(xy[1])
        c = int(math.floor((x - self.origin[0]) / cs))
        r = int(math.floor((y - self.origin[1]) / cs))
        if 0 <= r < self.free.shape[0] and 0 <= c < self.free.shape[1] and self.free[r, c]:
            if label is None or self.labels[r, c] == label:
                return r, c
        q = _nearest_cell(self.points, self.cell_labels, -1 if label is None else int(label), x, y)
        if q < 0:
            return None
        return int(self.cells[q, 0]), int(self.cells[q, 1])

    def blocked(self, blocks) -> np.ndarray:
        """The free mask with the discs ``blocks`` (iterable of ``(x, y, r)``) closed (cells
        whose centre lies in a disc)."""
        free = self.free.copy()
        b = np.asarray(blocks, dtype=np.float64).reshape(-1, 3)
        _close_discs(free, b, self.origin[0], self.origin[1], self.grid.resolution)
        return free

    def route_cells(self, a, b, blocks=(), detour: float | None = None) -> np.ndarray | None:
        """Waypoints (world, ``(K, 2)``) from coarse cell ``a`` to ``b`` (centres), or ``None``.

        ``blocks``: discs ``(x, y, r)`` whose cells are closed (except ``a``). ``detour``: give
        up on routes costing more than ``2 x`` the straight line ``+ detour`` metres (a person
        would rather wait or turn round than walk far round; bounds the search).
        """
        free = self.free
        a = (int(a[0]), int(a[1]))
        b = (int(b[0]), int(b[1]))
        if blocks:
            free = self.blocked(blocks)
            free[a] = self.free[a]
        if not (free[a] and free[b]):
            return None
        if a == b:
            return self.grid.cell_to_world(np.array([a]))
        limit = np.inf
        if detour is not None:
            ar, ac = abs(a[0] - b[0]), abs(a[1] - b[1])
            limit = 2.0 * (max(ar, ac) + (_SQRT2 - 1.0) * min(ar, ac)) + detour / self.grid.resolution
        from astarlab.planners import costmap_astar

        cells = costmap_astar(free, self.cost, a, b, cost_limit=limit)
        if cells.shape[0] == 0:
            return None
        ox, oy = self.origin
        want = self.radius + self.clearance
        cs = self.grid.resolution
        return _route_points(cells, ox, oy, cs, self.dist, ox, oy, self.res, want, self.radius, 0.02)

    def route(self, a_xy, b_xy, blocks=(), detour: float | None = None) -> np.ndarray | None:
        """Waypoints from the point ``a_xy`` to ``b_xy`` (both snapped to free coarse cells in
        ``a_xy``'s component; the ends replaced by the points themselves) avoiding the discs
        ``blocks``, or ``None`` (see :meth:`route_cells`)."""
        a = self.nearest_free(a_xy)
        if a is None:
            return None
        b = self.nearest_free(b_xy, int(self.labels[a]))
        if b is None:
            return None
        pts = self.route_cells(a, b, blocks, detour)
        if pts is None:
            return None
        pts = pts.copy()
        pts[0] = np.asarray(a_xy, dtype=float)[:2]
        if len(pts) == 1:
            pts = np.vstack([pts, np.asarray(b_xy, dtype=float)[:2]])
        else:
            pts[-1] = np.asarray(b_xy, dtype=float)[:2]
        return pts

    def yield_spot(self, xy, path, keep_off: float, blocks=(), reach: float = 3.0, min_distance: float = 0.6):
        """Where a person at ``xy`` steps aside for someone about to walk ``path`` (polyline):
        of the free points with room to stand (a wall gap >= 0.05 m), ``min_distance`` m or
        more away and ``keep_off`` m from ``path``, the one nearest along the way avoiding
        ``blocks`` (at most ``reach`` m walk). Returns the route there ``(K, 2)``
        (``route[-1]`` the spot), or ``None`` -- also when ``xy`` itself is ``keep_off``
        from ``path`` (not in the way)."""
        path = np.asarray(path, dtype=float).reshape(-1, 2)
        if polyline_distance(np.asarray(xy, dtype=float)[None, :2], path)[0] >= keep_off:
            return None
        a = self.nearest_free(xy)
        if a is None:
            return None
        free = self.blocked(blocks) if blocks else self.free.copy()
        free[a] = True
        from astarlab.planners import walk_distance

        walk = walk_distance(free, a, limit=reach / self.grid.resolution) * self.grid.resolution
        dw = walk[self.cells[:, 0], self.cells[:, 1]]
        d = np.hypot(self.points[:, 0] - xy[0], self.points[:, 1] - xy[1])
        sel = np.flatnonzero(np.isfinite(dw) & (d >= min_distance) & (self.gap >= 0.05))
        if sel.size == 0:
            return None
        sel = sel[polyline_distance(self.points[sel], path) >= keep_off]
        if sel.size == 0:
            return None
        q = int(sel[np.argmin(dw[sel])])
        return self.route(xy, self.points[q], blocks)

    def random_goal(self, xy, rng, min_distance: float = 2.0, blocks=()) -> np.ndarray:
        """A free point in ``xy``'s component (of the free space with the discs ``blocks``
        closed), preferably ``clearance`` from walls and ``min_distance`` away (falls back to
        any free point there)."""
        a = self.nearest_free(xy)
        if a is None:
            return np.asarray(xy, dtype=float)[:2].copy()
        if blocks:
            from scipy import ndimage

            free = self.blocked(blocks)
            free[a] = True
            labels, _ = ndimage.label(free)
            cl = labels[self.cells[:, 0], self.cells[:, 1]]
            comp = np.flatnonzero(cl == labels[a])
        else:
            comp = np.flatnonzero(self.cell_labels == self.labels[a])
        P = self.points[comp]
        far = (P[:, 0] - xy[0]) ** 2 + (P[:, 1] - xy[1]) ** 2 >= min_distance**2
        for sel in (far & (self.gap[comp] >= self.clearance), far, np.ones(len(comp), dtype=bool)):
            if sel.any():
                cand = comp[sel]
                return self.points[int(cand[rng.integers(cand.size)])].copy()
        return np.asarray(xy, dtype=float)[:2].copy()


def polyline_distance(P: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance from each of the points ``P`` to the polyline ``path`` (``(M, 2)``, M >= 1)."""
    if len(path) == 1:
        return np.hypot(P[:, 0] - path[0, 0], P[:, 1] - path[0, 1])
    off = np.full(len(P), np.inf)
    for p0, p1 in zip(path[:-1], path[1:]):
        seg = p1 - p0
        L2 = float(seg @ seg)
        t = np.clip(((P - p0) @ seg) / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(P))
        q = p0 + t[:, None] * seg
        off = np.minimum(off, np.hypot(P[:, 0] - q[:, 0], P[:, 1] - q[:, 1]))
    return off


_ROUTERS: dict = {}


def people_router(grid, radius: float) -> PeopleRouter:
    """A :class:`PeopleRouter` for ``grid`` and ``radius``, cached per grid object."""
    key = (id(grid), round(float(radius), 9))
    hit = _ROUTERS.get(key)
    if hit is not None and hit[0]() is grid:
        return hit[1]
    router = PeopleRouter(grid, radius)
    _ROUTERS[key] = (weakref.ref(grid), router)
    weakref.finalize(grid, _ROUTERS.pop, key, None)
    return router
