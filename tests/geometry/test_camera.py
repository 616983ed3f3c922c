"""Pinhole projection, its derivatives and the interaction matrix checked against finite differences."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drake_vsadmit.geometry.camera import (
    PinholeIntrinsics,
    back_project,
    features_of_translating_camera,
    interaction_matrix,
    point_acceleration_in_camera,
    point_velocity_in_camera,
    points_in_camera,
    project,
    project_with_derivatives,
    visibility_violations,
)

INTR = PinholeIntrinsics(focal_length_px=1000.0, cx_px=512.0, cy_px=500.0, width_px=1024, height_px=1000)

# Points in front of the camera, spread over the image, at various depths.
P_C = np.array(
    [
        [0.05, 0.04, 0.6],
        [-0.07, 0.03, 0.5],
        [-0.04, -0.06, 0.7],
        [0.08, -0.02, 0.45],
    ]
)


def skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rotvec_to_matrix(r):
    """exp(r^): Rodrigues' formula."""
    r = np.asarray(r, dtype=float)
    th = np.linalg.norm(r)
    if th < 1e-14:
        return np.eye(3) + skew(r)
    K = skew(r / th)
    return np.eye(3) + np.sin(th) * K + (1.0 - np.cos(th)) * K @ K


def axis_angle(axis, angle):
    axis = np.asarray(axis, dtype=float)
    return rotvec_to_matrix(axis / np.linalg.norm(axis) * angle)


R_WC0 = axis_angle([1.0, 0.2, -0.3], 2.6)  # some camera orientation, roughly looking down
p_WC0 = np.array([0.55, -0.02, 0.9])


def world_points():
    """World points that sit at P_C in front of the camera pose (R_WC0, p_WC0)."""
    return p_WC0 + P_C @ R_WC0.T


# ----------------------------------------------------------------------------------------------------------
# Projection


def test_project_matches_pinhole_formula():
    s = project(P_C, INTR)
    assert s.shape == (8,)
    for i, (X, Y, Z) in enumerate(P_C):
        assert s[2 * i] == pytest.approx(1000.0 * X / Z + 512.0, rel=1e-14)
        assert s[2 * i + 1] == pytest.approx(1000.0 * Y / Z + 500.0, rel=1e-14)


def test_points_in_camera_inverts_world_placement():
    np.testing.assert_allclose(points_in_camera(R_WC0, p_WC0, world_points()), P_C, atol=1e-14)


def test_project_back_project_round_trip():
    s = project(P_C, INTR)
    np.testing.assert_allclose(back_project(s, P_C[:, 2], INTR), P_C, atol=1e-14)
    # and the other way round
    p = back_project(s, P_C[:, 2], INTR)
    np.testing.assert_allclose(project(p, INTR), s, atol=1e-10)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(0.05, 5.0)),
        min_size=1,
        max_size=6,
    )
)
def test_round_trip_random_points_in_front(points):
    p = np.array(points, dtype=float)
    s = project(p, INTR)
    assert np.all(np.isfinite(s))
    np.testing.assert_allclose(back_project(s, p[:, 2], INTR), p, rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------------------------------------------------------
# Interaction matrix


def features_after_twist(eps, v, w, p_WP):
    """Features after moving the camera from (R_WC0, p_WC0) with body twist [v; w] (in C) for time eps."""
    R = R_WC0 @ rotvec_to_matrix(w * eps)
    p = p_WC0 + R_WC0 @ (v * eps)
    return project(points_in_camera(R, p, p_WP), INTR)


def check_interaction_matrix(v, w, p_WP, p_C):
    s = project(p_C, INTR)
    L = interaction_matrix(s, p_C[:, 2], INTR)
    assert L.shape == (2 * len(p_C), 6)
    eps = 1e-6
    fd = (features_after_twist(eps, v, w, p_WP) - features_after_twist(-eps, v, w, p_WP)) / (2 * eps)
    analytic = L @ np.concatenate((v, w))
    scale = max(1.0, np.abs(fd).max())
    np.testing.assert_allclose(analytic, fd, atol=1e-6 * scale)


def test_interaction_matrix_translation_only():
    check_interaction_matrix(np.array([0.1, -0.2, 0.3]), np.zeros(3), world_points(), P_C)


def test_interaction_matrix_rotation_only():
    check_interaction_matrix(np.zeros(3), np.array([0.4, -0.3, 0.7]), world_points(), P_C)


def test_interaction_matrix_general_twist():
    check_interaction_matrix(np.array([-0.05, 0.12, -0.08]), np.array([-0.2, 0.5, 0.3]), world_points(), P_C)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
    st.lists(st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(0.2, 2.0)), min_size=1, max_size=4),
)
def test_interaction_matrix_random(twist, points):
    p_C = np.array(points, dtype=float)
    p_WP = p_WC0 + p_C @ R_WC0.T
    check_interaction_matrix(np.array(twist[:3]), np.array(twist[3:]), p_WP, p_C)


def test_point_velocity_in_camera_is_consistent_with_interaction_matrix():
    v, w = np.array([0.03, -0.1, 0.2]), np.array([0.3, 0.1, -0.4])
    eps = 1e-6
    pts = world_points()

    def p_C(e):
        return points_in_camera(R_WC0 @ rotvec_to_matrix(w * e), p_WC0 + R_WC0 @ (v * e), pts)

    fd = (p_C(eps) - p_C(-eps)) / (2 * eps)
    pdot = point_velocity_in_camera(P_C, v, w)
    np.testing.assert_allclose(pdot, fd, atol=1e-8)
    _, sdot, _ = project_with_derivatives(P_C, pdot, np.zeros_like(P_C), INTR)
    s = project(P_C, INTR)
    np.testing.assert_allclose(
        sdot, interaction_matrix(s, P_C[:, 2], INTR) @ np.concatenate((v, w)), rtol=1e-10, atol=1e-9
    )


# ----------------------------------------------------------------------------------------------------------
# Derivatives of the projection along a point trajectory


def point_trajectory(t):
    """Smooth p_CP(t) for 4 points with analytic first and second derivatives."""
    a = np.array([[0.02, -0.01, 0.05], [-0.03, 0.02, -0.04], [0.01, 0.03, 0.02], [-0.02, -0.02, 0.06]])
    b = np.array([[0.03, 0.02, -0.1], [0.01, -0.04, 0.08], [-0.05, 0.01, 0.05], [0.02, 0.03, -0.07]])
    om = np.array([1.3, 0.7, 2.1, 1.7])[:, None]
    p = P_C + a * t + b * np.sin(om * t)
    pd = a + b * om * np.cos(om * t)
    pdd = -b * om**2 * np.sin(om * t)
    return p, pd, pdd


@pytest.mark.parametrize("t", [0.0, 0.37, 1.2])
def test_project_with_derivatives_against_finite_differences(t):
    h = 1e-4
    p, pd, pdd = point_trajectory(t)
    s, sd, sdd = project_with_derivatives(p, pd, pdd, INTR)
    np.testing.assert_allclose(s, project(p, INTR), rtol=1e-14)

    def s_at(tt):
        return project(point_trajectory(tt)[0], INTR)

    def sd_at(tt):
        return project_with_derivatives(*point_trajectory(tt), INTR)[1]

    sd_fd = (s_at(t + h) - s_at(t - h)) / (2 * h)
    np.testing.assert_allclose(sd, sd_fd, atol=1e-5 * max(1.0, np.abs(sd).max()))
    sdd_fd = (sd_at(t + h) - sd_at(t - h)) / (2 * h)
    np.testing.assert_allclose(sdd, sdd_fd, atol=1e-5 * max(1.0, np.abs(sdd).max()))
    # second difference of s itself (independent of the function's own s-dot)
    sdd_fd2 = (s_at(t + h) - 2 * s_at(t) + s_at(t - h)) / h**2
    np.testing.assert_allclose(sdd, sdd_fd2, atol=1e-3 * max(1.0, np.abs(sdd).max()))


# ----------------------------------------------------------------------------------------------------------
# Point acceleration for a camera moving with rotation (world-fixed points)

U1 = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
U2 = np.array([0.9, 0.1, 0.4]) / np.linalg.norm([0.9, 0.1, 0.4])


def camera_motion(t):
    """Pose R_WC(t) = Rot(U1, th1) Rot(U2, th2) R_WC0, p_WC(t) with analytic world-frame velocities.

    Returns R_WC, p_WC, v_W, w_W, a_W, alpha_W.
    """
    th1, th1d, th1dd = 0.4 * np.sin(1.1 * t), 0.44 * np.cos(1.1 * t), -0.484 * np.sin(1.1 * t)
    th2, th2d, th2dd = 0.3 * t + 0.2 * t**2, 0.3 + 0.4 * t, 0.4
    R1 = axis_angle(U1, th1)
    R = R1 @ axis_angle(U2, th2) @ R_WC0
    e = R1 @ U2
    w_W = th1d * U1 + th2d * e
    alpha_W = th1dd * U1 + th2dd * e + th2d * np.cross(th1d * U1, e)
    c = np.array([0.05, -0.03, 0.02])
    p = p_WC0 + c * np.array([np.sin(2 * t), t**2, np.cos(t)])
    v_W = c * np.array([2 * np.cos(2 * t), 2 * t, -np.sin(t)])
    a_W = c * np.array([-4 * np.sin(2 * t), 2.0, -np.cos(t)])
    return R, p, v_W, w_W, a_W, alpha_W


def test_camera_motion_helper_is_self_consistent():
    """The test's own analytic angular velocity/acceleration match finite differences of R_WC(t)."""
    t, h = 0.7, 1e-5
    R, _, _, w_W, _, alpha_W = camera_motion(t)
    Rdot = (camera_motion(t + h)[0] - camera_motion(t - h)[0]) / (2 * h)
    W = Rdot @ R.T
    np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], w_W, atol=1e-8)
    alpha_fd = (camera_motion(t + h)[3] - camera_motion(t - h)[3]) / (2 * h)
    np.testing.assert_allclose(alpha_fd, alpha_W, atol=1e-8)


@pytest.mark.parametrize("t", [0.0, 0.5, 1.3])
def test_point_acceleration_in_camera_against_finite_differences(t):
    pts = world_points()
    R, p, v_W, w_W, a_W, alpha_W = camera_motion(t)
    # express everything in C, as the functions expect
    v_C, w_C, a_C, alpha_C = (R.T @ x for x in (v_W, w_W, a_W, alpha_W))
    p_C = points_in_camera(R, p, pts)
    pdot = point_velocity_in_camera(p_C, v_C, w_C)
    pddot = point_acceleration_in_camera(p_C, pdot, v_C, w_C, a_C, alpha_C)

    h = 1e-4

    def pc(tt):
        Rt, pt = camera_motion(tt)[:2]
        return points_in_camera(Rt, pt, pts)

    np.testing.assert_allclose(pdot, (pc(t + h) - pc(t - h)) / (2 * h), atol=1e-8)
    pddot_fd = (pc(t + h) - 2 * pc(t) + pc(t - h)) / h**2
    np.testing.assert_allclose(pddot, pddot_fd, atol=1e-6)
    # the rotation terms matter here (the test would not pass with a translation-only formula)
    assert np.abs(pddot - (-a_C)).max() > 1e-2

    # and through the projection: s-ddot of world-fixed points seen from the moving camera
    def s_at(tt):
        return project(pc(tt), INTR)

    _, sd, sdd = project_with_derivatives(p_C, pdot, pddot, INTR)
    np.testing.assert_allclose(sd, (s_at(t + h) - s_at(t - h)) / (2 * h), atol=1e-4)
    np.testing.assert_allclose(sdd, (s_at(t + h) - 2 * s_at(t) + s_at(t - h)) / h**2, atol=1e-2)


# ----------------------------------------------------------------------------------------------------------
# Translating camera


def translation(t):
    c = np.array([0.04, -0.02, 0.03])
    p = p_WC0 + c * np.array([np.sin(t), np.cos(2 * t), t**3])
    v = c * np.array([np.cos(t), -2 * np.sin(2 * t), 3 * t**2])
    a = c * np.array([-np.sin(t), -4 * np.cos(2 * t), 6 * t])
    return p, v, a


@pytest.mark.parametrize("t", [0.0, 0.8])
def test_features_of_translating_camera_derivatives(t):
    pts = world_points()
    p, v, a = translation(t)
    s, sd, sdd, Z = features_of_translating_camera(R_WC0, p, v, a, pts, INTR)
    p_C = points_in_camera(R_WC0, p, pts)
    np.testing.assert_allclose(Z, p_C[:, 2], rtol=1e-14)
    np.testing.assert_allclose(s, project(p_C, INTR), rtol=1e-14)
    h = 1e-4

    def s_at(tt):
        return features_of_translating_camera(R_WC0, *translation(tt), pts, INTR)[0]

    def sd_at(tt):
        return features_of_translating_camera(R_WC0, *translation(tt), pts, INTR)[1]

    np.testing.assert_allclose(sd, (s_at(t + h) - s_at(t - h)) / (2 * h), atol=1e-5 * max(1, np.abs(sd).max()))
    np.testing.assert_allclose(sdd, (sd_at(t + h) - sd_at(t - h)) / (2 * h), atol=1e-5 * max(1, np.abs(sdd).max()))
    # consistent with the interaction matrix for a pure translation (world velocity rotated into C)
    L = interaction_matrix(s, Z, INTR)
    np.testing.assert_allclose(sd, L @ np.concatenate((R_WC0.T @ v, np.zeros(3))), rtol=1e-10, atol=1e-9)


# ----------------------------------------------------------------------------------------------------------
# Visibility


def test_visibility_all_inside_is_empty():
    s = project(P_C, INTR)
    assert visibility_violations(s, P_C[:, 2], INTR) == []
    assert visibility_violations(s, P_C[:, 2], INTR, margin_px=20.0) == []


def test_visibility_detects_out_of_image_and_behind_camera():
    p = P_C.copy()
    p[1] = [0.6, 0.0, 0.5]  # u = 1712 px: right of the image
    p[2] = [0.0, -0.3, 0.5]  # v = -100 px: above the image
    p[3] = [0.01, 0.01, -0.4]  # behind the camera
    Z = p[:, 2]
    s = np.empty(8)
    s[:6] = project(p[:3], INTR)
    s[6:] = [512.0, 500.0]  # a behind-camera point may still land "inside"; depth must decide
    problems = visibility_violations(s, Z, INTR)
    assert len(problems) == 3
    text = "\n".join(problems)
    assert "point 1" not in text
    assert any("point 2" in m and "outside" in m for m in problems)
    assert any("point 3" in m and "outside" in m for m in problems)
    assert any("point 4" in m and "behind" in m for m in problems)


def test_visibility_zero_depth_is_behind():
    problems = visibility_violations(np.array([512.0, 500.0]), np.array([0.0]), INTR)
    assert len(problems) == 1 and "point 1" in problems[0]


def test_visibility_margin():
    # one point 30 px from the left border: fine without margin, a violation with a 50 px margin
    s = np.array([30.0, 500.0])
    Z = np.array([1.0])
    assert visibility_violations(s, Z, INTR) == []
    problems = visibility_violations(s, Z, INTR, margin_px=50.0)
    assert len(problems) == 1 and "point 1" in problems[0]
    # the bottom edge uses the height, the right edge the width
    assert visibility_violations(np.array([1000.0, 990.0]), Z, INTR, margin_px=5.0) == []
    assert len(visibility_violations(np.array([1000.0, 999.0]), Z, INTR, margin_px=5.0)) == 1
