"""run_all: the longest runs first, results in the order asked, one line per run, failures counted; the same
metrics on spawned workers as in this process; a rerun reads the finished runs back and runs the rest."""

import json

import pytest

from drake_vsadmit.files.atomic import json_safe
from drake_vsadmit.running import paper_suite as experiments
from drake_vsadmit.running.paper_suite import RunOutcome, RunSpec, expected_cost, run_all
from drake_vsadmit.running.run_folder import METRICS_FILE

#: Metrics that measure the machine, not the run.
TIMING = ("wall_time_s", "realtime_factor")


def _specs() -> list[RunSpec]:
    return [
        RunSpec("a", "case1", "ltasmc", duration_s=1.0, save_timeseries=False),
        RunSpec("b", "case1", "pvfc", duration_s=5.0, save_timeseries=False),
        RunSpec("c", "case1", "asmc", duration_s=1.0, save_timeseries=True),
        RunSpec("d", "case3", "ltasmc", seed=2, duration_s=3.0, save_timeseries=False),
    ]


def test_expected_cost_orders_by_duration_and_output():
    a, b, c, d = _specs()
    assert expected_cost(b) > expected_cost(d) > expected_cost(c) > expected_cost(a)
    # Without a duration of its own a spec costs its case's duration (20 s).
    assert expected_cost(RunSpec("e", "case1", "ltasmc", save_timeseries=False)) == pytest.approx(20.0)


def test_sequential_runs_go_longest_first_and_come_back_in_order(monkeypatch):
    started: list[str] = []

    def fake_execute(spec, out_root, plot=True, stability=True):
        started.append(spec.group)
        return RunOutcome(spec, {"group": spec.group}, None, error="boom" if spec.group == "d" else None)

    monkeypatch.setattr(experiments, "execute", fake_execute)
    lines: list[str] = []
    specs = _specs()
    outcomes = run_all(specs, None, workers=1, progress=lines.append, bar=False)
    assert started == ["b", "d", "c", "a"]
    assert [o.spec for o in outcomes] == specs
    assert lines[0] == "0 runs already finished, 4 to run on this process"
    assert len(lines) == 5 and lines[1].startswith("[1/4] b/")
    assert [line for line in lines if "FAILED" in line] == ["[2/4] d/ltasmc/seed2  FAILED: boom"]


def _run_metrics(outcome: RunOutcome) -> dict:
    return {k: v for k, v in json_safe(outcome.metrics).items() if k not in TIMING}


def _short(**kwargs) -> list[RunSpec]:
    return [
        RunSpec("g", "case1", "pvfc", duration_s=0.05, **kwargs),
        RunSpec("g", "case1", "ltasmc", duration_s=0.05, **kwargs),
        RunSpec("n", "case3", "asmc", seed=1, duration_s=0.05, save_timeseries=False),
    ]


def test_spawned_workers_give_the_metrics_of_this_process():
    specs = _short()
    here = run_all(specs, None, workers=1, progress=lambda _: None, bar=False)
    pool = run_all(specs, None, workers=2, progress=lambda _: None, bar=False)
    assert [o.error for o in pool] == [None] * 3
    assert [_run_metrics(o) for o in pool] == [_run_metrics(o) for o in here]
    assert pool[1].stability == here[1].stability is not None


def test_a_rerun_reads_finished_runs_back_and_runs_failed_and_folderless_ones(tmp_path):
    specs = _short()
    first = run_all(specs, tmp_path, workers=1, plot=False, progress=lambda _: None, bar=False)
    pvfc = tmp_path / "g" / "pvfc" / METRICS_FILE
    metrics = json.loads(pvfc.read_text())
    pvfc.write_text(json.dumps({**metrics, "status": "failed"}))  # as if that run had failed
    kept = (tmp_path / "g" / "ltasmc" / METRICS_FILE).stat().st_mtime_ns
    lines: list[str] = []
    again = run_all(specs, tmp_path, workers=1, plot=False, progress=lines.append, bar=False)
    assert lines[0] == "1 runs already finished, 2 to run on this process"
    assert sorted(line.split("] ")[1] for line in lines[1:]) == ["g/pvfc/seed0", "n/asmc/seed1"]
    assert (tmp_path / "g" / "ltasmc" / METRICS_FILE).stat().st_mtime_ns == kept  # not run again
    assert json.loads(pvfc.read_text())["status"] == "ok"
    assert [_run_metrics(o) for o in again] == [_run_metrics(o) for o in first]
    assert again[1].stability == first[1].stability is not None  # read back from stability.json
    changed = [RunSpec("g", "case1", "ltasmc", duration_s=0.1)]  # another configuration in that folder: run
    lines.clear()
    run_all(changed, tmp_path, workers=1, plot=False, progress=lines.append, bar=False)
    assert lines[0] == "0 runs already finished, 1 to run on this process"
