"""The planner agents ``improved_astar``, ``astar`` and ``theta_star``: plan, track, replan around people.

One class, :class:`PlannerAgent`, with ``method`` = ``"improved"`` (the paper's A* + loop
iterative optimization), ``"astar"`` or ``"theta_star"`` -- the method of
:func:`astarlab.planners.plan` used for the first plan and for every replan.

**At reset** the agent plans on the static map inflated by ``robot_radius + safety_margin``
(the paper's "binarized and corroded" map; the margin defaults to 0.1 m) from the localized
pose to the goal. If the pose's cell lies inside the inflation (the robot may start closer
than the margin to a wall), the start is snapped to the nearest free inflated cell within
``snap_radius`` and the path begins with the straight segment pose -> that cell; the goal is
snapped the same way, and the true goal is appended when it is at least ``robot_radius``
from every static obstacle. The path's first point is the pose itself.

**Tracking** (``tracker``) turns the path into ``(v, omega)``; everything else below
(replanning, waiting, back-off, collision monitor, costmap) is the same for both trackers.

* ``"pure_pursuit"`` (default) -- regulated pure pursuit with rotate-to-heading
  (:mod:`astarlab.agents.controller`; every :class:`~astarlab.agents.controller.RPPParams`
  name is a parameter of this agent).
* ``"stop_and_turn"`` -- the paper's motion (:mod:`astarlab.agents.stop_and_turn`): collinear
  vertices of the path are merged (within ``collinear_tolerance``, 0.01 m), then the robot
  turns in place towards the next vertex (at up to ``rotate_to_heading_angular_vel``, the
  angular acceleration limited by ``max_angular_accel`` and the robot's ``alpha_max``) until
  its heading is within ``vertex_yaw_tolerance`` (0.02 rad), drives straight along the segment
  (at up to ``desired_linear_vel``, braking with the robot's ``a_max`` so that it stops at the
  vertex; heading corrections only to stay on the segment) and counts the vertex reached within
  ``vertex_xy_tolerance`` (0.03 m) or once past it. A heading error above
  ``angular_dist_threshold`` (0.3 rad) while driving (the robot was displaced) makes it stop and
  turn again. Every direction change of the plan is thus one stop-and-turn.

Within ``goal_tolerance`` of the goal the agent returns a zero action.

**Static clearance kept while driving.** The plan keeps ``robot_radius + safety_margin`` from
the walls (to the grid's resolution); the driven motion keeps
``arc_clearance = robot_radius + safety_margin - clearance_tolerance`` (``clearance_tolerance``
0.02 m; ``arc_clearance`` sets it directly) on the map's distance field (the distance transform
minus half a cell diagonal, a lower bound, interpolated between cell centres):

* pure pursuit pulls its carrot in near obstacles until the arc to it, or the straight chord
  when it will first turn in place, keeps that clearance (see
  :mod:`astarlab.agents.controller`), so it does not cut inside corners; where the robot or the
  path itself already has less (a start inside the inflation, a snapped start), it demands no
  more than that, so it never gets closer than it is or than the path goes;
* the robot stays on the checked arc although its speed is acceleration-limited (``a_max``,
  ``alpha_max`` of the env): the angular velocity is set to the arc's curvature times the speed
  the robot will actually have; where the angular limit binds (still turning after a turn in
  place) the speed is matched to it; a stop or a turn in place commanded while the robot still
  moves brakes along the arc being driven;
* a back-off is made only if it keeps that clearance (or the robot's present one, if less);
* the true goal is appended to a plan whose goal was snapped only if the straight segment to it
  keeps that clearance (or the goal's own, if less); otherwise the robot drives to the snapped
  point and replans from there.

The stop-and-turn tracker drives the planned segments themselves.

**People** (the paper's Fig. 11). Every step the lidar scan updates a
:class:`~astarlab.agents.costmap.DynamicCostmap`: hits the static map does not explain are
written, inflated by ``person_radius + robot_radius + safety_margin``, into a layer that
decays after ``decay_time`` seconds. Then:

* *blocked path* -- the remaining path is checked for blockage within ``replan_check_dist``
  (2 m) ahead of the robot's projection. Walking people are marked only for ``decay_time``
  (0.4 s: their current footprint, not a trail); cluster centres that stay put are remembered
  as *standing obstacles* (see the costmap). A blockage by a standing obstacle triggers a
  replan at once; one by a moving obstacle is first given ``block_patience`` (2 s) to clear.
  A replan (at most once per ``replan_period``, 0.5 s) is first *local*: from the pose to the
  first free point of the old path ``rejoin_dist`` past the blockage, on a window around the
  two (``window_margin`` metres of border), the result spliced into the rest of the old path;
  if that fails, a *global* replan to the goal (at most once per ``wait_global_period``, 2 s,
  and not within ``commit_time``, 5 s, of the last accepted global route unless a standing
  obstacle blocks). Detour-aware hysteresis: a new route (local detour or global route) is
  accepted only if it is at most ``detour_factor`` (1.3) times the length it replaces plus
  ``detour_allowance`` (2 m); otherwise the robot keeps its route and waits. Any length is
  accepted once a standing obstacle has held the robot for ``standing_accept_after`` (3 s) or the
  robot has been held for ``accept_any_after`` (12 s).
* *waiting* -- the robot holds (turning in place toward its carrot, harmless for a round
  robot) only while its footprint plus ``pass_margin`` (0.05 m), swept along the next
  ``block_stop_dist`` (0.6 m) of path, would meet an unexplained hit; otherwise it drives on
  at most ``pass_speed`` (0.25 m/s) past the marked cells, the collision monitor keeping the
  people at a safe distance. Without any path (the first plan failed) it waits and tries a
  global plan every ``wait_global_period``, preceded by a connected-components check of the
  grid (a failing search would explore the whole free space); it gives up only when the
  episode ends.
* *collision monitor* (Nav2 collision_monitor's "approach" model) -- the commanded arc is
  simulated for ``time_before_collision`` (1.2 s); if the robot would come within
  ``collision_margin`` of an unexplained hit sooner, the command is scaled (same arc) so
  that the collision is ``time_before_collision`` away. If driving ``stop_dist`` straight on
  would bring the robot within ``collision_margin`` of an unexplained hit, forward motion
  stops; so it does if driving ``hard_stop_dist`` on would touch any hit (mapped or not).
  If a person is within ``backoff_trigger_dist`` in the front half and nothing is within
  ``backoff_clear_dist`` behind, the robot backs off at ``backoff_speed``.
* *off path* / *no progress* -- farther than ``max_path_deviation`` from the path (after a
  back-off), or no progress for ``stuck_time``: replan (same acceptance rule).

The agent only reads the static map, ``info["pose"]``, ``info["goal"]``, ``info["time"]``
(simulation seconds), ``obs["lidar"]`` and ``obs["velocity"]``. ``planning_time`` sums the
``time.perf_counter`` seconds spent inside :func:`~astarlab.planners.plan`.
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import numpy as np

from ..planners.grid import OccupancyGrid
from .base import Agent
from .controller import RegulatedPurePursuit, RPPParams, chord_clearance, field_at, point_at
from .costmap import DynamicCostmap, nearest_free
from .stop_and_turn import StopAndTurn

__all__ = ["PlannerAgent"]

METHODS = ("improved", "astar", "theta_star")
TRACKERS = ("pure_pursuit", "stop_and_turn")
_AGENT_NAMES = {"improved": "improved_astar", "astar": "astar", "theta_star": "theta_star"}

_RPP_DEFAULTS = {name: getattr(RPPParams(), name) for name in RPPParams.names()}
del _RPP_DEFAULTS["arc_clearance"]  # default depends on the robot radius and margin (see PARAMS)


class PlannerAgent(Agent):
    """Grid planner + regulated pure pursuit + dynamic-layer replanning (see the module docstring)."""

    name = "planner"
    PARAMS: ClassVar[dict[str, Any]] = {
        "method": "improved",
        "safety_margin": 0.1,
        "snap_radius": 0.6,
        "plan_kwargs": None,
        "tracker": "pure_pursuit",
        **_RPP_DEFAULTS,
        "arc_clearance": None,  # None: robot_radius + safety_margin - clearance_tolerance
        "clearance_tolerance": 0.02,
        # stop-and-turn tracker
        "vertex_xy_tolerance": 0.03,
        "vertex_yaw_tolerance": 0.02,
        "angular_dist_threshold": 0.3,
        "collinear_tolerance": 0.01,
        # dynamic layer
        "person_radius": 0.25,
        "decay_time": 0.4,
        "static_match_dist": None,
        "max_obstacle_range": 3.0,
        # replanning
        "replan_check_dist": 2.0,
        "replan_period": 0.5,
        "wait_global_period": 2.0,
        "block_patience": 2.0,
        "detour_factor": 1.3,
        "detour_allowance": 2.0,
        "commit_time": 5.0,
        "accept_any_after": 12.0,
        "standing_accept_after": 3.0,

        "block_stop_dist": 0.6,
        "pass_margin": 0.05,
        "pass_speed": 0.25,
        "local_replan": True,
        "rejoin_dist": 1.0,
        "window_margin": 1.5,
        "max_path_deviation": 0.75,
        "stuck_time": 3.0,
        # collision monitor
        "time_before_collision": 1.2,
        "collision_margin": 0.02,
        "stop_dist": 0.05,
        "lateral_margin": 0.05,
        "hard_stop_dist": 0.02,
        "backoff_trigger_dist": 0.05,
        "backoff_clear_dist": 0.3,
        "backoff_speed": 0.1,
        "seed": None,
    }

    def __init__(self, env, **params):
        super().__init__(env, **params)
        p = self.params
        if p["method"] not in METHODS:
            raise ValueError(f"unknown planning method {p['method']!r}; valid methods: {list(METHODS)}")
        self.method = p["method"]
        self.name = _AGENT_NAMES[self.method]
        if p["tracker"] not in TRACKERS:
            raise ValueError(f"unknown tracker {p['tracker']!r}; valid trackers: {list(TRACKERS)}")
        for key in ("safety_margin", "snap_radius", "person_radius", "decay_time", "replan_check_dist",
                    "replan_period", "rejoin_dist", "window_margin", "stop_dist", "time_before_collision",
                    "collision_margin", "backoff_speed", "block_patience", "detour_factor",
                    "detour_allowance", "commit_time", "accept_any_after", "standing_accept_after",
                    "vertex_xy_tolerance", "vertex_yaw_tolerance", "angular_dist_threshold",
                    "collinear_tolerance", "clearance_tolerance"):
            val = p[key]
            if not isinstance(val, (int, float)) or not math.isfinite(val) or val < 0:
                raise ValueError(f"parameter {key} must be a finite number >= 0, got {val!r}")
        if p["plan_kwargs"] is not None and not isinstance(p["plan_kwargs"], dict):
            raise ValueError(f"plan_kwargs must be a dict or None, got {p['plan_kwargs']!r}")
        rpp = {k: p[k] for k in _RPP_DEFAULTS}
        rpp["arc_clearance"] = 0.0  # set at reset, once the robot radius is known
        self._rpp_params = RPPParams(**rpp)
        self._costmap: DynamicCostmap | None = None
        self._map_ref = None
        self.controller: RegulatedPurePursuit | StopAndTurn | None = None
        self.failed_replans = 0
        self.waiting = False

    # ------------------------------------------------------------------ reset
    def _build_map_layers(self) -> None:
        static = self.unwrapped.static_map
        cm = self._costmap
        if cm is not None and self._map_ref is static and cm.robot_radius == self.robot_radius:
            self._costmap.clear()
            return
        p = self.params
        noise = float(self.unwrapped.config.get("lidar_noise", 0.0) or 0.0)
        self._costmap = DynamicCostmap(
            static,
            robot_radius=self.robot_radius,
            safety_margin=p["safety_margin"],
            person_radius=p["person_radius"],
            decay_time=p["decay_time"],
            static_match_dist=p["static_match_dist"],
            max_obstacle_range=p["max_obstacle_range"],
            lidar_noise=noise,
        )
        self._map_ref = static
        res = static.resolution
        clearance = self._costmap.static_dist - 0.5 * math.sqrt(2.0) * res
        cc = p["arc_clearance"]
        default_cc = max(0.0, self.robot_radius + p["safety_margin"] - p["clearance_tolerance"])
        self._rpp_params.arc_clearance = default_cc if cc is None else float(cc)
        self._clearance = clearance
        if p["tracker"] == "stop_and_turn":
            cfg = self.unwrapped.config
            self.controller = StopAndTurn(
                self._rpp_params,
                max_linear_accel=float(cfg.get("a_max", 1.0)),
                max_angular_accel=float(cfg.get("alpha_max", math.inf)),
                vertex_xy_tolerance=p["vertex_xy_tolerance"],
                vertex_yaw_tolerance=p["vertex_yaw_tolerance"],
                angular_dist_threshold=p["angular_dist_threshold"],
                collinear_tolerance=p["collinear_tolerance"],
            )
        else:
            self.controller = RegulatedPurePursuit(self._rpp_params, clearance, static.origin, res)
        self._goal_clear_ok = None

    def _reset(self, obs, info) -> None:
        self._build_map_layers()
        self._a_max = float(self.unwrapped.config.get("a_max", math.inf))
        self._alpha_max = float(self.unwrapped.config.get("alpha_max", math.inf))
        if isinstance(self.controller, StopAndTurn):  # the robot's limits may change per episode
            cfg = self.unwrapped.config
            self.controller.set_limits(float(cfg.get("a_max", 1.0)), float(cfg.get("alpha_max", math.inf)))
        self._cos = np.cos(self.lidar_angles)
        self._sin = np.sin(self.lidar_angles)
        self.failed_replans = 0
        self.waiting = False
        self._last_replan_t = -math.inf
        self._last_global_t = -math.inf
        self._block_t0 = None
        self._hold_t0 = None
        self._standing_t0 = None
        self._commit_until = -math.inf
        self.rejected_replans = 0
        self._best_goal = math.inf
        self._best_prog = -math.inf
        self._t_progress = float(info.get("time", 0.0))
        self._goal = np.asarray(info["goal"], dtype=np.float64)
        self.controller.set_path(np.asarray(info["pose"], dtype=np.float64)[None, :2])
        self.path = None
        pose = np.asarray(info["pose"], dtype=np.float64)
        ranges = np.asarray(obs["lidar"], dtype=np.float64) * self.lidar_range
        t = float(info.get("time", 0.0))
        self._costmap.update(pose, ranges, self.lidar_angles, self.lidar_range, t, self.lidar_min_range)
        ok = self._global_plan(pose, t, initial=True)
        if not ok:
            self.waiting = True

    # --------------------------------------------------------------- planning
    def _grid(self, occ: np.ndarray, r0: int = 0, c0: int = 0) -> OccupancyGrid:
        g = self._costmap.grid
        ox, oy = g.origin
        return OccupancyGrid(occ, g.resolution, (ox + c0 * g.resolution, oy + r0 * g.resolution))

    def _plan(self, occ: np.ndarray, start, goal, r0: int = 0, c0: int = 0):
        from ..planners import plan

        grid = self._grid(np.ascontiguousarray(occ), r0, c0)
        kwargs = self.params["plan_kwargs"] or {}
        t0 = time.perf_counter()
        try:
            res = plan(grid, (int(start[0]) - r0, int(start[1]) - c0), (int(goal[0]) - r0, int(goal[1]) - c0),
                       method=self.method, **kwargs)
        finally:
            self.planning_time += time.perf_counter() - t0
        if not res.found or len(res.points) == 0:
            return None
        return np.asarray(res.points, dtype=np.float64)

    def _snap(self, free: np.ndarray, xy):
        g = self._costmap.grid
        cell = g.world_to_cell(np.asarray(xy, dtype=np.float64))
        rad = max(1, int(math.ceil(self.params["snap_radius"] / g.resolution)))
        return nearest_free(free, cell, rad), (int(cell[0]), int(cell[1]))

    def _goal_tail(self, pts: np.ndarray) -> np.ndarray:
        """Replace/append the true goal at the end of a path planned to the goal's (snapped) cell."""
        g = self._costmap.grid
        gcell = g.world_to_cell(self._goal)
        last = g.world_to_cell(pts[-1])
        if int(gcell[0]) == int(last[0]) and int(gcell[1]) == int(last[1]):
            pts = pts.copy()
            pts[-1] = self._goal
            return pts
        if g.in_bounds(gcell):
            d = self._costmap.static_dist[int(gcell[0]), int(gcell[1])]
            if d - 0.5 * math.sqrt(2) * g.resolution >= self.robot_radius and self._tail_clear(pts[-1]):
                return np.vstack([pts, self._goal[None]])
        return pts

    def _tail_clear(self, last) -> bool:
        """Whether the straight segment from the path's last point to the true goal keeps the
        tracker's static clearance (``arc_clearance``, or the goal's own clearance if that is less).
        It fails e.g. when a person near the goal snapped the plan's goal far from it, so that the
        segment would cut an obstacle's corner; the robot then drives to the snapped point and
        replans from there."""
        need = self._rpp_params.arc_clearance
        if need <= 0:
            return True
        g = self._costmap.grid
        ox, oy = g.origin
        res = g.resolution
        here = field_at(self._clearance, ox, oy, res, self._goal[0], self._goal[1])
        seg = chord_clearance(self._clearance, ox, oy, res, float(last[0]), float(last[1]),
                               float(self._goal[0]), float(self._goal[1]))
        return seg >= min(need, here) - 1e-9

    def _set_path(self, pose, start_cell_xy, pts: np.ndarray) -> None:
        """Path = pose, (snapped start), planned points after the first."""
        head = [np.asarray(pose[:2], dtype=np.float64)[None]]
        if start_cell_xy is not None:
            head.append(np.asarray(start_cell_xy, dtype=np.float64)[None])
        path = np.vstack([*head, pts[1:]]) if len(pts) > 1 else np.vstack([*head, pts])
        self.controller.set_path(path)
        self.path = self.controller.path
        self._best_prog = -math.inf  # progress along the new path starts afresh

    def _start(self, occ_free: np.ndarray, pose):
        """Start cell (snapped) and the snapped cell's centre if it differs from the pose's cell."""
        start, raw = self._snap(occ_free, pose[:2])
        if start is None:
            return None, None
        if start != raw:
            return start, self._costmap.grid.cell_to_world(start)
        return start, None

    def _max_len(self, t: float) -> float:
        """Longest acceptable new route from the pose: the remaining route times ``detour_factor``
        plus ``detour_allowance``; unbounded once a blockage has lasted ``accept_any_after``."""
        p = self.params
        if self.path is None or len(self.controller.path) < 2:
            return math.inf
        if self._hold_t0 is not None and t - self._hold_t0 >= p["accept_any_after"]:
            return math.inf
        if self._standing_t0 is not None and t - self._standing_t0 >= p["standing_accept_after"]:
            return math.inf
        rem = self.controller.remaining()
        return p["detour_factor"] * rem + p["detour_allowance"]

    def _global_plan(self, pose, t: float, initial: bool = False, max_len: float = math.inf) -> bool:
        occ = self._costmap.static_inflated if initial else self._costmap.combined(t)
        free = ~occ
        start, snapped_xy = self._start(free, pose)
        goal, _ = self._snap(free, self._goal)
        if start is None or goal is None:
            return False
        if not initial and not self._connected(free, start, goal):
            return False
        pts = self._plan(occ, start, goal)
        if pts is None:
            return False
        pts = self._goal_tail(pts)
        if math.isfinite(max_len):
            new_len = math.hypot(pts[0, 0] - pose[0], pts[0, 1] - pose[1]) + float(
                np.hypot(*np.diff(pts, axis=0).T).sum())
            if new_len > max_len:
                self.rejected_replans += 1
                return False
        self._set_path(pose, snapped_xy, pts)
        return True

    def _connected(self, free: np.ndarray, start, goal) -> bool:
        """Whether start and goal lie in one 8-connected free component (a labelling pass costs
        about a millisecond on the lab map; a search that fails explores the whole component)."""
        from scipy import ndimage

        t0 = time.perf_counter()
        labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
        self.planning_time += time.perf_counter() - t0
        return labels[start] != 0 and labels[start] == labels[goal]

    def _local_plan(self, pose, t: float, s_block: float) -> bool:
        """Detour from the pose to the first free point of the old path past the blockage."""
        p = self.params
        ctrl = self.controller
        g = self._costmap.grid
        occ = self._costmap.combined(t)
        free = ~occ
        start, snapped_xy = self._start(free, pose)
        if start is None:
            return False
        s0 = s_block + p["rejoin_dist"]
        if s0 >= ctrl.length:
            return False
        s = np.arange(s0, ctrl.length, 0.5 * g.resolution)
        xs = np.interp(s, ctrl.cum, ctrl.path[:, 0])
        ys = np.interp(s, ctrl.cum, ctrl.path[:, 1])
        cells = g.world_to_cell(np.stack([xs, ys], axis=1))
        inb = (cells[:, 0] >= 0) & (cells[:, 0] < g.height) & (cells[:, 1] >= 0) & (cells[:, 1] < g.width)
        ok = np.zeros(len(s), dtype=bool)
        ok[inb] = free[cells[inb, 0], cells[inb, 1]]
        idx = np.flatnonzero(ok)
        if len(idx) == 0:
            return False
        k = int(idx[0])
        target = (int(cells[k, 0]), int(cells[k, 1]))
        m = int(math.ceil(p["window_margin"] / g.resolution))
        r0 = max(0, min(start[0], target[0]) - m)
        r1 = min(g.height, max(start[0], target[0]) + m + 1)
        c0 = max(0, min(start[1], target[1]) - m)
        c1 = min(g.width, max(start[1], target[1]) + m + 1)
        pts = self._plan(occ[r0:r1, c0:c1], start, target, r0, c0)
        if pts is None:
            return False
        detour = math.hypot(pts[0, 0] - pose[0], pts[0, 1] - pose[1]) + float(
            np.hypot(*np.diff(pts, axis=0).T).sum())
        if detour > p["detour_factor"] * max(s[k] - ctrl.s, 0.0) + p["detour_allowance"]:
            self.rejected_replans += 1
            return False
        rest_mask = ctrl.cum > s[k]
        tail = ctrl.path[rest_mask]
        pts = pts.copy()
        pts[-1] = (xs[k], ys[k])
        self._set_path(pose, snapped_xy, np.vstack([pts, tail]))
        return True

    def _replan(self, pose, t: float, s_block: float | None, allow_global: bool = True,
                force: bool = False) -> bool:
        """Local detour, else (if allowed) a global route no longer than :meth:`_max_len` (any
        length with ``force`` or without a current path). On failure the current path is kept."""
        self._last_replan_t = t
        ok = False
        if s_block is not None and self.params["local_replan"] and self.path is not None:
            ok = self._local_plan(pose, t, s_block)
        if not ok and allow_global:
            self._last_global_t = t
            max_len = math.inf if force else self._max_len(t)
            ok = self._global_plan(pose, t, max_len=max_len)
            if ok:
                self._commit_until = t + self.params["commit_time"]
        if ok:
            self.replans += 1
            self.waiting = False
            self._block_t0 = None
            self._standing_t0 = None
        else:
            self.failed_replans += 1
            if self.path is None:
                self.waiting = True
        return ok

    # -------------------------------------------------------------------- act
    def _act(self, obs, info) -> np.ndarray:
        p = self.params
        pose = np.asarray(info["pose"], dtype=np.float64)
        t = float(info.get("time", self._steps * self.dt))
        vel = np.asarray(obs["velocity"], dtype=np.float64)
        x, y = pose[0], pose[1]
        if math.hypot(self._goal[0] - x, self._goal[1] - y) <= self.goal_tolerance:
            return np.zeros(2, dtype=np.float32)
        ranges = np.asarray(obs["lidar"], dtype=np.float64) * self.lidar_range
        cm = self._costmap
        cm.update(pose, ranges, self.lidar_angles, self.lidar_range, t, self.lidar_min_range)
        ctrl = self.controller
        can_replan = t - self._last_replan_t >= p["replan_period"] - 1e-9

        hold = False
        squeeze = False
        standing = False
        if self.waiting:
            # no path at all (the first plan failed): a global plan every wait_global_period
            if t - self._last_global_t >= p["wait_global_period"] - 1e-9:
                self._replan(pose, t, None, force=True)
            hold = self.waiting
        else:
            ctrl.update_progress(x, y)
            s_proj = ctrl.s
            s_block = cm.blocked(ctrl.path, ctrl.cum, s_proj, s_proj + p["replan_check_dist"], t)
            if s_block >= 0:
                if self._block_t0 is None:
                    self._block_t0 = t
                bx, by = _point(ctrl, s_block)
                standing = cm.near_standing(bx, by)
                waited = t - self._block_t0
                # a standing obstacle: replan now; a moving one: give it block_patience to pass
                if can_replan and (standing or waited >= p["block_patience"] - 1e-9):
                    committed = t < self._commit_until and not standing
                    allow_global = (not committed and
                                    t - self._last_global_t >= p["wait_global_period"] - 1e-9)
                    if self._replan(pose, t, s_block, allow_global=allow_global):
                        s_proj = ctrl.s
                        s_block = cm.blocked(ctrl.path, ctrl.cum, s_proj, s_proj + p["block_stop_dist"], t)
                # Hold only while the robot's footprint (+ pass_margin), swept along the next
                # block_stop_dist of path, would meet a hit; else pass slowly, the collision
                # monitor keeping the people at a safe distance.
                if s_block >= 0:
                    if self._footprint_blocked(ctrl, s_proj, s_proj + p["block_stop_dist"]):
                        hold = True
                        if self._hold_t0 is None:
                            self._hold_t0 = t
                    else:
                        squeeze = True
                if not (hold and standing):
                    self._standing_t0 = None  # counts while a standing obstacle holds the robot
                elif self._standing_t0 is None:
                    self._standing_t0 = t
            else:
                self._block_t0 = None
                self._standing_t0 = None
                if can_replan and p["max_path_deviation"] > 0:
                    px, py = ctrl.path[ctrl.seg] if len(ctrl.path) == 1 else _point(ctrl, s_proj)
                    if math.hypot(px - x, py - y) > p["max_path_deviation"]:
                        self._replan(pose, t, None)

        # No progress for stuck_time (e.g. squeezed beside a person): replan from here.
        if not self.waiting and not hold:
            prog = ctrl.s
            d_goal = math.hypot(self._goal[0] - x, self._goal[1] - y)
            if d_goal < self._best_goal - 0.1 or prog > self._best_prog + 0.1:
                self._best_goal = min(self._best_goal, d_goal)
                self._best_prog = max(self._best_prog, prog)
                self._t_progress = t
            elif t - self._t_progress > p["stuck_time"] and can_replan:
                self._replan(pose, t, None)
                self._t_progress = t
        if not hold:
            self._hold_t0 = None
        if hold:
            v, w = 0.0, ctrl.rotate_towards(pose, vel, self.dt)
        elif squeeze:
            v, w = ctrl.compute(pose, vel, self.dt)
            if v > p["pass_speed"]:
                w *= p["pass_speed"] / v
                v = p["pass_speed"]
        else:
            v, w = ctrl.compute(pose, vel, self.dt, dynamic=(cm.stamp, t - cm.decay_time))
        v_arc, w_arc = v, w
        v, w = self._monitor(pose, ranges, v, w)
        v, w = self._keep_curvature(v, w, v_arc, w_arc, vel)
        return self._to_action(v, w)

    def _keep_curvature(self, v: float, w: float, v_arc: float, w_arc: float, vel) -> tuple[float, float]:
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
        dv = self._a_max * self.dt
        v_cur = float(vel[0])
        if v < 0:
            return v, w  # back-off
        if v_arc <= 1e-9 or v <= 1e-9:
            # A stop or a turn in place while still moving: brake along the arc being driven
            # (w / v of the odometry), turning in place once stopped.
            if v_cur > dv + 1e-9:
                return v, max(-self.w_max, min(self.w_max, float(vel[1]) / v_cur * (v_cur - dv)))
            return v, w
        kappa = w_arc / v_arc
        v_exec = min(max(v, v_cur - dv), v_cur + dv)
        w_t = kappa * v_exec
        dw = self._alpha_max * self.dt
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
        return v, max(-self.w_max, min(self.w_max, w_t))

    def _footprint_blocked(self, ctrl, s0: float, s1: float) -> bool:
        """Whether an unexplained hit lies within robot_radius + pass_margin of the path between
        arcs s0 and s1 (sampled every 5 cm)."""
        pts = self._costmap.last_points
        if len(pts) == 0:
            return False
        s1 = min(s1, ctrl.length)
        s = np.arange(s0, s1 + 1e-9, 0.05) if s1 > s0 else np.array([s0])
        xs = np.interp(s, ctrl.cum, ctrl.path[:, 0])
        ys = np.interp(s, ctrl.cum, ctrl.path[:, 1])
        r = self.robot_radius + self.params["pass_margin"]
        d2 = (xs[:, None] - pts[None, :, 0]) ** 2 + (ys[:, None] - pts[None, :, 1]) ** 2
        return bool((d2 < r * r).any())

    # ------------------------------------------------------- collision monitor
    def _monitor(self, pose, ranges, v: float, w: float):
        """Slow / stop / back off for people ahead (see the module docstring)."""
        p = self.params
        rr = self.robot_radius
        th = pose[2]
        pts = self._costmap.last_points
        if len(pts):
            dx = pts[:, 0] - pose[0]
            dy = pts[:, 1] - pose[1]
            c, s = math.cos(th), math.sin(th)
            xr = c * dx + s * dy
            yr = -s * dx + c * dy
            gap = np.hypot(xr, yr) - rr
            front = xr > 0
            if v > 0:
                # Nav2 collision_monitor "approach": time until the footprint, moving on the
                # commanded arc, comes within collision_margin of a hit; scale the command so
                # that this time is at least time_before_collision.
                t_hit = _time_to_collision(xr, yr, v, w, rr + p["collision_margin"],
                                           p["time_before_collision"], self.dt)
                if t_hit < p["time_before_collision"]:
                    scale = t_hit / p["time_before_collision"]
                    v, w = v * scale, w * scale
                # moving stop_dist forward would bring a person within collision_margin: stop
                if (np.hypot(xr - p["stop_dist"], yr) < rr + p["collision_margin"]).any():
                    v = 0.0
            near = front & (gap < p["backoff_trigger_dist"])
            if (near.any() and p["backoff_speed"] > 0 and self._rear_clear(ranges)
                    and self._backoff_keeps_clearance(pose)):
                v, w = -p["backoff_speed"], 0.0
        # Anything (mapped or not) that moving hard_stop_dist forward would touch: no forward motion.
        if v > 0 and p["hard_stop_dist"] > 0:
            near = ranges < rr + p["hard_stop_dist"] + 1e-6
            if near.any():
                xr = ranges[near] * self._cos[near]
                yr = ranges[near] * self._sin[near]
                if (np.hypot(xr - p["hard_stop_dist"], yr) < rr).any():
                    v = 0.0
        return v, w

    def _backoff_keeps_clearance(self, pose) -> bool:
        """Whether backing off (two control periods at ``backoff_speed``) keeps the static clearance
        the tracker keeps (``arc_clearance``, or the robot's present clearance if that is less)."""
        need = self._rpp_params.arc_clearance
        if need <= 0:
            return True
        g = self._costmap.grid
        ox, oy = g.origin
        here = field_at(self._clearance, ox, oy, g.resolution, pose[0], pose[1])
        back = 2.0 * self.params["backoff_speed"] * self.dt
        bx = pose[0] - back * math.cos(pose[2])
        by = pose[1] - back * math.sin(pose[2])
        return field_at(self._clearance, ox, oy, g.resolution, bx, by) >= min(need, here)

    def _rear_clear(self, ranges) -> bool:
        rr = self.robot_radius
        hit = ranges < self.lidar_range * (1 - 1e-6)
        xr = ranges * self._cos
        yr = ranges * self._sin
        behind = hit & (xr < 0) & (np.abs(yr) < rr + self.params["lateral_margin"])
        return not bool(((-xr[behind]) - rr < self.params["backoff_clear_dist"]).any())


def _time_to_collision(xr, yr, v: float, w: float, radius: float, horizon: float, dt: float) -> float:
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


def _point(ctrl: RegulatedPurePursuit, s: float):
    return point_at(ctrl.path, ctrl.cum, float(s))
