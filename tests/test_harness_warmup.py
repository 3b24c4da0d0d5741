"""Kernels are compiled (or loaded from numba's cache) in each worker before anything is timed: a run on
an empty numba cache (every kernel compiled in the run) reports the same per-episode planning times as
the same run on the now-filled cache. This asserts the warm-up, not a speed: without it, the first
episode of the cold run would include seconds of compilation against milliseconds of planning."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _planning_times(out: Path, cache: Path) -> list[float]:
    env = {**os.environ, "MPLBACKEND": "Agg", "NUMBA_CACHE_DIR": str(cache)}
    cmd = [sys.executable, str(ROOT / "evaluate.py"), "--agents", "improved_astar", "--episodes", "3",
           "--humans", "0", "--out", str(out), "--no-progress", "--no-plots"]  # fmt: skip
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1200, env=env)
    assert res.returncode == 0, res.stderr
    with open(out / "episodes.csv") as f:
        return [float(r["planning_time_s"]) for r in csv.DictReader(f)]


@pytest.mark.slow  # compiles every kernel the agent and env use on an empty cache: ~1-2 min
def test_cold_and_warm_cache_runs_report_the_same_planning_times(tmp_path):
    cache = tmp_path / "numba_cache"
    cache.mkdir()
    cold = _planning_times(tmp_path / "cold", cache)  # an empty cache: everything compiles in this run
    assert any(cache.rglob("*.nbi")), "the run did not use the empty cache"
    warm = _planning_times(tmp_path / "warm", cache)
    assert len(cold) == len(warm) == 3 and min(cold) > 0 and min(warm) > 0
    # one-sided: a compile would make the cold run slower; a cold median below the warm one is noise
    # (sub-millisecond plans; a 0.5 lower bound failed a fresh-clone CI run that shared its 2 cores)
    ratio = float(np.median(cold)) / float(np.median(warm))
    assert ratio < 2.0, (cold, warm)
    assert max(cold) < 2.0 * max(warm) + 0.05, (cold, warm)  # no episode carries a compile (seconds)
