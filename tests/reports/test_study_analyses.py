"""The studies' analyses on their own: the kinematic lag that the camera delay alone predicts (the analyses
on whole synthetic sweep folders are checked through the document, in test_studies.py)."""

import math

import pytest

from drake_vsadmit.config import load_config
from drake_vsadmit.reports import study_analyses


def test_the_lag_prediction_is_latency_plus_half_a_frame_plus_a_tick():
    config = load_config(study_analyses._case_file("camera_rate_latency_case1"))
    v = config.trajectory.circle_radius_m * config.trajectory.circle_rate_rad_per_s
    assert study_analyses._predicted_lag_m(0.0333, 0.010, config) == pytest.approx(v * (0.010 + 0.01665 + 0.001))
    assert math.isclose(study_analyses._predicted_lag_m(0.001, 0.0, config), v * 0.0015)
