"""The LCM adaptors on either side of the boundary of :mod:`drake_vsadmit.station.cell`.

Over LCM each half is its own diagram in its own process.  The cell's side (:func:`AddCellLcm`) publishes the
measurements and applies the commands through a :class:`~drake_vsadmit.systems.torque_driver.TorqueDriver`; the
controller's side (:func:`AddControlLcm`) turns the received messages back into the boundary's
:class:`~drake_vsadmit.station.cell.Measurements` and publishes the torque.  The messages (docs/deploy.md holds
the contract: channels, rates, units, frames and time stamps):

===========  ============================================  ==================================================
channel      type                                          adaptors
===========  ============================================  ==================================================
status       ``lcmt_iiwa_status`` (n joints)               Drake's IiwaStatusSender / IiwaStatusReceiver
command      ``lcmt_iiwa_command``, torque-only            Drake's IiwaCommandSender / IiwaCommandReceiver
wrench       ``lcmt_force_torque`` (ms time stamp)         :class:`WrenchSender` / :class:`WrenchReceiver`
features     ``lcmt_image_features`` (this package's)      :class:`FeaturesSender` / :class:`FeaturesReceiver`
===========  ============================================  ==================================================

Every publisher is forced (``TriggerType.kForced``): the process loops of :mod:`drake_vsadmit.running.lcm_cell`
and :mod:`drake_vsadmit.running.lcm_control` publish at the instants the protocol says, and make every subscriber
take its newest message before the events of a tick (:func:`take_new_messages`), so that a command received
after the status of t_k is the one the driver latches at t_k, as in one process.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from drake import lcmt_force_torque, lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcmInterface
from pydrake.manipulation import (
    IiwaCommandReceiver,
    IiwaCommandSender,
    IiwaControlMode,
    IiwaStatusReceiver,
    IiwaStatusSender,
)
from pydrake.systems.framework import Context, DiagramBuilder, LeafSystem, OutputPort, TriggerType
from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, Multiplexer

from drake_vsadmit.station.cell import Measurements
from drake_vsadmit.station.lcmtypes.lcmt_image_features import lcmt_image_features
from drake_vsadmit.systems.torque_driver import TorqueDriver


@dataclass(frozen=True)
class Channels:
    """The four channel names (the configuration's ``lcm`` section gives them)."""

    status: str = "VSADMIT_STATUS"
    command: str = "VSADMIT_COMMAND"
    wrench: str = "VSADMIT_WRENCH"
    features: str = "VSADMIT_FEATURES"


def utime_of(t_s: float) -> int:
    """A time [s] as LCM's integer microseconds."""
    return int(round(t_s * 1e6))


# -- the messages as plain functions (what the adaptor systems call, and the tests check) --------------------


def wrench_message(F_N: float, n_W: np.ndarray, t_s: float, f_t_W: np.ndarray | None = None) -> lcmt_force_torque:
    """The wrist sensor's force as a world-frame force F n_W + f_t [N] (its normal reading and its tangential
    one, ``f_t_W``, 0 when not given; no torque), stamped t [ms]."""
    msg = lcmt_force_torque()
    msg.timestamp = int(round(t_s * 1e3))  # lcmt_force_torque's stamp is in milliseconds
    f = F_N * np.asarray(n_W, dtype=float) + (0.0 if f_t_W is None else np.asarray(f_t_W, dtype=float))
    msg.fx, msg.fy, msg.fz = (float(c) for c in f)
    msg.tx = msg.ty = msg.tz = 0.0
    return msg


def normal_force_of(msg: lcmt_force_torque, n_W: np.ndarray) -> float:
    """n_W · f [N]: the force along the plane's normal of a world-frame force (a full wrench works too)."""
    return float(n_W[0] * msg.fx + n_W[1] * msg.fy + n_W[2] * msg.fz)


def tangential_force_of(msg: lcmt_force_torque, n_W: np.ndarray) -> np.ndarray:
    """f - (n_W · f) n_W [N, world]: the part of the force along the plane."""
    f = np.array([msg.fx, msg.fy, msg.fz])
    return f - normal_force_of(msg, n_W) * np.asarray(n_W, dtype=float)


def features_message(
    s_px: np.ndarray, Z_m: np.ndarray, valid: np.ndarray, frame_time_s: float, t_s: float
) -> lcmt_image_features:
    """A held camera frame as a message: s = [u1, v1, ..., uN, vN] split into u and v."""
    msg = lcmt_image_features()
    msg.utime = utime_of(t_s)
    msg.frame_time_s = float(frame_time_s)
    msg.num_features = len(Z_m)
    msg.u_px = [float(x) for x in s_px[0::2]]
    msg.v_px = [float(x) for x in s_px[1::2]]
    msg.z_m = [float(x) for x in Z_m]
    msg.valid = [int(x > 0.5) for x in valid]
    return msg


def features_of(msg: lcmt_image_features) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """s (2N, px), Z (N, m), valid (N, 0/1) and the frame time [s] of a features message."""
    s = np.empty(2 * msg.num_features)
    s[0::2], s[1::2] = msg.u_px, msg.v_px
    return s, np.array(msg.z_m, dtype=float), np.array(msg.valid, dtype=float), float(msg.frame_time_s)


# -- the adaptor systems of the two messages Drake has no sender for ---------------------------------------


class WrenchSender(LeafSystem):
    """The wrist sensor's normal and tangential force as an ``lcmt_force_torque`` (:func:`wrench_message`).

    .. pydrake_system::

        name: WrenchSender
        input_ports:
        - F_meas
        - f_t_meas_W
        output_ports:
        - lcmt_force_torque
    """

    def __init__(self, *, n_W: np.ndarray):
        super().__init__()
        self._n_W = np.asarray(n_W, dtype=float)
        self._F = self.DeclareVectorInputPort("F_meas", 1)
        self._f_t = self.DeclareVectorInputPort("f_t_meas_W", 3)
        self.DeclareAbstractOutputPort("lcmt_force_torque", lambda: AbstractValue.Make(lcmt_force_torque()), self._calc)

    def _calc(self, context: Context, output: AbstractValue) -> None:
        F, f_t = self._F.Eval(context)[0], self._f_t.Eval(context)
        output.set_value(wrench_message(F, self._n_W, context.get_time(), f_t))


class WrenchReceiver(LeafSystem):
    """``F_meas`` [N] = n_W · f and ``f_t_meas_W`` [N, world] = f - (n_W · f) n_W of the newest
    ``lcmt_force_torque`` (:func:`normal_force_of`, :func:`tangential_force_of`).

    .. pydrake_system::

        name: WrenchReceiver
        input_ports:
        - lcmt_force_torque
        output_ports:
        - F_meas
        - f_t_meas_W
    """

    def __init__(self, *, n_W: np.ndarray):
        super().__init__()
        self._n_W = np.asarray(n_W, dtype=float)
        self._msg = self.DeclareAbstractInputPort("lcmt_force_torque", AbstractValue.Make(lcmt_force_torque()))
        self.DeclareVectorOutputPort("F_meas", 1, self._calc)
        self.DeclareVectorOutputPort("f_t_meas_W", 3, self._calc_tangential)

    def _calc(self, context: Context, output) -> None:
        output.SetAtIndex(0, normal_force_of(self._msg.Eval(context), self._n_W))

    def _calc_tangential(self, context: Context, output) -> None:
        output.SetFromVector(tangential_force_of(self._msg.Eval(context), self._n_W))


class FeaturesSender(LeafSystem):
    """The held camera frame as an ``lcmt_image_features`` (:func:`features_message`).

    .. pydrake_system::

        name: FeaturesSender
        input_ports:
        - s
        - Z
        - valid
        - frame_time_s
        output_ports:
        - lcmt_image_features
    """

    def __init__(self, *, num_features: int):
        super().__init__()
        N = int(num_features)
        self._s = self.DeclareVectorInputPort("s", 2 * N)
        self._Z = self.DeclareVectorInputPort("Z", N)
        self._valid = self.DeclareVectorInputPort("valid", N)
        self._frame_time = self.DeclareVectorInputPort("frame_time_s", 1)
        self.DeclareAbstractOutputPort(
            "lcmt_image_features", lambda: AbstractValue.Make(lcmt_image_features()), self._calc
        )

    def _calc(self, context: Context, output: AbstractValue) -> None:
        s, Z, valid = self._s.Eval(context), self._Z.Eval(context), self._valid.Eval(context)
        t_frame = self._frame_time.Eval(context)[0]
        output.set_value(features_message(s, Z, valid, t_frame, context.get_time()))


class FeaturesReceiver(LeafSystem):
    """The newest ``lcmt_image_features`` as the boundary's feature ports (:func:`features_of`).

    .. pydrake_system::

        name: FeaturesReceiver
        input_ports:
        - lcmt_image_features
        output_ports:
        - s
        - Z
        - valid
        - frame_time_s

    Before the first message (no features in it): s = 0, Z = 1, every feature invalid and the frame time
    -inf (an infinitely old frame: a controller with a camera-loss policy holds).
    """

    def __init__(self, *, num_features: int):
        super().__init__()
        self._N = N = int(num_features)
        self._msg = self.DeclareAbstractInputPort("lcmt_image_features", AbstractValue.Make(lcmt_image_features()))
        for name, size, index in (("s", 2 * N, 0), ("Z", N, 1), ("valid", N, 2), ("frame_time_s", 1, 3)):
            self.DeclareVectorOutputPort(name, size, self._make_calc(index))

    def _unpack(self, context: Context) -> tuple:
        msg = self._msg.Eval(context)
        if msg.num_features == 0:
            return np.zeros(2 * self._N), np.ones(self._N), np.zeros(self._N), -np.inf
        if msg.num_features != self._N:
            raise RuntimeError(
                f"FeaturesReceiver: a message with {msg.num_features} features, expected {self._N} "
                "(camera.features_W_m)"
            )
        return features_of(msg)

    def _make_calc(self, index: int):
        def calc(context: Context, output) -> None:
            output.SetFromVector(np.atleast_1d(self._unpack(context)[index]))

        return calc


# -- the two sides ----------------------------------------------------------------------------------------


def _publisher(builder: DiagramBuilder, channel: str, lcm_type, lcm: DrakeLcmInterface, cpp: bool):
    return builder.AddNamedSystem(
        f"publish_{channel}",
        LcmPublisherSystem.Make(
            channel=channel,
            lcm_type=lcm_type,
            lcm=lcm,
            publish_triggers={TriggerType.kForced},
            use_cpp_serializer=cpp,
        ),
    )


def _subscriber(builder: DiagramBuilder, channel: str, lcm_type, lcm: DrakeLcmInterface, cpp: bool):
    return builder.AddNamedSystem(
        f"subscribe_{channel}",
        LcmSubscriberSystem.Make(channel=channel, lcm_type=lcm_type, lcm=lcm, use_cpp_serializer=cpp),
    )


def take_new_messages(subscribers: list[LcmSubscriberSystem], root_context: Context) -> None:
    """Make each subscriber's output its newest received message now (its forced update), rather than at the
    simulator's next step: the events pending at the current time then see it."""
    for subscriber in subscribers:
        subscriber.ExecuteForcedEvents(subscriber.GetMyMutableContextFromRoot(root_context), publish=False)


@dataclass
class CellLcm:
    """The cell's adaptors: the driver, the publishers (forced, in the order features, wrench, status) and the
    command subscriber."""

    driver: TorqueDriver
    features_publisher: LcmPublisherSystem
    wrench_publisher: LcmPublisherSystem
    status_publisher: LcmPublisherSystem
    command_subscriber: LcmSubscriberSystem
    #: The command receiver's stamp of the newest command [s] (its ``time`` output).
    command_time: OutputPort


def AddCellLcm(
    builder: DiagramBuilder,
    *,
    measurements: Measurements,
    tau_input,
    driver: TorqueDriver,
    lcm: DrakeLcmInterface,
    channels: Channels,
    n_W: np.ndarray,
    num_features: int,
    f_t_meas_W: OutputPort | None = None,
) -> CellLcm:
    """Connect the cell's measurements to the publishers and the command subscriber, through ``driver``, to
    the arm's torque input ``tau_input``.  Status: q, v measured; position_commanded = q (torque-only);
    torque_commanded the newest command, torque_measured what the driver applies, torque_external 0.  The wrench:
    the normal force and ``f_t_meas_W``, the sensor's tangential force (0 when None)."""
    n = driver.get_output_port(0).size()
    connect = builder.Connect
    command = _subscriber(builder, channels.command, lcmt_iiwa_command, lcm, cpp=True)
    receiver = builder.AddNamedSystem(
        "command_receiver", IiwaCommandReceiver(num_joints=n, control_mode=IiwaControlMode.kTorqueOnly)
    )
    split = builder.AddNamedSystem("split_state", Demultiplexer([n, n]))
    connect(measurements.state, split.get_input_port())
    connect(command.get_output_port(), receiver.GetInputPort("lcmt_iiwa_command"))
    connect(split.get_output_port(0), receiver.GetInputPort("position_measured"))
    builder.AddSystem(driver)
    connect(receiver.GetOutputPort("torque"), driver.GetInputPort("tau_commanded"))
    connect(receiver.GetOutputPort("time"), driver.GetInputPort("command_time_s"))
    connect(measurements.state, driver.GetInputPort("state"))
    connect(driver.GetOutputPort("tau"), tau_input)

    status = builder.AddNamedSystem("status_sender", IiwaStatusSender(num_joints=n))
    connect(split.get_output_port(0), status.GetInputPort("position_commanded"))
    connect(split.get_output_port(0), status.GetInputPort("position_measured"))
    connect(split.get_output_port(1), status.GetInputPort("velocity_estimated"))
    connect(receiver.GetOutputPort("torque"), status.GetInputPort("torque_commanded"))
    connect(driver.GetOutputPort("tau"), status.GetInputPort("torque_measured"))
    zero = builder.AddNamedSystem("zero_torque_external", ConstantVectorSource(np.zeros(n)))
    connect(zero.get_output_port(), status.GetInputPort("torque_external"))
    status_pub = _publisher(builder, channels.status, lcmt_iiwa_status, lcm, cpp=True)
    connect(status.get_output_port(), status_pub.get_input_port())

    wrench = builder.AddNamedSystem("wrench_sender", WrenchSender(n_W=n_W))
    connect(measurements.F_meas, wrench.GetInputPort("F_meas"))
    if f_t_meas_W is None:  # a sensor that reads only the normal force
        f_t_meas_W = builder.AddNamedSystem("no_tangential_force", ConstantVectorSource(np.zeros(3))).get_output_port()
    connect(f_t_meas_W, wrench.GetInputPort("f_t_meas_W"))
    wrench_pub = _publisher(builder, channels.wrench, lcmt_force_torque, lcm, cpp=False)
    connect(wrench.get_output_port(), wrench_pub.get_input_port())
    features = builder.AddNamedSystem("features_sender", FeaturesSender(num_features=num_features))
    for name in ("s", "Z", "valid", "frame_time_s"):
        connect(getattr(measurements, name), features.GetInputPort(name))
    features_pub = _publisher(builder, channels.features, lcmt_image_features, lcm, cpp=False)
    connect(features.get_output_port(), features_pub.get_input_port())
    return CellLcm(
        driver=driver,
        features_publisher=features_pub,
        wrench_publisher=wrench_pub,
        status_publisher=status_pub,
        command_subscriber=command,
        command_time=receiver.GetOutputPort("time"),
    )


@dataclass
class ControlLcm:
    """The controller's adaptors: the measurements from the subscribers, and the command publisher."""

    measurements: Measurements
    #: The wrist sensor's tangential force (for control.friction_compensation: measured_wrench).
    f_t_meas_W: OutputPort
    subscribers: list[LcmSubscriberSystem]
    status_subscriber: LcmSubscriberSystem
    command_publisher: LcmPublisherSystem
    #: The status receiver's stamp of the newest status [s].
    status_time: OutputPort
    #: The command sender's ``time`` input (the command is stamped with the status time it answers).
    command_sender: IiwaCommandSender


def AddControlLcm(
    builder: DiagramBuilder,
    *,
    lcm: DrakeLcmInterface,
    channels: Channels,
    num_joints: int,
    num_features: int,
    n_W: np.ndarray,
) -> ControlLcm:
    """The subscribers and receivers that make the boundary's measurements; :func:`connect_command` adds the
    command's way out."""
    n = num_joints
    connect = builder.Connect
    status = _subscriber(builder, channels.status, lcmt_iiwa_status, lcm, cpp=True)
    status_rx = builder.AddNamedSystem("status_receiver", IiwaStatusReceiver(num_joints=n))
    connect(status.get_output_port(), status_rx.get_input_port())
    state = builder.AddNamedSystem("join_state", Multiplexer([n, n]))
    connect(status_rx.GetOutputPort("position_measured"), state.get_input_port(0))
    connect(status_rx.GetOutputPort("velocity_estimated"), state.get_input_port(1))
    wrench = _subscriber(builder, channels.wrench, lcmt_force_torque, lcm, cpp=False)
    wrench_rx = builder.AddNamedSystem("wrench_receiver", WrenchReceiver(n_W=n_W))
    connect(wrench.get_output_port(), wrench_rx.get_input_port())
    features = _subscriber(builder, channels.features, lcmt_image_features, lcm, cpp=False)
    features_rx = builder.AddNamedSystem("features_receiver", FeaturesReceiver(num_features=num_features))
    connect(features.get_output_port(), features_rx.get_input_port())
    measurements = Measurements(
        state=state.get_output_port(),
        F_meas=wrench_rx.GetOutputPort("F_meas"),
        s=features_rx.GetOutputPort("s"),
        Z=features_rx.GetOutputPort("Z"),
        valid=features_rx.GetOutputPort("valid"),
        frame_time_s=features_rx.GetOutputPort("frame_time_s"),
    )
    sender = builder.AddNamedSystem(
        "command_sender", IiwaCommandSender(num_joints=n, control_mode=IiwaControlMode.kTorqueOnly)
    )
    publisher = _publisher(builder, channels.command, lcmt_iiwa_command, lcm, cpp=True)
    connect(sender.get_output_port(), publisher.get_input_port())
    connect(status_rx.GetOutputPort("time_measured"), sender.GetInputPort("time"))
    return ControlLcm(
        measurements=measurements,
        f_t_meas_W=wrench_rx.GetOutputPort("f_t_meas_W"),
        subscribers=[features, wrench, status],
        status_subscriber=status,
        command_publisher=publisher,
        status_time=status_rx.GetOutputPort("time_measured"),
        command_sender=sender,
    )


def connect_command(builder: DiagramBuilder, control_lcm: ControlLcm, tau: OutputPort) -> None:
    """The control half's torque (the boundary's ``tau``) into the command sender."""
    builder.Connect(tau, control_lcm.command_sender.GetInputPort("torque"))
