"""Tests of astarlab.agents' pure parts: the regulated pure-pursuit controller and the dynamic costmap.

Checked against independent references: closed-form pure-pursuit values, dense brute-force
sampling of polylines, brute-force distances, a perfect unicycle driven in closed loop.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from astarlab.agents.controller import RegulatedPurePursuit, RPPParams, _carrot, _project
from astarlab.agents.costmap import DynamicCostmap, _stamp_discs, nearest_free, path_blocked
from astarlab.planners.grid import OccupancyGrid


# ===================================================================== helpers
def _dense(path: np.ndarray, step: float = 1e-3):
    """Dense samples of a polyline and their arc lengths (the brute-force reference)."""
    seg = np.hypot(*np.diff(path, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, cum[-1] + step / 2, step)
    return np.stack([np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])], axis=1), s, cum


def _random_polyline(rng, n=6, scale=3.0):
    return np.cumsum(rng.uniform(-scale / 2, scale / 2, size=(n, 2)), axis=0)


def _unicycle(ctrl: RegulatedPurePursuit, pose, goal, steps=600, dt=0.1, clear_grid=None):
    """Drive a perfect unicycle with the controller; returns the trajectory (steps x 3)."""
    x, y, th = pose
    v = w = 0.0
    traj = [(x, y, th)]
    for _ in range(steps):
        v, w = ctrl.compute((x, y, th), (v, w), dt)
        x += v * math.cos(th) * dt
        y += v * math.sin(th) * dt
        th += w * dt
        traj.append((x, y, th))
        if math.hypot(goal[0] - x, goal[1] - y) < 0.05:
            break
    return np.array(traj)


# ================================================================= controller
def test_projection_and_carrot_match_dense_sampling():
    rng = np.random.default_rng(0)
    for _ in range(60):
        path = _random_polyline(rng)
        dense, s, cum = _dense(path)
        x, y = dense[rng.integers(len(dense))] + rng.normal(0, 0.3, 2)
        seg, s_proj, d2 = _project(path, cum, 0, np.inf, x, y)
        d2_ref = np.min(np.sum((dense - (x, y)) ** 2, axis=1))
        assert math.isclose(math.sqrt(d2), math.sqrt(d2_ref), abs_tol=2e-3)
        # the carrot: first point past the projection at distance L from the robot
        L = rng.uniform(0.2, 1.0)
        cx, cy, cs = _carrot(path, cum, seg, s_proj, x, y, L)
        after = s >= s_proj - 1e-9
        dist = np.hypot(dense[after, 0] - x, dense[after, 1] - y)
        if dist[0] >= L:  # the projection itself is already farther than L
            ref = dense[after][0]
        elif (dist >= L).any():
            ref = dense[after][np.argmax(dist >= L)]
        else:
            ref = path[-1]
        assert np.hypot(cx - ref[0], cy - ref[1]) < 5e-3, (cx, cy, ref)


@pytest.mark.parametrize(
    "phi, v_ref",
    [
        (0.3, 0.5),  # radius 1.015 m > 0.9: full speed
        (0.6, 0.5 * (0.6 / (2 * math.sin(0.6))) / 0.9),  # curvature-regulated
        (0.7, 0.5 * (0.6 / (2 * math.sin(0.7))) / 0.9),
        (0.78, max(0.5 * (0.6 / (2 * math.sin(0.78))) / 0.9, 0.25)),  # floored at min speed
    ],
)
def test_pure_pursuit_closed_form(phi, v_ref):
    # Robot at the origin heading +x; straight path through it at angle phi: carrot at L (cos, sin) phi,
    # so kappa = 2 sin(phi) / L (pure pursuit) and v follows Nav2's curvature heuristic.
    ctrl = RegulatedPurePursuit(RPPParams())
    ctrl.set_path([(0.0, 0.0), (10 * math.cos(phi), 10 * math.sin(phi))])
    v, w = ctrl.compute((0.0, 0.0, 0.0), (0.5, 0.0), 0.1)
    kappa = 2 * math.sin(phi) / 0.6
    assert math.isclose(v, v_ref, rel_tol=1e-9)
    assert math.isclose(w, v_ref * kappa, rel_tol=1e-9)


def test_rotate_to_heading_and_angular_accel_limit():
    ctrl = RegulatedPurePursuit(RPPParams())
    ctrl.set_path([(0.0, 0.0), (-5.0, 1.0)])  # behind the robot, to the left
    v, w = ctrl.compute((0.0, 0.0, 0.0), (0.0, 0.0), 0.1)
    assert v == 0.0 and math.isclose(w, 3.2 * 0.1)  # accel-limited from rest
    v, w = ctrl.compute((0.0, 0.0, 0.0), (0.0, 0.9), 0.1)
    assert v == 0.0 and math.isclose(w, 1.0)  # rotate_to_heading_angular_vel
    ctrl.set_path([(0.0, 0.0), (-5.0, -1.0)])  # to the right
    v, w = ctrl.compute((0.0, 0.0, 0.0), (0.0, 0.0), 0.1)
    assert v == 0.0 and w < 0
    # Just inside the angle: no rotation in place.
    a = 0.78
    ctrl.set_path([(0.0, 0.0), (5 * math.cos(a), 5 * math.sin(a))])
    v, _ = ctrl.compute((0.0, 0.0, 0.0), (0.0, 0.0), 0.1)
    assert v > 0


def test_angular_limit_keeps_the_arc_and_approach_slows():
    ctrl = RegulatedPurePursuit(RPPParams(max_angular_vel=0.3))
    ctrl.set_path([(0.0, 0.0), (10 * math.cos(0.5), 10 * math.sin(0.5))])
    v, w = ctrl.compute((0.0, 0.0, 0.0), (0.5, 0.0), 0.1)
    kappa = 2 * math.sin(0.5) / 0.6
    assert math.isclose(w, 0.3) and math.isclose(w / v, kappa, rel_tol=1e-9)
    # approach: 0.3 m of path left -> v = 0.5 * 0.3 / 0.6
    ctrl = RegulatedPurePursuit(RPPParams())
    ctrl.set_path([(0.0, 0.0), (0.3, 0.0)])
    v, w = ctrl.compute((0.0, 0.0, 0.0), (0.5, 0.0), 0.1)
    assert math.isclose(v, 0.25) and w == 0.0
    ctrl.set_path([(0.0, 0.0), (0.01, 0.0)])
    v, _ = ctrl.compute((0.0, 0.0, 0.0), (0.5, 0.0), 0.1)
    assert math.isclose(v, 0.05)  # min_approach_linear_velocity
    # velocity-scaled look-ahead: clamp(|v| * lookahead_time, min, max)
    p = RPPParams(use_velocity_scaled_lookahead_dist=True)
    c = RegulatedPurePursuit(p)
    assert c.lookahead(0.0) == 0.3 and c.lookahead(0.4) == pytest.approx(0.6) and c.lookahead(0.9) == 0.9


def test_tracking_a_polyline_closed_loop():
    # Perfect unicycle on gentle random polylines: ends at the goal, stays near the path.
    rng = np.random.default_rng(1)
    for _ in range(5):
        pts = np.cumsum(np.vstack([[0, 0], rng.uniform([0.8, -0.5], [1.5, 0.5], size=(5, 2))]), axis=0)
        ctrl = RegulatedPurePursuit(RPPParams())
        ctrl.set_path(pts)
        th0 = math.atan2(*(pts[1] - pts[0])[::-1])
        traj = _unicycle(ctrl, (pts[0, 0], pts[0, 1], th0), pts[-1])
        assert np.hypot(*(traj[-1, :2] - pts[-1])) < 0.05
        dense, _, _ = _dense(pts, 0.005)
        diff = traj[:, None, :2] - dense[None, :, :]
        dev = np.min(np.hypot(diff[..., 0], diff[..., 1]), axis=1)
        assert dev.max() < 0.2
        assert np.all(np.abs(np.diff(traj[:, 2])) <= 1.0 * 0.1 + 1e-12)  # |omega| <= 1


def test_arc_clearance_keeps_the_robot_off_an_inner_corner():
    # Free space except the quadrant x >= 2.5, y < 2.5; the path wraps its corner 0.3 m out.
    res = 0.025
    occ = np.zeros((200, 200), bool)
    occ[:100, 100:] = True
    g = OccupancyGrid(occ, res, (0.0, 0.0))
    dist = g.distance_field()
    pts = np.array([[2.2, 0.5], [2.2, 2.5], [2.288, 2.712], [2.5, 2.8], [4.5, 2.8]])
    dense, _, _ = _dense(pts, 0.01)
    assert dist[tuple(g.world_to_cell(dense).T)].min() >= 0.28  # the path itself is ~0.3 m clear

    def min_clearance(clear):
        ctrl = RegulatedPurePursuit(RPPParams(arc_clearance=0.25), clear, g.origin, res)
        ctrl.set_path(pts)
        traj = _unicycle(ctrl, (2.2, 0.5, math.pi / 2), pts[-1])
        assert np.hypot(*(traj[-1, :2] - pts[-1])) < 0.05
        return dist[tuple(g.world_to_cell(traj[:, :2]).T)].min()

    plain = min_clearance(None)
    checked = min_clearance(dist - 0.5 * math.sqrt(2) * res)
    assert plain < 0.2  # plain pure pursuit cuts into the obstacle (robot radius 0.2)
    assert checked >= 0.25


def test_arc_check_keeps_a_robot_setting_off_askew_away_from_a_wall():
    # A wall at y >= 0.5; the path runs along y = 0.2 (0.3 m clear); the robot starts on it facing
    # 40 degrees toward the wall. Plain pure pursuit swings into the wall; the arc check turns first.
    res = 0.025
    occ = np.zeros((60, 200), bool)
    occ[20:, :] = True  # y >= 0.5 (origin y = 0)
    g = OccupancyGrid(occ, res, (0.0, 0.0))
    dist = g.distance_field()
    pts = np.array([[0.5, 0.2], [4.5, 0.2]])

    def min_clearance(clear):
        ctrl = RegulatedPurePursuit(RPPParams(arc_clearance=0.25), clear, g.origin, res)
        ctrl.set_path(pts)
        traj = _unicycle(ctrl, (0.5, 0.2, math.radians(40)), pts[-1])
        assert np.hypot(*(traj[-1, :2] - pts[-1])) < 0.05
        cells = g.world_to_cell(traj[:, :2])
        return dist[cells[:, 0], cells[:, 1]].min()

    assert min_clearance(None) < 0.2  # would touch the wall (robot radius 0.2)
    assert min_clearance(dist - 0.5 * math.sqrt(2) * res) >= 0.25


def test_rpp_params_validation():
    with pytest.raises(ValueError, match="lookahead_dist"):
        RPPParams(lookahead_dist=-1)
    with pytest.raises(ValueError, match="min_lookahead_dist"):
        RPPParams(min_lookahead_dist=2.0)
    with pytest.raises(ValueError, match="bool"):
        RPPParams(use_rotate_to_heading="yes")
    with pytest.raises(ValueError, match="at least one point"):
        RegulatedPurePursuit().set_path(np.zeros((0, 2)))


# ==================================================================== costmap
def _blob_grid(rng, shape=(80, 100), res=0.05):
    occ = np.zeros(shape, bool)
    for _ in range(8):
        r, c = rng.integers(0, shape[0]), rng.integers(0, shape[1])
        occ[r : r + rng.integers(2, 10), c : c + rng.integers(2, 10)] = True
    return OccupancyGrid(occ, res, (-1.0, -2.0))


def test_unexplained_hits_match_brute_force():
    rng = np.random.default_rng(2)
    g = _blob_grid(rng)
    cm = DynamicCostmap(g, max_obstacle_range=10.0)
    occ_xy = g.cell_to_world(np.argwhere(g.occupied))
    angles = -math.pi + 2 * math.pi * np.arange(90) / 90
    for _ in range(10):
        pose = (rng.uniform(-0.5, 3.5), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3))
        ranges = rng.uniform(0.05, 4.0, size=90)
        ranges[rng.random(90) < 0.2] = 4.0  # no hit
        pts, mask = cm.unexplained(pose, ranges, angles, 4.0)
        ref = []
        for r, a in zip(ranges, angles):
            if r >= 4.0:
                ref.append(False)
                continue
            p = np.array([pose[0] + r * math.cos(pose[2] + a), pose[1] + r * math.sin(pose[2] + a)])
            cell = g.world_to_cell(p)
            if not g.in_bounds(cell):
                ref.append(False)
                continue
            centre = g.cell_to_world(cell)
            ref.append(np.min(np.hypot(*(occ_xy - centre).T)) > 1.5 * g.resolution)
        assert np.array_equal(mask, np.array(ref))
        assert len(pts) == int(np.sum(ref))


def test_stamped_discs_match_brute_force():
    rng = np.random.default_rng(3)
    stamp = np.full((60, 70), -np.inf)
    cr, cc = rng.uniform(-5, 65, 7), rng.uniform(-5, 75, 7)
    _stamp_discs(stamp, cr, cc, 6.3, 2.0)
    rows, cols = np.mgrid[0:60, 0:70] + 0.5
    ref = np.zeros((60, 70), bool)
    for y, x in zip(cr, cc):
        ref |= (rows - y) ** 2 + (cols - x) ** 2 <= 6.3**2
    assert np.array_equal(stamp == 2.0, ref)


def _circle_scan(pose, angles, centre, radius, rmax):
    """Exact ranges of beams against one circle (brute-force reference scanner)."""
    x, y, th = pose
    d = np.stack([np.cos(th + angles), np.sin(th + angles)], axis=1)
    f = np.array([x - centre[0], y - centre[1]])
    b = d @ f
    c = f @ f - radius**2
    disc = b * b - c
    t = -b - np.sqrt(np.maximum(disc, 0))
    return np.where((disc >= 0) & (t > 0), np.minimum(t, rmax), rmax)


def test_person_marked_wall_not_marked_and_decay():
    res = 0.025
    occ = np.zeros((200, 200), bool)
    occ[:, 180:] = True  # a wall at x >= 4.5
    g = OccupancyGrid(occ, res, (0.0, 0.0))
    cm = DynamicCostmap(g, robot_radius=0.2, safety_margin=0.1, person_radius=0.25, decay_time=1.5)
    angles = -math.pi + 2 * math.pi * np.arange(360) / 360
    pose = (1.0, 2.5, 0.0)
    person = (2.5, 2.5)
    ranges = _circle_scan(pose, angles, person, 0.25, 8.0)
    # the wall, beam by beam: x = 4.5
    with np.errstate(divide="ignore"):
        tw = np.where(np.cos(angles) > 1e-9, (4.5 - pose[0]) / np.cos(angles), np.inf)
    ranges = np.minimum(ranges, np.minimum(tw, 8.0))
    cm.max_obstacle_range = 8.0
    n = cm.update(pose, ranges, angles, 8.0, t=10.0)
    person_beams = _circle_scan(pose, angles, person, 0.25, 8.0) < 8.0
    assert n == int(person_beams.sum()) > 0  # every person beam, no wall beam
    dyn = cm.dynamic(10.0)
    cell = tuple(g.world_to_cell(person))
    assert dyn[cell]
    # the robot's C-space obstacle on the visible side (within person + robot radius + margin of the
    # person's centre, facing the robot) is marked
    for phi in np.radians([120, 150, 180, 210, 240]):
        for rad in (0.0, 0.3, 0.53):
            q = (person[0] + rad * math.cos(phi), person[1] + rad * math.sin(phi))
            assert dyn[tuple(g.world_to_cell(q))]
    assert not dyn[tuple(g.world_to_cell((person[0] - 1.2, person[1])))]
    assert not dyn[:, 170:].any()  # nothing near the wall
    assert cm.dynamic(11.4)[cell] and not cm.dynamic(11.6)[cell]  # decays after 1.5 s
    # path blocked through the person, not beside it
    path = np.array([[1.0, 2.5], [4.0, 2.5]])
    cum = np.array([0.0, 3.0])
    s = cm.blocked(path, cum, 0.0, 2.0, 10.0)
    assert 0.5 < s < 1.5
    assert cm.blocked(np.array([[1.0, 1.0], [4.0, 1.0]]), cum, 0.0, 3.0, 10.0) == -1.0
    cm.clear()
    assert not cm.dynamic(10.0).any()


def test_path_blocked_matches_dense_sampling():
    rng = np.random.default_rng(4)
    stamp = np.full((100, 100), -np.inf)
    res = 0.05
    for _ in range(30):
        stamp.fill(-np.inf)
        blobs = rng.integers(0, 100, size=(3, 2))
        for r, c in blobs:
            stamp[max(0, r - 3) : r + 3, max(0, c - 3) : c + 3] = 1.0
        path = rng.uniform(0.2, 4.8, size=(4, 2))
        dense, s, cum = _dense(path, 0.5 * res)
        s0, s1 = sorted(rng.uniform(0, cum[-1], 2))
        got = path_blocked(path, cum, s0, s1, stamp, 0.5, np.zeros((0, 0), np.bool_), 0.0, 0.0, res)
        sel = (s >= s0 - 1e-12) & (s <= s1 + 1e-12)
        cells = np.floor(dense[sel] / res).astype(int)
        hit = stamp[cells[:, 1], cells[:, 0]] >= 0.5
        if hit.any():
            assert got >= 0 and abs(got - s[sel][np.argmax(hit)]) < 1e-6 + 0.5 * res
        else:
            # the kernel samples every half cell from s0; a blob missed by both is fine, a hit is not
            assert got == -1.0 or got <= s1 + 1e-9


def test_nearest_free_matches_brute_force():
    rng = np.random.default_rng(5)
    for _ in range(30):
        free = rng.random((40, 50)) < 0.15
        cell = (int(rng.integers(0, 40)), int(rng.integers(0, 50)))
        got = nearest_free(free, cell, 8)
        cand = np.argwhere(free)
        d2 = np.sum((cand - cell) ** 2, axis=1)
        ok = d2 <= 64
        if not ok.any():
            assert got is None
        else:
            assert got is not None and free[got]
            assert (got[0] - cell[0]) ** 2 + (got[1] - cell[1]) ** 2 == d2[ok].min()


def test_interpolated_clearance_field_is_a_lower_bound_of_the_true_distance():
    from astarlab.agents.controller import field_at

    rng = np.random.default_rng(11)
    res = 0.05
    g = _blob_grid(rng, res=res)
    clear = g.distance_field() - 0.5 * math.sqrt(2) * res
    occ = np.argwhere(g.occupied)
    lo = g.cell_to_world(occ) - 0.5 * res  # occupied squares [lo, lo + res]^2 (x, y)
    hi = lo + res
    ox, oy = g.origin
    h, w = g.shape
    pts = np.column_stack([rng.uniform(ox + 0.1, ox + w * res - 0.1, 3000),
                           rng.uniform(oy + 0.1, oy + h * res - 0.1, 3000)])
    worst = 0.0
    for x, y in pts:
        dx = np.maximum(np.maximum(lo[:, 0] - x, x - hi[:, 0]), 0.0)
        dy = np.maximum(np.maximum(lo[:, 1] - y, y - hi[:, 1]), 0.0)
        true = float(np.min(np.hypot(dx, dy)))
        f = field_at(clear, ox, oy, res, x, y)
        if true > 0.1:  # well outside the obstacles
            worst = max(worst, f - true)
    assert worst <= 1e-9, worst


# ------------------------------------------------------------------ the arc under acceleration limits
def _executed(cmd, vel, a_max, alpha_max, w_max, dt):
    """The world's rate limiter (envs/world.py World.step): the command the robot executes."""
    v = min(max(cmd[0], vel[0] - a_max * dt), vel[0] + a_max * dt)
    w = min(max(max(-w_max, min(w_max, cmd[1])), vel[1] - alpha_max * dt), vel[1] + alpha_max * dt)
    return v, w


def test_keep_curvature_keeps_the_robot_on_the_checked_arc():
    """Against the world's own rate limiter and a brute-force search of the reachable speeds: whenever
    some reachable forward speed (not above the command) keeps the checked arc's curvature, the robot
    executes that curvature; when none does, it does not speed up off the arc."""
    from astarlab.agents.drive_limits import keep_curvature

    a_max, alpha_max, w_max, dt = 1.0, 3.0, 1.0, 0.1
    rng = np.random.default_rng(5)
    reachable = 0
    for _ in range(3000):
        vel = (float(rng.uniform(0.0, 0.5)), float(rng.uniform(-1.0, 1.0)))
        v_arc = float(rng.uniform(0.05, 0.5))
        w_arc = float(rng.uniform(-1.0, 1.0)) * min(1.0, v_arc / 0.2)
        scale = float(rng.choice([1.0, rng.uniform(0.0, 1.0)]))  # the monitor may slow the arc
        v_cmd = v_arc * scale
        cmd = keep_curvature(v_cmd, w_arc * scale, v_arc, w_arc, vel, a_max, alpha_max, w_max, dt)
        v, w = _executed(cmd, vel, a_max, alpha_max, w_max, dt)
        kappa = w_arc / v_arc
        # brute force: is some forward speed <= the command reachable whose arc is reachable too?
        lo = max(0.0, vel[0] - a_max * dt)  # the robot cannot brake harder than this
        speeds = np.linspace(lo, max(lo, min(v_cmd, vel[0] + a_max * dt)), 2001)
        ok = (speeds > 1e-6) & (np.abs(kappa * speeds - vel[1]) <= alpha_max * dt + 1e-12)
        ok &= np.abs(kappa * speeds) <= w_max
        if v_cmd > 1e-9 and ok.any():
            reachable += 1
            assert v > 0 and w == pytest.approx(kappa * v, abs=1e-9)  # it drives the checked arc
        elif v > vel[0] + 1e-9:  # the arc is out of reach: at least it does not speed up off it
            assert w == pytest.approx(kappa * v, abs=1e-9)
    assert reachable > 800  # of 3000: the rest need a turn rate or a braking the robot cannot reach
    # a back-off passes unchanged; a stop commanded at speed brakes along the arc being driven
    assert keep_curvature(-0.1, 0.0, 0.3, 0.2, (0.3, 0.2), a_max, alpha_max, w_max, dt) == (-0.1, 0.0)
    v, w = keep_curvature(0.0, 0.0, 0.0, 0.0, (0.4, 0.2), a_max, alpha_max, w_max, dt)
    assert v == 0.0 and w == pytest.approx(0.2 / 0.4 * 0.3)
