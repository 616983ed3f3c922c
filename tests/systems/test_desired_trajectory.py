"""DesiredTrajectory: ports against the trajectory functions, feature derivatives, depths, initial projection."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant

from drake_vsadmit.config import Config
from drake_vsadmit.geometry.camera import points_in_camera, project
from drake_vsadmit.geometry.trajectory import desired_force, desired_tool_position
from drake_vsadmit.model.robot import add_arm, intrinsics_of, nominal_task_geometry
from drake_vsadmit.systems import DesiredTrajectory

CONFIG = Config()
R_WT, X_TC = nominal_task_geometry(CONFIG)
P_WA = np.asarray(CONFIG.camera.features_W_m)
INTR = intrinsics_of(CONFIG)
TRAJ = CONFIG.trajectory

SYSTEM = DesiredTrajectory(cfg=TRAJ, R_WT=R_WT, X_TC=X_TC, p_WA=P_WA, intrinsics=INTR)
FEATURE_PORTS = ("s_d", "s_d_dot", "s_d_ddot")


def _eval(t, name, system=SYSTEM):
    context = system.CreateDefaultContext()
    context.SetTime(t)
    return system.GetOutputPort(name).Eval(context).copy()


def test_port_sizes():
    for name in ("p_d", "p_d_dot", "p_d_ddot"):
        assert SYSTEM.GetOutputPort(name).size() == 3
    assert SYSTEM.GetOutputPort("F_d").size() == 1
    for name in FEATURE_PORTS:
        assert SYSTEM.GetOutputPort(name).size() == 2 * len(P_WA)
    assert SYSTEM.GetOutputPort("Z_d").size() == len(P_WA)
    assert SYSTEM.num_input_ports() == 0


@pytest.mark.parametrize("t", [0.0, 0.4, 1.999, 2.0, 2.7, 2.999, 3.0, 3.5, 9.0, 19.9, 25.0])
def test_positions_and_force_match_trajectory_functions(t):
    p, v, a = desired_tool_position(t, TRAJ)
    np.testing.assert_array_equal(_eval(t, "p_d"), p)
    np.testing.assert_array_equal(_eval(t, "p_d_dot"), v)
    np.testing.assert_array_equal(_eval(t, "p_d_ddot"), a)
    assert _eval(t, "F_d")[0] == desired_force(t, TRAJ)


def test_force_command_switches_at_force_start():
    assert _eval(TRAJ.force_start_s - 1e-9, "F_d")[0] == 0.0
    assert _eval(TRAJ.force_start_s, "F_d")[0] == TRAJ.force_N
    assert _eval(TRAJ.force_start_s + 5.0, "F_d")[0] == TRAJ.force_N


def test_trajectory_functions_follow_eq_52_53():
    """Independent closed forms: eq. 52 (cubic approach), the hold, eq. 53 (circle)."""
    for t in (0.0, 0.7, 1.5):
        d = TRAJ.approach_end_s - t
        expected = np.array(TRAJ.approach_target_W_m) + [0.0, 0.0, TRAJ.approach_cubic_m_per_s3 * d**3]
        np.testing.assert_allclose(desired_tool_position(t, TRAJ)[0], expected, atol=1e-15)
    np.testing.assert_allclose(desired_tool_position(0.0, TRAJ)[0], [0.3, 0.05, 0.5005], atol=1e-15)
    np.testing.assert_array_equal(desired_tool_position(2.5, TRAJ)[0], TRAJ.approach_target_W_m)
    for t in (3.0, 4.2, 11.0):
        th = TRAJ.circle_rate_rad_per_s * (t - TRAJ.hold_end_s)
        c, R = np.array(TRAJ.circle_center_W_m), TRAJ.circle_radius_m
        np.testing.assert_allclose(
            desired_tool_position(t, TRAJ)[0], c + [R * np.sin(th), R * np.cos(th), 0.0], atol=1e-15
        )


# Times well inside each phase: approach, hold, circle.
PHASE_TIMES = [0.3, 1.2, 1.9, 2.4, 2.8, 3.2, 5.0, 12.0]


@pytest.mark.parametrize("t", PHASE_TIMES)
def test_position_derivatives_match_finite_differences(t):
    h = 1e-4
    pp, p0, pm = (_eval(t + d, "p_d") for d in (h, 0.0, -h))
    vp, v0, vm = (_eval(t + d, "p_d_dot") for d in (h, 0.0, -h))
    a0 = _eval(t, "p_d_ddot")
    np.testing.assert_allclose((pp - pm) / (2 * h), v0, rtol=0, atol=1e-9)
    np.testing.assert_allclose((vp - vm) / (2 * h), a0, rtol=0, atol=1e-9)


@pytest.mark.parametrize("t", PHASE_TIMES)
def test_feature_derivatives_match_central_finite_differences(t):
    h = 1e-4
    sp, s0, sm = (_eval(t + d, "s_d") for d in (h, 0.0, -h))
    dp, d0, dm = (_eval(t + d, "s_d_dot") for d in (h, 0.0, -h))
    a0 = _eval(t, "s_d_ddot")
    scale_v = max(np.max(np.abs(d0)), 1.0)
    scale_a = max(np.max(np.abs(a0)), 1.0)
    # Truncation ~ h^2 s'''/6, rounding ~ eps |s| / h: both far below these bounds.
    np.testing.assert_allclose((sp - sm) / (2 * h), d0, rtol=0, atol=1e-6 * scale_v)
    np.testing.assert_allclose((dp - dm) / (2 * h), a0, rtol=0, atol=1e-6 * scale_a)
    np.testing.assert_allclose((sp - 2 * s0 + sm) / h**2, a0, rtol=0, atol=1e-4 * scale_a)


def test_features_move_only_when_the_tool_moves():
    hold = 0.5 * (TRAJ.approach_end_s + TRAJ.hold_end_s)
    np.testing.assert_array_equal(_eval(hold, "s_d_dot"), 0.0)
    np.testing.assert_array_equal(_eval(hold, "s_d_ddot"), 0.0)
    assert np.max(np.abs(_eval(1.0, "s_d_dot"))) > 1.0
    assert np.max(np.abs(_eval(5.0, "s_d_dot"))) > 1.0


@pytest.mark.parametrize("t", np.linspace(0.0, 20.0, 41))
def test_depths_positive_and_features_inside_image(t):
    Z = _eval(t, "Z_d")
    assert np.all(Z > 0)
    s = _eval(t, "s_d")
    assert np.all((s[0::2] > 0) & (s[0::2] < INTR.width_px))
    assert np.all((s[1::2] > 0) & (s[1::2] < INTR.height_px))


def test_initial_features_are_projection_from_the_camera_pose_at_p_d0():
    """Tool pose at p_d(0) with the orientation of q0, composed with X_TC, projected: equals s_d(0)."""
    p_d0 = desired_tool_position(0.0, TRAJ)[0]
    X_WC = RigidTransform(RotationMatrix(R_WT), p_d0) @ X_TC
    p_C = points_in_camera(X_WC.rotation().matrix(), X_WC.translation(), P_WA)
    np.testing.assert_allclose(_eval(0.0, "s_d"), project(p_C, INTR), rtol=1e-12)
    np.testing.assert_allclose(_eval(0.0, "Z_d"), p_C[:, 2], rtol=1e-12)


def test_camera_pose_is_the_q0_camera_translated_with_the_tool():
    """Independent of nominal_task_geometry: the camera frame of the arm at q0 moved by p_d(t) - p_tool(q0)."""
    plant = MultibodyPlant(0.0)
    add_arm(plant, CONFIG.robot)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, np.asarray(CONFIG.robot.q0_rad))
    X_WT0 = plant.GetFrameByName(CONFIG.robot.tool_tip_frame).CalcPoseInWorld(ctx)
    X_WC0 = plant.GetFrameByName(CONFIG.robot.camera_frame).CalcPoseInWorld(ctx)
    np.testing.assert_allclose(R_WT, X_WT0.rotation().matrix(), atol=1e-14)
    np.testing.assert_allclose(SYSTEM.R_WC, X_WC0.rotation().matrix(), atol=1e-12)
    for t in (0.0, 2.5, 6.0):
        p_WC = X_WC0.translation() + desired_tool_position(t, TRAJ)[0] - X_WT0.translation()
        p_C = points_in_camera(X_WC0.rotation().matrix(), p_WC, P_WA)
        np.testing.assert_allclose(_eval(t, "s_d"), project(p_C, INTR), rtol=1e-10)
        np.testing.assert_allclose(_eval(t, "Z_d"), p_C[:, 2], rtol=1e-10)


def test_features_at_equals_ports():
    for t in (0.5, 4.0):
        s, sd, sdd, Z = SYSTEM.features_at(t)
        for name, x in zip((*FEATURE_PORTS, "Z_d"), (s, sd, sdd, Z), strict=True):
            np.testing.assert_array_equal(_eval(t, name), x)
