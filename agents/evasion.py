"""Predictive evasion of the planner agents: dodge people who walk at the robot (``evasion=True``).

The collision monitor (:mod:`astarlab.agents.collision_monitor`) only slows or stops the robot
for what is in its way *now*; a robot that stops in front of a person who does not see it
(CrowdNav's invisible robot, people driven by ORCA) is walked into. This filter looks ahead
instead, as the dynamic-window approach does with predicted obstacles (Fox, Burgard & Thrun 1997,
with constant-velocity predictions of the people as in CrowdNav's baselines):

* **People.** The costmap's person-centre estimates of each scan (lidar clusters the static map
  does not explain) are tracked (:class:`~astarlab.agents.people_tracker.PeopleTracker`:
  positions and finite-difference velocities); each confirmed track within ``evasion_range`` is
  predicted to walk on at its velocity.
* **Check.** The tracker's command ``(v, w)`` is rolled out as an arc for ``evasion_horizon``
  seconds (steps of the env's ``dt``); it is kept when, at every step, the robot stays at least
  ``evasion_margin`` farther than ``robot_radius + person_radius`` from every predicted person.
* **Dodge.** Otherwise a window of commands (``evasion_samples_v`` speeds from
  ``-evasion_reverse_speed`` -- by default ``-v_max``: the robot may back away, its lidar sees all
  round -- to ``v_max``, times ``evasion_samples_w`` turn rates from ``-w_max`` to ``w_max``) is
  rolled out the same way, each
  also kept ``robot_radius + wall_margin`` off the static map (the agent's clearance field, read
  at the nearest cell centre). Among the safe ones the command whose end point lies nearest the
  tracker's carrot is chosen; when none is safe, the one with the largest smallest clearance (the
  earliest step weighing most: ties are broken by the mean clearance) -- the best escape. The dodge
  of the last step is kept while it is safe and ends within ``evasion_hysteresis`` metres as near
  the carrot as the best one (no dithering between two equal dodges).

The defaults (2 s, 0.25 m, 9 x 11 commands, reversing allowed) were chosen on development seeds of
CrowdNav's circle crossing (seeds 123 and 321, 100 episodes each; checked on 555), not on the crowdnav
suite's seed.

It runs before the collision monitor, which still has the last word.
"""

from __future__ import annotations

import math

import numpy as np

from .params import Flag, Number
from .people_tracker import PeopleTracker

__all__ = ["DEFAULTS", "RULES", "PredictiveEvasion", "rollout"]

DEFAULTS = {
    "evasion": False,
    "evasion_horizon": 2.0,
    "evasion_margin": 0.25,
    "evasion_range": 5.0,
    "evasion_samples_v": 9,
    "evasion_samples_w": 11,
    "evasion_hysteresis": 0.2,
    "evasion_reverse_speed": None,
}
RULES = {
    "evasion": Flag(),
    "evasion_horizon": Number(minimum=0, strict=True),
    "evasion_margin": Number(minimum=0),
    "evasion_range": Number(minimum=0, strict=True),
    "evasion_samples_v": Number(minimum=2, integer=True),
    "evasion_samples_w": Number(minimum=3, integer=True),
    "evasion_hysteresis": Number(minimum=0),
    "evasion_reverse_speed": Number(minimum=0, optional=True),
}


def rollout(pose, v, w, dt: float, steps: int, vel=(math.nan, math.nan), a_max: float = math.inf,
            alpha_max: float = math.inf) -> np.ndarray:
    """Unicycle positions ``(N, steps, 2)`` after ``1..steps`` steps of ``dt`` towards the constant
    commands ``v``, ``w`` (arrays ``(N,)``) from ``pose`` ``(x, y, theta)``: from the velocity ``vel``
    ``(v0, w0)`` the speed and turn rate move towards the command by at most ``a_max * dt`` and
    ``alpha_max * dt`` per step (reached at once when ``vel`` is NaN or the limits infinite); each
    step is the exact arc of its velocities."""
    vc = np.asarray(v, dtype=np.float64)
    wc = np.asarray(w, dtype=np.float64)
    cv = np.full_like(vc, vel[0]) if math.isfinite(vel[0]) else vc.copy()
    cw = np.full_like(wc, vel[1]) if math.isfinite(vel[1]) else wc.copy()
    dv, dw = a_max * dt, alpha_max * dt
    x = np.full_like(vc, float(pose[0]))
    y = np.full_like(vc, float(pose[1]))
    th = np.full_like(vc, float(pose[2]))
    out = np.empty((len(vc), steps, 2))
    for k in range(steps):
        cv = cv + np.clip(vc - cv, -dv, dv)
        cw = cw + np.clip(wc - cw, -dw, dw)
        th1 = th + cw * dt
        small = np.abs(cw) < 1e-9
        ws = np.where(small, 1.0, cw)
        x = x + np.where(small, cv * dt * np.cos(th), cv / ws * (np.sin(th1) - np.sin(th)))
        y = y + np.where(small, cv * dt * np.sin(th), -cv / ws * (np.cos(th1) - np.cos(th)))
        th = th1
        out[:, k, 0] = x
        out[:, k, 1] = y
    return out


class PredictiveEvasion:
    """The filter of the module docstring, one per agent (``reset`` per episode)."""

    def __init__(self, params: dict, robot_radius: float, person_radius: float, dt: float,
                 v_max: float, w_max: float, wall_margin: float, a_max: float = math.inf,
                 alpha_max: float = math.inf):  # fmt: skip
        self.p = params
        self.reach = float(robot_radius) + float(person_radius)
        self.wall_need = float(robot_radius) + float(wall_margin)
        self.dt = float(dt)
        self.limits = (float(a_max), float(alpha_max))
        self.steps = max(1, int(round(params["evasion_horizon"] / self.dt)))
        nv, nw = int(params["evasion_samples_v"]), int(params["evasion_samples_w"])
        back = params["evasion_reverse_speed"]
        reverse = float(v_max) if back is None else min(float(back), float(v_max))
        vv, ww = np.meshgrid(np.linspace(-reverse, v_max, nv), np.linspace(-w_max, w_max, nw), indexing="ij")
        self._cand = np.stack([vv.ravel(), ww.ravel()], axis=1)
        self.tracker = PeopleTracker()
        self.reset()

    def reset(self) -> None:
        self.tracker.clear()
        self.dodges = 0
        self._last = -1

    def observe(self, centres, t: float) -> None:
        self.tracker.update(centres, t)

    def _people(self, pose, t: float) -> tuple[np.ndarray, np.ndarray]:
        tr = self.tracker
        ok = tr.confirmed
        pos = tr.predicted(t)[ok]
        vel = tr.velocities[ok]
        near = np.hypot(pos[:, 0] - pose[0], pos[:, 1] - pose[1]) <= self.p["evasion_range"]
        return pos[near], vel[near]

    def _clearance(self, xy, pos, vel) -> np.ndarray:
        """Person clearance ``(N, steps)``: distance to the nearest predicted person minus ``reach``."""
        k = self.dt * np.arange(1, self.steps + 1)
        ppl = pos[None, :, :] + vel[None, :, :] * k[:, None, None]  # (steps, P, 2)
        d = np.hypot(xy[:, :, None, 0] - ppl[None, :, :, 0], xy[:, :, None, 1] - ppl[None, :, :, 1])
        return d.min(axis=2) - self.reach

    def filter(self, pose, vel, v: float, w: float, t: float, carrot, clearance, origin, res: float):
        """The command to send: ``(v, w)`` itself when it keeps clear of the predicted people, else the
        dodge (see the module docstring). ``clearance`` is the agent's static clearance field."""
        pos, ppl_v = self._people(pose, t)
        if len(pos) == 0:
            return v, w
        margin = self.p["evasion_margin"]
        own = self._clearance(rollout(pose, [v], [w], self.dt, self.steps, vel, *self.limits), pos, ppl_v)
        if own.min() >= margin:
            self._last = -1
            return v, w
        cand = self._cand
        xy = rollout(pose, cand[:, 0], cand[:, 1], self.dt, self.steps, vel, *self.limits)
        clr = self._clearance(xy, pos, ppl_v)
        h, wd = clearance.shape
        col = np.clip(((xy[..., 0] - origin[0]) / res).astype(np.int64), 0, wd - 1)
        row = np.clip(((xy[..., 1] - origin[1]) / res).astype(np.int64), 0, h - 1)
        walls_ok = (clearance[row, col] >= self.wall_need).all(axis=1)
        if not walls_ok.any():
            return v, w  # no dodge keeps off the walls: the collision monitor decides
        worst = clr.min(axis=1)
        safe = walls_ok & (worst >= margin)
        self.dodges += 1
        if safe.any():
            end = xy[:, -1, :]
            score = np.hypot(end[:, 0] - carrot[0], end[:, 1] - carrot[1])
            score = np.where(safe, score, np.inf)
            k = int(np.argmin(score))
            last = self._last
            if 0 <= last and safe[last] and score[last] <= score[k] + self.p["evasion_hysteresis"]:
                k = last  # keep the dodge of the last step while it stays nearly as good: no dithering
        else:
            key = np.where(walls_ok, worst, -np.inf) + 1e-3 * clr.mean(axis=1)
            k = int(np.argmax(key))
        self._last = k
        return float(cand[k, 0]), float(cand[k, 1])
