"""Image -> point features: coloured spherical markers found in an RGB(A) image (no Drake).

Pipeline (:func:`detect_markers`): a per-marker colour test (:class:`SegmentationThresholds`), 8-connected
components of each marker's mask
(``scipy.ndimage.label``), the sub-pixel centroid of the component's pixels, and the correspondence
component -> marker A_k by colour.  A marker that cannot be measured is reported, never guessed: see
:data:`STATUSES`.

Pixel convention (the project's, :mod:`drake_vsadmit.geometry.camera`): the image spans [0, W] x [0, H]
in (u, v); pixel (row i, column j) covers [j, j + 1) x [i, i + 1), so its centre is at
(u, v) = (j + 0.5, i + 0.5) and the principal point (512, 512) of a 1024² image is the image centre.
Drake's RenderEngineVtk renders with exactly this convention when CameraInfo gets (c_x, c_y) unchanged
(measured in tests/station/test_rendered_camera.py; CameraInfo's documentation says the first pixel's centre is
u = 0, which the renderer does not do).

The colour test: the renderer shades a sphere from full colour to nearly black at its rim and blends
its edge pixels with the background (FXAA).  A test on brightness or saturation cuts the dark side of the
rim closer to the centre than the bright side and biases the centroid (0.3 px measured with an HSV test);
the default test fits each pixel as background + shaded marker colour and thresholds the coverage, which
is independent of the shading.

The maths of a sphere's image (its ellipse, the bias of its centroid, the depth of its centre) is in
:mod:`drake_vsadmit.geometry.sphere_image`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import ndimage

from drake_vsadmit.geometry.camera import PinholeIntrinsics

#: Per-marker status strings; only "ok" is valid.
#:  - ok: exactly one sizeable component of the marker's colour, clear of the border and of other markers;
#:  - missing: no component of at least ``min_component_px`` pixels (out of view, occluded, too small);
#:  - split: two or more sizeable components (partly occluded by something thin, or a second object of
#:    that colour): which one is the marker is unknown;
#:  - ambiguous: the component's pixels also pass another marker's colour test, or the component touches
#:    another marker's component (two markers overlap in the image): where one ends is unknown;
#:  - truncated: the component touches the image border, so its centroid is biased;
#:  - partial: fewer pixels than ``min_area_fraction`` of the expected image area (partly occluded);
#:  - no_depth: the depth image has no finite depth at the centroid.
STATUSES = ("ok", "missing", "split", "ambiguous", "truncated", "partial", "no_depth")
#: Numeric codes of :data:`STATUSES` (their index), for vector-valued ports and logs.
STATUS_CODES = {name: float(i) for i, name in enumerate(STATUSES)}


class ImageSizeError(ValueError):
    """An image's size does not match the camera intrinsics."""


#: RenderEngineVtkParams().default_clear_color: what the rendered camera sees behind the markers.
DRAKE_VTK_CLEAR_COLOR = (204.0 / 255.0, 229.0 / 255.0, 1.0)


@dataclass(frozen=True)
class SegmentationThresholds:
    """Colour test and component rules of :func:`detect_markers`.

    Two colour tests (``method``):

    - "background" (the default): every pixel near a marker is a mix of the marker's colour, shaded, and
      the known background: p = (1 - α) p_bg + β c with coverage α and β = α σ (σ the shading).  The
      least-squares (α, β) of each pixel for each marker colour c decides: the pixel belongs to the marker
      when α >= ``min_coverage``, β >= ``min_marker_intensity`` and the fit residual is below
      ``max_residual``.  Because the test is on the coverage α, not on brightness, the dark rim of a shaded
      sphere and the renderer's anti-aliased edges (FXAA) are cut at the same coverage all round, and the
      blob is the silhouette (it equals the renderer's label image).  Needs ``background_rgb``.
    - "hsv": a hue window around the marker's hue with saturation and value floors; needs no background,
      but on a pale background the dark rim's blends fall below the saturation floor on the dark side only,
      which biases centroids by up to ~0.3 px (measured).
    """

    method: str = "background"
    #: Background colour (0..1) for "background": the renderer's clear colour by default.
    background_rgb: tuple[float, float, float] = DRAKE_VTK_CLEAR_COLOR
    #: "background": pixels within this many counts (0..255) of the background in every channel are skipped.
    background_tolerance: float = 8.0
    #: "background": minimum coverage α of a marker pixel (0.5: the silhouette edge).
    min_coverage: float = 0.5
    #: "background": minimum β = α σ (0..1): rejects grey and black things, which fit any colour with β ≈ 0.
    min_marker_intensity: float = 0.08
    #: "background": maximum RMS residual of the fit [counts]: rejects other colours (the arm's orange).
    max_residual: float = 12.0
    #: "hsv": half-width of the hue window around a marker's reference hue [deg].
    hue_tolerance_deg: float = 15.0
    #: "hsv": minimum saturation (max - min) / max, 0..1 (RenderEngineVtk's sky-blue background has 0.2).
    min_saturation: float = 0.5
    #: "hsv": minimum value max(R, G, B) / 255, low so that the shaded rim stays in.
    min_value: float = 0.06
    #: Components smaller than this [px] are ignored as noise; a marker with none larger is "missing".
    min_component_px: int = 5
    #: A component with more than this fraction of pixels that also pass another marker's test is "ambiguous".
    max_ambiguous_fraction: float = 0.1
    #: Two markers' components closer than this [px] (chessboard distance) are "ambiguous" (they overlap).
    touch_margin_px: int = 2
    #: A component of which more than this fraction is dark (unlit rim) pixels is "ambiguous": it has merged
    #: with something dark; a whole sphere's unlit rim is a few per cent.
    max_dark_fraction: float = 0.25
    #: With expected areas given, a component with fewer pixels than this fraction of it is "partial".
    min_area_fraction: float = 0.85


@dataclass(frozen=True)
class MarkerDetections:
    """What :func:`detect_markers` found, one row per marker A_1..A_N (in the order of the colours)."""

    #: (N, 2) sub-pixel centroids (u, v) [px], NaN where not valid.
    centroids_px: np.ndarray
    #: (N,) True where the status is "ok".
    valid: np.ndarray
    #: (N,) one of :data:`STATUSES` per marker.
    status: tuple[str, ...]
    #: (N,) pixels of the marker's largest component (0 when there is none).
    pixel_counts: np.ndarray
    #: (N,) number of sizeable components of the marker's colour.
    num_components: np.ndarray
    #: Per marker, (rows, cols) index arrays of its largest component's pixels, or None.
    pixels: tuple[tuple[np.ndarray, np.ndarray] | None, ...] = field(repr=False)

    @property
    def s(self) -> np.ndarray:
        """Centroids stacked as features s = [u1, v1, ..., uN, vN] (2N,), NaN where not valid."""
        return self.centroids_px.reshape(-1)

    @property
    def status_codes(self) -> np.ndarray:
        return np.array([STATUS_CODES[s] for s in self.status])

    def with_status(self, index: int, status: str) -> MarkerDetections:
        """A copy in which marker ``index`` has ``status`` (and is invalid unless it is "ok")."""
        if status not in STATUS_CODES:
            raise ValueError(f"unknown status {status!r}; known: {STATUSES}")
        st = list(self.status)
        st[index] = status
        valid = self.valid.copy()
        valid[index] = status == "ok"
        c = self.centroids_px.copy()
        if not valid[index]:
            c[index] = np.nan
        return replace(self, centroids_px=c, valid=valid, status=tuple(st))


# ----------------------------------------------------------------------------------------------------------
# Colour


def hue_deg(rgb: np.ndarray) -> np.ndarray:
    """HSV hue in [0, 360) of (..., 3) RGB values (any scale); 0 where the colour is grey."""
    rgb = np.asarray(rgb, dtype=float)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    mx = rgb.max(axis=-1)
    c = mx - rgb.min(axis=-1)
    safe = np.where(c > 0, c, 1.0)
    h = np.where(mx == r, np.mod((g - b) / safe, 6.0), np.where(mx == g, (b - r) / safe + 2.0, (r - g) / safe + 4.0))
    return np.where(c > 0, 60.0 * h, 0.0)


def _check_colors(colors_rgb: Sequence[Sequence[float]], th: SegmentationThresholds) -> np.ndarray:
    cols = np.asarray(colors_rgb, dtype=float)
    if cols.ndim != 2 or cols.shape[1] not in (3, 4) or len(cols) == 0:
        raise ValueError(f"marker colours must be N x 3 (or N x 4) RGB(A) values in 0..1, got shape {cols.shape}")
    cols = cols[:, :3]
    if th.method == "hsv":
        mx = cols.max(axis=1)
        sat = np.where(mx > 0, (mx - cols.min(axis=1)) / np.where(mx > 0, mx, 1.0), 0.0)
        for k, (c, s) in enumerate(zip(cols, sat, strict=True)):
            if not s >= th.min_saturation or not mx[k] >= th.min_value:
                raise ValueError(
                    f"marker {k + 1} colour {c.tolist()} has saturation {s:.2f} and value {mx[k]:.2f}: a hue test "
                    f"needs saturation >= {th.min_saturation} and value >= {th.min_value}"
                )
    elif th.method == "background":
        bg = np.asarray(th.background_rgb, dtype=float)
        for k, c in enumerate(cols):
            cosang = c @ bg / max(np.linalg.norm(c) * np.linalg.norm(bg), 1e-12)
            if not cosang < np.cos(np.radians(10.0)):
                raise ValueError(
                    f"marker {k + 1} colour {c.tolist()} is within 10 deg of the background colour {bg.tolist()} "
                    "(as RGB directions): coverage cannot be told from shading"
                )
    else:
        raise ValueError(f"SegmentationThresholds.method must be 'background' or 'hsv', got {th.method!r}")
    return cols


def marker_hues_deg(colors_rgb: Sequence[Sequence[float]]) -> np.ndarray:
    """Reference hue [deg] of each marker colour."""
    return hue_deg(np.asarray(colors_rgb, dtype=float)[:, :3])


def _hue_distance(h: np.ndarray, h_ref: float) -> np.ndarray:
    d = np.abs(h - h_ref) % 360.0
    return np.minimum(d, 360.0 - d)


def check_image_size(image: np.ndarray, intrinsics: PinholeIntrinsics, what: str = "image") -> None:
    """Raise :class:`ImageSizeError` unless ``image`` is intrinsics.height_px x intrinsics.width_px."""
    h, w = np.shape(image)[:2]
    if (w, h) != (intrinsics.width_px, intrinsics.height_px):
        raise ImageSizeError(
            f"the {what} is {w} x {h} px (width x height) but the camera intrinsics say "
            f"{intrinsics.width_px} x {intrinsics.height_px} px"
        )


# ----------------------------------------------------------------------------------------------------------
# Detection


def _memberships(
    img: np.ndarray, cols: np.ndarray, th: SegmentationThresholds
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat indices of candidate pixels, an (N, len) boolean (which pixel passes which marker's colour
    test) and a (len,) boolean of dark foreground pixels (unlit marker rim; "background" method only)."""
    flat = img.reshape(-1, img.shape[2])
    if th.method == "hsv":
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        mx = np.maximum(np.maximum(r, g), b)
        mn = np.minimum(np.minimum(r, g), b)
        chroma = (mx - mn).astype(np.float32)  # uint8 arithmetic is safe: mx >= mn
        idx = np.flatnonzero((chroma >= th.min_saturation * mx) & (mx >= th.min_value * 255.0) & (chroma > 0))
        hue = hue_deg(flat[idx, :3])
        member = np.stack([_hue_distance(hue, h) <= th.hue_tolerance_deg for h in marker_hues_deg(cols)])
        return idx, member, np.zeros(len(idx), dtype=bool)
    bg = 255.0 * np.asarray(th.background_rgb, dtype=float)
    if img.shape[2] == 4 and img.flags.c_contiguous:
        # A rendered background is exactly the clear colour: one 32-bit comparison per pixel finds the rest.
        bg24 = int.from_bytes(bytes(int(round(v)) for v in bg), "little")
        idx = np.flatnonzero((img.view(np.uint32).reshape(-1) & np.uint32(0x00FFFFFF)) != np.uint32(bg24))
        q = flat[idx, :3].astype(np.float32)
        idx = idx[np.any(np.abs(q - bg.astype(np.float32)) > th.background_tolerance, axis=1)]
    else:
        far = np.zeros(img.shape[:2], dtype=bool)
        for ch in range(3):
            lo, hi = bg[ch] - th.background_tolerance, bg[ch] + th.background_tolerance
            if lo > 0:
                far |= img[..., ch] < lo
            if hi < 255:
                far |= img[..., ch] > hi
        idx = np.flatnonzero(far)
    p = flat[idx, :3].astype(float)
    member = np.zeros((len(cols), len(idx)), dtype=bool)
    for k, c in enumerate(cols):
        M = np.column_stack((bg, 255.0 * c))  # p ≈ M [a, β], a = 1 - α
        coef = p @ np.linalg.pinv(M).T
        res = p - coef @ M.T
        rms = np.sqrt(np.mean(res * res, axis=1))
        alpha = 1.0 - coef[:, 0]
        member[k] = (alpha >= th.min_coverage) & (coef[:, 1] >= th.min_marker_intensity) & (rms <= th.max_residual)
    # Unlit foreground: p ≈ (1 - α) p_bg with α >= min_coverage (black, blended with the background).
    a = p @ bg / (bg @ bg)
    res = p - a[:, None] * bg
    dark = (1.0 - a >= th.min_coverage) & (np.sqrt(np.mean(res * res, axis=1)) <= th.max_residual)
    dark &= ~member.any(axis=0)
    return idx, member, dark


def detect_markers(
    image: np.ndarray,
    colors_rgb: Sequence[Sequence[float]],
    thresholds: SegmentationThresholds | None = None,
    expected_area_px: np.ndarray | None = None,
) -> MarkerDetections:
    """Find one blob per marker colour in an (H, W, 3|4) uint8 RGB(A) image (alpha is ignored).

    ``colors_rgb`` (N x 3, 0..1) are the markers' reference colours in the order A_1..A_N.  A marker's
    mask is the set of pixels that pass its colour test (:class:`SegmentationThresholds`) plus, with the
    "background" test, the dark foreground pixels next to them: the part of a sphere beyond the light's
    terminator renders black, has no colour, and would otherwise be cut from one side of the silhouette.
    The 8-connected components of the mask with at least ``min_component_px`` coloured pixels are
    "sizeable"; the centroid is the mean of the pixel centres (j + 0.5, i + 0.5) of the marker's only
    sizeable component.  With ``expected_area_px`` (N,), a component with fewer than
    ``min_area_fraction`` of those pixels is "partial", one with more than 1 / ``min_area_fraction`` of
    them is "ambiguous" (merged with something).  Statuses: :data:`STATUSES`.
    """
    th = thresholds or SegmentationThresholds()
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] not in (3, 4) or img.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) or (H, W, 4) uint8 image, got {img.dtype} {img.shape}")
    cols = _check_colors(colors_rgb, th)
    n = len(cols)
    shape = img.shape[:2]
    idx, member, dark = _memberships(img, cols, th)
    multi = member.sum(axis=0) > 1  # pixels that pass more than one marker's test
    dark_pixels = np.divmod(idx[dark], shape[1])
    centroids = np.full((n, 2), np.nan)
    counts = np.zeros(n, dtype=int)
    ncomp = np.zeros(n, dtype=int)
    status = ["missing"] * n
    pixels: list[tuple[np.ndarray, np.ndarray] | None] = [None] * n
    for k in range(n):
        sel = member[k]
        if np.count_nonzero(sel) < th.min_component_px:
            continue
        blob = _largest_blob(np.divmod(idx[sel], shape[1]), multi[sel], dark_pixels, shape, th)
        ncomp[k] = blob.num_sizeable
        if blob.num_sizeable == 0:
            continue
        pixels[k] = (blob.rows, blob.cols)
        counts[k] = len(blob.rows)
        centroids[k] = (blob.cols.mean() + 0.5, blob.rows.mean() + 0.5)
        expected = None if expected_area_px is None else float(expected_area_px[k])
        status[k] = _blob_status(blob, shape, th, expected)
    _mark_touching(pixels, status, th.touch_margin_px)
    valid = np.array([s == "ok" for s in status], dtype=bool)
    centroids[~valid] = np.nan
    return MarkerDetections(
        centroids_px=centroids,
        valid=valid,
        status=tuple(status),
        pixel_counts=counts,
        num_components=ncomp,
        pixels=tuple(pixels),
    )


@dataclass(frozen=True)
class _Blob:
    """A marker's largest sizeable component (rows, cols of its pixels, dark rim included) and what its
    status depends on."""

    rows: np.ndarray
    cols: np.ndarray
    #: Components of the marker's mask with at least min_component_px coloured pixels (0: no blob).
    num_sizeable: int
    #: Its pixels that pass the marker's colour test, and of those, the ones that pass another marker's too.
    num_colored: int = 0
    num_multi: int = 0
    #: It reaches the edge of the window it was labelled in: it goes on beyond, merged with something dark.
    touches_window_edge: bool = False


def _largest_blob(
    colored: tuple[np.ndarray, np.ndarray],
    multi: np.ndarray,
    dark: tuple[np.ndarray, np.ndarray],
    shape: tuple[int, int],
    th: SegmentationThresholds,
) -> _Blob:
    """The largest sizeable component of a marker's coloured pixels ``colored`` (rows, cols) and the dark pixels
    ``dark`` next to them; ``multi`` flags the coloured pixels that pass another marker's test too."""
    rows, cols = colored
    dark_rows, dark_cols = dark
    H, W = shape
    pad = 3 if len(dark_rows) else 0  # how far outside its coloured pixels a blob's dark rim may reach
    # Label inside this colour's bounding box (grown by pad) only: cheap when the marker is one blob.
    r0, r1 = max(rows.min() - pad, 0), min(rows.max() + pad, H - 1)
    c0, c1 = max(cols.min() - pad, 0), min(cols.max() + pad, W - 1)
    canvas = np.zeros((r1 - r0 + 1, c1 - c0 + 1), dtype=bool)
    canvas[rows - r0, cols - c0] = True
    inside = (dark_rows >= r0) & (dark_rows <= r1) & (dark_cols >= c0) & (dark_cols <= c1)
    canvas[dark_rows[inside] - r0, dark_cols[inside] - c0] = True
    labels, num = ndimage.label(canvas, structure=np.ones((3, 3), dtype=bool))
    lab = labels[rows - r0, cols - c0]
    colored_per_label = np.bincount(lab, minlength=num + 1)[1:]
    sizeable = np.flatnonzero(colored_per_label >= th.min_component_px)
    if len(sizeable) == 0:
        return _Blob(rows=rows[:0], cols=cols[:0], num_sizeable=0)
    best = int(sizeable[np.argmax(colored_per_label[sizeable])]) + 1
    br, bc = np.nonzero(labels == best)
    touches = pad > 0 and (
        (br.min() == 0 and r0 > 0)
        or (bc.min() == 0 and c0 > 0)
        or (br.max() == r1 - r0 and r1 < H - 1)
        or (bc.max() == c1 - c0 and c1 < W - 1)
    )
    return _Blob(
        rows=br + r0,
        cols=bc + c0,
        num_sizeable=len(sizeable),
        num_colored=int(colored_per_label[best - 1]),
        num_multi=int(np.count_nonzero(multi[lab == best])),
        touches_window_edge=bool(touches),
    )


def _blob_status(blob: _Blob, shape: tuple[int, int], th: SegmentationThresholds, expected: float | None) -> str:
    """The status (:data:`STATUSES`) of a marker whose largest sizeable component is ``blob``."""
    count = len(blob.rows)
    H, W = shape
    if blob.num_sizeable > 1:
        return "split"
    if (
        blob.num_multi > th.max_ambiguous_fraction * blob.num_colored
        or count - blob.num_colored > th.max_dark_fraction * count
        or blob.touches_window_edge
        or (expected is not None and count * th.min_area_fraction > expected)
    ):
        return "ambiguous"
    if blob.rows.min() == 0 or blob.cols.min() == 0 or blob.rows.max() == H - 1 or blob.cols.max() == W - 1:
        return "truncated"
    if expected is not None and count < th.min_area_fraction * expected:
        return "partial"
    return "ok"


def _mark_touching(pixels: list, status: list[str], margin: int) -> None:
    """Markers whose components come within ``margin`` px of each other overlap in the image and cannot be told
    apart: "ok" ones become "ambiguous" (in place)."""
    for a in range(len(pixels)):
        for b in range(a + 1, len(pixels)):
            if pixels[a] is None or pixels[b] is None:
                continue
            (ar, ac), (br, bc) = pixels[a], pixels[b]
            if ar.min() > br.max() + margin or br.min() > ar.max() + margin:
                continue
            if ac.min() > bc.max() + margin or bc.min() > ac.max() + margin:
                continue
            if _components_touch(pixels[a], pixels[b], margin):
                for k in (a, b):
                    if status[k] == "ok":
                        status[k] = "ambiguous"


def _components_touch(pa: tuple[np.ndarray, np.ndarray], pb: tuple[np.ndarray, np.ndarray], margin: int) -> bool:
    """Whether two pixel sets come within ``margin`` px (chessboard distance) of each other."""
    rows = np.concatenate((pa[0], pb[0]))
    cols = np.concatenate((pa[1], pb[1]))
    r0, c0 = rows.min() - margin, cols.min() - margin
    shape = (rows.max() - r0 + margin + 1, cols.max() - c0 + margin + 1)
    a = np.zeros(shape, dtype=bool)
    a[pa[0] - r0, pa[1] - c0] = True
    grown = ndimage.binary_dilation(a, structure=np.ones((3, 3), dtype=bool), iterations=max(margin, 1))
    return bool(grown[pb[0] - r0, pb[1] - c0].any())


def mark_partial(
    detections: MarkerDetections, expected_area_px: np.ndarray, thresholds: SegmentationThresholds | None = None
) -> MarkerDetections:
    """Check "ok" markers' pixel counts against expected image areas (N,): fewer than min_area_fraction of
    it -> "partial"; more than 1 / min_area_fraction of it -> "ambiguous" (merged with something)."""
    th = thresholds or SegmentationThresholds()
    out = detections
    rows = zip(detections.valid, detections.pixel_counts, expected_area_px, strict=True)
    for k, (ok, count, expected) in enumerate(rows):
        if ok and np.isfinite(expected):
            if count < th.min_area_fraction * expected:
                out = out.with_status(k, "partial")
            elif count * th.min_area_fraction > expected:
                out = out.with_status(k, "ambiguous")
    return out


# ----------------------------------------------------------------------------------------------------------
# Depth


def depth_at(
    depth: np.ndarray,
    uv: np.ndarray,
    method: str = "bilinear",
    pixels: tuple[np.ndarray, np.ndarray] | None = None,
) -> float:
    """Depth [m] of an (H, W) or (H, W, 1) float depth image at the sub-pixel point uv = (u, v).

    "bilinear" (the default) interpolates the four pixels around uv (pixel centres at index + 0.5); it is
    NaN when uv is outside the image or one of the four is not finite or not positive (Drake marks
    "too close" with 0 and "too far" with +inf).  At a sphere's image centre the depth surface is smooth
    (z(ρ) ≈ z0 + ρ²/2R, ρ the lateral offset), so this is accurate to well below a millimetre at
    the camera's distances.  "median" takes the median of the finite positive depths over ``pixels`` (a
    component's (rows, cols)): robust to stray pixels, but for a sphere it is the depth of the ring
    ρ = R/√2, biased R (1 - 1/√2) behind the front point; it is offered for flat targets.
    """
    d = np.asarray(depth)
    if d.ndim == 3:
        d = d[..., 0]
    if method == "median":
        if pixels is None:
            raise ValueError("depth_at(method='median') needs the component's pixels")
        vals = d[pixels[0], pixels[1]]
        vals = vals[np.isfinite(vals) & (vals > 0)]
        return float(np.median(vals)) if len(vals) else float("nan")
    if method != "bilinear":
        raise ValueError(f"depth_at: method must be 'bilinear' or 'median', got {method!r}")
    u, v = float(uv[0]) - 0.5, float(uv[1]) - 0.5  # into index coordinates
    if not (np.isfinite(u) and np.isfinite(v)):
        return float("nan")
    j0, i0 = int(np.floor(u)), int(np.floor(v))
    H, W = d.shape
    if j0 < 0 or i0 < 0 or j0 + 1 >= W or i0 + 1 >= H:
        return float("nan")
    q = d[i0 : i0 + 2, j0 : j0 + 2].astype(float)
    if not (np.all(np.isfinite(q)) and np.all(q > 0)):
        return float("nan")
    a, b = u - j0, v - i0
    return float((1 - b) * ((1 - a) * q[0, 0] + a * q[0, 1]) + b * ((1 - a) * q[1, 0] + a * q[1, 1]))
