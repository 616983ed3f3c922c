"""PVFC: the parallel vision/force controller baseline (paper eqs. 56-57, Controller 3)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from drake_vsadmit.model import kernels
from drake_vsadmit.model.feature_space import (
    CameraLossPolicy,
    ControlOutput,
    feature_space_pinv_solve,
    hold_acceleration,
    valid_rows,
)
from drake_vsadmit.model.laws import force_acceleration_wrench, pvfc_torque  # noqa: F401  (pvfc_torque: this law)
from drake_vsadmit.model.robot import ArmModel


class PVFC(LeafSystem):
    """Parallel vision/force control: a feature-space PD on the desired features plus a Cartesian PI on force.

    .. pydrake_system::

        name: PVFC
        input_ports:
        - state
        - s
        - Z
        - s_d
        - s_d_dot
        - s_d_ddot
        - F_d
        - F_meas
        output_ports:
        - tau
        - e_c

    Eqs. (56)-(57) with e_s = s - s_d, the tracking error of the desired features (docs/modelling.md, 'PVFC'; not the
    admittance's s_r - s_d), a_vision = s̈_d - K_dv ė_s - K_pv e_s (px/s²), and the force PI
    a_force = K_pf e_f + K_if ∫e_f with e_f = F_d - F_meas (N) (:func:`pvfc_torque`); F_e in (57) is the
    reaction of the plane on the tool, +F_n n (docs/modelling.md, 'Force sign'), so e_f > 0 accelerates the tool
    into the plane.  Discrete at ``period_s`` with zero-order hold; the force integral is its state.  Because PVFC
    tracks the surface path itself, it holds the penetration that F_d needs only through the force
    integral.  ``tau`` (n, Nm), ``e_c`` = e_s (m, px, the error this law drives to zero) for logs.  At
    initialization τ = C q̇ - g.  With a ``camera_loss`` policy it also has the inputs ``valid`` (N) and
    ``frame_time_s`` (1), after ``F_meas``: hidden features drop out of the vision PD (their rows of J_s); a
    lost camera replaces the vision PD by a joint hold at the positions of the loss while the force PI goes on
    (:class:`~drake_vsadmit.model.feature_space.CameraLossPolicy`).
    """

    def __init__(
        self,
        *,
        model: ArmModel,
        K_dv: float,
        K_pv: float,
        K_pf: float,
        K_if: float,
        n_W: np.ndarray = (0.0, 0.0, 1.0),
        period_s: float = 1e-3,
        num_features: int = 8,
        camera_loss: CameraLossPolicy | None = None,
    ):
        super().__init__()
        self._loss = camera_loss
        for name, v in (("K_dv", K_dv), ("K_pv", K_pv), ("K_pf", K_pf), ("K_if", K_if)):
            if not v >= 0:
                raise ValueError(f"PVFC: {name} must be >= 0, got {v}")
        if not period_s > 0:
            raise ValueError(f"PVFC: period_s must be > 0, got {period_s}")
        self._model = model
        self._gains = (float(K_dv), float(K_pv), float(K_pf), float(K_if))
        n_W = np.asarray(n_W, dtype=float)
        self._n_W = n_W / np.linalg.norm(n_W)
        self._period = float(period_s)
        n = model.num_joints
        m = int(num_features)
        self._n = n
        self._e_s_buf, self._b = np.empty(m), np.empty(m)
        self._JtJ, self._Jtb, self._tau_buf = np.empty((n, n)), np.empty(n), np.empty(n)
        self._state_port = self.DeclareVectorInputPort("state", 2 * n)
        self._s_port = self.DeclareVectorInputPort("s", m)
        self._Z_port = self.DeclareVectorInputPort("Z", m // 2)
        self._s_d_port = self.DeclareVectorInputPort("s_d", m)
        self._s_d_dot_port = self.DeclareVectorInputPort("s_d_dot", m)
        self._s_d_ddot_port = self.DeclareVectorInputPort("s_d_ddot", m)
        self._F_d_port = self.DeclareVectorInputPort("F_d", 1)
        self._F_port = self.DeclareVectorInputPort("F_meas", 1)
        if camera_loss is not None:
            self._valid_port = self.DeclareVectorInputPort("valid", m // 2)
            self._frame_time_port = self.DeclareVectorInputPort("frame_time_s", 1)
            self._hold = self.DeclareDiscreteState(n + 1)  # [holding (0/1); q_hold (n)]
        self._tau = self.DeclareDiscreteState(n)
        self._e_s = self.DeclareDiscreteState(m)
        self._integral = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("tau", self._tau)
        self.DeclareStateOutputPort("e_c", self._e_s)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)

    @property
    def model(self) -> ArmModel:
        return self._model

    def _initialize(self, context: Context, discrete_state: DiscreteValues) -> None:
        x = self._state_port.Eval(context)
        tau = self._model.gravity_compensation(x[: self._n], x[self._n :])
        discrete_state.get_mutable_vector(self._tau).SetFromVector(tau)

    def control(self, context: Context) -> ControlOutput:
        """τ, e_c = e_s and the force error e_f from the current inputs and force integral."""
        tau, e_s, e_f = self._compute(context)
        return ControlOutput(tau=tau.copy(), e_c=e_s.copy(), e_f=e_f)

    def _compute(self, context: Context) -> tuple[np.ndarray, np.ndarray, float]:
        """τ, e_s (arrays the next call overwrites) and e_f: :func:`pvfc_torque` with the PD and PI of
        eqs. (56)-(57), compiled (drake_vsadmit.model.kernels) around numpy's own solves."""
        x, s, Z = self._state_port.Eval(context), self._s_port.Eval(context), self._Z_port.Eval(context)
        s_d, s_d_dot = self._s_d_port.Eval(context), self._s_d_dot_port.Eval(context)
        s_d_ddot = self._s_d_ddot_port.Eval(context)
        F_d, F = self._F_d_port.Eval(context), self._F_port.Eval(context)
        fd = self._model.evaluate(x[: self._n], x[self._n :], s, Z)
        K_dv, K_pv, K_pf, K_if = self._gains
        e_s, b = self._e_s_buf, self._b
        kernels.pvfc_vision(s, s_d, s_d_dot, s_d_ddot, fd.s_dot, fd.Jdot_s_v, K_dv, K_pv, fd.J_s, e_s, b,
                            self._JtJ, self._Jtb)  # fmt: skip
        e_f = float(F_d[0] - F[0])
        integral = context.get_discrete_state(self._integral).value()[0]
        a_force = K_pf * e_f + K_if * integral
        # pvfc_torque: q̈_vision = J_s⁺ (a_vision - J̇_s q̇), q̈_force = J⁺ [a_force n; 0].
        qdd_vision = kernels.solve(self._JtJ, self._Jtb) if self._n <= 6 else feature_space_pinv_solve(fd.J_s, b)
        if self._loss is not None:
            qdd_vision = self._degraded_vision(context, x, fd, b, qdd_vision)
        wrench_acc = force_acceleration_wrench(a_force, self._n_W)
        qdd_force = kernels.lstsq(self._model.tool_jacobian(), wrench_acc)
        tau = self._tau_buf
        if not kernels.computed_torque(fd.M, qdd_vision - qdd_force, fd.Cv, fd.tau_g, fd.J_tip, self._n_W, float(F[0]),
                                       tau):  # fmt: skip
            raise RuntimeError(f"PVFC: non-finite torque {tau} at t = {context.get_time():.4f} s")
        return tau, e_s, e_f

    def _degraded_vision(self, context: Context, x: np.ndarray, fd, b: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """The vision part with a camera that fails (``camera_loss``): the valid features' rows of J_s, or the
        joint hold of the camera-loss policy (the force PI goes on); ``qdd`` when every feature is fresh."""
        valid = self._valid_port.Eval(context)
        lost = self._loss.lost(context.get_time() - self._frame_time_port.Eval(context)[0], valid)
        if lost:
            n = self._n
            hold = context.get_discrete_state(self._hold).value()
            q_hold = hold[1:] if hold[0] > 0.5 else x[:n]
            self._hold_next = np.concatenate(([1.0], q_hold))
            return hold_acceleration(x[:n], x[n:], q_hold, self._loss.kp_per_s2, self._loss.kd_per_s)
        self._hold_next = np.zeros(self._n + 1)
        if np.all(valid > 0.5):
            return qdd
        rows = valid_rows(valid)
        return feature_space_pinv_solve(fd.J_s[rows], b[rows])

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        tau, e_s, e_f = self._compute(context)
        if self._loss is not None:
            discrete_state.set_value(self._hold, self._hold_next)
        integral = context.get_discrete_state(self._integral).value()[0]
        discrete_state.set_value(self._tau, tau)
        discrete_state.set_value(self._e_s, e_s)
        discrete_state.get_mutable_vector(self._integral).SetAtIndex(0, integral + e_f * self._period)
