"""Pinhole projection of point features, its derivatives and the interaction matrix (paper eqs. 6-7).

Conventions: the camera frame C is an optical frame (+z along the optical axis, +x right and +y down in
the image).  Features are stacked as s = [u_1, v_1, ..., u_N, v_N] in pixels.  Camera twists are
[v_C; w_C]: the translational velocity of the camera origin and the angular velocity of C, both relative
to the world and expressed in C (the ordering of the visual-servoing literature, not Drake's [w; v]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PinholeIntrinsics:
    """Focal length and principal point in pixels, image size in pixels (width, height)."""

    focal_length_px: float = 1000.0
    cx_px: float = 512.0
    cy_px: float = 512.0
    width_px: int = 1024
    height_px: int = 1024


def points_in_camera(R_WC: np.ndarray, p_WC: np.ndarray, p_WP: np.ndarray) -> np.ndarray:
    """Positions p_CP (N x 3, m) of world points p_WP (N x 3) in the camera frame with pose (R_WC, p_WC)."""
    return (np.asarray(p_WP) - p_WC) @ R_WC


def project(p_CP: np.ndarray, intrinsics: PinholeIntrinsics) -> np.ndarray:
    """Pixel features s (2N,) of points p_CP (N x 3) given in the camera frame; requires Z > 0."""
    p = np.asarray(p_CP, dtype=float).reshape(-1, 3)
    f = intrinsics.focal_length_px
    s = np.empty(2 * len(p))
    s[0::2] = f * p[:, 0] / p[:, 2] + intrinsics.cx_px
    s[1::2] = f * p[:, 1] / p[:, 2] + intrinsics.cy_px
    return s


def back_project(s: np.ndarray, Z: np.ndarray, intrinsics: PinholeIntrinsics) -> np.ndarray:
    """Inverse of :func:`project` given depths Z (N,): points p_CP (N x 3, m)."""
    s = np.asarray(s, dtype=float)
    Z = np.asarray(Z, dtype=float)
    f = intrinsics.focal_length_px
    p = np.empty((len(Z), 3))
    p[:, 0] = (s[0::2] - intrinsics.cx_px) * Z / f
    p[:, 1] = (s[1::2] - intrinsics.cy_px) * Z / f
    p[:, 2] = Z
    return p


def project_with_derivatives(
    p_CP: np.ndarray, pdot_CP: np.ndarray, pddot_CP: np.ndarray, intrinsics: PinholeIntrinsics
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s, ṡ, s̈ (2N each, px, px/s, px/s²) of points with camera-frame position, velocity, acceleration.

    u = f X/Z + c_x, so u̇ = f (Ẋ Z - X Ż)/Z² and ü = f [(Ẍ Z - X Z̈)/Z² - 2 Ż (Ẋ Z - X Ż)/Z³]; the same
    for v with Y.  ``pdot_CP`` and ``pddot_CP`` may also be one (3,) row shared by all points.
    """
    p = np.asarray(p_CP, dtype=float).reshape(-1, 3)
    pd = np.asarray(pdot_CP, dtype=float).reshape(-1, 3)
    pdd = np.asarray(pddot_CP, dtype=float).reshape(-1, 3)
    f = intrinsics.focal_length_px
    iZ = 1.0 / p[:, 2:3]
    Zd, Zdd = pd[:, 2:3], pdd[:, 2:3]
    X, Xd, Xdd = p[:, :2], pd[:, :2], pdd[:, :2]  # the (X, Y) columns together
    num = (Xd - X * Zd * iZ) * iZ  # (Ẋ Z - X Ż)/Z²
    s = (f * X * iZ + (intrinsics.cx_px, intrinsics.cy_px)).ravel()
    sd = (f * num).ravel()
    sdd = (f * ((Xdd - X * Zdd * iZ) * iZ - 2.0 * Zd * num * iZ)).ravel()
    return s, sd, sdd


def interaction_matrix(s: np.ndarray, Z: np.ndarray, intrinsics: PinholeIntrinsics) -> np.ndarray:
    """L_s (2N x 6) in pixels: ṡ = L_s [v_C; w_C] for world-fixed points (Chaumette & Hutchinson 2006).

    With normalised x = (u - c_x)/f, y = (v - c_y)/f:
    L_x = f [-1/Z, 0, x/Z, x y, -(1 + x²), y],  L_y = f [0, -1/Z, y/Z, 1 + y², -x y, -x].
    """
    s = np.asarray(s, dtype=float)
    Z = np.asarray(Z, dtype=float)
    f = intrinsics.focal_length_px
    x = (s[0::2] - intrinsics.cx_px) / f
    y = (s[1::2] - intrinsics.cy_px) / f
    n = len(Z)
    L = np.zeros((2 * n, 6))
    iz = 1.0 / Z
    L[0::2, 0] = -iz
    L[0::2, 2] = x * iz
    L[0::2, 3] = x * y
    L[0::2, 4] = -(1.0 + x * x)
    L[0::2, 5] = y
    L[1::2, 1] = -iz
    L[1::2, 2] = y * iz
    L[1::2, 3] = 1.0 + y * y
    L[1::2, 4] = -x * y
    L[1::2, 5] = -x
    return f * L


def _skew_T(w: np.ndarray) -> np.ndarray:
    """[w]×ᵀ, so that for row-stacked points P (N x 3), P @ _skew_T(w) = rows of w × p."""
    x, y, z = w
    return np.array(((0.0, z, -y), (-z, 0.0, x), (y, -x, 0.0)))


def point_velocity_in_camera(p_CP: np.ndarray, v_C: np.ndarray, w_C: np.ndarray) -> np.ndarray:
    """ṗ_CP (N x 3) of world-fixed points seen from a camera moving with twist [v_C; w_C]: -v - w × p."""
    return -np.asarray(v_C) - np.asarray(p_CP) @ _skew_T(w_C)


def point_acceleration_in_camera(
    p_CP: np.ndarray, pdot_CP: np.ndarray, v_C: np.ndarray, w_C: np.ndarray, a_C: np.ndarray, alpha_C: np.ndarray
) -> np.ndarray:
    """p̈_CP (N x 3) of world-fixed points: -a - α × p - w × ṗ + w × v.

    a_C, alpha_C are the camera origin's translational and C's angular acceleration in the world,
    expressed in C (Drake's SpatialAcceleration of frame C measured in W, expressed in C).
    """
    Sw = _skew_T(w_C)
    return (np.asarray(v_C) @ Sw - np.asarray(a_C)) - np.asarray(p_CP) @ _skew_T(alpha_C) - np.asarray(pdot_CP) @ Sw


def features_of_translating_camera(
    R_WC: np.ndarray,
    p_WC: np.ndarray,
    v_WC: np.ndarray,
    a_WC: np.ndarray,
    p_WP: np.ndarray,
    intrinsics: PinholeIntrinsics,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """s, ṡ, s̈ (px) and depths Z (m) of world points seen by a camera with fixed orientation R_WC whose
    origin moves with position p_WC, velocity v_WC and acceleration a_WC (world frame).

    This is how the desired and reference feature trajectories are generated: the task holds the tool
    orientation of q(0) (docs/modelling.md, 'Orientation'), so the camera only translates.
    """
    p = points_in_camera(R_WC, p_WC, p_WP)
    # All points share one velocity and acceleration: (1, 3) rows broadcast over the N points.
    pdot = -(R_WC.T @ v_WC)
    pddot = -(R_WC.T @ a_WC)
    s, sd, sdd = project_with_derivatives(p, pdot, pddot, intrinsics)
    return s, sd, sdd, p[:, 2].copy()


def visibility_violations(
    s: np.ndarray, Z: np.ndarray, intrinsics: PinholeIntrinsics, margin_px: float = 0.0
) -> list[str]:
    """Human-readable list of points that are behind the camera or outside the image shrunk by margin_px."""
    s = np.asarray(s)
    Z = np.asarray(Z)
    u, v = s[0::2], s[1::2]
    inside = (margin_px <= u) & (u <= intrinsics.width_px - margin_px)
    inside &= (margin_px <= v) & (v <= intrinsics.height_px - margin_px)
    if np.all(Z > 0.0) and np.all(inside):  # the common case, without building messages
        return []
    problems = []
    for i, z in enumerate(Z):
        u, v = s[2 * i], s[2 * i + 1]
        if not z > 0.0:
            problems.append(f"point {i + 1} is behind the camera (depth Z = {z:.4f} m)")
        elif not (
            margin_px <= u <= intrinsics.width_px - margin_px and margin_px <= v <= intrinsics.height_px - margin_px
        ):
            problems.append(
                f"point {i + 1} at (u, v) = ({u:.1f}, {v:.1f}) px is outside the image "
                f"[{margin_px:g}, {intrinsics.width_px - margin_px:g}] x "
                f"[{margin_px:g}, {intrinsics.height_px - margin_px:g}]"
            )
    return problems


def frustum_segments(focal_length_px: float, principal_point_px, image_size_px, depth_m: float):
    """Start and end points (3 x 8 each, camera frame C: +z optical axis, +x right, +y down) of the eight
    edges of the viewing pyramid: four from the optical centre to the image corners at depth ``depth_m``,
    four around the base."""
    f = float(focal_length_px)
    cx, cy = (float(c) for c in principal_point_px)
    w, h = (float(s) for s in image_size_px)
    d = float(depth_m)
    corners = np.array([[(u - cx) / f * d, (v - cy) / f * d, d] for u, v in ((0, 0), (w, 0), (w, h), (0, h))]).T
    apex = np.zeros((3, 4))
    start = np.hstack((apex, corners))
    end = np.hstack((corners, np.roll(corners, -1, axis=1)))
    return start, end
