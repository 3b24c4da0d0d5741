"""Predictive evasion of the planner agents (agents/evasion.py, ``evasion=True``).

The roll-out is checked against a fine Euler integration, the filter against brute-force
clearances of synthetic people, and the agent by CrowdNav episodes (people who ignore the robot)
with the filter on and off on the same seeds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from astarlab.agents.evasion import DEFAULTS, PredictiveEvasion
from astarlab.agents.registry import make_agent
from astarlab.evaluation.episodes import episode_seed, run_episode


def rollout(pose, v, w, dt: float, steps: int, vel=(math.nan, math.nan), a_max: float = math.inf,
            alpha_max: float = math.inf) -> np.ndarray:
    """Reference for the compiled window (numpy, vectorised over the commands): unicycle positions
    ``(N, steps, 2)`` after ``1..steps`` steps of ``dt`` towards the constant commands ``v``, ``w``
    (arrays ``(N,)``) from ``pose`` ``(x, y, theta)``: from the velocity ``vel`` ``(v0, w0)`` the speed
    and turn rate move towards the command by at most ``a_max * dt`` and ``alpha_max * dt`` per step
    (reached at once when ``vel`` is NaN or the limits infinite); each step the exact arc."""
    vc = np.asarray(v, dtype=np.float64)
    wc = np.asarray(w, dtype=np.float64)
    cv = np.full_like(vc, vel[0]) if math.isfinite(vel[0]) else vc.copy()
    cw = np.full_like(wc, vel[1]) if math.isfinite(vel[1]) else wc.copy()
    dv, dw = a_max * dt, alpha_max * dt
    x = np.full_like(vc, float(pose[0]))
    y = np.full_like(vc, float(pose[1]))
    th = np.full_like(vc, float(pose[2]))
    out = np.empty((len(vc), steps, 2))
    for k in range(steps):
        cv = cv + np.clip(vc - cv, -dv, dv)
        cw = cw + np.clip(wc - cw, -dw, dw)
        th1 = th + cw * dt
        small = np.abs(cw) < 1e-9
        ws = np.where(small, 1.0, cw)
        x = x + np.where(small, cv * dt * np.cos(th), cv / ws * (np.sin(th1) - np.sin(th)))
        y = y + np.where(small, cv * dt * np.sin(th), -cv / ws * (np.cos(th1) - np.cos(th)))
        th = th1
        out[:, k, 0] = x
        out[:, k, 1] = y
    return out


def _euler(pose, v, w, dt, steps, vel, a_max, alpha_max, sub=2000):
    """Reference: the same velocity ramp, integrated with ``sub`` Euler sub-steps per step."""
    x, y, th = map(float, pose)
    cv, cw = vel
    out = []
    h = dt / sub
    for _ in range(steps):
        cv += float(np.clip(v - cv, -a_max * dt, a_max * dt))
        cw += float(np.clip(w - cw, -alpha_max * dt, alpha_max * dt))
        for _ in range(sub):
            x += cv * math.cos(th + 0.5 * cw * h) * h
            y += cv * math.sin(th + 0.5 * cw * h) * h
            th += cw * h
        out.append((x, y))
    return np.array(out)


def test_rollout_matches_a_fine_integration():
    rng = np.random.default_rng(3)
    for _ in range(20):
        pose = rng.uniform(-2, 2, 3)
        v, w = rng.uniform(0, 1), rng.uniform(-1, 1) * (rng.random() < 0.8)
        vel = (rng.uniform(0, 1), rng.uniform(-1, 1))
        got = rollout(pose, [v], [w], 0.1, 15, vel, 1.0, 3.0)[0]
        ref = _euler(pose, v, w, 0.1, 15, vel, 1.0, 3.0)
        assert np.abs(got - ref).max() < 1e-6
    # without limits (or without a velocity) the command holds from the first step
    got = rollout((0.0, 0.0, 0.0), [1.0], [0.0], 0.1, 10)[0]
    assert np.allclose(got[:, 0], 0.1 * np.arange(1, 11)) and np.allclose(got[:, 1], 0.0)


def test_the_compiled_window_matches_the_numpy_rollout():
    """``_window`` (numba) against :func:`rollout` (numpy) with numpy clearances and wall lookups."""
    rng = np.random.default_rng(5)
    field = rng.uniform(0.0, 1.0, (120, 140))
    origin, res = (-3.0, -2.5), 0.05
    for _ in range(10):
        ev = _filter()
        pose = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3)])
        vel = (rng.uniform(-1, 1), rng.uniform(-1, 1))
        pos, pvel = rng.uniform(-3, 3, (4, 2)), rng.uniform(-1, 1, (4, 2))
        worst, mean, ok, end = ev._score(pose, vel, ev._cand, pos, pvel, field, origin, res)
        xy = rollout(pose, ev._cand[:, 0], ev._cand[:, 1], 0.1, ev.steps, vel, 1.0, 3.0)
        k = 0.1 * np.arange(1, ev.steps + 1)
        ppl = pos[None] + pvel[None] * k[:, None, None]
        diff = xy[:, :, None, :] - ppl[None]
        d = np.hypot(diff[..., 0], diff[..., 1]).min(axis=2)
        assert np.allclose(worst, d.min(axis=1) - 0.6) and np.allclose(mean, d.mean(axis=1) - 0.6)
        assert np.allclose(end, xy[:, -1])
        col = np.clip(((xy[..., 0] - origin[0]) / res).astype(np.int64), 0, field.shape[1] - 1)
        row = np.clip(((xy[..., 1] - origin[1]) / res).astype(np.int64), 0, field.shape[0] - 1)
        assert (ok == (field[row, col] >= 0.32).all(axis=1)).all()


def _filter(**over):
    p = {**DEFAULTS, "evasion": True, **over}
    return PredictiveEvasion(p, robot_radius=0.3, person_radius=0.3, dt=0.1, v_max=1.0, w_max=1.0,
                             a_max=1.0, alpha_max=3.0)  # fmt: skip


def _track(ev, pos, vel, t0=0.0):
    """Feed three scans of people at ``pos`` walking at ``vel`` (confirmed tracks)."""
    pos, vel = np.asarray(pos, float).reshape(-1, 2), np.asarray(vel, float).reshape(-1, 2)
    for k in range(3):
        ev.observe(pos + vel * (0.1 * k), t0 + 0.1 * k)
    return t0 + 0.2


OPEN = np.full((200, 200), 10.0)  # a clearance field with no wall near: origin (-5, -5), 0.05 m cells


def _min_clearance(pose, vel, cmd, ppl, pvel, t_ahead, steps=20):
    """Brute force: the smallest robot-person distance minus both radii over the horizon."""
    xy = _euler(pose, cmd[0], cmd[1], 0.1, steps, vel, 1.0, 3.0, sub=50)
    k = 0.1 * np.arange(1, steps + 1)
    best = math.inf
    for p, u in zip(ppl, pvel):
        q = np.asarray(p) + np.asarray(u) * (t_ahead + k[:, None])
        best = min(best, float(np.hypot(*(xy - q).T).min()) - 0.6)
    return best


@pytest.mark.parametrize(("person", "pvel"), [
    ((2.5, 0.0), (-1.0, 0.0)),  # head-on, too close for a dodge that keeps the margin: the best escape
    ((2.9, 0.0), (-1.0, 0.0)),  # head-on, a little earlier
    ((0.3, 2.2), (0.0, -1.0)),  # crossing the robot's place from the left
    ((-1.5, -1.5), (0.7, 0.7)),  # from behind, diagonally
])  # fmt: skip
def test_a_person_walking_at_a_stopped_robot_is_dodged(person, pvel):
    ev = _filter()
    pose, vel = np.array([0.0, 0.0, 0.0]), (0.0, 0.0)
    t = _track(ev, [person], [pvel])
    staying = _min_clearance(pose, vel, (0.0, 0.0), [person], [pvel], 0.2)
    margin = DEFAULTS["evasion_margin"]
    assert staying < margin, staying  # each case needs a dodge (the tracks end at t = 0.2)
    v, w = ev.filter(pose, vel, 0.0, 0.0, t, (5.0, 0.0), OPEN, (-5.0, -5.0), 0.05)
    assert (v, w) != (0.0, 0.0) and ev.dodges == 1
    brute = [_min_clearance(pose, vel, tuple(c), [person], [pvel], 0.2) for c in ev._cand]
    got = _min_clearance(pose, vel, (v, w), [person], [pvel], 0.2)
    if max(brute) >= margin + 0.01:
        assert got >= margin - 0.01  # a safe dodge exists: the chosen one is safe
    else:
        assert got >= max(brute) - 0.01 and got > staying  # none is: the best escape


def test_commands_that_keep_clear_pass_unchanged():
    ev = _filter()
    pose, vel = np.array([0.0, 0.0, 0.0]), (0.5, 0.0)
    assert ev.filter(pose, vel, 0.5, 0.1, 0.0, (5.0, 0.0), OPEN, (-5.0, -5.0), 0.05) == (0.5, 0.1)  # nobody
    t = _track(ev, [[-2.0, 1.0]], [[-1.0, 0.0]])  # walking away behind
    assert ev.filter(pose, vel, 0.5, 0.1, t, (5.0, 0.0), OPEN, (-5.0, -5.0), 0.05) == (0.5, 0.1)
    assert ev.dodges == 0


@pytest.mark.parametrize("wall_below", [True, False])
def test_a_dodge_keeps_off_the_walls(wall_below):
    ev = _filter()
    pose, vel = np.array([0.0, 0.0, 0.0]), (0.0, 0.0)
    t = _track(ev, [[2.5, 0.0]], [[-1.0, 0.0]])
    field = OPEN.copy()
    if wall_below:
        field[:100, :] = 0.0  # a wall everywhere below y = 0 (rows of y < 0)
    else:
        field[101:, :] = 0.0  # ... above the robot's row
    v, w = ev.filter(pose, vel, 0.0, 0.0, t, (5.0, 0.0), field, (-5.0, -5.0), 0.05)
    assert (v, w) != (0.0, 0.0)
    xy = rollout(pose, [v], [w], 0.1, 20, vel, 1.0, 3.0)[0]
    side = xy[:, 1] if wall_below else -xy[:, 1]
    assert (side >= -0.05).all() and side[-1] > 0.1  # it moved away from the wall side, never into it


@pytest.mark.parametrize(("key", "value", "what"), [
    ("evasion_samples_v", 1, "evasion_samples_v"),
    ("evasion_horizon", 0, "evasion_horizon"),
    ("evasion", "yes", "evasion"),
])  # fmt: skip
def test_bad_evasion_parameters_are_named(key, value, what):
    from astarlab.envs import AStarLabEnv

    env = AStarLabEnv()
    try:
        with pytest.raises((ValueError, TypeError), match=what):
            make_agent("improved_astar", env, **{key: value})
    finally:
        env.close()


def test_evasion_cuts_collisions_with_people_who_ignore_the_robot():
    """CrowdNav's circle crossing at 1 m/s (people driven by ORCA, the robot invisible to them): the
    same 30 episodes with and without the filter (a development seed, not the crowdnav suite's)."""
    cfg = {"v_max": 1.0, "robot_radius": 0.3, "goal_tolerance": 0.3}
    base = "improved_astar:desired_linear_vel=1.0,person_radius=0.3"
    out = {}
    for label, spec in (("off", base), ("on", base + ",evasion=true")):
        rows = [run_episode(spec, "circle_crossing", seed=episode_seed(123, i), humans=5, config=cfg)
                for i in range(30)]  # fmt: skip
        out[label] = sum(r["outcome"] == "collision_human" for r in rows)
    assert out["on"] <= out["off"] - 10, out
