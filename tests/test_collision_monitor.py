"""The planner agents' collision monitor (agents/collision_monitor.py), their control-cycle modes,
and the agents package's module boundaries (no module imports another's private names)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from astarlab.agents import make_agent
from astarlab.agents.collision_monitor import DEFAULTS, CollisionMonitor, time_to_collision
from astarlab.agents.planner_agent import FOLLOW, HOLD, NO_PATH, PASS, PlannerAgent

RR, DT, RANGE = 0.2, 0.1, 5.0
ANGLES = np.linspace(-math.pi, math.pi, 360, endpoint=False)
POSE = np.array([1.0, 1.0, 0.0])
FREE = np.full(len(ANGLES), RANGE)  # no lidar hit


def _monitor(**params) -> CollisionMonitor:
    return CollisionMonitor(RR, DT, ANGLES, RANGE, **params)


def _ahead(*xy) -> np.ndarray:
    """World points at robot-frame offsets (POSE heads along +x)."""
    return POSE[:2] + np.asarray(xy, dtype=float).reshape(-1, 2)


def test_time_to_collision_on_a_straight_line():
    xr, yr = np.array([0.6]), np.array([0.0])
    # centre within 0.22 of x = 0.6 from x > 0.38: first at t = 0.8 on the 0.1 s grid, reported 0.7
    assert time_to_collision(xr, yr, 0.5, 0.0, 0.22, 1.2, DT) == pytest.approx(0.7)
    assert time_to_collision(xr, yr, 0.1, 0.0, 0.22, 1.2, DT) == math.inf


def test_approach_scales_the_command_on_the_same_arc():
    v, w = _monitor().filter(POSE, FREE, _ahead(0.6, 0.0), 0.5, 0.0)
    assert v == pytest.approx(0.5 * 0.7 / 1.2) and w == 0.0
    v, w = _monitor().filter(POSE, FREE, _ahead(0.0, 3.0), 0.5, 0.4)  # nothing on the arc
    assert (v, w) == (0.5, 0.4)


def test_stop_and_hard_stop():
    # moving stop_dist on would come within collision_margin of the person: stop
    v, _ = _monitor().filter(POSE, FREE, _ahead(0.26, 0.0), 0.3, 0.0)
    assert v == 0.0
    # a mapped hit (not in the unexplained points) that hard_stop_dist forward would touch
    ranges = FREE.copy()
    ranges[np.argmin(np.abs(ANGLES))] = 0.21
    v, w = _monitor().filter(POSE, ranges, np.zeros((0, 2)), 0.3, 0.1)
    assert (v, w) == (0.0, 0.1)
    v, _ = _monitor(hard_stop_dist=0.0).filter(POSE, ranges, np.zeros((0, 2)), 0.3, 0.1)
    assert v == 0.3


def test_back_off_needs_a_clear_rear_and_keeps_the_static_clearance():
    person = _ahead(0.22, 0.0)  # 2 cm from the robot's surface, in front
    assert _monitor().filter(POSE, FREE, person, 0.0, 0.3) == (-DEFAULTS["backoff_speed"], 0.0)
    assert _monitor(backoff_speed=0.0).filter(POSE, FREE, person, 0.0, 0.3) == (0.0, 0.3)
    # a command already backing away faster (an evasion dodge) is not slowed to the back-off speed
    assert _monitor().filter(POSE, FREE, person, -0.8, 0.5) == (-0.8, 0.5)
    slow = -0.5 * DEFAULTS["backoff_speed"]
    assert _monitor().filter(POSE, FREE, person, slow, 0.5) == (-DEFAULTS["backoff_speed"], 0.0)
    rear = FREE.copy()
    rear[np.argmin(np.abs(np.abs(ANGLES) - math.pi))] = 0.3  # 10 cm behind the robot's surface
    assert not _monitor().rear_clear(rear)
    assert _monitor().filter(POSE, rear, person, 0.0, 0.3) == (0.0, 0.3)
    # clearance growing along +x: backing off (towards -x) loses clearance, so it is refused ...
    res = 0.05
    field = 0.1 + 0.005 * np.tile(np.arange(60, dtype=float), (60, 1))
    m = _monitor()
    m.keep_clearance(field, (0.0, 0.0), res, 0.28)
    assert not m.backoff_keeps_clearance(POSE)
    assert m.filter(POSE, FREE, person, 0.0, 0.3) == (0.0, 0.3)
    # ... heading -x it gains clearance
    assert m.backoff_keeps_clearance(np.array([1.0, 1.0, math.pi]))


def test_a_back_off_goes_on_until_the_hysteresis_is_cleared():
    """Once backing off, the robot backs off until the person is backoff_trigger_dist +
    backoff_hysteresis away (a tracker that drives forward again at once would otherwise keep it
    in a limit cycle 5 cm from a standing person: lab seed 0, episode 98 of the 5-people runs)."""
    trig, hyst = DEFAULTS["backoff_trigger_dist"], DEFAULTS["backoff_hysteresis"]
    assert hyst > 0
    m = _monitor()
    x, gaps = 0.0, []
    for _ in range(40):  # the tracker always asks for 0.25 m/s forward; the person's surface 3 cm ahead
        gap = 0.23 - x - 0.2
        v, _ = m.filter(np.array([1.0 + x, 1.0, 0.0]), FREE, _ahead(0.23, 0.0), 0.25, 0.0)
        gaps.append((gap, v))
        x += v * DT
    first_release = next(i for i, (_, v) in enumerate(gaps) if v >= 0)
    assert first_release > 0 and gaps[0][0] < trig  # it started inside the trigger distance ...
    assert all(v < 0 for _, v in gaps[:first_release])  # ... backed off without a pause ...
    assert gaps[first_release][0] >= trig + hyst - 1e-9  # ... until past the hysteresis band
    assert gaps[first_release - 1][0] < trig + hyst
    # a fresh monitor (not backing off) does not start a back-off inside the hysteresis band
    assert _monitor().filter(POSE, FREE, _ahead(0.2 + trig + 0.5 * hyst, 0.0), 0.0, 0.3)[0] == 0.0
    # without hysteresis the back-off stops as soon as the trigger distance is reached
    m0 = _monitor(backoff_hysteresis=0.0)
    assert m0.filter(POSE, FREE, _ahead(0.2 + 0.5 * trig, 0.0), 0.0, 0.0)[0] < 0
    assert m0.filter(POSE, FREE, _ahead(0.2 + trig + 0.5 * hyst, 0.0), 0.0, 0.0)[0] == 0.0


def test_unknown_monitor_parameter_is_rejected():
    with pytest.raises(ValueError, match="unknown collision monitor"):
        _monitor(stop_distance=0.1)


def test_planner_agent_owns_a_monitor_with_its_parameters():
    import astarlab  # noqa: F401  (registers AStarLab-v0)

    assert set(DEFAULTS) <= set(PlannerAgent.PARAMS)
    assert {k: PlannerAgent.PARAMS[k] for k in DEFAULTS} == DEFAULTS
    assert set(PlannerAgent._COMMANDS) == {NO_PATH, FOLLOW, PASS, HOLD}
    env = gym.make("AStarLab-v0", scenario="lab", max_episode_seconds=5.0)
    agent = make_agent("astar", env, backoff_speed=0.2, stop_dist=0.07)
    obs, info = env.reset(seed=0)
    agent.reset(obs, info)
    assert isinstance(agent.monitor, CollisionMonitor)
    assert (agent.monitor.backoff_speed, agent.monitor.stop_dist) == (0.2, 0.07)
    assert agent.monitor.robot_radius == agent.robot_radius
    agent.act(obs, info)
    env.close()


def test_agents_modules_import_no_private_names_of_each_other():
    agents = Path(__file__).resolve().parents[1] / "agents"
    bad = []
    for path in sorted(agents.glob("*.py")):
        for i, line in enumerate(path.read_text().splitlines(), 1):
            if re.search(r"from \.\S* import .*\b_[a-z]", line) or re.search(r"\bimport \.\S*\._", line):
                bad.append(f"{path.name}:{i}: {line.strip()}")
    assert not bad, bad
