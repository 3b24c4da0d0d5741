"""A compiled, exact 2-D lidar: rays against axis-aligned rectangles and circles.

The world's static obstacles are a few axis-aligned rectangles (the occupancy grid's
occupied cells merged, plus the map boundary; see :mod:`astarlab.envs.world`) and its
people are circles. :func:`cast_rays` casts every beam of a 360-degree single-line scan
in one compiled call (no Python loop per ray):

* rectangles -- the slab method (Kay & Kajiya 1986; Williams et al. 2005, "An efficient
  and robust ray-box intersection algorithm"): the ray ``o + t d`` enters the box at
  ``t = max(t_x,in, t_y,in)`` and leaves at ``min(t_x,out, t_y,out)``;
* circles -- the smaller root of ``|o + t d - c|^2 = r^2``;
* acceleration -- the rectangles are binned into a uniform grid of coarse square cells
  (:func:`build_bins`); each ray walks that grid with the Amanatides & Woo (1987)
  "fast voxel traversal" (a DDA) and stops as soon as its best hit lies within the cell
  being visited, so a beam only ever tests the rectangles near its path.

The result is exact (the same intersection pymunk's ``Space.segment_query_first``
returns, to floating-point rounding): the tests compare the two on random poses.

Conventions: beams are given as angles in the robot frame (radians, counter-clockwise
from the heading); a beam that hits nothing within ``range_max`` reads ``range_max``;
a hit closer than ``range_min`` reads ``range_min`` (the scanner's blind zone is
reported conservatively, as "something very close"); a ray starting inside a shape
reads ``range_min``. Gaussian range noise is the caller's business (draw it from the
episode's ``numpy.random.Generator`` so episodes stay reproducible), see
:func:`add_noise`.

The geometric helpers (:func:`point_rect_distance`, :func:`min_distance_to_rects`,
:func:`gather_rects`) are shared with the social-force kernel in
:mod:`astarlab.envs.humans`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "Bins",
    "add_noise",
    "build_bins",
    "cast_rays",
    "cast_rays_rotated",
    "gather_rects",
    "min_distance_to_rects",
    "point_rect_distance",
]


class Bins:
    """A uniform grid of square cells listing the rectangles that overlap each cell (CSR layout).

    Attributes:
        x0, y0: world coordinates of the lower-left corner of cell ``(0, 0)``.
        size: cell side (m).
        nx, ny: number of cells along x and y.
        start: ``int64 (nx*ny + 1,)``; the rectangles of cell ``(ix, iy)`` are
            ``items[start[k]:start[k+1]]`` with ``k = iy*nx + ix``.
        items: ``int64`` rectangle indices.
        geom: ``float64 [x0, y0, size, nx, ny]`` (what the kernels take).
    """

    __slots__ = ("x0", "y0", "size", "nx", "ny", "start", "items", "geom")

    def __init__(self, x0, y0, size, nx, ny, start, items):
        self.x0, self.y0, self.size = float(x0), float(y0), float(size)
        self.nx, self.ny = int(nx), int(ny)
        self.start, self.items = start, items
        self.geom = np.array([self.x0, self.y0, self.size, self.nx, self.ny], dtype=np.float64)

    def __getstate__(self):
        return {k: getattr(self, k) for k in self.__slots__}

    def __setstate__(self, state):
        for k, v in state.items():
            setattr(self, k, v)


@njit(cache=True)
def _bin_fill(rects, x0, y0, size, nx, ny):
    n = rects.shape[0]
    counts = np.zeros(nx * ny + 1, dtype=np.int64)
    lo = np.empty((n, 4), dtype=np.int64)
    for i in range(n):
        ix0 = int(math.floor((rects[i, 0] - x0) / size))
        iy0 = int(math.floor((rects[i, 1] - y0) / size))
        ix1 = int(math.floor((rects[i, 2] - x0) / size))
        iy1 = int(math.floor((rects[i, 3] - y0) / size))
        ix0 = min(max(ix0, 0), nx - 1)
        ix1 = min(max(ix1, 0), nx - 1)
        iy0 = min(max(iy0, 0), ny - 1)
        iy1 = min(max(iy1, 0), ny - 1)
        lo[i, 0], lo[i, 1], lo[i, 2], lo[i, 3] = ix0, iy0, ix1, iy1
        for iy in range(iy0, iy1 + 1):
            for ix in range(ix0, ix1 + 1):
                counts[iy * nx + ix + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    items = np.empty(start[-1], dtype=np.int64)
    for i in range(n):
        for iy in range(lo[i, 1], lo[i, 3] + 1):
            for ix in range(lo[i, 0], lo[i, 2] + 1):
                k = iy * nx + ix
                items[fill[k]] = i
                fill[k] += 1
    return start, items


def build_bins(rects: np.ndarray, bounds, size: float) -> Bins:
    """Bin ``rects`` (``R x 4`` ``[xmin, ymin, xmax, ymax]``) into square cells of side ``size``.

    ``bounds = (xmin, ymin, xmax, ymax)`` is the region the grid covers; rays and queries
    outside it fall back to testing every rectangle. A rectangle touching a cell's
    closed box is listed in it.
    """
    size = float(size)
    if not (math.isfinite(size) and size > 0):
        raise ValueError(f"bin size must be a positive finite number, got {size!r}")
    bx0, by0, bx1, by1 = (float(v) for v in bounds)
    if not (bx1 > bx0 and by1 > by0):
        raise ValueError(f"bin bounds must have positive extent, got {bounds!r}")
    nx = max(1, int(math.ceil((bx1 - bx0) / size)))
    ny = max(1, int(math.ceil((by1 - by0) / size)))
    rects = np.ascontiguousarray(rects, dtype=np.float64).reshape(-1, 4)
    start, items = _bin_fill(rects, bx0, by0, size, nx, ny)
    return Bins(bx0, by0, size, nx, ny, start, items)


# ----------------------------------------------------------------- primitives
@njit(cache=True, inline="always")
def _ray_rect(ox, oy, dx, dy, idx, idy, x0, y0, x1, y1):
    """Entry parameter ``t >= 0`` of the ray into the closed box, or ``inf`` (slab method)."""
    if dx != 0.0:
        t1 = (x0 - ox) * idx
        t2 = (x1 - ox) * idx
        if t1 > t2:
            t1, t2 = t2, t1
    else:
        if ox < x0 or ox > x1:
            return np.inf
        t1 = -np.inf
        t2 = np.inf
    if dy != 0.0:
        s1 = (y0 - oy) * idy
        s2 = (y1 - oy) * idy
        if s1 > s2:
            s1, s2 = s2, s1
    else:
        if oy < y0 or oy > y1:
            return np.inf
        s1 = -np.inf
        s2 = np.inf
    tin = t1 if t1 > s1 else s1
    tout = t2 if t2 < s2 else s2
    if tin > tout or tout < 0.0:
        return np.inf
    return tin if tin > 0.0 else 0.0


@njit(cache=True, inline="always")
def point_rect_distance(x, y, x0, y0, x1, y1):
    """Euclidean distance from ``(x, y)`` to the closed box (0 inside)."""
    ex = x0 - x if x < x0 else (x - x1 if x > x1 else 0.0)
    ey = y0 - y if y < y0 else (y - y1 if y > y1 else 0.0)
    return math.sqrt(ex * ex + ey * ey)


@njit(cache=True)
def min_distance_to_rects(x, y, rects):
    """Smallest :func:`point_rect_distance` from ``(x, y)`` over ``rects`` (``inf`` if none)."""
    best = np.inf
    for i in range(rects.shape[0]):
        d = point_rect_distance(x, y, rects[i, 0], rects[i, 1], rects[i, 2], rects[i, 3])
        if d < best:
            best = d
    return best


@njit(cache=True)
def min_distance_to_rects_many(points, rects):
    """:func:`min_distance_to_rects` for each row of ``points`` (``N x 2``)."""
    out = np.empty(points.shape[0])
    for k in range(points.shape[0]):
        out[k] = min_distance_to_rects(points[k, 0], points[k, 1], rects)
    return out


@njit(cache=True)
def gather_rects(x, y, reach, rects, bin_start, bin_items, geom, stamp, mark, out):
    """Indices of the rectangles within ``reach`` of ``(x, y)``, each once.

    Looks only at the bins the disc's bounding box touches. ``stamp`` is an ``int64``
    scratch array (one slot per rectangle) and ``mark`` a fresh integer: a rectangle is
    taken when ``stamp[i] != mark``. Writes the indices to ``out`` and returns how many.
    """
    bx0, by0, bs = geom[0], geom[1], geom[2]
    nx, ny = int(geom[3]), int(geom[4])
    n = 0
    ix0 = int(math.floor((x - reach - bx0) / bs))
    ix1 = int(math.floor((x + reach - bx0) / bs))
    iy0 = int(math.floor((y - reach - by0) / bs))
    iy1 = int(math.floor((y + reach - by0) / bs))
    if ix1 < 0 or iy1 < 0 or ix0 >= nx or iy0 >= ny or ix0 < 0 or iy0 < 0 or ix1 >= nx or iy1 >= ny:
        # (partly) outside the binned region: test everything
        for i in range(rects.shape[0]):
            if point_rect_distance(x, y, rects[i, 0], rects[i, 1], rects[i, 2], rects[i, 3]) <= reach:
                if n < out.shape[0]:
                    out[n] = i
                    n += 1
        return n
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            k = iy * nx + ix
            for q in range(bin_start[k], bin_start[k + 1]):
                i = bin_items[q]
                if stamp[i] == mark:
                    continue
                stamp[i] = mark
                if point_rect_distance(x, y, rects[i, 0], rects[i, 1], rects[i, 2], rects[i, 3]) <= reach:
                    if n < out.shape[0]:
                        out[n] = i
                        n += 1
    return n


# ------------------------------------------------------------------ the caster
@njit(cache=True)
def cast_rays_rotated(
    ox, oy, cos_t, sin_t, cos_a, sin_a, range_min, range_max, rects, bin_start, bin_items, geom, circles, rcol
):
    """:func:`cast_rays` with the heading and the beam angles given by their cosines and sines.

    Beam ``b`` points along ``(cos_t cos_a[b] - sin_t sin_a[b], sin_t cos_a[b] + cos_t sin_a[b])``;
    callers that scan with fixed beams precompute ``cos_a``/``sin_a`` once (no trigonometry
    per ray).

    Long on purpose: one compiled pass over all beams -- people first (one circle at a time
    over all beams), then each beam's walk through the wall bins -- sharing the beam
    directions and the origin bin's edge offsets; the per-beam bin walk as a helper would
    take some twenty arguments and return the range, and the ray-rectangle test it repeats
    is already one (``_ray_rect``).
    """
    nb = cos_a.shape[0]
    out = np.empty(nb)
    dxs = np.empty(nb)
    dys = np.empty(nb)
    for b in range(nb):
        dxs[b] = cos_t * cos_a[b] - sin_t * sin_a[b]
        dys[b] = sin_t * cos_a[b] + cos_t * sin_a[b]
        out[b] = np.inf
    # --- people: one circle at a time over all beams (a tight, branch-light loop)
    for j in range(circles.shape[0]):
        fx = ox - circles[j, 0]
        fy = oy - circles[j, 1]
        r = circles[j, rcol]
        f2 = fx * fx + fy * fy
        c = f2 - r * r
        if c <= 0.0:  # the sensor is inside this circle
            for b in range(nb):
                out[b] = 0.0
            continue
        reach = range_max + r
        if f2 > reach * reach:
            continue
        for b in range(nb):
            bb = fx * dxs[b] + fy * dys[b]
            disc = bb * bb - c
            t = -bb - math.sqrt(max(disc, 0.0))
            if bb < 0.0 and disc >= 0.0 and t < out[b]:
                out[b] = t
    # --- walls: walk the bins along each beam
    bx0, by0, bs = geom[0], geom[1], geom[2]
    nx, ny = int(geom[3]), int(geom[4])
    ix0 = int(math.floor((ox - bx0) / bs))
    iy0 = int(math.floor((oy - by0) / bs))
    outside = ix0 < 0 or iy0 < 0 or ix0 >= nx or iy0 >= ny
    ex_hi = bx0 + (ix0 + 1) * bs - ox  # offsets of the origin bin's right / top / left / bottom edges
    ey_hi = by0 + (iy0 + 1) * bs - oy
    ex_lo = bx0 + ix0 * bs - ox
    ey_lo = by0 + iy0 * bs - oy
    for b in range(nb):
        dx = dxs[b]
        dy = dys[b]
        best = out[b]
        idx = 1.0 / dx if dx != 0.0 else 0.0
        idy = 1.0 / dy if dy != 0.0 else 0.0
        if outside:
            for i in range(rects.shape[0]):
                t = _ray_rect(ox, oy, dx, dy, idx, idy, rects[i, 0], rects[i, 1], rects[i, 2], rects[i, 3])
                if t < best:
                    best = t
        elif best > 0.0:
            ix = ix0
            iy = iy0
            if dx > 0.0:
                sx = 1
                tmx = ex_hi * idx
                tdx = bs * idx
            elif dx < 0.0:
                sx = -1
                tmx = ex_lo * idx
                tdx = -bs * idx
            else:
                sx = 0
                tmx = np.inf
                tdx = np.inf
            if dy > 0.0:
                sy = 1
                tmy = ey_hi * idy
                tdy = bs * idy
            elif dy < 0.0:
                sy = -1
                tmy = ey_lo * idy
                tdy = -bs * idy
            else:
                sy = 0
                tmy = np.inf
                tdy = np.inf
            while True:
                k = iy * nx + ix
                for q in range(bin_start[k], bin_start[k + 1]):
                    i = bin_items[q]
                    t = _ray_rect(
                        ox, oy, dx, dy, idx, idy, rects[i, 0], rects[i, 1], rects[i, 2], rects[i, 3]
                    )
                    if t < best:
                        best = t
                texit = tmx if tmx < tmy else tmy
                # A hit inside (or on the far edge of) this cell cannot be beaten by a later
                # cell; the 1e-9 m slack covers the rounding of texit.
                if best <= texit + 1e-9 or texit > range_max:
                    break
                if tmx < tmy:
                    ix += sx
                    tmx += tdx
                    if ix < 0 or ix >= nx:
                        break
                else:
                    iy += sy
                    tmy += tdy
                    if iy < 0 or iy >= ny:
                        break
        if best > range_max:
            best = range_max
        elif best < range_min:
            best = range_min
        out[b] = best
    return out


@njit(cache=True)
def cast_rays(
    ox, oy, theta, angles, range_min, range_max, rects, bin_start, bin_items, geom, circles, rcol=2
):
    """Ranges of the beams ``angles`` (robot frame) from the pose ``(ox, oy, theta)``.

    Args:
        ox, oy, theta: sensor pose (world frame).
        angles: ``float64 (B,)`` beam angles relative to ``theta``.
        range_min, range_max: the scanner's limits; readings are clipped to
            ``[range_min, range_max]``, no hit reads ``range_max``.
        rects: ``float64 (R, 4)`` ``[xmin, ymin, xmax, ymax]``.
        bin_start, bin_items, geom: the rectangles' :class:`Bins` (``start``, ``items``, ``geom``).
        circles: ``float64 (H, C)``: centres in columns 0 and 1, radii in column ``rcol``
            (other columns ignored; the world passes its people's state rows).
        rcol: the radius column of ``circles`` (default 2).

    Returns:
        ``float64 (B,)`` ranges in metres.
    """
    return cast_rays_rotated(
        ox,
        oy,
        math.cos(theta),
        math.sin(theta),
        np.cos(angles),
        np.sin(angles),
        range_min,
        range_max,
        rects,
        bin_start,
        bin_items,
        geom,
        circles,
        rcol,
    )


def add_noise(ranges: np.ndarray, std: float, rng: np.random.Generator, range_min: float, range_max: float):
    """Gaussian range noise ``N(0, std^2)`` drawn from ``rng``, clipped back to the scanner's limits.

    Beams that read ``range_max`` (no return) stay at ``range_max``.
    """
    if std <= 0:
        return ranges
    noisy = ranges + rng.normal(0.0, std, size=ranges.shape)
    noisy = np.clip(noisy, range_min, range_max)
    return np.where(ranges >= range_max, range_max, noisy)
