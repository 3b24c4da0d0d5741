"""Fault injection for the evaluation harness: a worker killed, SIGINT / SIGTERM, a hanging agent, an
agent raising, an unwritable output and a failing final write. Each test asserts that no finished
episode is lost (the journal ``episodes.jsonl`` holds it) and that the exit status is the documented one.

The faulty agents live in a module written to ``tmp_path`` (spawned workers import it through
``sys.path``): they wrap the ``astar`` agent and misbehave when built for a chosen episode seed.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from astarlab import evaluate as ev
from astarlab.evaluation import runner
from astarlab.evaluation.common import Interrupted, signals_deferred
from astarlab.evaluation.journal import Journal

ROOT = Path(__file__).resolve().parents[1]
FAST = {"max_episode_seconds": 25.0}

FAULTS = '''
import os, signal, time
from astarlab.agents import make_agent


def fault(env, mode="", seeds=(), flag=""):
    """An astar agent; built for a seed in ``seeds`` it is killed, hangs, or raises."""
    if env.unwrapped.np_random_seed in seeds:
        if mode == "kill" or (mode == "kill_once" and not os.path.exists(flag)):
            if flag:
                open(flag, "w").close()
            os.kill(os.getpid(), signal.SIGKILL)
        if mode == "hang":
            time.sleep(3600)
        if mode == "raise":
            raise RuntimeError("injected fault\\nsecond line")
    return make_agent("astar", env)


def broken(env, **params):
    raise ValueError("bad_param must be a number > 0, got 'x'")
'''


@pytest.fixture
def faults(tmp_path, monkeypatch):
    """The fault module, importable here and in spawned workers (which inherit ``sys.path``)."""
    (tmp_path / "harness_faults_agents.py").write_text(FAULTS)
    monkeypatch.syspath_prepend(str(tmp_path))
    import importlib

    return importlib.import_module("harness_faults_agents")


def _spec(faults, label, **params):
    items = tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in params.items()))
    return ev.AgentSpec(label, label, items, factory=faults.fault)


def _journal(out: Path) -> tuple[dict, list[dict]]:
    lines = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    return lines[0]["meta"], lines[1:]


def _csv(path: Path) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))


def _strip(rows):
    return [{k: v for k, v in r.items() if k not in ev.TIMING_COLUMNS} for r in rows]


# ------------------------------------------------------------------------------------- killed worker
@pytest.mark.slow  # three worker start-ups (two after a SIGKILL): ~1 min on a loaded machine
def test_a_killed_worker_costs_only_its_own_episode_and_a_flaky_one_is_retried(tmp_path, faults):
    seed = 3
    s1, s2 = ev.episode_seed(seed, 1), ev.episode_seed(seed, 2)
    killer = _spec(faults, "killer", mode="kill", seeds=[s1])
    flaky = _spec(faults, "flaky", mode="kill_once", seeds=[s2], flag=str(tmp_path / "died_once"))
    out = tmp_path / "out"
    table = ev.run(agents=[killer, flaky], episodes=3, seed=seed, humans=0, workers=2, out=out, config=FAST,
                   progress=False, plots=False)  # fmt: skip
    outcome = {(r["agent"], r["episode"]): r for r in table.episodes}
    bad = outcome[("killer", 1)]
    assert bad["outcome"] == "error"
    assert bad["error"].startswith("WorkerDied:") and "SIGKILL" in bad["error"] and "twice" in bad["error"]
    others = [r for k, r in outcome.items() if k != ("killer", 1)]
    assert len(others) == 5 and all(r["outcome"] in ev.OUTCOMES for r in others)
    assert (tmp_path / "died_once").exists()  # the flaky episode did die once, and its retry finished
    assert outcome[("flaky", 2)]["outcome"] in ev.OUTCOMES
    # the same episode of the two wrappers (both astar) gives the same row
    assert _strip([outcome[("flaky", 0)]])[0] == {**_strip([outcome[("killer", 0)]])[0], "agent": "flaky"}
    _, journal = _journal(out)
    assert sorted((j["row"]["agent"], j["row"]["episode"]) for j in journal) == sorted(outcome)
    assert len(_csv(out / "episodes.csv")) == 6
    assert "WorkerDied" in (out / "summary.md").read_text()


# ------------------------------------------------------------------------------------ hanging agent
def test_a_hanging_agent_is_ended_by_the_episode_timeout(tmp_path, faults):
    seed = 4
    hang = _spec(faults, "hang", mode="hang", seeds=[ev.episode_seed(seed, 0)])
    out = tmp_path / "out"
    t0 = time.monotonic()
    table = ev.run(agents=[hang], episodes=2, seed=seed, humans=0, workers=1, out=out, config=FAST,
                   progress=False, plots=False, episode_timeout=10)  # fmt: skip
    assert time.monotonic() - t0 < 300  # not an hour
    first, second = table.episodes
    assert first["outcome"] == "error" and first["error"].startswith("Timeout: timeout after 10 s")
    assert second["outcome"] in ev.OUTCOMES, second["error"]  # the replacement worker ran the next one
    assert len(_journal(out)[1]) == 2


# ------------------------------------------------------------------------------------ agent raising
def test_an_agent_raising_gives_exit_status_1_and_lists_the_error(tmp_path, monkeypatch, capsys):
    import astarlab.evaluation.episodes as episodes

    real_make = episodes.make_agent
    doomed = ev.episode_seed(0, 1)

    def make_agent(name, env, **params):
        agent = real_make(name, env, **params)
        if env.unwrapped.np_random_seed == doomed:

            def act(obs, info=None):
                raise RuntimeError("injected act failure\nsecond line")

            agent.act = act
        return agent

    monkeypatch.setattr(episodes, "make_agent", make_agent)
    out = tmp_path / "out"
    rc = ev.main(["--agents", "apf", "--episodes", "3", "--humans", "0", "--out", str(out), "--no-progress",
                  "--no-plots", "--episode-timeout", "0"])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 1
    assert "1 episode(s) errored" in err and "1 x RuntimeError: injected act failure (apf #1)" in err
    assert "second line" not in err
    summary = (out / "summary.md").read_text()
    assert "## Errors" in summary and "RuntimeError: injected act failure (apf #1)" in summary
    assert len(_journal(out)[1]) == 3 and len(_csv(out / "episodes.csv")) == 3


def test_every_episode_erroring_is_exit_status_1(tmp_path, faults, capsys):
    seeds = [ev.episode_seed(0, i) for i in range(2)]
    spec = _spec(faults, "raiser", mode="raise", seeds=seeds)
    table = ev.run(agents=[spec], episodes=2, humans=0, out=tmp_path, config=FAST, progress=False,
                   plots=False)  # fmt: skip
    assert [r["outcome"] for r in table.episodes] == ["error", "error"]
    assert ev.error_lines(table.episodes) == ["2 x RuntimeError: injected fault (raiser #0, raiser #1)"]


# ----------------------------------------------------------------------------- bad specs, up front
def test_an_agent_failing_at_construction_fails_before_any_episode(tmp_path, faults):
    spec = ev.AgentSpec("broken", "broken", (), factory=faults.broken)
    t0 = time.monotonic()
    with pytest.raises(ev.EvaluationError, match="agent 'broken': bad_param must be a number > 0, got 'x'"):
        ev.run(agents=["astar", spec], episodes=50, humans=0, out=tmp_path / "o", config=FAST, progress=False)
    assert time.monotonic() - t0 < 60  # one build, not 50 episodes
    assert not (tmp_path / "o" / "episodes.jsonl").exists()


def test_a_bad_agent_parameter_is_rc_2_before_any_episode(tmp_path):
    res = _cli("--agents", "improved_astar:max_path_deviation=x", "--episodes", "40", "--out", str(tmp_path),
               "--no-progress")  # fmt: skip
    assert res.returncode == 2, res.stderr
    assert "max_path_deviation=x" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "episodes.jsonl").exists()


# ------------------------------------------------------------------------------------ output faults
def test_unwritable_output_is_rc_2_before_any_episode(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    res = _cli("--agents", "astar", "--episodes", "1", "--out", str(blocker / "sub"), "--no-progress")
    assert res.returncode == 2 and "cannot write" in res.stderr


def test_a_failing_final_write_keeps_the_journal_and_is_rc_3(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    args = ["--agents", "astar", "--episodes", "2", "--humans", "0", "--out", str(out), "--no-progress",
            "--episode-timeout", "0"]  # fmt: skip
    assert ev.main([*args, "--no-plots"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.name != "episodes.jsonl"}

    def fail(path, table):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(runner, "plot_metrics", fail)  # after episodes.csv etc. were staged
    assert ev.main([*args, "--seed", "5"]) == 3
    err = capsys.readouterr().err
    assert "cannot write the results" in err and "No space left on device" in err and "--resume" in err
    meta, journal = _journal(out)
    assert meta["seed"] == 5 and len(journal) == 2  # the finished episodes survive
    # the previous results are untouched: not a mix of old and new, no stale temporary folder
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.name != "episodes.jsonl"} == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    monkeypatch.undo()
    assert ev.main([*args, "--seed", "5", "--resume"]) == 0  # resume writes them without re-running
    assert [r["seed"] for r in _csv(out / "episodes.csv")] == [str(ev.episode_seed(5, i)) for i in range(2)]


def test_a_rerun_without_plots_leaves_no_stale_png_and_lists_what_it_wrote(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    args = ["--agents", "astar", "--episodes", "1", "--humans", "0", "--out", str(out), "--no-progress",
            "--episode-timeout", "0"]  # fmt: skip
    assert ev.main(args) == 0
    assert (out / "trajectories.png").exists() and (out / "metrics.png").exists()
    capsys.readouterr()
    assert ev.main([*args, "--no-plots"]) == 0
    printed = capsys.readouterr().out
    assert not (out / "trajectories.png").exists() and not (out / "metrics.png").exists()
    assert (out / "notes.txt").read_text() == "mine"  # not ours: left alone
    listed = printed.split("wrote ")[-1].split("(")[1].split(")")[0].split(", ")
    assert listed == ["episodes.csv", "episodes.json", "episodes.jsonl", "summary.json", "summary.md"]


# ----------------------------------------------------------------------------------------- resume
def test_resume_gives_the_same_files_as_an_uninterrupted_run(tmp_path):
    kw = dict(agents=["astar", "apf"], episodes=3, seed=8, humans=1, config=FAST, progress=False, plots=False)
    full = ev.run(out=tmp_path / "full", **kw)
    part = tmp_path / "part"
    part.mkdir()
    lines = (tmp_path / "full" / "episodes.jsonl").read_text().splitlines(keepends=True)
    # meta + three finished episodes, and a fourth line torn mid-write
    (part / "episodes.jsonl").write_text("".join(lines[:4]) + lines[4][:50])
    resumed = ev.run(out=part, resume=True, **kw)
    assert _strip(resumed.episodes) == _strip(full.episodes)
    assert [(r["agent"], r["episode"]) for r in resumed.episodes] == [(r["agent"], r["episode"])
                                                                      for r in full.episodes]  # fmt: skip
    assert _strip(_csv(part / "episodes.csv")) == _strip(_csv(tmp_path / "full" / "episodes.csv"))
    # the three journalled episodes were kept as they were (their timings too), not re-run
    kept = [json.loads(x)["row"] for x in lines[1:4]]
    assert all(r in resumed.episodes for r in kept)
    untimed = [k for k in resumed.rows[0] if not k.startswith(("planning_ms", "step_wall_ms"))]
    summary = [[r[k] for k in untimed] for r in resumed.rows]
    assert summary == [[r[k] for k in untimed] for r in full.rows]
    assert len(_journal(part)[1]) == 6


def test_resume_with_other_arguments_names_the_mismatch(tmp_path):
    kw = dict(agents=["astar"], seed=1, humans=0, config=FAST, progress=False, plots=False, out=tmp_path)
    ev.run(episodes=1, **kw)
    with pytest.raises(ev.EvaluationError, match=r"--resume: episodes differs from the journal .*journal 1"):
        ev.run(episodes=2, resume=True, **kw)
    res = _cli("--agents", "astar", "--episodes", "1", "--seed", "2", "--humans", "0", "--out", str(tmp_path),
               "--resume", "--no-progress")  # fmt: skip
    assert res.returncode == 2 and "--resume: seed differs" in res.stderr


# ------------------------------------------------------------------------------------------ signals
def _cli(*args, timeout=300):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, str(ROOT / "evaluate.py"), *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, env=env)  # fmt: skip


def _episodes_in(path: Path) -> int:
    try:
        return max(0, len(path.read_text().splitlines()) - 1)
    except OSError:
        return 0


def _default_sigint() -> None:
    """In the CLI child, before exec: SIGINT unblocked and at its default disposition, as from a terminal,
    whatever the test process inherited -- a POSIX shell starts a background job (``make test &``,
    ``nohup``) with SIGINT ignored, and an ignored SIGINT survives exec, so Python would install no
    ``KeyboardInterrupt`` handler and the signal under test would never arrive."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize(("sig", "code", "workers"), [(signal.SIGINT, 130, "1"), (signal.SIGTERM, 143, "2")])
def test_a_signal_stops_the_run_quickly_and_keeps_every_finished_episode(tmp_path, sig, code, workers):
    out = tmp_path / "out"
    cmd = [sys.executable, str(ROOT / "evaluate.py"), "--agents", "astar", "--episodes", "200",
           "--humans", "0", "--workers", workers, "--out", str(out), "--no-progress"]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "MPLBACKEND": "Agg"}, preexec_fn=_default_sigint)  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while _episodes_in(out / "episodes.jsonl") < 2 and time.monotonic() < deadline:
            if proc.poll() is not None:
                break
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()
        assert _episodes_in(out / "episodes.jsonl") >= 2
        t_signal = time.monotonic()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        elapsed = time.monotonic() - t_signal
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == code, err
    assert elapsed < 5.0, elapsed
    n = _episodes_in(out / "episodes.jsonl")
    assert 2 <= n < 200
    rows = _csv(out / "episodes.csv")
    assert len(rows) == n and len({r["episode"] for r in rows}) == n
    summary = (out / "summary.md").read_text()
    assert f"status: partial: {n} of 200 episodes (interrupted by {sig.name})" in summary
    assert "--resume continues" in err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signals_deferred_delivers_a_signal_after_its_block_to_the_handler_in_place(sig):
    def on_signal(signum, frame):
        raise Interrupted(128 + signum, signal.Signals(signum).name)

    previous = signal.signal(sig, on_signal)
    done = []
    try:
        with pytest.raises(Interrupted) as exc, signals_deferred():
            signal.raise_signal(sig)  # held back: the block goes on
            done.append("after the signal")
        assert done == ["after the signal"] and exc.value.name == sig.name
        assert signal.getsignal(sig) is on_signal
    finally:
        signal.signal(sig, previous)


def test_signals_deferred_puts_both_handlers_back_after_an_error_in_its_block():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with pytest.raises(RuntimeError, match="in the block"), signals_deferred():
        assert signal.getsignal(signal.SIGINT) is not before[signal.SIGINT]
        raise RuntimeError("in the block")
    assert {s: signal.getsignal(s) for s in before} == before


def test_an_interrupt_while_an_episode_is_recorded_keeps_memory_and_journal_equal(tmp_path, monkeypatch):
    """A SIGINT that arrives while a finished episode is being journalled (here: on the second one,
    before its line is written) is delivered only once the episode is in both, so the partial CSV and
    the journal hold the same episodes. Without the deferral the CSV had one episode more."""
    append, calls = Journal.append, []

    def interrupted_append(self, order, row, traj):
        calls.append(order)
        if len(calls) == 2:
            signal.raise_signal(signal.SIGINT)
        append(self, order, row, traj)

    monkeypatch.setattr(Journal, "append", interrupted_append)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt) as exc:
            ev.run(agents=["astar"], episodes=5, humans=0, workers=1, out=tmp_path, config=FAST,
                   progress=False, plots=False)  # fmt: skip
    finally:
        signal.signal(signal.SIGINT, previous)
    assert len(calls) == 2
    rows = _csv(tmp_path / "episodes.csv")
    assert len(rows) == _episodes_in(tmp_path / "episodes.jsonl") == len(exc.value.table.episodes) == 2


def test_the_paper_suite_interrupted_writes_its_finished_runs_marked_partial(tmp_path):
    out = tmp_path / "paper"
    cmd = [sys.executable, str(ROOT / "evaluate.py"), "--suite", "paper", "--out", str(out), "--no-progress",
           "--workers", "1"]  # fmt: skip  # the full suite (~2 min of runs), interrupted after 2 of them
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "MPLBACKEND": "Agg"}, preexec_fn=_default_sigint)  # fmt: skip
    try:
        deadline = time.monotonic() + 300
        while _episodes_in(out / "episodes.jsonl") < 2 and time.monotonic() < deadline:
            if proc.poll() is not None:
                break
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()
        assert _episodes_in(out / "episodes.jsonl") >= 2
        t_signal = time.monotonic()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        elapsed = time.monotonic() - t_signal
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert elapsed < 5.0, elapsed
    rows = _csv(out / "episodes.csv")
    n = _episodes_in(out / "episodes.jsonl")
    assert len(rows) == n >= 2
    text = (out / "TABLES.md").read_text()
    assert f"status: partial: {n} of " in text and "interrupted by SIGINT" in text
    assert f"{n} finished episode(s) written" in err and "--resume continues" in err
    # the journal is the paper run's: a resume with other arguments is refused before any run
    res = _cli("--suite", "paper", "--paper-quick", "--out", str(out), "--no-progress", "--resume")
    assert res.returncode == 2 and "--resume: paper_quick differs from the journal" in res.stderr
    assert _episodes_in(out / "episodes.jsonl") == n
