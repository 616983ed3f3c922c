"""experiments.run_all: the longest runs first, results in the order asked, one line per run, failures counted,
worker processes that serve several runs each."""

import multiprocessing
import os

import pytest

from drake_vsadmit.running import paper_suite as experiments
from drake_vsadmit.running.paper_suite import RunOutcome, RunSpec, expected_cost, run_all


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
    assert len(lines) == 4 and lines[0].startswith("[1/4] b/")
    assert [line for line in lines if "FAILED" in line] == ["[2/4] d/ltasmc/seed2  FAILED: boom"]


def _pid_outcome(spec, out_root, plot=True, stability=True):
    return RunOutcome(spec, {"pid": os.getpid()}, None)


def test_worker_processes_serve_several_runs(monkeypatch):
    """Two workers for six runs: each worker process runs more than one (forked workers see the patch)."""
    if multiprocessing.get_start_method() != "fork":
        pytest.skip("the patched execute reaches forked workers only")
    monkeypatch.setattr(experiments, "execute", _pid_outcome)
    specs = [RunSpec(f"g{i}", "case1", "ltasmc", duration_s=1.0 + i, save_timeseries=False) for i in range(6)]
    outcomes = run_all(specs, None, workers=2, progress=lambda _: None, bar=False)
    pids = [o.metrics["pid"] for o in outcomes]
    assert os.getpid() not in pids
    assert len(set(pids)) <= 2 and len(pids) == 6
