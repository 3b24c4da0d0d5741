"""``apf``: Khatib's artificial potential field on the lidar scan, for a differential-drive robot.

O. Khatib, "Real-time obstacle avoidance for manipulators and mobile robots", IJRR 5(1), 1986.
The robot descends the potential ``U = U_att + U_rep``; the commanded motion follows the force
``F = -grad U`` (robot frame; the agent needs neither the map nor the pose: it uses the goal
observation ``[distance, bearing]`` and the scan):

* **Attraction** (quadratic near, conic far; Choset et al., *Principles of Robot Motion* 4.1):
  ``F_att = k_att * d_g * u_g`` for ``d_g <= d_star``, ``k_att * d_star * u_g`` beyond, where
  ``u_g`` is the unit vector to the goal and ``d_g`` its distance.
* **Repulsion** (Khatib's FIRAS law): the scan is split into ``sectors`` equal angular
  sectors; the nearest hit of each sector at clearance ``rho`` (range minus robot radius)
  below the influence distance ``rho_0`` pushes with
  ``F_rep = eta * (1/rho - 1/rho_0) / rho**2`` directed from the hit to the robot. Taking one
  point per sector (rather than every beam) makes the law independent of the beam count and
  treats a wall like a few point obstacles, as the point-obstacle form of the law assumes.
* **Goals near obstacles** (the "GNRON" problem of Ge & Cui, "New potential functions for
  mobile robot path planning", IEEE T-RA 16(5), 2000): a goal close to furniture is not the
  minimum of the plain field. As in Ge & Cui's modified potential, the repulsion is scaled
  by ``min(1, d_g / goal_repulsion_radius) ** goal_repulsion_power`` (1 m, 2), so it fades
  within a metre of the goal; ``goal_repulsion_power=0`` gives Khatib's plain law.
* **To (v, omega)** -- heading error ``e`` = bearing of ``F``;
  ``omega = clip(k_omega * e, +-w_max)``;
  ``v = v_max * max(cos e, 0) * min(1, |F| / (k_att * d_star))``, so the robot turns in place
  when the force points behind it and slows where attraction and repulsion balance. The
  speed is also capped so that the robot can stop (at ``brake_decel``) before touching what
  lies straight ahead -- a braking rule any real potential-field robot has; without it a
  field that balances at the last moment drives the robot into corners.

Gains. PythonRobotics' ``potential_field_planning`` uses ``KP = 5`` (attractive potential
``0.5 * KP * d``) and ``ETA = 100`` (repulsive potential ``0.5 * ETA * (1/d - 1/d0)**2``) on a
grid with a 0.5 m cell, nearest obstacle only. Here ``k_att = 5`` (force per metre) with
``d_star = 1 m`` gives a full-speed attraction of 5; ``eta = 0.15`` (force * m^3) with
``rho_0 = 0.8 m`` makes a wall at 0.2 m clearance straight ahead push with about 12, so the
robot stops short of it, and a pair of corridor walls 0.3 m away nearly cancel -- values tuned
in an open room and the crossing scenarios (see ``tests/test_agents.py``).

Local minima (where ``F`` vanishes or the robot oscillates) are escaped by **wall following**:
when the goal distance has not improved by ``progress_eps`` for ``stuck_time`` seconds, the
robot follows the nearest obstacle for ``escape_time`` seconds -- heading along the
obstacle's tangent on the side that points more toward the goal (the side alternates on each
further escape), steering to keep ``follow_dist`` of clearance -- then resumes descending the
field. With no obstacle within ``2 * rho_0`` the escape is a random walk (a new random heading
every ``random_walk_period`` s, from the agent's seeded generator). ``escape="random_walk"``
always random-walks. The escape ends early when the goal distance beats the best so far.

The generator is reseeded from ``seed`` at every reset, so an episode depends only on the env's
seed and the agent's.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from ..planners.geometry import wrap_angle
from .base import Agent
from .params import Choice, Number, Seed

__all__ = ["APFAgent"]


class APFAgent(Agent):
    """Artificial potential field with a wall-following / random-walk escape (module docstring)."""

    name = "apf"
    PARAMS: ClassVar[dict[str, Any]] = {
        "k_att": 5.0,
        "d_star": 1.0,
        "eta": 0.15,
        "rho_0": 0.8,
        "sectors": 36,
        "goal_repulsion_radius": 1.0,
        "goal_repulsion_power": 2.0,
        "k_omega": 1.5,
        "max_linear_vel": 0.5,
        "max_angular_vel": 1.0,
        "min_clearance": 0.02,
        "brake_decel": 0.5,
        "stuck_time": 4.0,
        "progress_eps": 0.2,
        "escape": "wall_follow",
        "escape_time": 6.0,
        "follow_dist": 0.45,
        "k_follow": 2.0,
        "random_walk_period": 1.5,
        "seed": None,
    }
    # Every parameter is a number >= 0 but these (checked when the agent is built).
    RULES: ClassVar[dict[str, Any]] = {
        **{key: Number(minimum=0) for key in PARAMS},
        "k_att": Number(minimum=0, strict=True),  # the speed scales with |F| / (k_att * d_star)
        "d_star": Number(minimum=0, strict=True),
        "rho_0": Number(minimum=0, strict=True),
        "sectors": Number(minimum=1, integer=True),
        "escape": Choice(("wall_follow", "random_walk"), "escapes"),
        "seed": Seed,
    }

    def __init__(self, env, **params):
        super().__init__(env, **params)
        self.mode = "descend"

    def _reset(self, obs, info) -> None:
        p = self.params
        self.rng = np.random.default_rng(p["seed"])
        n = len(self.lidar_angles)
        k = max(1, min(int(p["sectors"]), n))
        self._sector_len = -(-n // k)
        self.mode = "descend"
        self._cos = np.cos(self.lidar_angles)
        self._sin = np.sin(self.lidar_angles)
        self._best = float(obs["goal"][0])
        self._t_progress = float(info.get("time", 0.0))
        self._escape_until = -math.inf
        self._escape_best = math.inf
        self._side = 1.0
        self._escapes = 0
        self._rw_heading = 0.0
        self._rw_next = -math.inf
        self.escapes = 0
        self.force = np.zeros(2)

    # ----------------------------------------------------------------- forces
    def _sector_points(self, ranges):
        """Nearest hit of each sector: ``(clearance, robot-frame angle)`` arrays, sectors with a hit."""
        n = len(ranges)
        m = self._sector_len
        k = -(-n // m)
        r = np.full(k * m, np.inf)
        r[:n] = np.where(ranges < self.lidar_range * (1.0 - 1e-6), ranges, np.inf)
        r = r.reshape(k, m)
        j = np.argmin(r, axis=1)
        best = r[np.arange(k), j]
        ok = np.isfinite(best)
        beam = (np.arange(k) * m + j)[ok]
        return best[ok] - self.robot_radius, self.lidar_angles[beam]

    def attractive(self, d_goal: float, bearing: float) -> np.ndarray:
        p = self.params
        mag = p["k_att"] * min(d_goal, p["d_star"])
        return mag * np.array([math.cos(bearing), math.sin(bearing)])

    def repulsive(self, ranges, d_goal: float = math.inf) -> np.ndarray:
        p = self.params
        clear, ang = self._sector_points(ranges)
        rho0 = p["rho_0"]
        near = clear < rho0
        if not near.any():
            return np.zeros(2)
        rho = np.maximum(clear[near], p["min_clearance"])
        mag = p["eta"] * (1.0 / rho - 1.0 / rho0) / rho**2
        a = ang[near]
        if p["goal_repulsion_power"] > 0 and p["goal_repulsion_radius"] > 0:
            mag = mag * min(1.0, d_goal / p["goal_repulsion_radius"]) ** p["goal_repulsion_power"]
        return -np.array([np.sum(mag * np.cos(a)), np.sum(mag * np.sin(a))])

    # -------------------------------------------------------------------- act
    def _act(self, obs, info) -> np.ndarray:
        p = self.params
        t = float(info.get("time", self._steps * self.dt))
        d_goal = float(obs["goal"][0])
        bearing = float(obs["goal"][1])
        if d_goal <= self.goal_tolerance:
            return np.zeros(2, dtype=np.float32)
        ranges = np.asarray(obs["lidar"], dtype=np.float64) * self.lidar_range
        self._theta = float(info["pose"][2]) if "pose" in info else None

        if d_goal < self._best - p["progress_eps"]:
            self._best = d_goal
            self._t_progress = t
        if self.mode == "escape":
            if t >= self._escape_until or d_goal < self._escape_best - p["progress_eps"]:
                self.mode = "descend"
                self._t_progress = t
                self._best = min(self._best, d_goal)
        elif t - self._t_progress > p["stuck_time"]:
            self.mode = "escape"
            self.escapes += 1
            self._escape_until = t + p["escape_time"]
            self._escape_best = self._best
            self._side = self._choose_side(ranges, bearing)
            self._rw_next = -math.inf

        f_att = self.attractive(d_goal, bearing)
        f_rep = self.repulsive(ranges, d_goal)
        f = f_att + f_rep
        self.force = f
        if self.mode == "escape":
            heading = self._escape_heading(ranges, t)
            mag_frac = 1.0
        else:
            heading = math.atan2(f[1], f[0])
            mag_frac = min(1.0, float(np.hypot(*f)) / (p["k_att"] * p["d_star"]))
        w = float(np.clip(p["k_omega"] * heading, -p["max_angular_vel"], p["max_angular_vel"]))
        v = p["max_linear_vel"] * max(math.cos(heading), 0.0) * mag_frac
        v = min(v, self._front_speed_limit(ranges))
        return self._to_action(min(v, self.v_max), w)

    def _front_speed_limit(self, ranges) -> float:
        """Speed at which the robot can still stop (at ``brake_decel``) before touching what is
        straight ahead: the free run ``f`` of the footprint along the heading gives
        ``v <= sqrt(2 a f)``; zero when moving ``min_clearance`` forward would touch."""
        rr = self.robot_radius
        xr = ranges * self._cos
        yr = ranges * self._sin
        ahead = (xr > 0) & (np.abs(yr) < rr) & (ranges < self.lidar_range * (1.0 - 1e-6))
        if not ahead.any():
            return math.inf
        # distance the disc can travel along x before touching point (xr, yr)
        run = xr[ahead] - np.sqrt(np.maximum(rr * rr - yr[ahead] ** 2, 0.0))
        free = float(run.min()) - self.params["min_clearance"]
        if free <= 0:
            return 0.0
        return math.sqrt(2.0 * self.params["brake_decel"] * free)

    # ------------------------------------------------------------------ escape
    def _nearest(self, ranges):
        hit = ranges < min(self.lidar_range * (1.0 - 1e-6), 2.0 * self.params["rho_0"] + self.robot_radius)
        if not hit.any():
            return None
        i = int(np.argmin(np.where(hit, ranges, np.inf)))
        return float(ranges[i]) - self.robot_radius, float(self.lidar_angles[i])

    def _choose_side(self, ranges, bearing: float) -> float:
        self._escapes += 1
        near = self._nearest(ranges)
        if near is None:
            return 1.0
        _, a = near
        # Tangent a - pi/2 keeps the obstacle on the left (side +1), a + pi/2 on the right (side -1):
        # pick the one closer to the goal's bearing; alternate on repeated escapes.
        right = abs(wrap_angle(a - math.pi / 2 - bearing))
        left = abs(wrap_angle(a + math.pi / 2 - bearing))
        side = 1.0 if right < left else -1.0
        return side if self._escapes % 2 == 1 else -side

    def _escape_heading(self, ranges, t: float) -> float:
        p = self.params
        near = None if p["escape"] == "random_walk" else self._nearest(ranges)
        if near is None:
            th = self._theta if self._theta is not None else 0.0
            if t >= self._rw_next:
                self._rw_heading = th + float(self.rng.uniform(-math.pi, math.pi))  # world frame
                self._rw_next = t + p["random_walk_period"]
            return wrap_angle(self._rw_heading - th)
        clear, a = near
        # Tangent to the obstacle (keep it on the side given by self._side) plus a correction
        # that steers toward the wall when too far and away when too close.
        tangent = a - self._side * math.pi / 2
        corr = float(np.clip(p["k_follow"] * (clear - p["follow_dist"]), -math.pi / 3, math.pi / 3))
        return wrap_angle(tangent + self._side * corr)
