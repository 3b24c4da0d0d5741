"""The quick and crowd suites: the default agents on 20 lab episodes with 5 (or 10, unreactive) people."""

from __future__ import annotations

from .common import DEFAULT_AGENTS
from .runner import run
from .table import Table

QUICK = dict(agents=DEFAULT_AGENTS, scenario="lab", episodes=20, humans=5)
CROWD = dict(agents=DEFAULT_AGENTS, scenario="lab", episodes=20, humans=10,
             config={"humans_react_to_robot": False})  # fmt: skip


def suite_quick(seed: int = 0, workers: int = 2, out=None, **kw) -> Table:
    """5 agents x 20 lab episodes with 5 people (the ``make demo`` job)."""
    params = {**QUICK, "skip_unavailable": "agents" not in kw, **kw}
    return run(seed=seed, workers=workers, out=out, suite="quick", **params)


def suite_crowd(seed: int = 0, workers: int = 2, out=None, **kw) -> Table:
    """5 agents x 20 lab episodes with 10 people who do not react to the robot."""
    params = {**CROWD, "skip_unavailable": "agents" not in kw, **kw}
    return run(seed=seed, workers=workers, out=out, suite="crowd", **params)

