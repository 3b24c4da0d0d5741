"""Tests of the pymunk world and the compiled lidar (the social force people: test_people.py).

References are independent of the code under test: pymunk's own ``segment_query_first``
for the lidar, brute-force geometry against the occupied *cells* (not the merged
rectangles) for penetration, and plain re-simulation for determinism and pickling.
Grids are small synthetic ones (``OccupancyGrid.from_array``); the committed lab map is
used too when present.
"""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pymunk
import pytest
from world_helpers import Spec, cell_distance, free_points, in_map, room_grid

from astarlab.envs.lidar import build_bins, cast_rays
from astarlab.envs.walls import merge_rectangles
from astarlab.envs.world import World
from astarlab.planners import OccupancyGrid

LAB_YAML = Path(__file__).resolve().parents[1] / "envs" / "maps" / "lab.yaml"




def reference_scan(world: World, angles: np.ndarray, rmin: float, rmax: float) -> np.ndarray:
    """pymunk's segment_query_first per ray, ignoring the robot's own shape."""
    x, y, th = world.robot_pose
    filt = pymunk.ShapeFilter(mask=pymunk.ShapeFilter.ALL_MASKS() ^ world.robot_shape.filter.categories)
    out = []
    for a in angles:
        end = (x + rmax * math.cos(th + a), y + rmax * math.sin(th + a))
        q = world.space.segment_query_first((x, y), end, 0.0, filt)
        out.append(rmax if q is None else min(max(q.alpha * rmax, rmin), rmax))
    return np.array(out)


@pytest.fixture(scope="module")
def room():
    return room_grid()


# ------------------------------------------------------------ rectangles
@pytest.mark.parametrize("seed", range(6))
def test_merge_rectangles_cover_exactly(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(1, 60, size=2))
    density = [0.05, 0.3, 0.6, 0.95, 0.0, 1.0][seed]
    occ = rng.random(shape) < density
    if seed == 2:  # blocks as well as noise
        occ[5:20, 3:30] = True
    rects = merge_rectangles(occ)
    cover = np.zeros(shape, dtype=int)
    for r0, c0, r1, c1 in rects:
        assert 0 <= r0 <= r1 < shape[0] and 0 <= c0 <= c1 < shape[1]
        cover[r0 : r1 + 1, c0 : c1 + 1] += 1
    assert np.array_equal(cover > 0, occ)  # union == occupied mask
    assert cover.max(initial=0) <= 1  # disjoint
    assert len(rects) <= occ.sum()


def test_merge_rectangles_few_shapes(room):
    rects = merge_rectangles(room.occupied)
    n_occ = int(room.occupied.sum())
    assert len(rects) * 20 < n_occ, (len(rects), n_occ)
    world = World(room)
    world.reset((0.0, 3.0, 0.0))
    statics = [s for s in world.space.shapes if s.body.body_type == pymunk.Body.STATIC]
    assert len(statics) == len(rects) + 4  # merged rectangles + boundary
    # the static shapes are exactly the rectangles (pymunk's own bounding boxes)
    bbs = sorted((s.bb.left, s.bb.bottom, s.bb.right, s.bb.top) for s in statics)
    np.testing.assert_allclose(bbs, sorted(map(tuple, world.rects)), atol=1e-12)


@pytest.mark.skipif(not LAB_YAML.exists(), reason="envs/maps/lab.yaml not generated")
def test_lab_map_merges_into_few_rectangles():
    grid = OccupancyGrid.from_ros_yaml(LAB_YAML)
    rects = merge_rectangles(grid.occupied)
    cover = np.zeros(grid.shape, dtype=bool)
    for r0, c0, r1, c1 in rects:
        cover[r0 : r1 + 1, c0 : c1 + 1] = True
    assert np.array_equal(cover, grid.occupied)
    assert len(rects) < 1000 < grid.occupied.sum()


# ------------------------------------------------------------------ lidar
def _people_setup(grid, seed, n_humans=6):
    """A start pose and people (routes through free space, one standing close to the robot)."""
    rng = np.random.default_rng(seed)
    start = free_points(grid, 0.3, 1, rng)[0]
    pts = free_points(grid, 0.3, 40 * n_humans, rng)
    pts = pts[np.hypot(*(pts - start).T) > 0.7]
    specs = [Spec(start + np.array([[0.8, 0.0]]), 0.0, "static", False)]  # someone close by
    if cell_distance(grid, specs[0].route)[0] < 0.26:
        specs = []
    for _ in range(n_humans - 1):
        route = pts[rng.choice(len(pts), 3, replace=False)]
        specs.append(Spec(route, float(rng.uniform(1.0, 1.3)), "crossing", True))
    return (float(start[0]), float(start[1]), float(rng.uniform(-np.pi, np.pi))), specs


def _world_with_people(grid, seed, n_humans=6, react=True):
    pose, specs = _people_setup(grid, seed, n_humans)
    world = World(grid, humans_react_to_robot=react)
    rng = np.random.default_rng(seed + 1000)
    world.reset(pose, specs, rng)
    return world, rng


@pytest.mark.parametrize("seed", range(4))
def test_lidar_matches_pymunk_segment_query(room, seed):
    world, rng = _world_with_people(room, seed)
    angles = -np.pi + 2 * np.pi * np.arange(360) / 360
    checked_people = 0
    for k in range(12):
        for _ in range(int(rng.integers(1, 15))):
            world.step(rng.uniform(-0.5, 0.5), rng.uniform(-1, 1))
        beams = angles if k % 2 == 0 else np.sort(rng.uniform(-np.pi, np.pi, 97))
        rmax = 8.0 if k % 3 else 1.5  # short range: many beams read range_max
        got = world.lidar(beams, 0.12, rmax)
        ref = reference_scan(world, beams, 0.12, rmax)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6)
        # people are in the scan: some beam ends on a person's circle
        x, y, th = world.robot_pose
        hits = np.c_[x + got * np.cos(th + beams), y + got * np.sin(th + beams)]
        hp = world.human_positions
        if len(hp):
            on_person = (
                np.abs(np.hypot(*(hits[:, None, :] - hp[None]).transpose(2, 0, 1)) - 0.25).min(1) < 1e-9
            )
            checked_people += int(on_person.sum())
    assert checked_people > 0
    # the compiled scan and pymunk see people at the same place
    pm = np.array([b.position for b in world.human_bodies])
    np.testing.assert_allclose(pm, world.human_positions, atol=1e-9)


@pytest.mark.skipif(not LAB_YAML.exists(), reason="envs/maps/lab.yaml not generated")
def test_lidar_matches_pymunk_on_lab():
    grid = OccupancyGrid.from_ros_yaml(LAB_YAML)
    world, rng = _world_with_people(grid, 11, n_humans=10)
    angles = -np.pi + 2 * np.pi * np.arange(360) / 360
    for _ in range(6):
        for _ in range(10):
            world.step(rng.uniform(-0.5, 0.5), rng.uniform(-1, 1))
        np.testing.assert_allclose(world.lidar(angles), reference_scan(world, angles, 0.12, 8.0), atol=1e-6)


def test_cast_rays_edge_cases():
    rects = np.array([[1.0, -1.0, 2.0, 1.0]])
    bins = build_bins(rects, (-3, -3, 3, 3), 0.5)
    none = np.zeros((0, 3))
    ang = np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])
    r = cast_rays(0.0, 0.0, 0.0, ang, 0.12, 8.0, rects, bins.start, bins.items, bins.geom, none)
    np.testing.assert_allclose(r, [1.0, 8.0, 8.0, 8.0])  # axis-parallel beams (dx or dy == 0)
    r = cast_rays(0.95, 0.0, 0.0, ang, 0.12, 8.0, rects, bins.start, bins.items, bins.geom, none)
    assert r[0] == 0.12  # closer than range_min reads range_min
    # from outside the binned region (falls back to testing every rectangle)
    r = cast_rays(5.0, 0.5, np.pi, ang, 0.1, 10.0, rects, bins.start, bins.items, bins.geom, none)
    np.testing.assert_allclose(r, [3.0, 10.0, 10.0, 10.0])  # heading pi: beam 0 looks along -x
    circ = np.array([[0.0, 3.0, 0.5]])
    r = cast_rays(0.0, 0.0, 0.0, ang, 0.12, 8.0, rects, bins.start, bins.items, bins.geom, circ)
    np.testing.assert_allclose(r, [1.0, 2.5, 8.0, 8.0])


# ---------------------------------------------------------- robot physics
def test_robot_never_penetrates_walls(room):
    """10,000 steps at full speed into walls: never more than 2 cm deep, never outside free space."""
    rng = np.random.default_rng(3)
    world = World(room)
    world.reset((0.0, 3.0, 0.3))
    radius = world.robot_radius
    worst = np.inf
    contacts = 0
    w_cmd = 0.0
    poses = np.empty((10_000, 2))
    for k in range(10_000):
        if k % 25 == 0:
            w_cmd = float(rng.choice([-1.0, -0.3, 0.0, 0.3, 1.0]))
        v_cmd = 0.5 if k % 400 < 380 else -0.5
        world.step(v_cmd, w_cmd)
        poses[k] = world.robot_pose[:2]
        contacts += world.collided_obstacle
    d = cell_distance(room, poses)
    worst = float(d.min())
    assert worst >= radius - 0.02, f"penetration {radius - worst:.4f} m"
    assert all(in_map(room, p) for p in poses)
    assert contacts > 1000  # it really was pushing against walls


def test_speed_and_acceleration_limits(room):
    rng = np.random.default_rng(4)
    world = World(room, a_max=1.0, alpha_max=3.0)
    world.reset((0.0, 3.0, 0.0))
    dt = world.dt
    prev_v, prev_w = world.robot_velocity
    assert (prev_v, prev_w) == (0.0, 0.0)
    prev_pose = world.robot_pose
    for _ in range(3000):
        world.step(rng.uniform(-3, 3), rng.uniform(-5, 5))
        v, w = world.robot_velocity
        assert abs(v) <= 0.5 + 1e-12 and abs(w) <= 1.0 + 1e-12
        assert abs(v - prev_v) <= 1.0 * dt + 1e-12
        assert abs(w - prev_w) <= 3.0 * dt + 1e-12
        pose = world.robot_pose
        moved = math.hypot(pose[0] - prev_pose[0], pose[1] - prev_pose[1])
        assert moved <= 0.5 * dt + 1e-3  # (+ the contact solver's small push-out)
        # the heading is kinematic: it turns by exactly w dt, contacts never spin the robot
        dth = (pose[2] - prev_pose[2] + math.pi) % (2 * math.pi) - math.pi
        assert abs(dth - w * dt) < 1e-9
        prev_v, prev_w, prev_pose = v, w, pose
    # from rest, full command: speed ramps at a_max
    world.reset((0.0, 3.0, 0.0))
    speeds = []
    for _ in range(8):
        world.step(0.5, 1.0)
        speeds.append(world.robot_velocity)
    np.testing.assert_allclose([s[0] for s in speeds], [0.1, 0.2, 0.3, 0.4, 0.5, 0.5, 0.5, 0.5], atol=1e-12)
    np.testing.assert_allclose([s[1] for s in speeds], [0.3, 0.6, 0.9, 1.0, 1.0, 1.0, 1.0, 1.0], atol=1e-12)


def test_free_motion_follows_the_command(room):
    """In open space the robot drives v dt per step along its heading (one-substep lag aside)."""
    world = World(room, a_max=100.0)
    world.reset((-0.5, 4.0, 0.0))
    world.step(0.5, 0.0)
    x0, y0, _ = world.robot_pose
    for _ in range(10):
        world.step(0.5, 0.0)
    x1, y1, th = world.robot_pose
    assert th == 0.0 and abs(y1 - y0) < 1e-12
    assert abs((x1 - x0) - 0.5 * 1.0) < 1e-9


def test_collision_flags_wall(room):
    # drive straight at the left outer wall (its inner face is at x = -1 + 2 * 0.05)
    world = World(room)
    wall_x = room.origin[0] + 2 * room.resolution
    world.reset((wall_x + 1.0, 3.5, math.pi))
    flags = []
    gaps = []
    for _ in range(40):
        world.step(0.5, 0.0)
        flags.append(world.collided_obstacle)
        gaps.append(world.robot_pose[0] - world.robot_radius - wall_x)
        assert not world.collided_human
    flags, gaps = np.array(flags), np.array(gaps)
    assert flags.any() and not flags[0]
    assert np.all(~flags[gaps > 0.01])  # not flagged while clearly apart
    assert np.all(flags[gaps < 0.0])  # flagged on every step in contact
    assert gaps.min() > -0.02
    # the flag is latched per step: backing off clears it
    for _ in range(12):  # 5 steps to brake from 0.5 m/s, then reverse
        world.step(-0.5, 0.0)
    assert not world.collided_obstacle
    assert world.nearest_obstacle_distance() > 0


def test_collision_flags_human(room):
    world = World(room)
    start = np.array([-0.2, 4.0])
    person = Spec(start + [[1.0, 0.0]], 0.0, "static", False)
    world.reset((start[0], start[1], 0.0), [person])
    hit_at = None
    for k in range(40):
        world.step(0.5, 0.0)
        assert not world.collided_obstacle
        if world.collided_human and hit_at is None:
            hit_at = k
            assert world.nearest_human_distance() < 1e-2
    assert hit_at is not None
    assert world.nearest_human_distance() == pytest.approx(
        np.hypot(*(world.human_positions[0] - world.robot_pose[:2])) - 0.45
    )


@pytest.mark.parametrize("react", [True, False])
def test_humans_react_to_robot_switch(room, react):
    """A person walking at a standing robot stops short of it only when the robot is visible."""
    world = World(room, humans_react_to_robot=react)
    robot = np.array([-0.3, 4.5])
    route = np.array([robot + [-0.0, -1.2], robot + [0.0, 1.2]])  # straight through the robot
    world.reset((robot[0], robot[1], 0.0), [Spec(route, 1.2, "crossing", False)])
    touched = False
    for _ in range(60):
        world.step(0.0, 0.0)
        touched |= world.collided_human
    assert touched is (not react)


# ------------------------------------------------- determinism, pickling
def _drive(world, actions):
    out = []
    angles = np.linspace(-np.pi, np.pi, 90, endpoint=False)
    for v, w in actions:
        world.step(v, w)
        out.append(
            np.concatenate(
                [
                    world.robot_pose,
                    world.human_positions.ravel(),
                    world.lidar(angles),
                    [world.collided_obstacle, world.collided_human],
                ]
            )
        )
    return np.array(out)


def test_determinism(room):
    actions = np.random.default_rng(9).uniform([-0.5, -1], [0.5, 1], (400, 2))
    w1, _ = _world_with_people(room, 5)
    w2, _ = _world_with_people(room, 5)
    t1 = _drive(w1, actions)
    assert np.array_equal(t1, _drive(w2, actions))
    # a reset after a different history reproduces the episode exactly
    pose, specs = _people_setup(room, 5)
    w2.reset(pose, specs, np.random.default_rng(1005))
    assert np.array_equal(t1, _drive(w2, actions))


def test_fast_path_matches_velocity_func_everywhere(room):
    """Skipping the velocity callback when no contact is possible changes nothing, bit for bit."""
    actions = np.random.default_rng(12).uniform([-0.5, -1], [0.5, 1], (1500, 2))
    actions[300:600, 0] = 0.5  # long pushes into walls
    pose, specs = _people_setup(room, 6, n_humans=8)
    runs = []
    for always in (False, True):
        world = World(room, always_velocity_func=always)
        world.reset(pose, specs, np.random.default_rng(0))
        runs.append(_drive(world, actions))
    assert np.array_equal(runs[0], runs[1])
    assert runs[0][:, -2].sum() > 20  # wall contacts happened


def test_pickle_round_trip_continues_identically(room):
    world, _ = _world_with_people(room, 2)
    actions = np.random.default_rng(2).uniform([-0.5, -1], [0.5, 1], (500, 2))
    actions[250:400] = (0.5, 0.0)  # straight on for 7.5 m: into a wall
    k = 30
    _drive(world, actions[:k])
    while world.collided_obstacle or world.collided_human:  # pickle between contacts (see World)
        assert k < 200
        _drive(world, actions[k : k + 1])
        k += 1
    clone = pickle.loads(pickle.dumps(world))
    a = _drive(world, actions[k:])
    b = _drive(clone, actions[k:])
    assert np.array_equal(a, b)
    assert a[:, -2].any()  # the continuation included wall contacts


# ---------------------------------------------------------------- errors
def test_bad_inputs_raise_clear_errors(room):
    world = World(room)
    with pytest.raises(ValueError, match="overlaps an obstacle"):
        world.reset((room.origin[0] + 0.05, 4.0, 0.0))
    with pytest.raises(ValueError, match="outside the map"):
        world.reset((100.0, 4.0, 0.0))
    with pytest.raises(ValueError, match="behaviour"):
        world.reset((0.0, 3.0, 0.0), [Spec(np.array([[1.0, 4.0]]), 1.0, "dancing")])
    with pytest.raises(ValueError, match="inside an obstacle"):
        world.reset((0.0, 3.0, 0.0), [Spec(np.array([[room.origin[0] + 0.01, 4.0]]), 1.0)])
    with pytest.raises(RuntimeError, match="before World.reset"):
        world.step(0.1, 0.0)
    world.reset((0.0, 3.0, 0.0))
    with pytest.raises(ValueError, match="finite"):
        world.step(float("nan"), 0.0)
    with pytest.raises(ValueError, match="substeps"):
        World(room, substeps=0)
    with pytest.raises(ValueError, match="robot_radius"):
        World(room, robot_radius=-1)
    with pytest.raises(ValueError, match="unknown social force"):
        World(room, social_force={"tua": 0.5})


def test_nearest_distances(room):
    world, _ = _world_with_people(room, 8)
    for _ in range(20):
        world.step(0.3, 0.5)
    x, y, _ = world.robot_pose
    assert world.nearest_obstacle_distance() == pytest.approx(cell_distance(room, [x, y])[0] - 0.2, abs=1e-12)
    hp = world.human_positions
    assert world.nearest_human_distance() == pytest.approx(np.hypot(*(hp - [x, y]).T).min() - 0.45, abs=1e-12)
