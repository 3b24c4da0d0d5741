"""AStarLab-v0, the MiniGrid pattern: API checkers, determinism, pickling, vector envs, rendering, errors.

Warnings: the Gymnasium and SB3 checkers must raise none outside ``ALLOWED_WARNINGS``
(a new one fails the test). References: the planners' ``geodesic_distance`` on the
un-coarsened map, the world's pymunk ``segment_query_first`` lidar, closed-form reward
terms.
"""

from __future__ import annotations

import math
import os
import pickle
import re
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import astarlab
from astarlab.envs import AStarLabEnv, HumanSpec, default_config
from astarlab.envs import scenarios as S
from astarlab.planners import geodesic_distance

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
TB3 = DATA / "rosmaps" / "tb3_sandbox.yaml"
ENV_ID = astarlab.ENV_ID

# Regexes of warnings the checkers may emit; anything else fails.
ALLOWED_WARNINGS: tuple[str, ...] = ()

SCENARIOS = [
    "lab",
    "random",
    "crossing",
    "circle_crossing",
    "square_crossing",
    pytest.param(f"ros:{TB3}", marks=pytest.mark.skipif(not TB3.exists(), reason="shared data absent")),
]


def _unexpected(records):
    out = []
    for w in records:
        msg = str(w.message)
        if not any(re.search(p, msg) for p in ALLOWED_WARNINGS):
            out.append(f"{w.category.__name__}: {msg[:300]} ({w.filename}:{w.lineno})")
    return out


def _equal(a, b) -> bool:
    """Exact equality of nested obs / info structures."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


@pytest.fixture(scope="module")
def lab_env():
    env = AStarLabEnv(num_humans=5)
    yield env
    env.close()


# ---------------------------------------------------------------- API checkers
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_gymnasium_check_env(scenario):
    from gymnasium.utils.env_checker import check_env

    pytest.importorskip("matplotlib").use("Agg")  # the checker also makes render_mode="human"
    env = gym.make(ENV_ID, scenario=scenario)
    # the checker's first reset() takes no seed: seed the env first, so the episodes it draws
    # are the same on every run (an unseeded reset draws a fresh random floor each time)
    env.reset(seed=0)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    env.close()
    assert not _unexpected(rec), _unexpected(rec)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_sb3_check_env(scenario):
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    env = AStarLabEnv(scenario=scenario)
    env.reset(seed=0)  # as above: the checker's resets then draw the same episodes every run
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        sb3.check_env(env, warn=True)
    assert not _unexpected(rec), _unexpected(rec)


def test_registration_has_no_time_limit_wrapper():
    spec = gym.spec(ENV_ID)
    assert spec.entry_point == "astarlab.envs.env:AStarLabEnv"
    assert spec.max_episode_steps is None  # the env truncates itself at max_episode_seconds


def test_make_in_fresh_interpreter_without_import():
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'astarlab' not in sys.modules\n"
        "env = gym.make('astarlab:AStarLab-v0', num_humans=2)\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, r, te, tr, info = env.step(env.action_space.sample())\n"
        "print(type(env.unwrapped).__name__, obs['lidar'].shape, info['outcome'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd="/")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["AStarLabEnv", "(360,)", "running"]


def test_import_envs_is_cheap():
    code = (
        "import sys, astarlab.envs\n"
        "heavy = [m for m in ('pymunk', 'numba', 'scipy', 'matplotlib') if m in sys.modules]\n"
        "print(heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


# ---------------------------------------------------------------- spaces, types, info
def test_spaces_types_and_info(lab_env):
    env = lab_env
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space
    assert env.action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    np.testing.assert_allclose(env.lidar_angles, -np.pi + 2 * np.pi * np.arange(360) / 360)
    keys = {
        "outcome", "is_success", "pose", "velocity", "goal", "time", "step", "geodesic_distance",
        "min_obstacle_distance", "min_human_distance", "num_humans", "reward_terms",
    }  # fmt: skip
    assert set(info) == keys
    assert info["outcome"] == "running" and info["step"] == 0 and info["time"] == 0.0
    assert type(info["num_humans"]) is int and info["num_humans"] == len(env.human_positions()) == 5
    for _ in range(5):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert obs in env.observation_space
        assert type(r) is float and type(term) is bool and type(trunc) is bool
        assert type(info["is_success"]) is bool
        assert all(type(v) is float for v in (*info["pose"], *info["velocity"], *info["goal"]))
        assert set(info["reward_terms"]) == {"progress", "success", "collision", "time", "intrusion"}
        assert math.isclose(r, sum(info["reward_terms"].values()), rel_tol=0, abs_tol=1e-12)
        assert info["outcome"] in ("running", "success", "collision_obstacle", "collision_human", "timeout")
        if term or trunc:
            break
    # observation content
    x, y, th = info["pose"]
    gx, gy = info["goal"]
    assert math.isclose(obs["goal"][0], min(math.hypot(gx - x, gy - y), 30.0), rel_tol=1e-6)
    bearing = math.atan2(gy - y, gx - x) - th
    assert math.isclose(math.cos(obs["goal"][1]), math.cos(bearing), abs_tol=1e-6)
    assert math.isclose(math.sin(obs["goal"][1]), math.sin(bearing), abs_tol=1e-6)
    v, w = info["velocity"]
    np.testing.assert_allclose(obs["velocity"], [v, w], rtol=1e-6)
    assert env.last_info is info


def test_lidar_observation_matches_pymunk_reference(lab_env):
    env = lab_env
    env.reset(seed=3, options={"num_humans": 8})
    for _ in range(3):
        obs, *_ = env.step(np.array([0.5, 0.3], np.float32))
    ref = env.world.lidar_reference(env.lidar_angles, 0.12, 8.0) / 8.0
    np.testing.assert_allclose(obs["lidar"], ref.astype(np.float32), atol=1e-6)
    assert (obs["lidar"] == 1.0).sum() == (ref >= 1.0).sum()


def test_static_map_is_the_scenario_grid(lab_env):
    lab_env.reset(seed=1)
    assert lab_env.static_map is lab_env.scenario.grid
    assert lab_env.static_map == S.lab_map()
    assert lab_env.human_positions().shape == (5, 2)


def test_default_config_consistent_with_scenarios():
    cfg = default_config()
    for k, v in S.SCENARIO_DEFAULTS.items():
        assert cfg[k] == v, k
    env = AStarLabEnv(config={"num_humans": 2}, lidar_beams=90)
    assert env.config["num_humans"] == 2 and env.config["lidar_beams"] == 90
    assert env.observation_space["lidar"].shape == (90,)
    assert AStarLabEnv(render_mode="rgb_array").render_mode == "rgb_array"


# ---------------------------------------------------------------- determinism
def test_determinism_300_steps_with_humans():
    kw = dict(num_humans=10, lidar_noise=0.01)
    a, b = AStarLabEnv(**kw), AStarLabEnv(**kw)
    oa, ia = a.reset(seed=42)
    ob, ib = b.reset(seed=42)
    assert _equal(oa, ob) and _equal(ia, ib)
    rng = np.random.default_rng(0)
    moved = 0.0
    for t in range(300):
        act = rng.uniform(-0.3, 1.0, 2).astype(np.float32)
        ra, rb = a.step(act), b.step(act)
        assert _equal(ra[0], rb[0]), f"obs differ at step {t}"
        assert ra[1:4] == rb[1:4], f"reward/flags differ at step {t}"
        assert _equal(ra[4], rb[4]), f"info differs at step {t}"
        assert np.array_equal(a.human_positions(), b.human_positions())
        if t == 0:
            p0 = a.human_positions()
        if ra[2] or ra[3]:
            assert _equal(a.reset(), b.reset())
    moved = np.abs(a.human_positions() - p0).max() if len(p0) else 0.0
    assert moved > 0.5  # the people did walk


def test_reset_seed_reproduces_people(lab_env):
    env = lab_env
    env.reset(seed=11, options={"num_humans": 6})
    h1 = list(env.scenario.humans)
    path1 = [env.step(np.array([0.2, 0.0], np.float32)) and env.human_positions() for _ in range(20)]
    env.reset(seed=12, options={"num_humans": 6})
    assert env.scenario.humans != h1
    env.reset(seed=11, options={"num_humans": 6})
    assert env.scenario.humans == h1
    path2 = [env.step(np.array([0.2, 0.0], np.float32)) and env.human_positions() for _ in range(20)]
    assert all(np.array_equal(p, q) for p, q in zip(path1, path2))


def test_pickle_round_trip_continues_identically(lab_env):
    env = lab_env
    env.reset(seed=0)  # runs all 25 steps (seed 5 ended in a collision at step 7)
    for _ in range(5):
        env.step(np.array([0.5, 0.2], np.float32))
    clone = pickle.loads(pickle.dumps(env))
    for t in range(20):
        act = np.array([0.6, -0.3 + 0.03 * t], np.float32)
        r1, r2 = env.step(act), clone.step(act)
        assert _equal(r1[0], r2[0]) and r1[1:4] == r2[1:4] and _equal(r1[4], r2[4]), t
        if r1[2] or r1[3]:  # ended (both): stepping on is an error for both
            for e in (env, clone):
                with pytest.raises(RuntimeError, match="after the episode ended"):
                    e.step(act)
            break
    assert t == 19 and not (r1[2] or r1[3])
    fresh = pickle.loads(pickle.dumps(AStarLabEnv(num_humans=1)))
    assert fresh.reset(seed=0)[0] in fresh.observation_space


def test_vector_envs_sync_and_async_agree():
    fns = [lambda: gym.make(ENV_ID, num_humans=3) for _ in range(2)]
    sync = gym.vector.SyncVectorEnv(fns)
    asyn = gym.vector.AsyncVectorEnv(fns)
    try:
        os_, _ = sync.reset(seed=[1, 2])
        oa, _ = asyn.reset(seed=[1, 2])
        assert os_["lidar"].shape == (2, 360)
        assert _equal(os_, oa)
        rng = np.random.default_rng(0)
        for _ in range(10):
            act = rng.uniform(-1, 1, (2, 2)).astype(np.float32)
            rs, ra = sync.step(act), asyn.step(act)
            assert _equal(rs[0], ra[0]) and np.array_equal(rs[1], ra[1])
            assert np.array_equal(rs[4]["outcome"], ra[4]["outcome"])
        assert not np.array_equal(os_["lidar"][0], os_["lidar"][1])
    finally:
        sync.close()
        asyn.close()


# ---------------------------------------------------------------- episode ends & reward
def test_success(lab_env):
    env = lab_env
    obs, info = env.reset(seed=0, options={"start": (1.17, 0.34, 0.0), "goal": (1.67, 0.34), "humans": []})
    assert info["pose"] == (1.17, 0.34, 0.0)
    total, progress, steps = 0.0, 0.0, 0
    while True:
        obs, r, term, trunc, info = env.step(np.array([1.0, 0.0], np.float32))
        total += r
        progress += info["reward_terms"]["progress"]
        steps += 1
        if term or trunc:
            break
    assert info["outcome"] == "success" and info["is_success"] is True and term and not trunc
    assert info["reward_terms"]["success"] == 10.0
    assert math.hypot(info["pose"][0] - 1.67, info["pose"][1] - 0.34) <= 0.25
    # potential-based: the progress terms telescope to the drop of the potential (~ 0.25 m)
    assert 0.2 < progress < 0.3
    assert math.isclose(total, progress + 10.0 + steps * (-0.01), abs_tol=1e-9)


def test_collision_with_obstacle(lab_env):
    env = lab_env
    # facing the west shelf (x <= -1.9) from 0.3 m
    env.reset(seed=0, options={"start": (-1.5, 0.3, math.pi), "goal": (1.17, 0.34), "humans": []})
    for _ in range(30):
        obs, r, term, trunc, info = env.step(np.array([1.0, 0.0], np.float32))
        if term:
            break
    assert info["outcome"] == "collision_obstacle" and term and not trunc
    assert info["reward_terms"]["collision"] == -10.0
    assert info["min_obstacle_distance"] < 0.01
    assert info["is_success"] is False


def test_collision_with_person_and_intrusion(lab_env):
    env = lab_env
    person = HumanSpec([[0.5, 0.34]], 0.0, "static", loop=False)
    obs, info = env.reset(
        seed=0, options={"start": (-0.4, 0.34, 0.0), "goal": (1.5, 0.19), "humans": [person]}
    )
    assert math.isclose(info["min_human_distance"], 0.9 - 0.45, abs_tol=1e-9)
    saw_intrusion = False
    for _ in range(40):
        obs, r, term, trunc, info = env.step(np.array([1.0, 0.0], np.float32))
        s = info["min_human_distance"]
        expect = -0.2 * (1 - max(s, 0.0) / 0.45) if s < 0.45 else 0.0
        assert math.isclose(info["reward_terms"]["intrusion"], expect, abs_tol=1e-12)
        saw_intrusion |= expect < 0
        if term:
            break
    assert saw_intrusion
    assert info["outcome"] == "collision_human" and info["reward_terms"]["collision"] == -10.0


def test_timeout_truncates():
    env = AStarLabEnv(max_episode_seconds=1.0, num_humans=0)
    env.reset(seed=0)
    for t in range(1, 11):
        obs, r, term, trunc, info = env.step(np.zeros(2, np.float32))
        assert not term
        assert trunc == (t == 10)
    assert info["outcome"] == "timeout" and info["step"] == 10 and math.isclose(info["time"], 1.0)


def test_geodesic_distance_matches_the_planner_field(lab_env):
    env = lab_env
    for seed in range(3):
        _, info = env.reset(seed=seed)
        g = S.inflated(env.static_map, 0.2)
        ref = geodesic_distance(g, g.world_to_cell(info["goal"]))[tuple(g.world_to_cell(info["pose"][:2]))]
        assert math.isfinite(ref)
        # the env's field is on 0.05 m cells: a few cells of slack
        assert abs(info["geodesic_distance"] - ref) <= 0.1 + 0.01 * ref, (
            seed,
            info["geodesic_distance"],
            ref,
        )


def test_reset_options_are_per_episode(lab_env):
    env = lab_env
    env.reset(seed=0, options={"num_humans": 0, "lidar_range": 4.0})
    assert env.world.num_humans == 0 and env.config["lidar_range"] == 4.0
    obs, _ = env.reset(seed=0)
    assert env.world.num_humans == 5 and env.config["lidar_range"] == 8.0
    obs, _ = env.reset(seed=0, options={"scenario": "crossing", "crossing_variant": 2})
    assert env.scenario.name == "crossing" and env.scenario.meta["crossing_variant"] == 2
    assert env.world.num_humans == 1


# ---------------------------------------------------------------- rendering
def test_render_rgb_array_draws_the_scene():
    env = AStarLabEnv(render_mode="rgb_array", num_humans=3)
    _, info = env.reset(seed=2)
    f = env.render()
    assert f.dtype == np.uint8 and f.shape == (800, 560, 3)
    r = env._renderer
    # walls where the map is occupied (sampled pixel centres)
    rows = np.arange(5, 800, 37)
    cols = np.arange(5, 560, 29)
    xs = r.xmin + (cols + 0.5) / r.scale
    ys = r.ymax - (rows + 0.5) / r.scale
    yy, xx = np.meshgrid(ys, xs, indexing="ij")
    cells = env.static_map.world_to_cell(np.stack([xx, yy], -1).reshape(-1, 2))
    occ = env.static_map.occupied[cells[:, 0], cells[:, 1]].reshape(yy.shape)
    sub = f[np.ix_(rows, cols)]
    robot_or_people = (sub != np.array([40, 40, 48])).any(-1) & occ
    assert robot_or_people.sum() <= 2  # only overlays may cover a wall pixel
    # robot colour at the robot, person colour at each person
    x, y, th = info["pose"]
    behind = (x - 0.1 * math.cos(th), y - 0.1 * math.sin(th))  # the heading line is drawn ahead
    cx, cy = r.to_px(behind)[0].astype(int)
    assert tuple(f[cy, cx]) == (20, 60, 200)
    ahead = (x + 0.12 * math.cos(th), y + 0.12 * math.sin(th))
    cx, cy = r.to_px(ahead)[0].astype(int)
    assert tuple(f[cy, cx]) == (255, 255, 255)
    for hx, hy in r.to_px(env.human_positions()).astype(int):
        assert tuple(f[hy, hx]) in {(245, 150, 30), (20, 60, 200)}
    # the path overlay changes pixels; clearing it restores the frame
    env.set_path_overlay([[0.0, 0.0], [1.0, 1.0], [2.0, -1.0]])
    g = env.render()
    assert (g != f).any(axis=-1).sum() > 100
    env.set_path_overlay(None)
    assert np.array_equal(env.render(), f)
    with pytest.raises(ValueError, match="N x 2"):
        env.set_path_overlay([1, 2, 3])
    env.close()


def test_render_human_headless_agg():
    code = (
        "import warnings; warnings.simplefilter('error')\n"
        "import numpy as np\n"
        "from astarlab.envs import AStarLabEnv\n"
        "env = AStarLabEnv(render_mode='human', num_humans=2)\n"
        "env.reset(seed=0)\n"
        "for _ in range(3): env.step(np.array([0.5, 0.1], np.float32))\n"
        "assert env.render() is None\n"
        "env.close(); env.close()\n"
        "print('ok')\n"
    )
    envvars = {**os.environ, "MPLBACKEND": "Agg"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=envvars
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_render_without_mode_warns_and_returns_none(lab_env):
    lab_env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert lab_env.render() is None


# ---------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"lidar_beams": -5}, "lidar_beams.*integer >= 1"),
        ({"lidar_beams": 2.5}, "lidar_beams"),
        ({"scenario": "kitchen"}, "unknown scenario 'kitchen'.*lab.*random.*crossing"),
        ({"scenario": "ros:/no/such/map.yaml"}, "cannot read the map YAML"),
        ({"lidar_range": -1.0}, "lidar_range"),
        ({"lidar_min_range": 9.0}, "lidar_min_range"),
        ({"lidar_noise": -0.1}, "lidar_noise"),
        ({"robot_radius": 0.0}, "robot_radius"),
        ({"human_speed": (1.3, 0.2)}, "human_speed"),
        ({"num_humans": -1}, "num_humans"),
        ({"crossing_variant": 7}, "crossing_variant"),
        ({"max_episode_seconds": float("nan")}, "max_episode_seconds"),
        ({"render_mode": "ascii"}, "render_mode"),
        ({"lidar_beam": 10}, r"unknown config key\(s\) \['lidar_beam'\]; valid keys: .*lidar_beams"),
    ],
)
def test_bad_config_raises_at_make(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AStarLabEnv(**kwargs)
    with pytest.raises(ValueError, match=match), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gym.make's own note on an undeclared render_mode
        gym.make(ENV_ID, **kwargs)


def test_unreadable_ros_map(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(ValueError, match="unreadable map"):
        AStarLabEnv(scenario=f"ros:{bad}")


def test_ros_map_cache_is_keyed_by_resolved_path_and_mtime(tmp_path):
    import shutil

    from astarlab.envs import maps

    for name in ("lab.yaml", "lab.pgm"):
        shutil.copy(ROOT / "envs" / "maps" / name, tmp_path / name)
    yaml = tmp_path / "lab.yaml"
    g1 = maps.ros_map(str(yaml))
    assert maps.ros_map(str(tmp_path / "." / "lab.yaml")) is g1  # same resolved path
    assert g1 == maps.lab_map() and not g1.occupied.flags.writeable
    st = yaml.stat()
    os.utime(yaml, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    g2 = maps.ros_map(str(yaml))
    assert g2 is not g1 and g2 == g1  # a new mtime is a new entry


def test_split_modules_back_the_old_names():
    """env.py's config / reward and scenarios' maps moved to their own modules (issue 12);
    the old public names are the same objects and no env module reaches into another's
    underscored names."""
    from astarlab import envs as E
    from astarlab.envs import config, maps
    from astarlab.envs import env as env_mod

    assert E.default_config is config.default_config is env_mod.default_config
    assert AStarLabEnv.metadata["render_modes"] is config.RENDER_MODES
    for name in ("lab_map", "crossing_map", "inflated", "random_map"):
        assert getattr(S, name) is getattr(maps, name)
    srcs = [*sorted((ROOT / "envs").glob("*.py")), ROOT / "envs" / "maps" / "__init__.py"]
    for src in srcs:
        text = src.read_text()
        assert not re.search(r"\b_sc\._|scenarios\._[a-z]|from \.\w* import \(?\s*_[a-z]", text), src.name


@pytest.mark.parametrize(
    "options, match",
    [
        ({"goal": (-2.35, 0.0)}, "goal .* inside an obstacle"),
        ({"goal": (0.0, 0.0, 0.0)}, "goal must be finite coordinates"),
        ({"start": (20.0, 0.0, 0.0)}, "start .* outside the map"),
        ({"scenario": "kitchen"}, "unknown scenario"),
        ({"lidar_beams": 10}, "lidar_beams.* at make time"),
        ({"num_humanz": 1}, r"unknown reset option\(s\) \['num_humanz'\]; valid keys: .*num_humans"),
        ({"humans": [1, 2]}, r"'humans'\[0\] must be a HumanSpec"),
        ({"lidar_noise": -1.0}, "lidar_noise"),
    ],
)
def test_bad_reset_options(lab_env, options, match):
    with pytest.raises(ValueError, match=match):
        lab_env.reset(seed=0, options=options)


def test_unreachable_goal_raises(tmp_path):
    from astarlab.planners import OccupancyGrid

    occ = np.zeros((60, 120), bool)  # two rooms, no door
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = occ[:, 60] = True
    path = OccupancyGrid.from_array(occ, 0.05, (0.0, 0.0)).to_ros_yaml(tmp_path / "two.yaml")
    env = AStarLabEnv(scenario=f"ros:{path}", num_humans=0)
    with pytest.raises(ValueError, match="not reachable"):
        env.reset(seed=0, options={"start": (1.5, 1.5, 0.0), "goal": (4.5, 1.5)})
    _, info = env.reset(seed=0, options={"start": (1.5, 1.5, 0.0), "goal": (2.5, 1.0)})
    assert info["goal"] == (2.5, 1.0)
    # sampled episodes stay in one room
    for seed in range(3):
        _, info = env.reset(seed=seed)
        assert (info["pose"][0] < 3.0) == (info["goal"][0] < 3.0)


@pytest.mark.parametrize("bad", [[float("nan"), 0.0], [0.0, float("inf")], [-float("inf"), 1.0]])
def test_nan_action_raises(lab_env, bad):
    lab_env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be finite"):
        lab_env.step(np.array(bad, np.float32))


def test_wrong_action_shape_raises(lab_env):
    lab_env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be 2 numbers"):
        lab_env.step(np.zeros(3, np.float32))


def test_step_before_reset_raises():
    with pytest.raises(RuntimeError, match="before reset"):
        AStarLabEnv().step(np.zeros(2, np.float32))
