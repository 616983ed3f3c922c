"""``AddVisionAdmittanceControl``: the paper's Fig. 2 added and wired around any arm, in one call.

The one wiring of the package: :func:`drake_vsadmit.station.diagram.build_diagram` (plant and surface + this call +
loggers), the reuse tests and docs/usage.md all use it.  In the style of Drake's ``AddToBuilder`` helpers it
takes the builder, the simulated plant with the frames it needs, the controller's own model of the arm and the
parameters (a :class:`~drake_vsadmit.config.Config`: its ``camera``, ``force_sensor``, ``trajectory``,
``admittance``, ``auxiliary_dynamics``, controller section, ``control``, ``saturation`` and ``seed``; the
``robot``, ``surface`` and ``simulation`` sections are the caller's), adds

    DesiredTrajectory, CameraFeatureSensor (or, with ``camera.mode: rendered``, the rendered camera of
    :mod:`drake_vsadmit.station.rendered_camera`: markers, renderer, RgbdSensor, FeatureDetector), ForceSensor,
    VisionAdmittanceReference, [AuxiliaryDynamics], the controller (by name, :mod:`drake_vsadmit.station.registry`),
    TorqueSaturation

connects them to each other and to the plant (sensors from the plant's output ports, the saturated torque
to the arm's actuation input) and returns a :class:`VisionAdmittanceControl` with the systems and the ports
a user logs or connects.  The controller's inputs are connected by port name: whatever a controller declares
(``s_r`` or ``s_d``, ``xi1`` ... when it has the auxiliary dynamics) is fed from the block that produces it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, Joint, ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder, InputPort, LeafSystem, OutputPort

from drake_vsadmit.config import Config
from drake_vsadmit.model.faults import CameraFaults, ForceFaults
from drake_vsadmit.model.robot import ArmModel, intrinsics_of
from drake_vsadmit.station.registry import build_controller
from drake_vsadmit.station.rendered_camera import AddRenderedFeatureCamera, RenderedCameraParams, RenderedFeatureCamera
from drake_vsadmit.systems import (
    AuxiliaryDynamics,
    CameraFeatureSensor,
    DesiredTrajectory,
    ForceSensor,
    TorqueSaturation,
    VisionAdmittanceReference,
)

#: Logged signal (a key of drake_vsadmit.running.signals.SIGNALS) -> (system attribute, output port); the plant's
#: state and the kinematic signals are the caller's.
SIGNAL_SOURCES: dict[str, tuple[str, str]] = {
    "tau_cmd": ("controller", "tau"),
    "tau_applied": ("torque_saturation", "tau_applied"),
    "s": ("camera", "s"),
    "s_true": ("camera", "s_true"),
    "Z": ("camera", "Z"),
    "s_d": ("desired_trajectory", "s_d"),
    "s_r": ("reference", "s_r"),
    "F_n": ("force_sensor", "F_n"),
    "F_meas": ("force_sensor", "F_meas"),
    "F_t": ("force_sensor", "F_t"),
    "force_valid": ("force_sensor", "force_valid"),
    "F_d": ("desired_trajectory", "F_d"),
    "p_d": ("desired_trajectory", "p_d"),
    "p_r": ("reference", "p_r"),
    "k": ("controller", "k"),
    "r": ("controller", "r"),
    "e_c": ("controller", "e_c"),
    "xi": ("auxiliary_dynamics", "xi"),
    "valid": ("camera", "valid"),
    "feature_age_s": ("camera", "frame_time_s"),  # logged as the frame time; the age is t - it (signals.py)
}


@dataclass
class VisionAdmittanceControl:
    """The blocks that :func:`AddVisionAdmittanceControl` added (already connected), and their ports."""

    desired_trajectory: DesiredTrajectory
    #: The feature source: the analytic CameraFeatureSensor, or the rendered camera's FeatureDetector.
    camera: LeafSystem
    force_sensor: ForceSensor
    reference: VisionAdmittanceReference
    auxiliary_dynamics: AuxiliaryDynamics | None
    controller: LeafSystem
    torque_saturation: TorqueSaturation
    #: The controller's own model of the arm (its M̂, J_s, ...), separate from the simulated plant.
    model: ArmModel
    #: With ``camera.mode: rendered``: the renderer, RgbdSensor and detector (their images for videos).
    rendered_camera: RenderedFeatureCamera | None = None

    @property
    def systems(self) -> dict[str, LeafSystem]:
        """The blocks by their names in the diagram (the names the system diagrams show)."""
        blocks = (
            self.desired_trajectory,
            self.camera,
            self.force_sensor,
            self.reference,
            self.auxiliary_dynamics,
            self.controller,
            self.torque_saturation,
        )
        return {s.get_name(): s for s in blocks if s is not None}

    def signal_ports(self) -> dict[str, OutputPort]:
        """The output port of every logged signal these blocks produce (see drake_vsadmit.running.signals)."""
        ports: dict[str, OutputPort] = {}
        for key, (attribute, port_name) in SIGNAL_SOURCES.items():
            system = getattr(self, attribute)
            if system is not None and system.HasOutputPort(port_name):
                ports[key] = system.GetOutputPort(port_name)
        return ports

    def tau_applied_output_port(self) -> OutputPort:
        """The saturated (and disturbed) torque, connected to the arm's actuation input unless told not to."""
        return self.torque_saturation.GetOutputPort("tau_applied")


def _add(builder: DiagramBuilder, name: str, system: LeafSystem) -> LeafSystem:
    system.set_name(name)
    return builder.AddSystem(system)


def AddVisionAdmittanceControl(
    builder: DiagramBuilder,
    *,
    plant: MultibodyPlant,
    arm: ModelInstanceIndex,
    camera_frame: Frame,
    tool_frame: Frame,
    force_sensor_joint: Joint,
    controller_model: ArmModel,
    config: Config,
    n_W: np.ndarray = (0.0, 0.0, 1.0),
    q0_rad: np.ndarray | None = None,
    connect_actuation: bool = True,
    scene_graph: SceneGraph | None = None,
) -> VisionAdmittanceControl:
    """Add the paper's control blocks for the arm ``arm`` of the finalized, continuous ``plant`` in ``builder``.

    Args:
        camera_frame: the eye-in-hand camera's optical frame (+z forward, +x right, +y down) on the arm.
        tool_frame: the tool-tip (contact point) frame whose path the task prescribes.
        force_sensor_joint: the weld between flange and tool whose reaction force the wrist sensor reads; its
            child body is the tool, whose weight and inertia the sensor removes.
        controller_model: the controller's own model of the arm (e.g. ``ArmModel.from_config(config)``); its
            frames must be the same as camera_frame and tool_frame of the simulated arm.
        config: the parameters (see the module docstring); ``config.controller`` names the controller.
        n_W: the surface's outward normal in world.
        q0_rad: the joint positions whose tool orientation and camera mount the task holds
            (docs/modelling.md, 'Orientation'); default ``config.robot.q0_rad``.
        connect_actuation: connect the saturated torque to the arm's actuation input port.
        scene_graph: the plant's SceneGraph; needed for ``camera.mode: rendered`` (the camera renders it).
    """
    config.validate()
    n_W = np.asarray(n_W, dtype=float)
    n_W = n_W / np.linalg.norm(n_W)
    T = config.control.period_s
    p_WA = np.asarray(config.camera.features_W_m, dtype=float)
    intrinsics = controller_model.intrinsics
    if intrinsics != intrinsics_of(config):
        raise ValueError(
            f"AddVisionAdmittanceControl: the controller model's camera {intrinsics} is not the configuration's "
            f"{intrinsics_of(config)} (build the model with drake_vsadmit.model.robot.intrinsics_of(config))"
        )
    R_WT, X_TC = controller_model.task_geometry(config.robot.q0_rad if q0_rad is None else q0_rad)

    desired = _add(
        builder,
        "desired_trajectory",
        DesiredTrajectory(cfg=config.trajectory, R_WT=R_WT, X_TC=X_TC, p_WA=p_WA, intrinsics=intrinsics),
    )
    cam = config.camera
    rendered = None
    if cam.mode == "rendered":
        f = config.faults
        if cam.latency_s or f.camera_drop_probability or f.camera_outages_s or f.occlusions:
            raise ValueError(
                "AddVisionAdmittanceControl: camera.latency_s and the camera faults are not (yet) modelled for the "
                "rendered camera; use camera.mode: analytic for them"
            )
        if scene_graph is None:
            raise ValueError("AddVisionAdmittanceControl: camera.mode 'rendered' needs the plant's scene_graph")
        rendered = AddRenderedFeatureCamera(
            builder,
            plant=plant,
            scene_graph=scene_graph,
            camera_frame=camera_frame,
            p_WA=p_WA,
            intrinsics=intrinsics,
            params=RenderedCameraParams(
                period_s=cam.sample_period_s, marker_radius_m=cam.marker_radius_m, depth_source=cam.depth_source
            ),
        )
        camera = rendered.detector
        camera.set_name("camera_feature_detector")
    else:
        camera = _add(
            builder,
            "camera_feature_sensor",
            CameraFeatureSensor(
                body_index=int(camera_frame.body().index()),
                X_BC=camera_frame.GetFixedPoseInBodyFrame(),
                p_WA=p_WA,
                intrinsics=intrinsics,
                period_s=cam.sample_period_s,
                noise_std_px=cam.pixel_noise_std_px,
                seed=config.seed,
                latency_s=cam.latency_s,
                delivery_period_s=config.control.period_s,
                faults=CameraFaults(
                    drop_probability=config.faults.camera_drop_probability,
                    outages_s=tuple(tuple(w) for w in config.faults.camera_outages_s),
                    occlusions=tuple(tuple(w) for w in config.faults.occlusions),
                ),
            ),
        )
    tool = force_sensor_joint.child_body()
    tool_inertia = tool.default_spatial_inertia()
    force = _add(
        builder,
        "force_sensor",
        ForceSensor(
            joint_index=int(force_sensor_joint.index()),
            tool_body_index=int(tool.index()),
            tool_mass_kg=float(tool_inertia.get_mass()),
            p_TTcm_T=np.array(tool_inertia.get_com()),
            n_W=n_W,
            period_s=config.force_sensor.sample_period_s,
            noise_std_N=config.force_sensor.noise_std_N,
            seed=config.seed,
            faults=ForceFaults(
                bias_N=config.faults.force_bias_N,
                drift_N_per_s=config.faults.force_drift_N_per_s,
                dropouts_s=tuple(tuple(w) for w in config.faults.force_dropouts_s),
            ),
        ),
    )
    a = config.admittance
    reference = _add(
        builder,
        "vision_admittance_reference",
        VisionAdmittanceReference(
            stiffness_N_per_m=config.admittance_stiffness_N_per_m(),
            damping_N_s_per_m=a.damping_N_s_per_m,
            inertia_kg=a.inertia_kg,
            k_p=a.k_p,
            k_j=a.k_j,
            R_WT=R_WT,
            X_TC=X_TC,
            p_WA=p_WA,
            intrinsics=intrinsics,
            n_W=n_W,
            period_s=a.sample_period_s,
            mapping=a.feature_mapping,
        ),
    )
    controller = _add(builder, "controller", build_controller(config, controller_model, n_W))
    n = controller_model.num_joints
    sat = config.saturation
    saturation = _add(
        builder,
        "torque_saturation",
        TorqueSaturation(
            tau_min=np.asarray(sat.tau_min_Nm) if sat.enabled else np.full(n, -np.inf),
            tau_max=np.asarray(sat.tau_max_Nm) if sat.enabled else np.full(n, np.inf),
            disturbance_fraction=sat.disturbance_fraction,
            period_s=T,
            seed=config.seed,
            joint_torque_scale=config.faults.joint_torque_scale or None,
        ),
    )
    adm = None
    if controller.HasInputPort("xi1"):
        ad = config.auxiliary_dynamics
        adm = _add(builder, "auxiliary_dynamics", AuxiliaryDynamics(h1=ad.h1, h2=ad.h2, num_joints=n, period_s=T))

    connect = builder.Connect
    if rendered is None:  # the rendered camera's detector is connected by AddRenderedFeatureCamera
        connect(plant.get_body_poses_output_port(), camera.GetInputPort("body_poses"))
    connect(plant.get_reaction_forces_output_port(), force.GetInputPort("reaction_forces"))
    connect(plant.get_body_poses_output_port(), force.GetInputPort("body_poses"))
    connect(plant.get_body_spatial_velocities_output_port(), force.GetInputPort("body_spatial_velocities"))
    connect(plant.get_body_spatial_accelerations_output_port(), force.GetInputPort("body_spatial_accelerations"))
    for name in ("p_d", "p_d_dot", "p_d_ddot", "F_d"):
        connect(desired.GetOutputPort(name), reference.GetInputPort(name))
    connect(force.GetOutputPort("F_meas"), reference.GetInputPort("F_meas"))
    # The controller's inputs, by name, from whichever block produces a signal of that name.
    producers: list[LeafSystem] = [camera, force, reference, desired] + ([adm] if adm is not None else [])
    for i in range(controller.num_input_ports()):
        port: InputPort = controller.get_input_port(i)
        name = port.get_name()
        if name == "state":
            connect(plant.get_state_output_port(arm), port)
            continue
        sources = [p for p in producers if p.HasOutputPort(name)]
        if len(sources) != 1:
            raise ValueError(
                f"controller {config.controller!r}: input port {name!r} has {len(sources)} producers among "
                f"{[p.get_name() for p in producers]}; it needs exactly one"
            )
        connect(sources[0].GetOutputPort(name), port)
    connect(controller.GetOutputPort("tau"), saturation.GetInputPort("tau"))
    if adm is not None:
        connect(saturation.GetOutputPort("delta_tau"), adm.GetInputPort("delta_tau"))
        connect(controller.GetOutputPort("feature_accel_map"), adm.GetInputPort("feature_accel_map"))
    if connect_actuation:
        connect(saturation.GetOutputPort("tau_applied"), plant.get_actuation_input_port(arm))
    return VisionAdmittanceControl(
        desired_trajectory=desired,
        camera=camera,
        rendered_camera=rendered,
        force_sensor=force,
        reference=reference,
        auxiliary_dynamics=adm,
        controller=controller,
        torque_saturation=saturation,
        model=controller_model,
    )
