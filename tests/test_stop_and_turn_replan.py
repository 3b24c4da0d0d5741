"""The stop-and-turn tracker when a new path arrives while the robot drives (a replan): it brakes past
the path's start, reverses onto it if it stands beside the first segment, and the planner agent passes
that reverse only with a clear rear (agents/stop_and_turn.py, agents/planner_agent.py)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from astarlab.agents import make_agent
from astarlab.agents.controller import RPPParams


def _make_env(**kwargs):
    import astarlab  # noqa: F401  (registers AStarLab-v0)

    return gym.make("AStarLab-v0", **kwargs)


def test_stop_and_turn_reverses_onto_a_new_paths_start_it_braked_past():
    """A new path arrives while the robot drives (a replan): the robot brakes past the path's start
    along its heading. The real env's robot, driving north at full speed, gets a path starting where
    it is and leading west: it must come back onto the start (reversing, not turning round) and then
    drive the first segment itself, not a line parallel to it. A path that carries on along the
    heading needs no reverse."""
    from astarlab.agents.stop_and_turn import StopAndTurn

    def drive(path_of, steps_before=40, steps_after=120):
        env = _make_env(scenario="crossing", max_episode_seconds=60.0)
        cfg = env.unwrapped.config
        obs, info = env.reset(options={"start": (0.0, -2.0, math.pi / 2), "goal": (-4.0, 0.0), "humans": []})
        ctrl = StopAndTurn(RPPParams(), max_linear_accel=cfg["a_max"], max_angular_accel=cfg["alpha_max"])
        ctrl.set_path(np.array([[0.0, -2.0], [0.0, 2.0]]))
        for _ in range(steps_before):  # up to speed, northwards
            v, w = ctrl.compute(info["pose"], obs["velocity"], cfg["dt"])
            obs, _, _, _, info = env.step(np.array([v / cfg["v_max"], w / cfg["w_max"]], dtype=np.float32))
        assert obs["velocity"][0] > 0.45
        path = path_of(np.asarray(info["pose"][:2], dtype=float))
        ctrl.set_path(path)
        poses, cmds = [], []
        for _ in range(steps_after):
            v, w = ctrl.compute(info["pose"], obs["velocity"], cfg["dt"])
            cmds.append((v, w))
            obs, _, _, _, info = env.step(np.array([v / cfg["v_max"], w / cfg["w_max"]], dtype=np.float32))
            poses.append(info["pose"])
        return path, np.asarray(poses, dtype=float), np.asarray(cmds)

    west, poses, cmds = drive(lambda p: np.array([p, p + (-3.0, 0.0)]))
    assert (cmds[:, 0] < 0).any() and np.all(cmds[cmds[:, 0] < 0, 1] == 0.0)  # reversed, straight
    off = np.abs(poses[:, 1] - west[0, 1])  # distance from the westward segment's line
    gone = poses[:, 0] < west[0, 0] - 0.05  # driving it, from 5 cm along
    # on the segment, not beside it (measured: 0.004 m; without the reverse 0.030 m, 0.3 m along)
    assert gone.any() and off[gone].max() <= 0.01
    north, poses, cmds = drive(lambda p: np.array([p, p + (0.0, 1.0)]))
    assert not (cmds[:, 0] < 0).any()  # overshot along the new first segment: nothing to undo


def test_a_tracker_reverse_needs_a_clear_rear():
    """The planner agent passes a reverse from its tracker (the stop-and-turn robot backing onto a new
    path's start) only when the lidar sees nothing within backoff_clear_dist behind the robot."""
    env = _make_env(scenario="crossing", max_episode_seconds=60.0)
    for start, clear in (((-4.0, 0.0, 0.0), True), ((-4.65, 0.0, 0.0), False)):  # the wall at x = -5
        agent = make_agent("improved_astar", env, tracker="stop_and_turn")
        obs, info = env.reset(options={"start": start, "goal": (4.0, 0.0), "humans": []})
        agent.reset(obs, info)
        agent.controller.compute = lambda *a, **k: (-0.1, 0.0)  # a tracker reversing
        v = float(agent.act(obs, info)[0]) * env.unwrapped.config["v_max"]
        assert (v < 0) == clear, (start, v)
