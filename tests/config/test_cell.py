"""The cell's sections validate their own fields, naming them by dotted path."""

import pytest

from drake_vsadmit.config import CameraConfig, ConfigError, FaultsConfig, ForceSensorConfig, RobotConfig, SurfaceConfig


def test_defaults_validate():
    RobotConfig().validate()
    CameraConfig().validate()
    SurfaceConfig().validate()
    ForceSensorConfig().validate()
    FaultsConfig().validate(n_points=4, n_joints=6)


def test_robot_velocities_must_match_the_positions():
    with pytest.raises(ConfigError) as info:
        RobotConfig(q0_rad=[0.0] * 7).validate()
    assert str(info.value).startswith(
        "invalid configuration: robot.q0_rad = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]; "
        "allowed: one position per joint, as many as robot.v0_rad_per_s has (6;"
    )
    RobotConfig(q0_rad=[0.0] * 7, v0_rad_per_s=[0.0] * 7).validate()


def test_coincident_features_are_refused_naming_the_later_one():
    points = [[0.5, 0.0, 0.3], [0.4, 0.0, 0.3], [0.5, 0.0, 0.3 + 1e-7], [0.4, 0.1, 0.3]]
    with pytest.raises(ConfigError) as info:
        CameraConfig(features_W_m=points).validate()
    assert "camera.features_W_m[2] = [0.5, 0.0, 0.3000001]; allowed: a point distinct from camera.features_W_m[0]" in (
        str(info.value)
    )
    points[2] = [0.5, 0.0, 0.3 + 2e-6]  # 2 µm apart: distinct (the bound is 1 µm)
    CameraConfig(features_W_m=points).validate()


def test_camera_needs_four_points():
    with pytest.raises(ConfigError, match=r"camera\.features_W_m = .*; allowed: exactly 4 points \[x, y, z\]"):
        CameraConfig(features_W_m=[[0.5, 0.0, 0.3]] * 3).validate()


def test_surface_static_friction_is_not_below_dynamic():
    SurfaceConfig(friction=0.3, static_friction_ratio=1.0).validate()
    with pytest.raises(ConfigError, match=r"surface\.static_friction_ratio = 0\.99"):
        SurfaceConfig(friction=0.3, static_friction_ratio=0.99).validate()


def test_fault_counts_come_from_the_caller():
    occluded = FaultsConfig(occlusions=[[5, 1.0, 0.5]])
    occluded.validate(n_points=5, n_joints=6)
    with pytest.raises(ConfigError) as info:
        occluded.validate(n_points=4, n_joints=6)
    assert str(info.value) == (
        "invalid configuration: faults.occlusions[0] = [5, 1.0, 0.5]; allowed: a feature number 1..4 first"
    )
    weak = FaultsConfig(joint_torque_scale=[1.0, 0.5, 1.0])
    weak.validate(n_points=4, n_joints=3)
    with pytest.raises(ConfigError, match=r"faults\.joint_torque_scale = .*\(got 3\)"):
        weak.validate(n_points=4, n_joints=6)
    with pytest.raises(
        ConfigError, match=r"faults\.camera_drop_probability = 1\.0; allowed: a probability in \[0, 1\)"
    ):
        FaultsConfig(camera_drop_probability=1.0).validate(n_points=4, n_joints=6)


@pytest.mark.parametrize("window", [[1.0], [1.0, -0.5], [-1.0, 0.5], [1.0, float("nan")]])
def test_tare_window_is_empty_or_start_and_duration(window):
    assert ForceSensorConfig().tare_window_s == []  # off, the paper's sensor
    ForceSensorConfig(tare_window_s=[2.5, 0.4]).validate()
    with pytest.raises(ConfigError, match=r"force_sensor\.tare_window_s = .*; allowed: \[\] \(off\) or \[start_s"):
        ForceSensorConfig(tare_window_s=window).validate()
