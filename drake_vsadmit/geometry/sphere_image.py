"""The image of a sphere through a pinhole camera (no Drake): its ellipse, the perspective bias of its centroid and
the inverse that removes it, its expected area, and the depth of its centre from the depth of its front surface.

A marker sphere's image is an ellipse whose centre is *not* the projection of the sphere's centre
(:func:`sphere_image_ellipse`, :func:`correct_sphere_bias`); the depth image sees the sphere's front surface, not
its centre (:func:`sphere_center_depth`).  Pixel convention: :mod:`drake_vsadmit.geometry.camera`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_vsadmit.geometry.camera import PinholeIntrinsics


@dataclass(frozen=True)
class SphereImage:
    """The ellipse that a sphere projects to (N rows): centre (u, v) [px], semi-axes [px], area [px²]."""

    center_px: np.ndarray
    semi_major_px: np.ndarray
    semi_minor_px: np.ndarray
    area_px2: np.ndarray


def sphere_image_ellipse(p_C: np.ndarray, radius_m: float, intrinsics: PinholeIntrinsics) -> SphereImage:
    """Exact image of spheres of radius R centred at p_C (N x 3, camera frame, in front of the camera).

    The silhouette is the cone from the camera centre tangent to the sphere: axis along p_C, half-angle
    α with sin α = R / D, D = |p_C|; its axis makes the angle θ with the optical axis.  Cutting the cone with
    the normalised image plane z = 1 gives an ellipse symmetric about the radial line through the
    projection of the centre (tan θ from the principal point), with centre, semi-axes and area

        r_e = sin θ cos θ / (cos²α - sin²θ),   a = sin α cos α / (cos²α - sin²θ),
        b = sin α / sqrt(cos²α - sin²θ),          area = π a b  (times f² in pixels).

    So the ellipse centre lies *farther* from the principal point than the projection of the centre,
    r_e - tan θ ≈ α² tan θ / cos²θ: the perspective bias of a sphere's centroid.
    """
    p = np.asarray(p_C, dtype=float).reshape(-1, 3)
    f = intrinsics.focal_length_px
    D = np.linalg.norm(p, axis=1)
    sa = radius_m / D
    ca2 = 1.0 - sa * sa
    rho = np.hypot(p[:, 0], p[:, 1])
    st2 = (rho / D) ** 2
    den = ca2 - st2
    if np.any(den <= 0) or np.any(p[:, 2] <= 0):
        raise ValueError("sphere_image_ellipse: a sphere is behind the camera or its image is not an ellipse")
    r_e = (rho / D) * (p[:, 2] / D) / den
    safe = np.where(rho > 0, rho, 1.0)
    dirx = np.where(rho > 0, p[:, 0] / safe, 0.0)
    diry = np.where(rho > 0, p[:, 1] / safe, 0.0)
    center = np.column_stack((f * r_e * dirx + intrinsics.cx_px, f * r_e * diry + intrinsics.cy_px))
    a = sa * np.sqrt(ca2) / den
    b = sa / np.sqrt(den)
    return SphereImage(center_px=center, semi_major_px=f * a, semi_minor_px=f * b, area_px2=np.pi * f * f * a * b)


def sphere_bias_px(p_C: np.ndarray, radius_m: float, intrinsics: PinholeIntrinsics) -> np.ndarray:
    """(N, 2) ellipse centre minus projection of the centre [px]: what a perfect centroid is off by."""
    p = np.asarray(p_C, dtype=float).reshape(-1, 3)
    f = intrinsics.focal_length_px
    proj = np.column_stack((f * p[:, 0] / p[:, 2] + intrinsics.cx_px, f * p[:, 1] / p[:, 2] + intrinsics.cy_px))
    return sphere_image_ellipse(p, radius_m, intrinsics).center_px - proj


def correct_sphere_bias(
    centroids_px: np.ndarray, Z_m: np.ndarray, radius_m: float, intrinsics: PinholeIntrinsics
) -> np.ndarray:
    """Projection of the sphere centres (N, 2) [px] from measured ellipse centres and the centres' depths Z.

    Inverts :func:`sphere_image_ellipse`: with t = tan θ and r_e the centroid's normalised distance from
    the principal point, r_e = t / (cos²α - t² sin²α), so t = 2 r_e cos²α / (1 + sqrt(1 + 4 r_e² sin²α cos²α)),
    along the same radial line.  sin α = R / D with D = Z sqrt(1 + t²), so t is iterated (twice is
    plenty: the dependence on t is second order).  NaN rows stay NaN.
    """
    c = np.asarray(centroids_px, dtype=float).reshape(-1, 2)
    Z = np.asarray(Z_m, dtype=float).reshape(-1)
    f = intrinsics.focal_length_px
    x = (c - (intrinsics.cx_px, intrinsics.cy_px)) / f
    r_e = np.hypot(x[:, 0], x[:, 1])
    t = r_e.copy()
    for _ in range(3):
        sa2 = (radius_m / (Z * np.sqrt(1.0 + t * t))) ** 2
        ca2 = 1.0 - sa2
        t = 2.0 * r_e * ca2 / (1.0 + np.sqrt(1.0 + 4.0 * r_e * r_e * sa2 * ca2))
    scale = np.where(r_e > 0, t / np.where(r_e > 0, r_e, 1.0), 1.0)
    return x * scale[:, None] * f + (intrinsics.cx_px, intrinsics.cy_px)


def expected_sphere_area_px(
    centers_px: np.ndarray, Z_m: np.ndarray, radius_m: float, intrinsics: PinholeIntrinsics
) -> np.ndarray:
    """Image area [px²] of spheres whose centres project to centers_px (N, 2) at depths Z (N,)."""
    c = np.asarray(centers_px, dtype=float).reshape(-1, 2)
    Z = np.asarray(Z_m, dtype=float).reshape(-1)
    f = intrinsics.focal_length_px
    p = np.column_stack(((c[:, 0] - intrinsics.cx_px) * Z / f, (c[:, 1] - intrinsics.cy_px) * Z / f, Z))
    out = np.full(len(Z), np.nan)
    ok = np.all(np.isfinite(p), axis=1) & (Z > radius_m)
    if np.any(ok):
        out[ok] = sphere_image_ellipse(p[ok], radius_m, intrinsics).area_px2
    return out


def sphere_center_depth(
    z_surface: np.ndarray, uv: np.ndarray, radius_m: float, intrinsics: PinholeIntrinsics
) -> np.ndarray:
    """Depth Z [m] of a sphere's centre from the depth z_surface of its front surface seen at uv (N, 2).

    The ray through the image of the centre meets the sphere at distance D - R from the camera (D the
    centre's distance), so z_surface = (D - R) d_z and Z = D d_z = z_surface + R d_z, with
    d_z = 1 / sqrt(1 + x² + y²) the ray's z component at normalised (x, y).  Exact for uv on that ray.
    """
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    f = intrinsics.focal_length_px
    x = (uv[:, 0] - intrinsics.cx_px) / f
    y = (uv[:, 1] - intrinsics.cy_px) / f
    return np.asarray(z_surface, dtype=float) + radius_m / np.sqrt(1.0 + x * x + y * y)
