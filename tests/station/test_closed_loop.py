"""Closed loop: approach convergence (Case 1), steady contact force against K_e x, integrator accuracy, determinism."""

import copy

import numpy as np
import pytest
from pydrake.math import RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import add_arm, nominal_task_geometry
from drake_vsadmit.running.simulate import run_simulation

APPROACH_S = 1.6
CONTACT_S = 1.0
COMPARE_S = 0.3


@pytest.fixture(scope="module")
def approach():
    config = Config()
    assert config.case == "case1" and not config.saturation.enabled
    return run_simulation(config, duration_s=APPROACH_S)


def _all_finite(ts):
    return {k: bool(np.all(np.isfinite(v))) for k, v in ts.items()}


def test_run_covers_the_requested_time(approach):
    t = approach.timeseries["t"]
    assert approach.sim_time_s == pytest.approx(APPROACH_S)
    assert t[0] == 0.0 and t[-1] == pytest.approx(APPROACH_S)
    np.testing.assert_allclose(np.diff(t), Config().control.period_s, rtol=1e-6)


def test_no_nan_anywhere(approach):
    finite = _all_finite(approach.timeseries)
    assert all(finite.values()), [k for k, ok in finite.items() if not ok]
    assert np.all(np.isfinite(approach.timeseries["tau_cmd"]))
    assert np.all(np.isfinite(approach.timeseries["tau_applied"]))


def test_approach_converges_in_position(approach):
    ts = approach.timeseries
    t = ts["t"]
    err = np.linalg.norm(ts["p_tool"] - ts["p_d"], axis=1)
    assert err[0] > 0.1  # the 17 cm initial step (docs/modelling.md, 'Initial step')
    assert err[-1] < 1e-3
    assert np.all(err[t >= t[-1] - 0.1] < 1e-3)
    # Before the force command the reference is the desired path.
    np.testing.assert_allclose(ts["p_r"], ts["p_d"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(ts["F_d"], 0.0)


def test_approach_converges_in_the_image(approach):
    ts = approach.timeseries
    rms = np.sqrt(np.mean((ts["s_true"] - ts["s_d"]) ** 2, axis=1))
    assert rms[0] > 50.0
    assert rms[-1] < 1.0
    # Without pixel noise the measured features are the true ones.
    np.testing.assert_array_equal(ts["s"], ts["s_true"])


def test_no_contact_during_the_approach(approach):
    ts = approach.timeseries
    plane = Config().surface.top_center_W_m[2]
    assert np.all(ts["p_tool"][:, 2] > plane)
    np.testing.assert_allclose(ts["F_n"], 0.0, atol=1e-6)


# -- steady contact ---------------------------------------------------------------------------------------


def _ik_tool_position(config, p_target):
    """q with the tool tip at p_target and the task's tool orientation R_WT (Newton on the spatial Jacobian)."""
    R_WT, _ = nominal_task_geometry(config)
    plant = MultibodyPlant(0.0)
    add_arm(plant, config.robot)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    tip = plant.GetFrameByName(config.robot.tool_tip_frame)
    W = plant.world_frame()
    q = np.asarray(config.robot.q0_rad, dtype=float)
    for _ in range(50):
        plant.SetPositions(ctx, q)
        X = tip.CalcPoseInWorld(ctx)
        aa = (RotationMatrix(R_WT) @ X.rotation().inverse()).ToAngleAxis()
        err = np.concatenate((aa.axis() * aa.angle(), p_target - X.translation()))
        if np.linalg.norm(err) < 1e-12:
            return q
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kQDot, tip, np.zeros(3), W, W)
        q = q + np.linalg.lstsq(J, err, rcond=None)[0]
    raise AssertionError(f"IK did not converge: {err}")


def contact_config():
    """Start at rest 0.5 mm above the plane at the approach target, with the 10 N command from t = 0."""
    config = Config()
    target = np.array(config.trajectory.approach_target_W_m)
    q0 = _ik_tool_position(config, target)
    # The task orientation R_WT is that of q(0): unchanged by construction.
    config.robot.q0_rad = q0.tolist()
    traj = config.trajectory
    traj.approach_end_s = 1e-3
    traj.approach_cubic_m_per_s3 = 0.0
    traj.hold_end_s = 100.0
    traj.force_start_s = 0.0
    return config.validate()


@pytest.fixture(scope="module")
def contact():
    return run_simulation(contact_config(), duration_s=CONTACT_S)


def test_contact_start_is_consistent():
    config = contact_config()
    R0, _ = nominal_task_geometry(Config())
    R1, _ = nominal_task_geometry(config)
    np.testing.assert_allclose(R1, R0, atol=1e-10)
    assert config.trajectory.approach_target_W_m[2] > config.surface.top_center_W_m[2]


def test_steady_contact_force_is_stiffness_times_penetration(contact):
    """At rest in contact, Hunt-Crossley gives F = K_e x: the force sensor reads K_e (plane - tool tip)."""
    ts, config = contact.timeseries, contact.config
    assert all(_all_finite(ts).values())
    t = ts["t"]
    K_e = config.surface.stiffness_N_per_m
    plane = config.surface.top_center_W_m[2]
    late = t >= t[-1] - 0.2
    penetration = plane - ts["p_tool"][late, 2]
    assert np.all(penetration > 0)
    speed = np.abs(np.gradient(ts["p_tool"][late, 2], t[late]))
    d = config.surface.damping_N_s_per_m / config.surface.damping_reference_force_N
    assert np.max(1.5 * d * speed) < 1e-4  # the dissipation term is negligible: quasi-static
    np.testing.assert_allclose(ts["F_n"][late], K_e * penetration, rtol=1e-3)


def test_contact_force_converges_to_command(contact):
    ts, config = contact.timeseries, contact.config
    F_d = config.trajectory.force_N
    np.testing.assert_array_equal(ts["F_d"], F_d)
    # More than three time constants of the force loop (about 0.3 s, docs/modelling.md, 'Stiffness ratio ρ') after
    # the start.
    assert abs(ts["F_n"][-1] - F_d) < 0.02 * F_d
    # The tangential position stays on p_d within the paper's 1e-4 m; along the normal it follows p_r.
    tangential = np.linalg.norm(ts["p_tool"][-100:, :2] - ts["p_d"][-100:, :2], axis=1)
    assert np.all(tangential < 1e-4)
    np.testing.assert_allclose(ts["p_tool"][-100:, 2], ts["p_r"][-100:, 2], atol=1e-4)
    # The reference went into the surface by about F_d / K_e below the tool's contact point.
    assert ts["p_r"][-1, 2] < config.surface.top_center_W_m[2]


def test_default_integrator_is_accurate_in_contact(contact):
    """The default error-controlled RK3 (accuracy 1e-4, h <= 1 ms) against a tight RK5 over the contact onset."""
    reference = copy.deepcopy(contact.config)
    sim = reference.simulation.simulator
    sim.integration_scheme, sim.accuracy, sim.max_step_size = "runge_kutta5", 1e-9, 2.5e-4
    ref = run_simulation(reference, duration_s=COMPARE_S).timeseries
    ts = contact.timeseries
    n = len(ref["t"])
    np.testing.assert_array_equal(ts["t"][:n], ref["t"])
    assert np.max(ref["F_n"]) > 5.0  # the window includes the contact onset
    np.testing.assert_allclose(ts["p_tool"][:n], ref["p_tool"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(ts["F_n"][:n], ref["F_n"], rtol=0, atol=1e-2)
    default = Config().simulation.simulator
    assert (default.integration_scheme, default.accuracy) == (
        contact.config.simulation.simulator.integration_scheme,
        contact.config.simulation.simulator.accuracy,
    )


# -- determinism --------------------------------------------------------------------------------------------


def _noisy_config(seed):
    """Every random source switched on (pixel, force and torque noise) with saturation."""
    config = Config()
    config.seed = seed
    config.camera.pixel_noise_std_px = 0.025
    config.force_sensor.noise_std_N = 0.025
    config.saturation.enabled = True
    config.saturation.disturbance_fraction = 0.01
    return config.validate()


def test_runs_are_bitwise_repeatable_and_seeded():
    a = run_simulation(_noisy_config(3), duration_s=0.05).timeseries
    b = run_simulation(_noisy_config(3), duration_s=0.05).timeseries
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    c = run_simulation(_noisy_config(4), duration_s=0.05).timeseries
    assert not np.array_equal(a["s"], c["s"])
    assert not np.array_equal(a["tau_applied"], c["tau_applied"])
    # The noise is where it should be: measured minus true features.
    noise = a["s"][1:] - a["s_true"][1:]
    assert 0.015 < np.std(noise) < 0.035
