"""The plant's friction is what docs/modelling.md says, and the wrist sensor reads it; the remedies in the loop."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from drake_vsadmit.analysis.metrics import compute_metrics
from drake_vsadmit.config import Config, case_path, load_config, replace
from drake_vsadmit.model.robot import add_robot_and_surface
from drake_vsadmit.running.simulate import run_simulation
from tests.systems.test_force_sensor import connect_sensor, contact_force_on_tool, make_sensor, pressed_configuration

MU = 0.3
N_W = np.array([0.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def rig():
    config = replace(Config(), **{"surface.friction": MU})
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, config)
    sensor = builder.AddSystem(make_sensor(robot))
    connect_sensor(builder, robot.plant, sensor)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = robot.plant.GetMyContextFromRoot(context)
    return config, robot, sensor, context, plant_context, sensor.GetMyContextFromRoot(context)


def slide(robot, plant_context, v_tip_W, depth=1e-3):
    """Press the tip `depth` in and give it the velocity v_tip_W (no rotation), with zero actuation."""
    plant = robot.plant
    plant.SetPositions(plant_context, pressed_configuration(robot, plant_context, depth))
    W = plant.world_frame()
    J = plant.CalcJacobianSpatialVelocity(
        plant_context, JacobianWrtVariable.kV, robot.tool_tip_frame, np.zeros(3), W, W
    )  # rows [w; v]
    v = np.linalg.solve(J, np.concatenate((np.zeros(3), v_tip_W)))
    plant.SetVelocities(plant_context, v)
    plant.get_actuation_input_port(robot.arm).FixValue(plant_context, np.zeros(6))


@pytest.mark.parametrize("v_tip", [(0.025, 0.0, 0.0), (-0.01, 0.02, 0.0), (0.0, -0.005, 0.0)])
def test_sliding_tool_feels_mu_times_normal_force_against_its_velocity(rig, v_tip):
    config, robot, sensor, _, plant_context, sensor_context = rig
    v_tip = np.array(v_tip)
    assert np.linalg.norm(v_tip) > 10 * config.surface.stiction_tolerance_m_per_s  # sliding, not sticking
    slide(robot, plant_context, v_tip)
    f, count = contact_force_on_tool(robot, plant_context)
    assert count == 1
    f_n = f @ N_W
    f_t = f - f_n * N_W
    assert f_n > 5.0
    assert np.linalg.norm(f_t) == pytest.approx(MU * f_n, rel=1e-2)
    # opposite to the sliding velocity of the contact point (the tip's, as the tool does not rotate)
    assert f_t @ v_tip / (np.linalg.norm(f_t) * np.linalg.norm(v_tip)) < -0.999
    # the wrist sensor's tangential reading is the plant's contact result (payload removed, the tool accelerating)
    np.testing.assert_allclose(sensor.tangential_force_W(sensor_context), f_t, rtol=1e-6, atol=1e-9)
    assert sensor.normal_force(sensor_context) == pytest.approx(f_n, rel=1e-6)


def test_sensor_samples_the_tangential_force_on_its_port(rig):
    _, robot, sensor, context, plant_context, sensor_context = rig
    slide(robot, plant_context, np.array([0.02, 0.01, 0.0]))
    f, _ = contact_force_on_tool(robot, plant_context)
    values = sensor.EvalUniquePeriodicDiscreteUpdate(sensor_context)
    sampled = values.get_vector(4).value()  # the discrete state behind f_t_meas_W (the sensor's fifth)
    np.testing.assert_allclose(sampled, f - (f @ N_W) * N_W, rtol=1e-6, atol=1e-9)


def test_measured_wrench_holds_the_path_where_the_paper_law_lags():
    """Case 1, LTASMC, μ = 0.3, 4.5 s: a second and a half of the circle.  The paper's law lags by about the tip
    compliance times μ F_n (85 mm per unit μ: 25 mm, docs/modelling.md); cancelling the measured tangential force
    leaves the frictionless error (0.025 mm, the one-tick lead) and the force at its command."""
    base = replace(load_config(case_path(1)), **{"surface.friction": MU})
    errors = {}
    for mode in ("none", "measured_wrench"):
        config = replace(base, **{"control.friction_compensation": mode})
        ts = run_simulation(config, duration_s=4.5).timeseries
        m = compute_metrics(ts, config, steady_window=(4.0, 4.5))
        errors[mode] = (m["rms_tangential_error_m"], m["rms_force_error_N"])
    assert errors["none"][0] > 5e-3
    assert errors["measured_wrench"][0] < 2e-4
    assert errors["measured_wrench"][1] < 0.05
