"""Scenarios: seeded generators of a map, a robot start pose, a goal and people's routes.

Every scenario is a function of a :class:`numpy.random.Generator` and a config dict (the
env's config; only the keys in :data:`SCENARIO_DEFAULTS` are read), so the same seed
gives the same episode. :func:`make_scenario` is the one entry point:

* ``"lab"`` -- the paper's 10 m x 7 m laboratory (``envs/maps/lab.yaml``, written by
  ``scripts/make_lab.py``). Random start and goal, both free after inflating
  the map by ``robot_radius + safety_margin`` and in the same connected component, at
  least ``min_goal_distance`` apart (straight-line, hence also along the shortest path).
* ``"random"`` -- a procedural floor: a corridor with rooms on both sides, doors, and
  clutter (desks, shelves, pillars) that is only kept when it leaves every door
  reachable. Random start and goal as above.
* ``"crossing"`` -- the paper's Table 3 set-up: a 10 m x 6 m room, the robot drives 8 m
  along its middle and one person walks across its route. Five fixed variants
  (:data:`CROSSING_VARIANTS`, config ``crossing_variant`` 0..4, or ``None`` to draw one)
  differ in crossing angle, crossing point and timing; the room leaves space to avoid.
* ``"ros:<path to yaml>"`` -- any ROS ``map_server`` map; random reachable start and goal.
* ``"circle_crossing"`` / ``"square_crossing"`` -- CrowdNav's test scenarios (C. Chen, Y. Liu,
  S. Kreiss, A. Alahi, "Crowd-Robot Interaction", ICRA 2019; its ``crowd_sim.py``), re-implemented:
  an open square floor (:func:`~astarlab.envs.maps.open_map`, border walls 3 m and more beyond
  every start and goal, centred on the origin, so world coordinates are CrowdNav's), the robot
  starting at ``(0, -r)`` facing its goal ``(0, +r)`` with ``r = crowd_circle_radius`` (4 m).
  Circle crossing: each person starts at ``r (cos a, sin a)`` plus a uniform noise of
  ``+-v_pref / 2`` in x and in y (``a`` uniform) and walks to the antipodal point of that start.
  Square crossing: each person starts on a random side ``s`` (x in ``s [0, w/2]``, y in
  ``[-w/2, w/2]``, ``w = crowd_square_width``, 10 m) and walks to a uniform point of the other
  side. Both reject a start (and, in the square, a goal) closer than ``radius + other radius +
  0.2 m`` (CrowdNav's ``discomfort_dist``, :data:`CROWDNAV_DISCOMFORT_DIST`) to the robot's start
  or goal and to the people placed before (circle: their starts and goals; square: starts against
  starts, goals against goals), as CrowdNav does. Routes do not loop: a person stops at the goal
  (CrowdNav's test phase). :data:`SCENARIO_PRESETS` holds the CrowdNav defaults these scenarios
  bring (5 people of radius 0.3 m at 1 m/s, ORCA, ignoring the robot, 25 s): the env applies
  them to every key the user did not set (:func:`astarlab.envs.config.make_config`).

People (:class:`HumanSpec`): routes are planned by
:class:`~astarlab.envs.people.router.PeopleRouter` on a coarsened copy of the map inflated by
``human_radius``, keeping 0.3 m between a person and the walls where there is room (down
the middle of doors and narrow corridors), so nobody is routed into or along a wall;
random waypoints are drawn where that clearance exists. People walk in the robot's part of
the map: the largest part of their coarse grid inside the robot's free component (so a robot
starting in a pocket too narrow for people still meets the crowd on its way out). Spawn
points do not overlap each other and lie at least ``human_min_start_distance`` from the
robot's start; people who
stand still do so only where the robot can pass around them and away from the goal.
Behaviours:

* ``"crossing"`` -- walks back and forth across the robot's route (a line through a
  point of the robot's shortest route, roughly perpendicular to it);
* ``"random"`` -- walks a closed loop through random waypoints;
* ``"static"`` -- stands still.

``human_behaviour="mixed"`` draws each person's behaviour (crossing 40 %, random 40 %,
static 20 %). Preferred speeds are uniform in ``human_speed``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from .maps import crossing_map, free_components, grid_cache, inflated, lab_map, open_map, random_map, ros_map
from .people.spawn import BEHAVIOURS, HumanSpec, make_humans, polylines_cross

#: The paper's Table 2 start -> goal pairs in the lab frame, metres. Each point is free
#: after inflating the lab map by 0.2 m and by 0.3 m, and each pair is connected.
TABLE2_PAIRS: tuple[tuple[tuple[float, float], tuple[float, float]], ...] = (
    ((1.17, 0.34), (0.05, -2.88)),
    ((1.43, 0.06), (0.08, -2.79)),
    ((0.08, -2.97), (2.72, 3.82)),
    ((2.72, 3.82), (1.50, 0.19)),
    ((-0.28, -2.86), (-0.48, 3.78)),
)

__all__ = [
    "BEHAVIOURS",
    "CROSSING_VARIANTS",
    "CROWDNAV_DISCOMFORT_DIST",
    "CROWDNAV_PRESET",
    "HumanSpec",
    "SCENARIOS",
    "SCENARIO_DEFAULTS",
    "SCENARIO_PRESETS",
    "Scenario",
    "STANDING_ROUTES",
    "TABLE2_PAIRS",
    "crossing_map",
    "inflated",
    "lab_map",
    "make_scenario",
    "polylines_cross",
    "random_map",
    "scenario_names",
    "standing_person",
]

#: Config keys read by the scenario generators, with their defaults (the env's
#: :func:`~astarlab.envs.config.default_config` holds the same values).
SCENARIO_DEFAULTS: dict = {
    "robot_radius": 0.2,
    "safety_margin": 0.1,
    "min_goal_distance": 3.0,
    "num_humans": 5,
    "human_speed": (1.0, 1.3),
    "human_radius": 0.25,
    "human_behaviour": "mixed",
    "human_min_start_distance": 1.5,
    "crossing_variant": None,
    "v_max": 0.5,
    "crowd_circle_radius": 4.0,
    "crowd_square_width": 10.0,
}

#: CrowdNav's discomfort distance (m, surface to surface): its people are placed at least this far
#: apart, and from the robot's start and goal, beyond touching.
CROWDNAV_DISCOMFORT_DIST = 0.2
#: CrowdNav's defaults (its ``env.config``: ``human_num = 5``, humans ``radius = 0.3``, ``v_pref = 1``,
#: ``policy = orca``, robot ``visible = false``, ``time_limit = 25``). The robot's own speed, radius and
#: goal tolerance are left to the env's defaults (the paper's robot: 0.5 m/s, 0.2 m); the ``crowdnav``
#: evaluation suite sets CrowdNav's robot (1 m/s, 0.3 m, reached within its radius) explicitly.
CROWDNAV_PRESET: dict = {
    "num_humans": 5,
    "human_radius": 0.3,
    "human_speed": (1.0, 1.0),
    "human_policy": "orca",
    "humans_react_to_robot": False,
    "max_episode_seconds": 25.0,
}
#: Config values a scenario brings: ``name -> {key: value}``, applied to each key the user did not set
#: (at make time and in ``reset(options=...)``; :func:`astarlab.envs.config.make_config`).
SCENARIO_PRESETS: dict = {"circle_crossing": CROWDNAV_PRESET, "square_crossing": CROWDNAV_PRESET}


# ----------------------------------------------------------------- data classes
@dataclass(eq=False)
class Scenario:
    """A map, the robot's start pose ``(x, y, theta)``, its goal ``(x, y)`` and the people.

    ``meta`` holds generator details (e.g. the crossing variant); it is informational.
    """

    name: str
    grid: object  # OccupancyGrid
    start: tuple[float, float, float]
    goal: tuple[float, float]
    humans: list[HumanSpec] = field(default_factory=list)
    meta: dict = field(default_factory=dict)


# ------------------------------------------------------------------ map caches
# lab_map, crossing_map and inflated live in astarlab.envs.maps; re-exported here.


# ------------------------------------------------------------------ utilities
def _cfg(config: dict | None, name: str = "") -> dict:
    """The generator's config: :data:`SCENARIO_DEFAULTS`, the scenario's preset for the keys
    ``config`` lacks, then ``config``'s keys (checked)."""
    cfg = dict(SCENARIO_DEFAULTS)
    preset = SCENARIO_PRESETS.get(name, {}) if isinstance(name, str) else {}
    cfg.update({k: v for k, v in preset.items() if k in cfg})
    if config:
        cfg.update({k: v for k, v in config.items() if k in SCENARIO_DEFAULTS})
    lo, hi = (float(v) for v in cfg["human_speed"])
    if not (0 < lo <= hi and math.isfinite(hi)):
        raise ValueError(
            f"human_speed must be a range (low, high) with 0 < low <= high, got {cfg['human_speed']}"
        )
    cfg["human_speed"] = (lo, hi)
    n = cfg["num_humans"]
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"num_humans must be an integer >= 0, got {n!r}")
    if cfg["human_behaviour"] not in (*BEHAVIOURS, "mixed"):
        raise ValueError(
            f"human_behaviour must be one of {(*BEHAVIOURS, 'mixed')}, got {cfg['human_behaviour']!r}"
        )
    for key in ("robot_radius", "human_radius", "crowd_circle_radius", "crowd_square_width"):
        if not float(cfg[key]) > 0:
            raise ValueError(f"{key} must be > 0 m, got {cfg[key]!r}")
    for key in ("safety_margin", "min_goal_distance", "human_min_start_distance"):
        if not float(cfg[key]) >= 0:
            raise ValueError(f"{key} must be >= 0 m, got {cfg[key]!r}")
    return cfg


def _world_cell(grid, xy) -> tuple[int, int]:
    r, c = grid.world_to_cell(np.asarray(xy, dtype=float)[:2])
    return int(r), int(c)


def check_point(grid, xy, radius: float, what: str) -> tuple[int, int]:
    """Raise ``ValueError`` unless ``xy`` lies in the map and is free after inflation by ``radius``."""
    xy = np.asarray(xy, dtype=float)
    if xy.shape[0] < 2 or not np.isfinite(xy[:2]).all():
        raise ValueError(f"{what} must be finite coordinates (x, y), got {xy.tolist()}")
    cell = _world_cell(grid, xy)
    if not grid.in_bounds(cell):
        xmin, xmax, ymin, ymax = grid.extent
        raise ValueError(
            f"{what} ({xy[0]:.3f}, {xy[1]:.3f}) lies outside the map "
            f"(x in [{xmin:.3f}, {xmax:.3f}], y in [{ymin:.3f}, {ymax:.3f}])"
        )
    if grid.occupied[cell]:
        raise ValueError(f"{what} ({xy[0]:.3f}, {xy[1]:.3f}) lies inside an obstacle (cell {cell})")
    if inflated(grid, radius).occupied[cell]:
        raise ValueError(
            f"{what} ({xy[0]:.3f}, {xy[1]:.3f}) is closer than {radius:.3f} m to an obstacle "
            f"(not free after inflation by the robot radius)"
        )
    return cell


def _sample_start_goal(grid, rng, cfg, name: str, start=None, goal=None):
    """Start pose and goal: free after inflation by robot_radius + safety_margin, same
    4-connected component, straight-line distance >= min_goal_distance (else the farther
    half of the component; with a ``UserWarning`` when the whole component is smaller than
    min_goal_distance). A given ``start`` or ``goal`` is kept and the other drawn in its
    component."""
    radius = float(cfg["robot_radius"]) + float(cfg["safety_margin"])
    labels, sizes = free_components(grid, radius)
    if sizes.max(initial=0) == 0:
        raise ValueError(
            f"scenario {name!r}: no free cell after inflating the map by {radius:.2f} m "
            f"(robot_radius + safety_margin)"
        )
    comp = int(np.argmax(sizes))
    fixed = goal if goal is not None else start
    if fixed is not None:
        cell = _world_cell(grid, fixed)
        if grid.in_bounds(cell) and labels[cell] > 0:
            comp = int(labels[cell])
    pts = _component_points(grid, radius, comp)
    if goal is None and start is None:
        goal = pts[int(rng.integers(len(pts)))]
    anchor = np.asarray(goal if goal is not None else start, dtype=float)[:2]
    want = float(cfg["min_goal_distance"])
    other = None
    for _ in range(4):  # rejection sampling in batches; exact fallback below
        idx = rng.integers(len(pts), size=64)
        d = np.hypot(pts[idx, 0] - anchor[0], pts[idx, 1] - anchor[1])
        hit = np.flatnonzero(d >= want)
        if hit.size:
            other = pts[int(idx[hit[0]])]
            break
    if other is None:
        d = np.hypot(pts[:, 0] - anchor[0], pts[:, 1] - anchor[1])
        ok = np.flatnonzero(d >= want)
        if ok.size == 0:  # the component is small: take the farther half of its cells
            span = float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
            if span < want:  # no two points of the component are that far apart
                warnings.warn(
                    f"scenario {name!r}: min_goal_distance={want:g} m exceeds the robot's part of "
                    f"the map (its free cells span {span:.2f} m); drew the other end of the "
                    f"episode from the farther half of it instead",
                    UserWarning,
                    stacklevel=4,
                )
            ok = np.flatnonzero(d >= 0.5 * d.max())
        other = pts[int(ok[rng.integers(ok.size)])]
    if start is None:
        theta = float(rng.uniform(-math.pi, math.pi))
        start = (float(other[0]), float(other[1]), theta)
    else:
        goal = (float(other[0]), float(other[1]))
    return start, (float(goal[0]), float(goal[1]))


def _component_points(grid, radius: float, comp: int) -> np.ndarray:
    """World centres of the cells of component ``comp`` (cached)."""
    c = grid_cache(grid)
    key = ("points", round(float(radius), 9), comp)
    if key not in c:
        labels, _ = free_components(grid, radius)
        c[key] = grid.cell_to_world(np.argwhere(labels == comp))
    return c[key]


# ------------------------------------------------------------------ scenarios
def _scenario_from_map(name, grid, rng, cfg, start, goal) -> Scenario:
    radius = float(cfg["robot_radius"])
    start = None if start is None else _as_pose(start)
    goal = None if goal is None else _as_xy(goal)
    if start is None or goal is None:
        start, goal = _sample_start_goal(grid, rng, cfg, name, start, goal)
    start, goal = _check_start_goal(grid, start, goal, radius)
    humans = make_humans(grid, rng, cfg, start, goal)
    return Scenario(name, grid, start, goal, humans)


def _as_pose(start) -> tuple[float, float, float]:
    try:
        v = tuple(float(t) for t in np.asarray(start, dtype=float).ravel())
    except (TypeError, ValueError):
        raise ValueError(f"start must be a pose (x, y, theta), got {start!r}") from None
    if len(v) == 2:
        v = (*v, 0.0)
    if len(v) != 3 or not all(math.isfinite(t) for t in v):
        raise ValueError(f"start must be a finite pose (x, y, theta), got {start!r}")
    return v


def _as_xy(goal) -> tuple[float, float]:
    try:
        v = tuple(float(t) for t in np.asarray(goal, dtype=float).ravel())
    except (TypeError, ValueError):
        raise ValueError(f"goal must be coordinates (x, y), got {goal!r}") from None
    if len(v) != 2 or not all(math.isfinite(t) for t in v):
        raise ValueError(f"goal must be finite coordinates (x, y), got {goal!r}")
    return v


def _check_start_goal(grid, start, goal, radius):
    start, goal = _as_pose(start), _as_xy(goal)
    check_point(grid, start, radius, "start")
    check_point(grid, goal, radius, "goal")
    return start, goal


def _lab(rng, cfg, start=None, goal=None) -> Scenario:
    return _scenario_from_map("lab", lab_map(), rng, cfg, start, goal)


def _ros(path: str):
    def make(rng, cfg, start=None, goal=None) -> Scenario:
        return _scenario_from_map(f"ros:{path}", ros_map(path), rng, cfg, start, goal)

    return make


# ---- "random": corridor + rooms + clutter
# random_map lives in astarlab.envs.maps; re-exported here.


def _random(rng, cfg, start=None, goal=None) -> Scenario:
    grid = random_map(rng, float(cfg["robot_radius"]), float(cfg["safety_margin"]))
    return _scenario_from_map("random", grid, rng, cfg, start, goal)


# ---- "crossing": the paper's Table 3 set-up
#: The five crossing variants: the person's walking direction (degrees, CCW from the
#: robot's heading +x), the crossing point's x on the robot's route (y = 0), and the
#: person's arrival there relative to the robot's (s; < 0 = before the robot).
CROSSING_VARIANTS: tuple[dict, ...] = (
    {"angle_deg": 90.0, "cross_x": 0.0, "dt": 0.0},  # from the right, perpendicular, head-on in time
    {"angle_deg": -90.0, "cross_x": 1.0, "dt": 0.0},  # from the left, perpendicular, later on the route
    {"angle_deg": 135.0, "cross_x": 0.0, "dt": 0.0},  # oblique, against the robot's direction
    {"angle_deg": 45.0, "cross_x": 0.5, "dt": 0.0},  # oblique, with the robot's direction
    {"angle_deg": 90.0, "cross_x": -0.5, "dt": -1.5},  # perpendicular, person slightly ahead of the robot
)
CROSSING_START = (-4.0, 0.0, 0.0)
#: Table 3 as the paper ran it (its Figs. 11-12): a person *standing* in the robot's way.
#: Five straight start -> goal routes through the crossing room, fixed by one rule before any
#: run: each keeps at least 0.4 m from every static obstacle, and the person stands on the
#: route at its midpoint (:func:`standing_person`). Metres, crossing-room frame.
STANDING_ROUTES: tuple[tuple[tuple[float, float], tuple[float, float]], ...] = (
    ((-4.0, 0.0), (4.0, 0.0)),  # west -> east along the room's axis
    ((4.0, -1.0), (-4.0, -1.0)),  # east -> west, south of the axis
    ((0.0, -2.3), (0.0, 2.3)),  # south -> north across the room
    ((-3.5, 1.8), (3.5, -1.8)),  # north-west -> south-east diagonal
    ((-2.0, -2.2), (2.0, 2.2)),  # south-west -> north-east diagonal
)
CROSSING_GOAL = (4.0, 0.0)


def _crossing(rng, cfg, start=None, goal=None) -> Scenario:
    grid = crossing_map()
    variant = cfg["crossing_variant"]
    if variant is None:
        variant = int(rng.integers(len(CROSSING_VARIANTS)))
    if (
        isinstance(variant, bool)
        or not isinstance(variant, (int, np.integer))
        or not (0 <= variant < len(CROSSING_VARIANTS))
    ):
        raise ValueError(f"crossing_variant must be None or an integer 0..4, got {variant!r}")
    variant = int(variant)
    v = CROSSING_VARIANTS[variant]
    start = CROSSING_START if start is None else start
    goal = CROSSING_GOAL if goal is None else goal
    start, goal = _check_start_goal(grid, start, goal, float(cfg["robot_radius"]))
    ang = math.radians(v["angle_deg"])
    d = np.array([math.cos(ang), math.sin(ang)])
    c = np.array([v["cross_x"], 0.0])
    half = 2.2 / abs(math.sin(ang))  # the person starts and ends 2.2 m off the route
    p, q = c - half * d, c + half * d
    lo, hi = cfg["human_speed"]
    speed = 0.5 * (lo + hi)
    v_max = float(cfg.get("v_max", 0.5))
    t_robot = math.hypot(c[0] - start[0], c[1] - start[1]) / v_max + 0.5  # + accelerating
    delay = max(0.0, t_robot + v["dt"] - half / speed)
    human = HumanSpec(np.stack([p, q]), speed, "crossing", loop=False, start_delay=round(delay, 6))
    return Scenario("crossing", grid, start, goal, [human], meta={"crossing_variant": variant})


def standing_person(route: int) -> tuple[tuple[float, float, float], tuple[float, float], list[HumanSpec]]:
    """Reset options of the standing-person set-up ``route`` (0..4 of :data:`STANDING_ROUTES`).

    Returns ``(start pose heading to the goal, goal, [one static person at the route's
    midpoint])``, for ``env.reset(options={"start": ..., "goal": ..., "humans": ...})`` in the
    ``"crossing"`` scenario.
    """
    n = len(STANDING_ROUTES)
    if isinstance(route, bool) or not isinstance(route, (int, np.integer)) or not 0 <= route < n:
        raise ValueError(f"standing route must be an integer 0..{n - 1}, got {route!r}")
    (sx, sy), (gx, gy) = STANDING_ROUTES[int(route)]
    mid = np.array([[(sx + gx) / 2.0, (sy + gy) / 2.0]])
    return (sx, sy, math.atan2(gy - sy, gx - sx)), (gx, gy), [HumanSpec(mid, 0.0, "static", loop=False)]


# ---- "circle_crossing", "square_crossing": CrowdNav's test scenarios
#: candidates drawn per person before giving up (the env then warns that fewer people fit)
CROWDNAV_MAX_TRIES = 2000


def _crowdnav_map(cfg, start, goal, square: bool):
    """The open floor covering the robot's start and goal and the people's starts and goals (the
    circle with its noise band, or the square), with 3 m to spare."""
    r = float(cfg["crowd_circle_radius"])
    people = 0.5 * float(cfg["crowd_square_width"]) if square else r + 0.5 * float(cfg["human_speed"][1])
    far = max(people, *(abs(float(v)) for v in (*start[:2], *goal[:2])))
    return open_map(far + 3.0)


def _crowdnav_start_goal(cfg, start, goal):
    r = float(cfg["crowd_circle_radius"])
    start = (0.0, -r, math.pi / 2) if start is None else _as_pose(start)
    goal = (0.0, r) if goal is None else _as_xy(goal)
    return start, goal


def _first_clear(cand: np.ndarray, pts: np.ndarray, gap: np.ndarray) -> int:
    """Index of the first candidate row at least ``gap[j]`` from every ``pts[j]`` (-1 if none)."""
    if len(pts) == 0:
        return 0 if len(cand) else -1
    d = np.hypot(cand[:, None, 0] - pts[None, :, 0], cand[:, None, 1] - pts[None, :, 1])
    ok = np.flatnonzero((d >= gap[None, :]).all(axis=1))
    return int(ok[0]) if ok.size else -1


def _draw_until_clear(rng, draw, pts: np.ndarray, gap: np.ndarray):
    """CrowdNav's rejection loop: ``draw(rng)`` candidates one at a time (the generator is consumed
    exactly as CrowdNav's loop consumes it) until one is clear of ``pts`` by ``gap``; None after
    :data:`CROWDNAV_MAX_TRIES`."""
    for _ in range(CROWDNAV_MAX_TRIES):
        p = draw(rng)
        if _first_clear(p[None, :], pts, gap) == 0:
            return p
    return None


def _crowdnav_people(rng, cfg, start, goal, square: bool) -> list[HumanSpec]:
    """People placed by CrowdNav's ``generate_circle_crossing_human`` / ``generate_square_crossing_human``
    rules (module docstring); each one's speed is drawn first, uniform in ``human_speed``."""
    r, w = float(cfg["crowd_circle_radius"]), float(cfg["crowd_square_width"])
    hr, rr = float(cfg["human_radius"]), float(cfg["robot_radius"])
    lo, hi = cfg["human_speed"]
    disc = CROWDNAV_DISCOMFORT_DIST
    starts, goals = [np.array(start[:2], dtype=float)], [np.array(goal[:2], dtype=float)]
    radii = [rr]
    humans: list[HumanSpec] = []
    for _ in range(int(cfg["num_humans"])):
        v = float(rng.uniform(lo, hi))
        gap = hr + np.array(radii) + disc
        if square:
            sign = -1.0 if rng.random() > 0.5 else 1.0
            p = _draw_until_clear(rng, lambda g, s=sign: np.array([g.random() * w * 0.5 * s,
                                                                  (g.random() - 0.5) * w]),
                                  np.array(starts), gap)  # fmt: skip
            q = None if p is None else _draw_until_clear(
                rng, lambda g, s=sign: np.array([g.random() * w * 0.5 * -s, (g.random() - 0.5) * w]),
                np.array(goals), gap)  # fmt: skip
        else:
            def on_circle(g, v=v):
                a = g.random() * 2.0 * math.pi
                nx, ny = (g.random() - 0.5) * v, (g.random() - 0.5) * v
                return np.array([r * math.cos(a) + nx, r * math.sin(a) + ny])

            p = _draw_until_clear(rng, on_circle, np.concatenate([starts, goals]), np.tile(gap, 2))
            q = None if p is None else -p
        if p is None or q is None:
            break  # no room: fewer people (the env warns)
        humans.append(HumanSpec(np.stack([p, q]), v, "crossing", loop=False))
        starts.append(p)
        goals.append(q)
        radii.append(hr)
    return humans


def _crowdnav(name: str, square: bool):
    def make(rng, cfg, start=None, goal=None) -> Scenario:
        start, goal = _crowdnav_start_goal(cfg, start, goal)
        grid = _crowdnav_map(cfg, start, goal, square)
        start, goal = _check_start_goal(grid, start, goal, float(cfg["robot_radius"]))
        humans = _crowdnav_people(rng, cfg, start, goal, square)
        meta = {"crowd_circle_radius": float(cfg["crowd_circle_radius"])}
        if square:
            meta["crowd_square_width"] = float(cfg["crowd_square_width"])
        return Scenario(name, grid, start, goal, humans, meta=meta)

    make.__name__ = f"_{name}"
    return make


#: Named generators: ``name -> f(rng, config, start=None, goal=None) -> Scenario``.
#: ``"ros:<path to yaml>"`` is accepted by :func:`make_scenario` as well.
SCENARIOS: dict = {
    "lab": _lab,
    "random": _random,
    "crossing": _crossing,
    "circle_crossing": _crowdnav("circle_crossing", square=False),
    "square_crossing": _crowdnav("square_crossing", square=True),
}


def scenario_names() -> list[str]:
    return [*SCENARIOS, "ros:<path to map yaml>"]


def make_scenario(name: str, rng=None, config: dict | None = None, *, start=None, goal=None) -> Scenario:
    """Generate scenario ``name`` with ``rng`` (a :class:`numpy.random.Generator`).

    Args:
        name: ``"lab"``, ``"random"``, ``"crossing"``, ``"circle_crossing"``, ``"square_crossing"``
            or ``"ros:<path to map yaml>"``.
        rng: the generator (``None``: a fresh unseeded one).
        config: env config (keys of :data:`SCENARIO_DEFAULTS` are read, others ignored; a key it
            lacks takes the scenario's :data:`SCENARIO_PRESETS` value, else the default).
        start, goal: optional fixed start pose ``(x, y, theta)`` / goal ``(x, y)``; people
            are then placed with respect to them. Checked: inside the map, free after
            inflation by ``robot_radius``.

    Raises:
        ValueError: unknown name (the message lists the valid ones), unreadable map,
            bad config value, start or goal in a wall.
    """
    if rng is None:
        rng = np.random.default_rng()
    elif not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    cfg = _cfg(config, name)
    if not isinstance(name, str):
        raise ValueError(f"scenario must be a string, one of {scenario_names()}, got {name!r}")
    if name.startswith("ros:"):
        path = name[4:].strip()
        if not path:
            raise ValueError("scenario 'ros:' needs a map path: 'ros:/path/to/map.yaml'")
        gen = _ros(path)
    elif name in SCENARIOS:
        gen = SCENARIOS[name]
    else:
        raise ValueError(f"unknown scenario {name!r}; valid: {', '.join(scenario_names())}")
    return gen(rng, cfg, start=start, goal=goal)
