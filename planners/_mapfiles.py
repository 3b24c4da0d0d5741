"""The map file formats behind :class:`~astarlab.planners.grid.OccupancyGrid`'s readers (private to
``planners``): text and PGM (P5/P2, other formats through Pillow) reading, the checked keys of a
ROS ``map_server`` YAML and its pixel classification, the header of a Moving AI ``.map`` file.

Every fault raises :class:`GridFormatError` (``FileNotFoundError`` for a missing file) naming the
file, the key or line, and what was expected.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .checks import check_number

__all__ = ["ROS_KEYS", "GridFormatError", "check_ros_keys", "movingai_header", "pgm_tokens", "read_image",
           "read_text", "ros_classify", "ros_meta", "ros_origin", "yaml_number"]


class GridFormatError(ValueError):
    """A map file (or map array) is malformed; the message names the file and the fault."""


def read_text(path: Path) -> str:
    if not path.exists():
        raise FileNotFoundError(f"{path}: map file not found")
    if not path.is_file():
        raise GridFormatError(f"{path}: not a regular file")
    try:
        return path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise GridFormatError(f"{path}: not a text file ({exc})") from exc


def pgm_tokens(data: bytes, path: Path, count: int) -> tuple[list[bytes], int]:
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


def read_image(path: Path) -> tuple[np.ndarray, int]:
    """Read a map image as a 2-D array (top row first) and its maximum value."""
    if not path.exists():
        raise FileNotFoundError(f"{path}: map image not found (named by the YAML's 'image')")
    data = path.read_bytes()
    magic = data[:2]
    if magic in (b"P5", b"P2"):
        tokens, offset = pgm_tokens(data, path, 4)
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
            if values.size != w * h:
                what = "shorter" if values.size < w * h else "longer"
                raise GridFormatError(
                    f"{path}: PGM data {what} than width x height ({w} x {h}): {values.size} values"
                )
            if values.min(initial=0) < 0:
                raise GridFormatError(f"{path}: P2 data holds a negative value {int(values.min())}")
            pixels = values.reshape(h, w)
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


ROS_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")


def ros_meta(path: Path, text: str):
    """The checked keys of a map_server YAML: ``(meta, resolution, origin [x, y, yaw], negate,
    occupied_thresh, free_thresh, mode)``; ``GridFormatError`` names the file, the key and what was
    expected."""
    import yaml

    try:
        meta = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise GridFormatError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(meta, dict):
        raise GridFormatError(
            f"{path}: expected a YAML mapping of map_server keys, got {type(meta).__name__}"
        )
    check_ros_keys(path, meta)
    image = meta["image"]
    if not isinstance(image, str) or not image.strip():
        raise GridFormatError(f"{path}: 'image' must name an image file (a path string), got {image!r}")
    resolution = yaml_number(path, "resolution", meta["resolution"], minimum=0, strict=True)
    origin = ros_origin(path, meta["origin"])
    negate = meta.get("negate", 0)
    if isinstance(negate, bool):
        negate = int(negate)
    if not (isinstance(negate, int) and negate in (0, 1)):
        raise GridFormatError(f"{path}: 'negate' must be 0 or 1 (or true/false), got {negate!r}")
    occ_t = yaml_number(path, "occupied_thresh", meta.get("occupied_thresh", 0.65), minimum=0, maximum=1)
    free_t = yaml_number(path, "free_thresh", meta.get("free_thresh", 0.196), minimum=0, maximum=1)
    if free_t > occ_t:
        raise GridFormatError(f"{path}: free_thresh {free_t} exceeds occupied_thresh {occ_t}")
    mode = meta.get("mode", "trinary")
    if not isinstance(mode, str) or mode.lower() not in ("trinary", "scale", "raw"):
        raise GridFormatError(f"{path}: unknown mode {mode!r} (trinary, scale or raw)")
    return meta, resolution, origin, negate, occ_t, free_t, mode.lower()


def check_ros_keys(path: Path, meta: dict) -> None:
    """The required keys are there; a near-miss of a known key (a typo whose value would be
    silently replaced by the default) is an error."""
    import difflib

    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise GridFormatError(f"{path}: missing key '{key}'")
    for key in meta:
        if key in ROS_KEYS:
            continue
        close = difflib.get_close_matches(str(key), ROS_KEYS, n=1, cutoff=0.8)
        if close and close[0] not in meta:
            raise GridFormatError(
                f"{path}: unknown key {key!r} (did you mean {close[0]!r}?); map_server keys: "
                f"{', '.join(ROS_KEYS)}"
            )


def yaml_number(path: Path, key: str, value, **bounds) -> float:
    """A number of a map file (not a bool, string or NaN), within ``bounds``."""
    try:
        return check_number(f"{path}: {key!r}", value, **bounds)
    except ValueError as exc:
        raise GridFormatError(str(exc)) from None


def ros_origin(path: Path, origin) -> list[float]:
    """``origin [x, y, yaw]`` (``[x, y]`` is read as yaw 0): finite numbers, yaw 0."""
    if not isinstance(origin, (list, tuple)) or len(origin) not in (2, 3):
        raise GridFormatError(f"{path}: 'origin' must be a list [x, y, yaw] of numbers, got {origin!r}")
    out = [yaml_number(path, f"origin[{i}]", v) for i, v in enumerate(origin)]
    if len(out) == 2:
        out.append(0.0)
    if out[2] != 0.0:
        raise GridFormatError(
            f"{path}: 'origin' yaw must be 0, got {out[2]!r}: only axis-aligned maps are supported "
            f"(rotate the image instead)"
        )
    return out


def movingai_header(path: Path, lines: list[str]) -> tuple[int, int, int]:
    """``(height, width, index of the first map line)`` of a Moving AI file."""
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
            raise GridFormatError(f"{path}: malformed header line {i}: {line!r} (expected 'key value')")
        key = parts[0].lower()
        if key in header:
            raise GridFormatError(f"{path}: header line {i} repeats {key!r}")
        header[key] = parts[1]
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
    return h, w, i


def ros_classify(pixels, maxval, mode, negate, occ_t, free_t):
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
