"""VisionAdmittanceReference: ZOH admittance, its equilibria, the force loop's time constant, feature mappings."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from scipy.integrate import solve_ivp
from scipy.signal import cont2discrete

from drake_vsadmit.config import Config
from drake_vsadmit.config.reference import admittance_stiffness_range
from drake_vsadmit.geometry.camera import points_in_camera, project
from drake_vsadmit.geometry.trajectory import desired_tool_position
from drake_vsadmit.model.robot import intrinsics_of, nominal_task_geometry
from drake_vsadmit.systems import DesiredTrajectory, VisionAdmittanceReference
from drake_vsadmit.systems.vision_admittance_reference import discretize_admittance, steady_state_offset

CONFIG = Config()
R_WT, X_TC = nominal_task_geometry(CONFIG)
P_WA = np.asarray(CONFIG.camera.features_W_m)
INTR = intrinsics_of(CONFIG)
N_W = np.array([0.0, 0.0, 1.0])


def _make(mapping="exact", rho=None, k_p=None, k_j=None, config=CONFIG):
    a = config.admittance
    K_a = config.surface.stiffness_N_per_m / (a.rho if rho is None else rho)
    system = VisionAdmittanceReference(
        stiffness_N_per_m=K_a,
        damping_N_s_per_m=a.damping_N_s_per_m,
        inertia_kg=a.inertia_kg,
        k_p=a.k_p if k_p is None else k_p,
        k_j=a.k_j if k_j is None else k_j,
        R_WT=R_WT,
        X_TC=X_TC,
        p_WA=P_WA,
        intrinsics=INTR,
        n_W=N_W,
        period_s=a.sample_period_s,
        mapping=mapping,
    )
    context = system.CreateDefaultContext()
    _set_time(system, context, 1.0)
    _set_force(system, context, 0.0, 0.0)
    return system, context


def _set_time(system, context, t, config=CONFIG):
    """Feed p_d, p_d_dot, p_d_ddot of the desired trajectory at time t."""
    for name, x in zip(("p_d", "p_d_dot", "p_d_ddot"), desired_tool_position(t, config.trajectory), strict=True):
        system.GetInputPort(name).FixValue(context, x)


def _set_force(system, context, F_d, F_meas):
    system.GetInputPort("F_d").FixValue(context, [F_d])
    system.GetInputPort("F_meas").FixValue(context, [F_meas])


def _step(system, context):
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).value().copy())


def _hold(system, context, e_p):
    """State [e_p, e_p_dot, integral, e_p_ddot] with e_p fixed: zero velocity and acceleration."""
    context.SetDiscreteState([e_p, 0.0, 0.0, 0.0])


def _features(system, context):
    return [system.GetOutputPort(n).Eval(context).copy() for n in ("s_r", "s_r_dot", "s_r_ddot")]


# -- discretisation ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("B, D, K", [(0.001, 0.57, 50.0), (0.001, 0.57, 1.0e4), (2.0, 3.0, 40.0), (1.0, 0.0, 9.0)])
def test_discretize_admittance_matches_zoh_and_ode(B, D, K):
    T = 1e-3
    Ad, Bd = discretize_admittance(B, D, K, T)
    A = np.array([[0.0, 1.0], [-K / B, -D / B]])
    Bc = np.array([[0.0], [1.0 / B]])
    Ad_ref, Bd_ref, *_ = cont2discrete((A, Bc, np.eye(2), np.zeros((2, 1))), T, method="zoh")
    np.testing.assert_allclose(Ad, Ad_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(Bd, Bd_ref[:, 0], rtol=1e-10, atol=1e-16)
    # One step from x0 with u held equals the ODE solution.
    x0, u = np.array([1e-3, -0.02]), 0.7

    def f(_, x):
        return [x[1], (u - D * x[1] - K * x[0]) / B]

    sol = solve_ivp(f, (0.0, T), x0, method="Radau", rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(Ad @ x0 + Bd * u, sol.y[:, -1], rtol=1e-7, atol=1e-12)


def test_steady_state_offset_formula():
    assert steady_state_offset(0.02, 0.08, 50.0, 2.0, 3.0) == pytest.approx((0.02 * 2.0 + 0.08 * 3.0) / 50.0)


# -- equilibria ---------------------------------------------------------------------------------------------


def _settle_steps(system):
    """Number of updates after which the free admittance response has decayed below 1e-12."""
    return int(np.ceil(np.log(1e-12) / np.log(np.max(np.abs(np.linalg.eigvals(system._Ad))))))


def test_zero_force_error_with_fixed_integral_converges_to_kj_integral_over_Ka():
    system, context = _make()
    integral = 0.3  # N s
    context.SetDiscreteState([0.0, 0.0, integral, 0.0])
    _set_force(system, context, 10.0, 10.0)  # e_f = 0
    for _ in range(_settle_steps(system)):
        _step(system, context)
    x = context.get_discrete_state_vector().value()
    assert x[2] == integral  # e_f = 0 leaves the integral alone
    expected = CONFIG.admittance.k_j * integral / system.K
    np.testing.assert_allclose(system.GetOutputPort("e_p").Eval(context)[0], expected, rtol=1e-9)
    e, ed, edd = system.admittance_state(context)
    assert abs(ed) < 1e-9 * expected and abs(edd) < 1e-9 * expected


def test_constant_force_error_without_integral_converges_to_kp_ef_over_Ka():
    system, context = _make(k_j=0.0)
    e_f = 4.0
    _set_force(system, context, 10.0, 10.0 - e_f)
    N = _settle_steps(system)
    for _ in range(N):
        _step(system, context)
    x = context.get_discrete_state_vector().value()
    np.testing.assert_allclose(x[0], CONFIG.admittance.k_p * e_f / system.K, rtol=1e-9)
    np.testing.assert_allclose(x[2], e_f * N * CONFIG.admittance.sample_period_s, rtol=1e-12)
    e, ed, edd = system.admittance_state(context)
    assert abs(ed) < 1e-9 * e and abs(edd) < 1e-9 * e


def _ideal_plant_force_error(system, context, duration_s):
    """Close the loop with an ideal plant F = K_e e_p (one sample of delay) and return t, e_f."""
    K_e, F_d, T = CONFIG.surface.stiffness_N_per_m, 10.0, CONFIG.admittance.sample_period_s
    N = int(round(duration_s / T))
    e_f = np.empty(N)
    for k in range(N):
        F = K_e * system.GetOutputPort("e_p").Eval(context)[0]
        e_f[k] = F_d - F
        _set_force(system, context, F_d, F)
        _step(system, context)
    return np.arange(N) * T, e_f


@pytest.mark.parametrize(
    "rho, damping, inertia, window",
    [
        (CONFIG.admittance.rho, None, None, (0.5, 2.0)),  # the configured admittance
        (50.0, None, None, (0.5, 2.5)),
        # the environment's D_e, B_e (docs/modelling.md, 'Stiffness ratio ρ', 'Discretisation')
        (CONFIG.admittance.rho, 0.57, 0.001, (0.1, 1.5)),
        (1.0, 0.57, 0.001, (0.2, 2.0)),  # the literal admittance: 12.75 s
    ],
)
def test_force_loop_time_constant_matches_formula(rho, damping, inertia, window):
    """With perfect tracking the force error decays with time constant (1/rho + k_p)/k_j.

    docs/modelling.md, 'Stiffness ratio ρ'.

    That formula neglects B_a and D_a; to first order D_a shortens the time constant by D_a / K_eff with
    K_eff = K_a + k_p K_e.  The decay must also equal the slow root of the loop's characteristic polynomial
    B_a s^3 + D_a s^2 + K_eff s + k_j K_e.
    """
    a = CONFIG.admittance
    K_e = CONFIG.surface.stiffness_N_per_m
    D = a.damping_N_s_per_m if damping is None else damping
    B = a.inertia_kg if inertia is None else inertia
    system = VisionAdmittanceReference(
        stiffness_N_per_m=K_e / rho,
        damping_N_s_per_m=D,
        inertia_kg=B,
        k_p=a.k_p,
        k_j=a.k_j,
        R_WT=R_WT,
        X_TC=X_TC,
        p_WA=P_WA,
        intrinsics=INTR,
        n_W=N_W,
        period_s=a.sample_period_s,
    )
    context = system.CreateDefaultContext()
    _set_time(system, context, 3.5)
    t, e_f = _ideal_plant_force_error(system, context, window[1])
    sel = (t >= window[0]) & (t <= window[1])
    assert np.all(e_f[sel] > 0)  # slow, monotone decay after the fast transients
    fit = np.polyfit(t[sel], np.log(e_f[sel]), 1)
    slope = fit[0]
    # The decay is a single exponential.
    assert np.max(np.abs(np.log(e_f[sel]) - np.polyval(fit, t[sel]))) < 1e-3
    K_eff = K_e / rho + a.k_p * K_e
    tau_notes = (1.0 / rho + a.k_p) / a.k_j
    assert -1.0 / slope == pytest.approx(tau_notes - D / K_eff, rel=0.03)
    if D / K_eff < 0.01 * tau_notes:
        assert -1.0 / slope == pytest.approx(tau_notes, rel=0.03)
    roots = np.roots([B, D, K_eff, a.k_j * K_e])
    slow = roots[np.argmin(np.abs(roots))]
    assert abs(slow.imag) < 1e-9
    assert slope == pytest.approx(slow.real, rel=5e-3)


# -- feature mappings ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("mapping", ["exact", "first_order"])
@pytest.mark.parametrize("t", [0.0, 1.3, 2.5, 3.0, 7.2])
def test_zero_offset_gives_desired_features_exactly(mapping, t):
    system, context = _make(mapping)
    _set_time(system, context, t)
    desired = DesiredTrajectory(cfg=CONFIG.trajectory, R_WT=R_WT, X_TC=X_TC, p_WA=P_WA, intrinsics=INTR)
    dctx = desired.CreateDefaultContext()
    dctx.SetTime(t)
    for out, name in zip(_features(system, context), ("s_d", "s_d_dot", "s_d_ddot"), strict=True):
        np.testing.assert_array_equal(out, desired.GetOutputPort(name).Eval(dctx))
    np.testing.assert_array_equal(system.GetOutputPort("p_r").Eval(context), desired.GetOutputPort("p_d").Eval(dctx))


@pytest.mark.parametrize("t", [1.0, 5.0])
def test_mappings_agree_to_first_order(t):
    exact, cx = _make("exact")
    first, cf = _make("first_order")
    diffs = []
    es = [2e-3, 1e-3, 5e-4, 2.5e-4]
    for e in es:
        for system, context in ((exact, cx), (first, cf)):
            _set_time(system, context, t)
            _hold(system, context, e)
        d = exact.GetOutputPort("s_r").Eval(cx) - first.GetOutputPort("s_r").Eval(cf)
        shift = first.GetOutputPort("s_r").Eval(cf) - _desired_s(t)
        assert np.max(np.abs(shift)) > 100 * np.max(np.abs(d))  # the difference is small against the offset
        diffs.append(np.max(np.abs(d)))
    ratios = np.array(diffs[:-1]) / np.array(diffs[1:])
    np.testing.assert_allclose(ratios, 4.0, rtol=0.05)  # O(e_p^2)


def _desired_s(t):
    desired = DesiredTrajectory(cfg=CONFIG.trajectory, R_WT=R_WT, X_TC=X_TC, p_WA=P_WA, intrinsics=INTR)
    return desired.features_at(t)[0]


def test_exact_mapping_projects_the_reference_camera_pose():
    system, context = _make("exact")
    t, e = 4.0, 1.2e-3
    _set_time(system, context, t)
    _hold(system, context, e)
    p_d = desired_tool_position(t, CONFIG.trajectory)[0]
    p_r = p_d - e * N_W
    np.testing.assert_allclose(system.GetOutputPort("p_r").Eval(context), p_r, rtol=0, atol=1e-15)
    X_WC = RigidTransform(RotationMatrix(R_WT), p_r) @ X_TC
    s = project(points_in_camera(X_WC.rotation().matrix(), X_WC.translation(), P_WA), INTR)
    np.testing.assert_allclose(system.GetOutputPort("s_r").Eval(context), s, rtol=1e-12)


@pytest.mark.parametrize("mapping", ["exact", "first_order"])
@pytest.mark.parametrize("t", [1.0, 4.0])
def test_reference_feature_derivatives_match_finite_differences(mapping, t):
    """e_p held at 1 mm, p_d moving along the desired trajectory: s_r_dot, s_r_ddot are the derivatives of s_r."""
    system, context = _make(mapping)
    _hold(system, context, 1e-3)
    h = 1e-4

    def at(tt):
        _set_time(system, context, tt)
        return _features(system, context)

    (s0, sd0, sdd0), (sp, sdp, _), (sm, sdm, _) = at(t), at(t + h), at(t - h)
    scale_v, scale_a = np.max(np.abs(sd0)), np.max(np.abs(sdd0))
    assert scale_v > 10.0 and scale_a > 10.0  # the features really move
    np.testing.assert_allclose((sp - sm) / (2 * h), sd0, rtol=0, atol=1e-6 * scale_v)
    np.testing.assert_allclose((sdp - sdm) / (2 * h), sdd0, rtol=0, atol=1e-6 * scale_a)
    np.testing.assert_allclose((sp - 2 * s0 + sm) / h**2, sdd0, rtol=0, atol=1e-4 * scale_a)


@pytest.mark.parametrize("mapping", ["exact", "first_order"])
def test_admittance_motion_enters_feature_derivatives(mapping):
    """p_d fixed (hold phase), e_p moving: s_r_dot = (ds_r/de_p) e_p_dot, s_r_ddot adds (d2s_r/de_p2) e_p_dot^2."""
    system, context = _make(mapping)
    _set_time(system, context, 2.5)
    e, ed, edd = 1e-3, 2e-2, -0.7
    context.SetDiscreteState([e, ed, 0.0, edd])
    assert system.admittance_state(context) == (e, ed, edd)
    s_dot, s_ddot = _features(system, context)[1:]

    def s_at(ee):
        _hold(system, context, ee)
        return system.GetOutputPort("s_r").Eval(context).copy()

    h = 1e-5
    sp, s0, sm = s_at(e + h), s_at(e), s_at(e - h)
    ds, d2s = (sp - sm) / (2 * h), (sp - 2 * s0 + sm) / h**2
    assert np.max(np.abs(ds)) > 100.0  # px per metre of offset: the features do move
    np.testing.assert_allclose(s_dot, ds * ed, rtol=0, atol=1e-6 * np.max(np.abs(ds * ed)))
    np.testing.assert_allclose(s_ddot, ds * edd + d2s * ed**2, rtol=0, atol=1e-6 * np.max(np.abs(ds * edd)))


def test_reference_position_is_desired_minus_offset_along_normal():
    system, context = _make()
    _set_time(system, context, 6.0)
    context.SetDiscreteState([7e-4, 2e-3, 0.1, 0.5])
    e, ed, edd = system.admittance_state(context)
    p, v, a = desired_tool_position(6.0, CONFIG.trajectory)
    p_r, v_r, a_r = system.reference_motion(context)
    np.testing.assert_allclose(system.GetOutputPort("p_r").Eval(context), p - e * N_W, atol=1e-16)
    np.testing.assert_allclose(v_r, v - ed * N_W, atol=1e-16)
    np.testing.assert_allclose(a_r, a - edd * N_W, atol=1e-12)
    assert (e, ed, edd) == (7e-4, 2e-3, 0.5)
    assert system.GetOutputPort("e_p").Eval(context)[0] == 7e-4


def test_acceleration_state_is_the_mean_over_the_last_period():
    """After an update the stored e_p_ddot is (e_p_dot(t_k) - e_p_dot(t_{k-1})) / T of the exact ZOH motion."""
    system, context = _make()
    context.SetDiscreteState([2e-4, 1e-3, 0.05, 0.0])
    _set_force(system, context, 10.0, 4.0)
    a, T = CONFIG.admittance, CONFIG.admittance.sample_period_s
    u = a.k_p * 6.0 + a.k_j * 0.05

    def f(_, x):
        return [x[1], (u - system.D * x[1] - system.K * x[0]) / system.B]

    sol = solve_ivp(f, (0.0, T), [2e-4, 1e-3], method="Radau", rtol=1e-12, atol=1e-15)
    _step(system, context)
    e, ed, edd = system.admittance_state(context)
    np.testing.assert_allclose([e, ed], sol.y[:, -1], rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(edd, (sol.y[1, -1] - 1e-3) / T, rtol=1e-6)
    assert context.get_discrete_state_vector().value()[2] == pytest.approx(0.05 + 6.0 * T, rel=1e-14)


def test_positive_force_error_pushes_reference_into_surface():
    system, context = _make()
    _set_force(system, context, 10.0, 0.0)
    for _ in range(50):
        _step(system, context)
    assert system.GetOutputPort("e_p").Eval(context)[0] > 0.0
    p_d = system.GetInputPort("p_d").Eval(context)
    assert system.GetOutputPort("p_r").Eval(context)[2] < p_d[2]


def test_non_finite_force_error_raises():
    system, context = _make()
    _set_force(system, context, 10.0, np.nan)
    with pytest.raises(RuntimeError):
        _step(system, context)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"mapping": "second_order"},
        {"mapping": ""},
        {"stiffness_N_per_m": 0.0},
        {"damping_N_s_per_m": -1.0},
        {"inertia_kg": 0.0},
        {"period_s": 0.0},
    ],
)
def test_invalid_parameters_raise(kwargs):
    args = {
        "stiffness_N_per_m": 50.0,
        "damping_N_s_per_m": 0.57,
        "inertia_kg": 0.001,
        "k_p": 0.02,
        "k_j": 0.08,
        "R_WT": R_WT,
        "X_TC": X_TC,
        "p_WA": P_WA,
        "intrinsics": INTR,
    }
    args.update(kwargs)
    with pytest.raises(ValueError):
        VisionAdmittanceReference(**args)


@pytest.mark.parametrize("B, D", [(0.1, 10.0), (0.001, 0.57)])  # the default and the paper's literal gains
def test_transition_is_meaningful_inside_the_config_bound_and_not_far_outside(B, D):
    """config's closed-form bound against the matrix exponential it guards: just inside it, the computed
    transition is finite and decays; 10⁴ times beyond it, its decay is wrong by more than the decay itself."""
    T = 1e-3
    _, K_max = admittance_stiffness_range(B, D, T)
    exact = math.exp(-D * T / (2 * B))  # |λ| of the underdamped transition
    inside, _ = discretize_admittance(B, D, K_max * (1 - 1e-6), T)
    assert np.isfinite(inside).all() and max(abs(np.linalg.eigvals(inside))) < 1.0
    beyond, _ = discretize_admittance(B, D, 1e4 * K_max, T)
    assert abs(max(abs(np.linalg.eigvals(beyond))) - exact) > 1.0 - exact
