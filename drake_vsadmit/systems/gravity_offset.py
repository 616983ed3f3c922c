"""GravityOffset: the torque convention of a driver that compensates gravity itself."""

from __future__ import annotations

from pydrake.systems.framework import Context, LeafSystem

from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.systems.torque_driver import gravity_torque


class GravityOffset(LeafSystem):
    """τ_out = τ_in + sign · g(q) [Nm], with g(q) = -τ_g(q) the torque that balances gravity in ``model``.

    .. pydrake_system::

        name: GravityOffset
        input_ports:
        - tau
        - state
        output_ports:
        - tau

    With ``robot.driver_adds_gravity`` the controller sends τ - g(q) of its own model (sign -1) and the arm's
    driver adds g(q) of the arm's (sign +1): the arm gets τ.  ``state`` is the arm's [q; v]; direct
    feedthrough from both inputs (no algebraic loop: the plant's state does not depend on its torque).
    """

    def __init__(self, *, model: ArmModel, sign: float):
        super().__init__()
        if sign not in (-1.0, 1.0, -1, 1):
            raise ValueError(f"GravityOffset: sign must be +1 or -1, got {sign}")
        self._model, self._sign, self._n = model, float(sign), model.num_joints
        self._tau = self.DeclareVectorInputPort("tau", self._n)
        self._state = self.DeclareVectorInputPort("state", 2 * self._n)
        self.DeclareVectorOutputPort("tau", self._n, self._calc)

    def _calc(self, context: Context, output) -> None:
        q = self._state.Eval(context)[: self._n]
        output.SetFromVector(self._tau.Eval(context) + self._sign * gravity_torque(self._model, q))
