"""ForceSensor: payload-compensated wrist reaction equals the plant's contact force; seeded noise."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.math import SpatialAcceleration, SpatialForce, SpatialVelocity
from pydrake.multibody.tree import BodyIndex
from pydrake.solvers import Solve
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import add_robot_and_surface, nominal_task_geometry
from drake_vsadmit.station.diagram import build_diagram
from drake_vsadmit.systems import ForceSensor

CONFIG = Config()
Q0 = np.array(CONFIG.robot.q0_rad)


def make_sensor(robot, **kwargs):
    return ForceSensor(
        joint_index=robot.force_sensor_joint_index,
        tool_body_index=robot.tool_body_index,
        tool_mass_kg=robot.tool_mass_kg,
        p_TTcm_T=robot.p_BoBcm_B,
        n_W=robot.n_W,
        **kwargs,
    )


def connect_sensor(builder, plant, sensor):
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(), sensor.GetInputPort("body_spatial_velocities"))
    builder.Connect(
        plant.get_body_spatial_accelerations_output_port(), sensor.GetInputPort("body_spatial_accelerations")
    )


@pytest.fixture(scope="module")
def rig():
    """Plant + surface + ForceSensor; the plant's actuation input is left free to be fixed by each test."""
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, CONFIG)
    sensor = builder.AddSystem(make_sensor(robot))
    connect_sensor(builder, robot.plant, sensor)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = robot.plant.GetMyContextFromRoot(context)
    sensor_context = sensor.GetMyContextFromRoot(context)
    return robot, sensor, diagram, context, plant_context, sensor_context


def pressed_configuration(robot, plant_context, depth, x=0.32, y=0.02):
    """q with the tool tip `depth` below the plane, tool orientation of q(0)."""
    plant = robot.plant
    R_WT, _ = nominal_task_geometry(CONFIG)
    p = np.array([x, y, robot.plane_height_m - depth])
    W = plant.world_frame()
    ik = InverseKinematics(plant, plant_context)
    ik.AddPositionConstraint(robot.tool_tip_frame, np.zeros(3), W, p, p)
    ik.AddOrientationConstraint(W, RotationMatrix(R_WT), robot.tool_tip_frame, RotationMatrix(), 1e-6)
    ik.prog().SetInitialGuess(ik.q(), Q0)
    result = Solve(ik.prog())
    assert result.is_success()
    return result.GetSolution(ik.q())


def contact_force_on_tool(robot, plant_context):
    results = robot.plant.get_contact_results_output_port().Eval(plant_context)
    total = np.zeros(3)
    tool = BodyIndex(robot.tool_body_index)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        if info.bodyB_index() == tool:  # contact_force() acts on body B
            total += info.contact_force()
        elif info.bodyA_index() == tool:
            total -= info.contact_force()
    return total, results.num_point_pair_contacts()


def tool_acceleration(robot, plant_context):
    A = robot.plant.get_body_spatial_accelerations_output_port().Eval(plant_context)[robot.tool_body_index]
    return A.translational()


@pytest.mark.parametrize(
    ("depth", "seed"),
    [(1e-3, 0), (0.6e-3, 1), (2e-3, 2)],
)
def test_normal_force_equals_contact_force_with_motion_and_actuation(rig, depth, seed):
    robot, sensor, _, _, plant_context, sensor_context = rig
    plant = robot.plant
    rng = np.random.default_rng(seed)
    plant.SetPositions(plant_context, pressed_configuration(robot, plant_context, depth))
    plant.SetVelocities(plant_context, rng.uniform(-0.4, 0.4, 6))
    plant.get_actuation_input_port(robot.arm).FixValue(plant_context, rng.uniform(-5.0, 5.0, 6))
    f, n = contact_force_on_tool(robot, plant_context)
    assert n == 1
    assert f[2] > 1.0  # pushed up by the surface
    # the case is not trivial: the tool accelerates, and the raw wrist reaction differs from the contact force
    # by far more than the tolerance below (gravity and inertia of the tool)
    assert np.linalg.norm(tool_acceleration(robot, plant_context)) > 0.5
    F_TJc = plant.get_reaction_forces_output_port().Eval(plant_context)[robot.force_sensor_joint_index]
    X_WT = plant.get_body_poses_output_port().Eval(plant_context)[robot.tool_body_index]
    raw = -(X_WT.rotation().matrix() @ F_TJc.translational())[2]
    assert abs(raw - f[2]) > 1e-2 * f[2]
    F_n = sensor.normal_force(sensor_context)
    assert F_n == pytest.approx(f[2], rel=1e-6)


def test_static_press_reads_K_e_times_penetration(rig):
    robot, sensor, _, _, plant_context, sensor_context = rig
    plant = robot.plant
    plant.SetPositions(plant_context, pressed_configuration(robot, plant_context, 1e-3))
    plant.SetVelocities(plant_context, np.zeros(6))
    plant.get_actuation_input_port(robot.arm).FixValue(plant_context, np.zeros(6))
    # about 10 N: the tip is 1 mm in (to the IK's accuracy), K_e = 1e4
    assert sensor.normal_force(sensor_context) == pytest.approx(10.0, rel=1e-2)


@pytest.mark.parametrize("seed", [3, 4])
def test_no_contact_reads_zero_under_acceleration(rig, seed):
    robot, sensor, _, _, plant_context, sensor_context = rig
    plant = robot.plant
    rng = np.random.default_rng(seed)
    plant.SetPositions(plant_context, Q0 + rng.uniform(-0.1, 0.1, 6))
    plant.SetVelocities(plant_context, rng.uniform(-1.0, 1.0, 6))
    plant.get_actuation_input_port(robot.arm).FixValue(plant_context, rng.uniform(-8.0, 8.0, 6))
    f, n = contact_force_on_tool(robot, plant_context)
    assert n == 0
    a = tool_acceleration(robot, plant_context)
    weight_and_inertia = robot.tool_mass_kg * (np.linalg.norm(a) + 9.81)
    assert np.linalg.norm(a) > 1.0
    # the raw reaction is far from zero; the compensated reading is zero to rounding
    F_TJc = plant.get_reaction_forces_output_port().Eval(plant_context)[robot.force_sensor_joint_index]
    assert np.linalg.norm(F_TJc.translational()) > 0.1 * weight_and_inertia
    assert abs(sensor.normal_force(sensor_context)) < 1e-9 * weight_and_inertia


def test_sensor_in_built_diagram_reads_plant_contact_force():
    built = build_diagram(Config(), log=False)
    robot = built.robot
    sensor = built.systems["force_sensor"]
    context = built.diagram.CreateDefaultContext()
    plant_context = robot.plant.GetMyContextFromRoot(context)
    q = pressed_configuration(robot, plant_context, 1.5e-3)
    robot.plant.SetPositions(plant_context, q)
    robot.plant.SetVelocities(plant_context, np.linspace(-0.2, 0.2, 6))
    f, n = contact_force_on_tool(robot, plant_context)
    assert n == 1
    assert sensor.normal_force(sensor.GetMyContextFromRoot(context)) == pytest.approx(f[2], rel=1e-6)


# ----------------------------------------------------------------------------------------------------------
# Noise, through the periodic discrete update of a sensor with fixed inputs


def fixed_input_sensor(F_true, sigma, seed, period=1e-3):
    """A sensor on body/joint 0 with zero mass: it reads minus the reaction along +z."""
    sensor = ForceSensor(
        joint_index=0,
        tool_body_index=0,
        tool_mass_kg=0.0,
        p_TTcm_T=np.zeros(3),
        n_W=np.array([0.0, 0.0, 1.0]),
        period_s=period,
        noise_std_N=sigma,
        seed=seed,
    )
    context = sensor.CreateDefaultContext()
    sensor.get_input_port(0).FixValue(context, AbstractValue.Make([SpatialForce(np.zeros(3), [0.0, 0.0, -F_true])]))
    sensor.get_input_port(1).FixValue(context, AbstractValue.Make([RigidTransform()]))
    sensor.get_input_port(2).FixValue(context, AbstractValue.Make([SpatialVelocity.Zero()]))
    sensor.get_input_port(3).FixValue(context, AbstractValue.Make([SpatialAcceleration.Zero()]))
    return sensor, context


def samples(sensor, context, ticks, period=1e-3):
    meas, true = [], []
    for k in ticks:
        context.SetTime(k * period)
        values = sensor.EvalUniquePeriodicDiscreteUpdate(context)
        meas.append(values.get_vector(0).GetAtIndex(0))
        true.append(values.get_vector(1).GetAtIndex(0))
    return np.array(meas), np.array(true)


def test_noise_free_sample_is_the_true_force():
    sensor, context = fixed_input_sensor(7.5, 0.0, seed=0)
    meas, true = samples(sensor, context, range(5))
    np.testing.assert_array_equal(meas, 7.5)
    np.testing.assert_array_equal(true, 7.5)


def test_noise_statistics():
    sigma, N = 0.025, 4000
    sensor, context = fixed_input_sensor(10.0, sigma, seed=5)
    meas, true = samples(sensor, context, range(N))
    np.testing.assert_array_equal(true, 10.0)
    e = meas - true
    assert np.unique(e).size == N  # a fresh draw every tick
    # 5 standard errors: mean sigma/sqrt(N), standard deviation ~ sigma/sqrt(2N)
    assert abs(e.mean()) < 5 * sigma / np.sqrt(N)
    assert abs(e.std(ddof=1) - sigma) < 5 * sigma / np.sqrt(2 * N)


def test_noise_repeats_for_a_seed_and_differs_for_another():
    ticks = list(range(300))
    s1, c1 = fixed_input_sensor(10.0, 0.025, seed=9)
    s2, c2 = fixed_input_sensor(10.0, 0.025, seed=9)
    s3, c3 = fixed_input_sensor(10.0, 0.025, seed=10)
    a, _ = samples(s1, c1, ticks)
    b, _ = samples(s2, c2, list(reversed(ticks)))  # query order must not matter
    c, _ = samples(s3, c3, ticks)
    np.testing.assert_array_equal(a, b[::-1])
    assert not np.allclose(a, c)


def test_noise_in_simulation_repeats_bit_identically():
    """Simulate the sensor for 0.5 s and read the held F_meas at every tick: same seed, same samples."""

    def run(seed):
        sensor, context = fixed_input_sensor(10.0, 0.025, seed=seed)
        sim = Simulator(sensor, context)
        sim.Initialize()
        out = []
        for k in range(1, 501):
            sim.AdvanceTo(k * 1e-3)
            out.append(sensor.GetOutputPort("F_meas").Eval(context)[0])
        return np.array(out)

    a, b, c = run(21), run(21), run(22)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    e = a - 10.0
    assert abs(e.mean()) < 5 * 0.025 / np.sqrt(len(e))


# ----------------------------------------------------------------------------------------------------------
# Tare: zeroing in free motion


def tared_sensor(F_true, sigma, bias, drift, window, f_t_true=(0.0, 0.0), period=1e-3):
    """A fixed-input sensor (zero mass, n = +z) with a bias, a drift and a tare window."""
    from drake_vsadmit.model.faults import ForceFaults  # noqa: PLC0415

    sensor = ForceSensor(
        joint_index=0, tool_body_index=0, tool_mass_kg=0.0, p_TTcm_T=np.zeros(3), n_W=np.array([0.0, 0.0, 1.0]),
        period_s=period, noise_std_N=sigma, seed=5, faults=ForceFaults(bias_N=bias, drift_N_per_s=drift),
        tare_window_s=window,
    )  # fmt: skip
    context = sensor.CreateDefaultContext()
    f = np.array([-f_t_true[0], -f_t_true[1], -F_true])  # the reaction is minus the contact force
    sensor.get_input_port(0).FixValue(context, AbstractValue.Make([SpatialForce(np.zeros(3), f)]))
    sensor.get_input_port(1).FixValue(context, AbstractValue.Make([RigidTransform()]))
    sensor.get_input_port(2).FixValue(context, AbstractValue.Make([SpatialVelocity.Zero()]))
    sensor.get_input_port(3).FixValue(context, AbstractValue.Make([SpatialAcceleration.Zero()]))
    return sensor, context


def run_ticks(sensor, context, ticks, period=1e-3):
    """Advance the sensor's discrete state tick by tick (the tare's sums carry over); F_meas and f_t_meas_W."""
    F, f_t = [], []
    for k in ticks:
        context.SetTime(k * period)
        context.SetDiscreteState(sensor.EvalUniquePeriodicDiscreteUpdate(context))
        F.append(sensor.GetOutputPort("F_meas").Eval(context)[0])
        f_t.append(sensor.GetOutputPort("f_t_meas_W").Eval(context).copy())
    return np.array(F), np.array(f_t)


def test_tare_removes_a_bias_on_every_axis():
    # zero force in the window (free motion), then contact: the reading is the truth after the tare
    sensor, context = tared_sensor(0.0, 0.0, 0.5, 0.0, (0.01, 0.05))
    F, f_t = run_ticks(sensor, context, range(0, 80))
    np.testing.assert_allclose(F[:60], 0.5)  # before the window ends the bias is read
    np.testing.assert_allclose(f_t[:60, :2], 0.5)  # on the tangential axes too
    assert np.max(np.abs(F[60:])) < 1e-12
    assert np.max(np.abs(f_t[60:])) < 1e-12


def test_tare_with_noise_leaves_the_windows_mean_noise():
    sigma, samples = 0.025, 400
    sensor, context = tared_sensor(0.0, sigma, 0.5, 0.0, (0.0, samples * 1e-3))
    F, _ = run_ticks(sensor, context, range(0, samples + 2000))
    residual = F[samples:].mean()  # the after-tare mean: minus the window's mean noise
    assert abs(residual) < 4 * sigma / np.sqrt(samples) + 4 * sigma / np.sqrt(2000)
    assert abs(residual) < 0.01  # the goal for a 0.5 N bias


def test_tare_leaves_a_drift_times_the_time_since_the_window_middle():
    drift = 0.01  # N/s
    sensor, context = tared_sensor(0.0, 0.0, 0.5, drift, (0.1, 0.1))
    ticks = np.arange(0, 600)
    F, _ = run_ticks(sensor, context, ticks)
    t_mid = np.mean(np.arange(100, 200) * 1e-3)  # the mean time of the window's samples
    after = ticks >= 200
    np.testing.assert_allclose(F[after], drift * (ticks[after] * 1e-3 - t_mid), atol=1e-12)


def test_no_tare_window_is_the_sensor_of_before():
    sensor, context = tared_sensor(3.0, 0.0, 0.5, 0.0, None)
    F, _ = run_ticks(sensor, context, range(0, 10))
    np.testing.assert_allclose(F, 3.5)
