"""Bad input, every way in: each is refused with one line naming the field, the value and what is allowed.

Each case is (name, how to build the argv in a temporary folder, the exit code, a fragment the one-line message
must contain).  Nothing here is simulated for more than a few control ticks: the refusals come before the run
(flags, ``--set``, case files, URDFs, output folders) or from a run folder that is read.  No case may print a
Python traceback, and every message is one line.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from drake_vsadmit import cli

OK_RUN = ["run", "--duration", "0.01", "--no-plot"]


def _file(tmp: Path, name: str, content: str | bytes) -> str:
    path = tmp / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return str(path)


def _run_folder(tmp: Path) -> Path:
    """A real (tiny) run folder to break."""
    out = tmp / "run"
    assert cli.main([*OK_RUN, "--out", str(out)]) == 0
    return out


def _truncated_npz(tmp: Path) -> list[str]:
    out = _run_folder(tmp)
    data = (out / "timeseries.npz").read_bytes()
    (out / "timeseries.npz").write_bytes(data[: len(data) // 2])
    return ["replay", str(out)]


def _corrupt_config(tmp: Path) -> list[str]:
    out = _run_folder(tmp)
    (out / "config.yaml").write_text("camera: {focal_length_px: [1, 2]}\n")
    return ["replay", str(out)]


def _non_empty_out(tmp: Path) -> list[str]:
    (tmp / "mine").mkdir()
    (tmp / "mine" / "notes.txt").write_text("mine")
    return [*OK_RUN, "--out", str(tmp / "mine")]


def _overwrite_foreign(tmp: Path) -> list[str]:
    return [*_non_empty_out(tmp), "--overwrite"]


def _existing_run(tmp: Path) -> list[str]:
    return [*OK_RUN, "--out", str(_run_folder(tmp))]


def _corrupt_runs_json(tmp: Path) -> list[str]:
    (tmp / "res").mkdir()
    (tmp / "res" / "runs.json").write_text('[{"spec": {"group": "case1"')
    return ["paper", "--out", str(tmp / "res"), "--report-only"]


def _bad_urdf(tmp: Path) -> list[str]:
    path = _file(tmp, "bad.urdf", "<robot name='x'><link name='a'><inertial></link></robot>")
    return [*OK_RUN, "--set", f"robot.urdf={path}"]


def _case(tmp: Path, text: str | bytes) -> list[str]:
    return [*OK_RUN, "--case", _file(tmp, "case.yaml", text)]


def _set(item: str) -> Callable[[Path], list[str]]:
    return lambda tmp: [*OK_RUN, "--out", str(tmp / "o"), "--set", item]


def _argv(*args: str) -> Callable[[Path], list[str]]:
    return lambda tmp: list(args)


def _failed_before_logging(tmp: Path) -> list[str]:
    """A run folder of a run that failed before it logged anything (its diagram could not be built)."""
    from drake_vsadmit.config import Config  # noqa: PLC0415
    from drake_vsadmit.running.run_folder import write_run  # noqa: PLC0415

    failure = {"reason": "x: cannot be built", "time_s": 0.0, "system": "build", "kind": "RuntimeError"}
    write_run(tmp / "failed", Config(), {"status": "failed", "failure": failure, "warnings": []})
    return ["replay", str(tmp / "failed")]


def _failed_without_rows(tmp: Path) -> list[str]:
    out = _run_folder(tmp)
    with np.load(out / "timeseries.npz") as data:
        arrays = {k: data[k][:0] for k in data.files}
    np.savez_compressed(out / "timeseries.npz", **arrays)
    return ["replay", str(out)]


def _sweep_folder(tmp: Path, summary: str) -> Path:
    folder = tmp / "sweep"
    folder.mkdir()
    (folder / "spec.yaml").write_text("case: 1\ncontrollers: [ltasmc]\ngrid: {admittance.rho: [100, 200]}\n")
    (folder / "summary.csv").write_text(summary)
    return folder


def _foreign_summary(tmp: Path) -> list[str]:
    return ["sweep-plot", str(_sweep_folder(tmp, "name,value\na,1\nb,2\n"))]


def _binary_summary(tmp: Path) -> list[str]:
    folder = _sweep_folder(tmp, "")
    (folder / "summary.csv").write_bytes(b"\xff\xfe\x00garbage")
    return ["sweep-plot", str(folder)]


def _figures_a_file(tmp: Path) -> list[str]:
    summary = "run_id,controller,seed,admittance.rho,status,error,wall_time_s\nab,ltasmc,0,100,ok,,1\n"
    folder = _sweep_folder(tmp, summary)
    (folder / "figures").write_text("not a folder")
    return ["sweep-plot", str(folder)]


def _empty_runs_json(tmp: Path) -> list[str]:
    (tmp / "res").mkdir()
    (tmp / "res" / "runs.json").write_text("[]")
    return ["paper", "--out", str(tmp / "res"), "--report-only"]


def _studies_without_summaries(tmp: Path) -> list[str]:
    (tmp / "studies" / "camera_rate").mkdir(parents=True)
    return ["studies", "--doc-only", "--out", str(tmp / "studies"), "--doc", str(tmp / "studies.md")]


def _spec(text: str) -> Callable[[Path], list[str]]:
    return lambda tmp: ["sweep", _file(tmp, "spec.yaml", text), "--out", str(tmp / "s"), "--workers", "1"]


#: (name, argv builder, exit code, message fragment)
CASES: list[tuple[str, Callable[[Path], list[str]], int, str]] = [
    # -- flags
    ("duration zero", _argv("run", "--duration", "0"), 2, "--duration: '0'; allowed: a number > 0"),
    ("duration nan", _argv("run", "--duration", "nan"), 2, "allowed: a number > 0"),
    ("duration text", _argv("run", "--duration", "long"), 2, "--duration: 'long'"),
    ("negative seed", _argv("run", "--seed", "-1"), 2, "--seed: '-1'; allowed: an integer >= 0"),
    ("rho zero", _argv("run", "--rho", "0"), 2, "--rho: '0'"),
    ("unknown controller", _argv("run", "--controller", "pid"), 2, "invalid choice: 'pid'"),
    ("fps zero", _argv("replay", "x", "--fps", "0"), 2, "--fps: '0'; allowed: a number > 0"),
    ("workers negative", _argv("compare", "--case", "1", "--workers", "-1"), 2, "--workers: '-1'"),
    ("seeds zero", _argv("compare", "--case", "1", "--seeds", "0"), 2, "--seeds: '0'; allowed: an integer >= 1"),
    ("unknown compare case", _argv("compare", "--case", "7"), 2, "invalid --case '7'"),
    ("paper workers zero", _argv("paper", "--workers", "0"), 2, "--workers: '0'"),
    ("seeds beyond the limit", _argv("compare", "--case", "1", "--seeds", "100000000"), 2,
     "--seeds: '100000000'; allowed: an integer >= 1 and <= 10000 (each seed is one more run"),
    ("workers beyond the limit", _argv("paper", "--workers", "100000"), 2, "and <= "),
    ("dask-local beyond the limit", _argv("sweep", "s.yaml", "--dask-local", "100000"), 2, "--dask-local: '100000'"),
    ("unknown flag", _argv("run", "--speed", "2"), 2, "unrecognized arguments: --speed"),
    # -- --set: typed like a YAML file
    ("set without =", _set("seed"), 2, "expected KEY=VALUE"),
    ("set bool maybe", _set("saturation.enabled=maybe"), 2, "saturation.enabled = 'maybe'; allowed: true or false"),
    ("set seed bool", _set("seed=true"), 2, "seed = True; allowed: an integer"),
    ("set seed float", _set("seed=1.5"), 2, "seed = 1.5; allowed: an integer"),
    ("set unknown field", _set("camera.focal=3"), 2, "unknown configuration field camera.focal"),
    ("set unknown section", _set("cam.focal_length_px=3"), 2, "unknown configuration field cam"),
    ("set number text", _set("admittance.rho=abc"), 2, "admittance.rho = 'abc'; allowed: a number"),
    ("set list element", _set("camera.image_size_px=[1024.5,3]"), 2, "camera.image_size_px[0] = 1024.5"),
    ("set list for scalar", _set("admittance.rho=[1,2]"), 2, "admittance.rho = [1, 2]; allowed: a number"),
    ("set scalar for section", _set("admittance=3"), 2, "admittance = 3; allowed: a mapping"),
    ("set malformed yaml", _set("ltasmc.mu=[1,2"), 2, "malformed YAML"),
    ("set empty key part", _set("camera..focal_length_px=3"), 2, "empty part between dots"),
    ("q0 outside the joint limits", _set("robot.q0_rad=[100,0,0,0,0,0]"), 2,
     "robot.q0_rad[0] = 100.0; allowed: within the URDF's joint limits [-2.96, 2.96] rad"),
    ("q0 length", _set("robot.q0_rad=[1,2]"), 2, "robot.q0_rad = [1.0, 2.0]; allowed: one position per joint"),
    ("gains length", _set("ltasmc.mu=[1,2]"), 2, "ltasmc.mu = [1.0, 2.0]; allowed: a list of exactly 8 numbers"),
    ("negative gain", _set("ltasmc.phi=[10,10,10,10,10,10,10,-1]"), 2, "ltasmc.phi[7] = -1"),
    ("coincident features", _set("camera.features_W_m=[[0.5,0,0.3],[0.5,0,0.3],[0.4,0,0.3],[0.4,0.1,0.3]]"), 2,
     "camera.features_W_m[1] = [0.5, 0.0, 0.3]; allowed: a point distinct"),
    ("three features", _set("camera.features_W_m=[[0.5,0,0.3],[0.4,0,0.3],[0.4,0.1,0.3]]"), 2,
     "exactly 4 points"),
    ("unknown integrator", _set("simulation.simulator.integration_scheme=rk45"), 2,
     "integration_scheme = 'rk45'; allowed: one of"),
    ("fixed-step integrator", _set("simulation.simulator.integration_scheme=explicit_euler"), 2,
     "allowed: an error-controlled scheme"),
    ("start time", _set("simulation.simulator.start_time=0.5"), 2, "start_time = 0.5; allowed: 0"),
    ("huge seed", _set("seed=4294967296"), 2, "seed = 4294967296; allowed: an integer in [0, 2**32)"),
    ("case name with ..", _set("case=../evil"), 2, "case = '../evil'; allowed: a plain name"),
    ("unknown controller in set", _set("controller=pid"), 2, "controller = 'pid'; allowed: one of"),
    ("camera period zero", _set("camera.sample_period_s=0"), 2, "camera.sample_period_s = 0"),
    ("hold before approach", _set("trajectory.hold_end_s=1"), 2, "trajectory.hold_end_s = 1"),
    ("saturation bounds", _set("saturation.tau_min_Nm=[9,-8,-8,-8,-8,-8]"), 2, "saturation.tau_min_Nm[0] = 9"),
    ("surface stiffer than tool", _set("surface.stiffness_N_per_m=1e7"), 2, "surface.stiffness_N_per_m = 10000000"),
    ("missing urdf", _set("robot.urdf=nope.urdf"), 2, "robot.urdf = 'nope.urdf': no such file"),
    ("unknown frame", _set("robot.camera_frame=nope"), 2, "robot.camera_frame = 'nope'; the URDF"),
    ("unknown sensor joint", _set("robot.force_sensor_joint=nope"), 2, "robot.force_sensor_joint = 'nope'"),
    ("malformed urdf", _bad_urdf, 2, "Drake cannot parse"),
    # -- case files
    ("malformed case yaml", lambda tmp: _case(tmp, "camera: [1,\n"), 2, "malformed YAML at line"),
    ("case is a directory", lambda tmp: [*OK_RUN, "--case", str(tmp)], 2, "it is a directory"),
    ("binary case file", lambda tmp: _case(tmp, b"\x89PNG\r\n\x1a\n\xff\xfe"), 2, "not a text (UTF-8 YAML) file"),
    ("duplicate keys", lambda tmp: _case(tmp, "seed: 1\nseed: 2\n"), 2, "duplicate key 'seed' at line 2"),
    ("unknown top-level key", lambda tmp: _case(tmp, "controler: ltasmc\n"), 2, "unknown configuration field con"),
    ("section as list", lambda tmp: _case(tmp, "admittance: [1, 2]\n"), 2, "admittance = [1, 2]; allowed: a mapping"),
    ("missing case", _argv(*OK_RUN, "--case", "nine"), 2, "unknown case 'nine'"),
    ("endless case file", _argv(*OK_RUN, "--case", "/dev/zero"), 2, "'/dev/zero': larger than 1 MiB"),
    # -- output folders
    ("out is a file", lambda tmp: [*OK_RUN, "--out", _file(tmp, "f.txt", "x")], 2, "it is a file"),
    ("out not empty", _non_empty_out, 2, "the folder is not empty"),
    ("overwrite a foreign folder", _overwrite_foreign, 2, "--overwrite clears only a run folder"),
    ("out holds a run", _existing_run, 2, "or --overwrite to replace the run"),
    # -- run folders read back
    ("replay of an empty folder", lambda tmp: ["replay", str(tmp)], 2, "not a run folder"),
    ("replay of a truncated npz", _truncated_npz, 2, "timeseries.npz is truncated or corrupt"),
    ("replay of a corrupt config", _corrupt_config, 2, "camera.focal_length_px = [1, 2]; allowed: a number"),
    ("report-only without runs", lambda tmp: ["paper", "--out", str(tmp), "--report-only"], 2, "--report-only needs"),
    ("report-only of corrupt runs.json", _corrupt_runs_json, 2, "runs.json': missing or corrupt"),
    # -- output paths of the other commands, and what they read
    ("replay of a run that logged nothing", _failed_before_logging, 2, "nothing to replay, it logged no signal"),
    ("replay of a run with no rows", _failed_without_rows, 2, "nothing to replay, it logged no row"),
    ("replay --html a folder", lambda tmp: ["replay", str(_run_folder(tmp)), "--html", str(tmp)], 2,
     "invalid --html"),
    ("replay faster than the log", lambda tmp: ["replay", str(_run_folder(tmp)), "--fps", "1e9"], 2,
     "invalid --fps 1e+09: allowed: at most the log's rate, 1000 rows per second"),
    ("sweep-plot of a binary summary", _binary_summary, 2, "summary.csv is not a CSV text file"),
    ("replay of a missing folder", _argv("replay", "nope"), 2, "'nope': not a run folder of `vsadmit run` (no such"),
    ("compare --out a file", lambda tmp: ["compare", "--case", "1", "--out", _file(tmp, "f", "x")], 2,
     "it is a file"),
    ("paper --out a file", lambda tmp: ["paper", "--out", _file(tmp, "f", "x")], 2, "it is a file"),
    ("paper --report a folder", lambda tmp: ["paper", "--out", str(tmp / "o"), "--report", str(tmp)], 2,
     "invalid --report"),
    ("sweep-plot of a foreign summary", _foreign_summary, 2, "has no column 'status'"),
    ("sweep-plot with figures a file", _figures_a_file, 2, "figures' is a file"),
    ("report-only of an empty runs.json", _empty_runs_json, 2, "it lists no runs"),
    ("studies --doc a folder", lambda tmp: ["studies", "--doc-only", "--doc", str(tmp)], 2, "invalid --doc"),
    ("studies --doc-only of a missing folder", lambda tmp: ["studies", "--doc-only", "--out", str(tmp / "no"),
     "--doc", str(tmp / "s.md")], 2, "no such folder; --doc-only reports"),  # fmt: skip
    ("studies --doc-only without summaries", _studies_without_summaries, 2, "no study there has a summary.csv"),
    ("cell --lcm-url not LCM's", _argv("cell", "--lcm-url", "nonsense://x"), 2,
     "--lcm-url = 'nonsense://x'; allowed: an LCM URL"),
    ("lcm.url not LCM's", _set("lcm.url=http://x"), 2, "lcm.url = 'http://x'; allowed: an LCM URL"),
    # -- plans too large to build
    ("sweep of 10^8 seeds", _spec("case: 1\ncontrollers: [ltasmc]\nseeds: 100000000\n"), 2,
     "seeds = 100000000; allowed: at most 100,000 seeds"),
    ("sweep of 10^9 samples", _spec("case: 1\ncontrollers: [ltasmc]\nrandom:\n  admittance.rho: {uniform: [1, 2], "
                                     "samples: 1000000000}\n"), 2, "samples = 1000000000; allowed: an integer in [1, "),
    ("sweep of 10^6 runs", _spec("case: 1\ncontrollers: [ltasmc, asmc]\nseeds: 1000\ngrid:\n  admittance.rho: ["
                                 + ", ".join(str(100 + i) for i in range(500)) + "]\n"), 2,
     "it plans 1,000,000 runs (controllers x seeds x grid x zip x random samples); allowed: at most 100,000"),
]


def test_at_least_forty_kinds_of_bad_input():
    assert len(CASES) >= 40
    assert len({name for name, *_ in CASES}) == len(CASES)


@pytest.mark.parametrize(("name", "argv", "code", "fragment"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_refused_with_one_line(name, argv, code, fragment, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    args = argv(tmp_path)
    capsys.readouterr()  # what building the argv printed (a good run for the run-folder cases)
    assert cli.main(args) == code
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, f"{name}: expected one line, got:\n{err}"
    assert "Traceback" not in err
    assert fragment in lines[0], f"{name}: {lines[0]!r} lacks {fragment!r}"


def test_debug_shows_the_traceback(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    from drake_vsadmit.config import ConfigError

    with pytest.raises(ConfigError):
        cli.main(["run", "--debug", "--set", "seed=true"])


def test_set_is_typed_like_yaml(tmp_path):
    """What YAML 1.1 reads as a string is still a number for a float field, and the value arrives typed."""
    out = tmp_path / "o"
    assert cli.main([*OK_RUN, "--out", str(out), "--set", "admittance.rho=1e3", "--set", "seed=7"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["rho"] == 1000.0 and isinstance(metrics["rho"], float)
    assert metrics["seed"] == 7 and metrics["status"] == "ok"
    assert np.load(out / "timeseries.npz")["t"][-1] == pytest.approx(0.01)
