"""The notebooks: committed clean (no outputs), and executable top to bottom.

Each notebook is executed with nbclient in a kernel that runs this interpreter (a kernelspec written into a
temporary JUPYTER_PATH, so the test does not depend on any installed kernelspec), with a short simulated
duration (VSADMIT_NOTEBOOK_DURATION) and with every Jupyter, IPython and matplotlib home-directory write
redirected into the test's temporary folder.  VSADMIT_RESULTS points to a folder that does not exist, so
notebook 03 takes its short-run path and never reads ``results/``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import ipykernel  # noqa: F401  (the kernel the notebooks run in; a [test] dependency, so no skip)
import nbclient
import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS_DIR = ROOT / "notebooks"
KERNEL_NAME = "vsadmit-test-python"

#: notebook -> (VSADMIT_NOTEBOOK_DURATION or None, minimum number of PNG figures it must display).
#: 04 runs 3.2 s so that its runs cross the contact and the force command at t = 3 s (0.2 s of it: the force
#: panels from 2.5 s show the step and the response); 02 and 03 run 0.2 s (200 samples a signal to draw).
NOTEBOOKS = {
    "01_system_diagram.ipynb": (None, 0),
    "02_case1.ipynb": ("0.2", 4),
    "03_compare_controllers.ipynb": ("0.2", 6),
    "04_what_if.ipynb": ("3.2", 8),
}


def test_notebooks_are_committed_clean():
    """The notebooks are their own source (edited in Jupyter, linted by ruff): committed valid, without outputs."""
    assert sorted(p.name for p in NOTEBOOKS_DIR.glob("*.ipynb")) == sorted(NOTEBOOKS)
    for name in NOTEBOOKS:
        path = NOTEBOOKS_DIR / name
        nb = nbformat.read(path, as_version=4)
        nbformat.validate(nb)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert cell.outputs == [] and cell.execution_count is None, f"{name}: outputs saved (clear them)"
        first_code = next(c for c in nb.cells if c.cell_type == "code").source
        if NOTEBOOKS[name][0] is not None:
            assert 'DURATION = float(os.environ.get("VSADMIT_NOTEBOOK_DURATION"' in first_code


@pytest.fixture
def jupyter_env(tmp_path, monkeypatch):
    """A kernelspec for this interpreter, and every Jupyter/IPython/matplotlib write inside tmp_path."""
    for var, sub in (
        ("IPYTHONDIR", "ipython"),
        ("JUPYTER_CONFIG_DIR", "jupyter_config"),
        ("JUPYTER_DATA_DIR", "jupyter_data"),
        ("JUPYTER_RUNTIME_DIR", "jupyter_runtime"),
        ("MPLCONFIGDIR", "matplotlib"),
    ):
        (tmp_path / sub).mkdir()
        monkeypatch.setenv(var, str(tmp_path / sub))
    kernel_dir = tmp_path / "jupyter_path" / "kernels" / KERNEL_NAME
    kernel_dir.mkdir(parents=True)
    kernelspec = {
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": f"Python ({sys.executable})",
        "language": "python",
    }
    (kernel_dir / "kernel.json").write_text(json.dumps(kernelspec))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter_path"))
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")  # no migration warning from jupyter_core
    monkeypatch.setenv("PYDEVD_DISABLE_FILE_VALIDATION", "1")  # no debugpy frozen-modules warning
    monkeypatch.setenv("VSADMIT_RESULTS", str(tmp_path / "no_results"))
    return tmp_path


def _text_of(outputs) -> str:
    parts = []
    for o in outputs:
        if o.output_type == "stream":
            parts.append(o.text)
        elif "data" in o:
            parts.append(o.data.get("text/markdown", "") + o.data.get("text/plain", ""))
    return "\n".join(parts)


@pytest.mark.parametrize("name", list(NOTEBOOKS))
def test_notebook_executes(name, jupyter_env, monkeypatch, capsys):
    duration, min_figures = NOTEBOOKS[name]
    if duration is None:
        monkeypatch.delenv("VSADMIT_NOTEBOOK_DURATION", raising=False)
    else:
        monkeypatch.setenv("VSADMIT_NOTEBOOK_DURATION", duration)
    nb = nbformat.read(NOTEBOOKS_DIR / name, as_version=4)
    client = nbclient.NotebookClient(
        nb, kernel_name=KERNEL_NAME, timeout=600, resources={"metadata": {"path": str(NOTEBOOKS_DIR)}}
    )
    start = time.perf_counter()
    client.execute()  # raises CellExecutionError, naming the cell, if any cell raises
    elapsed = time.perf_counter() - start
    with capsys.disabled():
        print(f"\n{name}: executed in {elapsed:.1f} s (VSADMIT_NOTEBOOK_DURATION={duration})")

    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    figures = sum("image/png" in o.get("data", {}) for o in outputs)
    assert figures >= min_figures, f"{name}: {figures} figures displayed, expected at least {min_figures}"
    text = _text_of(outputs)
    assert "Traceback" not in text
    if name.startswith("01"):
        for block in (
            "desired_trajectory",
            "camera_feature_sensor",
            "force_sensor",
            "vision_admittance_reference",
            "auxiliary_dynamics",
            "controller",
            "torque_saturation",
        ):
            assert f"{block}  (" in text, f"ports of {block} not printed"
        assert "digraph" in text or any("image/svg+xml" in o.get("data", {}) for o in outputs)
    if name.startswith("02"):
        assert "| `convergence_time_s` |" in text
    if name.startswith("03"):
        assert "running every controller" in text  # the short-run path: VSADMIT_RESULTS does not exist
        assert text.count("| metric |") == 3  # one comparison table per case
    if name.startswith("04"):
        assert "7 runs of 3.2 s" in text
