"""build_diagram: the blocks of Fig. 2 are present, every input is wired as designed, no algebraic loop."""

import numpy as np
import pytest

from drake_vsadmit.config import CONTROLLERS, Config
from drake_vsadmit.running.simulate import make_simulator
from drake_vsadmit.station.diagram import build_diagram

EXPECTED = (
    "desired_trajectory",
    "camera_feature_sensor",
    "force_sensor",
    "vision_admittance_reference",
    "auxiliary_dynamics",
    "controller",
    "torque_saturation",
    "plant",
)


@pytest.fixture(scope="module")
def built():
    return build_diagram(Config())


def _config(controller):
    config = Config()
    config.controller = controller
    return config.validate()


def test_contains_the_named_systems(built):
    names = [s.get_name() for s in built.diagram.GetSystems()]
    for name in EXPECTED:
        assert names.count(name) == 1, name
        assert built.diagram.HasSubsystemNamed(name)
    for name in EXPECTED[:-1]:
        assert built.systems[name] is built.diagram.GetSubsystemByName(name)
    assert built.diagram.GetSubsystemByName("plant") is built.robot.plant


def test_nothing_exported(built):
    assert built.diagram.num_input_ports() == 0


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_every_input_of_every_project_block_is_connected(controller):
    """All inputs of the project's blocks, the plant's actuation and geometry inputs, have a source; every
    one of them evaluates, and to finite values once the simulator is initialized."""
    b = build_diagram(_config(controller))
    simulator = make_simulator(b, _config(controller))
    root = simulator.get_context()
    for name, system in b.systems.items():
        context = system.GetMyContextFromRoot(root)
        for i in range(system.num_input_ports()):
            port = system.get_input_port(i)
            assert port.HasValue(context), f"{name}.{port.get_name()} is not connected"
            value = port.Eval(context)
            if isinstance(value, np.ndarray):
                assert np.all(np.isfinite(value)), f"{name}.{port.get_name()} = {value}"
    plant = b.robot.plant
    pc = plant.GetMyContextFromRoot(root)
    assert plant.get_actuation_input_port(b.robot.arm).HasValue(pc)
    assert plant.get_geometry_query_input_port().HasValue(pc)
    # Nothing else drives the arm: the optional force inputs stay empty.
    assert not plant.get_applied_generalized_force_input_port().HasValue(pc)
    assert not plant.get_applied_spatial_force_input_port().HasValue(pc)
    assert not plant.get_actuation_input_port().HasValue(pc)


def test_wiring_follows_figure_2(built):
    d = built.diagram
    plant = built.robot.plant
    cm = d.connection_map()
    sources = {
        (sys.get_name(), sys.get_input_port(int(i)).get_name()): (
            src.get_name(),
            src.get_output_port(int(o)).get_name(),
        )
        for (sys, i), (src, o) in cm.items()
    }
    expected = {
        ("controller", "state"): ("plant", plant.get_state_output_port(built.robot.arm).get_name()),
        ("controller", "s"): ("camera_feature_sensor", "s"),
        ("controller", "Z"): ("camera_feature_sensor", "Z"),
        ("controller", "s_r"): ("vision_admittance_reference", "s_r"),
        ("controller", "s_r_dot"): ("vision_admittance_reference", "s_r_dot"),
        ("controller", "s_r_ddot"): ("vision_admittance_reference", "s_r_ddot"),
        ("controller", "xi1"): ("auxiliary_dynamics", "xi1"),
        ("controller", "xi2"): ("auxiliary_dynamics", "xi2"),
        ("controller", "xi1_dot"): ("auxiliary_dynamics", "xi1_dot"),
        ("controller", "F_meas"): ("force_sensor", "F_meas"),
        ("vision_admittance_reference", "p_d"): ("desired_trajectory", "p_d"),
        ("vision_admittance_reference", "p_d_dot"): ("desired_trajectory", "p_d_dot"),
        ("vision_admittance_reference", "p_d_ddot"): ("desired_trajectory", "p_d_ddot"),
        ("vision_admittance_reference", "F_d"): ("desired_trajectory", "F_d"),
        ("vision_admittance_reference", "F_meas"): ("force_sensor", "F_meas"),
        ("torque_saturation", "tau"): ("controller", "tau"),
        ("auxiliary_dynamics", "delta_tau"): ("torque_saturation", "delta_tau"),
        ("auxiliary_dynamics", "feature_accel_map"): ("controller", "feature_accel_map"),
        ("plant", plant.get_actuation_input_port(built.robot.arm).get_name()): ("torque_saturation", "tau_applied"),
        ("camera_feature_sensor", "body_poses"): ("plant", plant.get_body_poses_output_port().get_name()),
        ("force_sensor", "reaction_forces"): ("plant", plant.get_reaction_forces_output_port().get_name()),
    }
    for dst, src in expected.items():
        assert sources.get(dst) == src, f"{dst}: {sources.get(dst)} != {src}"


def test_no_algebraic_loop(built):
    """The controller's torque is its state: no direct feedthrough closes the saturation/ADM loop."""
    controller = built.systems["controller"]
    tau = controller.GetOutputPort("tau").get_index()
    fmap = controller.GetOutputPort("feature_accel_map").get_index()
    for i in range(controller.num_input_ports()):
        assert not controller.HasDirectFeedthrough(i, tau)
        assert not controller.HasDirectFeedthrough(i, fmap)
    # The ADM and the saturation do feed through (documented), which is why the controller must not.
    adm, sat = built.systems["auxiliary_dynamics"], built.systems["torque_saturation"]
    assert adm.HasDirectFeedthrough(adm.GetInputPort("delta_tau").get_index(), adm.GetOutputPort("xi1").get_index())
    assert sat.HasDirectFeedthrough(0, sat.GetOutputPort("delta_tau").get_index())


def test_simulator_initializes_and_steps(built):
    config = Config()
    simulator = make_simulator(built, config)
    simulator.AdvanceTo(5 * config.control.period_s)
    plant = built.robot.plant
    x = plant.get_state_output_port(built.robot.arm).Eval(plant.GetMyContextFromRoot(simulator.get_context()))
    assert np.all(np.isfinite(x))
    assert simulator.get_context().get_time() == pytest.approx(5 * config.control.period_s)
