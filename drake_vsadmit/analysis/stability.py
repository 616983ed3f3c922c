"""A posteriori check of the paper's stability claim (Section 4.3, eqs. 39-51) on one LTASMC run.

Pure post-processing of a run's time series (``SimulationResult.timeseries``): nothing is simulated here.
The formulas are pure functions of arrays in :mod:`drake_vsadmit.analysis.lyapunov`; this module evaluates
them along a run.  What is checked, and how:

- **Lyapunov function (44):** V(t) = ½ rᵀr + ½ (k − k̄)ᵀ(k − k̄) from the logged sliding variable r (px/s)
  and adaptive gains k (px/s²).  Eq. (44) adds px²/s² and px²/s⁴ (and k̇ = |r| − μ k of (34) needs a unit
  "1/s²" in front of |r|): we compute it numerically as written, in the logged units.
- **k̄ (Assumption 1)** bounds the disturbance's effect on ṙ.  In the computed-torque form of the control
  law (docs/modelling.md, 'Computed-torque form') the closed loop is ṙ = −K sgn r − Φ r + γ on range(J_s),
  γ = J_s M⁻¹ τ_d (px/s²),
  with τ_d = tau_applied − sat(tau_cmd) the torque disturbance actually injected (sat with the configured
  bounds; the identity when saturation is disabled).  The saturation deficit sat(τ) − τ is not in τ_d: it
  is what the auxiliary dynamic model (23)-(28) compensates.  We take k̄_i = max_t |γ_i(t)| over every
  sample (τ_d exact, J_s M⁻¹ from the nearest evaluated sample, see ``stride`` below).  This is a *lower*
  estimate of the k̄ the proof needs: it ignores every other disturbance of the r dynamics — the
  controller's inertia-model error (Case 3, eq. 54: M̂ ≠ M), pixel and force noise, the 1 kHz zero-order
  hold and the sensors' one-sample latency, and the part of v outside range(J_s).  ``k_bar`` can be given
  explicitly instead.
- **Θ and ζ (47):** Θ(t) = min(2 λ_min(Φ) / λ_max(M̄(t)), λ_min(μ)), ζ = ½ k̄ᵀ diag(μ) k̄, with
  M̄ = J_s⁺ᵀ M J_s⁺ (eq. 11) restricted to range(J_s) (it is 8×8 of rank 6, docs/modelling.md,
  'Computed-torque form'): from the thin SVD J_s = U Σ Vᵀ its nonzero eigenvalues are eig(Σ⁻¹ Vᵀ M V Σ⁻¹).
  J_s and M come from an :class:`~drake_vsadmit.model.robot.ArmModel` built with inertia_uncertainty = 0 (the
  *true* plant M, not the controller's M̂), evaluated at the logged (q, v, s, Z) every ``stride``-th sample; Θ is
  interpolated linearly in between (exact for stride = 1).  Units are mixed exactly as in the paper: Φ is in 1/s and M̄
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
  t = 3 s switch of circle, z step and force command, docs/modelling.md, 'The t = 3 s switch') are left out
  of those sets and reported on their own (``near_discontinuities``), not hidden.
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

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from drake_vsadmit.analysis.lyapunov import (
    BoundCheck,
    central_difference,
    check_bound,
    disturbance_torque,
    lyapunov_function,
    mbar_on_range,
    sliding_variable_bound,
    theta_consistent,
    theta_paper,
    zeta_of,
)
from drake_vsadmit.analysis.metrics import STEADY_WINDOW_S
from drake_vsadmit.config import Config
from drake_vsadmit.files.atomic import json_safe
from drake_vsadmit.model.robot import ArmModel

#: Controllers whose gains follow the leakage law (34) that the proof of Section 4.3 assumes.
LEAKAGE_CONTROLLERS = ("ltasmc", "ltasmc-noadm")
#: Default evaluation stride of the arm model: a 20 s run at 1 kHz takes 4000 evaluations instead of 20000.
DEFAULT_STRIDE = 5
DEFAULT_WINDOW_S = STEADY_WINDOW_S
#: Start of the "after the t = 3 s transient" sample set [s].
AFTER_TRANSIENT_S = 3.5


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
        return json_safe(self)


def _max_or_nan(x: np.ndarray) -> float:
    return float(np.max(x)) if x.size else math.nan


def _min_or_nan(x: np.ndarray) -> float:
    return float(np.min(x)) if x.size else math.nan


#: The time series a stability check reads.
REQUIRED_SIGNALS = ("t", "q", "v", "s", "Z", "r", "k", "tau_cmd", "tau_applied")


def _check_inputs(ts: dict[str, np.ndarray], config: Config, stride: int, epsilon: float) -> None:
    """Raise unless ``config`` is an LTASMC run, the options are valid and ``ts`` has every signal needed."""
    if config.controller not in LEAKAGE_CONTROLLERS:
        raise ValueError(
            f"stability_report checks the LTASMC proof (leakage law (34)); controller {config.controller!r} "
            f"is not one of {LEAKAGE_CONTROLLERS}"
        )
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    if not 0.0 < epsilon < 1.0:
        raise ValueError(f"epsilon must be in (0, 1), got {epsilon}")
    missing = [key for key in REQUIRED_SIGNALS if key not in ts]
    if missing:
        raise KeyError(f"the time series lacks {missing} (is this an LTASMC run with the current logger?)")


@dataclass(frozen=True)
class _Aligned:
    """The signals of one run on a common grid of N samples, r shifted by ``lag`` samples (module docstring,
    "Timing of the logs")."""

    lag: int
    t: np.ndarray
    r: np.ndarray
    k: np.ndarray
    q: np.ndarray
    v: np.ndarray
    s: np.ndarray
    Z: np.ndarray
    tau_cmd: np.ndarray
    tau_applied: np.ndarray


def _align(ts: dict[str, np.ndarray], r_lag_samples: int) -> _Aligned:
    """Re-align the logged r with the other signals (r(t_j) = r_log[j + lag]); the last lag samples drop out."""
    L = int(r_lag_samples)
    N = len(ts["t"]) - L
    if N < 3:
        raise ValueError(f"need at least {3 + L} samples, got {len(ts['t'])}")
    r = np.asarray(ts["r"], dtype=float)[L : L + N]
    k = np.asarray(ts["k"], dtype=float)[:N]
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(k))):
        raise ValueError("r or k is not finite (a controller without a sliding variable?)")
    rest = {key: np.asarray(ts[key], dtype=float)[:N] for key in ("t", "q", "v", "s", "Z", "tau_cmd", "tau_applied")}
    return _Aligned(lag=L, r=r, k=k, **rest)


@dataclass(frozen=True)
class _ModelAlongRun:
    """The true arm model evaluated at the samples ``idx`` of the run (every stride-th and the last)."""

    idx: np.ndarray
    #: Smallest and largest nonzero eigenvalue of M̄, and the fraction ‖(I − U Uᵀ) r‖ / ‖r‖ of r outside
    #: range(J_s), at each evaluated sample.
    lam_min: np.ndarray
    lam_max: np.ndarray
    out_of_range: np.ndarray
    #: J_s M⁻¹ (m × joints) at each evaluated sample.
    G: np.ndarray

    def nearest(self, n: int) -> np.ndarray:
        """For each of the samples 0 … n − 1, the index (into ``idx``) of the nearest evaluated sample."""
        j_all = np.arange(n)
        last = len(self.idx) - 1
        nearest = np.clip(np.searchsorted(self.idx, j_all), 0, last)
        before = np.clip(nearest - 1, 0, last)
        return np.where(np.abs(self.idx[before] - j_all) < np.abs(self.idx[nearest] - j_all), before, nearest)


def _evaluate_model(model: ArmModel, run: _Aligned, stride: int) -> _ModelAlongRun:
    """M̄'s spectrum on range(J_s), r's part outside it, and J_s M⁻¹ at every stride-th sample and the last."""
    N = len(run.t)
    idx = np.arange(0, N, stride)
    if idx[-1] != N - 1:
        idx = np.append(idx, N - 1)
    n_eval = len(idx)
    lam_min = np.empty(n_eval)
    lam_max = np.empty(n_eval)
    out_of_range = np.empty(n_eval)
    G = np.empty((n_eval, run.r.shape[1], run.q.shape[1]))
    for a, j in enumerate(idx):
        fd = model.evaluate(run.q[j], run.v[j], run.s[j], run.Z[j])
        eig, U = mbar_on_range(fd.J_s, fd.M)
        lam_min[a], lam_max[a] = eig[0], eig[-1]
        nr = np.linalg.norm(run.r[j])
        out_of_range[a] = np.linalg.norm(run.r[j] - U @ (U.T @ run.r[j])) / nr if nr > 0 else 0.0
        G[a] = np.linalg.solve(fd.M, fd.J_s.T).T
    return _ModelAlongRun(idx, lam_min, lam_max, out_of_range, G)


@dataclass(frozen=True)
class _SampleSets:
    """The sets of samples the bound is checked on, as masks, and the known discontinuities inside the run."""

    discontinuities: np.ndarray
    in_window: np.ndarray
    #: "run", "after_transient", "window" (each without the discontinuities' neighbourhoods) and
    #: "near_discontinuities".
    masks: dict[str, np.ndarray]


def _sample_sets(
    t: np.ndarray,
    config: Config,
    window: tuple[float, float],
    after_transient_s: float,
    discontinuities_s: Sequence[float] | None,
    halfwidth_s: float,
) -> _SampleSets:
    """The sample sets; ``discontinuities_s`` defaults to the reference's switch times (hold end, force start)."""
    if discontinuities_s is None:
        tr = config.trajectory
        discontinuities_s = sorted({float(tr.hold_end_s), float(tr.force_start_s)})
    disc = np.asarray([d for d in discontinuities_s if t[0] <= d <= t[-1]], dtype=float)
    near = np.zeros(len(t), dtype=bool)
    for d in disc:
        near |= np.abs(t - d) <= halfwidth_s
    in_window = (t >= window[0]) & (t <= window[1])
    masks = {
        "run": ~near,
        "after_transient": ~near & (t >= after_transient_s),
        "window": ~near & in_window,
        "near_discontinuities": near,
    }
    return _SampleSets(disc, in_window, masks)


def _injected_disturbance_effect(run: _Aligned, config: Config, along: _ModelAlongRun) -> np.ndarray:
    """|γ| = |J_s M⁻¹ τ_d| per sample and feature (N, m), with J_s M⁻¹ of the nearest evaluated sample."""
    sat = config.saturation
    tau_d = disturbance_torque(run.tau_cmd, run.tau_applied, sat.tau_min_Nm, sat.tau_max_Nm, sat.enabled)
    return np.abs(np.einsum("nij,nj->ni", along.G[along.nearest(len(run.t))], tau_d))


def _k_bar(
    k_bar: np.ndarray | Sequence[float] | float | None, abs_gamma: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, str]:
    """k̄ (m,), the time each k̄_i was reached, and its source: the given k̄, else max_t |γ| over the run."""
    m = abs_gamma.shape[1]
    if k_bar is not None:
        return np.broadcast_to(np.asarray(k_bar, dtype=float), (m,)).copy(), np.full(m, math.nan), "given"
    kb = np.max(abs_gamma, axis=0)
    t_kb = np.where(kb > 0, t[np.argmax(abs_gamma, axis=0)], math.nan)
    return kb, np.asarray(t_kb, dtype=float), "injected_disturbance"


def _window_max(x: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Column-wise max of x over the rows of ``mask`` (NaN if none)."""
    return np.max(x[mask], axis=0) if mask.any() else np.full(x.shape[1], math.nan)


def _residual_k_bar(run: _Aligned, phi: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """max over ``mask`` of |ṙ + K sgn r + Φ r| per feature: everything that drives r besides the law (NaN if
    no sample of ``mask`` has a finite residual)."""
    residual = np.abs(central_difference(run.t, run.r) + run.k * np.sign(run.r) + phi * run.r)
    return _window_max(residual, mask & np.all(np.isfinite(residual), axis=1))


def _bound_checks(
    t: np.ndarray,
    V: np.ndarray,
    theta: np.ndarray | float,
    zeta: float,
    masks: dict[str, np.ndarray],
    rtol: float,
    n_worst: int,
) -> dict[str, BoundCheck]:
    """V̇ + ΘV ≤ ζ on each sample set, V̇ by central differences."""
    V_dot = central_difference(t, V)
    return {
        name: check_bound(t, V, V_dot, theta, zeta, mask, name, rtol=rtol, n_worst=n_worst)
        for name, mask in masks.items()
    }


def _residual_check(
    run: _Aligned, k_bar_res: np.ndarray, theta_c: float, zeta_res: float, mask: np.ndarray, rtol: float, n_worst: int
) -> BoundCheck:
    """V̇ + Θ_c V ≤ ζ_res over ``mask`` (the window), with the residual k̄ in V and in ζ."""
    V_res = lyapunov_function(run.r, run.k, k_bar_res)
    V_dot = central_difference(run.t, V_res)
    name = "window_residual_k_bar"
    return check_bound(run.t, V_res, V_dot, theta_c, zeta_res, mask, name, rtol=rtol, n_worst=n_worst)


def _window_bounds(
    run: _Aligned,
    along: _ModelAlongRun,
    in_window: np.ndarray,
    theta_eval: np.ndarray,
    theta_c: float,
    zeta: float,
    zeta_res: float,
    V: np.ndarray,
    epsilon: float,
) -> dict[str, float]:
    """The ultimate bounds (40) and (49) over the window, beside what was observed there (fields of
    :class:`StabilityReport`).  ``zeta_res``: ζ of the residual k̄ (NaN if there is none)."""
    ew = in_window[along.idx]
    theta_min_w = _min_or_nan(theta_eval[ew])
    lam_theta_min_w = _min_or_nan((along.lam_min * theta_eval)[ew])
    r_w = run.r[in_window]
    return {
        "lam_min_mbar_window": _min_or_nan(along.lam_min[ew]),
        "lam_max_mbar_window": _max_or_nan(along.lam_max[ew]),
        "lam_min_theta_min_window": lam_theta_min_w,
        "V_bound_eq40": float(zeta / (theta_min_w * (1.0 - epsilon)) if theta_min_w > 0 else math.nan),
        "V_bound_consistent": zeta / (theta_c * (1.0 - epsilon)),
        "V_max_window": _max_or_nan(V[in_window]),
        "r_bound_eq49": sliding_variable_bound(zeta, lam_theta_min_w, epsilon) if ew.any() else math.nan,
        "r_bound_consistent": sliding_variable_bound(zeta, theta_c, epsilon),
        "r_bound_consistent_residual": (
            math.nan if math.isnan(zeta_res) else sliding_variable_bound(zeta_res, theta_c, epsilon)
        ),
        "max_abs_r_window": _max_or_nan(np.abs(r_w)),
        "max_norm_r_window": _max_or_nan(np.linalg.norm(r_w, axis=1)),
        "max_r_out_of_range_fraction_window": _max_or_nan(along.out_of_range[ew]),
    }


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

    ``ts`` needs t, q, v, s, Z, r, k, tau_cmd, tau_applied (see :mod:`drake_vsadmit.running.simulate`).  ``stride``:
    evaluate the arm model every stride-th sample (≈ 0.1 ms each; the default makes a 20 s run at 1 kHz take
    about half a second).  ``k_bar``: Assumption 1's bound, given explicitly (scalar or per feature) instead
    of the lower estimate max_t |J_s M⁻¹ τ_d|.  ``discontinuities_s``: default the reference switch times
    ``trajectory.hold_end_s`` and ``trajectory.force_start_s``.  ``model``: an :class:`ArmModel` with the
    true inertia to reuse (default: built from ``config`` with inertia_uncertainty = 0).
    """
    _check_inputs(ts, config, stride, epsilon)
    run = _align(ts, r_lag_samples)
    phi = np.asarray(config.ltasmc.phi, dtype=float)
    mu = np.asarray(config.ltasmc.mu, dtype=float)
    if model is None:
        model = ArmModel.from_config(config, inertia_uncertainty=0.0)
    along = _evaluate_model(model, run, stride)
    sets = _sample_sets(run.t, config, window, after_transient_s, discontinuities_s, discontinuity_halfwidth_s)
    abs_gamma = _injected_disturbance_effect(run, config, along)
    kb, t_kb, source = _k_bar(k_bar, abs_gamma, run.t)
    zeta = zeta_of(kb, mu)
    kb_res = _residual_k_bar(run, phi, sets.masks["window"])
    zeta_res = zeta_of(kb_res, mu)
    # V and Θ on the sample grid: Θ(t) interpolated between the evaluated samples; Θ_c is constant.
    V = lyapunov_function(run.r, run.k, kb)
    theta_eval = theta_paper(phi, mu, along.lam_max)
    theta = np.interp(run.t, run.t[along.idx], theta_eval)
    theta_c = theta_consistent(phi, mu)
    return StabilityReport(
        window_s=(float(window[0]), float(window[1])),
        stride=int(stride),
        n_model_evaluations=len(along.idx),
        epsilon=float(epsilon),
        r_lag_samples=run.lag,
        k_bar=kb,
        k_bar_source=source,
        t_k_bar_s=t_kb,
        zeta=zeta,
        k_bar_injected_window=_window_max(abs_gamma, sets.in_window),
        k_bar_residual_window=kb_res,
        zeta_residual_window=zeta_res,
        theta_paper_min=float(np.min(theta_eval)),
        theta_paper_max=float(np.max(theta_eval)),
        theta_consistent=theta_c,
        **_window_bounds(run, along, sets.in_window, theta_eval, theta_c, zeta, zeta_res, V, epsilon),
        discontinuities_s=sets.discontinuities,
        discontinuity_halfwidth_s=float(discontinuity_halfwidth_s),
        checks=_bound_checks(run.t, V, theta, zeta, sets.masks, rtol, n_worst),
        checks_consistent=_bound_checks(run.t, V, theta_c, zeta, sets.masks, rtol, n_worst),
        check_residual_window=_residual_check(run, kb_res, theta_c, zeta_res, sets.masks["window"], rtol, n_worst),
    )
