"""One episode: agent specs (:class:`AgentSpec`, :func:`parse_agent`), the environment of a scenario,
the episode seeds, and :func:`run_episode` (drive, record, score)."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import yaml

from astarlab.agents import make_agent, registry
from astarlab.agents.registry import agent_params

from .common import EPISODE_COLUMNS, OUTCOMES, EvaluationError, nan_float
from .metrics import (
    count_turns,
    cumulative_turning,
    discomfort_steps,
    mean_jerk,
    min_time_to_collision,
    optimal_length,
    path_irregularity,
    path_length,
    person_gaps,
    personal_space_intrusions,
    spl,
    time_within,
)

DEFAULT_HUMAN_RADIUS = 0.25
#: The arrays of a recorded trajectory (:func:`run_episode` with ``trajectory=True``).
TRAJECTORY_KEYS = ("t", "x", "y", "theta", "v", "w", "humans", "humans_v", "d_obs")
#: the people's arrays of a trajectory, (N+1, H, 2) each: centres and velocities
PEOPLE_KEYS = ("humans", "humans_v")


def episode_seed(seed: int, index: int) -> int:
    """The reset seed of episode ``index`` in a run seeded ``seed`` (independent of agent and worker)."""
    return int(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, int(index)]).generate_state(1, np.uint32)[0])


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
        if seed is not None and "seed" not in kwargs:
            try:
                if "seed" in agent_params(self.name):
                    kwargs["seed"] = int(seed)
            except (ValueError, ImportError):
                pass
        return make_agent(self.name, env, **kwargs)


def _parse_value(text: str):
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


def agent_names() -> tuple[str, ...] | None:
    """The registry's valid agent names, if it exposes them."""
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
    from astarlab.envs.env import AStarLabEnv  # on use: the env loads pymunk and numba

    return AStarLabEnv(config=dict(cfg))


def env_human_radius(env) -> float:
    """The people's radius (m) in ``env`` (its config, its world, else :data:`DEFAULT_HUMAN_RADIUS`)."""
    u = env.unwrapped
    for obj, attr in ((getattr(u, "config", {}), "human_radius"),):
        if isinstance(obj, dict) and attr in obj:
            return float(obj[attr])
    world = getattr(u, "world", None)
    if world is not None and hasattr(world, "human_radius"):
        return float(world.human_radius)
    return DEFAULT_HUMAN_RADIUS


def env_robot_radius(env) -> float:
    """The robot's radius (m) in ``env`` (its config, default 0.2)."""
    cfg = getattr(env.unwrapped, "config", {}) or {}
    return float(cfg.get("robot_radius", 0.2))


# ============================================================================================= episodes
def empty_trajectory() -> dict:
    """The packed trajectory of an episode that recorded nothing."""
    return pack_trajectory({k: [] for k in TRAJECTORY_KEYS})


def pack_trajectory(traj: dict) -> dict:
    """Recorded lists as arrays; ``humans`` and ``humans_v`` (when present) as (N+1, H, 2) arrays,
    NaN-padded."""
    out = {k: np.asarray(v, dtype=float) for k, v in traj.items() if k not in PEOPLE_KEYS}
    for key in (k for k in PEOPLE_KEYS if k in traj):
        hs = traj[key]
        h = max((len(a) for a in hs), default=0)
        if all(len(a) == h for a in hs):  # the usual case, one stack (h == 0 too)
            out[key] = np.asarray(hs, dtype=float).reshape(len(hs), h, 2)
            continue
        arr = np.full((len(hs), h, 2), np.nan)
        for i, a in enumerate(hs):
            arr[i, : len(a)] = a
        out[key] = arr
    return out


class _Episode:
    """The state of one episode while :func:`_drive` runs it: the recorded trajectory, the metrics
    row, the agent and the wall time spent inside it."""

    def __init__(self, env, seed: int):
        self.env = env
        self.u = None
        self.traj: dict[str, list] = {k: [] for k in TRAJECTORY_KEYS}
        self.row: dict[str, Any] = {c: None for c in EPISODE_COLUMNS}
        self.row.update(seed=int(seed), outcome="error", success=0, steps=0, replans=0, planning_time_s=0.0)
        self.act_time = 0.0
        self.agent = None
        self.video = None  # an EpisodeVideo while recording (run_episode's ``video``)
        self.render_s = 0.0

    def frame(self) -> None:
        """Add a video frame (when recording) with the agent's planned path; a failing video stops the
        recording with a warning, never the episode."""
        if self.video is None:
            return
        t0 = time.perf_counter()
        try:
            self.video.frame(self.env, getattr(self.agent, "path", None))
        except Exception as exc:  # noqa: BLE001 -- the video is a by-product of the episode
            print(f"astarlab-evaluate: warning: video {self.video.path.name} not written: "
                  f"{type(exc).__name__}: {exc}", file=sys.stderr)  # fmt: skip
            self.video.close(keep=False)
            self.video = None
        self.render_s += time.perf_counter() - t0

    def record(self, info) -> None:
        traj, u = self.traj, self.u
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
        pos = np.array(u.human_positions(), dtype=float).reshape(-1, 2)
        traj["humans"].append(pos)
        vel = getattr(getattr(u, "world", None), "human_velocities", None)  # the harness may read people
        vel = np.full_like(pos, np.nan) if vel is None else np.array(vel, dtype=float).reshape(-1, 2)
        traj["humans_v"].append(vel if vel.shape == pos.shape else np.full_like(pos, np.nan))
        traj["d_obs"].append(nan_float(info.get("min_obstacle_distance")))

    def start(self, spec: AgentSpec, seed: int, reset_options: dict | None):
        """Reset the env, record the first state, build and reset the agent; returns ``(obs, info)``."""
        self.u = self.env.unwrapped
        obs, info = self.env.reset(seed=int(seed), options=reset_options)
        self.record(info)
        traj = self.traj
        self.row.update(
            start_x=traj["x"][0], start_y=traj["y"][0], start_theta=traj["theta"][0],
            goal_x=float(info["goal"][0]), goal_y=float(info["goal"][1]), humans=len(traj["humans"][0]),
        )  # fmt: skip
        t0 = time.perf_counter()
        self.agent = spec.make(self.env, seed=seed)
        self.agent.reset(obs, info)
        self.act_time += time.perf_counter() - t0
        self.frame()
        return obs, info

    def loop(self, obs, info, max_steps: int | None) -> None:
        """Step until the episode ends; sets the row's ``outcome`` and ``step_wall_ms``."""
        row = self.row
        limit = max_steps or 10**7
        outcome = "running"
        loop_t0 = time.perf_counter()
        render0 = self.render_s
        while outcome == "running":
            t0 = time.perf_counter()
            action = self.agent.act(obs, info)
            self.act_time += time.perf_counter() - t0
            obs, _reward, terminated, truncated, info = self.env.step(action)
            self.record(info)
            self.frame()
            row["steps"] += 1
            outcome = info.get("outcome", "running")
            if (terminated or truncated) and outcome == "running":
                outcome = "timeout"
            if outcome == "running" and row["steps"] >= limit:
                outcome = "timeout"
        loop_wall = time.perf_counter() - loop_t0 - (self.render_s - render0)  # not the video's time
        if outcome not in OUTCOMES:
            raise RuntimeError(f"env reported unknown outcome {outcome!r}")
        row["outcome"] = outcome
        row["step_wall_ms"] = 1000.0 * loop_wall / max(1, row["steps"])


def _drive(env, spec: AgentSpec, seed: int, reset_options: dict | None, max_steps: int | None,
           video=None) -> dict:  # fmt: skip
    """Run one episode on ``env`` (its frames into ``video``, an EpisodeVideo, unless None); returns
    ``(metrics row, trajectory)``. Never raises."""
    t_wall0 = time.perf_counter()
    ep = _Episode(env, seed)
    ep.video = video
    row = ep.row
    try:
        obs, info = ep.start(spec, seed, reset_options)
        ep.loop(obs, info, max_steps)
    except Exception as exc:  # noqa: BLE001 -- one crashed episode must not lose the others
        row["outcome"] = "error"
        msg = str(exc).strip().splitlines()
        row["error"] = f"{type(exc).__name__}: {msg[0] if msg else ''}"[:300]
    if ep.agent is not None:
        row["replans"] = int(getattr(ep.agent, "replans", 0) or 0)
        row["planning_time_s"] = float(getattr(ep.agent, "planning_time", 0.0) or 0.0)
    row["act_time_s"] = ep.act_time
    row["episode_wall_s"] = time.perf_counter() - t_wall0 - ep.render_s
    if ep.video is not None:
        ep.video.close(keep=True)
    traj = pack_trajectory(ep.traj)
    _fill_metrics(row, traj, env)
    return row, traj


def _fill_metrics(row: dict, traj: dict, env) -> None:
    """The metrics columns of ``row`` from the packed trajectory ``traj`` (:func:`pack_trajectory`)."""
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
    hum = _people_array(traj, "humans")
    rr, hr = env_robot_radius(env), env_human_radius(env)
    if hum.shape[1] > 0:
        d = np.hypot(hum[..., 0] - xy[:, None, 0], hum[..., 1] - xy[:, None, 1]) - rr - hr
        d_near = np.nanmin(np.where(np.isnan(d), np.inf, d), axis=1)
        row["min_person_dist_m"] = float(np.min(d_near))
        row["time_near_person_s"] = time_within(d_near, t)
    else:
        row["min_person_dist_m"] = None
        row["time_near_person_s"] = 0.0
    _fill_social(row, traj, t, xy, th, hum, rr + hr)
    if row["goal_x"] is not None:
        try:
            opt = optimal_length(env.unwrapped.static_map, xy[0], (row["goal_x"], row["goal_y"]), rr)
        except Exception:  # noqa: BLE001
            opt = math.nan
        row["optimal_length_m"] = opt
        row["spl"] = spl(row["success"], opt, row["path_length_m"]) if row["outcome"] != "error" else None


def _people_array(traj: dict, key: str) -> np.ndarray:
    """``traj[key]`` of the packed trajectory as an (N+1, H, 2) array (absent: NaN like ``humans``)."""
    if key not in traj:
        return np.full_like(_people_array(traj, "humans"), np.nan)
    return np.asarray(traj[key], dtype=float)


def _fill_social(row: dict, traj: dict, t, xy, th, hum, radius: float) -> None:
    """The social metrics (:data:`~astarlab.evaluation.common.SOCIAL_COLUMNS`) of the recorded states."""
    vel = _people_array(traj, "humans_v")
    if hum.shape[1] > 0 and np.isnan(vel).all() and len(t) > 1:  # no recorded velocities: differences
        vel = np.gradient(hum, t, axis=0)
    row["min_ttc_s"] = min_time_to_collision(xy, th, np.asarray(traj["v"], dtype=float), hum, vel, radius)
    row["intrusions"], row["intrusion_time_s"] = personal_space_intrusions(person_gaps(xy, hum, radius), t)
    row["discomfort_steps"], steps = discomfort_steps(xy, hum, radius)
    row["discomfort_freq"] = row["discomfort_steps"] / steps if steps else 0.0
    goal = (row["goal_x"], row["goal_y"])
    row["path_irregularity"] = path_irregularity(xy, th, goal) if goal[0] is not None else None
    row["jerk"] = mean_jerk(xy, t)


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
    video=None,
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
            ``t, x, y, theta, v, w, d_obs`` (N+1), ``humans`` and ``humans_v`` (N+1, H, 2: the
            people's centres and velocities).
        video: a file path: also write the episode as an mp4 there (``rgb_array`` frames at the env's
            ``render_fps``, the agent's planned path drawn; :mod:`~astarlab.evaluation.video`); the
            row is the same as without it.
    """
    spec = parse_agent(agent)
    cfg = scenario_config(scenario, humans, config)
    if video is not None:
        cfg["render_mode"] = "rgb_array"
    env = None
    try:
        env = make_env(cfg)
        recorder = None
        if video is not None:
            from .video import EpisodeVideo

            recorder = EpisodeVideo(video, env.metadata["render_fps"])
        row, traj = _drive(env, spec, seed, options, max_steps, recorder)
    except Exception as exc:  # noqa: BLE001 -- env construction failed
        row = {c: None for c in EPISODE_COLUMNS}
        row.update(seed=int(seed), outcome="error", success=0, steps=0, error=f"{type(exc).__name__}: {exc}")
        traj = empty_trajectory()
    finally:
        if env is not None:
            try:
                env.close()
            except Exception:  # noqa: BLE001
                pass
    row["agent"] = spec.label
    row["scenario"] = scenario
    return (row, traj) if trajectory else row
