"""Trajectory metrics (definitions in :mod:`astarlab.evaluate`'s docstring and ``TABLES.md``): path
length, turns, cumulative turning, time near a person, SPL, the avoidance and detour windows, the
deviation from a straight line and the geodesic optimum."""

from __future__ import annotations

import math

import numpy as np

TURN_OMEGA_THRESHOLD = 0.2  # rad/s
TURN_MIN_ANGLE_DEG = 15.0
PROXIMITY_RADIUS = 0.45  # m, surface to surface
AVOID_TRIGGER_RANGE = 3.0  # m, centre to centre
AVOID_FRONT_DEG = 90.0
AVOID_GOAL_HEADING_DEG = 30.0
DETOUR_TOLERANCE = 0.1  # m: farther than this from the straight route counts as off it

# =============================================================================================== metrics
def wrap_angle(a):
    """:func:`astarlab.planners.geometry.wrap_angle` (imported on use: ``astarlab.planners`` loads numba,
    and ``import astarlab.evaluate`` stays cheap)."""
    from astarlab.planners.geometry import wrap_angle as wrap

    return wrap(a)



def path_length(xy) -> float:
    """Length of the polyline through the points ``xy`` (N x 2): the sum of consecutive distances."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return 0.0
    return float(np.sum(np.hypot(*np.diff(p, axis=0).T)))


def _step_durations(n_steps: int, times=None, dt: float = 0.1) -> np.ndarray:
    if times is None:
        return np.full(n_steps, float(dt))
    t = np.asarray(times, dtype=float)
    if len(t) != n_steps + 1:
        raise ValueError(f"times must have one entry per recorded state ({n_steps + 1}), got {len(t)}")
    return np.diff(t)


def turn_segments(
    theta,
    times=None,
    *,
    dt: float = 0.1,
    omega_threshold: float = TURN_OMEGA_THRESHOLD,
    min_angle_deg: float = TURN_MIN_ANGLE_DEG,
) -> list[tuple[int, int, float]]:
    """The turns of a recorded heading sequence (see :mod:`astarlab.evaluate`'s docstring for the definition).

    Args:
        theta: headings (rad) of the N+1 recorded states.
        times: their times (s); default ``k * dt``.
        omega_threshold: ``|omega|`` above which a step is turning (rad/s).
        min_angle_deg: a run of turning steps is a turn if its net heading change exceeds this.

    Returns:
        ``[(first_step, last_step, signed_angle_rad), ...]``; step ``k`` goes from state ``k`` to ``k+1``.
    """
    th = np.asarray(theta, dtype=float).ravel()
    if len(th) < 2:
        return []
    dth = wrap_angle(np.diff(th))
    dts = _step_durations(len(dth), times, dt)
    with np.errstate(divide="ignore", invalid="ignore"):
        omega = np.where(dts > 0, dth / dts, 0.0)
    sign = np.where(omega > omega_threshold, 1, np.where(omega < -omega_threshold, -1, 0))
    limit = math.radians(min_angle_deg)
    turns: list[tuple[int, int, float]] = []
    # Runs of equal non-zero sign: boundaries where the sign changes.
    change = np.flatnonzero(np.diff(sign)) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(sign)]])
    for s, e in zip(starts, ends):
        if sign[s] == 0:
            continue
        angle = float(np.sum(dth[s:e]))
        if abs(angle) > limit:
            turns.append((int(s), int(e - 1), angle))
    return turns


def count_turns(theta, times=None, **kwargs) -> int:
    """Number of turns (:func:`turn_segments`)."""
    return len(turn_segments(theta, times, **kwargs))


def cumulative_turning(theta) -> float:
    """Cumulative turning angle ``sum |wrap(theta_{k+1} - theta_k)|`` in radians."""
    th = np.asarray(theta, dtype=float).ravel()
    if len(th) < 2:
        return 0.0
    return float(np.sum(np.abs(wrap_angle(np.diff(th)))))


def time_within(distances, times=None, radius: float = PROXIMITY_RADIUS, *, dt: float = 0.1) -> float:
    """Duration of the steps that end closer than ``radius``: ``sum_k dt_k [d_{k+1} < radius]``.

    ``distances`` holds one value per recorded state (N+1, the first being the reset state, which
    takes no time); ``times`` their times (default ``k * dt``).
    """
    d = np.asarray(distances, dtype=float).ravel()
    if len(d) < 2:
        return 0.0
    dts = _step_durations(len(d) - 1, times, dt)
    return float(np.sum(dts[d[1:] < radius]))


def spl(success, optimal_length, driven_length) -> float:
    """Success weighted by (normalised inverse) path length: ``l*/max(l, l*)`` if success else 0."""
    if not success:
        return 0.0
    lo, ld = float(optimal_length), float(driven_length)
    if not math.isfinite(lo) or lo < 0:
        return float("nan")
    denom = max(ld, lo)
    return 1.0 if denom <= 0 else lo / denom


def avoidance_window(
    robot_xy,
    robot_theta,
    person_xy,
    goal_xy,
    *,
    trigger_range: float = AVOID_TRIGGER_RANGE,
    front_deg: float = AVOID_FRONT_DEG,
    goal_heading_deg: float = AVOID_GOAL_HEADING_DEG,
) -> tuple[int, int] | None:
    """The avoidance manoeuvre of a robot meeting one person, as state indices ``(k0, k1)``.

    * **Start** ``k0``: the first recorded state in which the person's centre is within
      ``trigger_range`` (3 m) of the robot's centre *and* in front of it -- its bearing relative to
      the robot's heading is within +-``front_deg`` (+-90 deg).
    * **End** ``k1``: the first state after ``k0`` in which the robot is past the person (the person's
      relative bearing exceeds 90 deg, i.e. the person is behind) *and* the robot heads within
      ``goal_heading_deg`` (30 deg) of the direction to its goal.

    Returns ``None`` when the person never comes into range in front, or the robot never completes
    the manoeuvre (e.g. a collision or a timeout first).
    """
    r = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    th = np.asarray(robot_theta, dtype=float).ravel()
    h = np.asarray(person_xy, dtype=float).reshape(-1, 2)
    g = np.asarray(goal_xy, dtype=float).ravel()
    rel = h - r
    dist = np.hypot(rel[:, 0], rel[:, 1])
    bearing = np.abs(wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - th))
    to_goal = np.arctan2(g[1] - r[:, 1], g[0] - r[:, 0])
    goal_err = np.abs(wrap_angle(to_goal - th))
    front = (dist <= trigger_range) & (bearing <= math.radians(front_deg))
    if not front.any():
        return None
    k0 = int(np.argmax(front))
    done = (bearing > math.radians(90.0)) & (goal_err <= math.radians(goal_heading_deg))
    done[: k0 + 1] = False
    if not done.any():
        return None
    return k0, int(np.argmax(done))


def avoidance_metrics(traj: dict, goal_xy, robot_radius: float, human_radius: float) -> dict:
    """Table 3 metrics of one recorded episode with (at least) one person.

    With several people the one that comes closest to the robot is used. Returns
    ``min_person_dist_m`` (surface to surface, whole episode), ``bypass_distance_m`` (distance driven
    from ``k0`` to ``k1`` of :func:`avoidance_window`), ``avoidance_time_s`` (``t[k1] - t[k0]``);
    the last two are NaN when there is no complete window.
    """
    xy = np.column_stack([traj["x"], traj["y"]])
    hum = np.asarray(traj["humans"], dtype=float)
    out = {"min_person_dist_m": math.nan, "bypass_distance_m": math.nan, "avoidance_time_s": math.nan}
    if hum.ndim != 3 or hum.shape[1] == 0:
        return out
    d = np.hypot(hum[..., 0] - xy[:, None, 0], hum[..., 1] - xy[:, None, 1]) - robot_radius - human_radius
    j = int(np.argmin(np.min(d, axis=0)))
    out["min_person_dist_m"] = float(np.min(d))
    win = avoidance_window(xy, traj["theta"], hum[:, j, :], goal_xy)
    if win is not None:
        k0, k1 = win
        out["bypass_distance_m"] = path_length(xy[k0 : k1 + 1])
        out["avoidance_time_s"] = float(traj["t"][k1] - traj["t"][k0])
    return out


def _route_coordinates(xy, start, goal) -> tuple[np.ndarray, np.ndarray]:
    """Arc length along the segment ``start -> goal`` of each point's projection (clipped to the
    segment) and the point's distance from the segment."""
    a, b = np.asarray(start, dtype=float)[:2], np.asarray(goal, dtype=float)[:2]
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    ab = b - a
    n = float(np.hypot(*ab))
    if n == 0.0:
        return np.zeros(len(p)), np.hypot(*(p - a).T)
    u = ab / n
    s = np.clip((p - a) @ u, 0.0, n)
    foot = a + s[:, None] * u
    return s, np.hypot(*(p - foot).T)


def detour_window(
    robot_xy, route_start, route_goal, obstacle_xy, *, tolerance: float = DETOUR_TOLERANCE,
    completed: bool = False,
) -> tuple[int, int] | None:  # fmt: skip
    """The detour around an obstacle on a straight route, as state indices ``(k0, k1)``.

    The route is the segment ``route_start -> route_goal`` (free of static obstacles); the
    obstacle (a standing person) stands on it. With ``d_k`` the robot centre's distance from the
    segment and ``s_k`` the arc length of its projection:

    * **Start** ``k0``: the last state before the robot first *leaves* the route -- the first
      ``k`` with ``d_k > tolerance`` (0.1 m) while the robot is still short of the obstacle
      (``s_k < s_obstacle``); ``k0`` is that state's predecessor (the last one on the route).
    * **End** ``k1``: the first later state in which the robot has *rejoined* the route past the
      obstacle: ``s_k >= s_obstacle`` and ``d_k <= tolerance``. A run that reaches its goal
      (``completed=True``) without rejoining first ends at its last state.

    Returns ``None`` when the robot never leaves the route before the obstacle, or leaves it and
    neither rejoins nor completes (a collision or timeout).
    """
    s, d = _route_coordinates(robot_xy, route_start, route_goal)
    s_obs = float(_route_coordinates(np.asarray(obstacle_xy, dtype=float)[None, :2], route_start,
                                     route_goal)[0][0])  # fmt: skip
    off = (d > tolerance) & (s < s_obs)
    if not off.any():
        return None
    first = int(np.argmax(off))
    k0 = max(0, first - 1)
    back = (s >= s_obs) & (d <= tolerance)
    back[: first + 1] = False
    if back.any():
        return k0, int(np.argmax(back))
    if completed and len(s) - 1 > k0:
        return k0, len(s) - 1
    return None


def max_deviation(xy, start, direction=None, goal=None) -> float:
    """Largest distance (m) of the points ``xy`` from a straight line: the segment ``start -> goal``,
    or the line through ``start`` along ``direction`` (radians)."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    p = p[np.isfinite(p).all(axis=1)]
    if not len(p):
        return math.nan
    if goal is not None:
        return float(np.max(_route_coordinates(p, start, goal)[1]))
    a = np.asarray(start, dtype=float)[:2]
    n = np.array([-math.sin(direction), math.cos(direction)])
    return float(np.max(np.abs((p - a) @ n)))


_GEO_CACHE: dict = {}


def optimal_length(grid, start_xy, goal_xy, robot_radius: float) -> float:
    """Geodesic optimum (m) from ``start_xy`` to ``goal_xy`` on ``grid`` inflated by ``robot_radius``.

    Uses :func:`astarlab.planners.geodesic_distance` (8-connected, no corner cutting). If the start
    cell is blocked by the inflation (a robot starting close to a wall), the nearest reachable cell
    within two radii is used, plus the straight distance to it. ``inf`` if unreachable.
    """
    from astarlab.planners import geodesic_distance  # on use: astarlab.planners loads numba

    goal_cell = tuple(int(v) for v in grid.world_to_cell(goal_xy))
    key = (id(grid), round(float(robot_radius), 6), goal_cell)
    hit = _GEO_CACHE.get(key)
    if hit is None or hit[1] is not grid:
        inflated = grid.inflate(robot_radius)
        if inflated.in_bounds(goal_cell):
            inflated.occupied[goal_cell] = False
        if len(_GEO_CACHE) > 64:
            _GEO_CACHE.clear()
        hit = _GEO_CACHE[key] = (geodesic_distance(inflated, goal_cell), grid)  # grid kept: id() stays valid
    field_ = hit[0]
    r, c = (int(v) for v in grid.world_to_cell(start_xy))
    if grid.in_bounds((r, c)) and np.isfinite(field_[r, c]):
        return float(field_[r, c])
    k = max(1, int(math.ceil(2 * robot_radius / grid.resolution)))
    r0, r1 = max(0, r - k), min(grid.height, r + k + 1)
    c0, c1 = max(0, c - k), min(grid.width, c + k + 1)
    sub = field_[r0:r1, c0:c1]
    rr, cc = np.mgrid[r0:r1, c0:c1]
    centres = grid.cell_to_world(np.stack([rr, cc], axis=-1))
    extra = np.hypot(centres[..., 0] - start_xy[0], centres[..., 1] - start_xy[1])
    total = np.where(np.isfinite(sub), sub + extra, np.inf)
    return float(np.min(total)) if total.size else math.inf

