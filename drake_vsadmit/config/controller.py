"""The controllers' sections: the auxiliary dynamic model, LTASMC and the two baselines' gains, what all
controllers share (control period, model error, camera-loss rule) and the actuator saturation.  Each dataclass
validates its own fields; the sections that depend on the arm or the camera are told the joint or feature count.
"""

import math
import sys
from dataclasses import dataclass, field

from drake_vsadmit.config.cell import N_FEATURES, repeated
from drake_vsadmit.config.checks import finite, nonnegative, positive, require, vector

# The sliding-mode gains of Section 5.3, shared by LTASMC (Controller 1) and ASMC ("other elements the same
# as Controller 1", eq. 55): one home for both sections' defaults.
PAPER_LAMBDA = 5.0
PAPER_PHI = 10.0
PAPER_K0 = 0.0

#: control.friction_compensation's values, the paper's law first (docs/modelling.md, 'Friction').
FRICTION_COMPENSATIONS = ("none", "measured_wrench", "observer")

#: The ASMC adaptation laws (asmc.law): k̇ = a |r| integrated, or the literal static k = a |r|.
ASMC_LAWS = ("integral", "static")


@dataclass
class AuxiliaryDynamicsConfig:
    """Auxiliary dynamic model (eqs. 23-28): one h1, h2 per image feature."""

    h1: list[float] = field(default_factory=lambda: repeated(13.0, N_FEATURES))
    h2: list[float] = field(default_factory=lambda: repeated(50.0, N_FEATURES))

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        vector("auxiliary_dynamics.h1", self.h1, N_FEATURES, each=positive)
        vector("auxiliary_dynamics.h2", self.h2, N_FEATURES, each=positive)


@dataclass
class LTASMCConfig:
    """LT adaptive sliding-mode controller (eqs. 29-35), one gain per image feature."""

    lambda_: list[float] = field(default_factory=lambda: repeated(PAPER_LAMBDA, N_FEATURES))
    phi: list[float] = field(default_factory=lambda: repeated(PAPER_PHI, N_FEATURES))
    mu: list[float] = field(default_factory=lambda: repeated(200.0, N_FEATURES))
    k0: list[float] = field(default_factory=lambda: repeated(PAPER_K0, N_FEATURES))

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        vector("ltasmc.lambda_", self.lambda_, N_FEATURES, each=positive)
        vector("ltasmc.phi", self.phi, N_FEATURES, each=positive)
        vector("ltasmc.mu", self.mu, N_FEATURES, each=positive)
        vector("ltasmc.k0", self.k0, N_FEATURES, each=nonnegative)


@dataclass
class ASMCConfig:
    """Conventional adaptive SMC baseline (eq. 55, docs/modelling.md, 'ASMC'): LTASMC with k̇ = a |r| ("integral") or the
    literal static k = a |r| ("static"); the sliding variable's λ, φ and k(0) are its own, with LTASMC's values
    as defaults."""

    lambda_: list[float] = field(default_factory=lambda: repeated(PAPER_LAMBDA, N_FEATURES))
    phi: list[float] = field(default_factory=lambda: repeated(PAPER_PHI, N_FEATURES))
    k0: list[float] = field(default_factory=lambda: repeated(PAPER_K0, N_FEATURES))
    a: list[float] = field(default_factory=lambda: repeated(1.0, N_FEATURES))
    law: str = "integral"

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        vector("asmc.lambda_", self.lambda_, N_FEATURES, each=positive)
        vector("asmc.phi", self.phi, N_FEATURES, each=positive)
        vector("asmc.k0", self.k0, N_FEATURES, each=nonnegative)
        vector("asmc.a", self.a, N_FEATURES, each=nonnegative)
        require(self.law in ASMC_LAWS, "asmc.law", self.law, " or ".join(map(repr, ASMC_LAWS)))


@dataclass
class PVFCConfig:
    """Parallel vision/force controller baseline (eqs. 56-57)."""

    K_dv: float = 20.0
    K_pv: float = 50.0
    K_pf: float = 0.01
    K_if: float = 0.03

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        for name in ("K_dv", "K_pv", "K_pf", "K_if"):
            nonnegative(f"pvfc.{name}", getattr(self, name))


@dataclass
class ControlConfig:
    """What all controllers share: the control period and the controller's model of the arm."""

    #: Control period [s] of the controller, the ADM and the saturation block (1 kHz, docs/modelling.md,
    #: 'Sampling and latency').
    period_s: float = 1e-3
    #: Relative inertia error of the controllers' model: M_hat = M + delta * diag(M) (eq. 54; 0.05 in Case 3).
    inertia_uncertainty: float = 0.0
    #: The camera counts as lost when the frame the controller holds is older than it can be when all is well
    #: (camera.latency_s + camera.sample_period_s + period_s) by more than this [s], or fewer than min_features
    #: features are valid; the controller then follows the camera-loss policy
    #: (docs/modelling.md, 'Faults'), and returns to the feature law when fresh frames come back.
    camera_timeout_s: float = 0.1
    min_features: int = 3
    #: What cancels the contact force along the plane (friction) in the computed-torque law (our extension;
    #: docs/modelling.md, 'Friction'): ``none`` (the paper: the normal force only), ``measured_wrench`` (a 6-axis
    #: wrist sensor's tangential force too) or ``observer`` (the tangential part of the external joint torque that
    #: a disturbance observer on the controller's model estimates).
    friction_compensation: str = "none"
    #: ``observer``'s low-pass bandwidth [rad/s] on the external-torque estimate.
    friction_observer_bandwidth_rad_per_s: float = 50.0

    def validate(self, *, n_points: int) -> None:
        """Raise :class:`ConfigError` naming the first invalid field; the camera sees ``n_points`` features."""
        positive("control.period_s", self.period_s)
        require(
            finite(self.inertia_uncertainty) and self.inertia_uncertainty > -1.0,
            "control.inertia_uncertainty",
            self.inertia_uncertainty,
            "a finite number > -1",
        )
        positive("control.camera_timeout_s", self.camera_timeout_s)
        require(
            isinstance(self.min_features, int) and 1 <= self.min_features <= n_points,
            "control.min_features",
            self.min_features,
            f"an integer in [1, {n_points}] (3 points, 6 rows of J_s, are needed for a 6-joint arm)",
        )
        require(
            self.friction_compensation in FRICTION_COMPENSATIONS,
            "control.friction_compensation",
            self.friction_compensation,
            f"one of {list(FRICTION_COMPENSATIONS)}",
        )
        positive("control.friction_observer_bandwidth_rad_per_s", self.friction_observer_bandwidth_rad_per_s)
        # The low-pass moves x by (1 - e^{-ωT}) (y - x) a tick: below float64's relative rounding ε that step is
        # lost in x and the estimate never moves (observer silently off), so ω T must exceed -ln(1 - ε) ≈ ε.
        lowest = -math.log1p(-sys.float_info.epsilon) / self.period_s
        require(
            self.friction_observer_bandwidth_rad_per_s > lowest,
            "control.friction_observer_bandwidth_rad_per_s",
            self.friction_observer_bandwidth_rad_per_s,
            f"a bandwidth > {lowest:.3g} rad/s (below it the low-pass's step per control.period_s = "
            f"{self.period_s:g} s is under float64's rounding: the estimate never moves)",
        )


@dataclass
class SaturationConfig:
    """Actuator saturation (eq. 2) and the unknown torque disturbance tau_d (docs/modelling.md, 'Noise levels')."""

    enabled: bool = False
    tau_max_Nm: list[float] = field(default_factory=lambda: repeated(8.0, 6))
    tau_min_Nm: list[float] = field(default_factory=lambda: repeated(-8.0, 6))
    #: tau_d = fraction * |sat(tau)| * N(0, 1), drawn per joint per control tick (0.01 in Case 3).
    disturbance_fraction: float = 0.0

    def validate(self, *, n_joints: int) -> None:
        """Raise :class:`ConfigError` naming the first invalid field; the arm has ``n_joints`` joints."""
        vector("saturation.tau_max_Nm", self.tau_max_Nm, n_joints)
        vector("saturation.tau_min_Nm", self.tau_min_Nm, n_joints)
        for i, (lo, hi) in enumerate(zip(self.tau_min_Nm, self.tau_max_Nm, strict=True)):
            require(lo < hi, f"saturation.tau_min_Nm[{i}]", lo, f"a number < saturation.tau_max_Nm[{i}] = {hi}")
        nonnegative("saturation.disturbance_fraction", self.disturbance_fraction)
