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
  rolled out the same way, each also kept ``robot_radius + evasion_wall_margin`` (0.02 m) off
  the static map at every step (the agent's clearance field, read in the cell of the step's point).
  Among the safe ones the command whose end point lies nearest the
  tracker's carrot is chosen; when none is safe, the one whose smallest clearance is the largest
  (near-ties broken by the mean clearance) -- the best escape. The dodge
  of the last step is kept while it is safe and ends within ``evasion_hysteresis`` metres as near
  the carrot as the best one (no dithering between two equal dodges).

The defaults (2 s, 0.25 m, 9 x 11 commands, reversing allowed) were chosen on development seeds of
CrowdNav's circle crossing (seeds 123 and 321, 100 episodes each; checked on 555), not on the crowdnav
suite's seed.

The roll-outs and clearances of the whole window are one compiled loop (:func:`_window`; numba, cached),
checked in the tests against a numpy roll-out (itself checked against a fine integration). It runs
before the collision monitor, which still has the last word.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .params import Flag, Number
from .people_tracker import PeopleTracker

__all__ = ["DEFAULTS", "RULES", "PredictiveEvasion"]

DEFAULTS = {
    "evasion": False,
    "evasion_horizon": 2.0,
    "evasion_margin": 0.25,
    "evasion_range": 5.0,
    "evasion_samples_v": 9,
    "evasion_samples_w": 11,
    "evasion_hysteresis": 0.2,
    "evasion_reverse_speed": None,
    "evasion_wall_margin": 0.02,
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
    "evasion_wall_margin": Number(minimum=0),
}


@njit(cache=True)
def _window(x0, y0, th0, v0, w0, cv, cw, dt, steps, a_max, alpha_max, ppos, pvel, reach, field, ox, oy, res,
            wall_need, worst, mean, walls_ok, end):  # fmt: skip
    """For each command ``(cv[n], cw[n])``: the unicycle roll-out of ``steps`` steps of ``dt`` from
    ``(x0, y0, th0)`` at velocity ``(v0, w0)`` (NaN: the command at once), the speed and turn rate moving
    towards the command by at most ``a_max * dt`` and ``alpha_max * dt`` per step, each step the exact
    arc of its velocities; and along it the smallest and the mean person clearance
    (distance to the nearest person ``p`` at ``ppos[p] + pvel[p] * t``, minus ``reach``), whether every
    step's cell of ``field`` (origin ``ox, oy``, cell ``res``) is at least ``wall_need``, and the end
    point -- into ``worst``, ``mean``, ``walls_ok`` and ``end``."""
    h, wd = field.shape
    dv = a_max * dt
    dw = alpha_max * dt
    for n in range(cv.shape[0]):
        v = v0 if math.isfinite(v0) else cv[n]
        w = w0 if math.isfinite(w0) else cw[n]
        x, y, th = x0, y0, th0
        lo = math.inf
        total = 0.0
        ok = True
        for k in range(steps):
            v += min(max(cv[n] - v, -dv), dv)
            w += min(max(cw[n] - w, -dw), dw)
            th1 = th + w * dt
            if abs(w) < 1e-9:
                x += v * dt * math.cos(th)
                y += v * dt * math.sin(th)
            else:
                x += v / w * (math.sin(th1) - math.sin(th))
                y -= v / w * (math.cos(th1) - math.cos(th))
            th = th1
            t = (k + 1) * dt
            d = math.inf
            for p in range(ppos.shape[0]):
                d = min(d, math.hypot(x - ppos[p, 0] - pvel[p, 0] * t, y - ppos[p, 1] - pvel[p, 1] * t))
            lo = min(lo, d - reach)
            total += d - reach
            col = min(max(int((x - ox) / res), 0), wd - 1)
            row = min(max(int((y - oy) / res), 0), h - 1)
            if field[row, col] < wall_need:
                ok = False
        worst[n] = lo
        mean[n] = total / steps
        walls_ok[n] = ok
        end[n, 0] = x
        end[n, 1] = y


class PredictiveEvasion:
    """The filter of the module docstring, one per agent (``reset`` per episode)."""

    def __init__(self, params: dict, robot_radius: float, person_radius: float, dt: float,
                 v_max: float, w_max: float, a_max: float = math.inf,
                 alpha_max: float = math.inf):  # fmt: skip
        self.p = params
        self.reach = float(robot_radius) + float(person_radius)
        self.wall_need = float(robot_radius) + float(params["evasion_wall_margin"])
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
        # compile (or load from numba's cache) the window kernel now, not inside a timed episode
        self._score(np.zeros(3), (0.0, 0.0), self._cand[:1], np.zeros((1, 2)), np.zeros((1, 2)),
                    np.ones((1, 1)), (0.0, 0.0), 1.0)  # fmt: skip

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

    def _score(self, pose, vel, cand, pos, ppl_v, clearance, origin, res: float):
        """``(worst, mean, walls_ok, end)`` of the commands ``cand`` (:func:`_window`)."""
        n = len(cand)
        worst, mean, end = np.empty(n), np.empty(n), np.empty((n, 2))
        walls_ok = np.empty(n, dtype=np.bool_)
        _window(float(pose[0]), float(pose[1]), float(pose[2]), float(vel[0]), float(vel[1]),
                np.ascontiguousarray(cand[:, 0]), np.ascontiguousarray(cand[:, 1]), self.dt, self.steps,
                self.limits[0], self.limits[1], np.ascontiguousarray(pos, dtype=np.float64),
                np.ascontiguousarray(ppl_v, dtype=np.float64), self.reach, clearance,
                float(origin[0]), float(origin[1]), float(res), self.wall_need,
                worst, mean, walls_ok, end)  # fmt: skip
        return worst, mean, walls_ok, end

    def filter(self, pose, vel, v: float, w: float, t: float, carrot, clearance, origin, res: float):
        """The command to send: ``(v, w)`` itself when it keeps clear of the predicted people, else the
        dodge (see the module docstring). ``clearance`` is the agent's static clearance field."""
        pos, ppl_v = self._people(pose, t)
        if len(pos) == 0:
            return v, w
        margin = self.p["evasion_margin"]
        own, _, _, _ = self._score(pose, vel, np.array([[v, w]], dtype=np.float64), pos, ppl_v, clearance,
                                   origin, res)  # fmt: skip
        if own[0] >= margin:
            self._last = -1
            return v, w
        cand = self._cand
        worst, mean, walls_ok, end = self._score(pose, vel, cand, pos, ppl_v, clearance, origin, res)
        if not walls_ok.any():
            return v, w  # no dodge keeps off the walls: the collision monitor decides
        safe = walls_ok & (worst >= margin)
        self.dodges += 1
        if safe.any():
            score = np.hypot(end[:, 0] - carrot[0], end[:, 1] - carrot[1])
            score = np.where(safe, score, np.inf)
            k = int(np.argmin(score))
            last = self._last
            if 0 <= last and safe[last] and score[last] <= score[k] + self.p["evasion_hysteresis"]:
                k = last  # keep the dodge of the last step while it stays nearly as good: no dithering
        else:
            key = np.where(walls_ok, worst, -np.inf) + 1e-3 * mean
            k = int(np.argmax(key))
        self._last = k
        return float(cand[k, 0]), float(cand[k, 1])
