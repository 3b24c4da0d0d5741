"""Suite files (issue 14 item 7): ``evaluate.py --suite-file`` runs what the file says (the same rows as the
same arguments given to ``run()``), ``--validate`` names every error with its line, the built-in suites are
the shipped files, and ``train.py --suite-file`` takes its training scenario from one."""

from __future__ import annotations

import csv
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from astarlab import evaluate as ev
from astarlab.agents import train
from astarlab.evaluation.paper import SAFETY_MARGINS
from astarlab.evaluation.suite_file import (
    load_suite_file,
    paper_arguments,
    run_arguments,
    shipped_file,
    validate_suite_file,
)

SMALL = """\
version: 1
name: small
out: res
agents:
  - {name: improved_astar, params: {tracker: stop_and_turn}}
  - apf
scenario: lab
people: {count: 2, humans_react_to_robot: false}
episodes: 2
seeds: 3
config: {max_episode_seconds: 15}
"""

# Each error's line is where the offending key (or item) is written in this text.
BAD = """\
version: 2
agents:
  - improved_astar:tracker=stop_and_turn
  - nosuchagent
  - {name: apf, params: {bogus: 1}}
scenario: ros:missing_map.yaml
seed: 3
runs:
  - name: a
    episodes: -3
    people: {count: 2, humans_react_to_robot: maybe}
    config:
      lidar_beams: 0
      num_humans: 4
      flux: 1
  - name: a
    episodes: 2
    workers: 0
"""
BAD_ERRORS = [
    (1, "version must be 1, got 2"),
    (4, "agents[1] names an unknown agent 'nosuchagent'"),
    (5, "agents[2].params.bogus has an unknown parameter 'bogus' for agent 'apf'"),
    (6, "scenario map file"),
    (7, "seed is not a known key"),
    (10, "runs[0].episodes must be a positive integer, got -3"),
    (11, "runs[0].people.humans_react_to_robot is bad: config 'humans_react_to_robot' must be a bool"),
    (13, "runs[0].config.lidar_beams is bad: config 'lidar_beams' must be an integer >= 1, got 0"),
    (14, "runs[0].config.num_humans is set by the run key 'people'"),
    (15, "runs[0].config.flux is not an env config key"),
    (16, "runs[1].name repeats the name of runs[0]: 'a'"),
    (18, "runs[1].workers must be a positive integer, got 0"),
]
HEAD = "version: 1\nagents: [apf]\nepisodes: 1\n"
NON_TIMING = [c for c in ev.EPISODE_COLUMNS if c not in ev.TIMING_COLUMNS]


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


def _rows(folder: Path) -> list[dict]:
    with open(folder / "episodes.csv", newline="") as fh:
        return [{c: r[c] for c in NON_TIMING} for r in csv.DictReader(fh)]


def test_a_suite_file_runs_the_same_episodes_as_the_same_run_arguments(tmp_path, capsys):
    path = _write(tmp_path, "small.yaml", SMALL)
    assert ev.main(["--suite-file", str(path), "--no-plots", "--no-progress", "--episode-timeout", "0"]) == 0
    assert "## small" in capsys.readouterr().out
    out = tmp_path / "res"  # 'out: res' is relative to the file's folder
    ref = ev.run(agents=["improved_astar:tracker=stop_and_turn", "apf"], scenario="lab", episodes=2, seed=3,
                 humans=2, config={"max_episode_seconds": 15, "humans_react_to_robot": False},
                 out=tmp_path / "ref", plots=False, progress=False)  # fmt: skip
    rows = _rows(out)
    assert len(rows) == 4 and rows == _rows(tmp_path / "ref")
    assert [r["agent"] for r in rows] == [r["agent"] for r in ref.episodes]
    assert {r["seed"] for r in rows} == {str(ev.episode_seed(3, i)) for i in range(2)}
    assert {r["humans"] for r in rows} == {"2"}


def test_every_error_is_named_with_its_line(tmp_path, capsys):
    path = _write(tmp_path, "bad.yaml", BAD)
    errors = validate_suite_file(path)
    assert len(errors) == len(BAD_ERRORS), "\n".join(errors)
    for line, (want_line, want) in zip(errors, BAD_ERRORS):
        assert line.startswith(f"bad.yaml:{want_line}: {want}"), (line, want_line, want)
    assert ev.main(["--suite-file", str(path), "--validate"]) == 2
    err = capsys.readouterr().err
    assert err.count("bad.yaml:") == len(BAD_ERRORS) and f"{len(BAD_ERRORS)} error(s)" in err


@pytest.mark.parametrize(
    "text, want",
    [
        ("version: 1\nagents: [apf]\n", "bad.yaml:1: needs 'episodes'"),
        (HEAD + "scenario: [lab, moon]\n", "bad.yaml:4: scenario[1] must be one"),
        (HEAD + "seeds: [1, x]\n", "bad.yaml:4: seeds[1] must be an integer"),
        ("version: 1\nagents: []\nepisodes: 1\n", "bad.yaml:2: agents must be a non-empty list"),
        (HEAD + "people: {count: 1, speed: 2}\n", "bad.yaml:4: people.speed is not"),
        ("agents: [apf]\nepisodes: 1\n", "bad.yaml:1: needs 'version: 1'"),
        ("version: 1\nagents: [apf\n", "bad.yaml:3: not valid YAML"),
        ("version: 1\nprotocol: paper\nagents: [apf]\npaper: {margins: [0.1, -1]}\n",
         "bad.yaml:3: agents is fixed by 'protocol: paper'"),
        ("version: 1\nagents: ['apf:k_att']\n", "bad.yaml:2: agents[0] agent 'apf:k_att': parameters"),
        (HEAD + "backend: dask\n", "bad.yaml:4: backend must be one of local, ray, got 'dask'"),
        (HEAD + "ray_address: 10.0.0.5:6379\n",
         "bad.yaml:4: ray_address needs 'backend: ray', got backend 'local'"),
        (HEAD + "backend: local\nruns:\n  - {name: a, ray_address: 'h:1'}\n",
         "bad.yaml:6: runs[0].ray_address needs 'backend: ray'"),
        (HEAD + "backend: ray\nray_address: ''\n", "bad.yaml:5: ray_address must be a Ray cluster address"),
        ("version: 1\nprotocol: paper\nbackend: ray\n",
         "bad.yaml:3: backend 'protocol: paper' takes its backend from the command line"),
    ],
)  # fmt: skip
def test_single_errors(tmp_path, text, want):
    errors = validate_suite_file(_write(tmp_path, "bad.yaml", text))
    assert any(e.startswith(want) for e in errors), errors


def test_runs_seeds_scenarios_and_outputs(tmp_path):
    maps = tmp_path / "maps"
    maps.mkdir()
    lab = Path(ev.__file__).parent / "envs" / "maps"
    for f in lab.glob("lab.*"):
        shutil.copy(f, maps / f.name)
    text = """\
version: 1
name: multi
agents: [apf]
episodes: 3
config: {max_episode_seconds: 20}
runs:
  - name: calm
    people: 0
    seeds: [1, 2]
  - name: maps
    scenario: [crossing, ros:maps/lab.yaml]
    config: {lidar_beams: 36}
    workers: 2
"""
    spec = load_suite_file(_write(tmp_path, "multi.yaml", text))
    names = [r.name for r in spec.runs]
    assert names == ["calm/seed1", "calm/seed2", "maps/crossing", "maps/lab"]
    assert [r.seed for r in spec.runs] == [1, 2, 0, 0]
    assert spec.runs[3].scenario == f"ros:{(maps / 'lab.yaml').resolve()}"  # relative to the file
    assert spec.runs[2].config == {"max_episode_seconds": 20, "lidar_beams": 36}  # merged with the top level
    assert spec.runs[0].humans == 0 and spec.runs[2].humans == 5
    kw = run_arguments(spec, spec.runs[0])
    assert kw["out"] == Path("results") / "multi" / "calm/seed1" and kw["workers"] == 1 and kw["seed"] == 1
    kw = run_arguments(spec, spec.runs[3], out=tmp_path / "o", seed=9, workers=3)
    assert kw["out"] == tmp_path / "o" / "maps/lab" and (kw["seed"], kw["workers"]) == (9, 3)
    assert run_arguments(spec, spec.runs[2])["workers"] == 2


NO_ROWS = SimpleNamespace(episodes=[])
BACKENDS = """\
version: 1
agents: [apf]
episodes: 1
backend: ray
ray_address: 10.0.0.5:6379
runs:
  - name: cluster
  - name: laptop
    backend: local
"""


def test_backend_and_ray_address_from_the_file_and_the_command_line(tmp_path, monkeypatch):
    from astarlab.envs import suite_file as env_suite_file
    from astarlab.evaluation.ray_backend import BACKENDS as HARNESS_BACKENDS

    assert env_suite_file.BACKENDS == HARNESS_BACKENDS
    path = _write(tmp_path, "b.yaml", BACKENDS)
    spec = load_suite_file(path)
    cluster, laptop = spec.runs
    assert (cluster.backend, cluster.ray_address) == ("ray", "10.0.0.5:6379")
    assert (laptop.backend, laptop.ray_address) == ("local", "10.0.0.5:6379")  # the top level's default

    def where(run, **kw):
        args = run_arguments(spec, run, **kw)
        return args["backend"], args["ray_address"]

    assert where(cluster) == ("ray", "10.0.0.5:6379")
    assert where(laptop) == ("local", None)  # the address only goes with backend ray
    assert where(cluster, ray_address="h:1") == ("ray", "h:1")
    assert where(cluster, backend="local") == ("local", None)
    assert where(laptop, backend="ray") == ("ray", "10.0.0.5:6379")
    assert where(load_suite_file(_write(tmp_path, "plain.yaml", HEAD)).runs[0]) == ("local", None)

    seen = []
    monkeypatch.setattr(ev, "run", lambda **kw: seen.append((kw["backend"], kw["ray_address"])) or NO_ROWS)
    monkeypatch.setattr(ev, "_print_run", lambda table, t0: None)
    assert ev.main(["--suite-file", str(path), "--no-progress"]) == 0
    assert seen == [("ray", "10.0.0.5:6379"), ("local", None)]
    seen.clear()
    argv = ["--suite-file", str(path), "--backend", "ray", "--ray-address", "h:2", "--run", "laptop"]
    assert ev.main(argv) == 0
    assert seen == [("ray", "h:2")]  # the command line's backend and address win
    seen.clear()
    assert ev.main(["--suite-file", str(path), "--backend", "local", "--run", "cluster"]) == 0
    assert seen == [("local", None)]  # --backend local overrides a file's backend: ray


def test_shipped_suites_are_the_builtin_ones(capsys):
    for name in ("quick", "crowd", "crowdnav", "paper"):
        assert validate_suite_file(shipped_file(name)) == []
        assert ev.main(["--suite-file", str(shipped_file(name)), "--validate"]) == 0
        assert capsys.readouterr().out.startswith("ok: ")
    # the values the suites had as code before they were files
    assert ev.QUICK == dict(agents=ev.DEFAULT_AGENTS, scenario="lab", episodes=20, humans=5)
    # the crowd suite (issue 16): lab with 10 reacting people and CrowdNav's circle crossing, 100 each
    crowd_agents = (*ev.DEFAULT_AGENTS, "orca")
    assert ev.CROWD == (
        dict(name="lab10", agents=crowd_agents, scenario="lab", episodes=100, humans=10, seed=0,
             skip_unavailable=True),
        dict(name="circle_crossing", agents=crowd_agents, scenario="circle_crossing", episodes=100,
             humans=5, seed=0, skip_unavailable=True),
    )  # fmt: skip
    (run,) = load_suite_file(shipped_file("quick")).runs
    assert run.skip_unavailable and run.seed == 0
    assert paper_arguments() == dict(seed=0, quick=False, person_reacts=True, margins=SAFETY_MARGINS)
    p = paper_arguments(seed=4, quick=True, person_ignores_robot=True)
    assert (p["seed"], p["quick"], p["person_reacts"]) == (4, True, False)


def test_suite_quick_reads_the_shipped_file(tmp_path, monkeypatch):
    """``--suite quick`` runs what quick.yaml says: a changed file changes the run."""
    folder = tmp_path / "suite_files"
    folder.mkdir()
    _write(folder, "quick.yaml", "version: 1\nname: quick\nagents: [apf]\nepisodes: 3\npeople: 1\n")
    from astarlab.evaluation import suite_file

    monkeypatch.setattr(suite_file, "SHIPPED", folder)
    assert suite_file.builtin_suite("quick") == dict(agents=("apf",), scenario="lab", episodes=3, humans=1)


def test_cli_refusals(tmp_path, capsys):
    path = _write(tmp_path, "small.yaml", SMALL)
    assert ev.main(["--suite-file", str(path), "--agents", "apf"]) == 2
    assert "drop --agents" in capsys.readouterr().err
    assert ev.main(["--suite-file", str(path), "--run", "nope", "--validate"]) == 2
    assert "no run named 'nope'" in capsys.readouterr().err
    assert ev.main(["--validate"]) == 2
    assert "need --suite-file" in capsys.readouterr().err


def test_validate_from_a_fresh_interpreter(tmp_path):
    path = _write(tmp_path, "bad.yaml", BAD)
    res = subprocess.run([sys.executable, "-m", "astarlab.evaluate", "--suite-file", str(path), "--validate"],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert res.returncode == 2 and res.stderr.count("bad.yaml:") == len(BAD_ERRORS), res.stderr


# ============================================================================================ train.py
TRAIN = """\
version: 1
name: training
runs:
  - name: crowded
    scenario: crossing
    people: {count: 3, human_behaviour: static}
    seeds: 7
    config: {lidar_beams: 36, max_episode_seconds: 3}
  - name: empty
    people: 0
    seeds: [1, 2]
"""


FAST = ["--timesteps", "256", "--n-envs", "1", "--vec-env", "dummy", "--n-steps", "128", "--batch-size", "64",
        "--n-epochs", "1", "--eval-freq", "0", "--eval-episodes", "1", "--heldout-episodes", "1",
        "--checkpoint-freq", "0", "--no-progress"]  # fmt: skip


def _train_args(*extra):
    args = train.build_parser().parse_args(["--out", "x", *extra])
    train.check_args(args)
    return args


def test_train_reads_its_scenario_from_a_suite_file(tmp_path):
    path = _write(tmp_path, "train.yaml", TRAIN)
    a = _train_args("--suite-file", str(path), "--run", "crowded", "--config", "max_episode_seconds=4")
    cfg, eval_cfg = train.env_configs(a)
    assert cfg == {"scenario": "crossing", "num_humans": 3, "human_behaviour": "static", "lidar_beams": 36,
                   "max_episode_seconds": 4}  # fmt: skip  (--config still applies on top)
    assert eval_cfg == cfg and a.seed == 7
    with pytest.raises(SystemExit, match="training needs one run.*crowded, empty/seed1, empty/seed2"):
        _train_args("--suite-file", str(path))
    with pytest.raises(SystemExit, match="training needs one run"):
        _train_args("--suite-file", str(path), "--run", "empty")
    bad = _write(tmp_path, "bad.yaml", "version: 1\npeople: -1\n")
    with pytest.raises(SystemExit, match="bad.yaml:2: people must be a non-negative integer"):
        _train_args("--suite-file", str(bad))


def test_train_runs_on_the_suite_file_scenario(tmp_path):
    path = _write(tmp_path, "train.yaml", TRAIN)
    out = tmp_path / "run"
    argv = ["--algo", "ppo", "--out", str(out), *FAST, "--suite-file", str(path), "--run", "crowded"]
    assert train.main([*argv, "--no-subgoal"]) == 0
    text = (out / "TRAINING.txt").read_text()
    expected = ('"scenario": "crossing"', '"num_humans": 3',
                '"human_behaviour": "static"', '"lidar_beams": 36')
    for item in expected:
        assert item in text, item


def test_suite_file_scenarios_are_the_registered_ones():
    """A scenario registered in envs.scenarios is a suite-file scenario too (the two lists do not drift)."""
    from astarlab.envs import scenarios
    from astarlab.envs.suite_file import BASE_SCENARIOS

    assert set(BASE_SCENARIOS) == set(scenarios.SCENARIOS)


def test_the_lab_seeds_study_file_is_valid_and_names_the_readme_configurations():
    """scripts/lab_seeds.yaml (README, Results: the lab crowds over ten seeds) loads: 2 crowds x 10 seeds,
    every agent entry a real improved_astar configuration."""
    path = Path(__file__).resolve().parents[1] / "scripts" / "lab_seeds.yaml"
    assert validate_suite_file(path) == []
    spec = load_suite_file(path)
    assert len(spec.runs) == 20 and {r.seed for r in spec.runs} == set(range(10))
    assert {r.humans for r in spec.runs} == {5, 10} and all(r.episodes == 100 for r in spec.runs)
