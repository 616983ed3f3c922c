"""ArmModel.evaluate: feature Jacobian and its derivative against finite differences, dynamics against Drake."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.station.diagram import build_diagram
from tests.helpers import true_features as _true_features

CONFIG = Config()
P_WA = np.asarray(CONFIG.camera.features_W_m)
Q0 = np.asarray(CONFIG.robot.q0_rad)
MODEL = ArmModel.from_config(CONFIG)
RNG = np.random.default_rng(0)
# q0 and a few configurations near it (the features stay in view), with generic velocities/accelerations.
STATES = [(Q0 + RNG.uniform(-0.1, 0.1, 6) * k, RNG.uniform(-0.5, 0.5, 6), RNG.uniform(-2.0, 2.0, 6)) for k in (0, 1, 1)]


def true_features(q, model=MODEL):
    return _true_features(model, q, P_WA)


def evaluate(q, v, model=MODEL):
    s, Z = true_features(q)
    return model.evaluate(q, v, s, Z)


@pytest.mark.parametrize("state", STATES)
def test_feature_jacobian_columns_match_finite_differences(state):
    q, v, _ = state
    fd = evaluate(q, v)
    assert fd.J_s.shape == (8, 6)
    h = 1e-6
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        col = (true_features(q + dq)[0] - true_features(q - dq)[0]) / (2 * h)
        np.testing.assert_allclose(fd.J_s[:, j], col, rtol=1e-5, atol=1e-5 * np.max(np.abs(fd.J_s)))


@pytest.mark.parametrize("state", STATES)
def test_feature_velocity_along_a_motion(state):
    """J_s q_dot equals d/dt s(q(t)) along q(t) = q0 + t v + t^2/2 a, at t = 0 (where q_dot = v)."""
    q, v, a = state
    fd = evaluate(q, v)
    h = 1e-5

    def s_at(t):
        return true_features(q + t * v + 0.5 * t**2 * a)[0]

    s_dot = (s_at(h) - s_at(-h)) / (2 * h)
    np.testing.assert_allclose(fd.J_s @ v, s_dot, rtol=0, atol=1e-6 * np.max(np.abs(s_dot)) + 1e-6)
    np.testing.assert_allclose(fd.s_dot, fd.J_s @ v, rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("state", STATES)
def test_jdot_v_is_the_feature_acceleration_at_zero_joint_acceleration(state):
    """Along q(t) = q0 + t v (q_ddot = 0): s_ddot = J_s_dot q_dot, as d/dt (J_s(q(t)) v) and as d^2 s/dt^2."""
    q, v, _ = state
    fd = evaluate(q, v)
    h = 1e-4
    scale = np.max(np.abs(fd.Jdot_s_v))
    assert scale > 1.0  # a real curvature term, not trivially zero
    Jp = evaluate(q + h * v, v).J_s
    Jm = evaluate(q - h * v, v).J_s
    np.testing.assert_allclose((Jp - Jm) @ v / (2 * h), fd.Jdot_s_v, rtol=0, atol=1e-5 * scale)
    sp, s0, sm = (true_features(q + t * v)[0] for t in (h, 0.0, -h))
    np.testing.assert_allclose((sp - 2 * s0 + sm) / h**2, fd.Jdot_s_v, rtol=0, atol=1e-3 * scale)


@pytest.mark.parametrize("state", STATES)
def test_feature_acceleration_with_joint_acceleration(state):
    """s_ddot = J_s q_ddot + J_s_dot q_dot along q(t) = q0 + t v + t^2/2 a."""
    q, v, a = state
    fd = evaluate(q, v)
    h = 1e-4
    sp, s0, sm = (true_features(q + t * v + 0.5 * t**2 * a)[0] for t in (h, 0.0, -h))
    s_ddot = (sp - 2 * s0 + sm) / h**2
    np.testing.assert_allclose(fd.J_s @ a + fd.Jdot_s_v, s_ddot, rtol=0, atol=1e-3 * np.max(np.abs(s_ddot)))


def test_feature_jacobian_has_full_column_rank_along_the_task():
    for q, v, _ in STATES:
        sv = np.linalg.svd(evaluate(q, v).J_s, compute_uv=False)
        assert sv[-1] > 1e-3 * sv[0]


@pytest.mark.parametrize("state", STATES)
def test_mass_matrix_symmetric_positive_definite(state):
    q, v, _ = state
    M = evaluate(q, v).M
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * np.max(np.abs(M)))
    assert np.min(np.linalg.eigvalsh(0.5 * (M + M.T))) > 0


def test_dynamics_match_the_simulated_plant():
    """M, C v, tau_g, J_tip of the controller's private model equal those of the simulated plant."""
    built = build_diagram(CONFIG, log=False)
    plant = built.robot.plant
    ctx = plant.CreateDefaultContext()
    for q, v, _ in STATES:
        fd = evaluate(q, v)
        plant.SetPositions(ctx, built.robot.arm, q)
        plant.SetVelocities(ctx, built.robot.arm, v)
        np.testing.assert_allclose(fd.M, plant.CalcMassMatrix(ctx), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(fd.Cv, plant.CalcBiasTerm(ctx), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(fd.tau_g, plant.CalcGravityGeneralizedForces(ctx), rtol=1e-12, atol=1e-12)
        J = plant.CalcJacobianTranslationalVelocity(
            ctx,
            JacobianWrtVariable.kV,
            built.robot.tool_tip_frame,
            np.zeros(3),
            plant.world_frame(),
            plant.world_frame(),
        )
        np.testing.assert_allclose(fd.J_tip, J, rtol=1e-12, atol=1e-14)


def test_coriolis_term_is_quadratic_in_velocity():
    q, v, _ = STATES[1]
    Cv1 = evaluate(q, v).Cv
    Cv2 = evaluate(q, 2.0 * v).Cv
    assert np.max(np.abs(Cv1)) > 0
    np.testing.assert_allclose(Cv2, 4.0 * Cv1, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(evaluate(q, np.zeros(6)).Cv, 0.0, atol=1e-14)


def test_gravity_torque_is_minus_the_gradient_of_potential_energy():
    plant = MODEL.plant
    ctx = plant.CreateDefaultContext()
    q = STATES[1][0]
    tau_g = evaluate(q, np.zeros(6)).tau_g
    h = 1e-6
    grad = np.empty(6)
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        plant.SetPositions(ctx, q + dq)
        up = plant.CalcPotentialEnergy(ctx)
        plant.SetPositions(ctx, q - dq)
        grad[j] = (up - plant.CalcPotentialEnergy(ctx)) / (2 * h)
    np.testing.assert_allclose(tau_g, -grad, rtol=1e-6, atol=1e-6 * np.max(np.abs(tau_g)))


def test_kinetic_energy_uses_the_mass_matrix():
    plant = MODEL.plant
    ctx = plant.CreateDefaultContext()
    q, v, _ = STATES[2]
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    M = evaluate(q, v).M
    assert 0.5 * v @ M @ v == pytest.approx(plant.CalcKineticEnergy(ctx), rel=1e-10)


def test_inertia_uncertainty_adds_a_fraction_of_the_diagonal():
    q, v, _ = STATES[1]
    nominal = evaluate(q, v).M
    perturbed_model = ArmModel.from_config(CONFIG, inertia_uncertainty=0.05)
    M_hat = evaluate(q, v, model=perturbed_model).M
    np.testing.assert_allclose(M_hat, nominal + 0.05 * np.diag(np.diag(nominal)), rtol=1e-14, atol=1e-15)
    # Only the model is perturbed: C v and g are those of the nominal arm.
    np.testing.assert_allclose(evaluate(q, v, model=perturbed_model).Cv, evaluate(q, v).Cv, rtol=1e-14)
    config = Config()
    config.control.inertia_uncertainty = 0.05
    from_config = ArmModel.from_config(config)
    np.testing.assert_allclose(evaluate(q, v, model=from_config).M, M_hat, rtol=1e-14)
