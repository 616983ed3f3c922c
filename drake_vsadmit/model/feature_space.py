"""What every feature-space controller shares: its result type and the feature-space pseudo-inverse."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class ControlOutput:
    """One evaluation of a control law (what a controller's periodic update stores).

    ``tau`` (n, Nm) is the commanded torque; ``e_c`` (m, px) the feature error the law drives to zero (e_c of
    eq. 29 for the sliding-mode controllers, e_s = s - s_d for PVFC).  The rest is None where a law has no
    such quantity: ``r`` (m, px/s) the sliding variable, ``k_next`` (m, px/s²) the adaptive gains after this
    tick, ``feature_accel_map`` (m x n) J_s M̂⁻¹ for the auxiliary dynamics, ``e_f`` (N) the force error
    that a controller with its own force integral accumulates.
    """

    tau: np.ndarray
    e_c: np.ndarray
    r: np.ndarray | None = None
    k_next: np.ndarray | None = None
    feature_accel_map: np.ndarray | None = None
    e_f: float | None = None


def feature_space_pinv_solve(J_s: np.ndarray, b: np.ndarray) -> np.ndarray:
    """J_s⁺ b for the feature Jacobian J_s (m x n).

    J_s = L_s J_C has rank at most 6 (L_s is m x 6), so for n <= 6 joints it has full column rank away
    from singularities and J_s⁺ b is the least-squares solution of the normal equations (a small solve, not
    an SVD).  For a redundant arm (n > 6) J_sᵀJ_s is singular and J_s⁺ b is the minimum-norm least-squares
    solution (no null-space damping: self-motion is left to the arm's own dynamics).
    """
    if J_s.shape[1] <= 6:
        return np.linalg.solve(J_s.T @ J_s, J_s.T @ b)
    return np.linalg.lstsq(J_s, b, rcond=1e-10)[0]


@dataclass(frozen=True)
class CameraLossPolicy:
    """What a controller does when its camera fails (docs/modelling.md, 'Faults').

    The camera is lost when the frame the controller holds is older than ``timeout_s`` or fewer than
    ``min_features`` features are valid.  With some features hidden but enough left, the law runs on the valid
    ones (their rows of J_s).  Lost, the controller holds the joint positions it had when the camera went
    (a computed-torque PD, q̈ = kp (q_hold - q) - kd q̇) and keeps its force loop; it returns to the feature
    law with the first fresh frame that has enough features.
    """

    timeout_s: float
    min_features: int
    kp_per_s2: float
    kd_per_s: float

    def lost(self, age_s: float, valid: np.ndarray) -> bool:
        return bool(age_s > self.timeout_s or np.count_nonzero(valid > 0.5) < self.min_features)


def sliding_hold_gains(lambda_: np.ndarray, phi: np.ndarray) -> tuple[float, float]:
    """(kp [1/s²], kd [1/s]) of the camera-loss hold PD of a sliding-mode controller: the poles -λ and -φ of its
    feature loop (the slowest of each), kp = λ φ and kd = λ + φ."""
    lam, ph = float(np.min(lambda_)), float(np.min(phi))
    return lam * ph, lam + ph


def valid_rows(valid: np.ndarray) -> np.ndarray:
    """(2N,) bool: the rows of s and J_s (u, v per feature) of the valid features."""
    return np.repeat(np.asarray(valid) > 0.5, 2)


def hold_acceleration(q: np.ndarray, v: np.ndarray, q_target: np.ndarray, kp: float, kd: float) -> np.ndarray:
    """q̈ = kp (q_target - q) - kd q̇ [rad/s²]: the joint-space hold of the camera-loss policy."""
    return kp * (np.asarray(q_target) - q) - kd * np.asarray(v)
