"""The fault functions: windows, occlusions, force offset, and seeded frame drops at the configured rate."""

import numpy as np
import pytest

from drake_vsadmit.model.faults import FrameDrops, force_offset_N, in_any_window, occluded_features


def test_windows_include_their_start_and_exclude_their_end():
    windows = [[1.0, 0.5], [3.0, 0.25]]
    assert [in_any_window(t, windows) for t in (0.99, 1.0, 1.49, 1.5, 3.1, 3.25)] == [
        False, True, True, False, True, False,
    ]  # fmt: skip
    assert not in_any_window(2.0, [])


def test_occlusions_hide_the_numbered_feature():
    occ = [[2, 1.0, 1.0], [4, 1.5, 0.1]]
    np.testing.assert_array_equal(occluded_features(0.5, occ, 4), [False] * 4)
    np.testing.assert_array_equal(occluded_features(1.55, occ, 4), [False, True, False, True])
    np.testing.assert_array_equal(occluded_features(1.7, occ, 4), [False, True, False, False])


def test_force_offset_is_bias_plus_drift():
    assert force_offset_N(0.0, 0.5, 0.1) == 0.5
    assert force_offset_N(10.0, 0.5, 0.1) == pytest.approx(1.5)


@pytest.mark.parametrize("p", [0.05, 0.3, 0.7])
def test_frame_drops_happen_at_the_configured_rate_and_repeat_per_seed(p):
    n = 20000
    drops = FrameDrops(p, seed=3)
    sample = np.array([drops.dropped(k) for k in range(n)])
    # Binomial: the rate within 4 standard deviations.
    assert abs(sample.mean() - p) < 4 * np.sqrt(p * (1 - p) / n)
    again = FrameDrops(p, seed=3)
    assert all(again.dropped(k) == sample[k] for k in range(0, n, 97))
    other = np.array([FrameDrops(p, seed=4).dropped(k) for k in range(2000)])
    assert np.any(other != sample[:2000])


def test_no_drops_at_probability_zero_and_bad_probability_refused():
    assert not any(FrameDrops(0.0, seed=1).dropped(k) for k in range(100))
    with pytest.raises(ValueError):
        FrameDrops(1.0, seed=1)
