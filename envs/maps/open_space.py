"""The open space of the CrowdNav scenarios (``"circle_crossing"``, ``"square_crossing"``): a square
floor with nothing in it but its border walls, centred on the world origin.

CrowdNav (Chen et al., ICRA 2019) simulates its people and robot in an unbounded plane; the border
here only keeps the pymunk world closed, far enough (3 m and more beyond any start or goal) not to
matter. Importing this module is cheap (numpy only); the planners load on first use.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["OPEN_RESOLUTION", "OPEN_WALL", "open_map"]

OPEN_RESOLUTION = 0.05  # m per cell
OPEN_WALL = 0.1  # m, thickness of the border walls
_OPEN_GRIDS: dict = {}


def open_map(half_width: float):
    """A square open floor reaching at least ``half_width`` m from the origin in x and y (its side
    rounded up to whole cells, the origin at the centre of the map), walls ``OPEN_WALL`` thick on the
    border only. Built once per size and cached (at most 8 sizes); the grid is read-only."""
    from astarlab.planners import OccupancyGrid
    from astarlab.planners.checks import check_number

    half = check_number("open map half width (m)", half_width, minimum=0.0, strict=True)
    cells = 2 * int(math.ceil(half / OPEN_RESOLUTION - 1e-9))  # an even count: the origin on a corner
    grid = _OPEN_GRIDS.get(cells)
    if grid is None:
        occ = np.zeros((cells, cells), dtype=bool)
        t = max(1, int(round(OPEN_WALL / OPEN_RESOLUTION)))
        occ[:t, :] = occ[-t:, :] = True
        occ[:, :t] = occ[:, -t:] = True
        o = -0.5 * cells * OPEN_RESOLUTION
        grid = OccupancyGrid.from_array(occ, OPEN_RESOLUTION, (o, o))
        grid.occupied.flags.writeable = False
        if len(_OPEN_GRIDS) > 7:
            _OPEN_GRIDS.clear()
        grid = _OPEN_GRIDS.setdefault(cells, grid)
    return grid
