"""The whole configuration: the paper's defaults, and Config.validate refusing a bad field of any section with
one line naming it, with the counts (joints, features) that one section takes from another."""

import re

import pytest

from drake_vsadmit.config import N_FEATURES, Config, ConfigError, load_config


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


def test_validate_on_python_object():
    c = Config()
    c.ltasmc.mu = [200.0] * 7
    with pytest.raises(ConfigError, match=r"ltasmc\.mu"):
        c.validate()
    c = Config()
    c.auxiliary_dynamics.h2[4] = float("nan")
    with pytest.raises(ConfigError, match=r"auxiliary_dynamics\.h2\[4\]"):
        c.validate()


def test_sections_are_checked_against_the_arms_joint_count():
    # A 7-joint arm: the per-joint lists follow robot.q0_rad, not a fixed 6.
    c = Config()
    c.robot.q0_rad = [0.0] * 7
    c.robot.v0_rad_per_s = [0.0] * 7
    with pytest.raises(ConfigError, match=r"saturation\.tau_max_Nm = .*\(got 6\)"):
        c.validate()
    c.saturation.tau_max_Nm = [8.0] * 7
    c.saturation.tau_min_Nm = [-8.0] * 7
    c.faults.joint_torque_scale = [1.0] * 6
    with pytest.raises(ConfigError, match=r"faults\.joint_torque_scale = .*\(got 6\)"):
        c.validate()
    c.faults.joint_torque_scale = [1.0] * 7
    assert c.validate() is c


def test_first_of_several_bad_fields_is_reported_in_section_order():
    c = Config()
    c.camera.focal_length_px = -1.0
    c.simulation.duration_s = 0.0
    with pytest.raises(ConfigError, match=r"camera\.focal_length_px"):
        c.validate()
    c.camera.focal_length_px = 1000.0
    with pytest.raises(ConfigError, match=r"simulation\.duration_s"):
        c.validate()


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("seed", 2**32, "invalid configuration: seed = 4294967296; allowed: an integer in [0, 2**32)"),
        (
            "case",
            "../x",
            "invalid configuration: case = '../x'; allowed: a plain name of letters, digits and _ . + - "
            "(it names result folders)",
        ),
        (
            "controller",
            "pid",
            "invalid configuration: controller = 'pid'; allowed: one of ['ltasmc', 'ltasmc-noadm', 'asmc', 'pvfc']",
        ),
    ],
)
def test_top_level_fields_are_refused_in_one_line(field, value, message):
    c = Config()
    setattr(c, field, value)
    with pytest.raises(ConfigError) as info:
        c.validate()
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"camera.latency_s": 1e4}, "camera.latency_s = 10000.0; allowed: less than simulation.duration_s = 20 s"),
        ({"camera.latency_s": 20.0}, "camera.latency_s = 20.0; allowed: less than simulation.duration_s"),
        ({"camera.latency_s": 150.0, "simulation.duration_s": 200.0},
         "camera.latency_s = 150.0; allowed: at most 100,000 frames in flight"),  # 150 s at 1 kHz: 1.5e5 frames
        ({"simulation.duration_s": 1e5}, "simulation.duration_s / control.period_s = 100000000.0; allowed: at most "
         "1,000,000 logged control ticks"),
        ({"control.period_s": 1e-9}, "simulation.duration_s / control.period_s = 20000000000.0"),
        ({"camera.sample_period_s": 1e-9}, "camera.sample_period_s = 1e-09; allowed: at most 1,000,000 samples"),
        ({"force_sensor.sample_period_s": 1e-7}, "a period >= 2e-05 s"),  # 20 s / 1e6
        ({"admittance.sample_period_s": 1e-9}, "admittance.sample_period_s = 1e-09"),
        # 5e5 frames, within the sample limit, but each a 0.5 ms event nobody reads: minutes for a 0.05 s run
        ({"camera.sample_period_s": 1e-7, "simulation.duration_s": 0.05},
         "camera.sample_period_s = 1e-07; allowed: a period >= min(control.period_s, 0.001 s) / 10 = 0.0001 s"),
        ({"camera.sample_period_s": 9.9e-5}, "a period >= min(control.period_s, 0.001 s) / 10 = 0.0001 s"),
        ({"camera.sample_period_s": 5e-6, "control.period_s": 1e-4, "simulation.duration_s": 1.0}, "/ 10 = 1e-05 s"),
    ],
)
def test_sizes_that_cannot_run_are_refused_naming_the_limit(changes, message):
    from drake_vsadmit.config import replace  # noqa: PLC0415

    with pytest.raises(ConfigError) as e:
        replace(Config(), **changes)
    assert message in str(e.value)


def test_the_size_limits_leave_the_studies_and_long_runs_alone():
    from drake_vsadmit.config import replace  # noqa: PLC0415

    replace(Config(), **{"camera.latency_s": 0.066, "camera.sample_period_s": 0.0333333})  # the latency study
    replace(Config(), **{"simulation.duration_s": 1000.0})  # exactly 10**6 ticks at 1 kHz
    replace(Config(), **{"camera.sample_period_s": 1e-4})  # 10 frames per control tick
    replace(Config(), **{"control.period_s": 2e-3})  # a slower controller keeps the 1 kHz camera
    replace(Config(), **{"control.period_s": 1.0, "camera.sample_period_s": 1e-4})  # and even a 10 kHz one
    replace(Config(), **{"camera.latency_s": 100.0, "simulation.duration_s": 200.0})  # exactly 10**5 frames


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"simulation.simulator.max_step_size": 1e-12}, "max_step_size = 1e-12; allowed: at most 10,000,000 steps"),
        ({"simulation.simulator.target_realtime_rate": 1e-6},
         "rate = 1e-06; allowed: 0 (as fast as possible) or a pace >= 0.01"),
    ],
)
def test_a_simulator_that_would_run_for_days_is_refused(changes, message):
    from drake_vsadmit.config import replace  # noqa: PLC0415

    with pytest.raises(ConfigError, match=re.escape(message)):
        replace(Config(), **changes)
