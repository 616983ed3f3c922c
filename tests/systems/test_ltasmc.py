"""LTASMC (eqs. 29-35): adaptive laws, computed torque against Drake forward dynamics, ports, short closed loop."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.integrate import solve_ivp

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.running.simulate import collect_timeseries, make_simulator
from drake_vsadmit.station.diagram import build_diagram
from drake_vsadmit.systems import LTASMC
from drake_vsadmit.systems.ltasmc import (
    computed_torque,
    feature_acceleration_command,
    sliding_variable,
    update_gain,
)
from tests.helpers import forward_dynamics as _forward_dynamics
from tests.helpers import true_features as _true_features

CONFIG = Config()
P_WA = np.asarray(CONFIG.camera.features_W_m)
Q0 = np.asarray(CONFIG.robot.q0_rad)
N_W = np.array([0.0, 0.0, 1.0])
T = CONFIG.control.period_s
MODEL = ArmModel.from_config(CONFIG)
RNG = np.random.default_rng(42)
Q = Q0 + RNG.uniform(-0.08, 0.08, 6)
V = RNG.uniform(-0.4, 0.4, 6)


def true_features(q, model=MODEL):
    return _true_features(model, q, P_WA)


def forward_dynamics(q, v, tau, F_n=0.0):
    return _forward_dynamics(MODEL, q, v, tau, F_n, N_W)


# -- pure functions -----------------------------------------------------------------------------------------


def test_sliding_variable_definition():
    rng = np.random.default_rng(1)
    e, ed, x1, x1d, lam = (rng.normal(size=8) for _ in range(5))
    e_c, e_c_dot, r = sliding_variable(e, ed, x1, x1d, lam)
    np.testing.assert_allclose(e_c, e - x1)
    np.testing.assert_allclose(e_c_dot, ed - x1d)
    np.testing.assert_allclose(r, (ed - x1d) + lam * (e - x1))


def test_feature_acceleration_command_terms():
    rng = np.random.default_rng(2)
    s_r_ddot, x1d, x2, ecd, r, k = (rng.normal(size=8) for _ in range(6))
    lam, phi, h1, h2 = (rng.uniform(1.0, 20.0, 8) for _ in range(4))
    v = feature_acceleration_command(s_r_ddot, x1d, x2, ecd, r, k, lam, phi, h1, h2)
    np.testing.assert_allclose(v, s_r_ddot - h1 * x1d - h2 * x2 - lam * ecd - k * np.sign(r) - phi * r)
    z = np.zeros(8)
    np.testing.assert_array_equal(feature_acceleration_command(s_r_ddot, z, z, z, z, k, lam, phi, h1, h2), s_r_ddot)


@pytest.mark.parametrize("r_abs, k0, mu", [(3.0, 0.0, 200.0), (0.5, 2.0, 200.0), (10.0, 0.1, 5.0), (0.0, 1.0, 50.0)])
def test_leakage_law_is_the_exact_solution_of_its_ode(r_abs, k0, mu):
    """k_dot = |r| - mu k with |r| constant over one period, from an accurate ODE solution."""
    m = 3
    r = np.array([r_abs, -r_abs, r_abs])
    k = np.full(m, k0)
    mu_v = np.full(m, mu)
    out = update_gain(k, r, "leakage", mu_v, np.ones(m), T)
    sol = solve_ivp(lambda _, x: np.abs(r) - mu_v * x, (0.0, T), k, method="DOP853", rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(out, sol.y[:, -1], rtol=1e-10, atol=1e-15)
    # Closed form and the semigroup property: N steps of T equal one step of N T.
    closed = k0 * np.exp(-mu * 7 * T) + r_abs / mu * (1 - np.exp(-mu * 7 * T))
    x = k.copy()
    for _ in range(7):
        x = update_gain(x, r, "leakage", mu_v, np.ones(m), T)
    np.testing.assert_allclose(x, closed, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(update_gain(k, r, "leakage", mu_v, np.ones(m), 7 * T), closed, rtol=1e-12, atol=1e-15)
    # Equilibrium |r| / mu.
    np.testing.assert_allclose(
        update_gain(np.abs(r) / mu_v, r, "leakage", mu_v, np.ones(m), T), np.abs(r) / mu_v, rtol=1e-12, atol=1e-15
    )


@settings(max_examples=80, deadline=None)
@given(
    arrays(float, 8, elements=st.floats(0.0, 1e6)),
    arrays(float, 8, elements=st.floats(-1e6, 1e6)),
    arrays(float, 8, elements=st.floats(1e-3, 1e4)),
    st.floats(1e-5, 1.0),
)
def test_leakage_gain_never_negative(k, r, mu, period):
    out = update_gain(k, r, "leakage", mu, np.ones(8), period)
    assert np.all(out >= 0.0)
    # It lies between the old gain and the equilibrium |r| / mu.
    lo, hi = np.minimum(k, np.abs(r) / mu), np.maximum(k, np.abs(r) / mu)
    assert np.all(out >= lo * (1 - 1e-12)) and np.all(out <= hi * (1 + 1e-12))


def test_integral_law_grows_linearly_and_static_law():
    r = np.array([2.0, -3.0, 0.0])
    a = np.array([0.5, 2.0, 1.0])
    k = np.array([1.0, 0.0, 4.0])
    for n in range(1, 20):
        k = update_gain(k, r, "integral", np.ones(3), a, T)
        np.testing.assert_allclose(k, np.array([1.0, 0.0, 4.0]) + n * a * np.abs(r) * T, rtol=1e-12)
    np.testing.assert_array_equal(update_gain(k, r, "static", np.ones(3), a, T), a * np.abs(r))
    with pytest.raises(ValueError):
        update_gain(k, r, "quadratic", np.ones(3), a, T)


@pytest.mark.parametrize("F_n", [0.0, 10.0])
def test_computed_torque_realises_the_feature_acceleration_command(F_n):
    """Through Drake's forward dynamics (with the plane's push): J_s+ (J_s q_ddot + J_s_dot q_dot) = J_s+ v_cmd."""
    s, Z = true_features(Q)
    fd = MODEL.evaluate(Q, V, s, Z)
    v_cmd = np.random.default_rng(3).normal(scale=200.0, size=8)
    tau = computed_torque(fd, v_cmd, F_n, N_W)
    qdd = forward_dynamics(Q, V, tau, F_n)
    J = fd.J_s
    lhs = np.linalg.pinv(J) @ (J @ qdd + fd.Jdot_s_v)
    rhs = np.linalg.pinv(J) @ v_cmd
    np.testing.assert_allclose(lhs, rhs, rtol=1e-8, atol=1e-8 * np.max(np.abs(rhs)))
    # The closed loop feature acceleration is P v + (I - P) J_s_dot q_dot, P = J_s J_s+.
    P = J @ np.linalg.pinv(J)
    np.testing.assert_allclose(
        J @ qdd + fd.Jdot_s_v, P @ v_cmd + (np.eye(8) - P) @ fd.Jdot_s_v, rtol=1e-8, atol=1e-8 * np.max(np.abs(v_cmd))
    )


def test_computed_torque_contact_term_cancels_the_contact_force():
    s, Z = true_features(Q)
    fd = MODEL.evaluate(Q, V, s, Z)
    v_cmd = np.random.default_rng(4).normal(scale=100.0, size=8)
    qdd_free = forward_dynamics(Q, V, computed_torque(fd, v_cmd, 0.0, N_W), 0.0)
    qdd_contact = forward_dynamics(Q, V, computed_torque(fd, v_cmd, 12.0, N_W), 12.0)
    np.testing.assert_allclose(qdd_contact, qdd_free, rtol=1e-9, atol=1e-9)
    # Without compensation the push would change the motion.
    assert np.max(np.abs(forward_dynamics(Q, V, computed_torque(fd, v_cmd, 0.0, N_W), 12.0) - qdd_free)) > 1e-3


def test_computed_torque_in_range_reproduces_joint_acceleration():
    """v_cmd = J_s a + J_s_dot q_dot (a feasible feature acceleration) gives q_ddot = a exactly."""
    s, Z = true_features(Q)
    fd = MODEL.evaluate(Q, V, s, Z)
    a = np.random.default_rng(5).normal(size=6)
    qdd = forward_dynamics(Q, V, computed_torque(fd, fd.J_s @ a + fd.Jdot_s_v, 0.0, N_W))
    np.testing.assert_allclose(qdd, a, rtol=1e-8, atol=1e-8)


# -- the LTASMC system --------------------------------------------------------------------------------------


def _controller(use_adm=True, k0=None, model=None):
    lt, adm = CONFIG.ltasmc, CONFIG.auxiliary_dynamics
    return LTASMC(
        model=model or ArmModel.from_config(CONFIG),
        lambda_=lt.lambda_,
        phi=lt.phi,
        mu=lt.mu,
        k0=lt.k0 if k0 is None else k0,
        h1=adm.h1 if use_adm else None,
        h2=adm.h2 if use_adm else None,
        n_W=N_W,
        period_s=T,
    )


def _fix(system, context, **values):
    for name, value in values.items():
        system.GetInputPort(name).FixValue(context, np.atleast_1d(np.asarray(value, dtype=float)))


def _ideal_context(system, q=Q, v=V, s_r_ddot=None, F=3.0, xi=None):
    """Inputs with the measured features exactly on the reference and consistent derivatives."""
    context = system.CreateDefaultContext()
    s, Z = true_features(q)
    fd = MODEL.evaluate(q, v, s, Z)
    s_r_ddot = np.random.default_rng(6).normal(scale=50.0, size=8) if s_r_ddot is None else s_r_ddot
    _fix(system, context, state=np.concatenate((q, v)), s=s, Z=Z, s_r=s, s_r_dot=fd.s_dot, s_r_ddot=s_r_ddot, F_meas=F)
    if system.uses_auxiliary_dynamics:
        xi1, xi2, xi1_dot = (np.zeros(8),) * 3 if xi is None else xi
        _fix(system, context, xi1=xi1, xi2=xi2, xi1_dot=xi1_dot)
    return context, fd, s_r_ddot


def _update(system, context):
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def test_initialization_is_gravity_and_coriolis_compensation():
    system = _controller(k0=np.full(8, 0.25))
    context, fd, _ = _ideal_context(system)
    system.ExecuteInitializationEvents(context)
    tau = system.GetOutputPort("tau").Eval(context)
    np.testing.assert_allclose(tau, fd.Cv - fd.tau_g, rtol=1e-12, atol=1e-12)
    # The arm then has zero acceleration (free space).
    np.testing.assert_allclose(forward_dynamics(Q, V, tau), 0.0, atol=1e-9)
    np.testing.assert_array_equal(system.GetOutputPort("k").Eval(context), 0.25)


def test_ideal_inputs_give_zero_sliding_variable_and_computed_torque_of_reference_acceleration():
    system = _controller()
    context, fd, s_r_ddot = _ideal_context(system, F=3.0)
    out = system.control(context)
    np.testing.assert_allclose(out.r, 0.0, atol=1e-9)
    np.testing.assert_allclose(out.e_c, 0.0, atol=0)
    np.testing.assert_allclose(out.tau, computed_torque(fd, s_r_ddot, 3.0, N_W), rtol=1e-10, atol=1e-10)
    _update(system, context)
    np.testing.assert_allclose(system.GetOutputPort("tau").Eval(context), out.tau, rtol=0, atol=0)
    np.testing.assert_allclose(system.GetOutputPort("r").Eval(context), out.r, rtol=0, atol=0)
    qdd = forward_dynamics(Q, V, out.tau, 3.0)
    J = fd.J_s
    np.testing.assert_allclose(
        np.linalg.pinv(J) @ (J @ qdd + fd.Jdot_s_v),
        np.linalg.pinv(J) @ s_r_ddot,
        rtol=1e-8,
        atol=1e-8 * np.max(np.abs(s_r_ddot)),
    )


def test_feature_error_drives_the_sliding_variable():
    """e_sf = s - s_r, r = e_sf_dot + lambda e_sf (xi = 0), and the gain update of eq. (34)."""
    system = _controller(k0=np.full(8, 0.5))
    context, fd, _ = _ideal_context(system)
    rng = np.random.default_rng(7)
    de, dv = rng.normal(size=8), rng.normal(size=8)
    s, Z = true_features(Q)
    _fix(system, context, s_r=s - de, s_r_dot=fd.s_dot - dv)
    _update(system, context)
    lam, mu = np.asarray(CONFIG.ltasmc.lambda_), np.asarray(CONFIG.ltasmc.mu)
    r = dv + lam * de
    np.testing.assert_allclose(system.GetOutputPort("e_c").Eval(context), de, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(system.GetOutputPort("r").Eval(context), r, rtol=1e-8, atol=1e-8)
    expected_k = np.exp(-mu * T) * 0.5 + (1 - np.exp(-mu * T)) * np.abs(r) / mu
    np.testing.assert_allclose(system.GetOutputPort("k").Eval(context), expected_k, rtol=1e-8)


def test_feature_acceleration_map_is_Js_Minv():
    """feature_accel_map maps a torque change to the feature-acceleration change of the forward dynamics."""
    system = _controller()
    context, fd, _ = _ideal_context(system)
    _update(system, context)
    G = system.GetOutputPort("feature_accel_map").Eval(context).reshape(8, 6)
    dtau = np.random.default_rng(8).normal(size=6)
    base = np.zeros(6)
    dqdd = forward_dynamics(Q, V, base + dtau) - forward_dynamics(Q, V, base)
    np.testing.assert_allclose(G @ dtau, fd.J_s @ dqdd, rtol=1e-8, atol=1e-8 * np.max(np.abs(G @ dtau)))


def test_without_auxiliary_dynamics_there_are_no_xi_inputs_and_xi_is_zero():
    rng = np.random.default_rng(9)
    xi = tuple(rng.normal(scale=5.0, size=8) for _ in range(3))
    without = _controller(use_adm=False)
    assert not without.uses_auxiliary_dynamics
    assert not any(without.HasInputPort(name) for name in ("xi1", "xi2", "xi1_dot"))
    ctx0, _, s_r_ddot = _ideal_context(without)
    # The same law with the ADM and ξ = 0 gives the same torque, bit for bit.
    zero_xi = _controller(use_adm=True)
    ctx_zero, _, _ = _ideal_context(zero_xi, s_r_ddot=s_r_ddot)
    np.testing.assert_array_equal(without.control(ctx0).tau, zero_xi.control(ctx_zero).tau)
    # With the ADM the same xi changes the torque: e_c = -xi1, and v gains -H1 xi1_dot - H2 xi2.
    with_adm = _controller(use_adm=True)
    ctx2, fd, _ = _ideal_context(with_adm, s_r_ddot=s_r_ddot, xi=xi)
    out = with_adm.control(ctx2)
    np.testing.assert_allclose(out.e_c, -xi[0], rtol=1e-9, atol=1e-9)
    lt, adm = CONFIG.ltasmc, CONFIG.auxiliary_dynamics
    lam, phi, h1, h2 = (np.asarray(x) for x in (lt.lambda_, lt.phi, adm.h1, adm.h2))
    r = -xi[2] - lam * xi[0]
    v_cmd = s_r_ddot - h1 * xi[2] - h2 * xi[1] + lam * xi[2] - phi * r  # k0 = 0
    np.testing.assert_allclose(out.tau, computed_torque(fd, v_cmd, 3.0, N_W), rtol=1e-8, atol=1e-8)
    assert np.max(np.abs(out.tau - without.control(ctx0).tau)) > 1e-3


@pytest.mark.parametrize("port, index", [("s", 0), ("Z", 1), ("state", 2), ("s_r_ddot", 3), ("F_meas", 0)])
def test_non_finite_input_raises(port, index):
    system = _controller()
    context, _, _ = _ideal_context(system)
    bad = system.GetInputPort(port).Eval(context).copy()
    bad[index] = np.nan if port != "s_r_ddot" else np.inf
    system.GetInputPort(port).FixValue(context, bad)
    with pytest.raises(RuntimeError):
        _update(system, context)


@pytest.mark.parametrize(
    "kwargs",
    [{"phi": np.ones(7)}, {"mu": np.ones(9)}, {"adaptive_law": "magic"}, {"period_s": 0.0}],
)
def test_bad_parameters_raise(kwargs):
    args = {
        "lambda_": np.ones(8),
        "phi": np.ones(8),
        "mu": np.ones(8),
        "k0": np.zeros(8),
        "h1": np.ones(8),
        "h2": np.ones(8),
    }
    args.update(kwargs)
    with pytest.raises(ValueError):
        LTASMC(model=MODEL, **args)


# -- short closed loop --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def closed_loop():
    built = build_diagram(CONFIG)
    simulator = make_simulator(built, CONFIG)
    simulator.AdvanceTo(0.6)
    return collect_timeseries(built, simulator.get_context())


def test_closed_loop_sliding_variable_decreases(closed_loop):
    t, r = closed_loop["t"], closed_loop["r"]
    norm = np.linalg.norm(r, axis=1)
    first = norm[(t > 0.0) & (t <= 0.1)].mean()
    last = norm[t >= t[-1] - 0.1].mean()
    assert last < 0.05 * first
    # Window means decrease monotonically over the run.
    means = [norm[(t > a) & (t <= a + 0.1)].mean() for a in np.arange(0.0, 0.55, 0.1)]
    assert all(b < a for a, b in zip(means, means[1:], strict=False))


def test_closed_loop_gain_nonnegative_and_near_r_over_mu(closed_loop):
    t, r, k = closed_loop["t"], closed_loop["r"], closed_loop["k"]
    mu = np.asarray(CONFIG.ltasmc.mu)
    assert np.all(np.isfinite(k)) and np.all(k >= 0.0)
    # The leakage law settles within a few 1/mu = 5 ms at k ~ |r| / mu; r itself changes ~10x slower, so the
    # lag costs of the order of 5 per cent.
    sel = t >= 0.05
    ratio = np.sum(k[sel] * mu, axis=0) / np.sum(np.abs(r[sel]), axis=0)
    np.testing.assert_allclose(ratio, 1.0, atol=0.15)
