"""ASMC (eq. 55; docs/modelling.md, 'ASMC'): the integral and static adaptive laws through the ports, torque as
LTASMC's."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.systems import ASMC, LTASMC
from drake_vsadmit.systems.ltasmc import computed_torque, feature_acceleration_command
from tests.helpers import true_features as _true_features

CONFIG = Config()
P_WA = np.asarray(CONFIG.camera.features_W_m)
Q0 = np.asarray(CONFIG.robot.q0_rad)
V0 = np.array([0.05, -0.1, 0.2, 0.0, 0.1, -0.05])
N_W = np.array([0.0, 0.0, 1.0])
T = CONFIG.control.period_s
MODEL = ArmModel.from_config(CONFIG)
LAM = np.asarray(CONFIG.ltasmc.lambda_)
PHI = np.asarray(CONFIG.ltasmc.phi)
H1 = np.asarray(CONFIG.auxiliary_dynamics.h1)
H2 = np.asarray(CONFIG.auxiliary_dynamics.h2)
A = np.array([0.5, 1.0, 2.0, 1.5, 0.25, 1.0, 3.0, 0.75])
K0 = np.array([0.0, 0.1, 0.0, 2.0, 0.5, 0.0, 1.0, 0.3])


def true_features(q, model=MODEL):
    return _true_features(model, q, P_WA)


S0, Z0 = true_features(Q0)
FD0 = MODEL.evaluate(Q0, V0, S0, Z0)


def _asmc(law="integral", a=A, k0=K0, use_adm=True):
    return ASMC(
        model=ArmModel.from_config(CONFIG),
        lambda_=LAM,
        phi=PHI,
        a=a,
        k0=k0,
        h1=H1 if use_adm else None,
        h2=H2 if use_adm else None,
        n_W=N_W,
        period_s=T,
        law=law,
    )


def _ltasmc(k0):
    return LTASMC(
        model=ArmModel.from_config(CONFIG),
        lambda_=LAM,
        phi=PHI,
        mu=CONFIG.ltasmc.mu,
        k0=k0,
        h1=H1,
        h2=H2,
        n_W=N_W,
        period_s=T,
    )


def _fix(system, context, **values):
    for name, value in values.items():
        if name.startswith("xi") and not system.uses_auxiliary_dynamics:
            continue  # a controller without the ADM has no ξ ports (ξ ≡ 0)
        system.GetInputPort(name).FixValue(context, np.atleast_1d(np.asarray(value, dtype=float)))


def _inputs(de, dv, s_r_ddot=None, xi=None, F=2.0):
    """Consistent inputs at (q0, V0): measured features from the camera projection, reference offset by
    e_sf = de and e_sf_dot = dv, so that r = dv + lambda de when xi = 0."""
    s_r_ddot = np.zeros(8) if s_r_ddot is None else s_r_ddot
    xi1, xi2, xi1_dot = (np.zeros(8),) * 3 if xi is None else xi
    return dict(
        state=np.concatenate((Q0, V0)),
        s=S0,
        Z=Z0,
        s_r=S0 - de,
        s_r_dot=FD0.s_dot - dv,
        s_r_ddot=s_r_ddot,
        xi1=xi1,
        xi2=xi2,
        xi1_dot=xi1_dot,
        F_meas=F,
    )


def _context(system, **inputs):
    context = system.CreateDefaultContext()
    _fix(system, context, **inputs)
    system.ExecuteInitializationEvents(context)
    return context


def _tick(system, context):
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    context.SetTime(context.get_time() + T)


def _out(system, context, name):
    return system.GetOutputPort(name).Eval(context).copy()


RNG = np.random.default_rng(11)
DE = RNG.normal(scale=2.0, size=8)
DV = RNG.normal(scale=5.0, size=8)
R_EXPECTED = DV + LAM * DE


def test_initialization_sets_k0_and_gravity_compensation():
    system = _asmc()
    context = _context(system, **_inputs(DE, DV))
    np.testing.assert_array_equal(_out(system, context, "k"), K0)
    np.testing.assert_allclose(_out(system, context, "tau"), FD0.Cv - FD0.tau_g, rtol=1e-12, atol=1e-12)


def test_integral_law_gain_is_linear_in_ticks_for_constant_r():
    system = _asmc()
    context = _context(system, **_inputs(DE, DV))
    ks = [_out(system, context, "k")]
    for _ in range(25):
        _tick(system, context)
        np.testing.assert_allclose(_out(system, context, "r"), R_EXPECTED, rtol=1e-8, atol=1e-8)
        ks.append(_out(system, context, "k"))
    ks = np.array(ks)
    n = np.arange(len(ks))[:, None]
    np.testing.assert_allclose(ks, K0 + n * A * np.abs(R_EXPECTED) * T, rtol=1e-10, atol=1e-12)
    assert np.all(np.diff(ks, axis=0) > 0.0)


def test_integral_law_slope_scales_with_abs_r():
    """Twice the sliding variable (either sign) gives twice the growth rate; r = 0 gives none."""
    slopes = []
    for scale in (1.0, -2.0, 0.0):
        system = _asmc()
        context = _context(system, **_inputs(scale * DE, scale * DV))
        for _ in range(5):
            _tick(system, context)
        slopes.append((_out(system, context, "k") - K0) / (5 * T))
    np.testing.assert_allclose(slopes[0], A * np.abs(R_EXPECTED), rtol=1e-8)
    np.testing.assert_allclose(slopes[1], 2.0 * slopes[0], rtol=1e-8)
    np.testing.assert_allclose(slopes[2], 0.0, atol=1e-9)


def test_integral_law_gain_linear_in_simulated_time():
    """k(t2) - k(t1) = a |r| (t2 - t1) in a Simulator run of the system with fixed inputs (units of seconds)."""
    system = _asmc()
    context = system.CreateDefaultContext()
    _fix(system, context, **_inputs(DE, DV))
    simulator = Simulator(system, context)
    simulator.Initialize()
    ctx = simulator.get_context()
    simulator.AdvanceTo(0.0105)
    k1 = _out(system, ctx, "k")
    simulator.AdvanceTo(0.0405)
    k2 = _out(system, ctx, "k")
    np.testing.assert_allclose(k2 - k1, A * np.abs(R_EXPECTED) * 0.030, rtol=1e-8)


def test_integral_law_never_decreases_and_increments_by_a_abs_r_T_for_varying_r():
    system = _asmc()
    context = _context(system, **_inputs(DE, DV))
    rng = np.random.default_rng(12)
    k_prev = _out(system, context, "k")
    for _ in range(30):
        _fix(system, context, **_inputs(rng.normal(scale=3.0, size=8), rng.normal(scale=10.0, size=8)))
        _tick(system, context)
        k, r = _out(system, context, "k"), _out(system, context, "r")
        assert np.all(k >= k_prev)
        np.testing.assert_allclose(k - k_prev, A * np.abs(r) * T, rtol=1e-9, atol=1e-15)
        k_prev = k


def test_static_law_gain_is_a_abs_r_at_every_tick():
    system = _asmc(law="static")
    context = _context(system, **_inputs(DE, DV))
    rng = np.random.default_rng(13)
    for _ in range(15):
        de, dv = rng.normal(scale=3.0, size=8), rng.normal(scale=10.0, size=8)
        _fix(system, context, **_inputs(de, dv))
        _tick(system, context)
        r = _out(system, context, "r")
        np.testing.assert_allclose(r, dv + LAM * de, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(_out(system, context, "k"), A * np.abs(r), rtol=1e-12, atol=0)


@pytest.mark.parametrize("law", ["integral", "static"])
def test_zero_a(law):
    """a = 0: the integral law keeps k0 however large r is; the static law gives k = 0."""
    system = _asmc(law=law, a=np.zeros(8))
    context = _context(system, **_inputs(10.0 * DE, 10.0 * DV))
    for _ in range(10):
        _tick(system, context)
        np.testing.assert_array_equal(_out(system, context, "k"), K0 if law == "integral" else np.zeros(8))


@pytest.mark.parametrize(
    "kwargs",
    [{"law": "leakage"}, {"law": "quadratic"}, {"law": ""}, {"a": -A}, {"a": np.r_[A[:7], -1e-9]}],
)
def test_invalid_law_or_negative_a_raise(kwargs):
    args = {"law": "integral", "a": A}
    args.update(kwargs)
    with pytest.raises(ValueError):
        _asmc(**args)


@pytest.mark.parametrize("law", ["integral", "static"])
def test_torque_is_ltasmc_torque_for_the_same_gain(law):
    """Only the adaptive law differs: ASMC's torque is LTASMC's with LTASMC's stored gain set to ASMC's k."""
    rng = np.random.default_rng(14)
    xi = tuple(rng.normal(scale=2.0, size=8) for _ in range(3))
    inputs = _inputs(DE, DV, s_r_ddot=rng.normal(scale=40.0, size=8), xi=xi, F=4.0)
    system = _asmc(law=law)
    context = _context(system, **inputs)
    for _ in range(7):
        _tick(system, context)
    k_stored = _out(system, context, "k")
    out = system.control(context)
    # The gain that enters this tick's torque: the stored one (integral) or a |r| of this tick (static).
    k_used = k_stored if law == "integral" else A * np.abs(out.r)
    if law == "integral":
        np.testing.assert_allclose(k_used, K0 + 7 * A * np.abs(out.r) * T, rtol=1e-9)
    reference = _ltasmc(k_used)
    ref_context = _context(reference, **inputs)
    ref_out = reference.control(ref_context)
    np.testing.assert_allclose(out.tau, ref_out.tau, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out.r, ref_out.r, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out.feature_accel_map, ref_out.feature_accel_map, rtol=1e-12, atol=1e-12)
    # And the stored torque after a tick is that torque.
    _tick(system, context)
    np.testing.assert_allclose(_out(system, context, "tau"), out.tau, rtol=0, atol=0)
    # The gain enters as -K sgn(r) in the feature-acceleration command (eq. 32-33).
    fd = MODEL.evaluate(Q0, V0, S0, Z0)
    v_cmd = feature_acceleration_command(
        inputs["s_r_ddot"], xi[2], xi[1], fd.s_dot - inputs["s_r_dot"] - xi[2], out.r, k_used, LAM, PHI, H1, H2
    )
    np.testing.assert_allclose(out.tau, computed_torque(fd, v_cmd, 4.0, N_W), rtol=1e-8, atol=1e-8)
    # A different gain would give a different torque, so the comparison above is not vacuous.
    other_system = _ltasmc(k_used + 1.0)
    other = other_system.control(_context(other_system, **inputs))
    assert np.max(np.abs(other.tau - out.tau)) > 1e-3


def test_without_auxiliary_dynamics_there_are_no_xi_inputs():
    system = _asmc(use_adm=False)
    assert not any(system.HasInputPort(name) for name in ("xi1", "xi2", "xi1_dot"))
    tau0 = system.control(_context(system, **_inputs(DE, DV))).tau
    with_adm = _asmc(use_adm=True)
    np.testing.assert_array_equal(tau0, with_adm.control(_context(with_adm, **_inputs(DE, DV))).tau)
