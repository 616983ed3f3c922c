"""What the controller follows: the desired tool path and force command, and the vision-admittance reference
that turns the force error into a reference in image-feature space.  Each dataclass validates its own fields."""

import math
import sys
from dataclasses import dataclass, field

from drake_vsadmit.config.checks import finite, nonnegative, positive, require, vector

#: How the admittance's pose correction becomes a feature reference (admittance.feature_mapping).
FEATURE_MAPPINGS = ("exact", "first_order")

#: Relative rounding of a float64 number: the resolution the admittance's ZOH transition is computed to.
FLOAT_EPS = sys.float_info.epsilon


def admittance_transition_resolution(
    inertia_kg: float, damping_N_s_per_m: float, stiffness_N_per_m: float, period_s: float
) -> tuple[float, float]:
    """(decay, rounding) of the exact ZOH transition of B ë + D ė + K e = u over one period T.

    With α = D/(2B) and ω_n = √(K/B), the continuous matrix A = [[0, 1], [−ω_n², −2α]] has, in the balanced
    coordinates (ω_n e, ė), the size ‖A T‖ = T max(ω_n, 2α): ω_n T is the rotation per sample of an underdamped
    admittance, 2αT the decay exponent of its fast mode.  The transition e^{AT} is known in float64 only to
    ``rounding`` = ε max(1, ‖A T‖) (the sine and cosine of a rotation of ω_n T rad carry an absolute error
    ε ω_n T, and the matrix exponential's scaling and squaring amplify by the same factor).  ``decay`` is how
    much the slowest mode shrinks per sample, 1 − e^{−σT} with σ = α (underdamped) or the slow real root
    ω_n² / (α + √(α² − ω_n²)).  The computed transition means something only while decay > rounding: beyond,
    rounding alone decides whether the admittance decays or grows (docs/modelling.md, 'Discretisation').
    """
    B, D, K, T = float(inertia_kg), float(damping_N_s_per_m), float(stiffness_N_per_m), float(period_s)
    alpha, w2 = D / (2.0 * B), K / B
    if w2 > alpha * alpha:
        sigma = alpha
    else:  # the stable form of α − √(α² − ω_n²), exact where ω_n ≪ α
        sigma = w2 / (alpha + math.sqrt(alpha * alpha - w2))
    size = T * max(math.sqrt(w2), 2.0 * alpha)
    return -math.expm1(-sigma * T), FLOAT_EPS * max(1.0, size)


def admittance_stiffness_range(
    inertia_kg: float, damping_N_s_per_m: float, period_s: float
) -> tuple[float, float] | None:
    """The stiffnesses K [N/m] with decay > rounding in :func:`admittance_transition_resolution` (open
    interval), or None if no stiffness has it for this inertia, damping and period.

    Below K_min the slow mode's decay σT ≈ K T/D drops under the rounding r₀ = ε max(1, 2αT): σ₀ = −ln(1 − r₀)/T
    and K_min = B (2ασ₀ − σ₀²).  Above K_max the rotation's rounding ε ω_n T exceeds the underdamped decay
    d = 1 − e^{−αT}: K_max = B (d / (ε T))².  Both exist iff d > r₀.
    """
    B, D, T = float(inertia_kg), float(damping_N_s_per_m), float(period_s)
    alpha = D / (2.0 * B)
    r0 = FLOAT_EPS * max(1.0, 2.0 * alpha * T)
    d = -math.expm1(-alpha * T)
    if not d > r0:
        return None
    sigma0 = -math.log1p(-r0) / T
    return B * (2.0 * alpha * sigma0 - sigma0 * sigma0), B * (d / (FLOAT_EPS * T)) ** 2


@dataclass
class TrajectoryConfig:
    """Desired tool-tip path p_d(t) (eqs. 52-53) and force command F_d(t) (Section 5.2)."""

    #: End of the approach (eq. 52) [s]; p_d then holds until hold_end_s.
    approach_end_s: float = 2.0
    hold_end_s: float = 3.0
    #: Approach target [m]; eq. 52 adds approach_cubic_m_per_s3 * (approach_end_s - t)^3 to z.
    approach_target_W_m: list[float] = field(default_factory=lambda: [0.3, 0.05, 0.4005])
    approach_cubic_m_per_s3: float = 1.0 / 80.0
    #: Circle of eq. 53: centre [m], radius [m], angular rate [rad/s]; x = cx + R sin(w (t - t_h)),
    #: y = cy + R cos(w (t - t_h)), z = cz.
    circle_center_W_m: list[float] = field(default_factory=lambda: [0.3, 0.0, 0.4])
    circle_radius_m: float = 0.05
    circle_rate_rad_per_s: float = 0.5
    #: Force command [N], switched on at force_start_s (docs/modelling.md, 'The t = 3 s switch').
    force_N: float = 10.0
    force_start_s: float = 3.0

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        positive("trajectory.approach_end_s", self.approach_end_s)
        require(
            finite(self.hold_end_s) and self.hold_end_s >= self.approach_end_s,
            "trajectory.hold_end_s",
            self.hold_end_s,
            "a number >= trajectory.approach_end_s",
        )
        vector("trajectory.approach_target_W_m", self.approach_target_W_m, 3)
        require(
            finite(self.approach_cubic_m_per_s3),
            "trajectory.approach_cubic_m_per_s3",
            self.approach_cubic_m_per_s3,
            "a finite number",
        )
        vector("trajectory.circle_center_W_m", self.circle_center_W_m, 3)
        nonnegative("trajectory.circle_radius_m", self.circle_radius_m)
        require(
            finite(self.circle_rate_rad_per_s),
            "trajectory.circle_rate_rad_per_s",
            self.circle_rate_rad_per_s,
            "a finite number",
        )
        nonnegative("trajectory.force_N", self.force_N)
        nonnegative("trajectory.force_start_s", self.force_start_s)


@dataclass
class AdmittanceConfig:
    """Vision-admittance reference (eqs. 18-22 as decided in docs/modelling.md, 'Vision-admittance reference').

    Along the surface normal: B_a ë_p + D_a ė_p + K_a e_p = k_p e_f + k_j ∫ e_f, with K_a = K_e / rho.
    rho = 1 is the paper's literal stiffness (admittance = environment, K_a = K_e); the default rho = 200 is
    calibrated to the paper's force convergence (time constant (1/rho + k_p)/k_j = 0.31 s, 0.27 s with D_a).
    D_a and B_a are not the environment's D_e = 0.57 and B_e = 0.001: with those the closed force loop has
    poles at -283 ± 410j rad/s, which the 1 kHz sampled loop with its 2-3 ms of latency cannot follow (it bounces
    off the surface); D_a = 10, B_a = 0.1 put them at -61, -35 and -3.7 rad/s (docs/modelling.md).
    The literal D_e, B_e remain available through these two fields.
    """

    rho: float = 200.0
    #: The controller's model of the environment stiffness K_e [N/m]: K_a = model_stiffness_N_per_m / rho.  The
    #: paper's K_e = 1e4, the same as surface.stiffness_N_per_m by default; set apart, a study changes the surface
    #: and keeps the controller's model (a stiffness mismatch).
    model_stiffness_N_per_m: float = 1.0e4
    damping_N_s_per_m: float = 10.0
    inertia_kg: float = 0.1
    k_p: float = 0.02
    k_j: float = 0.08
    #: "exact": project the reference tool pose p_d + e_p; "first_order": e_s = L_s e_p (paper's reading).
    feature_mapping: str = "exact"
    sample_period_s: float = 1e-3

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        positive("admittance.rho", self.rho)
        positive("admittance.model_stiffness_N_per_m", self.model_stiffness_N_per_m)
        positive("admittance.damping_N_s_per_m", self.damping_N_s_per_m)
        positive("admittance.inertia_kg", self.inertia_kg)
        nonnegative("admittance.k_p", self.k_p)
        nonnegative("admittance.k_j", self.k_j)
        require(
            self.feature_mapping in FEATURE_MAPPINGS,
            "admittance.feature_mapping",
            self.feature_mapping,
            " or ".join(map(repr, FEATURE_MAPPINGS)),
        )
        positive("admittance.sample_period_s", self.sample_period_s)
        self._validate_transition()

    def _validate_transition(self) -> None:
        """K_a = K_e / rho and the other gains must leave the ZOH transition meaningful
        (:func:`admittance_transition_resolution`): name rho with its range, or the damping if no rho would do."""
        B, D, T = self.inertia_kg, self.damping_N_s_per_m, self.sample_period_s
        decay, rounding = admittance_transition_resolution(B, D, self.model_stiffness_N_per_m / self.rho, T)
        if decay > rounding:
            return
        where = (
            f"with inertia_kg = {B:g}, damping_N_s_per_m = {D:g}, sample_period_s = {T:g} (the ZOH transition's "
            f"decay per sample must exceed its float64 rounding; docs/modelling.md, 'Discretisation')"
        )
        stiffness = admittance_stiffness_range(B, D, T)
        if stiffness is None:  # d = 1 - e^(-DT/2B) > eps max(1, DT/B) holds for 2 B eps / T < D < B / (eps T)
            allowed = f"between {2.0 * B * FLOAT_EPS / T:.3g} and {B / (FLOAT_EPS * T):.3g} N s/m {where}"
            require(False, "admittance.damping_N_s_per_m", D, allowed)
        K_e = self.model_stiffness_N_per_m
        rho_min, rho_max = K_e / stiffness[1], K_e / stiffness[0]
        require(False, "admittance.rho", self.rho, f"between {rho_min:.4g} and {rho_max:.4g} (exclusive) {where}")
