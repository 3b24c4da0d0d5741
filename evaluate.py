"""AStarLab evaluation harness: every policy on the same seeded episodes, and the paper's Tables 1-3.

Run it as ``python evaluate.py``, ``python -m astarlab.evaluate`` or ``astarlab-evaluate``::

    astarlab-evaluate --suite quick --workers 2          # 5 agents x 20 lab episodes, 5 people
    astarlab-evaluate --agents improved_astar apf --scenario crossing --episodes 10 --seed 3
    astarlab-evaluate --suite paper                      # results/paper/TABLES.md + figures

or from Python (notebooks)::

    from astarlab.evaluate import run
    table = run(agents=["improved_astar", "apf"], scenario="lab", episodes=10, seed=0, humans=5)
    print(table.to_markdown())          # per-agent summary; table.episodes holds the per-episode rows

Episodes and seeds
------------------
Episode ``i`` of a run with seed ``S`` is reset with the seed ``episode_seed(S, i)`` (a
``numpy.random.SeedSequence`` of ``(S, i)``), whatever the agent, the worker count or the order in
which episodes finish: every agent meets the same start, goal and people, and ``--workers W``
gives the same results as ``--workers 1`` (apart from the wall-clock timing columns). Each
episode gets a fresh environment and a fresh agent.

Per-episode columns (``episodes.csv`` / ``episodes.json``)
----------------------------------------------------------
``agent`` (label), ``episode``, ``seed`` (the episode seed), ``scenario``, ``outcome`` -- one of
``success``, ``collision_obstacle``, ``collision_human``, ``timeout`` (mutually exclusive, they sum
to the episode count) or ``error`` (the episode raised; ``error`` holds ``Type: message`` and the
other episodes are unaffected); ``success`` (0/1); ``steps``; ``sim_time_s`` (simulated duration);
``time_to_goal_s`` (successes only, else empty); ``path_length_m`` (driven, the sum of the distances
between consecutive recorded robot positions); ``turns`` and ``turning_deg`` (below);
``min_obstacle_dist_m`` (robot surface to the nearest static obstacle, the minimum of the env's
``info["min_obstacle_distance"]`` over the episode); ``min_person_dist_m`` (robot surface to the
nearest person's surface, minimum over every recorded state; empty without people);
``time_near_person_s`` (below); ``optimal_length_m`` (geodesic optimum, below); ``spl``;
``replans`` and ``planning_time_s`` (the agent's own ``replans`` / ``planning_time`` attributes at
the end of the episode -- the agents time their planner calls with a wall clock; nothing comes from
the env's ``info``); ``act_time_s`` (wall time the harness measured inside ``agent.reset``/``agent.act``),
``step_wall_ms`` (harness wall time per control step, agent + simulation) and ``episode_wall_s``;
``start_x``, ``start_y``, ``start_theta``, ``goal_x``, ``goal_y``, ``humans`` (number of people);
``error``. Timing columns (:data:`TIMING_COLUMNS`) are the only ones that vary between identical runs.

Metric definitions
------------------
* **Turn** (:func:`turn_segments`). The heading change of control step ``k`` is
  ``dtheta_k = wrap(theta_{k+1} - theta_k)`` (recorded poses) and its rate ``omega_k = dtheta_k / dt_k``.
  A turn is a maximal run of consecutive steps with ``|omega_k| > 0.2 rad/s`` (:data:`TURN_OMEGA_THRESHOLD`)
  and the same sign of ``omega`` whose total heading change ``|sum dtheta_k|`` exceeds 15 deg
  (:data:`TURN_MIN_ANGLE_DEG`). A square driven corner to corner (three 90 deg corners) has 3 turns;
  a straight line, or heading jitter below the threshold, has none.
* **Cumulative turning angle** ``turning_deg = sum_k |dtheta_k|`` in degrees (square: 270 deg).
* **Time near a person** ``time_near_person_s = sum_k dt_k [d_{k+1} < 0.45 m]``: the duration of the
  control steps that end with the robot's surface closer than 0.45 m (:data:`PROXIMITY_RADIUS`) to
  some person's surface.
* **SPL** (success weighted by path length, Anderson et al. 2018): ``l* / max(l, l*)`` on successes
  and 0 otherwise, with ``l`` the driven length and ``l*`` the 8-connected geodesic distance
  (:func:`astarlab.planners.geodesic_distance`) from the start cell to the goal cell on the static map
  inflated by the robot radius.

Summary (``summary.md``, ``summary.json``; :func:`summarize`)
--------------------------------------------------------------
One row per agent. Outcome rates are fractions of all episodes (errors included) with a 95 % Wilson
score interval. Other metrics show ``mean [95 % t-interval]`` (clipped to the quantity's range, e.g.
non-negative lengths, SPL in [0, 1]): ``time_to_goal_s``, ``path_length_m``,
``turns`` and ``turning_deg`` over successful episodes (so agents are compared on runs that reached the
goal); the safety metrics, SPL, planning time, replans and step time over all episodes that did not
error. Non-finite values (e.g. no person present) are left out.

Plots: ``trajectories.png`` (every agent's driven paths over the map, coloured by outcome) and
``metrics.png`` (bar charts of the main metrics with their intervals).

The paper suite (``--suite paper``; :func:`suite_paper`) writes ``results/paper/TABLES.md`` and the
figures -- Table 1 with the exact any-angle optimum, Table 2 with both trackers (the paper's stop-and-turn
motion and pure pursuit), Table 3 with a person standing on five routes, a dynamic-person table, and the
paper's published numbers (``paper_published.json``) beside ours; its metric definitions (bypass distance,
avoidance time, ...) are documented there and in :func:`detour_window` / :func:`avoidance_window`.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "DEFAULT_AGENTS",
    "EPISODE_COLUMNS",
    "SUITES",
    "TIMING_COLUMNS",
    "AgentSpec",
    "EvaluationError",
    "Table",
    "avoidance_metrics",
    "avoidance_window",
    "count_turns",
    "cumulative_turning",
    "detour_window",
    "episode_seed",
    "main",
    "max_deviation",
    "mean_ci",
    "path_length",
    "run",
    "run_episode",
    "spl",
    "suite_crowd",
    "suite_paper",
    "suite_quick",
    "summarize",
    "time_within",
    "turn_segments",
    "wilson_ci",
]

DEFAULT_AGENTS = ("improved_astar", "astar", "theta_star", "apf", "ppo")
SCENARIOS = ("lab", "random", "crossing")
SUITES = ("quick", "paper", "crowd")
OUTCOMES = ("success", "collision_obstacle", "collision_human", "timeout")
TURN_OMEGA_THRESHOLD = 0.2  # rad/s
TURN_MIN_ANGLE_DEG = 15.0
PROXIMITY_RADIUS = 0.45  # m, surface to surface
AVOID_TRIGGER_RANGE = 3.0  # m, centre to centre
AVOID_FRONT_DEG = 90.0
AVOID_GOAL_HEADING_DEG = 30.0
DETOUR_TOLERANCE = 0.1  # m: farther than this from the straight route counts as off it
DEFAULT_HUMAN_RADIUS = 0.25

EPISODE_COLUMNS = (
    "agent", "episode", "seed", "scenario", "outcome", "success", "steps", "sim_time_s", "time_to_goal_s",
    "path_length_m", "turns", "turning_deg", "min_obstacle_dist_m", "min_person_dist_m",
    "time_near_person_s", "optimal_length_m", "spl", "replans", "planning_time_s", "act_time_s",
    "step_wall_ms", "episode_wall_s", "start_x", "start_y", "start_theta", "goal_x", "goal_y", "humans",
    "error",
)  # fmt: skip
TIMING_COLUMNS = ("planning_time_s", "act_time_s", "step_wall_ms", "episode_wall_s")


class EvaluationError(ValueError):
    """Bad input to the harness (unknown agent or scenario, unreadable map, bad count, unwritable output)."""


# =============================================================================================== metrics
def wrap_angle(a):
    """Wrap angles (radians) to ``[-pi, pi)``."""
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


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
    """The turns of a recorded heading sequence (see the module docstring for the definition).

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


def mean_ci(values, confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean and two-sided Student-t confidence interval; non-finite values are dropped.

    Empty input gives NaNs; a single value gives ``(x, nan, nan)``; constant data ``(c, c, c)``.
    """
    from scipy import stats

    x = np.asarray([v for v in values if v is not None], dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return (math.nan, math.nan, math.nan)
    m = float(np.mean(x))
    if n == 1:
        return (m, math.nan, math.nan)
    sd = float(np.std(x, ddof=1))
    if sd == 0.0:
        return (m, m, m)
    half = float(stats.t.ppf(0.5 + confidence / 2.0, n - 1)) * sd / math.sqrt(n)
    return (m, m - half, m + half)


def wilson_ci(k: int, n: int, confidence: float = 0.95) -> tuple[float, float, float]:
    """A proportion ``k/n`` with its Wilson score interval (``n = 0`` gives NaNs)."""
    from scipy import stats

    if n <= 0:
        return (math.nan, math.nan, math.nan)
    z = float(stats.norm.ppf(0.5 + confidence / 2.0))
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (p, max(0.0, centre - half), min(1.0, centre + half))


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


def episode_seed(seed: int, index: int) -> int:
    """The reset seed of episode ``index`` in a run seeded ``seed`` (independent of agent and worker)."""
    return int(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, int(index)]).generate_state(1, np.uint32)[0])


# ================================================================================================ tables
class Table:
    """A small table: ``rows`` (list of dicts) and ``columns`` (keys, in order), no pandas.

    A column ``k`` whose rows also have ``k_lo`` and ``k_hi`` prints as ``mean [lo, hi]``.
    ``headers`` optionally maps keys to display names. ``episodes`` (summaries only) holds the
    per-episode rows, ``out`` the folder the run wrote.
    """

    def __init__(self, rows, columns=None, headers=None, title=None, episodes=None, out=None, formats=None):
        self.rows: list[dict] = [dict(r) for r in rows]
        self.formats: dict[str, str] = dict(formats or {})  # key -> format spec of its numbers, e.g. ".3f"
        if columns is None:
            columns = []
            for r in self.rows:
                columns.extend(k for k in r if k not in columns and not k.endswith(("_lo", "_hi")))
        self.columns: list[str] = list(columns)
        self.headers: dict[str, str] = dict(headers or {})
        self.title = title
        self.episodes: list[dict] = list(episodes or [])
        self.out: Path | None = None if out is None else Path(out)

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, key):
        if isinstance(key, str):
            return [r.get(key) for r in self.rows]
        return self.rows[key]

    def row(self, **match) -> dict:
        """The first row whose items equal ``match`` (KeyError if none)."""
        for r in self.rows:
            if all(r.get(k) == v for k, v in match.items()):
                return r
        raise KeyError(f"no row with {match}")

    @staticmethod
    def _fmt(v) -> str:
        if v is None:
            return ""
        if isinstance(v, (bool, np.bool_)):
            return str(bool(v))
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        if isinstance(v, (float, np.floating)):
            v = float(v)
            if math.isnan(v):
                return "–"
            if math.isinf(v):
                return "inf"
            if v != 0 and (abs(v) >= 1e4 or abs(v) < 1e-3):
                return f"{v:.3g}"
            return f"{v:.3f}" if abs(v) < 10 else f"{v:.2f}" if abs(v) < 100 else f"{v:.1f}"
        return str(v)

    def cell(self, row: dict, key: str) -> str:
        spec = self.formats.get(key)

        def fmt(x):
            if spec and isinstance(x, (float, np.floating)) and math.isfinite(float(x)):
                return format(float(x) + 0.0, spec)
            return self._fmt(x)

        v = row.get(key)
        lo, hi = row.get(key + "_lo"), row.get(key + "_hi")
        s = fmt(v)
        if lo is not None and hi is not None and isinstance(v, (int, float, np.number)):
            if not (isinstance(lo, float) and math.isnan(lo)):
                s += f" [{fmt(lo)}, {fmt(hi)}]"
        return s

    def to_markdown(self) -> str:
        heads = [self.headers.get(c, c) for c in self.columns]
        lines = ["| " + " | ".join(heads) + " |", "|" + "|".join("---" for _ in heads) + "|"]
        for r in self.rows:
            lines.append("| " + " | ".join(self.cell(r, c).replace("|", "\\|") for c in self.columns) + " |")
        return "\n".join(lines)

    def _repr_markdown_(self) -> str:
        return (f"**{self.title}**\n\n" if self.title else "") + self.to_markdown()

    def __repr__(self) -> str:
        return self.to_markdown()

    __str__ = __repr__


# ============================================================================================== agents
@dataclass(frozen=True)
class AgentSpec:
    """An agent to evaluate: ``label`` (its name in tables), registry ``name`` and ``params``.

    ``factory`` (optional) replaces the registry: ``factory(env, **params) -> Agent``; it must be
    picklable (a module-level function) for ``workers > 1``.
    """

    label: str
    name: str
    params: tuple = ()
    factory: Callable | None = field(default=None, compare=False)

    @property
    def kwargs(self) -> dict:
        return dict(self.params)

    def make(self, env, seed: int | None = None):
        """Build the agent; a stochastic registry agent (one with a ``seed`` parameter the spec does
        not set) gets ``seed`` so that its episodes are reproducible."""
        kwargs = self.kwargs
        if self.factory is not None:
            return self.factory(env, **kwargs)
        from astarlab.agents import make_agent
        from astarlab.agents.registry import agent_params

        if seed is not None and "seed" not in kwargs:
            try:
                if "seed" in agent_params(self.name):
                    kwargs["seed"] = int(seed)
            except (ValueError, ImportError):
                pass
        return make_agent(self.name, env, **kwargs)


def _parse_value(text: str):
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def parse_agent(spec) -> AgentSpec:
    """An :class:`AgentSpec` from ``"name"``, ``"name:key=value,..."``, ``(label, name, params)``,
    ``(name, params)`` or an AgentSpec."""
    if isinstance(spec, AgentSpec):
        return spec
    if isinstance(spec, str):
        name, _, rest = spec.partition(":")
        params = {}
        for item in filter(None, (s.strip() for s in rest.split(","))):
            key, eq, val = item.partition("=")
            if not eq or not key.strip():
                raise EvaluationError(f"agent {spec!r}: parameters must be key=value, got {item!r}")
            params[key.strip()] = _parse_value(val.strip())
        return AgentSpec(spec, name.strip(), tuple(sorted(params.items())))
    if isinstance(spec, (tuple, list)):
        if len(spec) == 3:
            label, name, params = spec
        elif len(spec) == 2:
            name, params = spec
            label = name + (":" + ",".join(f"{k}={v}" for k, v in sorted(params.items())) if params else "")
        else:
            raise EvaluationError(f"agent spec {spec!r}: expected (label, name, params) or (name, params)")
        return AgentSpec(str(label), str(name), tuple(sorted(dict(params or {}).items())))
    raise EvaluationError(
        f"agent spec {spec!r}: expected a name, a (label, name, params) tuple or an AgentSpec"
    )


def _agent_names() -> tuple[str, ...] | None:
    """The registry's valid agent names, if it exposes them."""
    try:
        from astarlab.agents import registry
    except ImportError:
        return None
    for attr in ("AGENT_NAMES", "AGENTS", "NAMES", "REGISTRY", "_REGISTRY"):
        names = getattr(registry, attr, None)
        if names:
            return tuple(names)
    return None


# ========================================================================================= environment
def scenario_config(scenario: str, humans: int | None, config: dict | None) -> dict:
    """The env config of a run: ``config`` with the scenario and (unless None) the number of people."""
    cfg = dict(config or {})
    cfg["scenario"] = scenario
    if humans is not None:
        cfg["num_humans"] = int(humans)
    return cfg


def make_env(cfg: dict):
    """A bare :class:`astarlab.envs.env.AStarLabEnv` (no wrappers) for ``cfg``."""
    from astarlab.envs.env import AStarLabEnv

    return AStarLabEnv(config=dict(cfg))


def _human_radius(env) -> float:
    u = env.unwrapped
    for obj, attr in ((getattr(u, "config", {}), "human_radius"),):
        if isinstance(obj, dict) and attr in obj:
            return float(obj[attr])
    world = getattr(u, "world", None)
    if world is not None and hasattr(world, "human_radius"):
        return float(world.human_radius)
    return DEFAULT_HUMAN_RADIUS


def _robot_radius(env) -> float:
    cfg = getattr(env.unwrapped, "config", {}) or {}
    return float(cfg.get("robot_radius", 0.2))


_GEO_CACHE: dict = {}


def optimal_length(grid, start_xy, goal_xy, robot_radius: float) -> float:
    """Geodesic optimum (m) from ``start_xy`` to ``goal_xy`` on ``grid`` inflated by ``robot_radius``.

    Uses :func:`astarlab.planners.geodesic_distance` (8-connected, no corner cutting). If the start
    cell is blocked by the inflation (a robot starting close to a wall), the nearest reachable cell
    within two radii is used, plus the straight distance to it. ``inf`` if unreachable.
    """
    from astarlab.planners import geodesic_distance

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


# ============================================================================================= episodes
def _nan(v) -> float:
    return math.nan if v is None else float(v)


def _finite_or_none(v):
    if isinstance(v, (float, np.floating)) and not math.isfinite(float(v)):
        return None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v


def _drive(env, spec: AgentSpec, seed: int, reset_options: dict | None, max_steps: int | None) -> dict:
    """Run one episode on ``env``; returns ``(metrics row, trajectory)``. Never raises."""
    t_wall0 = time.perf_counter()
    traj = {k: [] for k in ("t", "x", "y", "theta", "v", "w", "humans", "d_obs")}
    row: dict[str, Any] = {c: None for c in EPISODE_COLUMNS}
    row.update(seed=int(seed), outcome="error", success=0, steps=0, replans=0, planning_time_s=0.0)
    act_time = 0.0
    agent = None
    u = None
    info: dict = {}

    def record(info):
        pose = info.get("pose")
        if pose is None:
            pose = getattr(u, "robot_pose", (math.nan, math.nan, math.nan))
        vel = info.get("velocity", (math.nan, math.nan))
        traj["t"].append(float(info.get("time", len(traj["t"]) * getattr(u, "dt", 0.1))))
        traj["x"].append(float(pose[0]))
        traj["y"].append(float(pose[1]))
        traj["theta"].append(float(pose[2]))
        traj["v"].append(float(vel[0]))
        traj["w"].append(float(vel[1]))
        traj["humans"].append(np.array(u.human_positions(), dtype=float).reshape(-1, 2))
        traj["d_obs"].append(_nan(info.get("min_obstacle_distance")))

    try:
        u = env.unwrapped
        obs, info = env.reset(seed=int(seed), options=reset_options)
        record(info)
        row.update(
            start_x=traj["x"][0], start_y=traj["y"][0], start_theta=traj["theta"][0],
            goal_x=float(info["goal"][0]), goal_y=float(info["goal"][1]), humans=len(traj["humans"][0]),
        )  # fmt: skip
        t0 = time.perf_counter()
        agent = spec.make(env, seed=seed)
        agent.reset(obs, info)
        act_time += time.perf_counter() - t0
        limit = max_steps or 10**7
        outcome = "running"
        loop_t0 = time.perf_counter()
        while outcome == "running":
            t0 = time.perf_counter()
            action = agent.act(obs, info)
            act_time += time.perf_counter() - t0
            obs, _reward, terminated, truncated, info = env.step(action)
            record(info)
            row["steps"] += 1
            outcome = info.get("outcome", "running")
            if (terminated or truncated) and outcome == "running":
                outcome = "timeout"
            if outcome == "running" and row["steps"] >= limit:
                outcome = "timeout"
        loop_wall = time.perf_counter() - loop_t0
        if outcome not in OUTCOMES:
            raise RuntimeError(f"env reported unknown outcome {outcome!r}")
        row["outcome"] = outcome
        row["step_wall_ms"] = 1000.0 * loop_wall / max(1, row["steps"])
    except Exception as exc:  # noqa: BLE001 -- one crashed episode must not lose the others
        row["outcome"] = "error"
        msg = str(exc).strip().splitlines()
        row["error"] = f"{type(exc).__name__}: {msg[0] if msg else ''}"[:300]
    if agent is not None:
        row["replans"] = int(getattr(agent, "replans", 0) or 0)
        row["planning_time_s"] = float(getattr(agent, "planning_time", 0.0) or 0.0)
    row["act_time_s"] = act_time
    row["episode_wall_s"] = time.perf_counter() - t_wall0
    _fill_metrics(row, traj, env)
    return row, _pack(traj)


def _pack(traj: dict) -> dict:
    out = {k: np.asarray(v, dtype=float) for k, v in traj.items() if k != "humans"}
    hs = traj["humans"]
    h = max((len(a) for a in hs), default=0)
    arr = np.full((len(hs), h, 2), np.nan)
    for i, a in enumerate(hs):
        arr[i, : len(a)] = a
    out["humans"] = arr
    return out


def _fill_metrics(row: dict, traj: dict, env) -> None:
    n = len(traj["t"])
    if n == 0:
        return
    t = np.asarray(traj["t"], dtype=float)
    xy = np.column_stack([traj["x"], traj["y"]])
    th = np.asarray(traj["theta"], dtype=float)
    row["sim_time_s"] = float(t[-1] - t[0])
    row["success"] = int(row["outcome"] == "success")
    row["time_to_goal_s"] = row["sim_time_s"] if row["success"] else None
    row["path_length_m"] = path_length(xy)
    row["turns"] = count_turns(th, t)
    row["turning_deg"] = math.degrees(cumulative_turning(th))
    d_obs = np.asarray(traj["d_obs"], dtype=float)
    row["min_obstacle_dist_m"] = float(np.nanmin(d_obs)) if np.isfinite(d_obs).any() else None
    hum = _pack({"humans": traj["humans"]})["humans"] if isinstance(traj["humans"], list) else traj["humans"]
    rr, hr = _robot_radius(env), _human_radius(env)
    if hum.shape[1] > 0:
        d = np.hypot(hum[..., 0] - xy[:, None, 0], hum[..., 1] - xy[:, None, 1]) - rr - hr
        d_near = np.nanmin(np.where(np.isnan(d), np.inf, d), axis=1)
        row["min_person_dist_m"] = float(np.min(d_near))
        row["time_near_person_s"] = time_within(d_near, t)
    else:
        row["min_person_dist_m"] = None
        row["time_near_person_s"] = 0.0
    if row["goal_x"] is not None:
        try:
            opt = optimal_length(env.unwrapped.static_map, xy[0], (row["goal_x"], row["goal_y"]), rr)
        except Exception:  # noqa: BLE001
            opt = math.nan
        row["optimal_length_m"] = opt
        row["spl"] = spl(row["success"], opt, row["path_length_m"]) if row["outcome"] != "error" else None


def run_episode(
    agent="improved_astar",
    scenario: str = "lab",
    seed: int = 0,
    humans: int | None = 5,
    config: dict | None = None,
    *,
    options: dict | None = None,
    max_steps: int | None = None,
    trajectory: bool = False,
):
    """Run one episode and return its metrics row (:data:`EPISODE_COLUMNS`).

    Args:
        agent: a registry name, ``"name:key=value"``, ``(label, name, params)`` or :class:`AgentSpec`.
        scenario: ``lab``, ``random``, ``crossing`` or ``ros:<yaml>``.
        seed: the reset seed of this episode (see :func:`episode_seed`).
        humans: number of people (``None`` keeps the config's / scenario's default).
        config: extra env config keys.
        options: ``env.reset(options=...)`` overrides (e.g. ``start``, ``goal``, ``humans``).
        trajectory: also return the recorded trajectory ``(row, traj)``; ``traj`` has arrays
            ``t, x, y, theta, v, w, d_obs`` (N+1) and ``humans`` (N+1, H, 2).
    """
    spec = parse_agent(agent)
    cfg = scenario_config(scenario, humans, config)
    env = None
    try:
        env = make_env(cfg)
        row, traj = _drive(env, spec, seed, options, max_steps)
    except Exception as exc:  # noqa: BLE001 -- env construction failed
        row = {c: None for c in EPISODE_COLUMNS}
        row.update(seed=int(seed), outcome="error", success=0, steps=0, error=f"{type(exc).__name__}: {exc}")
        traj = _pack({k: [] for k in ("t", "x", "y", "theta", "v", "w", "humans", "d_obs")})
    finally:
        if env is not None:
            try:
                env.close()
            except Exception:  # noqa: BLE001
                pass
    row["agent"] = spec.label
    row["scenario"] = scenario
    return (row, traj) if trajectory else row


# ======================================================================================== run & summary
@dataclass
class _Task:
    order: int
    spec: AgentSpec
    scenario: str
    episode: int
    seed: int
    humans: int | None
    config: dict | None
    options: dict | None = None


def _run_task(task: _Task):
    row, traj = run_episode(
        task.spec, task.scenario, task.seed, task.humans, task.config, options=task.options, trajectory=True
    )
    row["episode"] = task.episode
    return task.order, row, traj


def _worker_init() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def _failed(task: _Task, message: str) -> tuple[dict, dict]:
    row = {c: None for c in EPISODE_COLUMNS}
    row.update(agent=task.spec.label, episode=task.episode, seed=task.seed, scenario=task.scenario,
               outcome="error", success=0, steps=0, error=message)  # fmt: skip
    return row, _pack({k: [] for k in ("t", "x", "y", "theta", "v", "w", "humans", "d_obs")})


def _execute(tasks: list[_Task], workers: int, progress: bool, desc: str) -> list[tuple[dict, dict]]:
    """Run tasks (in-process for 1 worker, else a spawn process pool); results in task order.

    An exception inside an episode is caught there (outcome ``error``). If a worker process dies
    outright (e.g. a segfault), the episodes that had not finished are reported as errors and the
    finished ones are kept.
    """
    from tqdm import tqdm

    results: dict[int, tuple[dict, dict]] = {}
    bar = tqdm(total=len(tasks), desc=desc, disable=not progress, unit="ep", dynamic_ncols=True)
    try:
        if workers <= 1 or len(tasks) <= 1:
            for task in tasks:
                order, row, traj = _run_task(task)
                results[order] = (row, traj)
                bar.update(1)
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed
            from concurrent.futures.process import BrokenProcessPool

            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(
                min(workers, len(tasks)), mp_context=ctx, initializer=_worker_init
            ) as pool:
                futures = {pool.submit(_run_task, t): t for t in tasks}
                for fut in as_completed(futures):
                    task = futures[fut]
                    try:
                        order, row, traj = fut.result()
                        results[order] = (row, traj)
                    except BrokenProcessPool:
                        results[task.order] = _failed(task, "BrokenProcessPool: a worker process died")
                    except Exception as exc:  # noqa: BLE001 -- e.g. an unpicklable result
                        results[task.order] = _failed(task, f"{type(exc).__name__}: {_first_line(exc)}")
                    bar.update(1)
    finally:
        bar.close()
    return [results[t.order] for t in tasks]


SUMMARY_HEADERS = {
    "agent": "agent",
    "episodes": "n",
    "success": "success",
    "collision_obstacle": "coll. obstacle",
    "collision_human": "coll. person",
    "timeout": "timeout",
    "error": "error",
    "time_to_goal_s": "time to goal [s]",
    "path_length_m": "path [m]",
    "turns": "turns",
    "turning_deg": "turning [°]",
    "min_obstacle_dist_m": "min obst. [m]",
    "min_person_dist_m": "min person [m]",
    "time_near_person_s": "<0.45 m [s]",
    "spl": "SPL",
    "planning_ms": "planning [ms]",
    "replans": "replans",
    "step_wall_ms": "step [ms]",
}
SUMMARY_FORMATS = {
    **{oc: ".2f" for oc in OUTCOMES}, "time_to_goal_s": ".1f", "path_length_m": ".2f", "turns": ".1f",
    "turning_deg": ".0f", "min_obstacle_dist_m": ".3f", "min_person_dist_m": ".3f",
    "time_near_person_s": ".1f", "spl": ".3f", "planning_ms": ".1f", "replans": ".1f", "step_wall_ms": ".2f",
}  # fmt: skip
_SUCCESS_METRICS = ("time_to_goal_s", "path_length_m", "turns", "turning_deg")
_ALL_METRICS = ("min_obstacle_dist_m", "min_person_dist_m", "time_near_person_s", "spl", "planning_ms",
                "replans", "step_wall_ms")  # fmt: skip


# the range of each summarised quantity (confidence intervals are clipped to it)
_BOUNDS = {
    k: (0.0, math.inf)
    for k in (
        "time_to_goal_s",
        "path_length_m",
        "turns",
        "turning_deg",
        "time_near_person_s",
        "planning_ms",
        "replans",
        "step_wall_ms",
    )
}
_BOUNDS["spl"] = (0.0, 1.0)


def summarize(episodes: Sequence[dict], agents: Sequence[str] | None = None) -> Table:
    """Per-agent summary of per-episode rows (see the module docstring)."""
    if agents is None:
        agents = list(dict.fromkeys(r["agent"] for r in episodes))
    rows = []
    for a in agents:
        eps = [r for r in episodes if r["agent"] == a]
        n = len(eps)
        row: dict[str, Any] = {"agent": a, "episodes": n}
        for oc in OUTCOMES:
            p, lo, hi = wilson_ci(sum(r["outcome"] == oc for r in eps), n)
            row[oc], row[oc + "_lo"], row[oc + "_hi"] = p, lo, hi
        row["error"] = sum(r["outcome"] == "error" for r in eps)
        succ = [r for r in eps if r["outcome"] == "success"]
        ok = [r for r in eps if r["outcome"] != "error"]
        for key in _SUCCESS_METRICS + _ALL_METRICS:
            pool = succ if key in _SUCCESS_METRICS else ok
            if key == "planning_ms":
                vals = [_nan(r.get("planning_time_s")) * 1000.0 for r in pool]
            else:
                vals = [_nan(r.get(key)) for r in pool]
            m, lo, hi = mean_ci(vals)
            lo_b, hi_b = _BOUNDS.get(key, (-math.inf, math.inf))
            if math.isfinite(lo):  # a t-interval may leave a quantity's range: clip it
                lo, hi = max(lo, lo_b), min(hi, hi_b)
            row[key], row[key + "_lo"], row[key + "_hi"] = m, lo, hi
        rows.append(row)
    return Table(rows, list(SUMMARY_HEADERS), SUMMARY_HEADERS, title="per-agent summary (mean [95 % CI])",
                 formats=SUMMARY_FORMATS)  # fmt: skip


def _default_out(scenario: str, suite: str | None) -> Path:
    if suite:
        return Path("results") / suite
    if scenario.startswith("ros:"):
        return Path("results") / ("ros_" + Path(scenario[4:]).stem)
    return Path("results") / scenario


def _check_out(out) -> Path:
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise EvaluationError(f"--out {out}: cannot write there ({exc.strerror or exc})") from None
    return out


def _check_scenario(scenario: str) -> None:
    if not isinstance(scenario, str):
        raise EvaluationError(f"scenario must be a string, got {scenario!r}")
    if scenario.startswith("ros:"):
        path = scenario[4:]
        if not path:
            raise EvaluationError("scenario 'ros:' names no map file (use ros:<path to map.yaml>)")
        from astarlab.planners import OccupancyGrid

        try:
            OccupancyGrid.from_ros_yaml(path)
        except (OSError, ValueError) as exc:
            raise EvaluationError(f"cannot read map {path}: {str(exc).splitlines()[0]}") from None
        return
    if scenario not in SCENARIOS:
        raise EvaluationError(
            f"unknown scenario {scenario!r}; valid: {', '.join(SCENARIOS)}, ros:<path to map.yaml>"
        )


def _validate(
    specs: list[AgentSpec], scenario: str, episodes: int, humans, workers: int, cfg: dict, out=None,
    skip_unavailable: list | None = None,
) -> None:  # fmt: skip
    """Validate everything up front (raises :class:`EvaluationError` with a one-line message).

    Cheap checks first (numbers, scenario, agent names), then the output folder (``out`` unless
    None), then one env and every agent are built once (unknown parameters, missing checkpoints).
    With a list ``skip_unavailable``, agents that cannot be built for lack of a module or a file
    (e.g. no PPO checkpoint) are removed from ``specs`` and appended there as ``(spec, reason)``.
    """
    if not isinstance(episodes, (int, np.integer)) or isinstance(episodes, bool) or episodes <= 0:
        raise EvaluationError(f"episodes must be a positive integer, got {episodes!r}")
    if humans is not None and (not isinstance(humans, (int, np.integer)) or humans < 0):
        raise EvaluationError(f"humans must be a non-negative integer, got {humans!r}")
    if not isinstance(workers, (int, np.integer)) or workers <= 0:
        raise EvaluationError(f"workers must be a positive integer, got {workers!r}")
    if not specs:
        raise EvaluationError("no agents given")
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        raise EvaluationError(f"duplicate agent labels: {labels}")
    _check_scenario(scenario)
    known = _agent_names()
    for s in specs:
        if s.factory is None and known is not None and s.name not in known:
            raise EvaluationError(f"unknown agent {s.name!r}; valid: {', '.join(known)}")
    if out is not None:
        _check_out(out)
    # Build the env once and every agent once: catches unknown names/params, a missing checkpoint, ...
    try:
        env = make_env(cfg)
    except Exception as exc:  # noqa: BLE001
        raise EvaluationError(
            f"cannot create the environment: {type(exc).__name__}: {_first_line(exc)}"
        ) from None
    try:
        try:
            env.reset(seed=0)
        except Exception as exc:  # noqa: BLE001
            raise EvaluationError(
                f"cannot reset scenario {scenario!r}: {type(exc).__name__}: {_first_line(exc)}"
            ) from None
        for s in list(specs):
            try:
                s.make(env)
            except (ImportError, OSError) as exc:
                if skip_unavailable is None:
                    raise EvaluationError(f"agent {s.label!r}: {_first_line(exc)}") from None
                skip_unavailable.append((s, _first_line(exc)))
                specs.remove(s)
            except Exception as exc:  # noqa: BLE001
                raise EvaluationError(f"agent {s.label!r}: {_first_line(exc)}") from None
        if not specs:
            raise EvaluationError(
                "no agent could be built: " + "; ".join(f"{s.label}: {m}" for s, m in skip_unavailable)
            )
    finally:
        env.close()


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def run(
    agents: Iterable = DEFAULT_AGENTS,
    scenario: str = "lab",
    episodes: int = 20,
    seed: int = 0,
    humans: int | None = 5,
    workers: int = 1,
    out=None,
    config: dict | None = None,
    *,
    suite: str | None = None,
    progress: bool = True,
    plots: bool = True,
    validate: bool = True,
    skip_unavailable: bool = False,
) -> Table:
    """Evaluate ``agents`` on ``episodes`` seeded episodes of ``scenario``; write results to ``out``.

    Returns the per-agent summary :class:`Table` (``.rows``, ``.to_markdown()``); its ``.episodes``
    holds every per-episode row and ``.out`` the output folder. ``out=None`` writes to
    ``results/<suite or scenario>``; ``out=False`` writes nothing. Bad input raises
    :class:`EvaluationError` before any episode runs. ``skip_unavailable=True`` (the suites' default
    agent list) drops, with a warning, an agent whose module or file is missing (e.g. no PPO
    checkpoint) instead of failing; an explicit agent list stays strict.
    """
    specs = [parse_agent(a) for a in ([agents] if isinstance(agents, (str, AgentSpec)) else agents)]
    cfg = scenario_config(scenario, humans, config)
    if out is not False:
        out = Path(_default_out(scenario, suite) if out is None else out)
    if validate:
        skipped: list | None = [] if skip_unavailable else None
        _validate(specs, scenario, episodes, humans, workers, cfg, None if out is False else out, skipped)
        for s, why in skipped or []:
            print(f"astarlab-evaluate: warning: skipping agent {s.label!r}: {why}", file=sys.stderr)
    if out is not False:
        out = _check_out(out)
    tasks = [
        _Task(order=i * len(specs) + j, spec=s, scenario=scenario, episode=i, seed=episode_seed(seed, i),
              humans=humans, config=config)
        for i in range(int(episodes))
        for j, s in enumerate(specs)
    ]  # fmt: skip
    results = _execute(tasks, int(workers), progress, desc=f"{suite or scenario}")
    rows = sorted(
        (r for r, _ in results), key=lambda r: ([s.label for s in specs].index(r["agent"]), r["episode"])
    )
    trajs = {(r["agent"], r["episode"]): t for r, t in results}
    table = summarize(rows, [s.label for s in specs])
    table.episodes = rows
    if out is not False:
        table.out = out
        write_results(
            out,
            rows,
            table,
            meta=dict(
                scenario=scenario,
                episodes=episodes,
                seed=seed,
                humans=humans,
                config=config,
                suite=suite,
                agents=[s.label for s in specs],
            ),
        )
        if plots:
            if scenario == "random":  # a new map every episode: show the first few, each on its own
                grid = {i: _scenario_grid(cfg, episode_seed(seed, i)) for i in range(min(int(episodes), 4))}
            else:
                grid = _scenario_grid(cfg, episode_seed(seed, 0))
            plot_trajectories(out / "trajectories.png", rows, trajs, grid, [s.label for s in specs])
            plot_metrics(out / "metrics.png", table)
    return table


def _scenario_grid(cfg: dict, seed: int = 0):
    """The static map of the scenario's episode reset with ``seed`` (None if it cannot be built)."""
    try:
        env = make_env(cfg)
        try:
            env.reset(seed=int(seed))
            return env.unwrapped.static_map
        finally:
            env.close()
    except Exception:  # noqa: BLE001
        return None


# ============================================================================================== writing
def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    return _finite_or_none(v)


def write_episodes(out: Path, rows: Sequence[dict]) -> None:
    out = Path(out)
    with open(out / "episodes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(EPISODE_COLUMNS), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            cells = {k: _finite_or_none(r.get(k)) for k in EPISODE_COLUMNS}
            w.writerow({k: "" if v is None else v for k, v in cells.items()})
    data = [_jsonable({k: r.get(k) for k in EPISODE_COLUMNS}) for r in rows]
    (out / "episodes.json").write_text(json.dumps(data, indent=1))


def write_results(out: Path, rows: Sequence[dict], table: Table, meta: dict | None = None) -> None:
    """Write ``episodes.csv``, ``episodes.json``, ``summary.md`` and ``summary.json`` into ``out``."""
    out = Path(out)
    write_episodes(out, rows)
    head = ""
    if meta:
        head = (
            "# AStarLab evaluation\n\n"
            + "".join(f"- {k}: {v}\n" for k, v in meta.items() if v is not None)
            + "\n"
        )
    counts = "Outcome counts: " + "; ".join(
        f"{a}: " + ", ".join(f"{oc} {sum(r['outcome'] == oc for r in rows if r['agent'] == a)}"
                             for oc in (*OUTCOMES, "error"))
        for a in dict.fromkeys(r["agent"] for r in rows)
    )  # fmt: skip
    (out / "summary.md").write_text(head + table.to_markdown() + "\n\n" + counts + "\n")
    summary = {"meta": _jsonable(meta or {}), "rows": _jsonable(table.rows)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))


# ================================================================================================ plots
_OUTCOME_COLOURS = {"success": "tab:green", "collision_obstacle": "tab:red", "collision_human": "tab:purple",
                    "timeout": "tab:orange", "error": "black"}  # fmt: skip


class _Figures:
    """Matplotlib's object-oriented API only (``Figure`` + Agg canvas): no pyplot state and no
    backend switch, so plotting from a notebook leaves its inline backend alone."""

    @staticmethod
    def subplots(nrows=1, ncols=1, figsize=None, squeeze=True):
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize)
        return fig, fig.subplots(nrows, ncols, squeeze=squeeze)

    @staticmethod
    def Line2D(*args, **kwargs):  # noqa: N802 -- mirrors matplotlib's name
        from matplotlib.lines import Line2D

        return Line2D(*args, **kwargs)

    @staticmethod
    def colours(name: str, values):
        import matplotlib

        return matplotlib.colormaps[name](values)

    @staticmethod
    def close(fig) -> None:
        fig.clear()


def _plt():
    return _Figures


def _draw_map(ax, grid) -> None:
    if grid is None:
        return
    ax.imshow(grid.occupied, origin="lower", extent=grid.extent, cmap="Greys", vmin=0, vmax=1.4,
              interpolation="nearest")  # fmt: skip
    ax.set_xlim(grid.extent[0], grid.extent[1])
    ax.set_ylim(grid.extent[2], grid.extent[3])


def plot_trajectories(path, rows, trajs, grid, agents) -> None:
    """The map and every driven path (colour = outcome), starts (o) and goals (*).

    ``grid`` is one map (one panel per agent) or ``{episode: map}`` when each episode has its own
    map (the ``random`` scenario): then one panel per agent and shown episode.
    """
    plt = _plt()
    if isinstance(grid, dict):
        eps = sorted(grid)
        panels = [(a, [e], grid[e], f"{a} · episode {e}") for a in agents for e in eps]
        cols = max(1, len(eps))
    else:
        panels = [(a, None, grid, a) for a in agents]
        cols = min(len(panels), 5)
    nrows = int(math.ceil(len(panels) / cols))
    g0 = next((p[2] for p in panels if p[2] is not None), None)
    aspect = 1.0 if g0 is None else g0.height * g0.resolution / (g0.width * g0.resolution)
    fig, axes = plt.subplots(nrows, cols, figsize=(3.2 * cols, 3.2 * aspect * nrows + 0.6), squeeze=False)
    for ax, (a, only, g, title) in zip(axes.flat, panels):
        _draw_map(ax, g)
        for r in (r for r in rows if r["agent"] == a and (only is None or r["episode"] in only)):
            t = trajs.get((a, r["episode"]))
            if t is None or len(t["x"]) == 0:
                continue
            ax.plot(t["x"], t["y"], "-", lw=0.8, color=_OUTCOME_COLOURS.get(r["outcome"], "grey"), alpha=0.8)
            ax.plot(t["x"][0], t["y"][0], "o", ms=3, color="tab:blue")
            if r.get("goal_x") is not None:
                ax.plot(r["goal_x"], r["goal_y"], "*", ms=6, color="gold", mec="k", mew=0.3)
        ax.set_title(title, fontsize=9)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    handles = [plt.Line2D([], [], color=c, label=k) for k, c in _OUTCOME_COLOURS.items()]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_metrics(path, table: Table) -> None:
    """Bar charts (with 95 % intervals) of the main summary metrics."""
    plt = _plt()
    keys = ["success", "collision_obstacle", "collision_human", "spl", "time_to_goal_s", "path_length_m",
            "turns", "min_person_dist_m", "time_near_person_s"]  # fmt: skip
    fig, axes = plt.subplots(3, 3, figsize=(12, 8.5))
    labels = [r["agent"] for r in table.rows]
    x = np.arange(len(labels))
    for ax, k in zip(axes.flat, keys):
        m = np.array([_nan(r.get(k)) for r in table.rows])
        lo = np.array([_nan(r.get(k + "_lo")) for r in table.rows])
        hi = np.array([_nan(r.get(k + "_hi")) for r in table.rows])
        err = np.vstack([np.where(np.isfinite(lo), m - lo, 0), np.where(np.isfinite(hi), hi - m, 0)])
        ax.bar(x, np.nan_to_num(m), yerr=np.clip(np.nan_to_num(err), 0, None), capsize=3, color="tab:blue",
               alpha=0.8)  # fmt: skip
        ax.set_title(SUMMARY_HEADERS.get(k, k), fontsize=9)
        ax.set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
        ax.tick_params(axis="y", labelsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# =============================================================================================== suites
QUICK = dict(agents=DEFAULT_AGENTS, scenario="lab", episodes=20, humans=5)
CROWD = dict(agents=DEFAULT_AGENTS, scenario="lab", episodes=20, humans=10,
             config={"humans_react_to_robot": False})  # fmt: skip


def suite_quick(seed: int = 0, workers: int = 2, out=None, **kw) -> Table:
    """5 agents x 20 lab episodes with 5 people (the ``make demo`` job)."""
    params = {**QUICK, "skip_unavailable": "agents" not in kw, **kw}
    return run(seed=seed, workers=workers, out=out, suite="quick", **params)


def suite_crowd(seed: int = 0, workers: int = 2, out=None, **kw) -> Table:
    """5 agents x 20 lab episodes with 10 people who do not react to the robot."""
    params = {**CROWD, "skip_unavailable": "agents" not in kw, **kw}
    return run(seed=seed, workers=workers, out=out, suite="crowd", **params)


# ========================================================================================== paper suite
#: The default safety margins swept on the standing-person table (the improved agent's extra inflation).
SAFETY_MARGINS = (0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)
#: Simulated time limit (s) of the Table 2 and standing-person runs: the paper drove every run to its end
#: (its own A* runs take up to 80 s at 0.5 m/s), so the env's 60 s default must not cut a slow motion short.
PAPER_EPISODE_SECONDS = 300.0
#: The two motions compared: the paper's (rotate in place, drive straight, stop at each vertex) and ours.
TRACKERS = ("stop_and_turn", "pure_pursuit")
_TRACKER_NAMES = {"stop_and_turn": "stop-and-turn (the paper's motion)",
                  "pure_pursuit": "regulated pure pursuit"}  # fmt: skip
PUBLISHED_FILE = Path(__file__).resolve().parent / "paper_published.json"


def published() -> dict:
    """The paper's published numbers (``paper_published.json``, shipped with the package; its
    ``provenance`` key says where they come from)."""
    return json.loads(PUBLISHED_FILE.read_text())


PAPER_DEFINITIONS = f"""\
Definitions (all computed by the harness from the recorded trajectory, never by the agents):

* **path length** -- distance driven by the robot (sum of distances between consecutive recorded
  positions, one per 0.1 s control step). Table 1 and the "planned" columns are lengths of the
  planned polylines instead.
* **inflection points** (Table 1) -- interior nodes of the planned polyline where its direction changes
  (`astarlab.planners.path_metrics`).
* **any-angle optimum** -- the exact Euclidean shortest path on the same inflated grid
  (`astarlab.planners.any_angle_shortest_path`); "÷ opt." is a path's length over it (>= 1).
* **number of turns** -- maximal runs of consecutive control steps with |omega| > {TURN_OMEGA_THRESHOLD} rad/s
  (omega from consecutive recorded headings) of one sign, whose net heading change exceeds
  {TURN_MIN_ANGLE_DEG:.0f} deg.
* **time of movement** -- simulated time from reset to reaching the goal (successful runs).
* **iterations** -- layers of the paper's loop iterative optimization that removed nodes, for the
  start/goal pair on the agent's planning map (the lab map inflated by robot radius + safety margin).
* **minimum safe distance** -- the smallest distance between the robot's and the person's surfaces
  (robot radius 0.2 m, person radius from the env) over the whole episode.
* **detour window** (standing person; `detour_window`) -- starts at the last state before the robot
  first leaves its straight route (centre farther than {DETOUR_TOLERANCE} m from the start -> goal segment,
  still short of the person); ends at the first later state in which it is back within {DETOUR_TOLERANCE} m
  of the route past the person (or at the goal, if it arrives before rejoining).
  **Bypass distance** = distance driven inside the window; **avoidance time** = its duration.
* **3 m window** (`avoidance_window`; extra columns, and the dynamic-person table) -- starts when
  the person's centre is within {AVOID_TRIGGER_RANGE:.0f} m of the robot's and within
  +-{AVOID_FRONT_DEG:.0f} deg of its heading; ends at the first later state with the person behind
  the robot (relative bearing > 90 deg) and the robot heading within {AVOID_GOAL_HEADING_DEG:.0f} deg
  of its goal. It includes the approach, which is the same for both agents.
* **deviation** (dynamic person) -- the largest distance of the robot from its start -> goal line, and of
  the person from their own straight crossing line.
* **reduction** -- (baseline - improved) / baseline x 100 %, on the mean row of the means (as the paper's
  mean rows are): positive means the improved A* agent is shorter / faster / has fewer turns (for the
  safe distance: positive means it passes closer). A run that fails (collision, timeout) has no
  bypass or avoidance time ("–").
"""


def _lab_grid():
    from astarlab.envs.scenarios import lab_map

    return lab_map()


def _agent_default(name: str, key: str, fallback):
    try:
        from astarlab.agents.registry import agent_defaults

        return agent_defaults(name).get(key, fallback)
    except Exception:  # noqa: BLE001
        return fallback


def _reduction(base, new) -> float:
    base, new = _nan(base), _nan(new)
    if not (math.isfinite(base) and math.isfinite(new)) or base <= 0:
        return math.nan  # a relative change of a zero or negative baseline means nothing
    return 100.0 * (base - new) / base


def _pct(v) -> str:
    v = _nan(v)
    return "–" if not math.isfinite(v) else f"{v + 0.0:+.1f} %"


def _layers_of(grid, cells):
    """``[(label suffix, cells)]`` of the loop-optimization layers of a cell path (at least one)."""
    from astarlab.planners import loop_optimize

    return [np.asarray(c) for c in loop_optimize(grid, cells)]


def _path_row(name: str, pts, base_len: float, optimum: float, paper: dict | None) -> dict:
    from astarlab.planners import path_metrics

    m = path_metrics(pts)
    paper = paper or {}
    return {
        "path": name,
        "nodes": int(m["nodes"]),
        "inflection_points": int(m["inflection_points"]),
        "paper_inflection_points": paper.get("inflection_points", math.nan),
        "length_m": float(m["length"]),
        "paper_length_m": paper.get("length_m", math.nan),
        "length_reduction": _pct(_reduction(base_len, m["length"])),
        "over_optimum": float(m["length"]) / optimum if optimum > 0 else math.nan,
        "turning_deg": math.degrees(float(m["turning_angle"])),
    }


def _optimum(grid, start_cell, goal_cell) -> float:
    from astarlab.planners import any_angle_shortest_path

    res = any_angle_shortest_path(grid, start_cell, goal_cell)
    return float(res.length) if res.found else math.nan


def paper_table1(grid=None, pair=None, robot_radius: float | None = None) -> tuple[Table, dict]:
    """Table 1: inflection points and length of the A* path and of every loop-optimization layer,
    with the paper's three published columns beside ours and each length over the exact any-angle
    optimum.

    ``pair`` defaults to the longest (by A* length) of ``TABLE2_PAIRS``; plans on the lab map
    inflated by the robot radius. Extra, labelled rows: weighted A* with D = 2 and D = 5 and a
    4-connected shortest path (alternative "traditional A*" baselines), each with its loop
    optimization. Returns the table and ``{"grid", "start", "goal", "paths", "robot_radius",
    "optimum_m", "inflection_range"}`` (``paths`` for the Figure 7/8 analogue).
    """
    from astarlab.envs.scenarios import TABLE2_PAIRS
    from astarlab.planners import plan, plan_world
    from astarlab.planners.analysis import four_connected_path, inflection_range

    grid = _lab_grid() if grid is None else grid
    rr = 0.2 if robot_radius is None else float(robot_radius)
    if pair is None:
        lengths = [plan_world(grid, s, g, method="astar", robot_radius=rr).length for s, g in TABLE2_PAIRS]
        pair = TABLE2_PAIRS[int(np.argmin([-v if math.isfinite(v) else math.inf for v in lengths]))]
    start, goal = (tuple(float(v) for v in p) for p in pair)
    inflated = grid.inflate(rr)
    sc, gc = (tuple(int(v) for v in inflated.world_to_cell(p)) for p in (start, goal))
    a = plan(inflated, sc, gc, method="astar")
    if not a.found:
        raise RuntimeError(f"Table 1 pair {start} -> {goal} has no path on the lab map inflated by {rr} m")
    pub = published()["table1"]
    opt = _optimum(inflated, sc, gc)
    paths = {"traditional A*": np.asarray(a.points)}
    layers = _layers_of(inflated, a.cells)
    for i in range(max(2, len(layers))):
        paths[f"improved, iteration {i + 1}"] = inflated.cell_to_world(layers[min(i, len(layers) - 1)])
    rows = [_path_row(n, p, a.length, opt, pub.get(n)) for n, p in paths.items()]
    for i, r in enumerate(rows[1:]):
        if i >= len(layers) - 1:
            r["path"] += " (converged)" if i == len(layers) - 1 else " (= converged, no change)"
    extra = []
    for label, cells in (
        ("extra: weighted A*, D = 2", plan(inflated, sc, gc, method="astar", weight=2.0).cells),
        ("extra: weighted A*, D = 5", plan(inflated, sc, gc, method="astar", weight=5.0).cells),
        ("extra: 4-connected shortest path", four_connected_path(inflated, sc, gc)),
    ):
        pts = inflated.cell_to_world(cells)
        extra.append(_path_row(label, pts, a.length, opt, None))
        imp = _layers_of(inflated, cells)
        extra.append(_path_row(f"{label[7:]} + loop optimization ({len(imp)} it.)",
                               inflated.cell_to_world(imp[-1]), a.length, opt, None))  # fmt: skip
        extra[-1]["path"] = "extra: " + extra[-1]["path"]
    rows += extra
    lo, hi = inflection_range(inflated, sc, gc)
    headers = {"path": "path", "nodes": "nodes", "inflection_points": "inflection points",
               "paper_inflection_points": "paper", "length_m": "length [m]", "paper_length_m": "paper [m]",
               "length_reduction": "length vs A*", "over_optimum": "÷ opt.",
               "turning_deg": "turning [°]"}  # fmt: skip
    f1 = {"length_m": ".2f", "paper_length_m": ".3f", "over_optimum": ".3f", "turning_deg": ".0f",
          "paper_inflection_points": ".0f"}  # fmt: skip
    table = Table(rows, list(headers), headers, title=f"Table 1: {start} -> {goal}", formats=f1)
    info = {"grid": grid, "start": start, "goal": goal, "paths": paths, "robot_radius": rr,
            "optimum_m": opt, "inflection_range": (lo, hi)}  # fmt: skip
    return table, info


def paper_optimum_ratios(grid=None, robot_radius: float = 0.2) -> Table:
    """Every Table 2 pair on the Table 1 map: A*, improved and Theta* lengths over the any-angle optimum."""
    from astarlab.envs.scenarios import TABLE2_PAIRS
    from astarlab.planners import plan

    grid = _lab_grid() if grid is None else grid
    inflated = grid.inflate(float(robot_radius))
    rows = []
    for p, (s, g) in enumerate(TABLE2_PAIRS):
        sc, gc = (tuple(int(v) for v in inflated.world_to_cell(q)) for q in (s, g))
        opt = _optimum(inflated, sc, gc)
        row = {"pair": str(p + 1), "optimum_m": opt}
        for m in ("astar", "improved", "theta_star"):
            row[m] = plan(inflated, sc, gc, method=m).length / opt
        rows.append(row)
    headers = {"pair": "pair", "optimum_m": "any-angle optimum [m]", "astar": "A* ÷ opt.",
               "improved": "improved ÷ opt.", "theta_star": "Theta* ÷ opt."}  # fmt: skip
    fmt = {"optimum_m": ".3f", "astar": ".4f", "improved": ".4f", "theta_star": ".4f"}
    return Table(rows, list(headers), headers, title="length over the any-angle optimum", formats=fmt)


def _start_pose(start, goal) -> tuple[float, float, float]:
    return (float(start[0]), float(start[1]), math.atan2(goal[1] - start[1], goal[0] - start[0]))


def _label(name: str, tracker: str, margin: float | None = None, default_margin: float = 0.1) -> str:
    """The agent spec string of a paper-suite run (the default tracker and margin are not spelled)."""
    params = []
    if margin is not None and margin != default_margin:
        params.append(f"safety_margin={margin}")
    if tracker != "pure_pursuit" and name != "apf":
        params.append(f"tracker={tracker}")
    return name + (":" + ",".join(params) if params else "")


def _paper_tasks(seed: int, pairs, routes, variants, margins, default_margin: float,
                 person_reacts: bool = True) -> list[_Task]:  # fmt: skip
    from astarlab.envs.scenarios import TABLE2_PAIRS, standing_person

    tasks: list[_Task] = []

    def add(label, scenario, ep, s, config, opts):
        tasks.append(_Task(len(tasks), parse_agent(label), scenario, ep, s, None, config, opts))

    long_run = {"max_episode_seconds": PAPER_EPISODE_SECONDS}
    for p in pairs:  # Table 2: the lab, no people
        start, goal = TABLE2_PAIRS[p]
        opts = {"start": _start_pose(start, goal), "goal": tuple(map(float, goal)), "humans": []}
        for tracker in TRACKERS:
            for name in ("astar", "improved_astar"):
                lab_cfg = {**long_run, "num_humans": 0}
                add(_label(name, tracker), "lab", p, episode_seed(seed, p), lab_cfg, opts)
    for r in routes:  # Table 3: a person standing on the route
        start, goal, humans = standing_person(r)
        opts = {"start": start, "goal": goal, "humans": humans}
        add("apf", "crossing", 100 + r, episode_seed(seed, 2000 + r), long_run, opts)
        for tracker in TRACKERS:
            for m in margins:
                add(_label("improved_astar", tracker, m, default_margin), "crossing", 100 + r,
                    episode_seed(seed, 2000 + r), long_run, opts)  # fmt: skip
    for v in variants:  # the dynamic person: the crossing variants
        cfg = {"crossing_variant": v, "humans_react_to_robot": bool(person_reacts)}
        for label in ("apf", *(_label("improved_astar", t) for t in TRACKERS)):
            add(label, "crossing", v, episode_seed(seed, 1000 + v), cfg, None)
    return tasks


def _t2_planned(grid, start, goal, inflation: float) -> dict:
    """Planned-path metrics of one Table 2 pair on the agents' planning map."""
    from astarlab.planners import path_metrics, plan

    inflated = grid.inflate(inflation)
    sc, gc = (tuple(int(v) for v in inflated.world_to_cell(q)) for q in (start, goal))
    a = plan(inflated, sc, gc, method="astar")
    imp = plan(inflated, sc, gc, method="improved")
    if not (a.found and imp.found):
        return {"iterations": 0}
    pa, pi = path_metrics(a.points), path_metrics(imp.points)
    return {"plan_len_astar": pa["length"], "plan_len_improved": pi["length"],
            "plan_infl_astar": pa["inflection_points"], "plan_infl_improved": pi["inflection_points"],
            "plan_opt": _optimum(inflated, sc, gc), "iterations": len(imp.layers)}  # fmt: skip


def _compare_rows(pairs_, metrics, paper_rows, base: str, new: str) -> list[dict]:
    """Rows ``{label, <m>_<base>, <m>_<new>, <m>_red, paper_<m>_...}`` for ``(label, base row,
    new row)`` triples and a mean row (means of the finite pairs, reduction of the means)."""
    rows = []
    for (label, a, b), pub in zip(pairs_, paper_rows):
        row = {"label": label}
        for key, m in metrics:
            row[f"{m}_{base}"], row[f"{m}_{new}"] = _nan(a.get(key)), _nan(b.get(key))
            row[f"{m}_red"] = _pct(_reduction(row[f"{m}_{base}"], row[f"{m}_{new}"]))
            for who in (base, new):
                row[f"paper_{m}_{who}"] = _nan((pub or {}).get(f"{m}_{who}"))
            row[f"paper_{m}_red"] = _pct(_reduction(row[f"paper_{m}_{base}"], row[f"paper_{m}_{new}"]))
        row["outcomes"] = f"{a.get('outcome', '–')} / {b.get('outcome', '–')}"
        rows.append(row)
    mean = {"label": "mean", "outcomes": ""}
    for _, m in metrics:
        both = [r for r in rows if math.isfinite(r[f"{m}_{base}"]) and math.isfinite(r[f"{m}_{new}"])]
        for pre in ("", "paper_"):
            src = both if not pre else rows
            for who in (base, new):
                mean[f"{pre}{m}_{who}"] = mean_ci([r[f"{pre}{m}_{who}"] for r in src])[0]
            mean[f"{pre}{m}_red"] = _pct(_reduction(mean[f"{pre}{m}_{base}"], mean[f"{pre}{m}_{new}"]))
    rows.append(mean)
    return rows


def _compare_headers(metrics_labels, base_label: str, new_label: str, base: str, new: str) -> dict:
    h = {"label": "pair"}
    for m, text in metrics_labels:
        h[f"{m}_{base}"] = f"{text} {base_label}"
        h[f"{m}_{new}"] = f"{text} {new_label}"
        h[f"{m}_red"] = "red."
        h[f"paper_{m}_{base}"] = f"paper {base_label}"
        h[f"paper_{m}_{new}"] = f"paper {new_label}"
        h[f"paper_{m}_red"] = "paper red."
    return h


def paper_table2(results, grid, pairs, inflation: float, tracker: str = "stop_and_turn") -> Table:
    """Table 2 from the driven runs with one tracker: astar vs improved_astar on the Table 2 pairs,
    the paper's published values beside ours, and the planned paths' metrics."""
    from astarlab.envs.scenarios import TABLE2_PAIRS

    by = {(r["agent"], r["episode"]): r for r, _ in results if r["scenario"] == "lab"}
    pub = {row["pair"]: row for row in published()["table2"]}
    triples, paper_rows, planned = [], [], []
    for p in pairs:
        a, b = dict(by[(_label("astar", tracker), p)]), dict(by[(_label("improved_astar", tracker), p)])
        for r in (a, b):
            r["time_to_goal_s"] = r["time_to_goal_s"] if r["success"] else None
        start, goal = TABLE2_PAIRS[p]
        pl = _t2_planned(grid, start, goal, inflation)
        b = {**b, "iterations": pl.get("iterations")}
        triples.append((f"{p + 1}: ({start[0]:.2f}, {start[1]:.2f}) -> ({goal[0]:.2f}, {goal[1]:.2f})", a, b))
        paper_rows.append(pub.get(p + 1))
        planned.append(pl)
    metrics = (("path_length_m", "length"), ("turns", "turns"), ("time_to_goal_s", "time"))
    rows = _compare_rows(triples, metrics, paper_rows, "astar", "improved")
    for row, pl, pr in zip(rows, planned, paper_rows):
        row.update({k: _nan(pl.get(k)) for k in ("plan_len_astar", "plan_len_improved", "plan_infl_astar",
                                                   "plan_infl_improved", "iterations")})  # fmt: skip
        row["paper_iterations"] = _nan((pr or {}).get("iterations"))
    mean = rows[-1]
    for k in ("plan_len_astar", "plan_len_improved", "plan_infl_astar", "plan_infl_improved", "iterations",
              "paper_iterations"):
        mean[k] = mean_ci([r[k] for r in rows[:-1]])[0]
    headers = _compare_headers([("length", "length [m]"), ("turns", "turns"), ("time", "time [s]")],
                               "A*", "impr.", "astar", "improved")  # fmt: skip
    headers.update({"iterations": "iterations", "paper_iterations": "paper it.",
                    "plan_len_astar": "planned length A* [m]", "plan_len_improved": "planned impr. [m]",
                    "plan_infl_astar": "planned infl. A*", "plan_infl_improved": "planned infl. impr.",
                    "outcomes": "outcome A* / impr."})  # fmt: skip
    fmt = {k: ".2f" for k in headers if k.endswith(("length_astar", "length_improved")) or "plan_len" in k}
    fmt.update({k: ".1f" for k in headers if k.endswith(("time_astar", "time_improved", "turns_astar",
                                                          "turns_improved", "iterations"))})  # fmt: skip
    fmt.update({"plan_infl_astar": ".1f", "plan_infl_improved": ".1f"})
    return Table(rows, list(headers), headers, title=f"Table 2 ({_TRACKER_NAMES[tracker]})", formats=fmt)


def _standing_metrics(r: dict, traj: dict, robot_radius: float, human_radius: float) -> dict:
    """Min distance, detour window and 3 m window of one standing-person run."""
    from astarlab.envs.scenarios import STANDING_ROUTES

    out = {"min_person_dist_m": math.nan, "bypass_distance_m": math.nan, "avoidance_time_s": math.nan,
           "bypass_3m": math.nan, "time_3m": math.nan}  # fmt: skip
    if r["outcome"] == "error" or not len(traj["t"]):
        return out
    goal = (r["goal_x"], r["goal_y"])
    m3 = avoidance_metrics(traj, goal, robot_radius, human_radius)
    out["min_person_dist_m"] = m3["min_person_dist_m"]
    if r["outcome"] == "collision_human":
        return out  # the avoidance failed: no bypass, no avoidance time
    out["bypass_3m"], out["time_3m"] = m3["bypass_distance_m"], m3["avoidance_time_s"]
    start, route_goal = STANDING_ROUTES[int(r["episode"]) - 100]
    xy = np.column_stack([traj["x"], traj["y"]])
    person = np.asarray(traj["humans"], dtype=float)[0, 0]
    win = detour_window(xy, start, route_goal, person, completed=r["outcome"] == "success")
    if win is not None:
        k0, k1 = win
        out["bypass_distance_m"] = path_length(xy[k0 : k1 + 1])
        out["avoidance_time_s"] = float(traj["t"][k1] - traj["t"][k0])
    return out


def paper_table3(results, routes, tracker: str, robot_radius: float = 0.2, human_radius: float = 0.25,
                 default_margin: float = 0.1) -> tuple[Table, dict]:  # fmt: skip
    """Table 3 as the paper ran it: a person standing on each of the five routes, APF vs the
    improved A* agent (with ``tracker``), the paper's published values beside ours."""
    per = {}
    for r, traj in results:
        if r["scenario"] == "crossing" and r["episode"] >= 100:
            per[(r["agent"], r["episode"])] = {**r, **_standing_metrics(r, traj, robot_radius, human_radius)}
    pub = {row["setup"]: row for row in published()["table3"]}
    label = _label("improved_astar", tracker)
    triples = [(str(k + 1), per[("apf", 100 + k)], per[(label, 100 + k)]) for k in routes]
    metrics = (("min_person_dist_m", "dist"), ("bypass_distance_m", "bypass"), ("avoidance_time_s", "time"))
    rows = _compare_rows(triples, metrics, [pub.get(k + 1) for k in routes], "apf", "improved")
    if len(routes) == len(pub):  # the paper's own mean row
        mean_pub = published()["table3_mean"]
        for _, m in metrics:
            for who in ("apf", "improved"):
                rows[-1][f"paper_{m}_{who}"] = mean_pub[f"{m}_{who}"]
    for row, (_, a, b) in zip(rows, triples):
        for who, src in (("apf", a), ("improved", b)):
            row[f"bypass3_{who}"], row[f"time3_{who}"] = src["bypass_3m"], src["time_3m"]
    for k in ("bypass3_apf", "bypass3_improved", "time3_apf", "time3_improved"):
        rows[-1][k] = mean_ci([r[k] for r in rows[:-1]])[0]
    headers = _compare_headers([("dist", "min dist [m]"), ("bypass", "bypass [m]"), ("time", "avoid. [s]")],
                               "APF", "impr.", "apf", "improved")  # fmt: skip
    headers["label"] = "set-up"
    headers.update({"bypass3_apf": "3 m window bypass APF", "bypass3_improved": "3 m impr.",
                    "time3_apf": "3 m window time APF", "time3_improved": "3 m impr.",
                    "outcomes": "outcome APF / impr."})  # fmt: skip
    fmt = {k: ".3f" for k in headers if "dist_" in k or "bypass" in k}
    fmt.update({k: ".1f" for k in headers if "time" in k and not k.endswith("_red")})
    table = Table(rows, list(headers), headers, title=f"Table 3 ({_TRACKER_NAMES[tracker]})", formats=fmt)
    return table, per


def paper_margin_sweep(per: dict, routes, margins, tracker: str, default_margin: float) -> tuple[Table, dict]:
    """The improved agent with more safety margin on the standing-person routes, against APF."""
    apf = [per[("apf", 100 + k)] for k in routes]
    ref = {key: mean_ci([e[key] for e in apf])[0]
           for key in ("min_person_dist_m", "bypass_distance_m", "avoidance_time_s")}  # fmt: skip
    rows = [{"agent": "APF", "margin": math.nan, "success": f"{sum(e['success'] for e in apf)}/{len(apf)}",
             "min_dist": ref["min_person_dist_m"], "bypass": ref["bypass_distance_m"],
             "avoid_time": ref["avoidance_time_s"], "bypass_red": "", "time_red": ""}]  # fmt: skip
    for m in margins:
        eps = [per[(_label("improved_astar", tracker, m, default_margin), 100 + k)] for k in routes]
        row = {"agent": f"improved A*, margin {m:.2f} m", "margin": m,
               "success": f"{sum(e['success'] for e in eps)}/{len(eps)}",
               "min_dist": mean_ci([e["min_person_dist_m"] for e in eps])[0],
               "bypass": mean_ci([e["bypass_distance_m"] for e in eps])[0],
               "avoid_time": mean_ci([e["avoidance_time_s"] for e in eps])[0]}  # fmt: skip
        row["bypass_red_v"] = _reduction(ref["bypass_distance_m"], row["bypass"])
        row["time_red_v"] = _reduction(ref["avoidance_time_s"], row["avoid_time"])
        row["bypass_red"], row["time_red"] = _pct(row["bypass_red_v"]), _pct(row["time_red_v"])
        rows.append(row)
    match = next((r for r in rows[1:] if _nan(r["min_dist"]) >= _nan(ref["min_person_dist_m"])), None)
    headers = {"agent": "agent", "success": "success", "min_dist": "mean min dist [m]",
               "bypass": "mean bypass [m]", "avoid_time": "mean avoid. time [s]",
               "bypass_red": "bypass red. vs APF", "time_red": "time red. vs APF"}  # fmt: skip
    fmt = {"min_dist": ".3f", "bypass": ".3f", "avoid_time": ".1f"}
    title = f"safety margin sweep ({_TRACKER_NAMES[tracker]})"
    return Table(rows, list(headers), headers, title=title, formats=fmt), {"match": match, "apf": ref}


def paper_dynamic(results, variants, robot_radius: float = 0.2, human_radius: float = 0.25) -> Table:
    """The walking person (the ``crossing`` variants): APF and the improved agent with each tracker;
    not in the paper. Also how far the robot and the person left their straight lines."""
    from astarlab.envs.scenarios import CROSSING_VARIANTS

    idx = {(r["agent"], r["episode"]): (r, t) for r, t in results if r["scenario"] == "crossing"}
    rows = []
    for v in variants:
        for label in ("apf", *(_label("improved_astar", t) for t in TRACKERS)):
            r, traj = idx[(label, v)]
            row = {"variant": str(v), "agent": label, "outcome": r["outcome"], "replans": r["replans"]}
            m = {"min_person_dist_m": math.nan, "bypass_distance_m": math.nan, "avoidance_time_s": math.nan}
            row["robot_dev"] = row["person_dev"] = math.nan
            if r["outcome"] != "error" and len(traj["t"]):
                m = avoidance_metrics(traj, (r["goal_x"], r["goal_y"]), robot_radius, human_radius)
                if r["outcome"] == "collision_human":
                    m["bypass_distance_m"] = m["avoidance_time_s"] = math.nan
                xy = np.column_stack([traj["x"], traj["y"]])
                row["robot_dev"] = max_deviation(xy, xy[0], goal=(r["goal_x"], r["goal_y"]))
                hum = np.asarray(traj["humans"], dtype=float)[:, 0]
                ang = math.radians(CROSSING_VARIANTS[v]["angle_deg"])
                row["person_dev"] = max_deviation(hum, hum[0], direction=ang)
            row.update(m)
            rows.append(row)
    headers = {"variant": "variant", "agent": "agent", "outcome": "outcome",
               "min_person_dist_m": "min dist [m]", "bypass_distance_m": "3 m window bypass [m]",
               "avoidance_time_s": "3 m window time [s]", "robot_dev": "robot deviation [m]",
               "person_dev": "person deviation [m]", "replans": "replans"}  # fmt: skip
    fmt = {"min_person_dist_m": ".3f", "bypass_distance_m": ".2f", "avoidance_time_s": ".1f",
           "robot_dev": ".2f", "person_dev": ".2f"}  # fmt: skip
    return Table(rows, list(headers), headers, title="dynamic person (not in the paper)", formats=fmt)


def _plot_table1(path, t1info) -> None:
    plt = _plt()
    grid = t1info["grid"]
    fig, ax = plt.subplots(figsize=(5.5, 7.5))
    _draw_map(ax, grid.inflate(t1info["robot_radius"]))
    _draw_map(ax, grid)
    paths = {k: v for k, v in t1info["paths"].items()}
    colours = plt.colours("viridis", np.linspace(0, 0.9, len(paths)))
    for (name, pts), col in zip(paths.items(), colours):
        style = dict(color="tab:red", lw=1.0) if name.startswith("traditional") else dict(color=col, lw=1.6)
        ax.plot(pts[:, 0], pts[:, 1], "-", label=name, **style)
        if not name.startswith("traditional"):
            ax.plot(pts[:, 0], pts[:, 1], "o", ms=3, color=style["color"])
    ax.plot(*t1info["start"], "o", color="tab:blue", ms=7, label="start")
    ax.plot(*t1info["goal"], "*", color="gold", mec="k", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Figure 7/8 analogue: A* path and loop-optimization layers", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


_RUN_COLOURS = ("tab:red", "tab:green", "tab:orange", "tab:blue", "tab:purple", "tab:brown")


def _plot_runs(path, results, grid, keys, panels, title, people=False) -> None:
    plt = _plt()
    n = len(panels)
    cols = min(n, 5)
    nrows = int(math.ceil(n / cols))
    aspect = 1.0 if grid is None else grid.height / grid.width
    fig, axes = plt.subplots(nrows, cols, figsize=(3.2 * cols, 3.2 * aspect * nrows + 0.8), squeeze=False)
    idx = {(r["scenario"], r["agent"], r["episode"]): (r, t) for r, t in results}
    for ax, (scenario, ep, label) in zip(axes.flat, panels):
        _draw_map(ax, grid)
        for agent, colour in zip(keys, _RUN_COLOURS):
            hit = idx.get((scenario, agent, ep))
            if hit is None or not len(hit[1]["x"]):
                continue
            r, t = hit
            ax.plot(t["x"], t["y"], "-", lw=1.2, color=colour, label=f"{agent} ({r['outcome']})")
            ax.plot(t["x"][0], t["y"][0], "o", ms=4, color="k")
            ax.plot(r["goal_x"], r["goal_y"], "*", ms=9, color="gold", mec="k", mew=0.4)
            if people and t["humans"].shape[1]:
                for j in range(t["humans"].shape[1]):
                    hx, hy = t["humans"][:, j, 0], t["humans"][:, j, 1]
                    ax.plot(hx, hy, ":", lw=1.0, color="tab:purple")
                    ax.plot(hx[0], hy[0], "o", ms=6, mfc="none", color="tab:purple")
        ax.set_title(label, fontsize=8)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=5, loc="lower left")
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _goal(text: str, measured: str, ok: bool | None) -> dict:
    return {"goal": text, "measured": measured, "met": "–" if ok is None else ("yes" if ok else "**no**")}


def _t3_goals(t3: Table, sweep_info: dict, who: str) -> list[dict]:
    m3 = t3.rows[-1]
    byp = _reduction(m3["bypass_apf"], m3["bypass_improved"])
    tim = _reduction(m3["time_apf"], m3["time_improved"])
    succ = [o.split(" / ") for o in (r["outcomes"] for r in t3.rows[:-1])]
    n_apf, n_imp, n = sum(a == "success" for a, _ in succ), sum(b == "success" for _, b in succ), len(succ)
    goals = [
        _goal(f"Table 3 standing person, {who}: mean bypass >= 30 % shorter than APF", _pct(byp), byp >= 30),
        _goal(f"Table 3 standing person, {who}: mean avoidance time >= 40 % shorter than APF", _pct(tim),
              tim >= 40),
        _goal(f"Table 3 standing person, {who}: {n}/{n} successes each",
              f"APF {n_apf}/{n}, improved {n_imp}/{n}", n_apf == n and n_imp == n),
    ]  # fmt: skip
    match = sweep_info["match"]
    text = f"Table 3 standing person, {who}: a margin with clearance >= APF's keeps >= 25 % shorter bypass"
    if match is None:
        goals.append(_goal(text, "no swept margin reaches APF's clearance", False))
    else:
        goals.append(_goal(text, f"margin {match['margin']:.2f} m: bypass {match['bypass_red']}, "
                                 f"time {match['time_red']}", _nan(match["bypass_red_v"]) >= 25))  # fmt: skip
    return goals


def paper_goals(t1_ratios: Table, t2: Table, t3s: dict, wall_s: float | None, complete: bool = True) -> Table:
    """The issue's goals for the paper suite, each with what this run measured and whether it holds.

    ``t2`` is the stop-and-turn Table 2; ``t3s`` maps each tracker to its ``(Table 3, sweep info)``.
    """
    goals = []
    pairs, mean = t2.rows[:-1], t2.rows[-1]
    fewer = [r["turns_improved"] < r["turns_astar"] for r in pairs]
    never_longer = [r["length_improved"] <= r["length_astar"] + 1e-9 for r in pairs]
    turn_red = _reduction(mean["turns_astar"], mean["turns_improved"])
    time_red = _reduction(mean["time_astar"], mean["time_improved"])
    goals.append(_goal("Table 2 stop-and-turn: improved has fewer turns than A* on every pair",
                       f"{sum(fewer)}/{len(fewer)} pairs", all(fewer)))  # fmt: skip
    goals.append(_goal("Table 2 stop-and-turn: mean turn reduction >= 50 %", _pct(turn_red), turn_red >= 50))
    goals.append(_goal("Table 2 stop-and-turn: mean time reduction >= 15 %", _pct(time_red), time_red >= 15))
    goals.append(_goal("Table 2 stop-and-turn: improved never drives longer than A*",
                       f"{sum(never_longer)}/{len(never_longer)} pairs", all(never_longer)))  # fmt: skip
    for tracker, (t3, sweep_info) in t3s.items():
        goals += _t3_goals(t3, sweep_info, _TRACKER_NAMES[tracker])
    worst = max(r["improved"] for r in t1_ratios.rows)
    goals.append(_goal("Table 1: improved ÷ any-angle optimum <= 1.02 on every Table 2 pair",
                       f"max {worst:.4f}", worst <= 1.02))  # fmt: skip
    goals.append(_goal("any-angle optimum exact on >= 1,000 random small grids against brute force",
                       "checked by tests/test_anyangle.py (make test), not by this run", None))  # fmt: skip
    if wall_s is not None:
        ok = wall_s <= 120 if complete else None
        goals.append(_goal("make paper <= 2 min", f"{wall_s:.0f} s (this run)", ok))
    headers = {"goal": "goal", "measured": "measured", "met": "met"}
    table = Table(goals, list(headers), headers, title="goals")
    if not complete:
        for g in table.rows:
            g["met"] = "– (reduced run)"
    return table


def _crossing_radii() -> tuple[float, float, object]:
    env = make_env(scenario_config("crossing", None, {"crossing_variant": 0}))
    try:
        env.reset(seed=0)
        return _human_radius(env), _robot_radius(env), env.unwrapped.static_map
    finally:
        env.close()


def _paper_markdown(parts: dict) -> str:
    """``TABLES.md`` from the suite's tables and notes (see :func:`suite_paper`)."""
    p = parts
    t1info = p["t1info"]
    lo, hi = t1info["inflection_range"]
    astar_infl = p["table1"].rows[0]["inflection_points"]
    sections = [
        "# Reproducing the paper's Tables 1-3",
        "",
        f"Produced by `astarlab-evaluate --suite paper{' --paper-quick' if p['quick'] else ''} "
        f"--seed {p['seed']}` in {p['wall_s']:.0f} s. Per-run rows: `episodes.csv` / `episodes.json`.",
        "",
        "The \"paper\" columns are the paper's published numbers (`paper_published.json`, transcribed",
        "with its provenance). Our lab is a generated 10 m x 7 m room, not the paper's laboratory, so",
        "absolute values cannot match; the protocol (pairs, routes, person, metrics) was fixed before any",
        "run and is not tuned toward the published numbers.",
        "",
        "## Goals",
        "",
        p["goals"].to_markdown(),
        "",
        PAPER_DEFINITIONS,
        f"## Table 1 -- loop iterative optimization, lab map, {t1info['start']} -> {t1info['goal']}",
        "",
        f"Planned on the lab map inflated by the robot radius ({t1info['robot_radius']} m). The paper's",
        "three published columns (traditional A*, improved after 1 and 2 iterations) stand beside the",
        "rows of the same name. Figure: `fig7_8_table1_layers.png`.",
        "",
        p["table1"].to_markdown(),
        "",
        f"The any-angle optimum of this pair is {t1info['optimum_m']:.3f} m. **Why our length gain is",
        "small:** our A* is exact 8-connected (straight 1, diagonal sqrt 2), so its path is a shortest",
        "8-connected path. A straight leg at angle theta to the grid costs |dx| + (sqrt 2 - 1)|dy| cells on",
        "the grid against its Euclidean length; the ratio cos(theta) + (sqrt 2 - 1) sin(theta) is largest at",
        "theta = 22.5 deg, 1/cos(22.5 deg) = 1.0824, i.e. at most 8.2 % per leg (a whole path can exceed",
        "that by a little more, because the optimum bends *at* obstacle corners and cell-centre paths pass",
        "them half a cell away). Whatever post-processing does, it can remove at most 1 - 1/(A* ÷ opt.) of",
        "the A* length: 3-6 % on the pairs below. The paper's 17.302 -> 14.895 m (-13.9 %) implies a",
        "non-optimal A* (the extra rows show weighted and 4-connected baselines that leave more to",
        "remove). **Tie-breaking:** the optimal 8-connected paths of this pair",
        f"all have the same length but between {lo} and {hi} inflection points (ours: {astar_infl}); an A*",
        "inflection count depends on its tie-break and means little without it.",
        "",
        p["ratios"].to_markdown(),
        "",
    ]
    for tracker in TRACKERS:
        sections += [
            f"## Table 2 -- the Table 2 pairs driven in the env (no people), {_TRACKER_NAMES[tracker]}",
            "",
            f"Agents `{_label('astar', tracker)}` and `{_label('improved_astar', tracker)}` (safety margin "
            f"{p['default_margin']} m), start heading towards the goal. Planned columns: the paths on the",
            "agents' planning map (lab inflated by robot radius + margin).",
            "Figure: `fig9_10_table2_trajectories.png`.",
            "",
            p["table2"][tracker].to_markdown(),
            "",
        ]
    for tracker in TRACKERS:
        sweep, info = p["sweep"][tracker]
        match = info["match"]
        if match is not None:
            verdict = (
                "The smallest margin whose mean clearance reaches APF's "
                f"({_nan(info['apf']['min_person_dist_m']):.3f} m) is **{match['margin']:.2f} m** (mean "
                f"{_nan(match['min_dist']):.3f} m); against APF its bypass is {match['bypass_red']} and its "
                f"avoidance time {match['time_red']} (positive = shorter)."
            )
        else:
            verdict = "No swept margin reaches APF's mean clearance; see the rows above for the trend."
        sections += [
            f"## Table 3 -- a person standing in the way: APF vs improved A*, {_TRACKER_NAMES[tracker]}",
            "",
            "Five straight routes through the crossing room (`astarlab.envs.scenarios.STANDING_ROUTES`),",
            "a person standing still at each route's midpoint. Figure: `fig_table3_standing.png`.",
            "",
            p["table3"][tracker].to_markdown(),
            "",
            f"### Safety margin sweep (standing person, {_TRACKER_NAMES[tracker]})",
            "",
            sweep.to_markdown(),
            "",
            verdict,
            "",
        ]
    sections += [
        "## Dynamic person (not in the paper): the five `crossing` variants",
        "",
        p["person_note"],
        "Figure: `fig_table3_crossing.png`.",
        "",
        p["dynamic"].to_markdown(),
        "",
    ]
    return "\n".join(sections)


def suite_paper(
    seed: int = 0, workers: int = 2, out=None, quick: bool = False, progress: bool = True,
    margins: Sequence[float] = SAFETY_MARGINS, person_reacts: bool = True,
) -> dict:  # fmt: skip
    """Reproduce the paper's Tables 1-3 and write ``TABLES.md`` plus figures into ``out``.

    Table 1 on the lab map; Table 2 on the lab with both trackers (:data:`TRACKERS`); Table 3 with a
    person standing on each of the five :data:`~astarlab.envs.scenarios.STANDING_ROUTES` (APF vs the
    improved agent with each tracker, and the safety-margin sweep); the walking person of the
    ``crossing`` variants as a labelled extra table. ``quick=True`` (the CLI's ``--paper-quick``)
    drives two pairs, two routes, two variants and two margins, for tests. ``person_reacts=False``
    makes the walking person ignore the robot. Returns ``{"out", "markdown", "table1", "ratios",
    "table2", "table3", "margins", "dynamic", "goals", "episodes", "wall_s"}`` (``table2``,
    ``table3`` and ``margins`` map each tracker to its table).
    """
    from astarlab.envs.scenarios import STANDING_ROUTES, TABLE2_PAIRS

    out = _check_out(Path("results") / "paper" if out is None else out)
    t_start = time.perf_counter()
    n = 2 if quick else None
    pairs = list(range(len(TABLE2_PAIRS)))[:n]
    routes = list(range(len(STANDING_ROUTES)))[:n]
    variants = list(range(5))[:n]
    margins = tuple(float(m) for m in margins)[:n]
    default_margin = float(_agent_default("improved_astar", "safety_margin", 0.1))
    if default_margin not in margins:
        margins = (default_margin, *margins)
    if not isinstance(workers, (int, np.integer)) or workers <= 0:
        raise EvaluationError(f"workers must be a positive integer, got {workers!r}")
    labels = dict.fromkeys(_label(a, t) for a in ("astar", "improved_astar", "apf") for t in TRACKERS)
    specs = [parse_agent(lab) for lab in labels]
    _validate(specs, "lab", 1, 0, 1, scenario_config("lab", 0, None))
    grid = _lab_grid()
    hr, rr, cross_grid = _crossing_radii()

    t1, t1info = paper_table1(grid, robot_radius=rr)
    ratios = paper_optimum_ratios(grid, rr)
    tasks = _paper_tasks(seed, pairs, routes, variants, margins, default_margin, person_reacts)
    results = _execute(tasks, int(workers), progress, desc="paper")
    t2 = {t: paper_table2(results, grid, pairs, rr + default_margin, t) for t in TRACKERS}
    t3, sweep = {}, {}
    for t in TRACKERS:
        t3[t], per = paper_table3(results, routes, t, rr, hr, default_margin)
        sweep[t] = paper_margin_sweep(per, routes, margins, t, default_margin)
    dynamic = paper_dynamic(results, variants, rr, hr)
    rows = [r for r, _ in results]
    write_episodes(out, rows)

    _plot_table1(out / "fig7_8_table1_layers.png", t1info)
    keys = [_label(a, t) for t in TRACKERS for a in ("astar", "improved_astar")]
    _plot_runs(out / "fig9_10_table2_trajectories.png", results, grid, keys,
               [("lab", p, f"pair {p + 1}") for p in pairs],
               "Figure 9/10 analogue: driven paths, A* vs improved A*, both trackers")  # fmt: skip
    keys3 = ["apf", *(_label("improved_astar", t) for t in TRACKERS)]
    _plot_runs(out / "fig_table3_standing.png", results, cross_grid, keys3,
               [("crossing", 100 + r, f"route {r + 1}") for r in routes],
               "Table 3: APF vs improved A* passing a standing person (circle)", people=True)  # fmt: skip
    _plot_runs(out / "fig_table3_crossing.png", results, cross_grid, keys3,
               [("crossing", v, f"crossing variant {v}") for v in variants],
               "Dynamic person: APF vs improved A* meeting a walking person", people=True)  # fmt: skip

    if person_reacts:
        person_note = ("The person follows the env's social-force model and also steers clear of the robot\n"
                       "(`humans_react_to_robot=True`, as a real pedestrian would), so part of the avoidance "
                       "is theirs.")  # fmt: skip
    else:
        person_note = ("The person ignores the robot (`humans_react_to_robot=False`): the robot does all the "
                       "avoiding.")  # fmt: skip
    wall = time.perf_counter() - t_start
    goals = paper_goals(ratios, t2["stop_and_turn"], {t: (t3[t], sweep[t][1]) for t in TRACKERS}, wall,
                        complete=not quick)  # fmt: skip
    md = _paper_markdown({"table1": t1, "t1info": t1info, "ratios": ratios, "table2": t2, "table3": t3,
                          "sweep": sweep, "dynamic": dynamic, "goals": goals, "quick": quick, "seed": seed,
                          "wall_s": wall, "default_margin": default_margin,
                          "person_note": person_note})  # fmt: skip
    (out / "TABLES.md").write_text(md)
    return {"out": out, "markdown": md, "table1": t1, "ratios": ratios, "table2": t2, "table3": t3,
            "margins": {t: s for t, (s, _) in sweep.items()}, "dynamic": dynamic, "goals": goals,
            "episodes": rows, "wall_s": wall}  # fmt: skip


# ================================================================================================== CLI
class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage block
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="astarlab-evaluate",
        description="Score AStarLab agents on the same seeded episodes; --suite paper reproduces Tables 1-3.",
    )
    p.add_argument(
        "--agents",
        nargs="+",
        default=None,
        metavar="AGENT",
        help="registry names, optionally name:key=value,... (default: " + " ".join(DEFAULT_AGENTS) + ")",
    )
    p.add_argument("--scenario", default=None, help="lab | random | crossing | ros:<map.yaml> (default lab)")
    p.add_argument("--episodes", type=_positive_int, default=None, help="episodes per agent (default 20)")
    p.add_argument("--seed", type=int, default=0, help="run seed; episode i uses episode_seed(seed, i)")
    p.add_argument("--humans", type=_nonneg_int, default=None, help="number of people (default 5)")
    p.add_argument(
        "--workers", type=_positive_int, default=1, help="process pool size (results do not depend on it)"
    )
    p.add_argument("--out", default=None, help="output folder (default results/<suite or scenario>)")
    p.add_argument("--suite", choices=SUITES, default=None, help="quick | paper | crowd")
    p.add_argument(
        "--paper-quick", action="store_true", help="reduced paper suite (fewer pairs/variants; tests)"
    )
    p.add_argument(
        "--person-ignores-robot", action="store_true",
        help="paper suite: the Table 3 person does not react to the robot (default: social force, reacts)",
    )  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    return p  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status (0 ok, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = parser.prog
    try:
        if args.suite == "paper" or args.paper_quick:
            fixed = [
                f"--{k}" for k in ("agents", "scenario", "episodes", "humans") if getattr(args, k) is not None
            ]
            if fixed:
                raise EvaluationError(
                    f"--suite paper fixes its agents, scenarios and runs; drop {' '.join(fixed)}"
                )
            t0 = time.perf_counter()
            res = suite_paper(
                seed=args.seed, workers=args.workers, out=args.out, quick=args.paper_quick,
                progress=not args.no_progress, person_reacts=not args.person_ignores_robot,
            )  # fmt: skip
            print(res["markdown"])
            print(f"\nwrote {res['out']}/TABLES.md and figures in {time.perf_counter() - t0:.0f} s")
            return 0
        base = {"quick": QUICK, "crowd": CROWD}.get(args.suite, {})
        agents = args.agents or list(base.get("agents", DEFAULT_AGENTS))
        scenario = args.scenario or base.get("scenario", "lab")
        episodes = args.episodes or base.get("episodes", 20)
        humans = args.humans if args.humans is not None else base.get("humans", 5)
        t0 = time.perf_counter()
        table = run(agents=agents, scenario=scenario, episodes=episodes, seed=args.seed, humans=humans,
                    workers=args.workers, out=args.out, config=base.get("config"), suite=args.suite,
                    progress=not args.no_progress, plots=not args.no_plots,
                    skip_unavailable=bool(args.suite) and not args.agents)  # fmt: skip
    except EvaluationError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    print(table.to_markdown())
    n_err = sum(r["outcome"] == "error" for r in table.episodes)
    if n_err:
        print(f"\n{n_err} episode(s) raised an error; see the 'error' column of {table.out}/episodes.csv")
    files = sorted(p.name for p in table.out.iterdir() if p.is_file())
    print(f"\nwrote {table.out}/ ({', '.join(files)}) in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    # Run through the package module so worker processes and tests see one `astarlab.evaluate`.
    from astarlab.evaluate import main as _main

    sys.exit(_main())
