"""The cell half of the boundary: the arm, the surface, the eye-in-hand camera and the wrist force sensor.

The cell and the controller (:func:`drake_vsadmit.station.control.AddVisionAdmittanceControl`) meet at a fixed
set of named ports, :class:`Measurements` out of the cell and the joint torque into it:

==============  ======  ==========================================================================
port            size    meaning
==============  ======  ==========================================================================
``state``       2n      [q (rad); v (rad/s)] of the arm at t
``F_meas``      1       the wrist sensor's normal force [N] (its last sample, held)
``s``           2N      measured features [u1, v1, ..., uN, vN] [px] of the held frame
``Z``           N       their depths in the camera frame [m]
``valid``       N       1 where the held frame saw the feature, else 0
``frame_time_s`` 1      when the held frame was taken [s] (the controller's feature age is t - it)
``tau`` (in)    n       the joint torque the arm's actuators apply [Nm]
==============  ======  ==========================================================================

In one process the two halves are added to one builder and these ports connected
(:func:`drake_vsadmit.station.diagram.build_diagram`); over LCM each half is its own diagram and the ports are
fed by the adaptors of :mod:`drake_vsadmit.station.lcm`.  :func:`AddCellSensors` adds the sensors around any
plant (the reuse tests and docs/usage.md use it), :func:`AddSimulatedCell` the package's own arm and surface
with them.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, Joint, ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder, InputPort, LeafSystem, OutputPort

from drake_vsadmit.config import Config
from drake_vsadmit.model.faults import CameraFaults, ForceFaults
from drake_vsadmit.model.robot import ArmModel, RobotHandles, add_robot_and_surface, intrinsics_of
from drake_vsadmit.station.rendered_camera import AddRenderedFeatureCamera, RenderedCameraParams, RenderedFeatureCamera
from drake_vsadmit.systems import CameraFeatureSensor, ForceSensor, GravityOffset

#: Logged signal (a key of drake_vsadmit.running.signals.SIGNALS) -> (CellSensors attribute, output port).
CELL_SIGNAL_SOURCES: dict[str, tuple[str, str]] = {
    "s": ("camera", "s"),
    "s_true": ("camera", "s_true"),
    "Z": ("camera", "Z"),
    "F_n": ("force_sensor", "F_n"),
    "F_meas": ("force_sensor", "F_meas"),
    "F_t": ("force_sensor", "F_t"),
    "force_valid": ("force_sensor", "force_valid"),
    "valid": ("camera", "valid"),
    "feature_age_s": ("camera", "frame_time_s"),  # logged as the frame time; the age is t - it (signals.py)
}


@dataclass(frozen=True)
class Measurements:
    """The boundary's outputs: what the controller is given (the table of the module docstring)."""

    state: OutputPort
    F_meas: OutputPort
    s: OutputPort
    Z: OutputPort
    valid: OutputPort
    frame_time_s: OutputPort

    def by_name(self) -> dict[str, OutputPort]:
        """Port name -> port, in the order of the table."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: The boundary's port names (the controller's inputs of these names come from the cell).
MEASUREMENT_NAMES: tuple[str, ...] = tuple(f.name for f in fields(Measurements))


@dataclass
class CellSensors:
    """The sensors :func:`AddCellSensors` added (connected to the plant) and the boundary's ports."""

    #: The feature source: the analytic CameraFeatureSensor, or the rendered camera's FeatureDetector.
    camera: LeafSystem
    force_sensor: ForceSensor
    measurements: Measurements
    #: The arm's actuation input (the boundary's ``tau``).
    tau_input: InputPort
    #: With ``camera.mode: rendered``: the renderer, RgbdSensor and detector (their images for videos).
    rendered_camera: RenderedFeatureCamera | None = None

    @property
    def systems(self) -> dict[str, LeafSystem]:
        return {s.get_name(): s for s in (self.camera, self.force_sensor)}

    def signal_ports(self) -> dict[str, OutputPort]:
        """The output port of every logged signal the sensors produce (see drake_vsadmit.running.signals)."""
        ports = {}
        for key, (attribute, port_name) in CELL_SIGNAL_SOURCES.items():
            system = getattr(self, attribute)
            if system.HasOutputPort(port_name):
                ports[key] = system.GetOutputPort(port_name)
        return ports


def _add_camera(
    builder: DiagramBuilder,
    *,
    plant: MultibodyPlant,
    camera_frame: Frame,
    config: Config,
    scene_graph: SceneGraph | None,
) -> tuple[LeafSystem, RenderedFeatureCamera | None]:
    """The analytic CameraFeatureSensor (connected to the plant's body poses), or the rendered camera."""
    cam = config.camera
    p_WA = np.asarray(cam.features_W_m, dtype=float)
    intrinsics = intrinsics_of(config)
    faults = CameraFaults(
        drop_probability=config.faults.camera_drop_probability,
        outages_s=tuple(tuple(w) for w in config.faults.camera_outages_s),
        occlusions=tuple(tuple(w) for w in config.faults.occlusions),
    )
    if cam.mode == "rendered":
        if scene_graph is None:
            raise ValueError("AddCellSensors: camera.mode 'rendered' needs the plant's scene_graph")
        rendered = AddRenderedFeatureCamera(
            builder,
            plant=plant,
            scene_graph=scene_graph,
            camera_frame=camera_frame,
            p_WA=p_WA,
            intrinsics=intrinsics,
            params=RenderedCameraParams(
                period_s=cam.sample_period_s,
                marker_radius_m=cam.marker_radius_m,
                depth_source=cam.depth_source,
                latency_s=cam.latency_s,
                delivery_period_s=config.control.period_s,
                faults=faults,
                seed=config.seed,
            ),
        )
        rendered.detector.set_name("camera_feature_detector")
        return rendered.detector, rendered  # the detector is connected by AddRenderedFeatureCamera
    camera = CameraFeatureSensor(
        body_index=int(camera_frame.body().index()),
        X_BC=camera_frame.GetFixedPoseInBodyFrame(),
        p_WA=p_WA,
        intrinsics=intrinsics,
        period_s=cam.sample_period_s,
        noise_std_px=cam.pixel_noise_std_px,
        seed=config.seed,
        latency_s=cam.latency_s,
        delivery_period_s=config.control.period_s,
        faults=faults,
    )
    camera.set_name("camera_feature_sensor")
    builder.AddSystem(camera)
    builder.Connect(plant.get_body_poses_output_port(), camera.GetInputPort("body_poses"))
    return camera, None


def _add_force_sensor(
    builder: DiagramBuilder, *, plant: MultibodyPlant, force_sensor_joint: Joint, config: Config, n_W: np.ndarray
) -> ForceSensor:
    """The wrist sensor on the weld ``force_sensor_joint``, connected to the plant's ports of the same names."""
    tool = force_sensor_joint.child_body()
    tool_inertia = tool.default_spatial_inertia()
    faults = config.faults
    force = ForceSensor(
        joint_index=int(force_sensor_joint.index()),
        tool_body_index=int(tool.index()),
        tool_mass_kg=float(tool_inertia.get_mass()),
        p_TTcm_T=np.array(tool_inertia.get_com()),
        n_W=n_W,
        period_s=config.force_sensor.sample_period_s,
        noise_std_N=config.force_sensor.noise_std_N,
        seed=config.seed,
        faults=ForceFaults(
            bias_N=faults.force_bias_N,
            drift_N_per_s=faults.force_drift_N_per_s,
            dropouts_s=tuple(tuple(w) for w in faults.force_dropouts_s),
        ),
        tare_window_s=tuple(config.force_sensor.tare_window_s) or None,
    )
    force.set_name("force_sensor")
    builder.AddSystem(force)
    connect = builder.Connect
    connect(plant.get_reaction_forces_output_port(), force.GetInputPort("reaction_forces"))
    connect(plant.get_body_poses_output_port(), force.GetInputPort("body_poses"))
    connect(plant.get_body_spatial_velocities_output_port(), force.GetInputPort("body_spatial_velocities"))
    connect(plant.get_body_spatial_accelerations_output_port(), force.GetInputPort("body_spatial_accelerations"))
    return force


def AddCellSensors(
    builder: DiagramBuilder,
    *,
    plant: MultibodyPlant,
    arm: ModelInstanceIndex,
    camera_frame: Frame,
    force_sensor_joint: Joint,
    config: Config,
    n_W: np.ndarray = (0.0, 0.0, 1.0),
    scene_graph: SceneGraph | None = None,
) -> CellSensors:
    """Add the camera and the wrist force sensor around the arm ``arm`` of the finalized, continuous ``plant``.

    Args:
        camera_frame: the eye-in-hand camera's optical frame (+z forward, +x right, +y down) on the arm.
        force_sensor_joint: the weld between flange and tool whose reaction force the wrist sensor reads; its
            child body is the tool, whose weight and inertia the sensor removes.
        config: its ``camera``, ``force_sensor``, ``faults``, ``control.period_s`` and ``seed`` are used.
        n_W: the surface's outward normal in world (the direction whose force the sensor reports).
        scene_graph: the plant's SceneGraph; needed for ``camera.mode: rendered`` (the camera renders it).
    """
    config.validate()
    n_W = np.asarray(n_W, dtype=float)
    n_W = n_W / np.linalg.norm(n_W)
    camera, rendered = _add_camera(
        builder, plant=plant, camera_frame=camera_frame, config=config, scene_graph=scene_graph
    )
    force = _add_force_sensor(builder, plant=plant, force_sensor_joint=force_sensor_joint, config=config, n_W=n_W)
    measurements = Measurements(
        state=plant.get_state_output_port(arm),
        F_meas=force.GetOutputPort("F_meas"),
        s=camera.GetOutputPort("s"),
        Z=camera.GetOutputPort("Z"),
        valid=camera.GetOutputPort("valid"),
        frame_time_s=camera.GetOutputPort("frame_time_s"),
    )
    return CellSensors(
        camera=camera,
        force_sensor=force,
        measurements=measurements,
        tau_input=plant.get_actuation_input_port(arm),
        rendered_camera=rendered,
    )


@dataclass
class Cell:
    """The simulated cell: the package's arm and surface (:func:`add_robot_and_surface`) and its sensors."""

    robot: RobotHandles
    sensors: CellSensors

    @property
    def measurements(self) -> Measurements:
        return self.sensors.measurements

    @property
    def tau_input(self) -> InputPort:
        return self.sensors.tau_input


def AddSimulatedCell(builder: DiagramBuilder, config: Config, driver_gravity: bool = True) -> Cell:
    """The configuration's arm and surface in a continuous plant, with the camera and the wrist sensor.

    With ``robot.driver_adds_gravity`` (and ``driver_gravity``) the torque input adds g(q) of the arm's URDF
    to what it receives, as the arm's driver would (a GravityOffset before the actuation); the LCM cell passes
    False, its TorqueDriver adds it."""
    robot = add_robot_and_surface(builder, config)
    plant = robot.plant
    sensors = AddCellSensors(
        builder,
        plant=plant,
        arm=robot.arm,
        camera_frame=robot.camera_frame,
        force_sensor_joint=plant.GetJointByName(config.robot.force_sensor_joint, robot.arm),
        config=config,
        n_W=robot.n_W,
        scene_graph=robot.scene_graph,
    )
    if config.robot.driver_adds_gravity and driver_gravity:
        model = ArmModel.from_config(config, inertia_uncertainty=0.0)  # the driver's model: the arm's own
        offset = builder.AddNamedSystem("driver_gravity", GravityOffset(model=model, sign=1.0))
        builder.Connect(offset.GetOutputPort("tau"), sensors.tau_input)
        builder.Connect(sensors.measurements.state, offset.GetInputPort("state"))
        sensors.tau_input = offset.GetInputPort("tau")
    return Cell(robot=robot, sensors=sensors)
