"""Is Drake's RenderEngineVtk usable on this machine?  Asked before a rendered camera is built.

Before anything is added, this module's :func:`check_renderer` makes sure the renderer works on this machine: a render
engine that cannot load its system libraries either raises or, worse, segfaults the process, so a tiny
render runs in a subprocess first (once per process and backend), and a failure becomes one clear line
naming the missing library and its Debian package (:class:`RendererUnavailableError`).

System libraries (Debian 12 / Ubuntu; the drake wheel bundles none of them): headless EGL rendering needs
``libegl1`` (glvnd's libEGL.so.1; it pulls in ``libegl-mesa0``, Mesa's EGL vendor, and libgbm1,
libglapi-mesa, the xcb libraries) and ``libgl1-mesa-dri`` (the swrast/llvmpipe driver swrast_dri.so and
libLLVM): ``apt-get install libegl1 libgl1-mesa-dri``, besides what ``import pydrake`` itself needs
(``libglib2.0-0``).  Neither libGL.so.1 (GLX) nor libX11 is needed for EGL.
"""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys


class RendererUnavailableError(RuntimeError):
    """The render engine cannot render on this machine (a system library is missing, or it crashed)."""


#: Shared-library names (as dlopen reports them) -> Debian 12 package.
DEBIAN_PACKAGES = {
    "libEGL.so.1": "libegl1",
    "libGLdispatch.so.0": "libglvnd0",
    "libEGL_mesa.so.0": "libegl-mesa0",
    "50_mesa.json": "libegl-mesa0",
    "libgbm.so.1": "libgbm1",
    "libglapi.so.0": "libglapi-mesa",
    "swrast_dri.so": "libgl1-mesa-dri",
    "libLLVM-15.so.1": "libllvm15",
    "libdrm.so.2": "libdrm2",
    "libexpat.so.1": "libexpat1",
    "libwayland-server.so.0": "libwayland-server0",
    "libwayland-client.so.0": "libwayland-client0",
    "libxcb.so.1": "libxcb1",
    "libX11-xcb.so.1": "libx11-xcb1",
    "libxcb-randr.so.0": "libxcb-randr0",
    "libxcb-dri2.so.0": "libxcb-dri2-0",
    "libxcb-dri3.so.0": "libxcb-dri3-0",
    "libxcb-present.so.0": "libxcb-present0",
    "libxcb-sync.so.1": "libxcb-sync1",
    "libxcb-xfixes.so.0": "libxcb-xfixes0",
    "libxshmfence.so.1": "libxshmfence1",
    "libelf.so.1": "libelf1",
    "libsensors.so.5": "libsensors5",
    "libzstd.so.1": "libzstd1",
    "libz.so.1": "zlib1g",
    "libglib-2.0.so.0": "libglib2.0-0",
    "libGL.so.1": "libgl1",
    "libX11.so.6": "libx11-6",
}

# A 16 x 16 colour and depth render of one sphere, exactly the code path AddRenderedFeatureCamera uses.
_PROBE = r"""
import sys
from pydrake.geometry import (ClippingRange, ColorRenderCamera, DepthRange, DepthRenderCamera, GeometryInstance,
    MakeRenderEngineVtk, PerceptionProperties, RenderCameraCore, RenderEngineVtkParams, Rgba, SceneGraph, Sphere)
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor
builder = DiagramBuilder()
sg = builder.AddSystem(SceneGraph())
sg.AddRenderer("probe", MakeRenderEngineVtk(RenderEngineVtkParams(backend=sys.argv[1])))
src = sg.RegisterSource("probe")
gid = sg.RegisterAnchoredGeometry(src, GeometryInstance(RigidTransform([0.0, 0.0, 1.0]), Sphere(0.2), "ball"))
props = PerceptionProperties()
props.AddProperty("phong", "diffuse", Rgba(1.0, 0.0, 0.0, 1.0))
sg.AssignRole(src, gid, props)
core = RenderCameraCore("probe", CameraInfo(16, 16, 16.0, 16.0, 8.0, 8.0), ClippingRange(0.1, 10.0), RigidTransform())
cam = builder.AddSystem(RgbdSensor(SceneGraph.world_frame_id(), RigidTransform(), ColorRenderCamera(core, False),
    DepthRenderCamera(core, DepthRange(0.2, 5.0))))
builder.Connect(sg.get_query_output_port(), cam.query_object_input_port())
diagram = builder.Build()
ctx = cam.GetMyContextFromRoot(diagram.CreateDefaultContext())
rgb = cam.color_image_output_port().Eval(ctx).data
depth = cam.depth_image_32F_output_port().Eval(ctx).data
assert rgb[8, 8, 0] > 100 and rgb[8, 8, 1] < 50, rgb[8, 8]
assert 0.7 < depth[8, 8, 0] < 0.9, depth[8, 8]
print("RENDER_OK")
"""

# Which of EGL's libraries fail to load (dlopen names the missing dependency), without initialising EGL.
_DIAGNOSE = r"""
import ctypes, glob, json, os, sys
problems = []
def load(name):
    try:
        ctypes.CDLL(name)
        return True
    except OSError as e:
        problems.append(str(e))
        return False
if load("libEGL.so.1"):
    files = [f for f in os.environ.get("__EGL_VENDOR_LIBRARY_FILENAMES", "").split(":") if f]
    if not files:
        dirs = [d for d in os.environ.get("__EGL_VENDOR_LIBRARY_DIRS", "").split(":") if d] or [
            "/etc/glvnd/egl_vendor.d", "/usr/share/glvnd/egl_vendor.d", "/usr/local/share/glvnd/egl_vendor.d"]
        files = sorted(f for d in dirs for f in glob.glob(os.path.join(d, "*.json")))
    if not files:
        problems.append("50_mesa.json: no EGL vendor file (glvnd egl_vendor.d/*.json) found")
    mesa = False
    for f in files:
        try:
            lib = json.load(open(f))["ICD"]["library_path"]
        except Exception as e:
            problems.append(f"{os.path.basename(f)}: unreadable EGL vendor file ({type(e).__name__})")
            continue
        mesa = mesa or "mesa" in lib.lower()
        load(lib)
    if mesa:
        dirs = [d for d in os.environ.get("LIBGL_DRIVERS_PATH", "").split(":") if d] or sorted(
            set(glob.glob("/usr/lib/*/dri") + ["/usr/lib64/dri", "/usr/lib/dri"]))
        found = [os.path.join(d, "swrast_dri.so") for d in dirs if os.path.exists(os.path.join(d, "swrast_dri.so"))]
        if found:
            load(found[0])
        else:
            problems.append("swrast_dri.so: Mesa's software rasteriser (the driver when there is no GPU) not found")
print(json.dumps(problems))
"""


def _missing_library(problem: str) -> str:
    """The library a dlopen error is about: "libgbm.so.1: cannot open ..." -> "libgbm.so.1"."""
    return os.path.basename(problem.split(":", 1)[0].strip())


def _describe_failure(backend: str, how: str, stderr: str) -> str:
    try:
        out = subprocess.run(
            [sys.executable, "-c", _DIAGNOSE],
            check=False,
            capture_output=True,
            text=True,
            timeout=60,
            env=os.environ.copy(),
        )
        problems = json.loads(out.stdout.strip().splitlines()[-1]) if out.stdout.strip() else []
    except (subprocess.TimeoutExpired, json.JSONDecodeError, IndexError):
        problems = []
    head = f"RenderEngineVtk ({backend}) cannot render on this machine"
    if problems:
        libs = list(dict.fromkeys(_missing_library(p) for p in problems))
        pkgs = list(dict.fromkeys(DEBIAN_PACKAGES.get(lib, f"the package holding {lib}") for lib in libs))
        return (
            f"{head}: {', '.join(libs)} missing or unloadable (Debian package {', '.join(pkgs)}; headless rendering "
            f"needs `apt-get install libegl1 libgl1-mesa-dri`); the probe {how}"
        )
    lines = [ln for ln in stderr.strip().splitlines() if ln.strip()]
    last = lines[-1].strip() if lines else "no output"
    return f"{head}: the probe {how}: {last}"


@functools.cache
def renderer_status(backend: str = "EGL") -> tuple[bool, str]:
    """(usable, message) for RenderEngineVtk with ``backend``, from a tiny render in a subprocess.

    The subprocess protects this process: a renderer missing a system library can segfault.  The result is
    cached for the life of the process (about 1-2 s for the first call).
    """
    cmd = [sys.executable, "-c", _PROBE, backend]
    try:
        out = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=180, env=os.environ.copy())
    except subprocess.TimeoutExpired:
        return False, _describe_failure(backend, "timed out after 180 s", "")
    if out.returncode == 0 and "RENDER_OK" in out.stdout:
        return True, f"RenderEngineVtk ({backend}) renders"
    if out.returncode < 0:
        try:
            how = f"died with {signal.Signals(-out.returncode).name}"
        except ValueError:
            how = f"died with signal {-out.returncode}"
    else:
        how = f"failed (exit code {out.returncode})"
    return False, _describe_failure(backend, how, out.stderr)


def check_renderer(backend: str = "EGL") -> None:
    """Raise :class:`RendererUnavailableError` (one line, naming what is missing) unless RenderEngineVtk works."""
    ok, message = renderer_status(backend)
    if not ok:
        raise RendererUnavailableError(message)
