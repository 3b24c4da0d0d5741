"""Running evaluations: input validation, the episode runner (in-process or a spawn process pool;
:class:`Task` and :func:`execute`) and :func:`run`, which evaluates agents and writes the results."""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from .common import DEFAULT_AGENTS, EPISODE_COLUMNS, SCENARIOS, EvaluationError
from .episodes import (
    AgentSpec,
    agent_names,
    empty_trajectory,
    episode_seed,
    make_env,
    parse_agent,
    run_episode,
    scenario_config,
)
from .report import plot_metrics, plot_trajectories, write_results
from .stats import summarize
from .table import Table


# ========================================================================================= tasks & pool
@dataclass
class Task:
    """One episode to run: ``order`` (its place in the results), the agent, scenario, episode index,
    reset seed, number of people, env config and reset options. Pickled to the worker processes."""

    order: int
    spec: AgentSpec
    scenario: str
    episode: int
    seed: int
    humans: int | None
    config: dict | None
    options: dict | None = None


def _run_task(task: Task):
    row, traj = run_episode(
        task.spec, task.scenario, task.seed, task.humans, task.config, options=task.options, trajectory=True
    )
    row["episode"] = task.episode
    return task.order, row, traj


def _worker_init() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    try:
        import torch  # optional (the RL extra) and heavy: only in workers, only if installed

        torch.set_num_threads(1)
    except ImportError:
        pass


def _failed(task: Task, message: str) -> tuple[dict, dict]:
    row = {c: None for c in EPISODE_COLUMNS}
    row.update(agent=task.spec.label, episode=task.episode, seed=task.seed, scenario=task.scenario,
               outcome="error", success=0, steps=0, error=message)  # fmt: skip
    return row, empty_trajectory()


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def _execute_pool(tasks: list[Task], workers: int, bar, results: dict) -> None:
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(min(workers, len(tasks)), mp_context=ctx, initializer=_worker_init) as pool:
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


def execute(tasks: list[Task], workers: int, progress: bool, desc: str) -> list[tuple[dict, dict]]:
    """Run tasks (in-process for 1 worker, else a spawn process pool); results in task order.

    An exception inside an episode is caught there (outcome ``error``). If a worker process dies
    outright (e.g. a segfault), the episodes that had not finished are reported as errors and the
    finished ones are kept.
    """
    results: dict[int, tuple[dict, dict]] = {}
    bar = tqdm(total=len(tasks), desc=desc, disable=not progress, unit="ep", dynamic_ncols=True)
    try:
        if workers <= 1 or len(tasks) <= 1:
            for task in tasks:
                order, row, traj = _run_task(task)
                results[order] = (row, traj)
                bar.update(1)
        else:
            _execute_pool(tasks, workers, bar, results)
    finally:
        bar.close()
    return [results[t.order] for t in tasks]


# ========================================================================================== validation
def _default_out(scenario: str, suite: str | None) -> Path:
    if suite:
        return Path("results") / suite
    if scenario.startswith("ros:"):
        return Path("results") / ("ros_" + Path(scenario[4:]).stem)
    return Path("results") / scenario


def check_out(out) -> Path:
    """``out`` as a Path, created and checked writable (else :class:`EvaluationError`)."""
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
        from astarlab.planners import OccupancyGrid  # on use: astarlab.planners loads numba

        try:
            OccupancyGrid.from_ros_yaml(path)
        except (OSError, ValueError) as exc:
            raise EvaluationError(f"cannot read map {path}: {str(exc).splitlines()[0]}") from None
        return
    if scenario not in SCENARIOS:
        raise EvaluationError(
            f"unknown scenario {scenario!r}; valid: {', '.join(SCENARIOS)}, ros:<path to map.yaml>"
        )


def _check_counts(episodes, humans, workers) -> None:
    if not isinstance(episodes, (int, np.integer)) or isinstance(episodes, bool) or episodes <= 0:
        raise EvaluationError(f"episodes must be a positive integer, got {episodes!r}")
    if humans is not None and (not isinstance(humans, (int, np.integer)) or humans < 0):
        raise EvaluationError(f"humans must be a non-negative integer, got {humans!r}")
    if not isinstance(workers, (int, np.integer)) or workers <= 0:
        raise EvaluationError(f"workers must be a positive integer, got {workers!r}")


def _check_agent_names(specs: list[AgentSpec]) -> None:
    if not specs:
        raise EvaluationError("no agents given")
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        raise EvaluationError(f"duplicate agent labels: {labels}")


def _check_known(specs: list[AgentSpec]) -> None:
    known = agent_names()
    for s in specs:
        if s.factory is None and known is not None and s.name not in known:
            raise EvaluationError(f"unknown agent {s.name!r}; valid: {', '.join(known)}")


def _build_agents(env, specs: list[AgentSpec], scenario: str, skip_unavailable: list | None) -> None:
    """Reset ``env`` and build every agent on it once (see :func:`validate_inputs`)."""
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


def validate_inputs(
    specs: list[AgentSpec], scenario: str, episodes: int, humans, workers: int, cfg: dict, out=None,
    skip_unavailable: list | None = None,
) -> None:  # fmt: skip
    """Validate everything up front (raises :class:`EvaluationError` with a one-line message).

    Cheap checks first (numbers, scenario, agent names), then the output folder (``out`` unless
    None), then one env and every agent are built once (unknown parameters, missing checkpoints).
    With a list ``skip_unavailable``, agents that cannot be built for lack of a module or a file
    (e.g. no PPO checkpoint) are removed from ``specs`` and appended there as ``(spec, reason)``.
    """
    _check_counts(episodes, humans, workers)
    _check_agent_names(specs)
    _check_scenario(scenario)
    _check_known(specs)
    if out is not None:
        check_out(out)
    # Build the env once and every agent once: catches unknown names/params, a missing checkpoint, ...
    try:
        env = make_env(cfg)
    except Exception as exc:  # noqa: BLE001
        raise EvaluationError(
            f"cannot create the environment: {type(exc).__name__}: {_first_line(exc)}"
        ) from None
    try:
        _build_agents(env, specs, scenario, skip_unavailable)
    finally:
        env.close()


# ================================================================================================= run
def scenario_grid(cfg: dict, seed: int = 0):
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


def _run_tasks(specs: list[AgentSpec], scenario: str, episodes: int, seed: int, humans, config) -> list[Task]:
    return [
        Task(order=i * len(specs) + j, spec=s, scenario=scenario, episode=i, seed=episode_seed(seed, i),
             humans=humans, config=config)
        for i in range(int(episodes))
        for j, s in enumerate(specs)
    ]  # fmt: skip


def _write_run(out: Path, table: Table, trajs: dict, cfg: dict, meta: dict, plots: bool) -> None:
    """Write a run's files (and, with ``plots``, its figures) into ``out``."""
    labels = meta["agents"]
    write_results(out, table.episodes, table, meta=meta)
    if plots:
        scenario, seed, episodes = meta["scenario"], meta["seed"], meta["episodes"]
        if scenario == "random":  # a new map every episode: show the first few, each on its own
            grid = {i: scenario_grid(cfg, episode_seed(seed, i)) for i in range(min(int(episodes), 4))}
        else:
            grid = scenario_grid(cfg, episode_seed(seed, 0))
        plot_trajectories(out / "trajectories.png", table.episodes, trajs, grid, labels)
        plot_metrics(out / "metrics.png", table)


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
        where = None if out is False else out
        validate_inputs(specs, scenario, episodes, humans, workers, cfg, where, skipped)
        for s, why in skipped or []:
            print(f"astarlab-evaluate: warning: skipping agent {s.label!r}: {why}", file=sys.stderr)
    if out is not False:
        out = check_out(out)
    tasks = _run_tasks(specs, scenario, episodes, seed, humans, config)
    results = execute(tasks, int(workers), progress, desc=f"{suite or scenario}")
    labels = [s.label for s in specs]
    rows = sorted((r for r, _ in results), key=lambda r: (labels.index(r["agent"]), r["episode"]))
    trajs = {(r["agent"], r["episode"]): t for r, t in results}
    table = summarize(rows, labels)
    table.episodes = rows
    if out is not False:
        table.out = out
        meta = dict(scenario=scenario, episodes=episodes, seed=seed, humans=humans, config=config,
                    suite=suite, agents=labels)  # fmt: skip
        _write_run(out, table, trajs, cfg, meta, plots)
    return table
