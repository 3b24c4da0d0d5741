"""Suite files for the harness: :func:`load_suite_file` (the format of :mod:`astarlab.envs.suite_file` plus
the agents checked against the registry), the shipped ``quick``, ``crowd`` and ``paper`` files
(:data:`SHIPPED`, :func:`shipped_file`) and :func:`run_arguments`, a run's :func:`~astarlab.evaluation.
runner.run` keyword arguments.

``astarlab-evaluate --suite-file my_suite.yaml [--run NAME] [--validate]`` runs (or only checks) a file;
``--suite quick`` is ``--suite-file`` of the shipped ``suite_files/quick.yaml``.
"""

from __future__ import annotations

from pathlib import Path

from astarlab.agents.registry import AGENT_NAMES, agent_params
from astarlab.envs.suite_file import RunSpec, SuiteFileError, SuiteSpec, read_suite_file, select_run

from .common import EvaluationError
from .episodes import AgentSpec, parse_agent

__all__ = ["SHIPPED", "SuiteFileError", "agent_spec", "check_agent", "load_suite_file", "run_arguments",
           "select_run", "shipped_file", "validate_suite_file"]  # fmt: skip

#: The folder of the built-in suites' files (package data).
SHIPPED = Path(__file__).resolve().parent / "suite_files"


def shipped_file(name: str) -> Path:
    """The shipped suite file of the built-in suite ``name`` (``quick``, ``crowd``, ``paper``)."""
    return SHIPPED / f"{name}.yaml"


def agent_spec(entry) -> AgentSpec:
    """The :class:`AgentSpec` of a suite file's agent entry (a spec string or ``{name, label, params}``)."""
    if isinstance(entry, dict):
        params = dict(entry.get("params") or {})
        name = entry["name"]
        if "label" in entry:
            return parse_agent((entry["label"], name, params))
        return parse_agent((name, params))
    return parse_agent(entry)


def check_agent(entry) -> list[tuple[tuple, str]]:
    """The errors of one agent entry: its spec syntax, its name (the registry) and its parameter names."""
    try:
        spec = agent_spec(entry)
    except EvaluationError as exc:
        return [((), str(exc))]
    where = ("name",) if isinstance(entry, dict) else ()
    if spec.name not in AGENT_NAMES:
        return [(where, f"names an unknown agent {spec.name!r}; valid: {', '.join(AGENT_NAMES)}")]
    try:
        valid = agent_params(spec.name)
    except (ImportError, ValueError):  # an RL agent without its extra: checked when it is built
        return []
    errors = []
    for key, _ in spec.params:
        if key not in valid:
            at = ("params", key) if isinstance(entry, dict) else ()
            errors.append((at, f"has an unknown parameter {key!r} for agent {spec.name!r}; valid: "
                               f"{', '.join(valid)}"))  # fmt: skip
    return errors


def load_suite_file(path) -> SuiteSpec:
    """Read and validate a suite file (every error, with its line: :class:`SuiteFileError`)."""
    return read_suite_file(path, check_agent=check_agent)


def validate_suite_file(path) -> list[str]:
    """Every error of the suite file ``path`` as ``<file>:<line>: <key path> <message>`` ([] if none)."""
    try:
        load_suite_file(path)
    except SuiteFileError as exc:
        return exc.errors
    return []


def _run_out(spec: SuiteSpec, run: RunSpec, out, several: bool) -> Path:
    if out is not None:
        return Path(out) / run.name if several else Path(out)
    if run.out is not None:
        return run.out
    base = spec.out if spec.out is not None else Path("results") / spec.name
    return base / run.name if several else base


def run_arguments(spec: SuiteSpec, run: RunSpec, *, out=None, workers: int | None = None,
                  seed: int | None = None, episode_timeout: float | None = None, backend: str | None = None,
                  ray_address: str | None = None) -> dict:  # fmt: skip
    """``run()``'s keyword arguments for ``run`` of ``spec``; ``out`` (the CLI's ``--out``; with several
    runs each gets ``<out>/<run name>``), ``workers``, ``seed``, ``episode_timeout``, ``backend`` and
    ``ray_address`` override the file's when not None (``episode_timeout`` 0: no limit). The file's
    ``ray_address`` applies only where the run's backend (after ``backend``) is ``ray``."""
    timeout = run.episode_timeout if episode_timeout is None else episode_timeout
    backend = backend if backend is not None else run.backend or "local"
    if ray_address is None and backend == "ray":
        ray_address = run.ray_address
    return dict(
        agents=[agent_spec(a) for a in run.agents], scenario=run.scenario, episodes=run.episodes,
        seed=run.seed if seed is None else seed, humans=run.humans, config=run.config,
        workers=workers or run.workers or 1, out=_run_out(spec, run, out, len(spec.runs) > 1),
        suite=spec.name, skip_unavailable=run.skip_unavailable, episode_timeout=timeout or None,
        backend=backend, ray_address=ray_address,
    )  # fmt: skip


def builtin_suite(name: str) -> dict:
    """The built-in suite ``name``'s run as the dict :mod:`~astarlab.evaluation.suites` keeps (``agents``,
    ``scenario``, ``episodes``, ``humans`` and, when set, ``config``), read from its shipped file."""
    spec = read_suite_file(shipped_file(name), deep=False)
    (run,) = spec.runs
    out = dict(agents=tuple(run.agents), scenario=run.scenario, episodes=run.episodes, humans=run.humans)
    if run.config:
        out["config"] = dict(run.config)
    return out


def paper_arguments(params: dict | None = None, *, seed: int | None = None, quick: bool = False,
                    person_ignores_robot: bool = False) -> dict:  # fmt: skip
    """``suite_paper()``'s ``seed``, ``quick``, ``margins`` and ``person_reacts`` from a ``protocol: paper``
    file's parameters (default: the shipped ``paper.yaml``); the CLI's ``--seed`` (unless None),
    ``--paper-quick`` and ``--person-ignores-robot`` override them."""
    if params is None:
        params = read_suite_file(shipped_file("paper"), deep=False).protocol_params
    out = dict(seed=params.get("seed", 0) if seed is None else seed,
               quick=quick or params.get("quick", False),
               person_reacts=params.get("person_reacts", True) and not person_ignores_robot)  # fmt: skip
    if "margins" in params:
        out["margins"] = tuple(params["margins"])
    return out
