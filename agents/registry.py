"""``make_agent(name, env, **params)``: every AStarLab policy by name.

=================  ==========================================================
name               agent
=================  ==========================================================
``improved_astar``  :class:`~astarlab.agents.planner_agent.PlannerAgent`, ``method="improved"``
``astar``           the same with ``method="astar"``
``theta_star``      the same with ``method="theta_star"``
``apf``             :class:`~astarlab.agents.apf.APFAgent` (Khatib's potential field)
``orca``            :class:`~astarlab.agents.orca.OrcaAgent` (CrowdNav's ORCA baseline on tracked people)
``random``          :class:`~astarlab.agents.base.RandomAgent`
``ppo``             :class:`~astarlab.agents.rl.PPOAgent`: the shipped PPO checkpoint, or ``path=``
``sac``             :class:`~astarlab.agents.rl.SACAgent`: a SAC model, ``path=`` required
``sb3``             :class:`~astarlab.agents.rl.AnySB3Agent`: any SB3 / sb3_contrib model,
                    ``path=model.zip`` (algorithm read from the zip, or ``algo=td3``), its
                    VecNormalize statistics when present
=================  ==========================================================

The RL agents live in :mod:`astarlab.agents.rl` (imported lazily; the ``rl`` extra). It provides
either ``make_rl_agent(name, env, **params)`` or the classes named in ``_RL`` (constructed as
``cls(env, **params)``). When the module is absent (or its dependencies are), ``make_agent("ppo",
...)`` raises an ``ImportError`` that says so.
"""

from __future__ import annotations

import importlib

__all__ = ["AGENT_NAMES", "agent_defaults", "agent_params", "make_agent"]

# name -> (module, class, parameters fixed by the name)
_BUILTIN = {
    "improved_astar": ("astarlab.agents.planner_agent", "PlannerAgent", {"method": "improved"}),
    "astar": ("astarlab.agents.planner_agent", "PlannerAgent", {"method": "astar"}),
    "theta_star": ("astarlab.agents.planner_agent", "PlannerAgent", {"method": "theta_star"}),
    "apf": ("astarlab.agents.apf", "APFAgent", {}),
    "orca": ("astarlab.agents.orca", "OrcaAgent", {}),
    "random": ("astarlab.agents.base", "RandomAgent", {}),
}
_RL = {"ppo": "PPOAgent", "sac": "SACAgent", "sb3": "AnySB3Agent"}

AGENT_NAMES = (*_BUILTIN, *_RL)


def _builtin_class(name: str):
    module, cls, _ = _BUILTIN[name]
    return getattr(importlib.import_module(module), cls)


def _rl_module(name: str):
    try:
        return importlib.import_module("astarlab.agents.rl")
    except ModuleNotFoundError as exc:
        if exc.name == "astarlab.agents.rl":
            raise ImportError(
                f"agent {name!r} is an RL agent loaded by astarlab.agents.rl, which this installation "
                f"does not have (agents/rl.py is missing)"
            ) from exc
        raise ImportError(
            f"agent {name!r} needs the RL extra: astarlab.agents.rl could not import {exc.name!r} "
            f"(pip install 'astarlab[rl]')"
        ) from exc


def agent_params(name: str) -> list[str]:
    """The parameters ``make_agent(name, ...)`` accepts (RL agents: as declared by the rl module)."""
    _check_name(name)
    if name in _BUILTIN:
        fixed = _BUILTIN[name][2]
        return sorted(set(_builtin_class(name).PARAMS) - set(fixed))
    mod = _rl_module(name)
    cls = getattr(mod, _RL[name], None)
    return sorted(getattr(cls, "PARAMS", {}))


def agent_defaults(name: str) -> dict:
    """The default value of every parameter :func:`agent_params` lists (RL agents: as declared)."""
    _check_name(name)
    if name in _BUILTIN:
        params = _builtin_class(name).PARAMS
    else:
        params = getattr(getattr(_rl_module(name), _RL[name], None), "PARAMS", {})
    return {k: params[k] for k in agent_params(name)}


def _check_name(name) -> None:
    if name not in AGENT_NAMES:
        raise ValueError(f"unknown agent {name!r}; valid agents: {list(AGENT_NAMES)}")


def make_agent(name: str, env, **params):
    """Build the agent ``name`` for ``env`` (a Gymnasium env or wrapper).

    Raises:
        ValueError: unknown name (the message lists the valid names) or unknown parameter (the
            message lists the valid parameters).
        ImportError: an RL agent whose module or dependencies are missing.
    """
    _check_name(name)
    if name in _BUILTIN:
        cls = _builtin_class(name)
        fixed = _BUILTIN[name][2]
        clash = sorted(set(params) & set(fixed))
        if clash:
            raise ValueError(
                f"parameter(s) {clash} of agent {name!r} are fixed by its name; valid parameters: "
                f"{agent_params(name)}"
            )
        unknown = sorted(set(params) - set(cls.PARAMS))
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {unknown} for agent {name!r}; valid parameters: {agent_params(name)}"
            )
        agent = cls(env, **fixed, **params)
        agent.name = name
        return agent
    mod = _rl_module(name)
    factory = getattr(mod, "make_rl_agent", None)
    if factory is not None:
        return factory(name, env, **params)
    cls = getattr(mod, _RL[name], None)
    if cls is None:
        raise ImportError(f"astarlab.agents.rl defines neither make_rl_agent nor {_RL[name]}")
    return cls(env, **params)
