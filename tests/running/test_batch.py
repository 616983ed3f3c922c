"""The batch engine: spawned workers that are reused, single-threaded and have pydrake loaded; one start of the
workers for nested batches; a worker that dies loses only its runs; runs start longest first; the resume rule;
the progress bar's time left."""

from __future__ import annotations

import json
import multiprocessing
import os
import re
import sys

import pytest

from drake_vsadmit.config import case_path, dump_config, load_config, replace
from drake_vsadmit.running.batch import (
    SINGLE_THREAD_ENV,
    ProcessExecutor,
    ProgressBar,
    SerialExecutor,
    finished_ok,
    make_executor,
    run_batch,
)
from drake_vsadmit.running.run_folder import CODE_KEY, METRICS_FILE, RUN_MARKER_FILE, STABILITY_FILE, write_run


def _worker_facts(task: dict) -> dict:
    """What a worker process is like when it takes a task (run in the workers: module level, picklable)."""
    return {
        "pid": os.getpid(),
        "env": {k: os.environ.get(k) for k in SINGLE_THREAD_ENV},
        "pydrake_loaded": "pydrake.systems.analysis" in sys.modules,
        "start_method": multiprocessing.get_start_method(allow_none=True),
        "parent_pid": os.getppid(),
    }


def test_pool_workers_are_reused_single_threaded_spawned_processes_with_pydrake_loaded():
    before = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
    with ProcessExecutor(2) as executor:
        facts = [out for _, out in executor.results([{"i": i} for i in range(6)], fn=_worker_facts)]
    assert len(facts) == 6
    assert all(f["env"] == SINGLE_THREAD_ENV for f in facts)
    pids = {f["pid"] for f in facts}
    assert os.getpid() not in pids and len(pids) <= 2  # 6 tasks, at most 2 processes: reused
    assert {f["parent_pid"] for f in facts} == {os.getpid()}
    assert {f["start_method"] for f in facts} == {"spawn"}  # a fresh interpreter: nothing of this one forked
    assert all(f["pydrake_loaded"] for f in facts)  # imported when the worker started, before its first run
    assert {k: os.environ.get(k) for k in SINGLE_THREAD_ENV} == before  # this process's environment is left alone


def test_nested_batches_share_one_start_of_the_workers():
    executor = ProcessExecutor(2)
    pids: list[set[int]] = [set(), set()]

    def collect(batch: int):
        def on_result(task: dict, out: dict) -> tuple[bool, None]:
            pids[batch].add(out["pid"])
            return False, None

        return on_result

    with executor:
        for batch in range(2):  # two batches (two sweeps of one study run, say) in one `with`
            run_batch([{"i": i} for i in range(4)], _worker_facts, executor, collect(batch), bar=False)
        assert executor._pool is not None  # still running between the batches
    assert len(pids[0] | pids[1]) <= 2 and pids[0] & pids[1]  # no new pool: the second batch reused the first's
    assert executor._pool is None  # stopped when the outermost block ended


def _die_on_two(task: dict) -> dict:
    if task["i"] == 2:
        os._exit(3)  # a crash in native code, as the pool sees it
    return {"i": task["i"], "pid": os.getpid()}


def test_a_worker_that_dies_loses_its_runs_only_and_the_pool_goes_on():
    got: dict[int, object] = {}

    def on_result(task: dict, out: object) -> tuple[bool, None]:
        got[task["i"]] = out
        return isinstance(out, BaseException), None

    run_batch([{"i": i} for i in range(6)], _die_on_two, ProcessExecutor(2), on_result, bar=False)
    assert sorted(got) == list(range(6))  # every run came back, finished or lost
    lost = [i for i, out in got.items() if isinstance(out, BaseException)]
    assert 2 in lost and len(lost) <= 2 * 2  # at most the runs in flight with it (two per worker)
    assert all(got[i]["i"] == i for i in got if i not in lost)


def test_runs_start_longest_first_and_each_result_is_logged_once():
    started: list[str] = []
    lines: list[str] = []

    def fn(task: str) -> str:
        started.append(task)
        return task.upper()

    tasks, costs = ["a", "b", "c", "d"], [1.0, 5.0, 1.4, 3.0]
    run_batch(tasks, fn, SerialExecutor(), lambda t, out: (t == "d", f"{t} -> {out}"), costs=costs, bar=False,
              log=lines.append)  # fmt: skip
    assert started == ["b", "d", "c", "a"]
    assert lines == ["[1/4] b -> B", "[2/4] d -> D", "[3/4] c -> C", "[4/4] a -> A"]


def test_make_executor_follows_the_flags():
    assert isinstance(make_executor(workers=1), SerialExecutor)
    assert make_executor(workers=3).description == "3 worker processes"
    assert make_executor(dask_local=2).description == "a local Dask cluster of 2 workers"
    assert make_executor(dask_scheduler="tcp://h:8786").description == "the Dask cluster at tcp://h:8786"


@pytest.fixture
def folder(tmp_path):
    """A finished ok run folder of Case 1 (metrics as a run writes them, status ok)."""
    config = load_config(case_path(1))
    out = tmp_path / "run"
    write_run(out, config, {"status": "ok", "max_abs_torque_Nm": 1.0})
    return out, dump_config(config)


def test_the_resume_rule_skips_only_ok_runs_of_this_configuration(folder, tmp_path):
    out, config_yaml = folder
    assert finished_ok(out) and finished_ok(out, config_yaml)
    other = dump_config(replace(load_config(case_path(1)), **{"admittance.rho": 300.0}))
    assert other != config_yaml and not finished_ok(out, other)  # another configuration's run
    assert not finished_ok(out, config_yaml, required=(STABILITY_FILE,))  # a file this run makes is missing
    (out / STABILITY_FILE).write_text("{}")
    assert finished_ok(out, config_yaml, required=(STABILITY_FILE,))
    assert not finished_ok(None) and not finished_ok(tmp_path / "missing")
    marker = json.loads((out / RUN_MARKER_FILE).read_text())
    (out / RUN_MARKER_FILE).write_text(json.dumps({**marker, CODE_KEY: "0" * 16}))
    assert not finished_ok(out, config_yaml)  # made by other code: run again
    (out / RUN_MARKER_FILE).unlink()
    assert not finished_ok(out, config_yaml)  # no marker: which code made it is unknown
    (out / RUN_MARKER_FILE).write_text(json.dumps(marker))
    assert finished_ok(out, config_yaml)
    (out / METRICS_FILE).write_text('{"status": "failed"}')
    assert not finished_ok(out)  # failed: run again
    (out / METRICS_FILE).write_text('{"status": "ok"')
    assert not finished_ok(out)  # corrupt: run again


def test_the_bar_counts_failures_and_estimates_the_time_left(capsys, monkeypatch):
    clock = iter([0.0, 10.0, 20.0])
    monkeypatch.setattr("drake_vsadmit.running.batch.time.perf_counter", lambda: next(clock))
    bar = ProgressBar([3.0, 1.0, 1.0], show=True)  # starts at t = 0
    bar.advance(3.0, failed=True)  # at t = 10 s, 3 of 5 cost units done: 10 * 2 / 3 = 6.7 s left
    assert re.search(r"1 failed, ~0:06 left", bar._bar.postfix)
    bar.advance(1.0, failed=False)  # at t = 20 s, 4 of 5 done: 20 * 1 / 4 = 5 s left
    assert re.search(r"1 failed, ~0:05 left", bar._bar.postfix)
    bar.close()
    assert "2/3 runs" in capsys.readouterr().err
