"""The skeleton of our diagram: what being seven Python LeafSystems costs, with none of their arithmetic.

``benchmarks/bench.py`` times it as the run "skeleton": the floor's diagram (plant and surface driven by Drake's
C++ ``InverseDynamicsController`` at 1 kHz), plus seven do-nothing Python systems with the names, ports, events
and cache entries of Case 1 LTASMC's blocks, wired as ``drake_vsadmit.station.control.AddVisionAdmittanceControl`` wires
them, making per tick the same Python callbacks, the same input-port and cache Evals, the same discrete-state
writes and the same plant queries of the controller's own model, and logged by the same multiplexed sink.
Every value they write is a constant (the plant is driven by the C++ controller), every kernel and solve is left
out.  Its time less the floor's is the part of our tick that no arithmetic, compiled or not, can remove while
every block is a Python ``LeafSystem``.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialAcceleration, SpatialForce, SpatialVelocity
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem, ValueProducer
from pydrake.systems.primitives import LogVectorOutput, Multiplexer

N_POINTS, N_JOINTS = 4, 6
M = 2 * N_POINTS


class Camera(LeafSystem):
    """CameraFeatureSensor without faults: one update reads the body poses and writes s, s_true, Z, frame time."""

    def __init__(self, body_index: int):
        super().__init__()
        self._body = body_index
        self._X_BC = RigidTransform()
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self._s, self._s_true = self.DeclareDiscreteState(M), self.DeclareDiscreteState(M)
        self._Z = self.DeclareDiscreteState(np.ones(N_POINTS))
        self._valid = self.DeclareDiscreteState(np.ones(N_POINTS))
        self._t = self.DeclareDiscreteState(1)
        for name, index in (("s", self._s), ("s_true", self._s_true), ("Z", self._Z), ("valid", self._valid),
                            ("frame_time_s", self._t)):  # fmt: skip
            self.DeclareStateOutputPort(name, index)
        self._buf_s, self._buf_Z, self._buf_t = np.full(M, 300.0), np.ones(N_POINTS), np.zeros(1)
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._sample)

    def _sample(self, context, d):
        X_WC = self._poses.Eval(context)[self._body].multiply(self._X_BC)
        X_WC.GetAsMatrix34()
        d.set_value(self._s, self._buf_s)
        d.set_value(self._s_true, self._buf_s)
        d.set_value(self._Z, self._buf_Z)
        self._buf_t[0] = context.get_time()
        d.set_value(self._t, self._buf_t)


class Force(LeafSystem):
    """ForceSensor: one update reads the four plant ports and writes F_meas, F_n, F_t, force_valid, f_t_meas_W."""

    def __init__(self, joint_index: int, body_index: int):
        super().__init__()
        self._joint, self._body = joint_index, body_index
        self._reaction = self.DeclareAbstractInputPort("reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()])
        )
        self._accelerations = self.DeclareAbstractInputPort(
            "body_spatial_accelerations", AbstractValue.Make([SpatialAcceleration()])
        )
        self._groups = [self.DeclareDiscreteState(1) for _ in range(3)] + [self.DeclareDiscreteState(np.ones(1))]
        self._groups.append(self.DeclareDiscreteState(3))
        for name, index in zip(("F_meas", "F_n", "F_t", "force_valid", "f_t_meas_W"), self._groups, strict=True):
            self.DeclareStateOutputPort(name, index)
        self._buf, self._buf3 = np.zeros(1), np.zeros(3)
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._sample)

    def _sample(self, context, d):
        self._reaction.Eval(context)[self._joint].translational()
        self._poses.Eval(context)[self._body].GetAsMatrix34()
        self._velocities.Eval(context)[self._body].rotational()
        self._accelerations.Eval(context)[self._body].get_coeffs()
        for index in self._groups[:3]:
            d.set_value(index, self._buf)
        d.set_value(self._groups[4], self._buf3)


class Desired(LeafSystem):
    """DesiredTrajectory: eight output ports of time, computed once per instant (a memo keyed by the time)."""

    def __init__(self):
        super().__init__()
        sizes = {"p_d": 3, "p_d_dot": 3, "p_d_ddot": 3, "F_d": 1, "s_d": M, "s_d_dot": M, "s_d_ddot": M,
                 "Z_d": N_POINTS}  # fmt: skip
        self._values = [np.zeros(n) for n in sizes.values()]
        self._t = np.nan
        for i, (name, n) in enumerate(sizes.items()):
            self.DeclareVectorOutputPort(name, n, self._make_calc(i), prerequisites_of_calc={self.time_ticket()})

    def _make_calc(self, i):
        def calc(context, output):
            t = context.get_time()
            if t != self._t:
                self._t = t
            output.SetFromVector(self._values[i])

        return calc


class Reference(LeafSystem):
    """VisionAdmittanceReference: an update reading F_d, F_meas; one cache entry of the motion inputs sliced by
    four ports; e_p from the state."""

    def __init__(self):
        super().__init__()
        self._p = [self.DeclareVectorInputPort(name, 3) for name in ("p_d", "p_d_dot", "p_d_ddot")]
        self._F_d, self._F = self.DeclareVectorInputPort("F_d", 1), self.DeclareVectorInputPort("F_meas", 1)
        self._x = self.DeclareDiscreteState(4)
        self._x_next = np.zeros(4)
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._update)
        deps = {self.xd_ticket(), *(self.input_port_ticket(p.get_index()) for p in self._p)}
        self._cache = self.DeclareCacheEntry(
            "reference", ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(3 * M + 3)), calc=self._calc),
            prerequisites_of_calc=deps,
        )  # fmt: skip
        for i, (name, n) in enumerate((("s_r", M), ("s_r_dot", M), ("s_r_ddot", M), ("p_r", 3))):
            rows = slice(i * M, i * M + n)
            self.DeclareVectorOutputPort(name, n, self._make_slice(rows), prerequisites_of_calc={self._cache.ticket()})
        self.DeclareVectorOutputPort("e_p", 1, self._calc_e_p, prerequisites_of_calc={self.xd_ticket()})

    def _update(self, context, d):
        context.get_discrete_state(self._x).value()
        self._F_d.Eval(context)
        self._F.Eval(context)
        d.set_value(self._x, self._x_next)

    def _calc(self, context, value):
        context.get_discrete_state(self._x).value()
        for p in self._p:
            p.Eval(context)
        value.get_mutable_value()

    def _make_slice(self, rows):
        def calc(context, output):
            output.SetFromVector(self._cache.Eval(context)[rows])

        return calc

    def _calc_e_p(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._x).value()[0])


class Auxiliary(LeafSystem):
    """AuxiliaryDynamics: one cache entry of the state and both inputs, sliced by three ports; the update stores it."""

    def __init__(self):
        super().__init__()
        self._dtau = self.DeclareVectorInputPort("delta_tau", N_JOINTS)
        self._map = self.DeclareVectorInputPort("feature_accel_map", M * N_JOINTS)
        self._xi = self.DeclareDiscreteState(2 * M)
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._update)
        self._cache = self.DeclareCacheEntry(
            "advanced", ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros((3, M))), calc=self._calc),
            prerequisites_of_calc={self.xd_ticket(), self.all_input_ports_ticket()},
        )  # fmt: skip
        for row, name in enumerate(("xi1", "xi2", "xi1_dot")):
            self.DeclareVectorOutputPort(name, M, self._make_row(row), prerequisites_of_calc={self._cache.ticket()})
        self.DeclareStateOutputPort("xi", self._xi)

    def _calc(self, context, value):
        context.get_discrete_state(self._xi).value()
        self._dtau.Eval(context)
        self._map.Eval(context)
        value.get_mutable_value()

    def _update(self, context, d):
        d.set_value(self._xi, self._cache.Eval(context)[:2].ravel())

    def _make_row(self, row):
        def calc(context, output):
            output.SetFromVector(self._cache.Eval(context)[row])

        return calc


class Saturation(LeafSystem):
    """TorqueSaturation without a disturbance: two ports of the commanded torque."""

    def __init__(self):
        super().__init__()
        self._tau = self.DeclareVectorInputPort("tau", N_JOINTS)
        self._out = np.zeros(N_JOINTS)
        deps = {self.all_input_ports_ticket()}
        self.DeclareVectorOutputPort("tau_applied", N_JOINTS, self._calc, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("delta_tau", N_JOINTS, self._calc, prerequisites_of_calc=deps)

    def _calc(self, context, output):
        self._tau.Eval(context)
        output.SetFromVector(self._out)


class Controller(LeafSystem):
    """LTASMC: one update reading its ten inputs, querying its own plant as ArmModel does, writing five states."""

    def __init__(self, plant, camera_frame, tool_frame):
        super().__init__()
        self._plant, self._ctx = plant, plant.CreateDefaultContext()
        self._C, self._T, self._W, self._zero3 = camera_frame, tool_frame, plant.world_frame(), np.zeros(3)
        sizes = {"state": 2 * N_JOINTS, "s": M, "Z": N_POINTS, "s_r": M, "s_r_dot": M, "s_r_ddot": M, "xi1": M,
                 "xi2": M, "xi1_dot": M, "F_meas": 1}  # fmt: skip
        self._inputs = [self.DeclareVectorInputPort(name, n) for name, n in sizes.items()]
        self._groups = {name: self.DeclareDiscreteState(n) for name, n in (
            ("tau", N_JOINTS), ("feature_accel_map", M * N_JOINTS), ("r", M), ("k", M), ("e_c", M))}  # fmt: skip
        for name, index in self._groups.items():
            self.DeclareStateOutputPort(name, index)
        self._bufs = {name: np.zeros(n) for name, n in (
            ("tau", N_JOINTS), ("feature_accel_map", M * N_JOINTS), ("r", M), ("k", M), ("e_c", M))}  # fmt: skip
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._update)

    def _update(self, context, d):
        x = self._inputs[0].Eval(context)
        for port in self._inputs[1:]:
            port.Eval(context)
        plant, ctx, kV, W, C = self._plant, self._ctx, JacobianWrtVariable.kV, self._W, self._C
        plant.SetPositionsAndVelocities(ctx, x)
        plant.CalcJacobianSpatialVelocity(ctx, kV, C, self._zero3, W, C)
        plant.CalcBiasSpatialAcceleration(ctx, kV, C, self._zero3, W, C).get_coeffs()
        plant.CalcJacobianTranslationalVelocity(ctx, kV, self._T, self._zero3, W, W)
        plant.CalcMassMatrix(ctx)
        plant.CalcBiasTerm(ctx)
        plant.CalcGravityGeneralizedForces(ctx)
        context.get_discrete_state(self._groups["k"]).value()
        for name, index in self._groups.items():
            d.set_value(index, self._bufs[name])


def add_skeleton(builder, robot, config, controller_plant) -> None:
    """The seven skeleton systems wired as AddVisionAdmittanceControl wires ours, and the multiplexed log sink of
    the signals of drake_vsadmit.station.diagram.SIGNAL_SOURCES (the plant's state included), as build_diagram
    adds it."""
    from drake_vsadmit.station.diagram import SIGNAL_SOURCES  # noqa: PLC0415

    plant = robot.plant
    weld = plant.GetJointByName(config.robot.force_sensor_joint, robot.arm)
    camera_body = plant.GetFrameByName(config.robot.camera_frame).body()
    systems = {
        "desired_trajectory": Desired(),
        "camera": Camera(int(camera_body.index())),
        "force_sensor": Force(int(weld.index()), int(weld.child_body().index())),
        "reference": Reference(),
        "auxiliary_dynamics": Auxiliary(),
        "controller": Controller(controller_plant, controller_plant.GetFrameByName(config.robot.camera_frame),
                                 controller_plant.GetFrameByName(config.robot.tool_tip_frame)),  # fmt: skip
        "torque_saturation": Saturation(),
    }
    # Named as our blocks are in the diagram (the benchmark's per-system table puts them side by side).
    names = {"camera": "camera_feature_sensor", "reference": "vision_admittance_reference"}
    for attribute, system in systems.items():
        system.set_name(names.get(attribute, attribute))
        builder.AddSystem(system)
    d, cam, force, ref, adm, ctrl, sat = systems.values()

    def connect(src, src_port, dst, dst_port=None):
        builder.Connect(src.GetOutputPort(src_port) if isinstance(src, LeafSystem) else src,
                        dst.GetInputPort(dst_port or src_port))  # fmt: skip

    connect(plant.get_body_poses_output_port(), None, cam, "body_poses")
    connect(plant.get_reaction_forces_output_port(), None, force, "reaction_forces")
    connect(plant.get_body_poses_output_port(), None, force, "body_poses")
    connect(plant.get_body_spatial_velocities_output_port(), None, force, "body_spatial_velocities")
    connect(plant.get_body_spatial_accelerations_output_port(), None, force, "body_spatial_accelerations")
    for name in ("p_d", "p_d_dot", "p_d_ddot", "F_d"):
        connect(d, name, ref)
    connect(force, "F_meas", ref)
    connect(plant.get_state_output_port(robot.arm), None, ctrl, "state")
    for name in ("s", "Z"):
        connect(cam, name, ctrl)
    for name in ("s_r", "s_r_dot", "s_r_ddot"):
        connect(ref, name, ctrl)
    for name in ("xi1", "xi2", "xi1_dot"):
        connect(adm, name, ctrl)
    connect(force, "F_meas", ctrl)
    connect(ctrl, "tau", sat)
    connect(sat, "delta_tau", adm)
    connect(ctrl, "feature_accel_map", adm)
    ports = [plant.get_state_output_port(robot.arm)]
    ports += [systems[attribute].GetOutputPort(port) for attribute, port in SIGNAL_SOURCES.values()]
    mux = builder.AddSystem(Multiplexer(input_sizes=[p.size() for p in ports]))
    for i, port in enumerate(ports):
        builder.Connect(port, mux.get_input_port(i))
    LogVectorOutput(mux.get_output_port(0), builder, publish_period=config.control.period_s)
