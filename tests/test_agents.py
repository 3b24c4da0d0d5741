"""Tests of astarlab.agents: APF law, registry (synthetic inputs), then episodes on the real env.

The controller and the dynamic costmap are tested in ``test_controller.py``. The episode tests
drive the real env (``AStarLab-v0``) and are the slowest of the suite; they are split in small
parametrised cases so that pytest-xdist spreads them.
"""

from __future__ import annotations

import math
import sys
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from astarlab.agents import AGENT_NAMES, agent_params, make_agent
from astarlab.agents.apf import APFAgent
from astarlab.agents.controller import RPPParams
from astarlab.envs.people.router import polyline_distance


# ===================================================================== helpers
def _stub_env(beams=360, lidar_range=8.0, grid=None):
    cfg = {"v_max": 0.5, "w_max": 1.0, "dt": 0.1, "robot_radius": 0.2, "lidar_range": lidar_range,
           "lidar_min_range": 0.12, "goal_tolerance": 0.25, "lidar_noise": 0.0}
    angles = -math.pi + 2 * math.pi * np.arange(beams) / beams
    u = SimpleNamespace(config=cfg, lidar_angles=angles, static_map=grid,
                        action_space=gym.spaces.Box(-1, 1, (2,), np.float32),
                        last_info={"step": 0, "time": 0.0, "pose": (0.0, 0.0, 0.0), "goal": (1.0, 0.0)})
    u.unwrapped = u
    return u


# ======================================================================= APF
def test_apf_force_law_matches_khatib():
    env = _stub_env(beams=360)
    agent = APFAgent(env, seed=0)
    obs = {"lidar": np.ones(360, np.float32), "goal": np.array([3.0, 0.0], np.float32),
           "velocity": np.zeros(2, np.float32)}
    agent.reset(obs, env.last_info)
    p = agent.params
    # attraction: conic beyond d_star, quadratic inside
    assert np.allclose(agent.attractive(3.0, 0.5), 5.0 * 1.0 * np.array([math.cos(0.5), math.sin(0.5)]))
    assert np.allclose(agent.attractive(0.4, -1.0), 5.0 * 0.4 * np.array([math.cos(-1.0), math.sin(-1.0)]))
    # repulsion: two point obstacles in different sectors, each eta (1/rho - 1/rho0) / rho^2 away
    ranges = np.full(360, 8.0)
    ranges[180] = 0.2 + 0.3  # straight ahead (angle 0), clearance 0.3
    ranges[270] = 0.2 + 0.5  # at +90 deg, clearance 0.5
    ranges[90] = 0.2 + 0.9  # at -90 deg, beyond rho_0: no force
    f = agent.repulsive(ranges)  # far from the goal: Khatib's law unscaled
    m1 = p["eta"] * (1 / 0.3 - 1 / p["rho_0"]) / 0.3**2
    m2 = p["eta"] * (1 / 0.5 - 1 / p["rho_0"]) / 0.5**2
    assert np.allclose(f, [-m1, -m2], atol=1e-9)
    # the nearest beam of a sector counts once: a second, farther beam in the same sector adds nothing
    ranges[181] = 0.6
    assert np.allclose(agent.repulsive(ranges), f)
    # within goal_repulsion_radius of the goal the repulsion fades as (d_goal / radius)^2
    assert np.allclose(agent.repulsive(ranges, 0.5), 0.25 * f)


def test_apf_turns_toward_the_force_and_escapes_when_stuck():
    env = _stub_env(beams=360)
    agent = APFAgent(env, seed=0, stuck_time=1.0, escape_time=2.0)
    free = np.ones(360, np.float32)
    info = {"step": 0, "time": 0.0, "pose": (0.0, 0.0, 0.0), "goal": (0.0, 3.0)}
    obs = {"lidar": free, "goal": np.array([3.0, math.pi / 2], np.float32),
           "velocity": np.zeros(2, np.float32)}
    agent.reset(obs, info)
    a = agent.act(obs, info)
    assert a[0] == pytest.approx(0.0, abs=1e-6) and a[1] == pytest.approx(1.0)  # goal at 90 deg: turn left
    obs["goal"] = np.array([3.0, 0.0], np.float32)
    a = agent.act(obs, info)
    assert a[0] == pytest.approx(1.0) and a[1] == pytest.approx(0.0)
    # a wall straight ahead at clearance 0.25 with the goal behind it: no progress -> escape phase
    ranges = np.full(360, 8.0)
    ranges[150:211] = 0.45 / np.cos(env.lidar_angles[150:211])
    obs["lidar"] = (ranges / 8.0).astype(np.float32)
    for k in range(1, 25):
        info = {**info, "step": k, "time": 0.1 * k}
        agent.act(obs, info)
    assert agent.mode == "escape" and agent.escapes == 1
    a = agent.act(obs, {**info, "time": 2.6})
    # wall following: heading roughly parallel to the wall (+-90 deg), i.e. turning
    assert abs(a[1]) > 0.5
    agent.act(obs, {**info, "time": 4.7})
    assert agent.mode == "descend"  # the phase ended after escape_time


# ================================================================== registry
def test_registry_names_and_errors():
    assert set(AGENT_NAMES) == {"improved_astar", "astar", "theta_star", "apf", "ppo", "sac", "sb3", "random",
                                "orca"}
    env = _stub_env()
    with pytest.raises(ValueError, match="valid agents.*improved_astar"):
        make_agent("dijkstra", env)
    with pytest.raises(ValueError, match="valid parameters.*lookahead_dist"):
        make_agent("improved_astar", env, lookahed_dist=0.5)
    with pytest.raises(ValueError, match="fixed by its name"):
        make_agent("astar", env, method="improved")
    with pytest.raises(ValueError, match="valid parameters.*k_att"):
        make_agent("apf", env, kp=5)
    with pytest.raises(ValueError, match="valid methods"):
        from astarlab.agents.planner_agent import PlannerAgent

        PlannerAgent(env, method="dijkstra")
    with pytest.raises(ValueError, match="escape"):
        make_agent("apf", env, escape="teleport")
    assert "safety_margin" in agent_params("theta_star") and "method" not in agent_params("theta_star")
    r = make_agent("random", env, seed=3)
    assert r.name == "random"


def test_rl_hook_missing_module_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "astarlab.agents.rl", None)
    with pytest.raises(ImportError, match="agents/rl.py is missing"):
        make_agent("ppo", _stub_env())


def test_random_agent_is_seeded_and_in_bounds():
    env = _stub_env()
    obs = {"lidar": np.ones(360, np.float32), "goal": np.array([1.0, 0.0], np.float32),
           "velocity": np.zeros(2, np.float32)}
    a1 = make_agent("random", env, seed=7)
    a2 = make_agent("random", env, seed=7)
    s1 = np.array([a1.act(obs, env.last_info) for _ in range(50)])
    s2 = np.array([a2.act(obs, env.last_info) for _ in range(50)])
    assert np.array_equal(s1, s2) and s1.dtype == np.float32 and s1.shape == (50, 2)
    assert (np.abs(s1) <= 1).all() and s1.std(axis=0).min() > 0.3
    a3 = make_agent("random", env, seed=8)
    assert not np.array_equal(s1, np.array([a3.act(obs, env.last_info) for _ in range(50)]))


# ================================================================== episodes
# The real env. Lean: no rendering, tight time limits, one parametrised case per agent so that
# pytest-xdist spreads them (the 20 + 20 lab episodes per planner are the slowest tests here).
PLANNERS = ("improved_astar", "astar", "theta_star")


def _make_env(**kwargs):
    import astarlab  # noqa: F401  (registers AStarLab-v0)

    return gym.make("AStarLab-v0", **kwargs)


def _episode(env, agent, seed=None, options=None):
    """Run one episode with act(); returns (last info, poses (N, 3), commanded omegas)."""
    obs, info = env.reset(seed=seed, options=options)
    agent.reset(obs, info)
    poses = [info["pose"]]
    while True:
        obs, _, term, trunc, info = env.step(agent.act(obs, info))
        poses.append(info["pose"])
        if term or trunc:
            return info, np.asarray(poses, dtype=float)


def _turns(theta, dt: float) -> int:
    """Turns of a driven trajectory: maximal runs of steps with |omega| > 0.2 rad/s of one sign whose
    net heading change exceeds 15 degrees (omega from consecutive headings)."""
    dth = (np.diff(theta) + np.pi) % (2 * np.pi) - np.pi
    w = dth / dt
    sign = np.where(w > 0.2, 1, np.where(w < -0.2, -1, 0))
    n, i = 0, 0
    while i < len(sign):
        if sign[i] == 0:
            i += 1
            continue
        j = i
        while j + 1 < len(sign) and sign[j + 1] == sign[i]:
            j += 1
        n += abs(float(np.sum(dth[i : j + 1]))) > math.radians(15)
        i = j + 1
    return n


def test_turn_count_reference():
    # A square driven corner to corner: three 90-degree turns (rotations at 1 rad/s) and straights.
    th = np.concatenate([np.zeros(10), np.linspace(0, math.pi / 2, 17)[1:], np.full(10, math.pi / 2),
                         np.linspace(math.pi / 2, math.pi, 17)[1:], np.full(10, math.pi),
                         np.linspace(math.pi, 1.5 * math.pi, 17)[1:], np.full(5, 1.5 * math.pi)])
    assert _turns(th, 0.1) == 3
    assert _turns(np.linspace(0, math.radians(10), 30), 0.1) == 0  # slow drift is no turn
    assert _turns(np.r_[0.0, 0.1, 0.0, 0.1], 0.1) == 0  # wiggles below 15 degrees


@pytest.mark.parametrize("name", PLANNERS)
def test_planner_agents_lab_without_humans(name):
    env = _make_env(scenario="lab", max_episode_seconds=45.0)
    agent = make_agent(name, env)
    outcomes = []
    for seed in range(20):
        info, _ = _episode(env, agent, seed=seed, options={"humans": []})
        outcomes.append(info["outcome"])
        assert info["outcome"] != "collision_obstacle", (seed, info)
        assert info["min_obstacle_distance"] > 0, (seed, info["min_obstacle_distance"])
    assert outcomes.count("success") >= 19, outcomes


@pytest.mark.parametrize("name", PLANNERS)
def test_planner_agents_lab_with_five_humans(name):
    env = _make_env(scenario="lab", num_humans=5, max_episode_seconds=60.0)
    agent = make_agent(name, env)
    outcomes = []
    # 40 seeds, not 20: single outcomes with 5 people flip on small timing changes, so an 80 % bar on
    # 20 episodes sat inside the noise (the same agent measured 15-18/20 across harmless changes).
    for seed in range(40):
        info, _ = _episode(env, agent, seed=seed)
        outcomes.append(info["outcome"])
        assert info["outcome"] != "collision_obstacle", (seed, info)
        assert info["min_obstacle_distance"] > 0, (seed, info["min_obstacle_distance"])
    assert outcomes.count("success") >= 32, outcomes  # 80 %


def test_table2_improved_astar_drives_shorter_with_fewer_turns():
    from astarlab.envs.scenarios import TABLE2_PAIRS

    env = _make_env(scenario="lab", max_episode_seconds=60.0)
    dt = env.unwrapped.config["dt"]
    rows = {}
    for name in ("improved_astar", "astar"):
        agent = make_agent(name, env)
        for k, (s, g) in enumerate(TABLE2_PAIRS):
            # Start facing along the agent's own plan (0.3 m ahead), so that the count reflects the
            # path rather than an initial turn on the spot.
            obs, info = env.reset(options={"start": (s[0], s[1], 0.0), "goal": g, "humans": []})
            agent.reset(obs, info)
            p = agent.path
            cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
            q = (np.interp(0.3, cum, p[:, 0]), np.interp(0.3, cum, p[:, 1]))
            theta = math.atan2(q[1] - s[1], q[0] - s[0])
            options = {"start": (s[0], s[1], theta), "goal": g, "humans": []}
            info, poses = _episode(env, agent, options=options)
            assert info["outcome"] == "success", (name, k, info["outcome"])
            length = float(np.sum(np.hypot(*np.diff(poses[:, :2], axis=0).T)))
            rows[name, k] = (length, _turns(poses[:, 2], dt))
    # Pure pursuit smooths A*'s staircase before the robot drives it, so on a pair the driven turns
    # may tie; never more, and fewer in total. (The paper's motion, stop-and-turn, must have strictly
    # fewer turns on every pair: test_table2_stop_and_turn_improved_astar_turns_less_than_astar.)
    for k in range(len(TABLE2_PAIRS)):
        (li, ti), (la, ta) = rows["improved_astar", k], rows["astar", k]
        assert li < la, (k, rows)
        assert ti <= ta, (k, rows)
    n = range(len(TABLE2_PAIRS))
    assert sum(rows["improved_astar", k][1] for k in n) < sum(rows["astar", k][1] for k in n), rows


@pytest.mark.parametrize("name", PLANNERS)
def test_person_standing_on_the_route_forces_a_replan(name):
    from astarlab.envs.scenarios import HumanSpec

    # The crossing room: the straight route (-4, 0) -> (4, 0); a person stands on it at (0, 0).
    env = _make_env(scenario="crossing", max_episode_seconds=40.0)
    agent = make_agent(name, env)
    options = {"humans": [HumanSpec(np.array([[0.0, 0.0]]), 0.0, "static", loop=False)]}
    obs, info = env.reset(options=options)
    agent.reset(obs, info)
    assert agent.replans == 0
    assert polyline_distance(np.zeros((1, 2)), agent.path)[0] < 0.1  # the first plan runs through the person
    info, poses = _episode(env, agent, options=options)
    assert info["outcome"] == "success", info
    assert agent.replans >= 1
    assert info["min_human_distance"] > 0.05
    # the driven path went around the person, clear of it by the margin
    assert np.hypot(*poses[:, :2].T).min() > 0.25 + 0.2 + 0.05


def test_person_blocking_a_corridor_makes_the_agent_wait_or_detour():
    from astarlab.envs.scenarios import TABLE2_PAIRS, HumanSpec

    env = _make_env(scenario="lab", max_episode_seconds=30.0)
    agent = make_agent("improved_astar", env)
    s, g = TABLE2_PAIRS[4]
    options = {"start": (s[0], s[1], math.pi / 2), "goal": g, "humans": []}
    obs, info = env.reset(options=options)
    agent.reset(obs, info)
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(agent.path, axis=0).T))])
    k = np.searchsorted(cum, 0.5 * cum[-1])
    spot = agent.path[k]  # a vertex of the route, halfway
    options["humans"] = [HumanSpec(spot[None], 0.0, "static", loop=False)]
    info, _ = _episode(env, agent, options=options)
    assert info["outcome"] in ("success", "timeout"), info
    assert agent.replans + agent.failed_replans >= 1
    assert info["min_human_distance"] > 0 and info["min_obstacle_distance"] > 0


def test_arc_into_disc_matches_dense_sampling():
    from astarlab.planners.geometry import arc_into_disc

    rng = np.random.default_rng(3)
    for _ in range(200):
        pts = rng.uniform(-2, 2, (int(rng.integers(1, 7)), 2))
        cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        c, r = rng.uniform(-2, 2, 2), float(rng.uniform(0.0, 1.5))
        s = np.linspace(0.0, cum[-1], 200_001)  # brute force: the first dense sample inside the disc
        xy = np.column_stack([np.interp(s, cum, pts[:, 0]), np.interp(s, cum, pts[:, 1])])
        inside = np.hypot(*(xy - c).T) <= r
        want = s[np.argmax(inside)] if inside.any() else cum[-1]
        assert arc_into_disc(pts, cum, c, r) == pytest.approx(want, abs=2e-4 + cum[-1] / 200_000)


@pytest.mark.parametrize("tracker", ["pure_pursuit", "stop_and_turn"])
def test_a_person_standing_beyond_the_goal_does_not_hold_the_robot_short_of_it(tracker):
    from astarlab.envs.scenarios import HumanSpec

    # The crossing room's route (-4, 0) -> (4, 0); a person stands 0.35 m past the goal, so the robot's
    # footprint at the goal point itself would touch them, while the goal region (0.25 m) is reachable.
    options = {"humans": [HumanSpec(np.array([[4.35, 0.0]]), 0.0, "static", loop=False)]}
    outcomes = {}
    for margin in (0.25, 0.05):  # goal_reach_margin = goal_tolerance: blockage checked up to the goal point
        env = _make_env(scenario="crossing", max_episode_seconds=40.0)
        agent = make_agent("improved_astar", env, tracker=tracker, goal_reach_margin=margin)
        info, _ = _episode(env, agent, options=options)
        outcomes[margin] = info["outcome"]
        assert info["min_human_distance"] > 0.05
    assert outcomes == {0.25: "timeout", 0.05: "success"}


def test_apf_reaches_the_goal_in_an_open_room():
    env = _make_env(scenario="crossing", max_episode_seconds=40.0)
    agent = make_agent("apf", env, seed=0)
    starts_goals = [((-4.0, 0.0, 0.0), (4.0, 0.0)), ((-3.5, -1.5, 1.0), (3.0, 1.8)),
                    ((3.5, 1.5, 3.0), (-3.0, -1.0)), ((0.0, -2.0, 1.57), (0.5, 2.0))]
    for start, goal in starts_goals:
        info, _ = _episode(env, agent, options={"start": start, "goal": goal, "humans": []})
        assert info["outcome"] == "success", (start, goal, info["outcome"])


def test_predict_is_sb3_compatible():
    env = _make_env(scenario="lab", max_episode_seconds=20.0)
    agent = make_agent("improved_astar", env)
    obs, info = env.reset(seed=3, options={"humans": []})
    a, state = agent.predict(obs, episode_start=np.array([True]))
    assert a.shape == (2,) and a.dtype == np.float32 and state is None
    assert agent.path is not None
    batch = {k: v[None] for k, v in obs.items()}
    a1, _ = agent.predict(batch)
    assert a1.shape == (1, 2)
    # predict() alone (pose from env.unwrapped.last_info) drives an episode like act()
    ref_agent = make_agent("improved_astar", env)
    ref, _ = _episode(env, ref_agent, seed=3, options={"humans": []})
    obs, _ = env.reset(seed=3, options={"humans": []})
    start = True
    while True:
        a, _ = agent.predict(obs, episode_start=start)
        start = False
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert info["outcome"] == ref["outcome"] == "success"
    assert info["step"] == ref["step"]


def test_agents_never_read_human_states(monkeypatch):
    env = _make_env(scenario="lab", num_humans=3, max_episode_seconds=5.0)
    u = env.unwrapped

    def forbidden(*args, **kwargs):
        raise AssertionError("an agent read the simulator's human states")

    for name in (*PLANNERS, "apf", "random"):
        seeded = {"seed": 0} if name in ("random", "apf") else {}  # same actions every run
        agent = make_agent(name, env, **seeded)
        obs, info = env.reset(seed=1)
        monkeypatch.setattr(u, "human_positions", forbidden)
        agent.reset(obs, info)
        for _ in range(20):
            obs, _, term, trunc, info = env.step(agent.act(obs, info))
            if term or trunc:  # a random walk may hit a wall first
                break
        monkeypatch.undo()


# ============================================================ stop-and-turn tracker
def test_merge_collinear_keeps_only_direction_changes():
    from astarlab.agents.stop_and_turn import merge_collinear

    # an A*-like cell path: a straight run, a 45-degree staircase run, a straight run
    cells = [(0, c) for c in range(6)] + [(r, 5 + r) for r in range(1, 5)] + [(4 + r, 9) for r in range(1, 4)]
    pts = np.array(cells, dtype=float)[:, ::-1] * 0.05
    out = merge_collinear(pts, 0.01)
    assert np.allclose(out, pts[[0, 5, 9, 12]])
    # a zig-zag staircase keeps every vertex (each is a true direction change)
    zig = np.array([(k * 0.05, (k % 2) * 0.05) for k in range(8)])
    assert len(merge_collinear(zig, 0.01)) == 8
    # a back-tracking point is not collinear "between" its neighbours
    back = np.array([(0.0, 0.0), (1.0, 0.0), (0.5, 0.0)])
    assert len(merge_collinear(back, 0.01)) == 3


def test_stop_and_turn_drives_a_zigzag_in_an_empty_room():
    # The real env's robot (acceleration limits, pymunk) in the empty crossing room, driven by the
    # tracker alone along a known polyline with four direction changes (one collinear vertex).
    from astarlab.agents.stop_and_turn import StopAndTurn
    from astarlab.evaluate import count_turns

    env = _make_env(scenario="crossing", max_episode_seconds=60.0)
    cfg = env.unwrapped.config
    path = np.array([[-4.0, 0.0], [-3.0, 0.0], [-2.0, 0.0], [-1.0, 1.5], [1.0, -1.0], [3.0, -1.0],
                     [2.0, 1.0]])
    obs, info = env.reset(options={"start": (-4.0, 0.0, 0.0), "goal": (2.0, 1.0), "humans": []})
    ctrl = StopAndTurn(RPPParams(), max_linear_accel=cfg["a_max"], max_angular_accel=cfg["alpha_max"])
    ctrl.set_path(path)
    assert np.allclose(ctrl.path, path[[0, 2, 3, 4, 5, 6]])  # the collinear vertex merged
    poses, vels = [info["pose"]], []
    while True:
        v, w = ctrl.compute(info["pose"], obs["velocity"], cfg["dt"])
        a = np.clip([v / cfg["v_max"], w / cfg["w_max"]], -1, 1).astype(np.float32)
        obs, _, term, trunc, info = env.step(a)
        poses.append(info["pose"])
        vels.append(np.asarray(obs["velocity"], dtype=float))
        if term or trunc:
            break
    assert info["outcome"] == "success", info
    poses, vels = np.asarray(poses, dtype=float), np.asarray(vels)
    moving = np.abs(vels[:, 0]) > 0.02
    turning = np.abs(vels[:, 1]) > 0.1
    assert moving.sum() > 100 and turning.sum() > 20
    assert np.abs(vels[moving, 1]).max() < 0.1  # (almost) no rotation while translating
    assert np.abs(vels[turning, 0]).max() < 0.02  # no translation while turning
    for vertex in path[1:-1]:  # through every vertex (the goal ends the episode 0.25 m before)
        assert np.hypot(*(poses[:, :2] - vertex).T).min() < 0.03, vertex
    assert count_turns(poses[:, 2], dt=cfg["dt"]) == 4  # one per direction change


def test_tracker_parameter_is_validated_and_reaches_the_agent():
    from astarlab.agents.controller import RegulatedPurePursuit as RPP
    from astarlab.agents.stop_and_turn import StopAndTurn

    env = _make_env(scenario="crossing", max_episode_seconds=60.0)
    with pytest.raises(ValueError, match="valid trackers.*pure_pursuit.*stop_and_turn"):
        make_agent("improved_astar", env, tracker="carrot")
    assert "tracker" in agent_params("astar")
    for name in PLANNERS:
        agent = make_agent(name, env, tracker="stop_and_turn")
        info, poses = _episode(env, agent, options={"start": (-4.0, 0.0, 1.0), "goal": (4.0, 0.5),
                                                    "humans": []})
        assert isinstance(agent.controller, StopAndTurn) and info["outcome"] == "success", (name, info)
    agent = make_agent("improved_astar", env)
    obs, info = env.reset(options={"humans": []})
    agent.reset(obs, info)
    assert type(agent.controller) is RPP  # the default is pure pursuit


def test_table2_stop_and_turn_improved_astar_turns_less_than_astar():
    # The paper's motion: with stop-and-turn every direction change of the plan is a turn, so the
    # improved A* (few vertices) turns far less than A* (a staircase of grid moves). A* needs longer
    # than the usual 60 s for the longest pairs; it gets 150 s so that all of its turns are counted.
    from astarlab.envs.scenarios import TABLE2_PAIRS
    from astarlab.evaluate import count_turns

    env = _make_env(scenario="lab", max_episode_seconds=150.0)
    dt = env.unwrapped.config["dt"]
    rows = {}
    for name in ("improved_astar", "astar"):
        agent = make_agent(name, env, tracker="stop_and_turn")
        for k, (s, g) in enumerate(TABLE2_PAIRS):
            obs, info = env.reset(options={"start": (s[0], s[1], 0.0), "goal": g, "humans": []})
            agent.reset(obs, info)
            d = agent.path[1] - agent.path[0]
            options = {"start": (s[0], s[1], math.atan2(d[1], d[0])), "goal": g, "humans": []}
            info, poses = _episode(env, agent, options=options)
            assert info["outcome"] == "success", (name, k, info["outcome"])
            if name == "improved_astar":
                assert info["time"] <= 60.0, (k, info["time"])
            rows[name, k] = (count_turns(poses[:, 2], dt=dt), info["time"])
    for k in range(len(TABLE2_PAIRS)):
        assert rows["improved_astar", k][0] < rows["astar", k][0], (k, rows)


# ============================================================ static clearance while driving
@pytest.mark.parametrize("margin", [None, 0.1])  # the default (0.05 m), and the default until session 14
@pytest.mark.parametrize("tracker", ["pure_pursuit", "stop_and_turn"])
def test_driven_static_clearance_keeps_the_safety_margin_on_table2(tracker, margin):
    # Planned with robot_radius + safety_margin; the driven robot must keep at least
    # safety_margin - 0.02 m between its surface and the walls (no corner cutting).
    from astarlab.envs.scenarios import TABLE2_PAIRS

    env = _make_env(scenario="lab", max_episode_seconds=60.0)
    extra = {} if margin is None else {"safety_margin": margin}
    agent = make_agent("improved_astar", env, tracker=tracker, **extra)
    for k, (s, g) in enumerate(TABLE2_PAIRS):
        options = {"start": (s[0], s[1], math.atan2(g[1] - s[1], g[0] - s[0])), "goal": g, "humans": []}
        obs, info = env.reset(options=options)
        agent.reset(obs, info)
        d_min = info["min_obstacle_distance"]
        while True:
            obs, _, term, trunc, info = env.step(agent.act(obs, info))
            d_min = min(d_min, info["min_obstacle_distance"])
            if term or trunc:
                break
        assert info["outcome"] == "success", (k, info["outcome"])
        assert d_min >= agent.params["safety_margin"] - 0.02, (k, d_min)


# ============================================================ flat observations
@pytest.mark.parametrize("name", ["improved_astar", "apf", "random"])
def test_classical_agents_drive_a_flat_env_as_they_drive_the_dict_env(name):
    """observation='flat' gives the agents one vector; they split it back (as_dict_observation) and
    act exactly as on the dict env: same actions, same poses, same outcome."""
    runs = []
    for mode in ("dict", "flat"):
        env = _make_env(scenario="lab", num_humans=2, max_episode_seconds=8.0, observation=mode)
        agent = make_agent(name, env, **({"seed": 3} if name in ("random", "apf") else {}))
        info, poses = _episode(env, agent, seed=11)
        runs.append((info["outcome"], poses))
        env.close()
    assert runs[0][0] == runs[1][0]
    assert np.array_equal(runs[0][1], runs[1][1])
    env = _make_env(scenario="lab", observation="flat")
    obs, info = env.reset(seed=1)
    assert isinstance(obs, np.ndarray) and obs.ndim == 1
    seeded = {"seed": 3} if name in ("random", "apf") else {}
    action, _ = make_agent(name, env, **seeded).predict(obs[None, :])
    assert action.shape == (1, 2)


@pytest.mark.parametrize("route", [0, 2, 3])
def test_a_spliced_detour_is_loop_optimized_as_a_whole(route, monkeypatch):
    """With ``optimize_splice=True`` improved_astar splices a local detour into the rest of its path
    and runs the paper's loop optimization over the whole. Checked by brute force on the layer it used:
    every segment of the result is in line of sight (or was a segment of the input), no interior
    vertex has neighbours that see each other (the optimization's fixed point), the result is a
    subsequence of the input and no longer; the episode then succeeds clear of the person."""
    from astarlab.agents.route_planning import RoutePlanning
    from astarlab.envs.scenarios import standing_person
    from astarlab.evaluation.metrics import path_length
    from astarlab.planners import OccupancyGrid, line_of_sight

    calls = []
    real = RoutePlanning._loop_optimize_world

    def spy(self, occ, pts):
        out = real(self, occ, pts)
        calls.append((occ.copy(), pts.copy(), out.copy(), self._costmap.grid))
        return out

    monkeypatch.setattr(RoutePlanning, "_loop_optimize_world", spy)
    env = _make_env(scenario="crossing", max_episode_seconds=60.0)
    start, goal, humans = standing_person(route)
    agent = make_agent("improved_astar", env, tracker="stop_and_turn", optimize_splice=True)
    info, _ = _episode(env, agent, seed=0, options={"start": start, "goal": goal, "humans": humans})
    assert info["outcome"] == "success" and info["min_human_distance"] > 0.05, info
    assert calls, "no local detour was spliced"
    removed = 0
    for occ, pts, out, g in calls:
        grid = OccupancyGrid(occ, g.resolution, g.origin)
        cin, cout = g.world_to_cell(pts), g.world_to_cell(out)
        assert np.allclose(out[0], pts[0]) and np.allclose(out[-1], pts[-1])
        idx = [int(np.flatnonzero((cin == c).all(axis=1))[0]) for c in cout]  # where each node was
        assert idx == sorted(idx) and idx[0] == 0 and idx[-1] == len(pts) - 1
        for (a, b), (i, j) in zip(zip(cout[:-1], cout[1:]), zip(idx[:-1], idx[1:])):
            assert j == i + 1 or line_of_sight(grid, a, b)
        if len(out) < len(pts):  # optimized: a fixed point of the loop optimization
            for a, c in zip(cout[:-2], cout[2:]):
                assert not line_of_sight(grid, a, c)
        assert path_length(out) <= path_length(pts) + 1e-9
        removed += len(pts) - len(out)
    assert removed > 0
