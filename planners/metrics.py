"""Measures of a path and of a grid: :func:`path_metrics` (length, nodes, inflection points,
turning angle of a polyline) and :func:`geodesic_distance` (the 8-connected distance-to-goal field).
"""

from __future__ import annotations

import numpy as np

from . import _kernels_astar as KS
from .cells import check_cell, check_grid, flat_occupancy
from .geometry import wrap_angle
from .grid import OccupancyGrid

__all__ = ["geodesic_distance", "path_metrics"]


def path_metrics(points, *, angle_tol: float = 1e-9) -> dict:
    """Length, node count, inflection points and cumulative turning angle of a polyline.

    Args:
        points: ``N x 2`` world points (e.g. ``PlanResult.points``).
        angle_tol: heading changes of at most this many radians count as straight.

    Returns:
        ``{"length": float, "nodes": int, "inflection_points": int, "turning_angle": float}``:
        ``length`` is the sum of segment lengths (0 for fewer than two points), ``nodes`` is
        ``N``, ``inflection_points`` the interior nodes where the direction changes by more
        than ``angle_tol``, ``turning_angle`` the sum of the absolute heading changes in
        radians (each in ``[0, pi]``). Repeated consecutive points are merged first.

    Raises:
        ValueError: ``points`` not ``N x 2`` or not finite.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must be an N x 2 array of (x, y), got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite")
    n = int(p.shape[0])
    if n < 2:
        return {"length": 0.0, "nodes": n, "inflection_points": 0, "turning_angle": 0.0}
    seg = np.diff(p, axis=0)
    seglen = np.hypot(seg[:, 0], seg[:, 1])
    seg = seg[seglen > 0]
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.abs(wrap_angle(np.diff(heading)))
    return {
        "length": float(seglen.sum()),
        "nodes": n,
        "inflection_points": int(np.count_nonzero(turn > angle_tol)),
        "turning_angle": float(turn.sum()),
    }


# ---------------------------------------------------------------- geodesic
def geodesic_distance(grid: OccupancyGrid, goal_cell, *, corner_cutting: bool = False) -> np.ndarray:
    """Shortest 8-connected distance from every cell to ``goal_cell`` (world units).

    Dijkstra from the goal over the same graph as :func:`astar` (straight 1, diagonal
    sqrt(2), times the resolution; ``corner_cutting`` as in :func:`astar`). Returns a
    float64 array ``[row, col]``; occupied and unreachable cells are ``inf``, the goal 0.

    Raises:
        ValueError: ``goal_cell`` not an integer pair, outside the grid or occupied.
    """
    check_grid(grid)
    gr, gc = check_cell(grid, goal_cell, "goal")
    h, w = grid.occupied.shape
    dist = KS.dijkstra_kernel(flat_occupancy(grid), h, w, gr * w + gc, bool(corner_cutting)).reshape(h, w)
    if grid.resolution != 1.0:
        dist *= grid.resolution
    return dist
