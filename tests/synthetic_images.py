"""Synthetic marker images drawn analytically: anti-aliased discs with known sub-pixel centres.

Pixel (row i, column j) covers [j, j + 1) x [i, i + 1) in (u, v) (the convention of
drake_vsadmit.geometry.markers).  A disc's coverage of each edge pixel is integrated on a 16 x 16 grid
of sub-samples, so the drawn image is what an ideal anti-aliasing renderer would give.
"""

from __future__ import annotations

import numpy as np

#: RenderEngineVtk's default clear colour, as uint8.
BACKGROUND = (204, 229, 255)


def blank(width: int, height: int, rgb=BACKGROUND, alpha: bool = True) -> np.ndarray:
    """A uniform (H, W, 4) (or (H, W, 3)) uint8 image."""
    img = np.empty((height, width, 4 if alpha else 3), dtype=np.uint8)
    img[..., :3] = rgb
    if alpha:
        img[..., 3] = 255
    return img


def disc_coverage(shape: tuple[int, int], center_uv, radius_px: float, sub: int = 16) -> np.ndarray:
    """(H, W) fraction of each pixel inside the disc |(u, v) - center| < radius."""
    H, W = shape
    u0, v0 = center_uv
    jj, ii = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    d = np.hypot(jj - u0, ii - v0)
    cov = (d < radius_px).astype(float)
    edge = np.abs(d - radius_px) < 1.0
    offs = (np.arange(sub) + 0.5) / sub - 0.5
    du, dv = np.meshgrid(offs, offs)
    ei, ej = np.nonzero(edge)
    uu = jj[ei, ej][:, None] + du.ravel()[None, :]
    vv = ii[ei, ej][:, None] + dv.ravel()[None, :]
    cov[ei, ej] = np.mean(np.hypot(uu - u0, vv - v0) < radius_px, axis=1)
    return cov


def draw_disc(
    img: np.ndarray, center_uv, radius_px: float, rgb, shading=None, coverage: np.ndarray | None = None
) -> np.ndarray:
    """Blend a disc of colour rgb (0..1) into img (in place, returned): p = (1 - α) p + α σ c.

    ``shading`` (optional) maps the pixel-centre grids (u, v) to σ in [0, 1].
    """
    H, W = img.shape[:2]
    a = disc_coverage((H, W), center_uv, radius_px) if coverage is None else coverage
    sigma = 1.0
    if shading is not None:
        jj, ii = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
        sigma = np.clip(shading(jj, ii), 0.0, 1.0)
    col = 255.0 * np.asarray(rgb, dtype=float)[:3]
    out = (1.0 - a)[..., None] * img[..., :3] + (a * sigma)[..., None] * col
    img[..., :3] = np.clip(np.round(out), 0, 255).astype(np.uint8)
    return img
