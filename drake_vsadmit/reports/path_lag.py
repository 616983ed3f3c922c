"""What the path-following verdict predicts: the steady along-track error of each controller on Case 1's circle,
from the gains and the geometry (docs/results.md, the path-following claim; docs/modelling.md, 'Sampling and
latency' and 'Baselines').

Two lags add along the path (positive: the tool ahead of the desired point):

- the **delay lead** of every controller, v·a: a law that tracks features a seconds old puts the tool where the
  path was a seconds ago *relative to the features*, i.e. ahead of the desired point by v·a (a = one control period
  for the paper's camera);
- PVFC's **depth lag**, −(K_dv/K_pv)(δ/Z) v: PVFC tracks the surface's own features s_d, so it presses δ = F_d/K_e
  past them (the force term against the vision PD) and its camera sits δ nearer the plane than the desired pose.
  Feature velocities scale as 1/Z, so ṡ − ṡ_d ≈ (δ/Z) ṡ_d: the D-term brakes with −K_dv (δ/Z) ṡ_d, which the
  P-term balances with a feature error −(K_dv/K_pv)(δ/Z) ṡ_d, a lag of (K_dv/K_pv)(δ/Z) v at the tool.

At Case 1's 10 N the two nearly cancel for PVFC; the depth lag grows with F_d, the lead does not, so PVFC's
along-track error moves through zero with the force command while LTASMC's (which tracks the admittance's
reference features, not the surface's) stays at the lead.
"""

from __future__ import annotations

import numpy as np

from drake_vsadmit.config import Config
from drake_vsadmit.geometry.camera import points_in_camera
from drake_vsadmit.geometry.trajectory import desired_tool_position
from drake_vsadmit.model.robot import nominal_task_geometry


def path_speed_m_per_s(config: Config) -> float:
    """|ṗ_d| on the circle: radius × rate."""
    tr = config.trajectory
    return tr.circle_radius_m * abs(tr.circle_rate_rad_per_s)


def nominal_feature_depth_m(config: Config) -> float:
    """Mean depth Z of the world features in the desired camera frame at the circle's start (t = hold_end_s); the
    camera looks along the plane's normal, so Z stays the same around the circle."""
    R_WT, X_TC = nominal_task_geometry(config)
    p_d, _, _ = desired_tool_position(config.trajectory.hold_end_s, config.trajectory)
    R_WC = R_WT @ X_TC.rotation().matrix()
    p_WC = np.asarray(p_d) + R_WT @ X_TC.translation()
    return float(np.mean(points_in_camera(R_WC, p_WC, np.asarray(config.camera.features_W_m))[:, 2]))


def delay_lead_m(config: Config, feature_age_s: float | None = None) -> float:
    """v·a, the lead of a controller that tracks features a seconds old (default: one control period, the age of
    the paper's 1 kHz camera)."""
    age = config.control.period_s if feature_age_s is None else feature_age_s
    return path_speed_m_per_s(config) * age


def pvfc_depth_lag_m(config: Config, depth_m: float | None = None) -> float:
    """(K_dv/K_pv)(δ/Z) v with δ = F_d/K_e, PVFC's D-term lag at its steady penetration (positive number: a lag)."""
    Z = nominal_feature_depth_m(config) if depth_m is None else depth_m
    penetration = config.trajectory.force_N / config.surface.stiffness_N_per_m
    return config.pvfc.K_dv / config.pvfc.K_pv * penetration / Z * path_speed_m_per_s(config)


def predicted_along_track_m(config: Config, controller: str, depth_m: float | None = None) -> float:
    """The steady mean along-track error (+ ahead) these two effects predict for ``controller``."""
    lead = delay_lead_m(config)
    return lead - pvfc_depth_lag_m(config, depth_m) if controller == "pvfc" else lead
