"""Shared test helpers for the world and people tests: a stand-in HumanSpec, a two-room map and
brute-force distance references. (On ``sys.path`` via pytest's ``pythonpath = ["tests"]``.)"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from astarlab.planners import OccupancyGrid


@dataclass
class Spec:
    """A stand-in for scenarios.HumanSpec (the World only reads these attributes)."""

    route: np.ndarray
    speed: float
    behaviour: str = "crossing"
    loop: bool = True
    start_delay: float = 0.0


# ---------------------------------------------------------------- helpers
def room_grid(seed: int = 0, shape=(120, 160), res: float = 0.05) -> OccupancyGrid:
    """Two rooms (x in [-1, 7], y in [2, 8]): outer walls, an inner wall with a 1 m door, a block
    in the open left room, random clutter and a round pillar (many rectangles) in the right one."""
    rng = np.random.default_rng(seed)
    h, w = shape
    occ = np.zeros(shape, dtype=bool)
    occ[:2, :] = occ[-2:, :] = True
    occ[:, :2] = occ[:, -2:] = True
    occ[:, w // 2 : w // 2 + 3] = True
    occ[h // 2 - 10 : h // 2 + 10, w // 2 : w // 2 + 3] = False  # the door, y in [4.5, 5.5]
    occ[10:20, 50:70] = True  # x in [1.5, 2.5], y in [2.5, 3.0]
    for _ in range(12):
        r, c = rng.integers(6, h - 14), rng.integers(w // 2 + 6, w - 14)
        occ[r : r + rng.integers(2, 10), c : c + rng.integers(2, 10)] = True
    yy, xx = np.mgrid[:h, :w]
    occ |= (yy - 90) ** 2 + (xx - 120) ** 2 <= 16  # a round pillar at (5.0, 6.5)
    return OccupancyGrid.from_array(occ, res, (-1.0, 2.0))


def cell_distance(grid: OccupancyGrid, pts: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest occupied cell square (brute force over cells)."""
    rows, cols = np.nonzero(grid.occupied)
    res = grid.resolution
    x0 = grid.origin[0] + cols * res
    y0 = grid.origin[1] + rows * res
    pts = np.atleast_2d(np.asarray(pts, dtype=float))
    out = np.empty(len(pts))
    for k in range(0, len(pts), 256):
        p = pts[k : k + 256]
        ex = np.maximum(np.maximum(x0[None] - p[:, :1], p[:, :1] - (x0[None] + res)), 0.0)
        ey = np.maximum(np.maximum(y0[None] - p[:, 1:], p[:, 1:] - (y0[None] + res)), 0.0)
        out[k : k + 256] = np.sqrt(ex**2 + ey**2).min(axis=1)
    return out


def free_points(grid: OccupancyGrid, clearance: float, n: int, rng) -> np.ndarray:
    cells = np.argwhere(~grid.inflate(clearance).occupied)
    # keep away from the map edge too
    pts = grid.cell_to_world(cells[rng.choice(len(cells), size=n, replace=len(cells) < n)])
    return pts + rng.uniform(-0.4, 0.4, pts.shape) * grid.resolution


def in_map(grid: OccupancyGrid, xy) -> bool:
    x0, x1, y0, y1 = grid.extent
    return x0 < xy[0] < x1 and y0 < xy[1] < y1
