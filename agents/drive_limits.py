"""Driving a checked arc under the robot's acceleration limits (the planner agents' last command stage).

The trackers check an arc ``(v_arc, w_arc)`` for clearance; the robot reaches a new speed only at
``a_max`` and a new turn rate only at ``alpha_max`` (the env's limits), so a command the robot cannot
reach at once would be driven on another arc. :func:`keep_curvature` turns the command into one the
robot drives on the checked arc.
"""

from __future__ import annotations

__all__ = ["keep_curvature"]


def keep_curvature(v: float, w: float, v_arc: float, w_arc: float, vel, a_max: float, alpha_max: float,
                   w_max: float, dt: float) -> tuple[float, float]:
    """Keep the robot on the tracker's (checked) arc while its speed is acceleration-limited.

    The robot can change its speed by at most ``a_max * dt`` per step; a forward command
    ``(v, w)`` on the arc of curvature ``w_arc / v_arc`` that asks for more (starting off,
    braking for the collision monitor) would otherwise be driven on another arc (a tighter one
    speeding up, the straight tangent braking). The angular velocity is set to the curvature
    times the speed the robot will actually have; where the angular acceleration limit binds
    instead (still turning after a turn in place), the speed is the one whose arc the reachable
    angular velocity follows (or the robot does not speed up). A stop or a turn in place commanded while
    the robot moves faster than it can stop in one step brakes along the arc being driven instead.
    """
    dv = a_max * dt
    v_cur = float(vel[0])
    if v < 0:
        return v, w  # back-off
    if v_arc <= 1e-9 or v <= 1e-9:
        # A stop or a turn in place while still moving: brake along the arc being driven
        # (w / v of the odometry), turning in place once stopped.
        if v_cur > dv + 1e-9:
            return v, max(-w_max, min(w_max, float(vel[1]) / v_cur * (v_cur - dv)))
        return v, w
    kappa = w_arc / v_arc
    v_exec = min(max(v, v_cur - dv), v_cur + dv)
    w_t = kappa * v_exec
    dw = alpha_max * dt
    w_cur = float(vel[1])
    w_exec = min(max(w_t, w_cur - dw), w_cur + dw)
    if abs(w_exec - w_t) > 1e-9:
        # The angular limit binds (e.g. still turning after a turn in place): drive at the speed
        # whose arc the reachable angular velocity follows, or do not speed up.
        v_match = w_exec / kappa if abs(kappa) > 1e-9 else -1.0
        if max(0.0, v_cur - dv) <= v_match <= min(v, v_cur + dv):
            return v_match, w_exec
        return min(v, max(0.0, v_cur - dv)), w_t
    if v_exec <= 0 or abs(v_exec - v) < 1e-9:
        return v, w
    return v, max(-w_max, min(w_max, w_t))
