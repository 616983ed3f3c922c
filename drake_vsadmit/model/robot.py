"""The arm and the compliant surface in a MultibodyPlant, and the controller's own model of the arm.

``add_robot_and_surface`` builds what is simulated: a continuous (time_step = 0) plant with point contact
between the tool ball and a box patch whose top is the contact plane.  ``ArmModel`` is the separate plant
copy a controller uses for M, C q̇, g, Jacobians and the feature Jacobian J_s, so that a perturbed model
(Case 3, eq. 54) never touches the simulated plant.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, ProximityProperties, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    ContactModel,
    CoulombFriction,
    MultibodyPlant,
)
from pydrake.multibody.tree import Frame, JacobianWrtVariable, ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder

from drake_vsadmit.config import SURFACE_NORMAL_W, Config, ConfigError, RobotConfig, SurfaceConfig
from drake_vsadmit.files import resources
from drake_vsadmit.geometry.camera import PinholeIntrinsics
from drake_vsadmit.model import kernels
from drake_vsadmit.model.laws import FeatureDynamics

#: The shipped URDF folder (the repository's ``urdf/``; in a wheel install, its package data).
URDF_DIR = resources.urdf_dir()


def resolve_urdf(path: str) -> Path:
    """A URDF path from the configuration: absolute, or relative to the repository's ``urdf/`` folder."""
    p = Path(path)
    if p.is_file():
        return p.resolve()
    try:
        return resources.urdf_path(path).resolve()
    except (FileNotFoundError, ValueError) as e:
        raise ConfigError(f"robot.urdf = {path!r}: no such file (looked at {p} and {URDF_DIR / p}): {e}") from e


class _JointLimitWarningFilter(logging.Filter):
    """Drops Drake's warning that a continuous plant ignores URDF joint limits."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "does not handle joint limits for continuous models" not in record.getMessage()


def quiet_joint_limit_warning() -> None:
    """Filter Drake's warning (when a continuous plant is first used) that it ignores URDF joint limits.

    We know: the limits document the real arm's range, and drake_vsadmit.analysis.metrics.joint_limit_margin_rad checks
    every run against them.  That one message, and only it, is filtered, and only once a plant of ours is built
    (importing the package leaves Drake's logger alone).
    """
    logger = logging.getLogger("drake")
    if not any(isinstance(f, _JointLimitWarningFilter) for f in logger.filters):
        logger.addFilter(_JointLimitWarningFilter())


def add_arm(plant: MultibodyPlant, cfg: RobotConfig) -> ModelInstanceIndex:
    """Parse the arm's URDF into ``plant`` and weld its base frame to the world."""
    quiet_joint_limit_warning()
    path = resolve_urdf(cfg.urdf)
    try:
        instances = Parser(plant).AddModels(str(path))
    except RuntimeError as e:  # Drake's parser: malformed XML, missing mesh, unknown element, ...
        first = (str(e).strip().splitlines() or [""])[0]
        where = f"invalid configuration: robot.urdf = {cfg.urdf!r}"
        raise ConfigError(f"{where}: Drake cannot parse {path}: {first}") from None
    if len(instances) != 1:
        where = f"invalid configuration: robot.urdf = {cfg.urdf!r}"
        raise ConfigError(f"{where}: {len(instances)} models; allowed: a URDF of one arm")
    (instance,) = instances
    for field_name, name in (
        ("robot.base_frame", cfg.base_frame),
        ("robot.tool_tip_frame", cfg.tool_tip_frame),
        ("robot.camera_frame", cfg.camera_frame),
    ):
        if not plant.HasFrameNamed(name, instance):
            raise ConfigError(
                f"invalid configuration: {field_name} = {name!r}; the URDF {cfg.urdf} has no such frame"
            )
    if not plant.HasJointNamed(cfg.force_sensor_joint, instance):
        raise ConfigError(
            f"invalid configuration: robot.force_sensor_joint = {cfg.force_sensor_joint!r}; the URDF {cfg.urdf} has "
            "no such joint (allowed: the fixed joint between flange and tool)"
        )
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(cfg.base_frame, instance))
    return instance


def check_joint_count(plant: MultibodyPlant, cfg: RobotConfig) -> None:
    """ConfigError unless robot.q0_rad has one entry per joint (each with an actuator), within the URDF's limits."""
    if plant.num_positions() != len(cfg.q0_rad) or plant.num_actuators() != plant.num_velocities():
        raise ConfigError(
            f"invalid configuration: robot.q0_rad has {len(cfg.q0_rad)} entries but the arm has "
            f"{plant.num_positions()} positions and {plant.num_actuators()} actuators for {plant.num_velocities()} "
            "velocities (each joint needs one actuator)"
        )
    # The plant does not enforce the URDF's limits; a start outside them is an arm the URDF says cannot be there.
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    for i, q in enumerate(cfg.q0_rad):
        if not lower[i] <= q <= upper[i]:
            raise ConfigError(
                f"invalid configuration: robot.q0_rad[{i}] = {q!r}; allowed: within the URDF's joint limits "
                f"[{lower[i]:.4g}, {upper[i]:.4g}] rad"
            )


@dataclass(frozen=True)
class RobotHandles:
    """What the builder needs to know of the simulated plant."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    arm: ModelInstanceIndex
    tool_tip_frame: Frame
    camera_frame: Frame
    force_sensor_joint_index: int
    #: Tool body carried by the force sensor weld and its mass properties (for payload compensation).
    tool_body_index: int
    tool_mass_kg: float
    p_BoBcm_B: np.ndarray
    #: The surface's outward normal in world (the plane's +z).
    n_W: np.ndarray
    plane_height_m: float


def _tool_contact_properties(plant: MultibodyPlant, scene_graph: SceneGraph, body) -> tuple[float, float, float]:
    inspector = scene_graph.model_inspector()
    ids = plant.GetCollisionGeometriesForBody(body)
    if len(ids) != 1:
        raise ConfigError(f"the tool body {body.name()!r} must have exactly one collision geometry, has {len(ids)}")
    props = inspector.GetProximityProperties(ids[0])
    try:
        k = props.GetProperty("material", "point_contact_stiffness")
        d = props.GetProperty("material", "hunt_crossley_dissipation")
        mu = props.GetProperty("material", "coulomb_friction")
    except RuntimeError as e:
        raise ConfigError(
            f"the tool's collision geometry must set drake:point_contact_stiffness, "
            f"drake:hunt_crossley_dissipation and drake:mu_static/mu_dynamic explicitly (Drake would fill them from "
            f"defaults): {e}"
        ) from e
    if mu.static_friction() != mu.dynamic_friction():
        raise ConfigError("the tool's collision geometry must have drake:mu_static = drake:mu_dynamic")
    return float(k), float(d), float(mu.dynamic_friction())


def surface_material(cfg: SurfaceConfig, k_tool: float, d_tool: float) -> tuple[float, float]:
    """Stiffness and Hunt-Crossley dissipation of the surface geometry such that, combined with the tool's
    (Drake: k = k1 k2 / (k1 + k2), d = (k2 d1 + k1 d2) / (k1 + k2)), the contact has K_e and
    d = D_e / F_ref."""
    K_e = cfg.stiffness_N_per_m
    if not K_e < k_tool:
        raise ConfigError(
            f"surface.stiffness_N_per_m = {K_e} must be below the tool ball's stiffness {k_tool} N/m: the two "
            "combine in series"
        )
    k_s = K_e * k_tool / (k_tool - K_e)
    d = cfg.damping_N_s_per_m / cfg.damping_reference_force_N
    d_s = (d * (k_tool + k_s) - k_s * d_tool) / k_tool
    if d_s < 0:
        raise ConfigError(
            f"surface damping {cfg.damping_N_s_per_m} N s/m is below what the tool's own dissipation "
            f"{d_tool} s/m already gives; lower the tool's drake:hunt_crossley_dissipation"
        )
    return k_s, d_s


#: The tool ball's Coulomb coefficients in the shipped URDFs (static and dynamic); the surface's are chosen so
#: that the pair has surface.friction (surface_friction).
TOOL_FRICTION = 1.0


def surface_friction(cfg: SurfaceConfig, mu_tool: float = TOOL_FRICTION) -> CoulombFriction:
    """The surface geometry's Coulomb coefficients such that, combined with the tool's mu_tool (Drake, for static
    and dynamic alike: mu = 2 mu1 mu2 / (mu1 + mu2)), the contact has dynamic mu = surface.friction and static
    mu = surface.friction * surface.static_friction_ratio."""
    wanted = (cfg.friction * cfg.static_friction_ratio, cfg.friction)
    if not all(mu < 2.0 * mu_tool for mu in wanted):
        raise ConfigError(
            f"invalid configuration: surface.friction = {cfg.friction} (static {wanted[0]:g}) is not below twice the "
            f"tool's friction {mu_tool:g}, the most the pair can have"
        )
    static, dynamic = (mu * mu_tool / (2.0 * mu_tool - mu) for mu in wanted)
    return CoulombFriction(static, dynamic)


def add_surface(
    plant: MultibodyPlant, cfg: SurfaceConfig, k_tool: float, d_tool: float, mu_tool: float = TOOL_FRICTION
) -> None:
    """Register the box patch (top face = contact plane) on the world body, collision and visual."""
    k_s, d_s = surface_material(cfg, k_tool, d_tool)
    size = np.asarray(cfg.size_m)
    top = np.asarray(cfg.top_center_W_m)
    X_WB = RigidTransform(top - np.array([0.0, 0.0, size[2] / 2]))
    box = Box(*size)
    props = ProximityProperties()
    props.AddProperty("material", "point_contact_stiffness", k_s)
    props.AddProperty("material", "hunt_crossley_dissipation", d_s)
    props.AddProperty("material", "coulomb_friction", surface_friction(cfg, mu_tool))
    world = plant.world_body()
    plant.RegisterCollisionGeometry(world, X_WB, box, "surface", props)
    plant.RegisterVisualGeometry(world, X_WB, box, "surface_visual", np.array([0.3, 0.6, 0.9, 0.6]))


def add_robot_and_surface(builder: DiagramBuilder, config: Config) -> RobotHandles:
    """The simulated world: continuous plant (time_step = 0), point contact, arm, surface; finalized."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    plant.set_name("plant")
    plant.set_contact_model(ContactModel.kPoint)
    arm = add_arm(plant, config.robot)
    rc = config.robot
    joint = plant.GetJointByName(rc.force_sensor_joint, arm)
    tool = joint.child_body()
    k_tool, d_tool, mu_tool = _tool_contact_properties(plant, scene_graph, tool)
    add_surface(plant, config.surface, k_tool, d_tool, mu_tool)
    # The regularised Coulomb friction of a continuous plant: a contact slides below this speed only by creep.
    plant.set_stiction_tolerance(config.surface.stiction_tolerance_m_per_s)
    plant.Finalize()
    check_joint_count(plant, rc)
    spatial_inertia = tool.default_spatial_inertia()
    return RobotHandles(
        plant=plant,
        scene_graph=scene_graph,
        arm=arm,
        tool_tip_frame=plant.GetFrameByName(rc.tool_tip_frame, arm),
        camera_frame=plant.GetFrameByName(rc.camera_frame, arm),
        force_sensor_joint_index=int(joint.index()),
        tool_body_index=int(tool.index()),
        tool_mass_kg=float(spatial_inertia.get_mass()),
        p_BoBcm_B=np.array(spatial_inertia.get_com()),
        n_W=np.array(SURFACE_NORMAL_W),
        plane_height_m=float(config.surface.top_center_W_m[2]),
    )


# ----------------------------------------------------------------------------------------------------------
# The controller's model


class ArmModel:
    """A controller's own model of an arm: a private MultibodyPlant and context.

    Works for any arm with one actuated 1-DOF joint per velocity: nothing here assumes the SD7, its
    joint count or its frame names.  ``inertia_uncertainty`` = delta gives M_hat = M + delta diag(M)
    (eq. 54).
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        camera_frame: str,
        contact_frame: str,
        intrinsics: PinholeIntrinsics,
        inertia_uncertainty: float = 0.0,
    ):
        if not plant.is_finalized():
            raise ValueError("ArmModel needs a finalized plant")
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        self.camera_frame = plant.GetFrameByName(camera_frame)
        self.contact_frame = plant.GetFrameByName(contact_frame)
        self.intrinsics = intrinsics
        self.inertia_uncertainty = float(inertia_uncertainty)
        self.num_joints = plant.num_velocities()
        self._zero3 = np.zeros(3)
        self._world = plant.world_frame()
        self._focal = (intrinsics.focal_length_px, intrinsics.cx_px, intrinsics.cy_px)
        self._J_C = np.empty((6, self.num_joints), order="F")  # feature_kinematics' scratch (column-major)

    @classmethod
    def from_config(cls, config: Config, inertia_uncertainty: float | None = None) -> ArmModel:
        plant = MultibodyPlant(0.0)
        add_arm(plant, config.robot)
        plant.Finalize()
        check_joint_count(plant, config.robot)
        delta = config.control.inertia_uncertainty if inertia_uncertainty is None else inertia_uncertainty
        return cls(plant, config.robot.camera_frame, config.robot.tool_tip_frame, intrinsics_of(config), delta)

    def set_state(self, q: np.ndarray, v: np.ndarray) -> None:
        # Drake aborts (SystemExit) on non-finite positions; raise an ordinary error that says what was wrong.
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise RuntimeError(f"ArmModel: non-finite joint state q = {q}, v = {v}")
        self.plant.SetPositions(self.context, q)
        self.plant.SetVelocities(self.context, v)

    def gravity_compensation(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, v) v - g(q) [Nm]: the torque that holds the arm's motion unaccelerated (controllers' start-up)."""
        self.set_state(q, v)
        return self.plant.CalcBiasTerm(self.context) - self.plant.CalcGravityGeneralizedForces(self.context)

    def task_geometry(self, q0: np.ndarray) -> tuple[np.ndarray, RigidTransform]:
        """R_WT: the tool (contact-frame) orientation at q0, held along the task (docs/modelling.md, 'Orientation'),
        and X_TC: the camera pose in the tool frame, by this model's kinematics.  Leaves the model's state at
        (q0, 0)."""
        q0 = np.asarray(q0, dtype=float)
        self.set_state(q0, np.zeros(self.plant.num_velocities()))
        X_WT = self.contact_frame.CalcPoseInWorld(self.context)
        X_WC = self.camera_frame.CalcPoseInWorld(self.context)
        return X_WT.rotation().matrix(), X_WT.inverse() @ X_WC

    def mass_matrix(self) -> np.ndarray:
        M = self.plant.CalcMassMatrix(self.context)
        if self.inertia_uncertainty != 0.0:
            M = M + self.inertia_uncertainty * np.diag(np.diag(M))
        return M

    def camera_jacobian(self) -> np.ndarray:
        """6 x n Jacobian of the camera twist [v_C; w_C] in the camera frame (VS ordering)."""
        W = self.plant.world_frame()
        J = self.plant.CalcJacobianSpatialVelocity(
            self.context, JacobianWrtVariable.kV, self.camera_frame, self._zero3, W, self.camera_frame
        )
        return np.vstack((J[3:], J[:3]))

    def tool_jacobian(self) -> np.ndarray:
        """6 x n spatial Jacobian of the contact frame, rows [translational; rotational], in world, at the
        state last set."""
        W = self.plant.world_frame()
        J = self.plant.CalcJacobianSpatialVelocity(
            self.context, JacobianWrtVariable.kV, self.contact_frame, self._zero3, W, W
        )
        return np.vstack((J[3:], J[:3]))

    def tip_kinematics(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """p_WTip [m, world] and the tip's 3 x n translational Jacobian J_tip (world) at (q, v): what the
        friction compensation needs (the same J_tip as :meth:`evaluate`'s)."""
        self.set_state(q, v)
        W = self._world
        p = self.contact_frame.CalcPoseInWorld(self.context).translation()
        J = self.plant.CalcJacobianTranslationalVelocity(
            self.context, JacobianWrtVariable.kV, self.contact_frame, self._zero3, W, W
        )
        return p, J

    def evaluate(self, q: np.ndarray, v: np.ndarray, s: np.ndarray, Z: np.ndarray) -> FeatureDynamics:
        """Dynamics and feature kinematics at (q, v) with measured features s (px) and depths Z (m), in new arrays.

        J_s = L_s(s, Z) J_C(q) (eq. 7); J̇_s q̇ comes from the camera's bias acceleration (q̈ = 0) pushed
        through the second derivative of the projection, with the points reconstructed from (s, Z)
        (``kernels.feature_kinematics``).
        """
        x = np.concatenate((np.asarray(q, dtype=float), np.asarray(v, dtype=float)))
        # Drake aborts (SystemExit) on non-finite positions; raise an ordinary error that says what was wrong.
        if not kernels.all_finite(x):
            n = self.num_joints
            raise RuntimeError(f"ArmModel: non-finite joint state q = {x[:n]}, v = {x[n:]}")
        s, Z = np.ascontiguousarray(s, dtype=float), np.ascontiguousarray(Z, dtype=float)
        plant, ctx, W, C = self.plant, self.context, self._world, self.camera_frame
        plant.SetPositionsAndVelocities(ctx, x)
        m, n = len(s), self.num_joints
        J_s, s_dot, Jdot_s_v = np.empty((m, n)), np.empty(m), np.empty(m)
        kV = JacobianWrtVariable.kV
        J_WC = plant.CalcJacobianSpatialVelocity(ctx, kV, C, self._zero3, W, C)
        A = plant.CalcBiasSpatialAcceleration(ctx, kV, C, self._zero3, W, C).get_coeffs()
        kernels.feature_kinematics(J_WC, x[n:], s, Z, A, *self._focal, self._J_C, J_s, s_dot, Jdot_s_v)
        return FeatureDynamics(
            M=self.mass_matrix(),
            Cv=plant.CalcBiasTerm(ctx),
            tau_g=plant.CalcGravityGeneralizedForces(ctx),
            J_s=J_s,
            Jdot_s_v=Jdot_s_v,
            J_tip=plant.CalcJacobianTranslationalVelocity(ctx, kV, self.contact_frame, self._zero3, W, W),
            s_dot=s_dot,
        )


def intrinsics_of(config: Config) -> PinholeIntrinsics:
    c = config.camera
    return PinholeIntrinsics(
        focal_length_px=c.focal_length_px,
        cx_px=c.principal_point_px[0],
        cy_px=c.principal_point_px[1],
        width_px=int(c.image_size_px[0]),
        height_px=int(c.image_size_px[1]),
    )


def nominal_task_geometry(config: Config) -> tuple[np.ndarray, RigidTransform]:
    """R_WT: the tool orientation held along the task (that of q(0), docs/modelling.md, 'Orientation'), and X_TC:
    the camera pose in the tool-tip frame, both from the arm model at q(0)."""
    return ArmModel.from_config(config).task_geometry(config.robot.q0_rad)
