"""Tests of the social force people walking in the pymunk world (split from test_world.py).

References are independent of the code under test: brute-force geometry against the occupied
*cells* (not the merged rectangles) for wall clearance and a direct numpy transcription of the
social force equations. Grids are small synthetic ones (``OccupancyGrid.from_array``); the lab
scenario is used for the crowd tests. The map helpers are shared with test_world.py
(``tests/world_helpers.py``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from world_helpers import Spec, cell_distance, free_points, in_map, room_grid

from astarlab.envs.humans import (
    HI_COLS,
    HI_LEN,
    HI_LOOP,
    HI_START,
    HI_WP,
    HS_COLS,
    SocialForceParams,
    social_force_step,
)
from astarlab.envs.lidar import build_bins
from astarlab.envs.people.model import HI_NSTUCK
from astarlab.envs.world import World
from astarlab.planners import OccupancyGrid


@pytest.fixture(scope="module")
def room():
    return room_grid()


# ----------------------------------------------------------------- people
def test_humans_never_enter_walls(room):
    """Random routes, many crossing walls outright: the hard constraint keeps everyone out."""
    rng = np.random.default_rng(7)
    world = World(room)
    specs = []
    for i in range(12):
        start = free_points(room, 0.3, 1, rng)
        others = rng.uniform([-0.8, 2.2], [6.8, 7.8], (6, 2))  # anywhere, walls included
        behaviour = ["crossing", "random", "crossing", "static"][i % 4]
        specs.append(Spec(np.vstack([start, others]), float(rng.uniform(1.0, 1.3)), behaviour, i % 2 == 0))
    robot = free_points(room, 0.3, 1, rng)[0]
    world.reset((robot[0], robot[1], 0.0), specs, rng)
    worst = np.inf
    walked = np.zeros(len(specs))
    prev = world.human_positions
    for k in range(3000):
        world.step(0.0, 0.3)
        pos = world.human_positions
        walked += np.hypot(*(pos - prev).T)
        prev = pos
        if k % 3 == 0:
            worst = min(worst, float(cell_distance(room, pos).min()))
            assert all(in_map(room, p) for p in pos)
    assert worst >= world.human_radius - 1e-6, worst
    # the walkers walked (many then press against walls towards unreachable waypoints)
    assert np.all(walked[[s.behaviour != "static" for s in specs]] > 1.0), walked
    assert np.all(walked[[s.behaviour == "static" for s in specs]] == 0.0)


def _robot_avoidance_reference(pos, vel, e, gd, robot, p):
    """Numpy transcription of the robot avoidance (humans.py docstring): steer along the tangent
    of the circle of radius r_i + r_robot + pass_clearance when the straight walk crosses it,
    slow down when moving towards the robot inside the lane r_i + r_robot + 0.1 m."""
    rr = robot[2]
    dv = robot[:2] - pos
    d = np.linalg.norm(dv, axis=1)
    gap = d - 0.25 - rr
    big = 0.25 + rr + p.robot_pass_clearance
    along = np.sum(dv * e, axis=1)
    cr = dv[:, 0] * e[:, 1] - dv[:, 1] * e[:, 0]
    steer = (gap < p.robot_steer_distance) & (along > 0) & (along < gd + big) & (np.abs(cr) < big)
    e = np.where(steer[:, None], _tangent_reference(dv, e, big), e)
    sp = np.linalg.norm(vel, axis=1)
    u = np.where((sp > 0.1)[:, None], vel / np.maximum(sp, 1e-12)[:, None], e)
    lane = (np.sum(dv * u, axis=1) > 0) & (np.abs(dv[:, 0] * u[:, 1] - dv[:, 1] * u[:, 0]) < 0.25 + rr + 0.1)
    ramp = np.clip((gap - p.robot_stop_distance) / (p.robot_slow_distance - p.robot_stop_distance), 0, 1)
    factor = np.where(lane & (gap < p.robot_slow_distance), ramp, 1.0)
    return e, factor, steer, gap


def _tangent_reference(dv, e, big):
    """Unit vectors along the tangents of circles of radius ``big`` round the points ``dv`` on
    the side of ``e`` (clockwise when ``e`` points at the centre); perpendicular inside."""
    d = np.linalg.norm(dv, axis=1)
    cr = dv[:, 0] * e[:, 1] - dv[:, 1] * e[:, 0]
    alpha = np.where(d > big, np.arcsin(np.minimum(big / np.maximum(d, 1e-12), 1.0)), np.pi / 2)
    th = np.arctan2(dv[:, 1], dv[:, 0]) + np.where(cr > 0, alpha, -alpha)
    return np.c_[np.cos(th), np.sin(th)]


def _people_steering_reference(pos, e, gd, rects, p):
    """Pass the nearest person in the lane ahead: brute force over pairs (humans.py docstring)."""
    n = len(pos)
    out = e.copy()
    big = 0.5 + p.human_pass_clearance
    for i in range(n):
        dv = pos - pos[i]
        along = dv @ e[i]
        lateral = np.abs(dv[:, 0] * e[i, 1] - dv[:, 1] * e[i, 0])
        gap = np.linalg.norm(dv, axis=1) - 0.5
        ok = (np.arange(n) != i) & (along > 0) & (along < gd[i] + big) & (lateral < big)
        ok &= gap < p.human_steer_distance
        if not ok.any():
            continue
        j = np.flatnonzero(ok)[np.argmin(along[ok])]
        t = _tangent_reference(dv[j : j + 1], e[i : i + 1], big)[0]
        probes = pos[i] + np.outer([0.3, 0.6], t)
        clear = all(_rect_distance(probes, r).min() >= 0.25 for r in rects)
        if clear:
            out[i] = t
    return out


def _rect_distance(pts, rect):
    x0, y0, x1, y1 = rect
    dx = np.maximum(np.maximum(x0 - pts[:, 0], pts[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - pts[:, 1], pts[:, 1] - y1), 0.0)
    return np.hypot(dx, dy)


def _transcription_case(rng):
    """Walls, a robot and people placed so every force term acts (see the test)."""
    rects = np.array([[0.0, 0.0, 1.0, 5.0], [3.0, 2.0, 4.0, 3.0], [-5.0, -1.0, 10.0, -0.5]])
    n = 8
    robot = np.array([2.0, 2.0, 0.2])
    pos = np.c_[rng.uniform(1.3, 2.7, n), rng.uniform(0.0, 4.0, n)]  # clear of the walls
    pos = pos[np.linalg.norm(pos - robot[:2], axis=1) > 0.5]  # and of the robot
    assert len(pos) >= 4
    pos[:4] = [[1.4, 2.05], [2.0, 3.1], [1.5, 0.6], [2.3, 0.62]]  # at the robot, passing it, overtaking
    n = len(pos)
    vel = rng.uniform(-0.5, 0.5, (n, 2))
    vel[0] = [0.6, 0.0]
    vel[2 : n // 2 + 1] *= 0.1  # some nearly at rest (the slow-down then looks along e)
    goals = rng.uniform([1.5, 0], [2.5, 4], (n, 2)) + [[5, 0]]
    hs = np.zeros((n, HS_COLS))
    hs[:, 0:2], hs[:, 2:4], hs[:, 4], hs[:, 5] = pos, vel, 0.25, rng.uniform(1.0, 1.3, n)
    hi = np.zeros((n, HI_COLS), dtype=np.int64)
    hi[:, HI_WP], hi[:, HI_START], hi[:, HI_LEN], hi[:, HI_LOOP] = 1, 2 * np.arange(n), 2, 1
    route_pts = np.stack([pos, goals], 1).reshape(-1, 2)
    return rects, robot, pos, vel, goals, hs, hi, route_pts


def _reference_velocity(hs, goals, e_people, gd, rects, robot, p, h, react):
    """The velocity after one substep ``h`` of the equations in numpy (humans.py docstring)."""
    pos, vel = hs[:, 0:2], hs[:, 2:4]
    n = len(pos)
    v0 = hs[:, 5].copy()
    e = e_people
    f = np.zeros((n, 2))
    if react:
        e, factor, steer, gap = _robot_avoidance_reference(pos, vel, e_people, gd, robot, p)
        v0 *= factor
        d = pos - robot[:2]
        nv = d / np.linalg.norm(d, axis=1)[:, None]
        rep = p.a_robot * np.exp(-gap / p.b_robot)[:, None] * nv
        f += np.where((gap <= p.robot_cutoff)[:, None], rep, 0)
    f += (v0[:, None] * e - vel) / p.tau

    def fov(nvec, e=e):
        return np.where(np.sum(e * -nvec, axis=1) >= math.cos(p.phi), 1.0, p.c_behind)[:, None]

    for j in range(n):
        d = pos - pos[j]
        dist = np.linalg.norm(d, axis=1)
        mask = (np.arange(n) != j) & (dist - 0.5 <= p.human_cutoff)
        nv = d / np.where(dist > 0, dist, 1)[:, None]
        f += np.where(mask[:, None], p.a_human * np.exp((0.5 - dist) / p.b_human)[:, None] * fov(nv) * nv, 0)
    for x0, y0, x1, y1 in rects:
        c = np.c_[np.clip(pos[:, 0], x0, x1), np.clip(pos[:, 1], y0, y1)]
        d = pos - c
        dist = np.linalg.norm(d, axis=1)
        f += np.where(
            (dist - 0.25 <= p.wall_cutoff)[:, None],
            p.a_wall * np.exp((0.25 - dist) / p.b_wall)[:, None] * d / dist[:, None],
            0,
        )
    v_new = vel + h * f
    sp = np.linalg.norm(v_new, axis=1, keepdims=True)
    vm = p.max_speed_factor * hs[:, 5:6]
    return np.where(sp > vm, v_new * vm / sp, v_new)


@pytest.mark.parametrize("seed", range(4))
def test_social_force_matches_numpy_transcription(seed):
    """One substep of the compiled model against a direct numpy transcription of the equations."""
    rng = np.random.default_rng(seed)
    p = SocialForceParams()
    rects, robot, pos, vel, goals, hs, hi, route_pts = _transcription_case(rng)
    bins = build_bins(rects, (-6, -2, 11, 6), 0.5)
    h = 0.01
    out = {}
    for react in (True, False):
        hs_c = hs.copy()
        social_force_step(
            hs_c,
            hi.copy(),
            route_pts,
            0.0,
            h,
            1,
            p.packed(react),
            *robot,
            rects,
            bins.start,
            bins.items,
            bins.geom,
        )
        out[react] = hs_c

    # --- reference
    gd = np.linalg.norm(goals - pos, axis=1)
    e0 = (goals - pos) / gd[:, None]
    e_people = _people_steering_reference(pos, e0, gd, rects, p)
    for react in (True, False):
        v_new = _reference_velocity(hs, goals, e_people, gd, rects, robot, p, h, react)
        np.testing.assert_allclose(out[react][:, 2:4], v_new, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out[react][:, 0:2], pos + h * v_new, rtol=1e-12, atol=1e-12)
    # the robot terms are exercised: someone steers round it and someone is slowed by it
    _, factor, steer, _ = _robot_avoidance_reference(pos, vel, e_people, gd, robot, p)
    assert steer.any() and (factor < 1).any() and not np.allclose(out[True], out[False])
    assert (np.abs(e_people - e0).max(axis=1) > 0.1).any()  # and someone passes another person


def test_routes_waypoints_loop_and_random_renewal(room):
    rng = np.random.default_rng(1)
    a, b = np.array([-0.3, 3.0]), np.array([-0.3, 6.0])
    calls = []

    def route_fn(i, position, rng_):
        calls.append((i, position.copy()))
        return np.array([position, a])

    world = World(room)
    specs = [
        Spec(np.array([a, b]), 1.2, "crossing", True),  # loops a -> b -> a ...
        Spec(np.array([b, a]), 1.2, "crossing", False),  # walks once, stops at a
        Spec(np.array([a, b]), 1.2, "random", False, start_delay=1.0),  # new routes from route_fn
        Spec(np.array([[2.0, 4.0]]), 0.0, "static", False),
    ]
    world.reset((1.5, 6.5, 0.0), specs, rng, route_fn=route_fn)
    ys = []
    for k in range(400):
        world.step(0.0, 0.0)
        ys.append(world.human_positions[:, 1])
        if k == 5:
            # the delayed walker has not moved yet
            np.testing.assert_allclose(world.human_positions[2], a)
    ys = np.array(ys)
    assert ys[:, 0].max() > 5.5 and ys[200:, 0].min() < 3.5  # went to b and came back
    tol = SocialForceParams().waypoint_tolerance
    # stopped at a (within the waypoint tolerance)
    assert abs(ys[-1, 1] - a[1]) < tol + 0.05 and np.abs(world.human_velocities[1]).max() < 0.05
    assert calls and calls[0][0] == 2
    np.testing.assert_allclose(world.human_positions[3], [2.0, 4.0])  # static
    assert np.all(world.human_velocities[3] == 0)


# ------------------------------------------------- crowd behaviour
def _longest_stand(P: np.ndarray, starts: np.ndarray, dt: float) -> float:
    """Longest time (s) person stays within 0.1 m of where a stand begins, over stand starts
    ``starts`` (bool per step) -- brute force over the position history ``P`` (T, 2)."""
    best = 0
    T = len(P)
    for a in np.flatnonzero(starts)[::2]:
        moved = np.flatnonzero(np.hypot(*(P[a:] - P[a]).T) >= 0.1)
        best = max(best, moved[0] if moved.size else T - a)
    return best * dt


@pytest.mark.parametrize("n_people, react", [(5, True), (10, True), (5, False), (10, False)])
def test_lab_crowd_keeps_walking(n_people, react):
    """60 s in the lab, robot standing at its start: walkers keep walking -- nobody stands more
    than a few seconds (people jammed in a doorway or corridor resolve it) unless the robot
    blocks them; everyone walks far; static people never move; a visible robot is never
    touched."""
    from astarlab.envs.scenarios import make_scenario

    for seed in range(3):
        sc = make_scenario("lab", np.random.default_rng(seed), {"num_humans": n_people})
        world = World(sc.grid, humans_react_to_robot=react)
        world.reset(sc.start, sc.humans, np.random.default_rng(seed + 1))
        P = [world.human_positions]
        touched = False
        for _ in range(600):
            world.step(0.0, 0.0)
            P.append(world.human_positions)
            touched |= world.collided_human
        P = np.array(P)
        robot = np.array(world.robot_pose[:2])
        gap = np.hypot(*(P - robot).T).T - 0.45  # (T, H) surface gap to the robot
        for i, h in enumerate(sc.humans):
            if h.behaviour == "static":
                assert np.array_equal(P[:, i], np.repeat(P[:1, i], len(P), axis=0))
                continue
            walked = np.hypot(*np.diff(P[:, i], axis=0).T).sum()
            assert walked > 15.0, (seed, i, h.behaviour, walked)
            starts = np.ones(len(P), dtype=bool)
            if react:  # stands next to the robot (it blocks the way) are allowed
                starts = gap[:, i] > SocialForceParams().robot_slow_distance
            longest = _longest_stand(P[:, i], starts, world.dt)
            assert longest <= 10.0, (seed, i, h.behaviour, longest)
        if react:
            assert not touched, seed


def _corridor(width: float) -> OccupancyGrid:
    """Two 3 m x 3 m rooms joined by a 4 m corridor (x in [3, 7]) of the given width."""
    res = 0.05
    H, W = int(round(3.0 / res)), int(round(10.0 / res))
    occ = np.zeros((H, W), dtype=bool)
    occ[:2], occ[-2:], occ[:, :2], occ[:, -2:] = True, True, True, True
    yc = (np.arange(H) + 0.5) * res
    xc = (np.arange(W) + 0.5) * res
    occ[np.ix_(np.abs(yc - 1.5) > width / 2, (xc > 3.0) & (xc < 7.0))] = True
    return OccupancyGrid.from_array(occ, res, (0.0, 0.0))


def _traversals(x: np.ndarray) -> int:
    """How often a walker went from one room to the other (x < 3 to x > 7 or back)."""
    n, side = 0, None
    for v in x:
        s = "L" if v < 3.0 else ("R" if v > 7.0 else None)
        if s is not None:
            n += side is not None and s != side
            side = s
    return n


@pytest.mark.parametrize("width", [0.8, 1.2])
def test_standoff_in_a_corridor_resolves(width):
    """Two people walking back and forth through a corridor in opposite directions. 1.2 m:
    they pass each other (keep right); 0.8 m (one at a time): one steps back and lets the
    other through. Without stuck detection the narrow corridor deadlocks."""
    grid = _corridor(width)
    specs = [
        Spec(np.array([(1.5, 1.5), (8.5, 1.5), (1.5, 1.5)]), 1.2, "crossing", True),
        Spec(np.array([(8.5, 1.6), (1.5, 1.6), (8.5, 1.6)]), 1.1, "crossing", True),
    ]
    counts = {}
    for stuck_time in (2.0, 0.0):
        world = World(grid, humans_react_to_robot=False, social_force={"stuck_time": stuck_time})
        world.reset((1.0, 0.5, 0.0), specs, np.random.default_rng(0))
        xs = []
        for _ in range(900):
            world.step(0.0, 0.0)
            xs.append(world.human_positions[:, 0])
        xs = np.array(xs)
        counts[stuck_time] = [_traversals(xs[:, i]) for i in range(2)]
    assert min(counts[2.0]) >= (8 if width > 1.0 else 3), counts
    if width < 1.0:
        assert min(counts[0.0]) == 0, counts  # the deadlock the stuck handling resolves


ROBOT_CASES = {
    # robot pose, the person's back-and-forth route, the robot's turn rate
    "head-on": ((1.0, 5.0, math.pi), [(-0.5, 5.0), (2.6, 5.0)], 0.0),
    "offset": ((1.0, 5.05, 0.3), [(-0.5, 5.0), (2.6, 5.0)], 0.0),
    "from behind": ((1.0, 5.0, 0.0), [(-0.5, 5.0), (2.6, 5.0)], 0.0),
    "from the side": ((1.0, 5.0, 0.0), [(1.0, 3.4), (1.0, 7.6)], 0.0),
    "turning robot": ((1.0, 5.0, 0.0), [(-0.5, 5.0), (2.6, 5.0)], 1.0),
    "robot in the door": ((3.07, 5.0, 0.0), [(1.5, 5.0), (5.0, 5.0)], 0.0),
}


@pytest.mark.parametrize("case", list(ROBOT_CASES))
def test_people_avoid_a_standing_robot(room, case):
    """A person whose route runs through a standing (or turning) robot never touches it when
    people react to the robot: they walk round it where there is room (and do pass it), wait
    or turn back where there is none (the 1 m door). With the robot invisible they walk
    into it."""
    pose, route, w_cmd = ROBOT_CASES[case]
    route = np.array(route + route[:1])
    axis = 1 if case == "from the side" else 0
    for react in (True, False):
        world = World(room, humans_react_to_robot=react)
        world.reset(pose, [Spec(route, 1.2, "crossing", True)], np.random.default_rng(0))
        touched, gap, side = False, np.inf, []
        for _ in range(300):
            world.step(0.0, w_cmd)
            touched |= world.collided_human
            p = world.human_positions[0]
            gap = min(gap, math.hypot(p[0] - pose[0], p[1] - pose[1]) - 0.45)
            side.append(np.sign(p[axis] - pose[axis]))
        passes = int(np.sum(np.diff(side) != 0))
        if react:
            assert not touched and gap > 0.2, (case, gap)
            if case != "robot in the door":
                assert passes >= 4, (case, passes)  # went past it, both ways, repeatedly
        else:
            assert touched, case


def test_people_never_enter_walls_in_the_lab():
    """Ten people, 60 s in the lab: every person's disc stays out of every occupied cell (brute
    force over the cells)."""
    from astarlab.envs.scenarios import make_scenario

    sc = make_scenario("lab", np.random.default_rng(4), {"num_humans": 10})
    world = World(sc.grid)
    world.reset(sc.start, sc.humans, np.random.default_rng(5))
    pts = []
    for k in range(600):
        world.step(0.0, 0.0)
        if k % 2 == 0:
            pts.append(world.human_positions)
    pts = np.concatenate(pts)
    assert cell_distance(sc.grid, pts).min() >= world.human_radius - 1e-6


def test_a_person_gives_up_a_waypoint_the_robot_holds():
    """The robot stands in a 0.8 m corridor; a person's route (not looping) runs from the left room
    through the corridor to B in the right room, then to C back in the left room. By default the person,
    stuck facing the robot, keeps re-planning its way to B through the robot -- the hovering of the lab's
    standoffs -- and never reaches C; with ``give_up_after=3`` it gives up B at its third consecutive
    stuck event and walks on to C. Neither touches the robot."""
    grid = _corridor(0.8)
    pose = (5.0, 1.5, math.pi)  # in the corridor, x in [3, 7]
    a, b, c = (1.0, 1.5), (8.5, 1.5), (1.0, 2.5)
    reached = {}
    for give_up in (0, 3):
        world = World(grid, humans_react_to_robot=True, social_force={"give_up_after": give_up})
        world.reset(pose, [Spec(np.array([a, b, c]), 1.2, "crossing", False)], np.random.default_rng(0))
        first_c, touched, stuck = None, False, 0
        for k in range(600):
            world.step(0.0, 0.0)
            touched |= world.collided_human
            if first_c is None:
                stuck = max(stuck, int(world.crowd.hi[0, HI_NSTUCK]))
                p = world.human_positions[0]
                if math.hypot(p[0] - c[0], p[1] - c[1]) < 0.4:
                    first_c = k * world.dt
        assert not touched, give_up
        reached[give_up] = (first_c, stuck)
    assert reached[0][0] is None and reached[0][1] >= 10, reached  # hovers for the whole minute
    assert reached[3][0] is not None and reached[3][1] == 3, reached  # gave up B at the third event


def test_give_up_after_must_be_a_whole_number():
    for bad in (-1, 2.5, True):
        with pytest.raises(ValueError, match="give_up_after"):
            World(room_grid(), social_force={"give_up_after": bad})
