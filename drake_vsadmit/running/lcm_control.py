"""``vsadmit control``: the control half as a process on the LCM bus, driven by the cell's status messages.

The diagram is :func:`drake_vsadmit.station.control.AddVisionAdmittanceControl` fed by the receivers of
:func:`drake_vsadmit.station.lcm.AddControlLcm`, with the configuration of ``vsadmit run``.  It initializes on
the cell's first status (the hello, stamped -T) and answers with its start-up torque; then for each newer
status, stamped t_k: make every subscriber take its newest message, advance to t_k (the log samples its inputs
there), run the events of t_k (the controller computes tau_k from the status of t_k), publish the command
stamped t_k.  A status that never came (lost, or overtaken by a newer one while the controller computed) is a
tick the controller does not compute: its clock jumps to the newer status (``Initialize`` without the
initialization events), so the admittance model, the ADM and the adaptive gains advance one period per answered
status, and a controller that fell behind catches up at once instead of computing every tick it missed.

Per processed status the run folder's ``lcm_ticks.npz`` holds the wall times (status handled, command
published), the compute time, lost statuses before it and the age of the features and wrench it used; the
``realtime`` section of ``metrics.json`` sums them up (:func:`realtime_summary`).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import InitializeParams, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_vsadmit.config import SURFACE_NORMAL_W, Config
from drake_vsadmit.model.noise import COMMAND_LOSS_STREAM
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.running.lcm_cell import channels_of, fill_unknown
from drake_vsadmit.running.lcm_link import (
    Arrivals,
    FaultyLink,
    PeerGoneError,
    faulty_channels,
    flush,
    make_bus,
    pump_until,
)
from drake_vsadmit.running.simulate import forward_kinematics, timeseries_from_log
from drake_vsadmit.station.control import AddVisionAdmittanceControl, VisionAdmittanceControl
from drake_vsadmit.station.diagram import STATE_LOG, add_log_sink, log_ports
from drake_vsadmit.station.lcm import AddControlLcm, ControlLcm, connect_command, take_new_messages
from drake_vsadmit.station.registry import expected_frame_age_s


@dataclass
class ControlProcess:
    config: Config
    diagram: Diagram
    simulator: Simulator
    control: VisionAdmittanceControl
    adaptors: ControlLcm
    lcm: object
    log_rows: dict[str, slice]
    log_sink: object
    statuses: Arrivals
    #: The command link's faults (faults.command_*), when there are any.
    links: tuple[FaultyLink, ...] = ()


def build_control_process(config: Config, url: str | None = None) -> ControlProcess:
    """The control half, its LCM adaptors and its log, on the configured bus (``url`` overrides it)."""
    config.validate()
    builder = DiagramBuilder()
    lcm = make_bus(builder, config, url, "vsadmit control")
    f = config.faults
    channels, links = faulty_channels(config, url, channels_of(config), "command",
                                      drop_probability=f.command_drop_probability, delay_s=f.command_delay_s,
                                      stream=COMMAND_LOSS_STREAM)  # fmt: skip
    model = ArmModel.from_config(config)
    n_W = np.array(SURFACE_NORMAL_W)
    adaptors = AddControlLcm(
        builder,
        lcm=lcm,
        channels=channels,
        num_joints=model.num_joints,
        num_features=len(config.camera.features_W_m),
        n_W=n_W,
    )
    control = AddVisionAdmittanceControl(
        builder,
        measurements=adaptors.measurements,
        controller_model=model,
        config=config,
        n_W=n_W,
        f_t_meas_W=adaptors.f_t_meas_W,
    )
    connect_command(builder, adaptors, control.tau_applied_output_port())
    m = adaptors.measurements
    ports = {STATE_LOG: m.state, "s": m.s, "Z": m.Z, "F_meas": m.F_meas, "valid": m.valid,
             "feature_age_s": m.frame_time_s, **log_ports(None, control)}  # fmt: skip
    sink, rows = add_log_sink(builder, ports, config.control.period_s)
    diagram = builder.Build()
    diagram.set_name("vsadmit_control_" + config.controller)
    simulator = Simulator(diagram)
    statuses = Arrivals(adaptors.status_subscriber, adaptors.status_time, simulator.get_mutable_context())
    return ControlProcess(config, diagram, simulator, control, adaptors, lcm, rows, sink, statuses, links)


@dataclass
class ControlTicks:
    """Per processed status: its tick k, the wall times [s] it was handled and the command published, the
    compute time [s] (take the messages, advance, run the tick's events, publish), statuses lost before it."""

    k: list[int]
    status_wall_s: list[float]
    command_wall_s: list[float]
    compute_s: list[float]
    lost_before: list[int]
    late: list[bool]
    #: Where the compute time goes [s]: taking the messages, the tick's events (AdvanceTo and
    #: AdvancePendingEvents: the blocks' updates and the log), encoding and publishing the command.
    take_s: list[float] = field(default_factory=list)
    events_s: list[float] = field(default_factory=list)
    publish_s: list[float] = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        return {"k": np.array(self.k, dtype=np.int64), "status_wall_s": np.array(self.status_wall_s),
                "command_wall_s": np.array(self.command_wall_s), "compute_s": np.array(self.compute_s),
                "lost_before": np.array(self.lost_before, dtype=np.int64),
                "late": np.array(self.late), "take_s": np.array(self.take_s),
                "events_s": np.array(self.events_s), "publish_s": np.array(self.publish_s)}  # fmt: skip


def _publish_command(proc: ControlProcess) -> None:
    publisher = proc.adaptors.command_publisher
    publisher.ForcedPublish(publisher.GetMyContextFromRoot(proc.simulator.get_context()))


def _start(proc: ControlProcess, timeout_s: float) -> None:
    """Wait for the cell's hello, initialize from it, answer with the start-up torque."""
    started = pump_until(
        proc.lcm, proc.statuses, lambda: proc.statuses.count > 0, time.perf_counter() + timeout_s, links=proc.links
    )
    if not started:
        raise PeerGoneError(f"no status from the cell within {timeout_s:g} s of starting")
    context = proc.simulator.get_mutable_context()
    take_new_messages(proc.adaptors.subscribers, context)
    # A controller started while the cell runs (a restart) starts at the cell's time, its states from what it
    # measures there (the start-up torque from q, v; the admittance model, the ADM and the gains at their
    # initial values); one started beside a new cell gets the hello, stamped -T, and starts at 0.
    t_cell = max(proc.statuses.newest_s, 0.0)
    context.SetTime(proc.config.control.period_s * round(t_cell / proc.config.control.period_s))
    proc.simulator.Initialize()
    _publish_command(proc)


def context_time(proc: ControlProcess) -> float:
    return proc.simulator.get_context().get_time()


def run_control_loop(proc: ControlProcess, duration_s: float, ticks: ControlTicks | None = None) -> ControlTicks:
    """The protocol of the module docstring until the status of t = duration_s was answered, recorded into
    ``ticks``; raises PeerGoneError when no newer status comes within ``lcm.peer_timeout_s``."""
    c = proc.config
    T = c.control.period_s
    timeout = c.lcm.peer_timeout_s
    N = int(round(duration_s / T))
    _start(proc, c.lcm.start_timeout_s)
    ticks = ControlTicks([], [], [], [], [], []) if ticks is None else ticks
    # The last tick answered: none yet (-1), or, after a restart, the one before the cell's time.
    last_k = round(context_time(proc) / T) - 1
    context = proc.simulator.get_mutable_context()
    while last_k < N:
        newer = (last_k + 0.5) * T  # a status of a later tick than the last answered (stamps are whole µs)
        if not pump_until(
            proc.lcm, proc.statuses, lambda t=newer: proc.statuses.seen(t), time.perf_counter() + timeout,
            links=proc.links,
        ):  # fmt: skip
            raise PeerGoneError(f"no status from the cell for {timeout:g} s after t = {max(last_k, 0) * T:.4f} s")
        status_wall = proc.statuses.walls_s[-1]
        started = time.perf_counter()
        k = int(round(proc.statuses.newest_s / T))
        take_new_messages(proc.adaptors.subscribers, context)
        taken = time.perf_counter()
        if last_k >= 0 and k > last_k + 1:  # statuses never came: those ticks are not computed, the clock jumps
            context.SetTime(k * T)
            proc.simulator.Initialize(InitializeParams(suppress_initialization_events=True))
        proc.simulator.AdvanceTo(k * T)
        proc.simulator.AdvancePendingEvents()
        stepped = time.perf_counter()
        _publish_command(proc)
        done = time.perf_counter()
        # Late: the next tick's status was already waiting when the command went out.
        proc.lcm.HandleSubscriptions(0)
        ticks.late.append(proc.statuses.poll() and proc.statuses.seen((k + 0.5) * T))
        ticks.k.append(k)
        ticks.status_wall_s.append(status_wall)
        ticks.command_wall_s.append(done)
        ticks.compute_s.append(done - started)
        ticks.take_s.append(taken - started)
        ticks.events_s.append(stepped - taken)
        ticks.publish_s.append(done - stepped)
        ticks.lost_before.append(k - last_k - 1)
        last_k = k
    flush(proc.lcm, proc.statuses, proc.links)
    return ticks


def control_timeseries(proc: ControlProcess) -> dict[str, np.ndarray]:
    """The standard time series as the controller saw it: its own signals and what it received (q, v, s, Z,
    F_meas, valid, the feature age); the plant's true signals (s_true, F_n, F_t, ...) NaN; p_tool and X_WC by
    the controller's model from the received q."""
    model = proc.control.model
    context = proc.simulator.get_context()
    ts = timeseries_from_log(proc.log_sink, proc.log_rows, context, model.num_joints, fill_missing=False)
    ts["p_tool"], ts["X_WC"] = forward_kinematics(model.plant, None, model.contact_frame, model.camera_frame, ts["q"])
    return fill_unknown(ts, model.num_joints, len(proc.config.camera.features_W_m))


def realtime_summary(ticks: ControlTicks) -> dict[str, object]:
    """metrics.json's ``realtime``: compute time percentiles [µs], the status-to-command latency [µs], the
    fraction of late ticks (the command published after the next status was handled), lost statuses, the
    longest gap between two commands [ms], and the load average of the machine when it was measured."""
    compute_us = 1e6 * np.array(ticks.compute_s)
    latency_us = 1e6 * (np.array(ticks.command_wall_s) - np.array(ticks.status_wall_s))
    late = int(sum(ticks.late))
    gaps = np.diff(ticks.command_wall_s) if len(ticks.command_wall_s) > 1 else np.zeros(1)

    def pct(x: np.ndarray, p: float) -> float:
        return float(np.percentile(x, p)) if len(x) else math.nan

    return {
        "ticks": len(ticks.k),
        "compute_us_p50": pct(compute_us, 50),
        "compute_us_p99": pct(compute_us, 99),
        "compute_us_max": float(compute_us.max()) if len(compute_us) else math.nan,
        "latency_us_p50": pct(latency_us, 50),
        "latency_us_p99": pct(latency_us, 99),
        "latency_us_max": float(latency_us.max()) if len(latency_us) else math.nan,
        "late_tick_fraction": late / len(ticks.k) if ticks.k else math.nan,
        "lost_statuses": int(sum(ticks.lost_before)),
        "take_us_p50": pct(1e6 * np.array(ticks.take_s), 50),
        "events_us_p50": pct(1e6 * np.array(ticks.events_s), 50),
        "publish_us_p50": pct(1e6 * np.array(ticks.publish_s), 50),
        "longest_gap_ms": 1e3 * float(gaps.max()),
        "load_average_1min": os.getloadavg()[0],
    }


def run_control(config: Config, out_dir: Path, *, url: str | None = None) -> dict[str, object]:
    """Run the controller until the cell's status of ``simulation.duration_s`` and write its run folder; the
    metrics (``status`` failed with the reason when the cell was lost)."""
    from drake_vsadmit.analysis.metrics import compute_metrics  # noqa: PLC0415
    from drake_vsadmit.running.lcm_cell import write_ticks  # noqa: PLC0415
    from drake_vsadmit.running.run_folder import STATUS_FAILED, STATUS_OK, write_run  # noqa: PLC0415

    proc = build_control_process(config, url)
    metrics: dict[str, object] = {"status": STATUS_OK, "process": "control"}
    start = time.perf_counter()
    ticks = ControlTicks([], [], [], [], [], [])
    try:
        ticks = run_control_loop(proc, config.simulation.duration_s, ticks=ticks)
    except PeerGoneError as e:
        metrics["status"] = STATUS_FAILED
        t = proc.simulator.get_context().get_time()
        metrics["failure"] = {"reason": str(e), "time_s": t, "system": "control", "kind": "PeerGoneError"}
    wall = time.perf_counter() - start
    ts = control_timeseries(proc)
    if len(ts["t"]):
        metrics.update(compute_metrics(ts, config))
    metrics.update(wall_time_s=wall, sim_time_s=proc.simulator.get_context().get_time(), case=config.case,
                   controller=config.controller, seed=config.seed)  # fmt: skip
    metrics["realtime"] = realtime_summary(ticks)
    # Stale features: a tick whose frame was older than it can be when all is well (row 0: before any frame).
    metrics["realtime"]["stale_feature_ticks"] = int(
        np.sum(ts["feature_age_s"][1:] > expected_frame_age_s(config) + 1e-9)
    )
    metrics["command_link"] = {link.channel: link.counts() for link in proc.links}
    write_run(out_dir, config, metrics, ts)
    write_ticks(out_dir, {**ticks.arrays(), "status_stamp_s": proc.statuses.arrays()["stamp_s"],
                          "status_handled_wall_s": proc.statuses.arrays()["wall_s"]})  # fmt: skip
    return metrics
