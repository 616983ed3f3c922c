"""Statistics over seeds: the mean and Student t interval, its coverage, and runs that reached no value."""

import math

import numpy as np
import pytest
from scipy import stats

from drake_vsadmit.analysis.statistics import summarize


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
