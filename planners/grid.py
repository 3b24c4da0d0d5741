"""Occupancy grids: the map every planner, the simulator and the agents share.

An :class:`OccupancyGrid` is a boolean array ``occupied[row, col]`` with a
``resolution`` (metres per cell) and an ``origin`` (world x, y of the lower-left
corner of cell ``[0, 0]``). Row 0 is the map's lowest y, column 0 its lowest x, so
cell ``(r, c)`` covers ``[ox + c*res, ox + (c+1)*res) x [oy + r*res, oy + (r+1)*res)``.

Readers:

* :meth:`OccupancyGrid.from_ros_yaml` -- ROS ``map_server`` YAML + PGM (P5 or P2;
  other image formats through Pillow). Thresholding follows Nav2's map_server:
  ``p = (255 - v) / 255`` (``p = v / 255`` when ``negate: 1``); occupied if
  ``p > occupied_thresh``, free if ``p < free_thresh``, unknown otherwise -- the strict
  comparisons of Nav2's ``map_io.cpp`` (and ROS 1 map_server), so a pixel exactly on a
  threshold is unknown.
* :meth:`OccupancyGrid.from_movingai` -- Moving AI ``.map`` files (resolution 1,
  origin (0, 0), row r is the file's r-th map line, column = x).
* :meth:`OccupancyGrid.from_array`.

The paper's "binarized and corroded" map (Section 3) is :meth:`OccupancyGrid.inflate`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _mapfiles as MF
from ._mapfiles import GridFormatError
from .checks import check_choice, check_number

__all__ = ["INFLATION_KERNELS", "GridFormatError", "OccupancyGrid"]

#: The kernels :meth:`OccupancyGrid.inflate` grows obstacles by.
INFLATION_KERNELS = ("disc", "square")

# Moving AI terrain characters (movingai.com benchmark formats).
_MOVINGAI_PASSABLE = frozenset(".GS")
_MOVINGAI_BLOCKED = frozenset("@OTW")

# Pixel values written by to_ros_yaml (the values ROS map_saver writes).
_PGM_OCCUPIED = 0
_PGM_FREE = 254
_PGM_UNKNOWN = 205


@dataclass(eq=False)
class OccupancyGrid:
    """A 2-D occupancy grid.

    Attributes:
        occupied: ``bool`` array ``[row, col]``; ``True`` is an obstacle.
        resolution: metres (world units) per cell, > 0.
        origin: world ``(x, y)`` of the lower-left corner of cell ``[0, 0]``.
        unknown: optional ``bool`` mask of cells the source map marked unknown
            (kept for bookkeeping and round trips; whether they count as occupied is
            already decided in ``occupied``).
        origin_yaw: the yaw of a ROS map's origin (kept for round trips; the grid
            itself is axis-aligned, as in Nav2's costmaps).
    """

    occupied: np.ndarray
    resolution: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)
    unknown: np.ndarray | None = None
    origin_yaw: float = 0.0
    source: str | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.occupied = _as_mask(self.occupied, "occupied")
        self.resolution = _grid_number("resolution", self.resolution, minimum=0, strict=True)
        self.origin = _origin_pair(self.origin)
        self.origin_yaw = _grid_number("origin_yaw", self.origin_yaw)
        if self.unknown is not None:
            unk = _as_mask(self.unknown, "unknown")
            if unk.shape != self.occupied.shape:
                raise GridFormatError(
                    f"unknown mask shape {unk.shape} does not match occupied shape {self.occupied.shape}"
                )
            self.unknown = unk

    # ------------------------------------------------------------------ basics
    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return self.occupied.shape  # type: ignore[return-value]

    @property
    def height(self) -> int:
        """Number of rows."""
        return self.occupied.shape[0]

    @property
    def width(self) -> int:
        """Number of columns."""
        return self.occupied.shape[1]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """World bounds ``(xmin, xmax, ymin, ymax)`` (matplotlib ``imshow`` order)."""
        ox, oy = self.origin
        return (ox, ox + self.width * self.resolution, oy, oy + self.height * self.resolution)

    @property
    def free(self) -> np.ndarray:
        """``bool`` array of free cells (the complement of ``occupied``)."""
        return ~self.occupied

    def copy(self) -> OccupancyGrid:
        return OccupancyGrid(
            self.occupied.copy(),
            self.resolution,
            self.origin,
            None if self.unknown is None else self.unknown.copy(),
            self.origin_yaw,
            self.source,
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OccupancyGrid):
            return NotImplemented
        return (
            self.shape == other.shape
            and self.resolution == other.resolution
            and self.origin == other.origin
            and bool(np.array_equal(self.occupied, other.occupied))
        )

    def __repr__(self) -> str:
        n_occ = int(self.occupied.sum())
        return (
            f"OccupancyGrid(shape={self.shape}, resolution={self.resolution}, origin={self.origin}, "
            f"occupied={n_occ}/{self.occupied.size})"
        )

    # ----------------------------------------------------- coordinate transforms
    def in_bounds(self, cell) -> bool:
        """Whether ``cell = (row, col)`` lies inside the grid."""
        r, c = int(cell[0]), int(cell[1])
        return 0 <= r < self.height and 0 <= c < self.width

    def is_free(self, cell) -> bool:
        """Whether ``cell = (row, col)`` is inside the grid and not occupied."""
        return self.in_bounds(cell) and not bool(self.occupied[int(cell[0]), int(cell[1])])

    def world_to_cell(self, xy) -> np.ndarray:
        """World ``(x, y)`` (or an ``N x 2`` array) to integer cells ``(row, col)``.

        No bounds check: a point outside the map gives a cell outside the grid
        (test it with :meth:`in_bounds`).
        """
        p = np.asarray(xy, dtype=float)
        col = np.floor((p[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((p[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([row, col], axis=-1)

    def cell_to_world(self, cell) -> np.ndarray:
        """Cells ``(row, col)`` (or an ``N x 2`` array) to world ``(x, y)`` of the cell centres."""
        c = np.asarray(cell, dtype=float)
        x = self.origin[0] + (c[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (c[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_array(
        cls,
        occupied,
        resolution: float = 1.0,
        origin: tuple[float, float] = (0.0, 0.0),
        unknown=None,
        *,
        threshold: float | None = None,
    ) -> OccupancyGrid:
        """Build a grid from an array indexed ``[row, col]`` (row 0 = lowest y).

        ``occupied`` is a ``bool`` array, or a numeric one holding only 0 and 1 (1 = obstacle).
        Any other numeric map (occupancy probabilities, costs, pixel values) needs an explicit
        ``threshold``: a cell is occupied where its value is ``> threshold``. NaN is rejected either
        way; so are non-numeric arrays. ``GridFormatError`` names the argument and the first bad cell.
        """
        if threshold is not None:
            t = _grid_number("threshold", threshold)
            values = _numeric_array(occupied, "occupied")
            occupied = values > t
        return cls(occupied, resolution, origin, unknown)

    @classmethod
    def from_movingai(cls, path) -> OccupancyGrid:
        """Read a Moving AI ``.map`` file.

        Passable: ``.`` ``G`` ``S``; blocked: ``@`` ``O`` ``T`` ``W``. CRLF line endings and
        trailing blanks are tolerated. Resolution 1, origin (0, 0); row r is the file's r-th map line
        and column c its c-th character, so a ``.scen`` problem ``(x, y)`` is cell ``(y, x)``.
        (Note the rows therefore run downwards in the file's picture.) Exactly ``height`` map lines
        of exactly ``width`` characters must follow the ``map`` line (blank lines may end the file);
        ``GridFormatError`` names the file and the line otherwise.
        """
        path = Path(path)
        text = MF.read_text(path)
        lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
        h, w, i = MF.movingai_header(path, lines)
        body = [ln.rstrip(" \t") for ln in lines[i:]]
        while body and not body[-1]:
            body.pop()  # blank lines ending the file
        if len(body) < h:
            raise GridFormatError(
                f"{path}: map data shorter than width x height ({w} x {h}): {len(body)} rows of {h}"
            )
        if len(body) > h:
            raise GridFormatError(
                f"{path}: line {i + h + 1} holds more map data than the header's height {h} "
                f"({len(body) - h} extra lines)"
            )
        rows = body
        for k, row in enumerate(rows):
            if len(row) != w:
                raise GridFormatError(
                    f"{path}: line {i + k + 1} (map row {k}) has {len(row)} characters, the header's "
                    f"width is {w}"
                )
        chars = np.array([list(r) for r in rows])
        bad = ~np.isin(chars, list(_MOVINGAI_PASSABLE | _MOVINGAI_BLOCKED))
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise GridFormatError(
                f"{path}: unknown terrain character {str(chars[r, c])!r} on line {i + r + 1} (row {r}, "
                f"column {c}); valid: {''.join(sorted(_MOVINGAI_PASSABLE | _MOVINGAI_BLOCKED))}"
            )
        occupied = np.isin(chars, list(_MOVINGAI_BLOCKED))
        return cls(occupied, 1.0, (0.0, 0.0), source=str(path))

    @classmethod
    def from_ros_yaml(cls, path, unknown: str = "occupied") -> OccupancyGrid:
        """Read a ROS ``map_server`` map (YAML + image).

        Args:
            path: the YAML file. Its ``image`` is resolved relative to the YAML's folder.
            unknown: ``"occupied"`` (default, the safe choice for planning) or ``"free"``:
                what unknown cells become in ``occupied``. The mask is kept in ``unknown``.

        Keys: ``image``, ``resolution``, ``origin [x, y, yaw]`` (of the lower-left pixel),
        ``negate``, ``occupied_thresh``, ``free_thresh``, optional ``mode`` (``trinary``
        by default; ``scale`` is thresholded the same way; ``raw`` reads pixel values
        as occupancy percent, 0..100, anything else unknown). As in map_server, ``negate`` is 0 or
        1 (or a YAML bool); a missing ``negate`` / ``occupied_thresh`` / ``free_thresh`` takes
        map_saver's value (0, 0.65, 0.196). The grid is axis-aligned, so the origin's yaw must be 0
        (map_server's documentation notes that much of ROS ignores it; here it would misplace
        every cell). A key that is a near-miss of one of these (``ocupied_thresh``) is an error, other
        extra keys are ignored. Every fault raises ``GridFormatError`` (``FileNotFoundError`` for a
        missing file) naming the file, the key and what was expected.
        """
        if unknown not in ("occupied", "free"):
            raise ValueError(f"unknown must be 'occupied' or 'free', got {unknown!r}")
        path = Path(path)
        meta, resolution, origin, negate, occ_t, free_t, mode = MF.ros_meta(path, MF.read_text(path))
        image_path = Path(meta["image"])
        if not image_path.is_absolute():
            image_path = path.parent / image_path
        if image_path.is_dir():
            raise GridFormatError(
                f"{path}: 'image' must name an image file, got {meta['image']!r}, which is a directory"
            )
        pixels, maxval = MF.read_image(image_path)  # top row first
        occ_img, unk_img = MF.ros_classify(pixels, maxval, mode, negate, occ_t, free_t)
        # Image row 0 is the map's highest y: flip so that grid row 0 is the lowest.
        occ_grid = np.flipud(occ_img)
        unk_grid = np.flipud(unk_img)
        occupied = occ_grid | unk_grid if unknown == "occupied" else occ_grid
        grid = cls(occupied, resolution, (origin[0], origin[1]), unk_grid, origin[2])
        grid.source = str(path)
        return grid

    # ----------------------------------------------------------------- writing
    def to_ros_yaml(self, path, image: str | None = None) -> Path:
        """Write the grid as a ROS ``map_server`` YAML + P5 PGM (``map_saver`` values).

        Occupied cells are written 0, free 254, cells of the ``unknown`` mask 205, with
        ``occupied_thresh 0.65`` and ``free_thresh 0.196`` -- so reading the file back
        with the same ``unknown=`` policy gives an identical grid. Returns the YAML path.
        """
        path = Path(path)
        if path.suffix.lower() not in (".yaml", ".yml"):
            raise ValueError(f"{path}: the map file must end in .yaml")
        image = image or path.with_suffix(".pgm").name
        img = np.full(self.shape, _PGM_FREE, dtype=np.uint8)
        img[self.occupied] = _PGM_OCCUPIED
        if self.unknown is not None:
            img[self.unknown] = _PGM_UNKNOWN
        img = np.flipud(img)
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path.parent / image, "wb") as f:
            f.write(f"P5\n# written by astarlab\n{self.width} {self.height}\n255\n".encode("ascii"))
            f.write(np.ascontiguousarray(img).tobytes())
        text = (
            f"image: {image}\n"
            f"mode: trinary\n"
            f"resolution: {self.resolution!r}\n"
            f"origin: [{self.origin[0]!r}, {self.origin[1]!r}, {self.origin_yaw!r}]\n"
            f"negate: 0\n"
            f"occupied_thresh: 0.65\n"
            f"free_thresh: 0.196\n"
        )
        path.write_text(text)
        return path

    # ---------------------------------------------------------- map processing
    def distance_field(self) -> np.ndarray:
        """Euclidean distance (world units) from each cell centre to the nearest occupied cell centre.

        Exact (scipy's Euclidean distance transform). Occupied cells are 0; a grid with no
        obstacle gives ``inf`` everywhere.
        """
        from scipy import ndimage

        if not self.occupied.any():
            return np.full(self.shape, np.inf)
        return ndimage.distance_transform_edt(~self.occupied) * self.resolution

    def inflate(self, radius_m: float, *, distance: np.ndarray | None = None,
                kernel: str = "disc") -> OccupancyGrid:
        """The paper's "binarized and corroded" map: grow obstacles by ``radius_m``.

        ``kernel="disc"`` (the default): every cell whose centre lies within ``radius_m``
        (inclusive) of the centre of an occupied cell becomes occupied -- an exact Euclidean
        disc, via the distance transform; the configuration-space obstacle of a round robot.
        ``kernel="square"``: within ``radius_m`` along both axes (the Chebyshev distance, via the
        chessboard distance transform) -- what eroding the free space with a square kernel
        gives (OpenCV's ``erode`` default is a 3 x 3 square). It grows corners diagonally by up to
        sqrt(2) times the radius; its corners stay square, where the disc rounds them into
        polygons of cell-sized facets, at each of which a path hugging the corner bends.
        ``radius_m = 0`` returns a copy. The ``unknown`` mask is kept. ``distance`` may pass
        this grid's :meth:`distance_field` when the caller already has it (disc only), so the
        transform is not computed twice.
        """
        radius_m = check_number("inflation radius", radius_m, minimum=0)
        check_choice("inflation kernel", kernel, INFLATION_KERNELS, what="kernels")
        if distance is not None and kernel != "disc":
            raise ValueError(f"a precomputed distance field is Euclidean: it cannot serve kernel {kernel!r}")
        out = self.copy()
        if radius_m == 0 or not self.occupied.any():
            return out
        if kernel == "square":
            from scipy import ndimage

            steps = ndimage.distance_transform_cdt(~self.occupied, metric="chessboard")
            out.occupied = steps * self.resolution <= radius_m + 1e-9 * max(1.0, radius_m)
            return out
        if distance is None:
            dist = self.distance_field()
        else:
            dist = np.asarray(distance)
            if dist.shape != self.shape:
                raise ValueError(f"distance field shape {dist.shape} does not match the grid's {self.shape}")
        # Distances are sqrt of integers times resolution; a tiny tolerance keeps
        # "exactly on the circle" inclusive despite float rounding.
        out.occupied = dist <= radius_m + 1e-9 * max(1.0, radius_m)
        return out


# --------------------------------------------------------------------- helpers
def _grid_number(name: str, value, **bounds) -> float:
    try:
        return check_number(name, value, **bounds)
    except ValueError as exc:
        raise GridFormatError(str(exc)) from None


def _origin_pair(origin) -> tuple[float, float]:
    """``origin`` as a pair of finite floats; ``GridFormatError`` otherwise."""
    try:
        pair = tuple(origin)
    except TypeError:
        pair = ()
    if len(pair) != 2:
        raise GridFormatError(f"origin must be an (x, y) pair of finite numbers, got {origin!r}")
    return (_grid_number("origin x", pair[0]), _grid_number("origin y", pair[1]))


def _numeric_array(values, name: str) -> np.ndarray:
    """``values`` as a bool or numeric array without NaN; ``GridFormatError`` names ``name``."""
    arr = np.asarray(values)
    if arr.dtype != np.bool_ and not (np.issubdtype(arr.dtype, np.integer)
                                      or np.issubdtype(arr.dtype, np.floating)):
        raise GridFormatError(f"{name} must be a bool or numeric array, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.floating):
        nan = np.isnan(arr)
        if nan.any():
            where = tuple(int(v) for v in np.argwhere(nan)[0])
            raise GridFormatError(
                f"{name} holds NaN (first at index {where}); a map cell is 0/1 or True/False"
            )
    return arr


def _as_mask(values, name: str) -> np.ndarray:
    """A C-contiguous ``bool`` mask from a bool array or one of only 0s and 1s (no truthiness:
    ``0.1`` or NaN is an error, not an obstacle)."""
    arr = np.asarray(values)
    if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
        raise GridFormatError(f"{name} must be a non-empty 2-D array, got shape {arr.shape}")
    if arr.dtype != np.bool_:
        arr = _numeric_array(arr, name)
        bad = (arr != 0) & (arr != 1)
        if bad.any():
            where = tuple(int(v) for v in np.argwhere(bad)[0])
            raise GridFormatError(
                f"{name} must hold only 0/1 or True/False, got {arr[where].item()!r} at index {where} "
                f"(for a numeric map pass threshold= to OccupancyGrid.from_array)"
            )
    return np.ascontiguousarray(arr, dtype=bool)
