"""Environments: the pymunk robot lab (world, lidar, people) served as the Gymnasium env ``AStarLab-v0``.

Importing this package is cheap: the names below load their modules (pymunk, numba,
scipy) on first use.

* :class:`AStarLabEnv` -- the env (:mod:`astarlab.envs.env`); :func:`default_config` -- its
  configuration keys and defaults (:mod:`astarlab.envs.config`); :class:`EpisodeEnded` --
  raised by ``step()`` after the episode ended.
* :func:`make_scenario`, :class:`Scenario`, :class:`HumanSpec`, :data:`SCENARIOS`,
  :data:`TABLE2_PAIRS` -- scenario generators (:mod:`astarlab.envs.scenarios`).
* :class:`World` -- the pymunk world (:mod:`astarlab.envs.world`).
* :func:`flatten_observation`, :func:`unflatten_observation`, :func:`observation_slices`,
  :data:`FLAT_ORDER`, :data:`OBSERVATION_MODES` -- the ``observation="dict"`` and ``"flat"``
  layouts and the map between them (:mod:`astarlab.envs.observation`).
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "AStarLabEnv": "env",
    "EpisodeEnded": "env",
    "default_config": "config",
    "make_scenario": "scenarios",
    "Scenario": "scenarios",
    "HumanSpec": "scenarios",
    "SCENARIOS": "scenarios",
    "TABLE2_PAIRS": "scenarios",
    "World": "world",
    "FLAT_ORDER": "observation",
    "OBSERVATION_MODES": "observation",
    "flatten_observation": "observation",
    "unflatten_observation": "observation",
    "observation_slices": "observation",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'astarlab.envs' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
