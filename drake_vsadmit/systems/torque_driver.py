"""TorqueDriver: the arm's torque-mode driver in the cell: it latches the newest command and holds on a stale one."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from drake_vsadmit.model.robot import ArmModel


def gravity_torque(model: ArmModel, q: np.ndarray) -> np.ndarray:
    """g(q) = -τ_g(q) [Nm]: the joint torque that balances gravity at q in ``model``."""
    model.set_state(q, np.zeros(model.num_joints))
    return -model.plant.CalcGravityGeneralizedForces(model.context)


def command_is_fresh(t_s: float, command_time_s: float, expiry_s: float) -> bool:
    """Whether a command stamped ``command_time_s`` may still be applied at ``t_s``: its age is at most the
    expiry (a command from the future, age < 0, counts as fresh: the controller's clock runs on the cell's
    status stamps).  No command yet (NaN time) is not fresh.  The ages of the tick grid are differences of
    floats (1.05 - 1.0 > 0.05): 1 ns of tolerance, far below the stamps' whole microseconds."""
    return bool(t_s - command_time_s <= expiry_s + 1e-9)


def hold_torque(g_Nm: np.ndarray, v_rad_per_s: np.ndarray, damping_Nm_s_per_rad: np.ndarray) -> np.ndarray:
    """τ_hold = g(q) - D v [Nm]: gravity compensation plus joint damping, what a driver applies without a
    command (g(q) = -τ_g(q), the torque that balances gravity)."""
    return g_Nm - damping_Nm_s_per_rad * v_rad_per_s


class TorqueDriver(LeafSystem):
    """A torque-only arm driver: each period it applies the newest command, or holds the arm when it is stale.

    .. pydrake_system::

        name: TorqueDriver
        input_ports:
        - tau_commanded
        - command_time_s
        - state
        output_ports:
        - tau
        - holding

    ``tau_commanded`` (n, Nm) and ``command_time_s`` (1, s) are the newest command and its stamp (Drake's
    ``IiwaCommandReceiver`` outputs ``torque`` and ``time``); ``state`` is the arm's [q; v].  At every
    ``period_s`` tick t_k (and at initialization) the driver latches, for the interval [t_k, t_k+1):

        τ = τ_cmd (+ g(q_k) when ``adds_gravity``)       if t_k - t_cmd <= expiry_s,
        τ = g(q_k) - D v_k                                otherwise (the hold: gravity compensation, damping),

    with g(q) = -τ_g(q) of the driver's own model of the arm (``model``: a real driver's dynamic model; here the
    arm's URDF without error).  ``tau`` (n, Nm) is the latched torque the plant's actuation input takes, and
    ``holding`` (1) is 1 while the driver holds.  A latch, not a pass-through: what the plant receives changes
    only at the ticks, as a real driver's 1 kHz loop does, and the sensors sampled at t_k see the torque of
    [t_k-1, t_k) (as they do in the one-process diagram, where the controller's torque is its discrete state).
    """

    def __init__(
        self,
        *,
        model: ArmModel,
        period_s: float,
        expiry_s: float,
        damping_Nm_s_per_rad: np.ndarray,
        adds_gravity: bool = False,
    ):
        super().__init__()
        n = model.num_joints
        self._damping = np.asarray(damping_Nm_s_per_rad, dtype=float) * np.ones(n)
        if not (period_s > 0 and expiry_s > 0 and np.all(self._damping >= 0)):
            raise ValueError(
                f"TorqueDriver: period_s > 0, expiry_s > 0 and damping >= 0 needed, got {period_s}, {expiry_s}, "
                f"{self._damping}"
            )
        self._model, self._n = model, n
        self._expiry = float(expiry_s)
        self._adds_gravity = bool(adds_gravity)
        self._tau_in = self.DeclareVectorInputPort("tau_commanded", n)
        self._time_in = self.DeclareVectorInputPort("command_time_s", 1)
        self._state_in = self.DeclareVectorInputPort("state", 2 * n)
        self._tau = self.DeclareDiscreteState(n)
        self._holding = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("tau", self._tau)
        self.DeclareStateOutputPort("holding", self._holding)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._latch)
        self.DeclareInitializationDiscreteUpdateEvent(self._latch)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """g(q) = -τ_g(q) [Nm] of the driver's model."""
        return gravity_torque(self._model, q)

    def _latch(self, context: Context, discrete_state: DiscreteValues) -> None:
        x = self._state_in.Eval(context)
        q, v = x[: self._n], x[self._n :]
        fresh = command_is_fresh(context.get_time(), self._time_in.Eval(context)[0], self._expiry)
        if fresh:
            tau = self._tau_in.Eval(context)
            if self._adds_gravity:
                tau = tau + self.gravity(q)
        else:
            tau = hold_torque(self.gravity(q), v, self._damping)
        discrete_state.set_value(self._tau, tau)
        discrete_state.set_value(self._holding, np.array([0.0 if fresh else 1.0]))
