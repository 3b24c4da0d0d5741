"""AStarLab-v0's bad inputs (issue 13): each raises ``ValueError`` naming the key and what was expected.

Make-time config values, the ``social_force`` overrides (checked at make time, not at the
first reset), and the ``humans`` reset option (a dict of HumanSpec fields, waypoints inside
the map). A ``min_goal_distance`` no part of the map allows warns instead of being shrunk
in silence.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from astarlab.envs import AStarLabEnv, HumanSpec

MAKE_CASES = [
    (
        {"social_force": {"a_human": "x"}},
        r"config 'social_force': social force parameter 'a_human' must be a finite",
    ),
    ({"social_force": {"a_human": -1.0}}, r"'a_human' must be a finite number >= 0, got -1.0"),
    ({"social_force": {"tau": 0.0}}, r"'tau' must be a finite number > 0, got 0.0"),
    ({"social_force": {"phi": float("nan")}}, r"'phi' must be a finite number, got nan"),
    (
        {"social_force": {"bogus": 1}},
        r"config 'social_force': unknown social force parameter\(s\) \['bogus'\]",
    ),
    ({"social_force": 3}, r"config 'social_force' must be None, a dict or SocialForceParams, got 3"),
    ({"social_force": {"robot_slow_distance": 0.1}}, r"robot_slow_distance \(0.1\) must exceed"),
    ({"human_speed": "fast"}, r"config 'human_speed' must be a \(low, high\) pair"),
    ({"humans_react_to_robot": 1}, r"config 'humans_react_to_robot' must be a bool, got 1"),
    ({"num_humans": 2.0}, r"config 'num_humans' must be an integer >= 0, got 2.0"),
    ({"dt": 10.0}, r"'v_max' \* 'dt' / 'substeps' must be < 'robot_radius'"),
]


@pytest.mark.parametrize("kwargs, match", MAKE_CASES)
def test_bad_make_values_name_the_key(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AStarLabEnv(**kwargs)


@pytest.mark.parametrize("config", [[1], "lab", ("scenario", "lab")])
def test_config_must_be_a_dict(config):
    with pytest.raises(ValueError, match="config must be a dict of config keys"):
        AStarLabEnv(config)


SPEED = r"HumanSpec.speed \(m/s\) must be a finite number in \[0, 10.0\],"
ROUTE = [[-1.46, -0.76], [1.0, 1.0]]  # free lab points
HUMAN_CASES = [
    (
        {"route": ROUTE},
        r"'humans'\[0\]: .*missing 1 required positional argument: 'speed'.*fields: route, speed",
    ),
    ({"rout": ROUTE, "speed": 1.0}, r"'humans'\[0\]: .*unexpected keyword argument 'rout'"),
    (
        {"route": "x", "speed": 1.0},
        r"'humans'\[0\]: HumanSpec.route must be a \(K, 2\) array of waypoints, got 'x'",
    ),
    ({"route": [[0, 0, 0]], "speed": 1.0}, r"HumanSpec.route must be a \(K, 2\) array.*shape \(1, 3\)"),
    ({"route": [[np.nan, 0.0]], "speed": 1.0}, r"HumanSpec.route holds a non-finite waypoint"),
    ({"route": ROUTE, "speed": "fast"}, SPEED + r" got 'fast'"),
    ({"route": ROUTE, "speed": -1.0}, SPEED + r" got -1.0"),
    (
        {"route": ROUTE, "speed": 1.0, "loop": "yes"},
        r"HumanSpec.loop must be a bool \(true or false\), got 'yes'",
    ),
    (
        {"route": ROUTE, "speed": 1.0, "start_delay": "x"},
        r"HumanSpec.start_delay \(s\) must be a finite number >= 0",
    ),
    ({"route": ROUTE, "speed": 1.0, "behaviour": "dance"}, r"HumanSpec.behaviour must be one of"),
    (
        {"route": [[100.0, 100.0]], "speed": 1.0},
        r"'humans'\[0\]: waypoint \(100.0, 100.0\) lies outside the map",
    ),
    (
        {"route": [[-1.46, -0.76], [1.0, -40.0]], "speed": 1.0},
        r"waypoint \(1.0, -40.0\) lies outside the map",
    ),
]


@pytest.mark.parametrize("spec, match", HUMAN_CASES)
def test_bad_humans_reset_option_names_the_person_and_field(spec, match):
    env = AStarLabEnv(num_humans=0)
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options={"humans": [spec]})
    _, info = env.reset(seed=0, options={"humans": [{"route": ROUTE, "speed": 1.0}]})  # a good one works
    assert info["num_humans"] == 1


def test_human_spec_fields_are_checked_directly():
    with pytest.raises(ValueError, match="HumanSpec.loop must be a bool"):
        HumanSpec(ROUTE, 1.0, "random", loop=1)
    h = HumanSpec(ROUTE, np.float32(1.5), "random", loop=np.bool_(False), start_delay=2)
    assert (h.speed, h.loop, h.start_delay) == (1.5, False, 2.0) and type(h.loop) is bool


def test_an_unreachable_min_goal_distance_warns():
    env = AStarLabEnv(min_goal_distance=1e3, num_humans=0)
    with pytest.warns(
        UserWarning,
        match=r"min_goal_distance=1000 m exceeds the robot's part of the map \(its free cells span",
    ):
        _, info = env.reset(seed=0)
    assert info["outcome"] == "running"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        AStarLabEnv(num_humans=0).reset(seed=0)  # the default 3 m fits the lab
