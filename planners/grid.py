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

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["GridFormatError", "OccupancyGrid"]

# Moving AI terrain characters (movingai.com benchmark formats).
_MOVINGAI_PASSABLE = frozenset(".GS")
_MOVINGAI_BLOCKED = frozenset("@OTW")

# Pixel values written by to_ros_yaml (the values ROS map_saver writes).
_PGM_OCCUPIED = 0
_PGM_FREE = 254
_PGM_UNKNOWN = 205


class GridFormatError(ValueError):
    """A map file (or map array) is malformed; the message names the file and the fault."""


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
        occ = np.asarray(self.occupied)
        if occ.ndim != 2 or occ.shape[0] == 0 or occ.shape[1] == 0:
            raise GridFormatError(f"occupied must be a non-empty 2-D array, got shape {occ.shape}")
        self.occupied = np.ascontiguousarray(occ, dtype=bool)
        res = float(self.resolution)
        if not math.isfinite(res) or res <= 0:
            raise GridFormatError(f"resolution must be a positive finite number, got {self.resolution!r}")
        self.resolution = res
        ox, oy = (float(v) for v in self.origin)
        if not (math.isfinite(ox) and math.isfinite(oy)):
            raise GridFormatError(f"origin must be finite, got {self.origin!r}")
        self.origin = (ox, oy)
        if self.unknown is not None:
            unk = np.ascontiguousarray(self.unknown, dtype=bool)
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
    ) -> OccupancyGrid:
        """Build a grid from a boolean-like array indexed ``[row, col]`` (row 0 = lowest y)."""
        return cls(np.asarray(occupied).astype(bool), resolution, tuple(origin), unknown)

    @classmethod
    def from_movingai(cls, path) -> OccupancyGrid:
        """Read a Moving AI ``.map`` file.

        Passable: ``.`` ``G`` ``S``; blocked: ``@`` ``O`` ``T`` ``W``. CRLF line endings are
        tolerated. Resolution 1, origin (0, 0); row r is the file's r-th map line and
        column c its c-th character, so a ``.scen`` problem ``(x, y)`` is cell ``(y, x)``.
        (Note the rows therefore run downwards in the file's picture.)
        """
        path = Path(path)
        text = _read_text(path)
        lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
        header: dict[str, str] = {}
        i = 0
        while i < len(lines):
            line = lines[i].strip()
            i += 1
            if not line:
                continue
            if line.lower() == "map":
                break
            parts = line.split()
            if len(parts) != 2:
                raise GridFormatError(f"{path}: malformed header line {i}: {line!r}")
            header[parts[0].lower()] = parts[1]
        else:
            raise GridFormatError(f"{path}: no 'map' line ends the header")
        for key in ("height", "width"):
            if key not in header:
                raise GridFormatError(f"{path}: header lacks '{key}'")
        try:
            h, w = int(header["height"]), int(header["width"])
        except ValueError as exc:
            raise GridFormatError(f"{path}: height/width are not integers: {header}") from exc
        if h <= 0 or w <= 0:
            raise GridFormatError(f"{path}: height and width must be positive, got {h} x {w}")
        rows = lines[i : i + h]
        if len(rows) < h or any(len(r) < w for r in rows):
            got = sum(1 for r in rows if len(r) >= w)
            raise GridFormatError(
                f"{path}: map data shorter than width x height ({w} x {h}): {got} full rows"
            )
        chars = np.array([list(r[:w]) for r in rows])
        bad = ~np.isin(chars, list(_MOVINGAI_PASSABLE | _MOVINGAI_BLOCKED))
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise GridFormatError(
                f"{path}: unknown terrain character {str(chars[r, c])!r} at row {r}, column {c}"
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
        as occupancy percent, 0..100, anything else unknown).
        """
        if unknown not in ("occupied", "free"):
            raise ValueError(f"unknown must be 'occupied' or 'free', got {unknown!r}")
        path = Path(path)
        meta, resolution, origin, negate, occ_t, free_t, mode = _ros_meta(path, _read_text(path))
        image_path = Path(str(meta["image"]))
        if not image_path.is_absolute():
            image_path = path.parent / image_path
        pixels, maxval = _read_image(image_path)  # top row first
        occ_img, unk_img = _ros_classify(pixels, maxval, mode, negate, occ_t, free_t)
        # Image row 0 is the map's highest y: flip so that grid row 0 is the lowest.
        occ_grid = np.flipud(occ_img)
        unk_grid = np.flipud(unk_img)
        occupied = occ_grid | unk_grid if unknown == "occupied" else occ_grid
        grid = cls(
            occupied, resolution, (origin[0], origin[1]), unk_grid, origin[2] if len(origin) > 2 else 0.0
        )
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

    def inflate(self, radius_m: float, *, distance: np.ndarray | None = None) -> OccupancyGrid:
        """The paper's "binarized and corroded" map: grow obstacles by ``radius_m``.

        Every cell whose centre lies within ``radius_m`` (inclusive) of the centre of an
        occupied cell becomes occupied -- an exact Euclidean disc, via the distance
        transform. ``radius_m = 0`` returns a copy. The ``unknown`` mask is kept.
        ``distance`` may pass this grid's :meth:`distance_field` when the caller already
        has it, so the transform is not computed twice.
        """
        radius_m = float(radius_m)
        if not math.isfinite(radius_m) or radius_m < 0:
            raise ValueError(f"inflation radius must be a non-negative finite number, got {radius_m}")
        out = self.copy()
        if radius_m == 0 or not self.occupied.any():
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
def _read_text(path: Path) -> str:
    if not path.exists():
        raise FileNotFoundError(f"{path}: map file not found")
    if not path.is_file():
        raise GridFormatError(f"{path}: not a regular file")
    try:
        return path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise GridFormatError(f"{path}: not a text file ({exc})") from exc


def _pgm_tokens(data: bytes, path: Path, count: int) -> tuple[list[bytes], int]:
    """Read ``count`` whitespace-separated header tokens, skipping ``#`` comments.

    Returns the tokens and the offset just past the single whitespace byte that ends the
    last one (the start of P5 raster data).
    """
    tokens: list[bytes] = []
    i, n = 0, len(data)
    while len(tokens) < count:
        while i < n and data[i : i + 1].isspace():
            i += 1
        if i >= n:
            raise GridFormatError(f"{path}: PGM header ends early (found {len(tokens)} of {count} fields)")
        if data[i : i + 1] == b"#":
            while i < n and data[i : i + 1] not in (b"\n", b"\r"):
                i += 1
            continue
        j = i
        while j < n and not data[j : j + 1].isspace() and data[j : j + 1] != b"#":
            j += 1
        tokens.append(data[i:j])
        i = j
    return tokens, i + 1


def _read_image(path: Path) -> tuple[np.ndarray, int]:
    """Read a map image as a 2-D array (top row first) and its maximum value."""
    if not path.exists():
        raise FileNotFoundError(f"{path}: map image not found (named by the YAML's 'image')")
    data = path.read_bytes()
    magic = data[:2]
    if magic in (b"P5", b"P2"):
        tokens, offset = _pgm_tokens(data, path, 4)
        try:
            w, h, maxval = int(tokens[1]), int(tokens[2]), int(tokens[3])
        except ValueError as exc:
            raise GridFormatError(f"{path}: malformed PGM header {tokens!r}") from exc
        if w <= 0 or h <= 0 or not 0 < maxval < 65536:
            raise GridFormatError(f"{path}: bad PGM size or maxval: {w} x {h}, maxval {maxval}")
        if magic == b"P5":
            dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
            need = w * h * dtype.itemsize
            raster = data[offset : offset + need]
            if len(raster) < need:
                raise GridFormatError(
                    f"{path}: PGM data shorter than width x height ({w} x {h}): {len(raster)} of {need} bytes"
                )
            pixels = np.frombuffer(raster, dtype=dtype).reshape(h, w).astype(np.int64)
        else:
            body = data[offset - 1 :]
            # Strip comments from the ASCII body too.
            lines = [ln.split(b"#", 1)[0] for ln in body.splitlines()]
            try:
                values = np.array(b" ".join(lines).split(), dtype=np.int64)
            except ValueError as exc:
                raise GridFormatError(f"{path}: P2 data holds a non-integer value") from exc
            if values.size < w * h:
                raise GridFormatError(
                    f"{path}: PGM data shorter than width x height ({w} x {h}): {values.size} values"
                )
            pixels = values[: w * h].reshape(h, w)
        if pixels.max(initial=0) > maxval:
            raise GridFormatError(f"{path}: pixel value above maxval {maxval}")
        return pixels, maxval
    try:
        from PIL import Image
    except ImportError as exc:  # pragma: no cover - pillow ships with matplotlib
        raise GridFormatError(f"{path}: not a PGM (P5/P2) image and Pillow is unavailable") from exc
    try:
        with Image.open(os.fspath(path)) as im:
            if im.mode in ("RGBA", "LA"):
                im = im.convert("LA")
                arr = np.asarray(im)[..., 0]
            else:
                arr = np.asarray(im.convert("L"))
    except Exception as exc:
        raise GridFormatError(f"{path}: unreadable map image ({exc})") from exc
    return arr.astype(np.int64), 255


def _ros_meta(path: Path, text: str):
    """The checked keys of a map_server YAML: ``(meta, resolution, origin, negate, occupied_thresh,
    free_thresh, mode)``; ``GridFormatError`` names the file and the fault."""
    import yaml

    try:
        meta = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise GridFormatError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(meta, dict):
        raise GridFormatError(f"{path}: expected a YAML mapping of map_server keys")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise GridFormatError(f"{path}: missing key '{key}'")
    if not meta["image"]:
        raise GridFormatError(f"{path}: 'image' names no file")
    try:
        resolution = float(meta["resolution"])
        origin = [float(v) for v in meta["origin"]]
    except (TypeError, ValueError) as exc:
        raise GridFormatError(f"{path}: resolution/origin are not numbers: {exc}") from exc
    if len(origin) not in (2, 3):
        raise GridFormatError(f"{path}: origin must be [x, y, yaw], got {meta['origin']!r}")
    if not math.isfinite(resolution) or resolution <= 0:
        raise GridFormatError(f"{path}: resolution must be positive, got {resolution}")
    negate = int(meta.get("negate", 0))
    if negate not in (0, 1):
        raise GridFormatError(f"{path}: negate must be 0 or 1, got {negate}")
    occ_t = float(meta.get("occupied_thresh", 0.65))
    free_t = float(meta.get("free_thresh", 0.196))
    for name, val in (("occupied_thresh", occ_t), ("free_thresh", free_t)):
        if not 0.0 <= val <= 1.0:
            raise GridFormatError(f"{path}: {name} must lie in [0, 1], got {val}")
    if free_t > occ_t:
        raise GridFormatError(f"{path}: free_thresh {free_t} exceeds occupied_thresh {occ_t}")
    mode = str(meta.get("mode", "trinary")).lower()
    if mode not in ("trinary", "scale", "raw"):
        raise GridFormatError(f"{path}: unknown mode {mode!r} (trinary, scale or raw)")
    return meta, resolution, origin, negate, occ_t, free_t, mode


def _ros_classify(pixels, maxval, mode, negate, occ_t, free_t):
    """The occupied and unknown masks of a map_server image (top row first), as Nav2's map_io reads it."""
    if mode == "raw":
        valid = pixels <= 100
        occ_img = valid & (pixels > occ_t * 100.0)
        free_img = valid & ~occ_img & (pixels < free_t * 100.0)
        unk_img = ~(occ_img | free_img)
    else:
        p = pixels.astype(np.float64) / maxval
        if not negate:
            p = 1.0 - p
        # Nav2 map_io.cpp: `occupied_thresh < occ` -> occupied, `occ < free_thresh` -> free.
        occ_img = p > occ_t
        free_img = (~occ_img) & (p < free_t)
        unk_img = ~(occ_img | free_img)
    return occ_img, unk_img
