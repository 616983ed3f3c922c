"""The kernels in numpy: every function of the compiled module, with its signature, composed of the references.

Each writes into the caller's arrays and returns what the compiled kernel returns; its arithmetic is that of the
numpy functions of :mod:`drake_vsadmit.geometry.camera`, :mod:`drake_vsadmit.geometry.trajectory` and
:mod:`drake_vsadmit.model.laws`, so the compiled form is tested against these (``tests/model/test_kernels.py``)
and a simulation on either gives the same bits.  :mod:`drake_vsadmit.model.kernels` chooses between the two.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialAcceleration

from drake_vsadmit.config import TrajectoryConfig
from drake_vsadmit.geometry import camera
from drake_vsadmit.geometry.trajectory import desired_tool_position as _desired_tool_position
from drake_vsadmit.model import laws
from drake_vsadmit.model.laws import LAW_INTEGRAL, LAW_LEAKAGE, LAW_STATIC, PATH_LAYOUT, SLIDING_LAYOUT  # noqa: F401


def _intrinsics(f: float, cx: float, cy: float, width: float = 0.0, height: float = 0.0) -> camera.PinholeIntrinsics:
    return camera.PinholeIntrinsics(f, cx, cy, width, height)


def all_finite(x: np.ndarray) -> bool:
    return bool(np.all(np.isfinite(x)))


def project_with_derivatives(p, pd, pdd, f, cx, cy, s, sd, sdd) -> None:
    s[:], sd[:], sdd[:] = camera.project_with_derivatives(p, pd, pdd, _intrinsics(f, cx, cy))


def interaction_matrix(s, Z, f, cx, cy, L) -> None:
    L[:] = camera.interaction_matrix(s, Z, _intrinsics(f, cx, cy))


def camera_measure(X_WC, p_WA, f, cx, cy, width, height, s, Z) -> bool:
    intrinsics = _intrinsics(f, cx, cy, width, height)
    p = camera.points_in_camera(X_WC[:, :3], X_WC[:, 3], p_WA)
    Z[:] = p[:, 2]
    front = Z > 0
    s[:] = np.nan  # no projection behind the camera
    s[np.repeat(front, 2)] = camera.project(p[front], intrinsics)
    return not camera.visibility_violations(s, Z, intrinsics)


def translating_camera_features(R_WC, p_WC, v_WC, a_WC, p_WA, f, cx, cy, s, sd, sdd, Z) -> None:
    s[:], sd[:], sdd[:], Z[:] = camera.features_of_translating_camera(
        R_WC, p_WC, v_WC, a_WC, p_WA, _intrinsics(f, cx, cy)
    )


def desired_tool_position(t, params, p, v, a) -> None:
    fields = {name: params[PATH_LAYOUT[name]] for name in PATH_LAYOUT.offsets}
    cfg = TrajectoryConfig(**{k: (list(x) if len(x) > 1 else float(x[0])) for k, x in fields.items()})
    p[:], v[:], a[:] = _desired_tool_position(t, cfg)


def reference_features(R_WC, p_TC_W, p_d, v_d, a_d, n_W, p_WA, e, ed, edd, f, cx, cy, out) -> None:
    m = 2 * len(p_WA)
    p, v, a = p_d - e * n_W, v_d - ed * n_W, a_d - edd * n_W
    s, sd, sdd, _ = camera.features_of_translating_camera(R_WC, p + p_TC_W, v, a, p_WA, _intrinsics(f, cx, cy))
    out[:m], out[m : 2 * m], out[2 * m : 3 * m], out[3 * m :] = s, sd, sdd, p


def admittance_step(Ad, Bd, x, F_d, F_meas, k_p, k_j, period, out) -> bool:
    e_f = F_d - F_meas
    if not np.isfinite(e_f):
        return False
    out[:] = laws.admittance_update(Ad, Bd, x, e_f, k_p, k_j, period)
    return True


def feature_kinematics(J_WC, v, s, Z, A, f, cx, cy, J_C, J_s, s_dot, Jdot_s_v) -> None:
    intrinsics = _intrinsics(f, cx, cy)
    J_VW = np.vstack((J_WC[3:], J_WC[:3]))  # Drake's [w; v] rows to [v; w] (row-major, as the products take it)
    J_C[:] = J_VW
    J_s[:] = camera.interaction_matrix(s, Z, intrinsics) @ J_VW
    V = J_VW @ v
    v_C, w_C = V[:3], V[3:]
    p = camera.back_project(s, Z, intrinsics)
    pdot = camera.point_velocity_in_camera(p, v_C, w_C)
    pddot = camera.point_acceleration_in_camera(p, pdot, v_C, w_C, A[3:], A[:3])
    _, s_dot[:], Jdot_s_v[:] = camera.project_with_derivatives(p, pdot, pddot, intrinsics)


def _normal_equations(J_s, b, JtJ, Jtb) -> None:
    JtJ[:] = J_s.T @ J_s
    Jtb[:] = J_s.T @ b


def sliding_mode_law(s, s_r, s_r_dot, s_r_ddot, xi1, xi2, xi1_dot, s_dot, Jdot_s_v, J_s, k, P, law, e_c, r, k_used, b,
                     JtJ, Jtb) -> None:  # fmt: skip
    rows = {name: P[SLIDING_LAYOUT.offsets[name]] for name in SLIDING_LAYOUT.offsets}
    lam = rows["lam"]
    e_c[:], e_c_dot, r[:] = laws.sliding_variable(s - s_r, s_dot - s_r_dot, xi1, xi1_dot, lam)
    k_used[:] = laws.gains_in_use(k, r, laws.ADAPTIVE_LAWS[law], rows["a"])
    v_cmd = laws.feature_acceleration_command(s_r_ddot, xi1_dot, xi2, e_c_dot, r, k_used, lam, rows["phi"],
                                              rows["h1"], rows["h2"])  # fmt: skip
    b[:] = v_cmd - Jdot_s_v
    _normal_equations(J_s, b, JtJ, Jtb)


def computed_torque(M, qdd, Cv, tau_g, J_tip, n_W, F_n, tau) -> bool:
    tau[:] = laws.joint_torque(M, qdd, Cv, tau_g, J_tip, n_W, F_n)
    return all_finite(tau)


def update_gain(k, r, law, G, period, k_next) -> None:
    k_next[:] = laws.update_gain_packed(k, r, law, G, period)


def pvfc_vision(s, s_d, s_d_dot, s_d_ddot, s_dot, Jdot_s_v, K_dv, K_pv, J_s, e_s, b, JtJ, Jtb) -> None:
    e_s[:] = s - s_d
    b[:] = laws.pvfc_feature_acceleration(s, s_d, s_d_dot, s_d_ddot, s_dot, K_dv, K_pv) - Jdot_s_v
    _normal_equations(J_s, b, JtJ, Jtb)


def contact_force(X_WT, f_reaction, p_TTcm_T, w_WT, A_WT, mass, g_W, n_W, out) -> float:
    A = SpatialAcceleration(A_WT[:3], A_WT[3:])
    out[:] = laws.contact_force_W(X_WT[:, :3], f_reaction, p_TTcm_T, w_WT, A, mass, g_W)
    return float(n_W @ out)


def adm_advance(xi, delta_tau, G_flat, T, out) -> None:
    out[:] = laws.adm_advance(xi, delta_tau, G_flat.reshape(T.shape[1], len(delta_tau)), T)


def saturate(tau, lo, hi, fraction, w, out) -> None:
    out[:] = laws.disturbed(laws.saturate(tau, lo, hi), fraction, w)


def saturation_loss(tau, lo, hi, out) -> None:
    out[:] = laws.saturate(tau, lo, hi) - tau


# ----------------------------------------------------------------------------------------------------------


def example_arguments(rng: np.random.Generator) -> dict[str, tuple]:
    """Arguments of each kernel at the paper's sizes (N = 4 points, m = 8 features, n = 6 joints)."""
    N, m, n = 4, 8, 6
    f, cx, cy = 1000.0, 512.0, 512.0
    p = np.column_stack((rng.uniform(-0.2, 0.2, (N, 2)), rng.uniform(0.3, 0.6, N)))
    p_WA = np.column_stack((rng.uniform(-0.1, 0.1, (N, 2)), np.zeros(N)))
    X_WC = RigidTransform(RollPitchYaw(np.pi, 0.0, 0.0), (0.0, 0.0, 0.5)).GetAsMatrix34()
    R_WC = RollPitchYaw(np.pi, 0.0, 0.0).ToRotationMatrix().matrix() @ np.eye(3)
    v3 = [rng.normal(size=3) for _ in range(5)]
    vm = [rng.normal(size=m) for _ in range(9)]
    s, Z = rng.uniform(400, 600, m), rng.uniform(0.3, 0.6, N)
    J_s, J_tip = rng.normal(size=(m, n)), np.asfortranarray(rng.normal(size=(3, n)))
    P = laws.SLIDING_LAYOUT.stack(**{name: rng.uniform(1, 20, m) for name in laws.SLIDING_LAYOUT.offsets})
    G = laws.gain_constants(rng.uniform(1, 20, m), rng.uniform(1, 20, m), 1e-3)
    T = laws.ADM_LAYOUT.stack(**{name: rng.uniform(-1, 1, m) for name in laws.ADM_LAYOUT.offsets})
    tau, lo, hi = rng.normal(scale=10, size=n), np.full(n, -8.0), np.full(n, 8.0)
    out_m = [np.empty(m) for _ in range(4)]
    return {
        "all_finite": (rng.normal(size=2 * n),),
        "project_with_derivatives": (p, rng.normal(size=(N, 3)), rng.normal(size=(N, 3)), f, cx, cy,
                                     *(np.empty(m) for _ in range(3))),
        "interaction_matrix": (s, Z, f, cx, cy, np.empty((m, 6))),
        "camera_measure": (X_WC, p_WA, f, cx, cy, 1024.0, 1024.0, np.empty(m), np.empty(N)),
        "translating_camera_features": (R_WC, np.array([0.0, 0.0, 0.5]), v3[0], v3[1], p_WA, f, cx, cy,
                                        np.empty(m), np.empty(m), np.empty(m), np.empty(N)),
        "desired_tool_position": (4.2, laws.pack_path(TrajectoryConfig()), np.empty(3), np.empty(3), np.empty(3)),
        "reference_features": (R_WC, v3[0], np.array([0.0, 0.0, 0.4]), v3[1], v3[2], np.array([0.0, 0.0, 1.0]),
                               p_WA, 1e-3, 1e-2, 0.1, f, cx, cy, np.empty(3 * m + 3)),
        "admittance_step": (rng.normal(size=(2, 2)), rng.normal(size=2), rng.normal(size=4), 10.0, 9.0, 0.02, 0.08,
                            1e-3, np.empty(4)),
        "feature_kinematics": (np.asfortranarray(rng.normal(size=(6, n))), rng.normal(size=n), s, Z,
                               rng.normal(size=6), f, cx, cy, np.empty((6, n), order="F"), np.empty((m, n)),
                               np.empty(m), np.empty(m)),
        "sliding_mode_law": (*vm, J_s, rng.uniform(0, 5, m), P, laws.LAW_LEAKAGE, *out_m, np.empty((n, n)),
                             np.empty(n)),
        "computed_torque": (np.asfortranarray(rng.normal(size=(n, n))), *(rng.normal(size=n) for _ in range(3)),
                            J_tip, np.array([0.0, 0.0, 1.0]), 4.0, np.empty(n)),
        "update_gain": (vm[0], vm[1], laws.LAW_LEAKAGE, G, 1e-3, np.empty(m)),
        "pvfc_vision": (*vm[:6], 20.0, 50.0, J_s, np.empty(m), np.empty(m), np.empty((n, n)), np.empty(n)),
        "contact_force": (X_WC, v3[0], v3[1], v3[2], rng.normal(size=6), 0.3, np.array([0.0, 0.0, -9.81]),
                          np.array([0.0, 0.0, 1.0]), np.empty(3)),
        "adm_advance": (rng.normal(size=2 * m), tau, rng.normal(size=m * n), T, np.empty((3, m))),
        "saturate": (tau, lo, hi, 0.01, rng.normal(size=n), np.empty(n)),
        "saturation_loss": (tau, lo, hi, np.empty(n)),
    }  # fmt: skip
