"""The desired path and the vision-admittance reference validate their own fields."""

import pytest

from drake_vsadmit.config import FEATURE_MAPPINGS, AdmittanceConfig, ConfigError, TrajectoryConfig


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
