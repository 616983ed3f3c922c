"""Statistics over seeds: the mean and 95 % confidence interval (Student t) of one metric over several runs.

The paper suite's report and claims, the studies and the sweep figures summarise their runs with
:func:`summarize`; runs that never reached a criterion (a NaN metric, e.g. never converged) are counted out of
the interval and kept in :attr:`Summary.values`, so that "not reached" can be told from "not run".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats


@dataclass
class Summary:
    """Mean and 95 % confidence interval (Student t) of one metric over n runs."""

    mean: float
    low: float
    high: float
    n: int
    values: list[float] = field(default_factory=list)

    def text(self, fmt: str = "{:.3g}") -> str:
        if self.n == 0 and self.values:
            return "not reached"  # the runs exist but none reached the criterion (e.g. never converged)
        if self.n == 0 or not math.isfinite(self.mean):
            return "n/a"
        if self.n == 1:
            return fmt.format(self.mean)
        return f"{fmt.format(self.mean)} [{fmt.format(self.low)}, {fmt.format(self.high)}]"


def summarize(values: list[float]) -> Summary:
    """Mean and 95 % CI of the finite values (NaN runs, e.g. never converged, are counted out and listed)."""
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if len(v) == 0:
        return Summary(math.nan, math.nan, math.nan, 0, list(values))
    mean = float(v.mean())
    if len(v) == 1:
        return Summary(mean, mean, mean, 1, list(values))
    half = float(stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
    return Summary(mean, mean - half, mean + half, len(v), list(values))
