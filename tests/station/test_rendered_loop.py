"""The rendered camera in the closed loop: ``camera.mode: rendered`` runs every controller on pixels.

The detector's features are compared with the analytic projection of the marker centres at the same sample
(``s_true``, which the detector computes from the camera pose): the bound asserted is the one measured for the
detector on its own (tests/test_rendered_camera.py: RMS 0.03-0.04 px, max 0.15 px at 1024², 10 mm markers).
"""

import json

import numpy as np
import pytest
from PIL import Image

from drake_vsadmit import cli
from drake_vsadmit.config import Config, replace
from drake_vsadmit.running.simulate import run_simulation

FRAME_PERIOD_S = 1.0 / 30.0


@pytest.fixture(scope="module")
def rendered_run():
    config = replace(Config(), **{"camera.mode": "rendered", "camera.sample_period_s": FRAME_PERIOD_S})
    return run_simulation(config, duration_s=0.5)


def test_rendered_features_match_the_analytic_projection(rendered_run):
    assert rendered_run.failure is None
    ts = rendered_run.timeseries
    np.testing.assert_array_equal(ts["valid"], 1.0)  # nothing hides a marker during the approach
    err = ts["s"] - ts["s_true"]
    assert np.sqrt(np.mean(err**2)) < 0.06
    assert np.max(np.abs(err)) < 0.2
    # Held between frames: the features change only at the 30 Hz frame instants.
    changes = np.flatnonzero(np.any(np.diff(ts["s"], axis=0) != 0.0, axis=1)) + 1
    frame_ticks = np.round(ts["t"][changes] / FRAME_PERIOD_S, 6)
    np.testing.assert_allclose(frame_ticks, np.round(frame_ticks), atol=0.04)
    assert 10 <= len(changes) <= 16


def test_rendered_depth_matches_the_kinematics(rendered_run):
    """Z from the depth image at the centroid against the camera-frame depth of the marker centres at the frame
    instant n/30 s (between two 1 ms log rows: the camera's clock is its own; the rows are interpolated)."""
    ts = rendered_run.timeseries
    t, X = ts["t"], ts["X_WC"]
    p_WA = np.asarray(Config().camera.features_W_m)
    depth = np.einsum("kj,kpj->kp", X[:, :3, 2], p_WA[None] - X[:, None, :3, 3])  # z of p_CP = R_WCᵀ (p - p_WC)
    frames = np.arange(1, int(t[-1] / FRAME_PERIOD_S) + 1) * FRAME_PERIOD_S
    frames = frames[frames < t[-1] - 1e-9]  # a frame is in the log from the next row on
    # The frame taken at t_f is held from the first row after t_f (signals.py: sensor values are those of the
    # last sample before the row's instant).
    rows = np.searchsorted(t, frames, side="right")
    expected = np.array([[np.interp(tf, t, depth[:, i]) for i in range(4)] for tf in frames])
    np.testing.assert_allclose(ts["Z"][rows], expected, atol=5e-5)  # the detector's 0.025 mm, plus interpolation


def test_run_writes_a_camera_video(tmp_path):
    out = tmp_path / "run"
    argv = ["run", "--duration", "0.2", "--no-plot", "--out", str(out), "--camera-video"]
    argv += ["--set", "camera.mode=rendered", "--set", f"camera.sample_period_s={FRAME_PERIOD_S}"]
    assert cli.main(argv) == 0
    with Image.open(out / "camera.gif") as gif:
        assert gif.n_frames == 7  # frames at t = 0, 1/30, ..., 6/30 s
    assert json.loads((out / "metrics.json").read_text())["status"] == "ok"


def test_camera_video_needs_the_rendered_camera(tmp_path, capsys):
    assert cli.main(["run", "--duration", "0.01", "--out", str(tmp_path / "r"), "--camera-video"]) == 2
    assert "camera.mode=rendered" in capsys.readouterr().err
