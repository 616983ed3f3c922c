"""The generated message classes are what lcm-gen makes of their .lcm files today (when lcm-gen is installed)."""

import shutil
import subprocess
from pathlib import Path

import pytest

LCMTYPES = Path(__file__).resolve().parents[2] / "drake_vsadmit" / "station" / "lcmtypes"


@pytest.mark.parametrize("source", sorted(LCMTYPES.glob("*.lcm")), ids=lambda p: p.name)
def test_generated_class_is_current(source, tmp_path):
    lcm_gen = shutil.which("lcm-gen") or shutil.which("lcm-gen", path=str(Path(__import__("sys").executable).parent))
    if lcm_gen is None:
        pytest.skip("lcm-gen not installed (pip install lcm)")
    subprocess.run([lcm_gen, "--python", "--ppath", str(tmp_path), str(source)], check=True, capture_output=True)
    generated = tmp_path / (source.stem + ".py")
    assert generated.read_text() == (LCMTYPES / generated.name).read_text(), f"regenerate {generated.name}"
