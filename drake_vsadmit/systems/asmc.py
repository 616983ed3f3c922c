"""ASMC: the conventional adaptive sliding-mode baseline (paper eq. 55, Controller 2)."""

from __future__ import annotations

import numpy as np

from drake_vsadmit.config import ASMC_LAWS
from drake_vsadmit.model.feature_space import CameraLossPolicy
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.systems.ltasmc import LTASMC


class ASMC(LTASMC):
    """LTASMC with the conventional adaptive law in place of the leakage law (34).

    .. pydrake_system::

        name: ASMC
        input_ports:
        - state
        - s
        - Z
        - s_r
        - s_r_dot
        - s_r_ddot
        - xi1
        - xi2
        - xi1_dot
        - F_meas
        output_ports:
        - tau
        - feature_accel_map
        - r
        - k
        - e_c

    Eq. (55) reads k_i = a_i |r_i| with a_i = 1, "other elements the same as Controller 1" (the same
    sliding variable, auxiliary dynamics and computed-torque form; ports and units as :class:`LTASMC`).
    Read literally it is a static gain; the conventional adaptive law of the paper's reference is
    k̇_i = a_i |r_i| (docs/modelling.md, 'ASMC').  ``law="integral"`` (default) integrates it exactly over a tick,
    ``law="static"`` is the literal k = a |r|.  ``h1 = h2 = None``: no auxiliary dynamics, no ξ ports.
    """

    def __init__(
        self,
        *,
        model: ArmModel,
        lambda_: np.ndarray,
        phi: np.ndarray,
        a: np.ndarray,
        k0: np.ndarray,
        h1: np.ndarray | None = None,
        h2: np.ndarray | None = None,
        n_W: np.ndarray = (0.0, 0.0, 1.0),
        period_s: float = 1e-3,
        law: str = "integral",
        camera_loss: CameraLossPolicy | None = None,
    ):
        if law not in ASMC_LAWS:
            raise ValueError(f"ASMC: law must be one of {ASMC_LAWS}, got {law!r}")
        a = np.asarray(a, dtype=float)
        if np.any(a < 0):
            raise ValueError(f"ASMC: a must be >= 0, got {a}")
        # μ is not used by these laws; the ADM is switched by h1, h2 as in LTASMC.
        super().__init__(
            model=model,
            lambda_=lambda_,
            phi=phi,
            k0=k0,
            h1=h1,
            h2=h2,
            n_W=n_W,
            period_s=period_s,
            adaptive_law=law,
            a=a,
            camera_loss=camera_loss,
        )
