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


def _route_coordinates(xy, start, goal, route=None) -> tuple[np.ndarray, np.ndarray]:
    """Arc length along the route of each point's projection (its nearest point, clipped to the
    route) and the point's distance from it. The route is the segment ``start -> goal``, or the
    polyline ``route`` (``(N, 2)``, N >= 2) when given."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    if route is None:
        route = np.array([np.asarray(start, dtype=float)[:2], np.asarray(goal, dtype=float)[:2]])
    route = np.asarray(route, dtype=float).reshape(-1, 2)
    best_d = np.full(len(p), np.inf)
    best_s = np.zeros(len(p))
    s0 = 0.0
    for a, b in zip(route[:-1], route[1:]):
        ab = b - a
        n = float(np.hypot(*ab))
        if n == 0.0:
            continue
        u = ab / n
        s = np.clip((p - a) @ u, 0.0, n)
        d = np.hypot(*(p - (a + s[:, None] * u)).T)
        better = d < best_d  # the first nearest segment wins ties
        best_d[better], best_s[better] = d[better], s0 + s[better]
        s0 += n
    if not np.isfinite(best_d).all():  # a route of one point
        best_d = np.hypot(*(p - route[0]).T)
    return best_s, best_d


def detour_window(
    robot_xy, route_start, route_goal, obstacle_xy, *, tolerance: float = DETOUR_TOLERANCE,
    completed: bool = False, route=None,
) -> tuple[int, int] | None:  # fmt: skip
    """The detour around an obstacle on a route, as state indices ``(k0, k1)``.

    The route is the segment ``route_start -> route_goal``, or the polyline ``route`` (from the
    start to the goal) when given: the way the robot takes without the obstacle, which keeps its
    static clearance (where the straight segment passes closer to a wall than that, the robot
    cannot drive it, nor come back onto it there). The obstacle (a standing person) stands on it.
    With ``d_k`` the robot centre's distance from the route and ``s_k`` the arc length of its
    projection:

    * **Start** ``k0``: the last state before the robot first *leaves* the route -- the first
      ``k`` with ``d_k > tolerance`` (0.1 m) while the robot is still short of the obstacle
      (``s_k < s_obstacle``); ``k0`` is that state's predecessor (the last one on the route).
    * **End** ``k1``: the first later state in which the robot has *rejoined* the route past the
      obstacle: ``s_k >= s_obstacle`` and ``d_k <= tolerance``. A run that reaches its goal
      (``completed=True``) without rejoining first ends at its last state.

    Returns ``None`` when the robot never leaves the route before the obstacle, or leaves it and
    neither rejoins nor completes (a collision or timeout).
    """
    s, d = _route_coordinates(robot_xy, route_start, route_goal, route)
    s_obs = float(_route_coordinates(np.asarray(obstacle_xy, dtype=float)[None, :2], route_start,
                                     route_goal, route)[0][0])  # fmt: skip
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

    8-connected, no corner cutting: one exact search (:func:`astarlab.planners.astar` with jump point
    search and the octile heuristic: the optimal 8-connected length, ~0.3 ms on the lab map against
    ~11 ms for the whole geodesic field) on the inflated grid, which is built once per grid object and radius
    (:func:`astarlab.envs.maps.inflated`), with the goal cell kept free. If the start cell is blocked by
    the inflation (a robot starting close to a wall) or cut off from the goal, the nearest reachable
    cell within two radii is used, plus the straight distance to it: that case reads the whole
    geodesic field to the goal (:func:`astarlab.planners.geodesic_distance`). ``inf`` if unreachable.
    """
    from astarlab.envs.maps import inflated as inflated_cached  # on use: loads numba
    from astarlab.planners import astar, geodesic_distance

    goal_cell = tuple(int(v) for v in grid.world_to_cell(goal_xy))
    inflated = inflated_cached(grid, float(robot_radius))
    if inflated.in_bounds(goal_cell) and inflated.occupied[goal_cell]:
        inflated = inflated.copy()
        inflated.occupied[goal_cell] = False
    r, c = (int(v) for v in grid.world_to_cell(start_xy))
    if inflated.in_bounds((r, c)) and not inflated.occupied[r, c]:
        res = astar(inflated, (r, c), goal_cell, heuristic="octile", jump_points=True)  # goal off grid: raise
        if res.found:
            return float(res.length)
    key = (id(grid), round(float(robot_radius), 6), goal_cell)
    hit = _GEO_CACHE.get(key)
    if hit is None or hit[1] is not grid:
        if len(_GEO_CACHE) > 64:
            _GEO_CACHE.clear()
        hit = _GEO_CACHE[key] = (geodesic_distance(inflated, goal_cell), grid)  # grid kept: id() stays valid
    field_ = hit[0]
    k = max(1, int(math.ceil(2 * robot_radius / grid.resolution)))
    r0, r1 = max(0, r - k), min(grid.height, r + k + 1)
    c0, c1 = max(0, c - k), min(grid.width, c + k + 1)
    sub = field_[r0:r1, c0:c1]
    rr, cc = np.mgrid[r0:r1, c0:c1]
    centres = grid.cell_to_world(np.stack([rr, cc], axis=-1))
    extra = np.hypot(centres[..., 0] - start_xy[0], centres[..., 1] - start_xy[1])
    total = np.where(np.isfinite(sub), sub + extra, np.inf)
    return float(np.min(total)) if total.size else math.inf


# ======================================================================================== social metrics
PERSONAL_SPACE = 0.45  # m, surface to surface: Hall's intimate zone (Hall, "The Hidden Dimension", 1966)
DISCOMFORT_DIST = 0.2  # m, surface to surface: CrowdNav's discomfort_dist (Chen et al., ICRA 2019)


def time_to_collision(rel_pos, rel_vel, radius) -> np.ndarray:
    """Constant-velocity time to collision (s) of discs with summed radius ``radius`` (m).

    ``rel_pos`` / ``rel_vel`` (``(..., 2)``): the other disc's position and velocity relative to this
    one. The time is the smallest ``tau >= 0`` with ``|rel_pos + tau rel_vel| = radius``, the closed
    form of the ray--disc intersection: with ``a = v.v``, ``b = p.v``, ``c = p.p - radius^2``,
    ``tau = (-b - sqrt(b^2 - a c)) / a`` when the discs close in (``b < 0``) and the ray meets the
    disc (``b^2 - a c >= 0``); ``0`` when they already overlap (``c <= 0``); ``inf`` otherwise
    (no relative motion, moving apart, or passing clear). NaN inputs give ``inf``.
    """
    p = np.asarray(rel_pos, dtype=float)
    v = np.asarray(rel_vel, dtype=float)
    a = np.sum(v * v, axis=-1)
    b = np.sum(p * v, axis=-1)
    c = np.sum(p * p, axis=-1) - float(radius) ** 2
    disc = b * b - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        tau = (-b - np.sqrt(np.where(disc >= 0, disc, 0.0))) / a
    hit = (a > 0) & (b < 0) & (disc >= 0)
    out = np.where(hit, np.maximum(tau, 0.0), np.inf)
    return np.where(c <= 0, 0.0, np.where(np.isnan(out), np.inf, out))


def min_time_to_collision(xy, theta, v, humans, human_vel, radius) -> float:
    """Minimum over the recorded states and the people of :func:`time_to_collision` (s; ``inf`` when the
    robot is never on a collision course).

    ``xy`` (N+1, 2), ``theta``, ``v`` (N+1): the robot's states, its velocity ``v (cos theta, sin
    theta)``; ``humans`` / ``human_vel`` (N+1, H, 2): the people's centres and velocities (NaN rows:
    no person); ``radius``: robot radius + person radius. The collision-course measure of van den Berg
    et al. (ORCA's time horizon, ISRR 2011) as used for social navigation (e.g. Kästner et al.,
    arena-rosnav, 2022).
    """
    h = np.asarray(humans, dtype=float)
    if h.ndim != 3 or h.shape[1] == 0:
        return math.inf
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    th = np.asarray(theta, dtype=float).ravel()
    sp = np.asarray(v, dtype=float).ravel()
    rv = np.column_stack([sp * np.cos(th), sp * np.sin(th)])
    tau = time_to_collision(h - p[:, None, :], np.asarray(human_vel, dtype=float) - rv[:, None, :], radius)
    tau = np.where(np.isnan(h[..., 0]), np.inf, tau)
    return float(np.min(tau)) if tau.size else math.inf


def person_gaps(xy, humans, radius) -> np.ndarray:
    """Surface distances (N+1, H) from the robot to each person: centre distance minus ``radius``
    (robot + person radius); ``inf`` where a person is absent (NaN)."""
    h = np.asarray(humans, dtype=float)
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    if h.ndim != 3 or h.shape[1] == 0:
        return np.full((len(p), 0), np.inf)
    d = np.hypot(h[..., 0] - p[:, None, 0], h[..., 1] - p[:, None, 1]) - float(radius)
    return np.where(np.isnan(d), np.inf, d)


def personal_space_intrusions(gaps, times=None, personal_space: float = PERSONAL_SPACE, *,
                              dt: float = 0.1) -> tuple[int, float]:  # fmt: skip
    """``(count, duration in s)`` of the robot's intrusions into the people's personal space.

    ``gaps`` (N+1, H): robot-to-person surface distances per recorded state (:func:`person_gaps`).
    Person ``j``'s space is intruded in state ``k`` when ``gaps[k, j] < personal_space`` (default
    0.45 m, Hall's intimate zone). The count is the number of entries summed over people (a state
    inside that follows one outside, or the first state when it is already inside); the duration
    sums over people the steps that end inside (:func:`time_within` per person, person-seconds:
    two people intruded at once count twice).
    """
    g = np.asarray(gaps, dtype=float)
    if g.ndim != 2 or g.shape[1] == 0 or g.shape[0] == 0:
        return 0, 0.0
    inside = g < float(personal_space)
    entries = int(inside[0].sum() + np.sum(inside[1:] & ~inside[:-1]))
    if g.shape[0] < 2:
        return entries, 0.0
    dts = _step_durations(g.shape[0] - 1, times, dt)
    return entries, float(np.sum(dts[:, None] * inside[1:]))


def discomfort_steps(xy, humans, radius, discomfort_dist: float = DISCOMFORT_DIST) -> tuple[int, int]:
    """``(too-close steps, steps)``: CrowdNav's discomfort count of one episode.

    Step ``k`` (state ``k`` to ``k+1``) is too close when, for some person, the closest surface
    distance along the step -- the relative position moving linearly from state ``k`` to ``k+1``
    (CrowdNav's ``point_to_segment_dist`` of the relative motion to the origin) minus ``radius`` --
    is below ``discomfort_dist`` (0.2 m). The discomfort frequency is the first over the second
    (:func:`discomfort_frequency`); over a run CrowdNav divides the total of too-close steps by the
    total of steps. CrowdNav does not flag the step that ends an episode; here every step counts.
    """
    h = np.asarray(humans, dtype=float)
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    steps = max(0, len(p) - 1)
    if h.ndim != 3 or h.shape[1] == 0 or steps == 0:
        return 0, steps
    rel = h - p[:, None, :]
    a, b = rel[:-1], rel[1:]
    seg = b - a
    L2 = np.sum(seg * seg, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.clip(np.where(L2 > 0, -np.sum(a * seg, axis=-1) / L2, 0.0), 0.0, 1.0)
    closest = np.hypot(a[..., 0] + u * seg[..., 0], a[..., 1] + u * seg[..., 1]) - float(radius)
    close = np.where(np.isnan(closest), False, closest < float(discomfort_dist))
    return int(np.sum(close.any(axis=1))), steps


def discomfort_frequency(xy, humans, radius, discomfort_dist: float = DISCOMFORT_DIST) -> float:
    """Share of the episode's steps that are too close (:func:`discomfort_steps`; 0 without steps)."""
    k, n = discomfort_steps(xy, humans, radius, discomfort_dist)
    return k / n if n else 0.0


def path_irregularity(xy, theta, goal_xy) -> float:
    """Path irregularity (rad/m) of Guzzi et al. ("Human-friendly robot navigation in dynamic
    environments", ICRA 2013): the robot's rotation in excess of the rotation needed to face the goal,
    per metre driven -- ``max(0, sum_k |wrap(theta_{k+1} - theta_k)| - |wrap(atan2(goal - p_0) -
    theta_0)|) / path length``. NaN when the robot did not move."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    th = np.asarray(theta, dtype=float).ravel()
    length = path_length(p)
    if len(p) < 2 or length <= 0:
        return math.nan
    g = np.asarray(goal_xy, dtype=float).ravel()
    need = abs(float(wrap_angle(math.atan2(g[1] - p[0, 1], g[0] - p[0, 0]) - th[0])))
    return max(0.0, cumulative_turning(th) - need) / length


def mean_jerk(xy, times=None, *, dt: float = 0.1) -> float:
    """Mean magnitude (m/s^3) of the third derivative of the robot's position, by finite differences:
    ``6 x[t_k, t_{k+1}, t_{k+2}, t_{k+3}]`` (divided differences; ``(x_{k+3} - 3 x_{k+2} + 3 x_{k+1} -
    x_k) / dt^3`` for evenly spaced states), averaged over the windows of four consecutive states.
    NaN with fewer than four states."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(p) < 4:
        return math.nan
    t = np.arange(len(p)) * float(dt) if times is None else np.asarray(times, dtype=float).ravel()
    if len(t) != len(p):
        raise ValueError(f"times must have one entry per recorded state ({len(p)}), got {len(t)}")
    f = p
    for order in (1, 2, 3):
        f = (f[1:] - f[:-1]) / (t[order:] - t[:-order])[:, None]
    return float(np.mean(np.hypot(f[:, 0], f[:, 1]) * 6.0))
