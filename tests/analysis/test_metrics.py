"""Metric definitions (docs/modelling.md, 'Metrics') on signals whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_vsadmit.analysis.metrics import (
    along_track_error,
    compute_metrics,
    contact_lost_time,
    feature_rms_error_px,
    force_convergence_time,
    joint_limit_margin_rad,
    saturated_time,
    settling_time,
    torque_power_above,
    torque_total_variation,
)
from drake_vsadmit.config import Config, replace

T = 1e-3


def test_settling_time_is_the_last_crossing_below_the_tolerance():
    t = np.arange(0.0, 3.0, T)
    e = 0.1 * np.exp(-3.0 * t)
    # 0.1 e^{-3t} = 1e-3 at t = ln(100)/3.
    assert settling_time(t, e, 1e-3, (0.0, 3.0)) == pytest.approx(math.log(100) / 3, abs=T)
    bump = e.copy()
    bump[(t > 2.0) & (t < 2.1)] = 2e-3  # leaves the band again: settles only after the bump
    assert settling_time(t, bump, 1e-3, (0.0, 3.0)) == pytest.approx(2.1, abs=T)
    assert math.isnan(settling_time(t, np.full_like(t, 1.0), 1e-3, (0.0, 3.0)))
    assert math.isnan(settling_time(t, e, 1e-3, (5.0, 6.0)))  # empty window


def test_feature_rms_error_is_the_rms_of_point_distances():
    s_ref = np.zeros((1, 8))
    s = np.array([[3.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])  # one point 5 px off, three exact
    assert feature_rms_error_px(s, s_ref)[0] == pytest.approx(math.sqrt(25.0 / 4))


def test_total_variation_and_high_frequency_power_of_known_signals():
    t = np.arange(0.0, 2.0, T)
    slow = np.sin(2 * np.pi * 5.0 * t)  # 5 Hz, unit amplitude
    fast = 0.1 * np.sin(2 * np.pi * 200.0 * t)  # 200 Hz "chattering"
    tau = np.column_stack((slow + fast, np.zeros_like(t)))
    # Total variation of A sin(2π f t) over whole periods: 4 A f per second.
    assert torque_total_variation(t, slow[:, None]) == pytest.approx(4 * 1.0 * 5.0, rel=0.01)
    # Only the 200 Hz part is above 50 Hz: its mean square is A²/2.
    assert torque_power_above(t, tau, 50.0) == pytest.approx(0.1**2 / 2, rel=1e-3)
    assert torque_power_above(t, slow[:, None], 50.0) < 1e-12


def test_saturated_time_counts_the_held_interval_of_ticks_with_any_joint_outside():
    tau = np.array([[0.0, 0.0], [9.0, 0.0], [0.0, -8.5], [8.0, -8.0], [0.0, 9.0]])
    t = np.array([0.0, 0.1, 0.3, 0.6, 1.0])
    # Ticks 1 and 2 hold their saturated command for 0.2 s and 0.3 s; the last one for the median interval 0.25 s.
    assert saturated_time(t, tau, np.full(2, -8.0), np.full(2, 8.0)) == pytest.approx(0.2 + 0.3 + 0.25)


def test_force_convergence_time_after_the_command():
    t = np.arange(0.0, 6.0, T)
    F_d = np.where(t >= 3.0, 10.0, 0.0)
    F = np.where(t >= 3.0, 10.0 * (1.0 - np.exp(-(t - 3.0) / 0.3)), 0.0)
    # |F - F_d| = 10 e^{-(t-3)/0.3} < 0.5 N after 0.3 ln(20) s.
    assert force_convergence_time(t, F, F_d, 3.0, 10.0) == pytest.approx(0.3 * math.log(20), abs=2 * T)


def test_joint_limit_margin():
    q = np.array([[0.0, 1.0], [0.5, -1.9]])
    assert joint_limit_margin_rad(q, np.full(2, -2.0), np.full(2, 2.0)) == pytest.approx(0.1)
    assert joint_limit_margin_rad(q, np.full(2, -1.0), np.full(2, 1.0)) == pytest.approx(-0.9)


def test_compute_metrics_on_a_synthetic_run():
    config = replace(Config(), **{"saturation.enabled": True})
    t = np.arange(0.0, 20.0, T)
    n = len(t)
    p_d = np.zeros((n, 3))
    p_tool = p_d.copy()
    p_tool[:, 2] = -5e-4  # 0.5 mm into the plane: a normal error only
    p_tool[:, 0] = 2e-5 * np.sin(t)  # tangential error, max 2e-5
    p_tool[t < 1.0, 1] = 0.05  # off by 5 cm until 1 s
    F_d = np.where(t >= 3.0, 10.0, 0.0)
    ts = {
        "t": t, "p_tool": p_tool, "p_d": p_d, "p_r": p_tool.copy(), "s_true": np.zeros((n, 8)),
        "s_d": np.zeros((n, 8)), "F_n": F_d + 0.01, "F_d": F_d, "tau_cmd": np.zeros((n, 6)),
    }  # fmt: skip
    ts["tau_cmd"][:100, 1] = 9.0  # saturated for the first 100 ticks (bounds ±8)
    m = compute_metrics(ts, config)
    assert m["convergence_time_s"] == pytest.approx(1.0, abs=T)
    assert m["max_tangential_error_m"] == pytest.approx(2e-5, rel=1e-3)  # the normal 0.5 mm is not counted
    assert m["max_error_vs_reference_m"] == 0.0
    assert m["max_force_error_N"] == pytest.approx(0.01) and m["rms_force_error_N"] == pytest.approx(0.01)
    assert m["saturated_time_s"] == pytest.approx(100 * T)
    assert m["max_normal_force_N"] == pytest.approx(10.01) and m["max_normal_force_time_s"] == pytest.approx(3.0)
    assert math.isnan(m["mean_feature_age_s"])  # no feature_age_s logged
    ts["feature_age_s"] = np.where(t >= 12.5, 0.004, 0.002)
    # Over the steady window [5, 20] s: its first half of samples are 2 ms old, the second half 4 ms.
    assert compute_metrics(ts, config)["mean_feature_age_s"] == pytest.approx(0.003, rel=2e-3)
    assert m["max_abs_torque_Nm"] == 9.0


def test_contact_lost_time_counts_off_surface_time_after_first_contact():
    t = np.arange(0, 10.0, 0.5)
    F = np.where(t < 3.5, 0.0, 10.0)  # contact from 3.5 s ...
    F[(t >= 6.0) & (t < 7.5)] = 0.0  # ... lost for 1.5 s
    assert contact_lost_time(t, F, 3.0) == pytest.approx(1.5)
    assert contact_lost_time(t, np.zeros_like(t), 3.0) == 0.0  # never touched: nothing lost


def test_along_track_error_is_the_signed_lag_along_the_path():
    t = np.arange(0.0, 20.0, T)
    r, w = 0.05, 0.5
    p_d = np.stack([r * np.cos(w * t), r * np.sin(w * t), np.zeros_like(t)], axis=1)
    lag = 2e-5 / r  # the tool 20 µm of arc behind the desired point, and 1 mm into the plane
    p_tool = np.stack([r * np.cos(w * t - lag), r * np.sin(w * t - lag), np.full_like(t, -1e-3)], axis=1)
    e = along_track_error(t, p_tool, p_d)
    np.testing.assert_allclose(e[1:-1], -r * np.sin(lag), rtol=1e-6)  # negative: behind; the depth is not counted
    assert np.all(along_track_error(t, p_d + [0.0, 0.0, 1e-3], p_d * 0.0) == 0.0)  # p_d at rest: 0
