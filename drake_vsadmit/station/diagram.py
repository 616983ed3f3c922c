"""The one builder: a validated :class:`Config` -> a Drake Diagram of Fig. 2, with loggers.

Plant and surface (:func:`drake_vsadmit.model.robot.add_robot_and_surface`) + the control blocks
(:func:`drake_vsadmit.station.control.AddVisionAdmittanceControl`) + the signals of :mod:`drake_vsadmit.running.signals`
logged at the control rate: one C++ ``Multiplexer`` stacks every logged port into one vector and one
``VectorLogSink`` records it (one publish event per tick instead of one per signal; the sink samples every port
at the same instants as separate loggers did, before the discrete updates of t_k).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, Multiplexer, VectorLogSink

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel, RobotHandles, add_robot_and_surface
from drake_vsadmit.station.camera_video import CameraFrameRecorder
from drake_vsadmit.station.control import AddVisionAdmittanceControl, VisionAdmittanceControl
from drake_vsadmit.station.live_view import AddCameraVideo, AddLiveView

#: The logger of the plant's arm state, split into q and v by drake_vsadmit.running.simulate.collect_timeseries.
STATE_LOG = "state"


@dataclass
class BuiltDiagram:
    """The diagram and handles to its parts (for tests, notebooks and the simulation driver)."""

    diagram: Diagram
    robot: RobotHandles
    control: VisionAdmittanceControl
    #: The one sink of every logged signal (None when built with ``log=False``).
    log_sink: VectorLogSink | None = None
    #: Logged signal key (and STATE_LOG) -> its rows in the sink's log data, in the order of the multiplexer.
    log_rows: dict[str, slice] = field(default_factory=dict)
    #: The rendered camera's frame recorder (``camera_video=True``).
    recorder: CameraFrameRecorder | None = None

    @property
    def systems(self) -> dict[str, LeafSystem]:
        """The control blocks by their diagram names (desired_trajectory, ..., controller, torque_saturation)."""
        return self.control.systems


def build_diagram(
    config: Config, log: bool = True, meshcat: Meshcat | None = None, camera_video: bool = False
) -> BuiltDiagram:
    """Assemble plant, sensors, reference generator, ADM, controller and saturation as in the paper's Fig. 2.

    ``meshcat``: also show the run live there (:func:`drake_vsadmit.station.live_view.AddLiveView`); ``camera_video``:
    also record the rendered camera's frames (:func:`drake_vsadmit.station.live_view.AddCameraVideo`)."""
    config.validate()
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, config)
    plant = robot.plant
    control = AddVisionAdmittanceControl(
        builder,
        plant=plant,
        arm=robot.arm,
        camera_frame=robot.camera_frame,
        tool_frame=robot.tool_tip_frame,
        force_sensor_joint=plant.GetJointByName(config.robot.force_sensor_joint, robot.arm),
        controller_model=ArmModel.from_config(config),
        config=config,
        n_W=robot.n_W,
        scene_graph=robot.scene_graph,
    )
    sink, rows = None, {}
    if log:
        ports = {STATE_LOG: plant.get_state_output_port(robot.arm), **control.signal_ports()}
        sizes = [port.size() for port in ports.values()]
        mux = builder.AddSystem(Multiplexer(input_sizes=sizes))
        mux.set_name("log_signals")
        start = 0
        for i, (key, port) in enumerate(ports.items()):
            builder.Connect(port, mux.get_input_port(i))
            rows[key] = slice(start, start + sizes[i])
            start += sizes[i]
        sink = LogVectorOutput(mux.get_output_port(0), builder, publish_period=config.control.period_s)
        sink.set_name("log")
    recorder = AddCameraVideo(builder, control=control, config=config) if camera_video else None
    if meshcat is not None:
        AddLiveView(builder, meshcat=meshcat, robot=robot, config=config)
    diagram = builder.Build()
    diagram.set_name("vsadmit_" + config.controller)
    return BuiltDiagram(
        diagram=diagram, robot=robot, control=control, log_sink=sink, log_rows=rows, recorder=recorder
    )
