"""Deterministic generator of the paper's laboratory map (``lab.yaml`` + ``lab.pgm``).

The paper's robot runs in a 10 m x 7 m laboratory "full of obstacles and narrow
passages". This module rebuilds that frame: a grid of 400 rows (y, 10 m) x 280
columns (x, 7 m) at 0.025 m, origin (-2.4, -4.6), so x in [-2.4, 4.6] and
y in [-4.6, 5.4]. Three rooms (south, middle, north; the north one split in two)
are divided by 0.1 m walls with 0.75-0.9 m doors, and furnished with desks,
benches, shelves and pillars. The layout is a fixed list of rectangles and discs in
metres, rasterised by cell centre -- no randomness, so

    python scripts/make_lab.py            # from the repo root

rewrites ``envs/maps/lab.yaml`` and ``envs/maps/lab.pgm`` byte-identically. (A script, not part of
the installed library: the library only reads the shipped map.)

The paper's Table 2 start/goal pairs (:data:`TABLE2_PAIRS`) lie in free space after
inflation by 0.2 m (robot radius) and by 0.3 m (radius + 0.1 m safety margin), each
pair connected, with furniture and walls between them so that their A* routes turn
many times (checked by ``tests/test_scenarios.py``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from astarlab.envs.scenarios import TABLE2_PAIRS  # the paper's Table 2 pairs, metres

MAPS_DIR = Path(__file__).resolve().parents[1] / "envs" / "maps"  # where the shipped lab.yaml lives

__all__ = ["LAB_ORIGIN", "LAB_RESOLUTION", "LAB_SHAPE", "TABLE2_PAIRS", "build_lab_grid", "main", "write_lab"]

LAB_RESOLUTION = 0.025
LAB_SHAPE = (400, 280)  # rows (y), cols (x)
LAB_ORIGIN = (-2.4, -4.6)


XMIN, YMIN = LAB_ORIGIN
XMAX = XMIN + LAB_SHAPE[1] * LAB_RESOLUTION  # 4.6
YMAX = YMIN + LAB_SHAPE[0] * LAB_RESOLUTION  # 5.4
WALL = 0.1

# Rectangles (xmin, ymin, xmax, ymax), metres. Gaps between pieces are either
# passages (>= 0.7 m) or closed (<= ~0.35 m, shut once inflated by the robot radius).
_WALLS: list[tuple[float, float, float, float]] = [
    # outer walls
    (XMIN, YMIN, XMAX, YMIN + WALL),
    (XMIN, YMAX - WALL, XMAX, YMAX),
    (XMIN, YMIN, XMIN + WALL, YMAX),
    (XMAX - WALL, YMIN, XMAX, YMAX),
    # south / middle partition, y -1.5 .. -1.4; doors x in [-2.1, -1.3] and [3.5, 4.3]
    (XMIN, -1.5, -2.1, -1.4),
    (-1.3, -1.5, 3.5, -1.4),
    (4.3, -1.5, XMAX, -1.4),
    # middle / north partition, y 1.9 .. 2.0; doors x in [-1.1, -0.3] and [3.0, 3.85]
    (XMIN, 1.9, -1.1, 2.0),
    (-0.3, 1.9, 3.0, 2.0),
    (3.85, 1.9, XMAX, 2.0),
    # wall splitting the north room, x 1.0 .. 1.1, open above y = 4.4
    (1.0, 2.0, 1.1, 4.4),
]

_FURNITURE: list[tuple[float, float, float, float]] = [
    # ---- south room (y -4.5 .. -1.5)
    (-2.3, -4.5, -1.6, -3.0),  # bench in the south-west corner
    (-1.6, -4.5, -0.4, -4.1),  # shelf on the south wall
    (-1.5, -2.7, -0.8, -2.3),  # desk
    (0.9, -2.7, 2.2, -2.3),  # desk row, north  } a U open to the east
    (0.9, -3.7, 2.2, -3.3),  # desk row, south  }
    (0.9, -3.3, 1.1, -2.7),  # screen           }
    (2.2, -2.3, 2.6, -1.5),  # equipment rack closing the corridor along the partition
    (2.9, -4.5, 3.3, -3.8),  # cabinet on the south wall
    (4.1, -3.6, 4.5, -2.3),  # shelf on the east wall
    # ---- middle room (y -1.4 .. 1.9)
    (-2.3, -0.4, -1.9, 1.9),  # shelf on the west wall
    (-1.2, -0.6, -0.1, -0.1),  # desk
    (-1.2, 0.65, -0.1, 1.15),  # desk
    (0.65, 0.9, 0.9, 1.9),  # screen from the north partition
    (0.65, -1.4, 2.4, -0.7),  # bench along the partition  } an L around the
    (2.4, -1.4, 2.8, 0.55),  # bench return                 } start cluster
    (1.2, 1.3, 2.6, 1.9),  # bench on the north partition
    (3.55, -0.7, 4.5, -0.1),  # desk on the east wall
    (3.55, 0.6, 4.5, 1.15),  # desk on the east wall
    # ---- north-west room (x -2.3 .. 1.0, y 2.0 .. 5.3)
    (-2.3, 2.0, -1.9, 4.4),  # shelf on the west wall
    (-1.15, 2.75, 0.25, 3.2),  # desk
    (-1.15, 4.55, 0.25, 5.3),  # desk on the north wall
    (0.5, 3.45, 1.0, 3.8),  # table on the split wall
    # ---- north-east room (x 1.1 .. 4.5, y 2.0 .. 5.3)
    (1.1, 5.15, 1.5, 5.3),  # cabinet by the gap in the split wall
    (1.85, 2.75, 2.3, 3.3),  # desk
    (1.85, 4.55, 3.6, 5.3),  # long desk on the north wall
    (3.75, 2.75, 4.5, 3.3),  # shelf on the east wall
    (3.75, 4.05, 4.5, 5.3),  # cabinet in the north-east corner
]

# Pillars: (x, y, radius), metres.
_PILLARS: list[tuple[float, float, float]] = [
    (-1.2, -3.6, 0.15),
    (3.2, -2.9, 0.15),
    (0.3, -0.35, 0.12),
]


def build_lab_grid():
    """Rasterise the lab layout; returns an :class:`~astarlab.planners.OccupancyGrid`.

    A cell is occupied when its centre lies inside a rectangle (inclusive bounds) or a
    pillar disc.
    """
    from astarlab.planners.grid import OccupancyGrid

    rows, cols = LAB_SHAPE
    res = LAB_RESOLUTION
    xc = XMIN + (np.arange(cols) + 0.5) * res
    yc = YMIN + (np.arange(rows) + 0.5) * res
    occ = np.zeros(LAB_SHAPE, dtype=bool)
    eps = 1e-9
    for x0, y0, x1, y1 in _WALLS + _FURNITURE:
        cs = (xc >= x0 - eps) & (xc <= x1 + eps)
        rs = (yc >= y0 - eps) & (yc <= y1 + eps)
        occ[np.ix_(rs, cs)] = True
    yy, xx = np.meshgrid(yc, xc, indexing="ij")
    for px, py, pr in _PILLARS:
        occ |= (xx - px) ** 2 + (yy - py) ** 2 <= pr * pr + eps
    return OccupancyGrid.from_array(occ, res, LAB_ORIGIN)


def write_lab(folder=None) -> Path:
    """Write ``lab.yaml`` + ``lab.pgm`` into ``folder`` (default: this file's folder)."""
    folder = MAPS_DIR if folder is None else Path(folder)
    return build_lab_grid().to_ros_yaml(folder / "lab.yaml")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="output folder (default: the package's maps folder)")
    args = parser.parse_args(argv)
    path = write_lab(args.out)
    print(f"wrote {path} and {path.with_suffix('.pgm')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
