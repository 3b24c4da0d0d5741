"""Scenarios and the lab map: frame, regeneration, Table 2 pairs, start/goal and people's routes.

References are independent of the code under test: connectivity through
``astarlab.planners.geodesic_distance`` (a Dijkstra) and scipy's component labelling,
free space through ``OccupancyGrid.inflate`` and dense sampling of route segments.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from astarlab.envs import scenarios as S
from astarlab.envs.people import spawn
from astarlab.planners import OccupancyGrid, astar, geodesic_distance, line_of_sight, path_metrics, plan

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
MAPS = ROOT / "envs" / "maps"


def _load_make_lab():
    """``scripts/make_lab.py`` (the generator lives outside the library) as a module."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_lab", ROOT / "scripts" / "make_lab.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


make_lab = _load_make_lab()
ROS_MAPS = ["tb3_sandbox.yaml", "warehouse.yaml", "depot.yaml"]


def ros_names():
    out = []
    for m in ROS_MAPS:
        p = DATA / "rosmaps" / m
        out.append(
            pytest.param(f"ros:{p}", marks=pytest.mark.skipif(not p.exists(), reason="shared data absent"))
        )
    return out


SCENARIO_CASES = ["lab", "random", "crossing", *ros_names()]


def free_after(grid, xy, radius) -> bool:
    cell = grid.world_to_cell(xy)
    return grid.in_bounds(cell) and not grid.inflate(radius).occupied[tuple(cell)]


def connected(grid, a, b, radius) -> float:
    """Geodesic distance a -> b on ``grid`` inflated by ``radius`` (inf if not connected)."""
    g = grid.inflate(radius)
    ca, cb = g.world_to_cell(a), g.world_to_cell(b)
    if not (g.is_free(ca) and g.is_free(cb)):
        return math.inf
    return float(geodesic_distance(g, cb)[tuple(ca)])


# --------------------------------------------------------------------------- lab map
@pytest.fixture(scope="module")
def lab():
    return S.lab_map()


def test_lab_frame(lab):
    assert lab.shape == (400, 280)
    assert lab.resolution == 0.025
    assert lab.origin == (-2.4, -4.6)
    xmin, xmax, ymin, ymax = lab.extent
    assert (xmin, ymin) == (-2.4, -4.6)
    assert math.isclose(xmax, 4.6) and math.isclose(ymax, 5.4)
    # closed by walls all round
    assert lab.occupied[0].all() and lab.occupied[-1].all()
    assert lab.occupied[:, 0].all() and lab.occupied[:, -1].all()
    # dense: a fifth to a half of the floor is furniture or wall
    assert 0.2 < lab.occupied.mean() < 0.5


def test_lab_files_regenerate_byte_identically(tmp_path):
    make_lab.write_lab(tmp_path)
    for name in ("lab.yaml", "lab.pgm"):
        assert (tmp_path / name).read_bytes() == (MAPS / name).read_bytes(), name


def test_make_lab_script_cli(tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "make_lab.py"), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "lab.pgm").read_bytes() == (MAPS / "lab.pgm").read_bytes()


def test_lab_shipped_map_reads_back_as_the_generator_grid(lab):
    assert lab == make_lab.build_lab_grid()
    assert OccupancyGrid.from_ros_yaml(MAPS / "lab.yaml") == lab


def test_lab_doors_are_narrow(lab):
    """Along the two partitions every opening is a 0.7-0.9 m door."""
    for y in (-1.45, 1.95):
        row = lab.occupied[int(lab.world_to_cell((0.0, y))[0])]
        # runs of free cells
        edges = np.flatnonzero(np.diff(np.r_[1, row.astype(int), 1]))
        widths = (edges[1::2] - edges[::2]) * lab.resolution
        assert len(widths) == 2, (y, widths)
        assert ((widths >= 0.7 - 1e-9) & (widths <= 0.9 + 1e-9)).all(), (y, widths)


@pytest.mark.parametrize("radius", [0.2, 0.3])
@pytest.mark.parametrize("pair", range(5))
def test_table2_pairs_free_connected_and_nontrivial(lab, radius, pair):
    s, t = S.TABLE2_PAIRS[pair]
    assert free_after(lab, s, radius) and free_after(lab, t, radius)
    g = lab.inflate(radius)
    a, b = g.world_to_cell(s), g.world_to_cell(t)
    d = connected(lab, s, t, radius)
    assert math.isfinite(d)
    # second reference: 4-connected components (= 8-connected without corner cutting)
    labels, _ = ndimage.label(~g.occupied)
    assert labels[tuple(a)] == labels[tuple(b)] != 0
    # obstacles in between: no line of sight, a detour, many turns
    assert not line_of_sight(g, a, b)
    assert d > 1.2 * math.dist(s, t)
    res = astar(g, a, b)
    assert math.isclose(res.length, d, rel_tol=1e-9)
    assert path_metrics(res.points)["inflection_points"] >= 20
    assert len(plan(g, a, b, method="improved").cells) >= 5  # >= 3 turns even after smoothing


def test_table2_pairs_exposed():
    assert S.TABLE2_PAIRS == make_lab.TABLE2_PAIRS
    assert S.TABLE2_PAIRS[0] == ((1.17, 0.34), (0.05, -2.88))
    assert len(S.TABLE2_PAIRS) == 5


# --------------------------------------------------------------------------- scenarios
def _scen(name, seed, **cfg):
    return S.make_scenario(name, np.random.default_rng(seed), {"num_humans": 6, **cfg})


@pytest.mark.parametrize("name", SCENARIO_CASES)
def test_start_goal_free_and_connected(name):
    for seed in range(3):
        sc = _scen(name, seed)
        assert len(sc.start) == 3 and len(sc.goal) == 2
        assert all(isinstance(v, float) for v in (*sc.start, *sc.goal))
        margin = 0.0 if name == "crossing" else 0.1  # sampled points keep the safety margin
        r = 0.2 + margin
        assert free_after(sc.grid, sc.start[:2], r), (seed, sc.start)
        assert free_after(sc.grid, sc.goal, r), (seed, sc.goal)
        d = connected(sc.grid, sc.start[:2], sc.goal, r)
        assert math.isfinite(d), (seed, sc.start, sc.goal)
        if name != "crossing":
            assert d >= 3.0 - 1e-9 or name.startswith("ros:")  # tiny maps may shrink it


@pytest.mark.parametrize("name", SCENARIO_CASES)
def test_people_routes_stay_in_free_space(name):
    for seed in range(2):
        sc = _scen(name, seed, num_humans=8)
        grid = sc.grid
        hr = 0.25
        clear = grid.inflate(hr - 0.03)  # walls grown by the person's radius (minus a sliver)
        start = np.array(sc.start[:2])
        spawns = np.array([h.route[0] for h in sc.humans]).reshape(-1, 2)
        for h in sc.humans:
            assert h.behaviour in S.BEHAVIOURS
            route = h.route
            assert route.ndim == 2 and route.shape[1] == 2
            # dense samples along every leg
            a, b = route[:-1], route[1:]
            t = np.linspace(0.0, 1.0, 60)[None, :, None]
            pts = (a[:, None, :] + (b - a)[:, None, :] * t).reshape(-1, 2) if len(route) > 1 else route
            cells = clear.world_to_cell(pts)
            assert not clear.occupied[cells[:, 0], cells[:, 1]].any(), (name, seed, h.behaviour)
            if h.behaviour == "static":
                assert h.speed == 0.0 and len(route) == 1
            else:
                assert 1.0 <= h.speed <= 1.3
            if h.loop:
                assert np.array_equal(route[0], route[-1])  # closed: looping never cuts a corner
            if name != "crossing":
                assert np.hypot(*(route[0] - start)) >= 1.5 - 1e-9
        if len(spawns) > 1:
            d = np.hypot(spawns[:, None, 0] - spawns[None, :, 0], spawns[:, None, 1] - spawns[None, :, 1])
            d[np.diag_indices(len(spawns))] = np.inf
            assert d.min() >= 2 * hr, (name, seed)


def test_people_counts_and_behaviours():
    sc = _scen("lab", 0, num_humans=10)
    assert len(sc.humans) == 10
    assert {h.behaviour for h in sc.humans} <= set(S.BEHAVIOURS)
    for b in S.BEHAVIOURS:
        sc = _scen("lab", 1, num_humans=3, human_behaviour=b)
        assert [h.behaviour for h in sc.humans] == [b] * 3
    # standing spots are scarce in the dense lab; when they run out people walk instead
    sc = _scen("lab", 1, num_humans=12, human_behaviour="static")
    assert len(sc.humans) == 12 and {h.behaviour for h in sc.humans} <= {"static", "random"}
    assert _scen("lab", 0, num_humans=0).humans == []


@pytest.mark.parametrize("seed", [972, 1974, 2294, 2662])
def test_random_floor_start_in_a_pocket_people_cannot_enter_still_gets_its_crowd(seed):
    """On these env seeds the robot starts in a pocket a 0.2 m robot reaches and a 0.25 m person
    does not (clutter narrows its way out to under ~0.7 m): people used to be put in that pocket
    only (0 or 1 of 5 placed, with the short-crowd warning). Now all five walk in the robot's
    part of the map: each one's spawn point connects to the robot's start at the robot's radius."""
    import warnings

    from astarlab.envs import AStarLabEnv

    env = AStarLabEnv(scenario="random")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the short-crowd warning would fail the test
        _, info = env.reset(seed=seed)
    sc = env.scenario
    env.close()
    assert info["num_humans"] == len(sc.humans) == 5
    hm = spawn.human_map(sc.grid, 0.25)
    pocket = hm.cell_labels[spawn.nearest_index(hm.points, sc.start[:2])]
    for h in sc.humans:
        assert math.isfinite(connected(sc.grid, sc.start[:2], h.route[0], 0.2)), (seed, h.route[0])
        # the premise: people's grid does not join the spawn point to the start's pocket
        assert hm.cell_labels[spawn.nearest_index(hm.points, h.route[0])] != pocket


def test_static_people_leave_room_to_pass():
    sc = _scen("lab", 2, num_humans=6, human_behaviour="static")
    dist = sc.grid.distance_field()
    standing = [h for h in sc.humans if h.behaviour == "static"]
    assert len(standing) >= 2
    for h in standing:
        cell = sc.grid.world_to_cell(h.route[0])
        assert dist[tuple(cell)] >= 0.25 + 0.4 + 0.1 - 1e-9
        assert math.dist(h.route[0], sc.goal) >= 0.25 + 0.2 + 0.6 - 1e-9


def _bottleneck(grid, dist, a, b) -> float:
    """Largest clearance r (centre distance to the nearest occupied cell centre) such that a and
    b are connected through cells with dist > r (binary search over scipy components)."""
    ca, cb = tuple(grid.world_to_cell(a)), tuple(grid.world_to_cell(b))
    lo, hi = 0.0, float(min(dist[ca], dist[cb]))
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        labels, _ = ndimage.label(dist > mid)
        if labels[ca] and labels[ca] == labels[cb]:
            lo = mid
        else:
            hi = mid
    return lo


def _dense(route, k=100):
    a, b = route[:-1], route[1:]
    t = np.linspace(0.0, 1.0, k)[None, :, None]
    return (a[:, None, :] + (b - a)[:, None, :] * t).reshape(-1, 2)


def test_people_routes_keep_the_clearance_the_map_allows(lab):
    """Between random roomy points of the lab a person's route keeps, everywhere, the widest
    clearance any path between them has at its narrowest (the bottleneck, an independent
    maximin reference), up to the wanted 0.3 m gap; the old shortest paths on the map inflated
    by the person radius hug the walls instead."""
    from astarlab.envs.humans import people_router

    router = people_router(lab, 0.25)
    dist = lab.distance_field()
    rng = np.random.default_rng(0)
    roomy = np.flatnonzero(router.gap >= 0.3)
    checked, hugging = 0, 0
    while checked < 12:
        ia, ib = rng.choice(roomy, 2, replace=False)
        a, b = router.points[ia], router.points[ib]
        if router.cell_labels[ia] != router.cell_labels[ib] or math.dist(a, b) < 2.0:
            continue
        route = router.route_cells(router.cells[ia], router.cells[ib])
        cells = lab.world_to_cell(_dense(route))
        clear = dist[cells[:, 0], cells[:, 1]].min()
        want = min(_bottleneck(lab, dist, a, b), 0.25 + 0.3)
        assert clear >= want - 0.05, (a, b, clear, want)
        hm = spawn.human_map(lab, 0.25)
        plain = plan(hm.grid, router.cells[ia], router.cells[ib], method="improved").points
        c2 = lab.world_to_cell(_dense(np.asarray(plain)))
        hugging += dist[c2[:, 0], c2[:, 1]].min() < want - 0.05
        checked += 1
    assert hugging >= 3  # the reference can tell the difference


@pytest.mark.parametrize("y, door", [(-1.45, 0), (-1.45, 1), (1.95, 0), (1.95, 1)])
def test_people_routes_take_doors_in_the_middle(lab, y, door):
    """A route from one side of a partition to the other goes through the door's middle."""
    from astarlab.envs.humans import people_router

    row = lab.occupied[int(lab.world_to_cell((0.0, y))[0])]
    edges = np.flatnonzero(np.diff(np.r_[1, row.astype(int), 1]))
    x0, x1 = (lab.origin[0] + edges[2 * door + k] * lab.resolution for k in (0, 1))
    mid = 0.5 * (x0 + x1)
    router = people_router(lab, 0.25)
    a = router.nearest_free((mid, y - 0.9))
    b = router.nearest_free((mid, y + 0.9))
    route = router.route_cells(a, b)
    pts = _dense(route, 400)
    k = np.flatnonzero(np.diff(np.sign(pts[:, 1] - y)) != 0)
    assert k.size >= 1
    assert np.all(np.abs(pts[k, 0] - mid) <= 0.1), (pts[k, 0], mid)


def test_crossing_people_cross_the_robot_route():
    """A "crossing" person's route crosses the robot's shortest route (sampled check)."""
    sc = _scen("lab", 4, num_humans=4, human_behaviour="crossing")
    g = spawn.human_map(sc.grid, 0.25).grid
    a, b = g.world_to_cell(sc.start[:2]), g.world_to_cell(sc.goal)
    robot = plan(g, a, b, method="improved").points
    assert len(robot) >= 2
    for h in sc.humans:
        assert h.behaviour == "crossing"
        assert _polylines_intersect(h.route, robot), h.route


def _polylines_intersect(p, q) -> bool:
    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    for a1, a2 in zip(p[:-1], p[1:]):
        for b1, b2 in zip(q[:-1], q[1:]):
            d1, d2 = cross(b1, b2, a1), cross(b1, b2, a2)
            d3, d4 = cross(a1, a2, b1), cross(a1, a2, b2)
            if d1 * d2 <= 0 and d3 * d4 <= 0:
                return True
    return False


@pytest.mark.parametrize("name", ["lab", "random", "crossing"])
def test_same_seed_same_scenario(name):
    a, b, c = _scen(name, 7), _scen(name, 7), _scen(name, 8)
    assert a.start == b.start and a.goal == b.goal and a.humans == b.humans
    assert a.grid == b.grid
    if name != "crossing":
        assert (a.start, a.goal) != (c.start, c.goal)


def test_random_maps_differ_and_have_rooms():
    g1, g2 = _scen("random", 1).grid, _scen("random", 2).grid
    assert g1 != g2
    for g in (g1, g2):
        assert g.resolution == 0.05
        labels, n = ndimage.label(~g.inflate(0.3).occupied)
        sizes = np.bincount(labels.ravel())[1:]
        assert sizes.max() > 0.5 * (~g.inflate(0.3).occupied).sum()  # one main floor
        assert 0.08 < g.occupied.mean() < 0.5


def test_crossing_variants():
    seen = []
    for v in range(5):
        sc = _scen("crossing", 0, crossing_variant=v)
        assert sc.meta["crossing_variant"] == v
        assert sc.start == S.CROSSING_START and sc.goal == S.CROSSING_GOAL
        (h,) = sc.humans
        assert h.behaviour == "crossing" and not h.loop
        p, q = h.route
        spec = S.CROSSING_VARIANTS[v]
        # walks in the variant's direction, across the route y = 0 at the variant's point
        ang = math.degrees(math.atan2(q[1] - p[1], q[0] - p[0]))
        assert math.isclose(ang, spec["angle_deg"], abs_tol=1e-6)
        t = -p[1] / (q[1] - p[1])
        assert 0 < t < 1
        assert math.isclose(p[0] + t * (q[0] - p[0]), spec["cross_x"], abs_tol=1e-9)
        # timing: arrival at the crossing point vs the robot's (full speed + 0.5 s)
        t_h = h.start_delay + math.hypot(spec["cross_x"] - p[0], p[1]) / h.speed
        t_r = (spec["cross_x"] - S.CROSSING_START[0]) / 0.5 + 0.5
        assert math.isclose(t_h, t_r + spec["dt"], abs_tol=1e-5)
        # the straight walk stays clear of obstacles
        clear = sc.grid.inflate(0.25)
        pts = p + (q - p) * np.linspace(0, 1, 200)[:, None]
        c = clear.world_to_cell(pts)
        assert not clear.occupied[c[:, 0], c[:, 1]].any()
        # room to avoid: a band of +-0.9 m around the route is free
        occ = sc.grid.cell_to_world(np.argwhere(sc.grid.occupied))
        inner = np.abs(occ[:, 0]) < 4.5
        assert (np.abs(occ[inner, 1]) > 0.9).all()
        seen.append((round(ang, 3), spec["cross_x"], spec["dt"]))
    assert len(set(seen)) == 5
    drawn = {_scen("crossing", s).meta["crossing_variant"] for s in range(30)}
    assert drawn == set(range(5))
    with pytest.raises(ValueError, match="crossing_variant"):
        _scen("crossing", 0, crossing_variant=5)


# --------------------------------------------------------------------------- errors
def test_unknown_scenario_lists_valid_names():
    with pytest.raises(ValueError, match="unknown scenario 'kitchen'.*lab.*random.*crossing.*ros:"):
        _scen("kitchen", 0)


def test_ros_unreadable_map(tmp_path):
    with pytest.raises(ValueError, match="cannot read the map YAML"):
        _scen(f"ros:{tmp_path / 'missing.yaml'}", 0)
    bad = tmp_path / "bad.yaml"
    bad.write_text("image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(ValueError, match="unreadable map"):
        _scen(f"ros:{bad}", 0)
    with pytest.raises(ValueError, match="needs a map path"):
        _scen("ros:", 0)


def test_ros_written_map_round_trip(tmp_path, lab):
    path = lab.to_ros_yaml(tmp_path / "copy.yaml")
    sc = _scen(f"ros:{path}", 3)
    assert sc.grid == lab
    assert math.isfinite(connected(lab, sc.start[:2], sc.goal, 0.3))


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"goal": (-2.35, 0.0)}, "goal .* inside an obstacle"),
        ({"goal": (9.0, 0.0)}, "goal .* outside the map"),
        ({"start": (-1.8, 0.0, 0.0)}, "start .* closer than 0.200 m"),
        ({"goal": (float("nan"), 0.0)}, "goal must be finite"),
    ],
)
def test_start_goal_in_wall(kw, match):
    with pytest.raises(ValueError, match=match):
        S.make_scenario("lab", np.random.default_rng(0), {}, **kw)


def test_fixed_start_draws_goal_in_its_component():
    s = (1.17, 0.34, 0.5)
    sc = S.make_scenario("lab", np.random.default_rng(0), {}, start=s)
    assert sc.start == s
    assert math.isfinite(connected(sc.grid, s[:2], sc.goal, 0.3))
    assert math.dist(s[:2], sc.goal) >= 3.0


@pytest.mark.parametrize(
    "cfg, match",
    [
        ({"num_humans": -1}, "num_humans"),
        ({"human_speed": (1.3, 1.0)}, "human_speed"),
        ({"human_behaviour": "dancing"}, "human_behaviour"),
    ],
)
def test_bad_scenario_config(cfg, match):
    with pytest.raises(ValueError, match=match):
        _scen("lab", 0, **cfg)


def test_humanspec_validation():
    h = S.HumanSpec([1.0, 2.0], 0.0, "static", loop=False)
    assert h.route.shape == (1, 2)
    with pytest.raises(ValueError, match="behaviour"):
        S.HumanSpec(np.zeros((2, 2)), 1.0, "running")
    with pytest.raises(ValueError, match="route"):
        S.HumanSpec(np.zeros((2, 3)), 1.0, "random")
    with pytest.raises(ValueError, match="speed"):
        S.HumanSpec(np.zeros((2, 2)), -1.0, "random")
    with pytest.raises(ValueError, match="start_delay"):
        S.HumanSpec(np.zeros((2, 2)), 1.0, "random", start_delay=-1)
