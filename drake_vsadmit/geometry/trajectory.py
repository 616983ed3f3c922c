"""The desired tool-tip path p_d(t) (paper eqs. 52-53) and force command F_d(t) (Section 5.2).

Phases: approach t in [0, t_a] (eq. 52), hold at the approach target until t_h, then the circle of eq. 53,
continued past t = 20 s.  The transition at t_h is what the paper prescribes: a velocity step (the circle
starts with speed R w), a step of 0.5 mm in z (0.4005 -> 0.4) and the force command, all at once
(docs/modelling.md, 'The t = 3 s switch').
"""

from __future__ import annotations

import numpy as np

from drake_vsadmit.config import TrajectoryConfig


def desired_tool_position(t: float, cfg: TrajectoryConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """p_d, ṗ_d, p̈_d of the tool tip in world [m, m/s, m/s²] at time t [s]."""
    p = np.empty(3)
    v = np.zeros(3)
    a = np.zeros(3)
    if t < cfg.hold_end_s:
        p[:] = cfg.approach_target_W_m
        if t < cfg.approach_end_s:
            c = cfg.approach_cubic_m_per_s3
            d = cfg.approach_end_s - t
            p[2] += c * d**3
            v[2] = -3.0 * c * d**2
            a[2] = 6.0 * c * d
        return p, v, a
    R, w = cfg.circle_radius_m, cfg.circle_rate_rad_per_s
    th = w * (t - cfg.hold_end_s)
    sn, cs = np.sin(th), np.cos(th)
    cx, cy, cz = cfg.circle_center_W_m
    p[:] = (cx + R * sn, cy + R * cs, cz)
    v[:] = (R * w * cs, -R * w * sn, 0.0)
    a[:] = (-R * w * w * sn, -R * w * w * cs, 0.0)
    return p, v, a


def desired_force(t: float, cfg: TrajectoryConfig) -> float:
    """F_d(t) [N]: 0 before force_start_s, force_N after (normal to the plane)."""
    return cfg.force_N if t >= cfg.force_start_s else 0.0
