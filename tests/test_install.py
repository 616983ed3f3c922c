"""A normal (non-editable) install works anywhere: the wheel carries urdf/ and cases/ as package data and the
compiled kernels (drake_vsadmit.model._kernels, built from _kernels.c by setup.py); without a C compiler
(``CC=false``) the install still succeeds, without them, and runs a case on the numpy references, with the same
results.

The wheel is built from this checkout's files (copied to a temporary folder, so that the build leaves no
build/ or egg-info behind), installed into a fresh virtual environment and run from a folder outside the
checkout.  The fresh environment gets drake & co. from this environment through a .pth file that names its
site-packages: a plain path line, so that this environment's own editable-install .pth (which would put the
checkout on the path) is not run, which ``test_wheel_install_runs_outside_the_checkout`` checks.
"""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest

from drake_vsadmit.config import CASES_DIR, ConfigError, case_path
from drake_vsadmit.files import resources
from drake_vsadmit.model.robot import URDF_DIR, resolve_urdf

REPO = Path(__file__).resolve().parent.parent
#: What the wheel is built from (pyproject.toml names README.md as the readme).
SOURCES = ("pyproject.toml", "setup.py", "README.md", "drake_vsadmit", "urdf", "cases")
TIMEOUT_S = 300


def _bin(venv: Path, name: str) -> Path:
    return venv / ("Scripts" if os.name == "nt" else "bin") / name


def _clean_env() -> dict[str, str]:
    """The environment for the fresh install's processes: nothing that would put the checkout on the path."""
    drop = ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "DRAKE_VSADMIT_KERNELS")  # the last: each install's own path
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.pop("VIRTUAL_ENV", None)
    env["PYTHONNOUSERSITE"] = "1"
    env["MPLBACKEND"] = "Agg"
    return env


def _run(cmd: list, **kwargs) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        [str(c) for c in cmd], check=False, capture_output=True, text=True, timeout=TIMEOUT_S, **kwargs
    )
    assert proc.returncode == 0, f"{cmd} exited {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
    return proc


def _build_wheel(tmp: Path, env: dict[str, str] | None = None) -> Path:
    src = tmp / "src"
    src.mkdir(parents=True)
    for name in SOURCES:
        path = REPO / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.so"))
        else:
            shutil.copy2(path, src / name)
    dist = tmp / "dist"
    # This environment's setuptools (the [test] extra) builds it: no download, no build isolation.
    pip_wheel = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-index", "--no-build-isolation"]
    _run([*pip_wheel, "-w", dist, src], env=env)
    (built,) = dist.glob("drake_vsadmit-*.whl")
    return built


def _install(wheel: Path, venv: Path) -> Path:
    _run([sys.executable, "-m", "venv", "--without-pip", venv])
    python = _bin(venv, "python")
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"]).stdout.strip())
    deps = dict.fromkeys(sysconfig.get_path(k) for k in ("purelib", "platlib"))
    (site / "drake_vsadmit_test_deps.pth").write_text("".join(f"{p}\n" for p in deps))
    _run(
        [sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps", "--no-index", wheel],
        env=_clean_env(),
    )
    return venv


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    return _build_wheel(tmp_path_factory.mktemp("wheel"))


@pytest.fixture(scope="module")
def fresh_venv(wheel, tmp_path_factory) -> Path:
    return _install(wheel, tmp_path_factory.mktemp("venv") / "venv")


@pytest.fixture(scope="module")
def compiled_run(fresh_venv, tmp_path_factory) -> tuple[dict, subprocess.CompletedProcess, Path]:
    """The short Case 1 of the compiled install (run once: both tests below read it)."""
    return _run_case(fresh_venv, tmp_path_factory.mktemp("compiled"), "compiled")


def _run_case(venv: Path, tmp_path: Path, name: str) -> tuple[dict, subprocess.CompletedProcess, Path]:
    """``vsadmit run`` of a short Case 1 from a folder outside the checkout (``tmp_path/elsewhere-NAME``): its
    metrics, the process and the run folder."""
    work = tmp_path / f"elsewhere-{name}"
    work.mkdir()
    out = tmp_path / f"run-{name}"
    proc = _run(
        [_bin(venv, "vsadmit"), "run", "--case", "1", "--duration", "0.2", "--no-plot", "--out", out],
        cwd=work,
        env=_clean_env(),
    )
    return json.loads((out / "metrics.json").read_text()), proc, out


def test_wheel_holds_the_package_and_its_data(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    package = REPO / "drake_vsadmit"
    modules = {p.relative_to(REPO).as_posix() for p in package.rglob("*.py") if "__pycache__" not in p.parts}
    # pyproject.toml lists the packages by hand (the data mapping needs it): a forgotten subpackage shows here.
    assert modules - names == set()
    data = {f"drake_vsadmit/_data/urdf/{p.name}" for p in (REPO / "urdf").glob("*.urdf")}
    data |= {f"drake_vsadmit/_data/cases/{p.name}" for p in (REPO / "cases").glob("*.yaml")}
    assert len(data) >= 6
    assert data - names == set()
    # The kernels compiled for this platform (the build compiles _kernels.c; the checkout's own .so is not copied).
    assert [n for n in names if n.startswith("drake_vsadmit/model/_kernels.") and n.endswith(".so")], sorted(names)


def test_wheel_install_runs_outside_the_checkout(fresh_venv, compiled_run):
    metrics, proc, out = compiled_run
    assert metrics["case"] == "case1"
    assert "compiled kernels" not in proc.stderr
    work = out.parent / "elsewhere-compiled"

    where = _run(
        [
            _bin(fresh_venv, "python"),
            "-c",
            "import json, drake_vsadmit, drake_vsadmit.files.resources as r, drake_vsadmit.model.robot as rb;"
            "print(json.dumps([drake_vsadmit.__file__, str(r.urdf_dir()), str(r.cases_dir()), str(rb.URDF_DIR),"
            " str(rb.resolve_urdf('sd7_700.urdf')), r.case_names()]))",
        ],
        cwd=work,
        env=_clean_env(),
    )
    init, urdf_dir, cases_dir, urdf_dir_robot, urdf, names = json.loads(where.stdout)
    venv = fresh_venv.resolve()
    for path in (init, urdf_dir, cases_dir, urdf_dir_robot, urdf):
        resolved = Path(path).resolve()
        assert resolved.is_relative_to(venv), f"{path} is not in the fresh venv {venv}"
        assert not resolved.is_relative_to(REPO), f"{path} comes from the checkout {REPO}"
    assert Path(urdf_dir).parts[-2:] == ("_data", "urdf")
    assert names == sorted(p.stem for p in (REPO / "cases").glob("*.yaml"))


def test_resources_of_this_install():
    """Here (the checkout, used directly or through the editable install) the data are the top-level folders."""
    assert resources.urdf_dir() == URDF_DIR
    assert resources.cases_dir() == CASES_DIR
    assert (URDF_DIR / "arm7_variant.urdf").is_file()
    assert resources.case_names() == sorted(p.stem for p in CASES_DIR.glob("*.yaml"))
    assert "case1" in resources.case_names()
    assert "sd7_700.urdf" in resources.urdf_names()
    assert resources.case_file("case1") == resources.case_file("case1.yaml") == case_path(1)
    assert resolve_urdf("sd7_700.urdf") == resources.urdf_path("sd7_700.urdf").resolve()
    if (REPO / "drake_vsadmit").resolve() == Path(resources.__file__).resolve().parents[1]:
        assert URDF_DIR == REPO / "urdf"
        assert CASES_DIR == REPO / "cases"


def test_unknown_resources_are_refused_clearly():
    with pytest.raises(FileNotFoundError, match="shipped cases: .*case1"):
        resources.case_file("case42")
    with pytest.raises(FileNotFoundError, match="nope.urdf"):
        resources.urdf_path("nope.urdf")
    with pytest.raises(ConfigError, match="nope.urdf"):
        resolve_urdf("nope.urdf")
    with pytest.raises(ConfigError, match="case42"):
        case_path(42)


def test_install_without_a_compiler_runs_on_the_references(compiled_run, tmp_path):
    """``CC=false pip install .``: the build says the optional extension failed and goes on; the installed package
    runs a case on the numpy references, says so once, and gives the compiled install's metrics exactly."""
    wheel = _build_wheel(tmp_path / "wheel", env=os.environ | {"CC": "false"})
    names = zipfile.ZipFile(wheel).namelist()
    assert "drake_vsadmit/model/reference_kernels.py" in names
    assert not [n for n in names if n.endswith(".so")], names
    venv = _install(wheel, tmp_path / "venv")
    metrics, proc, reference = _run_case(venv, tmp_path, "reference")
    notice = [line for line in proc.stderr.splitlines() if "compiled kernels cannot be loaded" in line]
    assert len(notice) == 1 and "numpy references" in notice[0], proc.stderr
    compiled, _, compiled_out = compiled_run
    timing = ("wall_time_s", "realtime_factor")  # how long the runs took, the one thing that may differ
    assert {k: v for k, v in metrics.items() if k not in timing} == {
        k: v for k, v in compiled.items() if k not in timing
    }
    with np.load(reference / "timeseries.npz") as a, np.load(compiled_out / "timeseries.npz") as b:
        assert a.files == b.files
        for key in a.files:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
