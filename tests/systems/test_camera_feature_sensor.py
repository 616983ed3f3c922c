"""CameraFeatureSensor: features from the plant's camera frame, depths, seeded pixel noise, visibility errors."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import add_robot_and_surface, intrinsics_of
from drake_vsadmit.station.diagram import build_diagram
from drake_vsadmit.systems import CameraFeatureSensor
from drake_vsadmit.systems.camera_feature_sensor import FeatureVisibilityError

CONFIG = Config()
Q0 = np.array(CONFIG.robot.q0_rad)
P_WA = np.asarray(CONFIG.camera.features_W_m)


def expected_features(X_WC):
    """Pinhole projection written out here, independent of the package: s (2N,), Z (N,)."""
    cam = CONFIG.camera
    P = (P_WA - X_WC.translation()) @ X_WC.rotation().matrix()
    s = np.empty(2 * len(P))
    s[0::2] = cam.focal_length_px * P[:, 0] / P[:, 2] + cam.principal_point_px[0]
    s[1::2] = cam.focal_length_px * P[:, 1] / P[:, 2] + cam.principal_point_px[1]
    return s, P[:, 2]


def make_rig(noise_std_px=0.0, seed=0, period=1e-3):
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, CONFIG)
    frame = robot.camera_frame
    sensor = builder.AddSystem(
        CameraFeatureSensor(
            body_index=int(frame.body().index()),
            X_BC=frame.GetFixedPoseInBodyFrame(),
            p_WA=P_WA,
            intrinsics=intrinsics_of(CONFIG),
            period_s=period,
            noise_std_px=noise_std_px,
            seed=seed,
        )
    )
    builder.Connect(robot.plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = robot.plant.GetMyContextFromRoot(context)
    robot.plant.get_actuation_input_port(robot.arm).FixValue(plant_context, np.zeros(6))
    return robot, sensor, diagram, context


def sample(sensor, context, t=0.0):
    """Run the sensor's periodic update at time t; returns (s, s_true, Z) as the update would hold them."""
    context.SetTime(t)
    sensor_context = sensor.GetMyContextFromRoot(context)
    values = sensor.EvalUniquePeriodicDiscreteUpdate(sensor_context)
    return (values.get_vector(i).CopyToVector() for i in range(3))


@pytest.mark.parametrize("dq", [np.zeros(6), np.array([0.05, -0.03, 0.04, 0.02, -0.05, 0.1])])
def test_s_true_is_projection_through_plant_camera_frame(dq):
    robot, sensor, diagram, context = make_rig()
    plant_context = robot.plant.GetMyContextFromRoot(context)
    robot.plant.SetPositions(plant_context, Q0 + dq)
    diagram.ExecuteInitializationEvents(context)
    sensor_context = sensor.GetMyContextFromRoot(context)
    X_WC = robot.camera_frame.CalcPoseInWorld(plant_context)
    s_exp, Z_exp = expected_features(X_WC)
    s_true = sensor.GetOutputPort("s_true").Eval(sensor_context)
    Z = sensor.GetOutputPort("Z").Eval(sensor_context)
    s = sensor.GetOutputPort("s").Eval(sensor_context)
    np.testing.assert_allclose(s_true, s_exp, rtol=1e-12)
    np.testing.assert_allclose(Z, Z_exp, rtol=1e-12)
    np.testing.assert_array_equal(s, s_true)  # no noise configured
    assert np.all(Z > 0)
    np.testing.assert_allclose(sensor.camera_pose(sensor_context).GetAsMatrix4(), X_WC.GetAsMatrix4(), atol=1e-14)


def test_outputs_hold_between_samples():
    robot, sensor, diagram, context = make_rig()
    plant_context = robot.plant.GetMyContextFromRoot(context)
    robot.plant.SetPositions(plant_context, Q0)
    diagram.ExecuteInitializationEvents(context)
    sensor_context = sensor.GetMyContextFromRoot(context)
    held = sensor.GetOutputPort("s_true").Eval(sensor_context).copy()
    # move the arm: the output is a held sample and does not change until the next update
    robot.plant.SetPositions(plant_context, Q0 + 0.02)
    np.testing.assert_array_equal(sensor.GetOutputPort("s_true").Eval(sensor_context), held)
    _, s_new, _ = sample(sensor, context)
    assert not np.allclose(s_new, held)
    np.testing.assert_allclose(
        s_new, expected_features(robot.camera_frame.CalcPoseInWorld(plant_context))[0], rtol=1e-12
    )


def test_built_diagram_camera_matches_plant_frame():
    built = build_diagram(Config(), log=False)
    sensor = built.systems["camera_feature_sensor"]
    context = built.diagram.CreateDefaultContext()
    plant_context = built.robot.plant.GetMyContextFromRoot(context)
    built.robot.plant.SetPositions(plant_context, Q0 + np.array([0.02, 0.01, -0.02, 0.03, 0.01, -0.04]))
    _, s_true, Z = sample(sensor, context)
    s_exp, Z_exp = expected_features(built.robot.camera_frame.CalcPoseInWorld(plant_context))
    np.testing.assert_allclose(s_true, s_exp, rtol=1e-12)
    np.testing.assert_allclose(Z, Z_exp, rtol=1e-12)


def test_pixel_noise_statistics_and_seed():
    sigma, N, period = 0.025, 1500, 1e-3
    robot, sensor, _, context = make_rig(noise_std_px=sigma, seed=4)
    robot.plant.SetPositions(robot.plant.GetMyContextFromRoot(context), Q0)
    errors = []
    for k in range(N):
        s, s_true, _ = sample(sensor, context, t=k * period)
        errors.append(s - s_true)
    e = np.array(errors)
    assert e.shape == (N, 8)
    # a fresh draw every tick and for every coordinate
    assert np.unique(e).size == e.size
    # 5 standard errors on the pooled sample: mean sigma/sqrt(n), std sigma/sqrt(2n)
    n = e.size
    assert abs(e.mean()) < 5 * sigma / np.sqrt(n)
    assert abs(e.std(ddof=1) - sigma) < 5 * sigma / np.sqrt(2 * n)
    # per coordinate (8 tests): a looser bound
    np.testing.assert_array_less(np.abs(e.mean(axis=0)), 5 * sigma / np.sqrt(N))
    np.testing.assert_array_less(np.abs(e.std(axis=0, ddof=1) - sigma), 5 * sigma / np.sqrt(2 * N))

    # same seed: bit-identical samples, whatever the query order; another seed: different samples
    robot2, sensor2, _, context2 = make_rig(noise_std_px=sigma, seed=4)
    robot2.plant.SetPositions(robot2.plant.GetMyContextFromRoot(context2), Q0)
    for k in (37, 3, 1200, 0):
        s, s_true, _ = sample(sensor2, context2, t=k * period)
        np.testing.assert_array_equal(s - s_true, e[k])
    robot3, sensor3, _, context3 = make_rig(noise_std_px=sigma, seed=5)
    robot3.plant.SetPositions(robot3.plant.GetMyContextFromRoot(context3), Q0)
    other = []
    for k in range(20):
        s, s_true, _ = sample(sensor3, context3, t=k * period)
        other.append(s - s_true)
    assert not np.allclose(other, e[:20])


def test_visibility_error_names_point_and_time():
    robot, sensor, _, context = make_rig()
    plant_context = robot.plant.GetMyContextFromRoot(context)
    # turn the base by 90 degrees: the camera looks far away from the features
    robot.plant.SetPositions(plant_context, Q0 + np.array([np.pi / 2, 0, 0, 0, 0, 0]))
    X_WC = robot.camera_frame.CalcPoseInWorld(plant_context)
    s_exp, Z_exp = expected_features(X_WC)
    W, H = CONFIG.camera.image_size_px
    outside = [i for i in range(4) if not (Z_exp[i] > 0 and 0 <= s_exp[2 * i] <= W and 0 <= s_exp[2 * i + 1] <= H)]
    assert outside  # the test set-up really looks away
    with pytest.raises(FeatureVisibilityError) as info:
        list(sample(sensor, context, t=1.234))
    message = str(info.value)
    assert "t = 1.234" in message
    for i in outside:
        assert f"point {i + 1}" in message


def test_visibility_error_behind_camera():
    robot, sensor, _, context = make_rig()
    plant_context = robot.plant.GetMyContextFromRoot(context)
    robot.plant.SetPositions(plant_context, Q0)
    # a sensor whose camera is flipped to look up: every point is behind it
    frame = robot.camera_frame
    flipped = CameraFeatureSensor(
        body_index=int(frame.body().index()),
        X_BC=frame.GetFixedPoseInBodyFrame() @ RigidTransform(RollPitchYaw(np.pi, 0.0, 0.0), np.zeros(3)),
        p_WA=P_WA,
        intrinsics=intrinsics_of(CONFIG),
    )
    ctx = flipped.CreateDefaultContext()
    poses = robot.plant.get_body_poses_output_port().Eval(plant_context)
    flipped.get_input_port(0).FixValue(ctx, AbstractValue.Make(list(poses)))
    ctx.SetTime(0.5)
    with pytest.raises(FeatureVisibilityError) as info:
        flipped.EvalUniquePeriodicDiscreteUpdate(ctx)
    message = str(info.value)
    assert "behind the camera" in message and "t = 0.5000" in message
    for i in range(4):
        assert f"point {i + 1}" in message


def test_visibility_error_during_simulation_initialization():
    robot, _, diagram, context = make_rig()
    robot.plant.SetPositions(robot.plant.GetMyContextFromRoot(context), Q0 + np.array([np.pi / 2, 0, 0, 0, 0, 0]))
    with pytest.raises(FeatureVisibilityError, match="point"):
        diagram.ExecuteInitializationEvents(context)


def test_visibility_error_names_only_the_offending_point():
    """Three points in view and one behind the camera: only the one behind may be reported."""
    intr = intrinsics_of(CONFIG)
    points = np.array([[0.05, 0.0, 1.0], [-0.05, 0.02, 1.0], [0.0, 0.05, 0.8], [0.0, 0.0, -1.0]])
    # The camera at the world origin.
    sensor = CameraFeatureSensor(body_index=0, X_BC=RigidTransform(), p_WA=points, intrinsics=intr)
    ctx = sensor.CreateDefaultContext()
    sensor.get_input_port(0).FixValue(ctx, AbstractValue.Make([RigidTransform()]))
    # the first three are well inside the image
    s_exp = intr.focal_length_px * points[:3, :2] / points[:3, 2:] + [intr.cx_px, intr.cy_px]
    assert np.all((s_exp > 100) & (s_exp < 924))
    with pytest.raises(FeatureVisibilityError) as info:
        sensor.EvalUniquePeriodicDiscreteUpdate(ctx)
    message = str(info.value)
    assert "point 4 is behind the camera" in message
    for i in (1, 2, 3):
        assert f"point {i} " not in message, message
