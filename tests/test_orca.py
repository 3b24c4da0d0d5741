"""ORCA (planners/_kernels_orca.py) and the ORCA people (envs/people/orca.py, ``human_policy="orca"``).

References are independent of the kernel: the velocity obstacle's closed-form membership test
(``exists t in (0, tau]: |t v - p| < r``) for the half-planes, brute force over a dense velocity
grid for the linear program, brute-force distances for overlaps and walls.
"""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest
from world_helpers import Spec, room_grid

from astarlab.planners import (
    orca_velocity,
    rect_obstacles,
    segment_obstacles,
    select_neighbors,
    select_obstacle_edges,
)
from astarlab.planners._kernels_orca import linear_program2, linear_program3

NO_OBST = (np.zeros((0, 5)), np.zeros(0, np.int64), np.zeros(0, np.int64))


def simulate(pos, goals, *, r=0.3, vmax=1.0, tau=5.0, tau_o=5.0, dt=0.1, steps=600, obstacles=NO_OBST,
             turn=1.2, k_max=10, tol=0.05):
    """A plain RVO2-style loop: every agent's ORCA velocity from the same state, then every move.
    Returns ``(trajectory (T, N, 2), feasible flags, lines per call)``."""
    pos = np.array(pos, dtype=float)
    goals = np.asarray(goals, dtype=float)
    n = len(pos)
    vel = np.zeros_like(pos)
    ov, on, op = obstacles
    cand = np.arange(len(ov))
    edges = np.zeros(max(len(ov), 1), np.int64)
    dist = np.zeros(max(len(ov), 1))
    lines = np.zeros((len(ov) + k_max + 1, 4))
    proj = np.zeros_like(lines)
    idx = np.zeros(k_max, np.int64)
    nbr = np.zeros((k_max, 5))
    resp = np.full(k_max, 0.5)
    traj = [pos.copy()]
    for _ in range(steps):
        new = np.zeros_like(vel)
        for i in range(n):
            g = goals[i] - pos[i]
            d = float(np.hypot(*g))
            pref = g / d * min(vmax, d / dt) if d > 1e-9 else np.zeros(2)
            px, py = pref
            m = select_neighbors(pos[i, 0], pos[i, 1], pos, i, 10.0, k_max, idx)
            nbr[:m, 0:2] = pos[idx[:m]]
            nbr[:m, 2:4] = vel[idx[:m]]
            nbr[:m, 4] = r
            ne = select_obstacle_edges(pos[i, 0], pos[i, 1], (tau_o * vmax + r) ** 2, ov, on, cand, len(cand),
                                       edges, dist)
            x, y, _, _, _ = orca_velocity(pos[i, 0], pos[i, 1], vel[i, 0], vel[i, 1], r, vmax, px, py, nbr,
                                          resp, m, ov, on, op, edges, ne, tau, tau_o, dt, lines, proj,
                                          turn, 0.5)
            new[i] = (x, y)
        vel = new
        pos = pos + vel * dt
        traj.append(pos.copy())
        if np.all(np.hypot(*(pos - goals).T) < tol):
            break
    return np.array(traj)


def min_pair_distance(traj):
    d = np.linalg.norm(traj[:, :, None] - traj[:, None, :], axis=3)
    n = traj.shape[1]
    d[:, np.arange(n), np.arange(n)] = np.inf
    return float(d.min())


# ------------------------------------------------------------- symmetric scenes
def test_twenty_agents_on_a_circle_swap_without_overlap():
    n, radius = 20, 4.0
    a = 2 * np.pi * np.arange(n) / n
    pos = np.c_[radius * np.cos(a), radius * np.sin(a)]
    traj = simulate(pos, -pos)
    assert min_pair_distance(traj) >= 0.6 - 1e-6
    assert np.all(np.hypot(*(traj[-1] - (-pos)).T) < 0.05), "not all agents arrived"


@pytest.mark.parametrize(
    "pos",
    [[[-3.0, 0.0], [3.0, 0.0]], [[-3.0, 0.0], [3.0, 0.0], [0.0, -3.0], [0.0, 3.0]]],
    ids=["head-on", "cross"],
)
def test_symmetric_scenes_resolve(pos):
    pos = np.array(pos)
    traj = simulate(pos, -pos, steps=400)
    assert min_pair_distance(traj) >= 0.6 - 1e-6
    assert np.all(np.hypot(*(traj[-1] + pos).T) < 0.05)


def test_without_the_keep_right_rule_the_symmetric_cross_deadlocks():
    """Documents why the rule exists: pure RVO2 stalls in the exactly symmetric cross."""
    pos = np.array([[-3.0, 0.0], [3.0, 0.0], [0.0, -3.0], [0.0, 3.0]])
    traj = simulate(pos, -pos, steps=300, turn=0.0)
    assert np.all(np.hypot(*(traj[-1] + pos).T) > 2.0)
    assert min_pair_distance(traj) >= 0.6 - 1e-6


# ------------------------------------------------------------- the half-planes
def in_vo(v, p, r, tau):
    """Closed form: whether ``t v`` comes within ``r`` of ``p`` for some ``t`` in ``(0, tau]``."""
    vv = float(v @ v)
    t = 0.0 if vv == 0.0 else min(max(float(v @ p) / vv, 0.0), tau)
    t = max(t, 1e-12)
    return float(np.hypot(*(t * v - p))) < r


def test_agent_half_planes_are_reciprocally_collision_free():
    """vdB11 Theorem: v_A in ORCA_A|B and v_B in ORCA_B|A give v_A - v_B outside VO^tau_A|B; and the
    half-plane's boundary passes through v_A + u/2 with v_A - v_B + u on the VO's boundary."""
    rng = np.random.default_rng(3)
    tau, ra, rb = 2.0, 0.3, 0.4
    lines = np.zeros((2, 4))
    proj = np.zeros((2, 4))
    e = np.zeros(0, np.int64)
    checked = 0
    for _ in range(300):
        pa, pb = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        if np.hypot(*(pb - pa)) <= ra + rb + 1e-3:
            continue
        va, vb = rng.uniform(-1.5, 1.5, 2), rng.uniform(-1.5, 1.5, 2)
        planes = []
        for (p, v, r), (q, w, s) in (((pa, va, ra), (pb, vb, rb)), ((pb, vb, rb), (pa, va, ra))):
            nbr = np.array([[q[0], q[1], w[0], w[1], s]])
            orca_velocity(p[0], p[1], v[0], v[1], r, 5.0, 0.0, 0.0, nbr, np.array([0.5]), 1, *NO_OBST, e, 0,
                          tau, tau, 0.1, lines, proj)
            planes.append(lines[0].copy())
        # u and the boundary: v_rel + u lies on the VO boundary (inside just before, outside just after)
        u = 2.0 * (planes[0][:2] - va)
        rel = va - vb
        if np.hypot(*u) > 1e-6:
            cr, rp = ra + rb, pb - pa
            assert in_vo(rel + 0.999 * u, rp, cr, tau) != in_vo(rel + 1.001 * u, rp, cr, tau)
            assert abs(float(u @ planes[0][2:])) < 1e-9  # u is normal to the boundary line
        # sample permitted pairs: never in the VO
        for _ in range(40):
            cand = []
            for pl in planes:
                pt, d = pl[:2], pl[2:]
                normal = np.array([-d[1], d[0]])  # the permitted (left) side
                cand.append(pt + rng.uniform(-3, 3) * d + rng.uniform(0, 2) * normal)
            assert not in_vo(cand[0] - cand[1], pb - pa, ra + rb, tau)
            checked += 1
    assert checked > 5000


def random_lines(rng, n):
    ang = rng.uniform(0, 2 * np.pi, n)
    d = np.c_[np.cos(ang), np.sin(ang)]
    off = rng.uniform(-0.3, 1.0, n)  # signed distance of the origin inside each half-plane
    normal = np.c_[-d[:, 1], d[:, 0]]
    pts = -off[:, None] * normal + rng.uniform(-1, 1, (n, 1)) * d
    return np.c_[pts, d]


def test_linear_program_matches_brute_force():
    rng = np.random.default_rng(7)
    g = np.linspace(-1.0, 1.0, 801)
    gx, gy = np.meshgrid(g, g)
    gx, gy = gx.ravel(), gy.ravel()
    disc = gx**2 + gy**2 <= 1.0
    step = g[1] - g[0]
    feasible_cases = 0
    for _ in range(60):
        n = int(rng.integers(1, 7))
        lines = random_lines(rng, n)
        pref = rng.uniform(-1.5, 1.5, 2)
        fail, x, y = linear_program2(lines, n, 1.0, pref[0], pref[1], False)
        viol = (lines[:, 2:3] * (lines[:, 1:2] - gy) - lines[:, 3:4] * (lines[:, 0:1] - gx)).max(axis=0)
        ok = disc & (viol <= 0.0)
        if fail < n:
            # infeasible: no grid point satisfies all lines (away from the boundary by a cell)
            assert not np.any(disc & (viol <= -2 * step))
            continue
        feasible_cases += 1
        res = np.array([x, y])
        assert np.hypot(x, y) <= 1.0 + 1e-9
        assert np.all(lines[:, 2] * (lines[:, 1] - y) - lines[:, 3] * (lines[:, 0] - x) <= 1e-9)
        best = np.hypot(gx[ok] - pref[0], gy[ok] - pref[1])
        k = int(np.argmin(best))
        assert np.hypot(*(res - pref)) <= best[k] + 1e-9
        assert np.hypot(gx[ok][k] - x, gy[ok][k] - y) <= 0.05
    assert feasible_cases > 20


def test_linear_program3_minimises_the_largest_violation():
    """Infeasible sets: the 3-D program's answer has the smallest largest violation on a dense grid."""
    rng = np.random.default_rng(11)
    g = np.linspace(-1.0, 1.0, 401)
    gx, gy = np.meshgrid(g, g)
    gx, gy = gx.ravel(), gy.ravel()
    disc = gx**2 + gy**2 <= 1.0
    cases = 0
    for _ in range(200):
        n = int(rng.integers(3, 7))
        lines = random_lines(rng, n)
        lines[:, 0:2] *= 3.0  # push them apart: often infeasible
        fail, x, y = linear_program2(lines, n, 1.0, 0.2, 0.1, False)
        if fail >= n:
            continue
        cases += 1
        x, y = linear_program3(lines, n, 0, fail, 1.0, x, y, np.zeros((n, 4)))
        viol = (lines[:, 2:3] * (lines[:, 1:2] - gy) - lines[:, 3:4] * (lines[:, 0:1] - gx)).max(axis=0)
        got = (lines[:, 2] * (lines[:, 1] - y) - lines[:, 3] * (lines[:, 0] - x)).max()
        assert np.hypot(x, y) <= 1.0 + 1e-9
        assert got <= viol[disc].min() + 1e-6
    assert cases > 20


def test_chosen_velocities_satisfy_every_half_plane_when_feasible():
    rng = np.random.default_rng(5)
    ov, on, op = rect_obstacles([[1.0, -1.0, 1.5, 1.0], [-2.0, 1.5, 2.0, 2.0]])
    lines = np.zeros((40, 4))
    proj = np.zeros((40, 4))
    edges = np.zeros(8, np.int64)
    dist = np.zeros(8)
    feasible = 0
    for _ in range(400):
        p = rng.uniform([-2, -1], [0.5, 1.0])
        k = int(rng.integers(0, 8))
        nbr = np.c_[rng.uniform(-3, 3, (k, 2)), rng.uniform(-1, 1, (k, 2)), np.full(k, 0.3)]
        keep = np.hypot(*(nbr[:, :2] - p).T) > 0.65
        nbr = nbr[keep]
        v = rng.uniform(-1, 1, 2)
        pref = rng.uniform(-1.5, 1.5, 2)
        if min(np.hypot(np.clip(p[0], 1.0, 1.5) - p[0], np.clip(p[1], -1, 1) - p[1]), 1.5 - p[1]) <= 0.3:
            continue
        ne = select_obstacle_edges(p[0], p[1], 100.0, ov, on, np.arange(8), 8, edges, dist)
        x, y, n, n_obst, ok = orca_velocity(p[0], p[1], v[0], v[1], 0.3, 1.0, pref[0], pref[1], nbr,
                                            np.full(len(nbr), 0.5), len(nbr), ov, on, op, edges, ne, 2.0, 2.0,
                                            0.1, lines, proj)
        assert n == n_obst + len(nbr)
        if ok:
            feasible += 1
            lp = lines[:n]
            assert np.hypot(x, y) <= 1.0 + 1e-9
            assert np.all(lp[:, 2] * (lp[:, 1] - y) - lp[:, 3] * (lp[:, 0] - x) <= 1e-9)
    assert feasible > 100


# ------------------------------------------------------------- static obstacles
@pytest.mark.parametrize("kind", ["rect", "segment"])
def test_agent_next_to_a_wall_never_crosses_it(kind):
    """Preferred velocity straight into (or along, obliquely) a wall: the centre keeps the radius off it."""
    if kind == "rect":
        obst = rect_obstacles([[0.0, -3.0, 0.4, 3.0]])
    else:
        obst = segment_obstacles([[0.0, -3.0, 0.0, 3.0]])
    for start, goal in (((-2.0, 0.0), (2.0, 0.0)), ((-1.0, -2.0), (1.0, 2.5)), ((-0.4, -2.5), (0.6, 2.9))):
        traj = simulate([start], [goal], steps=200, obstacles=obst, turn=0.0)
        x = traj[:, 0, 0]
        y = traj[:, 0, 1]
        assert np.all(x < 0.0), "crossed the wall"
        gap = np.where(np.abs(y) <= 3.0, -x, np.hypot(x, np.abs(y) - 3.0))
        assert gap.min() >= 0.3 - 1e-6


def test_obstacle_builders_reject_bad_input():
    with pytest.raises(ValueError, match="rects"):
        rect_obstacles([[0.0, 0.0, -1.0, 1.0]])
    with pytest.raises(ValueError, match="positive length"):
        segment_obstacles([[0.0, 0.0, 0.0, 0.0]])
    ov, on, op = rect_obstacles([[0.0, 0.0, 1.0, 2.0]])
    assert np.array_equal(ov[:4, :2], [[0, 0], [1, 0], [1, 2], [0, 2]])  # counter-clockwise
    assert np.array_equal(on[:4], [1, 2, 3, 0]) and np.array_equal(op[:4], [3, 0, 1, 2])


def test_neighbour_selection_matches_sorting():
    rng = np.random.default_rng(2)
    pos = rng.uniform(-5, 5, (50, 2))
    out = np.zeros(7, np.int64)
    m = select_neighbors(0.0, 0.0, pos, 3, 4.0, 7, out)
    d = np.hypot(*pos.T)
    ref = [j for j in np.argsort(d, kind="stable") if j != 3 and d[j] < 4.0][:7]
    assert list(out[:m]) == ref


# ------------------------------------------------------------- people in the env
def orca_env(**kw):
    from astarlab.envs import AStarLabEnv

    return AStarLabEnv(human_policy="orca", **kw)


def run_people(env, seed, steps, action=(0.0, 0.0)):
    from astarlab.envs.people.model import min_wall_clearance

    env.reset(seed=seed)
    w = env.world
    gaps, walls, infos = [], [], []
    for _ in range(steps):
        _, _, term, trunc, info = env.step(np.array(action, np.float32))
        p, r = w.human_positions, w.human_radii
        d = np.linalg.norm(p[:, None] - p[None], axis=2) - r[:, None] - r[None] + np.eye(len(p)) * 99
        gaps.append(d.min())
        walls.append(min_wall_clearance(w.crowd.hs, w.rects).min())
        infos.append({k: v for k, v in info.items() if k != "reward_terms"})
        if term or trunc:
            break
    return np.array(gaps), np.array(walls), infos


@pytest.mark.parametrize("seed", [0, 1])
def test_orca_people_in_the_lab_never_overlap_nor_enter_walls(seed):
    env = orca_env(num_humans=10, max_episode_seconds=40.0)
    assert env.reset(seed=seed) and env.world.human_policy == "orca"
    gaps, walls, infos = run_people(env, seed, 400)
    assert len(infos) > 50
    # ORCA keeps people apart exactly while its program is feasible; a person pinned between a
    # wall and others makes it infeasible, and the 3-D fallback then lets them come closer by up
    # to about a millimetre; the people's 0.01 m radius margin (CrowdNav's) absorbs that
    assert gaps.min() >= 0.0
    assert walls.min() >= -1e-9
    speeds = np.hypot(*env.world.human_velocities.T)
    assert np.all(speeds <= env.world.crowd.hs[:, 5] + 1e-9)  # ORCA's top speed: the preferred one


def test_orca_people_same_seed_same_episode_and_pickle():
    a = run_people(orca_env(num_humans=8), 4, 150)[2]
    b = run_people(orca_env(num_humans=8), 4, 150)[2]
    assert repr(a) == repr(b)
    env = orca_env(num_humans=8)
    env.reset(seed=4)
    for _ in range(20):
        env.step(np.zeros(2, np.float32))
    clone = pickle.loads(pickle.dumps(env.world))
    for _ in range(30):
        env.world.step(0.0, 0.0)
        clone.step(0.0, 0.0)
    assert np.array_equal(env.world.human_positions, clone.human_positions)


def test_default_policy_is_the_social_force_and_bad_policy_fails():
    from astarlab.envs.world import World

    grid = room_grid()
    assert World(grid).human_policy == "social_force"
    with pytest.raises(ValueError, match="human_policy"):
        World(grid, human_policy="rvo")
    with pytest.raises(ValueError, match="time_horizon"):
        World(grid, human_policy="orca", orca={"time_horizon": 0.0})
    with pytest.raises(ValueError, match="unknown ORCA"):
        World(grid, orca={"tau": 1.0})


def two_walkers():
    return [
        Spec(route=np.array([[0.0, 5.0], [5.5, 5.0]]), speed=1.0, loop=False),
        Spec(route=np.array([[5.5, 4.6], [0.0, 4.6]]), speed=1.2, loop=False),
    ]


@pytest.mark.parametrize("react", [True, False])
def test_robot_is_a_non_reciprocating_neighbour_or_invisible(react):
    """A standing robot in the door's lane: people who see it keep clear of it (they take full
    responsibility); people who do not are unaffected by where it stands."""
    from astarlab.envs.world import World

    grid = room_grid()
    runs = []
    for robot in ((3.0, 5.0), (1.0, 3.8)):
        w = World(grid, human_policy="orca", humans_react_to_robot=react)
        w.reset((*robot, 0.0), two_walkers())
        gap = np.inf
        traj = []
        for _ in range(120):
            w.step(0.0, 0.0)
            p = w.human_positions
            gap = min(gap, float((np.hypot(*(p - robot).T) - w.human_radii - w.robot_radius).min()))
            traj.append(p)
        runs.append((gap, np.array(traj)))
    if react:
        assert runs[0][0] >= -1e-6
    else:
        assert np.array_equal(runs[0][1], runs[1][1])
        assert runs[0][0] < 0.0  # walked into the robot (it is invisible to them)


def test_orca_people_arrive_and_finish():
    """A head-on pair in the open left room: both pass (keeping right) and finish their routes."""
    from astarlab.envs.world import World

    w = World(room_grid(), human_policy="orca")
    ends = np.array([[2.5, 6.0], [-0.5, 6.0]])
    w.reset((1.0, 7.5, 0.0), [Spec(route=np.array([ends[1], ends[0]]), speed=1.0, loop=False),
                              Spec(route=np.array([ends[0], ends[1]]), speed=1.0, loop=False)])
    for _ in range(150):
        w.step(0.0, 0.0)
    assert np.all(w.crowd.hi[:, 5] == 1)  # HI_FINISHED
    assert np.all(np.hypot(*(w.human_positions - ends).T) < w.social_force.waypoint_tolerance + 1e-9)
    assert math.isfinite(w.nearest_human_distance())


def test_params_from_any_copies_and_names_bad_input():
    from astarlab.envs.people.orca import OrcaParams
    from astarlab.envs.people.params import SocialForceParams

    for cls, what in ((OrcaParams, "ORCA"), (SocialForceParams, "social force")):
        base = cls()
        first = dataclasses.fields(cls)[0].name
        copy = cls.from_any(base)
        assert copy == base and copy is not base  # a copy: the caller's object is never shared
        assert cls.from_any(None) == base
        assert getattr(cls.from_any({first: 0.123}), first) == 0.123
        with pytest.raises(ValueError, match=rf"unknown {what} parameter\(s\) \['bogus'\]"):
            cls.from_any({"bogus": 1})
        with pytest.raises(ValueError, match=rf"must be None, a dict or {cls.__name__}, got 3"):
            cls.from_any(3)
