"""The quick, crowd and crowdnav suites, read from their shipped suite files
(``suite_files/<name>.yaml``, :mod:`~astarlab.evaluation.suite_file`).

* ``quick`` -- the default agents on 20 lab episodes with 5 people (one run; :data:`QUICK` holds its
  ``run()`` arguments);
* ``crowd`` -- the default agents and ORCA on 100 lab episodes with 10 people (reacting to the robot,
  the env's default) and on 100 of CrowdNav's circle-crossing episodes (:data:`CROWD`: its runs);
* ``crowdnav`` -- CrowdNav's test protocol (Chen et al., ICRA 2019): 500 circle-crossing episodes with
  CrowdNav's robot (radius 0.3 m, goal reached within its radius) at CrowdNav's 1 m/s and at the
  paper's 0.5 m/s (:data:`CROWDNAV`: its runs); each run's ``summary.md`` has a ``## CrowdNav``
  section (success, collision, timeout, navigation time, discomfort frequency).

A suite of several runs (:func:`run_suite`) writes each run into ``<out>/<run name>/`` and a
``summary.md`` of all of them into ``<out>``; it returns one :class:`Table` with a ``run`` column
(``.runs`` maps each run's name to its own table).
"""

from __future__ import annotations

from pathlib import Path

from astarlab.envs.suite_file import SuiteFileError, read_suite_file

from .common import EvaluationError
from .report import CROWDNAV_SCENARIOS, crowdnav_summary, social_summary
from .runner import run
from .stats import SUMMARY_FORMATS, SUMMARY_HEADERS
from .suite_file import agent_spec, shipped_file
from .table import Table

__all__ = ["CROWD", "CROWDNAV", "MULTI_RUN_SUITES", "QUICK", "builtin_runs", "run_suite", "suite_crowd",
           "suite_crowdnav", "suite_quick"]  # fmt: skip


_UNREADABLE: dict[str, list[str]] = {}


def builtin_runs(name: str) -> tuple[dict, ...]:
    """The runs of the shipped suite ``name`` as ``run()`` argument dicts (``name``, ``agents``,
    ``scenario``, ``episodes``, ``humans``, ``seed``, ``skip_unavailable`` and, when set, ``config``);
    ``()`` when the file does not validate (:func:`run_suite` then raises with its errors)."""
    try:
        spec = read_suite_file(shipped_file(name), deep=False)
    except SuiteFileError as exc:  # kept so that importing the harness works; running the suite says why
        _UNREADABLE[name] = exc.errors
        return ()
    out = []
    for r in spec.runs:
        d = dict(name=r.name, agents=tuple(r.agents), scenario=r.scenario, episodes=r.episodes,
                 humans=r.humans, seed=r.seed, skip_unavailable=r.skip_unavailable)  # fmt: skip
        if r.config:
            d["config"] = dict(r.config)
        out.append(d)
    return tuple(out)


def _single(name: str) -> dict:
    (r,) = builtin_runs(name)
    return {k: r[k] for k in ("agents", "scenario", "episodes", "humans", "config") if k in r}


QUICK = _single("quick")
CROWD = builtin_runs("crowd")
CROWDNAV = builtin_runs("crowdnav")
#: the suites of several runs, and their runs
MULTI_RUN_SUITES = {"crowd": CROWD, "crowdnav": CROWDNAV}


def suite_quick(seed: int = 0, workers: int = 2, out=None, **kw) -> Table:
    """5 agents x 20 lab episodes with 5 people (the ``make demo`` job)."""
    params = {**QUICK, "skip_unavailable": "agents" not in kw, **kw}
    return run(seed=seed, workers=workers, out=out, suite="quick", **params)


def run_suite(name: str, seed: int | None = None, workers: int = 1, out=None, *, agents=None,
              episodes: int | None = None, humans: int | None = None, **kw) -> Table:  # fmt: skip
    """Run every run of the several-run suite ``name`` (:data:`MULTI_RUN_SUITES`), one after the other.

    ``agents``, ``episodes`` and ``humans`` (unless None) replace every run's; ``seed`` (unless None)
    too. Run ``r`` writes into ``<out>/<r>`` (``out`` None: ``results/<name>``); ``kw`` goes to
    :func:`~astarlab.evaluation.runner.run` (``progress``, ``plots``, ``episode_timeout``, ...). Returns
    a :class:`Table` of every run's summary rows with a ``run`` column; ``.runs`` maps run names to
    their tables, ``.episodes`` holds every episode, ``.written`` the run folders; ``<out>/summary.md``
    gathers the runs' tables (summary, social metrics, CrowdNav's terms)."""
    if name not in MULTI_RUN_SUITES:
        raise EvaluationError(f"unknown several-run suite {name!r}; valid: {', '.join(MULTI_RUN_SUITES)}")
    if name in _UNREADABLE:
        raise EvaluationError(f"the shipped suite file {shipped_file(name)} does not validate: "
                              + "; ".join(_UNREADABLE[name]))  # fmt: skip
    base = None if out is False else Path("results") / name if out is None else Path(out)
    tables: dict[str, Table] = {}
    for r in MULTI_RUN_SUITES[name]:
        args = dict(agents=[agent_spec(a) for a in r["agents"]] if agents is None else agents,
                    scenario=r["scenario"], episodes=episodes or r["episodes"],
                    humans=r["humans"] if humans is None else humans, config=r.get("config"),
                    seed=r["seed"] if seed is None else seed,
                    skip_unavailable=r["skip_unavailable"] and agents is None)  # fmt: skip
        where = False if base is None else base / r["name"]
        tables[r["name"]] = run(workers=workers, out=where, suite=name, **args, **kw)
    return _suite_table(name, tables, base)


def _suite_table(name: str, tables: dict, base: Path | None) -> Table:
    rows, episodes = [], []
    for run_name, t in tables.items():
        rows += [{"run": run_name, **r} for r in t.rows]
        episodes += t.episodes
    table = Table(rows, ["run", *SUMMARY_HEADERS], {"run": "run", **SUMMARY_HEADERS}, formats=SUMMARY_FORMATS,
                  title=f"{name} suite: per-run, per-agent summary (mean [95 % CI])", episodes=episodes,
                  out=base)  # fmt: skip
    table.runs = tables
    table.written = [f"{n}/" for n in tables]
    if base is not None and all(t.out is not None for t in tables.values()):
        base.mkdir(parents=True, exist_ok=True)
        (base / "summary.md").write_text(_suite_markdown(name, tables))
        table.written.append("summary.md")
    return table


def _suite_markdown(name: str, tables: dict) -> str:
    parts = [f"# The {name} suite\n"]
    for run_name, t in tables.items():
        agents = [r["agent"] for r in t.rows]
        scenario = t.episodes[0]["scenario"] if t.episodes else ""
        parts.append(f"\n## {run_name} ({scenario}, {len(t.episodes)} episodes; files in `{run_name}/`)\n\n"
                     + t.to_markdown() + "\n\n### Social metrics\n\n"
                     + social_summary(t.episodes, agents).to_markdown() + "\n")  # fmt: skip
        if scenario in CROWDNAV_SCENARIOS:
            cn = crowdnav_summary(t.episodes, agents)
            parts.append(f"\n### CrowdNav\n\n{cn.title}.\n\n{cn.to_markdown()}\n")
    return "".join(parts)


def suite_crowd(seed: int | None = None, workers: int = 2, out=None, **kw) -> Table:
    """The default agents and ORCA on 100 lab episodes with 10 people and 100 circle-crossing episodes."""
    return run_suite("crowd", seed=seed, workers=workers, out=out, **kw)


def suite_crowdnav(seed: int | None = None, workers: int = 2, out=None, **kw) -> Table:
    """CrowdNav's protocol: 500 circle-crossing episodes, the robot at 1 m/s and at 0.5 m/s."""
    return run_suite("crowdnav", seed=seed, workers=workers, out=out, **kw)
