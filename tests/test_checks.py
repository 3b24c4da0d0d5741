"""The one numeric parameter check (astarlab.planners.checks, issue 12) and that the files it
replaced do not grow a hand-written copy again."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from astarlab.planners.checks import check_bool, check_choice, check_number

ROOT = Path(__file__).resolve().parents[1]
# the files whose hand-written checks check_number replaced
CHECKED_FILES = (
    "agents/planner_agent.py",
    "agents/costmap.py",
    "agents/controller.py",
    "agents/apf.py",
    "agents/stop_and_turn.py",
    "agents/collision_monitor.py",
    "agents/base.py",
    "agents/params.py",
    "agents/rl.py",
    "envs/config.py",
    "envs/world.py",
    "planners/search.py",
    "planners/cells.py",
    "planners/grid.py",
    "planners/_mapfiles.py",
    "planners/costmap.py",
)


# ---------------------------------------------------------------- valid values pass through
@pytest.mark.parametrize("value", [0, 0.0, 1, 2.5, 1e300, np.float64(0.3), np.float32(0.5), np.int64(7)])
def test_valid_numbers_pass_through_as_float(value):
    out = check_number("p", value, minimum=0)
    assert type(out) is float and out == float(value)


def test_no_bounds_accepts_negative_and_keeps_the_value():
    assert check_number("p", -3.25) == -3.25
    assert check_number("p", 5, maximum=5) == 5.0
    assert check_number("p", 0.0, minimum=0.0, maximum=1.0) == 0.0


@pytest.mark.parametrize("value", [1, 16, np.int32(3), 10**20])
def test_integers_pass_through_as_int(value):
    out = check_number("n", value, minimum=1, integer=True)
    assert type(out) is int and out == int(value)


# ---------------------------------------------------------------- rejections and their messages
@pytest.mark.parametrize(
    "value, shown",
    [
        (math.nan, "nan"),
        (math.inf, "inf"),
        (-math.inf, "-inf"),
        (np.float64("nan"), re.escape(repr(np.float64("nan")))),
        ("1.5", "'1.5'"),
        ("abc", "'abc'"),
        (None, "None"),
        (True, "True"),
        (False, "False"),
        (np.bool_(True), re.escape(repr(np.bool_(True)))),
        ([1.0], r"\[1\.0\]"),
        (np.array(1.0), r"array\(1\.\)"),
        (-0.1, "-0.1"),
        (-1, "-1"),
    ],
)
def test_rejected_values_name_parameter_expectation_and_value(value, shown):
    msg = rf"^parameter safety_margin must be a finite number >= 0, got {shown}$"
    with pytest.raises(ValueError, match=msg):
        check_number("parameter safety_margin", value, minimum=0)


def test_strict_and_maximum_messages():
    with pytest.raises(ValueError, match=r"^config 'dt' must be a finite number > 0, got 0$"):
        check_number("config 'dt'", 0, minimum=0, strict=True)
    assert check_number("config 'dt'", 1e-9, minimum=0, strict=True) == 1e-9
    with pytest.raises(ValueError, match=r"^w must be a finite number <= 1, got 1\.5$"):
        check_number("w", 1.5, maximum=1)
    with pytest.raises(ValueError, match=r"^w must be a finite number < 1, got 1$"):
        check_number("w", 1, maximum=1, strict=True)
    with pytest.raises(ValueError, match=r"^w must be a finite number in \[0, 1\], got -0\.5$"):
        check_number("w", -0.5, minimum=0, maximum=1)
    with pytest.raises(ValueError, match=r"^w must be a finite number in \(0, 1\), got 0$"):
        check_number("w", 0, minimum=0, maximum=1, strict=True)
    with pytest.raises(ValueError, match=r"^x must be a finite number, got nan$"):
        check_number("x", math.nan)


@pytest.mark.parametrize("value, shown", [(0, "0"), (2.5, "2.5"), (2.0, "2.0"), (True, "True"), ("3", "'3'")])
def test_integer_rejections(value, shown):
    with pytest.raises(ValueError, match=rf"^config 'lidar_beams' must be an integer >= 1, got {shown}$"):
        check_number("config 'lidar_beams'", value, minimum=1, integer=True)


# ---------------------------------------------------------------- flags and choices
@pytest.mark.parametrize("value", [0, 1, "yes", "true", None, 1.0])
def test_check_bool_takes_only_bools(value):
    msg = rf"^parameter local_replan must be a bool \(true or false\), got {re.escape(repr(value))}$"
    with pytest.raises(ValueError, match=msg):
        check_bool("parameter local_replan", value)
    assert check_bool("x", np.bool_(True)) is True and check_bool("x", False) is False


def test_check_choice_names_the_valid_values():
    assert check_choice("tracker", "stop_and_turn", ("pure_pursuit", "stop_and_turn")) == "stop_and_turn"
    for bad in ("carrot", None, 1, ["pure_pursuit"]):
        msg = (r"^tracker must be one of the valid trackers: \['pure_pursuit', 'stop_and_turn'\], "
               rf"got {re.escape(repr(bad))}$")
        with pytest.raises(ValueError, match=msg):
            check_choice("tracker", bad, ("pure_pursuit", "stop_and_turn"), what="trackers")


# ---------------------------------------------------------------- the callers use it
def test_callers_reject_bools_and_strings_with_the_helpers_message():
    from astarlab.agents.controller import RPPParams
    from astarlab.envs.config import default_config, validate_config

    expected = "RPP parameter lookahead_dist must be a finite number > 0, got "
    with pytest.raises(ValueError, match=expected + "True"):
        RPPParams(lookahead_dist=True)
    with pytest.raises(ValueError, match=expected + "'1.5'"):
        RPPParams(lookahead_dist="1.5")
    assert RPPParams(lookahead_dist=np.float32(0.5)).lookahead_dist == 0.5
    with pytest.raises(ValueError, match="config 'dt' must be a finite number > 0.0, got True"):
        validate_config({**default_config(), "dt": True})
    with pytest.raises(ValueError, match="config 'lidar_beams' must be an integer >= 1, got True"):
        validate_config({**default_config(), "lidar_beams": True})
    validate_config(default_config())


# ---------------------------------------------------------------- no hand-written copy left
_OLD_PATTERNS = (
    re.compile(r"isinstance\([^()]*,\s*\((?:int|float)\b[^()]*\)\)\s*or\s*not\s+math\.isfinite"),
    re.compile(r"not\s+math\.isfinite\(\s*(?:float\()?\s*\w+\s*\)?\s*\)\s*or\s+\w+\s*<"),
    re.compile(r"must be (?:a )?finite(?: number| and)"),
    re.compile(r"must be a number, got"),
    re.compile(r"def _is_num\b"),
)


def _hand_written_checks(source: str) -> list[str]:
    return [m.group(0) for pat in _OLD_PATTERNS for m in pat.finditer(source)]


@pytest.mark.parametrize("rel", CHECKED_FILES)
def test_no_hand_written_number_check_left(rel):
    found = _hand_written_checks((ROOT / rel).read_text(encoding="utf-8"))
    assert not found, f"{rel} checks a number by hand; use astarlab.planners.checks.check_number: {found}"


@pytest.mark.parametrize(
    "snippet",
    [
        'if not isinstance(val, (int, float)) or not math.isfinite(val) or val < 0:\n'
        '    raise ValueError(f"parameter {key} must be a finite number >= 0, got {val!r}")\n',
        'if not math.isfinite(val) or val < 0:\n'
        '    raise ValueError(f"RPP parameter {f.name} must be finite and >= 0, got {val!r}")\n',
        'if not _is_num(v) or not math.isfinite(float(v)):\n'
        '    raise ValueError(f"config {key!r} must be a finite number, got {v!r}")\n',
    ],
)
def test_the_pattern_check_can_fail(snippet):
    assert _hand_written_checks(snippet)


def test_the_pattern_check_ignores_legitimate_finiteness_tests():
    assert not _hand_written_checks("if self.alpha > 0 and dt > 0 and math.isfinite(self.alpha):\n")
    assert not _hand_written_checks('raise ValueError("path points must be finite")\n')
