"""The studies' analyses on their own: the kinematic lag that the camera delay alone predicts, and the mean
feature age of the delivery rule against the ages a simulation logs (the analyses on whole synthetic sweep
folders are checked through the document, in test_studies.py)."""

import numpy as np
import pytest

from drake_vsadmit.config import Config, load_config, replace
from drake_vsadmit.reports import study_analyses
from drake_vsadmit.running.simulate import run_simulation


def test_the_lag_prediction_is_the_path_speed_times_the_age():
    config = load_config(study_analyses._case_file("camera_rate_latency_case1"))
    v = config.trajectory.circle_radius_m * config.trajectory.circle_rate_rad_per_s
    assert study_analyses._predicted_lag_m(0.0123, config) == pytest.approx(v * 0.0123)


def test_at_the_control_rate_the_features_are_one_tick_old():
    T = Config().control.period_s
    assert study_analyses.closed_form_feature_age_s(T, 0.0, T) == pytest.approx(T)
    # A latency off the control grid is rounded up to it.
    assert study_analyses.closed_form_feature_age_s(T, 0.0105, T) == pytest.approx(0.011 + T)


@pytest.mark.parametrize(("period_s", "latency_s"), [(1 / 30, 0.010), (0.004, 0.033)])
def test_the_closed_form_mean_age_is_the_mean_of_the_logged_ages(period_s, latency_s):
    config = replace(Config(), **{"camera.sample_period_s": period_s, "camera.latency_s": latency_s})
    T = config.control.period_s
    ts = run_simulation(config, duration_s=0.05 + 15 * period_s).timeseries
    # Whole frames after the first delivery: 12 camera periods, so the hold's sawtooth averages out.
    k0 = np.searchsorted(ts["t"], 0.05)
    k1 = k0 + int(round(12 * period_s / T))
    logged = float(np.mean(ts["feature_age_s"][k0:k1]))
    # The 30 Hz frame grid is not on the 1 ms control grid: the rounding up to it moves the mean by < T/2.
    tolerance = 0.5 * T if not np.isclose(period_s / T, round(period_s / T)) else 1e-9
    assert logged == pytest.approx(study_analyses.closed_form_feature_age_s(period_s, latency_s, T), abs=tolerance)
