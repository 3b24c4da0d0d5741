"""Fewer stops for a stop-and-turn robot: merge a run of small turns into one corner.

The paper's robot stops and turns at every vertex of the path it is given (the planner agents'
``tracker="stop_and_turn"``). A path that wraps round a disc-inflated corner (a door jamb, a
person) has several short segments there, each a stop. :func:`merge_turns` trades a little length
for fewer stops: it minimises

    ``length + vertex_cost * (number of interior vertices)``

over the paths obtained from the given one by replacing runs of interior nodes by a single
corner cell. A run qualifies when it has at least two interior nodes, all of its turns go the same
way (a convex bend: no straight node, no reversal) and their sum is at most ``max_run_turn``;
its corner is the free cell within ``search_radius`` cells of the intersection of the lines of the
run's two outer segments that gives the shortest ``i -> corner -> j`` with line of sight on both
legs (:func:`~astarlab.planners.line_of_sight`, the same ``los_mode``). Over those moves the
result is optimal (a dynamic programme along the path, compiled); every segment of it has line
of sight, it keeps the first and last node, and its cost is never above the input's.

``vertex_cost`` is the length a stop is worth. For a robot braking at ``a`` from ``v`` and
accelerating its rotation at ``alpha`` up to ``omega``, one stop costs about
``v / a + omega / alpha`` seconds beyond driving the same length and turning the same angle at
``omega`` (braking and speeding up again, for both the drive and the turn), i.e.
``v (v / a + omega / alpha)`` metres (the lab robot: 0.5 (0.5 / 1 + 1 / 3) = 0.42 m).

This is not a step of the paper's algorithm: the improved A* path is
:func:`~astarlab.planners.loop_optimize`'s. It is an option of the planner agents
(``vertex_cost``, off by default).
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernels_turns as KT
from .cells import as_cells, check_grid, flat_occupancy
from .checks import check_number
from .grid import OccupancyGrid
from .search import los_mode_code

__all__ = ["merge_turns"]


def merge_turns(grid: OccupancyGrid, cells, *, vertex_cost: float, max_run_turn: float = math.radians(150),
                search_radius: int = 2, los_mode: str = "corner_safe") -> np.ndarray:
    """The path ``cells`` with runs of same-direction turns merged into corners (module docstring).

    Args:
        grid: the occupancy grid the path was planned on.
        cells: ``N x 2`` ``(row, col)`` path nodes, e.g. ``plan(...).cells``.
        vertex_cost: metres (world units) one interior vertex is worth, >= 0.
        max_run_turn: largest total turn (radians, in (0, pi)) of a run that is merged.
        search_radius: the corner is searched within this many cells of the lines' intersection.
        los_mode: ``"corner_safe"`` (default) or ``"bresenham"``.

    Returns:
        ``M x 2`` int64 ``(row, col)``, ``M <= N``.

    Raises:
        ValueError: malformed cells, a cell outside the grid, a bad number or an unknown ``los_mode``.
    """
    check_grid(grid)
    cost = check_number("vertex_cost", vertex_cost, minimum=0)
    turn = check_number("max_run_turn", max_run_turn, minimum=0, maximum=math.pi, strict=True)
    radius = check_number("search_radius", search_radius, minimum=0, integer=True)
    mode = los_mode_code(los_mode)
    arr = as_cells(grid, cells)
    if len(arr) <= 3:
        return arr.copy()
    h, w = grid.occupied.shape
    rows, cols = KT.merge_turns_kernel(
        flat_occupancy(grid), h, w, np.ascontiguousarray(arr[:, 0]), np.ascontiguousarray(arr[:, 1]),
        float(cost) / float(grid.resolution), float(turn), int(radius), mode)
    return np.stack([rows, cols], axis=1)
