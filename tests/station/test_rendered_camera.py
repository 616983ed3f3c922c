"""The rendered eye-in-hand camera: Drake's pixel convention, detection accuracy at 1024², occlusion,
wiring and roles."""

import time

import numpy as np
import pytest
from pydrake.geometry import (
    Box,
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    GeometryInstance,
    MakeRenderEngineVtk,
    PerceptionProperties,
    RenderCameraCore,
    RenderEngineVtkParams,
    RenderLabel,
    Rgba,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput
from pydrake.systems.sensors import RgbdSensor

from drake_vsadmit.config import Config
from drake_vsadmit.geometry.camera import PinholeIntrinsics, points_in_camera
from drake_vsadmit.geometry.markers import detect_markers
from drake_vsadmit.geometry.sphere_image import sphere_bias_px
from drake_vsadmit.model.faults import CameraFaults
from drake_vsadmit.model.robot import add_robot_and_surface, intrinsics_of
from drake_vsadmit.station.rendered_camera import (
    MARKER_LABEL_BASE,
    AddRenderedFeatureCamera,
    RenderedCameraParams,
    camera_info_of,
    hide_from_perception,
)
from drake_vsadmit.systems.feature_detector import MarkersNotFoundError

CONFIG = Config()
Q0 = np.array(CONFIG.robot.q0_rad)
P_WA = np.asarray(CONFIG.camera.features_W_m)
SMALL = PinholeIntrinsics(focal_length_px=250.0, cx_px=128.0, cy_px=128.0, width_px=256, height_px=256)


@pytest.mark.parametrize("c", [32.0, 32.5, 31.75])
def test_drake_vtk_pixel_centres_are_at_half_integers(c):
    """A sphere on the optical axis images to a disc centred on the principal point.  Our convention
    (pixel (i, j) centre at (j + 0.5, i + 0.5)) gives that centroid with CameraInfo's (c_x, c_y)
    unchanged; CameraInfo's documented convention (first pixel centre at u = 0) would put it at c + 0.5."""
    intr = PinholeIntrinsics(focal_length_px=64.0, cx_px=c, cy_px=c, width_px=64, height_px=64)
    builder = DiagramBuilder()
    sg = builder.AddSystem(SceneGraph())
    sg.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams(backend="EGL")))
    src = sg.RegisterSource("test")
    gid = sg.RegisterAnchoredGeometry(src, GeometryInstance(RigidTransform([0.0, 0.0, 1.0]), Sphere(0.15), "ball"))
    props = PerceptionProperties()
    props.AddProperty("phong", "diffuse", Rgba(1.0, 0.0, 0.0, 1.0))
    sg.AssignRole(src, gid, props)
    core = RenderCameraCore("vtk", camera_info_of(intr), ClippingRange(0.1, 10.0), RigidTransform())
    cam = builder.AddSystem(
        RgbdSensor(
            SceneGraph.world_frame_id(),
            RigidTransform(),
            ColorRenderCamera(core, False),
            DepthRenderCamera(core, DepthRange(0.2, 5.0)),
        )
    )
    builder.Connect(sg.get_query_output_port(), cam.query_object_input_port())
    diagram = builder.Build()
    ctx = cam.GetMyContextFromRoot(diagram.CreateDefaultContext())
    det = detect_markers(cam.color_image_output_port().Eval(ctx).data, [(1.0, 0.0, 0.0)])
    assert det.status == ("ok",)
    # Symmetric about the principal point for c on a pixel boundary or centre: exact; else digitisation.
    tol = 1e-9 if c * 2 == round(c * 2) else 0.1
    np.testing.assert_allclose(det.centroids_px[0], [c, c], atol=tol)


def build_default_scene(intrinsics=None, params=None, occluders=()):
    """Default scene (add_robot_and_surface(Config())) with the rendered camera; occluders are
    (X_WO, Box) perception-only geometries added to the scene."""
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, CONFIG)
    cam = AddRenderedFeatureCamera(
        builder,
        plant=robot.plant,
        scene_graph=robot.scene_graph,
        camera_frame=robot.camera_frame,
        p_WA=P_WA,
        intrinsics=intrinsics or intrinsics_of(CONFIG),
        params=params or RenderedCameraParams(),
    )
    for k, (X_WO, shape) in enumerate(occluders):
        gid = robot.scene_graph.RegisterAnchoredGeometry(cam.source_id, GeometryInstance(X_WO, shape, f"occluder{k}"))
        props = PerceptionProperties()
        props.AddProperty("phong", "diffuse", Rgba(0.5, 0.5, 0.5, 1.0))
        robot.scene_graph.AssignRole(cam.source_id, gid, props)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    robot.plant.SetPositions(robot.plant.GetMyContextFromRoot(context), Q0)
    return robot, cam, diagram, context


def camera_pose_at(robot, q):
    ctx = robot.plant.CreateDefaultContext()
    robot.plant.SetPositions(ctx, q)
    return robot.camera_frame.CalcPoseInWorld(ctx)


def test_roles_markers_perceived_and_illustrated_not_colliding_surface_invisible():
    robot, cam, _, _ = build_default_scene(intrinsics=SMALL)
    inspector = robot.scene_graph.model_inspector()
    assert len(cam.marker_geometry_ids) == 4
    for gid in cam.marker_geometry_ids:
        assert inspector.GetPerceptionProperties(gid) is not None
        assert inspector.GetIllustrationProperties(gid) is not None
        assert inspector.GetProximityProperties(gid) is None
        assert inspector.GetFrameId(gid) == SceneGraph.world_frame_id()
    labels = [inspector.GetPerceptionProperties(g).GetProperty("label", "id") for g in cam.marker_geometry_ids]
    assert labels == [RenderLabel(MARKER_LABEL_BASE + k) for k in (1, 2, 3, 4)]
    (surface,) = cam.hidden_geometry_ids
    assert inspector.GetName(surface) == "surface_visual"
    assert inspector.GetPerceptionProperties(surface) is None
    assert inspector.GetIllustrationProperties(surface) is not None  # Meshcat still shows it
    arm = [g for g in inspector.GetAllGeometryIds() if inspector.GetName(g).startswith("sd7_700::")]
    assert any(inspector.GetPerceptionProperties(g) is not None for g in arm)


def test_default_scene_at_1024_matches_the_analytic_projection():
    """The paper's geometry (markers 0.58-0.60 m away, up to 256 px off centre) at 1024², f = 1000 px:
    q(0) and 7 nearby poses (random sub-pixel positions)."""
    robot, cam, diagram, context = build_default_scene()
    pc = robot.plant.GetMyContextFromRoot(context)
    dc = cam.detector.GetMyContextFromRoot(context)
    sc = cam.sensor.GetMyContextFromRoot(context)
    intr = intrinsics_of(CONFIG)
    radius = RenderedCameraParams().marker_radius_m
    rng = np.random.default_rng(7)
    err, err_raw, z_err, bias, t_render, t_detect = [], [], [], [], [], []
    for i in range(8):
        q = Q0 + (0.0 if i == 0 else 0.01 * rng.standard_normal(6))
        robot.plant.SetPositions(pc, q)
        t0 = time.perf_counter()
        cam.color_image.Eval(sc)
        t1 = time.perf_counter()
        cam.depth_image.Eval(sc)
        t2 = time.perf_counter()
        values = cam.detector.EvalUniquePeriodicDiscreteUpdate(dc)
        t3 = time.perf_counter()
        if i:
            t_render.append(t1 - t0)
            t_detect.append(t3 - t2)
        s, Z, valid, s_true, Z_true, status = (values.get_vector(k).CopyToVector() for k in range(6))
        assert valid.tolist() == [1.0] * 4, status
        X_WC = camera_pose_at(robot, q)
        p_C = points_in_camera(X_WC.rotation().matrix(), X_WC.translation(), P_WA)
        b = sphere_bias_px(p_C, radius, intr).ravel()
        err.append(s - s_true)
        err_raw.append(s - s_true + b)  # what the centroid was before the bias correction
        bias.append(b)
        z_err.append(Z - Z_true)
    err, err_raw, bias, z_err = map(np.array, (err, err_raw, bias, z_err))
    rms = np.sqrt(np.mean(err**2))
    print(
        f"\n1024² render {1e3 * np.median(t_render):.1f} ms, detector {1e3 * np.median(t_detect):.1f} ms; "
        f"error RMS {rms:.4f} px, max {np.abs(err).max():.4f} px (uncorrected RMS "
        f"{np.sqrt(np.mean(err_raw**2)):.4f}, max {np.abs(err_raw).max():.4f}); sphere bias up to "
        f"{np.abs(bias).max():.4f} px; |Z error| up to {1e3 * np.abs(z_err).max():.4f} mm"
    )
    # Measured over 60 such frames: RMS 0.038 px, max 0.15 px (digitisation of the ~17 px radius
    # silhouettes); here (seed 7, 8 frames) RMS 0.030 and max 0.065.
    assert rms < 0.06
    assert np.abs(err).max() < 0.2
    assert abs(err.mean()) < 0.02  # no bias left
    # The sphere bias for the 10 mm markers is up to 0.08 px, pointing away from the principal point;
    # without the correction the mean error points that way.
    assert 0.03 < np.abs(bias).max() < 0.1
    assert np.mean(err_raw * np.sign(bias)) > np.mean(err * np.sign(bias)) + 0.01
    # Depth from the depth image (front surface + R d_z): measured within 0.03 mm.
    assert np.abs(z_err).max() < 1e-4


def occluder_towards(X_WC, p_W, fraction, size, offset_C=(0.0, 0.0)):
    """A thin box facing the camera at ``fraction`` of the way from camera to p_W, shifted by offset_C
    (camera x, y) [m]."""
    R = X_WC.rotation()
    p = X_WC.translation() + fraction * (p_W - X_WC.translation()) + R @ np.array([*offset_C, 0.0])
    return RigidTransform(RotationMatrix(R), p), Box(size, size, 0.002)


def test_markers_hidden_by_occluders_are_reported():
    X_WC = camera_pose_at(build_default_scene(intrinsics=SMALL)[0], Q0)
    occluders = [
        occluder_towards(X_WC, P_WA[0], 0.5, 0.03),  # hides A1 entirely
        occluder_towards(X_WC, P_WA[1], 0.5, 0.03, offset_C=(0.015, 0.0)),  # its edge crosses A2's centre
    ]
    _, cam, diagram, context = build_default_scene(intrinsics=SMALL, occluders=occluders)
    dc = cam.detector.GetMyContextFromRoot(context)
    # A frame after the first (the first must see every marker: test_markers_missing_from_the_first_frame_...).
    dc.SetDiscreteState(cam.detector.EvalUniquePeriodicDiscreteUpdate(dc))
    status = cam.detector.status_names(cam.status.Eval(dc))
    assert status[0] == "missing"
    assert status[1] in ("partial", "ambiguous")  # half a marker, next to the (shaded) occluder
    assert status[2:] == ["ok", "ok"]
    np.testing.assert_array_equal(cam.valid.Eval(dc), [0.0, 0.0, 1.0, 1.0])
    assert np.all(np.isnan(cam.s.Eval(dc)[:4]))  # never seen: nothing to hold
    np.testing.assert_allclose(cam.s.Eval(dc)[4:], cam.s_true.Eval(dc)[4:], atol=0.3)  # 256², r = 4 px


def test_an_occlusion_window_puts_an_occluder_between_the_camera_and_its_marker():
    """faults.occlusions [[2, 0.1, 0.2]]: from 0.1 s to 0.3 s a grey sphere on the ray from the camera to A2, at
    half the distance and subtending twice A2's angle, hides it: the detector finds A2 missing (invalid, its
    features held) and the others ok; before and after, the sphere waits behind the camera and A2 is ok."""
    params = RenderedCameraParams(period_s=0.05, faults=CameraFaults(occlusions=((2, 0.1, 0.2),)))
    robot, cam, diagram, context = build_default_scene(intrinsics=SMALL, params=params)
    inspector = robot.scene_graph.model_inspector()
    (occluder,) = cam.occluder_geometry_ids
    assert inspector.GetPerceptionProperties(occluder) is not None
    assert inspector.GetIllustrationProperties(occluder) is None and inspector.GetProximityProperties(occluder) is None
    assert inspector.GetShape(occluder).radius() == pytest.approx(params.marker_radius_m)  # 2 x 0.5 x R
    diagram.ExecuteInitializationEvents(context)
    dc = cam.detector.GetMyContextFromRoot(context)
    first = cam.s.Eval(dc).copy()
    X_WC = camera_pose_at(robot, Q0)
    statuses = {}
    for t in (0.05, 0.1, 0.25, 0.35):
        context.SetTime(t)
        X_WO = robot.scene_graph.get_query_output_port().Eval(
            robot.scene_graph.GetMyContextFromRoot(context)
        ).GetPoseInWorld(occluder)
        dc.SetDiscreteState(cam.detector.EvalUniquePeriodicDiscreteUpdate(dc))
        statuses[t] = cam.detector.status_names(cam.status.Eval(dc))
        if 0.1 <= t < 0.3:
            np.testing.assert_allclose(X_WO.translation(), 0.5 * (X_WC.translation() + P_WA[1]), atol=1e-12)
            np.testing.assert_array_equal(cam.valid.Eval(dc), [1.0, 0.0, 1.0, 1.0])
            np.testing.assert_array_equal(cam.s.Eval(dc)[2:4], first[2:4])  # held
        else:
            p_CO = X_WC.inverse() @ X_WO.translation()
            assert p_CO[2] == pytest.approx(-1.0)  # behind the camera
    assert statuses == {0.05: ["ok"] * 4, 0.1: ["ok", "missing", "ok", "ok"], 0.25: ["ok", "missing", "ok", "ok"],
                        0.35: ["ok"] * 4}  # fmt: skip


@pytest.mark.parametrize(
    "intrinsics, radius_m, marker, status",
    [
        (PinholeIntrinsics(focal_length_px=40.0, cx_px=20.0, cy_px=20.0, width_px=40, height_px=40), 0.01, 1,
         "missing"),  # 40² px image: markers of 0.7 px radius, under min_component_px
        (SMALL, 0.0008, 1, "missing"),  # 0.8 mm markers: 0.1 px² each
        (SMALL, 0.06, 1, "ambiguous"),  # 60 mm markers touch each other in the image
    ],
)  # fmt: skip
def test_markers_missing_from_the_first_frame_stop_the_run_naming_the_detector(intrinsics, radius_m, marker, status):
    _, cam, diagram, context = build_default_scene(
        intrinsics=intrinsics, params=RenderedCameraParams(marker_radius_m=radius_m)
    )
    blame = rf"^FeatureDetector at t = 0.0000 s: markers not found in the first frame .*: A{marker} {status} \("
    with pytest.raises(MarkersNotFoundError, match=blame):
        diagram.ExecuteInitializationEvents(context)


def test_latency_and_faults_reach_the_detector():
    faults = CameraFaults(drop_probability=0.2, outages_s=((0.5, 0.1),))
    params = RenderedCameraParams(period_s=0.05, latency_s=0.02, delivery_period_s=0.01, faults=faults, seed=3)
    _, cam, _, _ = build_default_scene(intrinsics=SMALL, params=params)
    d = cam.detector
    assert (d.period_s, d.latency_s, d.faults) == (0.05, 0.02, faults)
    # Two periodic updates (the camera's frames and the delivery tick): no unique one.
    assert d.GetUniquePeriodicDiscreteUpdateAttribute() is None


def test_kinematic_depth_source_renders_no_depth_image():
    params = RenderedCameraParams(depth_source="kinematics", period_s=0.05)
    _, cam, diagram, context = build_default_scene(intrinsics=SMALL, params=params)
    assert not cam.detector.depth_image_input.HasValue(cam.detector.GetMyContextFromRoot(context))
    diagram.ExecuteInitializationEvents(context)
    dc = cam.detector.GetMyContextFromRoot(context)
    np.testing.assert_array_equal(cam.Z.Eval(dc), cam.Z_true.Eval(dc))
    np.testing.assert_array_equal(cam.valid.Eval(dc), 1.0)
    assert cam.detector.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 0.05


def test_runs_in_a_simulator_at_the_camera_rate():
    """256², arm held against gravity and drifting with a small initial velocity: every 1/30 s sample is
    valid and close to the ground truth taken at the same instant."""
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, CONFIG)
    cam = AddRenderedFeatureCamera(
        builder,
        plant=robot.plant,
        scene_graph=robot.scene_graph,
        camera_frame=robot.camera_frame,
        p_WA=P_WA,
        intrinsics=SMALL,
    )
    logs = [LogVectorOutput(port, builder, publish_period=1.0 / 30.0) for port in (cam.s, cam.s_true, cam.valid)]
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant, pc = robot.plant, robot.plant.GetMyContextFromRoot(context)
    plant.SetPositions(pc, Q0)
    plant.get_actuation_input_port(robot.arm).FixValue(pc, -plant.CalcGravityGeneralizedForces(pc))
    plant.SetVelocities(pc, [0.05, -0.05, 0.05, 0.0, 0.05, 0.1])
    Simulator(diagram, context).AdvanceTo(0.3)
    s, s_true, valid = (log.FindLog(context) for log in logs)
    np.testing.assert_allclose(s.sample_times(), np.arange(10) / 30.0, atol=1e-9)
    np.testing.assert_array_equal(valid.data(), 1.0)
    assert np.ptp(s_true.data(), axis=1).max() > 2.0  # the features moved
    assert np.abs(s.data() - s_true.data()).max() < 0.3  # 256², 4 px radius markers


def test_wiring_errors_are_clear():
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, CONFIG)
    kw = dict(plant=robot.plant, scene_graph=robot.scene_graph, camera_frame=robot.camera_frame, intrinsics=SMALL)
    with pytest.raises(ValueError, match="3 colours for 4 markers"):
        AddRenderedFeatureCamera(
            builder, p_WA=P_WA, params=RenderedCameraParams(marker_colors_rgb=((1, 0, 0),) * 3), **kw
        )
    with pytest.raises(ValueError, match="no geometry named 'floor'"):
        hide_from_perception(robot.scene_graph, ["floor"])
    AddRenderedFeatureCamera(builder, p_WA=P_WA, **kw)
    with pytest.raises(ValueError, match="already has a source named 'feature_camera'"):
        AddRenderedFeatureCamera(builder, p_WA=P_WA, **kw)
