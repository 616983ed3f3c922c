"""Desired tool path p_d(t) (paper eqs. 52-53) and force command F_d(t)."""

import numpy as np
import pytest

from drake_vsadmit.config import TrajectoryConfig
from drake_vsadmit.geometry.trajectory import desired_force, desired_tool_position

CFG = TrajectoryConfig()


def p_d(t):
    return desired_tool_position(t, CFG)[0]


def test_initial_point_is_eq52_at_zero():
    # eq. (52): (0.3, 0.05, 0.4005 + 2^3/80)
    np.testing.assert_allclose(p_d(0.0), [0.3, 0.05, 0.5005], atol=1e-12)


@pytest.mark.parametrize("t", [0.0, 0.3, 1.0, 1.7, 1.99])
def test_approach_matches_eq52(t):
    np.testing.assert_allclose(p_d(t), [0.3, 0.05, 0.4005 + (2.0 - t) ** 3 / 80.0], atol=1e-12)


@pytest.mark.parametrize("t", [2.0, 2.4, 2.999])
def test_hold_value(t):
    p, v, a = desired_tool_position(t, CFG)
    np.testing.assert_allclose(p, [0.3, 0.05, 0.4005], atol=1e-12)
    np.testing.assert_array_equal(v, np.zeros(3))
    np.testing.assert_array_equal(a, np.zeros(3))


@pytest.mark.parametrize("t", [3.0, 4.2, 9.5, 20.0])
def test_circle_matches_eq53(t):
    expected = [0.3 + 0.05 * np.sin((t - 3.0) / 2.0), 0.05 * np.cos((t - 3.0) / 2.0), 0.4]
    np.testing.assert_allclose(p_d(t), expected, atol=1e-12)


def test_circle_radius_and_centre():
    pts = np.array([p_d(t) for t in np.linspace(3.0, 20.0, 200)])
    r = np.linalg.norm(pts[:, :2] - [0.3, 0.0], axis=1)
    np.testing.assert_allclose(r, 0.05, atol=1e-12)
    np.testing.assert_allclose(pts[:, 2], 0.4, atol=1e-15)


@pytest.mark.parametrize("t", [0.2, 0.9, 1.6, 2.5, 3.3, 7.0, 15.0, 19.9])
def test_velocity_and_acceleration_against_finite_differences(t):
    h = 1e-5
    p, v, a = desired_tool_position(t, CFG)
    pp, vp, _ = desired_tool_position(t + h, CFG)
    pm, vm, _ = desired_tool_position(t - h, CFG)
    np.testing.assert_allclose(v, (pp - pm) / (2 * h), atol=1e-9)
    np.testing.assert_allclose(a, (vp - vm) / (2 * h), atol=1e-9)
    np.testing.assert_allclose(a, (pp - 2 * p + pm) / h**2, atol=1e-4)


def test_approach_is_moving_and_circle_speed():
    _, v, _ = desired_tool_position(1.0, CFG)
    assert v[2] == pytest.approx(-3.0 / 80.0, rel=1e-12)  # d/dt (2 - t)^3 / 80 at t = 1
    for t in (3.0, 8.0, 17.0):
        _, v, a = desired_tool_position(t, CFG)
        assert np.linalg.norm(v) == pytest.approx(0.05 * 0.5, rel=1e-12)
        assert np.linalg.norm(a) == pytest.approx(0.05 * 0.25, rel=1e-12)


def test_continuity_at_end_of_approach():
    eps = 1e-9
    p_before, v_before, a_before = desired_tool_position(2.0 - eps, CFG)
    p_at, v_at, a_at = desired_tool_position(2.0, CFG)
    np.testing.assert_allclose(p_before, p_at, atol=1e-12)
    # the cubic has zero slope and curvature at t = 2: velocity and acceleration are continuous too
    np.testing.assert_allclose(v_before, v_at, atol=1e-12)
    np.testing.assert_allclose(a_before, a_at, atol=1e-8)


def test_documented_step_at_start_of_circle():
    eps = 1e-9
    p_before, v_before, _ = desired_tool_position(3.0 - eps, CFG)
    p_at, v_at, _ = desired_tool_position(3.0, CFG)
    # 0.5 mm step down in z, x and y continuous
    np.testing.assert_allclose(p_at - p_before, [0.0, 0.0, -0.0005], atol=1e-9)
    # velocity step: from rest to R w along +x
    np.testing.assert_allclose(v_before, 0.0, atol=1e-15)
    np.testing.assert_allclose(v_at, [0.025, 0.0, 0.0], atol=1e-12)


def test_desired_force():
    for t in (0.0, 1.0, 2.5, 2.999999):
        assert desired_force(t, CFG) == 0.0
    for t in (3.0, 3.5, 10.0, 20.0):
        assert desired_force(t, CFG) == 10.0
