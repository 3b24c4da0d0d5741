"""The simulated lab: a pymunk 7 world with a diff-drive robot, walls, a lidar and walking people.

Units are metres, seconds and radians; the world frame is the occupancy grid's.

Static obstacles
    The grid's occupied cells are merged into few axis-aligned rectangles
    (:func:`~astarlab.envs.walls.merge_rectangles`, a compiled greedy maximal-rectangle
    cover; the union of the rectangles is exactly the occupied mask and they do not
    overlap) plus four boundary rectangles just outside the map, so nothing can leave it
    (:func:`~astarlab.envs.walls.build_walls`). Each rectangle is one static
    ``pymunk.Poly``; ``space.collision_slop = 0.001`` m.

Robot
    A dynamic ``pymunk.Circle`` (radius ``robot_radius``, mass 1 kg, moment of inertia
    ``inf``: contacts can push it but never spin it) driven as a differential drive.
    A command ``(v, w)`` is clipped to ``|v| <= v_max``, ``|w| <= w_max`` and then rate
    limited, ``|v_k - v_{k-1}| <= a_max dt`` and ``|w_k - w_{k-1}| <= alpha_max dt``
    (defaults 0.5 m/s, 1 rad/s, 1.0 m/s^2, 3.0 rad/s^2; reverse allowed). The limited
    ``(v, w)`` is held for the control period ``dt`` (0.1 s), simulated in ``substeps``
    physics steps (default 10, so 0.01 s each). The heading is kinematic
    (``angular_velocity = w``); the linear velocity ``v (cos t, sin t)`` along the chord
    of the step's arc, ``t = theta + w dt / 2``, is written by ``body.velocity_func``,
    which pymunk calls inside ``Space.step`` after collision detection and *before* the
    contact solver (writing ``body.velocity`` before ``Space.step`` instead would skip
    the solver's correction and let a fast body tunnel). Against a wall the solver
    removes the velocity component into it, so the robot slides (zero friction).
    Penetration stays at a few millimetres (about ``v dt / substeps``); no tunnelling:
    ``v_max * dt / substeps < robot_radius`` is required (the centre never enters a wall).
    :attr:`World.robot_velocity` reports the limited command (wheel odometry), not the
    contact-corrected motion.

    Fast path: when a compiled test shows that no wall and no person can be reached
    during the step (robot travel + people's travel + 1 cm), there are no contacts to
    correct, so the callback would only rewrite the same velocity after the first
    substep; the world then writes it directly at that point and skips the Python
    callback in every substep. The trajectory is bit-for-bit the same
    (``always_velocity_func=True`` disables the fast path; a test compares the two).

People
    Kinematic ``pymunk.Circle`` bodies (radius ``human_radius``) moved by the compiled
    social force model of :mod:`astarlab.envs.people.model` (Helbing & Molnar 1995) along
    their :class:`~astarlab.envs.scenarios.HumanSpec` routes. Each control step the
    social force model advances the people by ``dt`` (``human_substeps`` integration steps or more,
    :func:`~.people.model.integration_steps`; walls by projection) and their pymunk bodies are given
    the matching constant velocity over the step, so the robot meets them where they are (pymunk's
    positions equal the model's to rounding). People collide only with the robot in
    pymunk (shape filters drop people-wall and people-people pairs; the social force
    keeps them apart). ``humans_react_to_robot=False`` makes the robot invisible to
    them (CrowdNav's hard case). ``human_policy="orca"`` moves them by ORCA instead
    (:mod:`astarlab.envs.people.orca`: reciprocal among people, the walls as obstacles, the robot
    a non-reciprocating neighbour when they react to it; same routes). A person flagged stuck by
    the model (no progress for ``stuck_time``) is handled by the world's
    :class:`~astarlab.envs.people.crowd.Crowd`
    (:attr:`World.crowd`, :meth:`Crowd.reroute <astarlab.envs.people.crowd.Crowd.reroute>`):
    a fresh way round whoever blocks it, stepping aside for them, a new goal ("random") or
    turning round; the routes come from the people's
    :class:`~astarlab.envs.people.router.PeopleRouter` (:attr:`World.router`, shared with
    the scenario generators).

Collisions
    ``Space.on_collision`` ``pre_solve`` callbacks latch :attr:`World.collided_obstacle`
    (robot touching a wall) and :attr:`World.collided_human` (robot touching a person)
    during the last :meth:`World.step`. Contacts are still resolved physically (a person
    pushes the robot).

Lidar
    :meth:`World.lidar` casts exactly against the same rectangles and circles with the
    compiled kernel of :mod:`astarlab.envs.lidar`; :meth:`World.lidar_reference` is the
    same scan through pymunk's ``segment_query_first`` (slow; tests and benchmarks).

Determinism and pickling
    :meth:`World.reset` rebuilds the pymunk space from scratch, so an episode depends
    only on the reset arguments and the commands, not on earlier episodes. A ``World``
    pickles through pymunk's own ``Space`` pickling (bodies, shapes, callbacks, cached
    contacts). A restored world continues bit-for-bit identically when pickled while the
    robot touches nothing (always the case in a running env episode, where contact ends
    it); pickled *during* a contact it continues within ~1e-11 m, because pymunk cannot
    save the solver's internal bias velocity.

pymunk
    Public API only, except the velocity and angle calls of :mod:`astarlab.envs.physics`
    (the one module touching pymunk's private cffi layer; it checks pymunk's version).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import pymunk
from numba import njit

from ..planners import rect_obstacles
from ..planners.checks import check_number
from ..planners.geometry import wrap_angle
from .config import check_no_tunnelling
from .lidar import build_bins, cast_rays_rotated, min_distance_to_rects, point_rect_distance
from .people import model as people_model
from .people.crowd import Crowd
from .people.motion import move_people, people_policy
from .people.orca import OrcaParams
from .people.params import SocialForceParams
from .physics import get_angle, get_velocity, set_velocity
from .walls import build_walls, merge_rectangles

__all__ = ["COLLISION_HUMAN", "COLLISION_ROBOT", "COLLISION_WALL", "World", "merge_rectangles"]

COLLISION_ROBOT = 1
COLLISION_WALL = 2
COLLISION_HUMAN = 3

#: shape-filter categories (bit masks) of the world's shapes
CATEGORY_WALL = 0b001
CATEGORY_HUMAN = 0b010
CATEGORY_ROBOT = 0b100

_CONTACT_MARGIN = 0.01  # m, slack of the contact-free test (see World.step)


# ------------------------------------------------------------- contact test
@njit(cache=True)
def _contact_free(x, y, rr, travel, margin, rects, bin_start, bin_items, geom, hs, motion, dt, rcol):
    """Whether no contact is possible this control step (conservative).

    True when no wall rectangle lies within ``rr + travel + margin`` of the robot centre and
    every person's surface stays farther than ``travel + margin`` given their straight-line
    motion (``motion`` rows ``x_old, y_old, vx, vy``) over ``dt``.
    """
    reach = rr + travel + margin
    bx0, by0, bs = geom[0], geom[1], geom[2]
    nx, ny = int(geom[3]), int(geom[4])
    ix0 = int(math.floor((x - reach - bx0) / bs))
    ix1 = int(math.floor((x + reach - bx0) / bs))
    iy0 = int(math.floor((y - reach - by0) / bs))
    iy1 = int(math.floor((y + reach - by0) / bs))
    if ix0 < 0 or iy0 < 0 or ix1 >= nx or iy1 >= ny:
        if min_distance_to_rects(x, y, rects) <= reach:
            return False
    else:
        for iy in range(iy0, iy1 + 1):
            for ix in range(ix0, ix1 + 1):
                k = iy * nx + ix
                for q in range(bin_start[k], bin_start[k + 1]):
                    i = bin_items[q]
                    if point_rect_distance(x, y, rects[i, 0], rects[i, 1], rects[i, 2], rects[i, 3]) <= reach:
                        return False
    for j in range(motion.shape[0]):
        d = math.sqrt((x - motion[j, 0]) ** 2 + (y - motion[j, 1]) ** 2)
        disp = math.sqrt(motion[j, 2] ** 2 + motion[j, 3] ** 2) * dt
        if d - rr - hs[j, rcol] <= travel + disp + margin:
            return False
    return True


def _check_arguments(grid, positive: dict, integers: dict) -> None:
    """Raise unless ``grid`` looks like an OccupancyGrid, ``positive`` values are numbers > 0,
    ``integers`` integers >= 1 (``check_number``) and the robot cannot tunnel (``check_no_tunnelling``)."""
    for name in ("occupied", "resolution", "origin"):
        if not hasattr(grid, name):
            raise TypeError(f"grid must be an OccupancyGrid (missing attribute {name!r}), got {type(grid)}")
    for name, val in positive.items():
        check_number(name, val, minimum=0, strict=True)
    for name, val in integers.items():
        check_number(name, val, minimum=1, integer=True)
    check_no_tunnelling(positive["v_max"], positive["dt"], integers["substeps"], positive["robot_radius"])


# ------------------------------------------------------------------- the world
class World:
    """The pymunk lab world (see the module docstring).

    Args:
        grid: an :class:`~astarlab.planners.OccupancyGrid` (anything with ``occupied``,
            ``resolution``, ``origin``).
        robot_radius: robot disc radius (m).
        dt: control period (s).
        substeps: physics (pymunk) steps per control period.
        human_substeps: social-force integration steps per control period.
        v_max, w_max: speed limits (m/s, rad/s).
        a_max, alpha_max: acceleration limits (m/s^2, rad/s^2).
        human_radius: people's disc radius (m).
        humans_react_to_robot: whether the social force includes the robot.
        social_force: :class:`~astarlab.envs.people.params.SocialForceParams` or a dict of overrides.
        human_policy: how people move: ``"social_force"`` or ``"orca"`` (:mod:`.people.orca`).
        orca: :class:`~astarlab.envs.people.orca.OrcaParams` or a dict of overrides (``"orca"``).
        bin_size: side (m) of the lidar's acceleration cells; ``None`` picks
            ``max(0.5, 4 * resolution)``.
        boundary_thickness: thickness (m) of the walls added around the map.
        always_velocity_func: run the robot's ``velocity_func`` in every substep even when
            no contact is possible (slower; the trajectories are identical).
    """

    def __init__(
        self,
        grid,
        *,
        robot_radius: float = 0.2,
        dt: float = 0.1,
        substeps: int = 10,
        human_substeps: int = 2,
        v_max: float = 0.5,
        w_max: float = 1.0,
        a_max: float = 1.0,
        alpha_max: float = 3.0,
        human_radius: float = 0.25,
        humans_react_to_robot: bool = True,
        social_force: SocialForceParams | dict | None = None,
        human_policy: str = "social_force",
        orca: OrcaParams | dict | None = None,
        bin_size: float | None = None,
        boundary_thickness: float = 0.5,
        always_velocity_func: bool = False,
    ):
        positive = dict(robot_radius=robot_radius, dt=dt, v_max=v_max, w_max=w_max, a_max=a_max)
        positive.update(alpha_max=alpha_max, human_radius=human_radius, boundary_thickness=boundary_thickness)
        _check_arguments(grid, positive, {"substeps": substeps, "human_substeps": human_substeps})
        self.grid = grid
        self.robot_radius = float(robot_radius)
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.human_substeps = int(human_substeps)
        self.v_max, self.w_max = float(v_max), float(w_max)
        self.a_max, self.alpha_max = float(a_max), float(alpha_max)
        self.human_radius = float(human_radius)
        self.humans_react_to_robot = bool(humans_react_to_robot)
        self.always_velocity_func = bool(always_velocity_func)
        self.social_force = SocialForceParams.from_any(social_force)
        self.social_force.validate()
        self.sf_packed = self.social_force.packed(self.humans_react_to_robot)
        self.human_policy, self.orca, self.orca_packed = people_policy(human_policy, orca)

        self._build_static(grid, float(boundary_thickness), bin_size)
        x0, x1, y0, y1 = self.extent

        # dynamic state (filled by reset)
        self._at_rest()
        self._vf_on = True
        self.no_motion = np.zeros((0, 4))
        self._pose = (0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0)
        self.crowd = Crowd(
            grid, self.human_radius, self.social_force, self.humans_react_to_robot, self.robot_radius
        )
        self.crowd.set_humans([], self.rects)
        self.rng = np.random.default_rng(0)
        self.route_fn = None
        self._beam_cache = None
        self.space = None
        self.robot_body = None
        self.robot_shape = None
        self.human_bodies = []

    def _build_static(self, grid, t: float, bin_size: float | None) -> None:
        """The static geometry (:func:`~.walls.build_walls`, boundary thickness ``t``), binned."""
        walls = build_walls(grid, t)
        self.cell_rects = walls.cell_rects
        self.extent = walls.extent
        self.obstacle_rects = walls.obstacle_rects
        self.rects = walls.rects
        if bin_size is None:
            bin_size = max(0.5, 4.0 * float(grid.resolution))
        x0, x1, y0, y1 = self.extent
        self.bins = build_bins(self.rects, (x0 - t, y0 - t, x1 + t, y1 + t), bin_size)
        self.orca_obstacles = rect_obstacles(self.rects)  # the walls as ORCA polygons

    # ------------------------------------------------------------ public state
    @property
    def robot_pose(self) -> tuple[float, float, float]:
        """``(x, y, theta)``, theta wrapped to ``[-pi, pi)``."""
        return self._pose

    @property
    def robot_velocity(self) -> tuple[float, float]:
        """The rate-limited command ``(v, w)`` being executed."""
        return (self._v, self._w)

    @property
    def human_positions(self) -> np.ndarray:
        """``(H, 2)`` centres (a copy)."""
        return self.crowd.hs[:, 0:2].copy()

    @property
    def human_velocities(self) -> np.ndarray:
        """``(H, 2)`` velocities (a copy)."""
        return self.crowd.hs[:, 2:4].copy()

    @property
    def human_radii(self) -> np.ndarray:
        """``(H,)`` radii (a copy)."""
        return self.crowd.hs[:, 4].copy()

    @property
    def num_humans(self) -> int:
        return self.crowd.hs.shape[0]

    @property
    def human_routes(self) -> list[np.ndarray]:
        """Each person's current route (``(K, 2)`` waypoints; copies)."""
        return [r.copy() for r in self.crowd.routes]

    @property
    def num_static_shapes(self) -> int:
        """Static pymunk shapes (merged rectangles + 4 boundary walls)."""
        return self.rects.shape[0]

    @property
    def human_waypoint_index(self) -> np.ndarray:
        """Index of each person's current target waypoint within its route (a copy)."""
        return self.crowd.hi[:, people_model.HI_WP].copy()

    # ------------------------------------------------------------------ reset
    def reset(
        self,
        start_pose: Sequence[float],
        humans: Sequence = (),
        rng: np.random.Generator | None = None,
        *,
        route_fn: Callable[[int, np.ndarray, np.random.Generator], np.ndarray] | None = None,
    ) -> None:
        """Start an episode: robot at ``start_pose = (x, y, theta)`` at rest, people at their routes' starts.

        Args:
            start_pose: robot pose; must be inside the map and clear of obstacles.
            humans: :class:`~astarlab.envs.scenarios.HumanSpec` objects (anything with
                ``route``, ``speed``, ``behaviour``, ``loop`` and optionally ``start_delay``).
            rng: the episode's generator (handed to ``route_fn``).
            route_fn: optional ``route_fn(i, position, rng) -> (K, 2) waypoints`` giving a
                "random" walker a new route when it finishes one. Without it such a walker
                walks its route back (reversed), which stays in the route's free space.
        """
        pose = [float(v) for v in start_pose]
        if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
            raise ValueError(f"start_pose must be three finite numbers (x, y, theta), got {start_pose!r}")
        x, y, th = pose
        x0, x1, y0, y1 = self.extent
        if not (x0 < x < x1 and y0 < y < y1):
            raise ValueError(f"start pose ({x}, {y}) lies outside the map [{x0}, {x1}] x [{y0}, {y1}]")
        clearance = float(min_distance_to_rects(x, y, self.rects)) - self.robot_radius
        if clearance < -1e-9:
            raise ValueError(
                f"start pose ({x}, {y}) overlaps an obstacle: the robot (radius {self.robot_radius} m) "
                f"penetrates it by {-clearance:.4f} m"
            )
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.route_fn = route_fn
        self.crowd.set_humans(list(humans), self.rects)
        self._at_rest()
        self._build_space(x, y, th)
        self._update_pose()

    def _at_rest(self) -> None:
        """Zero command, clock and collision flags (the start of an episode)."""
        self._v = 0.0
        self._w = 0.0
        self._vxy = (0.0, 0.0)
        self.time = 0.0
        self.steps = 0
        self.collided_obstacle = False
        self.collided_human = False

    # ------------------------------------------------------------ pymunk space
    def _build_space(self, x: float, y: float, th: float) -> None:
        space = pymunk.Space()
        space.collision_slop = 0.001
        space.iterations = 10
        static = space.static_body
        # people are kinematic: they only need to meet the robot (pairs people-walls and
        # people-people are filtered out of the broad phase; the social force handles them)
        wall_filter = pymunk.ShapeFilter(
            categories=CATEGORY_WALL, mask=pymunk.ShapeFilter.ALL_MASKS() ^ CATEGORY_HUMAN
        )
        polys = []
        for xa, ya, xb, yb in self.rects.tolist():
            p = pymunk.Poly(static, [(xa, ya), (xb, ya), (xb, yb), (xa, yb)], radius=0.0)
            p.collision_type = COLLISION_WALL
            p.filter = wall_filter
            p.friction = 0.0
            p.elasticity = 0.0
            polys.append(p)
        space.add(*polys)

        body = pymunk.Body(1.0, math.inf, body_type=pymunk.Body.DYNAMIC)
        body.position = (x, y)
        body.angle = th
        body.velocity_func = self._robot_velocity_func
        self._vf_on = True
        shape = pymunk.Circle(body, self.robot_radius)
        shape.collision_type = COLLISION_ROBOT
        shape.filter = pymunk.ShapeFilter(categories=CATEGORY_ROBOT)
        shape.friction = 0.0
        shape.elasticity = 0.0
        space.add(body, shape)

        human_filter = pymunk.ShapeFilter(categories=CATEGORY_HUMAN, mask=CATEGORY_ROBOT)
        bodies = []
        for i in range(self.crowd.hs.shape[0]):
            hb = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            hb.position = (float(self.crowd.hs[i, 0]), float(self.crowd.hs[i, 1]))
            hs = pymunk.Circle(hb, float(self.crowd.hs[i, 4]))
            hs.collision_type = COLLISION_HUMAN
            hs.filter = human_filter
            hs.friction = 0.0
            hs.elasticity = 0.0
            space.add(hb, hs)
            bodies.append(hb)

        space.on_collision(COLLISION_ROBOT, COLLISION_WALL, pre_solve=self._on_robot_wall)
        space.on_collision(COLLISION_ROBOT, COLLISION_HUMAN, pre_solve=self._on_robot_human)
        self.space = space
        self.robot_body = body
        self.robot_shape = shape
        self.human_bodies = bodies

    def _robot_velocity_func(self, body, gravity, damping, dt) -> None:
        # pymunk's velocity callback: runs inside Space.step after collision detection and
        # before the contact solver, so contacts correct the commanded velocity.
        # (set_velocity: what the Body.velocity setter does, see envs/physics.py)
        set_velocity(body, self._vxy)

    def _on_robot_wall(self, arbiter, space, data) -> None:
        self.collided_obstacle = True

    def _on_robot_human(self, arbiter, space, data) -> None:
        self.collided_human = True

    def _update_pose(self) -> None:
        p = self.robot_body.position
        a = self.robot_body.angle
        a = wrap_angle(a)
        self._pose = (float(p.x), float(p.y), a)

    # -------------------------------------------------------------------- step
    def step(self, v_cmd: float, w_cmd: float) -> None:
        """Advance one control period ``dt`` with the command ``(v_cmd, w_cmd)``.

        The command is clipped to the speed limits, then rate-limited by ``a_max`` and
        ``alpha_max``; people move (:func:`~.people.motion.move_people`); pymunk runs ``substeps``
        steps. The collision flags describe contacts during this step only.
        """
        v_cmd = float(v_cmd)
        w_cmd = float(w_cmd)
        if not (math.isfinite(v_cmd) and math.isfinite(w_cmd)):
            raise ValueError(f"command must be finite, got v={v_cmd!r}, w={w_cmd!r}")
        if self.space is None:
            raise RuntimeError("World.step called before World.reset")
        dt = self.dt
        v_cmd = min(max(v_cmd, -self.v_max), self.v_max)
        w_cmd = min(max(w_cmd, -self.w_max), self.w_max)
        dv = self.a_max * dt
        dw = self.alpha_max * dt
        self._v = min(max(v_cmd, self._v - dv), self._v + dv)
        self._w = min(max(w_cmd, self._w - dw), self._w + dw)
        self.collided_obstacle = False
        self.collided_human = False

        # drive along the chord of this step's arc: heading + w dt / 2
        body = self.robot_body
        th_mid = get_angle(body) + 0.5 * self._w * dt
        self._vxy = (self._v * math.cos(th_mid), self._v * math.sin(th_mid))

        motion, nfin = move_people(self, dt)
        body.angular_velocity = self._w
        h = dt / self.substeps
        step = self.space.step

        # Fast path: when no contact is possible during this step, the velocity callback
        # would only rewrite the same velocity after the first substep, so the velocity is
        # written directly at that point instead (same trajectory, no Python callback per
        # substep). Near walls or people every substep runs the velocity_func.
        free = not self.always_velocity_func and self._no_contact_possible(body, motion, dt)
        if free:
            if self._vf_on:
                body.velocity_func = pymunk.Body.update_velocity
                self._vf_on = False
            step(h)
            set_velocity(body, self._vxy)
            for _ in range(self.substeps - 1):
                step(h)
        else:
            if not self._vf_on:
                body.velocity_func = self._robot_velocity_func
                self._vf_on = True
            for _ in range(self.substeps):
                step(h)
        self.steps += 1
        self.time = self.steps * dt
        self._update_pose()
        if nfin:
            self.crowd.renew_routes(self.time, self._pose, self.rng, self.route_fn)

    def _no_contact_possible(self, body, motion, dt: float) -> bool:
        """:func:`_contact_free` for this step (robot travel: the larger of its speed and the command's)."""
        vb = get_velocity(body)
        travel = max(math.hypot(vb.x, vb.y), abs(self._v)) * dt
        x, y, _ = self._pose
        return _contact_free(
            x,
            y,
            self.robot_radius,
            travel,
            _CONTACT_MARGIN,
            self.rects,
            self.bins.start,
            self.bins.items,
            self.bins.geom,
            self.crowd.hs,
            motion,
            dt,
            people_model.HS_R,
        )

    def orca_robot_state(self) -> np.ndarray:
        """``x, y, vx, vy, radius`` of the robot as the ORCA people see it (the commanded velocity)."""
        x, y, _ = self._pose
        return np.array([x, y, self._vxy[0], self._vxy[1], self.robot_radius])

    @property
    def router(self):
        """The people's :class:`~.people.router.PeopleRouter` for this map (built on first use)."""
        return self.crowd.router

    # ----------------------------------------------------------------- sensing
    def lidar(self, angles: np.ndarray, range_min: float = 0.12, range_max: float = 8.0) -> np.ndarray:
        """Exact ranges (m) of the beams ``angles`` (robot frame, rad) from the robot centre.

        No return reads ``range_max``; closer than ``range_min`` reads ``range_min``.
        Sees walls (merged rectangles and the map boundary) and people. The beams' cosines
        and sines are cached between calls with the same angles.
        """
        cache = self._beam_cache
        if not (
            cache is not None
            and cache[0] is angles
            and isinstance(angles, np.ndarray)
            and cache[1] == angles.tobytes()
        ):
            a = np.array(angles, dtype=np.float64).ravel()
            raw = angles.tobytes() if isinstance(angles, np.ndarray) else None
            cache = self._beam_cache = (angles, raw, np.cos(a), np.sin(a))
        x, y, th = self._pose
        return cast_rays_rotated(
            x,
            y,
            math.cos(th),
            math.sin(th),
            cache[2],
            cache[3],
            float(range_min),
            float(range_max),
            self.rects,
            self.bins.start,
            self.bins.items,
            self.bins.geom,
            self.crowd.hs,
            people_model.HS_R,
        )

    def lidar_reference(
        self, angles: np.ndarray, range_min: float = 0.12, range_max: float = 8.0
    ) -> np.ndarray:
        """The same scan as :meth:`lidar` through pymunk's ``Space.segment_query_first`` (one call per ray).

        Slow; it is the independent reference for tests and the naive peer in benchmarks.
        Uses the pymunk bodies' positions.
        """
        x, y, th = self._pose
        filt = pymunk.ShapeFilter(mask=pymunk.ShapeFilter.ALL_MASKS() ^ CATEGORY_ROBOT)
        out = np.empty(len(angles))
        for k, a in enumerate(np.asarray(angles, dtype=np.float64).tolist()):
            end = (x + range_max * math.cos(th + a), y + range_max * math.sin(th + a))
            q = self.space.segment_query_first((x, y), end, 0.0, filt)
            r = range_max if q is None else q.alpha * range_max
            out[k] = min(max(r, range_min), range_max)
        return out

    def nearest_obstacle_distance(self) -> float:
        """Distance (m) from the robot's surface to the nearest wall (negative when penetrating)."""
        x, y, _ = self._pose
        return float(min_distance_to_rects(x, y, self.rects)) - self.robot_radius

    def nearest_human_distance(self) -> float:
        """Distance (m) from the robot's surface to the nearest person's surface (``inf`` if none)."""
        hs = self.crowd.hs
        if hs.shape[0] == 0:
            return math.inf
        x, y, _ = self._pose
        d = np.hypot(hs[:, 0] - x, hs[:, 1] - y) - hs[:, 4] - self.robot_radius
        return float(d.min())
