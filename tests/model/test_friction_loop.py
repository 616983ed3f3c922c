"""The friction loop's maths: tip compliance, loop gain, the force loop's boundary (against Routh-Hurwitz)."""

import numpy as np
import pytest

from drake_vsadmit.model.friction_loop import (
    admittance_friction_polynomials,
    critical_friction,
    critical_loop_gain,
    force_error_rms_per_mu,
    friction_lag,
    friction_loop_gain,
    pvfc_friction_polynomials,
    tip_compliance,
)

N = np.array([0.0, 0.0, 1.0])


def test_point_mass_compliance_is_one_over_mass_times_stiffness():
    C = tip_compliance(2.0 * np.eye(3), np.eye(3), 50.0)
    np.testing.assert_allclose(C, np.eye(3) / 100.0)


def test_compliance_is_the_static_displacement_of_the_pd():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(6, 6))
    M = A @ A.T + 6 * np.eye(6)
    J = rng.normal(size=(3, 6))
    f = rng.normal(size=3)
    # the PD's equilibrium: kappa M dq = J^T f (the law's M q''_cmd = -kappa M dq balances the tip force)
    dq = np.linalg.solve(50.0 * M, J.T @ f)
    C = tip_compliance(M, J, 50.0)
    np.testing.assert_allclose(C @ f, J @ dq, rtol=1e-12)
    np.testing.assert_allclose(C, C.T, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(C) > 0)


def test_loop_gain_sign_and_critical_friction():
    C = np.array([[8e-3, 0.0, 0.0], [0.0, 8e-3, 0.0], [4e-3, 0.0, 2e-3]])  # sliding along +x pushes the tip up (+z)
    assert friction_loop_gain(C, N, np.array([1.0, 0.0, 0.0]), 0.1, 1e4) == pytest.approx(4.0)
    assert friction_loop_gain(C, N, np.array([-1.0, 0.0, 0.0]), 0.1, 1e4) == pytest.approx(-4.0)
    dirs = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert critical_friction([C] * 3, N, dirs, 1e4) == pytest.approx(1.0 / 40.0)
    assert critical_friction([C], N, dirs[2:], 1e4) == float("inf")  # no coupling along y
    assert friction_lag(C, N, np.array([1.0, 0.0, 0.0]), 0.5, 10.0) == pytest.approx(0.04)


def test_pvfc_boundary_is_routh_hurwitz():
    K_dv, K_pv, K_pf, K_if, K_e = 20.0, 50.0, 0.01, 0.03, 1e4
    p0, p1 = pvfc_friction_polynomials(K_dv, K_pv, K_pf, K_if, K_e)
    # s^3 + K_dv s^2 + (K_pv (1 - g) + K_e K_pf) s + K_e K_if: stable iff K_dv (K_pv (1 - g) + K_e K_pf) > K_e K_if
    expected = 1.0 + K_e * K_pf / K_pv - K_e * K_if / (K_dv * K_pv)
    assert critical_loop_gain(p0, p1) == pytest.approx(expected, rel=1e-5)


def test_admittance_boundary_puts_a_root_on_the_imaginary_axis():
    p0, p1 = admittance_friction_polynomials(0.1, 10.0, 50.0, 0.02, 0.08, 1e4, 5.0, 10.0)
    # without friction: the force loop's documented poles (-61, -35, -3.74 rad/s) and the feature loop's -5, -10
    roots = np.sort(np.roots(p0).real)
    np.testing.assert_allclose(roots, [-61.0, -35.0, -10.0, -5.0, -3.74], rtol=2e-2)
    g = critical_loop_gain(p0, p1)
    assert 1.0 < g < 1e3
    edge = np.roots(np.polysub(p0, g * p1))
    assert np.min(np.abs(edge.real)) < 1e-3 * np.max(np.abs(edge))
    assert np.max(np.roots(np.polysub(p0, 0.99 * g * p1)).real) < 0


def test_force_error_transfer_vanishes_at_dc_and_scales_with_coupling():
    p0, p1 = admittance_friction_polynomials(0.1, 10.0, 50.0, 0.02, 0.08, 1e4, 5.0, 10.0)
    assert force_error_rms_per_mu(p0, p1, 0.0, 10.0, 1e4, 3e-3) == 0.0  # the force integral removes a constant
    one = force_error_rms_per_mu(p0, p1, 0.5, 10.0, 1e4, 3e-3)
    assert force_error_rms_per_mu(p0, p1, 0.5, 10.0, 1e4, 6e-3) == pytest.approx(2 * one)
    with pytest.raises(ValueError, match="unstable without friction"):
        critical_loop_gain(np.array([1.0, -1.0]), np.array([0.0, 1.0]))


def test_a_force_off_the_tip_is_the_tip_force_plus_its_moment():
    """Drake's Jacobian of a point r from the tip: J_r^T f = J_tip^T f + J_w^T (r x f), so a force cancelled at the
    tip leaves exactly tip_displacement_from_moment(r x f)."""
    from pydrake.multibody.tree import JacobianWrtVariable  # noqa: PLC0415

    from drake_vsadmit.config import Config  # noqa: PLC0415
    from drake_vsadmit.model.friction_loop import tip_displacement_from_moment  # noqa: PLC0415
    from drake_vsadmit.model.robot import ArmModel  # noqa: PLC0415

    model = ArmModel.from_config(Config())
    q = np.array(Config().robot.q0_rad) + 0.1
    _, J_tip = model.tip_kinematics(q, np.zeros(6))
    J_w = model.tool_jacobian()[3:]
    M = model.mass_matrix()
    r_W, f_W = np.array([0.0, 0.0, 5e-4]), np.array([-4.0, 3.0, 10.0])
    frame, W = model.contact_frame, model.plant.world_frame()
    R_WF = frame.CalcPoseInWorld(model.context).rotation().matrix()
    J_r = model.plant.CalcJacobianTranslationalVelocity(
        model.context, JacobianWrtVariable.kV, frame, R_WF.T @ r_W, W, W
    )
    through_r = J_tip @ np.linalg.solve(50.0 * M, J_r.T @ f_W)
    split = tip_compliance(M, J_tip, 50.0) @ f_W + tip_displacement_from_moment(M, J_tip, J_w, np.cross(r_W, f_W), 50.0)
    np.testing.assert_allclose(split, through_r, rtol=1e-9, atol=1e-15)
