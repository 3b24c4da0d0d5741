"""Stable-Baselines3 model files: which algorithm a saved ``.zip`` holds, its class, where its
VecNormalize statistics are.

* :func:`detect_algo` reads the ``"data"`` JSON inside the zip (no torch, no unpickling unless the
  JSON lacks the policy's module) and names the algorithm from the policy class's module
  (``stable_baselines3.td3.policies`` -> TD3 or DDPG, ``stable_baselines3.sac.policies`` -> SAC,
  ``sb3_contrib.tqc.policies`` -> TQC, ...). The actor-critic policy is shared by PPO, A2C and TRPO;
  they are told apart by the hyperparameters saved with them (``clip_range`` is PPO's,
  ``cg_max_steps`` TRPO's, ``n_steps`` without ``batch_size`` A2C's). TD3 and DDPG share a policy;
  DDPG is the TD3 saved with ``policy_delay`` 1 and ``target_noise_clip`` 0. ``None`` when the file
  does not say (pass ``algo=`` then).
* :func:`algo_class` -- the class of an algorithm name (:data:`ALGO_NAMES`; sb3_contrib's need
  ``pip install sb3-contrib``); :func:`check_continuous` rejects the discrete-action ones (DQN, QR-DQN,
  MaskablePPO): AStarLab's action is a continuous ``Box``.
* :func:`find_model` -- the zip of a path (a zip; a folder holding train.py's ``model.zip``, RL Zoo's
  ``<run>/AStarLab-v0.zip`` or a single zip); :func:`vecnormalize_candidates` -- where the statistics
  are looked for: next to the zip (train.py), in ``<zip folder>/<zip stem>/`` and
  ``<zip folder>/AStarLab-v0/`` (RL Zoo's layout).
"""

from __future__ import annotations

import base64
import importlib
import json
import re
import zipfile
from pathlib import Path

__all__ = [
    "ALGO_NAMES",
    "CONTINUOUS_ALGOS",
    "DISCRETE_ALGOS",
    "VECNORMALIZE_NAME",
    "ZOO_ENV_FOLDER",
    "algo_class",
    "canonical_algo",
    "class_name",
    "check_continuous",
    "detect_algo",
    "find_model",
    "read_model_data",
    "vecnormalize_candidates",
]

VECNORMALIZE_NAME = "vecnormalize.pkl"
ZOO_ENV_FOLDER = "AStarLab-v0"  # RL Zoo saves <run>/<env id>.zip and <run>/<env id>/vecnormalize.pkl

# name -> (module, class)
_ALGOS = {
    "a2c": ("stable_baselines3", "A2C"),
    "ddpg": ("stable_baselines3", "DDPG"),
    "dqn": ("stable_baselines3", "DQN"),
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "td3": ("stable_baselines3", "TD3"),
    "ars": ("sb3_contrib", "ARS"),
    "crossq": ("sb3_contrib", "CrossQ"),
    "maskable_ppo": ("sb3_contrib", "MaskablePPO"),
    "qrdqn": ("sb3_contrib", "QRDQN"),
    "recurrent_ppo": ("sb3_contrib", "RecurrentPPO"),
    "tqc": ("sb3_contrib", "TQC"),
    "trpo": ("sb3_contrib", "TRPO"),
}
_ALIASES = {"ppo_lstm": "recurrent_ppo", "recurrentppo": "recurrent_ppo", "ppo_mask": "maskable_ppo",
            "maskableppo": "maskable_ppo"}  # fmt: skip
ALGO_NAMES = tuple(_ALGOS)
DISCRETE_ALGOS = ("dqn", "qrdqn", "maskable_ppo")
CONTINUOUS_ALGOS = tuple(a for a in ALGO_NAMES if a not in DISCRETE_ALGOS)

# the module of a saved policy class -> the algorithm (None: decided by the saved hyperparameters)
_POLICY_MODULES = {
    "stable_baselines3.common.policies": None,  # PPO, A2C, TRPO
    "stable_baselines3.td3.policies": None,  # TD3, DDPG
    "stable_baselines3.sac.policies": "sac",
    "stable_baselines3.dqn.policies": "dqn",
    "sb3_contrib.ars.policies": "ars",
    "sb3_contrib.crossq.policies": "crossq",
    "sb3_contrib.common.maskable.policies": "maskable_ppo",
    "sb3_contrib.qrdqn.policies": "qrdqn",
    "sb3_contrib.common.recurrent.policies": "recurrent_ppo",
    "sb3_contrib.tqc.policies": "tqc",
}


def canonical_algo(name) -> str:
    """The algorithm name (:data:`ALGO_NAMES`) of ``name`` (case-insensitive; ``ppo_lstm`` /
    ``ppo_mask`` as RL Zoo spells them); ``ValueError`` naming the valid ones."""
    key = name.strip().lower().replace("-", "_") if isinstance(name, str) else None
    key = _ALIASES.get(key, key)
    if key not in _ALGOS:
        raise ValueError(
            f"parameter algo must be one of the valid algorithms: {list(ALGO_NAMES)} (or None: read from "
            f"the zip), got {name!r}"
        )
    return key


def check_continuous(algo: str) -> None:
    """``ValueError`` for an algorithm that needs a discrete action space."""
    if algo in DISCRETE_ALGOS:
        cls = _ALGOS[algo][1]
        raise ValueError(
            f"algo {algo!r} ({cls}) needs a discrete action space, but AStarLab's action is continuous "
            f"(Box(-1, 1, (2,)): [v / v_max, omega / w_max]), so a {cls} model cannot drive it; use a "
            f"continuous-action algorithm: {list(CONTINUOUS_ALGOS)}"
        )


def class_name(algo: str) -> str:
    """The class name of an algorithm (``"td3"`` -> ``"TD3"``, ``"recurrent_ppo"`` -> ``"RecurrentPPO"``)."""
    return _ALGOS[canonical_algo(algo)][1]


def algo_class(algo: str):
    """The SB3 / sb3_contrib class of ``algo`` (``ImportError`` saying what to install)."""
    module, cls = _ALGOS[canonical_algo(algo)]
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        pip = "sb3-contrib" if module == "sb3_contrib" else "'astarlab[rl]'"
        raise ImportError(f"algo {algo!r} ({cls}) needs {module}: pip install {pip}") from exc
    return getattr(mod, cls)


def read_model_data(path: str | Path) -> dict:
    """The ``"data"`` JSON of an SB3 model zip (``ValueError`` naming the file if it is not one)."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf:
            raw = zf.read("data")
    except zipfile.BadZipFile:
        raise ValueError(f"{path} is not a Stable-Baselines3 model: not a zip file") from None
    except KeyError:
        raise ValueError(f"{path} is not a Stable-Baselines3 model: the zip has no 'data' entry") from None
    try:
        data = json.loads(raw)
    except ValueError as exc:
        raise ValueError(f"{path}: the model's 'data' entry is not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: the model's 'data' entry is not a JSON object")
    return data


def _policy_module(data: dict) -> str | None:
    """The module of the saved policy class: the JSON's ``__module__``, else the unpickled class's."""
    pc = data.get("policy_class")
    if not isinstance(pc, dict):
        return None
    if isinstance(pc.get("__module__"), str):
        return pc["__module__"]
    try:
        import cloudpickle

        return getattr(cloudpickle.loads(base64.b64decode(pc[":serialized:"])), "__module__", None)
    except Exception:  # noqa: BLE001 -- any failure means "cannot tell"
        return None


def _actor_critic(data: dict) -> str | None:
    if "cg_max_steps" in data:
        return "trpo"
    if "clip_range" in data:
        return "ppo"
    if "n_steps" in data and "batch_size" not in data:
        return "a2c"
    return None


def detect_algo(path: str | Path) -> str | None:
    """The algorithm (:data:`ALGO_NAMES`) of the model zip ``path``, or ``None`` when the file does not
    say (see the module docstring). ``ValueError`` if ``path`` is not an SB3 model zip."""
    data = read_model_data(path)
    module = _policy_module(data)
    if module == "stable_baselines3.common.policies":
        return _actor_critic(data)
    if module == "stable_baselines3.td3.policies":
        ddpg = data.get("policy_delay") == 1 and data.get("target_noise_clip") == 0
        return "ddpg" if ddpg else "td3"
    return _POLICY_MODULES.get(module)


def find_model(path: Path) -> Path:
    """The model zip of ``path``: itself (a file), or in a folder ``model.zip`` (train.py's ``--out``),
    ``<folder name without _N>.zip`` (an RL Zoo run ``<log>/<algo>/AStarLab-v0_1``) or its only zip.
    ``FileNotFoundError`` naming what was looked for."""
    if not path.is_dir():
        return path
    zoo = path / (re.sub(r"_\d+$", "", path.name) + ".zip")
    for candidate in (path / "model.zip", zoo):
        if candidate.is_file():
            return candidate
    zips = sorted(path.glob("*.zip"))
    if len(zips) == 1:
        return zips[0]
    found = f"; it holds {len(zips)} zips: {[z.name for z in zips]} (pass path=<one of them>)" if zips else ""
    raise FileNotFoundError(f"no model.zip in checkpoint directory {path} (nor an RL Zoo {zoo.name}){found}")


def vecnormalize_candidates(model: Path) -> list[Path]:
    """Where the VecNormalize statistics of ``model`` may be, in the order they are looked for."""
    out = [model.parent / VECNORMALIZE_NAME, model.parent / model.stem / VECNORMALIZE_NAME,
           model.parent / ZOO_ENV_FOLDER / VECNORMALIZE_NAME]  # fmt: skip
    return list(dict.fromkeys(out))
