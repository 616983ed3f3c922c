"""FeatureDetector through its ports on synthetic images drawn from a known camera pose."""

import re

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from drake_vsadmit.geometry.camera import PinholeIntrinsics, points_in_camera, project
from drake_vsadmit.geometry.markers import ImageSizeError
from drake_vsadmit.geometry.sphere_image import sphere_image_ellipse
from drake_vsadmit.systems.feature_detector import FeatureDetector, MarkersNotFoundError
from tests.synthetic_images import blank, draw_disc

INTR = PinholeIntrinsics(focal_length_px=300.0, cx_px=160.0, cy_px=120.0, width_px=320, height_px=240)
COLORS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 1.0))
P_WA = np.array([[0.55, 0.05, 0.3], [0.55, -0.05, 0.3], [0.45, -0.05, 0.3], [0.45, 0.05, 0.3]])
R = 0.012
BODY = 2
# A body above the markers and a camera on it looking down (optical z along world -z), slightly tilted.
X_WB = RigidTransform(RollPitchYaw(np.pi + 0.05, -0.04, 0.3), [0.52, 0.01, 0.85])
X_BC = RigidTransform(RollPitchYaw(0.02, 0.01, -0.02), [0.01, -0.02, 0.03])


def camera_points(X_WB=X_WB):
    X_WC = X_WB @ X_BC
    return points_in_camera(X_WC.rotation().matrix(), X_WC.translation(), P_WA)


def synthetic_images(p_C, drop=(), intr=INTR):
    """Colour image of the markers (discs of the sphere's image area at the ellipse centres) and a depth
    image holding each sphere's front-surface depth on its disc (inf elsewhere)."""
    ell = sphere_image_ellipse(p_C, R, intr)
    color = blank(intr.width_px, intr.height_px)
    depth = np.full((intr.height_px, intr.width_px, 1), np.inf, dtype=np.float32)
    jj, ii = np.meshgrid(np.arange(intr.width_px) + 0.5, np.arange(intr.height_px) + 0.5)
    for k, (c, rgb) in enumerate(zip(ell.center_px, COLORS, strict=True)):
        if k in drop:
            continue
        r = np.sqrt(ell.semi_major_px[k] * ell.semi_minor_px[k])
        draw_disc(color, c, r, rgb)
        D = np.linalg.norm(p_C[k])
        depth[np.hypot(jj - c[0], ii - c[1]) < r, 0] = (D - R) * p_C[k, 2] / D
    return color, depth


def to_drake(color, depth):
    ci = ImageRgba8U(color.shape[1], color.shape[0])
    ci.mutable_data[:] = color
    di = ImageDepth32F(depth.shape[1], depth.shape[0])
    di.mutable_data[:] = depth
    return ci, di


def make(**kw):
    args = dict(
        camera_body_index=BODY,
        X_BC=X_BC,
        p_WA=P_WA,
        intrinsics=INTR,
        marker_colors_rgb=COLORS,
        marker_radius_m=R,
        period_s=0.1,
    )
    args.update(kw)
    return FeatureDetector(**args)


def fix_inputs(det, ctx, color, depth, X_WB=X_WB):
    ci, di = to_drake(color, depth)
    det.color_image_input.FixValue(ctx, ci)
    det.depth_image_input.FixValue(ctx, di)
    det.body_poses_input.FixValue(ctx, AbstractValue.Make([RigidTransform(), RigidTransform(), X_WB]))


def sample(det, ctx):
    """Run the periodic update and store its result in the context (what the simulator does)."""
    ctx.SetDiscreteState(det.EvalUniquePeriodicDiscreteUpdate(ctx))


def outputs(det, ctx):
    return {name: det.GetOutputPort(name).Eval(ctx) for name in ("s", "Z", "valid", "s_true", "Z_true", "status")}


def test_docstring_lists_exactly_the_declared_ports():
    det = make()
    doc = FeatureDetector.__doc__
    block = doc[doc.index(".. pydrake_system::") : doc.index("``color_image``")]
    ins = re.findall(r"^\s+- (\w+)$", block.split("output_ports:")[0], re.M)
    outs = re.findall(r"^\s+- (\w+)$", block.split("output_ports:")[1], re.M)
    assert ins == [det.get_input_port(i).get_name() for i in range(det.num_input_ports())]
    assert outs == [det.get_output_port(i).get_name() for i in range(det.num_output_ports())]
    assert "name: FeatureDetector" in block
    assert det.color_image_input.get_name() == "color_image"
    assert det.depth_image_input.get_name() == "depth_image"
    assert det.body_poses_input.get_name() == "body_poses"


def test_constructor_is_keyword_only_and_validates():
    with pytest.raises(TypeError):
        FeatureDetector(BODY, X_BC, P_WA, INTR, COLORS, R)  # positional: refused
    with pytest.raises(ValueError, match="period_s"):
        make(period_s=0.0)
    with pytest.raises(ValueError, match="depth_source"):
        make(depth_source="stereo")
    with pytest.raises(ValueError, match="colours"):
        make(marker_colors_rgb=COLORS[:3])
    with pytest.raises(ValueError, match="initial_s"):
        make(initial_s=np.zeros(3))


def test_periodic_sampling_declared():
    det = make(period_s=1.0 / 30.0)
    attr = det.GetUniquePeriodicDiscreteUpdateAttribute()
    assert attr.period_sec() == pytest.approx(1.0 / 30.0) and attr.offset_sec() == 0.0
    assert det.period_s == pytest.approx(1.0 / 30.0)


@pytest.mark.parametrize("depth_source", ["depth_image", "kinematics"])
def test_measures_features_and_depths_at_initialization(depth_source):
    det = make(depth_source=depth_source)
    ctx = det.CreateDefaultContext()
    p_C = camera_points()
    fix_inputs(det, ctx, *synthetic_images(p_C))
    det.ExecuteInitializationEvents(ctx)
    out = outputs(det, ctx)
    s_exp = project(p_C, INTR)
    np.testing.assert_allclose(out["s_true"], s_exp, rtol=1e-12)
    np.testing.assert_allclose(out["Z_true"], p_C[:, 2], rtol=1e-12)
    np.testing.assert_array_equal(out["valid"], 1.0)
    np.testing.assert_array_equal(out["status"], 0.0)
    np.testing.assert_allclose(out["s"], s_exp, atol=0.15)  # digitisation of ~20 px discs
    np.testing.assert_allclose(out["Z"], p_C[:, 2], atol=1e-6)
    assert det.status_names(out["status"]) == ["ok"] * 4


def test_bias_correction_moves_centroids_onto_the_projected_centres():
    p_C = camera_points()
    color, depth = synthetic_images(p_C)
    c_on, Z_on, _ = make().measure(color, depth, p_C[:, 2])
    c_off, _, _ = make(correct_sphere_bias=False).measure(color, depth, p_C[:, 2])
    ell = sphere_image_ellipse(p_C, R, INTR).center_px
    truth = project(p_C, INTR).reshape(-1, 2)
    # Without correction the detector measures the ellipse centre; with it, the projection of the centre.
    np.testing.assert_allclose(c_on - c_off, truth - ell, atol=1e-4)  # evaluated at the measured centroid
    np.testing.assert_allclose(Z_on, p_C[:, 2], atol=1e-6)


def test_invalid_marker_holds_its_last_value_and_is_flagged():
    det = make()
    ctx = det.CreateDefaultContext()
    p0 = camera_points()
    fix_inputs(det, ctx, *synthetic_images(p0))
    det.ExecuteInitializationEvents(ctx)
    first = outputs(det, ctx)
    # The camera moves and marker A3 disappears.
    X_WB2 = RigidTransform(RollPitchYaw(np.pi + 0.06, -0.03, 0.31), [0.53, 0.0, 0.84])
    p1 = camera_points(X_WB2)
    fix_inputs(det, ctx, *synthetic_images(p1, drop=(2,)), X_WB=X_WB2)
    ctx.SetTime(0.1)
    sample(det, ctx)
    out = outputs(det, ctx)
    assert det.status_names(out["status"]) == ["ok", "ok", "missing", "ok"]
    np.testing.assert_array_equal(out["valid"], [1.0, 1.0, 0.0, 1.0])
    np.testing.assert_array_equal(out["s"][4:6], first["s"][4:6])  # held
    assert out["Z"][2] == first["Z"][2]
    np.testing.assert_allclose(out["s"][[0, 1, 2, 3, 6, 7]], project(p1, INTR)[[0, 1, 2, 3, 6, 7]], atol=0.15)
    np.testing.assert_allclose(out["s_true"], project(p1, INTR), rtol=1e-12)  # ground truth is always there


def test_never_seen_marker_is_nan_or_initial_s():
    """A marker missing from a frame that is not the first: NaN until seen (or ``initial_s``); missing from the
    first frame: the run stops, naming the marker, unless there is an ``initial_s`` to hold."""
    p_C = camera_points()
    images = synthetic_images(p_C, drop=(0,))
    for initial, expected in [(None, [np.nan, np.nan]), (np.arange(8.0), [0.0, 1.0])]:
        det = make(initial_s=initial)
        ctx = det.CreateDefaultContext()
        fix_inputs(det, ctx, *images)
        ctx.SetTime(0.1)
        sample(det, ctx)
        out = outputs(det, ctx)
        np.testing.assert_array_equal(out["s"][:2], expected)
        assert np.isnan(out["Z"][0]) and out["valid"][0] == 0.0
    det = make(initial_s=np.arange(8.0))
    ctx = det.CreateDefaultContext()
    fix_inputs(det, ctx, *images)
    det.ExecuteInitializationEvents(ctx)
    np.testing.assert_array_equal(outputs(det, ctx)["s"][:2], [0.0, 1.0])


def test_a_marker_missing_from_the_first_frame_stops_the_run_naming_it():
    det = make()
    ctx = det.CreateDefaultContext()
    fix_inputs(det, ctx, *synthetic_images(camera_points(), drop=(2,)))
    with pytest.raises(MarkersNotFoundError) as info:
        det.ExecuteInitializationEvents(ctx)
    message = str(info.value)
    assert message.startswith(
        "FeatureDetector at t = 0.0000 s: markers not found in the first frame (320 x 240 px image, markers of "
        "radius 0.012 m), so no feature for the controller: A3 missing (expected "
    )
    assert "A1" not in message and "A4" not in message
    # The expected area is the sphere's image: pi a b of its ellipse.
    area = sphere_image_ellipse(camera_points(), R, INTR).area_px2[2]
    assert f"expected {area:.3g} px²" in message


def test_kinematic_depth_needs_no_depth_image():
    det = make(depth_source="kinematics")
    ctx = det.CreateDefaultContext()
    p_C = camera_points()
    color, _ = synthetic_images(p_C, drop=(1,))
    det.color_image_input.FixValue(ctx, to_drake(color, np.zeros((1, 1, 1), np.float32))[0])
    det.body_poses_input.FixValue(ctx, AbstractValue.Make([RigidTransform(), RigidTransform(), X_WB]))
    ctx.SetTime(0.1)
    sample(det, ctx)  # the depth input is unconnected and never read
    out = outputs(det, ctx)
    np.testing.assert_allclose(out["Z"], p_C[:, 2], rtol=1e-12)  # even for the missing marker
    assert out["valid"].tolist() == [1.0, 0.0, 1.0, 1.0]


def test_no_depth_under_the_centroid_invalidates_the_marker():
    det = make()
    ctx = det.CreateDefaultContext()
    color, depth = synthetic_images(camera_points())
    depth[...] = np.inf
    fix_inputs(det, ctx, color, depth)
    ctx.SetTime(0.1)
    sample(det, ctx)
    out = outputs(det, ctx)
    assert det.status_names(out["status"]) == ["no_depth"] * 4
    np.testing.assert_array_equal(out["valid"], 0.0)


def test_wrong_image_size_raises():
    det = make()
    ctx = det.CreateDefaultContext()
    small = PinholeIntrinsics(focal_length_px=150.0, cx_px=80.0, cy_px=60.0, width_px=160, height_px=120)
    color, depth = synthetic_images(camera_points(), intr=small)
    fix_inputs(det, ctx, color, depth)
    with pytest.raises(ImageSizeError, match=r"FeatureDetector at t = 0.0000 s: the color image is 160 x 120"):
        det.ExecuteInitializationEvents(ctx)
    good_color, _ = synthetic_images(camera_points())
    fix_inputs(det, ctx, good_color, depth)
    with pytest.raises(ImageSizeError, match="depth image is 160 x 120"):
        det.ExecuteInitializationEvents(ctx)
