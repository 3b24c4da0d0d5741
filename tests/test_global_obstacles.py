"""What a planner agent's global replans plan around (``global_obstacles``): the static map plus the
remembered standing obstacles by default, the whole dynamic layer with ``"all"``
(agents/route_planning.py, agents/costmap.py ``DynamicCostmap.standing_layer``)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from astarlab.agents import make_agent
from astarlab.envs.scenarios import standing_person


def _env():
    import astarlab  # noqa: F401  (registers AStarLab-v0)

    return gym.make("AStarLab-v0", scenario="crossing", max_episode_seconds=60.0)


def _cell_centres(cm) -> tuple[np.ndarray, np.ndarray]:
    """World x and y of every cell centre of the costmap's grid."""
    h, w = cm.stamp.shape
    rows, cols = np.mgrid[0:h, 0:w]
    return cm.origin[0] + (cols + 0.5) * cm.res, cm.origin[1] + (rows + 0.5) * cm.res


def _dense(path) -> np.ndarray:
    """The polyline sampled 50 times per segment."""
    path = np.asarray(path)
    return np.concatenate([np.linspace(a, b, 50) for a, b in zip(path[:-1], path[1:])])


def _disc_cells(cm, centres) -> np.ndarray:
    """Brute force: the cells whose centre lies within the costmap's person inflation of a centre."""
    x, y = _cell_centres(cm)
    out = np.zeros(x.shape, dtype=bool)
    for cx, cy in centres:
        out |= np.hypot(x - cx, y - cy) <= cm.inflation_radius
    return out


def _watch_standing_person(agent, env, seconds: float = 3.0):
    """A person standing at (0, 0) (standing route 0) 2 m ahead of the robot, inside the costmap's
    obstacle range: the agent's costmap watches it, the robot held still, until it is remembered as
    standing."""
    _, goal, humans = standing_person(0)
    obs, info = env.reset(seed=0, options={"start": (-2.0, 0.0, 0.0), "goal": goal, "humans": humans})
    agent.reset(obs, info)
    cm = agent._costmap
    for _ in range(round(seconds / env.unwrapped.config["dt"])):
        obs, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
        ranges = np.asarray(obs["lidar"], dtype=np.float64) * agent.lidar_range
        cm.update(info["pose"], ranges, agent.lidar_angles, agent.lidar_range, info["time"],
                  agent.lidar_min_range)
    return obs, info


def test_standing_layer_is_the_standing_discs():
    env = _env()
    agent = make_agent("improved_astar", env)
    _, info = _watch_standing_person(agent, env)
    cm = agent._costmap
    st = cm.standing
    assert len(st) == 1 and math.hypot(*st[0]) < 0.1  # the person at (0, 0), seen as standing
    layer = cm.standing_layer()
    ref = _disc_cells(cm, st)
    # the compiled stamp and the brute-force disc differ at most on cells whose centre lies on the rim
    assert (layer != ref).sum() <= 0.01 * ref.sum() and layer.sum() > 0
    assert not (layer & ~cm.dynamic(info["time"])).any()  # the dynamic layer stamps them too
    agent._costmap.clear()
    assert not agent._costmap.standing_layer().any()


@pytest.mark.parametrize("layer", ["standing", "all"])
def test_global_replan_plans_round_what_its_layer_holds(layer):
    """A band of walking-person marks (the dynamic layer only) across the straight route: a global
    replan drives through it with "standing" and round it with "all"; a standing person is planned
    round with both."""
    env = _env()
    agent = make_agent("improved_astar", env, global_obstacles=layer)
    obs, info = env.reset(seed=0, options={"start": (-4.0, 0.0, 0.0), "goal": (4.0, 0.0), "humans": []})
    agent.reset(obs, info)
    cm = agent._costmap
    t = float(info["time"])
    x, y = _cell_centres(cm)
    band = (np.abs(x) < 0.3) & (y < 1.5)
    cm.stamp[band] = t  # walking people's marks, fresh
    assert agent._global_plan(np.asarray(info["pose"]), t)
    path = np.asarray(agent.path)
    dense = _dense(path)
    through = (np.abs(dense[:, 0]) < 0.3) & (dense[:, 1] < 1.5)
    length = float(np.hypot(*np.diff(path, axis=0).T).sum())
    if layer == "standing":
        assert through.any() and length < 8.05
    else:
        assert not through.any() and length > 8.4  # round the band (straight: 8.0 m)

    agent = make_agent("improved_astar", env, global_obstacles=layer)
    _, info = _watch_standing_person(agent, env)
    assert agent._global_plan(np.asarray(info["pose"]), float(info["time"]))
    dense = _dense(agent.path)
    gap = np.hypot(dense[:, 0], dense[:, 1]).min()
    assert gap >= agent._costmap.inflation_radius - 2 * agent._costmap.res  # round the standing person


def test_global_obstacles_bad_value_is_named():
    with pytest.raises(ValueError, match="global_obstacles"):
        make_agent("improved_astar", _env(), global_obstacles="people")
