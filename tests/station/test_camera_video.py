"""CameraFrameRecorder keeps a bounded number of downscaled frames; write_feature_video writes them."""

import re

import numpy as np
import pytest
from PIL import Image
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource
from pydrake.systems.sensors import ImageRgba8U

from drake_vsadmit.station.camera_video import CameraFrameRecorder, annotate_frame, write_feature_video
from tests.synthetic_images import blank, draw_disc

S = np.array([100.0, 80.0, 300.0, 80.0, 300.0, 220.0, 100.0, 220.0])
COLORS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 1.0))


def camera_image(width=400, height=300):
    img = blank(width, height)
    for k in range(4):
        draw_disc(img, S[2 * k : 2 * k + 2], 8.0, COLORS[k])
    out = ImageRgba8U(width, height)
    out.mutable_data[:] = img
    return out


def run(duration_s, period_s=0.1, max_frames=200, max_width_px=200, desired=True):
    builder = DiagramBuilder()
    image = builder.AddSystem(ConstantValueSource(AbstractValue.Make(camera_image())))
    rec = builder.AddSystem(CameraFrameRecorder(period_s=period_s, max_frames=max_frames, max_width_px=max_width_px))
    builder.Connect(image.get_output_port(), rec.color_image_input)
    builder.Connect(builder.AddSystem(ConstantVectorSource(S)).get_output_port(), rec.s_input)
    builder.Connect(builder.AddSystem(ConstantVectorSource([1.0, 1.0, 0.0, 1.0])).get_output_port(), rec.valid_input)
    if desired:
        builder.Connect(builder.AddSystem(ConstantVectorSource(S + 10.0)).get_output_port(), rec.s_desired_input)
    Simulator(builder.Build()).AdvanceTo(duration_s)
    return rec


def test_docstring_lists_the_ports():
    rec = CameraFrameRecorder(period_s=0.1)
    block = CameraFrameRecorder.__doc__.split(".. pydrake_system::")[1].split("``color_image``")[0]
    assert re.findall(r"^\s+- (\w+)$", block, re.M) == [rec.get_input_port(i).get_name() for i in range(4)]
    assert rec.num_output_ports() == 0


def test_records_at_the_camera_rate_downscaled():
    rec = run(0.5)
    r = rec.recording()
    np.testing.assert_allclose(r.times_s, np.arange(6) * 0.1, atol=1e-12)
    assert r.frames.shape == (6, 150, 200, 3) and r.scale == 0.5
    np.testing.assert_array_equal(r.s[0], S)
    np.testing.assert_array_equal(r.valid[3], [1.0, 1.0, 0.0, 1.0])
    np.testing.assert_array_equal(r.s_desired[0], S + 10.0)
    # The red marker is still there in the downscaled frame, at s * scale.
    u, v = (S[:2] * r.scale).astype(int)
    assert r.frames[0, v, u, 0] > 200 and r.frames[0, v, u, 1] < 60


def test_memory_is_bounded_by_decimation():
    rec = run(3.0, max_frames=8, desired=False)
    r = rec.recording()
    assert len(r.frames) < 8 and rec.stride == 8
    assert r.times_s[0] == 0.0 and r.times_s[-1] >= 2.4  # still spread over the whole run
    assert np.allclose(np.diff(r.times_s), np.diff(r.times_s)[0])
    assert r.s_desired is None


@pytest.mark.parametrize("suffix", [".gif", ".webp", ".png"])
def test_write_annotated_animation(tmp_path, suffix):
    rec = run(0.35)
    assert rec.num_frames == 4
    path = rec.write(tmp_path / f"camera{suffix}")
    with Image.open(path) as im:
        assert im.size == (200, 150)
        assert getattr(im, "n_frames", 1) == 4  # (the time stamps differ, so Pillow merges no frames)


def test_annotation_draws_rings_crosses_and_squares():
    frame = np.full((150, 200, 3), 200, np.uint8)
    img = np.asarray(annotate_frame(frame, s=S, valid=[1, 1, 0, 1], s_desired=S + 10.0, scale=0.5, colors_rgb=COLORS))
    assert np.any(img != 200)
    # The ring around A1 (at (50, 40) in the frame) is drawn in red on a black edge.
    ring = img[30:51, 40:61]
    assert np.any((ring[..., 0] > 200) & (ring[..., 1] < 50))
    # A3 is invalid: a grey cross, no blue ring.
    near = img[100:121, 140:161]
    assert not np.any((near[..., 2] > 200) & (near[..., 0] < 50))
    assert np.any(np.all(near == 96, axis=-1))


def test_bad_format_and_frames():
    with pytest.raises(ValueError, match="MP4 needs ffmpeg"):
        write_feature_video("x.mp4", np.zeros((2, 8, 8, 3), np.uint8))
    with pytest.raises(ValueError, match="non-empty"):
        write_feature_video("x.gif", np.zeros((0, 8, 8, 3), np.uint8))
    with pytest.raises(ValueError, match=r"\(3, 8\)"):
        write_feature_video("x.gif", np.zeros((3, 8, 8, 3), np.uint8), s=np.zeros((2, 8)))
    with pytest.raises(ValueError, match="period_s"):
        CameraFrameRecorder(period_s=0.0)
