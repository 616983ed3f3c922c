"""The maths of the stability bound (eqs. 39-51): M̄'s spectrum against the pseudo-inverse, Θ, ζ and the
bounds, τ_d, central differences, and V̇ + ΘV ≤ ζ on synthetic runs solved in closed form."""

import math

import numpy as np
import pytest

from drake_vsadmit.analysis.lyapunov import (
    central_difference,
    check_bound,
    disturbance_torque,
    lyapunov_function,
    mbar_nonzero_eigenvalues,
    sliding_variable_bound,
    theta_consistent,
    theta_paper,
    zeta_of,
)

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("scale", [1.0, 1e3])
def test_mbar_eigenvalues_match_pinv(scale):
    J_s = scale * RNG.normal(size=(8, 6))
    A = RNG.normal(size=(6, 6))
    M = A @ A.T + 0.5 * np.eye(6)
    assert np.linalg.matrix_rank(J_s) == 6
    J_pinv = np.linalg.pinv(J_s)
    Mbar = J_pinv.T @ M @ J_pinv
    eig = np.linalg.eigvalsh(Mbar)
    nonzero = np.sort(eig)[-6:]
    assert np.all(np.abs(np.sort(eig)[:2]) < 1e-10 * nonzero[-1])  # rank 6 of 8
    got = mbar_nonzero_eigenvalues(J_s, M)
    assert got.shape == (6,)
    np.testing.assert_allclose(got, nonzero, rtol=1e-9)


def test_theta_zeta_and_bounds():
    phi, mu = np.full(8, 10.0), np.full(8, 200.0)
    assert theta_paper(phi, mu, 1.0) == pytest.approx(20.0)
    assert theta_paper(phi, mu, 1e-3) == pytest.approx(200.0)  # the paper's units: 2φ/λ_max(M̄) ≫ μ
    np.testing.assert_allclose(theta_paper(phi, mu, np.array([1.0, 0.05])), [20.0, 200.0])
    assert theta_consistent(phi, mu) == 20.0
    k_bar = np.arange(8.0)
    assert zeta_of(k_bar, mu) == pytest.approx(0.5 * 200.0 * np.sum(k_bar**2))
    assert sliding_variable_bound(2.0, 4.0, 0.5) == pytest.approx(math.sqrt(2 * 2.0 / (4.0 * 0.5)))
    assert sliding_variable_bound(0.0, 4.0) == 0.0
    with pytest.raises(ValueError):
        sliding_variable_bound(1.0, 1.0, 1.0)


def test_disturbance_torque_uses_saturated_command():
    tau_cmd = np.array([[10.0, -3.0], [-20.0, 1.0]])
    d = np.array([[0.1, -0.2], [0.3, 0.0]])
    lo, hi = [-8.0, -8.0], [8.0, 8.0]
    tau_applied = np.clip(tau_cmd, lo, hi) + d
    np.testing.assert_allclose(disturbance_torque(tau_cmd, tau_applied, lo, hi, True), d, atol=1e-15)
    # disabled: sat is the identity
    np.testing.assert_allclose(disturbance_torque(tau_cmd, tau_cmd + d, lo, hi, False), d, atol=1e-15)


def test_central_difference_of_polynomial():
    t = np.sort(RNG.uniform(0, 1, 50))
    y = 3 * t**2 - t
    dy = central_difference(t, y)
    assert math.isnan(dy[0]) and math.isnan(dy[-1])
    # exact for a quadratic on a uniform grid; on a non-uniform one it is the secant slope
    np.testing.assert_allclose(dy[1:-1], (y[2:] - y[:-2]) / (t[2:] - t[:-2]))
    tu = np.linspace(0, 1, 11)
    np.testing.assert_allclose(central_difference(tu, 3 * tu**2 - tu)[1:-1], 6 * tu[1:-1] - 1, atol=1e-12)


# ----------------------------------------------------------------------------------------------------------
# Synthetic time series: r = r0 e^{-φt}, k̇ = |r| - μ k solved in closed form, k̄ = 0 (ζ = 0)

PHI, MU = 10.0, 200.0
R0 = np.array([3.0, -1.0, 0.5, 2.0, -4.0, 1.5, -0.2, 0.7])


def synthetic(rate, k0_factor=2.0, duration=1.0, dt=1e-4):
    """r = r0 e^{rate t}; k(t) = k0 e^{-μt} + |r0| (e^{rate t} - e^{-μt}) / (μ + rate) solves k̇ = |r| - μk."""
    t = np.arange(0.0, duration + dt / 2, dt)
    e = np.exp(rate * t)[:, None]
    r = R0 * e
    k0 = k0_factor * np.abs(R0) / (MU + rate)
    k = k0 * np.exp(-MU * t)[:, None] + np.abs(R0) / (MU + rate) * (e - np.exp(-MU * t)[:, None])
    return t, r, k


def test_synthetic_closed_form_satisfies_the_adaptive_law():
    t, r, k = synthetic(-PHI)
    k_dot = central_difference(t, k)
    np.testing.assert_allclose(
        k_dot[1:-1], (np.abs(r) - MU * k)[1:-1], rtol=2e-4, atol=1e-9
    )  # O((μ dt)²/6) of central differences


def test_bound_holds_on_converging_synthetic_run():
    """With λ_max(M̄) = 1, Θ = min(2φ, μ) = 2φ; V̇ + 2φV = k (|r| − (μ − φ) k) ≤ 0 when k(0) ≥ |r0| / (μ − φ)."""
    t, r, k = synthetic(-PHI)
    V = lyapunov_function(r, k, 0.0)
    V_dot = central_difference(t, V)
    theta = theta_paper(np.full(8, PHI), np.full(8, MU), 1.0)
    assert theta == pytest.approx(2 * PHI)
    # V̇ by finite differences against the analytic rᵀṙ + kᵀk̇
    V_dot_exact = np.sum(r * (-PHI * r), axis=1) + np.sum(k * (np.abs(r) - MU * k), axis=1)
    np.testing.assert_allclose(V_dot[1:-1], V_dot_exact[1:-1], rtol=2e-4)
    expected = np.sum(k * (np.abs(r) - (MU - PHI) * k), axis=1)
    assert np.all(expected <= 1e-12 * np.max(V))
    chk = check_bound(t, V, V_dot, theta, zeta=0.0, name="synthetic")
    assert chk.n_samples == len(t) - 2
    assert chk.fraction_holds == 1.0
    assert chk.max_violation <= 0.0
    assert len(chk.t_worst_s) == 0
    assert chk.theta_observed >= 2 * PHI * (1 - 1e-6)


def test_violation_is_detected_on_growing_synthetic_run():
    t, r, k = synthetic(+5.0)
    V = lyapunov_function(r, k, 0.0)
    V_dot = central_difference(t, V)
    chk = check_bound(t, V, V_dot, 2 * PHI, zeta=0.0, name="growing", n_worst=3)
    assert chk.fraction_holds < 0.01
    assert chk.max_violation > 0
    assert chk.theta_observed < 0  # V grows
    assert 1 <= len(chk.t_worst_s) <= 3
    assert chk.t_worst_s[0] == pytest.approx(t[-2])  # the largest excess is at the end, where V is largest
    # a mask restricts the samples, and ζ large enough makes the bound hold again
    early = t < 0.1
    assert check_bound(t, V, V_dot, 2 * PHI, 0.0, mask=early).n_samples == np.count_nonzero(early[1:-1])
    assert check_bound(t, V, V_dot, 2 * PHI, zeta=1e9).fraction_holds == 1.0
