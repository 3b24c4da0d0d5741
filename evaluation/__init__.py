"""The evaluation harness behind :mod:`astarlab.evaluate` (``evaluate.py``, the front door and CLI).

Modules, each depending only on the ones above it:

* :mod:`~astarlab.evaluation.common` -- agent, scenario and outcome names, the per-episode columns,
  :class:`~astarlab.evaluation.common.EvaluationError` and small value helpers.
* :mod:`~astarlab.evaluation.metrics` -- trajectory metrics: length, turns, time near a person, SPL,
  the avoidance and detour windows, deviation, the geodesic optimum.
* :mod:`~astarlab.evaluation.table` -- :class:`~astarlab.evaluation.table.Table`.
* :mod:`~astarlab.evaluation.stats` -- confidence intervals and the per-agent summary.
* :mod:`~astarlab.evaluation.episodes` -- agent specs, environments and one recorded episode.
* :mod:`~astarlab.evaluation.report` -- result files and plots.
* :mod:`~astarlab.evaluation.journal` -- the run journal ``episodes.jsonl`` and ``--resume``.
* :mod:`~astarlab.evaluation.output` -- staged (all-or-nothing) writing of a run's files.
* :mod:`~astarlab.evaluation.pool` -- the fault-tolerant worker pool (dead workers, timeouts, signals).
* :mod:`~astarlab.evaluation.runner` -- input validation, warm-up, the episode runner and ``run``.
* :mod:`~astarlab.evaluation.suites` -- the quick and crowd suites.
* :mod:`~astarlab.evaluation.paper` -- the paper's published numbers and Tables 1-3.
* :mod:`~astarlab.evaluation.paper_suite` -- the paper suite's runs, figures, goals and ``TABLES.md``.

Importing the package imports none of its modules.
"""
