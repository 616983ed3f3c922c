"""The desired path and the vision-admittance reference validate their own fields."""

import math

import pytest

from drake_vsadmit.config import FEATURE_MAPPINGS, AdmittanceConfig, ConfigError, TrajectoryConfig
from drake_vsadmit.config.reference import (
    FLOAT_EPS,
    admittance_stiffness_range,
    admittance_transition_resolution,
)


def test_defaults_validate():
    TrajectoryConfig().validate()
    AdmittanceConfig().validate()


def test_hold_cannot_end_before_the_approach():
    TrajectoryConfig(approach_end_s=2.0, hold_end_s=2.0).validate()
    with pytest.raises(ConfigError) as info:
        TrajectoryConfig(approach_end_s=2.0, hold_end_s=1.5).validate()
    assert str(info.value) == (
        "invalid configuration: trajectory.hold_end_s = 1.5; allowed: a number >= trajectory.approach_end_s"
    )


def test_feature_mapping_names_the_allowed_mappings():
    for mapping in FEATURE_MAPPINGS:
        AdmittanceConfig(feature_mapping=mapping).validate()
    with pytest.raises(ConfigError) as info:
        AdmittanceConfig(feature_mapping="cubic").validate()
    assert str(info.value) == (
        "invalid configuration: admittance.feature_mapping = 'cubic'; allowed: 'exact' or 'first_order'"
    )


# -- the admittance's ZOH transition: where float64 stops resolving it -------------------------------------

#: The default (calibrated) admittance gains and the paper's fully literal ones (D_e, B_e), at 1 kHz.
GAINS = [(0.1, 10.0, 1e-3), (0.001, 0.57, 1e-3)]


@pytest.mark.parametrize("B, D, T", GAINS)
def test_stiffness_range_is_where_decay_meets_rounding(B, D, T):
    K_min, K_max = admittance_stiffness_range(B, D, T)
    for K, inside in ((K_min * (1 + 1e-6), True), (K_min * (1 - 1e-6), False),
                      (K_max * (1 - 1e-6), True), (K_max * (1 + 1e-6), False)):  # fmt: skip
        decay, rounding = admittance_transition_resolution(B, D, K, T)
        assert (decay > rounding) is inside, (K, decay, rounding)
    # Closed forms at the ends: K_min ≈ D ε / T (slow mode K T / D = ε), K_max = B (1 - e^{-DT/2B})² / (ε T)².
    assert K_min == pytest.approx(D * FLOAT_EPS / T, rel=1e-6)
    assert K_max == pytest.approx(B * (-math.expm1(-D * T / (2 * B)) / (FLOAT_EPS * T)) ** 2, rel=1e-12)


def test_tiny_and_huge_rho_are_refused_naming_the_range():
    K_e = AdmittanceConfig().model_stiffness_N_per_m
    K_min, K_max = admittance_stiffness_range(0.1, 10.0, 1e-3)
    rho_min, rho_max = K_e / K_max, K_e / K_min
    assert 2.0e-30 < rho_min < 2.1e-30 and 4.4e15 < rho_max < 4.6e15  # ε² K_e T² / (B d²), K_e T / (D ε)
    for rho in (rho_min * (1 + 1e-6), 1.0, 200.0, rho_max * (1 - 1e-6)):
        AdmittanceConfig(rho=rho).validate()
    for rho in (1e-300, rho_min * (1 - 1e-6), rho_max * (1 + 1e-6), 1e300):
        with pytest.raises(ConfigError) as info:
            AdmittanceConfig(rho=rho).validate()
        expected = f"invalid configuration: admittance.rho = {rho!r}; allowed: between 2.073e-30 and 4.504e+15"
        assert str(info.value).startswith(expected)


@pytest.mark.parametrize(
    "changes, field",
    [({"damping_N_s_per_m": 1e-300}, "damping_N_s_per_m"), ({"damping_N_s_per_m": 1e30}, "damping_N_s_per_m"),
     ({"inertia_kg": 1e-30}, "damping_N_s_per_m"), ({"inertia_kg": 1e30}, "damping_N_s_per_m"),
     ({"model_stiffness_N_per_m": 1e308, "rho": 1e-10}, "rho")],  # fmt: skip
)
def test_other_gains_of_the_transition_are_bounded_too(changes, field):
    with pytest.raises(ConfigError, match=f"admittance.{field} = .*; allowed: between .* float64 rounding"):
        AdmittanceConfig(**changes).validate()
