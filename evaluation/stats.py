"""Statistics: the mean with a Student-t or a percentile-bootstrap interval, proportions with a Wilson
interval, and the per-agent summary of a run (:func:`summarize`; columns in :data:`SUMMARY_HEADERS`).

The summary's metric intervals are seeded percentile bootstraps (:func:`bootstrap_ci`): the interval's
ends are means of resamples of the data, so they never leave the range of the observed values -- a
minimum distance, a count or a length never gets a negative bound and SPL stays in [0, 1], even with
three episodes (a Student-t interval there is wide enough to cross zero). The bootstrap is seeded, so
a summary is reproducible. :func:`mean_ci` keeps the Student-t interval for callers who want it."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .common import OUTCOMES, nan_float
from .table import Table


def mean_ci(values, confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean and two-sided Student-t confidence interval; non-finite values are dropped.

    Empty input gives NaNs; a single value gives ``(x, nan, nan)``; constant data ``(c, c, c)``.
    """
    from scipy import stats  # on use: scipy.stats takes a second to import

    x = np.asarray([v for v in values if v is not None], dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return (math.nan, math.nan, math.nan)
    m = float(np.mean(x))
    if n == 1:
        return (m, math.nan, math.nan)
    sd = float(np.std(x, ddof=1))
    if sd == 0.0:
        return (m, m, m)
    half = float(stats.t.ppf(0.5 + confidence / 2.0, n - 1)) * sd / math.sqrt(n)
    return (m, m - half, m + half)


#: Resamples and seed of the summary's bootstrap intervals (:func:`bootstrap_ci`).
BOOTSTRAP_RESAMPLES = 4999
BOOTSTRAP_SEED = 20240607


def bootstrap_ci(values, confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean and seeded percentile-bootstrap interval (``scipy.stats.bootstrap``, method ``percentile``,
    :data:`BOOTSTRAP_RESAMPLES` resamples, seed :data:`BOOTSTRAP_SEED`); non-finite values are dropped.

    The ends are quantiles of resampled means, hence inside ``[min(values), max(values)]`` and so inside
    any range the quantity has. Empty input gives NaNs; one value ``(x, nan, nan)``; constant data
    ``(c, c, c)``.
    """
    from scipy import stats  # on use: scipy.stats takes a second to import

    x = np.asarray([v for v in values if v is not None], dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return (math.nan, math.nan, math.nan)
    m = float(np.mean(x))
    if n == 1:
        return (m, math.nan, math.nan)
    if float(np.ptp(x)) == 0.0:
        return (m, m, m)
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    res = stats.bootstrap((x,), np.mean, confidence_level=confidence, n_resamples=BOOTSTRAP_RESAMPLES,
                          method="percentile", rng=rng)  # fmt: skip
    lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    lo_d, hi_d = float(np.min(x)), float(np.max(x))  # guard the last ulp of the resampled means
    return (m, min(max(lo, lo_d), m), max(min(hi, hi_d), m))


def wilson_ci(k: int, n: int, confidence: float = 0.95) -> tuple[float, float, float]:
    """A proportion ``k/n`` with its Wilson score interval (``n = 0`` gives NaNs)."""
    from scipy import stats  # on use: scipy.stats takes a second to import

    if n <= 0:
        return (math.nan, math.nan, math.nan)
    z = float(stats.norm.ppf(0.5 + confidence / 2.0))
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (p, max(0.0, centre - half), min(1.0, centre + half))


SUMMARY_HEADERS = {
    "agent": "agent",
    "episodes": "n",
    "success": "success",
    "collision_obstacle": "coll. obstacle",
    "collision_human": "coll. person",
    "timeout": "timeout",
    "error": "error",
    "time_to_goal_s": "time to goal [s]",
    "path_length_m": "path [m]",
    "turns": "turns",
    "turning_deg": "turning [°]",
    "min_obstacle_dist_m": "min obst. [m]",
    "min_person_dist_m": "min person [m]",
    "time_near_person_s": "<0.45 m [s]",
    "spl": "SPL",
    "planning_ms": "planning [ms]",
    "replans": "replans",
    "step_wall_ms": "step [ms]",
}
SUMMARY_FORMATS = {
    **{oc: ".2f" for oc in OUTCOMES}, "time_to_goal_s": ".1f", "path_length_m": ".2f", "turns": ".1f",
    "turning_deg": ".0f", "min_obstacle_dist_m": ".3f", "min_person_dist_m": ".3f",
    "time_near_person_s": ".1f", "spl": ".3f", "planning_ms": ".1f", "replans": ".1f", "step_wall_ms": ".2f",
}  # fmt: skip
_SUCCESS_METRICS = ("time_to_goal_s", "path_length_m", "turns", "turning_deg")
_ALL_METRICS = ("min_obstacle_dist_m", "min_person_dist_m", "time_near_person_s", "spl", "planning_ms",
                "replans", "step_wall_ms")  # fmt: skip


#: The range of each summarised quantity (its bootstrap interval stays inside it; see the module doc).
SUMMARY_BOUNDS = {
    k: (0.0, math.inf)
    for k in (
        "time_to_goal_s",
        "path_length_m",
        "turns",
        "turning_deg",
        "time_near_person_s",
        "planning_ms",
        "replans",
        "step_wall_ms",
    )
}
SUMMARY_BOUNDS["spl"] = (0.0, 1.0)


def summarize(episodes: Sequence[dict], agents: Sequence[str] | None = None) -> Table:
    """Per-agent summary of per-episode rows (see :mod:`astarlab.evaluate`'s docstring)."""
    if agents is None:
        agents = list(dict.fromkeys(r["agent"] for r in episodes))
    rows = []
    for a in agents:
        eps = [r for r in episodes if r["agent"] == a]
        n = len(eps)
        row: dict[str, Any] = {"agent": a, "episodes": n}
        for oc in OUTCOMES:
            p, lo, hi = wilson_ci(sum(r["outcome"] == oc for r in eps), n)
            row[oc], row[oc + "_lo"], row[oc + "_hi"] = p, lo, hi
        row["error"] = sum(r["outcome"] == "error" for r in eps)
        succ = [r for r in eps if r["outcome"] == "success"]
        ok = [r for r in eps if r["outcome"] != "error"]
        for key in _SUCCESS_METRICS + _ALL_METRICS:
            pool = succ if key in _SUCCESS_METRICS else ok
            if key == "planning_ms":
                vals = [nan_float(r.get("planning_time_s")) * 1000.0 for r in pool]
            else:
                vals = [nan_float(r.get(key)) for r in pool]
            m, lo, hi = bootstrap_ci(vals)
            row[key], row[key + "_lo"], row[key + "_hi"] = m, lo, hi
        rows.append(row)
    return Table(rows, list(SUMMARY_HEADERS), SUMMARY_HEADERS, title="per-agent summary (mean [95 % CI])",
                 formats=SUMMARY_FORMATS)  # fmt: skip

