"""The quick and crowd suites: the default agents on 20 lab episodes with 5 (or 10, unreactive) people.

Both are read from their shipped suite files, ``suite_files/quick.yaml`` and ``suite_files/crowd.yaml``
(:mod:`~astarlab.evaluation.suite_file`); :data:`QUICK` and :data:`CROWD` hold their runs' arguments."""

from __future__ import annotations

from .runner import run
from .suite_file import builtin_suite
from .table import Table

QUICK = builtin_suite("quick")
CROWD = builtin_suite("crowd")


def suite_quick(seed: int = 0, workers: int = 2, out=None, **kw) -> Table:
    """5 agents x 20 lab episodes with 5 people (the ``make demo`` job)."""
    params = {**QUICK, "skip_unavailable": "agents" not in kw, **kw}
    return run(seed=seed, workers=workers, out=out, suite="quick", **params)


def suite_crowd(seed: int = 0, workers: int = 2, out=None, **kw) -> Table:
    """5 agents x 20 lab episodes with 10 people who do not react to the robot."""
    params = {**CROWD, "skip_unavailable": "agents" not in kw, **kw}
    return run(seed=seed, workers=workers, out=out, suite="crowd", **params)

