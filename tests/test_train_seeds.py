"""train.py --seeds: one ordinary run per seed (locally or as Ray tasks) and the learning curve across
seeds, checked against the runs' own evaluations.csv by hand."""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy import stats

from astarlab.agents import train, train_seeds

pytest.importorskip("stable_baselines3")

FAST = ["--timesteps", "256", "--n-envs", "1", "--vec-env", "dummy", "--humans", "0",
        "--n-steps", "128", "--batch-size", "64", "--n-epochs", "1", "--eval-freq", "128",
        "--eval-episodes", "2", "--heldout-episodes", "0", "--checkpoint-freq", "0", "--no-progress",
        "--config", "max_episode_seconds=3", "--config", "lidar_beams=36"]  # fmt: skip


def _csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
@pytest.mark.skipif(not train_seeds.importlib.util.find_spec("ray"), reason="Ray is not installed")
def test_two_seeds_as_ray_tasks_and_their_learning_curve(tmp_path, monkeypatch):
    """The local Ray the run starts lives in a loopback-only network namespace (binds 127.0.0.1 only)
    and stops with the run."""
    from astarlab.evaluation.ray_cluster import loopback_only

    out = tmp_path / "runs"
    cmd, reason = loopback_only([sys.executable, "-m", "astarlab.agents.train", "--seeds", "0", "1",
                                 "--backend", "ray", "--out", out, *FAST])
    if cmd is None:
        pytest.skip(f"no loopback-only namespace for the test's Ray: {reason}")
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=900,
                         env={**os.environ, "RAY_USAGE_STATS_ENABLED": "0"})
    assert res.returncode == 0, res.stderr[-3000:]
    runs = [_csv(out / f"seed{s}" / "evaluations.csv") for s in (0, 1)]
    for s in (0, 1):
        assert (out / f"seed{s}" / "model.zip").is_file() and (out / f"seed{s}" / "TRAINING.txt").is_file()
    curve = _csv(out / "learning_curve.csv")
    assert [int(r["timesteps"]) for r in curve] == [int(r["timesteps"]) for r in runs[0]] != []
    for k, row in enumerate(curve):
        succ = [float(run[k]["success_rate"]) for run in runs]
        rew = [float(run[k]["mean_reward"]) for run in runs]
        assert float(row["mean_success_rate"]) == pytest.approx(np.mean(succ))
        assert float(row["mean_reward"]) == pytest.approx(np.mean(rew))
        half = stats.t.ppf(0.975, 1) * np.std(rew, ddof=1) / math.sqrt(2)
        assert float(row["reward_ci_high"]) == pytest.approx(np.mean(rew) + half)
        assert int(row["seeds"]) == 2
    assert (out / "learning_curve.png").stat().st_size > 1000


def test_bad_seed_options_are_named(tmp_path):
    with pytest.raises(SystemExit, match="either --seed or --seeds"):
        train.main(["--seeds", "0", "1", "--seed", "3", "--out", str(tmp_path)])
    with pytest.raises(SystemExit, match="distinct"):
        train.main(["--seeds", "0", "0", "--out", str(tmp_path)])
    with pytest.raises(SystemExit, match="--ray-address needs --backend ray"):
        train.main(["--seeds", "0", "--ray-address", "127.0.0.1:1", "--out", str(tmp_path)])


def test_the_curve_of_one_seed_has_no_interval(tmp_path):
    (tmp_path / "seed4").mkdir()
    (tmp_path / "seed4" / "evaluations.csv").write_text("timesteps,mean_reward,success_rate\n128,-2.5,0.5\n")
    rows = train_seeds.aggregate(tmp_path, [4])
    assert rows[0]["mean_reward"] == -2.5 and math.isnan(rows[0]["reward_ci_low"])
    assert _csv(tmp_path / "learning_curve.csv")[0]["reward_ci_low"] == ""
