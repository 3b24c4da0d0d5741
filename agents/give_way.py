"""Giving way: a planner agent held face to face with a person steps to where it blocks that person least.

The freezing robot's standoff in the lab is often mutual: the robot holds because a person stands in
its path, and the person cannot pass because the robot stands in theirs -- in a door's mouth, at the
end of a desk, at the mouth of a pocket round the goal. People resolve it by one of them stepping
aside (the env's people do so for each other, :mod:`astarlab.envs.people.crowd`); with
``give_way=True`` the planner agents do the same:

* **when** -- the robot has held (mode ``hold``) for ``give_way_after`` seconds with a remembered
  standing obstacle of the costmap (a lidar cluster that has stayed put, i.e. a person who has stopped)
  within ``give_way_range`` of it, and it has not tried to give way in the last ``give_way_cooldown``
  seconds;
* **where** (:func:`yield_spot`) -- the robot cannot know where the person is going, so it asks where
  it leaves the person the most room: for the robot standing on each candidate spot (cells it can reach
  within ``give_way_reach`` metres on its costmap, every ``give_way_step`` metres, at least
  ``give_way_keep_off`` from where it stands), the free area the robot would cut off from the person
  is measured (the static map eroded by ``person_radius``, in a window ``give_way_window`` metres round
  the person: the cells the person cannot walk to with the robot's disc of ``robot_radius +
  person_radius + give_way_clearance`` closed -- the clearance people keep from the robot when they
  pass it, 0.15 m as the env's people re-plan round it -- the disc itself not counted). The spot that
  cuts off least wins (ties, within ``give_way_tie`` m^2: the shortest walk), if it cuts off at least
  ``give_way_min_gain`` m^2 less than the robot where it stands -- otherwise (in open space, say) giving
  way would not help the person, and the robot keeps holding. At a pocket's mouth, say, the robot
  steps out of the mouth (``tests/test_give_way.py``);
* **how** -- the robot plans there (the agent's method) and drives there with its tracker, the
  collision monitor on, for at most ``give_way_timeout`` seconds, waits ``give_way_wait`` seconds, then
  drives back the way it came and on along the route it had (the usual blockage checks and replans
  apply again).

It is a mixin of :class:`~astarlab.agents.planner_agent.PlannerAgent` (its ``params``, costmap,
controller, ``_plan``, ``_start``, ``_set_path``, ``_hold_t0``); ``give_ways`` counts the episode's
give-ways.
"""

from __future__ import annotations

import math

import numpy as np

from ..planners import walk_distance
from .controller import point_at
from .costmap import disc_mask, nearest_free
from .params import Flag, Number

__all__ = ["DEFAULTS", "RULES", "GiveWay", "cut_off", "yield_spot"]

#: the give-way parameters of the planner agents and their defaults
DEFAULTS = {
    "give_way": False,
    "give_way_after": 2.5,
    "give_way_range": 1.2,
    "give_way_reach": 2.0,
    "give_way_step": 0.2,
    "give_way_keep_off": None,  # None: robot_radius + person_radius + 0.2
    "give_way_window": 3.5,
    "give_way_clearance": 0.15,
    "give_way_min_gain": 0.5,
    "give_way_tie": 0.1,
    "give_way_wait": 2.0,
    "give_way_timeout": 8.0,
    "give_way_cooldown": 10.0,
}
RULES = {
    **{key: Number(minimum=0) for key in DEFAULTS},
    "give_way": Flag(),
    "give_way_reach": Number(minimum=0, strict=True),
    "give_way_step": Number(minimum=0, strict=True),
    "give_way_window": Number(minimum=0, strict=True),
    "give_way_keep_off": Number(minimum=0, optional=True),
}

_GO, _WAIT = "go", "wait"


def cut_off(person_free: np.ndarray, person_cell, robot_cell, block_cells: float) -> int:
    """How many cells of ``person_free`` outside the robot's disc (radius ``block_cells`` round
    ``robot_cell``) a person in ``person_cell`` cannot walk to (8-connected) while the robot stands
    there: the room the robot takes from the person besides its own footprint. All of them if the
    person's own cell is closed."""
    from scipy import ndimage

    robot = disc_mask(person_free.shape, [robot_cell[0] + 0.5], [robot_cell[1] + 0.5], block_cells)
    mask = person_free & ~robot
    pr, pc = int(person_cell[0]), int(person_cell[1])
    total = int(np.count_nonzero(mask))
    if not mask[pr, pc]:
        return total
    labels, _ = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    return total - int(np.count_nonzero(labels == labels[pr, pc]))


def yield_spot(free: np.ndarray, start, person_free: np.ndarray, person_cell, resolution: float, *,
               block_radius: float, keep_off: float, reach: float, step: float, window: float,
               min_gain: float, tie: float):
    """Where a robot in the free cell ``start`` of ``free`` gives way to a person in ``person_cell``:
    a cell ``(row, col)``, or ``None`` (see the module docstring).

    Candidates: the cells reachable from ``start`` within ``reach`` metres (8-connected, corner-safe:
    :func:`~astarlab.planners.walk_distance`), on the lattice of every ``step`` metres (rows and columns
    divisible by it), at least ``keep_off`` metres from ``start``. Each is scored by :func:`cut_off` on
    ``person_free`` cut to the ``window`` (metres) round the person; the best (least) must cut off
    ``min_gain`` m^2 less than the robot where it stands; among the candidates within ``tie`` m^2 of
    the best, the shortest walk wins (then the lower row, then column).
    """
    res = float(resolution)
    sr, sc = int(start[0]), int(start[1])
    walk = walk_distance(free, (sr, sc), limit=reach / res) * res
    k = max(1, int(round(step / res)))
    rows, cols = np.nonzero(np.isfinite(walk))
    keep = (rows % k == 0) & (cols % k == 0) & (np.hypot(rows - sr, cols - sc) * res >= keep_off)
    rows, cols = rows[keep], cols[keep]
    if rows.size == 0:
        return None
    w = int(math.ceil(window / res))
    pr, pc = int(person_cell[0]), int(person_cell[1])
    r0, c0 = max(0, pr - w), max(0, pc - w)
    win = person_free[r0 : pr + w + 1, c0 : pc + w + 1]
    cells = block_radius / res
    here = cut_off(win, (pr - r0, pc - c0), (sr - r0, sc - c0), cells) * res * res
    lost = np.array([cut_off(win, (pr - r0, pc - c0), (r - r0, c - c0), cells)
                     for r, c in zip(rows, cols)]) * res * res  # fmt: skip
    best = float(lost.min())
    if best > here - min_gain:
        return None
    near = np.flatnonzero(lost <= best + tie)
    j = near[np.lexsort((cols[near], rows[near], walk[rows[near], cols[near]]))[0]]
    return int(rows[j]), int(cols[j])


class GiveWay:
    """The give-way state of a planner agent (see the module docstring)."""

    def _give_way_reset(self) -> None:
        self._gw_phase = None
        self._gw_t0 = -math.inf
        self._gw_last = -math.inf
        self.give_ways = 0

    def _give_way_active(self) -> bool:
        return self._gw_phase is not None

    def _give_way_person(self, pose):
        """The nearest standing obstacle within ``give_way_range`` of the robot, or ``None``."""
        c = self._costmap.standing
        if len(c) == 0:
            return None
        d = np.hypot(c[:, 0] - pose[0], c[:, 1] - pose[1])
        k = int(np.argmin(d))
        return c[k] if d[k] <= self.params["give_way_range"] else None

    def _maybe_give_way(self, pose, t: float) -> bool:
        """Held long enough face to face with a standing person: plan to a yield spot and start driving
        there; whether the robot now gives way."""
        p = self.params
        if (not p["give_way"] or self._hold_t0 is None or t - self._hold_t0 < p["give_way_after"] - 1e-9
                or t - self._gw_last < p["give_way_cooldown"]):
            return False
        person = self._give_way_person(pose)
        if person is None:
            return False
        self._gw_last = t  # tried: not again within the cooldown, found or not
        cm = self._costmap
        g = cm.grid
        person_free = cm.static_dist >= p["person_radius"]  # where a person's centre may be
        pcell = nearest_free(person_free, g.world_to_cell(np.asarray(person, dtype=np.float64)),
                             int(math.ceil(0.3 / g.resolution)))
        occ = cm.combined(t)
        free = ~occ
        start, snapped_xy = self._start(free, pose)
        if start is None or pcell is None:
            return False
        keep = p["give_way_keep_off"]
        spot = yield_spot(
            free, start, person_free, pcell, g.resolution,
            block_radius=self.robot_radius + p["person_radius"] + p["give_way_clearance"],
            keep_off=self.robot_radius + p["person_radius"] + 0.2 if keep is None else keep,
            reach=p["give_way_reach"], step=p["give_way_step"], window=p["give_way_window"],
            min_gain=p["give_way_min_gain"], tie=p["give_way_tie"],
        )  # fmt: skip
        if spot is None:
            return False
        pts = self._plan(occ, start, spot)
        if pts is None:
            return False
        ctrl = self.controller
        ctrl.update_progress(pose[0], pose[1])
        here = point_at(ctrl.path, ctrl.cum, ctrl.s)
        self._gw_route = np.vstack([np.asarray(here)[None], ctrl.path[ctrl.cum > ctrl.s]])  # held on
        self._set_path(pose, snapped_xy, pts)
        self._gw_phase, self._gw_t0 = _GO, t
        self._gw_person = np.asarray(person, dtype=np.float64)
        self.give_ways += 1
        return True

    def _gw_person_stays(self) -> bool:
        """Whether the person given way to still stands where it stood (a lidar cluster within 0.3 m);
        once it walks, the robot stops where it is and waits there."""
        c = self._costmap.last_centres
        if len(c) == 0:
            return False
        return bool((np.hypot(c[:, 0] - self._gw_person[0], c[:, 1] - self._gw_person[1]) <= 0.3).any())

    def _give_way_step(self, pose, t: float) -> bool | None:
        """One cycle of a give-way in progress: drive to the spot (``True``: follow the path), wait
        there (``False``: hold), then take the way back and the old route and end the give-way
        (``None``)."""
        p = self.params
        ctrl = self.controller
        if self._gw_phase == _GO:
            ctrl.update_progress(pose[0], pose[1])
            if (ctrl.remaining() > 0.05 and t - self._gw_t0 < p["give_way_timeout"]
                    and self._gw_person_stays()):
                return True
            self._gw_phase, self._gw_t0 = _WAIT, t
            self._gw_back = ctrl.path[ctrl.cum <= ctrl.s][::-1]  # the way driven, back to where it began
        if t - self._gw_t0 < p["give_way_wait"] - 1e-9:
            return False
        self._gw_phase = None
        self._gw_last = t
        self._hold_t0 = None
        self._set_path(pose, None, np.vstack([pose[None, :2], self._gw_back, self._gw_route]))
        return None
