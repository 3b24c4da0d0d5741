"""Regulated pure pursuit (RPP) with rotate-to-heading for a differential-drive robot.

A re-implementation of the path tracker of Nav2's ``nav2_regulated_pure_pursuit_controller``
(Macenski, Singh, Martin, Gines: "Regulated Pure Pursuit for Robot Path Tracking",
Autonomous Robots 2023), with Nav2's parameter names and defaults where they apply:

1. **Pruning** -- the robot is projected on the path; the projection only moves forward
   (``max_robot_pose_search_dist`` bounds the search window), so the controller never
   jumps back to an earlier part of a path that loops back on itself.
2. **Look-ahead point ("carrot")** -- the first point of the remaining path whose Euclidean
   distance from the robot is ``L``, found by a circle--segment intersection (Nav2's
   ``getLookAheadPoint``); the last path point when the whole rest is within ``L``.
   ``L = lookahead_dist``, or ``clamp(|v| * lookahead_time, min_lookahead_dist,
   max_lookahead_dist)`` with ``use_velocity_scaled_lookahead_dist``.
   *Extension (not in Nav2):* with a static-map clearance field (interpolated bilinearly
   between cell centres, minus the interpolation's error bound) the carrot is pulled in (``L``
   shrunk by factors of 0.8 down to ``min_clearance_lookahead_dist``) until the robot can reach
   it keeping ``need = min(arc_clearance, the clearance it has now, the path's own clearance up
   to the carrot)`` metres from static obstacles (and, given a dynamic layer, without entering
   it): by the pure-pursuit arc from the robot to the carrot (tangent to the heading) when the
   carrot is within ``rotate_to_heading_min_angle``, else by turning in place and driving the
   straight chord (what rotate-to-heading will do). A carrot whose arc fails but whose chord
   keeps the clearance makes the robot turn in place towards it first; if none qualifies the
   robot turns in place toward the nearest carrot (a round robot turns safely). This keeps the
   robot from cutting a corner into an obstacle, and from swinging into a wall when it sets off
   with a large heading error; the robot never has to get closer to a wall than the path does.
3. **Rotate to heading** -- with ``use_rotate_to_heading``, when the carrot's bearing exceeds
   ``rotate_to_heading_min_angle`` the robot turns in place at
   ``rotate_to_heading_angular_vel``, the change of angular velocity limited by
   ``max_angular_accel * control_duration`` (Nav2's ``rotateToHeading``).
4. **Pure pursuit** -- curvature ``kappa = 2 y / (x^2 + y^2)`` of the arc through the carrot
   (robot frame).
5. **Regulation** (Nav2's ``applyConstraints``):
   curvature heuristic ``v = desired_linear_vel * r / regulated_linear_scaling_min_radius``
   when the turning radius ``r = 1/|kappa|`` is below ``regulated_linear_scaling_min_radius``;
   cost heuristic ``v *= cost_scaling_gain * d / cost_scaling_dist`` when the obstacle
   distance ``d`` (robot surface) is below ``cost_scaling_dist``
   (``use_cost_regulated_linear_velocity_scaling``; off by default here, see below); the
   smaller of the two, floored at ``regulated_linear_scaling_min_speed``; then the approach
   heuristic ``v *= remaining / approach_velocity_scaling_dist`` within
   ``approach_velocity_scaling_dist`` of the path's end, floored at
   ``min_approach_linear_velocity``.
6. ``omega = v * kappa``; when ``|omega|`` exceeds ``max_angular_vel`` both are scaled down
   together, so the robot stays on the same arc (the robot's limits are ``v <= 0.5 m/s``,
   ``|omega| <= 1 rad/s``).

Differences from Nav2's defaults: ``desired_linear_vel`` 0.5 (the robot's maximum),
``max_angular_vel`` 1.0, ``use_cost_regulated_linear_velocity_scaling`` False (the lab's
corridors are narrow; the planner already keeps a safety margin). Reversing is not used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from ..planners.geometry import wrap_angle
from .params import Flag, Number

__all__ = ["RPP_RULES", "RPPParams", "RegulatedPurePursuit", "chord_clearance", "field_at", "point_at"]

_NO_STAMP = np.zeros((1, 1))


@dataclass
class RPPParams:
    """Parameters of :class:`RegulatedPurePursuit` (names as in Nav2's RPP controller)."""

    desired_linear_vel: float = 0.5
    lookahead_dist: float = 0.6
    min_lookahead_dist: float = 0.3
    max_lookahead_dist: float = 0.9
    lookahead_time: float = 1.5
    use_velocity_scaled_lookahead_dist: bool = False
    use_rotate_to_heading: bool = True
    rotate_to_heading_min_angle: float = 0.785
    rotate_to_heading_angular_vel: float = 1.0
    max_angular_accel: float = 3.2
    max_angular_vel: float = 1.0
    use_regulated_linear_velocity_scaling: bool = True
    regulated_linear_scaling_min_radius: float = 0.9
    regulated_linear_scaling_min_speed: float = 0.25
    use_cost_regulated_linear_velocity_scaling: bool = False
    cost_scaling_dist: float = 0.6
    cost_scaling_gain: float = 1.0
    approach_velocity_scaling_dist: float = 0.6
    min_approach_linear_velocity: float = 0.05
    max_robot_pose_search_dist: float = 2.0
    # Extension: keep the arc robot -> carrot this far (m) from static obstacles.
    arc_clearance: float = 0.23
    min_clearance_lookahead_dist: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            RPP_RULES[f.name].check(f"RPP parameter {f.name}", getattr(self, f.name))
            if not isinstance(getattr(self, f.name), (bool, np.bool_)):
                setattr(self, f.name, float(getattr(self, f.name)))
        if not self.min_lookahead_dist <= self.max_lookahead_dist:
            raise ValueError(
                f"min_lookahead_dist {self.min_lookahead_dist} exceeds max_lookahead_dist "
                f"{self.max_lookahead_dist}"
            )

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]


# The rule of each RPPParams field (checked at construction): flags are bools, every number is
# finite and >= 0; speeds, the look-ahead and the scaling radius > 0 (they divide or bound the
# motion), min_clearance_lookahead_dist > 0 (the carrot shrinks towards it by factors of 0.8), the
# rotate-to-heading angle in [0, pi].
RPP_RULES = {
    f.name: Flag() if f.type in (bool, "bool") else Number(minimum=0) for f in fields(RPPParams)
}
RPP_RULES.update(
    desired_linear_vel=Number(minimum=0, strict=True),
    max_angular_vel=Number(minimum=0, strict=True),
    lookahead_dist=Number(minimum=0, strict=True),
    regulated_linear_scaling_min_radius=Number(minimum=0, strict=True),
    min_clearance_lookahead_dist=Number(minimum=0, strict=True),
    rotate_to_heading_min_angle=Number(minimum=0, maximum=math.pi),
)


# ----------------------------------------------------------------- compiled geometry
@njit(cache=True)
def _project(path, cum, seg0, s_max, x, y):
    """Closest point of the polyline to (x, y), searching segments seg0.. while arc <= s_max.

    Returns (segment index, arc length of the projection, squared distance).
    """
    n = path.shape[0]
    best_seg = seg0
    best_s = cum[seg0]
    best_d2 = np.inf
    if n == 1:
        dx = path[0, 0] - x
        dy = path[0, 1] - y
        return 0, 0.0, dx * dx + dy * dy
    for i in range(seg0, n - 1):
        if cum[i] > s_max:
            break
        ax = path[i, 0]
        ay = path[i, 1]
        bx = path[i + 1, 0]
        by = path[i + 1, 1]
        ex = bx - ax
        ey = by - ay
        l2 = ex * ex + ey * ey
        t = 0.0
        if l2 > 0.0:
            t = ((x - ax) * ex + (y - ay) * ey) / l2
            if t < 0.0:
                t = 0.0
            elif t > 1.0:
                t = 1.0
        px = ax + t * ex
        py = ay + t * ey
        d2 = (px - x) * (px - x) + (py - y) * (py - y)
        if d2 < best_d2 - 1e-12:
            best_d2 = d2
            best_seg = i
            best_s = cum[i] + t * math.sqrt(l2)
    return best_seg, best_s, best_d2


@njit(cache=True)
def point_at(path, cum, s):
    """Point at arc length s (clamped to the path)."""
    n = path.shape[0]
    if s <= 0.0 or n == 1:
        return path[0, 0], path[0, 1]
    if s >= cum[n - 1]:
        return path[n - 1, 0], path[n - 1, 1]
    i = np.searchsorted(cum, s) - 1
    if i < 0:
        i = 0
    seg = cum[i + 1] - cum[i]
    t = 0.0 if seg <= 0.0 else (s - cum[i]) / seg
    return path[i, 0] + t * (path[i + 1, 0] - path[i, 0]), path[i, 1] + t * (path[i + 1, 1] - path[i, 1])


@njit(cache=True)
def _carrot(path, cum, seg0, s0, x, y, L):
    """First point after arc s0 at Euclidean distance L from (x, y) (circle-segment intersection).

    Returns (cx, cy, arc length of the carrot); the last point when all of the rest is closer.
    """
    n = path.shape[0]
    px, py = point_at(path, cum, s0)
    L2 = L * L
    if (px - x) * (px - x) + (py - y) * (py - y) >= L2:
        return px, py, s0
    for i in range(seg0 + 1, n):
        qx = path[i, 0]
        qy = path[i, 1]
        if (qx - x) * (qx - x) + (qy - y) * (qy - y) >= L2:
            # p inside the circle, q outside: one crossing on p -> q.
            dx = qx - px
            dy = qy - py
            fx = px - x
            fy = py - y
            a = dx * dx + dy * dy
            b = 2.0 * (fx * dx + fy * dy)
            c = fx * fx + fy * fy - L2
            disc = b * b - 4.0 * a * c
            if disc < 0.0:
                disc = 0.0
            t = 1.0 if a <= 0.0 else (-b + math.sqrt(disc)) / (2.0 * a)
            if t < 0.0:
                t = 0.0
            elif t > 1.0:
                t = 1.0
            seg_start = max(s0, cum[i - 1])
            seg_len = cum[i] - seg_start
            return px + t * dx, py + t * dy, seg_start + t * seg_len
        px = qx
        py = qy
    return path[n - 1, 0], path[n - 1, 1], cum[n - 1]


@njit(cache=True)
def field_at(clear, ox, oy, res, x, y):
    """The clearance field at the world point (x, y): bilinear interpolation between the four
    surrounding cell centres (0 outside the map; the smallest corner where one is infinite),
    minus the interpolation's error bound for a distance field: near a convex obstacle corner the
    distance is a cone, which linear interpolation over a cell diagonal ``h = sqrt(2) res``
    overestimates by up to ``h^2 / (8 d) = res^2 / (4 d)``."""
    h, w = clear.shape
    u = (x - ox) / res - 0.5
    v = (y - oy) / res - 0.5
    c0 = int(math.floor(u))
    r0 = int(math.floor(v))
    fu = u - c0
    fv = v - r0
    if x < ox or y < oy or x > ox + w * res or y > oy + h * res:
        return 0.0
    c0c = min(max(c0, 0), w - 1)
    c1c = min(max(c0 + 1, 0), w - 1)
    r0c = min(max(r0, 0), h - 1)
    r1c = min(max(r0 + 1, 0), h - 1)
    a = clear[r0c, c0c]
    b = clear[r0c, c1c]
    c = clear[r1c, c0c]
    d = clear[r1c, c1c]
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c) and math.isfinite(d)):
        return min(min(a, b), min(c, d))
    val = (1.0 - fv) * ((1.0 - fu) * a + fu * b) + fv * ((1.0 - fu) * c + fu * d)
    return val - res * res / (4.0 * max(val, res))


@njit(cache=True)
def chord_clearance(clear, ox, oy, res, x0, y0, x1, y1):
    """Minimum of the (interpolated) clearance field sampled every half cell along the chord."""
    length = math.hypot(x1 - x0, y1 - y0)
    n = int(length / (0.5 * res)) + 1
    best = np.inf
    for k in range(n + 1):
        t = k / n
        v = field_at(clear, ox, oy, res, x0 + t * (x1 - x0), y0 + t * (y1 - y0))
        if v < best:
            best = v
    return best


@njit(cache=True)
def _path_clearance(clear, path, cum, s0, s1, ox, oy, res):
    """Minimum of the clearance field along the path between arc lengths s0 and s1 (every half cell)."""
    if s1 < s0:
        s1 = s0
    n = int((s1 - s0) / (0.5 * res)) + 1
    best = np.inf
    for k in range(n + 1):
        px, py = point_at(path, cum, s0 + (s1 - s0) * k / n)
        v = field_at(clear, ox, oy, res, px, py)
        if v < best:
            best = v
    return best


@njit(cache=True)
def _arc_ok(clear, need, stamp, t_min, use_dyn, ox, oy, res, x, y, th, cx, cy):
    """Whether the pure-pursuit arc from pose (x, y, th) to the carrot (cx, cy) keeps `need` clearance
    (field `clear`, interpolated) and, with use_dyn, does not enter a cell stamped >= t_min after
    being outside.

    The arc is the circle tangent to the heading through the carrot: curvature
    kappa = 2 y_r / (x_r^2 + y_r^2), turning 2 * atan2(y_r, x_r) (robot frame); with the heading
    pointing at the carrot it is the straight chord. Sampled every half cell; outside the map
    counts as no clearance.
    """
    h, w = clear.shape
    c = math.cos(th)
    s = math.sin(th)
    dx = cx - x
    dy = cy - y
    xr = c * dx + s * dy
    yr = -s * dx + c * dy
    d2 = xr * xr + yr * yr
    if d2 <= 0.0:
        return True
    kappa = 2.0 * yr / d2
    if abs(kappa) < 1e-9:
        length = math.sqrt(d2)
    else:
        length = 2.0 * math.atan2(yr, xr) / kappa
    n = int(length / (0.5 * res)) + 1
    outside = False
    for k in range(n + 1):
        sk = length * k / n
        if abs(kappa) < 1e-9:
            lx = sk
            ly = 0.0
        else:
            lx = math.sin(kappa * sk) / kappa
            ly = (1.0 - math.cos(kappa * sk)) / kappa
        px = x + c * lx - s * ly
        py = y + s * lx + c * ly
        col = int(math.floor((px - ox) / res))
        row = int(math.floor((py - oy) / res))
        if not (0 <= row < h and 0 <= col < w):
            return False
        if field_at(clear, ox, oy, res, px, py) < need:
            return False
        if use_dyn:
            inside = stamp[row, col] >= t_min
            if inside and outside:
                return False
            if not inside:
                outside = True
    return True


class RegulatedPurePursuit:
    """Tracks a world-frame polyline; :meth:`compute` returns ``(v, omega)`` in SI units.

    Args:
        params: an :class:`RPPParams` (or ``None`` for the defaults).
        clearance: optional static clearance field ``[row, col]`` (a lower bound of the metres
            from each cell's centre to the nearest obstacle, e.g. the distance transform minus half
            a cell diagonal) with ``origin`` and ``resolution``, for the clearance check of step 2
            (interpolated between cell centres; see the module docstring).
    """

    def __init__(self, params: RPPParams | None = None, clearance=None, origin=(0.0, 0.0), resolution=1.0):
        self.p = params or RPPParams()
        self._clear = None if clearance is None else np.ascontiguousarray(clearance, dtype=np.float64)
        self._ox, self._oy = float(origin[0]), float(origin[1])
        self._res = float(resolution)
        self.path = np.zeros((0, 2))
        self._cum = np.zeros(0)
        self.seg = 0
        self.s = 0.0
        self.carrot = None

    # ------------------------------------------------------------------ path
    def set_path(self, points) -> None:
        """Set a new path (``N x 2`` world points; consecutive duplicates are dropped)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if len(pts) == 0:
            raise ValueError("set_path needs at least one point")
        if not np.isfinite(pts).all():
            raise ValueError("path points must be finite")
        keep = np.ones(len(pts), dtype=bool)
        keep[1:] = np.any(np.abs(np.diff(pts, axis=0)) > 1e-12, axis=1)
        pts = np.ascontiguousarray(pts[keep])
        self.path = pts
        self._cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        self.seg = 0
        self.s = 0.0
        self.carrot = None

    @property
    def length(self) -> float:
        return float(self._cum[-1]) if len(self._cum) else 0.0

    @property
    def cum(self) -> np.ndarray:
        return self._cum

    def remaining(self) -> float:
        """Arc length from the robot's projection to the end of the path."""
        return max(0.0, self.length - self.s)

    def update_progress(self, x: float, y: float) -> None:
        """Advance the robot's projection on the path (monotone)."""
        if len(self.path) == 0:
            return
        seg, s, _ = _project(self.path, self._cum, self.seg, self.s + self.p.max_robot_pose_search_dist, x, y)
        if s >= self.s:
            self.seg, self.s = int(seg), float(s)

    # ------------------------------------------------------------ control law
    def lookahead(self, v_current: float) -> float:
        p = self.p
        if p.use_velocity_scaled_lookahead_dist:
            return min(max(abs(v_current) * p.lookahead_time, p.min_lookahead_dist), p.max_lookahead_dist)
        return p.lookahead_dist

    def compute(self, pose, velocity=(0.0, 0.0), dt: float = 0.1, obstacle_distance: float = math.inf,
                dynamic=None):
        """One control step.

        Args:
            pose: ``(x, y, theta)`` of the robot (world).
            velocity: the current ``(v, omega)`` (for the velocity-scaled look-ahead and the
                angular acceleration limit of rotate-to-heading).
            dt: the control period (Nav2's ``control_duration``).
            obstacle_distance: robot-surface distance to the nearest obstacle, for the cost
                heuristic.
            dynamic: optional ``(stamp, t_min)`` of a dynamic layer (same grid as the clearance
                field): the arc check of step 2 also rejects an arc that enters a cell stamped
                ``>= t_min``.

        Returns:
            ``(v, omega)``; ``(0, 0)`` without a path.
        """
        if len(self.path) == 0:
            return 0.0, 0.0
        p = self.p
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        self.update_progress(x, y)
        L = self.lookahead(float(velocity[0]))
        cx, cy, cs = _carrot(self.path, self._cum, self.seg, self.s, x, y, L)
        arc_blocked = False
        rotate = False
        kx, ky = cx - x, cy - y
        kyr = -math.sin(th) * kx + math.cos(th) * ky
        kappa_nom = 2.0 * kyr / max(kx * kx + ky * ky, 1e-12)
        if self._clear is not None and p.arc_clearance > 0:
            cx, cy, cs, rotate, arc_blocked = self._clear_carrot(x, y, th, L, dynamic)
        self.carrot = (cx, cy)
        dx, dy = cx - x, cy - y
        c, s_ = math.cos(th), math.sin(th)
        xr = c * dx + s_ * dy
        yr = -s_ * dx + c * dy
        d2 = xr * xr + yr * yr
        if d2 < 1e-12:
            return 0.0, 0.0
        angle = math.atan2(yr, xr)
        w_cur = float(velocity[1])
        if arc_blocked or rotate or (p.use_rotate_to_heading and abs(angle) > p.rotate_to_heading_min_angle):
            return 0.0, self._rotate(angle, w_cur, dt)
        kappa = 2.0 * yr / d2
        v = self._regulated_speed(kappa_nom, obstacle_distance)
        w = v * kappa
        if abs(w) > p.max_angular_vel:
            v *= p.max_angular_vel / abs(w)
            w = math.copysign(p.max_angular_vel, w)
        return v, w

    def _regulated_speed(self, kappa_nom: float, obstacle_distance: float) -> float:
        """Nav2 RPP's linear-velocity regulation: the desired speed scaled down on tight
        curvature (``regulated_linear_scaling_min_radius``), near obstacles (cost scaling,
        floored at ``regulated_linear_scaling_min_speed``) and on the approach to the goal."""
        p = self.p
        v = p.desired_linear_vel
        v_curv = v
        v_cost = v
        if p.use_regulated_linear_velocity_scaling and abs(kappa_nom) > 1e-9:
            radius = 1.0 / abs(kappa_nom)
            if radius < p.regulated_linear_scaling_min_radius:
                v_curv = v * radius / p.regulated_linear_scaling_min_radius
        if p.use_cost_regulated_linear_velocity_scaling and obstacle_distance < p.cost_scaling_dist:
            v_cost = v * p.cost_scaling_gain * max(obstacle_distance, 0.0) / p.cost_scaling_dist
        if p.use_regulated_linear_velocity_scaling or p.use_cost_regulated_linear_velocity_scaling:
            v = max(min(v_curv, v_cost), p.regulated_linear_scaling_min_speed)
        rem = self.remaining()
        if p.approach_velocity_scaling_dist > 0 and rem < p.approach_velocity_scaling_dist:
            v_app = max(v * rem / p.approach_velocity_scaling_dist, p.min_approach_linear_velocity)
            v = min(v, v_app)
        return min(v, p.desired_linear_vel)

    def clearance_at(self, x: float, y: float) -> float:
        """The static clearance field at a world point (``inf`` without a field)."""
        if self._clear is None:
            return math.inf
        return float(field_at(self._clear, self._ox, self._oy, self._res, float(x), float(y)))

    def _clear_carrot(self, x: float, y: float, th: float, L: float, dynamic):
        """Step 2's clearance check: ``(cx, cy, cs, rotate, blocked)``.

        From the look-ahead ``L`` down (factors of 0.8, to ``min_clearance_lookahead_dist``) the first
        carrot the robot can reach keeping ``need = min(arc_clearance, clearance here, the path's
        own clearance up to the carrot)``: by the pure-pursuit arc when the carrot is within
        ``rotate_to_heading_min_angle`` (drive), else by turning in place and driving the straight
        chord (``rotate``). A carrot whose arc fails but whose chord keeps the clearance is kept as
        a fallback (turn towards it first). ``blocked``: no carrot qualifies (turn towards the
        nearest one, as before).
        """
        p = self.p
        clear, ox, oy, res = self._clear, self._ox, self._oy, self._res
        if dynamic is None:
            stamp, t_min, use_dyn = _NO_STAMP, 0.0, False
        else:
            stamp, t_min, use_dyn = dynamic[0], float(dynamic[1]), True
        here = field_at(clear, ox, oy, res, x, y)
        base = min(p.arc_clearance, here)  # never demand more clearance than the robot has now
        fallback = None
        c, s_ = math.cos(th), math.sin(th)
        while True:
            cx, cy, cs = _carrot(self.path, self._cum, self.seg, self.s, x, y, L)
            # ... nor more than the path itself has up to the carrot (e.g. a snapped start)
            need = min(base, _path_clearance(clear, self.path, self._cum, self.s, cs, ox, oy, res))
            dx, dy = cx - x, cy - y
            angle = math.atan2(-s_ * dx + c * dy, c * dx + s_ * dy)
            turn_first = p.use_rotate_to_heading and abs(angle) > p.rotate_to_heading_min_angle
            if not turn_first and _arc_ok(clear, need, stamp, t_min, use_dyn, ox, oy, res, x, y, th, cx, cy):
                return cx, cy, cs, False, False
            if fallback is None or turn_first:
                chord_th = math.atan2(dy, dx)
                if _arc_ok(clear, need, stamp, t_min, use_dyn, ox, oy, res, x, y, chord_th, cx, cy):
                    if turn_first:
                        return cx, cy, cs, True, False
                    fallback = (cx, cy, cs)
            if L <= p.min_clearance_lookahead_dist:
                break
            L = max(0.8 * L, p.min_clearance_lookahead_dist)
        if fallback is not None:
            return fallback[0], fallback[1], fallback[2], True, False
        return cx, cy, cs, False, True

    def _rotate(self, angle: float, w_cur: float, dt: float) -> float:
        p = self.p
        w = math.copysign(min(p.rotate_to_heading_angular_vel, p.max_angular_vel), angle)
        if p.max_angular_accel > 0 and dt > 0:
            dw = p.max_angular_accel * dt
            w = min(max(w, w_cur - dw), w_cur + dw)
        return w

    def rotate_towards(self, pose, velocity=(0.0, 0.0), dt: float = 0.1, min_angle: float = 0.2) -> float:
        """Angular velocity turning the robot in place towards the current carrot (0 when within
        ``min_angle``); used by the agent while it waits."""
        if self.carrot is None:
            return 0.0
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        angle = wrap_angle(math.atan2(self.carrot[1] - y, self.carrot[0] - x) - th)
        if abs(angle) < min_angle:
            return 0.0
        return self._rotate(angle, float(velocity[1]), dt)
