"""Maps of the envs and their per-grid caches: the lab, the crossing room, ROS maps, inflations.

The grids returned here are shared and read-only (``occupied`` is not writeable); the
env, the renderer and the scenario generators all load maps through this module.

* :func:`lab_map` -- the paper's 10 m x 7 m lab (``lab.yaml`` beside this file, written
  by ``scripts/make_lab.py``), loaded once.
* :func:`crossing_map` -- the 10 m x 6 m room of the ``"crossing"`` scenario, built once.
* :func:`open_map` -- the open square floor of the CrowdNav scenarios (border walls only), built
  once per size (:mod:`astarlab.envs.maps.open_space`).
* :func:`random_map` -- a procedural floor (corridor, rooms, doors, clutter) of the
  ``"random"`` scenario, from a seeded generator (:mod:`astarlab.envs.maps.floor`).
* :func:`ros_map` -- any ROS ``map_server`` YAML, cached per (resolved path, mtime, size)
  of the YAML and of its image.
* :func:`grid_cache` -- a dict of derived data for one grid object (inflations, components,
  distance fields, ...), dropped when the grid is garbage-collected.
* :func:`inflated` -- ``grid.inflate(radius)``, cached per grid object.
* :func:`free_components` -- the connected parts of the free space after inflation, cached.

Importing this module is cheap (numpy only); the planners load on first use.
"""

from __future__ import annotations

import weakref
from pathlib import Path

import numpy as np

from .floor import random_map
from .open_space import open_map

__all__ = [
    "crossing_map",
    "free_components",
    "freeze",
    "grid_cache",
    "inflated",
    "lab_map",
    "open_map",
    "random_map",
    "ros_map",
]

_LAB_GRID = None
_CROSSING_GRID = None
_ROS_GRIDS: dict = {}
# per-grid derived data (inflations, components, people's coarse grid), keyed by id(grid);
# OccupancyGrid defines __eq__ and so is unhashable, hence ids plus a finalizer.
_CACHE: dict[int, tuple[weakref.ref, dict]] = {}


def freeze(grid):
    """Make ``grid.occupied`` read-only (shared grids); returns ``grid``."""
    grid.occupied.flags.writeable = False
    return grid


def lab_map():
    """The lab's :class:`~astarlab.planners.OccupancyGrid` (loaded once; arrays read-only)."""
    global _LAB_GRID
    if _LAB_GRID is None:
        from astarlab.planners import OccupancyGrid

        path = Path(__file__).resolve().parent / "lab.yaml"
        _LAB_GRID = freeze(OccupancyGrid.from_ros_yaml(path))
    return _LAB_GRID


def _file_key(path: Path) -> tuple:
    """``(resolved path, mtime in ns, size)`` of ``path`` (raises ``OSError``)."""
    st = path.stat()
    return (str(path.resolve()), st.st_mtime_ns, st.st_size)


def _image_key(yaml_path: Path) -> tuple | None:
    """:func:`_file_key` of the image the YAML names, or ``None`` when the YAML or the image
    cannot be read (the loader then raises its own error)."""
    import yaml

    try:
        meta = yaml.safe_load(yaml_path.read_text())
        image = Path(str(meta["image"]))
        if not image.is_absolute():
            image = yaml_path.parent / image
        return _file_key(image)
    except Exception:  # noqa: BLE001 -- any unreadable YAML / image: the loader names it
        return None


def ros_map(path_str: str):
    """The ROS ``map_server`` map at ``path_str`` (a YAML path; ``~`` expanded), cached per
    (resolved path, modification time, size) of both the YAML and the image it names, so
    rewriting either reloads the map -- at most 9 maps, then the cache is cleared.

    Raises ``ValueError`` (``"scenario 'ros:<path>': ..."``) when the YAML or its image
    cannot be read."""
    from astarlab.planners import OccupancyGrid

    path = Path(path_str).expanduser()
    try:
        key = (_file_key(path), _image_key(path))
    except OSError as exc:
        raise ValueError(f"scenario 'ros:{path_str}': cannot read the map YAML ({exc})") from exc
    grid = _ROS_GRIDS.get(key)
    if grid is None:
        try:
            grid = OccupancyGrid.from_ros_yaml(path)
        except (OSError, ValueError) as exc:
            raise ValueError(f"scenario 'ros:{path_str}': unreadable map: {exc}") from exc
        grid = freeze(grid)
        if key[1] is not None:  # an image this module could not stat is never cached
            if len(_ROS_GRIDS) > 8:
                _ROS_GRIDS.clear()
            grid = _ROS_GRIDS.setdefault(key, grid)
    return grid


def grid_cache(grid) -> dict:
    """The cache dict of derived data for ``grid`` (this grid object; dropped with it)."""
    key = id(grid)
    hit = _CACHE.get(key)
    if hit is not None and hit[0]() is grid:
        return hit[1]
    c: dict = {}
    _CACHE[key] = (weakref.ref(grid), c)
    weakref.finalize(grid, _CACHE.pop, key, None)
    return c


def inflated(grid, radius: float):
    """``grid.inflate(radius)``, cached per grid object (read-only result)."""
    c = grid_cache(grid)
    key = ("inflate", round(float(radius), 9))
    if key not in c:
        c[key] = freeze(grid.inflate(radius))
    return c[key]


def free_components(grid, radius: float):
    """``(labels, sizes)``: 4-connected labels (0 = occupied) of the free cells of ``grid``
    inflated by ``radius``, and each label's cell count (``sizes[0] = 0``); cached.

    4-connectivity equals 8-connectivity without corner cutting (the rule of
    :func:`astarlab.planners.geodesic_distance`): a diagonal step through two free
    orthogonal neighbours is two straight steps.
    """
    from scipy import ndimage

    c = grid_cache(grid)
    key = ("labels", round(float(radius), 9))
    if key not in c:
        g = inflated(grid, radius)
        labels, n = ndimage.label(~g.occupied)
        sizes = np.bincount(labels.ravel(), minlength=n + 1)
        sizes[0] = 0
        c[key] = (labels, sizes)
    return c[key]


def crossing_map():
    """The 10 m x 6 m crossing room (0.05 m cells, origin (-5, -3)): walls, shelves and
    cabinets along the walls and two pillars well off the robot's route."""
    global _CROSSING_GRID
    if _CROSSING_GRID is None:
        from astarlab.planners import OccupancyGrid

        res = 0.05
        H, W = 120, 200
        ox, oy = -5.0, -3.0
        xc = ox + (np.arange(W) + 0.5) * res
        yc = oy + (np.arange(H) + 0.5) * res
        occ = np.zeros((H, W), dtype=bool)
        rects = [
            (-5.0, -3.0, 5.0, -2.9),
            (-5.0, 2.9, 5.0, 3.0),
            (-5.0, -3.0, -4.9, 3.0),
            (4.9, -3.0, 5.0, 3.0),
            (-4.9, 2.6, -2.6, 2.9),  # shelves on the north wall
            (2.2, 2.6, 4.9, 2.9),
            (-4.9, -2.9, -3.4, -2.6),  # cabinets on the south wall
            (2.8, -2.9, 4.9, -2.6),
            (-4.9, -1.2, -4.6, -0.6),  # radiators by the robot's start
            (-4.9, 0.6, -4.6, 1.2),
        ]
        for x0, y0, x1, y1 in rects:
            occ[np.ix_((yc >= y0 - 1e-9) & (yc <= y1 + 1e-9), (xc >= x0 - 1e-9) & (xc <= x1 + 1e-9))] = True
        yy, xx = np.meshgrid(yc, xc, indexing="ij")
        for px, py, pr in ((-2.5, -1.6, 0.2), (3.2, 1.2, 0.2)):
            occ |= (xx - px) ** 2 + (yy - py) ** 2 <= pr * pr
        _CROSSING_GRID = freeze(OccupancyGrid.from_array(occ, res, (ox, oy)))
    return _CROSSING_GRID
