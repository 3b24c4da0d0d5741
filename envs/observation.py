"""``AStarLab-v0``'s observation layouts, ``observation="dict"`` (default) or ``"flat"``, and their map.

The ``"dict"`` observation is a :class:`gymnasium.spaces.Dict` of three float32 boxes,
``"goal"`` (2), ``"lidar"`` (``lidar_beams``) and ``"velocity"`` (2). The ``"flat"`` one is a
single float32 :class:`~gymnasium.spaces.Box` of ``lidar_beams + 4`` values: the parts
concatenated in :data:`FLAT_ORDER` -- ``goal`` (distance, bearing), then ``lidar`` (beam 0
first), then ``velocity`` (v, w) -- with bounds that are the parts' bounds concatenated the
same way. That is the Dict's own (sorted) key order, so the flat vector equals
``gymnasium.spaces.flatten(dict_space, obs)`` and what ``FlattenObservation`` gives.

* :func:`flatten_observation` -- a dict observation (or a batch of them, leading axes kept)
  as the flat vector, for running a flat-trained policy on a dict env;
* :func:`unflatten_observation` -- the inverse (the beam count is the length minus 4);
* :func:`observation_slices` -- where each part lies in the flat vector;
* :func:`dict_observation_space` / :func:`flat_observation_space` -- the spaces the env declares.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

__all__ = [
    "FLAT_ORDER",
    "GOAL_DISTANCE_CAP",
    "OBSERVATION_MODES",
    "dict_observation_space",
    "flat_observation_space",
    "flatten_observation",
    "observation_slices",
    "unflatten_observation",
]

#: the values of the config key ``observation``
OBSERVATION_MODES = ("dict", "flat")
#: the order of the parts in the flat observation (the Dict space's sorted key order)
FLAT_ORDER = ("goal", "lidar", "velocity")
#: the cap on ``obs["goal"][0]``, the distance to the goal (m)
GOAL_DISTANCE_CAP = 30.0
_SIZES = {"goal": 2, "velocity": 2}


def dict_observation_space(lidar_beams: int, v_max: float, w_max: float) -> spaces.Dict:
    """The ``observation="dict"`` space for ``lidar_beams`` beams and speed limits ``v_max``, ``w_max``."""
    vm, wm = float(v_max), float(w_max)
    return spaces.Dict(
        {
            "lidar": spaces.Box(0.0, 1.0, shape=(int(lidar_beams),), dtype=np.float32),
            "goal": spaces.Box(
                np.array([0.0, -math.pi], dtype=np.float32),
                np.array([GOAL_DISTANCE_CAP, math.pi], dtype=np.float32),
                dtype=np.float32,
            ),
            "velocity": spaces.Box(
                np.array([-vm, -wm], dtype=np.float32),
                np.array([vm, wm], dtype=np.float32),
                dtype=np.float32,
            ),
        }
    )


def flat_observation_space(dict_space: spaces.Dict) -> spaces.Box:
    """The ``observation="flat"`` Box of ``dict_space``: its parts' bounds joined in :data:`FLAT_ORDER`."""
    low = np.concatenate([dict_space[k].low for k in FLAT_ORDER]).astype(np.float32)
    high = np.concatenate([dict_space[k].high for k in FLAT_ORDER]).astype(np.float32)
    return spaces.Box(low, high, dtype=np.float32)


def observation_slices(lidar_beams: int) -> dict[str, slice]:
    """``{"goal": slice(0, 2), "lidar": slice(2, 2 + lidar_beams), "velocity": ...}``: each part's place
    in the flat observation."""
    n = int(lidar_beams)
    if n < 1:
        raise ValueError(f"lidar_beams must be an integer >= 1, got {lidar_beams!r}")
    sizes = {**_SIZES, "lidar": n}
    out, start = {}, 0
    for k in FLAT_ORDER:
        out[k] = slice(start, start + sizes[k])
        start += sizes[k]
    return out


def flatten_observation(obs) -> np.ndarray:
    """A dict observation as the ``observation="flat"`` vector (float32, parts in :data:`FLAT_ORDER`).

    Works on one observation (``lidar`` of shape ``(beams,)``) and on a batch (shapes
    ``(..., beams)``, e.g. a vector env's), concatenating along the last axis. The dict must
    have exactly the keys ``goal``, ``lidar`` and ``velocity`` (a wrapper's extra keys, such
    as the RL agents' ``subgoal``, are not part of the layout: drop them first).
    """
    if not hasattr(obs, "keys"):
        raise ValueError(
            f"flatten_observation expects a dict observation with keys {FLAT_ORDER}, got {type(obs).__name__}"
        )
    keys = set(obs.keys())
    if keys != set(FLAT_ORDER):
        raise ValueError(
            f"flatten_observation expects the keys {FLAT_ORDER}; missing {sorted(set(FLAT_ORDER) - keys)}, "
            f"extra {sorted(keys - set(FLAT_ORDER), key=str)}"
        )
    parts = [np.asarray(obs[k], dtype=np.float32) for k in FLAT_ORDER]
    lead = {p.shape[:-1] if p.ndim else None for p in parts}
    sizes = [p.shape[-1] if p.ndim else 0 for p in parts]
    if len(lead) != 1 or None in lead or sizes[0] != 2 or sizes[2] != 2 or sizes[1] < 1:
        raise ValueError(
            "flatten_observation expects 'goal' and 'velocity' of 2 values and 'lidar' of >= 1 (same "
            f"leading axes), got shapes {dict(zip(FLAT_ORDER, (p.shape for p in parts)))}"
        )
    return np.concatenate(parts, axis=-1)


def unflatten_observation(flat) -> dict[str, np.ndarray]:
    """The flat vector (or a batch of them, shape ``(..., beams + 4)``) as the dict observation.

    The beam count is the last axis's length minus 4 (``goal`` and ``velocity`` have two
    values each). The parts are float32 copies.
    """
    a = np.asarray(flat, dtype=np.float32)
    if a.ndim == 0 or a.shape[-1] < 5:
        raise ValueError(
            f"unflatten_observation expects a flat observation of lidar_beams + 4 >= 5 values "
            f"(goal 2, lidar, velocity 2), got shape {a.shape}"
        )
    return {k: a[..., s].copy() for k, s in observation_slices(a.shape[-1] - 4).items()}
