"""What every part of the training script shares: the environment id, the seed bases that keep training,
evaluation, held-out, behaviour-cloning and DAgger resets apart, environment construction (a
module-level factory so SubprocVecEnv workers can unpickle it), ``--config`` and ``--net-arch``
parsing and the model files of a saved run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

ENV_ID = "astarlab:AStarLab-v0"  # qualified: SubprocVecEnv workers import astarlab through gym.make itself
EVAL_SEED_BASE = 500_000
HELDOUT_SEED_BASE = 1_000_000
BC_SEED_BASE = 2_000_000
DAGGER_SEED_BASE = 3_000_000
ALGOS = ("ppo", "sac")


def make_env(env_id: str = ENV_ID, config: dict | None = None, subgoal: dict | None = None):
    """Make one environment, wrapped in :class:`~astarlab.agents.rl.SubgoalObservation` (``subgoal`` =
    its keyword arguments) unless ``subgoal`` is None; a module-level function so SubprocVecEnv workers
    can unpickle it."""
    import gymnasium as gym

    env = gym.make(env_id, config=dict(config or {}))
    if subgoal is not None:
        from .rl import SubgoalObservation

        env = SubgoalObservation(env, **subgoal)
    return env


def env_factory(env_id: str, config: dict, subgoal: dict | None = None):
    from functools import partial

    return partial(make_env, env_id, dict(config), None if subgoal is None else dict(subgoal))


def parse_config_items(items: list[str] | None) -> dict[str, Any]:
    """``["key=value", ...]`` -> dict, values parsed as YAML (``3`` -> int, ``[1, 2]`` -> list, ``null``)."""
    import yaml

    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--config/--eval-config expects key=value, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ValueError(f"--config/--eval-config expects key=value, got {item!r}")
        parsed = yaml.safe_load(value)
        if isinstance(parsed, list):
            parsed = tuple(parsed)
        out[key] = parsed
    return out


def apply_suite_file(args) -> None:
    """``--suite-file F [--run NAME]``: the training scenario, people, env config and seed from the suite
    file's run (:mod:`astarlab.envs.suite_file`; its agents and episodes are not used). They replace
    ``--scenario``, ``--humans`` and ``--seed``; ``--config`` still applies on top (``args.file_config``
    holds the file's config). ``SystemExit`` naming every error of the file, or the runs to choose from."""
    args.file_config = {}
    if getattr(args, "suite_file", None) is None:
        if getattr(args, "run", None) is not None:
            raise SystemExit("--run needs --suite-file FILE.yaml")
        return
    from astarlab.envs.suite_file import SuiteFileError, read_suite_file, select_run

    try:
        spec = read_suite_file(args.suite_file, require=())
        runs = select_run(spec, args.run)
    except SuiteFileError as exc:
        raise SystemExit(f"--suite-file {args.suite_file}:\n" + "\n".join(exc.errors)) from None
    if spec.protocol is not None or len(runs) != 1:
        names = ", ".join(r.name for r in spec.runs) or f"none (protocol {spec.protocol})"
        raise SystemExit(f"--suite-file {args.suite_file}: training needs one run (one scenario and one "
                         f"seed; pick it with --run NAME); runs: {names}")  # fmt: skip
    (run,) = runs
    args.scenario, args.humans, args.seed = run.scenario, run.humans, run.seed
    args.file_config = dict(run.config or {})
    layout = args.file_config.get("observation")
    if layout is not None and args.observation not in (None, layout):
        raise SystemExit(
            f"--observation {args.observation} contradicts the suite file's observation: {layout}"
        )
    args.observation = args.observation or layout


def net_arch(text: str) -> list[int]:
    try:
        sizes = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        sizes = []
    if not sizes or min(sizes) <= 0:
        raise ValueError(f"--net-arch must be comma-separated positive ints, got {text!r}")
    return sizes


def model_files(path: str | Path) -> tuple[Path, Path]:
    path = Path(path)
    if path.is_dir():
        zips = [path / "model.zip"] if (path / "model.zip").exists() else sorted(path.glob("*.zip"))
        if len(zips) != 1:
            raise FileNotFoundError(
                f"expected one model .zip (model.zip) in {path}, found {[str(z) for z in zips]}"
            )
        path = zips[0]
    if not path.exists():
        raise FileNotFoundError(f"model file not found: {path}")
    vn = path.parent / "vecnormalize.pkl"
    if not vn.exists():
        raise FileNotFoundError(
            f"VecNormalize statistics not found: {vn} (saved by train.py next to the model)"
        )
    return path, vn

