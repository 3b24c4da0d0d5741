"""The ``orca`` agent: CrowdNav's ORCA baseline robot, with only what a robot has.

ORCA is Optimal Reciprocal Collision Avoidance (J. van den Berg, S. J. Guy, M. Lin, D. Manocha,
"Reciprocal n-body collision avoidance", ISRR 2011; the kernel is
:func:`astarlab.planners.orca_velocity`, RVO2's algorithm). CrowdNav (Chen et al., ICRA 2019)
uses an ORCA robot as its baseline; there the robot reads the people's true states. Here it sees
only the static map, its pose, its lidar and the goal (:mod:`astarlab.agents.base`):

* **People** -- lidar hits the static map does not explain are clustered into person-centre
  estimates (:class:`~astarlab.agents.costmap.DynamicCostmap`'s ``unexplained`` / ``clusters``)
  and tracked (:class:`~astarlab.agents.people_tracker.PeopleTracker`: positions and
  finite-difference velocities). Each confirmed track is an ORCA neighbour of radius
  ``person_radius``; ``reciprocal`` (CrowdNav's choice, the default) assumes people take half of
  the avoidance (share 1/2), ``reciprocal=False`` takes all of it.
* **Walls** -- once per map, the boundary edges of the occupied cells of the static map inflated
  by ``wall_margin`` are merged into straight runs (vectorised numpy) and become two-sided ORCA
  segment obstacles (:func:`~astarlab.planners.segment_obstacles`); the edges within
  ``time_horizon_obst * v_max + radius`` count each step (compiled selection).
* **Preferred velocity** -- towards a carrot ``carrot_distance`` ahead along an improved-A* path
  over the static map inflated by ``robot_radius + wall_margin + path_clearance`` (or, where that
  closes the way, by ``robot_radius + wall_margin``; planned at reset, re-planned when
  the robot strays more than ``replan_distance`` from it), at ``v_max`` (slower within
  ``slow_radius`` of the goal), so the robot finds its way through the lab's doors, not only in
  open space.
* **Command** -- ORCA picks a holonomic velocity ``u``; the diff-drive robot turns toward it,
  ``omega = clip(heading_gain * e, +-w_max)`` for the heading error ``e``, and drives
  ``v = clip(|u| cos e, 0, v_max)``.

Within ``goal_tolerance`` of the goal the agent returns a zero action (as the planner agents).
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import numpy as np

from ..planners import OccupancyGrid, orca_velocity, plan, segment_obstacles, select_obstacle_edges
from ..planners.geometry import wrap_angle
from .base import Agent
from .costmap import DynamicCostmap, nearest_free
from .params import Flag, Number
from .people_tracker import PeopleTracker

__all__ = ["OrcaAgent", "grid_segments"]


def _runs(mask: np.ndarray):
    """``(row, start, stop)`` of the runs of True along each row of ``mask`` (vectorised)."""
    pad = np.zeros((mask.shape[0], 1), dtype=bool)
    d = np.diff(np.concatenate([pad, mask, pad], axis=1).astype(np.int8), axis=1)
    r0, c0 = np.nonzero(d == 1)
    r1, c1 = np.nonzero(d == -1)
    return r0, c0, c1  # np.nonzero scans row-major, so starts and stops pair up


def grid_segments(occupied: np.ndarray, resolution: float, origin) -> np.ndarray:
    """The boundary of the occupied cells as merged straight segments ``(N, 4)``: ``ax, ay, bx, by``.

    The map's outside counts as occupied (the world has walls round it). Every cell edge between
    an occupied and a free cell is part of exactly one segment; collinear neighbouring edges are
    merged into one run."""
    occ = np.pad(np.asarray(occupied, dtype=bool), 1, constant_values=True)
    ox, oy = float(origin[0]) - resolution, float(origin[1]) - resolution
    # horizontal edges: between rows r-1 and r, at y = oy + r res
    r, a, b = _runs(occ[1:] != occ[:-1])
    r = r + 1
    res = resolution
    hseg = np.stack([ox + a * res, oy + r * res, ox + b * res, oy + r * res], axis=1)
    # vertical edges: between columns c-1 and c, at x = ox + c res (runs along rows of the transpose)
    c, a, b = _runs((occ[:, 1:] != occ[:, :-1]).T)
    c = c + 1
    vseg = np.stack([ox + c * res, oy + a * res, ox + c * res, oy + b * res], axis=1)
    return np.concatenate([hseg, vseg]).astype(np.float64)


class OrcaAgent(Agent):
    """CrowdNav's ORCA robot on lidar-tracked people and the static map (see the module docstring)."""

    name = "orca"
    PARAMS: ClassVar[dict[str, Any]] = {
        "neighbor_dist": 10.0,
        "max_neighbors": 10,
        "time_horizon": 5.0,
        "time_horizon_obst": 5.0,
        "safety_space": 0.05,
        "reciprocal": True,
        "person_radius": 0.3,
        "wall_margin": 0.05,
        "path_clearance": 0.15,
        "carrot_distance": 1.0,
        "replan_distance": 1.0,
        "slow_radius": 0.5,
        "heading_gain": 2.0,
        "detection_range": 6.0,
        "track_gate": 0.6,
        "track_smoothing": 0.5,
        "track_timeout": 0.5,
    }
    RULES: ClassVar[dict[str, Any]] = {
        "neighbor_dist": Number(minimum=0, strict=True),
        "max_neighbors": Number(minimum=0, integer=True),
        "time_horizon": Number(minimum=0, strict=True),
        "time_horizon_obst": Number(minimum=0, strict=True),
        "safety_space": Number(minimum=0),
        "reciprocal": Flag(),
        "person_radius": Number(minimum=0, strict=True),
        "wall_margin": Number(minimum=0),
        "path_clearance": Number(minimum=0),
        "carrot_distance": Number(minimum=0, strict=True),
        "replan_distance": Number(minimum=0, strict=True),
        "slow_radius": Number(minimum=0),
        "heading_gain": Number(minimum=0, strict=True),
        "detection_range": Number(minimum=0, strict=True),
        "track_gate": Number(minimum=0, strict=True),
        "track_smoothing": Number(minimum=0, maximum=1, strict=True),
        "track_timeout": Number(minimum=0),
    }

    def __init__(self, env, **params):
        super().__init__(env, **params)
        self._map_key = None
        p = self.params
        self.tracker = PeopleTracker(p["track_gate"], p["track_smoothing"], p["track_timeout"])

    # ------------------------------------------------------------- the map
    def _build_map(self) -> None:
        """Costmap (for the lidar classification), planning grid and wall segments, once per map."""
        u = self.unwrapped
        grid = u.static_map
        key = (id(grid), self.robot_radius, float(u.config.get("lidar_noise", 0.0)))
        if self._map_key == key:
            return
        p = self.params
        self._costmap = DynamicCostmap(grid, self.robot_radius, p["wall_margin"],
                                       person_radius=p["person_radius"],
                                       max_obstacle_range=p["detection_range"],
                                       lidar_noise=float(u.config.get("lidar_noise", 0.0)))
        base = self.robot_radius + p["wall_margin"]
        wide = grid.inflate(base + p["path_clearance"], distance=self._costmap.static_dist).occupied
        self._frees = (~wide, ~self._costmap.static_inflated)  # preferred, then the tightest
        walls = grid.inflate(p["wall_margin"]).occupied if p["wall_margin"] > 0 else grid.occupied
        self.segments = grid_segments(walls, grid.resolution, grid.origin)
        self._ov, self._onext, self._oprev = segment_obstacles(self.segments)
        n = len(self._ov)
        self._cand = np.arange(n, dtype=np.int64)
        self._edges = np.zeros(max(n, 1), dtype=np.int64)
        self._edist = np.zeros(max(n, 1))
        k = int(p["max_neighbors"])
        self._lines = np.zeros((n + k + 1, 4))
        self._proj = np.zeros_like(self._lines)
        self._map_key = key

    def _plan_path(self, pose) -> None:
        """An improved-A* path from the pose to the goal on the inflated static map (or a straight line)."""
        g = self._costmap.grid
        rad = max(1, int(math.ceil(0.5 / g.resolution)))
        pts = None
        t0 = time.perf_counter()
        for free in self._frees:
            s = nearest_free(free, g.world_to_cell(np.asarray(pose[:2], dtype=np.float64)), rad)
            e = nearest_free(free, g.world_to_cell(self._goal), rad)
            if s is None or e is None:
                continue
            res = plan(OccupancyGrid(~free, g.resolution, g.origin), s, e, method="improved")
            if res.found and len(res.points):
                pts = np.asarray(res.points, dtype=np.float64)
                break
        self.planning_time += time.perf_counter() - t0
        self.replans += 1
        if pts is None:
            pts = np.zeros((0, 2))
        self.path = np.concatenate([np.asarray(pose[:2], dtype=np.float64)[None], pts, self._goal[None]])
        seg = np.diff(self.path, axis=0)
        self._cum = np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))])
        self._s = 0.0

    def _carrot(self, pose) -> tuple[np.ndarray, float]:
        """The point ``carrot_distance`` ahead of the robot's projection on the path, and the distance
        from the robot to the path (the projection never moves backwards)."""
        a, b = self.path[:-1], self.path[1:]
        ab = b - a
        ln2 = np.maximum((ab**2).sum(axis=1), 1e-12)
        q = np.asarray(pose[:2])
        t = np.clip(((q - a) * ab).sum(axis=1) / ln2, 0.0, 1.0)
        near = a + t[:, None] * ab
        d = np.hypot(*(near - q).T)
        s_all = self._cum[:-1] + t * np.sqrt(ln2)
        ahead = s_all >= self._s - 1e-9
        k = int(np.argmin(np.where(ahead, d, np.inf))) if ahead.any() else len(d) - 1
        self._s = max(self._s, float(s_all[k]))
        target = min(self._s + self.params["carrot_distance"], float(self._cum[-1]))
        j = int(np.clip(np.searchsorted(self._cum, target) - 1, 0, len(ab) - 1))
        f = (target - self._cum[j]) / max(self._cum[j + 1] - self._cum[j], 1e-12)
        return self.path[j] + min(max(f, 0.0), 1.0) * ab[j], float(d[k])

    # ------------------------------------------------------------ interface
    def _reset(self, obs, info) -> None:
        self._build_map()
        self.tracker.clear()
        self._costmap.clear()
        self._goal = np.asarray(info["goal"], dtype=np.float64)
        self._plan_path(np.asarray(info["pose"], dtype=np.float64))
        self._last_plan_t = float(info.get("time", 0.0))

    def _neighbours(self, pose, ranges, t: float):
        """Rows ``x, y, vx, vy, radius`` of the tracked people nearest the robot (confirmed tracks)."""
        cm = self._costmap
        _, mask = cm.unexplained(pose, ranges, self.lidar_angles, self.lidar_range, self.lidar_min_range)
        self.tracker.update(cm.clusters(pose, ranges, self.lidar_angles, mask), t)
        tr = self.tracker
        p = self.params
        ok = tr.confirmed
        pos, vel = tr.positions[ok], tr.velocities[ok]
        d = np.hypot(pos[:, 0] - pose[0], pos[:, 1] - pose[1])
        order = np.argsort(d, kind="stable")
        order = order[d[order] < p["neighbor_dist"]][: int(p["max_neighbors"])]
        nbr = np.zeros((max(len(order), 1), 5))
        nbr[: len(order), 0:2] = pos[order]
        nbr[: len(order), 2:4] = vel[order]
        nbr[: len(order), 4] = p["person_radius"]
        return nbr, len(order)

    def _act(self, obs, info) -> np.ndarray:
        pose = np.asarray(info["pose"], dtype=np.float64)
        t = float(info.get("time", self._steps * self.dt))
        if math.hypot(self._goal[0] - pose[0], self._goal[1] - pose[1]) <= self.goal_tolerance:
            return np.zeros(2, dtype=np.float32)
        p = self.params
        ranges = np.asarray(obs["lidar"], dtype=np.float64) * self.lidar_range
        nbr, nn = self._neighbours(pose, ranges, t)
        carrot, off = self._carrot(pose)
        if off > p["replan_distance"] and t - self._last_plan_t >= 1.0:
            self._plan_path(pose)
            self._last_plan_t = t
            carrot, _ = self._carrot(pose)
        dg = math.hypot(self._goal[0] - pose[0], self._goal[1] - pose[1])
        speed = self.v_max * (min(1.0, dg / p["slow_radius"]) if p["slow_radius"] > 0 else 1.0)
        dx, dy = carrot[0] - pose[0], carrot[1] - pose[1]
        dn = math.hypot(dx, dy)
        pref = (speed * dx / dn, speed * dy / dn) if dn > 1e-9 else (0.0, 0.0)
        v_now = float(np.asarray(obs["velocity"], dtype=np.float64)[0])
        ux, uy = self._orca(pose, v_now, pref, nbr, nn)
        return self._to_action(*self._diff_drive(ux, uy, pose[2]))

    def _orca(self, pose, v_now: float, pref, nbr, nn: int) -> tuple[float, float]:
        """The ORCA velocity against the tracked people ``nbr[:nn]`` and the wall segments nearby."""
        p = self.params
        r = self.robot_radius + p["safety_space"]
        nbr[:nn, 4] += p["safety_space"]
        reach = p["time_horizon_obst"] * self.v_max + r
        ov, on, op = self._ov, self._onext, self._oprev
        ne = select_obstacle_edges(pose[0], pose[1], reach * reach, ov, on, self._cand, len(self._cand),
                                   self._edges, self._edist)
        resp = np.full(max(nn, 1), 0.5 if p["reciprocal"] else 1.0)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        ux, uy, _, _, _ = orca_velocity(pose[0], pose[1], v_now * c, v_now * s, r, self.v_max, pref[0],
                                        pref[1], nbr, resp, nn, ov, on, op, self._edges, ne,
                                        p["time_horizon"], p["time_horizon_obst"], self.dt, self._lines,
                                        self._proj)
        return ux, uy

    def _diff_drive(self, ux: float, uy: float, theta: float) -> tuple[float, float]:
        """``(v, omega)`` for the holonomic velocity ``u``: turn toward it, drive its projection."""
        sp = math.hypot(ux, uy)
        if sp < 1e-6:
            return 0.0, 0.0
        e = wrap_angle(math.atan2(uy, ux) - theta)
        w = min(max(self.params["heading_gain"] * e, -self.w_max), self.w_max)
        v = min(max(sp * math.cos(e), 0.0), self.v_max)
        return v, w
