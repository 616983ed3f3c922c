"""Shipped cases: contents as the paper states them, short runs of every controller, saturation, noise, seeds."""

import math

import numpy as np
import pytest

from drake_vsadmit.analysis.metrics import saturated_time
from drake_vsadmit.config import CASES_DIR, CONTROLLERS, ConfigError, case_path, load_config, replace
from drake_vsadmit.running.simulate import run_simulation
from drake_vsadmit.station.diagram import build_diagram

CASE_FILES = sorted(CASES_DIR.glob("*.yaml"))
CASES = ("case1", "case2", "case3")
RUN_CONTROLLERS = ("ltasmc", "ltasmc-noadm", "asmc", "pvfc")
DURATION = 0.3
SIGMA_32DB = 10.0 ** (-32.0 / 20.0)  # MATLAB wgn power -32 dBW (docs/modelling.md, 'Noise levels')


def _config(case, controller="ltasmc", seed=None):
    config = replace(load_config(case_path(case)), controller=controller)
    return config if seed is None else replace(config, seed=seed)


# -- the case files -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", CASE_FILES, ids=[p.stem for p in CASE_FILES])
def test_every_case_file_loads_and_validates(path):
    config = load_config(path)
    assert config.validate() is config
    assert config.case == path.stem
    assert config.controller in CONTROLLERS


def test_shipped_cases_present():
    assert {p.stem for p in CASE_FILES} >= set(CASES)


def test_case1_is_ideal():
    c = load_config(case_path("case1"))
    assert not c.saturation.enabled
    assert c.saturation.disturbance_fraction == 0.0
    assert c.control.inertia_uncertainty == 0.0
    assert c.camera.pixel_noise_std_px == 0.0 and c.force_sensor.noise_std_N == 0.0


def test_case2_saturation_8_no_noise():
    c = load_config(case_path("case2"))
    n = len(c.robot.q0_rad)
    assert c.saturation.enabled
    assert c.saturation.tau_max_Nm == [8.0] * n
    assert c.saturation.tau_min_Nm == [-8.0] * n
    assert c.camera.pixel_noise_std_px == 0.0 and c.force_sensor.noise_std_N == 0.0
    assert c.saturation.disturbance_fraction == 0.0
    assert c.control.inertia_uncertainty == 0.0


def test_case3_saturation_uncertainty_noise_disturbance():
    c = load_config(case_path("case3"))
    n = len(c.robot.q0_rad)
    assert c.saturation.enabled
    assert c.saturation.tau_max_Nm == [12.0] * n
    assert c.saturation.tau_min_Nm == [-12.0] * n
    assert c.control.inertia_uncertainty == pytest.approx(0.05)
    assert c.camera.pixel_noise_std_px == pytest.approx(SIGMA_32DB, rel=1e-9)
    assert c.force_sensor.noise_std_N == pytest.approx(SIGMA_32DB, rel=1e-9)
    assert c.saturation.disturbance_fraction == pytest.approx(0.01)


@pytest.mark.parametrize("bad", ["lqr", "LTASMC", "", "ltasmc_noadm"])
def test_invalid_controller_refused(bad):
    with pytest.raises(ConfigError, match="controller"):
        load_config(data=f"controller: '{bad}'")
    with pytest.raises(ConfigError, match="controller"):
        replace(load_config(case_path("case2")), controller=bad)
    config = load_config(case_path("case1"))
    config.controller = bad  # bypassing replace(): the builder validates too
    with pytest.raises(ConfigError, match="controller"):
        build_diagram(config)


# -- short runs -------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def runs():
    """One DURATION run per (case, controller), computed once for the module."""
    return {(case, ctrl): run_simulation(_config(case, ctrl), duration_s=DURATION) for case in CASES
            for ctrl in RUN_CONTROLLERS}


@pytest.mark.parametrize("controller", RUN_CONTROLLERS)
@pytest.mark.parametrize("case", CASES)
def test_short_run_completes_without_nan(runs, case, controller):
    result = runs[(case, controller)]
    ts = result.timeseries
    assert result.sim_time_s == pytest.approx(DURATION)
    period = result.config.control.period_s
    assert len(ts["t"]) == math.floor(DURATION / period + 1e-9) + 1
    assert ts["t"][-1] == pytest.approx(DURATION)
    # PVFC has no sliding variable and no adaptive gain: those two are NaN-filled by design (simulate.py).
    undefined = {"k", "r"} if controller == "pvfc" else set()
    for key, x in ts.items():
        assert len(x) == len(ts["t"]), key
        if key in undefined:
            assert np.all(np.isnan(x)), key
        else:
            assert np.all(np.isfinite(x)), f"{case}/{controller}: non-finite values in {key}"


@pytest.mark.parametrize("controller", RUN_CONTROLLERS)
def test_case2_saturation_never_exceeded_and_binds(runs, controller):
    result = runs[("case2", controller)]
    ts = result.timeseries
    lo, hi = np.asarray(result.config.saturation.tau_min_Nm), np.asarray(result.config.saturation.tau_max_Nm)
    assert np.all(ts["tau_applied"] >= -8.0) and np.all(ts["tau_applied"] <= 8.0)
    # No disturbance in case 2: what the plant gets is exactly sat(tau_cmd).
    np.testing.assert_array_equal(ts["tau_applied"], np.clip(ts["tau_cmd"], lo, hi))
    # The limit binds during the approach's first DURATION seconds.
    assert np.any(np.abs(ts["tau_cmd"]) > 8.0)
    assert saturated_time(ts["t"], ts["tau_cmd"], lo, hi) > 0.0
    assert np.any(np.abs(ts["tau_applied"]) == 8.0)


def _disturbance_ratio(result):
    """(tau_applied - sat(tau_cmd)) / |sat(tau_cmd)| over every joint and sample with sat(tau_cmd) != 0."""
    ts, sat_cfg = result.timeseries, result.config.saturation
    sat = np.clip(ts["tau_cmd"], sat_cfg.tau_min_Nm, sat_cfg.tau_max_Nm)
    ok = np.abs(sat) > 1e-9
    ratio = np.where(ok, (ts["tau_applied"] - sat) / np.where(ok, np.abs(sat), 1.0), np.nan)
    return ratio, ok


@pytest.fixture(scope="module")
def case3_other_seed():
    return run_simulation(_config("case3", "ltasmc", seed=7), duration_s=DURATION)


@pytest.mark.parametrize("which", ["seed0", "seed7"])
def test_case3_disturbance_is_one_percent_of_saturated_torque(runs, case3_other_seed, which):
    """tau_d = 0.01 |sat(tau)| N(0, 1) per joint per tick: the ratio has mean 0 and std 0.01.  With N draws the
    sample std has relative standard error 1/sqrt(2N) (~1.7 % for N ~ 1800) and the mean 0.01/sqrt(N); the
    tolerances are 5 standard errors."""
    result = runs[("case3", "ltasmc")] if which == "seed0" else case3_other_seed
    ratio, ok = _disturbance_ratio(result)
    x = ratio[ok]
    N = x.size
    assert N > 1500
    frac = result.config.saturation.disturbance_fraction
    assert abs(np.std(x) / frac - 1.0) < 5.0 / math.sqrt(2 * N)
    assert abs(np.mean(x)) < 5.0 * frac / math.sqrt(N)
    # Drawn afresh each tick: successive samples of a joint are uncorrelated (standard error 1/sqrt(N)).
    w = ratio / frac
    a, b = w[1:].ravel(), w[:-1].ravel()
    both = np.isfinite(a) & np.isfinite(b)
    assert abs(np.corrcoef(a[both], b[both])[0, 1]) < 5.0 / math.sqrt(both.sum())
    # Case 3's limit is +-12 Nm, and the disturbance stays within a few per cent of it.
    assert np.all(np.abs(result.timeseries["tau_applied"]) <= 12.0 * (1.0 + 6.0 * frac))


def test_case3_sensor_noise_is_32_dbw(runs):
    """s - s_true and F_meas - F_n are the additive sensor noise, std 10^(-32/20) px and N (5 standard errors)."""
    ts = runs[("case3", "ltasmc")].timeseries
    for noise in (ts["s"] - ts["s_true"], ts["F_meas"] - ts["F_n"]):
        N = noise.size
        assert abs(np.std(noise) / SIGMA_32DB - 1.0) < 5.0 / math.sqrt(2 * N)
        assert abs(np.mean(noise)) < 5.0 * SIGMA_32DB / math.sqrt(N)


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_noise_free_cases_measure_the_truth(runs, case):
    ts = runs[(case, "ltasmc")].timeseries
    np.testing.assert_array_equal(ts["s"], ts["s_true"])
    np.testing.assert_array_equal(ts["F_meas"], ts["F_n"])


def test_seeded_runs_are_bitwise_repeatable(runs, case3_other_seed):
    first = runs[("case3", "ltasmc")].timeseries
    again = run_simulation(_config("case3", "ltasmc"), duration_s=DURATION).timeseries
    assert first.keys() == again.keys()
    for key in first:
        assert np.array_equal(first[key], again[key]), key
    other = case3_other_seed.timeseries
    for key in ("s", "F_meas"):
        assert not np.array_equal(first[key], other[key]), key
        # Different noise at (nearly) every sample, not a single stray one.
        differs = np.any(first[key] != other[key], axis=1) if first[key].ndim == 2 else first[key] != other[key]
        assert np.mean(differs) > 0.99, key


@pytest.mark.parametrize("case", CASES)
def test_without_adm_xi_is_identically_zero(runs, case):
    assert np.all(runs[(case, "ltasmc-noadm")].timeseries["xi"] == 0.0)


def test_adm_state_is_driven_only_by_saturation(runs):
    """Case 1 (no saturation): xi = 0.  Case 2: xi = 0 until the command first exceeds the limit, nonzero
    from the next control tick on (the ADM integrates the Delta tau of the previous tick)."""
    assert np.all(runs[("case1", "ltasmc")].timeseries["xi"] == 0.0)
    ts = runs[("case2", "ltasmc")].timeseries
    binding = np.any(np.abs(ts["tau_cmd"]) > 8.0, axis=1)
    assert binding.any()
    j = int(np.argmax(binding))
    xi_nonzero = np.any(ts["xi"] != 0.0, axis=1)
    assert not xi_nonzero[: j + 1].any()
    assert xi_nonzero[j + 1 :].all()
    assert np.max(np.abs(ts["xi"])) > 1.0  # px-scale, not round-off


@pytest.mark.parametrize("case", ["case1", "case1_literal"])
def test_rho_just_inside_its_float64_bound_runs_finite_and_just_outside_is_refused(case):
    """rho's lower bound (config.reference.admittance_stiffness_range): a K_a of about 10³³ N/m that the ZOH still
    resolves runs on finite numbers (it used to end in 'non-finite torque' at rho = 1e-300); below it, refused."""
    from drake_vsadmit.config.reference import admittance_stiffness_range

    config = load_config(case_path(case))
    a = config.admittance
    _, K_max = admittance_stiffness_range(a.inertia_kg, a.damping_N_s_per_m, a.sample_period_s)
    rho_min = a.model_stiffness_N_per_m / K_max
    result = run_simulation(replace(config, **{"admittance.rho": rho_min * (1 + 1e-6)}), duration_s=0.02)
    assert all(np.isfinite(v).all() for v in result.timeseries.values() if np.asarray(v).dtype.kind == "f")
    with pytest.raises(ConfigError, match="admittance.rho = .*; allowed: between"):
        replace(config, **{"admittance.rho": rho_min * (1 - 1e-6)})
