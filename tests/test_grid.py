"""OccupancyGrid: ROS map_server and Moving AI readers, round trips, inflation, errors.

References: the shared ROS maps are decoded a second way (Pillow) and thresholded with
the map_server rule written out here; inflation is checked against a brute-force disc.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from astarlab.planners import GridFormatError, OccupancyGrid

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
ROSMAPS = DATA / "rosmaps"
MOVINGAI = DATA / "movingai"

needs_data = pytest.mark.skipif(not DATA.is_dir(), reason="../shared/data is absent (user clone)")

# (yaml, image width, image height, resolution, origin x, origin y) from the data README.
ROS_MAPS = [
    ("depot.yaml", 604, 307, 0.05, 0.0, 0.0),
    ("warehouse.yaml", 1006, 1674, 0.03, -15.1, -25.0),
    ("smoothers_world.yaml", 300, 300, 0.05, 0.0, 0.0),
    ("100by100_20.yaml", 2000, 2000, 0.05, 0.0, 0.0),
    ("tb3_sandbox.yaml", 384, 384, 0.05, -10.0, -10.0),
    ("turtlebot3_world/map.yaml", 384, 384, 0.05, -10.0, -10.0),
]


def _reference_classes(yaml_path: Path):
    """Decode with Pillow and apply the map_server trinary rule independently."""
    import yaml
    from PIL import Image

    meta = yaml.safe_load(yaml_path.read_text())
    img = np.asarray(Image.open(yaml_path.parent / meta["image"]).convert("L"), dtype=float)
    p = img / 255.0 if int(meta.get("negate", 0)) else (255.0 - img) / 255.0
    occ = p > float(meta["occupied_thresh"])  # Nav2 map_io.cpp compares strictly
    free = (~occ) & (p < float(meta["free_thresh"]))
    unknown = ~(occ | free)
    return occ[::-1], free[::-1], unknown[::-1]


@needs_data
@pytest.mark.parametrize("name,w,h,res,ox,oy", ROS_MAPS)
def test_ros_maps_load_like_map_server(name, w, h, res, ox, oy):
    path = ROSMAPS / name
    grid = OccupancyGrid.from_ros_yaml(path)
    assert grid.shape == (h, w)
    assert grid.resolution == pytest.approx(res)
    assert grid.origin == pytest.approx((ox, oy))
    occ, free, unknown = _reference_classes(path)
    assert np.array_equal(grid.unknown, unknown)
    # Default: unknown counts as occupied; on request, as free.
    assert np.array_equal(grid.occupied, occ | unknown)
    assert int(grid.free.sum()) == int(free.sum())
    lenient = OccupancyGrid.from_ros_yaml(path, unknown="free")
    assert np.array_equal(lenient.occupied, occ)
    assert int(lenient.occupied.sum()) + int(free.sum()) + int(unknown.sum()) == w * h


@needs_data
def test_shared_map_facts():
    depot = OccupancyGrid.from_ros_yaml(ROSMAPS / "depot.yaml")
    assert not depot.unknown.any(), "the README says depot has no unknown cells"
    wh = OccupancyGrid.from_ros_yaml(ROSMAPS / "warehouse.yaml")
    assert wh.unknown.any()
    tb3 = OccupancyGrid.from_ros_yaml(ROSMAPS / "tb3_sandbox.yaml")
    assert tb3.unknown.mean() > 0.5, "tb3 sandbox is mostly unknown outside the arena"
    big = OccupancyGrid.from_ros_yaml(ROSMAPS / "100by100_20.yaml")  # negate: 1
    assert 0.10 < big.occupied.mean() < 0.30, "about 20 % occupied"


@needs_data
@pytest.mark.parametrize("name", [m[0] for m in ROS_MAPS])
def test_ros_round_trip_is_exact(tmp_path, name):
    for policy in ("occupied", "free"):
        grid = OccupancyGrid.from_ros_yaml(ROSMAPS / name, unknown=policy)
        out = grid.to_ros_yaml(tmp_path / f"rt_{policy}.yaml")
        back = OccupancyGrid.from_ros_yaml(out, unknown=policy)
        assert back == grid
        assert np.array_equal(back.unknown, grid.unknown)
        assert back.origin_yaw == grid.origin_yaw


def test_row_zero_is_lowest_y(tmp_path):
    # A P2 image whose top row is occupied: in the grid that is the LAST row.
    (tmp_path / "m.pgm").write_text("P2\n# comment\n3 2\n# another\n255\n0 0 0\n254 254 254\n")
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.5\norigin: [1.0, 2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    g = OccupancyGrid.from_ros_yaml(tmp_path / "m.yaml")
    assert g.occupied.tolist() == [[False] * 3, [True] * 3]
    assert g.world_to_cell((1.1, 2.1)).tolist() == [0, 0]
    assert g.world_to_cell((2.4, 2.9)).tolist() == [1, 2]
    assert g.cell_to_world((1, 2)).tolist() == [2.25, 2.75]
    assert g.is_free((0, 0)) and not g.is_free((1, 0)) and not g.is_free((2, 0)) and not g.is_free((0, -1))


def test_negate_and_p5_comments(tmp_path):
    img = np.array([[0, 255], [128, 30]], dtype=np.uint8)
    header = b"P5\n# c1\n2 # c2\n2\n# c3\n255\n"
    (tmp_path / "n.pgm").write_bytes(header + img.tobytes())
    (tmp_path / "n.yaml").write_text(
        "image: n.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"
    )
    g = OccupancyGrid.from_ros_yaml(tmp_path / "n.yaml", unknown="free")
    # negate: p = v / 255 -> 0 free, 255 occupied, 128 unknown, 30 free.
    assert np.flipud(g.occupied).tolist() == [[False, True], [False, False]]
    assert np.flipud(g.unknown).tolist() == [[False, False], [True, False]]


def test_thresholds_are_strict_like_nav2(tmp_path):
    # negate: p = v / 255. 51 -> p = 0.2 exactly (= free_thresh), 153 -> p = 0.6 (= occupied_thresh):
    # Nav2 compares strictly, so both are unknown; 50 is free and 154 occupied.
    img = np.array([[50, 51, 153, 154]], dtype=np.uint8)
    (tmp_path / "t.pgm").write_bytes(b"P5\n4 1\n255\n" + img.tobytes())
    (tmp_path / "t.yaml").write_text(
        "image: t.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 1\noccupied_thresh: 0.6\nfree_thresh: 0.2\n"
    )
    g = OccupancyGrid.from_ros_yaml(tmp_path / "t.yaml", unknown="free")
    assert g.occupied.tolist() == [[False, False, False, True]]
    assert g.unknown.tolist() == [[False, True, True, False]]


def test_from_array_and_movingai(tmp_path):
    text = "type octile\r\nheight 3\r\nwidth 4\r\nmap\r\n.@..\r\nGSTW\r\n....\r\n"
    (tmp_path / "t.map").write_bytes(text.encode())
    g = OccupancyGrid.from_movingai(tmp_path / "t.map")
    assert g.shape == (3, 4) and g.resolution == 1.0 and g.origin == (0.0, 0.0)
    assert g.occupied.tolist() == [
        [False, True, False, False],
        [False, False, True, True],
        [False, False, False, False],
    ]
    assert g == OccupancyGrid.from_array(g.occupied.astype(int))


@needs_data
def test_movingai_shared_maps_load():
    for path in sorted(MOVINGAI.glob("*.map")):
        g = OccupancyGrid.from_movingai(path)
        header = path.read_text().split("\n")[:3]
        h = int(header[1].split()[1])
        w = int(header[2].split()[1])
        assert g.shape == (h, w), path.name
        assert 0 < g.occupied.mean() < 1


def _brute_inflate(occ: np.ndarray, radius_cells: float, square: bool = False) -> np.ndarray:
    """Every cell within radius_cells of an occupied cell's centre: Euclidean, or Chebyshev if square."""
    out = occ.copy()
    rr, cc = np.nonzero(occ)
    h, w = occ.shape
    for r in range(h):
        for c in range(w):
            if not len(rr):
                continue
            if square:
                out[r, c] |= np.min(np.maximum(abs(rr - r), abs(cc - c))) <= radius_cells + 1e-9
            else:
                out[r, c] |= np.min((rr - r) ** 2 + (cc - c) ** 2) <= radius_cells**2 + 1e-9
    return out


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    occ=st.integers(0, 2**30).map(lambda s: np.random.default_rng(s).random((9, 11)) < 0.08),
    radius=st.sampled_from([0.0, 0.5, 1.0, 1.5, math.sqrt(2), 2.0, 2.3, math.sqrt(5), 3.0]),
    res=st.sampled_from([1.0, 0.05, 0.025]),
)
def test_inflate_equals_brute_force_disc(occ, radius, res):
    g = OccupancyGrid.from_array(occ, resolution=res)
    assert np.array_equal(g.inflate(radius * res).occupied, _brute_inflate(occ, radius))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    occ=st.integers(0, 2**30).map(lambda s: np.random.default_rng(s).random((9, 11)) < 0.08),
    radius=st.sampled_from([0.0, 0.5, 1.0, 1.5, math.sqrt(2), 2.0, 2.3, 3.0]),
    res=st.sampled_from([1.0, 0.05, 0.025]),
)
def test_inflate_square_equals_brute_force_chebyshev(occ, radius, res):
    g = OccupancyGrid.from_array(occ, resolution=res)
    sq = g.inflate(radius * res, kernel="square").occupied
    assert np.array_equal(sq, _brute_inflate(occ, radius, square=True))
    assert (sq >= g.inflate(radius * res).occupied).all()  # the square holds the disc


def test_inflate_square_keeps_corners_square_and_refuses_bad_shapes():
    occ = np.zeros((9, 9), dtype=bool)
    occ[4, 4] = True
    g = OccupancyGrid.from_array(occ, resolution=0.5)
    sq = g.inflate(1.0, kernel="square").occupied
    assert sq[2:7, 2:7].all() and sq.sum() == 25  # a 5 x 5 block: corners included
    assert not g.inflate(1.0).occupied[2, 2]  # the disc rounds that corner off
    msg = r"inflation kernel must be one of the valid kernels: \['disc', 'square'\], got 'round'"
    with pytest.raises(ValueError, match=msg):
        g.inflate(1.0, kernel="round")
    with pytest.raises(ValueError, match="precomputed distance field is Euclidean"):
        g.inflate(1.0, kernel="square", distance=g.distance_field())


def test_distance_field_matches_brute_force():
    rng = np.random.default_rng(3)
    occ = rng.random((12, 9)) < 0.1
    g = OccupancyGrid.from_array(occ, resolution=0.1)
    rr, cc = np.nonzero(occ)
    ref = np.array(
        [[np.sqrt(np.min((rr - r) ** 2 + (cc - c) ** 2)) * 0.1 for c in range(9)] for r in range(12)]
    )
    assert np.allclose(g.distance_field(), ref)


# ------------------------------------------------------------------ errors
def _write_yaml(tmp_path, **overrides):
    keys = {
        "image": "m.pgm",
        "resolution": "0.05",
        "origin": "[0, 0, 0]",
        "negate": "0",
        "occupied_thresh": "0.65",
        "free_thresh": "0.196",
    }
    keys.update(overrides)
    text = "".join(f"{k}: {v}\n" for k, v in keys.items() if v is not None)
    (tmp_path / "m.yaml").write_text(text)
    return tmp_path / "m.yaml"


def _write_pgm(tmp_path, data: bytes):
    (tmp_path / "m.pgm").write_bytes(data)


def test_error_missing_yaml(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"nope\.yaml: map file not found"):
        OccupancyGrid.from_ros_yaml(tmp_path / "nope.yaml")


def test_error_missing_image(tmp_path):
    y = _write_yaml(tmp_path, image="other.pgm")
    with pytest.raises(FileNotFoundError, match=r"other\.pgm: map image not found"):
        OccupancyGrid.from_ros_yaml(y)


def test_error_yaml_names_no_image(tmp_path):
    y = _write_yaml(tmp_path, image=None)
    with pytest.raises(GridFormatError, match=r"m\.yaml: missing key 'image'"):
        OccupancyGrid.from_ros_yaml(y)


@pytest.mark.parametrize("key", ["occupied_thresh", "free_thresh"])
def test_error_threshold_out_of_range(tmp_path, key):
    _write_pgm(tmp_path, b"P5\n1 1\n255\n\x00")
    y = _write_yaml(tmp_path, **{key: "1.5"})
    msg = rf"m\.yaml: '{key}' must be a finite number in \[0, 1\], got 1.5"
    with pytest.raises(GridFormatError, match=msg):
        OccupancyGrid.from_ros_yaml(y)


def test_error_short_pgm_data(tmp_path):
    _write_pgm(tmp_path, b"P5\n4 4\n255\n" + bytes(10))
    y = _write_yaml(tmp_path)
    with pytest.raises(GridFormatError, match=r"m\.pgm: PGM data shorter than width x height \(4 x 4\)"):
        OccupancyGrid.from_ros_yaml(y)


def test_error_malformed_pgm_header(tmp_path):
    _write_pgm(tmp_path, b"P5\n4 x\n255\n" + bytes(16))
    y = _write_yaml(tmp_path)
    with pytest.raises(GridFormatError, match=r"m\.pgm: malformed PGM header"):
        OccupancyGrid.from_ros_yaml(y)


def test_error_malformed_yaml(tmp_path):
    (tmp_path / "m.yaml").write_text("image: [unclosed\n")
    with pytest.raises(GridFormatError, match=r"m\.yaml: not valid YAML"):
        OccupancyGrid.from_ros_yaml(tmp_path / "m.yaml")


def test_error_movingai_short_and_malformed(tmp_path):
    (tmp_path / "a.map").write_text("type octile\nheight 3\nwidth 4\nmap\n....\n....\n")
    with pytest.raises(GridFormatError, match=r"a\.map: map data shorter than width x height \(4 x 3\)"):
        OccupancyGrid.from_movingai(tmp_path / "a.map")
    (tmp_path / "b.map").write_text("type octile\nheight three\nwidth 4\nmap\n....\n")
    with pytest.raises(GridFormatError, match=r"b\.map: height/width are not integers"):
        OccupancyGrid.from_movingai(tmp_path / "b.map")
    (tmp_path / "c.map").write_text("type octile\nwidth 4\nmap\n....\n")
    with pytest.raises(GridFormatError, match=r"c\.map: header lacks 'height'"):
        OccupancyGrid.from_movingai(tmp_path / "c.map")
    (tmp_path / "d.map").write_text("type octile\nheight 1\nwidth 2\nmap\n.x\n")
    with pytest.raises(GridFormatError, match=r"d\.map: unknown terrain character 'x'"):
        OccupancyGrid.from_movingai(tmp_path / "d.map")


def test_error_bad_array_and_radius():
    with pytest.raises(GridFormatError, match="non-empty 2-D"):
        OccupancyGrid.from_array(np.zeros(5))
    with pytest.raises(GridFormatError, match="resolution must be a finite number > 0, got 0"):
        OccupancyGrid.from_array(np.zeros((2, 2)), resolution=0)
    with pytest.raises(ValueError, match="inflation radius must be a finite number >= 0, got -1"):
        OccupancyGrid.from_array(np.zeros((2, 2))).inflate(-1)


def test_inflate_with_a_precomputed_distance_field_is_identical():
    rng = np.random.default_rng(5)
    g = OccupancyGrid.from_array(rng.random((30, 40)) < 0.05, resolution=0.05)
    dist = g.distance_field()
    for r in (0.0, 0.05, 0.12, 0.3):
        assert np.array_equal(g.inflate(r, distance=dist).occupied, g.inflate(r).occupied)
    msg = r"distance field shape \(2, 2\) does not match the grid's \(30, 40\)"
    with pytest.raises(ValueError, match=msg):
        g.inflate(0.1, distance=np.zeros((2, 2)))
