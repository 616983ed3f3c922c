"""The renderer probe: RenderEngineVtk renders here, and a missing system library gives one line, not a segfault."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from drake_vsadmit.station.renderer_probe import RendererUnavailableError, check_renderer, renderer_status


def test_renderer_is_usable_here():
    ok, message = renderer_status("EGL")
    assert ok, message
    check_renderer("EGL")


def _can_hide_libraries() -> bool:
    if os.name != "posix" or os.geteuid() != 0 or shutil.which("unshare") is None:
        return False
    return subprocess.run(["unshare", "-m", "true"], check=False, capture_output=True).returncode == 0


LIBGBM = Path("/usr/lib/x86_64-linux-gnu/libgbm.so.1")


@pytest.mark.skipif(not (_can_hide_libraries() and LIBGBM.exists()), reason="needs root, unshare and Debian's libgbm1")
def test_missing_system_library_gives_one_clear_line_not_a_segfault():
    """In a private mount namespace libgbm.so.1 (Mesa's EGL needs it) is replaced by an empty file:
    RenderEngineVtk would segfault; the probe turns that into an error naming the Debian package."""
    code = (
        "from drake_vsadmit.station.renderer_probe import check_renderer\n"
        "try:\n    check_renderer('EGL')\nexcept Exception as e:\n"
        "    print(type(e).__name__ + ': ' + str(e)); raise SystemExit(3)\n"
    )
    script = f'mount --bind /dev/null {LIBGBM} && exec {sys.executable} -c "$0"'
    out = subprocess.run(
        ["unshare", "-m", "sh", "-c", script, code], check=False, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 3, out.stdout + out.stderr
    line = out.stdout.strip()
    assert "\n" not in line
    assert line.startswith(RendererUnavailableError.__name__ + ": RenderEngineVtk (EGL) cannot render")
    assert "libgbm.so.1" in line and "libgbm1" in line and "SIGSEGV" in line
