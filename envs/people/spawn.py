"""Spawning people for the scenarios: who walks where (:class:`HumanSpec`, :func:`make_humans`).

Routes are planned by :class:`~astarlab.envs.people.router.PeopleRouter` on a coarsened copy
of the map inflated by ``human_radius``, keeping 0.3 m between a person and the walls where
there is room (down the middle of doors and narrow corridors), so nobody is routed into or
along a wall; random waypoints are drawn where that clearance exists. Spawn points do not
overlap each other and lie at least ``human_min_start_distance`` from the robot's start;
people who stand still do so only where the robot can pass around them and away from the
goal. Behaviours (:data:`BEHAVIOURS`): ``"crossing"`` walks back and forth across the robot's
route, ``"random"`` a closed loop through random waypoints, ``"static"`` stands still;
``"mixed"`` draws one per person (crossing 40 %, random 40 %, static 20 %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..maps import free_components, grid_cache
from .crowd import BEHAVIOURS
from .params import MAX_HUMAN_SPEED
from .router import people_router

__all__ = [
    "BEHAVIOURS",
    "MIXED_P",
    "HumanMap",
    "HumanSpec",
    "closed_loop",
    "crossing_human",
    "human_map",
    "make_humans",
    "nearest_index",
    "point_on_polyline",
    "polylines_cross",
    "random_walker",
    "route_between",
]

MIXED_P = (0.4, 0.4, 0.2)  # crossing, random, static

@dataclass
class HumanSpec:
    """One person: a route of world waypoints, a preferred speed and a behaviour.

    Attributes:
        route: ``(K, 2)`` float64 waypoints, metres; the person starts at ``route[0]``.
            Looping routes produced here are closed (the last waypoint is ``route[0]``).
        speed: preferred walking speed, m/s (0 for ``"static"``).
        behaviour: ``"crossing"``, ``"random"`` or ``"static"``.
        loop: restart at ``route[0]`` after the last waypoint (else stop there).
        start_delay: simulated seconds the person stands still before walking.
    """

    route: np.ndarray
    speed: float
    behaviour: str = "random"
    loop: bool = True
    start_delay: float = 0.0

    def __post_init__(self) -> None:
        from astarlab.planners.checks import check_bool, check_number

        try:
            route = np.array(self.route, dtype=np.float64)
        except (TypeError, ValueError):
            msg = f"HumanSpec.route must be a (K, 2) array of waypoints, got {self.route!r}"
            raise ValueError(msg) from None
        if route.ndim == 1 and route.shape == (2,):
            route = route[None, :]
        if route.ndim != 2 or route.shape[1] != 2 or route.shape[0] == 0:
            raise ValueError(f"HumanSpec.route must be a (K, 2) array of waypoints, got shape {route.shape}")
        if not np.isfinite(route).all():
            raise ValueError("HumanSpec.route holds a non-finite waypoint")
        self.route = route
        if self.behaviour not in BEHAVIOURS:
            raise ValueError(f"HumanSpec.behaviour must be one of {BEHAVIOURS}, got {self.behaviour!r}")
        self.speed = check_number("HumanSpec.speed (m/s)", self.speed, minimum=0, maximum=MAX_HUMAN_SPEED)
        self.start_delay = check_number("HumanSpec.start_delay (s)", self.start_delay, minimum=0)
        self.loop = check_bool("HumanSpec.loop", self.loop)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, HumanSpec):
            return NotImplemented
        return (
            self.route.shape == other.route.shape
            and bool(np.array_equal(self.route, other.route))
            and self.speed == other.speed
            and self.behaviour == other.behaviour
            and self.loop == other.loop
            and self.start_delay == other.start_delay
        )


class HumanMap:
    """People's routing grid (:class:`~astarlab.envs.humans.PeopleRouter`, shared with the
    world's re-planning): a coarse cell is free iff all its fine cells are free after
    inflation by the human radius."""

    def __init__(self, grid, radius: float):
        r = self.router = people_router(grid, radius)
        self.k = r.k
        self.grid = r.grid
        self.labels, self.sizes = r.labels, r.sizes
        self.cells = r.cells  # (N, 2) free coarse cells
        self.points = r.points
        self.cell_labels = r.cell_labels
        self.gap = r.gap  # a person's wall gap at each point
        # clearance of each coarse free cell centre from the un-inflated map (for static people)
        self.clearance = r.gap + float(radius)


def human_map(grid, radius: float) -> HumanMap:
    c = grid_cache(grid)
    key = ("humans", round(float(radius), 9))
    if key not in c:
        c[key] = HumanMap(grid, radius)
    return c[key]


def route_between(hm: HumanMap, a_idx: int, b_idx: int) -> np.ndarray | None:
    """Waypoints (world) of a people's route (clear of walls) between two coarse free cells."""
    if a_idx == b_idx:
        return hm.points[[a_idx]]
    return hm.router.route_cells(hm.cells[a_idx], hm.cells[b_idx])


def nearest_index(points: np.ndarray, xy) -> int:
    d = (points[:, 0] - xy[0]) ** 2 + (points[:, 1] - xy[1]) ** 2
    return int(np.argmin(d))


def point_on_polyline(pts: np.ndarray, s: float):
    """Point and unit tangent at arc length ``s`` along a polyline."""
    seg = np.diff(pts, axis=0)
    lens = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1))
    t = 0.0 if lens[i] == 0 else (s - cum[i]) / lens[i]
    p = pts[i] + t * seg[i]
    tan = seg[i] / lens[i] if lens[i] > 0 else np.array([1.0, 0.0])
    return p, tan


def closed_loop(path: np.ndarray) -> np.ndarray:
    """``path`` followed by its reverse: a closed back-and-forth loop ending at path[0]."""
    if len(path) == 1:
        return path.copy()
    return np.concatenate([path, path[-2::-1]], axis=0)


def make_humans(grid, rng, cfg, start, goal, n: int | None = None) -> list[HumanSpec]:
    """People for the map-based scenarios (lab, random, ros)."""
    n = int(cfg["num_humans"]) if n is None else n
    if n == 0:
        return []
    hr = float(cfg["human_radius"])
    hm = human_map(grid, hr)
    if hm.cells.shape[0] == 0:
        return []
    region = _people_region(grid, hm, float(cfg["robot_radius"]), start)  # indices into hm.cells
    P = hm.points[region]
    roomy = region[hm.gap[region] >= hm.router.clearance - 1e-9]  # waypoints clear of walls
    if roomy.size == 0:
        roomy = region
    d_start = np.hypot(P[:, 0] - start[0], P[:, 1] - start[1])
    d_goal = np.hypot(P[:, 0] - goal[0], P[:, 1] - goal[1])
    rr = float(cfg["robot_radius"])
    avail = d_start >= max(float(cfg["human_min_start_distance"]), hr + rr + 0.1)
    # standing people: only where the robot passes around them (their disc, grown by the
    # robot radius, touches no grown wall: an isolated hole in configuration space) and
    # away from the goal
    avail_static = avail & (hm.clearance[region] >= hr + 2 * rr + 0.1) & (d_goal >= hr + rr + 0.6)
    lo, hi = cfg["human_speed"]
    behaviour = cfg["human_behaviour"]
    sep = 2 * hr + 0.2
    robot_path = None
    humans: list[HumanSpec] = []
    for _ in range(n):
        b = BEHAVIOURS[int(rng.choice(3, p=MIXED_P))] if behaviour == "mixed" else behaviour
        speed = float(rng.uniform(lo, hi))
        spec = None
        if b == "crossing":
            if robot_path is None:
                near_s, near_g = region[nearest_index(P, start)], region[nearest_index(P, goal)]
                robot_path = route_between(hm, near_s, near_g)
                if robot_path is None:
                    robot_path = np.zeros((0, 2))
            spec = crossing_human(hm, rng, robot_path, region, P, np.flatnonzero(avail), speed)
        if b == "static" and spec is None:
            cand = np.flatnonzero(avail_static)
            if cand.size:
                i = int(region[cand[rng.integers(cand.size)]])
                spec = HumanSpec(hm.points[[i]], 0.0, "static", loop=False)
        if spec is None:  # "random", or the fallback of the others
            spec = random_walker(hm, rng, region, roomy, np.flatnonzero(avail), speed)
            if spec is None:
                break  # no room left for another person
        humans.append(spec)
        s0 = spec.route[0]
        far = (P[:, 0] - s0[0]) ** 2 + (P[:, 1] - s0[1]) ** 2 >= sep * sep
        avail &= far
        avail_static &= far
    return humans


def _people_region(grid, hm, robot_radius: float, start) -> np.ndarray:
    """Indices into ``hm.cells`` of where people walk: the robot's part of the map.

    People walk in one connected part of their coarse grid (:class:`HumanMap`): of the parts
    that overlap the robot's free component (the map inflated by ``robot_radius``, the part
    holding the start), the one with the most cells in it -- so a robot starting in a pocket
    people cannot enter (a gap the 0.2 m robot passes and a 0.25 m person does not) still
    meets the crowd on its way out. Without such overlap (a start the robot's inflation
    blocks): the part of the free coarse cell nearest the start.
    """
    labels, _ = free_components(grid, robot_radius)
    cell = tuple(int(v) for v in grid.world_to_cell(np.asarray(start, dtype=float)[:2]))
    robot_comp = int(labels[cell]) if grid.in_bounds(cell) else 0
    if robot_comp > 0:
        fine = grid.world_to_cell(hm.points)
        fine = np.clip(fine, 0, np.array(labels.shape) - 1)
        inside = labels[fine[:, 0], fine[:, 1]] == robot_comp
        counts = np.bincount(hm.cell_labels[inside], minlength=int(hm.cell_labels.max()) + 1)
        counts[0] = 0
        if counts.max() > 0:
            return np.flatnonzero(hm.cell_labels == int(np.argmax(counts)))
    comp = int(hm.cell_labels[nearest_index(hm.points, start)])
    return np.flatnonzero(hm.cell_labels == comp)


def random_walker(hm, rng, region, roomy, cand, speed):
    """A person walking a closed loop from a random one of the spawn points ``region[cand]``
    through two random ``roomy`` waypoints (None if ``cand`` is empty)."""
    if cand.size == 0:
        return None
    cur = int(region[cand[rng.integers(cand.size)]])
    legs = [hm.points[[cur]]]
    for w in roomy[rng.integers(roomy.size, size=2)].tolist():
        leg = route_between(hm, cur, w)
        if leg is not None and len(leg) > 1:
            legs.append(leg[1:])
            cur = w
    return HumanSpec(closed_loop(np.concatenate(legs)), speed, "random", loop=True)


def crossing_human(hm, rng, robot_path, region, P, cand, speed):
    """A person walking back and forth across ``robot_path`` (None if none fits)."""
    if len(robot_path) < 2 or cand.size == 0:
        return None
    seg = np.diff(robot_path, axis=0)
    length = float(np.hypot(seg[:, 0], seg[:, 1]).sum())
    if length <= 0:
        return None
    Pc = P[cand]
    for _ in range(6):
        m, tan = point_on_polyline(robot_path, float(rng.uniform(0.25, 0.75)) * length)
        # across the route: the normal turned by up to +-30 degrees, either side
        ang = float(rng.uniform(-math.pi / 6, math.pi / 6)) + (math.pi if rng.random() < 0.5 else 0.0)
        base = math.atan2(tan[0], -tan[1]) + ang
        nrm = np.array([math.cos(base), math.sin(base)])
        p = m + nrm * float(rng.uniform(1.5, 3.0))
        q = m - nrm * float(rng.uniform(1.5, 3.0))
        a = int(region[cand[nearest_index(Pc, p)]])
        b = int(region[nearest_index(P, q)])
        if a == b:
            continue
        path = route_between(hm, a, b)
        if path is None or len(path) < 2 or not polylines_cross(path, robot_path):
            continue
        return HumanSpec(closed_loop(path), speed, "crossing", loop=True)
    return None


def polylines_cross(p: np.ndarray, q: np.ndarray) -> bool:
    """Whether polylines ``p`` and ``q`` (``N x 2``) intersect (touching counts)."""
    a1, a2 = p[:-1, None, :], p[1:, None, :]
    b1, b2 = q[None, :-1, :], q[None, 1:, :]

    def orient(o, a, b):
        ax, ay = a[..., 0] - o[..., 0], a[..., 1] - o[..., 1]
        return ax * (b[..., 1] - o[..., 1]) - ay * (b[..., 0] - o[..., 0])

    d1, d2 = orient(b1, b2, a1), orient(b1, b2, a2)
    d3, d4 = orient(a1, a2, b1), orient(a1, a2, b2)
    return bool(((d1 * d2 <= 0) & (d3 * d4 <= 0)).any())
