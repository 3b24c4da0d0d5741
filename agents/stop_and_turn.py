"""Stop-and-turn path tracking: the paper's motion model for a differential-drive robot.

The robot follows the planned polyline vertex by vertex: it **rotates in place** towards the
next vertex, **drives straight** along the segment, **stops at the vertex** and rotates towards
the one after. Every true direction change of the polyline is thus a stop-and-turn; the robot
never cuts a corner.

* **Vertices** -- :meth:`StopAndTurn.set_path` first merges collinear vertices: a vertex is
  dropped while every vertex of the run it would merge lies within ``collinear_tolerance`` of
  the chord of that run (so the staircase of an A* path keeps only its real direction
  changes, a straight run of grid cells becomes one segment).
* **Turn** -- with ``|v| <= stop_speed`` the robot turns in place towards the target vertex at
  up to ``rotate_to_heading_angular_vel`` (``<= max_angular_vel``), the angular acceleration
  limited to ``max_angular_accel`` (and the robot's own limit) both when speeding up and when
  braking (the profile ``w <= sqrt(2 alpha |error|)``, discretised so that the heading does not
  overshoot). It is done when the heading error is at most ``vertex_yaw_tolerance`` and the
  rotation can stop within one control period. A robot still moving is braked first.
* **Drive** -- forward at up to ``desired_linear_vel``, braking with the linear acceleration
  limit so that it stops at the vertex (``v <= sqrt(2 a d)``, discretised likewise, and
  ``v <= d / dt``), where ``d`` is the along-segment distance left. The heading is corrected
  only to stay on the segment: pure pursuit of the point ``lookahead`` ahead of the robot's
  projection on the segment's line (beyond the vertex too, so the correction does not grow as
  the vertex nears). If the heading error to the target vertex exceeds
  ``angular_dist_threshold`` (the robot was displaced, e.g. by a back-off), it brakes and turns
  again.
* **Back onto the start** -- a new path begins where the robot was when it was planned; a robot
  that was moving then brakes past that point, along its heading. If it then stands more than
  ``vertex_xy_tolerance`` off the new first segment, with the path's start behind it, it reverses
  (straight, braking to stop there) onto the start before it turns, so it drives the first
  segment itself rather than a parallel line beside it (the planner agent zeroes the reverse if
  the lidar sees something close behind).
* **Driving on** (``drive_on``, off by default) -- a new path set while the robot drives (a
  replan) starts where the robot is, so its first vertex is no direction change of the plan. If
  the robot's heading is within ``angular_dist_threshold`` of that first segment (the error the
  drive already corrects without a stop), it drives on and the heading correction below brings
  it onto the segment -- provided that drive keeps the plan's clearance. That is checked by
  rolling the drive law forward under the acceleration limits (:meth:`StopAndTurn.drive_on_track`)
  until the robot passes the first vertex (at most ``drive_on_horizon`` seconds): every predicted
  position must stay within ``vertex_xy_tolerance`` of the segment's line and keep the static
  clearance field's ``arc_clearance`` (or the clearance the robot has now, if less). Otherwise
  the robot brakes and turns as for any new path.
* **Reached** -- a vertex is reached within ``vertex_xy_tolerance`` or once the robot's
  along-segment position has passed it; the last vertex ends the path (zero command).

The class shares the path bookkeeping of
:class:`~astarlab.agents.controller.RegulatedPurePursuit` (``path``, ``cum``, the monotone
projection ``s``/``seg``, ``remaining``, ``carrot`` = the target vertex), so the planner agent
drives either tracker through the same calls.
"""

from __future__ import annotations

import math

import numpy as np

from ..planners.checks import check_number
from ..planners.geometry import wrap_angle
from .controller import RegulatedPurePursuit, RPPParams

__all__ = ["StopAndTurn", "merge_collinear"]


def merge_collinear(points, tolerance: float) -> np.ndarray:
    """The polyline's vertices without the collinear ones (see the module docstring).

    Greedy: from an anchor vertex, the run is extended while every vertex strictly inside it lies
    within ``tolerance`` of the chord anchor -> run end; the first and last points are kept.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    n = len(pts)
    if n <= 2:
        return pts.copy()
    keep = [0]
    a = 0
    j = 2
    while j < n:
        d = pts[j] - pts[a]
        length = math.hypot(d[0], d[1])
        mid = pts[a + 1 : j] - pts[a]
        if length <= 1e-12:
            ok = bool((np.hypot(mid[:, 0], mid[:, 1]) <= tolerance).all())
        else:
            # perpendicular distance, and the inner vertices must lie between the chord's ends
            cross = np.abs(mid[:, 0] * d[1] - mid[:, 1] * d[0]) / length
            along = (mid[:, 0] * d[0] + mid[:, 1] * d[1]) / length
            ok = bool((cross <= tolerance).all() and (along >= -tolerance).all()
                      and (along <= length + tolerance).all())
        if ok:
            j += 1
        else:
            a = j - 1
            keep.append(a)
            j = a + 2
    keep.append(n - 1)
    return np.ascontiguousarray(pts[keep])


def _segment_distance(x: float, y: float, a, b) -> float:
    """Distance of the point ``(x, y)`` from the segment ``a b``."""
    ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
    ux, uy = bx - ax, by - ay
    n2 = ux * ux + uy * uy
    u = min(max(((x - ax) * ux + (y - ay) * uy) / n2, 0.0), 1.0) if n2 > 0 else 0.0
    return math.hypot(x - (ax + u * ux), y - (ay + u * uy))


def _brake_speed(dist: float, accel: float, dt: float) -> float:
    """Largest speed from which braking at ``accel`` (one change per control period ``dt``) stops
    within ``dist``: the discrete stopping distance is ``v^2 / (2 a) + v dt / 2``."""
    if dist <= 0.0:
        return 0.0
    if accel <= 0.0 or dt <= 0.0:
        return math.inf
    h = 0.5 * accel * dt
    return -h + math.sqrt(h * h + 2.0 * accel * dist)


class StopAndTurn(RegulatedPurePursuit):
    """Rotate in place, drive straight, stop at each vertex (see the module docstring).

    Args:
        params: :class:`~astarlab.agents.controller.RPPParams` (``desired_linear_vel``,
            ``rotate_to_heading_angular_vel``, ``max_angular_vel``, ``max_angular_accel``,
            ``min_lookahead_dist`` as the heading-correction look-ahead, ``max_robot_pose_search_dist``).
        max_linear_accel: braking deceleration (m/s^2), the robot's ``a_max``.
        max_angular_accel: the robot's angular acceleration limit (rad/s^2); the smaller of it
            and ``params.max_angular_accel`` is used.
        vertex_xy_tolerance, vertex_yaw_tolerance, angular_dist_threshold, collinear_tolerance,
        stop_speed, drive_on, drive_on_horizon: see the module docstring.
        clearance, origin, resolution: the static clearance field for ``drive_on``'s check (as for
            :class:`~astarlab.agents.controller.RegulatedPurePursuit`; without one only the
            distance to the segment's line is checked).
    """

    def __init__(self, params: RPPParams | None = None, *, max_linear_accel: float = 1.0,
                 max_angular_accel: float = math.inf, vertex_xy_tolerance: float = 0.03,
                 vertex_yaw_tolerance: float = 0.02, angular_dist_threshold: float = 0.3,
                 collinear_tolerance: float = 0.01, stop_speed: float = 0.02, drive_on: bool = False,
                 drive_on_horizon: float = 3.0, clearance=None, origin=(0.0, 0.0), resolution: float = 1.0):
        super().__init__(params, clearance, origin, resolution)
        for name, val in (("max_linear_accel", max_linear_accel),
                          ("vertex_xy_tolerance", vertex_xy_tolerance),
                          ("vertex_yaw_tolerance", vertex_yaw_tolerance),
                          ("angular_dist_threshold", angular_dist_threshold),
                          ("collinear_tolerance", collinear_tolerance), ("stop_speed", stop_speed),
                          ("drive_on_horizon", drive_on_horizon)):
            check_number(f"stop-and-turn parameter {name}", val, minimum=0)
        self.set_limits(max_linear_accel, max_angular_accel)
        self.vertex_xy_tolerance = float(vertex_xy_tolerance)
        self.vertex_yaw_tolerance = float(vertex_yaw_tolerance)
        self.angular_dist_threshold = float(angular_dist_threshold)
        self.collinear_tolerance = float(collinear_tolerance)
        self.stop_speed = float(stop_speed)
        self.drive_on = bool(drive_on)
        self.drive_on_horizon = float(drive_on_horizon)
        self.target = 0
        self.turning = True
        self._start = None
        self._fresh = False

    def set_limits(self, max_linear_accel: float, max_angular_accel: float = math.inf) -> None:
        """The robot's acceleration limits (m/s^2, rad/s^2) used for braking and turning."""
        self.max_linear_accel = float(max_linear_accel)
        self.alpha = min(float(self.p.max_angular_accel), float(max_angular_accel))

    # ------------------------------------------------------------------ path
    def set_path(self, points) -> None:
        """Set a new path (``N x 2``); duplicates and collinear vertices are dropped."""
        super().set_path(points)
        if len(self.path) > 2:
            super().set_path(merge_collinear(self.path, self.collinear_tolerance))
        self.target = min(1, len(self.path) - 1)
        self.turning = True
        self._start = self.path[0].copy() if len(self.path) > 1 else None  # see _back_onto_start
        self._fresh = True  # the first control step may drive on (``drive_on``)

    # ------------------------------------------------------------ control law
    def _turn_rate(self, err: float, w_cur: float, dt: float) -> float:
        """In-place angular velocity towards a heading error ``err``: accelerate, cruise, brake."""
        p = self.p
        w_top = min(p.rotate_to_heading_angular_vel, p.max_angular_vel)
        mag = min(w_top, _brake_speed(abs(err), self.alpha, dt))
        if dt > 0:
            mag = min(mag, abs(err) / dt)
        w = math.copysign(mag, err)
        if self.alpha > 0 and dt > 0 and math.isfinite(self.alpha):
            dw = self.alpha * dt
            w = min(max(w, w_cur - dw), w_cur + dw)
        return w

    def _advance(self, x: float, y: float) -> None:
        """Move the target past every vertex the robot has reached."""
        n = len(self.path)
        while self.target < n - 1:
            k = self.target
            px, py = self.path[k]
            ax, ay = self.path[k - 1]
            ux, uy = px - ax, py - ay
            seg = math.hypot(ux, uy)
            along = ((px - x) * ux + (py - y) * uy) / seg if seg > 0 else 0.0
            if math.hypot(px - x, py - y) <= self.vertex_xy_tolerance or along <= 0.0:
                self.target += 1
                self.turning = True
            else:
                break

    def compute(self, pose, velocity=(0.0, 0.0), dt: float = 0.1, obstacle_distance: float = math.inf,
                dynamic=None):
        """One control step: ``(v, omega)`` (``(0, 0)`` without a path or at its end).

        ``obstacle_distance`` and ``dynamic`` are accepted for the tracker interface and unused: the
        robot moves only along the planned segments.
        """
        n = len(self.path)
        if n == 0:
            return 0.0, 0.0
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        v_cur, w_cur = float(velocity[0]), float(velocity[1])
        self.update_progress(x, y)
        if n == 1:
            self.carrot = (float(self.path[0, 0]), float(self.path[0, 1]))
            return 0.0, 0.0
        self._advance(x, y)
        k = self.target
        px, py = float(self.path[k, 0]), float(self.path[k, 1])
        self.carrot = (px, py)
        ax, ay = float(self.path[k - 1, 0]), float(self.path[k - 1, 1])
        ux, uy = px - ax, py - ay
        seg = math.hypot(ux, uy)
        ux, uy = (ux / seg, uy / seg) if seg > 0 else (math.cos(th), math.sin(th))
        along = (px - x) * ux + (py - y) * uy  # along-segment distance left to the vertex
        dist = math.hypot(px - x, py - y)
        if k == n - 1 and (dist <= self.vertex_xy_tolerance or along <= 0.0):
            return 0.0, 0.0  # end of the path
        err = wrap_angle(math.atan2(py - y, px - x) - th)
        if self._fresh:
            self._fresh = False
            aligned = abs(err) <= self.angular_dist_threshold
            if self.drive_on and k == 1 and v_cur > self.stop_speed and aligned and self._drive_on_ok(
                    pose, velocity, dt):
                self.turning = False  # drive on along the new first segment
                self._start = None
        if not self.turning and abs(err) > self.angular_dist_threshold and dist > self.vertex_xy_tolerance:
            self.turning = True  # displaced: stop and turn again
        if self.turning:
            if abs(v_cur) > self.stop_speed and not (self._start is not None and v_cur < 0):
                return 0.0, 0.0  # brake on the spot before turning
            back = self._back_onto_start(x, y, th, dt)
            if back < 0:
                return back, 0.0
            if abs(err) > self.vertex_yaw_tolerance or abs(w_cur) > self.alpha * dt + 1e-9:
                return 0.0, self._turn_rate(err, w_cur, dt)
            self.turning = False
        return self._drive(x, y, th, (ax, ay), (ux, uy), along, dt)

    def _drive(self, x: float, y: float, th: float, a, u, along: float, dt: float) -> tuple[float, float]:
        """Drive straight along the segment from ``a`` (unit direction ``u``), braking to stop at
        its vertex ``along`` metres on; the heading corrected by pure pursuit of the point ``L``
        ahead of the robot's projection on the segment's line."""
        p = self.p
        v = min(p.desired_linear_vel, _brake_speed(along, self.max_linear_accel, dt))
        if dt > 0:
            v = min(v, max(along, 0.0) / dt)
        L = max(p.min_lookahead_dist, 1e-3)
        t = (x - a[0]) * u[0] + (y - a[1]) * u[1]
        gx, gy = a[0] + (t + L) * u[0], a[1] + (t + L) * u[1]
        c, s_ = math.cos(th), math.sin(th)
        xr = c * (gx - x) + s_ * (gy - y)
        yr = -s_ * (gx - x) + c * (gy - y)
        d2 = xr * xr + yr * yr
        w = v * 2.0 * yr / d2 if d2 > 1e-12 else 0.0
        w = max(-p.max_angular_vel, min(p.max_angular_vel, w))
        return v, w

    def drive_on_track(self, pose, velocity, dt: float) -> np.ndarray:
        """The positions (``M x 2``, one per control period) of a robot that drives on along the
        path's first segment from ``pose`` at ``velocity`` without stopping: the drive law of
        :meth:`compute`, its command rate-limited by the acceleration limits and held for ``dt``
        along the chord of the step's arc (the env's robot model), until the robot's projection
        passes the first vertex or ``drive_on_horizon`` seconds."""
        (ax, ay), (px, py) = self.path[0], self.path[1]
        seg = math.hypot(px - ax, py - ay)
        if seg <= 0.0 or dt <= 0.0:
            return np.zeros((0, 2))
        u = ((px - ax) / seg, (py - ay) / seg)
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        v, w = float(velocity[0]), float(velocity[1])
        dv, dw = self.max_linear_accel * dt, self.alpha * dt
        out = []
        for _ in range(int(math.ceil(self.drive_on_horizon / dt))):
            along = (px - x) * u[0] + (py - y) * u[1]
            if along <= 0.0:
                break
            vc, wc = self._drive(x, y, th, (ax, ay), u, along, dt)
            v = min(max(vc, v - dv), v + dv)
            w = min(max(wc, w - dw), w + dw)
            mid = th + 0.5 * w * dt
            x, y, th = x + v * dt * math.cos(mid), y + v * dt * math.sin(mid), th + w * dt
            out.append((x, y))
        return np.asarray(out, dtype=np.float64).reshape(-1, 2)

    def _drive_on_ok(self, pose, velocity, dt: float) -> bool:
        """Whether driving on keeps the first segment's line within ``vertex_xy_tolerance`` and
        the static clearance (``arc_clearance``, or the robot's own clearance if less)."""
        track = self.drive_on_track(pose, velocity, dt)
        (ax, ay), (px, py) = self.path[0], self.path[1]
        seg = math.hypot(px - ax, py - ay)
        if len(track) == 0:
            return False
        off = np.abs((track[:, 0] - ax) * (py - ay) - (track[:, 1] - ay) * (px - ax)) / seg
        if float(off.max()) > self.vertex_xy_tolerance:
            return False
        if self._clear is None or self.p.arc_clearance <= 0:
            return True
        need = min(self.p.arc_clearance, self.clearance_at(pose[0], pose[1]))
        return all(self.clearance_at(qx, qy) >= need - 1e-9 for qx, qy in track)

    def _back_onto_start(self, x: float, y: float, th: float, dt: float) -> float:
        """The reverse speed (< 0) that takes a robot which braked past the new path's start back
        onto it, straight along its heading; 0 once it is there (or the start is not behind it)."""
        if self._start is None:
            return 0.0
        dx, dy = float(self._start[0]) - x, float(self._start[1]) - y
        d = math.hypot(dx, dy)
        behind = -(dx * math.cos(th) + dy * math.sin(th))  # > 0: the start lies behind the robot
        if (d <= self.vertex_xy_tolerance or behind < 0.9 * d
                or _segment_distance(x, y, self._start, self.path[1]) <= self.vertex_xy_tolerance):
            self._start = None  # there, not behind, or it overshot along the first segment itself
            return 0.0
        v = min(self.p.desired_linear_vel, _brake_speed(behind, self.max_linear_accel, dt))
        if dt > 0:
            v = min(v, behind / dt)
        return -v

    def rotate_towards(self, pose, velocity=(0.0, 0.0), dt: float = 0.1, min_angle: float = 0.2) -> float:
        """Angular velocity turning in place towards the target vertex (0 within ``min_angle``)."""
        if self.carrot is None:
            return 0.0
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        err = wrap_angle(math.atan2(self.carrot[1] - y, self.carrot[0] - x) - th)
        if abs(err) < min_angle:
            return 0.0
        return self._turn_rate(err, float(velocity[1]), dt)
