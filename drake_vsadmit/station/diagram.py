"""The one builder: a validated :class:`Config` -> a Drake Diagram of Fig. 2, with loggers.

The two halves of the boundary in one builder, their ports connected: the cell
(:func:`drake_vsadmit.station.cell.AddSimulatedCell`: plant, surface, camera, wrist sensor) and the control blocks
(:func:`drake_vsadmit.station.control.AddVisionAdmittanceControl`), + the signals of
:mod:`drake_vsadmit.running.signals` logged at the control rate: one C++
``Multiplexer`` stacks every logged port into one vector and one ``VectorLogSink`` records it (one publish event
per tick instead of one per signal; the sink samples every port at the same instants as separate loggers did,
before the discrete updates of t_k).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.primitives import LogVectorOutput, Multiplexer, VectorLogSink

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel, RobotHandles
from drake_vsadmit.station.camera_video import CameraFrameRecorder
from drake_vsadmit.station.cell import CELL_SIGNAL_SOURCES, AddSimulatedCell, CellSensors
from drake_vsadmit.station.control import CONTROL_SIGNAL_SOURCES, AddVisionAdmittanceControl, VisionAdmittanceControl
from drake_vsadmit.station.live_view import AddCameraVideo, AddLiveView

#: The logger of the plant's arm state, split into q and v by drake_vsadmit.running.simulate.collect_timeseries.
STATE_LOG = "state"
#: Every logged signal of the two halves -> (attribute of the half's handles, output port).
SIGNAL_SOURCES: dict[str, tuple[str, str]] = {**CELL_SIGNAL_SOURCES, **CONTROL_SIGNAL_SOURCES}


@dataclass
class BuiltDiagram:
    """The diagram and handles to its parts (for tests, notebooks and the simulation driver)."""

    diagram: Diagram
    robot: RobotHandles
    #: The cell's sensors (camera, wrist force sensor) and the boundary's ports.
    cell: CellSensors
    control: VisionAdmittanceControl
    #: The one sink of every logged signal (None when built with ``log=False``).
    log_sink: VectorLogSink | None = None
    #: Logged signal key (and STATE_LOG) -> its rows in the sink's log data, in the order of the multiplexer.
    log_rows: dict[str, slice] = field(default_factory=dict)
    #: The rendered camera's frame recorder (``camera_video=True``).
    recorder: CameraFrameRecorder | None = None

    @property
    def systems(self) -> dict[str, LeafSystem]:
        """Our blocks by their diagram names (camera_feature_sensor, ..., controller, torque_saturation)."""
        return {**self.cell.systems, **self.control.systems}


def log_ports(cell: CellSensors | None, control: VisionAdmittanceControl | None) -> dict[str, OutputPort]:
    """The output port of every logged signal of the halves present, in the order of SIGNAL_SOURCES."""
    ports = {**(cell.signal_ports() if cell else {}), **(control.signal_ports() if control else {})}
    return {key: ports[key] for key in SIGNAL_SOURCES if key in ports}


def add_log_sink(
    builder: DiagramBuilder, ports: dict[str, OutputPort], period_s: float
) -> tuple[VectorLogSink, dict[str, slice]]:
    """One multiplexed sink of ``ports``, sampled every ``period_s``; the rows of each key in its log."""
    sizes = [port.size() for port in ports.values()]
    mux = builder.AddSystem(Multiplexer(input_sizes=sizes))
    mux.set_name("log_signals")
    rows, start = {}, 0
    for i, (key, port) in enumerate(ports.items()):
        builder.Connect(port, mux.get_input_port(i))
        rows[key] = slice(start, start + sizes[i])
        start += sizes[i]
    sink = LogVectorOutput(mux.get_output_port(0), builder, publish_period=period_s)
    sink.set_name("log")
    return sink, rows


def build_diagram(
    config: Config, log: bool = True, meshcat: Meshcat | None = None, camera_video: bool = False
) -> BuiltDiagram:
    """Assemble plant, sensors, reference generator, ADM, controller and saturation as in the paper's Fig. 2.

    ``meshcat``: also show the run live there (:func:`drake_vsadmit.station.live_view.AddLiveView`); ``camera_video``:
    also record the rendered camera's frames (:func:`drake_vsadmit.station.live_view.AddCameraVideo`)."""
    config.validate()
    builder = DiagramBuilder()
    cell = AddSimulatedCell(builder, config)
    robot, plant = cell.robot, cell.robot.plant
    control = AddVisionAdmittanceControl(
        builder,
        measurements=cell.measurements,
        controller_model=ArmModel.from_config(config),
        config=config,
        n_W=robot.n_W,
        f_t_meas_W=cell.sensors.force_sensor.GetOutputPort("f_t_meas_W"),
    )
    builder.Connect(control.tau_applied_output_port(), cell.tau_input)
    sink, rows = None, {}
    if log:
        ports = {STATE_LOG: plant.get_state_output_port(robot.arm), **log_ports(cell.sensors, control)}
        sink, rows = add_log_sink(builder, ports, config.control.period_s)
    recorder = AddCameraVideo(builder, cell=cell.sensors, control=control, config=config) if camera_video else None
    if meshcat is not None:
        AddLiveView(builder, meshcat=meshcat, robot=robot, config=config)
    diagram = builder.Build()
    diagram.set_name("vsadmit_" + config.controller)
    return BuiltDiagram(
        diagram=diagram,
        robot=robot,
        cell=cell.sensors,
        control=control,
        log_sink=sink,
        log_rows=rows,
        recorder=recorder,
    )
