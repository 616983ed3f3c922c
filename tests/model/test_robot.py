"""The arm model, camera mount and compliant surface: kinematics, inertias, gravity, contact law."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable, JointActuatorIndex
from pydrake.solvers import Solve
from pydrake.systems.framework import DiagramBuilder

from drake_vsadmit.config import Config, ConfigError, SurfaceConfig
from drake_vsadmit.geometry.trajectory import desired_tool_position
from drake_vsadmit.model.robot import add_arm, add_robot_and_surface, nominal_task_geometry, surface_material

CONFIG = Config()
Q0 = np.array(CONFIG.robot.q0_rad)


@pytest.fixture(scope="module")
def arm():
    plant = MultibodyPlant(0.0)
    add_arm(plant, CONFIG.robot)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    return plant, context


@pytest.fixture(scope="module")
def task_geometry():
    return nominal_task_geometry(CONFIG)


def tool_pose_ik(plant, context, p_W, R_WT, q_guess, polish=True):
    """q with the tool tip at p_W and orientation R_WT: Drake IK, then Newton steps on the 6-D pose error."""
    W = plant.world_frame()
    tip = plant.GetFrameByName(CONFIG.robot.tool_tip_frame)
    ik = InverseKinematics(plant, context)
    ik.AddPositionConstraint(tip, np.zeros(3), W, p_W, p_W)
    ik.AddOrientationConstraint(W, RotationMatrix(R_WT), tip, RotationMatrix(), 1e-6)
    prog = ik.prog()
    prog.SetInitialGuess(ik.q(), q_guess)
    result = Solve(prog)
    assert result.is_success(), f"IK failed for p = {p_W}"
    q = result.GetSolution(ik.q())
    plant.SetPositions(context, q)
    if polish:
        for _ in range(6):
            X = tip.CalcPoseInWorld(context)
            aa = RotationMatrix(R_WT @ X.rotation().matrix().T).ToAngleAxis()
            err = np.concatenate((aa.angle() * aa.axis(), p_W - X.translation()))
            if np.abs(err).max() < 1e-13:
                break
            J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kQDot, tip, np.zeros(3), W, W)
            q = q + np.linalg.solve(J, err)
            plant.SetPositions(context, q)
    return q


# ----------------------------------------------------------------------------------------------------------
# Kinematics at q(0)


def test_tool_tip_at_q0(arm):
    plant, context = arm
    plant.SetPositions(context, Q0)
    X_WT = plant.GetFrameByName("tool_tip").CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WT.translation(), [0.398, 0.0, 0.6339], atol=1e-3)
    # the tool points along its frame's +x: roughly down
    x_axis = X_WT.rotation().matrix()[:, 0]
    assert x_axis[2] < -0.9


def test_nominal_task_geometry_is_the_pose_at_q0(arm, task_geometry):
    plant, context = arm
    plant.SetPositions(context, Q0)
    R_WT, X_TC = task_geometry
    X_WT = plant.GetFrameByName("tool_tip").CalcPoseInWorld(context)
    X_WC = plant.GetFrameByName("camera").CalcPoseInWorld(context)
    np.testing.assert_allclose(R_WT, X_WT.rotation().matrix(), atol=1e-14)
    np.testing.assert_allclose((X_WT @ X_TC).GetAsMatrix4(), X_WC.GetAsMatrix4(), atol=1e-12)


# ----------------------------------------------------------------------------------------------------------
# Mass properties


def test_inertias_are_physically_valid(arm):
    plant, _ = arm
    checked = 0
    for i in range(1, plant.num_bodies()):  # skip the world
        body = plant.get_body(BodyIndex(i))
        M = body.default_spatial_inertia()
        m = M.get_mass()
        assert m > 0, body.name()
        assert M.IsPhysicallyValid(), body.name()
        # rotational inertia about the centre of mass
        M_cm = M.Shift(M.get_com())
        np.testing.assert_allclose(M_cm.get_com(), 0.0, atol=1e-15)
        I_cm = M_cm.CalcRotationalInertia()
        assert I_cm.CouldBePhysicallyValid(), body.name()
        I = I_cm.CopyToFullMatrix3()
        np.testing.assert_allclose(I, I.T, atol=1e-15)
        ev = np.linalg.eigvalsh(I)
        assert ev.min() > 0, f"{body.name()}: principal moments {ev}"
        a, b, c = ev
        assert a + b >= c and a + c >= b and b + c >= a, f"{body.name()}: triangle inequality fails {ev}"
        checked += 1
    assert checked >= 8  # base, 6 links, tool


def test_total_mass_is_a_desktop_arm(arm):
    plant, _ = arm
    masses = [plant.get_body(BodyIndex(i)).default_mass() for i in range(1, plant.num_bodies())]
    assert 2.0 < sum(masses) < 15.0


def test_reflected_rotor_inertia_is_in_the_mass_matrix(arm):
    plant, context = arm
    plant.SetPositions(context, Q0)
    M = plant.CalcMassMatrix(context)
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    assert np.linalg.eigvalsh(M).min() > 0
    for i in range(plant.num_actuators()):
        act = plant.get_joint_actuator(JointActuatorIndex(i))
        reflected = act.default_rotor_inertia() * act.default_gear_ratio() ** 2
        assert reflected > 0
        assert M[act.joint().velocity_start(), act.joint().velocity_start()] >= reflected


def test_effort_limits_never_bind(arm):
    plant, _ = arm
    assert plant.num_actuators() == 6
    commanded = max(np.abs(CONFIG.saturation.tau_max_Nm).max(), np.abs(CONFIG.saturation.tau_min_Nm).max())
    for i in range(plant.num_actuators()):
        limit = plant.get_joint_actuator(JointActuatorIndex(i)).effort_limit()
        assert limit >= 1000.0 or np.isinf(limit)
        assert limit > 100 * commanded


# ----------------------------------------------------------------------------------------------------------
# Gravity along the task


def test_gravity_torques_small_along_the_task(arm, task_geometry):
    plant, context = arm
    R_WT, _ = task_geometry
    plant.SetPositions(context, Q0)
    worst = np.abs(plant.CalcGravityGeneralizedForces(context)).max()
    q = Q0.copy()
    for t in [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 5.0, 7.5, 10.0, 12.5, 15.0, 17.5, 20.0]:
        p = desired_tool_position(t, CONFIG.trajectory)[0]
        q = tool_pose_ik(plant, context, p, R_WT, q, polish=False)
        X = plant.GetFrameByName("tool_tip").CalcPoseInWorld(context)
        np.testing.assert_allclose(X.translation(), p, atol=1e-5)
        tau_g = plant.CalcGravityGeneralizedForces(context)
        worst = max(worst, np.abs(tau_g).max())
    assert worst < 4.0, f"largest gravity torque along the task: {worst:.2f} Nm"


# ----------------------------------------------------------------------------------------------------------
# Camera mount


def project_features(R_WC, p_WC):
    """Pinhole projection (written out independently of the package): u, v (N,), Z (N,)."""
    cam = CONFIG.camera
    P_C = (np.asarray(cam.features_W_m) - p_WC) @ R_WC
    Z = P_C[:, 2]
    u = cam.focal_length_px * P_C[:, 0] / Z + cam.principal_point_px[0]
    v = cam.focal_length_px * P_C[:, 1] / Z + cam.principal_point_px[1]
    return u, v, Z


def assert_inside(u, v, Z, margin=50.0, what=""):
    W, H = CONFIG.camera.image_size_px
    assert np.all(Z > 0), f"{what}: depths {Z}"
    assert np.all((u >= margin) & (u <= W - margin)), f"{what}: u = {u}"
    assert np.all((v >= margin) & (v <= H - margin)), f"{what}: v = {v}"


def test_camera_sees_features_at_q0(arm):
    plant, context = arm
    plant.SetPositions(context, Q0)
    X_WC = plant.GetFrameByName("camera").CalcPoseInWorld(context)
    R_WC = X_WC.rotation().matrix()
    u, v, Z = project_features(R_WC, X_WC.translation())
    assert_inside(u, v, Z, what="q0")
    # an optical frame looking roughly at the features (+z towards their centre) and downwards
    centre = np.mean(CONFIG.camera.features_W_m, axis=0)
    d = centre - X_WC.translation()
    angle = np.degrees(np.arccos(R_WC[:, 2] @ d / np.linalg.norm(d)))
    assert angle < 20.0
    assert R_WC[2, 2] < -0.5


def test_camera_sees_features_along_desired_trajectory(task_geometry):
    R_WT, X_TC = task_geometry
    R_WC = R_WT @ X_TC.rotation().matrix()
    ts = np.linspace(0.0, 20.0, 2001)
    worst = np.inf
    for t in ts:
        p_d = desired_tool_position(t, CONFIG.trajectory)[0]
        X_WC = RigidTransform(RotationMatrix(R_WT), p_d) @ X_TC
        np.testing.assert_allclose(X_WC.rotation().matrix(), R_WC, atol=1e-14)
        u, v, Z = project_features(R_WC, X_WC.translation())
        assert_inside(u, v, Z, what=f"t = {t:.2f} s")
        worst = min(worst, u.min(), v.min(), 1024 - u.max(), 1024 - v.max())
    assert worst >= 50.0


# ----------------------------------------------------------------------------------------------------------
# Surface material


def test_surface_material_series_combination():
    cfg = SurfaceConfig()
    for k_tool, d_tool in [(2e4, 0.057), (1e5, 0.01), (1.5e4, 0.0)]:
        k_s, d_s = surface_material(cfg, k_tool, d_tool)
        assert k_s > 0 and d_s >= 0
        assert 1.0 / cfg.stiffness_N_per_m == pytest.approx(1.0 / k_tool + 1.0 / k_s, rel=1e-12)
        # Drake's combination of Hunt-Crossley dissipations, weighted by the other's stiffness
        d = (k_s * d_tool + k_tool * d_s) / (k_tool + k_s)
        assert d == pytest.approx(cfg.damping_N_s_per_m / cfg.damping_reference_force_N, rel=1e-12)


def test_surface_stiffer_than_tool_is_refused():
    cfg = SurfaceConfig(stiffness_N_per_m=2e4)
    with pytest.raises(ConfigError, match="surface.stiffness_N_per_m"):
        surface_material(cfg, 2e4, 0.0)
    with pytest.raises(ConfigError, match="surface.stiffness_N_per_m"):
        surface_material(SurfaceConfig(stiffness_N_per_m=3e4), 2e4, 0.0)


def test_tool_dissipation_too_high_is_refused():
    with pytest.raises(ConfigError, match="dissipation"):
        surface_material(SurfaceConfig(), 2e4, 1.0)


def test_build_refuses_surface_stiffer_than_tool():
    c = Config()
    c.surface.stiffness_N_per_m = 2e6
    with pytest.raises(ConfigError):
        add_robot_and_surface(DiagramBuilder(), c)


# ----------------------------------------------------------------------------------------------------------
# Static contact press in the simulated plant


@pytest.fixture(scope="module")
def world():
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, Config())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = robot.plant.GetMyContextFromRoot(context)
    robot.plant.get_actuation_input_port(robot.arm).FixValue(plant_context, np.zeros(6))
    return robot, diagram, context, plant_context


def tool_ball(robot, plant_context):
    """World centre and radius of the tool's collision sphere, from SceneGraph."""
    plant = robot.plant
    (gid,) = plant.GetCollisionGeometriesForBody(plant.get_body(BodyIndex(robot.tool_body_index)))
    query = plant.get_geometry_query_input_port().Eval(plant_context)
    radius = query.inspector().GetShape(gid).radius()
    return query.GetPoseInWorld(gid).translation(), radius


def press(robot, plant_context, depth, x=0.3, y=0.0, q_guess=Q0):
    R_WT, _ = nominal_task_geometry(CONFIG)
    p = np.array([x, y, robot.plane_height_m - depth])
    return tool_pose_ik(robot.plant, plant_context, p, R_WT, q_guess)


def force_on_tool(robot, plant_context):
    results = robot.plant.get_contact_results_output_port().Eval(plant_context)
    assert results.num_point_pair_contacts() == 1
    info = results.point_pair_contact_info(0)
    tool = BodyIndex(robot.tool_body_index)
    assert tool in (info.bodyA_index(), info.bodyB_index())
    # contact_force() is the force on body B
    return info.contact_force() if info.bodyB_index() == tool else -info.contact_force()


def set_tool_translation_velocity(robot, plant_context, v_W):
    plant = robot.plant
    frame = plant.get_body(BodyIndex(robot.tool_body_index)).body_frame()
    J = plant.CalcJacobianSpatialVelocity(
        plant_context, JacobianWrtVariable.kV, frame, np.zeros(3), plant.world_frame(), plant.world_frame()
    )
    plant.SetVelocities(plant_context, np.linalg.solve(J, np.concatenate((np.zeros(3), v_W))))


def test_no_contact_at_q0(world):
    robot, _, _, plant_context = world
    robot.plant.SetPositions(plant_context, Q0)
    robot.plant.SetVelocities(plant_context, np.zeros(6))
    assert robot.plant.get_contact_results_output_port().Eval(plant_context).num_point_pair_contacts() == 0


@pytest.mark.parametrize("depth", [1e-3, 2e-3])
def test_static_press_force_is_K_e_times_penetration(world, depth):
    robot, _, _, plant_context = world
    press(robot, plant_context, depth)
    robot.plant.SetVelocities(plant_context, np.zeros(6))
    centre, radius = tool_ball(robot, plant_context)
    lowest = centre[2] - radius
    tip = robot.tool_tip_frame.CalcPoseInWorld(plant_context).translation()
    # with the tool orientation of q(0) the ball's lowest point is the tool tip
    assert lowest == pytest.approx(tip[2], abs=1e-6)
    np.testing.assert_allclose(centre[:2], tip[:2], atol=1e-6)
    penetration = robot.plane_height_m - lowest
    assert penetration == pytest.approx(depth, rel=1e-3)
    f = force_on_tool(robot, plant_context)
    K_e = CONFIG.surface.stiffness_N_per_m
    assert f[2] > 0  # pushed up by the surface
    assert f[2] == pytest.approx(K_e * penetration, rel=1e-2)
    np.testing.assert_allclose(f[:2], 0.0, atol=1e-9 * f[2])


def test_hunt_crossley_damping_matches_D_e_at_reference_force(world):
    robot, _, _, plant_context = world
    sc = CONFIG.surface
    depth = sc.damping_reference_force_N / sc.stiffness_N_per_m  # 1 mm: the elastic force is F_ref
    press(robot, plant_context, depth)
    centre, radius = tool_ball(robot, plant_context)
    x = robot.plane_height_m - (centre[2] - radius)
    robot.plant.SetVelocities(plant_context, np.zeros(6))
    f0 = force_on_tool(robot, plant_context)[2]
    for xdot in (1e-3, 1e-2):  # penetration rate [m/s]: the tool moves down
        set_tool_translation_velocity(robot, plant_context, np.array([0.0, 0.0, -xdot]))
        f = force_on_tool(robot, plant_context)[2]
        # f = K_e x (1 + d xdot), d = D_e / F_ref: at K_e x = F_ref the slope df/dxdot is D_e
        slope = (f - f0) / xdot
        expected = sc.damping_N_s_per_m * sc.stiffness_N_per_m * x / sc.damping_reference_force_N
        assert slope == pytest.approx(expected, rel=2e-2)
        assert slope == pytest.approx(sc.damping_N_s_per_m, rel=2e-2)
    # moving out of the surface reduces the force by the same law
    set_tool_translation_velocity(robot, plant_context, np.array([0.0, 0.0, 1e-2]))
    f_out = force_on_tool(robot, plant_context)[2]
    assert (f0 - f_out) / 1e-2 == pytest.approx(sc.damping_N_s_per_m, rel=2e-2)
    robot.plant.SetVelocities(plant_context, np.zeros(6))


@pytest.mark.parametrize(("mu", "ratio"), [(0.0, 1.0), (0.1, 1.0), (0.3, 1.5), (0.5, 1.2)])
def test_the_pair_has_the_configured_friction(mu, ratio):
    """Drake combines the tool's and the surface's coefficients; the surface's are chosen so that the pair has
    surface.friction (dynamic) and friction x static_friction_ratio (static)."""
    from pydrake.multibody.plant import CalcContactFrictionFromSurfaceProperties

    from drake_vsadmit.config import replace

    config = replace(Config(), **{"surface.friction": mu, "surface.static_friction_ratio": ratio})
    robot = add_robot_and_surface(DiagramBuilder(), config)
    inspector = robot.scene_graph.model_inspector()
    tool = robot.plant.get_body(BodyIndex(robot.tool_body_index))
    (tool_id,) = robot.plant.GetCollisionGeometriesForBody(tool)
    (surface_id,) = robot.plant.GetCollisionGeometriesForBody(robot.plant.world_body())
    tool_mu, surface_mu = (
        inspector.GetProximityProperties(g).GetProperty("material", "coulomb_friction") for g in (tool_id, surface_id)
    )
    pair = CalcContactFrictionFromSurfaceProperties(tool_mu, surface_mu)
    assert pair.dynamic_friction() == pytest.approx(mu, abs=1e-12)
    assert pair.static_friction() == pytest.approx(mu * ratio, abs=1e-12)
