"""The path-lag model of the path-following verdict: its depth is the simulated camera's, its two lags follow the
gains and the force command as the equations say."""

import numpy as np
import pytest

from drake_vsadmit.config import Config, replace
from drake_vsadmit.reports import path_lag
from drake_vsadmit.running.simulate import run_simulation


def test_the_nominal_depth_is_the_depth_the_camera_sees_at_the_end_of_the_approach():
    config = Config()
    ts = run_simulation(config, duration_s=config.trajectory.hold_end_s).timeseries
    # At the end of the approach the tool holds p_d (within 1 mm), so the features' mean depth is the nominal one.
    assert path_lag.nominal_feature_depth_m(config) == pytest.approx(float(np.mean(ts["Z"][-1])), abs=2e-3)


def test_the_lead_is_one_tick_and_pvfcs_lag_grows_with_the_force_and_the_d_to_p_ratio():
    config = Config()
    v = config.trajectory.circle_radius_m * config.trajectory.circle_rate_rad_per_s
    assert path_lag.delay_lead_m(config) == pytest.approx(v * config.control.period_s)
    lag = path_lag.pvfc_depth_lag_m(config, depth_m=0.36)
    assert lag == pytest.approx(20.0 / 50.0 * (10.0 / 1e4) / 0.36 * v)
    doubled = replace(config, **{"trajectory.force_N": 20.0})
    assert path_lag.pvfc_depth_lag_m(doubled, depth_m=0.36) == pytest.approx(2 * lag)
    softer_d = replace(config, **{"pvfc.K_dv": 10.0})
    assert path_lag.pvfc_depth_lag_m(softer_d, depth_m=0.36) == pytest.approx(lag / 2)
    # Only PVFC carries the depth lag; LTASMC keeps the lead at any force.
    assert path_lag.predicted_along_track_m(doubled, "ltasmc") == path_lag.delay_lead_m(config)
    assert path_lag.predicted_along_track_m(config, "pvfc", 0.36) == pytest.approx(path_lag.delay_lead_m(config) - lag)
