"""CrowdNav's scenarios (``circle_crossing``, ``square_crossing``) and the scenario presets.

References: an independent transcription of CrowdNav's ``generate_circle_crossing_human`` /
``generate_square_crossing_human`` (C. Chen et al., "Crowd-Robot Interaction", ICRA 2019; scalar
loops over agents, as CrowdNav writes them) fed with an identically seeded generator must give the
very same people; the sampling's defining properties are checked by brute force over many seeds.
"""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import astarlab
from astarlab.envs import scenarios as S
from astarlab.envs.config import Config, default_config, episode_config, make_config
from astarlab.envs.env import AStarLabEnv
from astarlab.envs.maps import open_map

CROWD = ("circle_crossing", "square_crossing")
DISC = 0.2


# ------------------------------------------------------------------ a second implementation
class _Agent:
    def __init__(self, px, py, gx, gy, radius):
        self.px, self.py, self.gx, self.gy, self.radius = px, py, gx, gy, radius


def _tries():
    """CrowdNav's ``while True``, bounded (a test must end)."""
    yield from range(10**5)
    raise AssertionError("reference sampler: no room for the next person")


def _crowdnav_reference(rng, square, n, r, w, hr, rr, v_lo, v_hi):
    """CrowdNav's loops, transcribed: the robot at (0, -r) -> (0, r); one preferred speed draw per
    person first (this project's addition; CrowdNav's v_pref is fixed)."""
    robot = _Agent(0.0, -r, 0.0, r, rr)
    humans = []
    for _ in range(n):
        v = rng.uniform(v_lo, v_hi)
        if not square:
            for _ in _tries():
                angle = rng.random() * np.pi * 2
                px_noise = (rng.random() - 0.5) * v
                py_noise = (rng.random() - 0.5) * v
                px = r * np.cos(angle) + px_noise
                py = r * np.sin(angle) + py_noise
                collide = False
                for a in [robot] + humans:
                    min_dist = hr + a.radius + DISC
                    if (
                        math.hypot(px - a.px, py - a.py) < min_dist
                        or math.hypot(px - a.gx, py - a.gy) < min_dist
                    ):
                        collide = True
                        break
                if not collide:
                    break
            humans.append(_Agent(px, py, -px, -py, hr))
            continue
        sign = -1 if rng.random() > 0.5 else 1
        for _ in _tries():
            px = rng.random() * w * 0.5 * sign
            py = (rng.random() - 0.5) * w
            if all(math.hypot(px - a.px, py - a.py) >= hr + a.radius + DISC for a in [robot] + humans):
                break
        for _ in _tries():
            gx = rng.random() * w * 0.5 * -sign
            gy = (rng.random() - 0.5) * w
            if all(math.hypot(gx - a.gx, gy - a.gy) >= hr + a.radius + DISC for a in [robot] + humans):
                break
        humans.append(_Agent(px, py, gx, gy, hr))
    return humans


CFG = {"num_humans": 5, "human_radius": 0.3, "robot_radius": 0.3, "human_speed": (1.0, 1.0)}


@pytest.mark.parametrize("name", CROWD)
@pytest.mark.parametrize(
    "cfg",
    [
        CFG,
        {
            **CFG,
            "num_humans": 7,
            "human_speed": (0.5, 1.5),
            "robot_radius": 0.2,
            "crowd_circle_radius": 3.5,
            "crowd_square_width": 6.0,
        },
    ],
)
def test_people_equal_crowdnavs_transcribed_loops(name, cfg):
    full = {**S.SCENARIO_DEFAULTS, **cfg}
    for seed in range(15):
        sc = S.make_scenario(name, np.random.default_rng(seed), cfg)
        sizes = (
            full["crowd_circle_radius"],
            full["crowd_square_width"],
            full["human_radius"],
            full["robot_radius"],
        )
        ref = _crowdnav_reference(
            np.random.default_rng(seed),
            name == "square_crossing",
            full["num_humans"],
            *sizes,
            *full["human_speed"],
        )
        assert len(sc.humans) == len(ref) == full["num_humans"]
        for h, a in zip(sc.humans, ref):
            assert h.route.tolist() == [[a.px, a.py], [a.gx, a.gy]]
            assert h.loop is False and h.behaviour == "crossing" and h.start_delay == 0.0
        r = full["crowd_circle_radius"]
        assert sc.start == (0.0, -r, math.pi / 2) and sc.goal == (0.0, r)


def _pairwise_min(a, b):
    d = np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])
    return d


def test_circle_crossing_sampling_properties():
    r, hr, rr = 4.0, 0.3, 0.2
    for seed in range(60):
        sc = S.make_scenario("circle_crossing", np.random.default_rng(seed), {"human_speed": (0.8, 1.2)})
        p = np.array([h.route[0] for h in sc.humans])
        g = np.array([h.route[-1] for h in sc.humans])
        v = np.array([h.speed for h in sc.humans])
        assert len(p) == 5 and ((v >= 0.8) & (v <= 1.2)).all()
        assert np.array_equal(g, -p)  # antipodal goals
        # on the circle within the noise band: |noise_x|, |noise_y| <= v / 2
        assert (np.abs(np.hypot(p[:, 0], p[:, 1]) - r) <= v / math.sqrt(2) + 1e-12).all()
        # some angle a puts p - r (cos a, sin a) inside the noise box (brute force over 20,000 angles)
        a = np.linspace(0, 2 * math.pi, 20000, endpoint=False)
        box = (np.abs(p[:, None, 0] - r * np.cos(a)) <= v[:, None] / 2 + 1e-3) & (
            np.abs(p[:, None, 1] - r * np.sin(a)) <= v[:, None] / 2 + 1e-3
        )
        assert box.any(axis=1).all()
        # CrowdNav's spacing: each start clear of the robot's start and goal and the earlier starts/goals
        robot = np.array([sc.start[:2], sc.goal])
        assert (_pairwise_min(p, robot) >= hr + rr + DISC).all()
        for i in range(1, len(p)):
            earlier = np.concatenate([p[:i], g[:i]])
            assert (_pairwise_min(p[i : i + 1], earlier) >= 2 * hr + DISC).all()


def test_square_crossing_sampling_properties():
    w, hr, rr = 10.0, 0.3, 0.2
    sides = set()
    for seed in range(60):
        sc = S.make_scenario("square_crossing", np.random.default_rng(seed), {})
        p = np.array([h.route[0] for h in sc.humans])
        g = np.array([h.route[-1] for h in sc.humans])
        assert len(p) == 5 and all(h.speed == 1.0 for h in sc.humans)  # the preset's 1 m/s
        assert (np.abs(p) <= w / 2).all() and (np.abs(g) <= w / 2).all()
        assert (np.sign(p[:, 0]) * np.sign(g[:, 0]) <= 0).all()  # start and goal on opposite sides
        sides |= set(np.sign(p[:, 0]).tolist())
        assert (_pairwise_min(p, np.array([sc.start[:2]])) >= hr + rr + DISC).all()
        assert (_pairwise_min(g, np.array([sc.goal])) >= hr + rr + DISC).all()
        dp, dg = _pairwise_min(p, p), _pairwise_min(g, g)
        off = ~np.eye(len(p), dtype=bool)
        assert (dp[off] >= 2 * hr + DISC).all() and (dg[off] >= 2 * hr + DISC).all()
    assert sides == {-1.0, 1.0}


def test_open_map_has_only_its_border_and_is_cached():
    sc = S.make_scenario("circle_crossing", np.random.default_rng(0), {})
    grid = sc.grid
    assert grid is open_map(7.5) and grid.occupied.flags.writeable is False
    x0, x1, y0, y1 = grid.extent
    assert x0 == y0 == -x1 == -y1 and x1 >= 4.0 + 0.5 + 3.0
    t = 2  # 0.1 m walls
    inner = grid.occupied[t:-t, t:-t]
    assert not inner.any() and grid.occupied[:t].all() and grid.occupied[:, -t:].all()
    assert S.make_scenario("square_crossing", np.random.default_rng(0), {}).grid.extent[1] >= 5.0 + 3.0


def test_fewer_people_when_they_do_not_fit():
    sc = S.make_scenario("circle_crossing", np.random.default_rng(0), {"num_humans": 80})
    assert 10 < len(sc.humans) < 80  # ~25 m of circle at >= 0.8 m apart


@pytest.mark.parametrize("name", CROWD)
def test_same_seed_same_episode(name):
    a = AStarLabEnv(scenario=name)
    b = AStarLabEnv(scenario=name)
    _, ia = a.reset(seed=11)
    _, ib = b.reset(seed=11)
    assert ia["pose"] == ib["pose"] and a.scenario.humans == b.scenario.humans
    _, ic = b.reset(seed=12)
    assert a.scenario.humans != b.scenario.humans


# ------------------------------------------------------------------ presets
PRESET = {"num_humans": 5, "human_radius": 0.3, "human_speed": (1.0, 1.0), "human_policy": "orca",
          "humans_react_to_robot": False, "max_episode_seconds": 25.0}  # fmt: skip


@pytest.mark.parametrize("name", CROWD)
def test_preset_applies_to_keys_the_user_did_not_set(name):
    env = gym.make(astarlab.ENV_ID, scenario=name, v_max=1.0, num_humans=3)
    cfg = env.unwrapped.config
    assert cfg["v_max"] == 1.0 and cfg["num_humans"] == 3
    assert {k: cfg[k] for k in PRESET if k != "num_humans"} == {
        k: v for k, v in PRESET.items() if k != "num_humans"
    }
    assert cfg["robot_radius"] == default_config()["robot_radius"]  # the robot stays the env's
    _, info = env.reset(seed=0)
    assert info["num_humans"] == 3
    env.close()


def test_an_explicit_value_equal_to_the_default_wins():
    cfg = make_config({"max_episode_seconds": 60.0}, None, {"scenario": "circle_crossing"})
    assert isinstance(cfg, Config) and cfg.explicit == {"max_episode_seconds", "scenario"}
    assert cfg["max_episode_seconds"] == 60.0 and cfg["human_radius"] == 0.3


def test_reset_options_swap_the_presets():
    base = make_config(None, None, {"human_radius": 0.28})  # lab
    ep, _ = episode_config(base, {"scenario": "circle_crossing"})
    assert ep["human_radius"] == 0.28  # the user's
    assert {k: ep[k] for k in PRESET if k != "human_radius"} == {
        k: v for k, v in PRESET.items() if k != "human_radius"
    }
    ep, _ = episode_config(base, {"scenario": "circle_crossing", "max_episode_seconds": 40.0})
    assert ep["max_episode_seconds"] == 40.0  # the option's
    crowd = make_config(None, None, {"scenario": "square_crossing", "num_humans": 7})
    ep, _ = episode_config(crowd, {"scenario": "lab"})
    d = default_config()
    assert ep["num_humans"] == 7 and all(ep[k] == d[k] for k in PRESET if k != "num_humans")
    ep, _ = episode_config(crowd, {"scenario": "circle_crossing"})  # preset to preset: unchanged
    assert ep == dict(crowd) | {"scenario": "circle_crossing"}
    # a plain dict: keys equal to the defaults and its scenario's preset count as not set
    ep, _ = episode_config(dict(crowd), {"scenario": "lab"})
    assert ep["num_humans"] == 7 and ep["max_episode_seconds"] == d["max_episode_seconds"]


def test_env_reset_with_a_scenario_option_uses_its_preset():
    env = AStarLabEnv()
    _, info = env.reset(seed=0, options={"scenario": "circle_crossing"})
    assert env.config["max_episode_seconds"] == 25.0 and env.config["human_radius"] == 0.3
    assert info["pose"] == (0.0, -4.0, math.pi / 2) and info["num_humans"] == 5
    _, info = env.reset(seed=0)
    assert env.config["max_episode_seconds"] == 60.0 and env.scenario.name == "lab"


def test_pickled_env_keeps_the_explicit_keys():
    import pickle

    env = AStarLabEnv(scenario="circle_crossing", max_episode_seconds=30.0)
    copy = pickle.loads(pickle.dumps(env))
    assert copy._base_config.explicit == {"scenario", "max_episode_seconds"}


@pytest.mark.parametrize("key, value, match", [
    ("crowd_circle_radius", 0.0, "crowd_circle_radius"),
    ("crowd_square_width", -1.0, "crowd_square_width"),
])  # fmt: skip
def test_bad_crowd_sizes(key, value, match):
    with pytest.raises(ValueError, match=match):
        AStarLabEnv(scenario="circle_crossing", **{key: value})
    with pytest.raises(ValueError, match=match):
        S.make_scenario("circle_crossing", np.random.default_rng(0), {key: value})


def test_a_given_start_and_goal_are_kept_and_avoided():
    sc = S.make_scenario(
        "circle_crossing", np.random.default_rng(4), {}, start=(-3.0, 0.0, 0.0), goal=(3.0, 0.0)
    )
    assert sc.start == (-3.0, 0.0, 0.0) and sc.goal == (3.0, 0.0)
    p = np.array([h.route[0] for h in sc.humans])
    assert (_pairwise_min(p, np.array([[-3.0, 0.0], [3.0, 0.0]])) >= 0.3 + 0.2 + DISC).all()


# ------------------------------------------------------------------ the env checker
@pytest.mark.parametrize("name", CROWD)
def test_gymnasium_check_env(name):
    from gymnasium.utils.env_checker import check_env

    pytest.importorskip("matplotlib").use("Agg")
    env = gym.make(astarlab.ENV_ID, scenario=name)
    env.reset(seed=0)  # the checker's first reset() takes no seed: the same episodes on every run
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    env.close()
    assert not [str(w.message) for w in rec]


# ------------------------------------------------------------------ the crowdnav and crowd suites
def _shipped_runs(monkeypatch):
    """The shipped several-run suites, read with the circle/square scenarios accepted by the suite-file
    reader (``envs.suite_file.BASE_SCENARIOS``; a no-op once it lists them)."""
    from astarlab.envs import suite_file as env_suite_file
    from astarlab.evaluation import suites

    names = tuple(dict.fromkeys((*env_suite_file.BASE_SCENARIOS, *CROWD)))
    monkeypatch.setattr(env_suite_file, "BASE_SCENARIOS", names)
    runs = {name: suites.builtin_runs(name) for name in ("crowd", "crowdnav")}
    monkeypatch.setattr(suites, "MULTI_RUN_SUITES", runs)
    monkeypatch.setattr(suites, "_UNREADABLE", {})
    return runs


def test_the_shipped_crowdnav_and_crowd_suites(monkeypatch):
    from astarlab.evaluation.suite_file import shipped_file, validate_suite_file

    runs = _shipped_runs(monkeypatch)
    assert validate_suite_file(shipped_file("crowdnav")) == [] == validate_suite_file(shipped_file("crowd"))
    fast, slow, fast_ev, slow_ev = runs["crowdnav"]
    for r, v, evasion in ((fast, 1.0, False), (slow, 0.5, False), (fast_ev, 1.0, True), (slow_ev, 0.5, True)):
        assert (r["scenario"], r["episodes"], r["humans"], r["seed"]) == ("circle_crossing", 500, 5, 0)
        assert r["config"] == {"v_max": v, "robot_radius": 0.3, "goal_tolerance": 0.3}
        (agent,) = r["agents"]
        assert agent["name"] == "improved_astar" and agent["params"].get("desired_linear_vel", 0.5) == v
        assert agent["params"].get("evasion", False) is evasion
    lab, circle = runs["crowd"]
    assert (lab["scenario"], lab["humans"], lab["episodes"], lab.get("config")) == ("lab", 10, 100, None)
    assert (circle["scenario"], circle["episodes"]) == ("circle_crossing", 100)
    assert lab["agents"] == circle["agents"] == (*ev_default_agents(), "orca")


def ev_default_agents():
    from astarlab.evaluation.common import DEFAULT_AGENTS

    return DEFAULT_AGENTS


def test_suite_crowdnav_runs_from_the_command_line(monkeypatch, tmp_path, capsys):
    from astarlab import evaluate as ev

    _shipped_runs(monkeypatch)
    out = tmp_path / "cn"
    argv = ["--suite", "crowdnav", "--agents", "apf", "--episodes", "2", "--out", str(out), "--no-plots",
            "--no-progress", "--episode-timeout", "0"]  # fmt: skip
    assert ev.main(argv) == 0
    printed = capsys.readouterr().out
    assert "| v1.0 | apf |" in printed and "| v0.5 | apf |" in printed
    for run in ("v1.0", "v0.5", "v1.0-evasion", "v0.5-evasion"):
        md = (out / run / "summary.md").read_text()
        assert "## Social metrics" in md and "## CrowdNav" in md
        import json

        summary = json.loads((out / run / "summary.json").read_text())
        (cn,) = summary["crowdnav"]
        rows = json.loads((out / run / "episodes.json").read_text())
        assert len(rows) == 2 and all(r["scenario"] == "circle_crossing" for r in rows)
        assert cn["success"] == sum(r["outcome"] == "success" for r in rows) / 2
        steps = sum(r["steps"] for r in rows)
        assert cn["discomfort"] == pytest.approx(sum(r["discomfort_steps"] for r in rows) / steps)
    top = (out / "summary.md").read_text()
    assert top.count("### CrowdNav") == 4 and "## v1.0" in top and "## v0.5-evasion" in top
    assert ev.main(["--suite", "crowdnav", "--scenario", "lab", "--out", str(tmp_path / "x")]) == 2
    assert "fixes its scenarios" in capsys.readouterr().err
