"""RL agents: Stable-Baselines3 policies -- ``ppo`` / ``sac`` trained by :mod:`astarlab.agents.train`, and
``sb3``, any SB3 or sb3_contrib model.

``make_agent("sb3", env, path="model.zip")`` (``evaluate.py --agents sb3:path=model.zip``) loads a model saved
by any algorithm: :class:`AnySB3Agent` reads which one from the zip
(:func:`~astarlab.agents.sb3_models.detect_algo`), or takes ``algo=td3`` (any of
:data:`~astarlab.agents.sb3_models.ALGO_NAMES`; the discrete-action DQN, QR-DQN and MaskablePPO are rejected
since AStarLab's action is continuous; RecurrentPPO keeps its LSTM state through an episode). Its
VecNormalize statistics are used when found next to the zip or in RL Zoo's ``<run>/AStarLab-v0/``. ``ppo`` and
``sac`` are the same agent with the algorithm fixed (a zip saved by another algorithm is rejected, naming it)
and the statistics required.

A saved policy is two files written by ``train.py``: the SB3 model (``model.zip``; the shipped one is
``checkpoints/ppo_lab.zip``) and the :class:`~stable_baselines3.common.vec_env.VecNormalize` observation
statistics next to it (``vecnormalize.pkl``), without which the network sees unnormalised inputs.

``make_agent("ppo", env)`` loads the PPO checkpoint shipped as package data in
``astarlab/agents/checkpoints/`` (no network access); ``make_agent("ppo", env, path=...)`` loads another
model (a ``.zip`` file or a training output directory). No SAC checkpoint ships, so ``"sac"`` needs
``path=``. The policy sees only the env observation (lidar, goal distance/bearing, own velocity) -- never
the simulator's human states -- plus, for a policy trained with ``train.py --subgoal`` (the default), the
carrot of an RL *local planner*: :class:`SubgoalTracker` plans a global path on the static map (the
paper's improved A*) from the localized pose to the goal, and ``obs["subgoal"]`` is the distance/bearing
of the path point ``lookahead`` metres ahead of the robot. Training applies it through the
:class:`SubgoalObservation` wrapper; the agents compute the same subgoal themselves from the static map
and ``info["pose"]`` (the harness hands them the plain env's observation). Which one a checkpoint needs
is recorded next to it in ``policy_config.json`` (``{"subgoal": null}`` or ``{"subgoal": {tracker
kwargs}}``; a model without the file is a plain-observation policy).

Requires the ``rl`` extra (``pip install astarlab[rl]``: torch + stable-baselines3); sb3_contrib's algorithms
need ``pip install sb3-contrib``.
"""

from __future__ import annotations

import json
import math
import os
import pickle
import time
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..envs.observation import flatten_observation
from ..planners.checks import check_choice, check_number
from ..planners.geometry import wrap_angle
from .base import Agent, as_dict_observation
from .params import Flag, Kind, PathArg
from .sb3_models import (
    ALGO_NAMES,
    CONTINUOUS_ALGOS,
    VECNORMALIZE_NAME,
    algo_class,
    canonical_algo,
    check_continuous,
    class_name,
    detect_algo,
    find_model,
    vecnormalize_candidates,
)

CHECKPOINT_DIR = Path(__file__).resolve().parent / "checkpoints"
POLICY_CONFIG_NAME = "policy_config.json"


def _import_sb3():
    try:
        import stable_baselines3
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "the RL agents need stable-baselines3 and torch: pip install 'astarlab[rl]'"
        ) from exc
    return stable_baselines3


def resolve_checkpoint(path: str | Path | None, default: Path, vecnormalize: str | Path | bool | None = None,
                       required: bool = True):
    """Return ``(model_zip, vecnormalize_pkl or None)``, raising FileNotFoundError naming any missing file.

    ``path`` is a model ``.zip`` or a folder holding one (train.py's ``--out`` with ``model.zip``, an RL Zoo
    run folder with ``AStarLab-v0.zip``, or a folder with a single zip; see
    :func:`~astarlab.agents.sb3_models.find_model`); ``None`` means ``default``. ``vecnormalize`` is a path,
    ``None`` (look for ``vecnormalize.pkl`` next to the model, then in RL Zoo's ``<folder>/AStarLab-v0/``;
    ``required``: an error if there is none, else run without) or ``False`` (run without normalisation;
    only for models trained without it).
    """
    model = find_model(Path(default if path is None else path).expanduser())
    if not model.exists():
        what = "default checkpoint" if path is None else "checkpoint"
        raise FileNotFoundError(
            f"{what} not found: {model} (train one with `python -m astarlab.agents.train --out DIR`, "
            f"then pass path=DIR)"
        )
    if vecnormalize is False:
        return model, None
    if vecnormalize not in (None, True):
        vn = Path(vecnormalize).expanduser()
        if not vn.is_file():
            raise FileNotFoundError(f"VecNormalize statistics not found: {vn} (the vecnormalize= path)")
        return model, vn
    candidates = vecnormalize_candidates(model)
    found = next((c for c in candidates if c.is_file()), None)
    if found is None and (required or vecnormalize is True):
        raise FileNotFoundError(
            f"VecNormalize statistics not found: {' nor '.join(map(str, candidates))} (train.py saves "
            f"{VECNORMALIZE_NAME} next to the model; pass vecnormalize=<path>, or vecnormalize=False for a "
            f"model trained without normalisation)"
        )
    return model, found


def load_policy_config(model_zip: str | Path) -> dict:
    """The ``policy_config.json`` next to a model (``{"subgoal": None}`` when there is none)."""
    path = Path(model_zip).parent / POLICY_CONFIG_NAME
    if not path.exists():
        return {"subgoal": None}
    cfg = json.loads(path.read_text())
    if not isinstance(cfg, dict) or not (cfg.get("subgoal") is None or isinstance(cfg["subgoal"], dict)):
        raise ValueError(f"{path}: expected {{'subgoal': null or {{tracker kwargs}}}}, got {cfg!r}")
    return cfg


def save_policy_config(directory: str | Path, subgoal: dict | None) -> Path:
    """Write ``policy_config.json`` (``{"subgoal": tracker kwargs or null}``) into ``directory``."""
    path = Path(directory) / POLICY_CONFIG_NAME
    path.write_text(json.dumps({"subgoal": subgoal}, indent=2, sort_keys=True) + "\n")
    return path


def _space_shapes(space) -> dict:
    return (
        {k: tuple(s.shape) for k, s in space.spaces.items()}
        if hasattr(space, "spaces")
        else {"": space.shape}
    )


class SB3Agent(Agent):
    """An SB3 policy behind the :class:`~astarlab.agents.base.Agent` interface.

    Parameters (``PARAMS``): ``path`` (model ``.zip`` or a folder holding one, see
    :func:`resolve_checkpoint`; ``None`` = the default checkpoint), ``vecnormalize`` (see
    :func:`resolve_checkpoint`), ``deterministic`` (default ``True``: the policy mean, used by ``act``;
    ``predict`` takes its own ``deterministic`` argument, default ``True``). ``algo`` (the class
    attribute) fixes the algorithm (``"ppo"``, ``"sac"``); a zip saved by another one is rejected, naming
    it. After construction ``self.algo`` is the algorithm loaded and ``self.model`` the SB3 model.
    A plain-observation policy plans nothing (``path`` stays ``None``, ``replans`` 0); a subgoal policy
    (see the module docstring) plans at reset with its :class:`SubgoalTracker` (``path`` = that global
    path, ``replans`` its re-plans after straying). ``planning_time`` accumulates the time spent planning,
    normalising and in the network. A recurrent policy (RecurrentPPO) keeps its LSTM state through an
    episode (reset by ``reset``); its ``predict`` passes the caller's ``state`` / ``episode_start`` on.
    """

    algo: ClassVar[str | None] = None
    name: ClassVar[str] = ""
    default_checkpoint: ClassVar[Path | None] = CHECKPOINT_DIR
    vecnormalize_required: ClassVar[bool] = True
    PARAMS: ClassVar[dict[str, Any]] = {"path": None, "vecnormalize": None, "deterministic": True}
    RULES: ClassVar[dict[str, Any]] = {
        "path": PathArg,
        "vecnormalize": Kind((str, os.PathLike, bool), "a path (a string) or a bool", optional=True),
        "deterministic": Flag(),
    }

    def __init__(self, env, **params):
        super().__init__(env, **params)
        requested = self.requested_algo()
        if requested is not None:
            check_continuous(requested)
        if self.default_checkpoint is None and self.params["path"] is None:
            raise ValueError(f"agent {self.name!r} needs path=<model .zip, or a folder holding one>, e.g. "
                             f"{self.name}:path=logs/td3/AStarLab-v0_1/AStarLab-v0.zip")
        self.checkpoint = resolve_checkpoint(self.params["path"], self.default_checkpoint, False)[0]
        self.algo = self._model_algo(requested)  # before the statistics: a wrong zip is named first
        check_continuous(self.algo)
        _, self.vecnormalize_path = resolve_checkpoint(
            self.checkpoint, None, self.params["vecnormalize"], required=self.vecnormalize_required
        )
        _import_sb3()
        self.recurrent = self.algo == "recurrent_ppo"
        self.deterministic = bool(self.params["deterministic"])
        self.model = self._load(algo_class(self.algo))
        self.normalizer = None
        if self.vecnormalize_path is not None:
            with self.vecnormalize_path.open("rb") as f:
                self.normalizer = pickle.load(f)
            self.normalizer.training = False
        self.policy_config = load_policy_config(self.checkpoint)
        sg = self.policy_config.get("subgoal")
        self.tracker = SubgoalTracker(**sg) if sg is not None else None
        self._lstm_state, self._episode_start = None, True
        self._check_spaces()

    def requested_algo(self) -> str | None:
        """The algorithm asked for (the class's; ``None``: read it from the zip)."""
        return self.algo

    def _model_algo(self, requested: str | None) -> str:
        detected = detect_algo(self.checkpoint)
        if requested is None:
            if detected is None:
                raise ValueError(
                    f"cannot tell which algorithm saved {self.checkpoint} (its policy class is not one of "
                    f"stable_baselines3's or sb3_contrib's, or PPO/A2C/TRPO cannot be told apart): pass "
                    f"algo=<one of {list(CONTINUOUS_ALGOS)}>, e.g. sb3:path={self.checkpoint},algo=td3"
                )
            return detected
        if detected not in (None, requested) and {detected, requested} != {"td3", "ddpg"}:
            raise ValueError(
                f"{self.checkpoint} holds a {class_name(detected)} model, not {class_name(requested)}: load "
                f"it with sb3:path={self.checkpoint} (the algorithm is read from the zip) or algo={detected}"
            )
        return requested

    def _load(self, algo_cls):
        try:
            return algo_cls.load(self.checkpoint, device="cpu")
        except (TypeError, KeyError, AttributeError, RuntimeError) as exc:
            raise ValueError(
                f"cannot load {self.checkpoint} as {algo_cls.__name__} ({type(exc).__name__}: {exc}); was it "
                f"saved by another algorithm? (sb3:path=... reads the algorithm from the zip)"
            ) from exc

    def _check_spaces(self) -> None:
        """The model's observation space must be the env's dict space (a subgoal policy's: plus
        ``"subgoal"``), or its flattened form: the agent sees the dict observation (``Agent.act`` splits
        a flat env's vector) and a flat-trained model gets it flattened (``self.obs_layout ==
        "flatten"``, else ``None``). The action spaces must have the same shape."""
        u = self.unwrapped
        env_space, model_space = u.observation_space, self.model.observation_space
        if isinstance(env_space, spaces.Box):  # observation="flat": the agent sees the dict
            env_space = getattr(u, "dict_observation_space", env_space)
        self.obs_layout = None
        if self.tracker is not None and isinstance(env_space, spaces.Dict):
            env_space = subgoal_observation_space(env_space)
        elif isinstance(env_space, spaces.Dict) and isinstance(model_space, spaces.Box):
            env_space = spaces.flatten_space(env_space)
            self.obs_layout = "flatten"
        env_shapes = _space_shapes(env_space)
        model_shapes = _space_shapes(model_space)
        if env_shapes != model_shapes:
            raise ValueError(
                f"{self.name} checkpoint {self.checkpoint} expects observations {_space_shapes(model_space)} "
                f"but the env gives {_space_shapes(u.observation_space)} (was it trained with different "
                f"lidar_beams?)"
            )
        act, env_act = self.model.action_space, u.action_space
        if not isinstance(act, spaces.Box) or act.shape != env_act.shape:
            raise ValueError(f"{self.name} checkpoint {self.checkpoint} acts in {act}, but the env's action "
                             f"space is {env_act}")

    # ------------------------------------------------------------- subgoal
    def _reset(self, obs, info) -> None:
        self._lstm_state, self._episode_start = None, True
        if self.tracker is not None:
            u = self.unwrapped
            t0 = time.perf_counter()
            self.tracker.reset(u.static_map, self.robot_radius, info["pose"], info["goal"])
            self.planning_time += time.perf_counter() - t0
            self.path = self.tracker.path
            self.replans = 0

    def augment(self, obs, info) -> dict:
        """The policy's observation: ``obs`` plus, for a subgoal policy, ``"subgoal"`` computed from
        ``info["pose"]`` (advances the tracker: call once per step). A batch (leading axis) gets the
        same subgoal on every row."""
        if self.tracker is None or "subgoal" in obs:
            return obs
        t0 = time.perf_counter()
        sg = self.tracker(info["pose"])
        self.planning_time += time.perf_counter() - t0
        self.path = self.tracker.path
        self.replans = self.tracker.replans
        lidar = np.asarray(obs["lidar"])
        if lidar.ndim == 2:
            sg = np.tile(sg, (lidar.shape[0], 1))
        return {**obs, "subgoal": sg}

    def _flattened(self, obs):
        return flatten_observation(obs) if self.obs_layout == "flatten" else obs

    def _policy(self, obs, deterministic: bool, state=None, episode_start=None):
        """``(action, state)`` of the network on ``obs`` (normalised here); ``state`` is a recurrent
        policy's LSTM state (others return ``state`` unchanged)."""
        t0 = time.perf_counter()
        nobs = self.normalizer.normalize_obs(obs) if self.normalizer is not None else obs
        if self.recurrent:
            action, state = self.model.predict(nobs, state=state, episode_start=episode_start,
                                               deterministic=deterministic)
        else:
            action, _ = self.model.predict(nobs, deterministic=deterministic)
        self.planning_time += time.perf_counter() - t0
        return np.asarray(action, dtype=np.float32), state

    def _act(self, obs, info) -> np.ndarray:
        obs = self._flattened(self.augment(obs, info))  # Agent.act hands a dict
        if not self.recurrent:
            return self._policy(obs, self.deterministic)[0]
        start = np.array([self._episode_start])
        action, self._lstm_state = self._policy(obs, self.deterministic, self._lstm_state, start)
        self._episode_start = False
        return action

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        """SB3-style ``(action, state)``: one observation, or a batch along a leading axis (any size, like
        ``model.predict``; a memoryless policy passes ``state``/``episode_start`` through, a recurrent one
        uses them as ``model.predict`` does and returns its new LSTM state). A subgoal policy takes the
        pose from ``env.unwrapped.last_info`` (resetting its tracker on ``episode_start``, on the first
        call and when the env's step counter went back to 0) unless ``obs`` already holds ``"subgoal"``
        (an env wrapped in :class:`SubgoalObservation`)."""
        obs = as_dict_observation(obs)
        if self.tracker is not None and "subgoal" not in obs:
            info = self.unwrapped.last_info
            start = episode_start is not None and bool(np.any(episode_start))
            step = int(info.get("step", 0))
            if start or not self._started or (step == 0 and self._last_step != 0):
                single = {k: (np.asarray(v)[0] if np.asarray(obs["lidar"]).ndim == 2 else v)
                          for k, v in obs.items()}
                self.reset(single, info)
            self._last_step = step
            obs = self.augment(obs, info)
        obs = self._flattened(obs)
        if self.recurrent:
            return self._policy(obs, deterministic, state, episode_start)
        return self._policy(obs, deterministic)[0], state


class AnySB3Agent(SB3Agent):
    """Any Stable-Baselines3 (or sb3_contrib) model: ``make_agent("sb3", env, path="model.zip")``.

    The algorithm is read from the zip (:func:`~astarlab.agents.sb3_models.detect_algo`); ``algo=`` names
    it when the zip does not say (one of :data:`~astarlab.agents.sb3_models.ALGO_NAMES`; the discrete-action
    DQN, QR-DQN and MaskablePPO are rejected: AStarLab's action is continuous). ``path`` is required.
    The VecNormalize statistics are used when found (next to the zip, or RL Zoo's
    ``<run>/AStarLab-v0/vecnormalize.pkl``; ``vecnormalize=<path>`` names them, ``vecnormalize=True``
    requires them, ``False`` ignores them); a model without any runs on raw observations.
    """

    name: ClassVar[str] = "sb3"
    default_checkpoint: ClassVar[Path | None] = None
    vecnormalize_required: ClassVar[bool] = False
    PARAMS: ClassVar[dict[str, Any]] = {**SB3Agent.PARAMS, "algo": None}
    RULES: ClassVar[dict[str, Any]] = {
        **SB3Agent.RULES,
        "algo": Kind((str,), f"an algorithm name (one of {list(ALGO_NAMES)})", optional=True),
    }

    def requested_algo(self) -> str | None:
        algo = self.params["algo"]
        return None if algo is None else canonical_algo(algo)


class PPOAgent(SB3Agent):
    """PPO policy; with no ``path`` it loads the shipped ``checkpoints/ppo_lab.zip``."""

    algo: ClassVar[str] = "ppo"
    name: ClassVar[str] = "ppo"
    default_checkpoint: ClassVar[Path] = CHECKPOINT_DIR / "ppo_lab.zip"


class SACAgent(SB3Agent):
    """SAC policy; none ships, so pass ``path=`` to a model trained with ``train.py --algo sac``."""

    algo: ClassVar[str] = "sac"
    name: ClassVar[str] = "sac"
    default_checkpoint: ClassVar[Path] = CHECKPOINT_DIR / "sac_lab.zip"


# --------------------------------------------------------------------------- subgoal (RL local planner)
SUBGOAL_DIST_MAX = 30.0


class SubgoalTracker:
    """The carrot point of an RL local planner: a global path on the static map, and the point
    ``lookahead`` metres ahead along it of the robot's projection, in the robot frame.

    Uses only what a real robot has: the static map, the localized pose and the goal. At
    :meth:`reset` it plans with :func:`astarlab.planners.plan` (``method``, default the paper's
    ``"improved"`` A*) on the static map inflated by ``robot_radius + safety_margin``, the start and
    goal snapped to the nearest free inflated cell within ``snap_radius`` (the planner agent's
    helper); the path runs pose -> (snapped start) -> planned points -> true goal. If no path is
    found the "path" is the straight segment pose -> goal. :meth:`__call__` projects the pose on
    the path (vectorised over its segments, searched in a window around the previous projection so
    the progress cannot jump to a part of the path that passes close by later), and returns
    ``float32 [distance, bearing]`` of the carrot (bearing in ``[-pi, pi]``, CCW from the heading).
    When the robot is farther than ``max_deviation`` from the path it replans from its pose.
    Deterministic: the same map, pose and goal give the same path and carrot.

    The default ``lookahead`` is 0.5 m: the improved-A* path hugs the inflated corners (its segments are
    line-of-sight shortcuts), and a carrot 1.25 m ahead pulls the robot across door jambs -- "turn to the
    carrot and drive" hit a wall in 8/8 lab episodes without people at 1.25 m and reached the goal in 8/8
    at 0.5 m.
    """

    def __init__(self, lookahead: float = 0.5, safety_margin: float = 0.1, snap_radius: float = 0.6,
                 method: str = "improved", max_deviation: float = 1.0):
        check_number("subgoal lookahead", lookahead, minimum=0, strict=True)
        for key, val in (("safety_margin", safety_margin), ("snap_radius", snap_radius),
                         ("max_deviation", max_deviation)):
            check_number(f"subgoal {key}", val, minimum=0)
        check_choice("subgoal method", method, ("improved", "astar", "theta_star"), what="methods")
        self.lookahead = float(lookahead)
        self.safety_margin = float(safety_margin)
        self.snap_radius = float(snap_radius)
        self.method = method
        self.max_deviation = float(max_deviation)
        self._map_ref = None
        self._radius = None
        self._inflated = None
        self.path = np.zeros((0, 2))
        self.replans = 0
        self.planning_time = 0.0

    def config(self) -> dict:
        return {"lookahead": self.lookahead, "safety_margin": self.safety_margin,
                "snap_radius": self.snap_radius, "method": self.method, "max_deviation": self.max_deviation}

    def __getstate__(self):  # the inflated map is a cache; rebuild it after unpickling
        state = dict(self.__dict__)
        state["_map_ref"] = state["_inflated"] = state["_radius"] = None
        return state

    # ----------------------------------------------------------------- planning
    def reset(self, static_map, robot_radius: float, pose, goal) -> None:
        """Plan from ``pose`` (x, y, theta) to ``goal`` (x, y) on ``static_map`` (an
        :class:`~astarlab.planners.grid.OccupancyGrid`, un-inflated)."""
        radius = float(robot_radius) + self.safety_margin
        if self._map_ref is not static_map or self._radius != radius:  # inflate once per map
            self._inflated = static_map.inflate(radius)
            self._map_ref, self._radius = static_map, radius
        self._goal = np.asarray(goal, dtype=np.float64).reshape(2)
        self.replans = 0
        self._plan(np.asarray(pose, dtype=np.float64))

    def _plan(self, pose) -> None:
        from ..planners import plan
        from .costmap import nearest_free

        g = self._inflated
        free = ~np.asarray(g.occupied, dtype=bool)
        rad = max(1, int(math.ceil(self.snap_radius / g.resolution)))
        raw = tuple(int(v) for v in g.world_to_cell(pose[:2]))
        start = nearest_free(free, raw, rad)
        goal = nearest_free(free, tuple(int(v) for v in g.world_to_cell(self._goal)), rad)
        pts = None
        if start is not None and goal is not None:
            t0 = time.perf_counter()
            res = plan(g, start, goal, method=self.method)
            self.planning_time += time.perf_counter() - t0
            if res.found and len(res.points):
                pts = np.asarray(res.points, dtype=np.float64)
        head = [pose[None, :2]]
        if pts is None:
            path = np.vstack([*head, self._goal[None]])
        else:
            if start != raw:
                head.append(np.asarray(g.cell_to_world(start), dtype=np.float64).reshape(1, 2))
            path = np.vstack([*head, pts[1:], self._goal[None]])
        seg = np.diff(path, axis=0)
        keep = np.concatenate([[True], np.hypot(seg[:, 0], seg[:, 1]) > 1e-9])
        path = path[keep]
        if len(path) == 1:
            path = np.vstack([path, path])
        self.path = path
        seg = np.diff(path, axis=0)
        self._seg = seg
        self._seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self._cum = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        self._s = 0.0

    # ----------------------------------------------------------------- tracking
    def project(self, xy, window: tuple[float, float] | None = (1.0, 3.0)):
        """``(s, distance)``: arc length of the nearest path point to ``xy`` (among the segments
        overlapping ``[s_prev - window[0], s_prev + window[1]]``; all with ``window=None``) and the
        distance to it."""
        xy = np.asarray(xy, dtype=np.float64).reshape(2)
        a = self.path[:-1]
        L2 = np.maximum(self._seg_len**2, 1e-18)
        t = np.clip(((xy - a) * self._seg).sum(axis=1) / L2, 0.0, 1.0)
        foot = a + t[:, None] * self._seg
        d = np.hypot(foot[:, 0] - xy[0], foot[:, 1] - xy[1])
        if window is not None:
            lo, hi = self._s - window[0], self._s + window[1]
            outside = (self._cum[1:] < lo) | (self._cum[:-1] > hi)
            d = np.where(outside, np.inf, d)
        k = int(np.argmin(d))
        return float(self._cum[k] + t[k] * self._seg_len[k]), float(d[k])

    def point_at(self, s: float) -> np.ndarray:
        """The path point at arc length ``s`` (clipped to the path)."""
        s = min(max(float(s), 0.0), float(self._cum[-1]))
        k = int(np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0, len(self._seg) - 1))
        t = (s - self._cum[k]) / max(self._seg_len[k], 1e-18)
        return self.path[k] + min(max(t, 0.0), 1.0) * self._seg[k]

    def __call__(self, pose) -> np.ndarray:
        """``float32 [distance, bearing]`` of the carrot for ``pose`` = (x, y, theta); updates the
        projection (call once per step)."""
        pose = np.asarray(pose, dtype=np.float64).reshape(3)
        s, d = self.project(pose[:2])
        if d > self.max_deviation:
            self.replans += 1
            self._plan(pose)
            s, d = self.project(pose[:2], window=None)
        self._s = max(self._s, s)
        self.carrot = self.point_at(self._s + self.lookahead)
        dx, dy = self.carrot[0] - pose[0], self.carrot[1] - pose[1]
        dist = min(math.hypot(dx, dy), SUBGOAL_DIST_MAX)
        bearing = wrap_angle(math.atan2(dy, dx) - pose[2])
        return np.array([dist, bearing], dtype=np.float32)


def subgoal_space() -> spaces.Box:
    """``Box(float32)`` of ``obs["subgoal"]``: ``[distance in [0, 30] m, bearing in [-pi, pi]]``."""
    return spaces.Box(
        low=np.array([0.0, -math.pi], dtype=np.float32),
        high=np.array([SUBGOAL_DIST_MAX, math.pi], dtype=np.float32),
        dtype=np.float32,
    )


def subgoal_observation_space(space: spaces.Dict) -> spaces.Dict:
    """The env's Dict space plus ``"subgoal"``."""
    return spaces.Dict({**dict(space.spaces), "subgoal": subgoal_space()})


class SubgoalObservation(gym.ObservationWrapper):
    """Adds ``obs["subgoal"]`` (float32 ``[distance, bearing]`` of the :class:`SubgoalTracker` carrot,
    robot frame) to the AStarLab observation; ``"lidar"``, ``"goal"`` and ``"velocity"`` are kept.
    Keyword arguments are :class:`SubgoalTracker`'s. The tracker uses the static map,
    ``info["pose"]`` and ``info["goal"]`` only -- what a localized robot with a map has."""

    def __init__(self, env, **tracker_kwargs):
        super().__init__(env)
        self.tracker = SubgoalTracker(**tracker_kwargs)
        self.observation_space = subgoal_observation_space(env.observation_space)
        self._pose = None

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        u = self.env.unwrapped
        self.tracker.reset(u.static_map, float(u.config["robot_radius"]), info["pose"], info["goal"])
        self._pose = info["pose"]
        return self.observation(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._pose = info["pose"]
        return self.observation(obs), reward, terminated, truncated, info

    def observation(self, observation):
        pose = self._pose if self._pose is not None else self.env.unwrapped.last_info["pose"]
        return {**observation, "subgoal": self.tracker(pose)}


__all__ = [
    "AnySB3Agent",
    "PPOAgent",
    "SACAgent",
    "SB3Agent",
    "SubgoalObservation",
    "SubgoalTracker",
    "resolve_checkpoint",
    "load_policy_config",
    "save_policy_config",
    "CHECKPOINT_DIR",
]
