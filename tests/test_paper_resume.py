"""The paper suite's journal, ``--resume`` and ``--backend ray`` (issue 13 item 2, issue 15 item 1).

An interrupted ``--paper-quick`` run (a ``KeyboardInterrupt`` raised by the episode runner once k runs
have finished: deterministic, no sleeps) keeps its k runs in ``episodes.jsonl``; ``resume=True`` runs
only the missing ones and gives the same episode rows (non-timing columns), the same ``TABLES.md``
(timings aside) and the same figures (byte for byte) as one uninterrupted run. A resume with other
arguments (seed, ``--paper-quick``, margins, the person flag, or an ordinary run's folder) is refused
with a message naming the difference (exit 2 on the command line) before any run. On a local Ray
instance the rows equal the local run's (skipped without Ray).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from astarlab import evaluate as ev
from astarlab.evaluation import ray_backend as rb
from astarlab.evaluation import runner
from astarlab.evaluation.paper_suite import suite_paper

FIGURES = ("fig7_8_table1_layers.png", "fig9_10_table2_trajectories.png", "fig_table3_standing.png",
           "fig_table3_crossing.png")  # fmt: skip
REAL_RUN_TASK = runner.run_task


def _untimed(rows):
    return [{k: v for k, v in r.items() if k not in ev.TIMING_COLUMNS} for r in rows]


def _same_rows(a, b, timed: bool = False) -> bool:
    """Rows equal (with ``timed`` the timing columns too), NaN equal to NaN."""
    a, b = (a, b) if timed else (_untimed(a), _untimed(b))
    return len(a) == len(b) and all(
        set(x) == set(y) and all(x[k] == y[k] or (x[k] != x[k] and y[k] != y[k]) for k in x)
        for x, y in zip(a, b)
    )


def _tables(md: str) -> str:
    """``TABLES.md`` without its wall-clock times (``in 383 s``, the ``make paper`` goal row)."""
    return re.sub(r"\b\d+ s\b", "N s", md)


def _journal_rows(path) -> list[dict]:
    lines = path.read_text().splitlines()
    assert "meta" in json.loads(lines[0])
    return [json.loads(x) for x in lines[1:]]


def _interrupt_after(monkeypatch, k: int) -> list:
    """Make the in-process episode runner raise ``KeyboardInterrupt`` when asked for run ``k + 1``;
    returns the list of the orders it ran."""
    real, ran = REAL_RUN_TASK, []

    def hook(task):
        if len(ran) >= k:
            raise KeyboardInterrupt
        ran.append(task.order)
        return real(task)

    monkeypatch.setattr(runner, "run_task", hook)
    return ran


def _count_runs(monkeypatch) -> list:
    real, ran = REAL_RUN_TASK, []

    def hook(task):
        ran.append(task.order)
        return real(task)

    monkeypatch.setattr(runner, "run_task", hook)
    return ran


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper_full")
    return suite_paper(quick=True, workers=1, out=out, progress=False)


def test_an_interrupted_paper_run_resumes_to_the_uninterrupted_rows_tables_and_figures(full, tmp_path,
                                                                                       monkeypatch):
    part = tmp_path / "part"
    k = 5
    _interrupt_after(monkeypatch, k)
    with pytest.raises(KeyboardInterrupt) as info:
        suite_paper(quick=True, workers=1, out=part, progress=False)
    n = len(full["episodes"])
    assert len(info.value.table.episodes) == k
    journal = _journal_rows(part / "episodes.jsonl")
    assert [j["order"] for j in journal] == list(range(k))
    assert f"status: partial: {k} of {n} runs (interrupted by SIGINT)" in (part / "TABLES.md").read_text()
    kept = [j["row"] for j in journal]

    ran = _count_runs(monkeypatch)
    resumed = suite_paper(quick=True, workers=1, out=part, progress=False, resume=True)
    assert sorted(ran) == list(range(k, n))  # only the missing runs ran
    assert _same_rows(resumed["episodes"], full["episodes"])
    assert _same_rows(resumed["episodes"][:k], kept, timed=True)  # kept as they were, timings too
    assert _tables((part / "TABLES.md").read_text()) == _tables((full["out"] / "TABLES.md").read_text())
    for name in FIGURES:
        assert (part / name).read_bytes() == (full["out"] / name).read_bytes(), name
    assert [j["order"] for j in _journal_rows(part / "episodes.jsonl")] == list(range(k)) + sorted(ran)
    assert "episodes.jsonl" in (part / ".astarlab-files").read_text().split()


def test_a_paper_resume_with_other_arguments_is_refused_before_any_run(tmp_path, monkeypatch, capsys):
    out = tmp_path / "p"
    _interrupt_after(monkeypatch, 0)
    with pytest.raises(KeyboardInterrupt):
        suite_paper(quick=True, seed=3, workers=1, out=out, progress=False)
    ran = _count_runs(monkeypatch)
    for kw, key in ((dict(seed=4), "seed"), (dict(quick=False), "paper_quick"),
                    (dict(margins=(0.1, 0.5)), "margins"), (dict(person_reacts=False), "person_reacts")):
        args = {"quick": True, "seed": 3, **kw}
        with pytest.raises(ev.EvaluationError, match=rf"--resume: {key} differs from the journal"):
            suite_paper(workers=1, out=out, progress=False, resume=True, **args)
    base = ["--suite", "paper", "--out", str(out), "--no-progress", "--resume"]
    for extra, key in ((["--paper-quick", "--seed", "2"], "seed"), (["--seed", "3"], "paper_quick"),
                       (["--paper-quick", "--seed", "3", "--person-ignores-robot"], "person_reacts")):
        assert ev.main(base + extra) == 2
        assert f"--resume: {key} differs from the journal" in capsys.readouterr().err
    assert ran == []
    # an ordinary run's journal is not a paper run's, and the other way round
    plain = tmp_path / "plain"
    ev.run(agents=["astar"], episodes=1, humans=0, config={"max_episode_seconds": 25.0}, out=plain,
           progress=False, plots=False)  # fmt: skip
    with pytest.raises(ev.EvaluationError, match=r"--resume: suite differs from the journal"):
        suite_paper(quick=True, workers=1, out=plain, progress=False, resume=True)
    with pytest.raises(ev.EvaluationError, match=r"--resume: .* differs from the journal"):
        ev.run(agents=["astar"], episodes=1, humans=0, out=out, progress=False, plots=False, resume=True)


@pytest.mark.skipif(not rb.ray_available(), reason="Ray is not installed (pip install 'astarlab[ray]')")
def test_the_paper_suite_on_a_local_ray_gives_the_local_rows(full, tmp_path):
    """``--suite paper --backend ray`` (a local Ray, started by the run) in a loopback-only network
    namespace, so the Ray the test starts binds 127.0.0.1 only; it stops with the run."""
    from astarlab.evaluation.ray_cluster import loopback_only

    out = tmp_path / "ray"
    argv = [sys.executable, "-m", "astarlab.evaluate", "--suite", "paper", "--paper-quick",
            "--backend", "ray", "--workers", "2", "--no-progress", "--out", out]
    cmd, reason = loopback_only(argv)
    if cmd is None:
        pytest.skip(f"no loopback-only namespace for the test's Ray: {reason}")
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=900,
                         env={**os.environ, "RAY_USAGE_STATS_ENABLED": "0"})
    assert res.returncode == 0, res.stderr[-3000:]
    assert len(_journal_rows(out / "episodes.jsonl")) == len(full["episodes"])
    assert _same_rows(json.loads((out / "episodes.json").read_text()),
                      json.loads((full["out"] / "episodes.json").read_text()))
    assert _tables((out / "TABLES.md").read_text()) == _tables(full["markdown"])
