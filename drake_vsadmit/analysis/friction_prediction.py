"""The friction loop of :mod:`drake_vsadmit.model.friction_loop` evaluated at the task's poses, per controller.

``python -m drake_vsadmit.analysis.friction_prediction [--case 1]`` prints it.  The poses are the circle's (eq. 53), the
tip pressed F_d / K_e below the plane with the tool orientation of q(0), by inverse kinematics on the
controller's own model (its M̂ is the one that sets the compliance).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

from drake_vsadmit.config import CONTROLLERS, SURFACE_NORMAL_W, Config, case_path, load_config, replace
from drake_vsadmit.geometry.trajectory import desired_tool_position
from drake_vsadmit.model.friction_loop import (
    admittance_friction_polynomials,
    critical_friction,
    critical_loop_gain,
    force_error_rms_per_mu,
    friction_lag,
    friction_loop_gain,
    pvfc_friction_polynomials,
    tip_compliance,
    tip_displacement_from_moment,
)
from drake_vsadmit.model.robot import ArmModel


def pd_stiffness_per_s2(config: Config, controller: str) -> float:
    """κ: the feature PD's stiffness of a controller (λφ for the sliding-mode laws, K_pv for PVFC) [1/s²]."""
    section = CONTROLLERS[controller].section
    if section == "pvfc":
        return float(config.pvfc.K_pv)
    gains = config.ltasmc if section == "ltasmc" else config.asmc
    return float(min(lam * phi for lam, phi in zip(gains.lambda_, gains.phi, strict=True)))


@dataclass(frozen=True)
class FrictionLoop:
    """The friction loop of one controller along the circle."""

    controller: str
    stiffness_per_s2: float
    #: Compliance along the path, |(I - n nᵀ) C ĉ| [m/N] (mean over the circle).
    tangential_compliance_m_per_N: float
    #: The normal coupling nᵀ C ĉ [m/N]: its largest value on the circle and its rms.
    max_coupling_m_per_N: float
    rms_coupling_m_per_N: float
    #: The loop gain per unit μ, K_e max nᵀ C ĉ, and the μ at which the largest loop gain reaches 1 (the loop
    #: alone, no force controller).
    max_gain_per_mu: float
    critical_mu_static: float
    #: The loop gain g* at which the force controller's loop goes unstable, and μ* = g* / (K_e max nᵀ C ĉ): the
    #: predicted loss of regulation.
    critical_gain: float
    critical_mu: float
    #: The predicted rms tangential error per unit μ over the circle, rms_k |(I - n nᵀ) C_k ĉ_k| F_d [m].
    rms_lag_per_mu_m: float
    #: The predicted rms normal-force error per unit μ below μ* [N] (:func:`force_error_rms_per_mu`).
    rms_force_error_per_mu_N: float
    #: What the friction's moment about the tip leaves when the force is cancelled at the tip (measured_wrench):
    #: the contact point half the penetration above the tip, rms tangential tip displacement per unit μ [m].
    rms_moment_lag_per_mu_m: float


def circle_poses(config: Config, model: ArmModel, samples: int = 24) -> tuple[list[np.ndarray], np.ndarray]:
    """Joint positions at ``samples`` points of one turn of the circle (tip F_d / K_e below the path, the tool
    orientation of q(0)) and the sliding directions ĉ there."""
    t_cfg = config.trajectory
    R_WT, _ = model.task_geometry(config.robot.q0_rad)
    depth = t_cfg.force_N / config.surface.stiffness_N_per_m
    period = 2 * math.pi / t_cfg.circle_rate_rad_per_s
    W = model.plant.world_frame()
    q_guess = np.asarray(config.robot.q0_rad, dtype=float)
    qs, c_hats = [], []
    for k in range(samples):
        p, v, _ = desired_tool_position(t_cfg.hold_end_s + k * period / samples, t_cfg)
        p = p - np.array([0.0, 0.0, depth])
        ik = InverseKinematics(model.plant, model.context)
        ik.AddPositionConstraint(model.contact_frame, np.zeros(3), W, p, p)
        ik.AddOrientationConstraint(W, RotationMatrix(R_WT), model.contact_frame, RotationMatrix(), 1e-6)
        ik.prog().SetInitialGuess(ik.q(), q_guess)
        result = Solve(ik.prog())
        if not result.is_success():
            raise RuntimeError(f"circle_poses: no inverse kinematics for the tip at {p}")
        q_guess = result.GetSolution(ik.q())
        qs.append(q_guess)
        c_hats.append(v / np.linalg.norm(v))
    return qs, np.array(c_hats)


def friction_loop(config: Config, controller: str, samples: int = 24) -> FrictionLoop:
    """The compliance, coupling, loop gain and critical μ of ``controller`` with ``config``'s gains and model."""
    model = ArmModel.from_config(config)
    qs, c_hats = circle_poses(config, model, samples)
    n_W = np.array(SURFACE_NORMAL_W)
    kappa = pd_stiffness_per_s2(config, controller)
    K_e = config.surface.stiffness_N_per_m
    F_d = config.trajectory.force_N
    r_contact = 0.5 * F_d / K_e * n_W  # Drake's point contact: midway through the penetration
    Cs, moment_lag = [], []
    for q, c_hat in zip(qs, c_hats, strict=True):
        _, J_tip = model.tip_kinematics(q, np.zeros(len(q)))
        M = model.mass_matrix()
        Cs.append(tip_compliance(M, J_tip, kappa))
        J_w = model.tool_jacobian()[3:]
        d = tip_displacement_from_moment(M, J_tip, J_w, np.cross(r_contact, -F_d * c_hat), kappa)
        moment_lag.append(np.linalg.norm(d - (n_W @ d) * n_W))
    coupling = np.array([n_W @ C @ c for C, c in zip(Cs, c_hats, strict=True)])
    lag = np.array([friction_lag(C, n_W, c, 1.0, 1.0) for C, c in zip(Cs, c_hats, strict=True)])
    p0, p1 = force_loop_polynomials(config, controller)
    g_star = critical_loop_gain(p0, p1)
    gain_per_mu = max(friction_loop_gain(C, n_W, c, 1.0, K_e) for C, c in zip(Cs, c_hats, strict=True))
    ac = float(np.sqrt(np.mean((coupling - coupling.mean()) ** 2)))
    return FrictionLoop(
        controller=controller,
        stiffness_per_s2=kappa,
        tangential_compliance_m_per_N=float(lag.mean()),
        max_coupling_m_per_N=float(coupling.max()),
        rms_coupling_m_per_N=float(np.sqrt(np.mean(coupling**2))),
        max_gain_per_mu=gain_per_mu,
        critical_mu_static=critical_friction(Cs, n_W, c_hats, K_e),
        critical_gain=g_star,
        critical_mu=g_star / gain_per_mu if gain_per_mu > 0 else float("inf"),
        rms_lag_per_mu_m=float(np.sqrt(np.mean(lag**2))) * F_d,
        rms_force_error_per_mu_N=force_error_rms_per_mu(
            p0, p1, config.trajectory.circle_rate_rad_per_s, F_d, K_e, ac
        ),
        rms_moment_lag_per_mu_m=float(np.sqrt(np.mean(np.square(moment_lag)))),
    )


def force_loop_polynomials(config: Config, controller: str) -> tuple[np.ndarray, np.ndarray]:
    """(P0, P1) of :mod:`drake_vsadmit.model.friction_loop` for a controller's force loop and gains."""
    K_e = config.surface.stiffness_N_per_m
    if CONTROLLERS[controller].section == "pvfc":
        pv = config.pvfc
        return pvfc_friction_polynomials(pv.K_dv, pv.K_pv, pv.K_pf, pv.K_if, K_e)
    gains = config.ltasmc if CONTROLLERS[controller].section == "ltasmc" else config.asmc
    a = config.admittance
    return admittance_friction_polynomials(
        a.inertia_kg, a.damping_N_s_per_m, config.admittance_stiffness_N_per_m(), a.k_p, a.k_j, K_e,
        min(gains.lambda_), min(gains.phi),
    )  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="The friction loop's numbers at the task's poses, per controller.")
    parser.add_argument("--case", default="1", help="case number or YAML file (default 1)")
    args = parser.parse_args(argv)
    config = load_config(case_path(args.case))
    print("controller | kappa [1/s^2] | along path [mm/N] | max n.C.c [mm/N] | rms n.C.c [mm/N] | "
          "K_e max n.C.c | mu (g = 1) | g* | mu* | rms lag per mu [mm] | rms force error per mu [N] | "
          "moment lag per mu [mm]")  # fmt: skip
    for name in ("ltasmc", "asmc", "pvfc"):
        r = friction_loop(replace(config, controller=name), name)
        print(f"{name} | {r.stiffness_per_s2:g} | {1e3 * r.tangential_compliance_m_per_N:.3g} | "
              f"{1e3 * r.max_coupling_m_per_N:.3g} | {1e3 * r.rms_coupling_m_per_N:.3g} | {r.max_gain_per_mu:.3g} | "
              f"{r.critical_mu_static:.3g} | {r.critical_gain:.3g} | {r.critical_mu:.3g} | "
              f"{1e3 * r.rms_lag_per_mu_m:.3g} | {r.rms_force_error_per_mu_N:.3g} | "
              f"{1e3 * r.rms_moment_lag_per_mu_m:.3g}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
