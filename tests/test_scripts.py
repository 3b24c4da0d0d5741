"""The scripts outside the library (``scripts/``) run from the repo root and do what they say."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_planner_demo_writes_its_figure(tmp_path):
    out = tmp_path / "demo.png"
    cmd = [sys.executable, str(ROOT / "scripts" / "planner_demo.py"), "--out", str(out)]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert res.returncode == 0, res.stderr
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert "improved A*" in res.stdout and "Theta*" in res.stdout


def test_scripts_are_not_part_of_the_library():
    import astarlab.planners

    assert not (Path(astarlab.planners.__file__).parent / "demo.py").exists()
