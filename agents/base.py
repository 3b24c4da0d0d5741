"""The agent interface every AStarLab policy implements, and the ``random`` baseline.

An agent sees what a real robot has: the static map (``env.unwrapped.static_map``), its
localized pose (``info["pose"]``), its lidar (``obs["lidar"]`` with
``env.unwrapped.lidar_angles`` and ``env.unwrapped.config["lidar_range"]``), its odometry
(``obs["velocity"]``), the goal (``info["goal"]``) and the simulation clock
(``info["time"]``) -- never the simulator's human states.

Interface:

* ``reset(obs, info)`` at the start of an episode, ``act(obs, info)`` every step; ``act``
  returns the env's normalised action, a ``float32`` array ``[v / v_max, omega / w_max]``.
* ``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)`` --
  Stable-Baselines3's call, so an agent plugs in wherever an SB3 model would. Without an
  ``info`` it reads ``env.unwrapped.last_info``; it resets itself when ``episode_start`` is
  true, on its first call, and when the env's step counter went back to 0.
* Attributes for the harness: ``name``, ``path`` (``N x 2`` world points of the current plan, or
  ``None``), ``replans`` (count), ``planning_time`` (cumulative seconds spent planning,
  ``time.perf_counter``; it never goes into the env's ``info``).

Parameters are declared in a class's ``PARAMS`` (name -> default) and checked by its ``RULES``
(name -> a rule of :mod:`astarlab.agents.params`: type and range) when the agent is built; an
unknown parameter raises a ``ValueError`` listing the valid ones, a bad value one naming the
parameter and what was expected. Every built-in agent has a rule for every parameter.
"""

from __future__ import annotations

import copy
from typing import Any, ClassVar

import numpy as np

from .params import Seed, check_params

__all__ = ["Agent", "RandomAgent", "as_dict_observation", "unwrap_env"]


def as_dict_observation(obs):
    """``obs`` as the dict observation: an env made with ``observation="flat"`` gives one vector
    (or a batch), which :func:`astarlab.envs.unflatten_observation` splits back into its parts;
    a dict passes through unchanged."""
    if hasattr(obs, "keys"):
        return obs
    from ..envs.observation import unflatten_observation

    return unflatten_observation(obs)


def unwrap_env(env):
    """The innermost :class:`AStarLabEnv` behind a Gymnasium wrapper or a one-env SB3 ``DummyVecEnv``."""
    if hasattr(env, "envs") and not hasattr(env, "unwrapped"):
        envs = env.envs
        if len(envs) != 1:
            raise ValueError(f"an agent drives one environment, the vector env holds {len(envs)}")
        env = envs[0]
    return getattr(env, "unwrapped", env)


class Agent:
    """Base class of every agent (see the module docstring)."""

    name: ClassVar[str] = "agent"
    PARAMS: ClassVar[dict[str, Any]] = {}
    RULES: ClassVar[dict[str, Any]] = {}

    def __init__(self, env, **params):
        self.env = env
        self.params = self.resolve_params(params)
        self.path: np.ndarray | None = None
        self.replans = 0
        self.planning_time = 0.0
        self._started = False
        self._last_step = -1
        self._steps = 0

    # ------------------------------------------------------------ parameters
    @classmethod
    def resolve_params(cls, params: dict) -> dict:
        unknown = sorted(set(params) - set(cls.PARAMS))
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {unknown} for agent {cls.name!r}; valid parameters: "
                f"{sorted(cls.PARAMS)}"
            )
        out = dict(cls.PARAMS)
        out.update(params)
        check_params(out, cls.RULES)
        return out

    # ------------------------------------------------------------- env views
    @property
    def unwrapped(self):
        return unwrap_env(self.env)

    def _env_constants(self) -> None:
        """Read the robot's limits and sensor geometry from the env (at every reset)."""
        u = self.unwrapped
        cfg = u.config
        self.v_max = float(cfg["v_max"])
        self.w_max = float(cfg["w_max"])
        self.dt = float(cfg["dt"])
        self.robot_radius = float(cfg["robot_radius"])
        self.lidar_range = float(cfg["lidar_range"])
        self.lidar_min_range = float(cfg.get("lidar_min_range", 0.0))
        self.goal_tolerance = float(cfg.get("goal_tolerance", 0.25))
        self.lidar_angles = np.asarray(u.lidar_angles, dtype=np.float64)

    def _to_action(self, v: float, w: float) -> np.ndarray:
        a = np.array([v / self.v_max, w / self.w_max], dtype=np.float64)
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    # -------------------------------------------------------------- interface
    def reset(self, obs, info=None) -> None:
        """Start an episode (plans, clears memories)."""
        if info is None:
            info = self.unwrapped.last_info
        obs = as_dict_observation(obs)
        self._env_constants()
        self.path = None
        self.replans = 0
        self.planning_time = 0.0
        self._steps = 0
        self._started = True
        self._last_step = int(info.get("step", 0))
        self._reset(obs, info)

    def act(self, obs, info=None) -> np.ndarray:
        """The normalised action ``float32 [v / v_max, omega / w_max]`` for this step."""
        if info is None:
            info = self.unwrapped.last_info
        obs = as_dict_observation(obs)
        if not self._started:
            self.reset(obs, info)
        self._last_step = int(info.get("step", self._last_step + 1))
        self._steps += 1
        a = np.asarray(self._act(obs, info), dtype=np.float32).reshape(2)
        if not np.isfinite(a).all():  # pragma: no cover - a bug guard
            raise RuntimeError(f"agent {self.name!r} produced a non-finite action {a}")
        return a

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        """SB3-style ``(action, state)``; a batch of one observation gives a ``(1, 2)`` action."""
        obs = as_dict_observation(obs)
        lidar = np.asarray(obs["lidar"])
        batched = lidar.ndim == 2
        if batched:
            if lidar.shape[0] != 1:
                raise ValueError(f"an agent drives one environment, got a batch of {lidar.shape[0]}")
            obs = {k: np.asarray(v)[0] for k, v in obs.items()}
        info = self.unwrapped.last_info
        start = episode_start is not None and bool(np.any(episode_start))
        step = int(info.get("step", 0))
        if start or not self._started or (step == 0 and self._last_step != 0):
            self.reset(obs, info)
        a = self.act(obs, info)
        return (a[None, :] if batched else a), state

    # ----------------------------------------------------------- subclasses
    def _reset(self, obs, info) -> None:
        pass

    def _act(self, obs, info) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, params={self.params})"


class RandomAgent(Agent):
    """Uniformly random actions from ``env.action_space``, seeded by ``seed`` once at construction
    (so successive episodes get different, reproducible action streams)."""

    name = "random"
    PARAMS: ClassVar[dict[str, Any]] = {"seed": None}
    RULES: ClassVar[dict[str, Any]] = {"seed": Seed}

    def __init__(self, env, **params):
        super().__init__(env, **params)
        self.action_space = copy.deepcopy(self.unwrapped.action_space)
        self.action_space.seed(self.params["seed"])

    def _act(self, obs, info) -> np.ndarray:
        return np.asarray(self.action_space.sample(), dtype=np.float32)
