"""TorqueSaturation: actuator limits (eq. 2) and the unknown torque disturbance tau_d (eq. 1)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from drake_vsadmit.model import kernels
from drake_vsadmit.model.laws import saturate  # noqa: F401  (eq. 2, this block's law)
from drake_vsadmit.model.noise import TORQUE_STREAM, SeededNoise, tick_index


class TorqueSaturation(LeafSystem):
    """Per-joint saturation of the commanded torque, plus an optional seeded disturbance.

    .. pydrake_system::

        name: TorqueSaturation
        input_ports:
        - tau
        output_ports:
        - tau_applied
        - delta_tau

    ``tau_applied`` = sat(τ) + τ_d [Nm] goes to the plant's actuation input; ``delta_tau`` = sat(τ) - τ
    [Nm] goes to the auxiliary dynamic model (the disturbance is unknown to it).  Eq. (1) writes
    -τ_d; the sign of a zero-mean Gaussian does not matter.  τ_d = fraction · |sat(τ)| ⊙ N(0, 1)
    (docs/modelling.md, 'Noise levels'), the standard-normal draw taken per joint at every ``period_s`` tick from
    (seed, tick) and held.  Limits may be ±inf (no saturation).  ``joint_torque_scale`` (n, a fault: a weak
    actuator) scales what each joint gets, ``tau_applied`` = scale ⊙ (sat(τ) + τ_d); ``delta_tau`` does not
    see it (the ADM knows the limits, not the weak joint).
    """

    def __init__(
        self,
        *,
        tau_min: np.ndarray,
        tau_max: np.ndarray,
        disturbance_fraction: float = 0.0,
        period_s: float = 1e-3,
        seed: int = 0,
        joint_torque_scale: np.ndarray | None = None,
    ):
        super().__init__()
        self._scale = None if joint_torque_scale is None else np.asarray(joint_torque_scale, dtype=float)
        self._lo = np.ascontiguousarray(tau_min, dtype=float)  # contiguous: what the compiled kernels take
        self._hi = np.ascontiguousarray(tau_max, dtype=float)
        n = len(self._lo)
        if len(self._hi) != n or n == 0:
            raise ValueError(
                f"TorqueSaturation: tau_min and tau_max need the same non-zero length, got {n}, {len(self._hi)}"
            )
        if not np.all(self._lo < self._hi):
            raise ValueError(f"TorqueSaturation: need tau_min < tau_max per joint, got {self._lo} and {self._hi}")
        if not disturbance_fraction >= 0 or not period_s > 0:
            raise ValueError(
                "TorqueSaturation: disturbance_fraction >= 0 and period_s > 0 needed, got "
                f"{disturbance_fraction}, {period_s}"
            )
        self._fraction = float(disturbance_fraction)
        self._period = float(period_s)
        self._noise = SeededNoise(seed, TORQUE_STREAM, n)
        self._out, self._no_draw = np.empty(n), np.zeros(n)
        self._tau_port = self.DeclareVectorInputPort("tau", n)
        deps = {self.all_input_ports_ticket()}
        if self._fraction > 0.0:
            self._w = self.DeclareDiscreteState(n)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._draw)
            self.DeclareInitializationDiscreteUpdateEvent(self._draw)
            deps.add(self.xd_ticket())
        self.DeclareVectorOutputPort("tau_applied", n, self._calc_applied, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort(
            "delta_tau", n, self._calc_delta, prerequisites_of_calc={self.all_input_ports_ticket()}
        )

    def _draw(self, context: Context, discrete_state: DiscreteValues) -> None:
        k = tick_index(context.get_time(), self._period)
        discrete_state.get_mutable_vector(self._w).SetFromVector(self._noise.sample(k))

    def _calc_applied(self, context: Context, output: BasicVector) -> None:
        w = context.get_discrete_state(self._w).value() if self._fraction > 0.0 else self._no_draw
        kernels.saturate(self._tau_port.Eval(context), self._lo, self._hi, self._fraction, w, self._out)
        output.SetFromVector(self._out if self._scale is None else self._scale * self._out)

    def _calc_delta(self, context: Context, output: BasicVector) -> None:
        kernels.saturation_loss(self._tau_port.Eval(context), self._lo, self._hi, self._out)
        output.SetFromVector(self._out)
