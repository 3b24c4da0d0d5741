"""Collision monitor of the planner agents: slow, stop or back off for people close ahead.

Nav2 keeps its ``collision_monitor`` apart from the controllers: a node between the controller's
command and the base that only scales or replaces the command. :class:`CollisionMonitor` is that
filter for :class:`~astarlab.agents.planner_agent.PlannerAgent`, with the agent's parameter names
and defaults (:data:`DEFAULTS`). Given the tracker's command ``(v, w)``, the robot's pose, the lidar
ranges (robot frame) and the unexplained hits of the costmap (world frame):

* *approach* (Nav2 collision_monitor's "approach" model) -- the commanded arc is simulated for
  ``time_before_collision`` (1.2 s); if the robot would come within ``collision_margin`` of an
  unexplained hit sooner, the command is scaled (same arc) so that the collision is
  ``time_before_collision`` away;
* *stop* -- if driving ``stop_dist`` straight on would bring the robot within
  ``collision_margin`` of an unexplained hit, forward motion stops;
* *back off* -- if a person is within ``backoff_trigger_dist`` in the front half, nothing is within
  ``backoff_clear_dist`` behind (in a corridor ``lateral_margin`` wider than the robot) and backing
  off keeps the static clearance (see :meth:`CollisionMonitor.keep_clearance`), the robot backs off
  at ``backoff_speed`` (a command that already reverses at least that fast is kept as it is); once
  backing off it goes on until the person is ``backoff_trigger_dist + backoff_hysteresis`` away (else
  a tracker whose arc grazes a standing person drives in again at once: a limit cycle 5 cm from it);
* *hard stop* -- if driving ``hard_stop_dist`` on would touch any hit (mapped or not), forward
  motion stops.
"""

from __future__ import annotations

import math

import numpy as np

from ..planners.checks import check_number
from .controller import field_at
from .params import Number, check_params

__all__ = ["DEFAULTS", "RULES", "CollisionMonitor", "time_to_collision"]

DEFAULTS = {
    "time_before_collision": 1.2,
    "collision_margin": 0.02,
    "stop_dist": 0.05,
    "lateral_margin": 0.05,
    "hard_stop_dist": 0.02,
    "backoff_trigger_dist": 0.05,
    "backoff_clear_dist": 0.3,
    "backoff_speed": 0.1,
    "backoff_hysteresis": 0.1,
}
# Every parameter is a finite number >= 0 (times in seconds, distances in metres, a speed in m/s;
# 0 switches a rule off).
RULES = {key: Number(minimum=0) for key in DEFAULTS}


class CollisionMonitor:
    """Filter of ``(v, w)`` commands (see the module docstring); one per episode of an agent."""

    def __init__(self, robot_radius: float, dt: float, lidar_angles, lidar_range: float, **params):
        unknown = set(params) - set(DEFAULTS)
        if unknown:
            raise ValueError(f"unknown collision monitor parameters {sorted(unknown)}")
        p = {**DEFAULTS, **params}
        check_params(p, RULES)
        robot_radius = check_number("robot_radius", robot_radius, minimum=0)
        dt = check_number("dt", dt, minimum=0, strict=True)
        lidar_range = check_number("lidar_range", lidar_range, minimum=0, strict=True)
        self.time_before_collision = p["time_before_collision"]
        self.collision_margin = p["collision_margin"]
        self.stop_dist = p["stop_dist"]
        self.lateral_margin = p["lateral_margin"]
        self.hard_stop_dist = p["hard_stop_dist"]
        self.backoff_trigger_dist = p["backoff_trigger_dist"]
        self.backoff_clear_dist = p["backoff_clear_dist"]
        self.backoff_speed = p["backoff_speed"]
        self.backoff_hysteresis = p["backoff_hysteresis"]
        self._backing = False
        self.robot_radius = robot_radius
        self.dt = dt
        self.lidar_range = lidar_range
        self._cos = np.cos(lidar_angles)
        self._sin = np.sin(lidar_angles)
        self._clearance = None
        self._need = 0.0

    def keep_clearance(self, clearance, origin, resolution: float, need: float) -> None:
        """Back off only if it keeps ``need`` metres on the static clearance field (or the robot's
        present clearance, if less); ``need <= 0`` (the default) allows any back-off."""
        self._clearance = clearance
        self._origin = origin
        self._res = resolution
        self._need = need

    def filter(self, pose, ranges, points, v: float, w: float) -> tuple[float, float]:
        """The command after the monitor: ``points`` are the unexplained hits (world frame)."""
        rr = self.robot_radius
        th = pose[2]
        was_backing, self._backing = self._backing, False
        if len(points):
            dx = points[:, 0] - pose[0]
            dy = points[:, 1] - pose[1]
            c, s = math.cos(th), math.sin(th)
            xr = c * dx + s * dy
            yr = -s * dx + c * dy
            gap = np.hypot(xr, yr) - rr
            front = xr > 0
            if v > 0:
                v, w = self._approach(xr, yr, v, w)
                # moving stop_dist forward would bring a person within collision_margin: stop
                if (np.hypot(xr - self.stop_dist, yr) < rr + self.collision_margin).any():
                    v = 0.0
            trigger = self.backoff_trigger_dist + (self.backoff_hysteresis if was_backing else 0.0)
            near = front & (gap < trigger)
            # (a command already backing away at least as fast, e.g. an evasion dodge, is kept)
            if (near.any() and self.backoff_speed > 0 and v > -self.backoff_speed and self.rear_clear(ranges)
                    and self.backoff_keeps_clearance(pose)):
                v, w = -self.backoff_speed, 0.0
                self._backing = True
        # Anything (mapped or not) that moving hard_stop_dist forward would touch: no forward motion.
        if v > 0 and self.hard_stop_dist > 0 and self._hard_stop(ranges):
            v = 0.0
        return v, w

    def _approach(self, xr, yr, v: float, w: float) -> tuple[float, float]:
        """Nav2 collision_monitor "approach": time until the footprint, moving on the commanded arc,
        comes within collision_margin of a hit; scale the command so that this time is at least
        time_before_collision."""
        t_hit = time_to_collision(xr, yr, v, w, self.robot_radius + self.collision_margin,
                                  self.time_before_collision, self.dt)
        if t_hit < self.time_before_collision:
            scale = t_hit / self.time_before_collision
            v, w = v * scale, w * scale
        return v, w

    def _hard_stop(self, ranges) -> bool:
        rr = self.robot_radius
        near = ranges < rr + self.hard_stop_dist + 1e-6
        if near.any():
            xr = ranges[near] * self._cos[near]
            yr = ranges[near] * self._sin[near]
            if (np.hypot(xr - self.hard_stop_dist, yr) < rr).any():
                return True
        return False

    def rear_clear(self, ranges) -> bool:
        """Whether no lidar hit lies within ``backoff_clear_dist`` behind the robot (in a corridor
        ``lateral_margin`` wider than the robot on each side)."""
        rr = self.robot_radius
        hit = ranges < self.lidar_range * (1 - 1e-6)
        xr = ranges * self._cos
        yr = ranges * self._sin
        behind = hit & (xr < 0) & (np.abs(yr) < rr + self.lateral_margin)
        return not bool(((-xr[behind]) - rr < self.backoff_clear_dist).any())

    def backoff_keeps_clearance(self, pose) -> bool:
        """Whether backing off (two control periods at ``backoff_speed``) keeps the static clearance
        set by :meth:`keep_clearance` (or the robot's present clearance if that is less)."""
        need = self._need
        if need <= 0:
            return True
        ox, oy = self._origin
        here = field_at(self._clearance, ox, oy, self._res, pose[0], pose[1])
        back = 2.0 * self.backoff_speed * self.dt
        bx = pose[0] - back * math.cos(pose[2])
        by = pose[1] - back * math.sin(pose[2])
        return field_at(self._clearance, ox, oy, self._res, bx, by) >= min(need, here)


def time_to_collision(xr, yr, v: float, w: float, radius: float, horizon: float, dt: float) -> float:
    """First time (s, on a ``dt`` grid up to ``horizon``) at which the robot centre, moving on the arc
    ``(v, w)`` from the origin of its frame, comes within ``radius`` of one of the points; ``inf`` if none."""
    k = np.arange(1, int(math.ceil(horizon / dt)) + 1) * dt
    if abs(w) > 1e-6:
        ax = v / w * np.sin(w * k)
        ay = v / w * (1.0 - np.cos(w * k))
    else:
        ax = v * k
        ay = np.zeros_like(k)
    d2 = (ax[:, None] - xr[None, :]) ** 2 + (ay[:, None] - yr[None, :]) ** 2
    hit = (d2 < radius * radius).any(axis=1)
    if not hit.any():
        return math.inf
    return float(k[int(np.argmax(hit))] - dt)
