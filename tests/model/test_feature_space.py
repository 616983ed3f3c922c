"""The feature-space helpers the controllers share."""

import numpy as np
import pytest

from drake_vsadmit.model.feature_space import sliding_hold_gains


@pytest.mark.parametrize(("lam", "phi"), [(5.0, 10.0), (2.0, 2.0), (0.5, 30.0)])
def test_hold_gains_put_the_hold_poles_at_the_feature_loop_poles(lam, phi):
    """q̈ = kp (q_hold - q) - kd q̇ has the characteristic polynomial s² + kd s + kp: its roots are -λ and -φ."""
    kp, kd = sliding_hold_gains(np.full(8, lam), np.full(8, phi))
    np.testing.assert_allclose(np.sort(np.roots([1.0, kd, kp]).real), np.sort([-lam, -phi]), rtol=1e-9)


def test_hold_gains_take_the_slowest_feature_gains():
    kp, kd = sliding_hold_gains([5.0, 3.0, 7.0], [10.0, 12.0, 9.0])
    assert (kp, kd) == (3.0 * 9.0, 3.0 + 9.0)
