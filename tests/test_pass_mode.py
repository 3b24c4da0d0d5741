"""The planner agents' ``pass`` mode: the path is blocked ahead but the footprint's way is clear, so the
robot drives on -- at most ``pass_speed`` past the marked cells and, while they are ``gap`` metres
ahead, at most ``sqrt(pass_speed^2 + 2 pass_decel gap)`` (the speed from which braking at
``pass_decel`` reaches ``pass_speed`` at the blockage). The reference is that formula, worked out here
from the kinematics, and the mode step's gap is checked against the blockage the costmap reports."""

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
