"""The blocks' per-tick laws in numpy: one home for each formula that a compiled kernel mirrors.

The blocks of :mod:`drake_vsadmit.systems` call these through :mod:`drake_vsadmit.model.kernels` (compiled, or
:mod:`drake_vsadmit.model.reference_kernels`, which is composed of these functions); tests check them against
first principles and check the compiled kernels against them to the last bit.  The camera's and the path's
formulas live in :mod:`drake_vsadmit.geometry`.  The packed parameter layouts the kernels read are declared here
too (:data:`PATH_LAYOUT`, ...), once for both forms.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from pydrake.multibody.math import SpatialAcceleration

from drake_vsadmit.config import ASMC_LAWS
from drake_vsadmit.model.feature_space import feature_space_pinv_solve

if TYPE_CHECKING:
    from drake_vsadmit.config import TrajectoryConfig


@dataclass
class FeatureDynamics:
    """Everything a feature-space controller needs at one instant (joint space n, features m = 2N).

    M is the model's (possibly perturbed) inertia [kg m²]; Cv the Coriolis/centrifugal term C(q, v) v
    [Nm]; tau_g the generalized gravity force (Drake's sign: M v̇ + C v = tau + tau_g); J_s the feature
    Jacobian (m x n, px/rad) so that ṡ = J_s q̇; Jdot_s_v = J̇_s q̇ (px/s²); J_tip the translational
    Jacobian of the contact point (3 x n); s_dot = J_s q̇.
    """

    M: np.ndarray
    Cv: np.ndarray
    tau_g: np.ndarray
    J_s: np.ndarray
    Jdot_s_v: np.ndarray
    J_tip: np.ndarray
    s_dot: np.ndarray


class Layout:
    """Named rows (or entries) of a packed float array: name -> (offset, size).  The compiled kernels take their
    offsets from here when they are loaded, so that the packing exists once."""

    def __init__(self, *fields: str | tuple[str, int]):
        self.offsets: dict[str, int] = {}
        self.sizes: dict[str, int] = {}
        offset = 0
        for f in fields:
            name, size = (f, 1) if isinstance(f, str) else f
            self.offsets[name], self.sizes[name] = offset, size
            offset += size
        self.size = offset

    def __getitem__(self, name: str) -> slice:
        o = self.offsets[name]
        return slice(o, o + self.sizes[name])

    def pack(self, **values) -> np.ndarray:
        """The fields concatenated in the declared order (a flat array of :attr:`size` entries)."""
        self._check(values)
        return np.concatenate([np.atleast_1d(np.asarray(values[n], dtype=float)) for n in self.offsets])

    def stack(self, **rows) -> np.ndarray:
        """Per-feature vectors as the rows of a (size, m) row-major array (a layout of one-entry fields)."""
        self._check(rows)
        return np.ascontiguousarray(np.vstack([np.asarray(rows[n], dtype=float) for n in self.offsets]))

    def _check(self, values: dict) -> None:
        if set(values) != set(self.offsets):
            raise ValueError(f"Layout: fields {sorted(values)} given, {list(self.offsets)} needed")


#: The desired path's parameters (``desired_tool_position``): the fields of TrajectoryConfig it reads, in order.
PATH_LAYOUT = Layout(
    "hold_end_s", "approach_end_s", "approach_cubic_m_per_s3", ("approach_target_W_m", 3), "circle_radius_m",
    "circle_rate_rad_per_s", ("circle_center_W_m", 3),
)  # fmt: skip
#: The sliding-mode law's per-feature constants (``sliding_mode_law``): rows of an (5, m) array.
SLIDING_LAYOUT = Layout("lam", "phi", "h1", "h2", "a")
#: The adaptive gain's per-feature constants (``update_gain``): e^{-μT}, (1 - e^{-μT})/μ and a, rows of (3, m).
GAIN_LAYOUT = Layout("decay", "leak_gain", "a")
#: The auxiliary dynamics' transition (``adm_advance``): rows of (6, m), see :func:`adm_advance`.
ADM_LAYOUT = Layout("a1", "c12", "g1", "a2", "g2", "minus_h1")
#: The admittance's state (``admittance_step``): [e_p, ė_p, ∫e_f, mean ë_p over the last period].
ADMITTANCE_LAYOUT = Layout("e", "e_dot", "integral", "e_ddot")

#: The sliding-mode controllers' adaptive laws: LTASMC's leakage law (34) and the ASMC baseline's.
ADAPTIVE_LAWS = ("leakage", *ASMC_LAWS)
#: The codes of ADAPTIVE_LAWS that the compiled kernels take.
LAW_CODES = {name: i for i, name in enumerate(ADAPTIVE_LAWS)}
LAW_LEAKAGE, LAW_INTEGRAL, LAW_STATIC = (LAW_CODES[n] for n in ADAPTIVE_LAWS)


def pack_path(cfg: TrajectoryConfig) -> np.ndarray:
    """The parameters of the desired path in :data:`PATH_LAYOUT`."""
    return PATH_LAYOUT.pack(**{name: getattr(cfg, name) for name in PATH_LAYOUT.offsets})


# ----------------------------------------------------------------------------------------------------------
# The sliding-mode controllers (LTASMC, ASMC) and the computed torque


def sliding_variable(
    e_sf: np.ndarray, e_sf_dot: np.ndarray, xi1: np.ndarray, xi1_dot: np.ndarray, lam: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """e_c = e_sf - ξ′₁ (29), ė_c, and r = ė_c + Λ e_c (30)."""
    e_c = e_sf - xi1
    e_c_dot = e_sf_dot - xi1_dot
    return e_c, e_c_dot, e_c_dot + lam * e_c


def feature_acceleration_command(
    s_r_ddot: np.ndarray,
    xi1_dot: np.ndarray,
    xi2: np.ndarray,
    e_c_dot: np.ndarray,
    r: np.ndarray,
    k: np.ndarray,
    lam: np.ndarray,
    phi: np.ndarray,
    h1: np.ndarray,
    h2: np.ndarray,
) -> np.ndarray:
    """v = s̈_r - Ĥ₁ ξ̇′₁ - Ĥ₂ ξ′₂ - Λ ė_c - K sgn(r) - Φ r (px/s²): (32)-(33) divided by M̄."""
    return s_r_ddot - h1 * xi1_dot - h2 * xi2 - lam * e_c_dot - k * np.sign(r) - phi * r


def gains_in_use(k: np.ndarray, r: np.ndarray, law: str, a: np.ndarray) -> np.ndarray:
    """The gains K of (33) this tick: the adaptive state k, or a |r| for the static law (eq. 55)."""
    return a * np.abs(r) if law == "static" else k


def joint_torque(
    M: np.ndarray, qdd: np.ndarray, Cv: np.ndarray, tau_g: np.ndarray, J_tip: np.ndarray, n_W: np.ndarray, F_n: float
) -> np.ndarray:
    """τ = M q̈ + C q̇ - g - J_tipᵀ (F_n n) [Nm]: the torque that gives q̈ with the measured normal force F_n [N]
    (the plane pushes the tool with +F_n n, eq. (1)'s F_e = -F_n n; Drake's sign of g, tau_g)."""
    return M @ qdd + Cv - tau_g - J_tip.T @ (F_n * n_W)


def computed_torque(fd: FeatureDynamics, v_cmd: np.ndarray, F_n: float, n_W: np.ndarray) -> np.ndarray:
    """τ = M J_s⁺ (v - J̇_s q̇) + C q̇ + g + Jᵀ F_e: (32)-(35) with τ = J_sᵀ τ̄
    (docs/modelling.md, 'Computed-torque form').

    J_s⁺ b by :func:`feature_space_pinv_solve` (a solve of the normal equations for n <= 6 joints, the
    minimum-norm solution for redundant arms), then :func:`joint_torque`.
    """
    qdd = feature_space_pinv_solve(fd.J_s, v_cmd - fd.Jdot_s_v)
    return joint_torque(fd.M, qdd, fd.Cv, fd.tau_g, fd.J_tip, n_W, F_n)


def gain_constants(mu: np.ndarray, a: np.ndarray, period_s: float) -> np.ndarray:
    """The per-feature constants of :func:`update_gain` in :data:`GAIN_LAYOUT`."""
    return GAIN_LAYOUT.stack(decay=np.exp(-mu * period_s), leak_gain=(-np.expm1(-mu * period_s)) / mu, a=a)


def update_gain(k: np.ndarray, r: np.ndarray, law: str, mu: np.ndarray, a: np.ndarray, period_s: float) -> np.ndarray:
    """Adaptive gain after one period with |r| held.

    leakage (34): k̇ = |r| - μ k, exact: k⁺ = e^{-μT} k + (1 - e^{-μT}) |r| / μ;
    integral (the conventional law, docs/modelling.md, 'ASMC'): k̇ = a |r|, k⁺ = k + a |r| T;
    static (eq. 55 read literally): k = a |r|.
    """
    if law not in ADAPTIVE_LAWS:
        raise ValueError(f"unknown adaptive law {law!r}; allowed: {ADAPTIVE_LAWS}")
    return update_gain_packed(k, r, LAW_CODES[law], gain_constants(mu, a, period_s), period_s)


def update_gain_packed(k: np.ndarray, r: np.ndarray, law_code: int, G: np.ndarray, period_s: float) -> np.ndarray:
    """:func:`update_gain` with its constants G packed (:func:`gain_constants`): the form the kernel takes."""
    ar = np.abs(r)
    g = GAIN_LAYOUT.offsets
    if law_code == LAW_LEAKAGE:
        return G[g["decay"]] * k + G[g["leak_gain"]] * ar
    if law_code == LAW_INTEGRAL:
        return k + G[g["a"]] * ar * period_s
    return G[g["a"]] * ar


def pvfc_feature_acceleration(
    s: np.ndarray, s_d: np.ndarray, s_d_dot: np.ndarray, s_d_ddot: np.ndarray, s_dot: np.ndarray, K_dv: float,
    K_pv: float,
) -> np.ndarray:  # fmt: skip
    """PVFC's feature-space PD (eq. 56): a_vision = s̈_d - K_dv (ṡ - ṡ_d) - K_pv (s - s_d) (px/s²)."""
    return s_d_ddot - K_dv * (s_dot - s_d_dot) - K_pv * (s - s_d)


def pvfc_torque(
    M: np.ndarray,
    Cv: np.ndarray,
    tau_g: np.ndarray,
    J_s: np.ndarray,
    Jdot_s_v: np.ndarray,
    J_tool: np.ndarray,
    J_tip: np.ndarray,
    n_W: np.ndarray,
    a_vision: np.ndarray,
    a_force: float,
    F_n: float,
) -> np.ndarray:
    """τ = τ₀ + τ₁ + τ₂ of eq. (57) in joint space.

    τ₀ = J_sᵀ(C̄ ṡ + ḡ + J̄ᵀF_e) = -M J_s⁺ J̇_s q̇ + C q̇ + g + Jᵀ F_e (J_sᵀ J_s⁺ᵀ = I; M J̇_s⁺ ṡ =
    -M J_s⁺ J̇_s q̇), τ₁ = M̂ J_s⁺ a_vision, τ₂ = -M̂ J⁺ [a_force n; 0] with J the tool's spatial Jacobian
    ([translational; rotational] rows, 6 x n) and the force "acceleration" a_force = K_pf e_f + K_if ∫e_f
    along the plane normal n, as the paper writes it (units of m/s² per the gains).  Here M is the
    controller's M̂ throughout (the paper's M and M̂ in τ₀, τ₁ coincide for the model the controller has).
    """
    qdd_vision = feature_space_pinv_solve(J_s, a_vision - Jdot_s_v)
    qdd_force = np.linalg.lstsq(J_tool, force_acceleration_wrench(a_force, n_W), rcond=None)[0]
    return joint_torque(M, qdd_vision - qdd_force, Cv, tau_g, J_tip, n_W, F_n)


def force_acceleration_wrench(a_force: float, n_W: np.ndarray) -> np.ndarray:
    """[a_force n; 0]: PVFC's force "acceleration" as a spatial one ([translational; rotational])."""
    return np.concatenate((a_force * n_W, np.zeros(3)))


# ----------------------------------------------------------------------------------------------------------
# Sensors, the auxiliary dynamics, the saturation, the admittance


def saturate(tau: np.ndarray, tau_min: np.ndarray, tau_max: np.ndarray) -> np.ndarray:
    """sat(τ) of eq. (2), per joint (NaN stays NaN)."""
    return np.minimum(np.maximum(tau, tau_min), tau_max)


def disturbed(sat_tau: np.ndarray, fraction: float, w: np.ndarray) -> np.ndarray:
    """sat(τ) + τ_d with τ_d = fraction |sat(τ)| w (eq. 1's unknown disturbance; w the tick's draws)."""
    return sat_tau + fraction * np.abs(sat_tau) * w if fraction > 0.0 else sat_tau


def contact_force_W(
    R_WT: np.ndarray,
    f_reaction_T: np.ndarray,
    p_TTcm_T: np.ndarray,
    w_WT: np.ndarray,
    A_WT: SpatialAcceleration,
    mass_kg: float,
    g_W: np.ndarray,
) -> np.ndarray:
    """f_contact = m (a_WTcm - g) - R_WT f_reaction [N, world]: the weld's reaction on the tool (force part, in the
    tool frame T) less the tool's own weight and inertia (centre of mass at p_TTcm_T)."""
    f_reaction_W = R_WT @ f_reaction_T
    p_TTcm_W = R_WT @ p_TTcm_T
    a_WTcm = A_WT.Shift(p_TTcm_W, w_WT).translational()
    return mass_kg * (a_WTcm - g_W) - f_reaction_W


def contact_normal_force(
    R_WT: np.ndarray,
    f_reaction_T: np.ndarray,
    p_TTcm_T: np.ndarray,
    w_WT: np.ndarray,
    A_WT: SpatialAcceleration,
    mass_kg: float,
    g_W: np.ndarray,
    n_W: np.ndarray,
) -> float:
    """n · f_contact [N] (:func:`contact_force_W`): what the sensor measures."""
    return float(n_W @ contact_force_W(R_WT, f_reaction_T, p_TTcm_T, w_WT, A_WT, mass_kg, g_W))


def feature_acceleration_loss(G: np.ndarray, delta_tau: np.ndarray) -> np.ndarray:
    """Δr = J_s M̂⁻¹ Δτ (m, px/s²) with G = J_s M̂⁻¹ (m x n): eq. 23, zero without saturation."""
    if not np.any(delta_tau):
        return np.zeros(G.shape[0])
    return G @ delta_tau


def adm_advance(xi: np.ndarray, delta_tau: np.ndarray, G: np.ndarray, T: np.ndarray) -> np.ndarray:
    """The auxiliary state one period on: rows ξ′₁⁺, ξ′₂⁺ and ξ̇′₁⁺ = -Ĥ₁ ξ′₁⁺ + ξ′₂⁺ (eqs. 24, 27), shape (3, m).

    ξ = [ξ′₁; ξ′₂] (2m), G = J_s M̂⁻¹ (m x n), T the transition in :data:`ADM_LAYOUT`: ξ′₁⁺ = a1 ξ′₁ + c12 ξ′₂
    + g1 Δr, ξ′₂⁺ = a2 ξ′₂ + g2 Δr (AuxiliaryDynamics' exact zero-order hold).
    """
    m = T.shape[1]
    x1, x2 = xi[:m], xi[m:]
    dr = feature_acceleration_loss(G, delta_tau)
    o = ADM_LAYOUT.offsets
    x1n = T[o["a1"]] * x1 + T[o["c12"]] * x2 + T[o["g1"]] * dr
    x2n = T[o["a2"]] * x2 + T[o["g2"]] * dr
    return np.vstack((x1n, x2n, T[o["minus_h1"]] * x1n + x2n))


def admittance_update(
    Ad: np.ndarray, Bd: np.ndarray, x: np.ndarray, e_f: float, k_p: float, k_j: float, period_s: float
) -> np.ndarray:
    """The admittance one period on (:data:`ADMITTANCE_LAYOUT`): [e, ė]⁺ = Ad [e, ė] + Bd u with u = k_p e_f +
    k_j ∫e_f held, ∫e_f += e_f T and the period's mean ë = (ė⁺ - ė) / T."""
    o = ADMITTANCE_LAYOUT.offsets
    e, ed, integral = x[o["e"]], x[o["e_dot"]], x[o["integral"]]
    u = k_p * e_f + k_j * integral
    y = Ad @ np.array([e, ed]) + Bd * u
    out = np.empty(ADMITTANCE_LAYOUT.size)
    out[o["e"]], out[o["e_dot"]] = y[0], y[1]
    out[o["integral"]] = integral + e_f * period_s
    out[o["e_ddot"]] = (y[1] - ed) / period_s
    return out
