"""AuxiliaryDynamics: the auxiliary dynamic model that compensates torque saturation (paper Section 4.1)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem, ValueProducer

from drake_vsadmit.model import kernels
from drake_vsadmit.model.laws import ADM_LAYOUT, feature_acceleration_loss


def adm_transition(h1: np.ndarray, h2: np.ndarray, period_s: float) -> tuple[np.ndarray, ...]:
    """Exact ZOH discretisation of eq. (24) per feature i, for Δr_i held over one period T:

        ξ₁⁺ = e^{-h₁T} ξ₁ + c₁₂ ξ₂ + g₁ Δr,   ξ₂⁺ = e^{-h₂T} ξ₂ + g₂ Δr,

    with c₁₂ = (e^{-h₁T} - e^{-h₂T})/(h₂ - h₁), g₂ = (1 - e^{-h₂T})/h₂ and
    g₁ = [ (1 - e^{-h₁T})/h₁ - (1 - e^{-h₂T})/h₂ ] / (h₂ - h₁)  (limits taken when h₁ = h₂).
    Returns (a1, c12, g1, a2, g2), arrays of the feature count.
    """
    h1 = np.asarray(h1, dtype=float)
    h2 = np.asarray(h2, dtype=float)
    T = float(period_s)
    a1, a2 = np.exp(-h1 * T), np.exp(-h2 * T)
    phi1 = -np.expm1(-h1 * T) / h1
    phi2 = -np.expm1(-h2 * T) / h2
    dh = h2 - h1
    same = np.isclose(dh, 0.0)
    safe = np.where(same, 1.0, dh)
    c12 = np.where(same, T * a1, (a1 - a2) / safe)
    # Equal rates: g1 = ∫₀ᵀ s e^{-h s} ds = (1 - e^{-hT}(1 + hT)) / h².
    g1_same = (1.0 - a1 * (1.0 + h1 * T)) / h1**2
    g1 = np.where(same, g1_same, (phi1 - phi2) / safe)
    return a1, c12, g1, a2, phi2


class AuxiliaryDynamics(LeafSystem):
    """State ξ = [ξ′₁; ξ′₂] (2m) of eqs. (24)-(27), driven by the feature acceleration lost to saturation.

    .. pydrake_system::

        name: AuxiliaryDynamics
        input_ports:
        - delta_tau
        - feature_accel_map
        output_ports:
        - xi1
        - xi2
        - xi1_dot
        - xi

    ``delta_tau`` (n, Nm) is Δτ = sat(τ) - τ from the saturation block; ``feature_accel_map`` (m·n,
    row-major) is J_s M̂⁻¹ from the controller, so Δr = J_s M̂⁻¹ Δτ (eq. 23 with pseudo-inverses,
    docs/modelling.md, 'ADM input': the feature acceleration lost to saturation, px/s²).  Per feature (eq. 24):

        ξ̇′₁ = -Ĥ₁ ξ′₁ + ξ′₂,   ξ̇′₂ = -Ĥ₂ ξ′₂ + Δr.

    Discrete at ``period_s`` with the exact ZOH transition (:func:`adm_transition`), since Δτ is held
    between control ticks.  Timing: at tick t_k the inputs still hold Δτ and the map of the previous
    tick, so ``xi1``, ``xi2``, ``xi1_dot`` are ξ(t_k) = Φ ξ_{k-1} + Γ Δr_{k-1} computed from the stored
    state and the inputs (direct feedthrough from ``delta_tau``; there is no algebraic loop because the
    controller's torque output is its state).  ``xi`` (2m) is the stored state ξ_{k}, for logs.
    ξ̇′₁ = -Ĥ₁ ξ′₁ + ξ′₂ (eq. 27).  With Δτ ≡ 0 and ξ(0) = 0, ξ stays 0.
    """

    def __init__(self, *, h1: np.ndarray, h2: np.ndarray, num_joints: int, period_s: float = 1e-3):
        super().__init__()
        self._h1 = np.asarray(h1, dtype=float)
        self._h2 = np.asarray(h2, dtype=float)
        m = len(self._h1)
        if len(self._h2) != m or m == 0:
            raise ValueError(f"AuxiliaryDynamics: h1 and h2 need the same non-zero length, got {m} and {len(self._h2)}")
        if not (np.all(self._h1 > 0) and np.all(self._h2 > 0)):
            raise ValueError(f"AuxiliaryDynamics: h1, h2 must be > 0 (H Hurwitz), got h1={self._h1}, h2={self._h2}")
        if not period_s > 0 or num_joints <= 0:
            raise ValueError(f"AuxiliaryDynamics: period_s > 0 and num_joints > 0 needed, got {period_s}, {num_joints}")
        self._m, self._n = m, int(num_joints)
        self._a1, self._c12, self._g1, self._a2, self._g2 = adm_transition(self._h1, self._h2, period_s)
        # advanced_state and ξ̇′₁, compiled, with the transition's coefficients packed once.
        self._T = ADM_LAYOUT.stack(a1=self._a1, c12=self._c12, g1=self._g1, a2=self._a2, g2=self._g2,
                                   minus_h1=-self._h1)  # fmt: skip
        self._delta_tau_port = self.DeclareVectorInputPort("delta_tau", self._n)
        self._map_port = self.DeclareVectorInputPort("feature_accel_map", m * self._n)
        self._xi = self.DeclareDiscreteState(2 * m)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)
        # [ξ′₁(t_k); ξ′₂(t_k); ξ̇′₁(t_k)], computed once per context change and sliced by the ports.
        self._advanced = self.DeclareCacheEntry(
            "advanced auxiliary state",
            ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros((3, m))), calc=self._calc_advanced),
            prerequisites_of_calc={self.xd_ticket(), self.all_input_ports_ticket()},
        )
        deps = {self._advanced.ticket()}
        self.DeclareVectorOutputPort("xi1", m, self._make_calc(0), prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("xi2", m, self._make_calc(1), prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("xi1_dot", m, self._make_calc(2), prerequisites_of_calc=deps)
        self.DeclareStateOutputPort("xi", self._xi)

    def delta_r(self, context: Context) -> np.ndarray:
        """Δr = J_s M̂⁻¹ Δτ (m, px/s²) from the inputs."""
        G = self._map_port.Eval(context).reshape(self._m, self._n)
        return feature_acceleration_loss(G, self._delta_tau_port.Eval(context))

    def advanced_state(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """ξ′₁, ξ′₂ one period after the stored state, under the current inputs (what the ports output)."""
        advanced = self._advanced.Eval(context)
        return advanced[0].copy(), advanced[1].copy()

    def _calc_advanced(self, context: Context, value: AbstractValue) -> None:
        xi = context.get_discrete_state(self._xi).value()
        kernels.adm_advance(
            xi, self._delta_tau_port.Eval(context), self._map_port.Eval(context), self._T, value.get_mutable_value()
        )

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        discrete_state.set_value(self._xi, self._advanced.Eval(context)[:2].ravel())

    def _make_calc(self, row: int):
        def calc(context: Context, output: BasicVector) -> None:
            output.SetFromVector(self._advanced.Eval(context)[row])

        return calc
