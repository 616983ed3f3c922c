"""Statistics over seeds: the mean and Student t interval, its coverage, and runs that reached no value."""

import math

import numpy as np
import pytest
from scipy import stats

from drake_vsadmit.analysis.statistics import improvement_interval, summarize


def test_summary_is_mean_and_student_t_interval():
    x = [1.0, 2.0, 4.0, 7.0]
    s = summarize(x)
    half = stats.t.ppf(0.975, 3) * np.std(x, ddof=1) / 2.0
    assert s.mean == pytest.approx(3.5) and s.n == 4
    assert (s.low, s.high) == pytest.approx((3.5 - half, 3.5 + half))


def test_summary_covers_the_true_mean_95_percent_of_the_time():
    rng = np.random.default_rng(0)
    trials, n = 2000, 6
    covered = sum(s.low <= 1.0 <= s.high for s in (summarize(list(rng.normal(1.0, 0.3, n))) for _ in range(trials)))
    # Binomial(2000, 0.95): 5 standard deviations are ±0.024.
    assert abs(covered / trials - 0.95) < 5 * math.sqrt(0.95 * 0.05 / trials)


def test_summary_counts_out_runs_that_did_not_reach_the_criterion():
    s = summarize([1.0, math.nan, 3.0])
    assert s.n == 2 and s.mean == 2.0 and len(s.values) == 3
    none = summarize([math.nan, math.nan])
    assert none.n == 0 and none.text() == "not reached"
    assert summarize([]).text() == "n/a"


def test_improvement_interval_covers_the_true_improvement_95_percent_of_the_time():
    # Ten runs each of an error of mean 0.017 against one of mean 0.033 (sd 20 % and 15 %): I = 1 - 17/33.
    rng = np.random.default_rng(3)
    true = 1.0 - 0.017 / 0.033
    trials, hits = 2000, 0
    for _ in range(trials):
        a = rng.normal(0.017, 0.2 * 0.017, 10)
        b = rng.normal(0.033, 0.15 * 0.033, 10)
        g = improvement_interval(list(a), list(b))
        assert g.n == 10 and g.low < g.mean < g.high
        hits += g.low <= true <= g.high
    assert 0.93 <= hits / trials <= 0.97


def test_improvement_interval_of_single_runs_is_a_point_and_nan_runs_are_counted_out():
    g = improvement_interval([1.0], [4.0])
    assert (g.mean, g.low, g.high, g.n) == (0.75, 0.75, 0.75, 1)
    assert improvement_interval([1.0, math.nan, 1.2], [4.0, 4.4]).n == 2
    assert improvement_interval([], [4.0]).n == 0 and math.isnan(improvement_interval([1.0], [0.0]).mean)
