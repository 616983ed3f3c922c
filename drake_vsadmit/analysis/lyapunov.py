"""The maths of the paper's stability bound (Section 4.3, eqs. 39-51) as pure functions of arrays.

V = ½ rᵀr + ½ (k − k̄)ᵀ(k − k̄) (44); M̄ = J_s⁺ᵀ M J_s⁺ (11) on range(J_s), where it has its nonzero
eigenvalues; Θ = min(2 λ_min(Φ)/λ_max(M̄), λ_min(μ)) and ζ = ½ k̄ᵀ diag(μ) k̄ (47), and the unit-consistent
Θ_c = min(2 λ_min(Φ), λ_min(μ)); the torque disturbance τ_d = tau_applied − sat(tau_cmd) (1-2); the bound
(49) on ‖r‖; and :func:`check_bound`, V̇ + ΘV ≤ ζ (39/47) on a set of samples.  Why Θ mixes units and what
each is checked against along a run: :mod:`drake_vsadmit.analysis.stability`, which evaluates these on a run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


def lyapunov_function(r: np.ndarray, k: np.ndarray, k_bar: np.ndarray | float) -> np.ndarray:
    """V = ½ rᵀr + ½ (k − k̄)ᵀ(k − k̄) (eq. 44), per sample: r, k (N, m) -> (N,)."""
    r = np.atleast_2d(r)
    dk = np.atleast_2d(k) - np.asarray(k_bar, dtype=float)
    return 0.5 * np.sum(r * r, axis=1) + 0.5 * np.sum(dk * dk, axis=1)


def central_difference(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """dy/dt by central differences (y[j+1] − y[j−1]) / (t[j+1] − t[j−1]); NaN at the two end samples."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    out = np.full(y.shape, np.nan)
    if len(t) >= 3:
        dt = (t[2:] - t[:-2]).reshape((-1,) + (1,) * (y.ndim - 1))
        out[1:-1] = (y[2:] - y[:-2]) / dt
    return out


def mbar_on_range(J_s: np.ndarray, M: np.ndarray, rcond: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """Nonzero eigenvalues of M̄ = J_s⁺ᵀ M J_s⁺ (ascending) and an orthonormal basis U of range(J_s)
    (see :func:`mbar_nonzero_eigenvalues`)."""
    U, S, Vt = np.linalg.svd(J_s, full_matrices=False)
    keep = S > rcond * S[0]
    U, S, Vt = U[:, keep], S[keep], Vt[keep]
    A = (Vt @ M @ Vt.T) / np.outer(S, S)
    return np.linalg.eigvalsh(0.5 * (A + A.T)), U


def mbar_nonzero_eigenvalues(J_s: np.ndarray, M: np.ndarray, rcond: float = 1e-10) -> np.ndarray:
    """Nonzero eigenvalues (ascending) of M̄ = J_s⁺ᵀ M J_s⁺ (eq. 11), i.e. of M̄ restricted to range(J_s).

    With the thin SVD J_s = U Σ Vᵀ (singular values below rcond·σ_max dropped), J_s⁺ = V Σ⁻¹ Uᵀ and
    M̄ = U (Σ⁻¹ Vᵀ M V Σ⁻¹) Uᵀ, so they are the eigenvalues of the rank × rank matrix Σ⁻¹ Vᵀ M V Σ⁻¹.
    Units: kg·m²/px² for J_s in px/rad and M in kg·m².
    """
    return mbar_on_range(np.asarray(J_s, dtype=float), np.asarray(M, dtype=float), rcond)[0]


def theta_paper(phi: np.ndarray, mu: np.ndarray, lam_max_mbar: np.ndarray | float) -> np.ndarray:
    """Θ = min(2 λ_min(Φ) / λ_max(M̄), λ_min(μ)) (eq. 47), as written: mixes 1/s with px²/(kg·m²·s)."""
    return np.minimum(2.0 * np.min(phi) / np.asarray(lam_max_mbar, dtype=float), np.min(mu))


def theta_consistent(phi: np.ndarray, mu: np.ndarray) -> float:
    """Θ_c = min(2 λ_min(Φ), λ_min(μ)) [1/s]: what the steps of (47) give with V of (44) as written."""
    return float(min(2.0 * np.min(phi), np.min(mu)))


def zeta_of(k_bar: np.ndarray, mu: np.ndarray) -> float:
    """ζ = ½ k̄ᵀ diag(μ) k̄ (eq. 47)."""
    k_bar = np.asarray(k_bar, dtype=float)
    return float(0.5 * np.sum(np.asarray(mu, dtype=float) * k_bar * k_bar))


def disturbance_torque(
    tau_cmd: np.ndarray,
    tau_applied: np.ndarray,
    tau_min: Sequence[float] | np.ndarray,
    tau_max: Sequence[float] | np.ndarray,
    saturation_enabled: bool,
) -> np.ndarray:
    """τ_d = tau_applied − sat(tau_cmd) [Nm] (eq. 1-2); sat is the identity when saturation is disabled."""
    tau_cmd = np.asarray(tau_cmd, dtype=float)
    sat = np.clip(tau_cmd, np.asarray(tau_min), np.asarray(tau_max)) if saturation_enabled else tau_cmd
    return np.asarray(tau_applied, dtype=float) - sat


def sliding_variable_bound(zeta: float, lam_min_theta: float, epsilon: float = 0.5) -> float:
    """sqrt(2 ζ / (λ_min(M̄) Θ (1 − ε))) (eq. 49); pass lam_min_theta = Θ_c for the unit-consistent bound."""
    if not 0.0 < epsilon < 1.0:
        raise ValueError(f"epsilon must be in (0, 1), got {epsilon}")
    if not lam_min_theta > 0:
        return math.inf if zeta > 0 else math.nan
    return math.sqrt(2.0 * zeta / (lam_min_theta * (1.0 - epsilon)))


def _distinct_worst(t: np.ndarray, values: np.ndarray, n: int, separation_s: float) -> np.ndarray:
    """Times of the n largest positive values, greedily at least separation_s apart."""
    order = np.argsort(-values)
    chosen: list[float] = []
    for j in order:
        if len(chosen) >= n or not values[j] > 0:
            break
        if all(abs(t[j] - c) >= separation_s for c in chosen):
            chosen.append(float(t[j]))
    return np.asarray(chosen)


@dataclass
class BoundCheck:
    """V̇ + Θ V ≤ ζ (eq. 39/47) over one set of samples."""

    name: str
    t_start_s: float
    t_end_s: float
    n_samples: int
    #: Fraction of the samples where V̇ + ΘV − ζ ≤ rtol·(ΘV + ζ) (rtol = 0: the bound as stated).
    fraction_holds: float
    #: max (V̇ + ΘV − ζ); positive = violated.
    max_violation: float
    #: max (V̇ + ΘV − ζ) / (ΘV + ζ).
    max_relative_violation: float
    #: Times [s] of the largest violations, distinct events (≥ separation apart), largest first.
    t_worst_s: np.ndarray
    #: min (ζ − V̇) / V: the largest constant Θ for which the bound holds at every sample of the set [1/s].
    theta_observed: float


def check_bound(
    t: np.ndarray,
    V: np.ndarray,
    V_dot: np.ndarray,
    theta: np.ndarray | float,
    zeta: float,
    mask: np.ndarray | None = None,
    name: str = "",
    rtol: float = 0.0,
    n_worst: int = 5,
    separation_s: float = 0.05,
) -> BoundCheck:
    """Check V̇ + Θ V ≤ ζ at the samples of ``mask`` (default: all) where V̇ is finite."""
    t = np.asarray(t, dtype=float)
    theta = np.broadcast_to(np.asarray(theta, dtype=float), t.shape)
    sel = np.isfinite(V_dot) & np.isfinite(V) & np.isfinite(theta)
    if mask is not None:
        sel &= mask
    tw, Vw, Vdw, thw = t[sel], V[sel], V_dot[sel], theta[sel]
    n = len(tw)
    if n == 0:
        return BoundCheck(name, math.nan, math.nan, 0, math.nan, math.nan, math.nan, np.zeros(0), math.nan)
    scale = thw * Vw + zeta
    excess = Vdw + thw * Vw - zeta
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(scale > 0, excess / scale, np.where(excess > 0, np.inf, 0.0))
        rate = np.where(Vw > 0, (zeta - Vdw) / Vw, np.inf)
    return BoundCheck(
        name=name,
        t_start_s=float(tw[0]),
        t_end_s=float(tw[-1]),
        n_samples=int(n),
        fraction_holds=float(np.mean(excess <= rtol * scale)),
        max_violation=float(np.max(excess)),
        max_relative_violation=float(np.max(rel)),
        t_worst_s=_distinct_worst(tw, excess, n_worst, separation_s),
        theta_observed=float(np.min(rate)),
    )
