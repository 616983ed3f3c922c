"""The image of a sphere: ellipse against the projected limb, centroid bias and its inverse, area, centre depth."""

import numpy as np
import pytest

from drake_vsadmit.geometry.camera import PinholeIntrinsics, project
from drake_vsadmit.geometry.sphere_image import (
    correct_sphere_bias,
    expected_sphere_area_px,
    sphere_bias_px,
    sphere_center_depth,
    sphere_image_ellipse,
)

INTR = PinholeIntrinsics(focal_length_px=1000.0, cx_px=512.0, cy_px=512.0, width_px=1024, height_px=1024)


def silhouette_points(c, R, n=4000):
    """Points of the sphere's limb (tangent circle of the cone from the origin), projected with INTR."""
    D = np.linalg.norm(c)
    a = c / D
    e1 = np.cross(a, [0.0, 0.0, 1.0]) if abs(a[2]) < 0.99 else np.cross(a, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    rho = R * np.sqrt(D * D - R * R) / D  # radius of the tangent circle
    centre = a * (D - R * R / D)
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    P = centre + rho * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
    return project(P, INTR).reshape(-1, 2)


@pytest.mark.parametrize("c", [[0.0, 0.0, 0.6], [0.05, 0.08, 0.59], [-0.2, 0.15, 0.5]])
def test_sphere_image_ellipse_matches_the_projected_limb(c):
    c = np.array(c)
    R = 0.015
    pts = silhouette_points(c, R)
    ell = sphere_image_ellipse(c, R, INTR)
    x = pts[:, 0] + 1j * pts[:, 1]
    # Area by the shoelace formula, centre as the polygon's area centroid.
    cross = (np.conj(x) * np.roll(x, -1)).imag
    area = 0.5 * cross.sum()
    centroid = ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
    assert ell.area_px2[0] == pytest.approx(abs(area), rel=1e-5)
    assert ell.center_px[0] == pytest.approx([centroid.real, centroid.imag], abs=1e-6)
    assert ell.semi_major_px[0] >= ell.semi_minor_px[0] > 0


def test_sphere_bias_points_away_from_the_principal_point_and_follows_small_angle_law():
    R = 0.01
    c = np.array([[0.0, 0.0, 0.6], [0.0, 0.15, 0.58], [0.1, 0.15, 0.58]])
    b = sphere_bias_px(c, R, INTR)
    np.testing.assert_allclose(b[0], 0.0, atol=1e-12)
    # α² tan θ / cos² θ, in pixels, along the radial direction.
    D = np.linalg.norm(c[1])
    t = 0.15 / 0.58
    assert b[1, 1] == pytest.approx(1000.0 * (R / D) ** 2 * t * (1 + t * t), rel=0.02)
    assert b[1, 0] == 0.0
    r = c[2, :2] / np.linalg.norm(c[2, :2])
    assert r[0] * b[2, 1] - r[1] * b[2, 0] == pytest.approx(0.0, abs=1e-12) and b[2] @ r > 0
    # At the paper's geometry (0.6 m, 10 mm, up to 260 px off centre) it is below 0.1 px.
    assert np.abs(b).max() < 0.1


def test_correct_sphere_bias_inverts_the_ellipse_centre():
    R = 0.012
    c = np.array([[0.03, -0.1, 0.6], [-0.2, 0.2, 0.5], [0.0, 0.0, 0.7], [0.15, 0.0, 0.45]])
    measured = sphere_image_ellipse(c, R, INTR).center_px
    np.testing.assert_allclose(
        correct_sphere_bias(measured, c[:, 2], R, INTR), project(c, INTR).reshape(-1, 2), atol=1e-9
    )
    nan_row = correct_sphere_bias(np.array([[np.nan, np.nan]]), np.array([0.6]), R, INTR)
    assert np.all(np.isnan(nan_row))


def test_expected_area():
    c = np.array([[0.05, 0.08, 0.59]])
    uv = project(c, INTR).reshape(-1, 2)
    area = expected_sphere_area_px(uv, c[:, 2], 0.01, INTR)
    assert area[0] == pytest.approx(sphere_image_ellipse(c, 0.01, INTR).area_px2[0], rel=1e-12)
    assert area[0] == pytest.approx(np.pi * (1000 * 0.01 / np.linalg.norm(c)) ** 2, rel=0.05)
    assert np.isnan(expected_sphere_area_px(np.array([[np.nan, 1.0]]), np.array([0.6]), 0.01, INTR)[0])


def test_sphere_centre_depth_from_front_surface():
    R = 0.01
    p = np.array([[0.05, 0.1, 0.6], [-0.08, 0.02, 0.55]])
    D = np.linalg.norm(p, axis=1)
    uv = project(p, INTR).reshape(-1, 2)
    z_front = (D - R) * p[:, 2] / D  # where the ray through the centre meets the sphere
    np.testing.assert_allclose(sphere_center_depth(z_front, uv, R, INTR), p[:, 2], rtol=1e-12)
