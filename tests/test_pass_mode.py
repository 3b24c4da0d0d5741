"""The planner agents' ``pass`` mode: the path is blocked ahead but the footprint's way is clear, so the
robot drives on -- at most ``pass_speed`` past the marked cells and, while they are ``gap`` metres
ahead, at most ``sqrt(pass_speed^2 + 2 pass_decel gap)`` (the speed from which braking at
``pass_decel`` reaches ``pass_speed`` at the blockage). The reference is that formula, worked out here
from the kinematics, and the mode step's gap is checked against the blockage the costmap reports.
The choice between ``pass`` and ``hold`` (a hit holds the robot only if its path would bring it nearer
to the hit than it is, within the footprint's reach) is checked against that rule worked out for a
straight path."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import astarlab  # noqa: F401  (registers AStarLab-v0)
from astarlab.agents import make_agent
from astarlab.agents.planner_agent import PASS, PlannerAgent


def _agent(**params):
    env = gym.make("AStarLab-v0", scenario="lab", num_humans=0, max_episode_seconds=5.0)
    agent = make_agent("improved_astar", env, **params)
    obs, info = env.reset(seed=3)
    agent.reset(obs, info)
    return env, agent, obs, info


def _braking_speed(pass_speed: float, decel: float, gap: float) -> float:
    """The speed at which braking at ``decel`` over ``gap`` metres ends at ``pass_speed``
    (v^2 = v_pass^2 + 2 a d, the uniform-deceleration relation)."""
    return math.sqrt(pass_speed**2 + 2.0 * decel * gap)


@pytest.mark.parametrize("decel", [0.0, 0.25, 1.0])
def test_the_pass_command_brakes_to_pass_speed_at_the_blockage_on_the_same_arc(decel):
    env, agent, obs, info = _agent(pass_decel=decel)
    try:
        v_track, w_track = 0.5, 0.4
        agent.controller.compute = lambda *a, **k: (v_track, w_track)
        pose = np.asarray(info["pose"], dtype=float)
        for gap in (0.0, 0.05, 0.2, 0.375, 0.8, 2.0):
            agent._pass_gap = gap
            v, w = agent._command_pass(pose, np.zeros(2), 0.0)
            want = min(v_track, _braking_speed(0.25, decel, gap) if decel > 0 else 0.25)
            assert v == pytest.approx(want, abs=1e-12), (decel, gap)
            assert w == pytest.approx(w_track * v / v_track, abs=1e-12)  # the tracker's arc kept
        agent._pass_gap = 0.0
        assert agent._command_pass(pose, np.zeros(2), 0.0)[0] == pytest.approx(0.25)  # at the cells
    finally:
        env.close()


@pytest.mark.parametrize("gap", [0.4, 1.2, 1.9])
def test_the_mode_step_passes_with_the_path_left_to_the_blockage(gap, monkeypatch):
    env, agent, obs, info = _agent(pass_decel=0.25)
    try:
        pose = np.asarray(info["pose"], dtype=float)
        ctrl = agent.controller
        ctrl.update_progress(pose[0], pose[1])
        s_proj = ctrl.s
        assert ctrl.length > s_proj + gap + 0.5  # the episode's route is long enough for the check
        cm = agent._costmap
        monkeypatch.setattr(cm, "blocked", lambda path, cum, s0, s1, t: s_proj + gap)  # a walker ahead
        monkeypatch.setattr(cm, "near_standing", lambda x, y: False)
        assert agent._decide(pose, float(info["time"])) == PASS  # waited < block_patience: no replan
        assert agent._pass_gap == pytest.approx(gap, abs=1e-9)
        v, _ = agent._command_pass(pose, np.zeros(2), float(info["time"]))
        assert v <= _braking_speed(0.25, 0.25, gap) + 1e-12
    finally:
        env.close()


def test_pass_decel_is_off_by_default_and_refused_when_negative():
    assert PlannerAgent.PARAMS["pass_decel"] == 0.0
    env = gym.make("AStarLab-v0", scenario="lab", num_humans=0)
    try:
        with pytest.raises(ValueError, match=r"parameter pass_decel must be a finite number >= 0, got -0.5"):
            make_agent("improved_astar", env, pass_decel=-0.5)
    finally:
        env.close()


# ----------------------------------------------------------------- hold: only a hit the robot would near
def _straight_path_agent():
    """An agent whose path runs 3 m straight along +x from its pose (the robot at the path's start)."""
    env, agent, obs, info = _agent()
    pose = np.asarray(info["pose"], dtype=float)
    agent.controller.set_path(np.array([pose[:2], pose[:2] + (3.0, 0.0)]))
    agent.path = agent.controller.path
    agent.controller.update_progress(pose[0], pose[1])
    return env, agent, pose


def _nears_within_reach(hx: float, hy: float, reach: float, length: float) -> bool:
    """Reference, from the geometry of a straight path leaving the robot along +x: a hit at ``(hx, hy)``
    (relative to the robot) is nearer to the path point ``x`` than to the robot iff ``0 < x < 2 hx``; the
    path point nearest the hit on ``[0, length]`` is ``min(hx, length)``, inside that range iff
    ``hx > 0``. So the robot would come within ``reach`` of it, closer than now, iff ``hx > 0`` and
    the hit lies within ``reach`` of ``(min(hx, length), 0)``."""
    return hx > 0 and math.hypot(min(hx, length) - hx, hy) < reach


def test_a_hit_blocks_the_footprint_only_if_the_path_would_bring_the_robot_nearer_to_it():
    env, agent, pose = _straight_path_agent()
    try:
        ctrl = agent.controller
        reach = agent.robot_radius + agent.params["pass_margin"]
        length = agent.params["block_stop_dist"]
        rng = np.random.default_rng(11)
        checked = blocked = 0
        for hx, hy in rng.uniform((-0.5, -0.4), (0.6, 0.4), size=(600, 2)):
            d_ref = math.hypot(min(max(hx, 0.0), length) - hx, hy)
            if abs(d_ref - reach) < 0.01 or abs(hx) < 0.03:
                continue  # within the 5 cm sampling's slack (a hit beside the robot is neared only
                # on x in (0, 2 hx), which the samples at 0 and 0.05 m miss for hx < 0.025)
            agent._costmap.last_points = np.array([[pose[0] + hx, pose[1] + hy]])
            got = agent._footprint_blocked(ctrl, ctrl.s, ctrl.s + length, pose)
            want = _nears_within_reach(hx, hy, reach, length)
            assert got == want, (hx, hy)
            checked += 1
            blocked += want
        assert checked > 400 and 20 < blocked < checked - 20  # both answers exercised
        # a person pressed against the robot from behind or beside: within reach now, but the path leads away
        for hx, hy in ((-0.22, 0.0), (0.0, 0.22), (-0.1, -0.2)):
            agent._costmap.last_points = np.array([[pose[0] + hx, pose[1] + hy]])
            assert math.hypot(hx, hy) < reach
            assert not agent._footprint_blocked(ctrl, ctrl.s, ctrl.s + length, pose)
    finally:
        env.close()


@pytest.mark.parametrize(("hx", "mode"), [(-0.22, PASS), (0.22, "hold")])
def test_the_mode_step_holds_for_a_hit_ahead_and_passes_one_pressed_against_the_robot_from_behind(
        hx, mode, monkeypatch):
    env, agent, pose = _straight_path_agent()
    try:
        cm = agent._costmap
        monkeypatch.setattr(cm, "blocked", lambda path, cum, s0, s1, t: s0 + 0.1)  # marked just ahead
        monkeypatch.setattr(cm, "near_standing", lambda x, y: False)  # walking: no replan yet
        monkeypatch.setattr(cm, "update", lambda *a, **k: None)
        cm.last_points = np.array([[pose[0] + hx, pose[1]]])
        assert agent._decide(pose, 0.0) == mode
    finally:
        env.close()
