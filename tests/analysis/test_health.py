"""The run-health monitor: each warning appears on the time series that has the fault, and only there."""

import numpy as np
import pytest

from drake_vsadmit.analysis import health
from drake_vsadmit.config import Config, replace
from drake_vsadmit.running.simulate import run_simulation

EFFORT = np.full(6, 1000.0)


@pytest.fixture(scope="module")
def healthy():
    """A real Case 1 run into the force phase (3.8 s: contact and force command from 3 s)."""
    config = Config()
    return config, run_simulation(config, duration_s=3.8).timeseries


def codes(warnings):
    return [w.code for w in warnings]


def test_a_healthy_run_has_no_warning(healthy):
    config, ts = healthy
    assert health.after_run(ts, config, EFFORT) == []
    assert health.before_run(config, 3.8) == []


def test_torque_far_beyond_the_limits(healthy):
    config, ts = healthy
    bad = dict(ts, tau_cmd=ts["tau_cmd"].copy())
    bad["tau_cmd"][100, 2] = 1.2e3
    (w,) = health.after_run(bad, config, EFFORT)
    assert w.code == "torque_beyond_limits" and "joint 3" in w.message and "1200 Nm" in w.message
    # With saturation on, the limit is the saturation's: 81 Nm is more than 10 x 8 Nm.
    sat = replace(config, **{"saturation.enabled": True})
    bad["tau_cmd"][100, 2] = 81.0
    assert codes(health.after_run(bad, sat, EFFORT)) == ["torque_beyond_limits"]


def test_features_outside_the_image_between_camera_samples(healthy):
    config, ts = healthy
    bad = dict(ts, X_WC=ts["X_WC"].copy())
    bad["X_WC"][200, :3, 3] += np.array([0.0, 0.5, 0.0])  # the camera jumps 0.5 m sideways for one sample
    (w,) = health.after_run(bad, config, EFFORT)
    assert w.code == "features_left_image" and f"t = {ts['t'][200]:.3f} s" in w.message


def test_no_contact_in_the_force_phase(healthy):
    config, ts = healthy
    bad = dict(ts, F_n=np.where(ts["t"] >= 3.0, 0.0, ts["F_n"]))
    assert codes(health.after_run(bad, config, EFFORT)) == ["no_contact_in_force_phase"]


def test_force_spikes(healthy):
    config, ts = healthy
    bad = dict(ts, F_n=ts["F_n"].copy())
    bad["F_n"][-10] = 60.0
    assert codes(health.after_run(bad, config, EFFORT)) == ["force_spikes"]


def test_sensor_period_longer_than_the_run():
    config = replace(Config(), **{"camera.sample_period_s": 2.0, "force_sensor.sample_period_s": 3.0})
    ws = health.before_run(config, 1.0)
    assert codes(ws) == ["sensor_period_longer_than_run"] * 2
    assert "camera.sample_period_s = 2 s" in ws[0].message and "force_sensor" in ws[1].message


def test_control_and_admittance_periods_longer_than_the_run():
    config = replace(Config(), **{"control.period_s": 2.0, "admittance.sample_period_s": 3.0,
                                  "camera.sample_period_s": 2.0})  # fmt: skip
    ws = health.before_run(config, 1.0)
    ws = [w for w in ws if w.code != "sensor_period_longer_than_run"]  # the camera's, as before
    assert codes(ws) == ["update_period_longer_than_run"] * 2
    assert ws[0].message.startswith("control.period_s = 2 s") and "admittance.sample_period_s = 3 s" in ws[1].message
    assert health.before_run(config, 3.0) == []  # a period equal to the run still updates at t = 0 and at its end


@pytest.mark.parametrize(
    "window, duration_s, expected",
    [([2.5, 0.4], 20.0, []), ([2.5, 0.4], 2.9, []),  # ends with the run: tared at its last sample
     ([2.5, 0.4], 2.8, ["tare_after_run"]), ([5.0, 1.0], 0.05, ["tare_after_run"]),
     ([2.5, 1.0], 20.0, ["tare_in_contact"]), ([], 0.05, [])],  # fmt: skip
)
def test_tare_windows_that_never_tare_or_tare_the_contact(window, duration_s, expected):
    config = replace(Config(), **{"force_sensor.tare_window_s": window})
    assert codes(health.before_run(config, duration_s)) == expected


def test_pixel_noise_with_the_rendered_camera():
    config = replace(Config(), **{"camera.mode": "rendered", "camera.pixel_noise_std_px": 0.025})
    assert codes(health.before_run(config, 1.0)) == ["pixel_noise_not_applied"]
