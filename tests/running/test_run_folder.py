"""The run folder (running/run_folder.py): what a run that fails, is interrupted or warns leaves behind, and honest
statistics."""

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import psutil
import pytest

from drake_vsadmit import cli
from drake_vsadmit.analysis.metrics import NOT_COVERED_KEY
from drake_vsadmit.config import Config, replace
from drake_vsadmit.running.run_folder import load_metrics, load_timeseries, run_case
from drake_vsadmit.systems import LTASMC

FAIL_AT_S = 0.05


def _failing_control(error: BaseException):
    """LTASMC's per-tick computation, raising ``error`` from FAIL_AT_S on."""
    original = LTASMC._compute

    def compute(self, context):
        if context.get_time() >= FAIL_AT_S:
            raise error
        return original(self, context)

    return compute


@pytest.mark.parametrize("error", [RuntimeError("LTASMC: non-finite torque (injected)"), np.linalg.LinAlgError("x")])
def test_a_failing_run_keeps_its_time_series_and_says_why(tmp_path, monkeypatch, error):
    monkeypatch.setattr(LTASMC, "_compute", _failing_control(error))
    out = tmp_path / "run"
    record = run_case(replace(Config(), **{"simulation.duration_s": 0.5}), out, plot=False)
    assert not record.ok
    metrics = load_metrics(out)
    assert metrics["status"] == "failed"
    failure = metrics["failure"]
    assert failure["time_s"] == pytest.approx(FAIL_AT_S)
    assert failure["kind"] == type(error).__name__
    # Our blocks name themselves at the start of their messages; the failure names the block.
    assert failure["system"] == ("controller" if isinstance(error, RuntimeError) else "simulator")
    ts = load_timeseries(out)
    assert ts["t"][-1] == pytest.approx(FAIL_AT_S) and np.all(np.isfinite(ts["q"]))
    assert metrics["sim_time_s"] == pytest.approx(FAIL_AT_S)


def test_ctrl_c_keeps_the_run_and_stops(tmp_path, monkeypatch):
    monkeypatch.setattr(LTASMC, "_compute", _failing_control(KeyboardInterrupt()))
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_case(replace(Config(), **{"simulation.duration_s": 0.5}), out, plot=False)
    metrics = load_metrics(out)
    assert metrics["status"] == "failed" and metrics["failure"]["system"] == "user"
    assert load_timeseries(out)["t"][-1] == pytest.approx(FAIL_AT_S)


def test_sigint_to_the_command_leaves_a_readable_partial_run(tmp_path):
    """A real SIGINT to `vsadmit run` midway: exit code 130, the folder holds the run up to that moment."""
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "drake_vsadmit", "run", "--duration", "20", "--no-plot", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    # Wait until the simulation is under way: the folder exists once --out is checked (before simulating), and
    # the process has used enough CPU time to be past importing and building (about 3 s; by CPU time, not wall
    # time, so that a loaded machine does not send the signal too early).
    process = psutil.Process(proc.pid)
    while time.monotonic() < deadline and not (out.is_dir() and sum(process.cpu_times()[:2]) > 6.0):
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "failed" and metrics["failure"]["kind"] == "KeyboardInterrupt"
    t = np.load(out / "timeseries.npz")["t"]
    assert 0.0 < t[-1] < 20.0
    # The signal lands anywhere in a tick: after the integrator reached t_k but before the log's row of t_k (its
    # publish evaluates Python ports, where the KeyboardInterrupt surfaces) the run's time is one period past the
    # last row; never before it, never more than one period after.
    period = Config().control.period_s
    assert t[-1] <= metrics["sim_time_s"] <= t[-1] + period * (1 + 1e-9)


def test_strict_turns_a_warning_into_a_failure(tmp_path, capsys):
    argv = ["run", "--duration", "0.2", "--no-plot", "--set", "camera.sample_period_s=0.5"]
    assert cli.main([*argv, "--out", str(tmp_path / "a")]) == 0
    metrics = load_metrics(tmp_path / "a")
    assert metrics["status"] == "ok"
    assert [w["code"] for w in metrics["warnings"]] == ["sensor_period_longer_than_run"]
    assert "warning (sensor_period_longer_than_run)" in capsys.readouterr().err
    assert cli.main([*argv, "--out", str(tmp_path / "b"), "--strict"]) == 1
    strict = load_metrics(tmp_path / "b")
    assert strict["status"] == "failed" and strict["failure"]["system"] == "health monitor"


def test_metrics_a_short_run_does_not_cover_are_null_with_a_reason(tmp_path):
    record = run_case(replace(Config(), **{"simulation.duration_s": 1.0}), tmp_path / "r", plot=False)
    m = load_metrics(tmp_path / "r")
    for key in ("convergence_time_s", "max_force_error_N", "final_force_error_N", "steady_window_end_s"):
        assert record.metrics[key] is None and math.isnan(m[key])
        assert "the run ends at 1 s" in m[NOT_COVERED_KEY][key]
    assert math.isfinite(m["max_abs_torque_Nm"])


def test_fixed_step_runs_say_so(tmp_path):
    changes = {
        "simulation.duration_s": 0.05,
        "simulation.simulator.integration_scheme": "runge_kutta2",
        "simulation.simulator.use_error_control": False,
        "simulation.simulator.max_step_size": 1e-4,
    }
    record = run_case(replace(Config(), **changes), None, plot=False)
    assert record.metrics["integrator_fixed_step"] is True and record.metrics["accuracy"] is None
    assert record.metrics["steps"] == pytest.approx(0.05 / 1e-4, rel=0.05)
    default = run_case(replace(Config(), **{"simulation.duration_s": 0.05}), None, plot=False)
    assert default.metrics["integrator_fixed_step"] is False and default.metrics["accuracy"] == 1e-4


def test_result_files_are_written_atomically_and_readable(tmp_path):
    run_case(replace(Config(), **{"simulation.duration_s": 0.02}), tmp_path / "r", plot=False)
    names = sorted(p.name for p in (tmp_path / "r").iterdir())
    assert names == [".vsadmit-run", "config.yaml", "metrics.json", "timeseries.npz"]  # no temporary file left
    umask = os.umask(0)
    os.umask(umask)
    assert ((tmp_path / "r" / "metrics.json").stat().st_mode & 0o777) == 0o666 & ~umask


def _tiny_run(out, *extra: str) -> int:
    return cli.main(["run", "--duration", "0.01", "--no-plot", "--out", str(out), *extra])


def _files(folder) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def test_overwrite_touches_nothing_when_the_command_is_refused_or_cannot_build(tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    assert _tiny_run(out) == 0
    before = _files(out)
    # Refused after the configuration is read (the analytic camera has no video): exit 2, the run intact.
    assert _tiny_run(out, "--overwrite", "--camera-video") == 2
    assert _files(out) == before
    # A diagram that cannot be built: exit 1, nothing simulated, the run already there left as it was.
    from drake_vsadmit.running import simulate  # noqa: PLC0415

    def broken(*args, **kwargs):
        raise RuntimeError("injected: the diagram cannot be built")

    monkeypatch.setattr(simulate, "build_diagram", broken)
    capsys.readouterr()
    assert _tiny_run(out, "--overwrite") == 1
    assert "left as it was" in capsys.readouterr().err
    assert _files(out) == before
    # Into a new folder the same failure is kept, with why.
    assert _tiny_run(tmp_path / "new") == 1
    failure = load_metrics(tmp_path / "new")["failure"]
    assert failure["system"] == "build" and "injected" in failure["reason"]


def test_overwrite_never_clears_a_folder_that_is_not_ours(tmp_path, capsys):
    """A user's project folder with its own config.yaml (used as --case), notes and a subfolder is refused."""
    project = tmp_path / "project"
    (project / "data").mkdir(parents=True)
    (project / "config.yaml").write_text("seed: 3\n")
    (project / "metrics.json").write_text('{"mine": 1}\n')
    (project / "notes.txt").write_text("mine")
    (project / "data" / "x.csv").write_text("1,2\n")
    before = sorted(p.relative_to(project) for p in project.rglob("*"))
    argv = ["--case", str(project / "config.yaml"), "--overwrite"]
    assert _tiny_run(project, *argv) == 2
    assert "--overwrite clears only a run folder" in capsys.readouterr().err
    assert sorted(p.relative_to(project) for p in project.rglob("*")) == before


def test_overwrite_replaces_only_the_files_of_a_run(tmp_path):
    out = tmp_path / "run"
    assert _tiny_run(out, "--seed", "1") == 0
    (out / "my_notes.txt").write_text("kept")
    (out / "seed1").mkdir()  # a batch's seed folder inside a run folder
    assert _tiny_run(out, "--overwrite", "--seed", "2") == 0
    assert load_metrics(out)["seed"] == 2
    assert (out / "my_notes.txt").read_text() == "kept" and (out / "seed1").is_dir()


def test_ctrl_c_while_building_keeps_a_failed_record(tmp_path, monkeypatch):
    from drake_vsadmit.running import simulate  # noqa: PLC0415

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(simulate, "build_diagram", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_case(replace(Config(), **{"simulation.duration_s": 0.5}), tmp_path / "r", plot=False)
    failure = load_metrics(tmp_path / "r")["failure"]
    assert failure["reason"] == "interrupted (Ctrl-C) before the simulation started" and failure["system"] == "user"
