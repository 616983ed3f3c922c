"""Configuration in and out of YAML: case files, loading over the defaults, unknown keys, the round trip,
dotted-path changes."""

import dataclasses

import pytest

from drake_vsadmit.config import (
    CASES_DIR,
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
    d.simulation.simulator.accuracy = 1.0  # a bound C++ struct is copied too
    assert c.simulation.simulator.accuracy == 1e-4
    for case in sorted(CASES_DIR.glob("*.yaml")):  # no change: the same configuration, field by field
        loaded = load_config(case)
        assert dump_config(replace(loaded)) == dump_config(loaded) == dump_config(load_config(case))
    with pytest.raises(ConfigError, match="admittance.rhoo"):
        replace(c, **{"admittance.rhoo": 1.0})
    with pytest.raises(ConfigError, match=r"admittance\.rho"):
        replace(c, **{"admittance.rho": -1.0})


def test_replace_unknown_section_is_a_config_error():
    with pytest.raises(ConfigError, match="admitance"):
        replace(Config(), **{"admitance.rho": 1.0})


def test_the_rendered_camera_takes_latency_and_faults_but_no_occlusion_from_t0():
    """Latency and every camera fault are valid with the rendered camera (the build and a sweep's plan agree: both
    accept them); an occlusion window from 0 s is refused, since the occluder would hide the marker from the first
    frame, which must see every marker (the analytic camera's first frame does)."""
    faults = "faults:\n  camera_drop_probability: 0.1\n  camera_outages_s: [[0.5, 0.1]]\n"
    load_config(data=f"camera:\n  mode: rendered\n  latency_s: 0.02\n{faults}  occlusions: [[2, 0.3, 0.1]]\n")
    refused = r"faults.occlusions\[0\] = \[2.0, 0.0, 0.1\]; allowed: a window starting after 0 s"
    with pytest.raises(ConfigError, match=refused):
        load_config(data="camera:\n  mode: rendered\nfaults:\n  occlusions: [[2, 0, 0.1]]\n")
    load_config(data="faults:\n  occlusions: [[2, 0, 0.1]]\n")  # the analytic camera: its first frame sees all


def test_friction_compensation_and_tare_from_yaml_and_set():
    text = "control:\n  friction_compensation: observer\nforce_sensor:\n  tare_window_s: [2.5, 0.4]\n"
    config = load_config(data=text)
    assert config.control.friction_compensation == "observer"
    assert config.force_sensor.tare_window_s == [2.5, 0.4]
    changed = replace(Config(), **{"control.friction_compensation": "measured_wrench"})
    assert changed.control.friction_compensation == "measured_wrench"


@pytest.mark.parametrize(
    "changes, overrides",
    [({}, ["admittance.rho=1", "admittance.rho=300"]), ({"admittance.rho": 1.0}, ["admittance.rho=300"]),
     ({"simulation.duration_s": 0.05}, ["simulation.duration_s=-1"])],  # fmt: skip
)
def test_a_field_set_twice_is_refused_not_the_last_taken(changes, overrides):
    from drake_vsadmit.config.loader import resolve_config  # noqa: PLC0415

    with pytest.raises(ConfigError, match=r"^invalid --set '.*': .* is already set .*; allowed: each field once$"):
        resolve_config(1, changes, overrides)
    assert resolve_config(1, {}, ["admittance.rho=300"]).admittance.rho == 300.0  # once is fine
