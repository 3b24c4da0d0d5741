"""Running evaluations: input validation (every agent built and acting once), the warm-up, the episode
runner (in-process, or the fault-tolerant pool of :mod:`~astarlab.evaluation.pool`; :class:`Task` and
:func:`execute`) and :func:`run`, which evaluates agents, journals each finished episode
(:mod:`~astarlab.evaluation.journal`) and writes the results (:mod:`~astarlab.evaluation.output`)."""

from __future__ import annotations

import functools
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from .common import (
    DEFAULT_AGENTS,
    EPISODE_COLUMNS,
    SCENARIOS,
    EvaluationError,
    Interrupted,
    OutputError,
    signals_deferred,
)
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
from .journal import JOURNAL_NAME, RESUME_KEYS, Journal, read_journal
from .output import Staging
from .pool import run_pool
from .ray_backend import check_backend
from .report import plot_metrics, plot_trajectories, write_results
from .stats import summarize
from .table import Table
from .video import assign_videos, check_video, stage_videos, video_dir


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
    video: str | None = None  # write the episode's mp4 there (evaluation.video)


_WARM: set = set()


def warm_up(task: Task) -> None:
    """Compile (or load from numba's cache) everything ``task``'s agent and env use, once per process
    and agent (registry name) per scenario, so that no episode's ``planning_time_s`` includes JIT
    compilation: build the task's env and agent, reset them (seed 0) and drive three steps. Errors
    are left to the episode."""
    key = (task.spec.name, task.scenario)
    if key in _WARM:
        return
    _WARM.add(key)
    try:
        env = make_env(scenario_config(task.scenario, task.humans, task.config))
        try:
            obs, info = env.reset(seed=0, options=task.options)
            agent = task.spec.make(env, seed=0)
            agent.reset(obs, info)
            for _ in range(3):
                obs, _r, terminated, truncated, info = env.step(agent.act(obs, info))
                if terminated or truncated:
                    break
        finally:
            env.close()
    except Exception:  # noqa: BLE001 -- the episode itself reports what is wrong
        pass


def run_task(task: Task):
    """Warm up (:func:`warm_up`), then run the task's episode; returns ``(order, row, trajectory)``."""
    warm_up(task)
    row, traj = run_episode(task.spec, task.scenario, task.seed, task.humans, task.config,
                            options=task.options, trajectory=True, video=task.video)  # fmt: skip
    row["episode"] = task.episode
    return task.order, row, traj


def _failed(task: Task, message: str) -> tuple[dict, dict]:
    row = {c: None for c in EPISODE_COLUMNS}
    row.update(agent=task.spec.label, episode=task.episode, seed=task.seed, scenario=task.scenario,
               outcome="error", success=0, steps=0, error=message[:300])  # fmt: skip
    return row, empty_trajectory()


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def execute(tasks: list[Task], workers: int, progress: bool, desc: str, *, timeout: float | None = None,
            on_result=None, backend: str = "local",
            ray_address: str | None = None) -> list[tuple[dict, dict]]:  # fmt: skip
    """Run tasks; returns their ``(row, trajectory)`` in task order; ``on_result(task, row, traj)`` is
    called as each one finishes (the run journal).

    One worker and no ``timeout`` run in this process; otherwise a fault-tolerant spawn pool
    (:func:`~astarlab.evaluation.pool.run_pool`) of ``workers`` processes: an exception inside an
    episode is caught there (outcome ``error``), a worker that dies costs only its own episode
    (retried once on a fresh worker, then reported as an error) and an episode running longer than
    ``timeout`` seconds is ended as an error. An interrupt propagates (after the pool is shut down);
    everything finished before it has gone through ``on_result``. ``backend="ray"`` runs each episode
    as a Ray task instead (:mod:`~astarlab.evaluation.ray_backend`; ``ray_address`` or a local instance
    of ``workers`` CPUs), with the same callbacks, error rows and interrupt behaviour.
    """
    results: dict[int, tuple[dict, dict]] = {}
    bar = tqdm(total=len(tasks), desc=desc, disable=not progress, unit="ep", dynamic_ncols=True)

    def done(task: Task, row: dict, traj: dict) -> None:
        results[task.order] = (row, traj)
        if on_result is not None:
            on_result(task, row, traj)
        bar.update(1)

    try:
        if backend == "ray" and tasks:
            from .ray_backend import run_ray  # on use: imports Ray

            run_ray(tasks, run_task, ray_address, timeout, lambda t, res: done(t, res[1], res[2]),
                    lambda t, msg: done(t, *_failed(t, msg)),
                    num_cpus=workers if workers > 1 else None)  # fmt: skip
        elif (workers <= 1 and not timeout) or not tasks:
            for task in tasks:
                _, row, traj = run_task(task)
                done(task, row, traj)
        else:
            run_pool(tasks, run_task, workers, timeout, lambda t, res: done(t, res[1], res[2]),
                     lambda t, msg: done(t, *_failed(t, msg)), warm=warm_up)  # fmt: skip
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


def _smoke(env, spec: AgentSpec, obs, info, scenario: str) -> None:
    """Build ``spec``'s agent on ``env`` and let it act once: a bad parameter that an agent checks only
    when it plans or acts fails here, in a second, not in every episode."""
    agent = spec.make(env, seed=0)
    agent.reset(obs, info)
    agent.act(obs, info)
    _WARM.add((spec.name, scenario))  # this process has compiled what the agent uses


def _build_agents(env, specs: list[AgentSpec], scenario: str, skip_unavailable: list | None) -> None:
    """Reset ``env`` and build every agent on it once (see :func:`validate_inputs`)."""
    try:
        obs, info = env.reset(seed=0)
    except Exception as exc:  # noqa: BLE001
        raise EvaluationError(
            f"cannot reset scenario {scenario!r}: {type(exc).__name__}: {_first_line(exc)}"
        ) from None
    for s in list(specs):
        try:
            _smoke(env, s, obs, info, scenario)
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
    None), then one env is reset and every agent is built on it, reset and asked for one action
    (unknown or bad parameters, missing checkpoints: an error in a second, not one per episode).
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


def open_journal(out: Path, meta: dict, resume: bool,
                  keys: tuple[str, ...] = RESUME_KEYS) -> tuple[Journal, dict]:  # fmt: skip
    """The run's journal in ``out`` and, with ``resume``, the episodes it already holds (its meta must
    agree with ``meta`` on ``keys``, see :func:`~astarlab.evaluation.journal.read_journal`)."""
    path = out / JOURNAL_NAME
    done = read_journal(path, meta, keys) if resume and path.exists() else {}
    if resume and not path.exists():
        print(f"astarlab-evaluate: note: --resume: no {path} yet, running every episode", file=sys.stderr)
    try:
        return Journal(path, meta, fresh=not (resume and path.exists())), done
    except OSError as exc:
        raise EvaluationError(f"--out {out}: cannot write {path.name} ({exc.strerror or exc})") from None


def record_finished(results: dict, journal: Journal | None, task: Task, row: dict, traj: dict) -> None:
    """Keep a finished episode in ``results`` and append it to ``journal`` (if any) as one step: an
    interrupt waits until both hold it, so a partial write and the journal agree."""
    with signals_deferred():
        results[task.order] = (row, traj)
        if journal is not None:
            journal.append(task.order, row, traj)


def _finish(out, results: dict, labels: list[str], cfg: dict, meta: dict, plots: bool,
            videos: tuple | None = None) -> Table:  # fmt: skip
    """The summary of the finished episodes in ``results``; written into ``out`` (unless False) through
    a staging folder (:class:`~astarlab.evaluation.output.Staging`), with the ``videos``
    ``(pending folder, names)`` that were written. ``table.written`` lists the files."""
    finished = list(results.values())
    rows = sorted((r for r, _ in finished), key=lambda r: (labels.index(r["agent"]), r["episode"]))
    table = summarize(rows, labels)
    table.episodes = rows
    table.written = []
    if out is False:
        return table
    table.out = out
    stage = Staging(out)
    try:
        trajs = {(r["agent"], r["episode"]): t for r, t in finished}
        _write_run(stage.dir, table, trajs, cfg, meta, plots)
        if videos is not None:
            stage_videos(*videos, stage.dir)
        table.written = stage.publish(also=(JOURNAL_NAME,))
    except Exception as exc:  # noqa: BLE001 -- disk full, a plot failing, ...
        stage.discard()
        raise OutputError(
            f"cannot write the results into {out}: {type(exc).__name__}: {_first_line(exc)}; the "
            f"{len(rows)} finished episode(s) are kept in {out / JOURNAL_NAME} (rerun with --resume)"
        ) from exc
    return table


def _interrupt_name(exc: BaseException) -> str:
    return exc.name if isinstance(exc, Interrupted) else "SIGINT"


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
    episode_timeout: float | None = None,
    resume: bool = False,
    video: int = 0,
    backend: str = "local",
    ray_address: str | None = None,
) -> Table:
    """Evaluate ``agents`` on ``episodes`` seeded episodes of ``scenario``; write results to ``out``.

    Returns the per-agent summary :class:`Table` (``.rows``, ``.to_markdown()``); its ``.episodes``
    holds every per-episode row, ``.out`` the output folder and ``.written`` the files this run wrote.
    ``out=None`` writes to ``results/<suite or scenario>``; ``out=False`` writes nothing. Bad input
    raises :class:`EvaluationError` before any episode runs. ``skip_unavailable=True`` (the suites'
    default agent list) drops, with a warning, an agent whose module or file is missing (e.g. no PPO
    checkpoint) instead of failing; an explicit agent list stays strict.

    Every finished episode is appended to ``<out>/episodes.jsonl`` as it ends
    (:mod:`~astarlab.evaluation.journal`); ``resume=True`` keeps the episodes already there (the run's
    arguments must match, else :class:`EvaluationError`) and runs only the others, giving the same
    rows and tables as an uninterrupted run. ``episode_timeout`` (seconds; None: none) ends an episode
    that runs longer as an error; with it, or ``workers > 1``, episodes run in worker processes. An
    interrupt (``KeyboardInterrupt`` or :class:`~astarlab.evaluation.common.Interrupted`) writes the
    finished episodes with the summary marked partial, then propagates. :class:`OutputError` if the
    final files cannot be written (the journal is kept). ``video=N`` also writes an mp4 of each agent's
    first N episodes into ``<out>/videos/<agent>_ep<k>.mp4`` (:mod:`~astarlab.evaluation.video`).
    ``backend="ray"`` (``ray_address``: a cluster, None: a local instance) runs the episodes as Ray tasks
    (:mod:`~astarlab.evaluation.ray_backend`).
    """
    specs = [parse_agent(a) for a in ([agents] if isinstance(agents, (str, AgentSpec)) else agents)]
    cfg = scenario_config(scenario, humans, config)
    if out is not False:
        out = Path(_default_out(scenario, suite) if out is None else out)
    video = check_video(video, out)
    check_backend(backend, ray_address)
    if validate:
        skipped: list | None = [] if skip_unavailable else None
        where = None if out is False else out
        validate_inputs(specs, scenario, episodes, humans, workers, cfg, where, skipped)
        for s, why in skipped or []:
            print(f"astarlab-evaluate: warning: skipping agent {s.label!r}: {why}", file=sys.stderr)
    meta = dict(scenario=scenario, episodes=episodes, seed=seed, humans=humans, config=config,
                suite=suite, agents=[s.label for s in specs])  # fmt: skip
    tasks = _run_tasks(specs, scenario, episodes, seed, humans, config)
    run_opts = dict(workers=int(workers), progress=progress, timeout=episode_timeout, resume=resume,
                    video=video, backend=backend, ray_address=ray_address)  # fmt: skip
    return _run_journaled(tasks, out, cfg, meta, plots, run_opts)


def _run_journaled(tasks: list[Task], out, cfg: dict, meta: dict, plots: bool, opts: dict) -> Table:
    """Run ``tasks`` with the journal in ``out`` (resumed with ``opts["resume"]``) and write the results
    (partial ones on an interrupt, which then propagates with the partial table as ``exc.table``)."""
    journal, results = None, {}
    if out is not False:
        out = check_out(out)
        journal, results = open_journal(out, meta, opts["resume"])
    videos = None
    if opts.get("video"):
        pending = video_dir(out, fresh=not opts["resume"])
        videos = (pending, assign_videos(tasks, opts["video"], pending))
    todo = [t for t in tasks if t.order not in results]
    import scipy.stats  # noqa: F401 -- the summary needs it; loaded now, an interrupt's write is quick

    record = functools.partial(record_finished, results, journal)  # each finished episode, as it ends
    try:
        execute(todo, opts["workers"], opts["progress"], desc=f"{meta['suite'] or meta['scenario']}",
                timeout=opts["timeout"], on_result=record, backend=opts.get("backend", "local"),
                ray_address=opts.get("ray_address"))  # fmt: skip
    except (KeyboardInterrupt, Interrupted) as exc:
        status = f"partial: {len(results)} of {len(tasks)} episodes (interrupted by {_interrupt_name(exc)})"
        exc.table = _finish(out, results, meta["agents"], cfg, {**meta, "status": status}, plots=False)
        raise
    finally:
        if journal is not None:
            journal.close()
    return _finish(out, results, meta["agents"], cfg, meta, plots, videos)
