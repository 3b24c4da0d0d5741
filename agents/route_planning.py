"""Route making of the planner agents: plans on the costmap's grid, snapped ends, local detours.

:class:`RoutePlanning` is the half of :class:`~astarlab.agents.planner_agent.PlannerAgent` that
makes routes (see that module's docstring: *at reset*, *blocked path*): a global route from the pose
to the goal on the static inflated map (the first plan) or, later, on that map plus the remembered
standing obstacles (``global_obstacles="standing"``, the default) or plus the whole dynamic layer
(``"all"``) (:meth:`RoutePlanning._global_plan`, after a connected-components check), a local detour from the
pose to the first free point of the old path past a blockage (:meth:`RoutePlanning._local_plan`),
the start and goal snapped to the nearest free cell within ``snap_radius``, and the true goal
appended when the straight segment to it keeps the tracker's static clearance. A route longer than
the agent allows is rejected (``rejected_replans``); an accepted one becomes the controller's path.
When to replan and which lengths to accept is the agent's (``PlannerAgent._replan``).

It is a mixin: it uses the agent's ``params`` (``method``, ``plan_kwargs``, ``snap_radius``,
``global_obstacles``, ``rejoin_dist``, ``window_margin``, ``detour_factor``, ``detour_allowance``,
``optimize_splice``, ``vertex_cost``), its costmap (``_costmap``), controller, goal (``_goal``),
``robot_radius``, static clearance field (``_clearance``, with ``_rpp_params.arc_clearance``) and counters
(``planning_time``, ``rejected_replans``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..planners.grid import OccupancyGrid
from .controller import chord_clearance, field_at
from .costmap import nearest_free

__all__ = ["RoutePlanning"]


class RoutePlanning:
    """Global routes and local detours on the agent's costmap (see the module docstring)."""

    def _grid(self, occ: np.ndarray, r0: int = 0, c0: int = 0) -> OccupancyGrid:
        g = self._costmap.grid
        ox, oy = g.origin
        return OccupancyGrid(occ, g.resolution, (ox + c0 * g.resolution, oy + r0 * g.resolution))

    def _plan(self, occ: np.ndarray, start, goal, r0: int = 0, c0: int = 0):
        from ..planners import merge_turns, plan

        grid = self._grid(np.ascontiguousarray(occ), r0, c0)
        kwargs = self.params["plan_kwargs"] or {}
        t0 = time.perf_counter()
        try:
            res = plan(grid, (int(start[0]) - r0, int(start[1]) - c0), (int(goal[0]) - r0, int(goal[1]) - c0),
                       method=self.method, **kwargs)
            if not res.found or len(res.points) == 0:
                return None
            if self.params["vertex_cost"] > 0:  # fewer stops: runs of small turns merged into corners
                cells = merge_turns(grid, res.cells, vertex_cost=self.params["vertex_cost"],
                                    los_mode=kwargs.get("los_mode", "corner_safe"))
                return grid.cell_to_world(cells)
        finally:
            self.planning_time += time.perf_counter() - t0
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

    def _global_plan(self, pose, t: float, initial: bool = False, max_len: float = math.inf) -> bool:
        cm = self._costmap
        if initial:
            occ = cm.static_inflated
        elif self.params["global_obstacles"] == "standing":
            occ = cm.static_inflated | cm.standing_layer()  # walking people are the local planner's
        else:
            occ = cm.combined(t)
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
        inb = _in_grid(g, cells)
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
        spliced = np.vstack([pts, tail])
        if self.method == "improved" and p["optimize_splice"]:
            spliced = self._loop_optimize_world(occ, spliced)
        self._set_path(pose, snapped_xy, spliced)
        return True

    def _loop_optimize_world(self, occ: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """The paper's loop iterative optimization (Section 2.2) over a spliced path: the detour
        and the old path's rest are one node list, so the junction and the detour's nodes go
        wherever the line of sight holds on ``occ`` (the layer the detour was planned on) -- as
        over a path planned whole. Nodes are cells; the first and last points stay as they are
        (the snapped start, the true goal), the others become their cells' centres."""
        from ..planners import loop_optimize

        g = self._costmap.grid
        cells = g.world_to_cell(pts)
        if len(pts) < 3 or not _in_grid(g, cells).all():
            return pts
        keep = np.ones(len(cells), dtype=bool)  # drop repeated cells (a loop_optimize node list)
        keep[1:] = np.any(cells[1:] != cells[:-1], axis=1)
        keep[-1] = True
        cells, pts = cells[keep], pts[keep]
        if len(cells) < 3:
            return pts
        los_mode = (self.params["plan_kwargs"] or {}).get("los_mode", "corner_safe")
        t0 = time.perf_counter()
        try:
            out = loop_optimize(self._grid(np.ascontiguousarray(occ)), cells, los_mode=los_mode)[-1]
        finally:
            self.planning_time += time.perf_counter() - t0
        if len(out) >= len(cells):
            return pts
        mid = g.cell_to_world(out[1:-1]) if len(out) > 2 else np.empty((0, 2))
        return np.vstack([pts[:1], np.asarray(mid, dtype=np.float64).reshape(-1, 2), pts[-1:]])


def _in_grid(g: OccupancyGrid, cells: np.ndarray) -> np.ndarray:
    """Per row of ``cells`` (``N x 2``): whether it lies inside ``g`` (a vectorized ``in_bounds``)."""
    return (cells[:, 0] >= 0) & (cells[:, 0] < g.height) & (cells[:, 1] >= 0) & (cells[:, 1] < g.width)
