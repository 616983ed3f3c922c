"""The controllers, by name: the registry from a name to the factory that builds its LeafSystem.

A name (``config.controller``) means a :class:`~drake_vsadmit.config.ControllerChoice`: the configuration
section its gains come from (``ltasmc:``, ``asmc:``, ``pvfc:``, the paper's values as defaults) and whether it
has the auxiliary dynamic model, the one place the ADM is switched (a controller built with the ADM has the ξ
input ports, one built without has none).  :data:`FACTORIES` builds each section's system.  Which signals a
controller consumes is read off its input ports by :func:`drake_vsadmit.station.control.AddVisionAdmittanceControl`,
so a new controller is a new entry here and in ``config.CONTROLLERS`` and needs no change to the wiring.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_vsadmit.config import CONTROLLERS, Config, ControllerChoice
from drake_vsadmit.model.faults import camera_can_fail
from drake_vsadmit.model.feature_space import CameraLossPolicy, sliding_hold_gains
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.systems import ASMC, LTASMC, PVFC

__all__ = ["CONTROLLERS", "FACTORIES", "build_controller"]

#: (configuration, the controller's own arm model, plane normal n_W, with the ADM?) -> the controller system.
ControllerFactory = Callable[[Config, ArmModel, np.ndarray, bool], LeafSystem]


def _adm_rates(config: Config, uses_adm: bool) -> dict[str, list[float] | None]:
    adm = config.auxiliary_dynamics
    return {"h1": adm.h1, "h2": adm.h2} if uses_adm else {"h1": None, "h2": None}


def expected_frame_age_s(config: Config) -> float:
    """The oldest the frame a controller holds can be when all is well [s]: the latency, one camera period and
    one control tick."""
    return config.camera.latency_s + config.camera.sample_period_s + config.control.period_s


def _camera_loss(config: Config, kp: float, kd: float) -> CameraLossPolicy | None:
    if not camera_can_fail(config):
        return None
    c = config.control
    # The camera is lost when its frame is older than it can be when all is well by more than camera_timeout_s:
    # a slow or late camera is not a lost one.
    expected_age = expected_frame_age_s(config)
    return CameraLossPolicy(
        timeout_s=expected_age + c.camera_timeout_s, min_features=c.min_features, kp_per_s2=kp, kd_per_s=kd
    )


def _sliding_loss(config: Config, lambda_: list[float], phi: list[float]) -> CameraLossPolicy | None:
    return _camera_loss(config, *sliding_hold_gains(lambda_, phi))


def _ltasmc(config: Config, model: ArmModel, n_W: np.ndarray, uses_adm: bool) -> LeafSystem:
    lt = config.ltasmc
    return LTASMC(
        model=model,
        lambda_=lt.lambda_,
        phi=lt.phi,
        mu=lt.mu,
        k0=lt.k0,
        n_W=n_W,
        period_s=config.control.period_s,
        camera_loss=_sliding_loss(config, lt.lambda_, lt.phi),
        **_adm_rates(config, uses_adm),
    )


def _asmc(config: Config, model: ArmModel, n_W: np.ndarray, uses_adm: bool) -> LeafSystem:
    c = config.asmc
    return ASMC(
        model=model,
        lambda_=c.lambda_,
        phi=c.phi,
        a=c.a,
        k0=c.k0,
        n_W=n_W,
        period_s=config.control.period_s,
        law=c.law,
        camera_loss=_sliding_loss(config, c.lambda_, c.phi),
        **_adm_rates(config, uses_adm),
    )


def _pvfc(config: Config, model: ArmModel, n_W: np.ndarray, uses_adm: bool) -> LeafSystem:
    if uses_adm:
        raise ValueError("PVFC has no auxiliary dynamic model")
    pv = config.pvfc
    return PVFC(
        model=model,
        K_dv=pv.K_dv,
        K_pv=pv.K_pv,
        K_pf=pv.K_pf,
        K_if=pv.K_if,
        n_W=n_W,
        period_s=config.control.period_s,
        num_features=2 * len(config.camera.features_W_m),
        camera_loss=_camera_loss(config, pv.K_pv, pv.K_dv),  # the hold PD with PVFC's own vision gains
    )


#: Configuration section -> the factory of the controller whose gains it holds.
FACTORIES: dict[str, ControllerFactory] = {"ltasmc": _ltasmc, "asmc": _asmc, "pvfc": _pvfc}

_missing = {c.section for c in CONTROLLERS.values()} - set(FACTORIES)
if _missing:  # a controller named in config.CONTROLLERS that nothing can build
    raise ImportError(f"drake_vsadmit.station.registry: no factory for the configuration sections {sorted(_missing)}")


def build_controller(config: Config, model: ArmModel, n_W: np.ndarray) -> LeafSystem:
    """The controller ``config.controller`` names, with its gains, the controller's model and the normal n_W."""
    choice: ControllerChoice = CONTROLLERS[config.controller]
    return FACTORIES[choice.section](config, model, n_W, choice.uses_adm)
