"""The stability check of Section 4.3 (eqs. 39-51) along a run: its parts on tiny series, the report on a real
short run."""

import json
import math

import numpy as np
import pytest

from drake_vsadmit.analysis.stability import (
    StabilityReport,
    _align,
    _k_bar,
    _ModelAlongRun,
    _residual_k_bar,
    _sample_sets,
    stability_report,
)
from drake_vsadmit.config import Config
from drake_vsadmit.running.simulate import run_simulation

# ----------------------------------------------------------------------------------------------------------
# The parts of stability_report


def _tiny_series(n=6, m=2):
    ts = {key: np.zeros((n, 3)) for key in ("q", "v", "s", "Z", "tau_cmd", "tau_applied")}
    ts.update(t=np.arange(n) * 1e-3, r=np.arange(n * m, dtype=float).reshape(n, m), k=np.ones((n, m)))
    return ts


def test_align_shifts_r_by_the_lag():
    ts = _tiny_series()
    run = _align(ts, 1)
    assert run.lag == 1 and len(run.t) == 5 and run.q.shape == (5, 3)
    np.testing.assert_array_equal(run.r, ts["r"][1:])  # r(t_j) = r_log[j + 1]
    np.testing.assert_array_equal(run.k, ts["k"][:5])
    np.testing.assert_array_equal(_align(ts, 0).r, ts["r"])
    with pytest.raises(ValueError, match="at least 4 samples"):
        _align({key: v[:3] for key, v in ts.items()}, 1)
    ts["k"][2, 0] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        _align(ts, 1)


def test_nearest_evaluated_sample():
    along = _ModelAlongRun(np.array([0, 5, 10, 12]), *(np.zeros(4),) * 3, np.zeros((4, 1, 1)))
    # ties (sample 11, between 10 and 12) go to the later evaluation
    np.testing.assert_array_equal(along.nearest(13), [0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 2, 3, 3])


def test_sample_sets_leave_out_the_discontinuities():
    t = np.round(np.arange(0.0, 1.0005, 0.001), 6)
    sets = _sample_sets(t, Config(), (0.4, 0.8), 0.7, [0.5, 2.0], 0.0025)
    np.testing.assert_array_equal(sets.discontinuities, [0.5])  # 2.0 is after the run
    near = sets.masks["near_discontinuities"]
    assert np.count_nonzero(near) == 5 and np.all(np.abs(t[near] - 0.5) <= 0.0025)
    assert not np.any(sets.masks["run"] & near) and np.count_nonzero(sets.masks["run"]) == len(t) - 5
    assert np.count_nonzero(sets.in_window) == 401 and np.count_nonzero(sets.masks["window"]) == 396
    assert t[sets.masks["after_transient"]].min() == pytest.approx(0.7)
    default = _sample_sets(t, Config(), (0.4, 0.8), 0.7, None, 0.0025)  # switch times at 3 s: after the run
    assert len(default.discontinuities) == 0 and not default.masks["near_discontinuities"].any()


def test_k_bar_given_or_from_the_injected_disturbance():
    abs_gamma, t = np.array([[0.0, 1.0], [0.0, 3.0], [0.0, 2.0]]), np.array([0.0, 0.1, 0.2])
    kb, t_kb, source = _k_bar(None, abs_gamma, t)
    assert source == "injected_disturbance"
    np.testing.assert_array_equal(kb, [0.0, 3.0])
    assert math.isnan(t_kb[0]) and t_kb[1] == 0.1  # γ_0 ≡ 0 was never reached
    kb, t_kb, source = _k_bar(2.0, abs_gamma, t)
    assert source == "given" and np.all(kb == 2.0) and np.all(np.isnan(t_kb))


def test_residual_k_bar_of_a_linear_r():
    """r = a + b t: central differences are exact, so the residual is |b + k sgn r + φ r| at the inner samples."""
    ts = _tiny_series(n=50)
    ts["t"] = np.linspace(0.0, 1.0, 50)
    a, b = np.array([-0.3, 2.0]), np.array([1.0, -4.0])
    ts["r"] = a + np.outer(ts["t"], b)
    ts["k"] = np.full((50, 2), 0.5)
    run, phi = _align(ts, 0), np.array([10.0, 20.0])
    mask = (run.t > 0.2) & (run.t < 0.6)
    expected = np.max(np.abs(b + run.k * np.sign(run.r) + phi * run.r)[mask], axis=0)
    np.testing.assert_allclose(_residual_k_bar(run, phi, mask), expected, rtol=1e-12)
    assert np.all(np.isnan(_residual_k_bar(run, phi, np.zeros(50, dtype=bool))))
    only_ends = np.zeros(50, dtype=bool)
    only_ends[[0, -1]] = True  # no central difference there
    assert np.all(np.isnan(_residual_k_bar(run, phi, only_ends)))


# ----------------------------------------------------------------------------------------------------------
# A real short closed-loop run (Case 1 defaults: no disturbance, saturation disabled)


@pytest.fixture(scope="module")
def short_run():
    config = Config()
    result = run_simulation(config, duration_s=1.0)
    if "Z" not in result.timeseries:
        pytest.fail("the timeseries has no 'Z' (depths): the logger for it is missing")
    return config, result.timeseries


def test_report_on_short_run(short_run):
    config, ts = short_run
    rep = stability_report(ts, config, window=(0.5, 1.0))
    assert isinstance(rep, StabilityReport)
    # Case 1: tau_applied == tau_cmd exactly, so k̄ = 0 and ζ = 0
    np.testing.assert_array_equal(rep.k_bar, np.zeros(8))
    assert rep.k_bar_source == "injected_disturbance"
    assert rep.zeta == 0.0
    assert rep.r_bound_eq49 == 0.0 and rep.r_bound_consistent == 0.0
    assert rep.theta_consistent == 20.0
    np.testing.assert_array_equal(rep.k_bar_injected_window, np.zeros(8))
    # sampling, latency and the part of r outside range(J_s) still drive r: a positive residual k̄
    assert rep.k_bar_residual_window.shape == (8,)
    assert np.all(np.isfinite(rep.k_bar_residual_window)) and np.all(rep.k_bar_residual_window > 0)
    assert rep.zeta_residual_window > 0 and rep.r_bound_consistent_residual > 0
    assert rep.check_residual_window is not None and rep.check_residual_window.n_samples > 0
    assert 0.0 <= rep.check_residual_window.fraction_holds <= 1.0
    for name in (
        "theta_paper_min", "theta_paper_max", "lam_min_mbar_window", "lam_max_mbar_window",
        "lam_min_theta_min_window", "V_max_window", "V_bound_eq40", "max_abs_r_window", "max_norm_r_window",
        "max_r_out_of_range_fraction_window",
    ):  # fmt: skip
        value = getattr(rep, name)
        assert math.isfinite(value), name
    assert 0 < rep.lam_min_mbar_window <= rep.lam_max_mbar_window
    assert 0 < rep.theta_paper_min <= rep.theta_paper_max <= 200.0
    assert rep.max_abs_r_window <= rep.max_norm_r_window
    assert 0 <= rep.max_r_out_of_range_fraction_window <= 1
    assert rep.n_model_evaluations == len(range(0, len(ts["t"]) - 1, rep.stride)) + 1
    for checks in (rep.checks, rep.checks_consistent):
        for key in ("run", "window"):
            c = checks[key]
            assert c.n_samples > 0
            assert 0.0 <= c.fraction_holds <= 1.0
            assert math.isfinite(c.max_violation) and math.isfinite(c.theta_observed)
            assert c.t_start_s >= (0.5 if key == "window" else 0.0)
        assert checks["after_transient"].n_samples == 0  # the run ends before 3.5 s
    d = rep.to_dict()
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text)["checks"]["after_transient"]["fraction_holds"] is None


def test_report_options_on_short_run(short_run):
    config, ts = short_run
    rep = stability_report(
        ts, config, window=(0.5, 1.0), stride=50, k_bar=1.0, discontinuities_s=[0.6], discontinuity_halfwidth_s=0.0055
    )
    assert rep.k_bar_source == "given"
    np.testing.assert_array_equal(rep.k_bar, np.ones(8))
    assert rep.zeta == pytest.approx(0.5 * 200.0 * 8)
    assert rep.r_bound_eq49 > 0 and rep.r_bound_consistent > 0
    near = rep.checks["near_discontinuities"]
    assert near.n_samples == 11  # |t - 0.6| <= 5 ms at 1 kHz
    n_finite = len(ts["t"]) - 1 - 2  # one sample lost to the r alignment, the two ends have no V̇
    assert rep.checks["run"].n_samples + near.n_samples == n_finite
    assert rep.checks["window"].n_samples + near.n_samples == np.count_nonzero(ts["t"][1:-2] >= 0.5)
    with pytest.raises(ValueError, match="controller"):
        stability_report(ts, Config(controller="pvfc"))
