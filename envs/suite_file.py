"""Suite files: runs of the env (scenario, people, config, episodes, seeds, agents) written as YAML.

This module reads and validates the file format (``version: 1``) and lives in ``envs`` because what it
describes is env scenarios and config: ``agents/train.py`` (which may not import ``evaluation``) reads
its training scenario from it, and :mod:`astarlab.evaluation.suite_file` adds the agent checks (the
registry) on top through ``check_agent``. Importing it is cheap; checking config values loads the
env's validation (numba) on use.

The format::

    version: 1                     # required
    name: my_suite                 # default: the file name's stem; the default output results/<name>
    description: free text
    out: results/my_suite          # relative paths are relative to this file's folder
    # any run key here is the default of every run
    agents:                        # the --agents spec language, or mappings
      - improved_astar:tracker=stop_and_turn
      - {name: apf, label: APF, params: {k_rep: 0.5}}
    scenario: lab                  # lab | random | crossing | ros:<map.yaml>; or a list (one run each)
    people: 5                      # or {count: 5, humans_react_to_robot: false, human_behaviour: static}
    episodes: 20
    seeds: 0                       # or a list: one run per seed
    config: {max_episode_seconds: 30}   # any env config key but scenario / num_humans
    workers: 2
    episode_timeout: 600           # seconds, 0 = no limit
    backend: local                 # local (the process pool) | ray (Ray actors; evaluate.py --backend)
    ray_address: 10.0.0.5:6379     # with backend: ray, a running cluster (default: a local Ray instance)
    skip_unavailable: false        # drop an agent that cannot be built for lack of a module or file
    runs:                          # optional; without it the file is one run
      - name: calm
      - name: busy
        people: 10

A run that lists several scenarios or seeds becomes one :class:`RunSpec` per (scenario, seed), named
``<run>/<scenario>`` and ``<run>/seed<S>``. ``protocol: paper`` (with ``paper: {margins, person_reacts,
quick}``) names the paper's fixed protocol instead of runs. :func:`read_suite_file` raises
:class:`SuiteFileError` listing *every* error as ``<file>:<line>: <key path> <message>``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import yaml

__all__ = ["SUITE_FILE_VERSION", "RunSpec", "SuiteFileError", "SuiteSpec", "read_suite_file", "select_run"]

SUITE_FILE_VERSION = 1
#: Keys of a run (also allowed at the top level, as every run's default).
RUN_KEYS = ("name", "agents", "scenario", "people", "episodes", "seeds", "config", "workers",
            "episode_timeout", "backend", "ray_address", "skip_unavailable", "out")  # fmt: skip
TOP_KEYS = ("version", "description", "runs", "protocol", "paper", *RUN_KEYS)
PROTOCOLS = ("paper",)
PAPER_KEYS = ("margins", "person_reacts", "quick")
AGENT_KEYS = ("name", "label", "params")
BASE_SCENARIOS = ("lab", "random", "crossing", "circle_crossing", "square_crossing")
#: Where a run's episodes run (the harness's ``backend``; the same names as evaluation.ray_backend's).
BACKENDS = ("local", "ray")
#: config keys that only the run's own keys set
_RESERVED_CONFIG = {"scenario": "scenario", "num_humans": "people"}


class SuiteFileError(ValueError):
    """A suite file with errors; ``errors`` holds every ``<file>:<line>: <message>`` line."""

    def __init__(self, errors: list[str]):
        super().__init__("\n".join(errors))
        self.errors = list(errors)


@dataclass(frozen=True)
class RunSpec:
    """One run of a suite file: the harness's ``run()`` arguments (``agents`` as written: strings or
    ``{name, label, params}`` mappings) and the line where it starts. ``out`` is the run's own folder
    when it names one (resolved against the file's folder), else None."""

    name: str
    agents: tuple
    scenario: str
    humans: int | None
    config: dict | None
    episodes: int
    seed: int
    workers: int | None = None
    episode_timeout: float | None = None
    backend: str | None = None
    ray_address: str | None = None
    skip_unavailable: bool = False
    out: Path | None = None
    line: int = 1


@dataclass
class SuiteSpec:
    """A read suite file: its ``name``, ``runs`` (:class:`RunSpec`), base output folder ``out`` (None: not
    given), ``protocol`` (``"paper"`` or None) with ``protocol_params``."""

    path: Path
    name: str
    description: str = ""
    runs: list = field(default_factory=list)
    out: Path | None = None
    protocol: str | None = None
    protocol_params: dict = field(default_factory=dict)


# ============================================================================================ lines
def _node_lines(node, path: tuple, lines: dict) -> None:
    """Record the 1-based line of every key and item below ``node`` under its key path."""
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
            lines[path + (key,)] = key_node.start_mark.line + 1
            _node_lines(value_node, path + (key,), lines)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines[path + (i,)] = item.start_mark.line + 1
            _node_lines(item, path + (i,), lines)


def _path_text(path: tuple) -> str:
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


class _Errors:
    """Collects ``<file>:<line>: <path> <message>`` lines; the line of a path is its deepest known one."""

    def __init__(self, file: str, lines: dict):
        self.file, self.lines, self.items = file, lines, []
        self.require = ("agents", "episodes")  # the keys every run needs

    def line(self, path: tuple) -> int:
        while path and path not in self.lines:
            path = path[:-1]
        return self.lines.get(path, 1)

    def add(self, path: tuple, message: str, at: tuple | None = None) -> None:
        where = _path_text(path)
        item = (self.line(path if at is None else at), f"{where} {message}" if where else message)
        if item not in self.items:  # a top-level default's error, seen by every run, once
            self.items.append(item)

    def lines_out(self) -> list[str]:
        return [f"{self.file}:{ln}: {msg}" for ln, msg in sorted(self.items, key=lambda e: e[0])]


# ========================================================================================= checks
def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _check_keys(err: _Errors, data: dict, path: tuple, allowed) -> None:
    for key in data:
        if key not in allowed:
            hint = " (one key 'seeds', an integer or a list)" if key == "seed" else ""
            err.add(path + (key,), f"is not a known key{hint}; valid: {', '.join(allowed)}")


def _check_scalars(err: _Errors, run: dict, at: Callable) -> None:
    checks = {
        "name": (lambda v: isinstance(v, str) and v.strip() != "", "a non-empty string"),
        "episodes": (lambda v: _is_int(v) and v > 0, "a positive integer"),
        "workers": (lambda v: _is_int(v) and v > 0, "a positive integer"),
        "episode_timeout": (
            lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v < math.inf,
            "a number of seconds >= 0 (0: no limit)",
        ),  # fmt: skip
        "backend": (lambda v: v in BACKENDS, f"one of {', '.join(BACKENDS)}"),
        "ray_address": (
            lambda v: isinstance(v, str) and v.strip() != "",
            "a Ray cluster address such as '10.0.0.5:6379' (a string)",
        ),  # fmt: skip
        "skip_unavailable": (lambda v: isinstance(v, bool), "true or false"),
        "out": (lambda v: isinstance(v, str) and v.strip() != "", "a folder path (a string)"),
    }
    for key, (ok, expected) in checks.items():
        if key in run and not ok(run[key]):
            err.add(at(key), f"must be {expected}, got {run[key]!r}")


def _as_list(value) -> list:
    return list(value) if isinstance(value, list) else [value]


def _check_seeds(err: _Errors, value, path: tuple) -> list[int]:
    seeds = _as_list(value)
    if not seeds:
        err.add(path, "must be an integer or a non-empty list of integers, got []")
    for i, s in enumerate(seeds):
        if not _is_int(s):
            at = path + (i,) if isinstance(value, list) else path
            err.add(at, f"must be an integer{'' if isinstance(value, list) else ' or a list of integers'}, "
                        f"got {s!r}")  # fmt: skip
    return [s for s in seeds if _is_int(s)]


def _resolve_scenario(err: _Errors, value, path: tuple, folder: Path) -> str | None:
    if not isinstance(value, str) or not value.strip():
        err.add(path, f"must be one of {', '.join(BASE_SCENARIOS)} or ros:<map.yaml>, got {value!r}")
        return None
    value = value.strip()
    if value.startswith("ros:"):
        where = value[4:].strip()
        if not where:
            err.add(path, "'ros:' names no map file (use ros:<path to map.yaml>)")
            return None
        p = Path(where).expanduser()
        p = p if p.is_absolute() else folder / p
        if not p.is_file():
            err.add(path, f"map file {str(p)!r} does not exist")
            return None
        return f"ros:{p}"
    if value not in BASE_SCENARIOS:
        err.add(path, f"must be one of {', '.join(BASE_SCENARIOS)} or ros:<map.yaml>, got {value!r}")
        return None
    return value


def _scenarios(err: _Errors, value, path: tuple, folder: Path) -> list[str]:
    if isinstance(value, list) and not value:
        err.add(path, "must name a scenario or a non-empty list of them, got []")
    out = []
    for i, item in enumerate(_as_list(value)):
        s = _resolve_scenario(err, item, path + (i,) if isinstance(value, list) else path, folder)
        if s is not None:
            out.append(s)
    return out


def _people(err: _Errors, value, path: tuple) -> tuple[int | None, dict]:
    """``(count, config overrides)`` of a run's ``people``."""
    if _is_int(value):
        if value < 0:
            err.add(path, f"must be a non-negative integer (the number of people), got {value!r}")
        return value, {}
    if not isinstance(value, dict):
        err.add(path, f"must be a count or a mapping {{count: N, <people config keys>}}, got {value!r}")
        return None, {}
    count = value.get("count")
    if "count" not in value:
        err.add(path, "needs 'count' (the number of people)")
    elif not _is_int(count) or count < 0:
        err.add(path + ("count",), f"must be a non-negative integer, got {count!r}")
        count = None
    extra = {k: v for k, v in value.items() if k != "count"}
    for key in extra:
        if key == "num_humans" or not (str(key).startswith("human") or key == "social_force"):
            err.add(path + (key,), "is not a people config key (human_* / humans_* / social_force)")
    return count, extra


def _check_config_values(err: _Errors, config: dict, path: tuple, keys_at: dict) -> None:
    """Unknown keys and bad values of an env ``config``, each at its own key (``keys_at[key]`` its path)."""
    from .config import default_config, validate_config

    base = default_config()
    good = {}
    for key, value in config.items():
        at = keys_at.get(key, path + (key,))
        if key in _RESERVED_CONFIG:
            err.add(at, f"is set by the run key '{_RESERVED_CONFIG[key]}', not by config")
        elif key not in base:
            err.add(at, "is not an env config key (see astarlab.envs.default_config())")
        else:
            value = tuple(value) if isinstance(value, list) else value
            try:
                validate_config({**base, key: value})
                good[key] = value
            except (ValueError, TypeError) as exc:
                err.add(at, f"is bad: {str(exc).splitlines()[0]}")
    if len(good) == len(config) and good:
        try:
            validate_config({**base, **good})
        except (ValueError, TypeError) as exc:
            err.add(path, f"is bad: {str(exc).splitlines()[0]}")


def _check_agents(err: _Errors, value, path: tuple, check_agent: Callable | None) -> tuple:
    if not isinstance(value, list) or not value:
        err.add(path, f"must be a non-empty list of agent specs, got {value!r}")
        return ()
    for i, entry in enumerate(value):
        at = path + (i,)
        if isinstance(entry, dict):
            _check_keys(err, entry, at, AGENT_KEYS)
            if not isinstance(entry.get("name"), str) or not entry.get("name"):
                err.add(at + ("name",), f"must be an agent name, got {entry.get('name')!r}", at=at)
                continue
            if "label" in entry and not isinstance(entry["label"], str):
                err.add(at + ("label",), f"must be a string, got {entry['label']!r}")
            if not isinstance(entry.get("params", {}), dict):
                err.add(at + ("params",), f"must be a mapping of parameters, got {entry['params']!r}")
                continue
        elif not isinstance(entry, str) or not entry.strip():
            err.add(at, f"must be an agent spec string or {{name, label, params}}, got {entry!r}")
            continue
        for sub, message in check_agent(entry) if check_agent is not None else []:
            err.add(at + tuple(sub), message)
    return tuple(value)


# ============================================================================================ runs
def _run_specs(err: _Errors, run: dict, path: tuple, folder: Path, deep: bool, check_agent) -> list[RunSpec]:
    """The :class:`RunSpec` of one run mapping (merged with the file's defaults; ``run["_own"]`` the keys
    the run itself sets, whose errors are reported at ``path``, the others at the top level)."""
    own = run.pop("_own", set(run))
    top_config = run.pop("_top_config", {})

    def at(key, *rest):
        return (path if key in own else ()) + (key, *rest)

    _check_scalars(err, run, at)
    opted_out = "backend" in own and "ray_address" not in own  # a run of a ray file on the local pool
    if "ray_address" in run and run.get("backend", "local") != "ray" and not opted_out:
        err.add(at("ray_address"), f"needs 'backend: ray', got backend {run.get('backend', 'local')!r}")
    for key in err.require:
        if key not in run:
            err.add(path, f"needs '{key}' (in the run or at the top level)")
    agents = _check_agents(err, run["agents"], at("agents"), check_agent) if "agents" in run else ()
    scenarios = _scenarios(err, run.get("scenario", "lab"), at("scenario"), folder)
    seeds = _check_seeds(err, run.get("seeds", 0), at("seeds"))
    humans, overrides = _people(err, run["people"], at("people")) if "people" in run else (5, {})
    config = run.get("config", {})
    if not isinstance(config, dict):
        err.add(at("config"), f"must be a mapping of env config keys, got {config!r}")
        config = {}
    keys_at = {k: ("config", k) for k in top_config}
    if "config" in own:
        keys_at.update({k: path + ("config", k) for k in config})
        config = {**top_config, **config}  # a run's config keys update the top-level ones
    for key in sorted(set(config) & set(overrides)):
        err.add(at("people", key), f"is also set in config.{key}")
    merged = {**config, **overrides}
    keys_at.update({k: at("people", k) for k in overrides})
    if deep and merged:
        _check_config_values(err, merged, path, keys_at)
    name = run.get("name") if isinstance(run.get("name"), str) else "run"
    out = run.get("out")
    base = dict(agents=agents, humans=humans, config={k: tuple(v) if isinstance(v, list) else v
                                                        for k, v in merged.items()} or None,
                episodes=run.get("episodes"), workers=run.get("workers"),
                episode_timeout=run.get("episode_timeout"), backend=run.get("backend"),
                ray_address=run.get("ray_address"),
                skip_unavailable=bool(run.get("skip_unavailable", False)), line=err.line(path))  # fmt: skip
    specs = []
    for sc in scenarios:
        for seed in seeds:
            parts = [name]
            if len(scenarios) > 1:
                parts.append(Path(sc[4:]).stem if sc.startswith("ros:") else sc)
            if len(seeds) > 1:
                parts.append(f"seed{seed}")
            where = None
            if isinstance(out, str) and out.strip():
                where = (folder / Path(out).expanduser()).joinpath(*parts[1:])
            specs.append(RunSpec(name="/".join(parts), scenario=sc, seed=seed, out=where, **base))
    return specs


def _top_level(err: _Errors, data, folder: Path) -> dict:
    if not isinstance(data, dict):
        kind = type(data).__name__
        err.add((), f"a suite file is a mapping with 'version: {SUITE_FILE_VERSION}', got {kind}")
        return {}
    _check_keys(err, data, (), TOP_KEYS)
    if "version" not in data:
        err.add((), f"needs 'version: {SUITE_FILE_VERSION}' (the suite file format)")
    elif data["version"] != SUITE_FILE_VERSION:
        err.add(("version",), f"must be {SUITE_FILE_VERSION}, got {data['version']!r}")
    if "description" in data and not isinstance(data["description"], str):
        err.add(("description",), f"must be a string, got {data['description']!r}")
    return data


def _protocol(err: _Errors, data: dict) -> dict:
    """``protocol: paper`` and its ``paper:`` parameters (no runs: the protocol fixes them)."""
    if data["protocol"] not in PROTOCOLS:
        err.add(("protocol",), f"must be one of {', '.join(PROTOCOLS)}, got {data['protocol']!r}")
        return {}
    for key in ("runs", "agents", "scenario", "people", "episodes", "config"):
        if key in data:
            err.add((key,), f"is fixed by 'protocol: {data['protocol']}'; drop it")
    if data.get("backend", "local") != "local" or "ray_address" in data:
        key = "ray_address" if data.get("backend", "local") == "local" else "backend"
        err.add((key,), f"'protocol: {data['protocol']}' takes its backend from the command line "
                            "(--backend ray / --ray-address); drop it")
    params = data.get("paper", {})
    if not isinstance(params, dict):
        err.add(("paper",), f"must be a mapping of {', '.join(PAPER_KEYS)}, got {params!r}")
        return {}
    _check_keys(err, params, ("paper",), PAPER_KEYS)
    margins = params.get("margins", [])
    if not isinstance(margins, list) or not margins:
        err.add(("paper", "margins"), f"must be a non-empty list of safety margins (m), got {margins!r}")
    else:
        for i, m in enumerate(margins):
            if isinstance(m, bool) or not isinstance(m, (int, float)) or not 0 <= m < 2:
                err.add(("paper", "margins", i), f"must be a safety margin in [0, 2) m, got {m!r}")
    for key in ("person_reacts", "quick"):
        if key in params and not isinstance(params[key], bool):
            err.add(("paper", key), f"must be true or false, got {params[key]!r}")
    seeds = _check_seeds(err, data.get("seeds", 0), ("seeds",))
    if len(seeds) > 1:
        err.add(("seeds",), "the paper protocol takes one seed")
    out = {k: params[k] for k in PAPER_KEYS if k in params}
    if "margins" in out and isinstance(out["margins"], list):
        out["margins"] = tuple(float(m) for m in out["margins"])
    out["seed"] = seeds[0] if seeds else 0
    return out


def _runs(err: _Errors, data: dict, folder: Path, deep: bool, check_agent) -> list[RunSpec]:
    defaults = {k: v for k, v in data.items() if k in RUN_KEYS and k not in ("name", "out")}
    entries = data.get("runs")
    if entries is None:
        return _run_specs(err, {**defaults, "name": data.get("name", "run")}, (), folder, deep, check_agent)
    if not isinstance(entries, list) or not entries:
        err.add(("runs",), f"must be a non-empty list of runs, got {entries!r}")
        return []
    specs, names = [], {}
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict):
            err.add(("runs", i), f"must be a mapping of run keys, got {entry!r}")
            continue
        _check_keys(err, entry, ("runs", i), RUN_KEYS)
        name = entry.get("name", f"run{i}")
        if isinstance(name, str) and name in names:
            err.add(("runs", i, "name"), f"repeats the name of runs[{names[name]}]: {name!r}")
        names.setdefault(name, i)
        top_config = defaults.get("config") if isinstance(defaults.get("config"), dict) else {}
        merged = {**defaults, "name": name, **entry, "_own": set(entry), "_top_config": top_config}
        specs += _run_specs(err, merged, ("runs", i), folder, deep, check_agent)
    return specs


def read_suite_file(
    path, *, check_agent: Callable | None = None, deep: bool = True, require=("agents", "episodes")
) -> SuiteSpec:
    """Read and validate the suite file ``path``; :class:`SuiteFileError` lists every error with its line.

    ``check_agent(entry) -> [(sub_path, message), ...]`` checks one agent entry (a spec string or a
    ``{name, label, params}`` mapping; ``sub_path`` a tuple of keys below it). ``deep=False`` skips the
    env config values (which load the env's validation, numba); their keys are still checked. ``require``:
    the keys every run must have (a training scenario needs neither agents nor episodes)."""
    path = Path(path)
    file = path.name
    try:
        text = path.read_text()
    except OSError as exc:
        raise SuiteFileError([f"{path}: cannot read the suite file ({exc.strerror or exc})"]) from None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else 1
        problem = getattr(exc, "problem", None) or exc
        raise SuiteFileError([f"{file}:{line}: not valid YAML: {problem}"]) from None
    lines: dict = {}
    if node is not None:
        _node_lines(node, (), lines)
    err = _Errors(file, lines)
    err.require = tuple(require)
    folder = path.resolve().parent
    data = _top_level(err, data, folder)
    spec = SuiteSpec(path=path, name=path.stem)
    if isinstance(data.get("name"), str) and data["name"].strip():
        spec.name = data["name"].strip()
    elif "name" in data:
        err.add(("name",), f"must be a non-empty string, got {data['name']!r}")
    spec.description = data.get("description", "") if isinstance(data.get("description"), str) else ""
    if isinstance(data.get("out"), str) and data["out"].strip():
        spec.out = folder / Path(data["out"]).expanduser()
    elif "out" in data:
        err.add(("out",), f"must be a folder path (a string), got {data['out']!r}")
    if data.get("protocol") is not None:
        spec.protocol = data["protocol"]
        spec.protocol_params = _protocol(err, data)
    elif data:
        if "paper" in data:
            err.add(("paper",), "needs 'protocol: paper'")
        spec.runs = _runs(err, data, folder, deep, check_agent)
    if err.items:
        raise SuiteFileError(err.lines_out())
    return spec


def select_run(spec: SuiteSpec, name: str | None) -> list[RunSpec]:
    """The runs named ``name`` (a run's name or the name of the entry it was expanded from); all if None."""
    if name is None:
        return list(spec.runs)
    runs = [r for r in spec.runs if r.name == name or r.name.split("/")[0] == name]
    if not runs:
        known = ", ".join(r.name for r in spec.runs)
        raise SuiteFileError([f"{spec.path}: no run named {name!r}; runs: {known}"])
    return runs
