"""drake_vsadmit.reports.replay: a saved run -> a self-contained Meshcat HTML page with the recording."""

from __future__ import annotations

import base64
import re

import numpy as np
import pytest

from drake_vsadmit.config import case_path, load_config, replace
from drake_vsadmit.reports.replay import PREFIX, frame_indices, frustum_segments, recording_times, write_replay
from drake_vsadmit.running.run_folder import run_case

DURATION_S = 0.3
FPS = 30.0

# Meshcat's StaticHtml replays the scene as base64 msgpack commands in data: URLs.
_COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')


def commands(html: str) -> list[bytes]:
    return [base64.b64decode(m.group(1)) for m in _COMMAND.finditer(html)]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay_run")
    config = replace(load_config(case_path(1)), **{"simulation.duration_s": DURATION_S})
    run_case(config, out, plot=False)
    return out


@pytest.fixture(scope="module")
def html(run_dir, tmp_path_factory):
    path = write_replay(run_dir, tmp_path_factory.mktemp("replay_html") / "sub" / "replay.html", fps=FPS)
    assert path.name == "replay.html"
    assert path.is_file()
    return path.read_text(encoding="utf-8")


def test_page_is_written_and_large(html):
    assert len(html) > 100_000  # the inlined Meshcat bundle alone is ~2 MB
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:1000].lower()


def test_page_holds_scene_and_paths(html):
    blob = b"\n".join(commands(html))
    for name in (
        "features/A1",
        "features/A2",
        "features/A3",
        "features/A4",
        "desired_path",
        "tool_path",
        "frustum",
        "tool_marker",
    ):
        assert f"/{PREFIX}/{name}".encode() in blob, name
    # The arm's geometry from the MeshcatVisualizer (illustration role) and the surface patch.
    assert b"/drake/visualizer/" in blob
    assert b"surface_visual" in blob


def test_page_holds_the_recording(html):
    anims = [c for c in commands(html) if b"set_animation" in c]
    assert len(anims) == 1
    anim = anims[0]
    assert b"/drake/replay/frustum" in anim
    assert b"/drake/visualizer/" in anim  # the arm's links are animated too
    # The frame count: one keyframe per frame, times 0 .. N-1 on every track; the frustum's track starts at
    # frame 0 and ends at the last frame (msgpack positive fixint for small frame numbers).
    n_frames = int(np.floor(DURATION_S * FPS + 1e-9)) + 1
    assert n_frames < 128
    for k in range(n_frames):
        assert b"\xa4time" + bytes([k]) in anim, k
    assert b"\xa4time" + bytes([n_frames]) not in anim


def test_page_loads_nothing_from_the_network(html):
    lowered = html.lower()
    assert not re.search(r"<script[^>]*\bsrc\s*=", lowered)
    assert not re.search(r"""\bsrc\s*=\s*["'](?:https?:)?//""", lowered)
    assert "https://cdn" not in lowered
    assert not re.search(r"""fetch\(\s*["'](?:https?:)?//""", lowered)
    assert not re.search(r"""<link[^>]+href\s*=\s*["'](?:https?:)?//""", lowered)


def test_missing_files_are_reported(tmp_path):
    with pytest.raises(FileNotFoundError, match="config.yaml"):
        write_replay(tmp_path, tmp_path / "x.html")


def test_frame_indices_subsample_to_fps():
    t = np.arange(0, 2001) * 1e-3  # 2 s at 1 kHz
    idx, times = frame_indices(t, 30.0)
    assert len(idx) == len(times) == 61 or (len(idx) == 62 and times[-1] == t[-1])
    assert times[0] == 0.0 and idx[0] == 0 and idx[-1] == len(t) - 1
    assert np.all(np.abs(t[idx] - times) <= 0.5e-3 + 1e-12)
    assert np.all(np.diff(idx) > 0)


def test_frustum_corners_project_to_image_corners():
    f, c, size, d = 1000.0, [512.0, 512.0], [1024, 1024], 0.5
    start, end = frustum_segments(f, c, size, d)
    assert start.shape == end.shape == (3, 8)
    assert np.allclose(start[:, :4], 0.0)
    corners = end[:, :4]
    assert np.allclose(corners[2], d)
    uv = f * corners[:2] / corners[2] + np.array(c)[:, None]
    assert np.allclose(uv.T, [[0, 0], [1024, 0], [1024, 1024], [0, 1024]])


def test_recording_times_land_in_their_own_frames():
    from pydrake.geometry import MeshcatAnimation

    for fps in (30.0, 24.0, 64.0):
        animation = MeshcatAnimation(fps)
        times = recording_times(3000, fps)
        assert [animation.frame(t) for t in times] == list(range(3000))


def test_given_meshcat_is_drawn_into(run_dir, tmp_path):
    from pydrake.geometry import Meshcat, MeshcatParams

    meshcat = Meshcat(MeshcatParams(host="localhost"))
    path = write_replay(run_dir, tmp_path / "given.html", fps=10.0, meshcat=meshcat)
    assert path.stat().st_size > 100_000
    assert meshcat.HasPath(f"/drake/{PREFIX}/frustum")
    assert meshcat.HasPath(f"/drake/{PREFIX}/features/A4")


def test_cli_replay_writes_the_page_and_refuses_a_non_run_folder(run_dir, tmp_path, capsys):
    from drake_vsadmit import cli  # noqa: PLC0415

    out = tmp_path / "page.html"
    assert cli.main(["replay", str(run_dir), "--html", str(out), "--fps", "10"]) == 0
    assert out.stat().st_size > 100_000
    assert cli.main(["replay", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert "not a run folder" in err and "Traceback" not in err
