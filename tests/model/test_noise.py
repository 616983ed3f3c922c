"""Seeded, counter-based Gaussian noise: determinism, independence of streams and seeds, statistics."""

import numpy as np
import pytest

from drake_vsadmit.model.noise import CAMERA_STREAM, FORCE_STREAM, TORQUE_STREAM, SeededNoise, tick_index


def test_sample_depends_only_on_seed_stream_tick_not_query_order():
    ticks = [0, 1, 5, 4095, 4096, 4097, 10_000, 123_456, 3]
    a = SeededNoise(7, CAMERA_STREAM, 8)
    forward = {k: a.sample(k).copy() for k in ticks}
    b = SeededNoise(7, CAMERA_STREAM, 8)
    backward = {k: b.sample(k).copy() for k in reversed(ticks)}
    for k in ticks:
        np.testing.assert_array_equal(forward[k], backward[k])
        # a repeated query on the same object returns the same values
        np.testing.assert_array_equal(a.sample(k), forward[k])


def test_chunk_size_does_not_leak_into_values_across_cache_clears():
    # many chunks force the bounded cache to be cleared; earlier samples must come back identical
    n = SeededNoise(3, FORCE_STREAM, 2, chunk=16)
    first = n.sample(0).copy()
    for k in range(0, 16 * 80, 16):
        n.sample(k)
    np.testing.assert_array_equal(n.sample(0), first)


def test_different_streams_and_seeds_differ():
    base = np.array([SeededNoise(0, CAMERA_STREAM, 4).sample(k) for k in range(50)])
    other_stream = np.array([SeededNoise(0, FORCE_STREAM, 4).sample(k) for k in range(50)])
    other_seed = np.array([SeededNoise(1, CAMERA_STREAM, 4).sample(k) for k in range(50)])
    assert not np.allclose(base, other_stream)
    assert not np.allclose(base, other_seed)
    # and not merely shifted copies of each other: correlation near 0 (|r| < 5/sqrt(N))
    for other in (other_stream, other_seed):
        r = np.corrcoef(base.ravel(), other.ravel())[0, 1]
        assert abs(r) < 5.0 / np.sqrt(base.size)
    assert len({CAMERA_STREAM, FORCE_STREAM, TORQUE_STREAM}) == 3


def test_consecutive_ticks_differ():
    n = SeededNoise(0, TORQUE_STREAM, 6)
    assert not np.array_equal(n.sample(10), n.sample(11))


def test_samples_are_read_only():
    s = SeededNoise(0, CAMERA_STREAM, 3).sample(2)
    with pytest.raises(ValueError):
        s[0] = 1.0


def test_standard_normal_statistics():
    N, dim = 20_000, 3
    n = SeededNoise(11, CAMERA_STREAM, dim)
    x = np.array([n.sample(k) for k in range(N)])
    assert x.shape == (N, dim)
    # standard errors: mean sigma/sqrt(N), std ~ sigma/sqrt(2N); 5 SE bounds
    np.testing.assert_array_less(np.abs(x.mean(axis=0)), 5.0 / np.sqrt(N))
    np.testing.assert_array_less(np.abs(x.std(axis=0, ddof=1) - 1.0), 5.0 / np.sqrt(2 * N))
    # components uncorrelated, consecutive ticks uncorrelated
    C = np.corrcoef(x.T)
    assert np.abs(C - np.eye(dim)).max() < 5.0 / np.sqrt(N)
    r_lag = np.corrcoef(x[:-1, 0], x[1:, 0])[0, 1]
    assert abs(r_lag) < 5.0 / np.sqrt(N)
    # Gaussian tails: fraction beyond 2 sigma is 4.55 %, SE sqrt(p(1-p)/N)
    p = 0.0455
    frac = np.mean(np.abs(x) > 2.0)
    assert abs(frac - p) < 5.0 * np.sqrt(p * (1 - p) / x.size)


def test_invalid_arguments():
    with pytest.raises(ValueError):
        SeededNoise(-1, 0, 1)
    with pytest.raises(ValueError):
        SeededNoise(0, 0, 0)
    with pytest.raises(ValueError):
        SeededNoise(0, 0, 1).sample(-1)


@pytest.mark.parametrize("period", [1e-3, 2e-3, 1.0 / 30.0])
def test_tick_index(period):
    for k in (0, 1, 2, 999, 1000, 1001, 20_000):
        t = k * period
        assert tick_index(t, period) == k
        # robust to float error either side
        assert tick_index(t * (1 + 1e-12), period) == k
        assert tick_index(t * (1 - 1e-12), period) == k
    # accumulated float sums, as a simulator produces them
    t = 0.0
    for _ in range(1000):
        t += period
    assert tick_index(t, period) == 1000
