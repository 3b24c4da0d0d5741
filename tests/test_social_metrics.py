"""The social metrics of every episode (evaluation.metrics) against hand-computed values and brute force:
time to collision, personal-space intrusions, CrowdNav's discomfort count, path irregularity, jerk."""

from __future__ import annotations

import math

import numpy as np
import pytest

from astarlab import evaluate as ev
from astarlab.evaluation import metrics as M
from astarlab.evaluation.common import SOCIAL_COLUMNS


# ------------------------------------------------------------------ time to collision
def test_ttc_hand_computed_cases():
    assert M.time_to_collision([5.0, 0.0], [-1.0, 0.0], 1.0) == pytest.approx(4.0)
    assert M.time_to_collision([3.0, 4.0], [-0.6, -0.8], 1.0) == pytest.approx(4.0)  # 5 m at 1 m/s, minus 1
    assert M.time_to_collision([0.5, 0.0], [1.0, 0.0], 1.0) == 0.0  # overlapping now
    assert M.time_to_collision([5.0, 0.0], [1.0, 0.0], 1.0) == math.inf  # moving apart
    assert M.time_to_collision([5.0, 2.0], [-1.0, 0.0], 1.0) == math.inf  # passes 2 m off: clear
    assert M.time_to_collision([5.0, 1.0], [-1.0, 0.0], 1.0) == pytest.approx(5.0)  # grazing
    assert M.time_to_collision([5.0, 0.0], [0.0, 0.0], 1.0) == math.inf  # no relative motion
    # p + tau v hits |.| = 1 at x = sqrt(1 - 0.36) = 0.8: tau = 5 - 0.8
    assert M.time_to_collision([5.0, 0.6], [-1.0, 0.0], 1.0) == pytest.approx(4.2)


def test_ttc_matches_brute_force_time_stepping():
    rng = np.random.default_rng(0)
    p = rng.uniform(-6, 6, (300, 2))
    v = rng.uniform(-2, 2, (300, 2))
    radius = rng.uniform(0.2, 1.5, 300)
    tau = np.array([M.time_to_collision(p[i], v[i], radius[i]) for i in range(300)])
    step, horizon = 2e-4, 40.0
    ts = np.arange(0.0, horizon, step)
    hits = 0
    for i in range(300):
        d = np.hypot(p[i, 0] + ts * v[i, 0], p[i, 1] + ts * v[i, 1])
        inside = np.flatnonzero(d <= radius[i])
        if inside.size:
            hits += 1
            assert abs(tau[i] - ts[inside[0]]) <= step + 1e-9, i
        else:
            assert tau[i] == math.inf or tau[i] > horizon - step, i
    assert 15 < hits < 285  # both kinds of case were exercised


def test_min_ttc_over_an_episode_uses_the_robot_heading_and_speed():
    # robot at the origin driving +y at 1 m/s; a person standing 5 m ahead; radius 0.5
    xy = np.zeros((3, 2))
    theta = np.full(3, math.pi / 2)
    v = np.ones(3)
    hum = np.tile([[[0.0, 5.0], [4.0, 0.0]]], (3, 1, 1))
    vel = np.zeros_like(hum)
    assert M.min_time_to_collision(xy, theta, v, hum, vel, 0.5) == pytest.approx(4.5)
    vel[:, 1] = [-1.0, 1.0]  # the second person keeps pace in y and closes in x: relative (-1, 0)
    assert M.min_time_to_collision(xy, theta, v, hum, vel, 0.5) == pytest.approx(3.5)
    hum[1:, 0] = np.nan  # a person absent from a state counts as far away
    assert M.min_time_to_collision(xy, theta, np.zeros(3), hum[:, :0], vel[:, :0], 0.5) == math.inf


# ------------------------------------------------------------------ personal space
def test_intrusions_hand_computed():
    g = np.array([[1.0, 0.4, 0.3, 0.5, 0.2, 0.2, 1.0]]).T
    assert M.personal_space_intrusions(g) == (2, pytest.approx(0.4))
    assert M.personal_space_intrusions(g, personal_space=0.25) == (1, pytest.approx(0.2))
    two = np.column_stack([g[:, 0], [0.1, 0.1, 1.0, 1.0, 1.0, 1.0, 0.1]])  # starts inside, re-enters
    assert M.personal_space_intrusions(two) == (4, pytest.approx(0.4 + 0.1 + 0.1))
    t = np.array([0.0, 0.1, 0.3, 0.6, 1.0, 1.5, 2.1])  # uneven steps: the durations of steps ending inside
    assert M.personal_space_intrusions(g, t)[1] == pytest.approx(0.1 + 0.2 + 0.4 + 0.5)
    assert M.personal_space_intrusions(np.zeros((5, 0))) == (0, 0.0)


def test_intrusions_match_a_loop_over_people_and_states():
    rng = np.random.default_rng(1)
    g = rng.uniform(0.0, 1.0, (80, 4))
    count, dur = 0, 0.0
    for j in range(4):
        for k in range(80):
            inside = g[k, j] < 0.45
            if inside and (k == 0 or g[k - 1, j] >= 0.45):
                count += 1
            if inside and k > 0:
                dur += 0.1
    assert M.personal_space_intrusions(g) == (count, pytest.approx(dur))


def test_person_gaps_are_surface_distances():
    xy = np.array([[0.0, 0.0], [1.0, 0.0]])
    hum = np.array([[[3.0, 4.0], [np.nan, np.nan]], [[1.0, 2.0], [1.0, 0.5]]])
    g = M.person_gaps(xy, hum, 0.5)
    assert g[0, 0] == pytest.approx(4.5) and g[0, 1] == math.inf
    assert g[1, 0] == pytest.approx(1.5) and g[1, 1] == pytest.approx(0.0)


# ------------------------------------------------------------------ discomfort (CrowdNav)
def test_discomfort_sees_the_closest_point_inside_a_step():
    xy = np.zeros((2, 2))
    hum = np.array([[[-1.0, 0.6]], [[1.0, 0.6]]])  # passes 0.6 m from the centre within the step
    assert M.discomfort_steps(xy, hum, 0.5) == (1, 1)  # 0.1 m at closest, 0.66 m at both ends
    assert M.discomfort_steps(xy, hum + [0.0, 0.2], 0.5) == (0, 1)  # 0.3 m at closest
    assert M.discomfort_frequency(xy, hum, 0.5) == 1.0
    assert M.discomfort_steps(np.zeros((1, 2)), hum[:1], 0.5) == (0, 0)


def test_discomfort_matches_dense_sampling_of_each_step():
    rng = np.random.default_rng(2)
    n, h = 60, 3
    xy = np.cumsum(rng.normal(0, 0.1, (n + 1, 2)), axis=0)
    hum = xy[:, None, :] + rng.uniform(-0.8, 0.8, (1, h, 2)) + np.cumsum(rng.normal(0, 0.1, (n + 1, h, 2)), 0)
    s = np.linspace(0.0, 1.0, 4001)
    too_close = 0
    for k in range(n):
        a, b = hum[k] - xy[k], hum[k + 1] - xy[k + 1]  # relative positions at both ends
        rel = a[None] + s[:, None, None] * (b - a)[None]
        if (np.hypot(rel[..., 0], rel[..., 1]).min() - 0.5 < 0.2 - 1e-6).any():
            too_close += 1
    got, steps = M.discomfort_steps(xy, hum, 0.5)
    assert steps == n and 5 < too_close < n
    assert abs(got - too_close) <= 1  # dense sampling can miss a step that only just dips below


# ------------------------------------------------------------------ path irregularity, jerk
def test_path_irregularity_hand_computed():
    x = np.linspace(0, 2, 21)
    straight = np.column_stack([x, np.zeros_like(x)])
    assert M.path_irregularity(straight, np.zeros(21), (5.0, 0.0)) == 0.0
    # facing +y, turning 90 degrees on the spot to face the goal, then 2 m straight: nothing in excess
    xy = np.vstack([np.zeros((10, 2)), straight])
    th = np.concatenate([np.linspace(math.pi / 2, 0, 10), np.zeros(21)])
    assert M.path_irregularity(xy, th, (5.0, 0.0)) == pytest.approx(0.0, abs=1e-12)
    zig = np.array([0.0, 0.5, 0.0, 0.5, 0.0] * 4 + [0.0])  # 16 swings of 0.5 rad
    assert M.path_irregularity(straight, zig, (5.0, 0.0)) == pytest.approx(8.0 / 2.0)
    assert math.isnan(M.path_irregularity(np.zeros((5, 2)), np.zeros(5), (1.0, 0.0)))


def test_jerk_is_exact_on_cubics():
    t = np.arange(40) * 0.1
    assert M.mean_jerk(np.column_stack([t**3, 2 * t**3]), t) == pytest.approx(6 * math.sqrt(5))
    assert M.mean_jerk(np.column_stack([t**2, t]), t) == pytest.approx(0.0, abs=1e-6)
    tu = np.sort(np.random.default_rng(3).uniform(0, 4, 30))  # uneven times: divided differences
    assert M.mean_jerk(np.column_stack([tu**3 - tu, np.zeros(30)]), tu) == pytest.approx(6.0)
    assert M.mean_jerk(np.column_stack([t**3, 0 * t]), dt=0.1) == pytest.approx(6.0)  # default times
    assert math.isnan(M.mean_jerk(np.zeros((3, 2))))
    # the uniform-step formula (x3 - 3 x2 + 3 x1 - x0) / dt^3 by hand
    p = np.array([[0.0, 0.0], [0.1, 0.0], [0.3, 0.1], [0.4, 0.4], [0.4, 0.5]])
    j = [np.hypot(*(p[k + 3] - 3 * p[k + 2] + 3 * p[k + 1] - p[k])) / 0.1**3 for k in range(2)]
    assert M.mean_jerk(p, dt=0.1) == pytest.approx(np.mean(j))


# ------------------------------------------------------------------ in every episode
def test_every_episode_has_the_social_columns():
    row, traj = ev.run_episode("apf", "lab", seed=1, humans=3, max_steps=60, trajectory=True)
    assert row["outcome"] != "error", row["error"]
    assert set(SOCIAL_COLUMNS) <= set(row) and ev.EPISODE_COLUMNS[-len(SOCIAL_COLUMNS) :] == SOCIAL_COLUMNS
    xy = np.column_stack([traj["x"], traj["y"]])
    radius = 0.2 + 0.25
    assert traj["humans_v"].shape == traj["humans"].shape and np.isfinite(traj["humans_v"]).all()
    assert row["min_ttc_s"] == M.min_time_to_collision(xy, traj["theta"], traj["v"], traj["humans"],
                                                       traj["humans_v"], radius)  # fmt: skip
    g = M.person_gaps(xy, traj["humans"], radius)
    assert (row["intrusions"], row["intrusion_time_s"]) == M.personal_space_intrusions(g, traj["t"])
    k, n = M.discomfort_steps(xy, traj["humans"], radius)
    assert row["discomfort_steps"] == k and row["discomfort_freq"] == k / n and n == row["steps"]
    assert row["path_irregularity"] == M.path_irregularity(xy, traj["theta"], (row["goal_x"], row["goal_y"]))
    assert row["jerk"] == M.mean_jerk(xy, traj["t"])
    alone = ev.run_episode("apf", "lab", seed=1, humans=0, max_steps=20)
    assert alone["min_ttc_s"] == math.inf and alone["intrusions"] == 0 and alone["discomfort_freq"] == 0.0


# ------------------------------------------------------------------ summaries
def _row(agent, outcome, steps, close, ttc, t=None):
    return {"agent": agent, "outcome": outcome, "steps": steps, "discomfort_steps": close, "min_ttc_s": ttc,
            "time_to_goal_s": t, "intrusions": 1, "intrusion_time_s": 0.5, "discomfort_freq": close / steps,
            "path_irregularity": 0.1, "jerk": 2.0}  # fmt: skip


def test_crowdnav_summary_in_crowdnavs_terms():
    from astarlab.evaluation.report import crowdnav_summary

    rows = [_row("a", "success", 100, 10, 2.0, 10.0), _row("a", "success", 50, 0, math.inf, 5.0),
            _row("a", "collision_human", 30, 6, 0.0), _row("a", "timeout", 250, 4, 1.0),
            _row("a", "collision_obstacle", 20, 0, 3.0)]  # fmt: skip
    (r,) = crowdnav_summary(rows).rows
    assert r["episodes"] == 5 and r["success"] == 0.4 and r["collision"] == 0.4 and r["timeout"] == 0.2
    assert r["nav_time_s"] == pytest.approx(7.5)  # over the successes only
    assert r["discomfort"] == pytest.approx(20 / 450)  # pooled: too-close steps / steps, not a mean of shares
    assert r["success_lo"] < 0.4 < r["success_hi"]


def test_social_summary_drops_the_never_on_course_episodes_from_min_ttc():
    from astarlab.evaluation.report import social_summary

    rows = [_row("a", "success", 10, 1, 2.0, 1.0), _row("a", "success", 10, 0, math.inf, 1.0),
            _row("a", "timeout", 10, 3, 4.0), _row("a", "error", 10, 9, 0.0)]  # fmt: skip
    (r,) = social_summary(rows).rows
    assert r["min_ttc_s"] == pytest.approx(3.0) and r["min_ttc_n"] == 2  # the error episode is left out
    assert r["discomfort_freq"] == pytest.approx(np.mean([0.1, 0.0, 0.3]))
    assert r["jerk"] == 2.0 and r["intrusions"] == 1.0
