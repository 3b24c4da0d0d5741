"""Checks and conversions of the cells a planning call is given (shared by the planners' entry points).

* :func:`check_grid`, :func:`check_cell`, :func:`as_cells` -- validate a grid, one ``(row, col)``
  cell, an ``N x 2`` cell path; the ``ValueError`` names the argument and the fault.
* :func:`flat_occupancy` -- the grid as the flat ``uint8`` array the compiled kernels read.
* :func:`planning_cells` -- the corroded (inflated) map and the start and goal cells of a
  world-coordinate query.
"""

from __future__ import annotations

import operator

import numpy as np

from .checks import check_number
from .grid import OccupancyGrid

__all__ = ["as_cells", "check_cell", "check_grid", "flat_occupancy", "planning_cells"]


def check_grid(grid) -> None:
    """``TypeError`` unless ``grid`` is an :class:`OccupancyGrid` (shared by the planners' entry points)."""
    if not isinstance(grid, OccupancyGrid):
        raise TypeError(f"grid must be an OccupancyGrid, got {type(grid).__name__}")


def flat_occupancy(grid: OccupancyGrid) -> np.ndarray:
    """The grid's cells as the flat ``uint8`` array the kernels read (a view when possible)."""
    occ = grid.occupied
    if not (occ.flags.c_contiguous and occ.dtype == np.bool_):
        occ = np.ascontiguousarray(occ, dtype=bool)
    return occ.reshape(-1).view(np.uint8)


def check_cell(grid: OccupancyGrid, cell, name: str, *, need_free: bool = True) -> tuple[int, int]:
    """Validate a ``(row, col)`` cell; ``ValueError`` names ``name`` and the fault."""
    try:
        r, c = cell
        if isinstance(r, (bool, np.bool_)) or isinstance(c, (bool, np.bool_)):
            raise TypeError("a bool is not a cell index")
        r = operator.index(r)
        c = operator.index(c)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (row, col) pair of integers, got {cell!r}") from None
    h, w = grid.occupied.shape
    if not (0 <= r < h and 0 <= c < w):
        raise ValueError(
            f"{name} cell ({r}, {c}) is outside the grid (rows 0..{h - 1}, cols 0..{w - 1})"
        )
    if need_free and grid.occupied[r, c]:
        raise ValueError(f"{name} cell ({r}, {c}) is occupied")
    return r, c


def as_cells(grid: OccupancyGrid, cells) -> np.ndarray:
    """``cells`` as an ``N x 2`` int64 array of in-grid ``(row, col)``; ``ValueError`` says what is wrong."""
    arr = np.asarray(cells)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"cells must be an N x 2 array of (row, col), got shape {arr.shape}")
    if arr.shape[0] == 0:
        raise ValueError("cells is empty: there is no path to optimize")
    if not np.issubdtype(arr.dtype, np.integer):
        if not (np.issubdtype(arr.dtype, np.floating) and np.all(np.isfinite(arr))
                and np.all(arr == np.round(arr))):
            raise ValueError("cells must hold integer (row, col) values")
    arr = arr.astype(np.int64)
    h, w = grid.occupied.shape
    bad = (arr[:, 0] < 0) | (arr[:, 0] >= h) | (arr[:, 1] < 0) | (arr[:, 1] >= w)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(
            f"cells[{i}] = ({arr[i, 0]}, {arr[i, 1]}) is outside the grid (rows 0..{h - 1}, cols 0..{w - 1})"
        )
    return arr


def _xy(v, name: str) -> tuple[float, float]:
    try:
        pair = tuple(v)
    except TypeError:
        pair = ()
    numbers = len(pair) == 2 and all(
        isinstance(t, (int, float, np.integer, np.floating)) and not isinstance(t, (bool, np.bool_))
        for t in pair
    )
    if not numbers:
        raise ValueError(f"{name} must be a world (x, y) pair of numbers, got {v!r}")
    try:
        return check_number(f"{name} x", pair[0]), check_number(f"{name} y", pair[1])
    except ValueError as exc:
        raise ValueError(f"{name} must be finite, got {v!r} ({exc})") from None


def planning_cells(grid: OccupancyGrid, start_xy, goal_xy, robot_radius: float = 0.0):
    """The corroded map and the start and goal cells of a world-coordinate query.

    Returns ``(grid inflated by robot_radius, start cell, goal cell)``; the cells are those
    containing ``start_xy`` / ``goal_xy``. Used by :func:`~astarlab.planners.plan_world` and
    :func:`~astarlab.planners.any_angle_shortest_path_world`.

    Raises:
        ValueError: a point that is not a finite pair, lies outside the map, lies in an
            occupied cell, or lies within ``robot_radius`` of an obstacle (the message says
            which point and why); a negative or non-finite ``robot_radius``.
    """
    check_grid(grid)
    radius = check_number("robot_radius", robot_radius, minimum=0)
    inflated = grid.inflate(radius) if radius > 0 else grid
    cells = []
    xmin, xmax, ymin, ymax = grid.extent
    for name, v in (("start", start_xy), ("goal", goal_xy)):
        x, y = _xy(v, name)
        r, c = (int(t) for t in grid.world_to_cell((x, y)))
        if not grid.in_bounds((r, c)):
            raise ValueError(
                f"{name} ({x:g}, {y:g}) lies outside the map "
                f"(x in [{xmin:g}, {xmax:g}), y in [{ymin:g}, {ymax:g}))"
            )
        if grid.occupied[r, c]:
            raise ValueError(f"{name} ({x:g}, {y:g}) lies in an occupied cell ({r}, {c})")
        if inflated.occupied[r, c]:
            raise ValueError(
                f"{name} ({x:g}, {y:g}) lies within robot_radius={radius:g} of an obstacle "
                f"(cell ({r}, {c}) is occupied in the inflated map)"
            )
        cells.append((r, c))
    return inflated, cells[0], cells[1]
