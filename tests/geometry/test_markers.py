"""Marker detection on synthetic anti-aliased discs with known sub-pixel centres; depth look-ups."""

import numpy as np
import pytest

from drake_vsadmit.geometry.camera import PinholeIntrinsics
from drake_vsadmit.geometry.markers import (
    STATUS_CODES,
    STATUSES,
    ImageSizeError,
    SegmentationThresholds,
    check_image_size,
    depth_at,
    detect_markers,
    hue_deg,
    mark_partial,
)
from tests.synthetic_images import BACKGROUND, blank, disc_coverage, draw_disc

COLORS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 1.0))
HSV = SegmentationThresholds(method="hsv")
INTR = PinholeIntrinsics(focal_length_px=1000.0, cx_px=512.0, cy_px=512.0, width_px=1024, height_px=1024)


def four_discs(centers, radius=10.0, size=(200, 160), alpha=True, shading=None):
    img = blank(*size, alpha=alpha)
    for c, rgb in zip(centers, COLORS, strict=False):
        draw_disc(img, c, radius, rgb, shading=shading)
    return img


CENTERS = np.array([[40.3, 40.7], [150.55, 41.2], [149.9, 120.35], [41.05, 119.6]])


def test_hue_of_primaries_and_grey():
    np.testing.assert_allclose(hue_deg(np.array(COLORS)), [0.0, 120.0, 240.0, 300.0])
    assert hue_deg(np.array([0.5, 0.5, 0.5])) == 0.0


@pytest.mark.parametrize("alpha", [True, False])
@pytest.mark.parametrize("thresholds", [None, HSV], ids=["background", "hsv"])
def test_four_discs_found_at_subpixel_centres_in_order(alpha, thresholds):
    det = detect_markers(four_discs(CENTERS, alpha=alpha), COLORS, thresholds)
    assert det.status == ("ok",) * 4
    assert det.valid.all()
    # hsv: the green disc's edge blends drift in hue towards the sky-blue background (measured 0.11 px).
    np.testing.assert_allclose(det.centroids_px, CENTERS, atol=0.1 if thresholds is None else 0.15)
    np.testing.assert_array_equal(det.s, det.centroids_px.ravel())
    np.testing.assert_array_equal(det.num_components, 1)
    area = np.pi * 10.0**2
    assert np.all(np.abs(det.pixel_counts - area) < 0.06 * area)
    assert det.status_codes.tolist() == [0.0] * 4


@pytest.mark.parametrize("radius", [5.0, 10.0, 17.0])
def test_centroid_error_statistics_of_antialiased_discs(radius):
    """Random sub-pixel centres: a thresholded disc's centroid is off by its digitisation only."""
    rng = np.random.default_rng(int(radius))
    err = []
    for _ in range(30):
        c = rng.uniform(45.0, 55.0, 2)
        img = draw_disc(blank(100, 100), c, radius, COLORS[2])
        err.append(detect_markers(img, [COLORS[2]]).centroids_px[0] - c)
    err = np.array(err)
    # Measured: RMS 0.04-0.075 px, max 0.22 px (radius 5) for radii 5-17 px: digitisation noise.
    assert np.sqrt(np.mean(err**2)) < 0.08
    assert np.abs(err).max() < 0.25
    assert np.all(np.abs(err.mean(axis=0)) < 0.03)


def test_dark_rim_is_kept_by_the_background_test_but_biases_hsv():
    """A sphere lit from one side renders black on the other; only the coverage test keeps that rim."""
    c = np.array([50.37, 49.81])
    r = 12.0

    def shading(u, v):
        return (u - (c[0] - r)) / (1.3 * r)  # black at the left edge, full colour at the right

    img = draw_disc(blank(100, 100), c, r, COLORS[2], shading=shading)
    good = detect_markers(img, [COLORS[2]])
    assert good.status == ("ok",)
    np.testing.assert_allclose(good.centroids_px[0], c, atol=0.1)
    biased = detect_markers(img, [COLORS[2]], HSV)
    assert biased.centroids_px[0, 0] - c[0] > 0.15  # measured 0.2-0.35 px towards the lit side


def test_missing_and_too_small_markers_are_reported():
    img = four_discs(CENTERS[:2])  # no blue, no magenta disc
    draw_disc(img, (100.0, 80.0), 1.0, COLORS[3])  # a magenta speck of ~3 px
    det = detect_markers(img, COLORS)
    assert det.status == ("ok", "ok", "missing", "missing")
    assert det.valid.tolist() == [True, True, False, False]
    assert np.all(np.isnan(det.centroids_px[2:]))
    assert det.pixel_counts[2] == 0
    assert det.pixels[2] is None


def test_split_marker_is_reported_not_guessed():
    img = four_discs(CENTERS)
    img[30:52, 39:43, :3] = BACKGROUND  # a thin bar of background across the red disc: two halves
    det = detect_markers(img, COLORS)
    assert det.status[0] == "split"
    assert det.num_components[0] == 2
    assert not det.valid[0] and np.all(np.isnan(det.centroids_px[0]))
    assert det.status[1:] == ("ok",) * 3


def test_a_second_object_of_a_marker_colour_splits_it():
    img = four_discs(CENTERS)
    draw_disc(img, (100.0, 80.0), 6.0, COLORS[1])  # another green blob
    assert detect_markers(img, COLORS).status == ("ok", "split", "ok", "ok")


def test_overlapping_markers_are_ambiguous():
    img = four_discs([(60.0, 60.0), (75.0, 62.0), CENTERS[2], CENTERS[3]])  # red and green overlap
    det = detect_markers(img, COLORS)
    assert det.status == ("ambiguous", "ambiguous", "ok", "ok")
    assert det.valid.tolist() == [False, False, True, True]


def test_colour_passing_two_markers_tests_is_ambiguous():
    img = four_discs(CENTERS)
    draw_disc(img, CENTERS[0], 10.0, (1.0, 0.0, 0.5), coverage=disc_coverage(img.shape[:2], CENTERS[0], 10.0))
    # Hue 330 deg: with 40 deg windows it passes both the red (0) and the magenta (300) test.
    wide = SegmentationThresholds(method="hsv", hue_tolerance_deg=40.0)
    det = detect_markers(img, COLORS, wide)
    assert det.status[0] == "ambiguous" and det.status[3] == "split"


def test_marker_touching_the_border_is_truncated():
    img = four_discs([(6.0, 50.0), *CENTERS[1:]])
    assert detect_markers(img, COLORS).status == ("truncated", "ok", "ok", "ok")


def test_partial_marker_against_expected_area():
    img = four_discs(CENTERS)
    img[25:60, 25:41, :3] = (128, 128, 128)  # a grey occluder over the left half of the red disc
    expected = np.full(4, np.pi * 100.0)
    det = detect_markers(img, COLORS, expected_area_px=expected)
    assert det.status == ("partial", "ok", "ok", "ok")
    det2 = mark_partial(detect_markers(img, COLORS), expected)
    assert det2.status == det.status
    too_big = mark_partial(detect_markers(four_discs(CENTERS), COLORS), expected / 2)
    assert too_big.status == ("ambiguous",) * 4


def test_dark_object_merged_with_a_marker_is_ambiguous():
    img = four_discs(CENTERS)
    img[30:52, 44:70, :3] = (20, 20, 22)  # black thing overlapping the red disc's right side
    assert detect_markers(img, COLORS).status[0] == "ambiguous"


def test_with_status_and_status_codes():
    det = detect_markers(four_discs(CENTERS), COLORS)
    d2 = det.with_status(1, "no_depth")
    assert d2.status[1] == "no_depth" and not d2.valid[1] and np.all(np.isnan(d2.centroids_px[1]))
    assert det.valid[1]  # the original is unchanged
    assert d2.status_codes[1] == STATUS_CODES["no_depth"] == STATUSES.index("no_depth")
    with pytest.raises(ValueError, match="unknown status"):
        det.with_status(0, "lost")


def test_bad_inputs_raise():
    img = four_discs(CENTERS)
    with pytest.raises(ValueError, match="uint8"):
        detect_markers(img.astype(float), COLORS)
    with pytest.raises(ValueError, match="saturation"):
        detect_markers(img, [(0.5, 0.5, 0.5)], HSV)
    with pytest.raises(ValueError, match="background colour"):
        detect_markers(img, [(0.4, 0.45, 0.5)])
    with pytest.raises(ValueError, match="method"):
        detect_markers(img, COLORS, SegmentationThresholds(method="magic"))


def test_wrong_image_size_raises():
    check_image_size(np.zeros((1024, 1024, 4), np.uint8), INTR)
    with pytest.raises(ImageSizeError, match=r"640 x 480 px .* 1024 x 1024"):
        check_image_size(np.zeros((480, 640, 4), np.uint8), INTR)


# ----------------------------------------------------------------------------------------------------------
# Depth


def plane_depth(shape, a=0.6, b=1e-4, c=-2e-4):
    """z(u, v) = a + b u + c v sampled at pixel centres."""
    H, W = shape
    jj, ii = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    return (a + b * jj + c * ii).astype(np.float32)[..., None]


def test_bilinear_depth_is_exact_on_a_plane():
    d = plane_depth((40, 50))
    for uv in [(10.3, 20.8), (25.0, 25.0), (1.0, 1.0), (48.9, 38.7)]:
        assert depth_at(d, uv) == pytest.approx(0.6 + 1e-4 * uv[0] - 2e-4 * uv[1], abs=1e-6)


def test_depth_is_nan_outside_or_without_a_valid_neighbour():
    d = plane_depth((40, 50))
    assert np.isnan(depth_at(d, (0.2, 10.0)))  # less than half a pixel from the edge
    assert np.isnan(depth_at(d, (np.nan, 10.0)))
    d[10, 10] = np.inf  # Drake's "too far"
    assert np.isnan(depth_at(d, (10.9, 10.9)))
    d[10, 10] = 0.0  # Drake's "too close"
    assert np.isnan(depth_at(d, (10.1, 10.1)))
    assert np.isfinite(depth_at(d, (12.5, 12.5)))


def test_median_depth_over_component_pixels():
    d = plane_depth((40, 50), b=0.0, c=0.0)
    d[5, 5] = np.inf
    pix = (np.array([5, 5, 6, 7]), np.array([5, 6, 6, 7]))
    assert depth_at(d, (0, 0), method="median", pixels=pix) == pytest.approx(0.6)
    with pytest.raises(ValueError, match="pixels"):
        depth_at(d, (1, 1), method="median")
    with pytest.raises(ValueError, match="method"):
        depth_at(d, (1, 1), method="mean")
