"""Compiled (numba) kernels of the per-tick mathematics of the blocks: the same arithmetic, without numpy's
per-call overhead on 3- to 8-element arrays.

Each kernel mirrors a numpy function that stays the tested reference (``tests/test_kernels.py`` compares the
two): :mod:`drake_vsadmit.geometry.camera`, :mod:`drake_vsadmit.geometry.trajectory`, ``ArmModel.evaluate``,
the control laws of :mod:`drake_vsadmit.systems.ltasmc` and :mod:`drake_vsadmit.systems.pvfc`, the force
sensor, the auxiliary dynamics and the saturation.  They perform the same floating-point operations in the
same order, and every matrix product goes through ``np.dot`` (BLAS, as numpy's ``@`` does) with the operands in
the memory layout numpy sees, so a simulation gives the same numbers to the last bit.  The linear solves are
not here: the blocks call numpy's own LAPACK gufuncs (:func:`solve`, :func:`lstsq`), bitwise what
``np.linalg`` returns.

Kernels write into arrays the caller allocated once (no per-tick allocation, no boxing of results).  They are
compiled for explicit signatures when this module is first imported and cached on disk (``cache=True``: in
``__pycache__`` beside this file; where the package folder is read-only, numba's user cache folder, or the
folder ``NUMBA_CACHE_DIR`` names), so the compilation (about 15 s) is paid once per install: later imports,
in any process or worker, load the machine code (about 0.7 s).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

try:  # numpy's own LAPACK gufuncs: what np.linalg.solve / lstsq call, without their Python-side checks
    from numpy.linalg import _umath_linalg as _lapack
except ImportError:  # pragma: no cover - a numpy without the private module: the public functions
    _lapack = None

_f8 = nb.float64
_b1 = nb.boolean
_i8 = nb.int64
# Outputs: contiguous vectors and row-major matrices.  Inputs are declared read-only, which takes writable and
# read-only arrays alike (a discrete state's value() is read-only).
_V = nb.float64[::1]
_C = nb.float64[:, ::1]
_F = nb.float64[::1, :]
_Vi = nb.types.Array(nb.float64, 1, "C", readonly=True)
_Ci = nb.types.Array(nb.float64, 2, "C", readonly=True)  # row-major (numpy's default)
_Fi = nb.types.Array(nb.float64, 2, "F", readonly=True)  # column-major (what pydrake returns for Eigen matrices)
_OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}  # numpy semantics: 1/0 = inf, no exception


def _jit(*signatures):
    return nb.njit(list(signatures), **_OPTIONS)


# ----------------------------------------------------------------------------------------------------------
# Linear algebra: numpy's gufuncs (bitwise np.linalg), checked like np.linalg


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(A, b)`` for a square A and a vector or matrix b, by the same LAPACK call.

    A singular A gives what ``np.linalg.solve`` gives (LinAlgError): a non-finite result of the gufunc is
    handed to the public function to raise or return.
    """
    if _lapack is None:
        return np.linalg.solve(A, b)
    x = (_lapack.solve1 if b.ndim == 1 else _lapack.solve)(A, b, signature="dd->d")
    if not all_finite(x.reshape(-1)):
        return np.linalg.solve(A, b)
    return x


def lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.lstsq(A, b, rcond=None)[0]`` for a vector b, by the same LAPACK call (gelsd)."""
    if _lapack is None:
        return np.linalg.lstsq(A, b, rcond=None)[0]
    rcond = np.finfo(np.float64).eps * max(A.shape)
    x = _lapack.lstsq(A, b[:, None], rcond, signature="ddd->ddid")[0]
    if not all_finite(x.reshape(-1)):
        return np.linalg.lstsq(A, b, rcond=None)[0]
    return x[:, 0]


@_jit(_b1(_Vi))
def all_finite(x):
    """``np.all(np.isfinite(x))``."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


# ----------------------------------------------------------------------------------------------------------
# Pinhole camera (drake_vsadmit.geometry.camera)


@nb.njit(**_OPTIONS)
def _project_with_derivatives(p, pd, pdd, f, cx, cy, s, sd, sdd):
    # pd, pdd have one row per point or one row shared by all (numpy's broadcasting of a (1, 3) row).
    for i in range(p.shape[0]):
        j = i if pd.shape[0] > 1 else 0
        k = i if pdd.shape[0] > 1 else 0
        iZ = 1.0 / p[i, 2]
        Zd = pd[j, 2]
        Zdd = pdd[k, 2]
        for c in range(2):
            X = p[i, c]
            num = (pd[j, c] - X * Zd * iZ) * iZ
            s[2 * i + c] = f * X * iZ + (cx if c == 0 else cy)
            sd[2 * i + c] = f * num
            sdd[2 * i + c] = f * ((pdd[k, c] - X * Zdd * iZ) * iZ - 2.0 * Zd * num * iZ)


@_jit(nb.void(_Ci, _Ci, _Ci, _f8, _f8, _f8, _V, _V, _V))
def project_with_derivatives(p, pd, pdd, f, cx, cy, s, sd, sdd):
    """:func:`drake_vsadmit.geometry.camera.project_with_derivatives` into s, sd, sdd (2N each)."""
    _project_with_derivatives(p, pd, pdd, f, cx, cy, s, sd, sdd)


@nb.njit(**_OPTIONS)
def _interaction_matrix(s, Z, f, cx, cy, L):
    for i in range(Z.shape[0]):
        x = (s[2 * i] - cx) / f
        y = (s[2 * i + 1] - cy) / f
        iz = 1.0 / Z[i]
        L[2 * i, 0] = f * -iz
        L[2 * i, 1] = f * 0.0
        L[2 * i, 2] = f * (x * iz)
        L[2 * i, 3] = f * (x * y)
        L[2 * i, 4] = f * -(1.0 + x * x)
        L[2 * i, 5] = f * y
        L[2 * i + 1, 0] = f * 0.0
        L[2 * i + 1, 1] = f * -iz
        L[2 * i + 1, 2] = f * (y * iz)
        L[2 * i + 1, 3] = f * (1.0 + y * y)
        L[2 * i + 1, 4] = f * (-x * y)
        L[2 * i + 1, 5] = f * -x


@_jit(nb.void(_Vi, _Vi, _f8, _f8, _f8, _C))
def interaction_matrix(s, Z, f, cx, cy, L):
    """:func:`drake_vsadmit.geometry.camera.interaction_matrix` into L (2N x 6)."""
    _interaction_matrix(s, Z, f, cx, cy, L)


@nb.njit(**_OPTIONS)
def _skew_T(w):
    S = np.empty((3, 3))
    S[0, 0], S[0, 1], S[0, 2] = 0.0, w[2], -w[1]
    S[1, 0], S[1, 1], S[1, 2] = -w[2], 0.0, w[0]
    S[2, 0], S[2, 1], S[2, 2] = w[1], -w[0], 0.0
    return S


@nb.njit(**_OPTIONS)
def _points_in_camera(R_WC, p_WC, p_WA):
    d = np.empty_like(p_WA)
    for i in range(p_WA.shape[0]):
        for c in range(3):
            d[i, c] = p_WA[i, c] - p_WC[c]
    return np.dot(d, R_WC)


@nb.njit(**_OPTIONS)
def _visible(s, Z, width, height):
    # visibility_violations(...) == [] (margin 0): every point in front of the camera and inside the image.
    for i in range(Z.shape[0]):
        u, v = s[2 * i], s[2 * i + 1]
        if not (Z[i] > 0.0 and 0.0 <= u <= width and 0.0 <= v <= height):
            return False
    return True


@_jit(_b1(_Fi, _Ci, _f8, _f8, _f8, _f8, _f8, _V, _V))
def camera_measure(X_WC, p_WA, f, cx, cy, width, height, s, Z):
    """CameraFeatureSensor.measure for the pose X_WC (3 x 4, ``RigidTransform.GetAsMatrix34()``): the
    noise-free features s (NaN for a point behind the camera) and depths Z; returns whether every point is
    visible (``visibility_violations`` is empty)."""
    R_WC = np.empty((3, 3)).T  # column-major, as RotationMatrix.matrix() is
    for r in range(3):
        for c in range(3):
            R_WC[r, c] = X_WC[r, c]
    p = _points_in_camera(R_WC, X_WC[:, 3].copy(), p_WA)
    for i in range(p.shape[0]):
        Z[i] = p[i, 2]
        if p[i, 2] > 0:
            s[2 * i] = f * p[i, 0] / p[i, 2] + cx
            s[2 * i + 1] = f * p[i, 1] / p[i, 2] + cy
        else:  # no projection behind the camera
            s[2 * i] = np.nan
            s[2 * i + 1] = np.nan
    return _visible(s, Z, width, height)


@nb.njit(**_OPTIONS)
def _translating_camera_features(R_WC, p_WC, v_WC, a_WC, p_WA, f, cx, cy, s, sd, sdd, Z):
    p = _points_in_camera(R_WC, p_WC, p_WA)
    Rt = R_WC.T
    pdot = np.empty((1, 3))  # one row shared by every point, as numpy broadcasts it
    pddot = np.empty((1, 3))
    pdot[0] = -np.dot(Rt, v_WC)
    pddot[0] = -np.dot(Rt, a_WC)
    _project_with_derivatives(p, pdot, pddot, f, cx, cy, s, sd, sdd)
    for i in range(p.shape[0]):
        Z[i] = p[i, 2]


@_jit(nb.void(_Ci, _Vi, _Vi, _Vi, _Ci, _f8, _f8, _f8, _V, _V, _V, _V))
def translating_camera_features(R_WC, p_WC, v_WC, a_WC, p_WA, f, cx, cy, s, sd, sdd, Z):
    """:func:`drake_vsadmit.geometry.camera.features_of_translating_camera` into s, sd, sdd (2N) and Z (N)."""
    _translating_camera_features(R_WC, p_WC, v_WC, a_WC, p_WA, f, cx, cy, s, sd, sdd, Z)


# ----------------------------------------------------------------------------------------------------------
# The desired path (drake_vsadmit.geometry.trajectory) and the admittance reference


@_jit(nb.void(_f8, _Vi, _V, _V, _V))
def desired_tool_position(t, params, p, v, a):
    """:func:`drake_vsadmit.geometry.trajectory.desired_tool_position` into p, v, a; ``params`` is
    [hold_end, approach_end, cubic, target (3), R, w, center (3)] (DesiredTrajectory packs it)."""
    hold_end, approach_end, c = params[0], params[1], params[2]
    for i in range(3):
        v[i] = 0.0
        a[i] = 0.0
    if t < hold_end:
        for i in range(3):
            p[i] = params[3 + i]
        if t < approach_end:
            d = approach_end - t
            p[2] += c * math.pow(d, 3.0)  # Python's float ** int is C's pow
            v[2] = -3.0 * c * math.pow(d, 2.0)
            a[2] = 6.0 * c * d
        return
    R, w = params[6], params[7]
    th = w * (t - hold_end)
    sn, cs = np.sin(th), np.cos(th)
    p[0] = params[8] + R * sn
    p[1] = params[9] + R * cs
    p[2] = params[10]
    v[0] = R * w * cs
    v[1] = -R * w * sn
    v[2] = 0.0
    a[0] = -R * w * w * sn
    a[1] = -R * w * w * cs
    a[2] = 0.0


@_jit(nb.void(_Ci, _Vi, _Vi, _Vi, _Vi, _Vi, _Ci, _f8, _f8, _f8, _f8, _f8, _f8, _V))
def reference_features(R_WC, p_TC_W, p_d, v_d, a_d, n_W, p_WA, e, ed, edd, f, cx, cy, out):
    """VisionAdmittanceReference's exact mapping: p_r = p_d - e n (and its derivatives) and the features seen
    from the camera at p_r + p_TC_W: ``out`` = [s_r, ṡ_r, s̈_r (m each), p_r (3)]."""
    m = 2 * p_WA.shape[0]
    p = np.empty(3)
    v = np.empty(3)
    a = np.empty(3)
    p_WC = np.empty(3)
    for i in range(3):
        p[i] = p_d[i] - e * n_W[i]
        v[i] = v_d[i] - ed * n_W[i]
        a[i] = a_d[i] - edd * n_W[i]
        p_WC[i] = p[i] + p_TC_W[i]
    s, sd, sdd, Z = np.empty(m), np.empty(m), np.empty(m), np.empty(m // 2)
    _translating_camera_features(R_WC, p_WC, v, a, p_WA, f, cx, cy, s, sd, sdd, Z)
    out[:m] = s
    out[m : 2 * m] = sd
    out[2 * m : 3 * m] = sdd
    out[3 * m : 3 * m + 3] = p


@_jit(_b1(_Ci, _Vi, _Vi, _f8, _f8, _f8, _f8, _f8, _V))
def admittance_step(Ad, Bd, x, F_d, F_meas, k_p, k_j, period, out):
    """VisionAdmittanceReference's update: x = [e, ė, ∫e_f, ë_mean] -> ``out``; False for a non-finite e_f."""
    e_f = F_d - F_meas
    if not math.isfinite(e_f):
        return False
    e, ed, integral = x[0], x[1], x[2]
    u = k_p * e_f + k_j * integral
    y = np.dot(Ad, np.array((e, ed))) + Bd * u
    out[0] = y[0]
    out[1] = y[1]
    out[2] = integral + e_f * period
    out[3] = (y[1] - ed) / period
    return True


# ----------------------------------------------------------------------------------------------------------
# The controller's model of the arm (drake_vsadmit.robot.ArmModel.evaluate)


@_jit(nb.void(_Fi, _Vi, _Vi, _Vi, _Vi, _f8, _f8, _f8, _F, _C, _V, _V))
def feature_kinematics(J_WC, v, s, Z, A_bias, f, cx, cy, J_C, J_s, s_dot, Jdot_s_v):
    """ArmModel.evaluate's feature kinematics: J_C (6 x n, [v; w] rows, column-major as numpy's vstack
    of Drake's column-major Jacobian is) from Drake's camera Jacobian J_WC ([w; v] rows), J_s = L_s J_C,
    ṡ = J_s q̇ and J̇_s q̇ from the camera's bias acceleration A_bias = [α; a] (SpatialAcceleration.get_coeffs()),
    with the points back-projected from (s, Z)."""
    n = J_WC.shape[1]
    for c in range(n):
        for r in range(3):
            J_C[r, c] = J_WC[3 + r, c]
            J_C[3 + r, c] = J_WC[r, c]
    L = np.empty((s.shape[0], 6))
    _interaction_matrix(s, Z, f, cx, cy, L)
    J_s[:, :] = np.dot(L, J_C)
    V = np.dot(J_C, v)
    v_C = V[:3].copy()
    w_C = V[3:].copy()
    N = Z.shape[0]
    p = np.empty((N, 3))
    for i in range(N):
        p[i, 0] = (s[2 * i] - cx) * Z[i] / f
        p[i, 1] = (s[2 * i + 1] - cy) * Z[i] / f
        p[i, 2] = Z[i]
    Sw = _skew_T(w_C)
    pS = np.dot(p, Sw)
    pdot = np.empty((N, 3))
    for i in range(N):
        for c in range(3):
            pdot[i, c] = -v_C[c] - pS[i, c]
    alpha = A_bias[:3].copy()
    a_C = A_bias[3:].copy()
    vS = np.dot(v_C, Sw)
    pSa = np.dot(p, _skew_T(alpha))
    pdS = np.dot(pdot, Sw)
    pddot = np.empty((N, 3))
    for i in range(N):
        for c in range(3):
            pddot[i, c] = ((vS[c] - a_C[c]) - pSa[i, c]) - pdS[i, c]
    s_p = np.empty(2 * N)
    _project_with_derivatives(p, pdot, pddot, f, cx, cy, s_p, s_dot, Jdot_s_v)


# ----------------------------------------------------------------------------------------------------------
# Control laws (drake_vsadmit.systems.ltasmc, drake_vsadmit.systems.pvfc)

LAW_LEAKAGE, LAW_INTEGRAL, LAW_STATIC = 0, 1, 2


@_jit(nb.void(_Vi, _Vi, _Vi, _Vi, _Vi, _Vi, _Vi, _Vi, _Vi, _Ci, _Vi, _Ci, _i8, _V, _V, _V, _V, _C, _V))
def sliding_mode_law(s, s_r, s_r_dot, s_r_ddot, xi1, xi2, xi1_dot, s_dot, Jdot_s_v, J_s, k, P, law,
                     e_c, r, k_used, b, JtJ, Jtb):  # fmt: skip
    """LTASMC / ASMC up to the solve: e_c, r (29)-(30), the gains in use (a |r| for the static law), the
    feature acceleration command of (32)-(33) less J̇_s q̇ (b) and the normal equations J_sᵀJ_s, J_sᵀb.
    ``P`` rows: λ, φ, Ĥ₁, Ĥ₂, a."""
    m = s.shape[0]
    lam, phi, h1, h2, a = P[0], P[1], P[2], P[3], P[4]
    e_c_dot = np.empty(m)
    for i in range(m):
        e_c[i] = (s[i] - s_r[i]) - xi1[i]
        e_c_dot[i] = (s_dot[i] - s_r_dot[i]) - xi1_dot[i]
        r[i] = e_c_dot[i] + lam[i] * e_c[i]
        k_used[i] = a[i] * abs(r[i]) if law == LAW_STATIC else k[i]
    for i in range(m):
        v_cmd = s_r_ddot[i] - h1[i] * xi1_dot[i] - h2[i] * xi2[i] - lam[i] * e_c_dot[i]
        v_cmd = v_cmd - k_used[i] * np.sign(r[i]) - phi[i] * r[i]
        b[i] = v_cmd - Jdot_s_v[i]
    JtJ[:, :] = np.dot(J_s.T, J_s)
    Jtb[:] = np.dot(J_s.T, b)


@nb.njit(**_OPTIONS)
def _torque(M, qdd, Cv, tau_g, J_tip, n_W, F_n, tau):
    Fn = np.empty(3)
    for i in range(3):
        Fn[i] = F_n * n_W[i]
    Mq = np.dot(M, qdd)
    JF = np.dot(J_tip.T, Fn)
    ok = True
    for i in range(tau.shape[0]):
        tau[i] = Mq[i] + Cv[i] - tau_g[i] - JF[i]
        ok = ok and math.isfinite(tau[i])
    return ok


@_jit(_b1(_Fi, _Vi, _Vi, _Vi, _Fi, _Vi, _f8, _V), _b1(_Ci, _Vi, _Vi, _Vi, _Fi, _Vi, _f8, _V))
def computed_torque(M, qdd, Cv, tau_g, J_tip, n_W, F_n, tau):
    """τ = M q̈ + C q̇ - g - J_tipᵀ (F_n n) (:func:`drake_vsadmit.systems.ltasmc.computed_torque` after the
    solve); M column-major (Drake's) or row-major (the perturbed M̂); returns whether τ is finite."""
    return _torque(M, qdd, Cv, tau_g, J_tip, n_W, F_n, tau)


@_jit(nb.void(_Vi, _Vi, _i8, _Ci, _f8, _V))
def update_gain(k, r, law, G, period, k_next):
    """:func:`drake_vsadmit.systems.ltasmc.update_gain`; ``G`` rows: e^{-μT}, (1 - e^{-μT})/μ, a."""
    for i in range(k.shape[0]):
        ar = abs(r[i])
        if law == LAW_LEAKAGE:
            k_next[i] = G[0, i] * k[i] + G[1, i] * ar
        elif law == LAW_INTEGRAL:
            k_next[i] = k[i] + G[2, i] * ar * period
        else:
            k_next[i] = G[2, i] * ar


@_jit(nb.void(_Vi, _Vi, _Vi, _Vi, _Vi, _Vi, _f8, _f8, _Ci, _V, _V, _C, _V))
def pvfc_vision(s, s_d, s_d_dot, s_d_ddot, s_dot, Jdot_s_v, K_dv, K_pv, J_s, e_s, b, JtJ, Jtb):
    """PVFC's feature-space PD up to the solve: e_s = s - s_d, b = a_vision - J̇_s q̇ and J_sᵀJ_s, J_sᵀb."""
    for i in range(s.shape[0]):
        e_s[i] = s[i] - s_d[i]
        a_vision = s_d_ddot[i] - K_dv * (s_dot[i] - s_d_dot[i]) - K_pv * e_s[i]
        b[i] = a_vision - Jdot_s_v[i]
    JtJ[:, :] = np.dot(J_s.T, J_s)
    Jtb[:] = np.dot(J_s.T, b)


# ----------------------------------------------------------------------------------------------------------
# Sensors, auxiliary dynamics, saturation


@nb.njit(**_OPTIONS)
def _cross(a, b):
    return np.array((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]))


@_jit(_f8(_Fi, _Vi, _Vi, _Vi, _Vi, _f8, _Vi, _Vi))
def normal_force(X_WT, f_reaction, p_TTcm_T, w_WT, A_WT, mass, g_W, n_W):
    """ForceSensor.normal_force (:func:`drake_vsadmit.systems.force_sensor.contact_normal_force`) from the
    weld's reaction (translational part, in the tool frame), the tool's pose X_WT (3 x 4,
    ``GetAsMatrix34()``), angular velocity and spatial acceleration [α; a] (``get_coeffs()``).  The shift of
    A_WT to the tool's centre of mass is Drake's SpatialAcceleration.Shift, a + (α × p + ω × (ω × p))."""
    R_WT = np.empty((3, 3)).T  # column-major, as RotationMatrix.matrix() is
    for r in range(3):
        for c in range(3):
            R_WT[r, c] = X_WT[r, c]
    f_W = np.dot(R_WT, f_reaction)
    p_W = np.dot(R_WT, p_TTcm_T)
    alpha = A_WT[:3].copy()
    a_cm = A_WT[3:] + (_cross(alpha, p_W) + _cross(w_WT, _cross(w_WT, p_W)))
    f_contact = np.empty(3)
    for i in range(3):
        f_contact[i] = mass * (a_cm[i] - g_W[i]) - f_W[i]
    return np.dot(n_W, f_contact)


@_jit(nb.void(_Fi, _Vi, _Vi, _Vi, _Vi, _f8, _Vi, _V))
def contact_force(X_WT, f_reaction, p_TTcm_T, w_WT, A_WT, mass, g_W, out):
    """The whole contact force on the tool in world [N] (``out``, 3): :func:`normal_force` before the projection
    on n; the ForceSensor's tangential force is its part perpendicular to n."""
    R_WT = np.empty((3, 3)).T
    for r in range(3):
        for c in range(3):
            R_WT[r, c] = X_WT[r, c]
    f_W = np.dot(R_WT, f_reaction)
    p_W = np.dot(R_WT, p_TTcm_T)
    alpha = A_WT[:3].copy()
    a_cm = A_WT[3:] + (_cross(alpha, p_W) + _cross(w_WT, _cross(w_WT, p_W)))
    for i in range(3):
        out[i] = mass * (a_cm[i] - g_W[i]) - f_W[i]


@_jit(nb.void(_Vi, _Vi, _Vi, _Ci, _C))
def adm_advance(xi, delta_tau, G_flat, T, out):
    """AuxiliaryDynamics.advanced_state and ξ̇′₁: ``out`` rows ξ′₁(t_k), ξ′₂(t_k), ξ̇′₁(t_k) from the stored
    ξ = [ξ′₁; ξ′₂], Δτ and J_s M̂⁻¹ (row-major, flattened); ``T`` rows a1, c12, g1, a2, g2, -h1."""
    m = T.shape[1]
    n = delta_tau.shape[0]
    any_dtau = False
    for j in range(n):
        any_dtau = any_dtau or delta_tau[j] != 0.0
    dr = np.dot(G_flat.reshape((m, n)), delta_tau) if any_dtau else np.zeros(m)
    for i in range(m):
        x1 = T[0, i] * xi[i] + T[1, i] * xi[m + i] + T[2, i] * dr[i]
        x2 = T[3, i] * xi[m + i] + T[4, i] * dr[i]
        out[0, i] = x1
        out[1, i] = x2
        out[2, i] = T[5, i] * x1 + x2


@_jit(nb.void(_Vi, _Vi, _Vi, _f8, _Vi, _V))
def saturate(tau, lo, hi, fraction, w, out):
    """sat(τ) (eq. 2) plus the disturbance fraction |sat(τ)| w when fraction > 0, into ``out``."""
    for i in range(tau.shape[0]):
        x = np.minimum(np.maximum(tau[i], lo[i]), hi[i])  # numpy's NaN-propagating min/max
        out[i] = x + fraction * np.abs(x) * w[i] if fraction > 0.0 else x


@_jit(nb.void(_Vi, _Vi, _Vi, _V))
def saturation_loss(tau, lo, hi, out):
    """Δτ = sat(τ) - τ into ``out``."""
    for i in range(tau.shape[0]):
        out[i] = np.minimum(np.maximum(tau[i], lo[i]), hi[i]) - tau[i]
