"""LTASMC: the leakage-type adaptive sliding-mode controller in image-feature space (paper Section 4.2)."""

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
from drake_vsadmit.model.laws import (  # noqa: F401  (computed_torque: re-exported, the law this block computes)
    ADAPTIVE_LAWS,
    LAW_CODES,
    SLIDING_LAYOUT,
    FeatureDynamics,
    computed_torque,
    feature_acceleration_command,
    gain_constants,
    gains_in_use,
    sliding_variable,
    update_gain,
)
from drake_vsadmit.model.robot import ArmModel


class LTASMC(LeafSystem):
    """Adaptive sliding-mode controller in image-feature space, discrete with zero-order hold.

    .. pydrake_system::

        name: LTASMC
        input_ports:
        - state
        - s
        - Z
        - s_r
        - s_r_dot
        - s_r_ddot
        - xi1
        - xi2
        - xi1_dot
        - F_meas
        output_ports:
        - tau
        - feature_accel_map
        - r
        - k
        - e_c

    Every ``period_s`` it reads the arm state [q; v] (rad, rad/s), the measured features s (px) and
    depths Z (m), the reference s_r, ṡ_r, s̈_r, the auxiliary states ξ′₁, ξ′₂, ξ̇′₁ and the measured
    normal force F_meas (N), and computes, with its own :class:`ArmModel` (M̂, C q̇, g, J_s, J̇_s q̇):

    - e_sf = s - s_r, ṡ = J_s q̇, e_c = e_sf - ξ′₁ (29), r = ė_c + Λ e_c (30);
    - v = s̈_r - Ĥ₁ ξ̇′₁ - Ĥ₂ ξ′₂ - Λ ė_c - K sgn(r) - Φ r (32)-(33);
    - τ = M̂ J_s⁺ (v - J̇_s q̇) + C q̇ + g + Jᵀ F_e (35) (docs/modelling.md, 'Computed-torque form');
    - the gains k (m) by the adaptive law (34), k(0) = k0.

    ``tau`` (n, Nm) is held until the next tick.  ``feature_accel_map`` = J_s M̂⁻¹ (m·n, row-major) of
    the same tick, for the auxiliary dynamics' Δr = J_s M̂⁻¹ Δτ (eq. 23, docs/modelling.md, 'ADM input').  ``r``, ``k``,
    ``e_c`` are for logs.  At initialization τ = C q̇ - g (gravity compensation) and k = k0 (the sensors
    sample at initialization too, simultaneously); the periodic update at t = 0 then computes the first
    full control from those samples.

    The auxiliary dynamic model is switched by its rates alone: with ``h1``, ``h2`` given the controller
    has the ports ``xi1``, ``xi2``, ``xi1_dot`` (the diagram above); with ``h1 = h2 = None`` it has none of
    them and ξ ≡ 0 (the "without ADM" controller of Case 2).  ``adaptive_law`` selects (34) ("leakage",
    this controller) or the conventional laws of the ASMC baseline (eq. 55, docs/modelling.md, 'ASMC'), whose gains
    ``a`` replace μ.

    With a ``camera_loss`` policy (:class:`~drake_vsadmit.model.feature_space.CameraLossPolicy`: a camera that can
    fail) the controller also has the inputs ``valid`` (N), ``frame_time_s`` (1) and ``p_r`` (3, the reference
    tool position), after ``F_meas``.  Some features hidden: the law runs on the valid features' rows of J_s
    (their gains k frozen).  The camera lost (frame older than the timeout, too few features): it holds the
    joint positions it had then, moved along the plane normal by the admittance's reference (the force loop
    goes on: q_target = q_hold + J_tip⁺ n nᵀ (p_r - p_r,hold)), until fresh frames return.
    """

    def __init__(
        self,
        *,
        model: ArmModel,
        lambda_: np.ndarray,
        phi: np.ndarray,
        k0: np.ndarray,
        mu: np.ndarray | None = None,
        h1: np.ndarray | None = None,
        h2: np.ndarray | None = None,
        n_W: np.ndarray = (0.0, 0.0, 1.0),
        period_s: float = 1e-3,
        adaptive_law: str = "leakage",
        a: np.ndarray | None = None,
        camera_loss: CameraLossPolicy | None = None,
    ):
        super().__init__()
        self._model = model
        self._loss = camera_loss
        self._lam, self._phi, self._k0 = (np.asarray(x, dtype=float) for x in (lambda_, phi, k0))
        m = len(self._lam)
        self._mu = np.ones(m) if mu is None else np.asarray(mu, dtype=float)
        self._a = np.ones(m) if a is None else np.asarray(a, dtype=float)
        if (h1 is None) != (h2 is None):
            raise ValueError("LTASMC: give both ADM rates h1 and h2, or neither (no auxiliary dynamics)")
        self._use_adm = h1 is not None
        self._h1 = np.asarray(h1 if self._use_adm else np.zeros(m), dtype=float)
        self._h2 = np.asarray(h2 if self._use_adm else np.zeros(m), dtype=float)
        named = (("phi", self._phi), ("mu", self._mu), ("k0", self._k0), ("h1", self._h1), ("h2", self._h2))
        for name, x in named + (("a", self._a),):
            if len(x) != m:
                raise ValueError(f"LTASMC: {name} has {len(x)} entries, lambda has {m}; all need one per feature")
        if adaptive_law not in ADAPTIVE_LAWS:
            raise ValueError(f"LTASMC: adaptive_law must be one of {ADAPTIVE_LAWS}, got {adaptive_law!r}")
        if not period_s > 0:
            raise ValueError(f"LTASMC: period_s must be > 0, got {period_s}")
        self._law = adaptive_law
        n_W = np.asarray(n_W, dtype=float)
        self._n_W = n_W / np.linalg.norm(n_W)
        self._period = float(period_s)
        self._m = m
        n = model.num_joints
        self._n = n
        self._zero_m = np.zeros(m)
        # The functions above, compiled (drake_vsadmit.model.kernels), with their constants packed once.
        self._P = SLIDING_LAYOUT.stack(lam=self._lam, phi=self._phi, h1=self._h1, h2=self._h2, a=self._a)
        self._G = gain_constants(self._mu, self._a, self._period)
        self._law_code = LAW_CODES[adaptive_law]
        self._e_c_buf, self._r_buf, self._k_used, self._b, self._k_next = (np.empty(m) for _ in range(5))
        self._JtJ, self._Jtb, self._tau_buf = np.empty((n, n)), np.empty(n), np.empty(n)
        self._state_port = self.DeclareVectorInputPort("state", 2 * n)
        self._s_port = self.DeclareVectorInputPort("s", m)
        self._Z_port = self.DeclareVectorInputPort("Z", m // 2)
        self._s_r_port = self.DeclareVectorInputPort("s_r", m)
        self._s_r_dot_port = self.DeclareVectorInputPort("s_r_dot", m)
        self._s_r_ddot_port = self.DeclareVectorInputPort("s_r_ddot", m)
        if self._use_adm:
            self._xi1_port = self.DeclareVectorInputPort("xi1", m)
            self._xi2_port = self.DeclareVectorInputPort("xi2", m)
            self._xi1_dot_port = self.DeclareVectorInputPort("xi1_dot", m)
        self._F_port = self.DeclareVectorInputPort("F_meas", 1)
        if camera_loss is not None:
            self._valid_port = self.DeclareVectorInputPort("valid", m // 2)
            self._frame_time_port = self.DeclareVectorInputPort("frame_time_s", 1)
            self._p_r_port = self.DeclareVectorInputPort("p_r", 3)
            # [holding (0/1); q_hold (n); p_r at the loss (3)]
            self._hold = self.DeclareDiscreteState(n + 4)
        self._tau = self.DeclareDiscreteState(n)
        self._map = self.DeclareDiscreteState(m * n)
        self._r = self.DeclareDiscreteState(m)
        self._k = self.DeclareDiscreteState(self._k0)
        self._e_c = self.DeclareDiscreteState(m)
        self.DeclareStateOutputPort("tau", self._tau)
        self.DeclareStateOutputPort("feature_accel_map", self._map)
        self.DeclareStateOutputPort("r", self._r)
        self.DeclareStateOutputPort("k", self._k)
        self.DeclareStateOutputPort("e_c", self._e_c)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)

    @property
    def model(self) -> ArmModel:
        return self._model

    @property
    def uses_auxiliary_dynamics(self) -> bool:
        """Whether the controller has the ξ input ports (the ADM is wired to it)."""
        return self._use_adm

    def _initialize(self, context: Context, discrete_state: DiscreteValues) -> None:
        x = self._state_port.Eval(context)
        tau = self._model.gravity_compensation(x[: self._n], x[self._n :])
        discrete_state.get_mutable_vector(self._tau).SetFromVector(tau)
        discrete_state.get_mutable_vector(self._k).SetFromVector(self._k0)

    def control(self, context: Context) -> ControlOutput:
        """One control law evaluation from the current inputs and gains (what an update stores)."""
        tau, e_c, r, k_next, map_T = self._compute(context)
        return ControlOutput(
            tau=tau.copy(), e_c=e_c.copy(), r=r.copy(), k_next=k_next.copy(), feature_accel_map=map_T.T.copy()
        )

    def _compute(self, context: Context) -> tuple[np.ndarray, ...]:
        """τ, e_c, r, k⁺ (arrays the next call overwrites) and (J_s M̂⁻¹)ᵀ: :func:`sliding_variable`,
        :func:`feature_acceleration_command`, :func:`computed_torque` and :func:`update_gain`, compiled."""
        x = self._state_port.Eval(context)
        s, Z = self._s_port.Eval(context), self._Z_port.Eval(context)
        s_r, s_r_dot = self._s_r_port.Eval(context), self._s_r_dot_port.Eval(context)
        s_r_ddot = self._s_r_ddot_port.Eval(context)
        if self._use_adm:
            xi1, xi2 = self._xi1_port.Eval(context), self._xi2_port.Eval(context)
            xi1_dot = self._xi1_dot_port.Eval(context)
        else:
            xi1 = xi2 = xi1_dot = self._zero_m
        F = self._F_port.Eval(context)
        fd = self._model.evaluate(x[: self._n], x[self._n :], s, Z)
        k = context.get_discrete_state(self._k).value()
        e_c, r, k_used, b = self._e_c_buf, self._r_buf, self._k_used, self._b
        kernels.sliding_mode_law(s, s_r, s_r_dot, s_r_ddot, xi1, xi2, xi1_dot, fd.s_dot, fd.Jdot_s_v, fd.J_s, k,
                                 self._P, self._law_code, e_c, r, k_used, b, self._JtJ, self._Jtb)  # fmt: skip
        # J_s⁺ b as feature_space_pinv_solve computes it: the normal equations, or the minimum-norm solution.
        qdd = kernels.solve(self._JtJ, self._Jtb) if self._n <= 6 else feature_space_pinv_solve(fd.J_s, b)
        tau = self._tau_buf
        if not kernels.computed_torque(fd.M, qdd, fd.Cv, fd.tau_g, fd.J_tip, self._n_W, float(F[0]), tau):
            n = self._n
            raise RuntimeError(
                f"LTASMC: non-finite torque {tau} at t = {context.get_time():.4f} s (q = {x[:n]}, s = {s}, Z = {Z})"
            )
        map_T = kernels.solve(fd.M, fd.J_s.T)
        kernels.update_gain(k_used, r, self._law_code, self._G, self._period, self._k_next)
        return tau, e_c, r, self._k_next, map_T

    def _joint_torque(self, fd: FeatureDynamics, qdd: np.ndarray, F: float) -> np.ndarray:
        """τ for the joint acceleration q̈ (laws.joint_torque, by the kernel), in a new array."""
        tau = np.empty(self._n)
        kernels.computed_torque(fd.M, np.ascontiguousarray(qdd), fd.Cv, fd.tau_g, fd.J_tip, self._n_W, F, tau)
        return tau

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        if self._loss is not None and self._degraded(context, discrete_state):
            return
        # What control() returns, without its copies (set_value copies): the same _compute, so a test that
        # injects a failure there reaches both.
        tau, e_c, r, k_next, map_T = self._compute(context)
        discrete_state.set_value(self._tau, tau)
        discrete_state.set_value(self._map, map_T.T.ravel())  # J_s M̂⁻¹ row-major, as control() flattens it
        discrete_state.set_value(self._r, r)
        discrete_state.set_value(self._k, k_next)
        discrete_state.set_value(self._e_c, e_c)
        if self._loss is not None:
            discrete_state.get_mutable_vector(self._hold).SetAtIndex(0, 0.0)

    # -- a camera that fails (camera_loss) ---------------------------------------------------------------------
    def _degraded(self, context: Context, discrete_state: DiscreteValues) -> bool:
        """The update when features are missing or the camera is lost; False when every feature is fresh."""
        valid = self._valid_port.Eval(context)
        age = context.get_time() - self._frame_time_port.Eval(context)[0]
        lost = self._loss.lost(age, valid)
        if not lost and np.all(valid > 0.5):
            return False
        x = self._state_port.Eval(context)
        s, Z = self._s_port.Eval(context), self._Z_port.Eval(context)
        F = float(self._F_port.Eval(context)[0])
        fd = self._model.evaluate(x[: self._n], x[self._n :], s, Z)
        if lost:
            tau = self._hold_torque(context, discrete_state, x, fd, F)
        else:
            tau = self._masked_torque(context, discrete_state, valid, fd, F)
        if not np.all(np.isfinite(tau)):
            raise RuntimeError(f"LTASMC: non-finite torque {tau} at t = {context.get_time():.4f} s (degraded camera)")
        discrete_state.set_value(self._tau, tau)
        discrete_state.set_value(self._map, kernels.solve(fd.M, fd.J_s.T).T.ravel())
        return True

    def _masked_torque(self, context, discrete_state, valid, fd: FeatureDynamics, F: float) -> np.ndarray:
        """The law on the valid features only (their rows of J_s); the hidden features' gains are frozen."""
        s, s_r = self._s_port.Eval(context), self._s_r_port.Eval(context)
        s_r_dot, s_r_ddot = self._s_r_dot_port.Eval(context), self._s_r_ddot_port.Eval(context)
        if self._use_adm:
            xi1, xi2, xi1_dot = (p.Eval(context) for p in (self._xi1_port, self._xi2_port, self._xi1_dot_port))
        else:
            xi1 = xi2 = xi1_dot = self._zero_m
        k = context.get_discrete_state(self._k).value()
        e_c, e_c_dot, r = sliding_variable(s - s_r, fd.s_dot - s_r_dot, xi1, xi1_dot, self._lam)
        k_used = gains_in_use(k, r, self._law, self._a)
        v_cmd = feature_acceleration_command(
            s_r_ddot, xi1_dot, xi2, e_c_dot, r, k_used, self._lam, self._phi, self._h1, self._h2
        )
        rows = valid_rows(valid)
        qdd = feature_space_pinv_solve(fd.J_s[rows], (v_cmd - fd.Jdot_s_v)[rows])
        k_next = update_gain(k_used, r, self._law, self._mu, self._a, self._period)
        k_next = np.where(rows, k_next, k)
        discrete_state.set_value(self._k, k_next)
        discrete_state.set_value(self._r, r)
        discrete_state.set_value(self._e_c, e_c)
        discrete_state.get_mutable_vector(self._hold).SetAtIndex(0, 0.0)
        return self._joint_torque(fd, qdd, F)

    def _hold_torque(self, context, discrete_state, x, fd: FeatureDynamics, F: float) -> np.ndarray:
        """The camera-loss policy: hold q at the loss, moved along n by the admittance's reference."""
        n = self._n
        hold = context.get_discrete_state(self._hold).value().copy()
        p_r = self._p_r_port.Eval(context)
        if hold[0] < 0.5:  # the camera was just lost
            hold[0], hold[1 : 1 + n], hold[1 + n :] = 1.0, x[:n], p_r
            discrete_state.set_value(self._hold, hold)
        q_hold, p_hold = hold[1 : 1 + n], hold[1 + n :]
        dz = float(self._n_W @ (p_r - p_hold))
        q_target = q_hold + np.linalg.pinv(fd.J_tip) @ (dz * self._n_W)
        qdd = hold_acceleration(x[:n], x[n:], q_target, self._loss.kp_per_s2, self._loss.kd_per_s)
        return self._joint_torque(fd, qdd, F)
