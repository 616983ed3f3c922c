"""Run a built diagram with Drake's Simulator (error-controlled integrator via SimulatorConfig)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from drake_vsadmit.analysis.metrics import joint_limit_margin_rad
from drake_vsadmit.config import Config
from drake_vsadmit.running.signals import LOGGED_AS_FRAME_TIME, MISSING_FILL
from drake_vsadmit.station.camera_video import CameraFrameRecorder
from drake_vsadmit.station.diagram import STATE_LOG, BuiltDiagram, build_diagram


@dataclass(frozen=True)
class RunFailure:
    """Why and where a run stopped before its end: a one-line reason, the simulated time, the block."""

    reason: str
    time_s: float
    #: The diagram name of the block that raised ("simulator" when it is not one of ours, "user" for Ctrl-C).
    system: str
    kind: str

    @property
    def interrupted(self) -> bool:
        return self.kind == "KeyboardInterrupt"


def _failed_system(error: BaseException, built: BuiltDiagram) -> str:
    """The block whose message this is: our systems start their messages with their class name."""
    head = str(error).split(":", 1)[0].split(" at ", 1)[0].strip()
    for name, system in built.systems.items():
        if type(system).__name__ == head or name == head:
            return name
    return "simulator"


@dataclass
class SimulationResult:
    """Time series at the control rate plus run statistics."""

    config: Config
    timeseries: dict[str, np.ndarray]
    wall_time_s: float
    sim_time_s: float
    steps: int
    integrator: str
    stats: dict[str, float] = field(default_factory=dict)
    #: None when the run reached its end.
    failure: RunFailure | None = None
    #: The arm's actuator effort limits from its URDF [Nm] (what the health monitor compares torques with).
    effort_limits_Nm: np.ndarray | None = None
    #: The rendered camera's recorded frames (run_simulation(..., camera_video=True)).
    camera_frames: CameraFrameRecorder | None = None

    @property
    def realtime_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")

    def run_statistics(self) -> dict[str, object]:
        """What ``metrics.json`` reports of the run itself (beside the metrics of its time series)."""
        sim = self.config.simulation.simulator
        fixed = not sim.use_error_control
        return {
            "wall_time_s": self.wall_time_s,
            "sim_time_s": self.sim_time_s,
            "realtime_factor": self.realtime_factor,
            "integrator": self.integrator,
            # A fixed-step run has no accuracy: it is what max_step_size gives.
            "integrator_fixed_step": fixed,
            "accuracy": None if fixed else sim.accuracy,
            "max_step_size_s": sim.max_step_size,
            "steps": self.steps,
            "joint_limit_margin_rad": self.stats["joint_limit_margin_rad"],
        }


def _set_initial_state(built: BuiltDiagram, context, config: Config) -> None:
    plant = built.robot.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, built.robot.arm, np.asarray(config.robot.q0_rad))
    plant.SetVelocities(plant_context, built.robot.arm, np.asarray(config.robot.v0_rad_per_s))


def make_simulator(built: BuiltDiagram, config: Config) -> Simulator:
    """A Simulator with the configured integrator, initial state q(0), v(0), initialized."""
    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(config.simulation.simulator, simulator)
    _set_initial_state(built, simulator.get_mutable_context(), config)
    simulator.Initialize()
    return simulator


def timeseries_from_log(
    sink, rows: dict[str, slice], context, num_positions: int, fill_missing: bool = True
) -> dict[str, np.ndarray]:
    """The logged signals of a multiplexed sink (drake_vsadmit.station.diagram.add_log_sink) as arrays of shape
    (N, dim) with a shared time vector ``t`` (N,); the frame times converted to ages; with ``fill_missing``, the
    signals a controller does not have filled as drake_vsadmit.running.signals.MISSING_FILL says."""
    out: dict[str, np.ndarray] = {}
    log = sink.FindLog(context)
    t = log.sample_times().copy()
    data = log.data()  # (rows of every signal, N)
    for key, key_rows in rows.items():
        block = np.ascontiguousarray(data[key_rows].T)
        if key == STATE_LOG:
            n = num_positions
            out["q"], out["v"] = np.ascontiguousarray(block[:, :n]), np.ascontiguousarray(block[:, n:])
        else:
            out[key] = block[:, 0].copy() if block.shape[1] == 1 else block
    out["t"] = t
    for key in LOGGED_AS_FRAME_TIME:
        if key in out:
            out[key] = t - out[key]
    if fill_missing:
        m = out["s"].shape[1]
        for key, (value, width) in MISSING_FILL.items():
            out.setdefault(key, np.full((len(t), round(width * m)), value))
    return out


def collect_timeseries(built: BuiltDiagram, context) -> dict[str, np.ndarray]:
    """Logged signals of a built diagram (:func:`timeseries_from_log`)."""
    return timeseries_from_log(built.log_sink, built.log_rows, context, built.robot.plant.num_positions())


def forward_kinematics(plant, model_instance, tool_frame, camera_frame, q: np.ndarray) -> tuple[np.ndarray, ...]:
    """p_tool (N x 3) and X_WC (N x 4 x 4) of the joint positions q (N x n) of ``model_instance`` (None: the
    plant's only model)."""
    ctx = plant.CreateDefaultContext()
    N = len(q)
    p_tool = np.empty((N, 3))
    X_WC = np.empty((N, 4, 4))
    for i, q_i in enumerate(q):
        if model_instance is None:
            plant.SetPositions(ctx, q_i)
        else:
            plant.SetPositions(ctx, model_instance, q_i)
        p_tool[i] = tool_frame.CalcPoseInWorld(ctx).translation()
        X_WC[i] = camera_frame.CalcPoseInWorld(ctx).GetAsMatrix4()
    return p_tool, X_WC


def add_kinematics(built: BuiltDiagram, ts: dict[str, np.ndarray]) -> None:
    """p_tool (N x 3) and X_WC (N x 4 x 4) from the logged q, by forward kinematics of the plant."""
    robot = built.robot
    ts["p_tool"], ts["X_WC"] = forward_kinematics(
        robot.plant, robot.arm, robot.tool_tip_frame, robot.camera_frame, ts["q"]
    )


def run_simulation(
    config: Config,
    duration_s: float | None = None,
    meshcat: Meshcat | None = None,
    camera_video: bool = False,
    on_start: Callable[[], None] | None = None,
) -> SimulationResult:
    """Build the diagram for ``config``, simulate ``duration_s`` (default: the configured duration).

    ``meshcat``: show the run live there; ``camera_video``: record the rendered camera's frames
    (``SimulationResult.camera_frames``); ``on_start``: called once the diagram is built and its initial state
    set, just before the simulation starts (an error building it is raised, and ``on_start`` is not called)."""
    config.validate()
    duration = config.simulation.duration_s if duration_s is None else float(duration_s)
    built = build_diagram(config, meshcat=meshcat, camera_video=camera_video)
    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(config.simulation.simulator, simulator)
    _set_initial_state(built, simulator.get_mutable_context(), config)
    if on_start is not None:
        on_start()
    failure = None
    start = time.perf_counter()
    try:
        simulator.Initialize()
        simulator.AdvanceTo(duration)
    except KeyboardInterrupt as e:  # Ctrl-C, or SIGTERM as drake_vsadmit.files.process raises it
        t = simulator.get_context().get_time()
        failure = RunFailure(f"interrupted ({str(e) or 'Ctrl-C'})", t, "user", "KeyboardInterrupt")
    except Exception as e:  # kept, not hidden: the run's folder says what stopped it, when and where
        t = simulator.get_context().get_time()
        reason = (str(e).strip().splitlines() or [type(e).__name__])[0]
        failure = RunFailure(reason, t, _failed_system(e, built), type(e).__name__)
    wall = time.perf_counter() - start
    context = simulator.get_context()
    plant = built.robot.plant
    effort = np.array([plant.get_joint_actuator(j).effort_limit() for j in plant.GetJointActuatorIndices()])
    ts = collect_timeseries(built, context)
    add_kinematics(built, ts)
    integrator = simulator.get_integrator()
    return SimulationResult(
        config=config,
        failure=failure,
        effort_limits_Nm=effort,
        camera_frames=built.recorder,
        timeseries=ts,
        wall_time_s=wall,
        sim_time_s=context.get_time(),
        steps=int(integrator.get_num_steps_taken()),
        integrator=config.simulation.simulator.integration_scheme,
        stats={
            "num_derivative_evaluations": float(integrator.get_num_derivative_evaluations()),
            "largest_step_size_s": float(integrator.get_largest_step_size_taken()),
            "num_step_shrinkages_from_error_control": float(integrator.get_num_step_shrinkages_from_error_control()),
            # A continuous plant does not enforce the URDF's joint limits: check the run against them.
            "joint_limit_margin_rad": joint_limit_margin_rad(
                ts["q"], built.robot.plant.GetPositionLowerLimits(), built.robot.plant.GetPositionUpperLimits()
            ),
        },
    )
