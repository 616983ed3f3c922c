"""TorqueSaturation (eq. 2 and the torque disturbance): bounds, delta_tau, identity cases, seeded noise."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from drake_vsadmit.systems.torque_saturation import TorqueSaturation, saturate

T = 1e-3
finite = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)


def _outputs(system, tau, t=None):
    context = system.CreateDefaultContext()
    if t is not None:
        context.SetTime(t)
    system.GetInputPort("tau").FixValue(context, tau)
    return (
        system.GetOutputPort("tau_applied").Eval(context).copy(),
        system.GetOutputPort("delta_tau").Eval(context).copy(),
    )


@st.composite
def bounds_and_tau(draw):
    n = draw(st.integers(min_value=1, max_value=8))
    lo = draw(arrays(float, n, elements=finite))
    width = draw(arrays(float, n, elements=st.floats(min_value=1e-3, max_value=1e3)))
    tau = draw(arrays(float, n, elements=st.floats(min_value=-3e3, max_value=3e3)))
    return lo, lo + width, tau


@settings(max_examples=60, deadline=None)
@given(bounds_and_tau())
def test_outputs_bounded_and_delta_exact(case):
    lo, hi, tau = case
    system = TorqueSaturation(tau_min=lo, tau_max=hi)
    applied, delta = _outputs(system, tau)
    assert np.all(applied >= lo) and np.all(applied <= hi)
    # sat(tau) is the closest point of the box: tau itself inside, the violated bound outside.
    expected = np.where(tau < lo, lo, np.where(tau > hi, hi, tau))
    np.testing.assert_array_equal(applied, expected)
    np.testing.assert_array_equal(delta, applied - tau)
    np.testing.assert_array_equal(saturate(tau, lo, hi), expected)


@settings(max_examples=40, deadline=None)
@given(bounds_and_tau())
def test_identity_inside_bounds(case):
    lo, hi, _ = case
    tau = lo + 0.37 * (hi - lo)
    applied, delta = _outputs(TorqueSaturation(tau_min=lo, tau_max=hi), tau)
    np.testing.assert_array_equal(applied, tau)
    np.testing.assert_array_equal(delta, 0.0)


@settings(max_examples=30, deadline=None)
@given(arrays(float, 6, elements=st.floats(min_value=-1e12, max_value=1e12)))
def test_infinite_bounds_are_the_identity(tau):
    applied, delta = _outputs(TorqueSaturation(tau_min=np.full(6, -np.inf), tau_max=np.full(6, np.inf)), tau)
    np.testing.assert_array_equal(applied, tau)
    np.testing.assert_array_equal(delta, 0.0)


def _disturbance_draws(seed, ticks, fraction=0.01, tau=None):
    """n_k = (tau_applied - sat(tau)) / (fraction |sat(tau)|) at ticks 0..ticks-1, from the periodic update."""
    lo, hi = np.full(6, -8.0), np.full(6, 8.0)
    tau = np.array([3.0, -5.0, 12.0, -0.5, 8.0, -20.0]) if tau is None else tau
    system = TorqueSaturation(tau_min=lo, tau_max=hi, disturbance_fraction=fraction, period_s=T, seed=seed)
    context = system.CreateDefaultContext()
    system.GetInputPort("tau").FixValue(context, tau)
    sat = saturate(tau, lo, hi)
    out = np.empty((ticks, 6))
    for k in range(ticks):
        context.SetTime(k * T)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).value().copy())
        applied = system.GetOutputPort("tau_applied").Eval(context)
        delta = system.GetOutputPort("delta_tau").Eval(context)
        # The disturbance is unknown to the ADM: delta_tau stays sat(tau) - tau exactly.
        np.testing.assert_array_equal(delta, sat - tau)
        out[k] = (applied - sat) / (fraction * np.abs(sat))
    return out


def test_disturbance_is_fraction_of_saturated_torque_times_standard_normal():
    n = _disturbance_draws(seed=7, ticks=5000)
    N = n.shape[0]
    # Per joint: mean within 5 standard errors of 0, std within 5 standard errors of 1.
    assert np.all(np.abs(n.mean(axis=0)) < 5.0 / np.sqrt(N))
    assert np.all(np.abs(n.std(axis=0) - 1.0) < 5.0 * np.sqrt(0.5 / N))
    # Gaussian: about 68.3 % within one sigma, kurtosis about 3.
    inside = np.mean(np.abs(n) < 1.0)
    assert abs(inside - 0.6827) < 0.02
    kurt = np.mean(n**4, axis=0) / np.mean(n**2, axis=0) ** 2
    assert np.all(np.abs(kurt - 3.0) < 0.5)
    # Independent across ticks and joints: small correlations.
    lag1 = np.mean(n[1:] * n[:-1], axis=0)
    assert np.all(np.abs(lag1) < 5.0 / np.sqrt(N))
    C = np.corrcoef(n.T)
    assert np.all(np.abs(C - np.eye(6)) < 5.0 / np.sqrt(N))


def test_disturbance_scales_with_fraction_and_is_held_between_ticks():
    lo, hi = np.full(6, -8.0), np.full(6, 8.0)
    tau = np.linspace(-6.0, 6.0, 6) + 0.1
    draws = {}
    for fraction in (0.01, 0.05):
        system = TorqueSaturation(tau_min=lo, tau_max=hi, disturbance_fraction=fraction, period_s=T, seed=3)
        context = system.CreateDefaultContext()
        system.GetInputPort("tau").FixValue(context, tau)
        context.SetTime(5 * T)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).value().copy())
        held = system.GetOutputPort("tau_applied").Eval(context).copy()
        context.SetTime(5.6 * T)  # no update: the draw is held
        np.testing.assert_array_equal(system.GetOutputPort("tau_applied").Eval(context), held)
        draws[fraction] = (held - tau) / (fraction * np.abs(tau))
    np.testing.assert_allclose(draws[0.01], draws[0.05], rtol=1e-9)


def test_disturbance_deterministic_per_seed_and_seeds_differ():
    a = _disturbance_draws(seed=11, ticks=300)
    b = _disturbance_draws(seed=11, ticks=300)
    c = _disturbance_draws(seed=12, ticks=300)
    np.testing.assert_array_equal(a, b)
    assert np.mean(np.abs(a - c) > 1e-12) > 0.99


def test_zero_fraction_has_no_disturbance_and_no_state():
    system = TorqueSaturation(tau_min=np.full(3, -1.0), tau_max=np.full(3, 1.0), disturbance_fraction=0.0)
    assert system.CreateDefaultContext().num_discrete_state_groups() == 0
    applied, _ = _outputs(system, np.array([0.5, -2.0, 0.1]), t=0.123)
    np.testing.assert_array_equal(applied, [0.5, -1.0, 0.1])


@pytest.mark.parametrize(
    "lo, hi, kwargs",
    [
        ([-1.0, -1.0], [1.0, -1.0], {}),
        ([-1.0, 2.0], [1.0, 1.0], {}),
        ([-1.0], [1.0, 1.0], {}),
        ([], [], {}),
        ([np.nan], [1.0], {}),
        ([-1.0], [1.0], {"disturbance_fraction": -0.1}),
        ([-1.0], [1.0], {"period_s": 0.0}),
    ],
)
def test_bad_parameters_raise(lo, hi, kwargs):
    with pytest.raises(ValueError):
        TorqueSaturation(tau_min=np.array(lo, dtype=float), tau_max=np.array(hi, dtype=float), **kwargs)
