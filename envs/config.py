"""The configuration of ``AStarLab-v0``: its keys and defaults, their validation, per-episode overrides.

* :func:`default_config` -- every key with its default (a fresh dict);
* :func:`make_config` -- the construction-time config (defaults, then the scenario's preset,
  then the user's ``config`` dict, make kwargs and ``render_mode``), validated; a :class:`Config`
  that remembers which keys the user set (:attr:`Config.explicit`);
* :func:`episode_config` -- one episode's config from ``reset(options=...)``: config keys
  override the base (except the space-defining :data:`SPACE_KEYS`), :data:`RESET_ONLY_KEYS`
  (``start``, ``goal``, ``humans``) are returned apart; a ``scenario`` option swaps the old
  scenario's preset for the new one's on the keys neither the user nor the options set;
* :func:`validate_config` -- raises ``ValueError`` naming the first bad value.

Scenario presets (:data:`astarlab.envs.scenarios.SCENARIO_PRESETS`) work like highway-env's
``default_config`` merged with the user's: ``gym.make("AStarLab-v0", scenario="circle_crossing",
v_max=1.0)`` gets CrowdNav's people and time limit (the preset) and the user's ``v_max``; a key the
user sets explicitly always wins, even when its value equals the default.
"""

from __future__ import annotations

import math

import numpy as np

from . import scenarios as _sc
from .maps import ros_map
from .observation import OBSERVATION_MODES
from .people.params import MAX_HUMAN_SPEED

__all__ = [
    "Config",
    "HUMAN_POLICIES",
    "RENDER_MODES",
    "RESET_ONLY_KEYS",
    "SPACE_KEYS",
    "default_config",
    "episode_config",
    "make_config",
    "check_no_tunnelling",
    "scenario_preset",
    "validate_config",
]

#: ``AStarLabEnv.metadata["render_modes"]`` (the same list object).
RENDER_MODES = ["human", "rgb_array"]
#: Keys that shape the observation / action spaces: fixed at construction.
SPACE_KEYS = ("observation", "lidar_beams", "v_max", "w_max", "render_mode", "render_size")
#: ``reset(options=...)`` keys that are not config keys.
RESET_ONLY_KEYS = ("start", "goal", "humans")


def default_config() -> dict:
    """The env's configuration keys and defaults (a fresh dict).

    Make kwargs (``gym.make("AStarLab-v0", **kwargs)`` or ``AStarLabEnv(config, **kwargs)``)
    update it; ``reset(options=...)`` overrides keys for one episode.
    """
    return {
        # scenario and people
        "scenario": "lab",  # "lab" | "random" | "crossing" | "ros:<path to map yaml>"
        "num_humans": 5,
        "human_speed": (1.0, 1.3),  # preferred speed range, m/s
        "human_radius": 0.25,
        "human_behaviour": "mixed",  # "mixed" | "crossing" | "random" | "static"
        "humans_react_to_robot": True,
        "human_min_start_distance": 1.5,  # m from the robot's start
        "crossing_variant": None,  # "crossing" scenario: 0..4, None = drawn
        "social_force": None,  # dict of SocialForceParams overrides
        "human_policy": "social_force",  # how people move: "social_force" (Helbing & Molnar) | "orca"
        "crowd_circle_radius": 4.0,  # m, "circle_crossing" scenario (CrowdNav's circle radius)
        "crowd_square_width": 10.0,  # m, "square_crossing" scenario (CrowdNav's square width)
        # start / goal sampling
        "safety_margin": 0.1,  # sampled start/goal free after inflation by robot_radius + this
        "min_goal_distance": 3.0,  # m, straight-line (so also geodesic)
        # sensor
        "lidar_beams": 360,
        "lidar_range": 8.0,
        "lidar_min_range": 0.12,
        "lidar_noise": 0.0,  # Gaussian range noise std, m
        "observation": "dict",  # "dict" | "flat" (one Box: goal, lidar, velocity; see envs.observation)
        # robot and physics
        "robot_radius": 0.2,
        "v_max": 0.5,
        "w_max": 1.0,
        "a_max": 1.0,
        "alpha_max": 3.0,
        "dt": 0.1,
        "substeps": 10,
        # episode
        "max_episode_seconds": 60.0,
        "goal_tolerance": 0.25,
        # reward
        "reward_progress": 1.0,  # per metre of geodesic progress
        "reward_success": 10.0,
        "reward_collision": -10.0,
        "reward_time": -0.1,  # per simulated second
        "reward_intrusion": -0.2,  # per step at contact, linear to 0 at intrusion_distance
        "intrusion_distance": 0.45,  # m, robot surface to person surface
        "distance_field_cell": 0.05,  # m, cell of the geodesic distance field (coarsened map)
        # rendering
        "render_mode": None,
        "render_size": 800,  # px, longest side of rgb_array frames
    }


#: the numeric config keys, in the order :func:`validate_config` checks them, and their
#: :func:`~astarlab.planners.checks.check_number` bounds
_NUMBER_RULES = {
    "lidar_beams": {"minimum": 1, "integer": True},
    "num_humans": {"minimum": 0, "integer": True},
    "substeps": {"minimum": 1, "integer": True},
    "render_size": {"minimum": 16, "integer": True},
    **{
        k: {"minimum": 0.0, "strict": True}
        for k in (
            "lidar_range",
            "robot_radius",
            "v_max",
            "w_max",
            "a_max",
            "alpha_max",
            "dt",
            "max_episode_seconds",
            "goal_tolerance",
            "human_radius",
            "intrusion_distance",
            "crowd_circle_radius",
            "crowd_square_width",
        )
    },
    **{
        k: {"minimum": 0.0}
        for k in (
            "lidar_min_range",
            "lidar_noise",
            "safety_margin",
            "min_goal_distance",
            "human_min_start_distance",
            "distance_field_cell",
        )
    },
    **{k: {} for k in ("reward_progress", "reward_success", "reward_collision", "reward_time")},
    "reward_intrusion": {},
}

#: how people move (config ``human_policy``): the social force model or ORCA
HUMAN_POLICIES = ("social_force", "orca")

#: the config keys that take one of a fixed set of strings, and those strings
_CHOICE_RULES = {
    "observation": OBSERVATION_MODES,
    "human_policy": HUMAN_POLICIES,
}


def validate_config(cfg: dict) -> None:
    """Raise ``ValueError`` naming the first bad config value."""
    # imported here: importing astarlab.planners loads numba, and ``import astarlab.envs`` stays cheap
    from ..planners.checks import check_number

    for key, bounds in _NUMBER_RULES.items():
        check_number(f"config {key!r}", cfg[key], **bounds)
    for key, choices in _CHOICE_RULES.items():
        if not isinstance(cfg[key], str) or cfg[key] not in choices:
            raise ValueError(f"config {key!r} must be one of {list(choices)}, got {cfg[key]!r}")
    if cfg["lidar_min_range"] >= cfg["lidar_range"]:
        raise ValueError(
            f"config 'lidar_min_range' ({cfg['lidar_min_range']}) must be below "
            f"'lidar_range' ({cfg['lidar_range']})"
        )
    check_no_tunnelling(cfg["v_max"], cfg["dt"], cfg["substeps"], cfg["robot_radius"], prefix="config ")
    _check_human_options(cfg)
    _check_scenario_and_render(cfg)


def check_no_tunnelling(v_max, dt, substeps, robot_radius, prefix: str = "") -> None:
    """Raise ``ValueError`` unless the robot travels less than its radius per physics step.

    pymunk detects contacts between discrete substeps; a robot that moves
    ``v_max * dt / substeps >= robot_radius`` in one substep could put its centre past a
    wall's near face (or clear a thin wall) without a contact being seen, and leave the map.
    Under the bound the centre never enters an obstacle, so every contact is seen and
    resolved on the side it came from.
    """
    step = float(v_max) * float(dt) / int(substeps)
    if not step < float(robot_radius):
        need = int(math.floor(float(v_max) * float(dt) / float(robot_radius))) + 1
        raise ValueError(
            f"{prefix}'v_max' * 'dt' / 'substeps' must be < 'robot_radius' (the robot may travel "
            f"less than its radius per physics step, or it could pass through walls), got "
            f"{v_max} * {dt} / {substeps} = {step:g} m >= {robot_radius} m; "
            f"use substeps >= {need} (or a lower v_max / dt)"
        )


def _check_human_options(cfg: dict) -> None:
    """The people's config values: speed range, behaviour, crossing variant, reaction, social force."""
    hs = cfg["human_speed"]
    try:
        lo, hi = (float(v) for v in hs)
    except (TypeError, ValueError):
        raise ValueError(f"config 'human_speed' must be a (low, high) pair of m/s, got {hs!r}") from None
    if not (0 < lo <= hi <= MAX_HUMAN_SPEED):
        raise ValueError(
            f"config 'human_speed' must satisfy 0 < low <= high <= {MAX_HUMAN_SPEED:g} m/s, got {hs!r}"
        )
    if cfg["human_behaviour"] not in (*_sc.BEHAVIOURS, "mixed"):
        raise ValueError(
            f"config 'human_behaviour' must be one of {(*_sc.BEHAVIOURS, 'mixed')}, "
            f"got {cfg['human_behaviour']!r}"
        )
    cv = cfg["crossing_variant"]
    if cv is not None and (
        isinstance(cv, bool)
        or not isinstance(cv, (int, np.integer))
        or not 0 <= cv < len(_sc.CROSSING_VARIANTS)
    ):
        raise ValueError(f"config 'crossing_variant' must be None or an integer 0..4, got {cv!r}")
    if not isinstance(cfg["humans_react_to_robot"], (bool, np.bool_)):
        raise ValueError(
            f"config 'humans_react_to_robot' must be a bool, got {cfg['humans_react_to_robot']!r}"
        )
    sf = cfg["social_force"]
    if sf is not None:
        from .people.params import SocialForceParams

        if not isinstance(sf, (dict, SocialForceParams)):
            raise ValueError(f"config 'social_force' must be None, a dict or SocialForceParams, got {sf!r}")
        try:  # unknown names and bad values at make time, not at the first reset
            SocialForceParams.from_any(sf).validate()
        except (TypeError, ValueError) as exc:
            raise ValueError(f"config 'social_force': {exc}") from None


def _check_scenario_and_render(cfg: dict) -> None:
    """The scenario name (a ROS map must be readable) and the render mode."""
    name = cfg["scenario"]
    if not isinstance(name, str) or not (name in _sc.SCENARIOS or name.startswith("ros:")):
        raise ValueError(f"unknown scenario {name!r}; valid: {', '.join(_sc.scenario_names())}")
    if name.startswith("ros:"):
        if not name[4:].strip():
            raise ValueError("scenario 'ros:' needs a map path: 'ros:/path/to/map.yaml'")
        ros_map(name[4:].strip())  # readable? (cached)
    rm = cfg["render_mode"]
    if rm is not None and rm not in RENDER_MODES:
        raise ValueError(f"render_mode must be None or one of {RENDER_MODES}, got {rm!r}")


class Config(dict):
    """A config dict that also remembers :attr:`explicit`, the keys the user set (make kwargs, the
    ``config`` dict, ``render_mode``); the scenario presets never override those."""

    explicit: frozenset = frozenset()


def scenario_preset(name) -> dict:
    """The config values scenario ``name`` brings (:data:`~astarlab.envs.scenarios.SCENARIO_PRESETS`;
    ``{}`` for a scenario without a preset)."""
    return dict(_sc.SCENARIO_PRESETS.get(name, {})) if isinstance(name, str) else {}


def _explicit_keys(base: dict) -> frozenset:
    """The keys the user set in ``base``: its :attr:`Config.explicit`, or for a plain dict the keys
    whose values differ from the defaults updated by its scenario's preset."""
    if isinstance(base, Config):
        return base.explicit
    ref = default_config()
    ref.update(scenario_preset(base.get("scenario")))
    return frozenset(k for k, v in base.items() if k not in ref or ref[k] != v)


def make_config(config: dict | None, render_mode: str | None, kwargs: dict) -> Config:
    """Defaults, then the scenario's preset (keys the user did not set), then ``config``, then
    ``kwargs`` (then ``render_mode`` when given), validated."""
    base = Config(default_config())
    if config is not None and not isinstance(config, dict):
        raise ValueError(f"config must be a dict of config keys (or None), got {type(config).__name__}")
    user = dict(config or {})
    user.update(kwargs)
    unknown = sorted(set(user) - set(base))
    if unknown:
        raise ValueError(f"unknown config key(s) {unknown}; valid keys: {sorted(base)}")
    if render_mode is not None:
        user["render_mode"] = render_mode
    base.update({k: v for k, v in scenario_preset(user.get("scenario", base["scenario"])).items()
                 if k not in user})  # fmt: skip
    base.update(user)
    base.explicit = frozenset(user)
    validate_config(base)
    return base


def _swap_preset(cfg: dict, old, new, keep: frozenset) -> None:
    """Replace scenario ``old``'s preset values in ``cfg`` by scenario ``new``'s (defaults where the new
    one has none), on the keys not in ``keep``."""
    defaults = default_config()
    for k in scenario_preset(old):
        if k not in keep:
            cfg[k] = defaults[k]
    for k, v in scenario_preset(new).items():
        if k not in keep:
            cfg[k] = v


def episode_config(base: dict, options: dict | None) -> tuple[dict, dict]:
    """``(config, extra)`` of one episode: ``base`` overridden by the config keys of
    ``options`` (validated), and the :data:`RESET_ONLY_KEYS` of ``options``. A ``scenario`` option
    other than ``base``'s swaps the presets: the old scenario's preset values go back to the
    defaults and the new scenario's preset applies, on every key that neither the user (at make
    time) nor ``options`` set."""
    cfg = dict(base)
    extra: dict = {}
    if options:
        if not isinstance(options, dict):
            raise ValueError(f"reset options must be a dict, got {type(options).__name__}")
        valid = sorted(set(cfg) | set(RESET_ONLY_KEYS))
        unknown = sorted(set(options) - set(valid))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; valid keys: {valid}")
        fixed = sorted(k for k in options if k in SPACE_KEYS and options[k] != cfg[k])
        if fixed:
            given = ", ".join(f"{k}={options[k]!r} (made with {cfg[k]!r})" for k in fixed)
            raise ValueError(
                f"reset option(s) {fixed} define the observation/action spaces or the renderer, fixed "
                f"at make time: got {given}; make a new env with them instead"
            )
        if "scenario" in options and options["scenario"] != base["scenario"]:
            _swap_preset(cfg, base["scenario"], options["scenario"], _explicit_keys(base) | set(options))
        for k, v in options.items():
            if k in RESET_ONLY_KEYS:
                extra[k] = v
            else:
                cfg[k] = v
        validate_config(cfg)
    return cfg, extra
