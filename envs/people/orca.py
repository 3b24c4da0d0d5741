"""People driven by ORCA (the world's ``human_policy="orca"``): parameters and the compiled step.

ORCA is Optimal Reciprocal Collision Avoidance (J. van den Berg, S. J. Guy, M. Lin, D. Manocha,
"Reciprocal n-body collision avoidance", ISRR 2011; the kernel, RVO2's algorithm, is
:func:`astarlab.planners.orca_velocity`). CrowdNav (Chen et al. 2019) drives its people with it;
:class:`OrcaParams` has CrowdNav's values for people as defaults.

Each integration step, every walking person (all from the state at the start of the step, as
RVO2's ``doStep``):

1. prefers to walk towards its current route waypoint at its preferred speed (the route, the
   arrival slowdown, ``start_delay``, pauses and the finished flag exactly as the social force:
   :func:`~.model.route_desire`), not faster than reaches the waypoint within the step;
2. takes the ORCA velocity (top speed = its preferred speed) against its ``max_neighbors``
   nearest neighbours within ``neighbor_dist``: other people reciprocally (share 1/2; people who
   stand -- static ones, or waiting for their start -- are not expected to move, share 1), and,
   when people react to the robot, the robot as an agent that does not reciprocate (share 1, the
   full velocity obstacle, as CrowdNav's ORCA people facing a non-ORCA robot); when they do not,
   the robot is invisible to them. The walls' rectangles are ORCA obstacles (convex polygons,
   counter-clockwise), their edges within ``time_horizon_obst * speed + radius`` considered.
   When the neighbours (not the walls) hold a person below ``keep_right_slow`` of its speed,
   the preference is turned right by ``keep_right_turn`` (the keep-right deadlock rule of
   :func:`~astarlab.planners.orca_velocity`: pure ORCA deadlocks in symmetric scenes);
3. moves by it for the step; the social force's hard wall projection (:func:`~.model.walk_step`)
   stays as a backstop, and the waypoint advance, stuck detection and events are the social
   force's (:func:`~.model.waypoint_update`).

The return value has :func:`~.model.social_force_step`'s meaning, so the world and the
:class:`~.crowd.Crowd` (finished routes, stuck people) work unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ...planners import orca_velocity, select_neighbors, select_obstacle_edges
from ...planners.checks import check_number
from ..lidar import gather_rects
from .model import (
    HI_MODE,
    HS_DELAY,
    HS_R,
    HS_SPEED,
    HS_VX,
    HS_VY,
    HS_X,
    HS_Y,
    MODE_STATIC,
    route_desire,
    step_motion,
    walk_step,
    waypoint_update,
)
from .params import P_ARRIVE, P_REACT, P_STUCK_D, P_STUCK_T, P_WPTOL, params_from_any

__all__ = ["OrcaParams", "orca_people_step"]

O_DIST, O_MAXN, O_TAU, O_TAU_OBST, O_SAFETY, O_TURN, O_SLOW = range(7)


@dataclass
class OrcaParams:
    """ORCA parameters of the people (CrowdNav's ``orca`` policy defaults).

    Attributes:
        neighbor_dist: people (and the robot) farther than this (m, centre to centre) are ignored.
        max_neighbors: at most this many nearest neighbours count.
        time_horizon: ORCA's ``tau`` for other agents (s).
        time_horizon_obst: ``tau`` for the walls (s).
        safety_space: added to every radius (m).
        radius_margin: added to every radius too (m); CrowdNav's ORCA adds 0.01 m. It absorbs the
            millimetre overlaps ORCA's fallback allows when the program is infeasible (a person
            pinned between a wall and others), so the discs themselves do not overlap.
        keep_right_turn: the keep-right deadlock rule's turn of the preferred velocity (rad; 0
            disables it; see :func:`~astarlab.planners.orca_velocity`).
        keep_right_slow: the rule applies while a person walks slower than this share of its
            preferred speed.
    """

    neighbor_dist: float = 10.0
    max_neighbors: int = 10
    time_horizon: float = 5.0
    time_horizon_obst: float = 5.0
    safety_space: float = 0.0
    radius_margin: float = 0.01
    keep_right_turn: float = 1.2
    keep_right_slow: float = 0.5

    @classmethod
    def from_any(cls, value) -> OrcaParams:
        """``None`` (defaults), a dict of overrides or an :class:`OrcaParams` (copied)."""
        return params_from_any(cls, value, "ORCA", "ORCA parameters")

    def validate(self) -> None:
        check_number("neighbor_dist", self.neighbor_dist, minimum=0, strict=True)
        check_number("max_neighbors", self.max_neighbors, minimum=0, integer=True)
        check_number("time_horizon", self.time_horizon, minimum=0, strict=True)
        check_number("time_horizon_obst", self.time_horizon_obst, minimum=0, strict=True)
        check_number("safety_space", self.safety_space, minimum=0)
        check_number("radius_margin", self.radius_margin, minimum=0)
        check_number("keep_right_turn", self.keep_right_turn, minimum=0, maximum=math.pi)
        check_number("keep_right_slow", self.keep_right_slow, minimum=0, maximum=1)

    def packed(self) -> np.ndarray:
        """The parameters as the ``float64`` vector :func:`orca_people_step` reads (``O_*``)."""
        return np.array(
            [
                self.neighbor_dist,
                self.max_neighbors,
                self.time_horizon,
                self.time_horizon_obst,
                self.safety_space + self.radius_margin,
                self.keep_right_turn,
                self.keep_right_slow,
            ],
            dtype=np.float64,
        )


@njit(cache=True)
def _gather_edges(hs, dt, reach0, rects, bin_start, bin_items, geom):
    """Per person: the wall edges (start vertices ``4 b + k`` of rectangle ``b``) within reach this step."""
    H = hs.shape[0]
    R = rects.shape[0]
    cand = np.empty((H, max(R, 1)), dtype=np.int64)
    edges = np.empty((H, max(4 * R, 1)), dtype=np.int64)
    nedge = np.zeros(H, dtype=np.int64)
    ncand = np.zeros(H, dtype=np.int64)
    stamp = np.zeros(R, dtype=np.int64)
    for i in range(H):
        reach = reach0 * hs[i, HS_SPEED] + hs[i, HS_R] + hs[i, HS_SPEED] * dt + 0.05
        x, y = hs[i, HS_X], hs[i, HS_Y]
        nc = gather_rects(x, y, reach, rects, bin_start, bin_items, geom, stamp, i + 1, cand[i])
        ncand[i] = nc
        for q in range(nc):
            for k in range(4):
                edges[i, 4 * q + k] = 4 * cand[i, q] + k
        nedge[i] = 4 * nc
    return cand, ncand, edges, nedge


@njit(cache=True)
def orca_people_step(hs, hi, route_pts, t0, dt, nsub, sfp, op, robot, rects, bin_start, bin_items, geom,
                     ov, onext, oprev):
    """Advance all people by ``dt`` in ``nsub`` ORCA steps, in place (see the module docstring).

    Args: ``hs``, ``hi``, ``route_pts``, ``t0``, ``dt``, ``nsub``, the walls and their bins as
    :func:`~.model.social_force_step` (``sfp``: its packed parameters, for the route handling and
    ``humans_react_to_robot``); ``op``: :meth:`OrcaParams.packed`; ``robot``: ``x, y, vx, vy,
    radius``; ``ov, onext, oprev``: the rectangles as ORCA obstacles
    (:func:`~astarlab.planners.rect_obstacles`).

    Returns ``(motion, events)`` as :func:`~.model.social_force_step`.

    Long on purpose (~80 lines): one compiled pass per step over all people, in RVO2's two
    phases (every new velocity from the same state, then every move); the ORCA math, the
    neighbour and edge selection and the route handling are helpers already.
    """
    H = hs.shape[0]
    motion = np.empty((H, 4))
    for i in range(H):
        motion[i, 0] = hs[i, HS_X]
        motion[i, 1] = hs[i, HS_Y]
    h = dt / nsub
    react = sfp[P_REACT] > 0.5
    wptol, arrive, stuck_t, stuck_d = sfp[P_WPTOL], sfp[P_ARRIVE], sfp[P_STUCK_T], sfp[P_STUCK_D]
    maxn = int(op[O_MAXN])
    tau, tau_o, safety = op[O_TAU], op[O_TAU_OBST], op[O_SAFETY]
    cand, ncand, edges, nedge = _gather_edges(hs, dt, tau_o, rects, bin_start, bin_items, geom)
    na = H + 1 if react else H  # agents: the people, then the robot when they see it
    pos = np.empty((na, 2))
    agents = np.empty((na, 5))
    still = np.empty(na)
    idx = np.empty(max(maxn, 1), dtype=np.int64)
    nbr = np.empty((max(maxn, 1), 5))
    resp = np.empty(max(maxn, 1))
    sel = np.empty(edges.shape[1], dtype=np.int64)
    dist = np.empty(edges.shape[1])
    lines = np.empty((edges.shape[1] + maxn + 1, 4))
    proj = np.empty_like(lines)
    newv = np.zeros((H, 2))
    events = 0
    for s in range(nsub):
        t = t0 + s * h
        for j in range(H):
            pos[j, 0], pos[j, 1] = hs[j, HS_X], hs[j, HS_Y]
            agents[j, 0], agents[j, 1] = hs[j, HS_X], hs[j, HS_Y]
            agents[j, 2], agents[j, 3] = hs[j, HS_VX], hs[j, HS_VY]
            agents[j, 4] = hs[j, HS_R] + safety
            still[j] = 1.0 if (hi[j, HI_MODE] == MODE_STATIC or t < hs[j, HS_DELAY]) else 0.0
        if react:
            pos[H, 0], pos[H, 1] = robot[0], robot[1]
            for c in range(4):
                agents[H, c] = robot[c]
            agents[H, 4] = robot[4] + safety
            still[H] = 1.0  # the robot does not reciprocate: full responsibility
        for i in range(H):
            newv[i, 0] = 0.0
            newv[i, 1] = 0.0
            if still[i] > 0.5:
                continue
            xi, yi, vxi, vyi = hs[i, HS_X], hs[i, HS_Y], hs[i, HS_VX], hs[i, HS_VY]
            ri = hs[i, HS_R] + safety
            ex, ey, gd, v0 = route_desire(hs, hi, route_pts, i, xi, yi, arrive)
            v0 = min(v0, gd / h)  # do not overshoot the waypoint within the step (RVO2 examples)
            px, py = v0 * ex, v0 * ey
            m = select_neighbors(xi, yi, pos, i, op[O_DIST], maxn, idx)
            for k in range(m):
                for c in range(5):
                    nbr[k, c] = agents[idx[k], c]
                resp[k] = 1.0 if still[idx[k]] > 0.5 else 0.5
            vmax = hs[i, HS_SPEED]
            rng = tau_o * vmax + ri
            ne = select_obstacle_edges(xi, yi, rng * rng, ov, onext, edges[i], nedge[i], sel, dist)
            vx, vy, _, _, _ = orca_velocity(
                xi, yi, vxi, vyi, ri, vmax, px, py, nbr, resp, m, ov, onext, oprev, sel, ne, tau, tau_o, h,
                lines, proj, op[O_TURN], op[O_SLOW],
            )
            newv[i, 0] = vx
            newv[i, 1] = vy
        for i in range(H):
            if still[i] > 0.5:
                hs[i, HS_VX] = 0.0
                hs[i, HS_VY] = 0.0
                continue
            x, y = walk_step(hs, i, newv[i, 0], newv[i, 1], h, cand, ncand, rects)
            events += waypoint_update(
                hs, hi, route_pts, i, x, y, t, h, wptol, react, robot[0], robot[1], robot[4], stuck_t,
                stuck_d, 0.0,
            )
    step_motion(motion, hs, dt)
    return motion, events
