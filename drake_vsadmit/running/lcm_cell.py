"""``vsadmit cell``: the simulated cell as a process on the LCM bus, at real-time rate or in lockstep.

The diagram is the cell half of the boundary (:func:`drake_vsadmit.station.cell.AddSimulatedCell`) with the
adaptors of :func:`drake_vsadmit.station.lcm.AddCellLcm` and the arm's driver
(:class:`~drake_vsadmit.systems.torque_driver.TorqueDriver`).  The protocol, per control period T:

1. *Hello*: until the first command arrives, the cell publishes a status stamped -T (the arm at q(0), v(0),
   before the run); the controller initializes on it and answers with its start-up torque, stamped -T.
2. The cell initializes (the driver latches the start-up torque, the sensors take their first samples).
3. At each t_k = k T: publish features (when a new frame was delivered), wrench and status, stamped t_k; wait
   for the command stamped t_k (lockstep: as long as it takes; real time: until ``lcm.command_wait_s`` after
   the tick, then go on with the newest); make the subscriber take it; advance to t_k+1 (the driver latches
   the command at t_k, or holds when it is older than ``lcm.command_expiry_s``); in real time, sleep until
   t_k+1 on the wall clock (``simulation.simulator.target_realtime_rate`` r < 1 stretches the wall clock by
   1/r: the same protocol on a machine too slow for real time).

The run folder is the standard one (:mod:`drake_vsadmit.running.run_folder`) of the true plant: the plant's
state, the sensors' true and measured signals, the applied torque and the task; the controller's own signals
(``tau_cmd``, ``s_r``, ``p_r``, ``k``, ``r``, ``e_c``, ``xi``) are NaN here (the control's folder has them).
``lcm_ticks.npz`` holds per tick whether the driver held and when each command arrived.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_vsadmit.config import Config
from drake_vsadmit.files.atomic import savez_atomic
from drake_vsadmit.model.noise import STATUS_LOSS_STREAM
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.running.lcm_link import (
    Arrivals,
    FaultyLink,
    PeerGoneError,
    faulty_channels,
    flush,
    make_bus,
    pump_until,
)
from drake_vsadmit.running.signals import TIMESERIES_KEYS
from drake_vsadmit.running.simulate import forward_kinematics, timeseries_from_log
from drake_vsadmit.station.cell import AddSimulatedCell, Cell
from drake_vsadmit.station.control import add_desired_trajectory
from drake_vsadmit.station.diagram import STATE_LOG, add_log_sink
from drake_vsadmit.station.lcm import AddCellLcm, CellLcm, Channels, take_new_messages
from drake_vsadmit.systems.torque_driver import TorqueDriver

TICKS_FILE = "lcm_ticks.npz"
#: Keys of the cell's log that are not signals of the standard time series (they go to TICKS_FILE).
DRIVER_LOG = ("holding", "command_time_s")


def channels_of(config: Config) -> Channels:
    c = config.lcm
    return Channels(status=c.status_channel, command=c.command_channel, wrench=c.wrench_channel,
                    features=c.features_channel)  # fmt: skip


@dataclass
class CellProcess:
    """The built cell: diagram, simulator (not yet initialized), handles and the log's rows."""

    config: Config
    diagram: Diagram
    simulator: Simulator
    cell: Cell
    adaptors: CellLcm
    lcm: object
    log_rows: dict[str, slice]
    log_sink: object
    commands: Arrivals
    #: The status link's faults (faults.status_*), when there are any.
    links: tuple[FaultyLink, ...] = ()


def build_cell_process(config: Config, url: str | None = None) -> CellProcess:
    """The cell half, its LCM adaptors and its log, on the configured bus (``url`` overrides it)."""
    config.validate()
    builder = DiagramBuilder()
    lcm = make_bus(builder, config, url, "vsadmit cell")
    cell = AddSimulatedCell(builder, config, driver_gravity=False)  # the TorqueDriver adds it
    robot = cell.robot
    # The driver's own model of the arm: the URDF without the controller's model error.
    model = ArmModel.from_config(config, inertia_uncertainty=0.0)
    driver = TorqueDriver(
        model=model,
        period_s=config.control.period_s,
        expiry_s=config.lcm.command_expiry_s,
        damping_Nm_s_per_rad=np.full(model.num_joints, config.lcm.hold_damping_Nm_s_per_rad),
        adds_gravity=config.robot.driver_adds_gravity,
    )
    driver.set_name("driver")
    f = config.faults
    channels, links = faulty_channels(config, url, channels_of(config), "status",
                                      drop_probability=f.status_drop_probability, delay_s=f.status_delay_s,
                                      stream=STATUS_LOSS_STREAM)  # fmt: skip
    adaptors = AddCellLcm(
        builder,
        measurements=cell.measurements,
        tau_input=cell.tau_input,
        driver=driver,
        lcm=lcm,
        channels=channels,
        n_W=robot.n_W,
        num_features=len(config.camera.features_W_m),
        f_t_meas_W=cell.sensors.force_sensor.GetOutputPort("f_t_meas_W"),
    )
    desired = add_desired_trajectory(builder, model=model, config=config, q0_rad=np.asarray(config.robot.q0_rad))
    ports = {STATE_LOG: robot.plant.get_state_output_port(robot.arm), **cell.sensors.signal_ports()}
    ports.update(
        tau_applied=driver.GetOutputPort("tau"),
        s_d=desired.GetOutputPort("s_d"),
        F_d=desired.GetOutputPort("F_d"),
        p_d=desired.GetOutputPort("p_d"),
        holding=driver.GetOutputPort("holding"),
        command_time_s=adaptors.command_time,
    )
    sink, rows = add_log_sink(builder, ports, config.control.period_s)
    diagram = builder.Build()
    diagram.set_name("vsadmit_cell")
    simulator = Simulator(diagram)
    ApplySimulatorConfig(config.simulation.simulator, simulator)
    simulator.set_target_realtime_rate(0.0)  # the loop paces itself (run_cell_loop), tick by tick
    context = simulator.get_mutable_context()
    plant_context = robot.plant.GetMyMutableContextFromRoot(context)
    robot.plant.SetPositions(plant_context, robot.arm, np.asarray(config.robot.q0_rad))
    robot.plant.SetVelocities(plant_context, robot.arm, np.asarray(config.robot.v0_rad_per_s))
    commands = Arrivals(adaptors.command_subscriber, adaptors.command_time, simulator.get_mutable_context())
    return CellProcess(config, diagram, simulator, cell, adaptors, lcm, rows, sink, commands, links)


def _publish(proc: CellProcess, last_frame_time: list) -> None:
    """Features (when the held frame is new), wrench and status at the context's time, in that order."""
    context = proc.simulator.get_context()
    a = proc.adaptors
    frame_time = proc.cell.measurements.frame_time_s
    t_frame = frame_time.Eval(frame_time.get_system().GetMyContextFromRoot(context))[0]
    if not last_frame_time or t_frame != last_frame_time[0]:
        a.features_publisher.ForcedPublish(a.features_publisher.GetMyContextFromRoot(context))
        last_frame_time[:] = [t_frame]
    for publisher in (a.wrench_publisher, a.status_publisher):
        publisher.ForcedPublish(publisher.GetMyContextFromRoot(context))


def _hello(proc: CellProcess, timeout_s: float) -> None:
    """Publish the status stamped -T until the controller's first command arrives; then initialize."""
    T = proc.config.control.period_s
    context = proc.simulator.get_mutable_context()
    context.SetTime(-T)
    status = proc.adaptors.status_publisher
    give_up = time.perf_counter() + timeout_s
    while proc.commands.count == 0:
        status.ForcedPublish(status.GetMyContextFromRoot(context))
        until = min(give_up, time.perf_counter() + 0.01)
        if not pump_until(proc.lcm, proc.commands, lambda: proc.commands.count > 0, until, links=proc.links):
            if time.perf_counter() > give_up:
                raise PeerGoneError(f"no command from the controller within {timeout_s:g} s of starting")
    take_new_messages([proc.adaptors.command_subscriber], context)
    context.SetTime(0.0)
    proc.simulator.Initialize()


@dataclass
class CellTicks:
    """Per tick k (t_k = k T): whether the command stamped t_k arrived before the cell went on, and when."""

    on_time: list[bool]
    wait_s: list[float]
    step_s: list[float]

    def arrays(self) -> dict[str, np.ndarray]:
        return {"command_on_time": np.array(self.on_time), "command_wait_s": np.array(self.wait_s),
                "step_s": np.array(self.step_s)}  # fmt: skip


def run_cell_loop(proc: CellProcess, duration_s: float, lockstep: bool, ticks: CellTicks | None = None) -> CellTicks:
    """The protocol of the module docstring from the hello to t = duration_s (the last status is that of
    t_N); raises PeerGoneError in lockstep when a command does not come within ``lcm.peer_timeout_s``."""
    c = proc.config
    T = c.control.period_s
    N = int(round(duration_s / T))
    _hello(proc, c.lcm.start_timeout_s)
    ticks = CellTicks([], [], []) if ticks is None else ticks
    last_frame: list = []
    # Real time, or slower: simulation.simulator.target_realtime_rate r (0: 1) makes a tick last T / r of wall time
    # and the wait for its command command_wait_s / r (a slow machine runs the same protocol, stretched).
    rate = c.simulation.simulator.target_realtime_rate or 1.0
    wall0 = time.perf_counter()
    for k in range(N):
        _publish(proc, last_frame)
        stamp = (k - 0.5) * T  # the command answering the status of t_k (stamps are whole µs)
        waited = time.perf_counter()
        deadline = waited + c.lcm.peer_timeout_s if lockstep else wall0 + (k * T + c.lcm.command_wait_s) / rate
        on_time = pump_until(proc.lcm, proc.commands, lambda s=stamp: proc.commands.seen(s), deadline, links=proc.links)
        if lockstep and not on_time:
            raise PeerGoneError(f"no command for t = {k * T:.4f} s within {c.lcm.peer_timeout_s:g} s (lockstep)")
        started = time.perf_counter()
        take_new_messages([proc.adaptors.command_subscriber], proc.simulator.get_mutable_context())
        proc.simulator.AdvanceTo((k + 1) * T)
        ticks.on_time.append(on_time)
        ticks.wait_s.append(started - waited)
        ticks.step_s.append(time.perf_counter() - started)
        if not lockstep:
            next_tick = wall0 + (k + 1) * T / rate
            if proc.links:  # keep forwarding the delayed messages
                pump_until(proc.lcm, proc.commands, lambda: False, next_tick, links=proc.links)
            else:  # one reading of the clock: a second one can already be past next_tick
                time.sleep(max(0.0, next_tick - time.perf_counter()))
    _last_status(proc, last_frame, N * T, lockstep)
    return ticks


def _last_status(proc: CellProcess, last_frame: list, t_end_s: float, lockstep: bool) -> None:
    """The status of t_N, the controller's last tick: in real time sent again every 10 ms until its answer comes
    (a lost last status would leave the controller waiting), for at most lcm.peer_timeout_s."""
    _publish(proc, last_frame)
    give_up = time.perf_counter() + proc.config.lcm.peer_timeout_s
    while not lockstep and not proc.commands.seen(t_end_s - 5e-7) and time.perf_counter() < give_up:
        if not pump_until(proc.lcm, proc.commands, lambda: proc.commands.seen(t_end_s - 5e-7),
                          time.perf_counter() + 0.01, links=proc.links):  # fmt: skip
            _publish(proc, last_frame)
    flush(proc.lcm, proc.commands, proc.links)


def cell_timeseries(proc: CellProcess) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The standard time series of the true plant (the controller's signals NaN) and the driver's log."""
    robot = proc.cell.robot
    context = proc.simulator.get_context()
    ts = timeseries_from_log(proc.log_sink, proc.log_rows, context, robot.plant.num_positions(), fill_missing=False)
    driver = {key: ts.pop(key) for key in DRIVER_LOG}
    ts["p_tool"], ts["X_WC"] = forward_kinematics(
        robot.plant, robot.arm, robot.tool_tip_frame, robot.camera_frame, ts["q"]
    )
    return fill_unknown(ts, len(proc.config.robot.q0_rad), len(proc.config.camera.features_W_m)), driver


#: The width of each controller-side signal, as (joints, features) multiples: what a half that does not
#: have it stores as NaN.
_WIDTHS = {"tau_cmd": (1, 0), "s_r": (0, 2), "p_r": None, "k": (0, 2), "r": (0, 2), "e_c": (0, 2),
           "xi": (0, 4), "tau_applied": (1, 0), "s_true": (0, 2), "F_n": 0, "F_t": 0, "force_valid": 0,
           "s_d": (0, 2), "F_d": 0, "p_d": None}  # fmt: skip


def fill_unknown(ts: dict[str, np.ndarray], n: int, N: int) -> dict[str, np.ndarray]:
    """The keys of the standard time series this half does not know, as NaN of their shapes."""
    rows = len(ts["t"])
    for key in TIMESERIES_KEYS:
        if key in ts:
            continue
        width = _WIDTHS[key]
        if width == 0:
            ts[key] = np.full(rows, math.nan)
        elif width is None:
            ts[key] = np.full((rows, 3), math.nan)
        else:
            ts[key] = np.full((rows, width[0] * n + width[1] * N), math.nan)
    return ts


def write_ticks(out_dir: Path, arrays: dict[str, np.ndarray]) -> None:
    savez_atomic(Path(out_dir) / TICKS_FILE, arrays)


def with_duration(config: Config, duration_s: float | None) -> Config:
    if duration_s is None:
        return config
    return replace(config, simulation=replace(config.simulation, duration_s=float(duration_s)))


def run_cell(config: Config, out_dir: Path, *, lockstep: bool = False, url: str | None = None) -> dict[str, object]:
    """Run the cell for ``simulation.duration_s`` and write its run folder; the metrics (``status`` failed
    with the reason when the controller was lost in lockstep)."""
    from drake_vsadmit.analysis.metrics import compute_metrics  # noqa: PLC0415
    from drake_vsadmit.running.run_folder import STATUS_FAILED, STATUS_OK, write_run  # noqa: PLC0415

    proc = build_cell_process(config, url)
    metrics: dict[str, object] = {"status": STATUS_OK, "process": "cell", "lockstep": lockstep}
    start = time.perf_counter()
    ticks = CellTicks([], [], [])
    try:
        run_cell_loop(proc, config.simulation.duration_s, lockstep, ticks)
    except Exception as e:  # kept, not hidden: the folder says what stopped the cell, when and where
        metrics["status"] = STATUS_FAILED
        t = proc.simulator.get_context().get_time()
        reason = (str(e).strip().splitlines() or [type(e).__name__])[0]
        metrics["failure"] = {"reason": reason, "time_s": t, "system": "cell", "kind": type(e).__name__}
    wall = time.perf_counter() - start
    ts, driver = cell_timeseries(proc)
    if len(ts["t"]):
        metrics.update(compute_metrics(ts, config))
    metrics.update(
        wall_time_s=wall,
        sim_time_s=proc.simulator.get_context().get_time(),
        hold_ticks=int(np.sum(driver["holding"] > 0.5)),
        first_hold_s=float(ts["t"][np.argmax(driver["holding"] > 0.5)]) if np.any(driver["holding"] > 0.5) else None,
        commands_late=int(len(ticks.on_time) - sum(ticks.on_time)),
        status_link={link.channel: link.counts() for link in proc.links},
        case=config.case,
        controller=config.controller,
        seed=config.seed,
    )
    write_run(out_dir, config, metrics, ts)
    write_ticks(out_dir, {**driver, **ticks.arrays(), "t": ts["t"]})
    return metrics
