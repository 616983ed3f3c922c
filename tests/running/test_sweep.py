"""vsadmit sweep: specs validated before any run, the same rows on processes and on Dask, nothing lost on a real
signal, failures recorded, resumed sweeps that skip finished runs, and the sweep figures.

Every run is short (0.05-0.5 s simulated): the file takes about half a minute on 2 cores.
"""

from __future__ import annotations

import hashlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest
import yaml

from drake_vsadmit import cli
from drake_vsadmit.analysis.metrics import METRICS
from drake_vsadmit.config import load_config
from drake_vsadmit.reports.sweep_figures import plotted_metrics
from drake_vsadmit.running import batch
from drake_vsadmit.running.batch import SINGLE_THREAD_ENV
from drake_vsadmit.running.run_folder import CONFIG_FILE, METRICS_FILE, RUN_MARKER_FILE, TIMESERIES_FILE, load_metrics
from drake_vsadmit.running.sweep import FIGURES_DIR, RUNS_DIR, SPEC_FILE, SUMMARY_FILE, summary_columns
from drake_vsadmit.running.sweep_spec import RUN_ID_LENGTH, parse_spec, plan_sweep

#: Two controllers, a 2 x 2 grid and two seeds with sensor noise (so seeds differ): 16 runs of 0.05 s.
SMALL = {
    "case": 1,
    "controllers": ["ltasmc", "pvfc"],
    "duration_s": 0.05,
    "seeds": 2,
    "grid": {"admittance.rho": [100, 200], "control.inertia_uncertainty": [0.0, 0.05]},
    "set": {"force_sensor.noise_std_N": 0.025, "camera.pixel_noise_std_px": 0.025},
}
#: Columns that measure the machine, not the run.
TIMING = ["wall_time_s", "realtime_factor"]


def _spec(tmp: Path, data: dict | str, name: str = "spec.yaml") -> str:
    path = tmp / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return str(path)


def _sweep(capsys, spec: str, out: Path, *flags: str) -> tuple[int, str, str]:
    code = cli.main(["sweep", spec, "--out", str(out), *flags])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _summary(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / SUMMARY_FILE)


@pytest.fixture(scope="module")
def pool_sweep(tmp_path_factory) -> Path:
    """The small sweep through a pool of 2 worker processes, with its figures (the default at the end)."""
    tmp = tmp_path_factory.mktemp("pool")
    out = tmp / "sweep"
    assert cli.main(["sweep", _spec(tmp, SMALL), "--out", str(out), "--workers", "2"]) == 0
    return out


def test_the_summary_has_one_row_per_run_and_pandas_reads_it(pool_sweep):
    df = _summary(pool_sweep)
    spec = parse_spec((pool_sweep / SPEC_FILE).read_text())
    assert list(df.columns) == summary_columns(spec)
    assert len(df) == 2 * 2 * 2 * 2 and df["run_id"].is_unique
    assert set(df["status"]) == {"ok"} and df["error"].isna().all()
    # the grid is full factorial, for every controller and seed
    counts = df.groupby(["controller", "seed", "admittance.rho", "control.inertia_uncertainty"]).size()
    assert len(counts) == 16 and set(counts) == {1}
    for key in ("max_abs_torque_Nm", "sim_time_s", "wall_time_s", "convergence_time_s"):
        assert pd.api.types.is_float_dtype(df[key]), key
    assert df["convergence_time_s"].isna().all()  # a 0.05 s run does not cover the approach
    assert df["sim_time_s"].sub(0.05).abs().max() < 1e-9
    # noise makes the seeds differ; the inertia error changes the torques
    by_seed = df.groupby("seed")["max_abs_torque_Nm"].apply(list)
    assert by_seed[0] != by_seed[1]
    assert df.groupby("control.inertia_uncertainty")["max_abs_torque_Nm"].mean().diff().abs().iloc[-1] > 0


def test_each_run_folder_holds_its_configuration_and_metrics(pool_sweep):
    df = _summary(pool_sweep).set_index("run_id")
    folders = sorted((pool_sweep / RUNS_DIR).iterdir())
    assert sorted(p.name for p in folders) == sorted(df.index)
    for folder in folders:
        assert sorted(p.name for p in folder.iterdir()) == [RUN_MARKER_FILE, CONFIG_FILE, METRICS_FILE]  # no timeseries
        text = (folder / CONFIG_FILE).read_text()
        assert folder.name == hashlib.sha256(text.encode()).hexdigest()[:RUN_ID_LENGTH]
        config, metrics, row = load_config(folder / CONFIG_FILE), load_metrics(folder), df.loc[folder.name]
        assert config.admittance.rho == row["admittance.rho"] and config.controller == row["controller"]
        assert config.control.inertia_uncertainty == row["control.inertia_uncertainty"]
        assert config.seed == row["seed"] and config.simulation.duration_s == 0.05
        assert config.force_sensor.noise_std_N == 0.025  # `set:`
        assert metrics["max_abs_torque_Nm"] == row["max_abs_torque_Nm"]


def test_a_local_dask_cluster_gives_the_same_rows(pool_sweep, tmp_path, capsys):
    before = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
    code, _, err = _sweep(capsys, _spec(tmp_path, SMALL), tmp_path / "dask", "--dask-local", "2", "--no-plot")
    assert code == 0, err
    assert "a local Dask cluster of 2 workers" in err
    pool = _summary(pool_sweep).drop(columns=TIMING).set_index("run_id").sort_index()
    dask = _summary(tmp_path / "dask").drop(columns=TIMING).set_index("run_id").sort_index()
    assert list(dask.index) == list(pool.index)
    pd.testing.assert_frame_equal(dask, pool, check_exact=True)
    assert not (tmp_path / "dask" / FIGURES_DIR).exists()  # --no-plot
    # Dask's nannies set the workers' thread variables in this process too: the sweep puts them back.
    assert {k: os.environ.get(k) for k in SINGLE_THREAD_ENV} == before


def test_an_existing_dask_cluster_gives_the_same_rows(pool_sweep, tmp_path, capsys):
    from distributed import LocalCluster  # noqa: PLC0415

    spec = _spec(tmp_path, {**SMALL, "controllers": ["pvfc"], "seeds": [1]})
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address=None) as cluster:
        code, _, err = _sweep(capsys, spec, tmp_path / "sweep", "--dask-scheduler", cluster.scheduler_address)
    assert code == 0, err
    assert f"on the Dask cluster at {cluster.scheduler_address}" in err
    mine = _summary(tmp_path / "sweep").drop(columns=TIMING).set_index("run_id")
    pool = _summary(pool_sweep).drop(columns=TIMING).set_index("run_id")
    assert len(mine) == 4 and set(mine["controller"]) == {"pvfc"} and set(mine["seed"]) == {1}
    pd.testing.assert_frame_equal(mine, pool.loc[mine.index], check_exact=True)  # the same runs, the same numbers


def test_an_unreachable_scheduler_is_refused_before_anything_is_written(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(batch, "CONNECT_TIMEOUT_S", 1)
    out = tmp_path / "sweep"
    message = _message(
        capsys, ["sweep", _spec(tmp_path, SMALL), "--out", str(out), "--dask-scheduler", "tcp://127.0.0.1:9"]
    )
    assert "invalid --dask-scheduler 'tcp://127.0.0.1:9': cannot connect" in message
    assert not out.exists()


def test_the_readme_spec_is_valid_and_has_the_runs_it_says():
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    section = readme.split("## Parameter sweeps", 1)[1]
    spec = parse_spec(section.split("```yaml\n", 1)[1].split("```", 1)[0])
    claimed = int(re.search(r"= (\d+) runs", section).group(1))
    assert len(plan_sweep(spec).runs) == claimed


def test_sweep_plot_writes_a_figure_per_field_and_heatmaps(pool_sweep, capsys):
    rows = _summary(pool_sweep).astype(str).replace("nan", "").to_dict("records")
    metrics = plotted_metrics(rows)
    assert "max_abs_torque_Nm" in metrics and "convergence_time_s" not in metrics  # no value: no panel
    expected = {"vs_admittance.rho.png", "vs_control.inertia_uncertainty.png"} | {f"heatmap_{m}.png" for m in metrics}
    figures = pool_sweep / FIGURES_DIR
    assert {p.name for p in figures.iterdir()} == expected  # drawn at the end of the sweep
    for p in figures.iterdir():
        p.unlink()
    assert cli.main(["sweep-plot", str(pool_sweep)]) == 0
    assert {p.name for p in figures.iterdir()} == expected
    for p in figures.iterdir():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
    assert cli.main(["sweep-plot", str(pool_sweep / RUNS_DIR)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "spec.yaml not found" in err


def test_a_failing_run_is_recorded_the_sweep_goes_on_and_a_rerun_retries_only_it(tmp_path, capsys):
    # A 100 px image: the features are outside it from the start, the camera sensor stops that run.
    spec = {
        "case": 1,
        "controllers": ["ltasmc"],
        "duration_s": 0.05,
        "grid": {"camera.image_size_px": [[1024, 1024], [100, 100], [1000, 1000]]},
    }
    path, out = _spec(tmp_path, spec), tmp_path / "sweep"
    code, _, err = _sweep(capsys, path, out, "--workers", "1", "--save-timeseries", "--no-plot")
    assert code == 1
    df = _summary(out)
    assert list(df["status"]) == ["ok", "failed", "ok"]
    failed = df[df["status"] == "failed"].iloc[0]
    assert "outside the image" in failed["error"] and failed["run_id"] in err
    assert df.loc[df["status"] == "ok", "max_abs_torque_Nm"].notna().all()
    for run_id in df["run_id"]:
        assert (out / RUNS_DIR / run_id / TIMESERIES_FILE).is_file()  # --save-timeseries, failed run too
    mtimes = {r: (out / RUNS_DIR / r / METRICS_FILE).stat().st_mtime_ns for r in df["run_id"]}
    code, _, err = _sweep(capsys, path, out, "--workers", "1", "--save-timeseries", "--no-plot")
    assert code == 1 and "3 runs, 2 already finished, 1 to run" in err
    again = {r: (out / RUNS_DIR / r / METRICS_FILE).stat().st_mtime_ns for r in df["run_id"]}
    assert [again[r] == mtimes[r] for r in df["run_id"]] == [True, False, True]
    # another spec into this folder is refused
    other = _spec(tmp_path, {**spec, "duration_s": 0.1}, "other.yaml")
    code, _, err = _sweep(capsys, other, out)
    assert code == 2 and err.count("\n") == 1 and "holds another sweep" in err


def test_a_run_that_raises_is_recorded_with_its_error(tmp_path, capsys, monkeypatch):
    """An injected failure outside the simulation (here: in run_case itself) fails that run only."""
    from drake_vsadmit.running import run_folder as runs  # noqa: PLC0415

    real = runs.run_case

    def run_case(config, *args, **kwargs):
        if config.admittance.rho == 200:
            raise RuntimeError("injected failure\nsecond line")
        return real(config, *args, **kwargs)

    monkeypatch.setattr(runs, "run_case", run_case)
    spec = {"case": 1, "controllers": ["pvfc"], "duration_s": 0.05, "grid": {"admittance.rho": [100, 200, 300]}}
    code, _, _ = _sweep(capsys, _spec(tmp_path, spec), tmp_path / "sweep", "--workers", "1", "--no-plot")
    assert code == 1
    df = _summary(tmp_path / "sweep")
    assert list(df["status"]) == ["ok", "failed", "ok"]
    assert df["error"].iloc[1] == "sweep: RuntimeError: injected failure"
    metrics = load_metrics(tmp_path / "sweep" / RUNS_DIR / df["run_id"].iloc[1])
    assert metrics["failure"]["kind"] == "RuntimeError" and metrics["wall_time_s"] >= 0


def _message(capsys, argv: list[str]) -> str:
    """The one-line message of a refused command, without its `vsadmit <command>: ` prefix."""
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err.split(": ", 1)[1].strip()


RUN = ["run", "--duration", "0.01", "--no-plot"]


@pytest.mark.parametrize(
    ("change", "run_set", "fragment"),
    [
        ({"grid": {"admittance.rhoo": [1, 2]}}, "admittance.rhoo=1", "unknown configuration field admittance.rhoo"),
        ({"grid": {"admittance.rho": [100, -1]}}, "admittance.rho=-1", "admittance.rho = -1.0"),
        ({"controllers": ["ltasmc", "ltasmk"]}, "controller=ltasmk", "controller = 'ltasmk'"),
        ({"set": {"camera.mode": "fisheye"}}, "camera.mode=fisheye", "camera.mode = 'fisheye'"),
        ({"duration_s": "long"}, "simulation.duration_s=long", "simulation.duration_s = 'long'"),
        ({"seeds": [0, -3]}, "seed=-3", "seed = -3"),
        ({"grd": {"admittance.rho": [1]}}, None, "unknown key 'grd'"),
        ({"seeds": 0}, None, "seeds = 0; allowed: a count"),
        ({"grid": {"admittance.rho": 5}}, None, "grid.admittance.rho = 5; allowed: a non-empty list"),
        ({"grid": {"seed": [1, 2]}}, None, "the spec's own key `seeds`"),
        ({"random": {"admittance.rho": {"uniform": [2, 1]}}}, None, "random.admittance.rho.uniform = [2, 1]"),
        ({"random": {"admittance.rho": {"gauss": [0, 1]}}}, None, "random.admittance.rho = {'gauss'"),
        ({"set": {"admittance.rho": 3}}, None, "set.admittance.rho is also given in grid.admittance.rho"),
        ({"case": 7}, None, "unknown case '7'"),
        (
            {"set": {"camera.mode": "rendered"}, "grid": {"faults.occlusions": [[[2, 0.5, 0.1]], [[2, 0, 0.1]]]}},
            None,
            "faults.occlusions[0] = [2.0, 0.0, 0.1]; allowed: a window starting after 0 s with camera.mode rendered",
        ),
    ],
)
def test_a_bad_spec_is_refused_before_any_run(tmp_path, capsys, change, run_set, fragment):
    spec = {**SMALL, **change}
    out = tmp_path / "sweep"
    message = _message(capsys, ["sweep", _spec(tmp_path, spec), "--out", str(out)])
    assert fragment in message
    assert not out.exists()  # nothing written, nothing run
    if run_set is not None:  # the very message of `vsadmit run --set`
        # A field is set once on a command line: a bad duration is given by --set alone, without RUN's --duration.
        run = ["run", "--no-plot"] if run_set.startswith("simulation.duration_s=") else RUN
        assert message == _message(capsys, [*run, "--set", run_set, "--out", str(tmp_path / "run")])


def test_the_plan_accepts_the_rendered_camera_with_latency_and_faults_as_the_build_does():
    spec = parse_spec(
        "case: 1\ncontrollers: [ltasmc]\nset:\n  camera.mode: rendered\n  camera.latency_s: 0.02\n"
        "  faults.camera_drop_probability: 0.1\n  faults.camera_outages_s: [[0.5, 0.1]]\n"
        "  faults.occlusions: [[2, 0.3, 0.1]]\n"
    )
    (run,) = plan_sweep(spec).runs
    assert run.config.camera.mode == "rendered" and run.config.camera.latency_s == 0.02


def test_malformed_specs_are_refused_in_one_line(tmp_path, capsys):
    dup = _spec(tmp_path, "case: 1\ncontrollers: [ltasmc]\ncase: 2\n", "dup.yaml")
    assert "duplicate key 'case'" in _message(capsys, ["sweep", dup, "--out", str(tmp_path / "a")])
    assert "missing key 'controllers'" in _message(
        capsys, ["sweep", _spec(tmp_path, {"case": 1}, "b.yaml"), "--out", str(tmp_path / "b")]
    )
    assert "no such file" in _message(capsys, ["sweep", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "c")])
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "notes.txt").write_text("mine")
    assert "holds no spec.yaml" in _message(capsys, ["sweep", _spec(tmp_path, SMALL), "--out", str(tmp_path / "full")])
    assert "--workers" in _message(capsys, ["sweep", dup, "--workers", "0"])


#: 12 runs of 0.2 s (about half a second each with the build): long enough to stop midway (9 runs on 2 workers
#: after the third has finished), short enough to finish in seconds.
LONGER = {
    "case": 1,
    "controllers": ["ltasmc"],
    "duration_s": 0.2,
    "grid": {"admittance.rho": list(range(100, 1300, 100))},
}


def test_a_real_sigint_keeps_the_finished_runs_and_a_rerun_completes_without_recomputing_them(tmp_path, capsys):
    spec, out = _spec(tmp_path, LONGER), tmp_path / "sweep"
    argv = ["sweep", spec, "--out", str(out), "--workers", "2", "--no-plot"]
    # `vsadmit sweep` with Ctrl-C handled as in a terminal: a test run from a background shell inherits an ignored
    # SIGINT, and Python then leaves it ignored.
    main = "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    main += "from drake_vsadmit.cli import main; sys.exit(main())"
    proc = subprocess.Popen(
        [sys.executable, "-c", main, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 120
    while len(list(out.glob(f"{RUNS_DIR}/*/{METRICS_FILE}"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    workers = psutil.Process(proc.pid).children(recursive=True)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted; what was computed is kept" in err and "Traceback" not in err
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive  # the workers were stopped with the sweep
    finished = {p.parent.name: p.stat().st_mtime_ns for p in out.glob(f"{RUNS_DIR}/*/{METRICS_FILE}")}
    df = _summary(out)
    assert 3 <= len(finished) < 12, "the sweep was not stopped midway"
    assert set(df["run_id"]) == set(finished) and set(df["status"]) == {"ok"}  # summary.csv = the finished runs

    code, _, err = _sweep(capsys, spec, out, "--workers", "2", "--no-plot")
    assert code == 0, err
    assert f"12 runs, {len(finished)} already finished, {12 - len(finished)} to run" in err
    df = _summary(out)
    assert len(df) == 12 and set(df["status"]) == {"ok"}
    assert sorted(df["admittance.rho"]) == [float(x) for x in LONGER["grid"]["admittance.rho"]]
    for run_id, mtime in finished.items():
        assert (out / RUNS_DIR / run_id / METRICS_FILE).stat().st_mtime_ns == mtime  # not recomputed
    assert set(METRICS) <= set(df.columns)
