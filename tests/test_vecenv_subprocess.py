"""``astarlab:AStarLab-v0`` works in any process (issue 14, item 1).

A notebook or ``python -c`` that builds ``make_vec_env(..., vec_env_cls=SubprocVecEnv)`` never imports
astarlab in its spawned/forkserver workers, and Gymnasium 1.x loads no plugin entry points, so the short id
``AStarLab-v0`` is unknown there. The qualified id makes Gymnasium import ``astarlab`` itself. Each case runs
in a fresh interpreter (``sys.executable -c``) from a folder outside the repo whose code never imports
astarlab; the short-id case shows the test can fail.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
pytestmark = pytest.mark.slow  # three fresh interpreters that import torch: ~30 s each

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import sys
import numpy as np
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

env_id, method = sys.argv[1], sys.argv[2]
venv = make_vec_env(env_id, n_envs=2, seed=3, vec_env_cls=SubprocVecEnv,
                    env_kwargs={"num_humans": 1, "lidar_beams": 36},
                    vec_env_kwargs={"start_method": method})
obs = venv.reset()
print("LIDAR", obs["lidar"].shape)
for _ in range(5):
    obs, rew, done, infos = venv.step(np.zeros((2, 2), dtype=np.float32))
print("STEPPED", rew.shape, sorted(infos[0])[:3])
print("POSES", [round(float(v), 6) for i in infos for v in i["pose"]])
print("PARENT_IMPORTED_ASTARLAB", "astarlab" in sys.modules)
venv.close()
"""


def _run(env_id: str, method: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", CHILD, env_id, method],
        cwd=cwd, capture_output=True, text=True, timeout=300,
    )


@pytest.mark.parametrize("method", ["spawn", "forkserver"])
def test_qualified_id_builds_a_subproc_vec_env_in_a_fresh_interpreter(method, tmp_path):
    assert "import astarlab" not in CHILD
    out = _run("astarlab:AStarLab-v0", method, tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    lines = dict(line.split(" ", 1) for line in out.stdout.splitlines() if " " in line)
    assert lines["LIDAR"] == "(2, 36)"
    assert lines["STEPPED"].startswith("(2,)")
    poses = [float(v) for v in lines["POSES"].strip("[]").split(",")]
    assert len(poses) == 6 and poses[:3] != poses[3:]  # two envs, seeded 3 and 4: two different starts
    # the parent only unpickled the spaces: the workers did the importing
    assert lines["PARENT_IMPORTED_ASTARLAB"] == "False"


def test_short_id_fails_in_workers_that_never_imported_astarlab(tmp_path):
    out = _run("AStarLab-v0", "spawn", tmp_path)
    assert out.returncode != 0
    assert "NameNotFound" in out.stderr and "AStarLab" in out.stderr, out.stderr[-3000:]
