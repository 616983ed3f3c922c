"""Each fault of ``faults:`` (and camera latency) in a closed loop: the run completes, the fault is visible in
the logs, and the controller degrades as docs/modelling.md ('Faults') says."""

import numpy as np
import pytest

from drake_vsadmit.config import Config, replace
from drake_vsadmit.running.simulate import run_simulation

T = Config().control.period_s


def run(duration_s: float, controller: str = "ltasmc", **changes):
    result = run_simulation(replace(Config(), controller=controller, **changes), duration_s=duration_s)
    assert result.failure is None, result.failure
    return result.timeseries


def position_error(ts):
    return np.linalg.norm(ts["p_tool"] - ts["p_d"], axis=1)


@pytest.mark.parametrize("controller", ["ltasmc", "pvfc"])
def test_an_occluded_feature_is_reported_and_the_others_carry_on(controller):
    """Feature 2 hidden from 0.5 s for 1 s: it is invalid in the logs, and the approach converges on the other
    three (J_s of 6 rows has full rank away from singularities) as well as with four."""
    ts = run(2.5, controller, **{"faults.occlusions": [[2, 0.5, 1.0]]})
    ref = run(2.5, controller)
    t, valid = ts["t"], ts["valid"]
    hidden = (t > 0.5 + 2 * T) & (t < 1.5)
    assert np.all(valid[hidden, 1] == 0.0) and np.all(valid[:, [0, 2, 3]] == 1.0)
    assert np.all(valid[t > 1.5 + 2 * T, 1] == 1.0)
    # The hidden feature holds its last value while it is hidden.
    assert np.ptp(ts["s"][hidden, 2:4], axis=0).max() == 0.0
    err, err_ref = position_error(ts), position_error(ref)
    assert err[-1] < 2 * err_ref[-1] + 1e-4 and err[-1] < 1e-3


@pytest.mark.parametrize("controller", ["ltasmc", "pvfc"])
def test_a_camera_outage_holds_and_recovers(controller):
    """No frame from 1.0 s for 0.3 s: the feature age grows to the outage; past the 0.1 s timeout the controller
    holds (the tool moves less than half as far as a controller that flies on the stale frame, here one whose
    timeout never expires), no torque burst, and the approach converges after the frames return."""
    outage = {"faults.camera_outages_s": [[1.0, 0.3]]}
    ts = run(2.5, controller, **outage)
    blind = run(2.5, controller, **outage, **{"control.camera_timeout_s": 10.0})
    t, age = ts["t"], ts["feature_age_s"]
    assert age.max() == pytest.approx(0.3 + T, abs=1.5 * T)
    k0, k1 = np.searchsorted(t, [1.1 + 2 * T, 1.3])  # holding: past the timeout, before the frames return

    def moved(x):
        return np.linalg.norm(x["p_tool"][k1] - x["p_tool"][k0])

    assert moved(ts) < 0.5 * moved(blind)
    assert np.abs(ts["tau_cmd"]).max() < 60.0
    assert position_error(ts)[-1] < 1e-3


def test_dropped_frames_happen_at_the_configured_rate():
    p = 0.3
    ts = run(1.0, **{"faults.camera_drop_probability": p})
    fresh = np.isclose(ts["feature_age_s"][1:], T)  # a new frame every tick unless it was dropped
    assert abs((1 - fresh.mean()) - p) < 0.06
    assert position_error(ts)[-1] < position_error(ts)[0]


def test_camera_latency_is_the_age_of_the_features():
    latency = 0.010
    ts = run(0.5, **{"camera.latency_s": latency})
    age = ts["feature_age_s"][ts["t"] > 2 * latency]
    np.testing.assert_allclose(age, latency + T, atol=1e-9)


def test_force_bias_drift_and_dropout():
    bias, drift = 0.5, 0.2
    ts = run(1.0, **{"faults.force_bias_N": bias, "faults.force_drift_N_per_s": drift,
                     "faults.force_dropouts_s": [[0.6, 0.2]]})  # fmt: skip
    t = ts["t"]
    ok = ts["force_valid"] == 1.0
    # F_meas at row k is the sample of t_{k-1} (signals.py): bias + drift t_{k-1} above the truth.
    np.testing.assert_allclose((ts["F_meas"] - ts["F_n"])[1:][ok[1:]], bias + drift * (t[1:][ok[1:]] - T), atol=1e-9)
    dropped = ~ok
    assert dropped.sum() == pytest.approx(200, abs=2)
    assert np.ptp(ts["F_meas"][dropped]) == 0.0


def test_a_weak_joint_gets_its_fraction_of_the_torque():
    scale = [1.0, 1.0, 0.6, 1.0, 1.0, 1.0]
    ts = run(0.3, **{"faults.joint_torque_scale": scale})
    np.testing.assert_allclose(ts["tau_applied"], ts["tau_cmd"] * np.asarray(scale), rtol=1e-12)
