"""A change of code that must not change results does not: short runs of every controller against recorded signals.

``tests/data/reference_signals.npz`` holds every logged signal (every 10th row) of 1 s runs of Case 1 (all four
controllers), Case 2 (with and without the ADM) and Case 3 (seed 1: noise, disturbance, inertia error,
saturation), recorded at the commit named in ``reference_signals.json``.  The same configurations must give the
same signals to 1e-9 (relative, with an absolute floor of 1e-9 in each signal's unit), and the same metrics.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from drake_vsadmit.analysis.metrics import NOT_COVERED_KEY, compute_metrics
from drake_vsadmit.config import case_path, load_config, replace
from drake_vsadmit.running.simulate import run_simulation

DATA = Path(__file__).resolve().parents[1] / "data"
INFO = json.loads((DATA / "reference_signals.json").read_text())
RTOL = ATOL = 1e-9
#: Signals logged since the recording (compared with what they must be for these runs below).
SIGNALS_ADDED_SINCE = {"valid", "feature_age_s", "F_t", "force_valid"}
#: Metrics recorded under a name since replaced: old key -> (new key, the new value as a function of the old
#: value and the run's samples).  The fraction of saturated ticks is now the time saturated, each of the run's
#: samples holding one control period.
METRICS_RENAMED_SINCE = {
    "saturated_fraction": ("saturated_time_s", lambda value, t: value * len(t) * float(np.median(np.diff(t)))),
}


@pytest.fixture(scope="module")
def reference():
    with np.load(DATA / "reference_signals.npz") as data:
        return {k: data[k] for k in data.files}


@pytest.mark.parametrize("case, controller, seed", [tuple(r) for r in INFO["runs"]])
def test_signals_and_metrics_unchanged(reference, case, controller, seed):
    config = replace(load_config(case_path(case)), controller=controller, seed=seed)
    result = run_simulation(config, duration_s=INFO["duration_s"])
    name = f"{case}/{controller}/seed{seed}"
    keys = [k.removeprefix(name + "/") for k in reference if k.startswith(name + "/")]
    assert set(keys) | SIGNALS_ADDED_SINCE == set(result.timeseries), "the set of logged signals changed"
    for key in keys:
        expected = reference[f"{name}/{key}"]
        actual = np.asarray(result.timeseries[key])[:: INFO["decimate"]]
        np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=ATOL, equal_nan=True, err_msg=f"{name}: {key}")
    np.testing.assert_array_equal(result.timeseries["valid"], 1.0)  # the analytic camera sees every feature
    # The features used at t_k were taken at t_{k-1} (t = 0: the initialization sample, age 0).
    np.testing.assert_allclose(result.timeseries["feature_age_s"][1:], config.control.period_s, atol=1e-12)
    metrics = compute_metrics(result.timeseries, config)
    recorded = {}
    for old_key, old_value in INFO["metrics"][name].items():
        if old_key in METRICS_RENAMED_SINCE:
            new_key, convert = METRICS_RENAMED_SINCE[old_key]
            recorded[new_key] = convert(old_value, result.timeseries["t"])
        else:
            recorded[old_key] = old_value
    for key, value in recorded.items():
        if metrics[key] is None:  # a metric whose window a 1 s run does not cover has no value
            assert key in metrics[NOT_COVERED_KEY], f"{name}: {key} is None but not reported as not covered"
        elif value is None:  # recorded as not reached
            assert not math.isfinite(metrics[key]), f"{name}: {key} = {metrics[key]}"
        else:
            assert metrics[key] == pytest.approx(value, rel=RTOL, abs=ATOL), f"{name}: {key}"
