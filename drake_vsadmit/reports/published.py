"""What the paper publishes as numbers: the values of Section 5.4 its claims quote, and the abstract's
improvement; the one home of the paper's numbers, and how the paper prints them."""

from __future__ import annotations

import numpy as np

#: The paper's reported values, by (case, controller) -> metric -> value (Section 5.4).
PAPER_VALUES: dict[tuple[str, str], dict[str, float]] = {
    ("case1", "ltasmc"): {
        "convergence_time_s": 0.6,
        "max_force_error_N": 0.01,
        "force_convergence_time_s": 0.5,
        "max_tangential_error_m": 1e-4,
    },
    ("case1", "asmc"): {
        "convergence_time_s": 0.6,
        "max_force_error_N": 0.017,
        "force_convergence_time_s": 1.0,
        "max_tangential_error_m": 1e-4,
    },
    ("case1", "pvfc"): {
        "convergence_time_s": 0.8,
        "max_force_error_N": 0.025,
        "force_convergence_time_s": 0.5,
        "max_tangential_error_m": 1e-4,
    },
    ("case3", "ltasmc"): {"convergence_time_s": 0.7, "max_force_error_N": 0.1},
    ("case3", "asmc"): {"convergence_time_s": 0.8, "max_force_error_N": 0.2},
    ("case3", "pvfc"): {"convergence_time_s": 0.9, "max_force_error_N": 0.5},
}
#: The abstract's one number: LTASMC improves path following and force precision by 50 % over the baselines.
PAPER_ABSTRACT_IMPROVEMENT = 0.5


def paper_values(case: str, metric: str) -> dict[str, float]:
    """The paper's value of ``metric`` in ``case``, by controller (the controllers it gives one for)."""
    return {c: v[metric] for (k, c), v in PAPER_VALUES.items() if k == case and metric in v}


def paper_number(x: float) -> str:
    """A paper's value as the paper prints it: 0.6, 0.017, 1, 1e-4."""
    if x != 0 and abs(x) < 1e-3:
        return np.format_float_scientific(x, trim="-", exp_digits=1)
    return f"{x:g}"
