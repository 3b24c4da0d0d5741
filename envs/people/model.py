"""People that walk: the social force model of Helbing & Molnar (1995), compiled, plus their routes.

Reference: D. Helbing and P. Molnar, "Social force model for pedestrian dynamics",
Physical Review E 51(5):4282-4286, 1995 (HM95 below). Each pedestrian ``i`` obeys
(per unit mass)

    dv_i/dt = (v0_i e_i - v_i) / tau                                     goal attraction (HM95 Eq. 2)
            + sum_j w(e_i, -n_ij) A_h exp((r_ij - d_ij) / B_h) n_ij      other people (Eq. 3-4)
            + sum_B          A_w exp((r_i  - d_iB) / B_w) n_iB            walls        (Eq. 5)
            + [react]        A_r exp((r_ir - d_ir) / B_r) n_ir            the robot

with ``e_i`` the unit vector towards the current waypoint, ``d`` centre distances,
``r_ij = r_i + r_j`` the sum of radii, ``n`` unit vectors pointing away from the other
party, and ``d_iB`` the distance to the nearest point of wall rectangle ``B`` (every
rectangle within ``wall_cutoff`` counts as one boundary ``B``). The repulsions use the
circular-specification exponential ``A exp((r - d)/B)`` of Helbing, Farkas & Vicsek
(Nature 2000) instead of HM95's elliptical potential; the anisotropy is HM95's
"field of view" weight ``w = 1`` if the other person is within ``+-phi`` of the walking
direction, else ``c`` (HM95: ``2 phi = 200 deg``, ``c = 0.5``). The speed is clamped to
``v_max = max_speed_factor * v0_i`` (HM95: ``v_max = 1.3 v0``).

The walls are short-ranged (``A_w = 3 m/s^2``, ``B_w = 0.1 m``): a person walking a
0.8 m door (0.15 m to each jamb) feels < 0.7 m/s^2 from each, well below the drive
``v0 / tau >= 2 m/s^2``, so nobody is held up by a doorway or a corridor wall; what keeps
people off the walls is their routes (planned with clearance, below) and the hard
constraint: after each substep a person overlapping a wall rectangle is projected out
of it (along the shortest direction) and the velocity component into the wall removed;
where no position clear of every wall is found (a slot narrower than the person), the
person keeps the previous position and stops.

The robot (``humans_react_to_robot``): people see it all around (no field-of-view
discount) and treat it as a larger, stronger person (``A_r = 6 m/s^2``, ``B_r = 0.4 m``).
Like real pedestrians they also *avoid* it rather than only being pushed: within
``robot_steer_distance`` (surface gap) a person whose straight walk to the waypoint
passes within ``r_i + r_robot + robot_pass_clearance`` of the robot's centre heads for
the tangent of that circle on the side of the waypoint (right-hand side when exactly
head-on), and a person moving towards the robot (within ``r_i + r_robot + 0.1 m`` of its
line of walk) slows down linearly from ``robot_slow_distance`` and stands at
``robot_stop_distance``. With ``humans_react_to_robot=False`` people ignore the robot
entirely (CrowdNav's "invisible robot").

Passing people: HM95's forces alone let two people walking straight at each other stop
face to face (the repulsion is symmetric); so, like pedestrians keeping to the right, a
person whose straight walk to the waypoint would pass within ``r_i + r_j +
human_pass_clearance`` of the nearest person ahead (surface gap < ``human_steer_distance``)
heads for the tangent of that circle, on the waypoint's side, the right-hand side when
exactly head-on. The robot, when people react to it, is avoided the same way (below) and
takes precedence.

Routes: a person walks towards ``route[k]``; within ``waypoint_tolerance`` of it the
target advances to ``route[k+1]`` (when people react to the robot, a waypoint under the
robot's disc grown by the person's radius + 0.1 m counts as reached from that tolerance
of the disc). After the last waypoint a looping route restarts at
``route[loop_start]`` (0 unless the route was re-planned); a non-looping one stops there
(the desired speed falls linearly to zero within ``arrival_radius`` of the final
waypoint, and is zero once within ``waypoint_tolerance``) and flags the person as
*finished* -- the
:class:`~astarlab.envs.people.crowd.Crowd` may then hand a "random" walker a new route.
"static" people stand at ``route[0]``; every person stands still until its
``start_delay`` (simulated seconds) has passed.

Stuck detection: a walking person who has not come ``stuck_progress`` closer to the
current waypoint for ``stuck_time`` seconds is flagged *stuck*; the world then re-plans
the person's way to the waypoint (around the robot when people react to it), and on a
second consecutive stuck event turns a looping walker around or gives a "random" one a
new goal (see :meth:`Crowd.reroute <astarlab.envs.people.crowd.Crowd.reroute>`).

Routes are planned by :class:`~astarlab.envs.people.router.PeopleRouter`; the parameters
(:class:`~astarlab.envs.people.params.SocialForceParams`) follow HM95 / CrowdNav's
socialforce implementation in magnitude for people and are all configurable.

Packed-array layout: each person is a row of ``hs`` (float64, columns ``HS_*``) and of
``hi`` (int64, columns ``HI_*``); all routes are stacked in ``route_pts`` (person ``i``'s
rows ``hi[i, HI_START] : hi[i, HI_START] + hi[i, HI_LEN]``); the parameters are packed by
:meth:`SocialForceParams.packed` (indices ``P_*`` in :mod:`.params`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..lidar import gather_rects, point_rect_distance
from .params import (
    P_AH,
    P_AR,
    P_ARRIVE,
    P_AW,
    P_BH,
    P_BR,
    P_BW,
    P_C,
    P_COSPHI,
    P_CUT_H,
    P_CUT_R,
    P_CUT_W,
    P_PASS,
    P_PASS_H,
    P_REACT,
    P_SLOW,
    P_STEER,
    P_STEER_H,
    P_STOP,
    P_STUCK_D,
    P_STUCK_T,
    P_TAU,
    P_VMAXF,
    P_WPTOL,
)

__all__ = [
    "HI_COLS",
    "HS_COLS",
    "MODE_STATIC",
    "MODE_WALK",
    "min_wall_clearance",
    "step_motion",
    "walk_step",
    "project_out_all",
    "robot_avoidance",
    "route_desire",
    "social_force_step",
    "waypoint_update",
]

MODE_WALK = 0
MODE_STATIC = 1

#: lateral half-width (beyond the two radii) of a person's line of walk in the slow-down test
_SLOW_LANE = 0.1


@njit(cache=True, inline="always")
def _fov_weight(ex, ey, nx, ny, cos_phi, c_behind):
    # the other party lies in direction -n; inside the field of view if e . (-n) >= cos(phi)
    if -(ex * nx + ey * ny) >= cos_phi:
        return 1.0
    return c_behind


@njit(cache=True)
def _project_out(x, y, vx, vy, r, cand, ncand, rects):
    """Push the disc ``(x, y, r)`` out of the candidate rectangles; drop velocity into them.

    Returns ``(x, y, vx, vy, ok)``; ``ok`` is False when no position clear of all of them was
    found (a gap narrower than the disc), and the caller keeps the previous position."""
    for _ in range(12):
        moved = False
        for q in range(ncand):
            i = cand[q]
            x0, y0, x1, y1 = rects[i, 0], rects[i, 1], rects[i, 2], rects[i, 3]
            ex = x0 - x if x < x0 else (x - x1 if x > x1 else 0.0)
            ey = y0 - y if y < y0 else (y - y1 if y > y1 else 0.0)
            d2 = ex * ex + ey * ey
            if d2 >= r * r:
                continue
            d = math.sqrt(d2)
            if d > 0.0:
                cx = min(max(x, x0), x1)
                cy = min(max(y, y0), y1)
                nx = (x - cx) / d
                ny = (y - cy) / d
                x = cx + nx * r
                y = cy + ny * r
            else:  # centre inside: leave through the nearest face
                dl, dr, db, dt = x - x0, x1 - x, y - y0, y1 - y
                m = min(min(dl, dr), min(db, dt))
                if m == dl:
                    nx, ny = -1.0, 0.0
                    x = x0 - r
                elif m == dr:
                    nx, ny = 1.0, 0.0
                    x = x1 + r
                elif m == db:
                    nx, ny = 0.0, -1.0
                    y = y0 - r
                else:
                    nx, ny = 0.0, 1.0
                    y = y1 + r
            vn = vx * nx + vy * ny
            if vn < 0.0:
                vx -= vn * nx
                vy -= vn * ny
            moved = True
        if not moved:
            return x, y, vx, vy, True
    for q in range(ncand):
        i = cand[q]
        if point_rect_distance(x, y, rects[i, 0], rects[i, 1], rects[i, 2], rects[i, 3]) < r - 1e-9:
            return x, y, vx, vy, False
    return x, y, vx, vy, True


@njit(cache=True, inline="always")
def _tangent(dvx, dvy, d, ex, ey, big):
    """The walking direction along the tangent of the circle of radius ``big`` round the
    point ``d_v = (dvx, dvy)`` away (``d = |d_v|``) on the side of ``e`` (clockwise -- the
    right-hand side -- when ``e`` points straight at it); perpendicular to ``d_v`` inside it."""
    cr = dvx * ey - dvy * ex  # cross(d_v, e): > 0 -> e is counter-clockwise of d_v
    alpha = math.asin(big / d) if d > big else 0.5 * math.pi
    base = math.atan2(dvy, dvx)
    th = base + alpha if cr > 0.0 else base - alpha
    return math.cos(th), math.sin(th)


@njit(cache=True)
def _clear_ahead(x, y, ex, ey, r, cand, ncand, rects):
    """Whether a disc of radius ``r`` fits at 0.3 m and 0.6 m along ``e`` (wall candidates)."""
    for s in (0.3, 0.6):
        px = x + s * ex
        py = y + s * ey
        for q in range(ncand):
            b = cand[q]
            if point_rect_distance(px, py, rects[b, 0], rects[b, 1], rects[b, 2], rects[b, 3]) < r:
                return False
    return True


@njit(cache=True, inline="always")
def robot_avoidance(xi, yi, vxi, vyi, ri, ex, ey, gd, rx, ry, rr, steer, pass_clear, slow, stop):
    """How a person at ``(xi, yi)`` walking towards ``e`` (waypoint ``gd`` m away) avoids the robot.

    Returns ``(ex', ey', factor)``: the steered walking direction (the tangent of the
    circle of radius ``ri + rr + pass_clear`` round the robot when the straight walk
    would cross it, on the waypoint's side; right-hand when head-on) and the factor of
    the preferred speed (``< 1`` while moving towards the robot within ``slow`` m).
    """
    dvx = rx - xi
    dvy = ry - yi
    d = math.sqrt(dvx * dvx + dvy * dvy)
    gap = d - ri - rr
    if d < 1e-12:
        return ex, ey, 1.0
    if gap < steer:
        big = ri + rr + pass_clear
        along = dvx * ex + dvy * ey
        cr = dvx * ey - dvy * ex  # cross(robot direction, e): > 0 -> e is counter-clockwise of it
        if along > 0.0 and along < gd + big and abs(cr) < big:
            ex, ey = _tangent(dvx, dvy, d, ex, ey, big)
    factor = 1.0
    if gap < slow:
        sp = math.sqrt(vxi * vxi + vyi * vyi)
        if sp > 0.1:
            ux, uy = vxi / sp, vyi / sp
        else:
            ux, uy = ex, ey
        if dvx * ux + dvy * uy > 0.0 and abs(dvx * uy - dvy * ux) < ri + rr + _SLOW_LANE:
            factor = min(max((gap - stop) / (slow - stop), 0.0), 1.0)
    return ex, ey, factor


# columns of the float state ``hs`` (H, HS_COLS) and the integer state ``hi`` (H, HI_COLS)
HS_X, HS_Y, HS_VX, HS_VY, HS_R, HS_SPEED, HS_DELAY, HS_BEST, HS_STILL, HS_PAUSE = range(10)
HS_COLS = 10
HI_WP, HI_START, HI_LEN, HI_LOOP, HI_MODE, HI_FINISHED, HI_LOOP0, HI_STUCK, HI_NSTUCK, HI_PAUSE = range(10)
HI_COLS = 10


@njit(cache=True, inline="always")
def route_desire(hs, hi, route_pts, i, xi, yi, arrive):
    """Person ``i``'s desired walking direction and speed from ``(xi, yi)``: ``(ex, ey, gd, v0)``,
    the unit vector to the current waypoint (0 on it), the distance to it and the preferred
    speed (0 once finished, falling linearly within ``arrive`` of a final waypoint)."""
    k = hi[i, HI_START] + hi[i, HI_WP]
    gx = route_pts[k, 0] - xi
    gy = route_pts[k, 1] - yi
    gd = math.sqrt(gx * gx + gy * gy)
    if gd > 1e-9:
        ex, ey = gx / gd, gy / gd
    else:
        ex, ey = 0.0, 0.0
    v0 = hs[i, HS_SPEED]
    if hi[i, HI_FINISHED] != 0:
        v0 = 0.0  # arrived: stands (the drive only damps its velocity)
    elif hi[i, HI_LOOP] == 0 and hi[i, HI_WP] == hi[i, HI_LEN] - 1 and gd < arrive:
        v0 *= gd / arrive
    return ex, ey, gd, v0


@njit(cache=True, inline="always")
def waypoint_update(hs, hi, route_pts, i, x, y, t, h, wptol, react, rx, ry, rr, stuck_t, stuck_d, held_i):
    """Person ``i`` now at ``(x, y)`` at the end of the substep ``[t, t + h]``: advance its waypoint,
    start its pause, set its finished and stuck flags (see the module docstring); returns the
    number of new events (0 or 1). ``held_i``: 1 while the robot holds the person up."""
    k = hi[i, HI_START] + hi[i, HI_WP]
    gx = route_pts[k, 0] - x
    gy = route_pts[k, 1] - y
    g2 = gx * gx + gy * gy
    reached = g2 < wptol * wptol
    if react and not reached:
        # a waypoint the robot stands on counts as reached once the person is close
        # (within the tolerance of the robot's disc): nobody insists on that spot
        occ = hs[i, HS_R] + rr + 0.1
        wx, wy = route_pts[k, 0] - rx, route_pts[k, 1] - ry
        if wx * wx + wy * wy < occ * occ and g2 < (occ + wptol) * (occ + wptol):
            reached = True
    events = 0
    if reached:
        if hi[i, HI_WP] == hi[i, HI_PAUSE]:
            hi[i, HI_PAUSE] = -1
            hs[i, HS_DELAY] = t + h + hs[i, HS_PAUSE]
        advanced = True
        if hi[i, HI_WP] < hi[i, HI_LEN] - 1:
            hi[i, HI_WP] += 1
        elif hi[i, HI_LOOP] != 0 and hi[i, HI_LEN] > 1:
            hi[i, HI_WP] = hi[i, HI_LOOP0]
        else:
            advanced = False
            if hi[i, HI_FINISHED] == 0:
                hi[i, HI_FINISHED] = 1
                events += 1
        if advanced:
            hs[i, HS_BEST] = np.inf
            hs[i, HS_STILL] = 0.0
            return events
    if hi[i, HI_FINISHED] != 0:
        return events
    # stuck detection: progress towards the current waypoint
    gdn = math.sqrt(g2)
    if gdn < hs[i, HS_BEST] - stuck_d:
        hs[i, HS_BEST] = gdn
        hs[i, HS_STILL] = 0.0
    else:
        hs[i, HS_STILL] += h * (1.0 + held_i)  # held up by the robot: twice as impatient
        if hs[i, HS_STILL] >= stuck_t:
            hs[i, HS_STILL] = 0.0
            hs[i, HS_BEST] = gdn
            if hi[i, HI_STUCK] == 0:
                events += 1
            hi[i, HI_STUCK] = 1
    return events


@njit(cache=True, inline="always")
def walk_step(hs, i, vx, vy, h, cand, ncand, rects):
    """Move person ``i`` by ``h * (vx, vy)`` and project it out of the walls (:func:`_project_out`; squeezed
    between walls it stays put, at rest); stores position and velocity in ``hs``, returns ``(x, y)``.
    Both people models (social force, ORCA) end their integration step with it."""
    x = hs[i, HS_X] + h * vx
    y = hs[i, HS_Y] + h * vy
    x, y, vx, vy, ok = _project_out(x, y, vx, vy, hs[i, HS_R], cand[i], ncand[i], rects)
    if not ok:  # squeezed between walls: stay put
        x, y, vx, vy = hs[i, HS_X], hs[i, HS_Y], 0.0, 0.0
    hs[i, HS_X], hs[i, HS_Y], hs[i, HS_VX], hs[i, HS_VY] = x, y, vx, vy
    return x, y


@njit(cache=True, inline="always")
def step_motion(motion, hs, dt):
    """Columns 2-3 of ``motion`` (columns 0-1 hold the step's start positions): the mean velocity."""
    inv = 1.0 / dt
    for i in range(hs.shape[0]):
        motion[i, 2] = (hs[i, HS_X] - motion[i, 0]) * inv
        motion[i, 3] = (hs[i, HS_Y] - motion[i, 1]) * inv


#: the largest share of a person's radius one social-force integration step may move them
STEP_FRACTION = 0.35


def integration_steps(hs: np.ndarray, dt: float, base: int, params) -> int:
    """Integration steps for :func:`social_force_step` over ``dt``: ``base``, or more when a person
    could move more than :data:`STEP_FRACTION` of their radius in one (fast people or a long
    ``dt``), so that nobody tunnels through a wall. The default people (1.0-1.3 m/s, radius
    0.25 m, dt 0.1 s) need 2, the World's default ``human_substeps``. ``params``: the
    :class:`~.params.SocialForceParams` (its ``max_speed_factor`` caps a person's speed)."""
    if len(hs) == 0:
        return int(base)
    v_top = float(params.max_speed_factor) * float(hs[:, HS_SPEED].max())
    step = STEP_FRACTION * float(hs[:, HS_R].min())
    if step <= 0.0:
        return int(base)
    return max(int(base), int(math.ceil(v_top * dt / step)))


@njit(cache=True)
def social_force_step(hs, hi, route_pts, t0, dt, nsub, params, rx, ry, rr, rects, bin_start, bin_items, geom):
    """Advance all people by ``dt`` in ``nsub`` substeps, in place.

    Args:
        hs: ``float64 (H, 10)`` state, columns ``x, y, vx, vy, radius, preferred speed,
            start delay (stand still until then), best distance to the current waypoint,
            seconds without progress, pause (s)``.
        hi: ``int64 (H, 10)`` state, columns ``waypoint index, route start, route length,
            loop (0/1), mode (0 walk, 1 static), finished (0/1), loop restart index,
            stuck (0/1), consecutive stuck events (kept by the world), pause waypoint``;
            person ``i``'s route is ``route_pts[start : start + length]``. Updated:
            positions, velocities, the waypoint index, the finished flag (set when a
            non-looping route's last waypoint is reached), the stuck flag, and on reaching
            the pause waypoint (index ``>= 0``) the start delay becomes ``now + pause``
            (the person waits there) and the pause waypoint -1.
        route_pts: ``float64 (K, 2)`` all routes concatenated.
        t0: simulated time at the start of the step (s); dt: step (s); nsub: substeps.
        params: :meth:`SocialForceParams.packed`.
        rx, ry, rr: the robot's centre and radius.
        rects, bin_start, bin_items, geom: wall rectangles and their bins.

    Returns:
        ``(motion, events)``: ``float64 (H, 4)`` rows ``x_old, y_old, (x_new - x_old)/dt,
        (y_new - y_old)/dt`` (what the kinematic pymunk bodies are given) and the number
        of people newly finished or flagged stuck during this step.

    Long on purpose (~200 lines): one compiled pass over all people per substep. The force
    terms (goal, passing, robot, people, walls) share the per-person state (position,
    velocity, radius, desired direction and speed, wall candidates), so per-force helpers
    would each pass most of it in and a tuple out; the pieces that stand alone are already
    helpers (:func:`robot_avoidance`, :func:`route_desire`, :func:`waypoint_update`,
    :func:`gather_rects`, ``_tangent``, ``_clear_ahead``,
    ``_project_out``, ``_fov_weight``).
    """
    H = hs.shape[0]
    motion = np.empty((H, 4))
    for i in range(H):
        motion[i, 0] = hs[i, HS_X]
        motion[i, 1] = hs[i, HS_Y]
    h = dt / nsub
    tau = params[P_TAU]
    ah, bh, aw, bw, ar, br = (
        params[P_AH],
        params[P_BH],
        params[P_AW],
        params[P_BW],
        params[P_AR],
        params[P_BR],
    )
    cut_h, cut_w, cut_r = params[P_CUT_H], params[P_CUT_W], params[P_CUT_R]
    c_behind, cos_phi = params[P_C], params[P_COSPHI]
    vmaxf, wptol, arrive = params[P_VMAXF], params[P_WPTOL], params[P_ARRIVE]
    react = params[P_REACT] > 0.5
    steer, pass_clear, slow, stop = params[P_STEER], params[P_PASS], params[P_SLOW], params[P_STOP]
    stuck_t, stuck_d = params[P_STUCK_T], params[P_STUCK_D]
    steer_h, pass_h = params[P_STEER_H], params[P_PASS_H]

    # wall candidates for the whole control step (the reach covers the step's travel)
    R = rects.shape[0]
    cand = np.empty((H, max(R, 1)), dtype=np.int64)
    ncand = np.zeros(H, dtype=np.int64)
    stamp = np.zeros(R, dtype=np.int64)
    for i in range(H):
        reach = cut_w + hs[i, HS_R] + vmaxf * hs[i, HS_SPEED] * dt + 0.05
        ncand[i] = gather_rects(
            hs[i, HS_X], hs[i, HS_Y], reach, rects, bin_start, bin_items, geom, stamp, i + 1, cand[i]
        )

    events = 0
    fx = np.zeros(H)
    fy = np.zeros(H)
    held = np.zeros(H)  # 1 while the robot holds the person up (slowed below half speed)
    for s in range(nsub):
        t = t0 + s * h
        # forces from the state at the start of the substep
        for i in range(H):
            fx[i] = 0.0
            fy[i] = 0.0
            held[i] = 0.0
            if hi[i, HI_MODE] == MODE_STATIC or t < hs[i, HS_DELAY]:
                continue
            xi, yi, ri = hs[i, HS_X], hs[i, HS_Y], hs[i, HS_R]
            vxi, vyi = hs[i, HS_VX], hs[i, HS_VY]
            wall_reach2 = (cut_w + ri) * (cut_w + ri)
            # goal attraction towards the current waypoint (HM95 Eq. 2)
            ex, ey, gd, v0 = route_desire(hs, hi, route_pts, i, xi, yi, arrive)
            # the nearest other person in the lane ahead: pass them (tangent, keep right)
            if steer_h > 0.0 and gd > 1e-9:
                best = np.inf
                bj = -1
                for j in range(H):
                    if j == i:
                        continue
                    dvx = hs[j, HS_X] - xi
                    dvy = hs[j, HS_Y] - yi
                    along = dvx * ex + dvy * ey
                    big = ri + hs[j, HS_R] + pass_h
                    if along <= 0.0 or along >= gd + big or along >= best:
                        continue
                    if abs(dvx * ey - dvy * ex) >= big:
                        continue
                    if math.sqrt(dvx * dvx + dvy * dvy) - ri - hs[j, HS_R] >= steer_h:
                        continue
                    best = along
                    bj = j
                if bj >= 0:
                    dvx = hs[bj, HS_X] - xi
                    dvy = hs[bj, HS_Y] - yi
                    d = math.sqrt(dvx * dvx + dvy * dvy)
                    if d > 1e-12:
                        tx, ty = _tangent(dvx, dvy, d, ex, ey, ri + hs[bj, HS_R] + pass_h)
                        if _clear_ahead(xi, yi, tx, ty, ri, cand[i], ncand[i], rects):
                            ex, ey = tx, ty
            # the robot: steer around it, slow down before it, and its repulsion
            rax = 0.0
            ray = 0.0
            if react:
                dx = xi - rx
                dy = yi - ry
                d = math.sqrt(dx * dx + dy * dy)
                gap = d - ri - rr
                if gap <= cut_r and gd > 1e-9:
                    ex, ey, factor = robot_avoidance(
                        xi, yi, vxi, vyi, ri, ex, ey, gd, rx, ry, rr, steer, pass_clear, slow, stop
                    )
                    v0 *= factor
                    held[i] = 1.0 if factor < 0.5 else 0.0
                if gap <= cut_r:
                    if d > 1e-12:
                        nx, ny = dx / d, dy / d
                    else:
                        nx, ny = 1.0, 0.0
                    f = ar * math.exp(-gap / br)
                    rax = f * nx
                    ray = f * ny
            ax = (v0 * ex - vxi) / tau + rax
            ay = (v0 * ey - vyi) / tau + ray
            # other people (field of view measured from the desired direction e_i)
            for j in range(H):
                if j == i:
                    continue
                dx = xi - hs[j, HS_X]
                dy = yi - hs[j, HS_Y]
                d2 = dx * dx + dy * dy
                reach = cut_h + ri + hs[j, HS_R]
                if d2 > reach * reach:
                    continue
                d = math.sqrt(d2)
                gap = d - ri - hs[j, HS_R]
                if d > 1e-12:
                    nx, ny = dx / d, dy / d
                elif i > j:
                    nx, ny = 1.0, 0.0
                else:
                    nx, ny = -1.0, 0.0
                f = ah * math.exp(-gap / bh) * _fov_weight(ex, ey, nx, ny, cos_phi, c_behind)
                ax += f * nx
                ay += f * ny
            # walls: nearest point of each nearby rectangle (HM95 Eq. 5)
            for q in range(ncand[i]):
                b = cand[i, q]
                cx = min(max(xi, rects[b, 0]), rects[b, 2])
                cy = min(max(yi, rects[b, 1]), rects[b, 3])
                dx = xi - cx
                dy = yi - cy
                d2 = dx * dx + dy * dy
                if d2 > wall_reach2 or d2 <= 1e-24:
                    continue
                d = math.sqrt(d2)
                f = aw * math.exp((ri - d) / bw) / d
                ax += f * dx
                ay += f * dy
            fx[i] = ax
            fy[i] = ay
        # integrate (semi-implicit Euler), clamp the speed, enforce walls, advance waypoints
        for i in range(H):
            if hi[i, HI_MODE] == MODE_STATIC or t < hs[i, HS_DELAY]:
                hs[i, HS_VX] = 0.0
                hs[i, HS_VY] = 0.0
                continue
            vx = hs[i, HS_VX] + h * fx[i]
            vy = hs[i, HS_VY] + h * fy[i]
            vm = vmaxf * hs[i, HS_SPEED]
            sp = math.sqrt(vx * vx + vy * vy)
            if sp > vm:
                vx *= vm / sp
                vy *= vm / sp
            x, y = walk_step(hs, i, vx, vy, h, cand, ncand, rects)
            # waypoint bookkeeping and stuck detection
            events += waypoint_update(
                hs, hi, route_pts, i, x, y, t, h, wptol, react, rx, ry, rr, stuck_t, stuck_d, held[i]
            )
    step_motion(motion, hs, dt)
    return motion, events


# ------------------------------------------------------------------ routes


@njit(cache=True)
def min_wall_clearance(hs, rects):
    """Per person (rows of ``hs``): distance from the centre to the nearest rectangle minus the radius."""
    out = np.empty(hs.shape[0])
    for i in range(hs.shape[0]):
        best = np.inf
        for b in range(rects.shape[0]):
            d = point_rect_distance(hs[i, 0], hs[i, 1], rects[b, 0], rects[b, 1], rects[b, 2], rects[b, 3])
            if d < best:
                best = d
        out[i] = best - hs[i, 4]
    return out


@njit(cache=True)
def project_out_all(hs, rects):
    """Project every person (rows of ``hs``) clear of all ``rects``, in place (used at reset)."""
    cand = np.arange(rects.shape[0])
    for i in range(hs.shape[0]):
        x, y, vx, vy, _ = _project_out(
            hs[i, 0], hs[i, 1], hs[i, 2], hs[i, 3], hs[i, 4], cand, cand.shape[0], rects
        )
        hs[i, 0], hs[i, 1], hs[i, 2], hs[i, 3] = x, y, vx, vy
