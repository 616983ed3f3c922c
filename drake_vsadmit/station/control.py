"""``AddVisionAdmittanceControl``: the control half of Fig. 2, added and wired to the cell's ports in one call.

The controller side of the boundary of :mod:`drake_vsadmit.station.cell`: in the style of Drake's ``AddToBuilder``
helpers it takes the builder, the cell's :class:`~drake_vsadmit.station.cell.Measurements` (output ports: the arm's
state, the wrist sensor's normal force, the features with their validity and frame time), the controller's own
model of the arm and the parameters (a :class:`~drake_vsadmit.config.Config`: its ``trajectory``,
``admittance``, ``auxiliary_dynamics``, controller section, ``control``, ``saturation`` and ``seed``), adds

    DesiredTrajectory, VisionAdmittanceReference, [AuxiliaryDynamics], the controller (by name,
    :mod:`drake_vsadmit.station.registry`), [FrictionCompensation, with ``control.friction_compensation`` other
    than the paper's ``none``], TorqueSaturation

connects them to each other and to the measurements, and returns a :class:`VisionAdmittanceControl` whose
``tau_applied_output_port()`` the caller connects to the cell's torque input.  The measurements come from the
simulated sensors in one process (:func:`drake_vsadmit.station.diagram.build_diagram`) or from the LCM receivers
of :mod:`drake_vsadmit.station.lcm`: the blocks and their wiring are the same.  The controller's inputs are
connected by port name: whatever a controller declares (``s_r`` or ``s_d``, ``xi1`` ... when it has the
auxiliary dynamics) is fed from the block that produces it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder, InputPort, LeafSystem, OutputPort

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel, intrinsics_of
from drake_vsadmit.station.cell import Measurements
from drake_vsadmit.station.registry import build_controller
from drake_vsadmit.systems import (
    AuxiliaryDynamics,
    DesiredTrajectory,
    FrictionCompensation,
    GravityOffset,
    TorqueSaturation,
    VisionAdmittanceReference,
)

#: Logged signal (a key of drake_vsadmit.running.signals.SIGNALS) -> (system attribute, output port); the
#: cell's signals are in drake_vsadmit.station.cell.CELL_SIGNAL_SOURCES.
CONTROL_SIGNAL_SOURCES: dict[str, tuple[str, str]] = {
    "tau_cmd": ("controller", "tau"),
    "tau_applied": ("torque_saturation", "tau_applied"),
    "s_d": ("desired_trajectory", "s_d"),
    "s_r": ("reference", "s_r"),
    "F_d": ("desired_trajectory", "F_d"),
    "p_d": ("desired_trajectory", "p_d"),
    "p_r": ("reference", "p_r"),
    "k": ("controller", "k"),
    "r": ("controller", "r"),
    "e_c": ("controller", "e_c"),
    "xi": ("auxiliary_dynamics", "xi"),
}


@dataclass
class VisionAdmittanceControl:
    """The blocks that :func:`AddVisionAdmittanceControl` added (already connected), and their ports."""

    desired_trajectory: DesiredTrajectory
    reference: VisionAdmittanceReference
    auxiliary_dynamics: AuxiliaryDynamics | None
    controller: LeafSystem
    torque_saturation: TorqueSaturation
    #: The controller's own model of the arm (its M̂, J_s, ...), separate from the simulated plant.
    model: ArmModel
    #: With ``robot.driver_adds_gravity``: τ - g(q) of the model, what the boundary carries.
    gravity_offset: GravityOffset | None = None
    #: With ``control.friction_compensation`` other than ``none``: the block between controller and saturation.
    friction_compensation: FrictionCompensation | None = None

    @property
    def systems(self) -> dict[str, LeafSystem]:
        """The blocks by their names in the diagram (the names the system diagrams show)."""
        blocks = (
            self.desired_trajectory,
            self.reference,
            self.auxiliary_dynamics,
            self.controller,
            self.friction_compensation,
            self.torque_saturation,
            self.gravity_offset,
        )
        return {s.get_name(): s for s in blocks if s is not None}

    def signal_ports(self) -> dict[str, OutputPort]:
        """The output port of every logged signal these blocks produce (see drake_vsadmit.running.signals)."""
        ports: dict[str, OutputPort] = {}
        for key, (attribute, port_name) in CONTROL_SIGNAL_SOURCES.items():
            system = getattr(self, attribute)
            if system is not None and system.HasOutputPort(port_name):
                ports[key] = system.GetOutputPort(port_name)
        if self.friction_compensation is not None:  # tau_cmd is what the saturation gets: the compensated torque
            ports["tau_cmd"] = self.friction_compensation.GetOutputPort("tau")
        return ports

    def tau_applied_output_port(self) -> OutputPort:
        """The boundary's ``tau``, for the cell's torque input: the saturated (and disturbed) torque, less g(q)
        of the model when the arm's driver adds gravity itself (``robot.driver_adds_gravity``)."""
        if self.gravity_offset is not None:
            return self.gravity_offset.GetOutputPort("tau")
        return self.torque_saturation.GetOutputPort("tau_applied")


def _add(builder: DiagramBuilder, name: str, system: LeafSystem) -> LeafSystem:
    system.set_name(name)
    return builder.AddSystem(system)


def add_desired_trajectory(
    builder: DiagramBuilder, *, model: ArmModel, config: Config, q0_rad: np.ndarray
) -> DesiredTrajectory:
    """The task (eqs. 52-53) with the tool orientation and camera mount of ``model`` at ``q0_rad``; the cell
    process adds it too, for the metrics of its run folder."""
    R_WT, X_TC = model.task_geometry(q0_rad)
    p_WA = np.asarray(config.camera.features_W_m, dtype=float)
    system = DesiredTrajectory(cfg=config.trajectory, R_WT=R_WT, X_TC=X_TC, p_WA=p_WA, intrinsics=model.intrinsics)
    return _add(builder, "desired_trajectory", system)


def _add_blocks(
    builder: DiagramBuilder, *, controller_model: ArmModel, config: Config, n_W: np.ndarray, q0_rad: np.ndarray
) -> VisionAdmittanceControl:
    """The control blocks, configured and added, not yet connected."""
    T = config.control.period_s
    p_WA = np.asarray(config.camera.features_W_m, dtype=float)
    intrinsics = controller_model.intrinsics
    desired = add_desired_trajectory(builder, model=controller_model, config=config, q0_rad=q0_rad)
    R_WT, X_TC = controller_model.task_geometry(q0_rad)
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
    compensation = None
    c = config.control
    if c.friction_compensation != "none":
        compensation = _add(
            builder,
            "friction_compensation",
            FrictionCompensation(
                model=controller_model, mode=c.friction_compensation, n_W=n_W, period_s=T,
                bandwidth_rad_per_s=c.friction_observer_bandwidth_rad_per_s,
                tau_min=np.asarray(sat.tau_min_Nm) if sat.enabled else None,
                tau_max=np.asarray(sat.tau_max_Nm) if sat.enabled else None,
            ),
        )  # fmt: skip
    return VisionAdmittanceControl(
        desired_trajectory=desired,
        reference=reference,
        auxiliary_dynamics=adm,
        controller=controller,
        torque_saturation=saturation,
        model=controller_model,
        friction_compensation=compensation,
    )


def _connect(
    builder: DiagramBuilder,
    control: VisionAdmittanceControl,
    measurements: Measurements,
    name: str,
    f_t_meas_W: OutputPort | None = None,
) -> None:
    """The blocks to each other and to the measurements; the controller's inputs by name."""
    connect = builder.Connect
    desired, reference, controller = control.desired_trajectory, control.reference, control.controller
    adm, saturation = control.auxiliary_dynamics, control.torque_saturation
    for port in ("p_d", "p_d_dot", "p_d_ddot", "F_d"):
        connect(desired.GetOutputPort(port), reference.GetInputPort(port))
    connect(measurements.F_meas, reference.GetInputPort("F_meas"))
    measured = measurements.by_name()
    producers: list[LeafSystem] = [reference, desired] + ([adm] if adm is not None else [])
    for i in range(controller.num_input_ports()):
        port: InputPort = controller.get_input_port(i)
        port_name = port.get_name()
        sources = [measured[port_name]] if port_name in measured else []
        sources += [p.GetOutputPort(port_name) for p in producers if p.HasOutputPort(port_name)]
        if len(sources) != 1:
            raise ValueError(
                f"controller {name!r}: input port {port_name!r} has {len(sources)} producers among the "
                f"measurements and {[p.get_name() for p in producers]}; it needs exactly one"
            )
        connect(sources[0], port)
    compensation = control.friction_compensation
    if compensation is None:  # the paper's law
        connect(controller.GetOutputPort("tau"), saturation.GetInputPort("tau"))
    else:
        connect(controller.GetOutputPort("tau"), compensation.GetInputPort("tau"))
        connect(measurements.state, compensation.GetInputPort("state"))
        if compensation.HasInputPort("f_t_meas_W"):
            connect(f_t_meas_W, compensation.GetInputPort("f_t_meas_W"))
        connect(compensation.GetOutputPort("tau"), saturation.GetInputPort("tau"))
    if adm is not None:
        connect(saturation.GetOutputPort("delta_tau"), adm.GetInputPort("delta_tau"))
        connect(controller.GetOutputPort("feature_accel_map"), adm.GetInputPort("feature_accel_map"))


def AddVisionAdmittanceControl(
    builder: DiagramBuilder,
    *,
    measurements: Measurements,
    controller_model: ArmModel,
    config: Config,
    n_W: np.ndarray = (0.0, 0.0, 1.0),
    q0_rad: np.ndarray | None = None,
    f_t_meas_W: OutputPort | None = None,
) -> VisionAdmittanceControl:
    """Add the paper's control blocks in ``builder``, fed by the cell's ``measurements``.

    Args:
        measurements: the boundary's output ports (drake_vsadmit.station.cell), from the simulated sensors or
            from the LCM receivers.
        controller_model: the controller's own model of the arm (e.g. ``ArmModel.from_config(config)``); its
            camera and tool frames must be those of the arm the measurements come from.
        config: the parameters (see the module docstring); ``config.controller`` names the controller.
        n_W: the surface's outward normal in world.
        q0_rad: the joint positions whose tool orientation and camera mount the task holds
            (docs/modelling.md, 'Orientation'); default ``config.robot.q0_rad``.
        f_t_meas_W: the wrist sensor's tangential force (ForceSensor ``f_t_meas_W``), needed by
            ``control.friction_compensation: measured_wrench`` only (our extension; not on the paper's boundary).

    The caller connects ``tau_applied_output_port()`` to the cell's torque input.
    """
    config.validate()
    n_W = np.asarray(n_W, dtype=float)
    n_W = n_W / np.linalg.norm(n_W)
    if controller_model.intrinsics != intrinsics_of(config):
        raise ValueError(
            f"AddVisionAdmittanceControl: the controller model's camera {controller_model.intrinsics} is not the "
            f"configuration's {intrinsics_of(config)} (build the model with drake_vsadmit.model.robot.intrinsics_of)"
        )
    if config.control.friction_compensation == "measured_wrench" and f_t_meas_W is None:
        raise ValueError(
            "AddVisionAdmittanceControl: control.friction_compensation = 'measured_wrench' needs the wrist sensor's "
            "tangential force (f_t_meas_W); it is not on this boundary"
        )
    q0 = np.asarray(config.robot.q0_rad if q0_rad is None else q0_rad, dtype=float)
    control = _add_blocks(builder, controller_model=controller_model, config=config, n_W=n_W, q0_rad=q0)
    _connect(builder, control, measurements, config.controller, f_t_meas_W)
    if config.robot.driver_adds_gravity:
        offset = _add(builder, "gravity_offset", GravityOffset(model=controller_model, sign=-1.0))
        builder.Connect(control.torque_saturation.GetOutputPort("tau_applied"), offset.GetInputPort("tau"))
        builder.Connect(measurements.state, offset.GetInputPort("state"))
        control.gravity_offset = offset
    return control
