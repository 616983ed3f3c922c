"""Configuration: the paper's defaults, case files, validation errors naming the field, YAML round trip."""

import dataclasses

import pytest

from drake_vsadmit.config import (
    N_FEATURES,
    Config,
    ConfigError,
    case_path,
    dump_config,
    load_config,
    replace,
)


def as_plain(obj):
    """Dataclasses (and Drake's SimulatorConfig, which has no __eq__) as nested dicts for comparison."""
    if dataclasses.is_dataclass(obj):
        return {f.name: as_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if hasattr(obj, "__fields__"):
        return {f.name: as_plain(getattr(obj, f.name)) for f in obj.__fields__}
    if isinstance(obj, list):
        return [as_plain(x) for x in obj]
    return obj


def test_defaults_are_the_papers_values():
    c = Config()
    assert c.validate() is c
    assert c.ltasmc.lambda_ == [5.0] * N_FEATURES
    assert c.ltasmc.phi == [10.0] * N_FEATURES
    assert c.ltasmc.mu == [200.0] * N_FEATURES
    assert c.auxiliary_dynamics.h1 == [13.0] * N_FEATURES
    assert c.auxiliary_dynamics.h2 == [50.0] * N_FEATURES
    assert c.admittance.k_p == 0.02
    assert c.admittance.k_j == 0.08
    assert c.camera.focal_length_px == 1000.0
    assert c.camera.image_size_px == [1024, 1024]
    assert c.robot.q0_rad == [0.0, 0.0, 0.0, 0.0, -1.4708, 0.5236]
    assert c.surface.stiffness_N_per_m == 1.0e4
    assert c.surface.damping_N_s_per_m == 0.57
    assert c.trajectory.force_N == 10.0
    assert c.saturation.tau_max_Nm == [8.0] * 6
    assert c.saturation.tau_min_Nm == [-8.0] * 6
    assert len(c.camera.features_W_m) == 4
    assert c.controller == "ltasmc"
    assert c.admittance_stiffness_N_per_m() == pytest.approx(c.admittance.model_stiffness_N_per_m / c.admittance.rho)
    assert c.admittance.model_stiffness_N_per_m == c.surface.stiffness_N_per_m  # matched by default


def test_default_lists_are_not_shared_between_instances():
    a, b = Config(), Config()
    a.ltasmc.phi[0] = 99.0
    assert b.ltasmc.phi[0] == 10.0


def test_load_case1():
    path = case_path(1)
    assert path == case_path("case1")
    assert path.name == "case1.yaml"
    c = load_config(path)
    assert isinstance(c, Config)
    assert c.case == "case1"
    assert c.controller == "ltasmc"
    assert c.saturation.enabled is False
    assert c.camera.pixel_noise_std_px == 0.0
    assert c.force_sensor.noise_std_N == 0.0


def test_unknown_case_is_refused():
    with pytest.raises(ConfigError, match="case42"):
        case_path(42)


def test_load_from_string_overrides_only_given_fields():
    c = load_config(data="ltasmc:\n  mu: [1, 2, 3, 4, 5, 6, 7, 8]\nseed: 12\n")
    assert c.ltasmc.mu == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    assert c.seed == 12
    assert c.ltasmc.phi == [10.0] * N_FEATURES


def test_no_source_gives_defaults():
    assert as_plain(load_config()) == as_plain(Config())


@pytest.mark.parametrize(
    ("yaml", "field"),
    [
        ("admittance:\n  k_p: -0.1\n", "admittance.k_p"),
        ("admittance:\n  k_j: -1\n", "admittance.k_j"),
        ("admittance:\n  rho: 0\n", "admittance.rho"),
        ("ltasmc:\n  lambda_: [5, 5, 5, -5, 5, 5, 5, 5]\n", "ltasmc.lambda_[3]"),
        ("ltasmc:\n  phi: [10, 10, 10, 10, 10, 10, 10, 0]\n", "ltasmc.phi[7]"),
        ("ltasmc:\n  k0: [0, 0, -1, 0, 0, 0, 0, 0]\n", "ltasmc.k0[2]"),
        ("auxiliary_dynamics:\n  h1: [13, 0, 13, 13, 13, 13, 13, 13]\n", "auxiliary_dynamics.h1[1]"),
        ("auxiliary_dynamics:\n  h2: [50, 50, 50, 50, 50, -50, 50, 50]\n", "auxiliary_dynamics.h2[5]"),
        ("controller: pid\n", "controller"),
        ("ltasmc:\n  mu: [200, 200, 200]\n", "ltasmc.mu"),
        ("auxiliary_dynamics:\n  h1: [13, 13, 13, 13, 13, 13]\n", "auxiliary_dynamics.h1"),
        ("saturation:\n  tau_max_Nm: [8, 8, 8]\n", "saturation.tau_max_Nm"),
        ("camera:\n  principal_point_px: [512]\n", "camera.principal_point_px"),
        ("camera:\n  focal_length_px: -1000\n", "camera.focal_length_px"),
        ("surface:\n  stiffness_N_per_m: 0\n", "surface.stiffness_N_per_m"),
        ("force_sensor:\n  noise_std_N: -0.1\n", "force_sensor.noise_std_N"),
        ("seed: -3\n", "seed"),
        ("admittance:\n  feature_mapping: cubic\n", "admittance.feature_mapping"),
        ("saturation:\n  tau_min_Nm: [9, -8, -8, -8, -8, -8]\n", "saturation.tau_min_Nm[0]"),
    ],
)
def test_invalid_values_are_refused_naming_the_field(yaml, field):
    with pytest.raises(ConfigError) as info:
        load_config(data=yaml)
    message = str(info.value)
    assert f"{field} =" in message, message


@pytest.mark.parametrize(
    ("yaml", "key"),
    [
        ("ltasmc:\n  lamda: [5, 5, 5, 5, 5, 5, 5, 5]\n", "lamda"),
        ("controler: ltasmc\n", "controler"),
        ("camera:\n  focal_length: 1000\n", "focal_length"),
    ],
)
def test_unknown_yaml_key_is_refused(yaml, key):
    with pytest.raises(ConfigError, match=key):
        load_config(data=yaml)


def test_unknown_key_in_file_names_the_file(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("admittance:\n  rhoo: 3\n")
    with pytest.raises(ConfigError) as info:
        load_config(f)
    assert "rhoo" in str(info.value) and "bad.yaml" in str(info.value)


def test_validate_on_python_object():
    c = Config()
    c.ltasmc.mu = [200.0] * 7
    with pytest.raises(ConfigError, match=r"ltasmc\.mu"):
        c.validate()
    c = Config()
    c.auxiliary_dynamics.h2[4] = float("nan")
    with pytest.raises(ConfigError, match=r"auxiliary_dynamics\.h2\[4\]"):
        c.validate()


def test_dump_load_round_trip():
    c = Config()
    c.seed = 17
    c.case = "round_trip"
    c.ltasmc.mu = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.5]
    c.admittance.rho = 3.25
    c.camera.features_W_m[2] = [0.44, -0.06, 0.31]
    c.saturation.enabled = True
    c.simulation.simulator.accuracy = 1e-6
    c.simulation.simulator.integration_scheme = "runge_kutta2"
    c.simulation.simulator.use_error_control = False  # runge_kutta2 has no error estimate: fixed-step
    text = dump_config(c)
    back = load_config(data=text)
    assert as_plain(back) == as_plain(c)
    assert dump_config(back) == text
    # the default configuration round-trips as well
    assert as_plain(load_config(data=dump_config(Config()))) == as_plain(Config())


def test_replace_is_a_validated_deep_copy():
    c = Config()
    d = replace(c, **{"admittance.rho": 1.0, "control.period_s": 2e-3})
    assert d.admittance.rho == 1.0 and d.control.period_s == 2e-3
    assert c.admittance.rho == 200.0
    d.ltasmc.phi[0] = 1.0
    assert c.ltasmc.phi[0] == 10.0
    with pytest.raises(ConfigError, match="admittance.rhoo"):
        replace(c, **{"admittance.rhoo": 1.0})
    with pytest.raises(ConfigError, match=r"admittance\.rho"):
        replace(c, **{"admittance.rho": -1.0})


def test_replace_unknown_section_is_a_config_error():
    with pytest.raises(ConfigError, match="admitance"):
        replace(Config(), **{"admitance.rho": 1.0})
