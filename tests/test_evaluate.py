"""The evaluation harness end to end: files and columns, outcome accounting, worker invariance,
a crashing episode, the reduced paper suite, and one-line errors for bad input."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from astarlab import evaluate as ev

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
# short episodes keep the tiny runs cheap; the harness must not care
FAST = {"max_episode_seconds": 25.0}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _cli(*args, cwd=ROOT, module=False, timeout=300):
    cmd = [PY, "-m", "astarlab.evaluate", *args] if module else [PY, str(ROOT / "evaluate.py"), *args]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def _strip_timing(rows):
    return [{k: v for k, v in r.items() if k not in ev.TIMING_COLUMNS} for r in rows]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny")
    table = ev.run(
        agents=["improved_astar", "apf"], scenario="lab", episodes=3, seed=11, humans=2, workers=1, out=out,
        config=FAST, progress=False,
    )  # fmt: skip
    return out, table


# ------------------------------------------------------------------------------------- tiny run
def test_tiny_run_writes_every_file_with_documented_columns(tiny):
    out, table = tiny
    for name in ("episodes.csv", "episodes.json", "summary.md", "summary.json"):
        assert (out / name).stat().st_size > 0, name
    for name in ("trajectories.png", "metrics.png"):
        assert (out / name).read_bytes()[:8] == PNG_MAGIC, name
    with open(out / "episodes.csv") as f:
        reader = csv.DictReader(f)
        assert tuple(reader.fieldnames) == ev.EPISODE_COLUMNS
        rows = list(reader)
    assert len(rows) == 6
    data = json.loads((out / "episodes.json").read_text())
    assert len(data) == 6 and all(tuple(d) == ev.EPISODE_COLUMNS for d in data)
    assert [(d["agent"], d["episode"]) for d in data] == [
        (a, i) for a in ("improved_astar", "apf") for i in range(3)
    ]
    md = (out / "summary.md").read_text()
    header = next(line for line in md.splitlines() if line.startswith("| agent"))
    assert [h.strip() for h in header.strip("|").split("|")] == list(ev.SUMMARY_HEADERS.values())
    assert "improved_astar" in md and "apf" in md
    assert table.out == out and [r["agent"] for r in table.rows] == ["improved_astar", "apf"]


def test_outcomes_are_exclusive_and_sum_to_the_episode_count(tiny):
    _, table = tiny
    for r in table.rows:
        eps = [e for e in table.episodes if e["agent"] == r["agent"]]
        assert len(eps) == r["episodes"] == 3
        assert all(e["outcome"] in (*ev.OUTCOMES, "error") for e in eps)
        assert sum(r[oc] for oc in ev.OUTCOMES) * 3 + r["error"] == pytest.approx(3)
        assert r["error"] == 0


def test_episode_metrics_agree_with_independent_facts(tiny):
    _, table = tiny
    by_ep = {}
    for e in table.episodes:
        by_ep.setdefault(e["episode"], []).append(e)
        straight = math.hypot(e["goal_x"] - e["start_x"], e["goal_y"] - e["start_y"])
        # geodesic optimum is no shorter than the straight line (up to a cell diagonal)
        assert e["optimal_length_m"] >= straight - 0.05
        assert 0.0 <= e["spl"] <= 1.0
        assert (e["spl"] > 0) == bool(e["success"])
        if e["success"]:
            # reaching the goal means driving at least the straight distance minus the tolerance
            assert e["path_length_m"] >= straight - 0.25 - 1e-6
            assert e["time_to_goal_s"] == pytest.approx(e["sim_time_s"])
            assert e["spl"] == pytest.approx(
                e["optimal_length_m"] / max(e["optimal_length_m"], e["path_length_m"])
            )
        else:
            assert e["time_to_goal_s"] is None
        assert e["humans"] == 2
        assert e["min_person_dist_m"] is not None and e["time_near_person_s"] <= e["sim_time_s"] + 1e-9
        assert e["steps"] == round(e["sim_time_s"] / 0.1)
    # every agent meets the same episode: same seed, start and goal
    for eps in by_ep.values():
        assert len({(e["seed"], e["start_x"], e["start_y"], e["goal_x"], e["goal_y"]) for e in eps}) == 1


def test_run_episode_is_deterministic_and_trajectory_matches_row():
    seed = ev.episode_seed(11, 0)
    r1, traj = ev.run_episode("astar", "lab", seed, humans=2, config=FAST, trajectory=True)
    r2 = ev.run_episode("astar", "lab", seed, humans=2, config=FAST)
    assert _strip_timing([r1]) == _strip_timing([r2])
    assert tuple(r1) == ev.EPISODE_COLUMNS
    xy = np.column_stack([traj["x"], traj["y"]])
    assert len(xy) == r1["steps"] + 1
    assert r1["path_length_m"] == pytest.approx(float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))))
    assert r1["turns"] == ev.count_turns(traj["theta"], traj["t"])
    assert traj["humans"].shape == (len(xy), 2, 2)


def test_workers_two_gives_the_same_results_as_one(tmp_path, tiny):
    _, table1 = tiny
    table2 = ev.run(
        agents=["improved_astar", "apf"], scenario="lab", episodes=3, seed=11, humans=2, workers=2,
        out=tmp_path, config=FAST, progress=False, plots=False,
    )  # fmt: skip
    assert _strip_timing(table2.episodes) == _strip_timing(table1.episodes)
    # the written files agree too (minus timing columns)
    a = json.loads((tmp_path / "episodes.json").read_text())
    assert _strip_timing(a) == _strip_timing(
        json.loads(json.dumps([ev._jsonable(r) for r in table1.episodes]))
    )


def test_a_crashing_episode_is_reported_and_the_others_complete(tmp_path, monkeypatch):
    from astarlab.agents.apf import APFAgent

    resets = {"n": 0}
    original_reset, original_act = APFAgent.reset, APFAgent.act

    def reset(self, obs, info=None):
        resets["n"] += 1
        self._doomed = resets["n"] == 3  # the second APF episode (reset 1 is the up-front smoke test)
        return original_reset(self, obs, info)

    def act(self, obs, info=None):
        if getattr(self, "_doomed", False) and self._steps >= 3:
            raise RuntimeError("injected failure\nsecond line")
        return original_act(self, obs, info)

    monkeypatch.setattr(APFAgent, "reset", reset)
    monkeypatch.setattr(APFAgent, "act", act)
    table = ev.run(
        agents=["apf", "astar"], scenario="lab", episodes=3, seed=5, humans=1, workers=1, out=tmp_path,
        config=FAST, progress=False, plots=True,
    )  # fmt: skip
    outcomes = {(e["agent"], e["episode"]): e["outcome"] for e in table.episodes}
    assert outcomes[("apf", 1)] == "error"
    assert sum(o == "error" for o in outcomes.values()) == 1
    bad = next(e for e in table.episodes if e["outcome"] == "error")
    assert bad["error"] == "RuntimeError: injected failure"
    assert bad["steps"] == 3 and bad["success"] == 0  # three steps completed, the fourth act raised
    apf = table.row(agent="apf")
    assert apf["error"] == 1 and sum(apf[oc] for oc in ev.OUTCOMES) == pytest.approx(2 / 3)
    with open(tmp_path / "episodes.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and sum(r["outcome"] == "error" for r in rows) == 1
    assert (tmp_path / "trajectories.png").exists()


def test_out_false_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    table = ev.run(agents=["astar"], episodes=1, seed=0, humans=0, out=False, config=FAST, progress=False)
    assert len(table.episodes) == 1 and table.out is None
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------------- paper suite
def test_paper_suite_reduced_mode_writes_all_three_tables(tmp_path):
    res = _cli("--suite", "paper", "--paper-quick", "--out", str(tmp_path), "--no-progress", "--workers", "2",
               timeout=1200)  # a cold numba cache compiles in each worker; a loaded CI machine is slow
    assert res.returncode == 0, res.stderr
    md = (tmp_path / "TABLES.md").read_text()
    for title in ("## Goals", "## Table 1", "## Table 2", "## Table 3", "Safety margin sweep",
                  "Dynamic person"):
        assert title in md
    assert "see paper" not in md
    for published in ("17.302", "15.515", "14.895", "9.22", "61.1", "2.950", "25.3"):  # Tables 1, 2, 3
        assert published in md, published
    for fig in ("fig7_8_table1_layers.png", "fig9_10_table2_trajectories.png", "fig_table3_standing.png",
                "fig_table3_crossing.png"):  # fmt: skip
        assert (tmp_path / fig).read_bytes()[:8] == PNG_MAGIC
    rows = json.loads((tmp_path / "episodes.json").read_text())
    assert {r["scenario"] for r in rows} == {"lab", "crossing"}
    assert not [r["error"] for r in rows if r["outcome"] == "error"]
    assert all(r["humans"] == 0 for r in rows if r["scenario"] == "lab")
    assert all(r["humans"] == 1 for r in rows if r["scenario"] == "crossing")
    agents = {r["agent"] for r in rows}
    assert {"astar:tracker=stop_and_turn", "improved_astar:tracker=stop_and_turn", "apf"} <= agents
    standing = [r for r in rows if r["scenario"] == "crossing" and r["episode"] >= 100]
    assert standing and all(r["outcome"] == "success" for r in standing if r["agent"] == "apf")


def test_paper_table1_layers_shorten_the_astar_path():
    table, info = ev.paper_table1()
    rows = table.rows
    rows = [r for r in rows if not r["path"].startswith("extra:")]  # the alternative baselines
    assert rows[0]["path"] == "traditional A*" and len(rows) >= 3  # A*, iterations 1 and 2 (the paper's)
    assert any(r["path"].endswith("(converged)") for r in rows)
    lengths = [r["length_m"] for r in rows]
    # removing nodes of a polyline never makes it longer (triangle inequality)
    assert all(b <= a + 1e-9 for a, b in zip(lengths, lengths[1:]))
    assert rows[-1]["inflection_points"] < rows[0]["inflection_points"]
    straight = math.dist(info["start"], info["goal"])
    assert lengths[-1] >= straight - 0.05


# ------------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--agents", "nope"], "unknown agent 'nope'"),
        (["--agents", "astar", "improved_astar:bogus=1"], "bogus"),
        (["--scenario", "moon"], "unknown scenario 'moon'"),
        (["--scenario", "ros:/nonexistent/map.yaml"], "cannot read map"),
        (["--scenario", "ros:BADYAML"], "cannot read map"),
        (["--episodes", "0"], "positive integer"),
        (["--episodes", "-2"], "positive integer"),
        (["--episodes", "many"], "positive integer"),
        (["--out", "UNWRITABLE"], "cannot write"),
        (["--humans", "-1"], "non-negative integer"),
        (["--workers", "0"], "positive integer"),
        (["--suite", "nope"], "invalid choice"),
        (["--suite", "paper", "--agents", "apf"], "drop --agents"),
    ],
)
def test_bad_input_exits_non_zero_with_one_line(tmp_path, args, needle):
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    args = [a.replace("BADYAML", str(bad_yaml)).replace("UNWRITABLE", str(blocker / "sub")) for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "out")]
    res = _cli(*args, "--episodes", "1", "--no-progress") if "--episodes" not in args else _cli(*args)
    assert res.returncode == 2  # bad input
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert needle in lines[0] and "Traceback" not in res.stderr
    assert res.stdout == ""


def test_cli_module_and_script_entry_points_run(tmp_path):
    res = _cli("--agents", "astar", "--episodes", "1", "--humans", "0", "--out", str(tmp_path / "a"),
               "--no-progress", module=True, cwd=tmp_path)  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "| astar |" in res.stdout and (tmp_path / "a" / "summary.md").exists()
    script = Path(PY).with_name("astarlab-evaluate")
    if script.exists():
        res = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=60)
        assert res.returncode == 0 and "--suite" in res.stdout


# ------------------------------------------------------------------------------- other scenarios
SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def test_ros_map_scenario_runs_on_a_real_map(tmp_path):
    yaml_path = SHARED / "rosmaps" / "tb3_sandbox.yaml"
    if not yaml_path.exists():
        pytest.skip("shared ROS maps not available")
    table = ev.run(agents=["astar"], scenario=f"ros:{yaml_path}", episodes=1, seed=2, humans=1, out=tmp_path,
                   config=FAST, progress=False)  # fmt: skip
    (ep,) = table.episodes
    assert ep["outcome"] in ev.OUTCOMES and ep["scenario"] == f"ros:{yaml_path}"
    assert (tmp_path / "trajectories.png").read_bytes()[:8] == PNG_MAGIC


def test_random_scenario_plots_each_episode_on_its_own_map(tmp_path):
    table = ev.run(agents=["astar"], scenario="random", episodes=2, seed=4, humans=0, out=tmp_path,
                   config=FAST, progress=False)  # fmt: skip
    assert len(table.episodes) == 2
    assert (tmp_path / "trajectories.png").read_bytes()[:8] == PNG_MAGIC
    # the two episodes really are on different maps (so one background would be wrong)
    g0 = ev._scenario_grid(ev.scenario_config("random", 0, FAST), ev.episode_seed(4, 0))
    g1 = ev._scenario_grid(ev.scenario_config("random", 0, FAST), ev.episode_seed(4, 1))
    assert g0 is not None and g1 is not None and g0 != g1


def _missing_agent(env, **params):
    raise ImportError("the ghost agent's module is not installed")


def test_suites_skip_an_unavailable_agent_but_explicit_lists_fail(tmp_path, capsys):
    ghost = ev.AgentSpec("ghost", "ghost", factory=_missing_agent)
    with pytest.raises(ev.EvaluationError, match="agent 'ghost': the ghost agent's module is not installed"):
        ev.run(
            agents=[ghost, "astar"],
            episodes=1,
            humans=0,
            out=tmp_path / "strict",
            config=FAST,
            progress=False,
        )
    assert not (tmp_path / "strict" / "episodes.csv").exists()
    table = ev.run(agents=[ghost, "astar"], episodes=1, humans=0, out=tmp_path / "lenient", config=FAST,
                   progress=False, plots=False, skip_unavailable=True)  # fmt: skip
    assert [r["agent"] for r in table.rows] == ["astar"]
    assert "warning: skipping agent 'ghost'" in capsys.readouterr().err
