"""The planner agents ``improved_astar``, ``astar`` and ``theta_star``: plan, track, replan around people.

One class, :class:`PlannerAgent`, with ``method`` = ``"improved"`` (the paper's A* + loop
iterative optimization), ``"astar"`` or ``"theta_star"`` -- the method of
:func:`astarlab.planners.plan` used for the first plan and for every replan.

**At reset** the agent plans on the static map inflated by ``robot_radius + safety_margin``
(the paper's "binarized and corroded" map; the margin defaults to 0.05 m) from the localized
pose to the goal. If the pose's cell lies inside the inflation (the robot may start closer
than the margin to a wall), the start is snapped to the nearest free inflated cell within
``snap_radius`` and the path begins with the straight segment pose -> that cell; the goal is
snapped the same way, and the true goal is appended when it is at least ``robot_radius``
from every static obstacle. The path's first point is the pose itself.

**Tracking** (``tracker``) turns the path into ``(v, omega)``; everything else below
(replanning, waiting, back-off, collision monitor, costmap) is the same for both trackers.

* ``"pure_pursuit"`` (default) -- regulated pure pursuit with rotate-to-heading
  (:mod:`astarlab.agents.controller`; every :class:`~astarlab.agents.controller.RPPParams`
  name is a parameter of this agent; ``desired_linear_vel`` defaults to the env's ``v_max``, so a
  faster robot -- CrowdNav's 1 m/s -- cruises at its own top speed).
* ``"stop_and_turn"`` -- the paper's motion (:mod:`astarlab.agents.stop_and_turn`): collinear
  vertices of the path are merged (within ``collinear_tolerance``, 0.01 m), then the robot
  turns in place towards the next vertex (at up to ``rotate_to_heading_angular_vel``, the
  angular acceleration limited by ``max_angular_accel`` and the robot's ``alpha_max``) until
  its heading is within ``vertex_yaw_tolerance`` (0.02 rad), drives straight along the segment
  (at up to ``desired_linear_vel``, braking with the robot's ``a_max`` so that it stops at the
  vertex; heading corrections only to stay on the segment) and counts the vertex reached within
  ``vertex_xy_tolerance`` (0.03 m) or once past it. A heading error above
  ``angular_dist_threshold`` (0.3 rad) while driving (the robot was displaced) makes it stop and
  turn again. Every direction change of the plan is thus one stop-and-turn. With ``drive_on``
  (off by default) a replan made while the robot drives does not stop it when its heading is
  within ``angular_dist_threshold`` of the new path's first segment and the predicted drive onto
  that segment keeps the clearance (see :mod:`astarlab.agents.stop_and_turn`). With ``vertex_cost``
  > 0 (metres a stop is worth; 0, off, by default: the robot drives the plan as the planner made
  it) every plan is first passed through :func:`astarlab.planners.merge_turns`, which
  replaces runs of small same-direction turns (a path wrapping round a disc-inflated door jamb or
  person) by one corner where line of sight allows, minimising ``length + vertex_cost * vertices``;
  ``v (v / a + omega / alpha)``, 0.42 m for the lab robot, is what a stop costs it (README,
  Results). Either tracker takes it; only stop-and-turn gains from it.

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

* *blocked path* -- the remaining path is checked for blockage within ``replan_check_dist`` (2 m) ahead of
  the robot's projection. Walking people are marked only for ``decay_time`` (0.4 s: their current footprint,
  not a trail); cluster centres that stay put are remembered as *standing obstacles* (see the costmap). A
  blockage by a standing obstacle triggers a replan at once; one by a moving obstacle is first given
  ``block_patience`` (2 s) to clear. A replan (at most once per ``replan_period``, 0.5 s) is first *local*:
  from the pose to the first free point of the old path ``rejoin_dist`` past the blockage, on a window
  around the two (``window_margin`` metres of border), the result spliced into the rest of the old path
  (``method="improved"`` with ``optimize_splice``, off by default: the paper's loop optimization then runs
  over the whole); if that fails, a *global* replan to the goal (at most once per ``wait_global_period``,
  2 s, and not within ``commit_time``, 5 s, of the last accepted global route unless a standing obstacle
  blocks). A global route plans round the static map and the standing obstacles only
  (``global_obstacles="standing"``): walking people will have moved before the robot gets there, so
  they are left to the local detours, the hold and the pass, and the route does not swing from door to
  door as they move (Nav2's split of a global costmap from a local one). ``"all"`` plans it round the
  whole dynamic layer too (the default until session 12). Detour-aware hysteresis: a new route (local
  detour or global route) is accepted only if it is at most ``detour_factor`` (1.3) times the length it
  replaces plus ``detour_allowance`` (2 m); otherwise the robot keeps its route and waits. Any length is
  accepted once a standing obstacle has held the robot for ``standing_accept_after`` (3 s) or the robot
  has been held for ``accept_any_after`` (12 s).
* *waiting* -- the robot holds (turning in place toward its carrot, harmless for a round
  robot) only while its footprint plus ``pass_margin`` (0.05 m), swept along the next
  ``block_stop_dist`` (0.3 m: ``pass_speed`` times the monitor's ``time_before_collision``, the
  stretch whose approach the monitor already brakes for) of path, would meet an unexplained hit
  nearer than that hit is to the robot now (so a person pressed against the robot holds it only on a
  path towards them, not on one leading away, where both would otherwise wait for ever);
  otherwise it drives on at most ``pass_speed`` (0.25 m/s) past the marked cells, the collision
  monitor keeping the people at a safe distance. With ``pass_decel`` > 0 (m/s^2; 0, off, by
  default) it approaches them faster: while they are still ``gap`` metres ahead along the path, at
  most ``sqrt(pass_speed^2 + 2 pass_decel gap)``, the speed from which braking at ``pass_decel`` is
  down to ``pass_speed`` when it reaches them (among people who react to the robot it arrives
  sooner; among people who do not see it, CrowdNav's, it meets them more often: README, Results).
  Without any path (the first plan failed) it waits and tries a
  global plan every ``wait_global_period``, preceded by a connected-components check of the
  grid (a failing search would explore the whole free space); it gives up only at the episode's end.
* *collision monitor* (Nav2 collision_monitor's "approach" model, kept apart from the agent
  in :mod:`astarlab.agents.collision_monitor` as Nav2 keeps it apart from its controllers;
  :class:`~astarlab.agents.collision_monitor.CollisionMonitor`) -- the commanded arc is
  simulated for ``time_before_collision`` (1.2 s); if the robot would come within
  ``collision_margin`` of an unexplained hit sooner, the command is scaled (same arc) so
  that the collision is ``time_before_collision`` away. If driving ``stop_dist`` straight on
  would bring the robot within ``collision_margin`` of an unexplained hit, forward motion
  stops; so it does if driving ``hard_stop_dist`` on would touch any hit (mapped or not).
  If a person is within ``backoff_trigger_dist`` in the front half and nothing is within
  ``backoff_clear_dist`` behind, the robot backs off at ``backoff_speed`` (``backoff_hysteresis`` on).
* *off path* / *no progress* -- farther than ``max_path_deviation`` from the path (after a
  back-off), or no progress for ``stuck_time``: replan (same acceptance rule).
* *arrival* -- the episode succeeds once the robot's centre is within ``goal_tolerance`` of the goal,
  so the blockage checks above look at the path only up to where it enters the disc of radius
  ``goal_tolerance - goal_reach_margin`` (0.05 m) around the goal: a person standing at the goal
  itself does not hold the robot short of a goal region it can reach (the collision monitor still
  keeps its distance).

*Predictive evasion* (``evasion=True``, off by default; :mod:`astarlab.agents.evasion`) dodges
tracked people whose constant-velocity prediction the command would meet within ``evasion_horizon``;
it acts on the mode's command, before the collision monitor. *Giving way* (``give_way=True``, off by
default; :mod:`astarlab.agents.give_way`): held face to face with a person, the robot steps aside.

**Control cycle.** Each step the agent updates the costmap and decides its mode
(``PlannerAgent._decide``): ``no_path`` (waiting for a first plan: hold), ``follow`` (path clear
ahead, or clear within ``block_stop_dist`` after a replan around a blockage), ``pass`` (blocked, the
footprint's way clear: at most ``pass_speed``) or ``hold`` (a hit in the footprint's way: turn in
place towards the carrot); the replans above are made in that step. The mode's command then goes
through the collision monitor (which may slow, stop or back off) and the arc-keeping above. The
state step is :class:`~astarlab.agents.mode_decision.ModeDecision`'s, routes are made by
:class:`~astarlab.agents.route_planning.RoutePlanning`.

The agent only reads the static map, ``info["pose"]``, ``info["goal"]``, ``info["time"]``
(simulation seconds), ``obs["lidar"]`` and ``obs["velocity"]``. ``planning_time`` sums the
``time.perf_counter`` seconds spent inside :func:`~astarlab.planners.plan`.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from ..planners.grid import OccupancyGrid
from .base import Agent
from .collision_monitor import DEFAULTS as MONITOR_DEFAULTS
from .collision_monitor import RULES as MONITOR_RULES
from .collision_monitor import CollisionMonitor
from .controller import RPP_RULES, RegulatedPurePursuit, RPPParams, point_at
from .costmap import DynamicCostmap
from .drive_limits import keep_curvature
from .evasion import DEFAULTS as EVASION_DEFAULTS
from .evasion import RULES as EVASION_RULES
from .evasion import PredictiveEvasion
from .give_way import DEFAULTS as GIVE_WAY_DEFAULTS
from .give_way import RULES as GIVE_WAY_RULES
from .give_way import GiveWay
from .mode_decision import FOLLOW, HOLD, NO_PATH, PASS, ModeDecision
from .params import Choice, Flag, Kind, Number, Seed
from .route_planning import RoutePlanning
from .stop_and_turn import StopAndTurn

__all__ = ["FOLLOW", "HOLD", "NO_PATH", "PASS", "PlannerAgent"]  # the modes: agents/mode_decision.py

METHODS = ("improved", "astar", "theta_star")
TRACKERS = ("pure_pursuit", "stop_and_turn")
#: what a global replan plans around besides the static map (``global_obstacles``)
GLOBAL_OBSTACLES = ("standing", "all")
_AGENT_NAMES = {"improved": "improved_astar", "astar": "astar", "theta_star": "theta_star"}

_RPP_DEFAULTS = {name: getattr(RPPParams(), name) for name in RPPParams.names()}
del _RPP_DEFAULTS["arc_clearance"]  # default depends on the robot radius and margin (see PARAMS)
_RPP_DEFAULTS["desired_linear_vel"] = None  # default: the env's v_max (see PARAMS)


class PlannerAgent(ModeDecision, GiveWay, RoutePlanning, Agent):
    """Grid planner + regulated pure pursuit + dynamic-layer replanning (see the module docstring)."""

    name = "planner"
    PARAMS: ClassVar[dict[str, Any]] = {
        "method": "improved",
        "safety_margin": 0.05,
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
        "drive_on": False,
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
        "block_stop_dist": 0.3,
        "pass_margin": 0.05,
        "pass_speed": 0.25,
        "pass_decel": 0.0,
        "local_replan": True,
        "global_obstacles": "standing",
        "optimize_splice": False,
        "vertex_cost": 0.0,
        "rejoin_dist": 1.0,
        "window_margin": 1.5,
        "max_path_deviation": 0.75,
        "stuck_time": 3.0,
        "goal_reach_margin": 0.05,
        # collision monitor (astarlab.agents.collision_monitor)
        **MONITOR_DEFAULTS,
        **EVASION_DEFAULTS,
        **GIVE_WAY_DEFAULTS,
        "seed": None,
    }

    # Every parameter is a finite number >= 0 but these (checked when the agent is built).
    RULES: ClassVar[dict[str, Any]] = {
        **{key: Number(minimum=0) for key in PARAMS},
        **{key: RPP_RULES[key] for key in _RPP_DEFAULTS},
        **MONITOR_RULES,
        **EVASION_RULES,
        **GIVE_WAY_RULES,
        "method": Choice(METHODS, "methods"),
        "tracker": Choice(TRACKERS, "trackers"),
        "global_obstacles": Choice(GLOBAL_OBSTACLES, "global obstacle layers"),
        "plan_kwargs": Kind((dict,), "a dict of astarlab.planners.plan options", optional=True),
        "arc_clearance": Number(minimum=0, optional=True),
        "static_match_dist": Number(minimum=0, optional=True),
        "desired_linear_vel": Number(minimum=0, strict=True, optional=True),
        "local_replan": Flag(),
        "optimize_splice": Flag(),
        "drive_on": Flag(),
        "seed": Seed,
    }

    def __init__(self, env, **params):
        super().__init__(env, **params)
        p = self.params
        self.method = p["method"]
        self.name = _AGENT_NAMES[self.method]
        if p["plan_kwargs"]:
            _check_plan_kwargs(self.method, p["plan_kwargs"])
        if p["optimize_splice"] and self.method != "improved":
            raise ValueError(f"parameter optimize_splice needs method 'improved', got method {self.method!r}")
        rpp = {k: p[k] for k in _RPP_DEFAULTS}
        rpp["arc_clearance"] = 0.0  # set at reset, once the robot radius is known
        rpp["desired_linear_vel"] = rpp["desired_linear_vel"] or 1.0  # set at reset (env's v_max if None)
        self._rpp_params = RPPParams(**rpp)
        self._costmap: DynamicCostmap | None = None
        self._map_ref = None
        self.controller: RegulatedPurePursuit | StopAndTurn | None = None
        self.monitor: CollisionMonitor | None = None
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
                drive_on=p["drive_on"],
                clearance=clearance,
                origin=static.origin,
                resolution=res,
            )
        else:
            self.controller = RegulatedPurePursuit(self._rpp_params, clearance, static.origin, res)
        self._goal_clear_ok = None

    def _reset(self, obs, info) -> None:
        self._build_map_layers()
        want = self.params["desired_linear_vel"]
        self._rpp_params.desired_linear_vel = self.v_max if want is None else min(float(want), self.v_max)
        self._a_max = float(self.unwrapped.config.get("a_max", math.inf))
        self._alpha_max = float(self.unwrapped.config.get("alpha_max", math.inf))
        if isinstance(self.controller, StopAndTurn):  # the robot's limits may change per episode
            cfg = self.unwrapped.config
            self.controller.set_limits(float(cfg.get("a_max", 1.0)), float(cfg.get("alpha_max", math.inf)))
        p = self.params
        self.monitor = CollisionMonitor(self.robot_radius, self.dt, self.lidar_angles, self.lidar_range,
                                        **{k: p[k] for k in MONITOR_DEFAULTS})
        g = self._costmap.grid
        self.monitor.keep_clearance(self._clearance, g.origin, g.resolution, self._rpp_params.arc_clearance)
        self.evasion = None
        if p["evasion"]:
            self.evasion = PredictiveEvasion({k: p[k] for k in EVASION_DEFAULTS}, self.robot_radius,
                                             p["person_radius"], self.dt, self.v_max, self.w_max,
                                             self._a_max, self._alpha_max)
        self.failed_replans = 0
        self.waiting = False
        self._last_replan_t = -math.inf
        self._last_global_t = -math.inf
        self._block_t0 = None
        self._pass_gap = 0.0
        self._hold_t0 = None
        self._standing_t0 = None
        self._commit_until = -math.inf
        self.rejected_replans = 0
        self._best_goal = math.inf
        self._best_prog = -math.inf
        self._t_progress = float(info.get("time", 0.0))
        self._goal = np.asarray(info["goal"], dtype=np.float64)
        self._arrival = (None, math.inf)
        self._give_way_reset()
        self.controller.set_path(np.asarray(info["pose"], dtype=np.float64)[None, :2])
        self.path = None
        pose = np.asarray(info["pose"], dtype=np.float64)
        ranges = np.asarray(obs["lidar"], dtype=np.float64) * self.lidar_range
        t = float(info.get("time", 0.0))
        self._costmap.update(pose, ranges, self.lidar_angles, self.lidar_range, t, self.lidar_min_range)
        ok = self._global_plan(pose, t, initial=True)
        if not ok:
            self.waiting = True

    # ------------------------------------------------------------ replanning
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
    # One control cycle: sense (costmap), decide the mode (:meth:`_decide`, the state step, which
    # also makes the replans the situation calls for), command it (one method per mode), then the
    # collision monitor (which may slow, stop or back off) and the arc-keeping under the robot's
    # acceleration limits.
    def _act(self, obs, info) -> np.ndarray:
        pose = np.asarray(info["pose"], dtype=np.float64)
        t = float(info.get("time", self._steps * self.dt))
        vel = np.asarray(obs["velocity"], dtype=np.float64)
        if math.hypot(self._goal[0] - pose[0], self._goal[1] - pose[1]) <= self.goal_tolerance:
            return np.zeros(2, dtype=np.float32)
        ranges = np.asarray(obs["lidar"], dtype=np.float64) * self.lidar_range
        cm = self._costmap
        cm.update(pose, ranges, self.lidar_angles, self.lidar_range, t, self.lidar_min_range)
        mode = self._decide(pose, t)
        v, w = self._COMMANDS[mode](self, pose, vel, t)
        if v < 0 and not self.monitor.rear_clear(ranges):
            # the stop-and-turn tracker reversing onto a new path's start: only if clear behind (held,
            # the robot makes no progress, and after stuck_time a replan starts the path where it is)
            v = 0.0
        if self.evasion is not None:  # dodge people walking at the robot (agents/evasion.py)
            self.evasion.observe(cm.last_centres, t)
            g, ctrl = cm.grid, self.controller
            carrot = point_at(ctrl.path, ctrl.cum, ctrl.s + 1.0) if self.path is not None else self._goal
            v, w = self.evasion.filter(pose, vel, v, w, t, carrot, self._clearance, g.origin, g.resolution)
        v_arc, w_arc = v, w
        v, w = self.monitor.filter(pose, ranges, cm.last_points, v, w)
        v, w = self._keep_curvature(v, w, v_arc, w_arc, vel)
        return self._to_action(v, w)

    # The command of each mode.
    def _command_hold(self, pose, vel, t: float) -> tuple[float, float]:
        """Hold (no path, or a hit in the footprint's way): turn in place towards the carrot."""
        return 0.0, self.controller.rotate_towards(pose, vel, self.dt)

    def _command_pass(self, pose, vel, t: float) -> tuple[float, float]:
        """Pass the marked cells at no more than ``pass_speed``, approach them no faster than a speed
        ``pass_decel`` brings down to it on the path left to them (``_pass_gap``); same arc."""
        v, w = self.controller.compute(pose, vel, self.dt)
        p = self.params
        cap = p["pass_speed"]
        if p["pass_decel"] > 0:
            cap = math.sqrt(cap * cap + 2.0 * p["pass_decel"] * max(0.0, self._pass_gap))
        if v > cap:
            w *= cap / v
            v = cap
        return v, w

    def _command_follow(self, pose, vel, t: float) -> tuple[float, float]:
        """Track the path, the carrot kept out of the dynamic layer."""
        cm = self._costmap
        return self.controller.compute(pose, vel, self.dt, dynamic=(cm.stamp, t - cm.decay_time))

    _COMMANDS: ClassVar[dict] = {NO_PATH: _command_hold, HOLD: _command_hold,
                                 PASS: _command_pass, FOLLOW: _command_follow}

    def _keep_curvature(self, v: float, w: float, v_arc: float, w_arc: float, vel) -> tuple[float, float]:
        """:func:`~astarlab.agents.drive_limits.keep_curvature` with this robot's limits."""
        return keep_curvature(v, w, v_arc, w_arc, vel, self._a_max, self._alpha_max, self.w_max, self.dt)


def _check_plan_kwargs(method: str, kwargs: dict) -> None:
    """Fail now, not at the first plan: plan a one-step problem with these options (their names and
    values are checked by :func:`astarlab.planners.plan` and the functions it calls)."""
    from ..planners import plan

    probe = OccupancyGrid(np.zeros((1, 2), dtype=bool))
    try:
        plan(probe, (0, 0), (0, 1), method=method, **kwargs)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"parameter plan_kwargs: {exc}") from None
