"""Both implementations of drake_vsadmit.model.kernels (compiled, and the numpy references) against the numpy
functions they are composed of or mirror.

Equality is exact: a compiled kernel performs the reference's floating-point operations in the same order, and
its matrix products are the same BLAS calls on operands of the same memory layout (np.dot, as numpy's ``@``
does), its solves numpy's own LAPACK gufuncs.  That is what keeps a simulation the same to the last bit on either
path (tests/running/test_regression.py then holds on both, not only to its 1e-9).  A difference of one rounding
here means an operation order, an operand layout or a library that is not the reference's.
"""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialAcceleration
from pydrake.multibody.tree import JacobianWrtVariable

from drake_vsadmit.config import Config, ConfigError, TrajectoryConfig
from drake_vsadmit.geometry import camera
from drake_vsadmit.geometry.trajectory import desired_tool_position
from drake_vsadmit.model import kernels, laws
from drake_vsadmit.model.laws import (
    computed_torque,
    contact_force_W,
    contact_normal_force,
    feature_acceleration_command,
    pvfc_torque,
    saturate,
    sliding_variable,
    update_gain,
)
from drake_vsadmit.model.robot import ArmModel, intrinsics_of
from drake_vsadmit.systems import LTASMC, PVFC, AuxiliaryDynamics, DesiredTrajectory, VisionAdmittanceReference
from drake_vsadmit.systems.auxiliary_dynamics import adm_transition
from tests.helpers import true_features

REFERENCE = kernels.implementation("reference")
try:
    COMPILED = kernels.implementation("compiled")
except ConfigError:  # installed without a compiler: the references alone
    COMPILED = None
IMPLEMENTATIONS = [pytest.param(REFERENCE, id="reference")]
IMPLEMENTATIONS += [
    pytest.param(COMPILED, id="compiled", marks=pytest.mark.skipif(COMPILED is None, reason="not built"))
]

CONFIG = Config()
INTR = intrinsics_of(CONFIG)
F, CX, CY = INTR.focal_length_px, INTR.cx_px, INTR.cy_px
P_WA = np.asarray(CONFIG.camera.features_W_m, dtype=float)
Q0 = np.asarray(CONFIG.robot.q0_rad)
MODEL = ArmModel.from_config(CONFIG)
N_W = np.array([0.0, 0.0, 1.0])
RNG = np.random.default_rng(8)


def _points(rng, n=4):
    p = rng.uniform(-0.2, 0.2, (n, 3))
    p[:, 2] = rng.uniform(0.05, 0.6, n)
    return p


def _state(rng):
    q = Q0 + rng.uniform(-0.1, 0.1, 6)
    v = rng.uniform(-0.5, 0.5, 6)
    s, Z = true_features(MODEL, q, P_WA)
    return q, v, s, Z


@pytest.fixture(params=IMPLEMENTATIONS)
def K(request):
    """One implementation of the kernels."""
    return request.param


def test_both_implementations_define_every_kernel():
    for impl in (REFERENCE, COMPILED):
        if impl is not None:
            missing = [name for name in kernels.KERNEL_NAMES if not callable(getattr(impl, name, None))]
            assert missing == [], impl.__name__


_REORDERED_LAYOUTS = """
import numpy as np
from drake_vsadmit.model import laws
# Declared in another order before the compiled module is loaded: it must follow the declarations.
laws.SLIDING_LAYOUT = laws.Layout("a", "h2", "lam", "h1", "phi")
laws.GAIN_LAYOUT = laws.Layout("a", "leak_gain", "decay")
laws.ADMITTANCE_LAYOUT = laws.Layout("integral", "e_ddot", "e_dot", "e")
laws.PATH_LAYOUT = laws.Layout(("circle_center_W_m", 3), "circle_rate_rad_per_s", "hold_end_s", "approach_end_s",
                               ("approach_target_W_m", 3), "circle_radius_m", "approach_cubic_m_per_s3")
from drake_vsadmit.model import kernels
from drake_vsadmit.config import TrajectoryConfig
C, R = kernels.implementation("compiled"), kernels.implementation("reference")
rng = np.random.default_rng(0)
m, n = 8, 6
P = laws.SLIDING_LAYOUT.stack(**{f: rng.uniform(1, 20, m) for f in laws.SLIDING_LAYOUT.offsets})
G = laws.gain_constants(rng.uniform(1, 20, m), rng.uniform(1, 20, m), 1e-3)
args = [rng.normal(size=m) for _ in range(9)] + [rng.normal(size=(m, n)), rng.uniform(0, 5, m), P]
x, Ad, Bd, params = rng.normal(size=4), rng.normal(size=(2, 2)), rng.normal(size=2), laws.pack_path(TrajectoryConfig())
for law in laws.LAW_CODES.values():
    outs = {}
    for impl in (C, R):
        o = [np.empty(m) for _ in range(5)] + [np.empty((n, n)), np.empty(n), np.empty(4)]
        o += [np.empty(3) for _ in "pva"]
        impl.sliding_mode_law(*args, law, *o[:4], o[5], o[6])
        impl.update_gain(o[2], o[1], law, G, 1e-3, o[4])
        impl.admittance_step(Ad, Bd, x, 10.0, 3.0, 0.1, 0.2, 1e-3, o[7])
        impl.desired_tool_position(4.2, params, *o[8:])
        outs[impl] = o
    assert all(np.array_equal(a, b) for a, b in zip(outs[C], outs[R])), law
print("ok")
"""


@pytest.mark.skipif(COMPILED is None, reason="the compiled kernels are not built")
def test_the_compiled_kernels_take_the_layouts_from_their_python_declarations():
    proc = subprocess.run([sys.executable, "-c", _REORDERED_LAYOUTS], capture_output=True, text=True, timeout=300,
                          check=False)  # fmt: skip
    assert proc.stdout.split() == ["ok"], proc.stderr


@pytest.mark.parametrize("shared_rate", [False, True])
def test_project_with_derivatives(K, shared_rate):
    rng = np.random.default_rng(1)
    for _ in range(50):
        p = _points(rng)
        rows = 1 if shared_rate else 4
        pd, pdd = rng.normal(size=(rows, 3)), rng.normal(size=(rows, 3))
        out = [np.empty(8) for _ in range(3)]
        K.project_with_derivatives(p, pd, pdd, F, CX, CY, *out)
        for got, want in zip(out, camera.project_with_derivatives(p, pd, pdd, INTR), strict=True):
            np.testing.assert_array_equal(got, want)


def test_interaction_matrix(K):
    rng = np.random.default_rng(2)
    for _ in range(50):
        s, Z = rng.uniform(0, 1024, 8), rng.uniform(0.05, 1.0, 4)
        L = np.empty((8, 6))
        K.interaction_matrix(s, Z, F, CX, CY, L)
        np.testing.assert_array_equal(L, camera.interaction_matrix(s, Z, INTR))


def _measure_reference(X_WC: RigidTransform, p_WA: np.ndarray):
    p = camera.points_in_camera(X_WC.rotation().matrix(), X_WC.translation(), p_WA)
    Z = p[:, 2].copy()
    s = np.full(2 * len(Z), np.nan)
    front = Z > 0
    s[np.repeat(front, 2)] = camera.project(p[front], INTR)
    return s, Z, not camera.visibility_violations(s, Z, INTR)


@pytest.mark.parametrize(
    "p_WC, visible",
    [((0.5, 0.0, 0.8), True), ((0.5, 0.0, 0.2), False), ((3.0, 0.0, 0.8), False)],
    ids=["all in view", "points behind the camera", "points outside the image"],
)
def test_camera_measure(K, p_WC, visible):
    rng = np.random.default_rng(3)
    for _ in range(20):
        X_WC = RigidTransform(RollPitchYaw(np.pi + rng.normal(scale=0.05), rng.normal(scale=0.05), 0.0), p_WC)
        s, Z = np.empty(8), np.empty(4)
        got_visible = K.camera_measure(X_WC.GetAsMatrix34(), P_WA, F, CX, CY, 1024.0, 1024.0, s, Z)
        want_s, want_Z, want_visible = _measure_reference(X_WC, P_WA)
        np.testing.assert_array_equal(s, want_s)
        np.testing.assert_array_equal(Z, want_Z)
        assert got_visible == want_visible == visible


def test_translating_camera_features(K):
    rng = np.random.default_rng(4)
    R_WC = RollPitchYaw(np.pi, 0.1, 0.2).ToRotationMatrix().matrix() @ np.eye(3)  # row-major, as the blocks'
    for _ in range(50):
        p_WC, v, a = rng.normal(size=3) * 0.1 + (0.5, 0.0, 0.8), rng.normal(size=3), rng.normal(size=3)
        out = [np.empty(8), np.empty(8), np.empty(8), np.empty(4)]
        K.translating_camera_features(R_WC, p_WC, v, a, P_WA, F, CX, CY, *out)
        want = camera.features_of_translating_camera(R_WC, p_WC, v, a, P_WA, INTR)
        for got, w in zip(out, want, strict=True):
            np.testing.assert_array_equal(got, w)


def test_desired_tool_position_in_every_phase(K):
    cfg = TrajectoryConfig()
    params = laws.pack_path(cfg)
    assert params.shape == (laws.PATH_LAYOUT.size,) and params[laws.PATH_LAYOUT["circle_center_W_m"]][2] == 0.4
    times = [0.0, 0.5, 1.999, 2.0, 2.5, cfg.hold_end_s, 3.0005, 7.3, 19.999, 20.0, 31.4]
    times += list(np.random.default_rng(5).uniform(0.0, 25.0, 200))
    for t in times:
        p, v, a = np.empty(3), np.empty(3), np.empty(3)
        K.desired_tool_position(float(t), params, p, v, a)
        for got, want in zip((p, v, a), desired_tool_position(float(t), cfg), strict=True):
            np.testing.assert_array_equal(got, want)


def test_desired_trajectory_ports_are_functions_of_time_alone():
    """The per-time memo: ports at interleaved times and contexts give each time's own values."""
    R_WT, X_TC = MODEL.task_geometry(Q0)
    system = DesiredTrajectory(cfg=TrajectoryConfig(), R_WT=R_WT, X_TC=X_TC, p_WA=P_WA, intrinsics=INTR)
    contexts = [system.CreateDefaultContext() for _ in range(2)]
    for t in (1.0, 4.0, 1.0, 4.0, 2.5):
        for context, tt in zip(contexts, (t, t + 1.0), strict=True):
            context.SetTime(tt)
            s, sd, sdd, Z = camera.features_of_translating_camera(
                system.R_WC, desired_tool_position(tt, system._cfg)[0] + system._p_TC_W,
                *desired_tool_position(tt, system._cfg)[1:], P_WA, INTR,
            )  # fmt: skip
            np.testing.assert_array_equal(system.GetOutputPort("s_d").Eval(context), s)
            np.testing.assert_array_equal(system.GetOutputPort("s_d_ddot").Eval(context), sdd)
            p_d = desired_tool_position(tt, system._cfg)[0]
            np.testing.assert_array_equal(system.GetOutputPort("p_d").Eval(context), p_d)


def test_reference_features_and_admittance_step(K):
    R_WT, X_TC = MODEL.task_geometry(Q0)
    system = VisionAdmittanceReference(
        stiffness_N_per_m=50.0, damping_N_s_per_m=10.0, inertia_kg=0.1, k_p=0.02, k_j=0.08, R_WT=R_WT, X_TC=X_TC,
        p_WA=P_WA, intrinsics=INTR,
    )  # fmt: skip
    context = system.CreateDefaultContext()
    rng = np.random.default_rng(6)
    for _ in range(20):
        x = np.array([rng.normal(scale=1e-3), rng.normal(scale=1e-2), rng.normal(), rng.normal()])
        context.SetDiscreteState(x)
        motion = {"p_d": (0.3, 0.05, 0.4) + rng.normal(scale=0.01, size=3), "p_d_dot": rng.normal(scale=0.03, size=3),
                  "p_d_ddot": rng.normal(scale=0.02, size=3), "F_d": [10.0],
                  "F_meas": [rng.uniform(0, 12)]}  # fmt: skip
        for name, value in motion.items():
            system.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
        out = np.empty(27)
        e, ed, integral, edd = x
        K.reference_features(system._R_WC, system._p_TC_W, *(np.asarray(motion[k]) for k in ("p_d", "p_d_dot",
                             "p_d_ddot")), system._n_W, P_WA, e, ed, edd, F, CX, CY, out)  # fmt: skip
        want = system.reference_features(context)  # the block's numpy path (features_of_translating_camera)
        np.testing.assert_array_equal(out[:24], np.concatenate(want))
        np.testing.assert_array_equal(out[24:], system.reference_motion(context)[0])
        # The update: exact ZOH of the admittance, written out here from its definition.
        e_f = 10.0 - motion["F_meas"][0]
        u = system.k_p * e_f + system.k_j * integral
        y = system._Ad @ np.array([e, ed]) + system._Bd * u
        nxt = np.empty(4)
        assert K.admittance_step(system._Ad, system._Bd, x, 10.0, motion["F_meas"][0], system.k_p, system.k_j,
                                 1e-3, nxt)  # fmt: skip
        np.testing.assert_array_equal(nxt, [y[0], y[1], integral + e_f * 1e-3, (y[1] - ed) / 1e-3])
    assert not K.admittance_step(system._Ad, system._Bd, x, 10.0, math.nan, 0.1, 0.1, 1e-3, nxt)


def _feature_kinematics_numpy(model: ArmModel, q, v, s, Z):
    """J_s, J̇_s q̇ and ṡ composed of drake_vsadmit.geometry.camera's functions, written out here."""
    model.set_state(q, v)
    plant, ctx, W, C = model.plant, model.context, model.plant.world_frame(), model.camera_frame
    J_C = model.camera_jacobian()
    V = J_C @ v
    A = plant.CalcBiasSpatialAcceleration(ctx, JacobianWrtVariable.kV, C, np.zeros(3), W, C)
    p = camera.back_project(s, Z, INTR)
    pdot = camera.point_velocity_in_camera(p, V[:3], V[3:])
    pddot = camera.point_acceleration_in_camera(p, pdot, V[:3], V[3:], A.translational(), A.rotational())
    _, s_dot, Jdot_s_v = camera.project_with_derivatives(p, pdot, pddot, INTR)
    return camera.interaction_matrix(s, Z, INTR) @ J_C, Jdot_s_v, s_dot


def test_feature_kinematics_and_arm_model_evaluate(K):
    rng = np.random.default_rng(7)
    for delta in (0.0, 0.05):
        model = ArmModel.from_config(CONFIG, inertia_uncertainty=delta)
        for _ in range(10):
            q, v, s, Z = _state(rng)
            want = _feature_kinematics_numpy(model, q, v, s, Z)
            plant, ctx, W, C = model.plant, model.context, model.plant.world_frame(), model.camera_frame
            J_WC = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, C, np.zeros(3), W, C)
            A = plant.CalcBiasSpatialAcceleration(ctx, JacobianWrtVariable.kV, C, np.zeros(3), W, C).get_coeffs()
            J_C, J_s, s_dot, Jdot = np.empty((6, 6), order="F"), np.empty((8, 6)), np.empty(8), np.empty(8)
            K.feature_kinematics(J_WC, v, s, Z, A, F, CX, CY, J_C, J_s, s_dot, Jdot)
            np.testing.assert_array_equal(J_C, model.camera_jacobian())
            for got, w in zip((J_s, Jdot, s_dot), want, strict=True):
                np.testing.assert_array_equal(got, w)
            fd = model.evaluate(q, v, s, Z)  # the process's implementation, into new arrays
            for got, w in zip((fd.J_s, fd.Jdot_s_v, fd.s_dot), want, strict=True):
                np.testing.assert_array_equal(got, w)
            np.testing.assert_array_equal(fd.M, model.mass_matrix())


def test_arm_model_evaluate_returns_arrays_of_its_own():
    rng = np.random.default_rng(17)
    q, v, s, Z = _state(rng)
    first = MODEL.evaluate(q, v, s, Z)
    kept = [x.copy() for x in (first.J_s, first.s_dot, first.Jdot_s_v, first.M)]
    MODEL.evaluate(*_state(rng))
    for x, k in zip((first.J_s, first.s_dot, first.Jdot_s_v, first.M), kept, strict=True):
        np.testing.assert_array_equal(x, k)


def _fix(system, context, **values):
    for name, value in values.items():
        system.GetInputPort(name).FixValue(context, np.atleast_1d(np.asarray(value, dtype=float)))


@pytest.mark.parametrize("law", ["leakage", "integral", "static"])
@pytest.mark.parametrize("use_adm", [True, False])
def test_sliding_mode_controllers_equal_the_numpy_laws(law, use_adm):
    rng = np.random.default_rng(9)
    lam, phi, mu, a = (rng.uniform(1.0, 20.0, 8) for _ in range(4))
    h = {"h1": rng.uniform(5, 20, 8), "h2": rng.uniform(30, 60, 8)} if use_adm else {}
    model = ArmModel.from_config(CONFIG, inertia_uncertainty=0.05 if use_adm else 0.0)
    system = LTASMC(model=model, lambda_=lam, phi=phi, mu=mu, k0=np.zeros(8), adaptive_law=law, a=a, **h)
    context = system.CreateDefaultContext()
    for _ in range(5):
        q, v, s, Z = _state(rng)
        inputs = {"state": np.concatenate((q, v)), "s": s, "Z": Z, "F_meas": rng.uniform(0, 12)}
        inputs |= {name: rng.normal(scale=10.0, size=8) for name in ("s_r", "s_r_dot", "s_r_ddot")}
        xi = [rng.normal(size=8) for _ in range(3)] if use_adm else [np.zeros(8)] * 3
        if use_adm:
            inputs |= dict(zip(("xi1", "xi2", "xi1_dot"), xi, strict=True))
        _fix(system, context, **inputs)
        k = rng.uniform(0, 5, 8)
        context.SetDiscreteState(system._k, k)
        out = system.control(context)
        fd = model.evaluate(q, v, s, Z)
        e_c, e_c_dot, r = sliding_variable(s - inputs["s_r"], fd.s_dot - inputs["s_r_dot"], xi[0], xi[2], lam)
        k_used = a * np.abs(r) if law == "static" else k
        v_cmd = feature_acceleration_command(inputs["s_r_ddot"], xi[2], xi[1], e_c_dot, r, k_used, lam, phi,
                                             system._h1, system._h2)  # fmt: skip
        np.testing.assert_array_equal(out.e_c, e_c)
        np.testing.assert_array_equal(out.r, r)
        np.testing.assert_array_equal(out.tau, computed_torque(fd, v_cmd, float(inputs["F_meas"]), N_W))
        np.testing.assert_array_equal(out.k_next, update_gain(k_used, r, law, mu, a, 1e-3))
        np.testing.assert_array_equal(out.feature_accel_map, np.linalg.solve(fd.M, fd.J_s.T).T)


def test_sliding_mode_law_and_gain_kernels(K):
    """The kernels the controllers call, each implementation against the laws."""
    rng = np.random.default_rng(19)
    m, n = 8, 6
    for law in laws.ADAPTIVE_LAWS:
        vecs = [rng.normal(size=m) for _ in range(9)]
        s, s_r, s_r_dot, s_r_ddot, xi1, xi2, xi1_dot, s_dot, Jdot = vecs
        J_s, k = rng.normal(size=(m, n)), rng.uniform(0, 5, m)
        lam, phi, h1, h2, a, mu = (rng.uniform(1.0, 20.0, m) for _ in range(6))
        P = laws.SLIDING_LAYOUT.stack(lam=lam, phi=phi, h1=h1, h2=h2, a=a)
        outs = e_c, r, k_used, b = [np.empty(m) for _ in range(4)]
        JtJ, Jtb = np.empty((n, n)), np.empty(n)
        K.sliding_mode_law(*vecs, J_s, k, P, laws.LAW_CODES[law], *outs, JtJ, Jtb)
        want_e_c, e_c_dot, want_r = sliding_variable(s - s_r, s_dot - s_r_dot, xi1, xi1_dot, lam)
        want_k = a * np.abs(want_r) if law == "static" else k
        v_cmd = feature_acceleration_command(s_r_ddot, xi1_dot, xi2, e_c_dot, want_r, want_k, lam, phi, h1, h2)
        for got, want in ((e_c, want_e_c), (r, want_r), (k_used, want_k), (b, v_cmd - Jdot), (JtJ, J_s.T @ J_s),
                          (Jtb, J_s.T @ (v_cmd - Jdot))):  # fmt: skip
            np.testing.assert_array_equal(got, want)
        k_next = np.empty(m)
        K.update_gain(k_used, r, laws.LAW_CODES[law], laws.gain_constants(mu, a, 1e-3), 1e-3, k_next)
        np.testing.assert_array_equal(k_next, update_gain(k_used, r, law, mu, a, 1e-3))
        M, qdd, Cv, tau_g, J_tip = rng.normal(size=(n, n)), *(rng.normal(size=n) for _ in range(3)), \
            np.asfortranarray(rng.normal(size=(3, n)))  # fmt: skip
        tau = np.empty(n)
        assert K.computed_torque(np.asfortranarray(M), qdd, Cv, tau_g, J_tip, N_W, 4.0, tau)
        np.testing.assert_array_equal(tau, laws.joint_torque(np.asfortranarray(M), qdd, Cv, tau_g, J_tip, N_W, 4.0))
        assert not K.computed_torque(M, np.full(n, np.nan), Cv, tau_g, J_tip, N_W, 4.0, tau)


def test_pvfc_equals_the_numpy_law():
    rng = np.random.default_rng(10)
    system = PVFC(model=MODEL, K_dv=20.0, K_pv=50.0, K_pf=0.01, K_if=0.03)
    context = system.CreateDefaultContext()
    for _ in range(5):
        q, v, s, Z = _state(rng)
        s_d, s_d_dot, s_d_ddot = (rng.normal(scale=10.0, size=8) for _ in range(3))
        F_d, F_meas, integral = 10.0, rng.uniform(0, 12), rng.normal()
        _fix(system, context, state=np.concatenate((q, v)), s=s, Z=Z, s_d=s_d, s_d_dot=s_d_dot, s_d_ddot=s_d_ddot,
             F_d=F_d, F_meas=F_meas)  # fmt: skip
        context.SetDiscreteState(system._integral, [integral])
        out = system.control(context)
        fd = MODEL.evaluate(q, v, s, Z)
        a_vision = s_d_ddot - 20.0 * (fd.s_dot - s_d_dot) - 50.0 * (s - s_d)
        e_f = float(F_d - F_meas)
        want = pvfc_torque(fd.M, fd.Cv, fd.tau_g, fd.J_s, fd.Jdot_s_v, MODEL.tool_jacobian(), fd.J_tip, N_W,
                           a_vision, 0.01 * e_f + 0.03 * integral, F_meas)  # fmt: skip
        np.testing.assert_array_equal(out.tau, want)
        np.testing.assert_array_equal(out.e_c, s - s_d)
        assert out.e_f == e_f


def test_contact_force_equals_the_reference_with_drakes_shift(K):
    rng = np.random.default_rng(11)
    for _ in range(200):
        X = RigidTransform(RollPitchYaw(*rng.normal(size=3)), rng.normal(size=3))
        f, p, w, alpha, acc = (rng.normal(size=3) * 10 ** rng.uniform(-3, 2) for _ in range(5))
        m, g, n = rng.uniform(0.01, 1.0), np.array([0.0, 0.0, -9.81]), np.array([0.0, 0.0, 1.0])
        A = SpatialAcceleration(alpha, acc)
        R = X.rotation().matrix()
        out = np.empty(3)
        assert K.contact_force(X.GetAsMatrix34(), f, p, w, A.get_coeffs(), m, g, n, out) == contact_normal_force(
            R, f, p, w, A, m, g, n
        )
        np.testing.assert_array_equal(out, contact_force_W(R, f, p, w, A, m, g))


def test_auxiliary_dynamics_advance_equals_the_zero_order_hold(K):
    rng = np.random.default_rng(12)
    h1, h2 = rng.uniform(5, 20, 8), rng.uniform(30, 60, 8)
    system = AuxiliaryDynamics(h1=h1, h2=h2, num_joints=6)
    context = system.CreateDefaultContext()
    value = AbstractValue.Make(np.zeros((3, 8)))
    a1, c12, g1, a2, g2 = adm_transition(h1, h2, 1e-3)
    for dtau in (np.zeros(6), rng.normal(size=6), np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])):
        xi, G = rng.normal(size=16), rng.normal(size=48)
        dr = G.reshape(8, 6) @ dtau if np.any(dtau) else np.zeros(8)
        x1 = a1 * xi[:8] + c12 * xi[8:] + g1 * dr
        x2 = a2 * xi[8:] + g2 * dr
        want = np.vstack((x1, x2, -h1 * x1 + x2))
        out = np.empty((3, 8))
        K.adm_advance(xi, dtau, G, system._T, out)
        np.testing.assert_array_equal(out, want)
        context.SetDiscreteState(xi)  # the block, on the process's implementation
        _fix(system, context, delta_tau=dtau, feature_accel_map=G)
        system._calc_advanced(context, value)
        np.testing.assert_array_equal(value.get_value(), want)


def test_saturation_equals_numpy_with_disturbance_infinite_limits_and_nan(K):
    rng = np.random.default_rng(13)
    lo, hi = np.array([-8.0, -np.inf, -1, -8, -8, -8]), np.array([8.0, np.inf, 1, 8, 8, 8])
    for tau in (rng.normal(scale=10, size=6), np.array([np.nan, 1.0, -3.0, 9.0, -9.0, 0.0])):
        w, out = rng.normal(size=6), np.empty(6)
        for fraction in (0.0, 0.01):
            K.saturate(tau, lo, hi, fraction, w, out)
            sat = saturate(tau, lo, hi)
            np.testing.assert_array_equal(out, sat + fraction * np.abs(sat) * w if fraction > 0 else sat)
        K.saturation_loss(tau, lo, hi, out)
        np.testing.assert_array_equal(out, saturate(tau, lo, hi) - tau)
    assert K.all_finite(np.ones(3)) and not K.all_finite(np.array([1.0, np.inf]))


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")  # the singular case, refused
def test_solves_are_numpys_and_refuse_singular_matrices():
    rng = np.random.default_rng(14)
    for _ in range(50):
        A, B = rng.normal(size=(6, 6)) + 3 * np.eye(6), rng.normal(size=(6, 8))
        np.testing.assert_array_equal(kernels.solve(A, B[:, 0]), np.linalg.solve(A, B[:, 0]))
        np.testing.assert_array_equal(kernels.solve(np.asfortranarray(A), B.T.T), np.linalg.solve(A, B))
        np.testing.assert_array_equal(kernels.lstsq(A, B[:, 1]), np.linalg.lstsq(A, B[:, 1], rcond=None)[0])
    with pytest.raises(np.linalg.LinAlgError):
        kernels.solve(np.zeros((6, 6)), np.ones(6))


# ----------------------------------------------------------------------------------------------------------
# The compiled kernels check what they are given: a wrong layout, type or size is an error naming the argument,
# never a read past an array or a silently transposed matrix.


@pytest.mark.skipif(COMPILED is None, reason="the compiled kernels are not built")
def test_compiled_kernels_refuse_wrong_arguments():
    s, Z = np.zeros(8), np.ones(4)
    X_F = np.asfortranarray(np.eye(3, 4))
    C = COMPILED
    with pytest.raises(TypeError, match="argument 0: a column-major"):
        C.camera_measure(np.ascontiguousarray(X_F), P_WA, F, CX, CY, 640.0, 480.0, s, Z)
    with pytest.raises(TypeError, match="argument 7: an output array must be writable"):
        ro = np.zeros(8)
        ro.flags.writeable = False
        C.camera_measure(X_F, P_WA, F, CX, CY, 640.0, 480.0, ro, Z)
    with pytest.raises(ValueError, match="argument 8: 4 entries expected, got 3"):
        C.camera_measure(X_F, P_WA, F, CX, CY, 640.0, 480.0, s, np.ones(3))
    with pytest.raises(TypeError, match="argument 1: a 1-d float64 array"):
        C.saturation_loss(np.zeros(6), np.zeros(6, dtype=np.float32), np.ones(6), np.zeros(6))
    with pytest.raises(TypeError, match="argument 0: a contiguous vector"):
        C.all_finite(np.zeros(8)[::2])
    with pytest.raises(TypeError, match="argument 3: a float is needed"):
        C.saturate(np.zeros(6), -np.ones(6), np.ones(6), "0.1", np.zeros(6), np.zeros(6))
    with pytest.raises(TypeError, match="takes 4 arguments, got 3"):
        C.saturation_loss(np.zeros(6), -np.ones(6), np.ones(6))


# ----------------------------------------------------------------------------------------------------------
# The choice of implementation (DRAKE_VSADMIT_KERNELS), in fresh processes.

_BLOCK_COMPILED = "import sys; sys.modules['drake_vsadmit.model._kernels'] = None; "  # as if it were not built


def _python(code: str, choice: str | None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != kernels.KERNELS_ENV}
    if choice is not None:
        env[kernels.KERNELS_ENV] = choice
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300,
                          check=False)  # fmt: skip


def test_the_environment_chooses_the_implementation():
    show = "from drake_vsadmit.model import kernels; kernels.saturate; kernels.all_finite; print(kernels.backend())"
    assert _python(show, "reference").stdout.split() == ["reference"]
    if COMPILED is not None:
        assert _python(show, None).stdout.split() == ["compiled"]
        assert _python(show, "compiled").stdout.split() == ["compiled"]
    # Not built: the references, said once, in one line that says how to get the compiled form.
    proc = _python(_BLOCK_COMPILED + show, None)
    assert proc.returncode == 0 and proc.stdout.split() == ["reference"], proc.stderr
    notice = [line for line in proc.stderr.splitlines() if "compiled kernels" in line]
    assert len(notice) == 1 and "numpy references" in notice[0] and "C compiler" in notice[0], proc.stderr
    assert _python(_BLOCK_COMPILED + show, "reference").stderr == ""  # asked for: nothing to say
    # Asked for what cannot be had: one line naming the variable and what is allowed.
    for choice, words in (("compiled", "cannot be loaded"), ("fast", "allowed: auto, compiled, reference")):
        proc = _python(_BLOCK_COMPILED + show, choice)
        assert proc.returncode != 0
        assert f"{kernels.KERNELS_ENV}" in proc.stderr and words in proc.stderr, proc.stderr


_WRONG_BLAS = (
    "import ctypes, scipy.linalg.cython_blas as blas; new = ctypes.pythonapi.PyCapsule_New; "
    "new.restype, new.argtypes = ctypes.py_object, [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_void_p]; "
    "blas.__pyx_capi__ = dict(blas.__pyx_capi__, dgemm=new(1, b'void (double)', None)); "
)


@pytest.mark.skipif(COMPILED is None, reason="the compiled kernels are not built")
def test_a_blas_of_another_signature_is_refused():
    """The compiled kernels check the C signatures of the BLAS functions they take, as a Cython cimport would."""
    show = "from drake_vsadmit.model import kernels; print(kernels.backend())"
    proc = _python(_WRONG_BLAS + show, None)
    assert proc.stdout.split() == ["reference"], proc.stderr
    assert "dgemm has the signature void (double)" in proc.stderr
    assert "cannot be loaded" in _python(_WRONG_BLAS + show, "compiled").stderr


_OTHER_ROUNDING = (
    "import numpy as np, drake_vsadmit.model.reference_kernels as ref; torque = ref.computed_torque; "
    "ref.computed_torque = lambda *a: (torque(*a), a[-1].__setitem__(0, np.nextafter(a[-1][0], np.inf)))[0]; "
)


@pytest.mark.skipif(COMPILED is None, reason="the compiled kernels are not built")
def test_compiled_kernels_that_round_otherwise_than_numpy_are_refused():
    """Loading the compiled form checks its BLAS kernels against the references (a numpy whose BLAS rounds one
    product differently, simulated by a reference one ulp off)."""
    show = "from drake_vsadmit.model import kernels; print(kernels.backend())"
    proc = _python(_OTHER_ROUNDING + show, None)
    assert proc.stdout.split() == ["reference"], proc.stderr
    assert "computed_torque round differently" in proc.stderr
    assert proc.stderr.count("\n") == 1
    assert "cannot be loaded" in _python(_OTHER_ROUNDING + show, "compiled").stderr


_RUN = (
    "import sys, numpy as np; from drake_vsadmit.config import Config; "
    "from drake_vsadmit.running.simulate import run_simulation; from drake_vsadmit.model import kernels; "
    "r = run_simulation(Config(), duration_s=0.3); np.savez(sys.argv[1], backend=kernels.backend(), **r.timeseries)"
)


@pytest.mark.skipif(COMPILED is None, reason="the compiled kernels are not built")
def test_a_run_is_the_same_to_the_last_bit_on_both_implementations(tmp_path):
    runs = {}
    for choice in ("compiled", "reference"):
        path = tmp_path / f"{choice}.npz"
        proc = subprocess.run([sys.executable, "-c", _RUN, str(path)], capture_output=True, text=True, timeout=300,
                              env=os.environ | {kernels.KERNELS_ENV: choice}, check=False)  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        with np.load(path) as data:
            runs[choice] = {k: data[k] for k in data.files}
        assert str(runs[choice].pop("backend")) == choice
    assert runs["compiled"].keys() == runs["reference"].keys() and len(runs["compiled"]) > 10
    for key, value in runs["compiled"].items():
        np.testing.assert_array_equal(value, runs["reference"][key], err_msg=key)


def test_a_run_loads_no_jit_compiler():
    """The kernels are C or numpy: a simulation loads no LLVM runtime (about 150 MB per process)."""
    code = (
        "import sys; from drake_vsadmit.config import Config; "
        "from drake_vsadmit.running.simulate import run_simulation;"
        "run_simulation(Config(), duration_s=0.01); print('numba' in sys.modules, 'llvmlite' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.split()[-2:] == ["False", "False"]
