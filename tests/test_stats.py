"""The summary's intervals stay inside each metric's range (seeded percentile bootstrap), against
independent references: scipy's own bootstrap and Student-t interval, and a numpy transcription of
the percentile bootstrap."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from astarlab import evaluate as ev
from astarlab.evaluation.stats import BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED


def _numpy_percentile_bootstrap(x, confidence=0.95):
    """The percentile bootstrap by hand: resample with replacement, take the means' quantiles."""
    x = np.asarray(x, float)
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    idx = rng.integers(0, len(x), size=(BOOTSTRAP_RESAMPLES, len(x)))
    means = x[idx].mean(axis=1)
    a = (1 - confidence) / 2
    return np.quantile(means, a), np.quantile(means, 1 - a)


@pytest.mark.parametrize(
    "values",
    [
        [0.01, 0.02, 0.5],  # a minimum distance, n = 3: the t-interval's lower end is negative
        [0.0, 0.0, 1.0],  # SPL: t-interval leaves [0, 1] on both sides
        [1.0, 1.0, 0.9],  # SPL near the top
        [0, 0, 7],  # a count
    ],
)
def test_bootstrap_interval_stays_in_the_observed_range_where_the_t_interval_does_not(values):
    m, lo, hi = ev.bootstrap_ci(values)
    assert m == pytest.approx(np.mean(values))
    assert min(values) <= lo <= m <= hi <= max(values)
    _, t_lo, t_hi = ev.mean_ci(values)
    assert t_lo < min(values) or t_hi > max(values)  # the case the bootstrap exists for


def test_bootstrap_matches_scipy_and_a_numpy_transcription():
    x = [3.1, 4.7, 2.2, 5.9, 4.4, 3.8, 6.1]
    m, lo, hi = ev.bootstrap_ci(x)
    ref = stats.bootstrap((np.asarray(x),), np.mean, n_resamples=BOOTSTRAP_RESAMPLES, method="percentile",
                          rng=np.random.default_rng(BOOTSTRAP_SEED)).confidence_interval  # fmt: skip
    assert (lo, hi) == pytest.approx((ref.low, ref.high), rel=1e-12)
    np_lo, np_hi = _numpy_percentile_bootstrap(x)
    # a different resampling stream: agreement to Monte-Carlo precision
    assert lo == pytest.approx(np_lo, abs=0.08) and hi == pytest.approx(np_hi, abs=0.08)
    assert ev.bootstrap_ci(x) == (m, lo, hi)  # seeded: the same interval every time


def test_bootstrap_degenerate_inputs():
    assert ev.bootstrap_ci([2.5] * 4) == (2.5, 2.5, 2.5)
    m, lo, hi = ev.bootstrap_ci([4.0, None, math.nan, math.inf])
    assert m == 4.0 and math.isnan(lo) and math.isnan(hi)
    assert all(math.isnan(v) for v in ev.bootstrap_ci([]))


def test_mean_ci_t_interval_matches_scipy_for_an_unbounded_quantity():
    x = [-1.3, 0.4, 2.2]
    m, lo, hi = ev.mean_ci(x)
    ref = stats.t.interval(0.95, len(x) - 1, loc=np.mean(x), scale=stats.sem(x))
    assert m == pytest.approx(np.mean(x)) and (lo, hi) == pytest.approx(ref, rel=1e-12)


def test_summary_intervals_of_three_episodes_stay_inside_every_metric_range():
    rows = [
        {"agent": "a", "episode": i, "outcome": "success", "path_length_m": p, "time_to_goal_s": t,
         "turns": k, "turning_deg": d, "spl": s, "min_person_dist_m": mp, "min_obstacle_dist_m": mo,
         "time_near_person_s": tn, "planning_time_s": pt, "replans": rp, "step_wall_ms": sw}
        for i, (p, t, k, d, s, mp, mo, tn, pt, rp, sw) in enumerate([
            (5.0, 10.0, 0, 0.0, 1.0, 0.01, 0.02, 0.0, 0.001, 0, 0.5),
            (5.1, 10.2, 0, 5.0, 0.98, 0.02, 0.03, 0.0, 0.001, 0, 0.6),
            (9.0, 30.0, 6, 400.0, 0.2, 0.9, 0.6, 4.0, 0.2, 5, 9.0),
        ])
    ]  # fmt: skip
    r = ev.summarize(rows).rows[0]
    keys = ("time_to_goal_s", "path_length_m", "turns", "turning_deg", "min_obstacle_dist_m",
            "min_person_dist_m", "time_near_person_s", "spl", "planning_ms", "replans", "step_wall_ms")
    for key in keys:
        lo, hi = r[key + "_lo"], r[key + "_hi"]
        assert 0.0 <= lo <= r[key] <= hi, key
    assert r["spl_hi"] <= 1.0
    assert r["min_person_dist_m_lo"] >= 0.01 and r["min_obstacle_dist_m_lo"] >= 0.02
