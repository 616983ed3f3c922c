"""FrictionCompensation: the contact force along the plane cancelled in the computed-torque law (our extension).

The paper's law (eq. 32, ``control.friction_compensation: none``) cancels the measured *normal* contact force,
τ ∋ -J_tipᵀ (F_meas n).  Friction, the contact force along the plane, stays in the loop, where the closed-loop
tip compliance turns it into path and force errors (docs/modelling.md, "Friction").  This block adds the
missing tangential term, between the controller's torque and the saturation, for every controller alike (all
three are computed-torque laws whose contact term is the same -J_tipᵀ f).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from drake_vsadmit.model.robot import ArmModel

#: The remedies this block implements (config.FRICTION_COMPENSATIONS without the paper's ``none``).
MODES = ("measured_wrench", "observer")


def tangential_part(f_W: np.ndarray, n_W: np.ndarray) -> np.ndarray:
    """(I - n nᵀ) f: the part of a vector along the plane of unit normal n."""
    return f_W - (n_W @ f_W) * n_W


def contact_cancelling_torque(J_tip: np.ndarray, f_W: np.ndarray) -> np.ndarray:
    """τ_c = -J_tipᵀ f [Nm]: the joint torque that cancels a force f [N, world] acting on the tool at its tip."""
    return -(J_tip.T @ f_W)


def external_torque_sample(
    M: np.ndarray, qdd_mean: np.ndarray, Cv: np.ndarray, tau_g: np.ndarray, tau_applied: np.ndarray
) -> np.ndarray:
    """y = M q̈ + C q̇ - g - τ [Nm]: the joint torque the arm got from outside (the plant is
    M q̈ + C q̇ = τ + g + τ_ext), with q̈ the mean acceleration over the last period and τ what was sent."""
    return M @ qdd_mean + Cv - tau_g - tau_applied


def low_pass_step(x: np.ndarray, y: np.ndarray, bandwidth_rad_per_s: float, period_s: float) -> np.ndarray:
    """x⁺ = x + (1 - e^{-ωT}) (y - x): a first-order low-pass of bandwidth ω, exact for y held over the period."""
    return x + (-math.expm1(-bandwidth_rad_per_s * period_s)) * (y - x)


def tip_force_from_joint_torque(J_tip: np.ndarray, tau_ext: np.ndarray) -> np.ndarray:
    """f̂ [N, world]: the force at the tip that best explains a joint torque, least squares of J_tipᵀ f = τ_ext."""
    return np.linalg.lstsq(J_tip.T, tau_ext, rcond=None)[0]


class FrictionCompensation(LeafSystem):
    """τ = τ_ctrl + τ_c: the controller's torque plus the torque that cancels the friction on the tool.

    .. pydrake_system::

        name: FrictionCompensation
        input_ports:
        - tau
        - state
        - f_t_meas_W
        output_ports:
        - tau
        - tau_friction
        - f_t_estimate_W

    The ports above are ``measured_wrench``'s; ``observer`` has no input ``f_t_meas_W``.  Every ``period_s``
    (the control period, at the controller's instants) it reads the arm state [q; v] and, with the controller's
    own :class:`ArmModel` (J_tip, the tip's translational Jacobian at q; M̂, C q̇, g), computes the held
    compensation τ_c = -J_tipᵀ f̂_t (``tau_friction``, n, Nm) from an estimate f̂_t of the contact force along the
    plane (``f_t_estimate_W``, 3, N, world); ``tau`` (the controller's torque input plus τ_c) goes to the
    saturation.  The input ``tau`` feeds the output directly (the controller's torque is its state: no algebraic
    loop; both change at the same ticks).

    - ``measured_wrench``: f̂_t = f_t,meas, a 6-axis wrist sensor's tangential force (``f_t_meas_W`` of the
      ForceSensor, with its noise, bias, dropouts and tare).  With the paper's -J_tipᵀ (F_meas n) the law then
      cancels the whole measured contact force (the contact point is the tip: the moment about it is the
      friction times the penetration, about 1 mm).
    - ``observer`` (no tangential measurement): a disturbance observer of the external joint torque.  At t_k,
      q̈ = (q̇_k - q̇_{k-1}) / T is the mean acceleration over the last period, τ_{k-1} = sat(τ_ctrl + τ_c) what
      was sent over it (the saturation limits are known; the disturbance τ_d is not), and
      y = M̂ q̈ + C q̇ - g - τ_{k-1} (:func:`external_torque_sample`) is low-passed at ``bandwidth_rad_per_s``
      (:func:`low_pass_step`) to τ̂_ext; f̂ = argmin |J_tipᵀ f - τ̂_ext| (:func:`tip_force_from_joint_torque`)
      and f̂_t = (I - n nᵀ) f̂.  The normal part stays the measured F_meas of the paper's term.  The observer's
      state ([q̇_{k-1}; τ̂_ext; started]) is discrete state; τ_c = 0 until it has a first difference.
    """

    def __init__(
        self,
        *,
        model: ArmModel,
        mode: str,
        n_W: np.ndarray = (0.0, 0.0, 1.0),
        period_s: float = 1e-3,
        bandwidth_rad_per_s: float = 50.0,
        tau_min: np.ndarray | None = None,
        tau_max: np.ndarray | None = None,
    ):
        super().__init__()
        if mode not in MODES:
            raise ValueError(f"FrictionCompensation: mode must be one of {MODES}, got {mode!r}")
        if not period_s > 0 or not bandwidth_rad_per_s > 0:
            raise ValueError(
                f"FrictionCompensation: period_s and bandwidth_rad_per_s must be > 0, got {period_s}, "
                f"{bandwidth_rad_per_s}"
            )
        self._model = model
        self._mode = mode
        n_W = np.asarray(n_W, dtype=float)
        self._n_W = n_W / np.linalg.norm(n_W)
        self._period = float(period_s)
        self._bandwidth = float(bandwidth_rad_per_s)
        n = model.num_joints
        self._n = n
        self._lo = np.full(n, -np.inf) if tau_min is None else np.asarray(tau_min, dtype=float)
        self._hi = np.full(n, np.inf) if tau_max is None else np.asarray(tau_max, dtype=float)
        self._tau_in = self.DeclareVectorInputPort("tau", n)
        self._state_port = self.DeclareVectorInputPort("state", 2 * n)
        if mode == "measured_wrench":
            self._f_t_port = self.DeclareVectorInputPort("f_t_meas_W", 3)
        else:
            self._observer = self.DeclareDiscreteState(2 * n + 1)  # [q̇_{k-1}; τ̂_ext; started]
        self._tau_c = self.DeclareDiscreteState(n)
        self._f_t = self.DeclareDiscreteState(3)
        self.DeclareVectorOutputPort(
            "tau", n, self._calc_tau, prerequisites_of_calc={self.all_input_ports_ticket(), self.xd_ticket()}
        )
        self.DeclareStateOutputPort("tau_friction", self._tau_c)
        self.DeclareStateOutputPort("f_t_estimate_W", self._f_t)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    @property
    def mode(self) -> str:
        return self._mode

    def _calc_tau(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._tau_in.Eval(context) + context.get_discrete_state(self._tau_c).value())

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x = self._state_port.Eval(context)
        n = self._n
        q, v = x[:n], x[n:]
        _, J_tip = self._model.tip_kinematics(q, v)
        if self._mode == "measured_wrench":
            f_t = self._f_t_port.Eval(context)
        else:
            f_t = self._observe(context, discrete_state, v, J_tip)
        tau_c = contact_cancelling_torque(J_tip, f_t)
        if not np.all(np.isfinite(tau_c)):
            raise RuntimeError(f"FrictionCompensation: non-finite torque {tau_c} at t = {context.get_time():.4f} s")
        discrete_state.set_value(self._tau_c, tau_c)
        discrete_state.set_value(self._f_t, f_t)

    def _observe(
        self, context: Context, discrete_state: DiscreteValues, v: np.ndarray, J_tip: np.ndarray
    ) -> np.ndarray:
        """One observer step (the model's state is (q_k, v_k), set by tip_kinematics); returns f̂_t."""
        n = self._n
        obs = context.get_discrete_state(self._observer).value().copy()
        tau_hat = obs[n : 2 * n]
        if obs[2 * n] > 0.5:
            # What was sent over the last period: the controller's torque and τ_c of t_{k-1}, both still held.
            tau_sent = np.clip(self._tau_in.Eval(context) + context.get_discrete_state(self._tau_c).value(),
                               self._lo, self._hi)  # fmt: skip
            model = self._model
            y = external_torque_sample(
                model.mass_matrix(), (v - obs[:n]) / self._period, model.plant.CalcBiasTerm(model.context),
                model.plant.CalcGravityGeneralizedForces(model.context), tau_sent,
            )  # fmt: skip
            tau_hat = low_pass_step(tau_hat, y, self._bandwidth, self._period)
        obs[:n], obs[n : 2 * n], obs[2 * n] = v, tau_hat, 1.0
        discrete_state.set_value(self._observer, obs)
        if not np.any(tau_hat):  # the first tick: no difference yet
            return np.zeros(3)
        return tangential_part(tip_force_from_joint_torque(J_tip, tau_hat), self._n_W)
