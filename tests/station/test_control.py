"""Reuse: the blocks around another arm, with no SD7 name, a seventh joint and its own frame names.

``urdf/arm7_variant.urdf`` is the SD7/700-class arm with an extra forearm roll (7 joints, every name
changed).  At its q0 (extra joint at 0) its tool tip and camera are where the SD7's are at the SD7's q(0), so
the paper's task applies unchanged.  (a) ``build_diagram`` + ``run_simulation`` with only the robot fields of
the configuration changed; (b) the blocks added around a 7-DOF plant built by hand, without ``build_diagram``,
by the package's one wiring helper ``AddVisionAdmittanceControl``: ``add_variant_control`` below is the code
shown in docs/usage.md (checked verbatim).

A redundant arm has a feature Jacobian J_s = L_s J_C (8 x 7) of rank 6 (the camera twist has 6 components),
so J_sᵀJ_s is singular: the controller's J_s⁺ must be the minimum-norm least-squares solution.
"""

import inspect
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, ContactModel, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable, ModelInstanceIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_vsadmit.analysis.metrics import POSITION_TOLERANCE_M
from drake_vsadmit.config import CONTROLLERS, Config, SurfaceConfig, replace
from drake_vsadmit.geometry.camera import PinholeIntrinsics, points_in_camera, project
from drake_vsadmit.model.robot import (
    URDF_DIR,
    ArmModel,
    add_robot_and_surface,
    add_surface,
    intrinsics_of,
    nominal_task_geometry,
)
from drake_vsadmit.running.simulate import run_simulation
from drake_vsadmit.station.cell import AddCellSensors
from drake_vsadmit.station.control import AddVisionAdmittanceControl, VisionAdmittanceControl
from drake_vsadmit.station.diagram import build_diagram
from drake_vsadmit.systems import DesiredTrajectory
from drake_vsadmit.systems.camera_feature_sensor import FeatureVisibilityError
from drake_vsadmit.systems.ltasmc import computed_torque

URDF_7 = "arm7_variant.urdf"
Q0_7 = [0.0, 0.0, 0.0, 0.0, 0.0, -1.4708, 0.5236]
EXTRA_JOINT = 3  # j4, the inserted elbow yaw
APPROACH_S = 1.5
HAND_WIRED_S = 0.5
USAGE_MD = Path(__file__).resolve().parents[2] / "docs" / "usage.md"
# The nominal closed-loop rates of the feature loop [1/s] (the paper's gains, the same for every feature).
LAMBDA, PHI = Config().ltasmc.lambda_[0], Config().ltasmc.phi[0]


def variant_config(controller: str = "ltasmc") -> Config:
    """The default (Case 1) configuration with only the robot fields, and the per-joint lists, changed."""
    return replace(
        Config(),
        **{
            "controller": controller,
            "robot.urdf": URDF_7,
            "robot.base_frame": "root",
            "robot.tool_tip_frame": "ee_tip",
            "robot.camera_frame": "eye_cam",
            "robot.force_sensor_joint": "wrist_ft_weld",
            "robot.q0_rad": list(Q0_7),
            "robot.v0_rad_per_s": [0.0] * 7,
            "saturation.tau_max_Nm": [8.0] * 7,
            "saturation.tau_min_Nm": [-8.0] * 7,
        },
    )


def _plant(urdf: str, base: str) -> MultibodyPlant:
    plant = MultibodyPlant(0.0)
    (arm,) = Parser(plant).AddModels(str(URDF_DIR / urdf))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base, arm))
    plant.Finalize()
    return plant


def _names(urdf: str) -> set[str]:
    return {e.get("name") for e in ET.parse(URDF_DIR / urdf).iter() if e.get("name") is not None}


# -- the URDF -------------------------------------------------------------------------------------------------


def test_variant_shares_no_name_with_the_sd7():
    sd7, variant = _names("sd7_700.urdf"), _names(URDF_7)
    assert not sd7 & variant
    expected = {"root", "polisher", "wrist_ft_weld", "ee_tip", "eye_cam"}
    expected |= {f"seg{i}" for i in range(1, 8)} | {f"j{i}" for i in range(1, 8)}
    assert expected <= variant


def test_variant_has_seven_actuated_joints_with_geared_drives():
    plant = _plant(URDF_7, "root")
    assert plant.num_positions() == plant.num_velocities() == plant.num_actuators() == 7
    for i in range(7):
        actuator = plant.get_joint_actuator(plant.GetJointActuatorIndices()[i])
        joint = actuator.joint()
        assert joint.name() == f"j{i + 1}"
        assert actuator.effort_limit() == 1000.0
        assert actuator.default_gear_ratio() == 100.0
        # Reflected inertia 0.6, 0.6, 0.5 kg m² (j1-j3), 0.1 for the wrist-class drives j4-j7.
        expected = [6e-5, 6e-5, 5e-5, 1e-5, 1e-5, 1e-5, 1e-5][i]
        assert actuator.default_rotor_inertia() == pytest.approx(expected)
    extra = plant.GetJointByName("j4")
    np.testing.assert_array_equal(extra.revolute_axis(), [0.0, 0.0, 1.0])
    seg4 = plant.GetBodyByName("seg4")
    assert 0.0 < seg4.default_mass() < 0.2
    rng = np.random.default_rng(0)
    ctx = plant.CreateDefaultContext()
    for _ in range(5):
        plant.SetPositions(ctx, rng.uniform(-1.0, 1.0, 7))
        assert np.linalg.eigvalsh(plant.CalcMassMatrix(ctx)).min() > 0.05  # rotor inertia alone gives 0.1


def _frame_poses(plant, q, names):
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    return [plant.GetFrameByName(name).CalcPoseInWorld(ctx).GetAsMatrix4() for name in names]


def test_variant_kinematics_are_the_sd7s_plus_a_genuinely_redundant_joint():
    sd7, variant = _plant("sd7_700.urdf", "base_link"), _plant(URDF_7, "root")
    q0_sd7 = np.asarray(Config().robot.q0_rad)
    expected = _frame_poses(sd7, q0_sd7, ("tool_tip", "camera"))
    actual = _frame_poses(variant, np.asarray(Q0_7), ("ee_tip", "eye_cam"))
    for X_sd7, X_7 in zip(expected, actual, strict=True):
        np.testing.assert_allclose(X_7, X_sd7, rtol=0, atol=1e-9)
    # Anywhere with j4 = 0: the variant at q is the SD7 at q without j4.
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(-1.2, 1.2, 7)
        q[EXTRA_JOINT] = 0.0
        expected = _frame_poses(sd7, np.delete(q, EXTRA_JOINT), ("tool_tip", "camera"))
        actual = _frame_poses(variant, q, ("ee_tip", "eye_cam"))
        for X_sd7, X_7 in zip(expected, actual, strict=True):
            np.testing.assert_allclose(X_7, X_sd7, rtol=0, atol=1e-9)
    # Genuinely redundant: the tool's 6 x 7 spatial Jacobian at q0 has rank 6, no two joint columns are
    # parallel, and the one-dimensional null space moves j4 together with other joints.
    ctx = variant.CreateDefaultContext()
    variant.SetPositions(ctx, np.asarray(Q0_7))
    W = variant.world_frame()
    J = variant.CalcJacobianSpatialVelocity(
        ctx, JacobianWrtVariable.kV, variant.GetFrameByName("ee_tip"), np.zeros(3), W, W
    )
    sv = np.linalg.svd(J, compute_uv=False)
    assert sv[5] > 1e-3 * sv[0]
    cols = J / np.linalg.norm(J, axis=0)
    cos = np.abs(cols.T @ cols) - np.eye(7)
    assert cos.max() < 1 - 1e-6
    null = np.linalg.svd(J)[2][-1]
    assert abs(null[EXTRA_JOINT]) > 0.05 and np.count_nonzero(np.abs(null) > 1e-6) >= 3
    # The camera has the same pose in the last link.
    X_sd7 = sd7.GetFrameByName("camera").GetFixedPoseInBodyFrame().GetAsMatrix4()
    X_7 = variant.GetFrameByName("eye_cam").GetFixedPoseInBodyFrame().GetAsMatrix4()
    np.testing.assert_array_equal(X_7, X_sd7)
    assert variant.GetFrameByName("eye_cam").body().name() == "seg7"


def _tool_geometry(config):
    robot = add_robot_and_surface(DiagramBuilder(), config)
    inspector = robot.scene_graph.model_inspector()
    weld = robot.plant.GetJointByName(config.robot.force_sensor_joint)
    (gid,) = robot.plant.GetCollisionGeometriesForBody(weld.child_body())
    props = inspector.GetProximityProperties(gid)
    friction = props.GetProperty("material", "coulomb_friction")
    values = [props.GetProperty("material", name) for name in ("point_contact_stiffness", "hunt_crossley_dissipation")]
    values += [friction.static_friction(), friction.dynamic_friction(), inspector.GetShape(gid).radius()]
    return np.array(values), inspector.GetPoseInFrame(gid).GetAsMatrix4(), robot


def test_variant_tool_ball_and_contact_properties_are_the_sd7s():
    sd7_values, sd7_pose, sd7 = _tool_geometry(Config())
    values, pose, robot = _tool_geometry(variant_config())
    np.testing.assert_array_equal(values, [1e6, 0.057, 1.0, 1.0, 0.005])
    np.testing.assert_array_equal(values, sd7_values)
    np.testing.assert_array_equal(pose, sd7_pose)
    assert robot.tool_mass_kg == sd7.tool_mass_kg
    assert robot.plant.get_body(BodyIndex(robot.tool_body_index)).name() == "polisher"


# -- the controller's model of a redundant arm -------------------------------------------------------------------


def _measured_features(model: ArmModel, q, p_WA):
    model.set_state(q, np.zeros(len(q)))
    X_WC = model.camera_frame.CalcPoseInWorld(model.context)
    p = points_in_camera(X_WC.rotation().matrix(), X_WC.translation(), p_WA)
    return project(p, model.intrinsics), p[:, 2].copy()


def test_computed_torque_for_a_redundant_arm_is_the_minimum_norm_solution():
    """J_s (8 x 7) has rank 6: J_sᵀJ_s is singular, and τ must come from the least-squares J_s⁺.

    Fails while systems/ltasmc.py::computed_torque solves the normal equations (J_sᵀJ_s) q̈ = J_sᵀ b, which
    have a unique solution only for n <= 6 joints: at this state rounding makes J_sᵀJ_s merely ill-conditioned
    and the solve returns ~6e10 Nm on j4/j5 without an error; at q0 it raises LinAlgError ("Singular matrix").
    """
    config = variant_config()
    model = ArmModel.from_config(config)
    p_WA = np.asarray(config.camera.features_W_m)
    q = np.asarray(Q0_7) + np.array([0.05, -0.04, 0.03, 0.02, -0.03, 0.04, -0.05])
    v = np.array([0.1, -0.2, 0.15, 0.05, -0.1, 0.2, -0.1])
    s, Z = _measured_features(model, q, p_WA)
    fd = model.evaluate(q, v, s, Z)
    assert fd.J_s.shape == (8, 7)
    assert np.linalg.matrix_rank(fd.J_s) == 6
    v_cmd = np.random.default_rng(2).normal(0.0, 100.0, 8)
    tau = computed_torque(fd, v_cmd, 0.0, np.array([0.0, 0.0, 1.0]))
    assert tau.shape == (7,) and np.all(np.isfinite(tau))
    # The model's forward dynamics under τ: M q̈ + C q̇ = τ + τ_g.
    qdd = np.linalg.solve(fd.M, tau - fd.Cv + fd.tau_g)
    b = v_cmd - fd.Jdot_s_v
    qdd_min_norm = np.linalg.pinv(fd.J_s, rcond=1e-10) @ b
    np.testing.assert_allclose(qdd, qdd_min_norm, rtol=1e-6, atol=1e-6 * np.linalg.norm(qdd_min_norm))
    # The feature acceleration achieved is the command projected on range(J_s).
    U = np.linalg.svd(fd.J_s)[0][:, :6]
    np.testing.assert_allclose(fd.J_s @ qdd, U @ (U.T @ b), rtol=0, atol=1e-6 * np.linalg.norm(b))


# -- (a) build_diagram with the variant ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def approach_7():
    return run_simulation(variant_config(), duration_s=APPROACH_S)


@pytest.fixture(scope="module")
def approach_sd7():
    return run_simulation(Config(), duration_s=APPROACH_S)


def _position_error(ts):
    return np.linalg.norm(ts["p_tool"] - ts["p_d"], axis=1)


def test_variant_runs_with_seven_joints_and_no_nan(approach_7):
    ts = approach_7.timeseries
    assert approach_7.sim_time_s == pytest.approx(APPROACH_S)
    bad = [k for k, v in ts.items() if not np.all(np.isfinite(v))]
    assert not bad
    assert ts["tau_cmd"].shape == ts["tau_applied"].shape == (len(ts["t"]), 7)
    assert ts["q"].shape == ts["v"].shape == (len(ts["t"]), 7)
    assert ts["s"].shape[1] == 8
    # The approach stays inside the URDF's joint limits.
    plant = _plant(URDF_7, "root")
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    assert np.all((ts["q"] > lo) & (ts["q"] < hi))


def test_variant_approach_converges_like_the_sd7(approach_7, approach_sd7):
    """The feature-space loop has the nominal poles -λ = -5 and -φ = -10 rad/s (μ = 200 makes k small): from
    rest, an error e0 decays like e0 (2 e^{-5t} - e^{-10t}), 1.1e-3 e0 = 0.19 mm at 1.5 s for the 173 mm
    start.  The threshold is the project's 1 mm convergence tolerance (metrics.POSITION_TOLERANCE_M).  The
    SD7 reaches 0.09 mm in the same time.  With the exact model, computed torque cancels the inertia, so an
    arm with the SD7's kinematics must trace the same tool path up to the 1 ms zero-order hold."""
    ts, ref = approach_7.timeseries, approach_sd7.timeseries
    t = ts["t"]
    err = _position_error(ts)
    assert err[0] > 0.1  # the 17 cm initial step (docs/modelling.md, 'Initial step')
    assert err[-1] < POSITION_TOLERANCE_M
    assert err[-1] < 1e-2 * err[0]
    nominal = err[0] * (2.0 * np.exp(-LAMBDA * t) - np.exp(-PHI * t))
    assert np.all(err <= 1.5 * nominal)
    # Decreasing: after the first 50 ms (the arm starts at rest while p_d moves), on a 10 ms grid.
    assert np.all(np.diff(err[t >= 0.05][::10]) < 0)
    image_rms = np.sqrt(np.mean((ts["s_true"] - ts["s_d"]) ** 2, axis=1))
    assert image_rms[0] > 50.0 and image_rms[-1] < 1.0
    np.testing.assert_array_equal(ts["t"], ref["t"])
    np.testing.assert_allclose(ts["p_tool"], ref["p_tool"], rtol=0, atol=5e-5)
    np.testing.assert_allclose(ts["s_true"], ref["s_true"], rtol=0, atol=0.5)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_every_controller_runs_on_the_variant(controller):
    ts = run_simulation(variant_config(controller), duration_s=0.02).timeseries
    assert ts["tau_cmd"].shape == (len(ts["t"]), 7)
    assert np.all(np.isfinite(ts["tau_cmd"])) and np.all(np.isfinite(ts["q"]))


def test_build_diagram_sizes_every_block_from_the_plant():
    built = build_diagram(variant_config())
    controller = built.systems["controller"]
    assert controller.GetInputPort("state").size() == 14
    assert controller.GetOutputPort("tau").size() == 7
    assert controller.GetOutputPort("feature_accel_map").size() == 8 * 7
    assert built.systems["auxiliary_dynamics"].GetInputPort("delta_tau").size() == 7
    assert built.systems["torque_saturation"].GetOutputPort("tau_applied").size() == 7


# -- (b) the blocks wired by hand (docs/usage.md) -------------------------------------------------------------


def make_world(builder: DiagramBuilder, urdf: str, base_frame: str) -> tuple[MultibodyPlant, ModelInstanceIndex]:
    """The simulated plant: continuous, point contact, the arm welded to the world, the compliant plane."""
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    plant.set_contact_model(ContactModel.kPoint)
    (arm,) = Parser(plant).AddModels(urdf)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base_frame, arm))
    # The plane z = 0.4 m; its stiffness in series with the tool ball's 1e6 N/m (and 0.057 s/m) gives K_e.
    add_surface(plant, SurfaceConfig(), k_tool=1e6, d_tool=0.057)
    plant.Finalize()
    return plant, arm


def make_controller_plant(urdf: str, base_frame: str) -> MultibodyPlant:
    """The controller's own copy of the arm (not in the diagram): what ArmModel evaluates."""
    plant = MultibodyPlant(0.0)
    (arm,) = Parser(plant).AddModels(urdf)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base_frame, arm))
    plant.Finalize()
    return plant


def add_variant_control(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    arm: ModelInstanceIndex,
    controller_plant: MultibodyPlant,
    q0: np.ndarray,
    tau_limit_Nm: float | None = None,
    camera_frame: str = "eye_cam",
) -> VisionAdmittanceControl:
    """The paper's control (LTASMC with the ADM, the package's defaults) around the 7-DOF arm."""
    n = plant.num_velocities(arm)
    limit = 8.0 if tau_limit_Nm is None else tau_limit_Nm
    # The configuration's per-joint lists have this arm's length; the robot's own fields are not used here
    # (the plant and frames are given), except q0, whose tool orientation the task holds.
    config = replace(
        Config(),
        **{
            "robot.q0_rad": list(q0),
            "robot.v0_rad_per_s": [0.0] * n,
            "saturation.enabled": tau_limit_Nm is not None,
            "saturation.tau_max_Nm": [limit] * n,
            "saturation.tau_min_Nm": [-limit] * n,
        },
    )
    model = ArmModel(controller_plant, camera_frame, "ee_tip", intrinsics_of(config))
    # The cell's half of the boundary (the sensors on the plant), then the control half fed by its ports.
    sensors = AddCellSensors(
        builder,
        plant=plant,
        arm=arm,
        camera_frame=plant.GetFrameByName(camera_frame, arm),
        force_sensor_joint=plant.GetJointByName("wrist_ft_weld", arm),
        config=config,
    )
    control = AddVisionAdmittanceControl(
        builder, measurements=sensors.measurements, controller_model=model, config=config
    )
    builder.Connect(control.tau_applied_output_port(), sensors.tau_input)
    return control


def min_feature_margin_px(desired: DesiredTrajectory, intrinsics: PinholeIntrinsics, t_end_s: float) -> float:
    """Smallest distance [px] of any desired feature to the image border over [0, t_end_s] (< 0: outside)."""
    margins = []
    for t in np.arange(0.0, t_end_s + 0.005, 0.01):
        s_d, _, _, Z_d = desired.features_at(t)
        assert np.all(Z_d > 0.0), f"a feature is behind the desired camera at t = {t:.2f} s"
        u, v = s_d[0::2], s_d[1::2]
        margins.append(min(u.min(), v.min(), intrinsics.width_px - u.max(), intrinsics.height_px - v.max()))
    return float(min(margins))


def _hand_wired(tau_limit_Nm: float | None = None, camera_frame: str = "eye_cam"):
    urdf = str(URDF_DIR / URDF_7)
    builder = DiagramBuilder()
    plant, arm = make_world(builder, urdf, "root")
    controller_plant = make_controller_plant(urdf, "root")
    q0 = np.asarray(Q0_7)
    control = add_variant_control(builder, plant, arm, controller_plant, q0, tau_limit_Nm, camera_frame)
    T = 1e-3
    logs = {name: LogVectorOutput(control.controller.GetOutputPort(name), builder, T) for name in ("r", "tau")}
    logs["xi"] = LogVectorOutput(control.auxiliary_dynamics.GetOutputPort("xi"), builder, T)
    logs["tau_applied"] = LogVectorOutput(control.tau_applied_output_port(), builder, T)
    logs["state"] = LogVectorOutput(plant.get_state_output_port(arm), builder, T)
    logs["p_d"] = LogVectorOutput(control.desired_trajectory.GetOutputPort("p_d"), builder, T)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), arm, q0)
    return simulator, plant, {k: v.FindLog(simulator.get_context()) for k, v in logs.items()}, control


def _run_hand_wired(tau_limit_Nm: float | None):
    simulator, plant, logs, _ = _hand_wired(tau_limit_Nm)
    simulator.Initialize()
    simulator.AdvanceTo(HAND_WIRED_S)
    ts = {k: log.data().T.copy() for k, log in logs.items()}
    ts["t"] = logs["r"].sample_times().copy()
    ctx = plant.CreateDefaultContext()
    tip = plant.GetFrameByName("ee_tip")
    p_tool = []
    for x in ts["state"]:
        plant.SetPositions(ctx, x[:7])
        p_tool.append(tip.CalcPoseInWorld(ctx).translation())
    ts["p_tool"] = np.array(p_tool)
    return ts


def _r_decays(ts, factor):
    """‖r‖ from the first control tick: decreasing on a 10 ms grid and below factor × its start at the end.

    On range(J_s) the loop gives ṙ = -Φ r - K sgn(r): ‖r‖ decays at least like e^{-φ t}, e^{-5} = 6.7e-3
    after 0.5 s."""
    r = np.linalg.norm(ts["r"], axis=1)
    assert r[0] == 0.0 and r[1] > 1e3  # logged before the first update; then the 17 cm initial error
    grid = r[1::10]
    assert np.all(np.diff(grid) < 0)
    assert r[-1] < factor * r[1]
    return r


def test_hand_wired_loop_equals_build_diagram(approach_7):
    """Without saturation: the r of the hand-wired 7-DOF loop decays, and equals build_diagram's run."""
    ts = _run_hand_wired(None)
    assert np.all(np.isfinite(ts["tau"])) and ts["tau"].shape[1] == 7
    _r_decays(ts, factor=2e-2)
    np.testing.assert_array_equal(ts["xi"], 0.0)  # nothing saturates, ξ stays 0
    ref = approach_7.timeseries
    k = len(ts["t"])
    np.testing.assert_allclose(ts["t"], ref["t"][:k], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ts["r"], ref["r"][:k], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(ts["p_tool"], ref["p_tool"][:k], rtol=0, atol=1e-9)


def test_hand_wired_loop_with_saturation_exercises_the_auxiliary_dynamics():
    """±12 Nm (Case 3's limits) binds on the elbow joints during the approach; the ADM absorbs what saturation
    takes away (ξ ≠ 0), so r = ė_c + Λ e_c, with e_c = e_sf - ξ′₁, still decays."""
    limit = 12.0
    ts = _run_hand_wired(limit)
    assert np.max(np.abs(ts["tau"])) > limit  # the command exceeds the limits ...
    assert np.max(np.abs(ts["tau_applied"])) <= limit  # ... the plant never gets more
    assert np.max(np.abs(ts["xi"])) > 1.0  # px
    _r_decays(ts, factor=5e-2)
    err = _position_error(ts)
    assert err[-1] < 0.2 * err[0]


def test_camera_looking_away_stops_at_initialization():
    """Pitfall: with the wrong camera frame (here the last link's body frame) the features are not in view;
    the sensor raises FeatureVisibilityError at the first sample, i.e. in Simulator.Initialize()."""
    simulator, _, _, _ = _hand_wired(camera_frame="seg7")
    with pytest.raises(FeatureVisibilityError, match="t = 0.0000 s"):
        simulator.Initialize()


def test_usage_doc_shows_the_wiring_code():
    """docs/usage.md shows the helpers of this file verbatim (the doc's code is what these tests run)."""
    doc = USAGE_MD.read_text()
    for function in (make_world, make_controller_plant, add_variant_control, min_feature_margin_px):
        source = inspect.getsource(function)
        assert source in doc, f"docs/usage.md is out of sync with tests/station/test_control.py::{function.__name__}"


def test_nominal_geometry_by_hand_equals_the_package_helper():
    config = variant_config()
    R_WT, X_TC = nominal_task_geometry(config)
    plant = make_controller_plant(str(URDF_DIR / URDF_7), "root")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(Q0_7))
    X_WT = plant.GetFrameByName("ee_tip").CalcPoseInWorld(context)
    X_WC = plant.GetFrameByName("eye_cam").CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WT.rotation().matrix(), R_WT, atol=1e-12)
    np.testing.assert_allclose((X_WT.inverse() @ X_WC).GetAsMatrix4(), X_TC.GetAsMatrix4(), atol=1e-12)
    assert isinstance(X_TC, RigidTransform)


def test_features_stay_in_view_along_the_whole_task():
    """The desired features keep at least 200 px from the border over the 20 s task (the SD7's margin)."""
    desired = _hand_wired()[3].desired_trajectory
    intrinsics = PinholeIntrinsics(focal_length_px=1000.0, cx_px=512.0, cy_px=512.0, width_px=1024, height_px=1024)
    assert min_feature_margin_px(desired, intrinsics, Config().simulation.duration_s) > 200.0


def _python_blocks(markdown: str) -> list[str]:
    """The fenced ```python blocks that start at the beginning of a line (indented ones are excerpts)."""
    blocks, current = [], None
    for line in markdown.splitlines():
        if current is None and line == "```python":
            current = []
        elif current is not None and line == "```":
            blocks.append("\n".join(current))
            current = None
        elif current is not None:
            current.append(line)
    return blocks


def test_usage_doc_route_2_runs_as_written():
    """Route 2 of docs/usage.md, its code blocks executed in order in a fresh namespace, closes the loop."""
    doc = USAGE_MD.read_text()
    route_2 = doc[doc.index("## Route 2") : doc.index("## Pitfalls")]
    code = "\n\n".join(_python_blocks(route_2))
    namespace = {"urdf": str(URDF_DIR / URDF_7), "q0": np.asarray(Q0_7)}
    exec(compile(code, str(USAGE_MD), "exec"), namespace)
    simulator, r_log = namespace["simulator"], namespace["r_log"]
    assert simulator.get_context().get_time() == pytest.approx(HAND_WIRED_S)
    _r_decays({"r": r_log.FindLog(simulator.get_context()).data().T}, factor=2e-2)
