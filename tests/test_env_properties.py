"""AStarLab-v0 never leaves its spaces or its walls (issue 13).

* every observation (reset and step) lies in ``observation_space`` over seeded random
  valid configs and random / extreme / out-of-range actions (``Space.contains``), in both
  layouts: an ``observation="flat"`` twin's vector lies in its Box and is the dict
  observation's goal, lidar and velocity concatenated;
* the lidar is the float64 ratio of pymunk's own ``segment_query_first`` ranges, clipped
  to [0, 1] (the reference), so a no-return beam reads exactly 1.0;
* configs that could tunnel are rejected naming the bound; at the most extreme accepted
  config a 10,000-step full-speed push keeps the robot's centre inside the map and out of
  every wall, also between two steps (the segment is sampled every centimetre);
* ``step()`` after the end raises ``EpisodeEnded``; wrappers and vector envs still run;
* a crowd that does not fit warns with the count placed, ``info["num_humans"]`` has it;
* a ROS map is reloaded when its image is rewritten (same YAML);
* bad actions raise ``ValueError`` naming the action.
"""

from __future__ import annotations

import math
import os
import warnings

import gymnasium as gym
import numpy as np
import pytest

import astarlab
from astarlab.envs import AStarLabEnv, EpisodeEnded
from astarlab.envs.lidar import min_distance_to_rects
from astarlab.envs.maps import crossing_map, lab_map, random_map
from astarlab.envs.world import World
from astarlab.planners import OccupancyGrid

CROWD = "placed .* of the .* people asked for"


def _random_config(rng) -> dict:
    """A valid config drawn at random (every range the validation accepts, within reason)."""
    dt = float(rng.choice([0.05, 0.1, 0.25]))
    radius = float(rng.uniform(0.1, 0.35))
    v_max = float(rng.uniform(0.05, 4.0))
    lidar_range = float(rng.choice([0.85, 1.0 / 3.0, 0.3, 7.7, rng.uniform(0.2, 12.0)]))
    return {
        "scenario": str(rng.choice(["lab", "random", "crossing"])),
        "num_humans": int(rng.integers(0, 7)),
        "human_radius": float(rng.uniform(0.15, 0.35)),
        "lidar_beams": int(rng.choice([1, 7, 90, 360, 1000])),
        "lidar_range": lidar_range,
        "lidar_min_range": float(rng.uniform(0.0, 0.5) * lidar_range),
        "lidar_noise": float(rng.choice([0.0, 0.02, 1.0])),
        "robot_radius": radius,
        "v_max": v_max,
        "w_max": float(rng.uniform(0.1, 8.0)),
        "a_max": float(rng.choice([0.5, 5.0, 1e4])),
        "alpha_max": float(rng.choice([1.0, 1e4])),
        "dt": dt,
        "substeps": int(math.floor(v_max * dt / radius)) + 1 + int(rng.integers(0, 3)),
        "max_episode_seconds": float(rng.choice([1.0, 60.0])),
        "safety_margin": 0.05,
        "min_goal_distance": 1.0,
    }


def _actions(rng, n: int) -> np.ndarray:
    extremes = np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [-1, -1], [1, -1], [5, -7]], float)
    out = rng.uniform(-1.0, 1.0, (n, 2))
    pick = rng.random(n) < 0.5
    out[pick] = extremes[rng.integers(0, len(extremes), int(pick.sum()))]
    return out.astype(np.float32)


def _check_flat(flat_env, flat, obs, where) -> None:
    """The flat observation lies in its Box and is the dict one's goal, lidar, velocity, concatenated."""
    assert flat_env.observation_space.contains(flat), (where, flat)
    np.testing.assert_array_equal(flat, np.concatenate([obs["goal"], obs["lidar"], obs["velocity"]]))


def test_observations_inside_spaces_over_random_configs():
    """Both layouts: a dict env and an ``observation="flat"`` twin, same config, seed and actions."""
    rng = np.random.default_rng(13)
    checked = 0
    for k in range(24):
        cfg = _random_config(rng)
        env = AStarLabEnv(**cfg)
        flat_env = AStarLabEnv(**cfg, observation="flat")
        space = env.observation_space
        assert isinstance(flat_env.observation_space, gym.spaces.Box)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=CROWD)
            obs, info = env.reset(seed=k)
            _check_flat(flat_env, flat_env.reset(seed=k)[0], obs, cfg)
            assert space.contains(obs), (cfg, obs)
            for a in _actions(rng, 40):
                obs, _, term, trunc, info = env.step(a)
                flat, _, f_term, f_trunc, _ = flat_env.step(a)
                checked += 1
                assert space.contains(obs), (cfg, a, obs)
                _check_flat(flat_env, flat, obs, (cfg, a))
                assert (f_term, f_trunc) == (term, trunc)
                assert info["num_humans"] == len(env.human_positions())
                if term or trunc:
                    obs, info = env.reset()
                    assert space.contains(obs), (cfg, obs)
                    _check_flat(flat_env, flat_env.reset()[0], obs, cfg)
        env.close()
        flat_env.close()
    assert checked == 24 * 40


def test_lidar_is_the_clipped_float64_ratio_of_the_pymunk_reference():
    env = AStarLabEnv(num_humans=3, lidar_range=0.85, lidar_min_range=0.1, lidar_beams=720)
    obs, _ = env.reset(seed=0)
    ones = 0
    for a in _actions(np.random.default_rng(0), 30):
        w = env.world
        ref = w.lidar_reference(env.lidar_angles, 0.1, 0.85)
        expect = np.clip(ref / 0.85, 0.0, 1.0).astype(np.float32)
        np.testing.assert_allclose(obs["lidar"], expect, rtol=0, atol=1e-6)
        assert obs["lidar"].max() <= 1.0 and obs["lidar"].min() >= 0.0
        ones += int(np.sum(obs["lidar"][ref >= 0.85] == 1.0))
        assert np.all(obs["lidar"][ref >= 0.85] == 1.0)  # no return reads exactly 1.0
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            obs, _ = env.reset()
    assert ones > 0


# ---------------------------------------------------------------- tunnelling
@pytest.mark.parametrize(
    "kwargs, shown",
    [
        (
            {"v_max": 30.0, "a_max": 1000.0, "substeps": 1},
            r"30.0 \* 0.1 / 1 = 3 m >= 0.2 m; use substeps >= 16",
        ),
        ({"v_max": 2.0, "substeps": 1}, r"2.0 \* 0.1 / 1 = 0.2 m >= 0.2 m; use substeps >= 2"),
        ({"robot_radius": 0.01, "substeps": 1}, r"= 0.05 m >= 0.01 m; use substeps >= 6"),
    ],
)
def test_configs_that_could_tunnel_are_rejected(kwargs, shown):
    bound = r"config 'v_max' \* 'dt' / 'substeps' must be < 'robot_radius'"
    with pytest.raises(ValueError, match=bound + ".*" + shown):
        AStarLabEnv(**kwargs)
    env = AStarLabEnv(num_humans=0)
    with pytest.raises(ValueError, match=bound):
        env.reset(seed=0, options={"dt": 10.0})  # a per-episode dt is checked too
    with pytest.raises(ValueError, match=r"'v_max' \* 'dt' / 'substeps' must be < 'robot_radius'"):
        World(lab_map(), v_max=30.0, substeps=1)


def _extreme(radius=0.2, dt=0.1, substeps=1) -> dict:
    """The fastest accepted config: 0.999 robot radius per physics step."""
    return dict(v_max=0.999 * radius * substeps / dt, dt=dt, substeps=substeps, robot_radius=radius)


def _assert_inside(world, p, q):
    """The segment p -> q (robot centres) stays inside the map and out of every wall."""
    x0, x1, y0, y1 = world.extent
    n = max(2, int(math.hypot(q[0] - p[0], q[1] - p[1]) / 0.01) + 2)
    for t in np.linspace(0.0, 1.0, n):
        x, y = p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])
        assert x0 < x < x1 and y0 < y < y1, (p, q)
        assert min_distance_to_rects(x, y, world.rects) > 0.0, (p, q)


@pytest.mark.parametrize("name", ["lab", "crossing", "random"])
def test_full_speed_push_never_leaves_the_map_or_enters_a_wall(name):
    maps = {"lab": lab_map, "crossing": crossing_map, "random": lambda: random_map(np.random.default_rng(5))}
    grid = maps[name]()
    cfg = _extreme()
    world = World(grid, a_max=1e6, alpha_max=1e6, **cfg)
    free = np.argwhere(grid.inflate(0.35).free)
    rng = np.random.default_rng(1)
    start = grid.cell_to_world(free[rng.integers(len(free))])
    world.reset((float(start[0]), float(start[1]), 0.0))
    pushes = [(1.0, 0.0), (-1.0, 0.0), (1.0, 1.0), (1.0, -0.3)]
    prev = world.robot_pose
    contacts = 0
    for k in range(10_000):
        if k % 250 == 0:
            v, w = pushes[rng.integers(len(pushes))]
            w *= rng.uniform(0.2, 1.0)
        world.step(v * world.v_max, w * world.w_max)
        contacts += world.collided_obstacle
        pose = world.robot_pose
        _assert_inside(world, prev, pose)
        prev = pose
    assert contacts > 1000  # it really pushed against walls


def test_env_push_at_the_extreme_config_ends_in_contact_not_outside():
    env = AStarLabEnv(num_humans=0, a_max=1e6, alpha_max=1e6, **_extreme())
    env.reset(seed=0)
    outcomes = []
    prev = env.last_info["pose"]
    for k in range(600):
        _, _, term, trunc, info = env.step(np.array([1.0, 0.3 if k % 40 < 5 else 0.0], np.float32))
        _assert_inside(env.world, prev, info["pose"])
        prev = info["pose"]
        if term or trunc:
            outcomes.append(info["outcome"])
            prev = env.reset()[1]["pose"]
    assert "collision_obstacle" in outcomes


# ---------------------------------------------------------------- after the end
def _run_to_end(env, action):
    while True:
        _, _, term, trunc, info = env.step(action)
        if term or trunc:
            return term, trunc, info


@pytest.mark.parametrize("kind", ["terminated", "truncated"])
def test_step_after_the_end_raises_until_reset(kind):
    env = AStarLabEnv(num_humans=0, max_episode_seconds=60.0 if kind == "terminated" else 0.5)
    env.reset(seed=0)
    term, trunc, info = _run_to_end(env, np.array([1.0, 0.0] if kind == "terminated" else [0.0, 0.0]))
    assert (term, trunc) == ((True, False) if kind == "terminated" else (False, True))
    for _ in range(2):
        with pytest.raises(EpisodeEnded, match=f"after the episode ended .*{info['outcome']}.*call reset"):
            env.step(np.zeros(2, np.float32))
    assert issubclass(EpisodeEnded, gym.error.ResetNeeded) and issubclass(EpisodeEnded, RuntimeError)
    _, info = env.reset(seed=1)
    assert env.step(np.zeros(2, np.float32))[4]["step"] == 1


def test_wrappers_and_vector_envs_run_across_episode_ends():
    from stable_baselines3.common.vec_env import DummyVecEnv

    wrapped = gym.make(astarlab.ENV_ID, num_humans=0, max_episode_seconds=0.3)  # checker + order
    wrapped.reset(seed=0)
    _run_to_end(wrapped, np.zeros(2, np.float32))
    with pytest.raises(EpisodeEnded):
        wrapped.step(np.zeros(2, np.float32))
    limited = gym.wrappers.TimeLimit(AStarLabEnv(num_humans=0), max_episode_steps=2)
    limited.reset(seed=0)
    assert _run_to_end(limited, np.zeros(2, np.float32))[1] and limited.reset(seed=1)
    fns = [lambda: gym.make(astarlab.ENV_ID, num_humans=0, max_episode_seconds=0.3) for _ in range(2)]
    for vec in (gym.vector.SyncVectorEnv(fns), DummyVecEnv(fns)):
        try:
            if isinstance(vec, DummyVecEnv):
                vec.seed(0)
                vec.reset()
            else:
                vec.reset(seed=0)
            ends = 0
            for _ in range(10):  # three episodes each, auto-reset in between
                out = vec.step(np.zeros((2, 2), np.float32))
                ends += int(np.sum(out[2])) if isinstance(vec, DummyVecEnv) else int(np.sum(out[3]))
            assert ends >= 4
        finally:
            vec.close()


# ---------------------------------------------------------------- crowds that do not fit
@pytest.mark.parametrize("kwargs", [{"num_humans": 200}, {"human_radius": 3.0}])
def test_a_crowd_that_does_not_fit_warns_with_the_count_placed(kwargs):
    env = AStarLabEnv(**kwargs)
    asked = kwargs.get("num_humans", 5)
    counts = []
    for _ in range(2):
        with pytest.warns(UserWarning, match=rf"placed (\d+) of the {asked} people asked for") as rec:
            _, info = env.reset(seed=3)
        placed = int(str(rec[0].message).split("placed ")[1].split(" ")[0])
        assert placed == info["num_humans"] == len(env.human_positions()) < asked
        counts.append(placed)
    assert counts[0] == counts[1]  # same seed, same crowd
    if "human_radius" in kwargs:
        assert counts[0] == 0


def test_a_crowd_that_fits_or_is_given_does_not_warn():
    env = AStarLabEnv(num_humans=200)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, info = env.reset(seed=0, options={"humans": []})
        assert info["num_humans"] == 0
        _, info = AStarLabEnv(num_humans=4).reset(seed=0)
        assert info["num_humans"] == 4
        AStarLabEnv(scenario="crossing", num_humans=200).reset(seed=0)  # one scripted person


# ---------------------------------------------------------------- fast people
@pytest.mark.parametrize("speed, dt", [((9.0, 10.0), 0.3), ((1.0, 1.3), 1.0)])
def test_fast_people_never_leave_the_map_or_enter_a_wall(speed, dt):
    """People integrate in more steps when they are fast or dt is long (integration_steps), so
    their centres stay inside the map and off every occupied cell (before this, human_speed
    (30, 40) put 1,290 of 4,800 person-steps outside the map; with the default 2 steps these two
    cases put 2 and 122 person-steps outside the map or on a wall)."""
    env = AStarLabEnv(scenario="lab", num_humans=8, human_speed=speed, dt=dt, substeps=max(10, int(dt * 100)),
                      max_episode_seconds=1e6)  # fmt: skip
    grid = None
    outside = inside_wall = seen = 0
    for seed in (0, 1):
        env.reset(seed=seed)
        grid = env.static_map
        x0, x1, y0, y1 = grid.extent
        for _ in range(150):
            _, _, term, trunc, _ = env.step(np.zeros(2, np.float32))  # the robot stands still
            P = env.human_positions()
            seen += len(P)
            out = (P[:, 0] < x0) | (P[:, 0] > x1) | (P[:, 1] < y0) | (P[:, 1] > y1)
            outside += int(out.sum())
            rc = np.atleast_2d(grid.world_to_cell(P[~out]))
            inside_wall += int(grid.occupied[rc[:, 0], rc[:, 1]].sum()) if len(rc) else 0
            if term or trunc:
                break
    assert seen > 1000
    assert outside == 0 and inside_wall == 0, (outside, inside_wall, seen)


def test_people_integration_steps_grow_with_speed_and_dt():
    from astarlab.envs.people.model import HS_COLS, HS_R, HS_SPEED, STEP_FRACTION, integration_steps
    from astarlab.envs.people.params import SocialForceParams

    hs = np.zeros((3, HS_COLS))
    hs[:, HS_R] = 0.25
    hs[:, HS_SPEED] = (1.0, 1.3, 1.1)
    sf = SocialForceParams()
    assert integration_steps(hs, 0.1, 2, sf) == 2  # the default people keep the default
    assert integration_steps(hs[:0], 0.1, 2, sf) == 2
    hs[1, HS_SPEED] = 10.0  # 1.3 * 10 * 0.1 / (0.35 * 0.25) = 14.9
    need = math.ceil(sf.max_speed_factor * 10.0 * 0.1 / (STEP_FRACTION * 0.25))
    assert integration_steps(hs, 0.1, 2, sf) == need
    assert integration_steps(hs, 0.1, 2, sf) == 15


def test_people_faster_than_the_bound_are_rejected():
    with pytest.raises(ValueError, match=r"human_speed' must satisfy 0 < low <= high <= 10 m/s"):
        AStarLabEnv(human_speed=(30.0, 40.0))
    from astarlab.envs.scenarios import HumanSpec

    with pytest.raises(ValueError, match=r"HumanSpec.speed \(m/s\) must be a finite number in \[0, 10.0\]"):
        HumanSpec(np.array([[0.0, 0.0], [1.0, 0.0]]), 1e6)


# ---------------------------------------------------------------- ROS map cache
def test_ros_map_reloads_a_rewritten_image(tmp_path):
    from astarlab.envs import maps

    a = np.zeros((40, 60), bool)
    a[0, :] = a[-1, :] = a[:, 0] = a[:, -1] = True
    b = a.copy()
    b[10:30, 25:35] = True
    yaml = OccupancyGrid.from_array(a, 0.05, (0.0, 0.0)).to_ros_yaml(tmp_path / "m.yaml")
    y_stat = yaml.stat()
    env = AStarLabEnv(scenario=f"ros:{yaml}", num_humans=0, min_goal_distance=0.5)
    env.reset(seed=0)
    assert np.array_equal(env.static_map.occupied, a)
    pgm = tmp_path / "m.pgm"
    p_stat = pgm.stat()
    OccupancyGrid.from_array(b, 0.05, (0.0, 0.0)).to_ros_yaml(tmp_path / "other.yaml", image="m.pgm")
    os.utime(pgm, ns=(p_stat.st_atime_ns, p_stat.st_mtime_ns + 10**9))  # a later write
    assert yaml.stat().st_mtime_ns == y_stat.st_mtime_ns and pgm.stat().st_size == p_stat.st_size
    assert np.array_equal(maps.ros_map(str(yaml)).occupied, b)
    env.reset(seed=0)
    assert np.array_equal(env.static_map.occupied, b)
    assert maps.ros_map(str(yaml)) is env.static_map  # unchanged files: the cached grid


# ---------------------------------------------------------------- bad actions
@pytest.mark.parametrize(
    "action, match",
    [
        (None, "action must be 2 numbers"),
        ("ab", "action must be 2 numbers"),
        (0.5, "action must be 2 numbers"),
        ([1.0], "action must be 2 numbers"),
        (np.zeros((2, 2)), "action must be 2 numbers"),
        ([1.0, "x"], "action must be 2 numbers"),
        ([float("nan"), 0.0], "action must be finite"),
        ([0.0, -float("inf")], "action must be finite"),
    ],
)
def test_bad_actions_raise_naming_the_action(action, match):
    env = AStarLabEnv(num_humans=0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)
    assert env.step(np.zeros(2, np.float32))[4]["step"] == 1  # the env is still usable
