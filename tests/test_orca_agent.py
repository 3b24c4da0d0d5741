"""The ``orca`` agent (agents/orca.py) and its lidar people tracker (agents/people_tracker.py).

The tracker is checked against exact synthetic motion and against the simulator's true people
(a test may read them; the agent may not); the wall segments against a brute-force list of cell
edges; the agent by driving episodes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from astarlab.agents.orca import OrcaAgent, grid_segments
from astarlab.agents.people_tracker import PeopleTracker, greedy_match
from astarlab.agents.registry import make_agent
from astarlab.envs import AStarLabEnv


# ------------------------------------------------------------------ tracker
def test_tracker_recovers_constant_velocities_exactly():
    v = np.array([[1.0, 0.0], [0.0, -0.8], [-0.6, 0.6]])
    p0 = np.array([[0.0, 0.0], [3.0, 3.0], [-3.0, 2.0]])
    tr = PeopleTracker()
    for k in range(6):
        t = 0.1 * k
        tr.update((p0 + v * t)[::-1], t)  # order of the detections does not matter
        assert len(tr.positions) == 3
    order = np.argsort(tr.ids)
    assert np.allclose(tr.velocities[order], v[::-1], atol=1e-9)
    assert np.allclose(tr.positions[order], (p0 + v * 0.5)[::-1], atol=1e-12)
    assert np.all(tr.confirmed)


def test_tracker_keeps_identities_through_a_crossing_and_drops_lost_tracks():
    tr = PeopleTracker(gate=0.6, timeout=0.5)
    ids = None
    for k in range(41):
        t = 0.1 * k
        a = np.array([-2.0 + 1.0 * t, 0.25])  # passes b at 0.5 m
        b = np.array([2.0 - 1.0 * t, -0.25])
        tr.update(np.array([a, b]), t)
        cur = {tuple(np.round(p, 6)): i for p, i in zip(tr.positions, tr.ids)}
        if ids is None:
            ids = (cur[tuple(np.round(a, 6))], cur[tuple(np.round(b, 6))])
        assert (cur[tuple(np.round(a, 6))], cur[tuple(np.round(b, 6))]) == ids
    # b vanishes: kept while within the timeout, dropped after it
    for k in range(41, 52):
        t = 0.1 * k
        tr.update(np.array([[-2.0 + t, 0.25]]), t)
        assert (ids[1] in tr.ids) == (t - 4.0 <= 0.5 + 1e-9)
    with pytest.raises(ValueError, match="finite"):
        tr.update([[np.nan, 0.0]], 6.0)
    with pytest.raises(ValueError, match="gate"):
        PeopleTracker(gate=0.0)


def test_greedy_match_against_brute_force():
    rng = np.random.default_rng(0)
    for _ in range(50):
        pred = rng.uniform(0, 3, (int(rng.integers(0, 6)), 2))
        det = rng.uniform(0, 3, (int(rng.integers(0, 6)), 2))
        got = greedy_match(pred, det, 1.0)
        # reference: repeatedly take the globally closest free pair within the gate
        ref = -np.ones(len(det), int)
        d = np.linalg.norm(pred[:, None] - det[None], axis=2) if len(pred) and len(det) else np.zeros((0, 0))
        d = d.copy()
        while d.size and d.min() < 1.0:
            i, j = np.unravel_index(np.argmin(d), d.shape)
            ref[j] = i
            d[i, :] = np.inf
            d[:, j] = np.inf
        assert np.array_equal(got, ref)


def test_tracker_follows_the_simulated_people():
    """Robot standing in the lab, people walking: the tracks sit on the true people and move with them."""
    env = AStarLabEnv(num_humans=5, max_episode_seconds=30.0)
    agent = make_agent("orca", env)
    obs, info = env.reset(seed=3)
    agent.reset(obs, info)
    w = env.unwrapped.world
    pos_err, vel_err = [], []
    for k in range(200):
        agent.act(obs, info)  # updates the tracker from the lidar
        tr = agent.tracker
        truth_p, truth_v = w.human_positions, w.human_velocities
        if k >= 10 and len(tr.positions):
            d = np.linalg.norm(tr.positions[:, None] - truth_p[None], axis=2)
            for i in np.nonzero(tr.confirmed)[0]:
                j = int(np.argmin(d[i]))
                if d[i, j] < 0.5:
                    pos_err.append(d[i, j])
                    vel_err.append(np.linalg.norm(tr.velocities[i] - truth_v[j]))
        obs, _, term, trunc, info = env.step(np.zeros(2, np.float32))
        if term or trunc:
            break
    assert len(pos_err) > 100
    assert np.median(pos_err) < 0.1
    assert np.median(vel_err) < 0.3


# ------------------------------------------------------------------ walls
def brute_edges(occ):
    """Unit cell edges between an occupied and a free cell (outside = occupied), as integer pairs."""
    pad = np.pad(occ, 1, constant_values=True)
    out = set()
    h, w = pad.shape
    for r in range(1, h):
        for c in range(w):
            if pad[r, c] != pad[r - 1, c]:
                out.add(("h", r, c))
    for r in range(h):
        for c in range(1, w):
            if pad[r, c] != pad[r, c - 1]:
                out.add(("v", r, c))
    return out


def test_grid_segments_cover_exactly_the_cell_boundaries():
    rng = np.random.default_rng(4)
    for _ in range(5):
        occ = rng.random((13, 17)) < 0.3
        res, origin = 0.1, (2.0, -1.0)
        seg = grid_segments(occ, res, origin)
        got = []
        for ax, ay, bx, by in seg:
            # back to padded cell units
            ia, ja = round((ay - origin[1]) / res) + 1, round((ax - origin[0]) / res) + 1
            ib, jb = round((by - origin[1]) / res) + 1, round((bx - origin[0]) / res) + 1
            if ia == ib:
                got += [("h", ia, c) for c in range(min(ja, jb), max(ja, jb))]
            else:
                assert ja == jb
                got += [("v", r, ja) for r in range(min(ia, ib), max(ia, ib))]
        assert len(got) == len(set(got))  # no edge twice
        assert set(got) == brute_edges(occ)


# ------------------------------------------------------------------ the agent
def test_diff_drive_conversion():
    env = AStarLabEnv(num_humans=0)
    agent = make_agent("orca", env, heading_gain=2.0)
    obs, info = env.reset(seed=0)
    agent.reset(obs, info)
    assert agent._diff_drive(0.3, 0.0, 0.0) == pytest.approx((0.3, 0.0))
    v, w = agent._diff_drive(0.0, 0.4, 0.0)  # 90 deg to the left: turn on the spot
    assert v == pytest.approx(0.0, abs=1e-12) and w == pytest.approx(agent.w_max)
    v, w = agent._diff_drive(0.4 * math.cos(0.3), -0.4 * math.sin(0.3), 0.0)
    assert v == pytest.approx(0.4 * math.cos(0.3)) and w == pytest.approx(-0.6)
    assert agent._diff_drive(-5.0, 0.0, 0.0)[0] == 0.0  # never reverses
    assert agent._diff_drive(9.0, 0.0, 0.0)[0] == agent.v_max


def test_registry_builds_orca_and_checks_parameters():
    env = AStarLabEnv(num_humans=0)
    assert isinstance(make_agent("orca", env), OrcaAgent)
    with pytest.raises(ValueError, match="valid parameters.*time_horizon"):
        make_agent("orca", env, tau=2.0)
    with pytest.raises(ValueError, match="reciprocal"):
        make_agent("orca", env, reciprocal=1)
    with pytest.raises(ValueError, match="time_horizon"):
        make_agent("orca", env, time_horizon=0.0)


def run(env, agent, seed, options=None):
    obs, info = env.reset(seed=seed, options=options)
    agent.reset(obs, info)
    while True:
        obs, _, term, trunc, info = env.step(agent.act(obs, info))
        if term or trunc:
            return info


def test_orca_reaches_goals_in_an_open_room_with_people():
    """CrowdNav's circle crossing (open square, 5 ORCA people), the people seeing the robot: every
    episode a success. (With the people ignoring the robot, CrowdNav's invisible setting, the robot
    at 0.5 m/s is hit in about half of them, as CrowdNav reports for its ORCA baseline.)"""
    env = AStarLabEnv(scenario="circle_crossing", humans_react_to_robot=True)
    agent = make_agent("orca", env)
    outcomes = [run(env, agent, s)["outcome"] for s in range(4)]
    assert outcomes == ["success"] * 4, outcomes


def test_orca_agent_never_reads_human_states(monkeypatch):
    from astarlab.envs.world import World

    env = AStarLabEnv(num_humans=3, max_episode_seconds=5.0)
    agent = make_agent("orca", env)

    def forbidden(self):
        raise AssertionError("the agent read the simulator's human states")

    obs, info = env.reset(seed=1)

    def call(fn, *args):
        with monkeypatch.context() as m:
            for name in ("human_positions", "human_velocities", "human_radii", "human_routes"):
                m.setattr(World, name, property(forbidden))
            return fn(*args)

    call(agent.reset, obs, info)
    for _ in range(20):
        obs, *_, info = env.step(call(agent.act, obs, info))
