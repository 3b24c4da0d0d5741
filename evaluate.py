"""AStarLab evaluation harness: every policy on the same seeded episodes, and the paper's Tables 1-3.

Run it as ``python evaluate.py``, ``python -m astarlab.evaluate`` or ``astarlab-evaluate``::

    astarlab-evaluate --suite quick --workers 2          # 5 agents x 20 lab episodes, 5 people
    astarlab-evaluate --agents improved_astar apf --scenario crossing --episodes 10 --seed 3
    astarlab-evaluate --suite paper                      # results/paper/TABLES.md + figures
    astarlab-evaluate --suite-file my_suite.yaml [--run NAME] [--validate]   # runs written as YAML

or from Python (notebooks)::

    from astarlab.evaluate import run
    table = run(agents=["improved_astar", "apf"], scenario="lab", episodes=10, seed=0, humans=5)
    print(table.to_markdown())          # per-agent summary; table.episodes holds the per-episode rows

Episodes and seeds
------------------
Episode ``i`` of a run with seed ``S`` is reset with the seed ``episode_seed(S, i)`` (a
``numpy.random.SeedSequence`` of ``(S, i)``), whatever the agent, the worker count or the order in
which episodes finish: every agent meets the same start, goal and people, and ``--workers W``
gives the same results as ``--workers 1`` (apart from the wall-clock timing columns). Each
episode gets a fresh environment and a fresh agent.

Per-episode columns (``episodes.csv`` / ``episodes.json``)
----------------------------------------------------------
``agent`` (label), ``episode``, ``seed`` (the episode seed), ``scenario``, ``outcome`` -- one of
``success``, ``collision_obstacle``, ``collision_human``, ``timeout`` (mutually exclusive, they sum
to the episode count) or ``error`` (the episode raised; ``error`` holds ``Type: message`` and the
other episodes are unaffected); ``success`` (0/1); ``steps``; ``sim_time_s`` (simulated duration);
``time_to_goal_s`` (successes only, else empty); ``path_length_m`` (driven, the sum of the distances
between consecutive recorded robot positions); ``turns`` and ``turning_deg`` (below);
``min_obstacle_dist_m`` (robot surface to the nearest static obstacle, the minimum of the env's
``info["min_obstacle_distance"]`` over the episode); ``min_person_dist_m`` (robot surface to the
nearest person's surface, minimum over every recorded state; empty without people);
``time_near_person_s`` (below); ``optimal_length_m`` (geodesic optimum, below); ``spl``;
``replans`` and ``planning_time_s`` (the agent's own ``replans`` / ``planning_time`` attributes at
the end of the episode -- the agents time their planner calls with a wall clock; nothing comes from
the env's ``info``); ``act_time_s`` (wall time the harness measured inside ``agent.reset``/``agent.act``),
``step_wall_ms`` (harness wall time per control step, agent + simulation) and ``episode_wall_s``;
``start_x``, ``start_y``, ``start_theta``, ``goal_x``, ``goal_y``, ``humans`` (number of people);
``error``. Timing columns (:data:`TIMING_COLUMNS`) are the only ones that vary between identical runs.

Metric definitions
------------------
* **Turn** (:func:`turn_segments`). The heading change of control step ``k`` is
  ``dtheta_k = wrap(theta_{k+1} - theta_k)`` (recorded poses) and its rate ``omega_k = dtheta_k / dt_k``.
  A turn is a maximal run of consecutive steps with ``|omega_k| > 0.2 rad/s`` (:data:`TURN_OMEGA_THRESHOLD`)
  and the same sign of ``omega`` whose total heading change ``|sum dtheta_k|`` exceeds 15 deg
  (:data:`TURN_MIN_ANGLE_DEG`). A square driven corner to corner (three 90 deg corners) has 3 turns;
  a straight line, or heading jitter below the threshold, has none.
* **Cumulative turning angle** ``turning_deg = sum_k |dtheta_k|`` in degrees (square: 270 deg).
* **Time near a person** ``time_near_person_s = sum_k dt_k [d_{k+1} < 0.45 m]``: the duration of the
  control steps that end with the robot's surface closer than 0.45 m (:data:`PROXIMITY_RADIUS`) to
  some person's surface.
* **SPL** (success weighted by path length, Anderson et al. 2018): ``l* / max(l, l*)`` on successes
  and 0 otherwise, with ``l`` the driven length and ``l*`` the 8-connected geodesic distance
  (:func:`astarlab.planners.geodesic_distance`) from the start cell to the goal cell on the static map
  inflated by the robot radius.

Summary (``summary.md``, ``summary.json``; :func:`summarize`)
--------------------------------------------------------------
One row per agent. Outcome rates are fractions of all episodes (errors included) with a 95 % Wilson
score interval. Other metrics show ``mean [95 % interval]``, a seeded percentile bootstrap
(:func:`bootstrap_ci`) whose ends are resampled means and so never leave the range of the observed values
(no negative distance, count or length, SPL inside [0, 1], even with three episodes): ``time_to_goal_s``,
``path_length_m``,
``turns`` and ``turning_deg`` over successful episodes (so agents are compared on runs that reached the
goal); the safety metrics, SPL, planning time, replans and step time over all episodes that did not
error. Non-finite values (e.g. no person present) are left out.

Each distinct error message (its first line) is listed under "Errors" in ``summary.md``. A run stopped
by a signal writes what finished, with ``status: partial: k of n episodes`` in the summary's meta.

Plots: ``trajectories.png`` (every agent's driven paths over the map, coloured by outcome) and
``metrics.png`` (bar charts of the main metrics with their intervals).

The paper suite (``--suite paper``; :func:`suite_paper`) writes ``results/paper/TABLES.md`` and the
figures -- Table 1 with the exact any-angle optimum, Table 2 with both trackers (the paper's stop-and-turn
motion and pure pursuit), Table 3 with a person standing on five routes, a dynamic-person table, and the
paper's published numbers (``paper_published.json``) beside ours; its metric definitions (bypass distance,
avoidance time, ...) are documented there and in :func:`detour_window` / :func:`avoidance_window`.

Journal, resume, faults, outputs
--------------------------------
Every finished episode is appended to ``<out>/episodes.jsonl`` (row and trajectory; flushed and fsync'd)
the moment it ends (:mod:`astarlab.evaluation.journal`). ``--resume`` keeps the episodes already there --
the run's agents, scenario, seed, episodes, humans and config must match, else exit 2 naming the first
difference -- and runs only the others; the final files equal an uninterrupted run's (apart from timing).
Episodes run in spawn worker processes (:mod:`astarlab.evaluation.pool`) unless ``--workers 1
--episode-timeout 0``: a worker that dies costs only its episode (retried once on a fresh worker, then an
``error`` row ``WorkerDied: ...``), and an episode longer than ``--episode-timeout`` seconds (default 600)
is ended as an ``error`` row ``Timeout: timeout after N s`` (not the env's ``timeout`` outcome). Each
worker first drives every agent for a few steps (:func:`astarlab.evaluation.runner.warm_up`), so numba
compilation or cache loading is never inside ``planning_time_s``. SIGINT / SIGTERM stop the workers at
once. Output files are produced in a temporary folder beside ``--out`` and renamed into place only when all
are complete (:mod:`astarlab.evaluation.output`); files of an earlier run that this run does not write are
removed and the printed "wrote" list is exactly this run's files.

Exit status
-----------
``0`` every episode ran; ``1`` some episode errored (results still written; each distinct error's first
line on stderr and in ``summary.md``); ``2`` bad input, nothing ran (arguments, map, agent spec -- every
spec is built and acts once before the run --, an unwritable ``--out``, a ``--resume`` mismatch); ``3`` the
results could not be written (the episodes stay in ``episodes.jsonl``); ``130`` SIGINT, ``143`` SIGTERM
(finished episodes written, summary marked partial). The same for every suite (quick, crowd, paper).

Code layout
-----------
This module is the front door and the command line; the harness itself is the package
:mod:`astarlab.evaluation` -- ``metrics`` (the definitions above), ``stats`` (intervals, the summary),
``episodes`` (agent specs, environments, one episode), ``runner`` (validation, warm-up, :func:`run`),
``pool`` (the fault-tolerant worker pool), ``journal`` (``episodes.jsonl``, resume), ``output`` (staged
writes), ``report`` (files, plots), ``suites`` (quick, crowd), ``suite_file`` (suite files; the built-in
suites are ``evaluation/suite_files/*.yaml``), ``paper`` (published numbers,
Tables 1-3) and ``paper_suite`` (:func:`suite_paper`, ``TABLES.md``). Every name is re-exported here.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections.abc import Sequence

# The harness lives in the astarlab.evaluation package; this module is its front door and CLI and
# keeps every name it has always exposed (redundant aliases mark the re-exports).
from astarlab.evaluation.common import DEFAULT_AGENTS as DEFAULT_AGENTS
from astarlab.evaluation.common import EPISODE_COLUMNS as EPISODE_COLUMNS
from astarlab.evaluation.common import OUTCOMES as OUTCOMES
from astarlab.evaluation.common import SCENARIOS as SCENARIOS
from astarlab.evaluation.common import SUITES as SUITES
from astarlab.evaluation.common import TIMING_COLUMNS as TIMING_COLUMNS
from astarlab.evaluation.common import EvaluationError as EvaluationError
from astarlab.evaluation.common import Interrupted as Interrupted
from astarlab.evaluation.common import OutputError as OutputError
from astarlab.evaluation.episodes import DEFAULT_HUMAN_RADIUS as DEFAULT_HUMAN_RADIUS
from astarlab.evaluation.episodes import AgentSpec as AgentSpec
from astarlab.evaluation.episodes import episode_seed as episode_seed
from astarlab.evaluation.episodes import make_env as make_env
from astarlab.evaluation.episodes import parse_agent as parse_agent
from astarlab.evaluation.episodes import run_episode as run_episode
from astarlab.evaluation.episodes import scenario_config as scenario_config
from astarlab.evaluation.metrics import AVOID_FRONT_DEG as AVOID_FRONT_DEG
from astarlab.evaluation.metrics import AVOID_GOAL_HEADING_DEG as AVOID_GOAL_HEADING_DEG
from astarlab.evaluation.metrics import AVOID_TRIGGER_RANGE as AVOID_TRIGGER_RANGE
from astarlab.evaluation.metrics import DETOUR_TOLERANCE as DETOUR_TOLERANCE
from astarlab.evaluation.metrics import PROXIMITY_RADIUS as PROXIMITY_RADIUS
from astarlab.evaluation.metrics import TURN_MIN_ANGLE_DEG as TURN_MIN_ANGLE_DEG
from astarlab.evaluation.metrics import TURN_OMEGA_THRESHOLD as TURN_OMEGA_THRESHOLD
from astarlab.evaluation.metrics import avoidance_metrics as avoidance_metrics
from astarlab.evaluation.metrics import avoidance_window as avoidance_window
from astarlab.evaluation.metrics import count_turns as count_turns
from astarlab.evaluation.metrics import cumulative_turning as cumulative_turning
from astarlab.evaluation.metrics import detour_window as detour_window
from astarlab.evaluation.metrics import max_deviation as max_deviation
from astarlab.evaluation.metrics import optimal_length as optimal_length
from astarlab.evaluation.metrics import path_length as path_length
from astarlab.evaluation.metrics import spl as spl
from astarlab.evaluation.metrics import time_within as time_within
from astarlab.evaluation.metrics import turn_segments as turn_segments
from astarlab.evaluation.metrics import wrap_angle as wrap_angle
from astarlab.evaluation.paper import PAPER_DEFINITIONS as PAPER_DEFINITIONS
from astarlab.evaluation.paper import PAPER_EPISODE_SECONDS as PAPER_EPISODE_SECONDS
from astarlab.evaluation.paper import PUBLISHED_FILE as PUBLISHED_FILE
from astarlab.evaluation.paper import SAFETY_MARGINS as SAFETY_MARGINS
from astarlab.evaluation.paper import TRACKERS as TRACKERS
from astarlab.evaluation.paper import paper_dynamic as paper_dynamic
from astarlab.evaluation.paper import paper_erosion_kernels as paper_erosion_kernels
from astarlab.evaluation.paper import paper_margin_sweep as paper_margin_sweep
from astarlab.evaluation.paper import paper_optimum_ratios as paper_optimum_ratios
from astarlab.evaluation.paper import paper_table1 as paper_table1
from astarlab.evaluation.paper import paper_table2 as paper_table2
from astarlab.evaluation.paper import paper_table3 as paper_table3
from astarlab.evaluation.paper import published as published
from astarlab.evaluation.paper_suite import paper_goals as paper_goals
from astarlab.evaluation.paper_suite import suite_paper
from astarlab.evaluation.report import error_lines
from astarlab.evaluation.report import jsonable as _jsonable  # noqa: F401 -- the tests' old name
from astarlab.evaluation.report import plot_metrics as plot_metrics
from astarlab.evaluation.report import plot_trajectories as plot_trajectories
from astarlab.evaluation.report import write_episodes as write_episodes
from astarlab.evaluation.report import write_results as write_results
from astarlab.evaluation.runner import run
from astarlab.evaluation.runner import scenario_grid as _scenario_grid  # noqa: F401 -- the tests' old name
from astarlab.evaluation.stats import SUMMARY_FORMATS as SUMMARY_FORMATS
from astarlab.evaluation.stats import SUMMARY_HEADERS as SUMMARY_HEADERS
from astarlab.evaluation.stats import bootstrap_ci as bootstrap_ci
from astarlab.evaluation.stats import mean_ci as mean_ci
from astarlab.evaluation.stats import summarize as summarize
from astarlab.evaluation.stats import wilson_ci as wilson_ci
from astarlab.evaluation.suite_file import (
    SuiteFileError,
    load_suite_file,
    paper_arguments,
    run_arguments,
    select_run,
)
from astarlab.evaluation.suites import CROWD as CROWD
from astarlab.evaluation.suites import QUICK
from astarlab.evaluation.suites import suite_crowd as suite_crowd
from astarlab.evaluation.suites import suite_quick as suite_quick
from astarlab.evaluation.table import Table as Table

__all__ = [
    "DEFAULT_AGENTS",
    "EPISODE_COLUMNS",
    "SUITES",
    "TIMING_COLUMNS",
    "AgentSpec",
    "EvaluationError",
    "Table",
    "avoidance_metrics",
    "avoidance_window",
    "count_turns",
    "cumulative_turning",
    "detour_window",
    "episode_seed",
    "main",
    "max_deviation",
    "mean_ci",
    "path_length",
    "run",
    "run_episode",
    "spl",
    "suite_crowd",
    "suite_paper",
    "suite_quick",
    "summarize",
    "time_within",
    "turn_segments",
    "wilson_ci",
]


# ================================================================================================== CLI
class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage block
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return v


def _timeout(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds >= 0, got {text!r}") from None
    if not v >= 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number of seconds >= 0, got {text!r}")
    return v


def _add_output_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument(
        "--video", type=_nonneg_int, default=0, metavar="N",
        help="also write an mp4 of each agent's first N episodes to <out>/videos/ (extra: astarlab[video])",
    )  # fmt: skip


#: Seconds an episode may run before the CLI ends it as an error (``--episode-timeout``).
DEFAULT_EPISODE_TIMEOUT = 600.0
EXIT_CODES = """exit status:
  0    every episode ran (whatever its outcome)
  1    some episode errored (outcome 'error'); the results are written and summary.md and stderr
       list each distinct error's first line
  2    bad input (arguments, map, agent spec, --out not writable, --resume mismatch); nothing ran
  3    the episodes ran but the results could not be written; they are kept in <out>/episodes.jsonl
  130  interrupted by SIGINT (Ctrl-C); 143 by SIGTERM: the finished episodes are written, the
       summary is marked partial, and --resume continues the run"""


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="astarlab-evaluate",
        description="Score AStarLab agents on the same seeded episodes; --suite paper reproduces Tables 1-3.",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--agents",
        nargs="+",
        default=None,
        metavar="AGENT",
        help="registry names, optionally name:key=value,... (default: " + " ".join(DEFAULT_AGENTS) + ")",
    )
    p.add_argument("--scenario", default=None, help="lab | random | crossing | ros:<map.yaml> (default lab)")
    p.add_argument("--episodes", type=_positive_int, default=None, help="episodes per agent (default 20)")
    p.add_argument(
        "--seed", type=int, default=None, help="run seed; episode i uses episode_seed(seed, i) (default 0)"
    )
    p.add_argument("--humans", type=_nonneg_int, default=None, help="number of people (default 5)")
    p.add_argument(
        "--workers", type=_positive_int, default=None,
        help="process pool size (default 1; results do not depend on it)",
    )  # fmt: skip
    p.add_argument(
        "--backend", choices=("local", "ray"), default=None,
        help="local: this machine's process pool (default; with --suite-file: the file's backend); "
             "ray: episodes on Ray actors (astarlab[ray])",
    )  # fmt: skip
    p.add_argument(
        "--ray-address", default=None, metavar="ADDRESS",
        help="with --backend ray: a running cluster's address (host:port or 'auto'; default: a local Ray)",
    )  # fmt: skip
    p.add_argument("--out", default=None, help="output folder (default results/<suite or scenario>)")
    p.add_argument("--suite", choices=SUITES, default=None, help="quick | paper | crowd | crowdnav")
    p.add_argument(
        "--suite-file", default=None, metavar="FILE.yaml",
        help="run the suite file's runs (agents, scenarios, people, episodes, seeds, config, out)",
    )  # fmt: skip
    p.add_argument("--run", default=None, metavar="NAME", help="--suite-file: only the run NAME")
    p.add_argument(
        "--validate", action="store_true", help="--suite-file: only check the file (every error, its line)"
    )  # fmt: skip
    p.add_argument(
        "--resume", action="store_true",
        help="keep the episodes already in <out>/episodes.jsonl (same arguments required) and run the rest",
    )  # fmt: skip
    p.add_argument(
        "--episode-timeout", type=_timeout, default=None, metavar="SECONDS",
        help=f"end an episode running longer as an error (default {DEFAULT_EPISODE_TIMEOUT:g}; 0: no limit)",
    )  # fmt: skip
    p.add_argument(
        "--paper-quick", action="store_true", help="reduced paper suite (fewer pairs/variants; tests)"
    )
    p.add_argument(
        "--person-ignores-robot", action="store_true",
        help="paper suite: the Table 3 person does not react to the robot (default: social force, reacts)",
    )  # fmt: skip
    _add_output_flags(p)
    return p  # fmt: skip


def _main_paper(args, params: dict | None = None) -> list[dict]:
    fixed = [f"--{k}" for k in ("agents", "scenario", "episodes", "humans") if getattr(args, k) is not None]
    if args.video:
        fixed.append("--video")
    if fixed:
        raise EvaluationError(f"--suite paper fixes its agents, scenarios and runs; drop {' '.join(fixed)}")
    t0 = time.perf_counter()
    paper = paper_arguments(params, seed=args.seed, quick=args.paper_quick,
                            person_ignores_robot=args.person_ignores_robot)  # the suite file's parameters
    res = suite_paper(
        workers=args.workers, out=args.out, progress=not args.no_progress,
        episode_timeout=args.episode_timeout or None, resume=args.resume, backend=args.backend,
        ray_address=args.ray_address, **paper,
    )  # fmt: skip
    print(res["markdown"])
    print(f"\nwrote {res['out']}/TABLES.md and figures in {time.perf_counter() - t0:.0f} s")
    return res["episodes"]


def _main_run(args) -> Table:
    from astarlab.evaluation.suites import MULTI_RUN_SUITES, run_suite

    if args.suite in MULTI_RUN_SUITES:  # crowd, crowdnav: several runs, each into <out>/<run>/
        if args.scenario is not None:
            names = ", ".join(r["name"] for r in MULTI_RUN_SUITES[args.suite])
            raise EvaluationError(f"--suite {args.suite} fixes its scenarios (runs {names}); drop --scenario")
        return run_suite(args.suite, seed=args.seed, workers=args.workers, out=args.out, agents=args.agents,
                         episodes=args.episodes, humans=args.humans, progress=not args.no_progress,
                         plots=not args.no_plots, episode_timeout=args.episode_timeout or None,
                         resume=args.resume, video=args.video, backend=args.backend,
                         ray_address=args.ray_address)  # fmt: skip
    base = QUICK if args.suite == "quick" else {}
    agents = args.agents or list(base.get("agents", DEFAULT_AGENTS))
    scenario = args.scenario or base.get("scenario", "lab")
    episodes = args.episodes or base.get("episodes", 20)
    humans = args.humans if args.humans is not None else base.get("humans", 5)
    return run(agents=agents, scenario=scenario, episodes=episodes, seed=args.seed, humans=humans,
               workers=args.workers, out=args.out, config=base.get("config"), suite=args.suite,
               progress=not args.no_progress, plots=not args.no_plots,
               skip_unavailable=bool(args.suite) and not args.agents,
               episode_timeout=args.episode_timeout or None, resume=args.resume,
               video=args.video, backend=args.backend, ray_address=args.ray_address)  # fmt: skip


def _main_suite_file(args, prog: str) -> int:
    """``--suite-file``: check the file (every error with its line on stderr, exit 2; ``--validate`` stops
    there with "ok"), then run its runs (or its paper protocol) one after the other."""
    given = ("agents", "scenario", "episodes", "humans", "suite")
    fixed = [f"--{k}" for k in given if getattr(args, k) is not None]
    if fixed or args.suite_file is None:
        raise EvaluationError(f"drop {' '.join(fixed)}: the suite file fixes them" if fixed
                              else "--validate and --run need --suite-file FILE.yaml")  # fmt: skip
    try:
        spec = load_suite_file(args.suite_file)
        runs = select_run(spec, args.run) if spec.protocol is None else []
    except SuiteFileError as exc:
        print("\n".join(exc.errors), file=sys.stderr)
        print(f"{prog}: {len(exc.errors)} error(s) in {args.suite_file}", file=sys.stderr)
        return 2
    if args.validate:
        what = f"protocol {spec.protocol}" if spec.protocol else f"{len(runs)} run(s): " + ", ".join(
            r.name for r in runs
        )
        print(f"ok: {args.suite_file}: {what}")
        return 0
    if spec.protocol == "paper":
        return _report_errors(prog, _main_paper(_with_defaults(args), spec.protocol_params))
    rows = []
    for r in runs:
        t0 = time.perf_counter()
        kw = run_arguments(spec, r, out=args.out, workers=args.workers, seed=args.seed,
                           episode_timeout=args.episode_timeout, ray_address=args.ray_address,
                           backend=args.backend)  # fmt: skip
        table = run(**kw, progress=not args.no_progress, plots=not args.no_plots, resume=args.resume)
        print(f"## {r.name}\n")
        _print_run(table, t0)
        rows += table.episodes
    return _report_errors(prog, rows)


def _with_defaults(args):
    """``args`` with the defaults of ``--seed`` (0), ``--workers`` (1), ``--episode-timeout`` (600 s),
    which stay None until here so that a suite file's values apply unless the option is given."""
    args.seed = 0 if args.seed is None else args.seed
    args.workers = args.workers or 1
    args.episode_timeout = DEFAULT_EPISODE_TIMEOUT if args.episode_timeout is None else args.episode_timeout
    args.backend = args.backend or "local"
    return args


def _print_run(table: Table, t0: float) -> None:
    print(table.to_markdown())
    print(f"\nwrote {table.out}/ ({', '.join(table.written)}) in {time.perf_counter() - t0:.0f} s")


def _report_errors(prog: str, rows) -> int:
    """List each distinct error on stderr; the exit status (1 if any episode errored, else 0)."""
    lines = error_lines(rows)
    if not lines:
        return 0
    n = sum(r["outcome"] == "error" for r in rows)
    print(f"{prog}: {n} episode(s) errored:", file=sys.stderr)
    for line in lines:
        print(f"  {line}", file=sys.stderr)
    return 1


def _on_sigterm(signum, frame):
    raise Interrupted(143, "SIGTERM")


def _interrupted(prog: str, exc: BaseException) -> int:
    code, name = (exc.code, exc.name) if isinstance(exc, Interrupted) else (130, "SIGINT")
    table = getattr(exc, "table", None)
    if table is not None and table.out is not None:
        n = len(table.episodes)
        print(f"{prog}: interrupted by {name}: {n} finished episode(s) written to {table.out}/ "
              "(summary marked partial); --resume continues the run", file=sys.stderr)  # fmt: skip
    else:
        print(f"{prog}: interrupted by {name}", file=sys.stderr)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status (see :data:`EXIT_CODES`)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = parser.prog
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave SIGTERM alone
        previous = None
    try:
        if args.suite_file is not None or args.validate or args.run is not None:
            return _main_suite_file(args, prog)
        args = _with_defaults(args)
        if args.suite == "paper" or args.paper_quick:
            return _report_errors(prog, _main_paper(args))
        t0 = time.perf_counter()
        table = _main_run(args)
        _print_run(table, t0)
        return _report_errors(prog, table.episodes)
    except EvaluationError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except OutputError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 3
    except (KeyboardInterrupt, Interrupted) as exc:
        return _interrupted(prog, exc)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    # Run through the package module so worker processes and tests see one `astarlab.evaluate`.
    from astarlab.evaluate import main as _main

    status = _main()
    if status in (130, 143):  # interrupted: the files are written; skip the slow interpreter teardown
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)
