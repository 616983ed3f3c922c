"""The LCM adaptors, in one process over ``memq://``: what the cell's side publishes, the controller's side
reads back bit for bit, and the command it sends is what the driver latches."""

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.station.cell import Measurements
from drake_vsadmit.station.lcm import (
    AddCellLcm,
    AddControlLcm,
    Channels,
    FeaturesReceiver,
    connect_command,
    features_message,
    features_of,
    normal_force_of,
    take_new_messages,
    tangential_force_of,
    wrench_message,
)
from drake_vsadmit.station.lcmtypes.lcmt_image_features import lcmt_image_features
from drake_vsadmit.systems.torque_driver import TorqueDriver

N_JOINTS, N_FEATURES = 6, 4
RNG = np.random.default_rng(7)
STATE = RNG.normal(size=2 * N_JOINTS)
S_PX, Z_M = RNG.uniform(100, 900, 2 * N_FEATURES), RNG.uniform(0.2, 0.5, N_FEATURES)
VALID = np.array([1.0, 0.0, 1.0, 1.0])
F_N, FRAME_TIME_S = 9.87654321, -0.0123
F_T_W = np.array([0.25, -0.5, 0.0])  # a tangential force on the plane z = const


def test_wrench_message_carries_the_normal_force_along_n_and_a_millisecond_stamp():
    msg = wrench_message(F_N, np.array([0.0, 0.0, 1.0]), 0.013)
    assert msg.timestamp == 13  # ms, not µs
    assert (msg.fx, msg.fy, msg.tx, msg.ty, msg.tz) == (0.0, 0.0, 0.0, 0.0, 0.0)
    assert normal_force_of(msg, np.array([0.0, 0.0, 1.0])) == F_N  # exact along an axis
    n = np.array([0.6, 0.0, 0.8])
    assert normal_force_of(wrench_message(F_N, n, 0.0), n) == pytest.approx(F_N, rel=1e-15)


def test_wrench_message_carries_the_tangential_force_exactly_along_an_axis_normal():
    n, f_t = np.array([0.0, 0.0, 1.0]), np.array([0.3125, -1.75, 0.0])
    msg = wrench_message(F_N, n, 0.0, f_t)
    assert normal_force_of(msg, n) == F_N
    np.testing.assert_array_equal(tangential_force_of(msg, n), f_t)
    n = np.array([0.6, 0.0, 0.8])
    f_t = np.array([0.8, 0.0, -0.6]) * 1.5  # along the plane of this normal
    np.testing.assert_allclose(tangential_force_of(wrench_message(F_N, n, 0.0, f_t), n), f_t, atol=1e-14)


def test_features_message_round_trip_is_exact():
    s, Z, valid, t_frame = features_of(features_message(S_PX, Z_M, VALID, FRAME_TIME_S, 0.002))
    np.testing.assert_array_equal(s, S_PX)
    np.testing.assert_array_equal(Z, Z_M)
    np.testing.assert_array_equal(valid, VALID)
    assert t_frame == FRAME_TIME_S


def test_features_receiver_before_a_message_and_with_the_wrong_count():
    rx = FeaturesReceiver(num_features=N_FEATURES)
    ctx = rx.CreateDefaultContext()
    rx.get_input_port().FixValue(ctx, lcmt_image_features())
    np.testing.assert_array_equal(rx.GetOutputPort("valid").Eval(ctx), 0.0)
    assert rx.GetOutputPort("frame_time_s").Eval(ctx)[0] == -np.inf
    rx.get_input_port().FixValue(ctx, features_message(S_PX[:6], Z_M[:3], VALID[:3], 0.0, 0.0))
    with pytest.raises(RuntimeError, match="3 features, expected 4"):
        rx.GetOutputPort("s").Eval(ctx)


def _cell_side(lcm, channels):
    """The cell's adaptors around constant measurements (no plant: the values are what is checked)."""
    builder = DiagramBuilder()
    src = {
        name: builder.AddSystem(ConstantVectorSource(value)).get_output_port()
        for name, value in (
            ("state", STATE),
            ("F_meas", [F_N]),
            ("s", S_PX),
            ("Z", Z_M),
            ("valid", VALID),
            ("frame_time_s", [FRAME_TIME_S]),
        )
    }
    f_t = builder.AddSystem(ConstantVectorSource(F_T_W)).get_output_port()
    config = Config()
    driver = TorqueDriver(
        model=ArmModel.from_config(config), period_s=1e-3, expiry_s=0.05, damping_Nm_s_per_rad=np.full(N_JOINTS, 2.0)
    )
    applied = builder.AddSystem(VectorLogSink(N_JOINTS))
    cell = AddCellLcm(
        builder,
        measurements=Measurements(**src),
        tau_input=applied.get_input_port(),
        driver=driver,
        lcm=lcm,
        channels=channels,
        n_W=np.array([0.0, 0.0, 1.0]),
        num_features=N_FEATURES,
        f_t_meas_W=f_t,
    )
    return builder.Build(), cell


def _control_side(lcm, channels, tau):
    builder = DiagramBuilder()
    control = AddControlLcm(
        builder, lcm=lcm, channels=channels, num_joints=N_JOINTS, num_features=N_FEATURES, n_W=np.array([0, 0, 1.0])
    )
    connect_command(builder, control, builder.AddSystem(ConstantVectorSource(tau)).get_output_port())
    return builder.Build(), control


def test_measurements_and_command_round_trip_over_memq():
    lcm, channels = DrakeLcm("memq://"), Channels()
    cell_diagram, cell = _cell_side(lcm, channels)
    tau = RNG.normal(size=N_JOINTS)
    control_diagram, control = _control_side(lcm, channels, tau)
    cell_ctx, control_ctx = cell_diagram.CreateDefaultContext(), control_diagram.CreateDefaultContext()
    cell_ctx.SetTime(0.004)
    for publisher in (cell.features_publisher, cell.wrench_publisher, cell.status_publisher):
        publisher.ForcedPublish(publisher.GetMyContextFromRoot(cell_ctx))
    assert lcm.HandleSubscriptions(0) == 3
    take_new_messages(control.subscribers, control_ctx)
    m = control.measurements
    np.testing.assert_array_equal(m.state.Eval(m.state.get_system().GetMyContextFromRoot(control_ctx)), STATE)
    for name, expected in (
        ("F_meas", [F_N]),
        ("s", S_PX),
        ("Z", Z_M),
        ("valid", VALID),
        ("frame_time_s", [FRAME_TIME_S]),
    ):
        port = getattr(m, name)
        np.testing.assert_array_equal(port.Eval(port.get_system().GetMyContextFromRoot(control_ctx)), expected, name)
    np.testing.assert_array_equal(
        control.f_t_meas_W.Eval(control.f_t_meas_W.get_system().GetMyContextFromRoot(control_ctx)), F_T_W
    )
    assert control.status_time.Eval(control.status_time.get_system().GetMyContextFromRoot(control_ctx))[0] == 0.004

    # The command answers the status: stamped with its time, the torque bit for bit, latched by the driver.
    publisher = control.command_publisher
    publisher.ForcedPublish(publisher.GetMyContextFromRoot(control_ctx))
    assert lcm.HandleSubscriptions(0) == 1
    take_new_messages([cell.command_subscriber], cell_ctx)
    assert cell.command_time.Eval(cell.command_time.get_system().GetMyContextFromRoot(cell_ctx))[0] == 0.004
    simulator = Simulator(cell_diagram, cell_ctx)
    simulator.Initialize()  # the driver latches at initialization: a fresh command (age 0)
    driver_ctx = cell.driver.GetMyContextFromRoot(simulator.get_context())
    np.testing.assert_array_equal(cell.driver.GetOutputPort("tau").Eval(driver_ctx), tau)
    assert cell.driver.GetOutputPort("holding").Eval(driver_ctx)[0] == 0.0


def test_driver_holds_on_a_stale_command():
    lcm, channels = DrakeLcm("memq://"), Channels()
    cell_diagram, cell = _cell_side(lcm, channels)
    control_diagram, control = _control_side(lcm, channels, np.full(N_JOINTS, 5.0))
    control_ctx = control_diagram.CreateDefaultContext()
    cell_ctx = cell_diagram.CreateDefaultContext()
    cell.status_publisher.ForcedPublish(cell.status_publisher.GetMyContextFromRoot(cell_ctx))  # status at t = 0
    lcm.HandleSubscriptions(0)
    take_new_messages(control.subscribers, control_ctx)
    control.command_publisher.ForcedPublish(control.command_publisher.GetMyContextFromRoot(control_ctx))
    lcm.HandleSubscriptions(0)
    take_new_messages([cell.command_subscriber], cell_ctx)
    simulator = Simulator(cell_diagram, cell_ctx)
    simulator.Initialize()
    driver, ctx = cell.driver, cell.driver.GetMyContextFromRoot(simulator.get_context())
    simulator.AdvanceTo(0.0505)  # the ticks up to 0.050 still apply the command of t = 0 (age <= 0.05)
    np.testing.assert_array_equal(driver.GetOutputPort("tau").Eval(ctx), 5.0)
    simulator.AdvanceTo(0.0515)  # at 0.051 it is 51 ms old: hold, g(q) - D v
    q, v = STATE[:N_JOINTS], STATE[N_JOINTS:]
    np.testing.assert_allclose(driver.GetOutputPort("tau").Eval(ctx), driver.gravity(q) - 2.0 * v, rtol=1e-14)
    assert driver.GetOutputPort("holding").Eval(ctx)[0] == 1.0
