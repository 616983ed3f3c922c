"""``vsadmit cell`` and ``vsadmit control`` as two processes on a UDP multicast bus of their own.

Lockstep: the cell advances one period per command, so the two-process run must be the one-process run
(``build_diagram``).  Predicted difference: none.  Every message carries float64 values unchanged (the wrench as
F n with n = +z, read back as n · f: 0·0 + 0·0 + 1·F = F exactly), the command answering the status of t_k is
latched by the driver at t_k as the controller's discrete state is in one process, and both processes run the
same blocks on the same inputs.  So the signals are compared bit for bit.  One documented difference: row 0 of
what the control process logs as *received* features (s, Z, valid, feature age) is the receiver's value before
the cell's first frame, since the controller initializes on the cell's hello, before the cell's sensors take
their first sample (the controller's start-up torque reads only q and v); the cell's row 0 holds the frame.

Each test has its own bus ``udpm://239.255.x.y:port?ttl=0`` so that tests running at once do not cross.
"""

import concurrent.futures
import itertools
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from drake_vsadmit.config import case_path, load_config, replace
from drake_vsadmit.running.run_folder import load_metrics, load_timeseries
from drake_vsadmit.running.simulate import run_simulation

ROOT = Path(__file__).resolve().parents[2]
DURATION_S = 0.3
_COUNTER = itertools.count()
#: What the control process logs of the measurements it received (row 0: see the module docstring).
RECEIVED = ("s", "Z", "valid", "feature_age_s")
#: The plant's truth that only the cell has, and the controller's signals that only the control has.
CELL_KEYS = ("q", "v", "tau_applied", "s", "s_true", "Z", "F_n", "F_meas", "F_t", "force_valid", "valid",
             "feature_age_s", "p_tool", "X_WC", "s_d", "F_d", "p_d")  # fmt: skip
CONTROL_KEYS = ("q", "v", "F_meas", "tau_cmd", "tau_applied", "s_d", "s_r", "F_d", "p_d", "p_r", "k", "r", "e_c",
                "xi", "p_tool", "X_WC")  # fmt: skip


def bus_url() -> str:
    """A multicast group and port of this test alone (the process id and a counter), host-local (ttl=0)."""
    n = os.getpid() * 16 + next(_COUNTER)
    return f"udpm://239.255.{20 + n % 200}.{(n // 200) % 250 + 1}:{20000 + n % 20000}?ttl=0"


def vsadmit(*args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.Popen(
        [sys.executable, "-m", "drake_vsadmit", *args], cwd=ROOT, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def vsadmit_on_cue(*args: str) -> tuple[subprocess.Popen, Callable[[], None]]:
    """``vsadmit ARGS`` in a process that imports the package and the command's modules first, then waits for a
    line on its stdin: the returned ``go()`` starts the command.  A controller started so has no seconds of imports
    between its cue and its first status (what the restart test checks begins there)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    # No cue (the test failed before it, and its stdin closed): the process ends without running the command.
    code = (
        "import sys; import drake_vsadmit.running.lcm_cell, drake_vsadmit.running.lcm_control; "
        "from drake_vsadmit.cli import main; sys.exit(main(sys.argv[1:]) if sys.stdin.readline() else 0)"
    )
    process = subprocess.Popen(
        [sys.executable, "-c", code, *args], cwd=ROOT, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip

    def go() -> None:
        process.stdin.write("go\n")
        process.stdin.flush()  # (left open: communicate() closes it)

    return process, go


def finish(process: subprocess.Popen, timeout_s: float = 240.0) -> tuple[int, str]:
    _, err = process.communicate(timeout=timeout_s)
    return process.returncode, err


@pytest.fixture(scope="module")
def lockstep_pair(tmp_path_factory):
    out = tmp_path_factory.mktemp("lockstep")
    url = bus_url()
    common = ["--duration", str(DURATION_S), "--lcm-url", url, "--lockstep"]
    cell = vsadmit("cell", *common, "--out", str(out / "cell"))
    control = vsadmit("control", *common, "--out", str(out / "control"))
    (rc_control, err_control), (rc_cell, err_cell) = finish(control), finish(cell)
    assert (rc_cell, rc_control) == (0, 0), err_cell + err_control
    return out


@pytest.fixture(scope="module")
def in_process():
    return run_simulation(load_config(case_path("case1")), duration_s=DURATION_S).timeseries


def test_lockstep_two_processes_are_the_one_process_run_bit_for_bit(lockstep_pair, in_process):
    cell, control = load_timeseries(lockstep_pair / "cell"), load_timeseries(lockstep_pair / "control")
    np.testing.assert_array_equal(cell["t"], in_process["t"])
    np.testing.assert_array_equal(control["t"], in_process["t"])
    for key in CELL_KEYS:
        np.testing.assert_array_equal(cell[key], in_process[key], err_msg=f"cell: {key}")
    for key in CONTROL_KEYS:
        np.testing.assert_array_equal(control[key], in_process[key], err_msg=f"control: {key}")
    for key in RECEIVED:
        np.testing.assert_array_equal(control[key][1:], in_process[key][1:], err_msg=f"control received: {key}")
    # Row 0 of the received frame: the receiver before any features message (every feature invalid).
    np.testing.assert_array_equal(control["valid"][0], 0.0)


def test_lockstep_folders_say_what_each_process_did(lockstep_pair):
    cell, control = load_metrics(lockstep_pair / "cell"), load_metrics(lockstep_pair / "control")
    assert cell["status"] == control["status"] == "ok"
    assert cell["hold_ticks"] == 0 and cell["commands_late"] == 0  # lockstep: every command before its tick
    rt = control["realtime"]
    assert rt["ticks"] == round(DURATION_S / 1e-3) + 1  # the statuses of t_0 ... t_N, each answered once
    assert rt["lost_statuses"] == 0 and rt["stale_feature_ticks"] == 0  # a frame per tick, 1 ms old
    assert rt["compute_us_p50"] > 0 and rt["compute_us_max"] >= rt["compute_us_p99"] >= rt["compute_us_p50"]
    # The controller's signals are the control folder's: NaN in the cell's.
    assert np.all(np.isnan(load_timeseries(lockstep_pair / "cell")["tau_cmd"]))


def test_control_stops_with_one_line_when_the_cell_is_gone(tmp_path):
    """The cell runs 0.1 s and ends; the controller, told to run 0.5 s, waits lcm.peer_timeout_s (here 0.5 s)
    for the next status, then stops: exit 1, one line, its run folder kept."""
    url = bus_url()
    peer = ["--set", "lcm.peer_timeout_s=0.5"]
    cell = vsadmit("cell", "--duration", "0.1", "--lockstep", "--lcm-url", url, "--out", str(tmp_path / "cell"), *peer)
    control = vsadmit("control", "--duration", "0.5", "--lcm-url", url, "--out", str(tmp_path / "control"), *peer)
    rc_control, err = finish(control)
    assert finish(cell)[0] == 0
    assert rc_control == 1
    lines = [line for line in err.splitlines() if not line.startswith("INFO:drake")]
    assert len(lines) == 1 and "no status from the cell for 0.5 s after t = 0.1000 s" in lines[0], err
    metrics = load_metrics(tmp_path / "control")
    assert metrics["status"] == "failed" and metrics["failure"]["kind"] == "PeerGoneError"
    assert len(load_timeseries(tmp_path / "control")["t"]) == 101  # t = 0 ... 0.1 s, what it computed


#: A short task whose contact starts early: approach over 0.5 s, the force command from 0.6 s.
EARLY_CONTACT = ["--set", "trajectory.approach_end_s=0.5", "--set", "trajectory.hold_end_s=0.6",
                 "--set", "trajectory.force_start_s=0.6"]  # fmt: skip
#: Ten times slower than real time: the protocol of real time (the driver's expiry, the cell's wait for each
#: command) on a shared test machine whose Python loop cannot hold 1 kHz (docs/deploy.md, 'Measured').
STRETCHED = ["--set", "simulation.simulator.target_realtime_rate=0.1"]


class StatusListener:
    """The test's own subscriber on the bus: how far the cell has simulated (its newest status stamp)."""

    def __init__(self, url: str, channel: str = "VSADMIT_STATUS"):
        from drake import lcmt_iiwa_status  # noqa: PLC0415
        from pydrake.lcm import DrakeLcm  # noqa: PLC0415

        self.lcm, self.t_s = DrakeLcm(url), -1.0
        self.lcm.Subscribe(channel, lambda data: setattr(self, "t_s", lcmt_iiwa_status.decode(data).utime * 1e-6))

    def wait_for(self, t_s: float, timeout_s: float) -> bool:
        give_up = time.monotonic() + timeout_s
        while self.t_s < t_s and time.monotonic() < give_up:
            self.lcm.HandleSubscriptions(10)
        return self.t_s >= t_s


def test_lost_statuses_and_late_commands_are_counted_and_survived(tmp_path):
    """Stretched real time, 0.4 s: 10 % of the statuses lost, every command 2 ms late (faults: entries).

    Predicted: of the ~400 statuses the link loses Binomial(400, 0.1) ≈ 40 ± 6, each a tick the controller
    skips (it answers the next one), so lost_statuses >= the link's count.  A command 2 ms late (20 ms of wall
    time at the stretch 0.1) arrives after the cell stopped waiting for it (0.3 ms), so the ticks apply older
    ones: 2 ms or more in the median (a cell preempted for longer than 20 ms between its status and its latch, as
    on a loaded machine, can still find one on time; the controller's compute adds ticks); the driver holds only
    where the age exceeds the 50 ms expiry."""
    url = bus_url()
    faults = ["--set", "faults.status_drop_probability=0.1", "--set", "faults.command_delay_s=0.002"]
    common = ["--duration", "0.4", "--lcm-url", url, *STRETCHED, *faults]
    cell = vsadmit("cell", *common, "--out", str(tmp_path / "cell"))
    control = vsadmit("control", *common, "--out", str(tmp_path / "control"))
    (rc_control, err_control), (rc_cell, err_cell) = finish(control), finish(cell)
    assert (rc_cell, rc_control) == (0, 0), err_cell + err_control
    cell_metrics, control_metrics = load_metrics(tmp_path / "cell"), load_metrics(tmp_path / "control")
    dropped = cell_metrics["status_link"]["VSADMIT_STATUS"]["dropped"]
    assert 20 <= dropped <= 60  # 40 ± 3.3 sigma
    assert control_metrics["realtime"]["lost_statuses"] >= dropped - 1  # the last status is re-sent until answered
    ticks = np.load(tmp_path / "cell" / "lcm_ticks.npz")
    t, stamp = np.load(tmp_path / "cell" / "timeseries.npz")["t"], ticks["command_time_s"]
    age_ms = 1e3 * (t[1:] - 1e-3 - stamp[1:])  # row k: the command the driver latched at t_k-1
    answered = stamp[1:] >= 0.0  # not the start-up command (the handshake's, stamped -T)
    assert answered.sum() > 300
    assert np.median(age_ms[answered]) >= 2.0 - 1e-6
    held = ticks["holding"][1:] > 0.5  # row k: the latch of t_k-1, like the age
    assert np.all(age_ms[held] > 50.0) and held.mean() < 0.05  # the watchdog held exactly where it had to


def _killed_mid_contact(out: Path) -> Path:
    """The cell of a 1.3 s run whose controller is SIGKILLed once the cell has simulated 1.0 s."""
    url = bus_url()
    listener = StatusListener(url)
    common = ["--duration", "1.3", "--lcm-url", url, *EARLY_CONTACT, *STRETCHED]
    cell = vsadmit("cell", *common, "--out", str(out / "cell"))
    control = vsadmit("control", *common, "--out", str(out / "control"))
    assert listener.wait_for(1.0, timeout_s=240), "the cell did not reach t = 1.0 s"
    control.send_signal(signal.SIGKILL)
    control.wait()
    rc_cell, err = finish(cell)
    assert rc_cell == 0, err
    return out / "cell"


def _restarted(out: Path) -> Path:
    """A 2 s run whose controller is SIGKILLed at 1.0 s and a new one started at 1.1 s; the folder of both runs."""
    url = bus_url()
    listener = StatusListener(url)
    # 2 s: cued at 1.1 s, the new process (its imports done before, vsadmit_on_cue) builds and takes its first
    # status in well under 0.4 s of the cell's time (4 s of wall; 0.03 s measured at a load of 5 on 2 cores), and
    # then has more than 0.5 s of contact to hold.
    common = ["--duration", "2.0", "--lcm-url", url, *EARLY_CONTACT, *STRETCHED]
    cell = vsadmit("cell", *common, "--out", str(out / "cell"))
    first = vsadmit("control", *common, "--out", str(out / "control_1"))
    second, go = vsadmit_on_cue("control", *common, "--out", str(out / "control_2"))
    try:
        assert listener.wait_for(1.0, timeout_s=240), "the cell did not reach t = 1.0 s"
        first.send_signal(signal.SIGKILL)
        first.wait()
        assert listener.wait_for(1.1, timeout_s=120)
    except AssertionError:
        for process in (cell, first, second):
            process.kill()
        raise
    go()
    (rc_second, err_second), (rc_cell, err_cell) = finish(second), finish(cell)
    assert (rc_cell, rc_second) == (0, 0), err_cell + err_second
    return out


@pytest.fixture(scope="module")
def killed_controllers(tmp_path_factory) -> dict[str, concurrent.futures.Future]:
    """The two stretched runs whose controller is killed, side by side (each waits on the clock, not the CPU: 20 s
    of wall time for both instead of 33 one after the other); each test takes its own (its failure is its own)."""
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=2)
    futures = {"killed": pool.submit(_killed_mid_contact, tmp_path_factory.mktemp("killed")),
               "restarted": pool.submit(_restarted, tmp_path_factory.mktemp("restarted"))}  # fmt: skip
    pool.shutdown(wait=False)
    yield futures
    concurrent.futures.wait(futures.values())


def test_cell_holds_the_arm_when_the_controller_is_killed_mid_contact(killed_controllers):
    """Real time, stretched tenfold (STRETCHED).  The controller is killed once the cell has simulated 1.0 s
    (0.4 s into contact); the driver holds within lcm.command_expiry_s of the last command, the hold is logged,
    and the contact force stays below 2 F_d.  Predicted: the hold takes away the pressing torque, so the force
    falls towards what gravity compensation and damping leave (about 0 N); no spike."""
    folder = killed_controllers["killed"].result()
    ts = load_timeseries(folder)
    ticks = np.load(folder / "lcm_ticks.npz")
    holding = ticks["holding"] > 0.5
    killed = ts["t"] >= 1.0
    assert holding[killed].any(), "the driver never held after the kill"
    first_hold = np.argmax(holding & killed)
    last_command = ticks["command_time_s"][first_hold - 1]
    # Row k holds the driver's latch of t_k-1 (drake_vsadmit.running.signals): the hold was latched at the first
    # tick at which the last command was older than the expiry, so at most one period after it expired.
    latched_s = ts["t"][first_hold] - 1e-3
    assert 0.05 < latched_s - last_command <= 0.05 + 1e-3 + 1e-9
    assert np.all(holding[first_hold:]), "the hold lasts to the end (no controller came back)"
    F_d = ts["F_d"].max()
    assert ts["F_n"][(ts["t"] >= 0.9) & (ts["t"] < 1.0)].max() > 0.2 * F_d, "no contact before the kill"
    assert ts["F_n"][killed].max() < 2.0 * F_d


def test_a_restarted_controller_takes_over_without_a_force_spike(killed_controllers):
    """Stretched real time.  The controller is killed at 1.0 s (the driver holds from about 1.05 s) and a new one
    started at about 1.1 s: it waits for a status, starts at the cell's time with its states from what it
    measures (the start-up torque from q and v, the admittance model, the ADM and the gains at their initial
    values), and takes over: the hold ends, and the contact force stays below 2 F_d.  Predicted: during the hold
    the force falls towards 0; the new controller's force law then brings it back to F_d from there, as at the
    start of contact, with no spike."""
    out = killed_controllers["restarted"].result()
    ts = load_timeseries(out / "cell")
    holding = np.load(out / "cell" / "lcm_ticks.npz")["holding"] > 0.5
    t_restart = load_timeseries(out / "control_2")["t"][0]
    assert t_restart >= 1.1 - 1e-9
    assert holding[(ts["t"] > 1.0) & (ts["t"] < t_restart)].any(), "no hold between the kill and the restart"
    after = ts["t"] > t_restart + 0.01
    # Took over: no hold at the end, and (a loaded machine can stall it past the expiry now and then) a hold in
    # under 5 % of the ticks after the restart.
    assert not holding[-100:].any() and holding[after].mean() < 0.05, "the new controller did not take over"
    assert ts["t"][-1] - t_restart > 0.5  # it held the contact for a while
    F_d = ts["F_d"].max()
    assert ts["F_n"][ts["t"] >= 1.0].max() < 2.0 * F_d


def test_lockstep_with_the_drivers_gravity_and_the_measured_wrench(tmp_path):
    """robot.driver_adds_gravity and control.friction_compensation: measured_wrench over LCM, against the same
    configuration in one process.  Predicted: not bit for bit, to rounding: in one process the two gravity
    offsets cancel at every evaluation of the continuous q(t), over LCM at the latched q_k, so each applied
    torque differs by a few ulps of |g(q)| (about 1e-15 Nm); the tangential force travels exactly (n = +z)."""
    url = bus_url()
    changes = ["--set", "robot.driver_adds_gravity=true", "--set", "control.friction_compensation=measured_wrench"]
    common = ["--duration", str(DURATION_S), "--lcm-url", url, "--lockstep", *changes]
    cell = vsadmit("cell", *common, "--out", str(tmp_path / "cell"))
    control = vsadmit("control", *common, "--out", str(tmp_path / "control"))
    (rc_control, err_control), (rc_cell, err_cell) = finish(control), finish(cell)
    assert (rc_cell, rc_control) == (0, 0), err_cell + err_control
    both = {"robot.driver_adds_gravity": True, "control.friction_compensation": "measured_wrench"}
    config = replace(load_config(case_path("case1")), **both)
    ref = run_simulation(config, duration_s=DURATION_S).timeseries
    cell_ts, control_ts = load_timeseries(tmp_path / "cell"), load_timeseries(tmp_path / "control")
    for key in ("q", "v", "F_n", "F_meas", "s", "tau_applied"):
        np.testing.assert_allclose(cell_ts[key], ref[key], rtol=1e-9, atol=1e-9, err_msg=f"cell: {key}")
    for key in ("tau_cmd", "s_r", "p_r", "e_c"):
        np.testing.assert_allclose(control_ts[key], ref[key], rtol=1e-9, atol=1e-9, err_msg=f"control: {key}")
