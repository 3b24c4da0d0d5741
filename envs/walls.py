"""The world's static walls: the occupancy grid's occupied cells merged into few rectangles, plus
a boundary just outside the map.

* :func:`merge_rectangles` -- a compiled greedy maximal-rectangle cover of a boolean mask (the
  union of the rectangles is exactly the mask and they do not overlap).
* :func:`build_walls` -- the merged cells in the world frame plus four boundary rectangles of a
  given thickness, as :class:`Walls`.

:class:`~astarlab.envs.world.World` makes one static ``pymunk.Poly`` of each rectangle and bins
them for the lidar and the contact test (:func:`~astarlab.envs.lidar.build_bins`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["Walls", "build_walls", "merge_rectangles"]


@njit(cache=True)
def _greedy_rects(occ):
    """Greedy maximal rectangles, row-major: widest run first, then as tall as possible."""
    h, w = occ.shape
    covered = np.zeros((h, w), dtype=np.bool_)
    out = np.empty((h * w, 4), dtype=np.int64)
    n = 0
    for r in range(h):
        c = 0
        while c < w:
            if not occ[r, c] or covered[r, c]:
                c += 1
                continue
            c1 = c
            while c1 + 1 < w and occ[r, c1 + 1] and not covered[r, c1 + 1]:
                c1 += 1
            r1 = r
            while r1 + 1 < h:
                ok = True
                for cc in range(c, c1 + 1):
                    if not occ[r1 + 1, cc] or covered[r1 + 1, cc]:
                        ok = False
                        break
                if not ok:
                    break
                r1 += 1
            for rr in range(r, r1 + 1):
                for cc in range(c, c1 + 1):
                    covered[rr, cc] = True
            out[n, 0], out[n, 1], out[n, 2], out[n, 3] = r, c, r1, c1
            n += 1
            c = c1 + 1
    return out[:n].copy()


def merge_rectangles(occupied: np.ndarray) -> np.ndarray:
    """Cover the ``True`` cells of ``occupied[row, col]`` with few disjoint rectangles.

    Greedy maximal-rectangle merge (compiled), run row-major and column-major; the cover
    with fewer rectangles is returned. Rows are ``[row0, col0, row1, col1]`` (inclusive
    cell indices, ``int64``); their union is exactly the occupied mask.
    """
    occ = np.ascontiguousarray(occupied, dtype=np.bool_)
    if occ.ndim != 2:
        raise ValueError(f"occupied must be a 2-D array, got shape {occ.shape}")
    a = _greedy_rects(occ)
    b = _greedy_rects(np.ascontiguousarray(occ.T))
    if b.shape[0] < a.shape[0]:
        a = b[:, [1, 0, 3, 2]].copy()
    return a


class Walls(NamedTuple):
    """The static geometry of one map (world frame, metres)."""

    #: ``(N, 4)`` merged cells ``[row0, col0, row1, col1]`` (:func:`merge_rectangles`)
    cell_rects: np.ndarray
    #: ``(N, 4)`` the same rectangles as ``[x0, y0, x1, y1]``
    obstacle_rects: np.ndarray
    #: ``(N + 4, 4)`` the obstacle rectangles followed by the bottom, top, left and right
    #: boundary walls (C-contiguous)
    rects: np.ndarray
    #: the map's ``(x0, x1, y0, y1)``
    extent: tuple[float, float, float, float]


def build_walls(grid, thickness: float) -> Walls:
    """The merged occupied cells of ``grid`` plus a boundary of ``thickness`` m outside the map."""
    occ = np.asarray(grid.occupied, dtype=bool)
    res = float(grid.resolution)
    ox, oy = (float(v) for v in grid.origin)
    t = thickness
    cells = merge_rectangles(occ)
    rects = np.empty((cells.shape[0], 4))
    rects[:, 0] = ox + cells[:, 1] * res
    rects[:, 1] = oy + cells[:, 0] * res
    rects[:, 2] = ox + (cells[:, 3] + 1) * res
    rects[:, 3] = oy + (cells[:, 2] + 1) * res
    x0, y0 = ox, oy
    x1, y1 = ox + occ.shape[1] * res, oy + occ.shape[0] * res
    boundary = np.array(
        [
            [x0 - t, y0 - t, x1 + t, y0],  # bottom
            [x0 - t, y1, x1 + t, y1 + t],  # top
            [x0 - t, y0, x0, y1],  # left
            [x1, y0, x1 + t, y1],  # right
        ]
    )
    return Walls(cells, rects, np.ascontiguousarray(np.vstack([rects, boundary])), (x0, x1, y0, y1))
