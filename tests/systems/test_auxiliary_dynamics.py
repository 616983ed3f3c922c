"""AuxiliaryDynamics (eqs. 23-28): exact ZOH transition, decay rates, static solution, timing, validation."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from drake_vsadmit.systems.auxiliary_dynamics import AuxiliaryDynamics, adm_transition

T = 1e-3


def _expm_blocks(h1: float, h2: float, period: float) -> np.ndarray:
    """exp(A T) of the per-feature system x = [xi1, xi2, dr] with dr held (augmented for the input)."""
    A = np.array([[-h1, 1.0, 0.0], [0.0, -h2, 1.0], [0.0, 0.0, 0.0]])
    return expm(A * period)


def _make(h1, h2, n, period=T, dtau=None, G=None):
    h1 = np.asarray(h1, dtype=float)
    m = len(h1)
    system = AuxiliaryDynamics(h1=h1, h2=h2, num_joints=n, period_s=period)
    context = system.CreateDefaultContext()
    system.GetInputPort("delta_tau").FixValue(context, np.zeros(n) if dtau is None else dtau)
    system.GetInputPort("feature_accel_map").FixValue(context, np.eye(m, n).ravel() if G is None else G.ravel())
    return system, context


def _step(system, context, k=1):
    for _ in range(k):
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).value().copy())


def _state(context):
    return context.get_discrete_state_vector().value().copy()


@pytest.mark.parametrize(
    "h1, h2, period",
    [(13.0, 50.0, 1e-3), (50.0, 13.0, 1e-3), (0.7, 300.0, 0.02), (5.0, 5.0, 1e-3), (40.0, 40.0, 0.05)],
)
def test_transition_equals_matrix_exponential(h1, h2, period):
    a1, c12, g1, a2, g2 = adm_transition(np.array([h1]), np.array([h2]), period)
    E = _expm_blocks(h1, h2, period)
    # g1 ~ T^2/2 is a difference of O(1) terms: allow the rounding it costs, ~eps / (hT)^2.
    np.testing.assert_allclose([a1[0], c12[0], g1[0]], E[0], rtol=1e-9)
    np.testing.assert_allclose([a2[0], g2[0]], E[1, 1:], rtol=1e-12)


@pytest.mark.parametrize("dh", [1e-12, 1e-9, 1e-7, 1e-5, 1e-3])
def test_transition_is_continuous_at_equal_rates(dh):
    """Close to (not exactly at) h1 == h2 the entries still match expm: no cancellation blow-up.

    The divided differences (phi1 - phi2)/(h2 - h1) lose digits as h2 -> h1 (about 3e-5 relative at the
    branch switch |h2 - h1| = 1e-8); 1e-4 still rejects a wrong limit or a blow-up.
    """
    h1 = 13.0
    for h2 in (h1 + dh, h1 - dh):
        a1, c12, g1, a2, g2 = adm_transition(np.array([h1]), np.array([h2]), T)
        E = _expm_blocks(h1, h2, T)
        np.testing.assert_allclose(
            [a1[0], c12[0], g1[0], a2[0], g2[0]], [E[0, 0], E[0, 1], E[0, 2], E[1, 1], E[1, 2]], rtol=1e-4
        )


def test_transition_vectorised_per_feature():
    rng = np.random.default_rng(1)
    h1 = rng.uniform(1.0, 100.0, 8)
    h2 = rng.uniform(1.0, 100.0, 8)
    h2[3] = h1[3]
    out = adm_transition(h1, h2, T)
    for i in range(8):
        E = _expm_blocks(h1[i], h2[i], T)
        np.testing.assert_allclose([x[i] for x in out], [E[0, 0], E[0, 1], E[0, 2], E[1, 1], E[1, 2]], rtol=1e-10)


def test_zero_input_keeps_zero_state_exactly():
    n = 6
    rng = np.random.default_rng(2)
    system, context = _make(np.full(8, 13.0), np.full(8, 50.0), n, G=rng.normal(size=(8, n)) * 100.0)
    for _ in range(200):
        _step(system, context)
        assert np.all(_state(context) == 0.0)
    for name in ("xi1", "xi2", "xi1_dot", "xi"):
        assert np.all(system.GetOutputPort(name).Eval(context) == 0.0)


def test_initial_condition_decays_with_rates_h1_and_h2():
    h1 = np.array([13.0, 4.0, 25.0])
    h2 = np.array([50.0, 60.0, 25.0])
    system, context = _make(h1, h2, 3)
    # feature 0: xi2 alone; feature 1: xi1 alone; feature 2: both, equal rates.
    x0 = np.array([0.0, 2.0, -1.5, 3.0, 0.0, 0.8])
    context.SetDiscreteState(x0)
    k = 150
    _step(system, context, k)
    t = k * T
    x = _state(context)
    # xi2 alone: xi2 = xi2(0) e^{-h2 t}, and it feeds xi1: xi1 = xi2(0) (e^{-h1 t} - e^{-h2 t}) / (h2 - h1).
    np.testing.assert_allclose(x[3], 3.0 * np.exp(-h2[0] * t), rtol=1e-10)
    np.testing.assert_allclose(x[0], 3.0 * (np.exp(-h1[0] * t) - np.exp(-h2[0] * t)) / (h2[0] - h1[0]), rtol=1e-10)
    # xi1 alone: pure decay with rate h1, xi2 stays 0.
    np.testing.assert_allclose(x[1], 2.0 * np.exp(-h1[1] * t), rtol=1e-10)
    assert x[4] == 0.0
    # Equal rates: xi1 = (xi1(0) + xi2(0) t) e^{-h t}.
    np.testing.assert_allclose(x[2], (-1.5 + 0.8 * t) * np.exp(-h1[2] * t), rtol=1e-10)
    np.testing.assert_allclose(x[5], 0.8 * np.exp(-h2[2] * t), rtol=1e-10)


def test_step_response_matches_ode_solution():
    """Constant Δr from zero: the sampled states equal an accurate ODE solution of eq. (24)."""
    h1, h2 = np.array([13.0]), np.array([50.0])
    dr = 7.0
    system, context = _make(h1, h2, 1, dtau=np.array([dr]), G=np.array([[1.0]]))
    k = 80
    _step(system, context, k)

    def f(_, x):
        return [-h1[0] * x[0] + x[1], -h2[0] * x[1] + dr]

    sol = solve_ivp(f, (0.0, k * T), [0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(_state(context), sol.y[:, -1], rtol=1e-8)


def test_constant_input_converges_to_static_solution():
    n = 8
    rng = np.random.default_rng(3)
    h1 = rng.uniform(10.0, 20.0, 8)
    h2 = rng.uniform(30.0, 60.0, 8)
    dtau = rng.normal(size=n)
    system, context = _make(h1, h2, n, dtau=dtau)  # identity map: Δr = Δτ
    _step(system, context, 3000)  # 3 s >> 1/min(h1)
    x = _state(context)
    xi2 = dtau / h2
    np.testing.assert_allclose(x[8:], xi2, rtol=1e-9)
    np.testing.assert_allclose(x[:8], xi2 / h1, rtol=1e-9)
    np.testing.assert_allclose(system.GetOutputPort("xi1_dot").Eval(context), 0.0, atol=1e-10 * np.abs(xi2).max())


def test_delta_r_uses_the_feature_acceleration_map():
    m, n = 8, 6
    rng = np.random.default_rng(4)
    G = rng.normal(size=(m, n))
    dtau = rng.normal(size=n)
    h1, h2 = np.full(m, 13.0), np.full(m, 50.0)
    system, context = _make(h1, h2, n, dtau=dtau, G=G)
    np.testing.assert_allclose(system.delta_r(context), G @ dtau, rtol=1e-12)
    a1, c12, g1, a2, g2 = adm_transition(h1, h2, T)
    np.testing.assert_allclose(system.GetOutputPort("xi2").Eval(context), g2 * (G @ dtau), rtol=1e-12)
    np.testing.assert_allclose(system.GetOutputPort("xi1").Eval(context), g1 * (G @ dtau), rtol=1e-12)


def test_xi1_dot_port_is_eq_27():
    m, n = 8, 6
    rng = np.random.default_rng(5)
    h1 = rng.uniform(5.0, 20.0, m)
    h2 = rng.uniform(30.0, 60.0, m)
    system, context = _make(h1, h2, n, dtau=rng.normal(size=n), G=rng.normal(size=(m, n)))
    context.SetDiscreteState(rng.normal(size=2 * m))
    xi1 = system.GetOutputPort("xi1").Eval(context)
    xi2 = system.GetOutputPort("xi2").Eval(context)
    np.testing.assert_allclose(system.GetOutputPort("xi1_dot").Eval(context), -h1 * xi1 + xi2, rtol=1e-12, atol=1e-12)


def test_outputs_are_the_state_advanced_one_period_under_current_inputs():
    m, n = 8, 6
    rng = np.random.default_rng(6)
    h1 = rng.uniform(5.0, 20.0, m)
    h2 = rng.uniform(30.0, 60.0, m)
    G = rng.normal(size=(m, n))
    system, context = _make(h1, h2, n, dtau=rng.normal(size=n), G=G)
    x0 = rng.normal(size=2 * m)
    context.SetDiscreteState(x0)
    dtau = rng.normal(size=n)
    system.GetInputPort("delta_tau").FixValue(context, dtau)
    dr = G @ dtau
    # Independent prediction: exp of the continuous system over one period, input held.
    expected = np.empty(2 * m)
    for i in range(m):
        E = _expm_blocks(h1[i], h2[i], T)
        y = E @ np.array([x0[i], x0[m + i], dr[i]])
        expected[i], expected[m + i] = y[0], y[1]
    xi1 = system.GetOutputPort("xi1").Eval(context)
    xi2 = system.GetOutputPort("xi2").Eval(context)
    np.testing.assert_allclose(np.concatenate((xi1, xi2)), expected, rtol=1e-10, atol=1e-14)
    # The "xi" port is the stored (not advanced) state.
    np.testing.assert_array_equal(system.GetOutputPort("xi").Eval(context), x0)
    # The periodic update stores exactly what the outputs showed before it.
    _step(system, context)
    np.testing.assert_array_equal(_state(context), np.concatenate((xi1, xi2)))
    np.testing.assert_array_equal(system.GetOutputPort("xi").Eval(context), np.concatenate((xi1, xi2)))


def test_outputs_follow_input_changes_without_an_update():
    """Direct feedthrough from delta_tau: changing the input changes the outputs at once (cache invalidated)."""
    system, context = _make(np.full(2, 13.0), np.full(2, 50.0), 2)
    before = system.GetOutputPort("xi2").Eval(context).copy()
    system.GetInputPort("delta_tau").FixValue(context, np.array([1.0, -2.0]))
    after = system.GetOutputPort("xi2").Eval(context)
    np.testing.assert_array_equal(before, 0.0)
    _, _, _, _, g2 = adm_transition(np.full(2, 13.0), np.full(2, 50.0), T)
    np.testing.assert_allclose(after, g2 * np.array([1.0, -2.0]), rtol=1e-12)


@pytest.mark.parametrize(
    "h1, h2, n, period",
    [
        ([13.0, 0.0], [50.0, 50.0], 2, T),
        ([13.0, -1.0], [50.0, 50.0], 2, T),
        ([13.0, 13.0], [50.0, -50.0], 2, T),
        ([13.0, 13.0], [0.0, 50.0], 2, T),
        ([13.0, 13.0], [50.0], 2, T),
        ([13.0], [50.0, 50.0], 2, T),
        ([], [], 2, T),
        ([13.0], [50.0], 0, T),
        ([13.0], [50.0], 1, 0.0),
        ([13.0], [50.0], 1, -1e-3),
    ],
)
def test_bad_parameters_raise(h1, h2, n, period):
    with pytest.raises(ValueError):
        AuxiliaryDynamics(h1=np.array(h1), h2=np.array(h2), num_joints=n, period_s=period)


def test_adm_terms_cancel_when_its_rates_are_the_feature_loops_poles():
    """v's ξ terms are (λ + φ - h₁ - h₂) ξ̇′₁ + (λφ - h₁h₂) ξ′₁ (with ξ′₂ = ξ̇′₁ + h₁ ξ′₁, eq. 24, and k = 0): with
    h₁ + h₂ = λ + φ and h₁h₂ = λφ (h₁ = 5, h₂ = 10 for the paper's λ = 5, φ = 10) the ADM changes nothing; with
    the paper's h₁ = 13, h₂ = 50 it adds a PD on the saturation error of gains 48 /s and 600 /s²."""
    from drake_vsadmit.model.laws import feature_acceleration_command, sliding_variable  # noqa: PLC0415

    rng = np.random.default_rng(4)
    m = 8
    e, e_dot, s_r_ddot = rng.normal(size=m), rng.normal(size=m), rng.normal(size=m)
    xi1, xi1_dot = rng.normal(size=m), rng.normal(size=m)
    lam, phi, k = np.full(m, 5.0), np.full(m, 10.0), np.zeros(m)

    def v(h1, h2, with_xi):
        x1, x1d = (xi1, xi1_dot) if with_xi else (np.zeros(m), np.zeros(m))
        x2 = x1d + h1 * x1
        _, e_c_dot, r = sliding_variable(e, e_dot, x1, x1d, lam)
        return feature_acceleration_command(s_r_ddot, x1d, x2, e_c_dot, r, k, lam, phi, h1, h2)

    h1, h2 = np.full(m, 5.0), np.full(m, 10.0)
    np.testing.assert_allclose(v(h1, h2, True), v(h1, h2, False), rtol=1e-12, atol=1e-12)
    h1, h2 = np.full(m, 13.0), np.full(m, 50.0)
    np.testing.assert_allclose(v(h1, h2, True) - v(h1, h2, False), -48.0 * xi1_dot - 600.0 * xi1, rtol=1e-12)
