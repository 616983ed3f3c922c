"""The rendered camera in the closed loop: ``camera.mode: rendered`` runs every controller on pixels.

The detector's features are compared with the analytic projection of the marker centres at the same sample
(``s_true``, which the detector computes from the camera pose): the bound asserted is the one measured for the
detector on its own (tests/station/test_rendered_camera.py: RMS 0.03-0.04 px, max 0.15 px at 1024², 10 mm markers).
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


# The rendered camera with latency and faults, against the analytic camera with the same ones ------------------

#: A 256² camera (f = 250 px: the paper's view, 4 px markers) taking a frame every 10 ms, delivered 15 ms late;
#: frames dropped with probability 0.2 and none from 0.1 s for 50 ms; A3 occluded from 0.2 s for 60 ms.
FAULTY = {
    "camera.image_size_px": [256, 256],
    "camera.principal_point_px": [128.0, 128.0],
    "camera.focal_length_px": 250.0,
    "camera.sample_period_s": 0.01,
    "camera.latency_s": 0.015,
    "faults.camera_drop_probability": 0.2,
    "faults.camera_outages_s": [[0.1, 0.05]],
    "faults.occlusions": [[3, 0.2, 0.06]],
    "seed": 5,
}
FAULTY_DURATION_S = 0.35


def faulty_run(mode: str, **changes):
    config = replace(Config(), **{**FAULTY, "camera.mode": mode, **changes})
    result = run_simulation(config, duration_s=FAULTY_DURATION_S)
    assert result.failure is None, result.failure
    return result.timeseries


@pytest.fixture(scope="module")
def faulty_runs():
    return faulty_run("analytic"), faulty_run("rendered")


def test_rendered_latency_and_lost_frames_follow_the_analytic_rule(faulty_runs):
    """The same delivery rule: at every control tick the two cameras hold frames taken at the same instant
    (the frame age), and the same features are valid (drops and the outage hold a frame; A3 occluded)."""
    analytic, rendered = faulty_runs
    np.testing.assert_array_equal(rendered["feature_age_s"], analytic["feature_age_s"])
    np.testing.assert_array_equal(rendered["valid"], analytic["valid"])
    t, age = rendered["t"], rendered["feature_age_s"]
    T = Config().control.period_s
    # What the faults should do to the age (a first-principles check of the rule both share): never younger than
    # the latency and one tick; at least the 50 ms outage plus the latency at its end; some frames dropped.
    late = t > 0.015 + 2 * T
    assert age[late].min() >= 0.015 + T - 1e-9
    assert age[np.searchsorted(t, 0.15 + 0.015)] >= 0.05
    fresh = np.isclose(np.diff(t - age), 0.01)  # a new frame 10 ms after the last one
    assert 0 < np.count_nonzero(~fresh & (np.diff(t - age) > 0)) < np.count_nonzero(fresh)
    occluded = (t - age >= 0.2 - 1e-9) & (t - age < 0.26 - 1e-9)
    assert occluded.any()
    np.testing.assert_array_equal(rendered["valid"][occluded, 2], 0.0)
    np.testing.assert_array_equal(rendered["valid"][~occluded], 1.0)


def test_rendered_features_are_the_detection_of_the_delayed_frame(faulty_runs):
    """Features delivered at t are those of the frame rendered at t - age: its ground truth is the projection of
    the marker centres through the camera pose logged at that instant (10 ms frames lie on the 1 ms log rows), and
    the detected features are within the detector's accuracy of it (256², 4 px markers) — not of the pose at t."""
    _, ts = faulty_runs
    t, age, X = ts["t"], ts["feature_age_s"], ts["X_WC"]
    T = Config().control.period_s
    rows = np.round(np.maximum(t - age, 0.0) / T).astype(int)  # the first frame, taken at 0, is delivered as -L
    p_WA = np.asarray(Config().camera.features_W_m)
    p_C = np.einsum("kji,kpj->kpi", X[rows, :3, :3], p_WA[None] - X[rows, None, :3, 3])  # R_WCᵀ (p - p_WC)
    proj = np.stack([250.0 * p_C[..., 0] / p_C[..., 2] + 128.0, 250.0 * p_C[..., 1] / p_C[..., 2] + 128.0], -1)
    np.testing.assert_allclose(ts["s_true"], proj.reshape(len(t), -1), atol=1e-9)
    seen = np.repeat(ts["valid"] > 0.5, 2, axis=1)
    err = ts["s"] - ts["s_true"]
    assert np.abs(err[seen]).max() < 0.3
    assert np.isfinite(ts["s"]).all()  # the occluded marker holds its last delivered features


def test_rendered_faults_repeat_bit_for_bit_with_the_seed(faulty_runs):
    _, first = faulty_runs
    again = faulty_run("rendered", **{"simulation.duration_s": FAULTY_DURATION_S})
    for key in ("s", "valid", "feature_age_s", "q"):
        np.testing.assert_array_equal(again[key], first[key], err_msg=key)


def test_a_run_whose_first_frame_lacks_a_marker_blames_the_detector():
    """0.5 mm markers at 256²: under a pixel each.  The run fails at t = 0 in the detector, naming the markers, not
    in the controller with a non-finite torque."""
    config = replace(Config(), **{**{k: FAULTY[k] for k in list(FAULTY)[:4]}, "camera.mode": "rendered",
                                  "camera.marker_radius_m": 0.0005})  # fmt: skip
    result = run_simulation(config, duration_s=0.01)
    failure = result.failure
    assert failure is not None and failure.system == "camera_feature_detector", failure
    assert failure.time_s == 0.0
    assert failure.reason.startswith("FeatureDetector at t = 0.0000 s: markers not found in the first frame")
    assert all(f"A{k} missing" in failure.reason for k in (1, 2, 3, 4))
