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


def _drive_north_then(path_of, steps_after=120, **st_kwargs):
    """The real env's robot driving north at full speed gets ``path_of(position)``; returns the new
    path, the tracker, the prediction it made at that moment, and the poses and commands after."""
    from astarlab.agents.stop_and_turn import StopAndTurn

    env = _make_env(scenario="crossing", max_episode_seconds=60.0)
    cfg = env.unwrapped.config
    obs, info = env.reset(options={"start": (0.0, -2.5, math.pi / 2), "goal": (-4.0, 0.0), "humans": []})
    ctrl = StopAndTurn(RPPParams(), max_linear_accel=cfg["a_max"], max_angular_accel=cfg["alpha_max"],
                       **st_kwargs)
    ctrl.set_path(np.array([[0.0, -2.5], [0.0, 2.5]]))
    for _ in range(30):
        v, w = ctrl.compute(info["pose"], obs["velocity"], cfg["dt"])
        obs, _, _, _, info = env.step(np.array([v / cfg["v_max"], w / cfg["w_max"]], dtype=np.float32))
    assert obs["velocity"][0] > 0.45 and abs(info["pose"][2] - math.pi / 2) < 1e-3
    path = path_of(np.asarray(info["pose"][:2], dtype=float))
    ctrl.set_path(path)
    predicted = ctrl.drive_on_track(info["pose"], obs["velocity"], cfg["dt"])
    poses, cmds = [], []
    for _ in range(steps_after):
        v, w = ctrl.compute(info["pose"], obs["velocity"], cfg["dt"])
        cmds.append((v, w))
        obs, _, _, _, info = env.step(np.array([v / cfg["v_max"], w / cfg["w_max"]], dtype=np.float32))
        poses.append(info["pose"][:2])
    env.close()
    return path, ctrl, predicted, np.asarray(poses, dtype=float), np.asarray(cmds)


def _heading_path(eps: float, length: float = 2.0):
    """A path from the robot's position whose first segment is ``eps`` rad off north (then a corner)."""
    d = np.array([math.cos(math.pi / 2 + eps), math.sin(math.pi / 2 + eps)])
    return lambda p: np.array([p, p + length * d, p + length * d + (1.0, 0.0)])


def test_drive_on_keeps_a_driving_robot_moving_onto_an_aligned_new_path():
    """``drive_on``: a new path whose first segment lies 0.15 rad off the heading of a robot driving
    at full speed is driven on, without the stop (the default brakes to a stand and turns). The
    tracker's prediction of that drive (``drive_on_track``) is the real env's trajectory (pymunk,
    its acceleration limits), and the robot stays within ``vertex_xy_tolerance`` of the segment."""
    path, ctrl, pred, poses, cmds = _drive_north_then(_heading_path(0.15), drive_on=True)
    n = len(pred)
    assert n >= 10 and np.abs(poses[:n] - pred).max() < 1e-3
    assert cmds[: n - 5, 0].min() > 0.4  # no braking before the vertex
    a, b = path[0], path[1]
    off = np.abs((poses[:n, 0] - a[0]) * (b[1] - a[1]) - (poses[:n, 1] - a[1]) * (b[0] - a[0]))
    off /= np.hypot(*(b - a))
    assert 0.005 < off.max() <= ctrl.vertex_xy_tolerance  # it does swing out, and comes back
    _, _, _, _, cmds = _drive_north_then(_heading_path(0.15))  # the default: stop, turn, drive
    assert cmds[:5, 0].max() == 0.0 and (cmds[:, 0] > 0.4).any()


def test_drive_on_stops_where_the_heading_or_the_swing_is_too_large():
    """No drive on when the heading error exceeds ``angular_dist_threshold`` (0.5 rad), nor when
    the predicted swing off the segment exceeds ``vertex_xy_tolerance`` (0.28 rad here: within the
    threshold, but the swing is about 0.04 m)."""
    for eps in (0.5, 0.28):
        _, ctrl, pred, _, cmds = _drive_north_then(_heading_path(eps), drive_on=True)
        assert cmds[:5, 0].max() == 0.0, eps
        if eps < ctrl.angular_dist_threshold:
            a = np.asarray(ctrl.path[0])
            d = np.array([math.cos(math.pi / 2 + eps), math.sin(math.pi / 2 + eps)])
            swing = np.abs((pred[:, 0] - a[0]) * d[1] - (pred[:, 1] - a[1]) * d[0]).max()
            assert swing > ctrl.vertex_xy_tolerance


def test_drive_on_keeps_the_static_clearance():
    """With a clearance field, a drive on that would swing nearer a wall than ``arc_clearance`` is
    refused (the robot brakes); the same new path with the wall on its other side, the swing away
    from it, is driven on. The field is the distance to a wall line parallel to the new segment,
    which runs ``arc_clearance`` + 5 mm from it (the swing is 15 mm, its overshoot back under 1 mm)."""
    from astarlab.agents.stop_and_turn import StopAndTurn

    gap = 0.005  # the segment's clearance beyond arc_clearance: less than the swing, more than its overshoot
    eps = 0.15  # the segment 0.15 rad left of the robot's heading (north)
    d = np.array([-math.sin(eps), math.cos(eps)])
    n = np.array([d[1], -d[0]])  # the segment's right normal: the robot swings out that way
    res, origin = 0.05, (-3.0, -3.0)
    rows, cols = np.mgrid[0:120, 0:120]
    e = (origin[0] + (cols + 0.5) * res) * n[0] + (origin[1] + (rows + 0.5) * res) * n[1]
    p = RPPParams()
    p.arc_clearance = 0.23
    for side, drives in ((1.0, False), (-1.0, True)):
        field = np.maximum(p.arc_clearance + gap - side * e, 0.0)  # the wall on the +n (swing) or -n side
        ctrl = StopAndTurn(p, max_linear_accel=1.0, max_angular_accel=3.0, drive_on=True,
                           clearance=field, origin=origin, resolution=res)
        ctrl.set_path(np.array([[0.0, 0.0], 2.0 * d]))
        swing = ctrl.drive_on_track((0.0, 0.0, math.pi / 2), (0.5, 0.0), 0.1) @ n
        assert swing.max() > 2 * gap and swing.min() > -gap / 2  # towards +n
        v, _ = ctrl.compute((0.0, 0.0, math.pi / 2), (0.5, 0.0), 0.1)
        assert (v > 0.4) == drives, side
