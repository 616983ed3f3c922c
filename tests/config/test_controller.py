"""The controllers' sections validate their own fields; counts they depend on are passed in."""

import pytest

from drake_vsadmit.config import (
    ASMC_LAWS,
    ASMCConfig,
    AuxiliaryDynamicsConfig,
    ConfigError,
    ControlConfig,
    LTASMCConfig,
    PVFCConfig,
    SaturationConfig,
)


def test_defaults_validate():
    AuxiliaryDynamicsConfig().validate()
    LTASMCConfig().validate()
    ASMCConfig().validate()
    PVFCConfig().validate()
    ControlConfig().validate(n_points=4)
    SaturationConfig().validate(n_joints=6)


def test_asmc_law_names_the_allowed_laws():
    for law in ASMC_LAWS:
        ASMCConfig(law=law).validate()
    with pytest.raises(ConfigError) as info:
        ASMCConfig(law="leakage").validate()
    assert str(info.value) == "invalid configuration: asmc.law = 'leakage'; allowed: 'integral' or 'static'"


def test_min_features_is_bounded_by_the_cameras_points():
    ControlConfig(min_features=4).validate(n_points=4)
    with pytest.raises(ConfigError, match=r"control\.min_features = 4; allowed: an integer in \[1, 3\]"):
        ControlConfig(min_features=4).validate(n_points=3)
    with pytest.raises(ConfigError, match=r"control\.min_features = 2\.0"):
        ControlConfig(min_features=2.0).validate(n_points=4)


def test_saturation_bounds_per_joint():
    with pytest.raises(ConfigError, match=r"saturation\.tau_max_Nm = .*\(got 6\)"):
        SaturationConfig().validate(n_joints=7)
    with pytest.raises(ConfigError) as info:
        SaturationConfig(tau_min_Nm=[-8.0, 8.0, -8.0, -8.0, -8.0, -8.0]).validate(n_joints=6)
    assert str(info.value) == (
        "invalid configuration: saturation.tau_min_Nm[1] = 8.0; allowed: a number < saturation.tau_max_Nm[1] = 8.0"
    )


def test_pvfc_gains_are_nonnegative():
    PVFCConfig(K_pf=0.0).validate()
    with pytest.raises(ConfigError, match=r"pvfc\.K_if = -0\.03"):
        PVFCConfig(K_if=-0.03).validate()


def test_inertia_uncertainty_keeps_the_model_positive():
    ControlConfig(inertia_uncertainty=-0.999).validate(n_points=4)
    with pytest.raises(ConfigError, match=r"control\.inertia_uncertainty = -1\.0; allowed: a finite number > -1"):
        ControlConfig(inertia_uncertainty=-1.0).validate(n_points=4)


def test_friction_compensation_names_the_allowed_remedies():
    from drake_vsadmit.config import ControlConfig  # noqa: PLC0415

    assert ControlConfig().friction_compensation == "none"  # the paper's law by default
    with pytest.raises(ConfigError, match=r"control\.friction_compensation = 'magic'; allowed: one of \['none', "):
        ControlConfig(friction_compensation="magic").validate(n_points=4)
    with pytest.raises(ConfigError, match=r"control\.friction_observer_bandwidth_rad_per_s = 0"):
        ControlConfig(friction_observer_bandwidth_rad_per_s=0).validate(n_points=4)


def test_an_observer_bandwidth_below_float64_resolution_is_refused():
    """At ω T < ε the low-pass's step is lost in its state: the observer would silently never move."""
    import sys  # noqa: PLC0415

    import numpy as np  # noqa: PLC0415

    from drake_vsadmit.systems.friction_compensation import low_pass_step  # noqa: PLC0415

    T, eps = 1e-3, sys.float_info.epsilon
    x, y = np.array([1.0]), np.array([2.0])
    assert low_pass_step(x, y, 0.5 * eps / T, T)[0] == 1.0  # the state does not move: the reading is lost
    assert low_pass_step(x, y, 2.0 * eps / T, T)[0] > 1.0
    ControlConfig(friction_observer_bandwidth_rad_per_s=2.0 * eps / T).validate(n_points=4)
    for bandwidth in (0.5 * eps / T, 1e-300):
        with pytest.raises(ConfigError, match=r"friction_observer_bandwidth_rad_per_s = .*; allowed: a bandwidth > 2"):
            ControlConfig(friction_observer_bandwidth_rad_per_s=bandwidth).validate(n_points=4)
