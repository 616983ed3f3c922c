"""The one builder: a validated :class:`Config` -> a Drake Diagram of Fig. 2, with loggers.

Plant and surface (:func:`drake_vsadmit.robot.add_robot_and_surface`) + the control blocks
(:func:`drake_vsadmit.control.AddVisionAdmittanceControl`) + one logger per signal of
:mod:`drake_vsadmit.signals` at the control rate.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from drake_vsadmit.config import Config
from drake_vsadmit.control import AddVisionAdmittanceControl, VisionAdmittanceControl
from drake_vsadmit.robot import ArmModel, RobotHandles, add_robot_and_surface

#: The logger of the plant's arm state, split into q and v by drake_vsadmit.simulate.collect_timeseries.
STATE_LOG = "state"


@dataclass
class BuiltDiagram:
    """The diagram and handles to its parts (for tests, notebooks and the simulation driver)."""

    diagram: Diagram
    robot: RobotHandles
    control: VisionAdmittanceControl
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)

    @property
    def systems(self) -> dict[str, LeafSystem]:
        """The control blocks by their diagram names (desired_trajectory, ..., controller, torque_saturation)."""
        return self.control.systems


def build_diagram(config: Config, log: bool = True) -> BuiltDiagram:
    """Assemble plant, sensors, reference generator, ADM, controller and saturation as in the paper's Fig. 2."""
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
    )
    loggers: dict[str, VectorLogSink] = {}
    if log:
        T = config.control.period_s
        ports = {STATE_LOG: plant.get_state_output_port(robot.arm), **control.signal_ports()}
        for key, port in ports.items():
            sink = LogVectorOutput(port, builder, publish_period=T)
            sink.set_name(f"log_{key}")
            loggers[key] = sink
    diagram = builder.Build()
    diagram.set_name("vsadmit_" + config.controller)
    return BuiltDiagram(diagram=diagram, robot=robot, control=control, loggers=loggers)
