"""Agents: every policy the evaluation harness scores on the same episodes.

* ``improved_astar`` / ``astar`` / ``theta_star`` -- :class:`~astarlab.agents.planner_agent.PlannerAgent`
  (plan on the inflated static map, regulated pure pursuit, replanning around people).
* ``apf`` -- :class:`~astarlab.agents.apf.APFAgent` (Khatib's potential field).
* ``random`` -- :class:`~astarlab.agents.base.RandomAgent`.
* ``ppo`` / ``sac`` / ``sb3`` (any Stable-Baselines3 model, ``path=model.zip``) -- loaded by
  :mod:`astarlab.agents.rl` (lazily; the RL extra).

Build any of them with :func:`make_agent`. Agents use only the static map, the localized pose,
the lidar, the odometry and the goal -- never the simulator's human states.
"""

from .base import Agent, RandomAgent
from .registry import AGENT_NAMES, agent_params, make_agent

__all__ = ["AGENT_NAMES", "Agent", "RandomAgent", "agent_params", "make_agent"]
