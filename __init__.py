"""AStarLab: grid path planning lab for mobile robots.

The front door of the package. Importing it is cheap: it records the version and
registers the Gymnasium environment ``AStarLab-v0`` (the entry point is a string,
so pymunk and numba load only when an environment is made).

Make it with the qualified id, which works in any process -- Gymnasium imports the
module before ``:`` itself, so ``SubprocVecEnv`` workers, notebooks and ``python -c``
need no ``import astarlab`` (Gymnasium 1.x loads no plugin entry points)::

    env = gym.make("astarlab:AStarLab-v0", scenario="lab", num_humans=5)

The short form ``gym.make("AStarLab-v0")`` works in a process that has run
``import astarlab`` (a spawned worker has not).

Subpackages:

* :mod:`astarlab.planners` -- occupancy grids, A*, the paper's Bresenham line of
  sight and loop iterative optimization, Theta*.
* :mod:`astarlab.envs` -- the pymunk robot lab served as ``AStarLab-v0``.
* :mod:`astarlab.agents` -- the improved A* policy, baselines and RL agents.
* :mod:`astarlab.evaluate` -- the evaluation harness (``evaluate.py``).
"""

from __future__ import annotations

__version__ = "0.1.0"

ENV_ID = "AStarLab-v0"  # the registered id
QUALIFIED_ENV_ID = f"astarlab:{ENV_ID}"  # what to pass to gym.make / make_vec_env anywhere


def _register() -> None:
    import gymnasium as gym

    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="astarlab.envs.env:AStarLabEnv")


_register()

__all__ = ["ENV_ID", "QUALIFIED_ENV_ID", "__version__"]
