"""Why friction breaks the paper's force regulation: the closed-loop tip compliance and the friction loop.

Plain maths (docs/modelling.md, "Friction: the mechanism"); :mod:`drake_vsadmit.analysis.friction_prediction`
evaluates it at the task's poses.  All three controllers are computed-torque laws that cancel the measured *normal*
contact force and close a PD on the features.  Against a force f on the tool tip that the law does not cancel, the
arm settles where the PD balances it: with the controller's model M̂ and the PD's stiffness κ (λφ for LTASMC and
ASMC, whose adaptive gain stays tiny under the leakage law; K_pv for PVFC), M̂ q̈_cmd = -J_tipᵀ f at rest and q̈_cmd
= -κ δq, so δq = M̂⁻¹ J_tipᵀ f / κ and the tip moves by

    δp = C f,   C = J_tip M̂⁻¹ J_tipᵀ / κ   [m/N]   (the inverse of κ times the tip's operational-space inertia).

Friction on a tool sliding along ĉ is f_t = -μ F_n ĉ.  Its normal displacement nᵀ C f_t changes the penetration,
and the surface's stiffness K_e turns that into a normal force change, which changes the friction:

    F_n = K_e (x_r - nᵀ C f_t) = K_e x_r + g F_n,   g = μ K_e nᵀ C ĉ   (the loop gain; x_r the penetration the
    reference asks for).

So F_n = K_e x_r / (1 - g): the force loop around it sees the surface's gain multiplied by 1 / (1 - g).  Where
g > 0 friction pushes the tool in (positive feedback); at g = 1 the gain's sign flips and no force regulation
is left.  Along the circle ĉ turns, g(ĉ) changes sign twice a turn, and regulation is predicted to be lost
from the μ at which the largest g reaches 1: μ* = 1 / (K_e max_ĉ nᵀ C ĉ).
"""

from __future__ import annotations

import numpy as np


def tip_compliance(M_hat: np.ndarray, J_tip: np.ndarray, stiffness_per_s2: float) -> np.ndarray:
    """C = J_tip M̂⁻¹ J_tipᵀ / κ [m/N] (3 x 3, world): the static tip displacement per uncancelled tip force of
    a computed-torque PD with joint-space stiffness κ M̂ (κ in 1/s²)."""
    if not stiffness_per_s2 > 0:
        raise ValueError(f"tip_compliance: the stiffness must be > 0, got {stiffness_per_s2}")
    return J_tip @ np.linalg.solve(M_hat, J_tip.T) / stiffness_per_s2


def friction_loop_gain(C: np.ndarray, n_W: np.ndarray, c_hat: np.ndarray, mu: float, K_e_N_per_m: float) -> float:
    """g = μ K_e nᵀ C ĉ: the fraction of a normal force change that friction (sliding along ĉ) feeds back into
    the normal force through the tip compliance C and the surface stiffness K_e (> 0: positive feedback)."""
    return float(mu * K_e_N_per_m * (n_W @ C @ c_hat))


def critical_friction(C_along_path: list[np.ndarray], n_W: np.ndarray, c_hats: np.ndarray, K_e_N_per_m: float) -> float:
    """μ* = 1 / (K_e max_k nᵀ C_k ĉ_k): the smallest μ at which the loop gain reaches 1 somewhere on the path
    (C_k the compliance at the pose where the tool slides along ĉ_k); inf if friction never pushes the tool in."""
    worst = max(float(n_W @ C @ c) for C, c in zip(C_along_path, c_hats, strict=True))
    return 1.0 / (K_e_N_per_m * worst) if worst > 0 else float("inf")


def friction_lag(C: np.ndarray, n_W: np.ndarray, c_hat: np.ndarray, mu: float, F_n: float) -> float:
    """The tangential tip displacement that friction μ F_n (against ĉ) causes, |(I - n nᵀ) C (-μ F_n ĉ)| [m]."""
    d = -mu * F_n * (C @ c_hat)
    return float(np.linalg.norm(d - (n_W @ d) * n_W))


# ----------------------------------------------------------------------------------------------------------
# The loop with the force controller around it (linear, along n; the loop gain g held, as it changes slowly on
# the circle, 0.5 rad/s, against poles of 3.7 rad/s and faster).  F_n = K_e x, x the penetration.


def admittance_friction_polynomials(
    inertia_kg: float, damping_N_s_per_m: float, K_a_N_per_m: float, k_p: float, k_j: float, K_e_N_per_m: float,
    lam: float, phi: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(P0, P1), the characteristic polynomial P0(s) - g P1(s) of the admittance's force loop (LTASMC, ASMC) with
    the friction loop gain g (coefficients, highest power first).

    Admittance A(s) = (k_p + k_j / s) / (B s² + D s + K_a) from F_d - F_n to the reference's depth, the feature
    loop's response to a tip force with poles -λ, -φ, so friction adds g λφ / ((s + λ)(s + φ)) F_n / K_e to the
    depth: 1 + K_e A(s) - g λφ / ((s + λ)(s + φ)) = 0, times s (B s² + D s + K_a)(s + λ)(s + φ).
    """
    adm = np.array([inertia_kg, damping_N_s_per_m, K_a_N_per_m])
    feature = np.polymul([1.0, lam], [1.0, phi])
    p0 = np.polyadd(np.polymul(np.polymul([1.0, 0.0], adm), feature),
                    np.polymul(K_e_N_per_m * np.array([k_p, k_j]), feature))  # fmt: skip
    p1 = lam * phi * np.polymul([1.0, 0.0], adm)
    return p0, p1


def pvfc_friction_polynomials(
    K_dv: float, K_pv: float, K_pf: float, K_if: float, K_e_N_per_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """(P0, P1) for PVFC: its force PI is an acceleration (K_pf + K_if / s)(F_d - F_n) along n against the feature
    PD s² + K_dv s + K_pv, and friction adds g K_pv / (s² + K_dv s + K_pv) F_n / K_e to the depth:
    s (s² + K_dv s + K_pv) + K_e (K_pf s + K_if) - g K_pv s = 0."""
    p0 = np.polyadd(np.polymul([1.0, 0.0], [1.0, K_dv, K_pv]), K_e_N_per_m * np.array([K_pf, K_if]))
    return p0, np.array([K_pv, 0.0])


def critical_loop_gain(p0: np.ndarray, p1: np.ndarray, g_max: float = 1e3, tol: float = 1e-6) -> float:
    """The smallest g >= 0 at which P0 - g P1 has a root with a real part >= 0 (bisection; inf if it is stable up
    to g_max).  Raises if P0 itself is unstable."""

    def stable(g: float) -> bool:
        return bool(np.max(np.roots(np.polysub(p0, g * np.asarray(p1))).real) < 0.0)

    if not stable(0.0):
        raise ValueError("critical_loop_gain: the loop is unstable without friction")
    if stable(g_max):
        return float("inf")
    lo, hi = 0.0, g_max
    while hi - lo > tol * max(1.0, lo):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return hi


def force_error_rms_per_mu(
    p0: np.ndarray, p1: np.ndarray, omega_rad_per_s: float, F_d: float, K_e_N_per_m: float, coupling_rms_m_per_N: float
) -> float:
    """The rms normal-force error per unit μ [N] below the boundary: friction modulates the loop gain by
    μ K_e (nᵀ C ĉ - mean) as ĉ turns at ω (the circle's rate), and the force loop passes the modulation of
    F_d to F_n with the transfer P1 / P0 (the same polynomials as the boundary): F_d K_e c_rms |P1 / P0|(jω)."""
    s = 1j * omega_rad_per_s
    return float(F_d * K_e_N_per_m * coupling_rms_m_per_N * abs(np.polyval(p1, s) / np.polyval(p0, s)))


def tip_displacement_from_moment(
    M_hat: np.ndarray, J_tip: np.ndarray, J_w: np.ndarray, moment_W: np.ndarray, stiffness_per_s2: float
) -> np.ndarray:
    """δp = J_tip M̂⁻¹ J_ωᵀ m / κ [m]: the tip displacement a moment m [N m, world] on the tool causes against the
    PD (J_ω the tool's 3 x n angular-velocity Jacobian): what a force cancelled at the tip but acting elsewhere
    leaves, m = r x f for a contact point r from the tip."""
    return J_tip @ np.linalg.solve(M_hat, J_w.T @ moment_W) / stiffness_per_s2
