"""The state step of the planner agents: each control cycle's mode and the replans it calls for.

:class:`ModeDecision` is the half of :class:`~astarlab.agents.planner_agent.PlannerAgent` that decides,
once per control cycle, what the robot does (see that module's docstring, *blocked path*, *waiting*,
*off path* / *no progress*, *arrival*): ``no_path`` (waiting for a first plan), ``follow`` (the path is
clear ahead), ``pass`` (blocked, the footprint's way clear: creep on) or ``hold`` (a hit in the
footprint's way); a give-way in progress (:mod:`astarlab.agents.give_way`) comes first. The replans the
situation calls for are made in the same step (``PlannerAgent._replan``); the command of each mode is
the agent's.

It is a mixin: it uses the agent's ``params`` (``replan_period``, ``replan_check_dist``,
``block_patience``, ``block_stop_dist``, ``commit_time``, ``wait_global_period``, ``goal_reach_margin``,
``max_path_deviation``, ``stuck_time``, ``pass_margin``), its costmap, controller, goal, counters and
timers (``_block_t0``, ``_hold_t0``, ``_standing_t0``, ``_commit_until``, ...); in ``pass`` it sets
``_pass_gap``, the path left to the blockage, for the agent's pass command.
"""

from __future__ import annotations

import math

import numpy as np

from ..planners.geometry import arc_into_disc
from .controller import RegulatedPurePursuit, point_at

__all__ = ["FOLLOW", "HOLD", "NO_PATH", "PASS", "ModeDecision"]

# The modes of a control cycle (PlannerAgent._decide), each with its command (PlannerAgent._COMMANDS).
NO_PATH = "no_path"  # no path at all: hold (turn towards the carrot), a global plan now and then
FOLLOW = "follow"  # track the path
PASS = "pass"  # path blocked ahead, the footprint's way clear: track at <= pass_speed (see pass_decel)
HOLD = "hold"  # a hit in the footprint's way: hold, turning in place towards the carrot


class ModeDecision:
    """The planner agents' state step (see the module docstring)."""

    def _decide(self, pose, t: float) -> str:
        """The state step: this cycle's mode (``NO_PATH``, ``FOLLOW``, ``PASS`` or ``HOLD``).

        Without a path: :meth:`_state_no_path`. With one, the path is checked ``replan_check_dist``
        ahead: blocked -- :meth:`_state_blocked` (replan, then hold or pass); clear --
        :meth:`_state_clear` (follow; replan if off the path). While moving (follow, pass) the
        progress check may replan too (:meth:`_check_progress`)."""
        can_replan = t - self._last_replan_t >= self.params["replan_period"] - 1e-9
        if self._give_way_active():  # stepping aside for a person (agents/give_way.py)
            going = self._give_way_step(pose, t)
            if going is not None:
                return FOLLOW if going else HOLD
        if self.waiting:
            mode = self._state_no_path(pose, t)
        else:
            ctrl = self.controller
            ctrl.update_progress(pose[0], pose[1])
            s_proj = ctrl.s
            s_block = self._blocked(ctrl, s_proj, s_proj + self.params["replan_check_dist"], t)
            if s_block >= 0:
                mode = self._state_blocked(pose, t, s_proj, s_block, can_replan)
            else:
                mode = self._state_clear(pose, t, s_proj, can_replan)
        if mode == HOLD and self._maybe_give_way(pose, t):
            return FOLLOW  # to the yield spot
        if mode in (FOLLOW, PASS):
            self._check_progress(pose, t, can_replan)
        if mode not in (HOLD, NO_PATH):
            self._hold_t0 = None
        return mode

    def _state_no_path(self, pose, t: float) -> str:
        """No path at all (the first plan failed): a global plan every ``wait_global_period``;
        follow it once found, else keep waiting."""
        if t - self._last_global_t >= self.params["wait_global_period"] - 1e-9:
            self._replan(pose, t, None, force=True)
        return NO_PATH if self.waiting else FOLLOW

    def _state_blocked(self, pose, t: float, s_proj: float, s_block: float, can_replan: bool) -> str:
        """The path is blocked at arc ``s_block``: a standing obstacle is replanned around at once,
        a moving one is given ``block_patience`` to pass. If still blocked, hold while the robot's
        footprint (+ ``pass_margin``) swept along the next ``block_stop_dist`` of path would meet a
        hit nearer than it is now (:meth:`_footprint_blocked`), else pass slowly (the collision
        monitor keeping the people at a safe distance)."""
        p = self.params
        ctrl = self.controller
        if self._block_t0 is None:
            self._block_t0 = t
        bx, by = _point(ctrl, s_block)
        standing = self._costmap.near_standing(bx, by)
        waited = t - self._block_t0
        if can_replan and (standing or waited >= p["block_patience"] - 1e-9):
            s_proj, s_block = self._replan_blocked(pose, t, s_proj, s_block, standing)
        mode = FOLLOW
        if s_block >= 0:
            s_stop = min(s_proj + p["block_stop_dist"], self._arrival_arc(ctrl))
            if self._footprint_blocked(ctrl, s_proj, s_stop, pose):
                mode = HOLD
                if self._hold_t0 is None:
                    self._hold_t0 = t
            else:
                mode = PASS
                self._pass_gap = s_block - s_proj  # path left to the marked cells
        if not (mode == HOLD and standing):
            self._standing_t0 = None  # counts while a standing obstacle holds the robot
        elif self._standing_t0 is None:
            self._standing_t0 = t
        return mode

    def _replan_blocked(self, pose, t: float, s_proj: float, s_block: float, standing: bool):
        """Replan around a blockage (a global route only outside ``commit_time`` of the last one,
        unless a standing obstacle blocks); the new ``(s_proj, s_block)``, the blockage now looked
        for within ``block_stop_dist``, or the old ones if the replan failed."""
        p = self.params
        ctrl = self.controller
        committed = t < self._commit_until and not standing
        allow_global = (not committed and
                        t - self._last_global_t >= p["wait_global_period"] - 1e-9)
        if self._replan(pose, t, s_block, allow_global=allow_global):
            s_proj = ctrl.s
            s_block = self._blocked(ctrl, s_proj, s_proj + p["block_stop_dist"], t)
        return s_proj, s_block

    def _blocked(self, ctrl, s0: float, s1: float, t: float) -> float:
        """The costmap's first blocked arc of the path between ``s0`` and ``s1``, looked for only up to
        where the path enters the goal region (:meth:`_arrival_arc`); -1 if none."""
        s1 = min(s1, self._arrival_arc(ctrl))
        if s1 < s0:
            return -1.0
        return self._costmap.blocked(ctrl.path, ctrl.cum, s0, s1, t)

    def _arrival_arc(self, ctrl) -> float:
        """Arc length at which the path first comes within ``goal_tolerance - goal_reach_margin`` of the
        goal (the path's length if it never does); cached per path."""
        path = ctrl.path
        if self._arrival[0] is not path:
            r = max(0.0, self.goal_tolerance - self.params["goal_reach_margin"])
            self._arrival = (path, arc_into_disc(path, ctrl.cum, self._goal, r))
        return self._arrival[1]

    def _state_clear(self, pose, t: float, s_proj: float, can_replan: bool) -> str:
        """The path is clear ahead: follow it; farther than ``max_path_deviation`` from it (after a
        back-off), replan."""
        p = self.params
        ctrl = self.controller
        self._block_t0 = None
        self._standing_t0 = None
        if can_replan and p["max_path_deviation"] > 0:
            px, py = ctrl.path[ctrl.seg] if len(ctrl.path) == 1 else _point(ctrl, s_proj)
            if math.hypot(px - pose[0], py - pose[1]) > p["max_path_deviation"]:
                self._replan(pose, t, None)
        return FOLLOW

    def _check_progress(self, pose, t: float, can_replan: bool) -> None:
        """No progress (towards the goal or along the path) for ``stuck_time``, e.g. squeezed
        beside a person: replan from here."""
        x, y = pose[0], pose[1]
        prog = self.controller.s
        d_goal = math.hypot(self._goal[0] - x, self._goal[1] - y)
        if d_goal < self._best_goal - 0.1 or prog > self._best_prog + 0.1:
            self._best_goal = min(self._best_goal, d_goal)
            self._best_prog = max(self._best_prog, prog)
            self._t_progress = t
        elif t - self._t_progress > self.params["stuck_time"] and can_replan:
            self._replan(pose, t, None)
            self._t_progress = t

    def _footprint_blocked(self, ctrl, s0: float, s1: float, pose) -> bool:
        """Whether an unexplained hit lies within robot_radius + pass_margin of the path between
        arcs s0 and s1 (sampled every 5 cm) and nearer than it is to the robot at ``pose``: a hit
        already that close (a person pressed against the robot) blocks only a path that would
        bring the robot closer still, so a path leading away does not hold the robot there."""
        pts = self._costmap.last_points
        if len(pts) == 0:
            return False
        s1 = min(s1, ctrl.length)
        s = np.arange(s0, s1 + 1e-9, 0.05) if s1 > s0 else np.array([s0])
        xs = np.interp(s, ctrl.cum, ctrl.path[:, 0])
        ys = np.interp(s, ctrl.cum, ctrl.path[:, 1])
        r = self.robot_radius + self.params["pass_margin"]
        d2 = (xs[:, None] - pts[None, :, 0]) ** 2 + (ys[:, None] - pts[None, :, 1]) ** 2
        here = (pts[:, 0] - pose[0]) ** 2 + (pts[:, 1] - pose[1]) ** 2
        limit = np.minimum(r * r, here - 1e-6)  # within the footprint's reach, and closer than now
        return bool((d2 < limit[None, :]).any())


def _point(ctrl: RegulatedPurePursuit, s: float):
    return point_at(ctrl.path, ctrl.cum, float(s))
