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


def improvement_interval(a: list[float], b: list[float]) -> Summary:
    """The relative improvement I = 1 − mean(a)/mean(b) of a over b, and its 95 % confidence interval.

    a and b are independent samples (different controllers; their seeds are not treated as paired).  The interval
    is the delta method's for the ratio R = ā/b̄: var R ≈ (s_a²/n_a + R² s_b²/n_b) / b̄², with the Student t
    quantile at the Welch–Satterthwaite degrees of freedom of those two terms; I's interval is 1 minus R's.  With
    one run on either side the improvement is a point (n = 1); NaN runs are counted out as in :func:`summarize`.
    """
    va = np.array([x for x in a if x is not None and math.isfinite(x)], dtype=float)
    vb = np.array([x for x in b if x is not None and math.isfinite(x)], dtype=float)
    if len(va) == 0 or len(vb) == 0 or vb.mean() == 0.0:
        return Summary(math.nan, math.nan, math.nan, 0, [])
    ratio = float(va.mean() / vb.mean())
    if len(va) == 1 or len(vb) == 1:
        return Summary(1.0 - ratio, 1.0 - ratio, 1.0 - ratio, 1, [])
    wa, wb = va.var(ddof=1) / len(va), ratio**2 * vb.var(ddof=1) / len(vb)
    se = math.sqrt(wa + wb) / abs(float(vb.mean()))
    denom = wa**2 / (len(va) - 1) + wb**2 / (len(vb) - 1)
    dof = (wa + wb) ** 2 / denom if denom > 0 else math.inf
    half = float(stats.t.ppf(0.975, dof) if math.isfinite(dof) else stats.norm.ppf(0.975)) * se
    return Summary(1.0 - ratio, 1.0 - ratio - half, 1.0 - ratio + half, min(len(va), len(vb)), [])
