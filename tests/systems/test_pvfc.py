"""PVFC (eqs. 56-57): vision part against forward dynamics, force-integral sign, contact compensation, ports."""

import numpy as np
import pytest

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.systems import PVFC
from drake_vsadmit.systems.pvfc import pvfc_torque
from tests.helpers import forward_dynamics as _forward_dynamics
from tests.helpers import true_features as _true_features

CONFIG = Config()
P_WA = np.asarray(CONFIG.camera.features_W_m)
Q0 = np.asarray(CONFIG.robot.q0_rad)
N_W = np.array([0.0, 0.0, 1.0])
T = CONFIG.control.period_s
MODEL = ArmModel.from_config(CONFIG)
RNG = np.random.default_rng(21)
Q = Q0 + RNG.uniform(-0.08, 0.08, 6)
V = RNG.uniform(-0.4, 0.4, 6)
GAINS = dict(K_dv=CONFIG.pvfc.K_dv, K_pv=CONFIG.pvfc.K_pv, K_pf=0.5, K_if=2.0)


def true_features(q, model=MODEL):
    return _true_features(model, q, P_WA)


def forward_dynamics(q, v, tau, F_n=0.0):
    return _forward_dynamics(MODEL, q, v, tau, F_n, N_W)


S, Z = true_features(Q)
FD = MODEL.evaluate(Q, V, S, Z)
MODEL.set_state(Q, V)
J_TOOL = MODEL.tool_jacobian()


def torque(a_vision, a_force=0.0, F_n=0.0):
    return pvfc_torque(FD.M, FD.Cv, FD.tau_g, FD.J_s, FD.Jdot_s_v, J_TOOL, FD.J_tip, N_W, a_vision, a_force, F_n)


# -- pvfc_torque ----------------------------------------------------------------------------------------------


def test_vision_part_closed_form_and_least_squares_feature_acceleration():
    a_vision = np.random.default_rng(22).normal(scale=200.0, size=8)
    tau = torque(a_vision)
    expected = FD.M @ np.linalg.pinv(FD.J_s) @ (a_vision - FD.Jdot_s_v) + FD.Cv - FD.tau_g
    np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9 * np.max(np.abs(expected)))
    # Through Drake's forward dynamics: q_ddot is the least-squares solution of J_s q_ddot = a - J_s_dot q_dot.
    qdd = forward_dynamics(Q, V, tau)
    J = FD.J_s
    lhs, rhs = J.T @ J @ qdd, J.T @ (a_vision - FD.Jdot_s_v)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-8, atol=1e-8 * np.max(np.abs(rhs)))


def test_vision_part_feasible_acceleration_is_realised_exactly():
    a = np.random.default_rng(23).normal(size=6)
    qdd = forward_dynamics(Q, V, torque(FD.J_s @ a + FD.Jdot_s_v))
    np.testing.assert_allclose(qdd, a, rtol=1e-8, atol=1e-8)


def test_zero_commands_compensate_gravity_and_coriolis():
    np.testing.assert_allclose(forward_dynamics(Q, V, torque(FD.Jdot_s_v)), 0.0, atol=1e-8)


@pytest.mark.parametrize("a_force", [3.0, -3.0])
def test_force_term_accelerates_tool_along_minus_a_force_n(a_force):
    """tau_2 = -M J+ [a_force n; 0]: the tip acceleration changes by -a_force n, the tool's angular one by 0."""
    a_vision = np.random.default_rng(24).normal(scale=50.0, size=8)
    qdd0 = forward_dynamics(Q, V, torque(a_vision))
    qdd1 = forward_dynamics(Q, V, torque(a_vision, a_force))
    d_acc = J_TOOL @ (qdd1 - qdd0)  # J_dot q_dot cancels in the difference
    np.testing.assert_allclose(d_acc[:3], -a_force * N_W, atol=1e-8 * abs(a_force))
    np.testing.assert_allclose(d_acc[3:], 0.0, atol=1e-8 * abs(a_force))
    assert np.sign(d_acc[2]) == -np.sign(a_force)


@pytest.mark.parametrize("a_force", [0.0, 1.5])
def test_contact_compensation_cancels_contact_force(a_force):
    a_vision = np.random.default_rng(25).normal(scale=100.0, size=8)
    qdd_free = forward_dynamics(Q, V, torque(a_vision, a_force, 0.0), 0.0)
    qdd_contact = forward_dynamics(Q, V, torque(a_vision, a_force, 12.0), 12.0)
    np.testing.assert_allclose(qdd_contact, qdd_free, rtol=1e-9, atol=1e-9)
    # Without the compensation the push changes the motion, lifting the tool (+z).
    qdd_uncomp = forward_dynamics(Q, V, torque(a_vision, a_force, 0.0), 12.0)
    assert (FD.J_tip @ (qdd_uncomp - qdd_free))[2] > 1e-3


# -- the PVFC system -----------------------------------------------------------------------------------------


def _pvfc(**kwargs):
    args = dict(GAINS, n_W=N_W, period_s=T)
    args.update(kwargs)
    return PVFC(model=ArmModel.from_config(CONFIG), **args)


def _fix(system, context, **values):
    for name, value in values.items():
        system.GetInputPort(name).FixValue(context, np.atleast_1d(np.asarray(value, dtype=float)))


def _context(system, s_d=None, s_d_dot=None, s_d_ddot=None, F_d=10.0, F_meas=10.0):
    context = system.CreateDefaultContext()
    _fix(
        system,
        context,
        state=np.concatenate((Q, V)),
        s=S,
        Z=Z,
        s_d=S if s_d is None else s_d,
        s_d_dot=FD.s_dot if s_d_dot is None else s_d_dot,
        s_d_ddot=np.zeros(8) if s_d_ddot is None else s_d_ddot,
        F_d=F_d,
        F_meas=F_meas,
    )
    system.ExecuteInitializationEvents(context)
    return context


def _tick(system, context):
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def _integral(context):
    return context.get_discrete_state(2).value()[0]


def test_initialization_torque_and_zero_integral():
    system = _pvfc()
    context = _context(system)
    np.testing.assert_allclose(system.GetOutputPort("tau").Eval(context), FD.Cv - FD.tau_g, rtol=1e-12, atol=1e-12)
    assert _integral(context) == 0.0


def test_e_s_output_is_s_minus_s_d_and_pd_pulls_features_to_s_d():
    rng = np.random.default_rng(26)
    delta = rng.normal(scale=5.0, size=8)
    system = _pvfc()
    context = _context(system, s_d=S - delta)
    _tick(system, context)
    np.testing.assert_allclose(system.GetOutputPort("e_c").Eval(context), delta, rtol=1e-12, atol=1e-12)
    tau = system.GetOutputPort("tau").Eval(context)
    # Velocities match (e_s_dot = 0), s_d_ddot = 0: a_vision = -K_pv e_s and the realised feature acceleration
    # opposes the error: e_s . s_ddot = -K_pv |P e_s|^2 < 0, P the projection on range(J_s).
    qdd = forward_dynamics(Q, V, tau, 10.0)
    s_ddot = FD.J_s @ qdd + FD.Jdot_s_v
    P = FD.J_s @ np.linalg.pinv(FD.J_s)
    np.testing.assert_allclose(P @ s_ddot, -GAINS["K_pv"] * P @ delta, rtol=1e-7, atol=1e-7 * np.max(np.abs(delta)))
    assert delta @ s_ddot < 0


def test_feature_velocity_error_is_damped():
    """e_s = 0, s_dot - s_d_dot = w: a_vision = -K_dv w (P-projected)."""
    w = np.random.default_rng(27).normal(scale=20.0, size=8)
    system = _pvfc()
    context = _context(system, s_d_dot=FD.s_dot - w)
    tau = system.control(context).tau
    qdd = forward_dynamics(Q, V, tau, 10.0)
    P = FD.J_s @ np.linalg.pinv(FD.J_s)
    np.testing.assert_allclose(
        P @ (FD.J_s @ qdd + FD.Jdot_s_v), -GAINS["K_dv"] * P @ w, rtol=1e-7, atol=1e-7 * np.max(np.abs(w))
    )


@pytest.mark.parametrize("F_meas, F_d", [(4.0, 10.0), (13.0, 10.0)])
def test_force_integral_sign_and_tool_acceleration(F_meas, F_d):
    """e_f = F_d - F_meas > 0 (too little force): the integral grows and the force terms push the tool into the
    plane (tip acceleration -z); e_f < 0 the opposite."""
    e_f = F_d - F_meas
    system = _pvfc()
    context = _context(system, F_d=F_d, F_meas=F_meas)
    ticks = 20
    integrals = [_integral(context)]
    for _ in range(ticks):
        _tick(system, context)
        integrals.append(_integral(context))
    np.testing.assert_allclose(integrals, e_f * T * np.arange(ticks + 1), rtol=1e-12, atol=1e-15)
    assert np.sign(np.diff(integrals)).tolist() == [np.sign(e_f)] * ticks
    # Torque with the force error and integral against the same inputs with e_f = 0 and no integral (the same
    # F_meas, so the contact compensation is the same in both).
    tau = system.control(context).tau
    baseline = _pvfc()
    tau0 = baseline.control(_context(baseline, F_d=F_meas, F_meas=F_meas)).tau
    d_acc = J_TOOL @ (forward_dynamics(Q, V, tau, F_meas) - forward_dynamics(Q, V, tau0, F_meas))
    a_force = GAINS["K_pf"] * e_f + GAINS["K_if"] * integrals[-1]
    np.testing.assert_allclose(d_acc[:3], -a_force * N_W, atol=1e-8 * abs(a_force))
    np.testing.assert_allclose(d_acc[3:], 0.0, atol=1e-8 * abs(a_force))
    assert np.sign(d_acc[2]) == -np.sign(e_f)


def test_integral_term_alone_has_the_same_sign():
    """After the error vanishes (F_meas = F_d) the accumulated integral still pushes in the same direction."""
    system = _pvfc(K_pf=0.0)
    context = _context(system, F_d=10.0, F_meas=6.0)
    for _ in range(10):
        _tick(system, context)
    _fix(system, context, F_meas=10.0)
    tau = system.control(context).tau
    baseline = _pvfc()
    tau0 = baseline.control(_context(baseline, F_d=10.0, F_meas=10.0)).tau
    d_acc = FD.J_tip @ (forward_dynamics(Q, V, tau, 10.0) - forward_dynamics(Q, V, tau0, 10.0))
    np.testing.assert_allclose(d_acc, -GAINS["K_if"] * 4.0 * 10 * T * N_W, atol=1e-9)
    assert d_acc[2] < 0


def test_system_torque_compensates_the_measured_contact_force():
    """Same commands, different measured force F: the arm's motion under the actual push F n is the same."""
    system = _pvfc(K_pf=0.0, K_if=0.0)
    tau_a = system.control(_context(system, F_d=0.0, F_meas=0.0)).tau
    tau_b = system.control(_context(system, F_d=9.0, F_meas=9.0)).tau
    np.testing.assert_allclose(
        forward_dynamics(Q, V, tau_b, 9.0), forward_dynamics(Q, V, tau_a, 0.0), rtol=1e-9, atol=1e-9
    )
    np.testing.assert_allclose(tau_b - tau_a, -FD.J_tip.T @ (9.0 * N_W), rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize(
    "kwargs",
    [{"K_dv": -1.0}, {"K_pv": -0.1}, {"K_pf": -1e-6}, {"K_if": -2.0}, {"K_pv": float("nan")}, {"period_s": 0.0}],
)
def test_invalid_gains_raise(kwargs):
    with pytest.raises(ValueError):
        _pvfc(**kwargs)
