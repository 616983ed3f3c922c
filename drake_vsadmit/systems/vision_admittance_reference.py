"""VisionAdmittanceReference: force error -> reference image-feature trajectory s_r (paper Section 3)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem, ValueProducer
from scipy.linalg import expm

from drake_vsadmit.config import FEATURE_MAPPINGS
from drake_vsadmit.geometry.camera import (
    PinholeIntrinsics,
    features_of_translating_camera,
    project_with_derivatives,
)
from drake_vsadmit.model import kernels


def discretize_admittance(
    inertia: float, damping: float, stiffness: float, period_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of B ë + D ė + K e = u: x = [e, ė], x⁺ = Ad x + Bd u.

    Exact for any B, D, K, so the literal admittance (D/K = 57 µs, docs/modelling.md, 'Discretisation') is as
    stable at 1 kHz as the calibrated one.
    """
    A = np.array([[0.0, 1.0], [-stiffness / inertia, -damping / inertia]])
    Bc = np.array([0.0, 1.0 / inertia])
    aug = np.zeros((3, 3))
    aug[:2, :2] = A
    aug[:2, 2] = Bc
    E = expm(aug * period_s)
    return E[:2, :2].copy(), E[:2, 2].copy()


def steady_state_offset(k_p: float, k_j: float, stiffness: float, e_f: float, integral: float) -> float:
    """e_p at equilibrium of the admittance: (k_p e_f + k_j ∫e_f) / K_a [m]."""
    return (k_p * e_f + k_j * integral) / stiffness


class VisionAdmittanceReference(LeafSystem):
    """The vision-admittance model as a reference generator (eqs. 18-22; modelling.md, 'Vision-admittance reference').

    .. pydrake_system::

        name: VisionAdmittanceReference
        input_ports:
        - p_d
        - p_d_dot
        - p_d_ddot
        - F_d
        - F_meas
        output_ports:
        - s_r
        - s_r_dot
        - s_r_ddot
        - p_r
        - e_p

    Left-multiplying (18) by J_sf⁺ turns the rank-deficient feature-space model into a Cartesian
    admittance along the plane normal n, driven by the PI force law (22):

        B_a ë_p + D_a ė_p + K_a e_p = k_p e_f + k_j ∫ e_f dt,   e_f = F_d - F_meas   [N]

    e_p [m] > 0 pushes the reference into the surface: p_r = p_d - e_p n (m, world).  The state
    [e_p, ė_p, ∫e_f, ë_p] is updated every ``period_s`` with the exact ZOH discretisation
    (:func:`discretize_admittance`) for u = k_p e_f + k_j ∫e_f held over the period.  At equilibrium
    e_p = (k_p e_f + k_j ∫ e_f)/K_a.

    The reference features s_r, ṡ_r, s̈_r (2N; px, px/s, px/s²) are the projections of the world points
    seen from the reference camera pose (p_r, fixed R_WT) composed with the mount X_TC
    (``mapping="exact"``), or the paper's first-order reading e_s = L_s(s_d, Z_d) R_CW (p_r - p_d)
    (``mapping="first_order"``, with its time derivatives taken along the moving s_d).  With e_p = 0 both
    give s_r = s_d.  ë_p in s̈_r is the mean
    acceleration over the last period, (ė_p(t_k) - ė_p(t_{k-1}))/T: for an admittance much faster than the
    sampling (the literal D_e/K_e = 57 µs) the instantaneous ë_p sampled once per period is aliased and
    biased, the mean is not.  Deviation from the paper: (19)-(21) are not used as written (their matrices are
    singular and their factors in the wrong order, docs/modelling.md, 'Admittance form').
    """

    _FIRST_ORDER_STEP_M = 1e-5  # central-difference step for the first-order mapping's derivative

    def __init__(
        self,
        *,
        stiffness_N_per_m: float,
        damping_N_s_per_m: float,
        inertia_kg: float,
        k_p: float,
        k_j: float,
        R_WT: np.ndarray,
        X_TC: RigidTransform,
        p_WA: np.ndarray,
        intrinsics: PinholeIntrinsics,
        n_W: np.ndarray = (0.0, 0.0, 1.0),
        period_s: float = 1e-3,
        mapping: str = "exact",
    ):
        super().__init__()
        for name, value in (
            ("stiffness_N_per_m", stiffness_N_per_m),
            ("damping_N_s_per_m", damping_N_s_per_m),
            ("inertia_kg", inertia_kg),
            ("period_s", period_s),
        ):
            if not value > 0:
                raise ValueError(f"VisionAdmittanceReference: {name} must be > 0, got {value}")
        if mapping not in FEATURE_MAPPINGS:
            raise ValueError(f"VisionAdmittanceReference: mapping must be one of {FEATURE_MAPPINGS}, got {mapping!r}")
        self.K, self.D, self.B = float(stiffness_N_per_m), float(damping_N_s_per_m), float(inertia_kg)
        self.k_p, self.k_j = float(k_p), float(k_j)
        self._period = float(period_s)
        self._Ad, self._Bd = discretize_admittance(self.B, self.D, self.K, self._period)
        n = np.asarray(n_W, dtype=float)
        self._n_W = n / np.linalg.norm(n)
        R_WT = np.asarray(R_WT, dtype=float)
        self._R_WC = R_WT @ X_TC.rotation().matrix()
        self._p_TC_W = R_WT @ X_TC.translation()
        self._p_WA = np.ascontiguousarray(np.asarray(p_WA, dtype=float).reshape(-1, 3))
        self._intr = intrinsics
        self._camera = (intrinsics.focal_length_px, intrinsics.cx_px, intrinsics.cy_px)
        self._mapping = mapping
        m = 2 * len(self._p_WA)
        self._m = m
        self._x_next = np.empty(4)
        self._p_d_port = self.DeclareVectorInputPort("p_d", 3)
        self._p_d_dot_port = self.DeclareVectorInputPort("p_d_dot", 3)
        self._p_d_ddot_port = self.DeclareVectorInputPort("p_d_ddot", 3)
        self._F_d_port = self.DeclareVectorInputPort("F_d", 1)
        self._F_port = self.DeclareVectorInputPort("F_meas", 1)
        motion_ports = (self._p_d_port, self._p_d_dot_port, self._p_d_ddot_port)
        # [e_p, ė_p, ∫e_f, mean ë_p over the last period]
        self._x = self.DeclareDiscreteState(4)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        deps = {self.xd_ticket(), *(self.input_port_ticket(p.get_index()) for p in motion_ports)}
        # s_r, ṡ_r, s̈_r and p_r are computed together once per context change, then sliced by the ports.
        self._features_cache = self.DeclareCacheEntry(
            "reference features and position [s_r; s_r_dot; s_r_ddot; p_r]",
            ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(3 * m + 3)), calc=self._calc_features_cache),
            prerequisites_of_calc=deps,
        )
        cache_dep = {self._features_cache.ticket()}
        for i, name in enumerate(("s_r", "s_r_dot", "s_r_ddot")):
            self.DeclareVectorOutputPort(
                name, m, self._make_slice_calc(slice(i * m, (i + 1) * m)), prerequisites_of_calc=cache_dep
            )
        self.DeclareVectorOutputPort(
            "p_r", 3, self._make_slice_calc(slice(3 * m, 3 * m + 3)), prerequisites_of_calc=cache_dep
        )
        self.DeclareVectorOutputPort("e_p", 1, self._calc_e_p, prerequisites_of_calc={self.xd_ticket()})

    # -- state update ------------------------------------------------------------------------------------
    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x = context.get_discrete_state(self._x).value()
        F_d, F = self._F_d_port.Eval(context)[0], self._F_port.Eval(context)[0]
        # x⁺ = Ad [e, ė] + Bd u, ∫e_f += e_f T and the mean ë over the period, compiled.
        if not kernels.admittance_step(self._Ad, self._Bd, x, F_d, F, self.k_p, self.k_j, self._period, self._x_next):
            raise RuntimeError(f"VisionAdmittanceReference: non-finite force error at t = {context.get_time():.4f} s")
        discrete_state.set_value(self._x, self._x_next)

    # -- outputs -------------------------------------------------------------------------------------------
    def admittance_state(self, context: Context) -> tuple[float, float, float]:
        """e_p [m], ė_p [m/s], ë_p [m/s²] (the mean over the last period)."""
        e, ed, _, edd = context.get_discrete_state(self._x).value()
        return e, ed, edd

    def reference_motion(self, context: Context) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p_r, ṗ_r, p̈_r of the tool tip [m, m/s, m/s²] in world."""
        e, ed, edd = self.admittance_state(context)
        n = self._n_W
        p = self._p_d_port.Eval(context) - e * n
        v = self._p_d_dot_port.Eval(context) - ed * n
        a = self._p_d_ddot_port.Eval(context) - edd * n
        return p, v, a

    def reference_features(self, context: Context) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p, v, a = self.reference_motion(context)
        if self._mapping == "exact":
            s, sd, sdd, _ = features_of_translating_camera(self._R_WC, p + self._p_TC_W, v, a, self._p_WA, self._intr)
            return s, sd, sdd
        # First order (the paper's reading): s_r = s_d + e_p g(t), g = ∂π/∂p_C · m with m = R_CW n the
        # camera-frame displacement of the points per unit e_p (constant: the orientation is fixed).  g and
        # its time derivatives are central differences of the exact projection along m (error O(h²)),
        # because g changes with t through the desired points: ṡ_r = ṡ_d + ġ e + g ė and
        # s̈_r = s̈_d + g̈ e + 2 ġ ė + g ë.
        e, ed, edd = self.admittance_state(context)
        p_d = p + e * self._n_W
        v_d = v + ed * self._n_W
        a_d = a + edd * self._n_W
        R = self._R_WC
        pts = (self._p_WA - (p_d + self._p_TC_W)) @ R
        pdot = np.tile(-(R.T @ v_d), (len(pts), 1))
        pddot = np.tile(-(R.T @ a_d), (len(pts), 1))
        m = R.T @ self._n_W
        h = self._FIRST_ORDER_STEP_M
        s_d, sd_d, sdd_d = project_with_derivatives(pts, pdot, pddot, self._intr)
        plus = project_with_derivatives(pts + h * m, pdot, pddot, self._intr)
        minus = project_with_derivatives(pts - h * m, pdot, pddot, self._intr)
        g, gd, gdd = ((hi - lo) / (2.0 * h) for hi, lo in zip(plus, minus, strict=True))
        return s_d + g * e, sd_d + gd * e + g * ed, sdd_d + gdd * e + 2.0 * gd * ed + g * edd

    def _calc_features_cache(self, context: Context, value: AbstractValue) -> None:
        out = value.get_mutable_value()
        if self._mapping == "exact":  # reference_motion and reference_features, compiled
            e, ed, _, edd = context.get_discrete_state(self._x).value()
            kernels.reference_features(
                self._R_WC, self._p_TC_W, self._p_d_port.Eval(context), self._p_d_dot_port.Eval(context),
                self._p_d_ddot_port.Eval(context), self._n_W, self._p_WA, e, ed, edd, *self._camera, out,
            )  # fmt: skip
            return
        m = self._m
        s, sd, sdd = self.reference_features(context)
        out[:m], out[m : 2 * m], out[2 * m : 3 * m] = s, sd, sdd
        out[3 * m :] = self.reference_motion(context)[0]

    def _make_slice_calc(self, rows: slice):
        def calc(context: Context, output: BasicVector) -> None:
            output.SetFromVector(self._features_cache.Eval(context)[rows])

        return calc

    def _calc_e_p(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._x).value()[0])
