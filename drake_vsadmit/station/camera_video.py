"""Camera videos: record rendered frames at the camera rate and write an annotated GIF / WebP / APNG.

:class:`CameraFrameRecorder` is a LeafSystem with a periodic publish event: it keeps the colour image
(downscaled to at most ``max_width_px``) and, when connected, the detected features ``s``, their
``valid`` flags and the desired features ``s_desired`` of each sample.  Memory is bounded: with
``max_frames`` frames kept, every other frame is dropped and the recording stride doubles, so a run of
any length keeps at most ``max_frames`` frames evenly spread over it (at 256 x 256 RGB that is
192 KiB a frame: 200 frames take 38 MiB).

:func:`write_feature_video` draws on each frame the detected centroids (a ring in the marker's colour, a
grey cross where the marker was not valid) and the desired features (a white square, joined to the
detection by a line) and writes the animation with Pillow: ``.gif``, ``.webp`` (animated) or ``.png``
(APNG).  MP4 needs ffmpeg, which is not installed here (nor imageio or OpenCV), so ``.mp4`` is refused
with a message.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, EventStatus, InputPort, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from drake_vsadmit.station.rendered_camera import DEFAULT_MARKER_COLORS

FORMATS = (".gif", ".webp", ".png")


@dataclass
class RecordedFrames:
    """Frames (T, h, w, 3) uint8 and per-frame data; ``scale`` = frame width / camera image width."""

    times_s: np.ndarray
    frames: np.ndarray
    scale: float
    s: np.ndarray | None = None
    valid: np.ndarray | None = None
    s_desired: np.ndarray | None = None


class CameraFrameRecorder(LeafSystem):
    """Keeps downscaled camera frames, and the features shown in them, at the camera rate.

    .. pydrake_system::

        name: CameraFrameRecorder
        input_ports:
        - color_image
        - s
        - valid
        - s_desired

    ``color_image`` (ImageRgba8U) must be connected; ``s`` (2N, px), ``valid`` (N) and ``s_desired``
    (2N, px) are optional.  Every ``period_s`` from t = 0 a publish event stores the frame,
    box-filtered down to at most ``max_width_px`` wide, and copies of the connected vectors.  At
    ``max_frames`` frames, every other stored frame is dropped and only every 2^k-th sample is kept from
    then on (bounded memory, even coverage).  The frames live in this object, not in the context: one
    recording per recorder (:meth:`clear` starts over).
    """

    def __init__(self, *, period_s: float, num_markers: int = 4, max_frames: int = 200, max_width_px: int = 256):
        super().__init__()
        if not period_s > 0:
            raise ValueError(f"CameraFrameRecorder: period_s must be > 0, got {period_s}")
        if max_frames < 2:
            raise ValueError(f"CameraFrameRecorder: max_frames must be >= 2, got {max_frames}")
        self._period = float(period_s)
        self._max_frames = int(max_frames)
        self._max_width = int(max_width_px)
        n = int(num_markers)
        self.color_image_input: InputPort = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U())
        )
        self.s_input: InputPort = self.DeclareVectorInputPort("s", 2 * n)
        self.valid_input: InputPort = self.DeclareVectorInputPort("valid", n)
        self.s_desired_input: InputPort = self.DeclareVectorInputPort("s_desired", 2 * n)
        self.DeclarePeriodicPublishEvent(self._period, 0.0, self._record)  # the simulator fires it at t = 0 too
        self.clear()

    def clear(self) -> None:
        self._times: list[float] = []
        self._frames: list[np.ndarray] = []
        self._extra: dict[str, list[np.ndarray]] = {"s": [], "valid": [], "s_desired": []}
        self._stride = 1
        self._count = 0
        self._scale = 1.0

    @property
    def num_frames(self) -> int:
        return len(self._frames)

    @property
    def stride(self) -> int:
        """Samples per stored frame (1 until the cap was first reached)."""
        return self._stride

    def _record(self, context: Context) -> EventStatus:
        keep = self._count % self._stride == 0
        self._count += 1
        if not keep:
            return EventStatus.DidNothing()
        image = self.color_image_input.Eval(context).data[..., :3]
        h, w = image.shape[:2]
        frame = image
        if w > self._max_width:
            size = (self._max_width, max(1, round(h * self._max_width / w)))
            frame = np.asarray(Image.fromarray(np.ascontiguousarray(image)).resize(size, Image.Resampling.BOX))
        self._scale = frame.shape[1] / w
        self._frames.append(np.array(frame, dtype=np.uint8, copy=True))
        self._times.append(context.get_time())
        for name, port in (("s", self.s_input), ("valid", self.valid_input), ("s_desired", self.s_desired_input)):
            if port.HasValue(context):
                self._extra[name].append(np.array(port.Eval(context), copy=True))
        if len(self._frames) >= self._max_frames:
            self._frames = self._frames[::2]
            self._times = self._times[::2]
            self._extra = {k: v[::2] for k, v in self._extra.items()}
            self._stride *= 2
        return EventStatus.Succeeded()

    def recording(self) -> RecordedFrames:
        """What was recorded so far."""
        n = len(self._frames)

        def stack(name):
            v = self._extra[name]
            return np.array(v) if len(v) == n and n else None

        frames = np.array(self._frames) if n else np.zeros((0, 0, 0, 3), np.uint8)
        return RecordedFrames(
            times_s=np.array(self._times),
            frames=frames,
            scale=self._scale,
            s=stack("s"),
            valid=stack("valid"),
            s_desired=stack("s_desired"),
        )

    def write(self, path: str | Path, *, s_desired: np.ndarray | None = None, **kwargs) -> Path:
        """:func:`write_feature_video` of the recording; ``s_desired`` overrides the recorded one."""
        rec = self.recording()
        return write_feature_video(
            path,
            rec.frames,
            times_s=rec.times_s,
            s=rec.s,
            valid=rec.valid,
            s_desired=rec.s_desired if s_desired is None else s_desired,
            scale=rec.scale,
            **kwargs,
        )


def _per_frame(x: np.ndarray | None, n_frames: int, width: int) -> np.ndarray | None:
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = np.broadcast_to(a, (n_frames, a.shape[0]))
    if a.shape != (n_frames, width):
        raise ValueError(f"expected ({n_frames}, {width}) or ({width},) values, got {a.shape}")
    return a


def annotate_frame(
    frame: np.ndarray,
    *,
    s: np.ndarray | None = None,
    valid: np.ndarray | None = None,
    s_desired: np.ndarray | None = None,
    scale: float = 1.0,
    colors_rgb: Sequence[Sequence[float]] = DEFAULT_MARKER_COLORS,
    label: str | None = None,
) -> Image.Image:
    """One frame with detected features (rings; grey crosses where not valid) and desired ones (squares).

    Feature coordinates are camera pixels (u, v); ``scale`` maps them to the frame (frame width / image
    width).  Pixel centres sit at index + 0.5, so a feature at u is drawn at u * scale - 0.5.
    """
    img = Image.fromarray(np.ascontiguousarray(frame[..., :3])).convert("RGB")
    draw = ImageDraw.Draw(img)
    r = max(6.0, 0.03 * img.width)  # larger than a marker, so the ring surrounds it

    def xy(uv):
        return uv[0] * scale - 0.5, uv[1] * scale - 0.5

    n = len(colors_rgb)
    det = None if s is None else np.asarray(s, float).reshape(-1, 2)
    des = None if s_desired is None else np.asarray(s_desired, float).reshape(-1, 2)
    for k in range(n):
        col = tuple(int(round(255 * c)) for c in colors_rgb[k][:3])
        if des is not None and np.all(np.isfinite(des[k])):
            x, y = xy(des[k])
            draw.rectangle((x - r, y - r, x + r, y + r), outline=(255, 255, 255), width=1)
            if det is not None and np.all(np.isfinite(det[k])):
                draw.line((x, y, *xy(det[k])), fill=(255, 255, 255), width=1)
        if det is not None and np.all(np.isfinite(det[k])):
            x, y = xy(det[k])
            ok = valid is None or bool(np.asarray(valid)[k] > 0.5)
            if ok:
                draw.ellipse((x - r, y - r, x + r, y + r), outline=(0, 0, 0), width=3)
                draw.ellipse((x - r, y - r, x + r, y + r), outline=col, width=1)
            else:
                draw.line((x - r, y - r, x + r, y + r), fill=(96, 96, 96), width=2)
                draw.line((x - r, y + r, x + r, y - r), fill=(96, 96, 96), width=2)
    if label:
        draw.text((4, 3), label, fill=(0, 0, 0))
    return img


def write_feature_video(
    path: str | Path,
    frames: np.ndarray,
    *,
    times_s: np.ndarray | None = None,
    s: np.ndarray | None = None,
    valid: np.ndarray | None = None,
    s_desired: np.ndarray | None = None,
    scale: float = 1.0,
    colors_rgb: Sequence[Sequence[float]] = DEFAULT_MARKER_COLORS,
    fps: float | None = None,
) -> Path:
    """Write frames (T, h, w, 3|4) uint8 as an animation with features drawn on them; returns the path.

    ``s`` (T, 2N), ``valid`` (T, N) and ``s_desired`` (T, 2N or 2N: constant) are in camera pixels and
    are mapped with ``scale`` (frame width / camera width).  ``fps`` defaults to real time from
    ``times_s`` (else 10).  The suffix chooses the format: .gif, .webp, .png (APNG).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        hint = " (MP4 needs ffmpeg, which is not installed)" if suffix in (".mp4", ".avi", ".mkv", ".mov") else ""
        raise ValueError(f"write_feature_video: unsupported format {suffix!r}{hint}; use one of {FORMATS}")
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[0] == 0 or frames.dtype != np.uint8:
        raise ValueError(
            f"write_feature_video: frames must be a non-empty (T, h, w, 3) uint8 array, got {frames.shape}"
        )
    T = frames.shape[0]
    n = len(colors_rgb)
    s = _per_frame(s, T, 2 * n)
    valid = _per_frame(valid, T, n)
    s_desired = _per_frame(s_desired, T, 2 * n)
    times = None if times_s is None else np.asarray(times_s, dtype=float)
    if fps is None:
        fps = 10.0
        if times is not None and T > 1 and times[-1] > times[0]:
            fps = (T - 1) / (times[-1] - times[0])
    images = [
        annotate_frame(
            frames[i],
            s=None if s is None else s[i],
            valid=None if valid is None else valid[i],
            s_desired=None if s_desired is None else s_desired[i],
            scale=scale,
            colors_rgb=colors_rgb,
            label=None if times is None else f"t = {times[i]:.2f} s",
        )
        for i in range(T)
    ]
    duration_ms = max(20, round(1000.0 / fps))  # GIF players round delays below 20 ms up anyway
    path.parent.mkdir(parents=True, exist_ok=True)
    extra = {"lossless": False, "quality": 85} if suffix == ".webp" else {}
    images[0].save(path, save_all=True, append_images=images[1:], duration=duration_ms, loop=0, **extra)
    return path
