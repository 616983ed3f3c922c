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
