"""RL Baselines3 Zoo on AStarLab: train with the shipped hyperparameters, record videos, run the result.

Usage (``pip install 'astarlab[zoo]'``)::

    python -m astarlab.zoo train --algo ppo -n 1000000 -f logs    # any other rl_zoo3.train arguments
    python -m astarlab.zoo record_video --algo ppo -f logs -n 500   # rl_zoo3.record_video, env registered
    python -m astarlab.zoo hyperparams ppo                          # path of the shipped ppo.yml
    python -m astarlab.zoo agent logs/ppo/AStarLab-v0_1             # the evaluate.py agent spec of a run

``train`` is ``python -m rl_zoo3.train`` with ``--env AStarLab-v0 --gym-packages astarlab --conf-file
<astarlab/agents/hyperparams/ALGO.yml>`` filled in (each only when not given; PPO, SAC and TD3 ship). Zoo
looks hyperparameters up by its ``--env`` id and accepts only a registered id, so Zoo uses the short
``AStarLab-v0`` (``--gym-packages astarlab`` registers it); keep Zoo's default ``--vec-env dummy``: its
``subproc`` workers never import astarlab. The same without this module::

    python -m rl_zoo3.train --algo ppo --env AStarLab-v0 --gym-packages astarlab \\
        --conf-file $(python -m astarlab.zoo hyperparams ppo)

``record_video`` exists because ``rl_zoo3.record_video`` has no ``--gym-packages``: it imports astarlab
(registering the env) and runs it with ``--env AStarLab-v0`` unless given. ``agent`` prints
``ppo:path=<run>/AStarLab-v0.zip,vecnormalize=<run>/AStarLab-v0/vecnormalize.pkl`` (Zoo saves the
VecNormalize statistics in a subfolder named after the env), for ``evaluate.py --agents``.
"""

from __future__ import annotations

import re
import runpy
import sys
from pathlib import Path

from . import ENV_ID

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "agents" / "hyperparams"
SHIPPED = ("ppo", "sac", "td3")
COMMANDS = ("train", "record_video", "hyperparams", "agent")


def hyperparams_path(algo: str) -> Path:
    """The shipped Zoo hyperparameter file of ``algo`` (``ppo``, ``sac`` or ``td3``)."""
    if algo not in SHIPPED:
        raise ValueError(f"algo must be one of {', '.join(SHIPPED)} (shipped hyperparameters), got {algo!r}; "
                         f"for another Zoo algorithm pass --conf-file <your.yml>")
    return HYPERPARAMS_DIR / f"{algo}.yml"


def _given(argv: list[str], *flags: str) -> bool:
    return any(a in flags or a.split("=", 1)[0] in flags for a in argv)


def _value(argv: list[str], flag: str, default: str) -> str:
    for i, a in enumerate(argv):
        if a == flag and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith(flag + "="):
            return a.split("=", 1)[1]
    return default


def train_argv(argv: list[str]) -> list[str]:
    """``rl_zoo3.train`` arguments: ``argv`` plus ``--env``, ``--gym-packages``, ``--conf-file`` if absent."""
    out = list(argv)
    if not _given(out, "--env"):
        out += ["--env", ENV_ID]
    if not _given(out, "--gym-packages"):
        out += ["--gym-packages", "astarlab"]
    if not _given(out, "-conf", "--conf-file"):
        out += ["--conf-file", str(hyperparams_path(_value(out, "--algo", "ppo")))]
    return out


def record_video_argv(argv: list[str]) -> list[str]:
    return list(argv) if _given(argv, "--env") else [*argv, "--env", ENV_ID]


def agent_spec(run: str | Path, algo: str | None = None) -> str:
    """The ``evaluate.py --agents`` spec of a Zoo run folder (``<log>/<algo>/AStarLab-v0_<N>``) or zip."""
    run = Path(run)
    model = run / f"{ENV_ID}.zip" if run.is_dir() else run
    if not model.is_file():
        raise FileNotFoundError(f"no Zoo model {model} (expected <log>/<algo>/{ENV_ID}_<N>/{ENV_ID}.zip)")
    folder = model.parent
    vn = folder / re.sub(r"_\d+$", "", folder.name) / "vecnormalize.pkl"
    algo = (algo or folder.parent.name).lower()
    # ppo and sac are agent names of their own; every other algorithm runs as the generic sb3 agent
    spec = f"{algo}:path={model}" if algo in ("ppo", "sac") else f"sb3:path={model},algo={algo}"
    spec += f",vecnormalize={vn}" if vn.is_file() else ",vecnormalize=False"
    if "," in str(model) or "," in str(vn):
        raise ValueError(f"an agent spec cannot hold a path with a comma: {model}")
    return spec


def _run_zoo(module: str, argv: list[str]) -> int:
    try:
        import rl_zoo3  # noqa: F401
    except ImportError:
        print("astarlab.zoo needs RL Baselines3 Zoo: pip install 'astarlab[zoo]'", file=sys.stderr)
        return 2
    sys.argv = [module, *argv]
    try:
        runpy.run_module(module, run_name="__main__", alter_sys=True)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0
    if not argv or argv[0] not in COMMANDS:
        print(f"astarlab.zoo: the first argument must be one of {', '.join(COMMANDS)}, got "
              f"{argv[0] if argv else 'nothing'!r} (python -m astarlab.zoo --help)", file=sys.stderr)
        return 2
    command, rest = argv[0], argv[1:]
    try:
        if command == "train":
            return _run_zoo("rl_zoo3.train", train_argv(rest))
        if command == "record_video":
            return _run_zoo("rl_zoo3.record_video", record_video_argv(rest))
        if command == "hyperparams":
            if len(rest) != 1:
                raise ValueError(f"usage: python -m astarlab.zoo hyperparams {'|'.join(SHIPPED)}, got {rest}")
            print(hyperparams_path(rest[0]))
            return 0
        if len(rest) not in (1, 2):
            raise ValueError(f"usage: python -m astarlab.zoo agent RUN_FOLDER_OR_ZIP [ALGO], got {rest}")
        print(agent_spec(*rest))
        return 0
    except (ValueError, FileNotFoundError) as exc:
        print(f"astarlab.zoo {command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
