"""``astarlab.planners.geometry.wrap_angle``: the project's one angle-wrapping rule."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from astarlab.planners.geometry import wrap_angle

ROOT = Path(__file__).resolve().parents[1]


def test_wrap_angle_matches_an_independent_reference():
    rng = np.random.default_rng(0)
    a = np.concatenate([rng.uniform(-50, 50, 5000), np.arange(-8, 9) * math.pi, [0.0, 1e-12, -1e-12]])
    w = wrap_angle(a)
    assert w.dtype == np.float64 and np.all(w >= -math.pi) and np.all(w < math.pi)
    ref = np.arctan2(np.sin(a), np.cos(a))  # in (-pi, pi]; the same angle
    assert np.allclose(np.cos(w), np.cos(ref)) and np.allclose(np.sin(w), np.sin(ref), atol=1e-9)
    for x, y in zip(a[:200], w[:200]):  # scalars wrap exactly like the array elements
        assert wrap_angle(float(x)) == y and isinstance(wrap_angle(float(x)), float)
    assert wrap_angle(math.pi) == -math.pi and wrap_angle(3) == 3.0
    assert abs(wrap_angle(4) - (4 - 2 * math.pi)) < 1e-12
    assert wrap_angle([0.5, 7.0]).shape == (2,)


def test_no_module_wraps_angles_by_itself():
    pattern = re.compile(r"%\s*\(?\s*2(\.0)?\s*\*\s*(math|np)\.pi\s*\)?\s*-\s*(math|np)\.pi")
    hits = []
    for folder in ("planners", "envs", "agents", "evaluation"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.name == "geometry.py":
                continue
            for i, line in enumerate(path.read_text().splitlines(), 1):
                if pattern.search(line):
                    hits.append(f"{path.relative_to(ROOT)}:{i}: {line.strip()}")
    assert not hits, "use astarlab.planners.geometry.wrap_angle:\n" + "\n".join(hits)
