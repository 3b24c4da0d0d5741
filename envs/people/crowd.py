"""The people of one world: their packed state and what they do between social force steps.

:class:`Crowd` holds the people's state in the packed layout of :mod:`.model` (``hs``,
``hi``, the stacked ``route_pts``) and handles the events the compiled step reports: a
"random" walker that finished its route gets a new one, and a person flagged stuck (no
progress for ``stuck_time``) is re-routed (:meth:`Crowd.reroute`): a fresh way round whoever
blocks it, stepping aside for them, a new goal ("random") or turning round. The routes come
from the people's :class:`~astarlab.envs.people.router.PeopleRouter` (:attr:`Crowd.router`,
shared with the scenario generators). The :class:`~astarlab.envs.world.World` owns one crowd
and calls :meth:`Crowd.set_humans` at reset and :meth:`Crowd.renew_routes` after a step that
reported events.
"""

from __future__ import annotations

import math

import numpy as np

from ..lidar import min_distance_to_rects
from . import model
from .router import people_router

__all__ = ["BEHAVIOURS", "Crowd"]

BEHAVIOURS = ("crossing", "random", "static")


class Crowd:
    """The people of a world (see the module docstring).

    Args:
        grid: the map (for the people's router).
        human_radius: people's disc radius (m).
        social_force: the world's :class:`~astarlab.envs.people.params.SocialForceParams`.
        react_to_robot: whether people react to the robot (``humans_react_to_robot``).
        robot_radius: the robot's radius (m).

    Attributes: ``hs``, ``hi``, ``route_pts`` (the packed state, :mod:`.model`), ``routes``
    (each person's route), ``behaviours``, ``stuck_last`` (time, x, y of each person's last
    stuck event), ``turned`` (when each person last turned round); ``time``, ``robot_pose``,
    ``rng`` and ``route_fn``: the world's clock, robot pose, generator and ``route_fn`` as of
    the last :meth:`renew_routes`.
    """

    def __init__(self, grid, human_radius: float, social_force, react_to_robot: bool, robot_radius: float):
        self.grid = grid
        self.human_radius = float(human_radius)
        self.social_force = social_force
        self.react_to_robot = bool(react_to_robot)
        self.robot_radius = float(robot_radius)
        self.time = 0.0
        self.robot_pose = (0.0, 0.0, 0.0)
        self.rng = None
        self.route_fn = None
        self._router = None

    @property
    def router(self):
        """The people's :class:`~.people.router.PeopleRouter` for this map (built on first use)."""
        if self._router is None:
            self._router = people_router(self.grid, self.human_radius)
        return self._router

    # ------------------------------------------------------------------ state
    def set_humans(self, specs: list, rects: np.ndarray) -> None:
        """Check the specs and pack them (people against a wall of ``rects`` are projected clear)."""
        n = len(specs)
        hs = np.zeros((n, model.HS_COLS))
        hi = np.zeros((n, model.HI_COLS), dtype=np.int64)
        routes, behaviours = [], []
        for i, s in enumerate(specs):
            route, behaviour, speed, loop, delay = _checked_spec(i, s, rects)
            routes.append(np.ascontiguousarray(route))
            behaviours.append(behaviour)
            x, y = float(route[0, 0]), float(route[0, 1])
            hs[i, 0:7] = (x, y, 0.0, 0.0, self.human_radius, 0.0 if behaviour == "static" else speed, delay)
            hs[i, model.HS_BEST] = math.inf
            hi[i, model.HI_PAUSE] = -1
            hi[i, model.HI_WP] = 1 if len(route) > 1 else 0
            hi[i, model.HI_LOOP] = int(loop)
            hi[i, model.HI_MODE] = model.MODE_STATIC if behaviour == "static" else model.MODE_WALK
        self.behaviours = behaviours
        self.routes = routes
        self.stuck_last = np.full((n, 3), -math.inf)  # time, x, y of each person's last stuck event
        self.turned = np.full(n, -math.inf)  # when each person last turned round
        self.hs = hs
        self.hi = hi
        self.pack_routes()
        # people that start against a wall are projected clear of it
        if n and (model.min_wall_clearance(hs, rects) < 0).any():
            model.project_out_all(hs, rects)

    def pack_routes(self) -> None:
        """Restack ``routes`` into ``route_pts`` (and the start / length columns of ``hi``)."""
        lens = np.array([len(r) for r in self.routes], dtype=np.int64)
        self.hi[:, model.HI_LEN] = lens
        self.hi[:, model.HI_START] = np.cumsum(lens) - lens
        if self.routes:
            self.route_pts = np.ascontiguousarray(np.vstack(self.routes), dtype=np.float64)
        else:
            self.route_pts = np.zeros((0, 2))

    def set_route(self, i: int, route: np.ndarray, wp: int, loop0: int, pause_at: int = -1) -> None:
        """Person ``i`` walks ``route`` from waypoint ``wp`` (loops restart at ``loop0``; waits at
        ``pause_at``). Call :meth:`pack_routes` afterwards."""
        self.routes[i] = np.ascontiguousarray(route, dtype=np.float64)
        self.hi[i, model.HI_WP] = wp
        self.hi[i, model.HI_LOOP0] = loop0
        self.hi[i, model.HI_PAUSE] = pause_at
        self.hs[i, model.HS_BEST] = math.inf
        self.hs[i, model.HS_STILL] = 0.0

    # ---------------------------------------------------------------- events
    def renew_routes(self, time: float, robot_pose, rng, route_fn) -> None:
        """Handle the step's events: re-route the stuck people, give finished "random" walkers a
        new route (``route_fn``'s, else their route reversed)."""
        self.time, self.robot_pose, self.rng, self.route_fn = time, robot_pose, rng, route_fn
        hi = self.hi
        changed = False
        for i in np.flatnonzero(hi[:, model.HI_STUCK]):
            hi[i, model.HI_STUCK] = 0
            changed |= self.reroute(int(i))
        for i in np.flatnonzero(hi[:, model.HI_FINISHED]):
            if self.behaviours[i] != "random" or hi[i, model.HI_FINISHED] != 1:
                continue
            if self.route_fn is not None:
                route = self._route_from_fn(i, self.hs[i, 0:2].copy())
            else:
                route = self.routes[i][::-1].copy()
            self.set_route(i, route, 1 if len(route) > 1 else 0, 0)
            hi[i, model.HI_FINISHED] = 0
            changed = True
        if changed:
            self.pack_routes()

    def _route_from_fn(self, i, pos) -> np.ndarray:
        route = np.asarray(self.route_fn(int(i), pos, self.rng), dtype=np.float64)
        if route.ndim != 2 or route.shape[1] != 2 or route.shape[0] < 1 or not np.isfinite(route).all():
            raise ValueError(f"route_fn returned an invalid route for human {i}: shape {route.shape}")
        return route

    def blocker(self, i: int):
        """Who stands in person ``i``'s way: the nearest (surface gap) of the robot, when people
        react to it, within ``robot_slow_distance`` and the other people within 0.4 m that lie
        in the person's lane (ahead towards the waypoint, the centre less than the two radii
        + 0.15 m off the line of walk); failing that, anyone touching-close (gap < 0.3 m) on
        the waypoint's side. Returns ``(j, x, y, r)`` with ``j = -1`` for the robot, or ``None``."""
        hs = self.hs
        x, y, r = hs[i, 0], hs[i, 1], hs[i, model.HS_R]
        k = self.hi[i, model.HI_START] + self.hi[i, model.HI_WP]
        ex, ey = self.route_pts[k, 0] - x, self.route_pts[k, 1] - y
        n = math.hypot(ex, ey)
        if n > 1e-9:
            ex, ey = ex / n, ey / n
        cands = [(j, hs[j, 0], hs[j, 1], hs[j, model.HS_R], 0.4) for j in range(hs.shape[0]) if j != i]
        if self.react_to_robot:
            rx, ry, _ = self.robot_pose
            cands.append((-1, rx, ry, self.robot_radius, self.social_force.robot_slow_distance))
        lane, near = None, None
        best_l, best_n = math.inf, 0.3
        for j, bx, by, br, reach in cands:
            dx, dy = bx - x, by - y
            gap = math.hypot(dx, dy) - r - br
            along = dx * ex + dy * ey
            if along <= 0.0:
                continue
            if gap < reach and abs(dx * ey - dy * ex) < r + br + 0.15 and gap < best_l:
                best_l, lane = gap, (j, bx, by, br)
            if gap < best_n:
                best_n, near = gap, (j, bx, by, br)
        return lane if lane is not None else near

    def yielding(self, j: int) -> bool:
        """Whether person ``j`` (``-1``: the robot) is stepping aside or has not started yet."""
        return j >= 0 and (self.hi[j, model.HI_PAUSE] >= 0 or self.time < self.hs[j, model.HS_DELAY])

    def reroute(self, i: int) -> bool:
        """Person ``i`` is stuck (no progress towards its waypoint for ``stuck_time``).

        * First event (not within 1 m and a few seconds of the previous one): plan a fresh
          way from where the person stands to the waypoint around whoever blocks it (a
          person or, when people react to it, the robot: their disc grown by the person's
          radius + 0.15 m) and the robot; if only the blocked way exists, go on as below.
        * Stuck again (or at once, see above), and the blocker is not already stepping
          aside: a "random" walker takes a new goal (``route_fn`` if given, else a random
          free point it can reach without passing the blockers).
        * Others, at the second event, if someone blocks them and they stand in that one's
          way: step aside -- walk to the nearest spot 0.6-2.5 m away that keeps
          ``2 r + 0.2`` m off the other's way (the other person's next waypoints; for the
          robot, the line from it through this person), wait there ``yield_pause`` s, then
          go on -- how people resolve a doorway or corridor standoff.
        * With ``give_up_after`` (social force parameter, off by default) and the robot in the
          way from that consecutive event on: the person walks on to the first later waypoint
          it can reach round the blockers (a looping route rotated to start there) and, if it
          can reach none, turns a looping route round at once (below).
        * Otherwise a looping route is walked the other way round from the previous
          waypoint (at most once per ``3 stuck_time + yield_pause``, so that a standoff does
          not make it flip back and forth); else the way re-planned.

        Returns whether the route changed.
        """
        loop = bool(self.hi[i, model.HI_LOOP]) and len(self.routes[i]) > 1
        pos = self.hs[i, 0:2].copy()
        again = self._count_stuck(i, pos)
        blocker, blocks = self._blocks(i, pos)
        cycle = self._cycle(i, loop)
        router = self.router
        if not again or (blocker is not None and self.yielding(blocker[0])):
            detour = router.route(pos, cycle[0], blocks, detour=3.0)
            if detour is not None or blocker is None or self.yielding(blocker[0]):
                if detour is None:
                    detour = router.route(pos, cycle[0])
                return self._take_detour(i, detour, cycle, loop)
        if self.behaviours[i] == "random" and self._new_goal(i, pos, blocks, loop):
            return True
        if blocker is not None and self.hi[i, model.HI_NSTUCK] <= 2:
            if self._step_aside(i, pos, blocker, blocks, cycle, loop):
                return True
        sf = self.social_force
        patience = 3.0 * sf.stuck_time + sf.yield_pause
        give_up = (sf.give_up_after > 0 and blocker is not None and blocker[0] < 0
                   and self.hi[i, model.HI_NSTUCK] >= sf.give_up_after)
        if give_up:  # walk on to the first later waypoint reachable round the robot
            for k in range(1, len(cycle)):
                detour = router.route(pos, cycle[k], blocks)
                if detour is not None:
                    rest = np.roll(cycle, -k, axis=0) if loop else cycle[k:]
                    return self._take_detour(i, detour, rest, loop)
        if loop and (give_up or self.time - self.turned[i] > patience):  # turn round: the cycle backwards
            cycle = cycle[::-1]
            self.turned[i] = self.time
        detour = router.route(pos, cycle[0], blocks, detour=3.0)
        if detour is None:
            detour = router.route(pos, cycle[0])
        return self._take_detour(i, detour, cycle, loop)

    def _count_stuck(self, i: int, pos) -> bool:
        """Count person ``i``'s stuck event; whether it is a consecutive one (stuck again within
        1 m of the last stuck spot, soon after it)."""
        sf = self.social_force
        t_prev, x_prev, y_prev = self.stuck_last[i]
        recent = self.time - t_prev <= 3.0 * sf.stuck_time + sf.yield_pause + 1.0
        if recent and math.hypot(pos[0] - x_prev, pos[1] - y_prev) <= 1.0:
            self.hi[i, model.HI_NSTUCK] += 1
        else:
            self.hi[i, model.HI_NSTUCK] = 1
        self.stuck_last[i] = (self.time, pos[0], pos[1])
        return self.hi[i, model.HI_NSTUCK] >= 2

    def _blocks(self, i: int, pos):
        """``(blocker, blocks)``: :meth:`blocker` and the discs a re-plan avoids (the robot,
        when people react to it, and a blocking person): each grown by the person's radius
        + 0.15 m, but leaving the person 0.15 m."""
        ri = float(self.hs[i, model.HS_R])
        blocks = []

        def block(bx, by, br):
            d = math.hypot(bx - pos[0], by - pos[1])
            blocks.append((bx, by, max(min(br + ri + 0.15, d - ri - 0.15), br)))

        if self.react_to_robot:
            x, y, _ = self.robot_pose
            block(x, y, self.robot_radius)
        blocker = self.blocker(i)
        if blocker is not None and blocker[0] >= 0:
            block(blocker[1], blocker[2], blocker[3])
        return blocker, blocks

    def _cycle(self, i: int, loop: bool) -> np.ndarray:
        """The rest of person ``i``'s route from the current waypoint; for a looping route the
        repeating part (after a re-plan, a lead-in precedes it) rotated to start there."""
        route = self.routes[i]
        k = int(self.hi[i, model.HI_WP])
        if not loop:
            return route[k:]
        lp = route[int(self.hi[i, model.HI_LOOP0]) :]
        kk = max(k - int(self.hi[i, model.HI_LOOP0]), 0)
        return np.concatenate([lp[kk:], lp[:kk]])

    def _new_goal(self, i: int, pos, blocks, loop: bool) -> bool:
        """A "random" walker takes a new goal (``route_fn``'s, else a goal reachable without
        passing the blockers, else anywhere in the region); whether it got one."""
        router = self.router
        if self.route_fn is not None:
            new = self._route_from_fn(i, pos)
        else:
            goal = router.random_goal(pos, self.rng, blocks=blocks)
            new = router.route(pos, goal, blocks) if math.dist(goal, pos) >= 1.0 else None
            if new is None:
                new = router.route(pos, router.random_goal(pos, self.rng))
        if new is None:
            return False
        if loop and self.route_fn is None:
            new = np.concatenate([new, new[-2::-1]])
        self.set_route(i, new, 1 if len(new) > 1 else 0, 0)
        self.hi[i, model.HI_FINISHED] = 0
        return True

    def _step_aside(self, i: int, pos, blocker, blocks, cycle, loop: bool) -> bool:
        """Person ``i`` steps off ``blocker``'s way, waits ``yield_pause`` s, then walks
        ``cycle``; whether a spot was found (see :meth:`reroute`)."""
        j, bx, by, _ = blocker
        hi = self.hi
        if j >= 0:
            q = hi[j, model.HI_START] + hi[j, model.HI_WP]
            end = hi[j, model.HI_START] + hi[j, model.HI_LEN]
            other = np.vstack([[bx, by], self.route_pts[q : min(q + 3, end)]])
        else:  # the robot's way is unknown: the line from it through this person
            u = pos - (bx, by)
            other = np.array([[bx, by], pos + 3.0 * u / max(float(np.hypot(*u)), 1e-9)])
        ri = float(self.hs[i, model.HS_R])
        router = self.router
        aside = router.yield_spot(
            pos, other, 2 * ri + 0.2, blocks, min_distance=self.social_force.waypoint_tolerance + 0.2
        )
        if aside is None:
            return False
        back = router.route(aside[-1], cycle[0])
        if back is None:
            return False
        new = np.concatenate([aside[:-1], back[:-1], cycle])
        self.set_route(i, new, 1, len(aside) + len(back) - 2 if loop else 0, pause_at=len(aside) - 1)
        self.hs[i, model.HS_PAUSE] = self.social_force.yield_pause
        return True

    def _take_detour(self, i, detour, cycle, loop) -> bool:
        """Person ``i`` walks ``detour`` (ending at ``cycle[0]``) and then the rest of ``cycle``."""
        if detour is None:
            return False
        new = np.concatenate([detour[:-1], cycle])
        self.set_route(i, new, 1, len(detour) - 1 if loop else 0)
        return True


def _checked_spec(i: int, s, rects):
    """``(route, behaviour, speed, loop, delay)`` of the spec ``s`` of person ``i``, checked."""
    try:
        route = np.asarray(s.route, dtype=np.float64)
        behaviour = s.behaviour
        speed = float(s.speed)
        loop = bool(s.loop)
    except AttributeError as exc:
        raise TypeError(f"human {i}: expected a HumanSpec (route, speed, behaviour, loop), {exc}") from exc
    delay = float(getattr(s, "start_delay", 0.0))
    if route.ndim == 1 and route.shape == (2,):
        route = route[None, :]
    if route.ndim != 2 or route.shape[1] != 2 or route.shape[0] < 1:
        raise ValueError(f"human {i}: route must be a (K, 2) array of waypoints, got shape {route.shape}")
    if not np.isfinite(route).all():
        raise ValueError(f"human {i}: route has non-finite waypoints")
    if behaviour not in BEHAVIOURS:
        raise ValueError(f"human {i}: behaviour must be one of {BEHAVIOURS}, got {behaviour!r}")
    if behaviour != "static" and not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"human {i}: speed must be a positive finite number, got {speed!r}")
    if not (math.isfinite(delay) and delay >= 0):
        raise ValueError(f"human {i}: start_delay must be >= 0, got {delay!r}")
    x, y = float(route[0, 0]), float(route[0, 1])
    if min_distance_to_rects(x, y, rects) <= 0.0:
        raise ValueError(f"human {i}: route start ({x}, {y}) lies inside an obstacle")
    return route, behaviour, speed, loop, delay
