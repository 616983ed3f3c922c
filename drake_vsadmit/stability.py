"""A posteriori check of the paper's stability claim (Section 4.3, eqs. 39-51) on one LTASMC run.

Pure post-processing of a run's time series (``SimulationResult.timeseries``): nothing is simulated here.
What is checked, and how:

- **Lyapunov function (44):** V(t) = ½ rᵀr + ½ (k − k̄)ᵀ(k − k̄) from the logged sliding variable r (px/s)
  and adaptive gains k (px/s²).  Eq. (44) adds px²/s² and px²/s⁴ (and k̇ = |r| − μ k of (34) needs a unit
  "1/s²" in front of |r|): we compute it numerically as written, in the logged units.
- **k̄ (Assumption 1)** bounds the disturbance's effect on ṙ.  In the computed-torque form of the control
  law (paper-notes 1) the closed loop is ṙ = −K sgn r − Φ r + γ on range(J_s), γ = J_s M⁻¹ τ_d (px/s²),
  with τ_d = tau_applied − sat(tau_cmd) the torque disturbance actually injected (sat with the configured
  bounds; the identity when saturation is disabled).  The saturation deficit sat(τ) − τ is not in τ_d: it
  is what the auxiliary dynamic model (23)-(28) compensates.  We take k̄_i = max_t |γ_i(t)| over every
  sample (τ_d exact, J_s M⁻¹ from the nearest evaluated sample, see ``stride`` below).  This is a *lower*
  estimate of the k̄ the proof needs: it ignores every other disturbance of the r dynamics — the
  controller's inertia-model error (Case 3, eq. 54: M̂ ≠ M), pixel and force noise, the 1 kHz zero-order
  hold and the sensors' one-sample latency, and the part of v outside range(J_s).  ``k_bar`` can be given
  explicitly instead.
- **Θ and ζ (47):** Θ(t) = min(2 λ_min(Φ) / λ_max(M̄(t)), λ_min(μ)), ζ = ½ k̄ᵀ diag(μ) k̄, with
  M̄ = J_s⁺ᵀ M J_s⁺ (eq. 11) restricted to range(J_s) (it is 8×8 of rank 6, paper-notes 1): from the thin
  SVD J_s = U Σ Vᵀ its nonzero eigenvalues are eig(Σ⁻¹ Vᵀ M V Σ⁻¹).  J_s and M come from an
  :class:`~drake_vsadmit.robot.ArmModel` built with inertia_uncertainty = 0 (the *true* plant M, not the
  controller's M̂), evaluated at the logged (q, v, s, Z) every ``stride``-th sample; Θ is interpolated
  linearly in between (exact for stride = 1).  Units are mixed exactly as in the paper: Φ is in 1/s and M̄
  in kg·m²/px², so 2 λ_min(Φ)/λ_max(M̄) is in px²/(kg·m²·s) and compared with μ in 1/s.  We compute Θ as
  written; with the default gains and camera (λ_max(M̄) ≈ 10⁻³) the first term is ≈ 10⁴ and Θ = λ_min(μ).
- **Unit-consistent Θ.** The step of (47) from −rᵀΦr to −(2 λ_min(Φ)/λ_max(M̄))·½ rᵀr treats ½ rᵀM̄r as
  if it were the ½ rᵀr of (44).  With V as in (44) the same steps give Θ_c = min(2 λ_min(Φ), λ_min(μ))
  (1/s), constant.  It is reported beside the paper's Θ (``checks_consistent``).
- **Bound (39)/(47):** V̇ + Θ V ≤ ζ, with V̇ by central finite differences of V on the sample grid
  (the two end samples have none and are left out).  For each set of samples (whole run, after the t = 3 s
  transient, the steady ``window``) we report the fraction where it holds, the largest violation
  V̇ + ΘV − ζ, its largest relative value (V̇ + ΘV − ζ)/(ΘV + ζ), the times of the largest violations
  (distinct events) and the observed rate Θ_obs = min (ζ − V̇)/V (the largest Θ for which the bound holds at
  every sample of the set).  Samples within ``discontinuity_halfwidth_s`` of a known discontinuity (the
  t = 3 s switch of circle, z step and force command, paper-notes 12) are left out of those sets and
  reported on their own (``near_discontinuities``), not hidden.
- **Bounds (40) and (49):** V ≤ ζ / (Θ (1 − ε)) and ‖r‖ ≤ sqrt(2 ζ / (λ_min(M̄) Θ (1 − ε))), evaluated
  with the time-minimum over ``window`` of Θ and of λ_min(M̄)·Θ, against the observed max V, max |r_i|
  and max ‖r‖ in ``window``.  (40) holds for any ε ∈ (0, 1); the weakest bound is ε → 0, the default
  ε = 0.5.  With the unit-consistent Θ_c, ½‖r‖² ≤ V gives ‖r‖ ≤ sqrt(2 ζ / (Θ_c (1 − ε))).
- **An a-posteriori k̄.** Since the injected τ_d misses most of what drives r, the report adds the
  residual of the closed-loop law, k̄_res,i = max over ``window`` of |ṙ_i + k_i sgn r_i + φ_i r_i| (ṙ by
  central differences, so it also contains the differentiated sensor noise), its ζ, the unit-consistent
  bound on ‖r‖ with it, and the check of V̇ + Θ_c V ≤ ζ_res over the window (``check_residual_window``).
  The injected-disturbance k̄ restricted to the window (after the approach) is reported too.
- **Range of J_s.** Only r's component in range(J_s) obeys the closed-loop law; the largest out-of-range
  fraction ‖(I − U Uᵀ) r‖ / ‖r‖ in ``window`` is reported.

Timing of the logs: Drake's loggers publish before the discrete updates of the same instant, so the r logged
at t_j is the one the controller computed at tick t_{j−1}, while the k logged at t_j is the gain entering
tick t_j (already updated at t_{j−1}).  ``r_lag_samples = 1`` (default) re-aligns them: r(t_j) = r_log[j+1];
the last sample is dropped.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from drake_vsadmit.config import Config
from drake_vsadmit.robot import ArmModel

#: Controllers whose gains follow the leakage law (34) that the proof of Section 4.3 assumes.
LEAKAGE_CONTROLLERS = ("ltasmc", "ltasmc-noadm")
#: Default evaluation stride of the arm model: a 20 s run at 1 kHz takes 4000 evaluations (about 0.5 s).
DEFAULT_STRIDE = 5
DEFAULT_WINDOW_S = (5.0, 20.0)
#: Start of the "after the t = 3 s transient" sample set [s].
AFTER_TRANSIENT_S = 3.5


# ----------------------------------------------------------------------------------------------------------
# Pure functions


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


def _mbar_range(J_s: np.ndarray, M: np.ndarray, rcond: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """Nonzero eigenvalues of M̄ = J_s⁺ᵀ M J_s⁺ (ascending) and an orthonormal basis U of range(J_s)."""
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
    return _mbar_range(np.asarray(J_s, dtype=float), np.asarray(M, dtype=float), rcond)[0]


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


# ----------------------------------------------------------------------------------------------------------
# The report


@dataclass
class StabilityReport:
    """The stability check of one run (see the module docstring).  Units: r px/s, k and k̄ px/s², M̄
    kg·m²/px², Θ as in the paper (mixed), Θ_c 1/s, times s."""

    window_s: tuple[float, float]
    stride: int
    n_model_evaluations: int
    epsilon: float
    r_lag_samples: int
    #: k̄ (m,) and where it came from: "injected_disturbance" (lower estimate) or "given".
    k_bar: np.ndarray
    k_bar_source: str
    #: Time at which each |γ_i| reached k̄_i (NaN if γ_i ≡ 0 or k̄ was given).
    t_k_bar_s: np.ndarray
    zeta: float
    #: max over the window of |J_s M⁻¹ τ_d| (the injected disturbance after the transient), per feature.
    k_bar_injected_window: np.ndarray
    #: max over the window (discontinuity neighbourhoods excluded) of the residual |ṙ + K sgn r + Φ r| of the
    #: closed-loop law, ṙ by central differences: an a-posteriori k̄ that includes every disturbance of r
    #: (model error, noise, sampling and latency, r outside range(J_s)); and its ζ.
    k_bar_residual_window: np.ndarray
    zeta_residual_window: float
    #: Paper's Θ(t) over the run, and the unit-consistent Θ_c.
    theta_paper_min: float
    theta_paper_max: float
    theta_consistent: float
    #: Nonzero eigenvalues of M̄ over the window: min λ_min, max λ_max, and min_t λ_min(M̄(t)) Θ(t).
    lam_min_mbar_window: float
    lam_max_mbar_window: float
    lam_min_theta_min_window: float
    #: Eq. (40) with min Θ over the window; the same with Θ_c; observed max V in the window.
    V_bound_eq40: float
    V_bound_consistent: float
    V_max_window: float
    #: Eq. (49); the same with Θ_c; observed max |r_i| and max ‖r‖ in the window.
    r_bound_eq49: float
    r_bound_consistent: float
    #: The unit-consistent bound on ‖r‖ with ζ of the residual k̄.
    r_bound_consistent_residual: float
    max_abs_r_window: float
    max_norm_r_window: float
    #: max ‖(I − U Uᵀ) r‖ / ‖r‖ in the window (r outside range(J_s), at the evaluated samples).
    max_r_out_of_range_fraction_window: float
    #: Known discontinuities [s] and the half-width [s] of the excluded neighbourhoods.
    discontinuities_s: np.ndarray
    discontinuity_halfwidth_s: float
    #: V̇ + ΘV ≤ ζ with the paper's Θ(t) and with Θ_c, keyed "run", "after_transient", "window",
    #: "near_discontinuities".
    checks: dict[str, BoundCheck] = field(default_factory=dict)
    checks_consistent: dict[str, BoundCheck] = field(default_factory=dict)
    #: V̇ + Θ_c V ≤ ζ over the window with k̄ = k_bar_residual_window in V and ζ.
    check_residual_window: BoundCheck | None = None

    def to_dict(self) -> dict:
        """JSON-safe: arrays become lists, non-finite floats (NaN, ±inf) become None."""
        return _json_safe(self)


def _json_safe(x: object) -> object:
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {f.name: _json_safe(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return [_json_safe(v) for v in x.tolist()]
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def _max_or_nan(x: np.ndarray) -> float:
    return float(np.max(x)) if x.size else math.nan


def _min_or_nan(x: np.ndarray) -> float:
    return float(np.min(x)) if x.size else math.nan


def stability_report(
    ts: dict[str, np.ndarray],
    config: Config,
    window: tuple[float, float] = DEFAULT_WINDOW_S,
    stride: int = DEFAULT_STRIDE,
    k_bar: np.ndarray | Sequence[float] | float | None = None,
    epsilon: float = 0.5,
    after_transient_s: float = AFTER_TRANSIENT_S,
    discontinuities_s: Sequence[float] | None = None,
    discontinuity_halfwidth_s: float = 0.005,
    r_lag_samples: int = 1,
    rtol: float = 0.0,
    n_worst: int = 5,
    model: ArmModel | None = None,
) -> StabilityReport:
    """Check eqs. (39)-(49) on the time series ``ts`` of one LTASMC run made with ``config``.

    ``ts`` needs t, q, v, s, Z, r, k, tau_cmd, tau_applied (see :mod:`drake_vsadmit.simulate`).  ``stride``:
    evaluate the arm model every stride-th sample (≈ 0.1 ms each; the default makes a 20 s run at 1 kHz take
    about half a second).  ``k_bar``: Assumption 1's bound, given explicitly (scalar or per feature) instead
    of the lower estimate max_t |J_s M⁻¹ τ_d|.  ``discontinuities_s``: default the reference switch times
    ``trajectory.hold_end_s`` and ``trajectory.force_start_s``.  ``model``: an :class:`ArmModel` with the
    true inertia to reuse (default: built from ``config`` with inertia_uncertainty = 0).
    """
    if config.controller not in LEAKAGE_CONTROLLERS:
        raise ValueError(
            f"stability_report checks the LTASMC proof (leakage law (34)); controller {config.controller!r} "
            f"is not one of {LEAKAGE_CONTROLLERS}"
        )
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    if not 0.0 < epsilon < 1.0:
        raise ValueError(f"epsilon must be in (0, 1), got {epsilon}")
    missing = [key for key in ("t", "q", "v", "s", "Z", "r", "k", "tau_cmd", "tau_applied") if key not in ts]
    if missing:
        raise KeyError(f"the time series lacks {missing} (is this an LTASMC run with the current logger?)")
    L = int(r_lag_samples)
    N = len(ts["t"]) - L
    if N < 3:
        raise ValueError(f"need at least {3 + L} samples, got {len(ts['t'])}")
    t = np.asarray(ts["t"], dtype=float)[:N]
    r = np.asarray(ts["r"], dtype=float)[L : L + N]
    k = np.asarray(ts["k"], dtype=float)[:N]
    q, v, s, Z = (np.asarray(ts[key], dtype=float)[:N] for key in ("q", "v", "s", "Z"))
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(k))):
        raise ValueError("r or k is not finite (a controller without a sliding variable?)")
    phi = np.asarray(config.ltasmc.phi, dtype=float)
    mu = np.asarray(config.ltasmc.mu, dtype=float)
    m = r.shape[1]

    # The true arm model, every stride-th sample (and the last).
    if model is None:
        model = ArmModel.from_config(config, inertia_uncertainty=0.0)
    idx = np.arange(0, N, stride)
    if idx[-1] != N - 1:
        idx = np.append(idx, N - 1)
    n_eval = len(idx)
    lam_min = np.empty(n_eval)
    lam_max = np.empty(n_eval)
    out_of_range = np.empty(n_eval)
    G = np.empty((n_eval, m, q.shape[1]))  # J_s M⁻¹
    for a, j in enumerate(idx):
        fd = model.evaluate(q[j], v[j], s[j], Z[j])
        eig, U = _mbar_range(fd.J_s, fd.M)
        lam_min[a], lam_max[a] = eig[0], eig[-1]
        nr = np.linalg.norm(r[j])
        out_of_range[a] = np.linalg.norm(r[j] - U @ (U.T @ r[j])) / nr if nr > 0 else 0.0
        G[a] = np.linalg.solve(fd.M, fd.J_s.T).T

    # Sample sets: neighbourhoods of known discontinuities, the window.
    if discontinuities_s is None:
        tr = config.trajectory
        discontinuities_s = sorted({float(tr.hold_end_s), float(tr.force_start_s)})
    disc = np.asarray([d for d in discontinuities_s if t[0] <= d <= t[-1]], dtype=float)
    near = np.zeros(N, dtype=bool)
    for d in disc:
        near |= np.abs(t - d) <= discontinuity_halfwidth_s
    in_window = (t >= window[0]) & (t <= window[1])
    sets = {
        "run": ~near,
        "after_transient": ~near & (t >= after_transient_s),
        "window": ~near & in_window,
        "near_discontinuities": near,
    }

    # k̄ from the injected disturbance (J_s M⁻¹ of the nearest evaluated sample).
    sat = config.saturation
    tau_d = disturbance_torque(
        np.asarray(ts["tau_cmd"])[:N], np.asarray(ts["tau_applied"])[:N], sat.tau_min_Nm, sat.tau_max_Nm,
        sat.enabled,
    )  # fmt: skip
    j_all = np.arange(N)
    nearest = np.clip(np.searchsorted(idx, j_all), 0, n_eval - 1)
    before = np.clip(nearest - 1, 0, n_eval - 1)
    nearest = np.where(np.abs(idx[before] - j_all) < np.abs(idx[nearest] - j_all), before, nearest)
    abs_gamma = np.abs(np.einsum("nij,nj->ni", G[nearest], tau_d))
    kb_injected = np.max(abs_gamma, axis=0)
    kb_window = np.max(abs_gamma[in_window], axis=0) if in_window.any() else np.full(m, math.nan)
    if k_bar is None:
        kb = kb_injected
        t_kb = np.where(kb > 0, t[np.argmax(abs_gamma, axis=0)], math.nan)
        source = "injected_disturbance"
    else:
        kb = np.broadcast_to(np.asarray(k_bar, dtype=float), (m,)).copy()
        t_kb = np.full(m, math.nan)
        source = "given"
    zeta = zeta_of(kb, mu)

    # The residual of the closed-loop law, ṙ + K sgn r + Φ r: everything that drives r besides the law.
    residual = np.abs(central_difference(t, r) + k * np.sign(r) + phi * r)
    res_w = sets["window"] & np.all(np.isfinite(residual), axis=1)
    kb_res = np.max(residual[res_w], axis=0) if res_w.any() else np.full(m, math.nan)
    zeta_res = zeta_of(kb_res, mu)

    # V, V̇, Θ on the sample grid.
    V = lyapunov_function(r, k, kb)
    V_dot = central_difference(t, V)
    th_eval = theta_paper(phi, mu, lam_max)
    th = np.interp(t, t[idx], th_eval)
    th_c = theta_consistent(phi, mu)
    checks = {
        name: check_bound(t, V, V_dot, th, zeta, mask, name, rtol=rtol, n_worst=n_worst) for name, mask in sets.items()
    }
    checks_c = {
        name: check_bound(t, V, V_dot, th_c, zeta, mask, name, rtol=rtol, n_worst=n_worst)
        for name, mask in sets.items()
    }
    V_res = lyapunov_function(r, k, kb_res)
    check_res = check_bound(
        t, V_res, central_difference(t, V_res), th_c, zeta_res, sets["window"], "window_residual_k_bar",
        rtol=rtol, n_worst=n_worst,
    )  # fmt: skip

    # Ultimate bounds (40), (49) over the window.
    ew = in_window[idx]
    theta_min_w = _min_or_nan(th_eval[ew])
    lam_theta_min_w = _min_or_nan((lam_min * th_eval)[ew])
    V_bound = zeta / (theta_min_w * (1.0 - epsilon)) if theta_min_w > 0 else math.nan
    r_w = r[in_window]
    return StabilityReport(
        window_s=(float(window[0]), float(window[1])),
        stride=int(stride),
        n_model_evaluations=int(n_eval),
        epsilon=float(epsilon),
        r_lag_samples=L,
        k_bar=kb,
        k_bar_source=source,
        t_k_bar_s=np.asarray(t_kb, dtype=float),
        zeta=zeta,
        k_bar_injected_window=kb_window,
        k_bar_residual_window=kb_res,
        zeta_residual_window=zeta_res,
        theta_paper_min=float(np.min(th_eval)),
        theta_paper_max=float(np.max(th_eval)),
        theta_consistent=th_c,
        lam_min_mbar_window=_min_or_nan(lam_min[ew]),
        lam_max_mbar_window=_max_or_nan(lam_max[ew]),
        lam_min_theta_min_window=lam_theta_min_w,
        V_bound_eq40=float(V_bound),
        V_bound_consistent=zeta / (th_c * (1.0 - epsilon)),
        V_max_window=_max_or_nan(V[in_window]),
        r_bound_eq49=sliding_variable_bound(zeta, lam_theta_min_w, epsilon) if ew.any() else math.nan,
        r_bound_consistent=sliding_variable_bound(zeta, th_c, epsilon),
        r_bound_consistent_residual=sliding_variable_bound(zeta_res, th_c, epsilon) if res_w.any() else math.nan,
        max_abs_r_window=_max_or_nan(np.abs(r_w)),
        max_norm_r_window=_max_or_nan(np.linalg.norm(r_w, axis=1)),
        max_r_out_of_range_fraction_window=_max_or_nan(out_of_range[ew]),
        discontinuities_s=disc,
        discontinuity_halfwidth_s=float(discontinuity_halfwidth_s),
        checks=checks,
        checks_consistent=checks_c,
        check_residual_window=check_res,
    )
