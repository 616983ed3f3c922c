"""Shared test helpers: the arm's true features and forward dynamics with a push on the tool tip."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce

from drake_vsadmit.geometry.camera import points_in_camera, project
from drake_vsadmit.model.robot import ArmModel


def true_features(model: ArmModel, q: np.ndarray, p_WA: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """s(q) [px] and Z(q) [m]: forward kinematics of the camera frame and projection of the world points."""
    ctx = model.plant.CreateDefaultContext()
    model.plant.SetPositions(ctx, q)
    X_WC = model.camera_frame.CalcPoseInWorld(ctx)
    p_C = points_in_camera(X_WC.rotation().matrix(), X_WC.translation(), p_WA)
    return project(p_C, model.intrinsics), p_C[:, 2].copy()


def forward_dynamics(model: ArmModel, q, v, tau, F_n: float = 0.0, n_W=(0.0, 0.0, 1.0)) -> np.ndarray:
    """q̈ of the model's plant under actuation tau and the plane's push +F_n n at the contact frame."""
    plant = model.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    plant.get_actuation_input_port().FixValue(ctx, tau)
    force = ExternallyAppliedSpatialForce()
    frame = model.contact_frame
    force.body_index = frame.body().index()
    force.p_BoBq_B = frame.GetFixedPoseInBodyFrame().translation()
    force.F_Bq_W = SpatialForce(np.zeros(3), F_n * np.asarray(n_W, dtype=float))
    plant.get_applied_spatial_force_input_port().FixValue(ctx, AbstractValue.Make([force]))
    return plant.EvalTimeDerivatives(ctx).get_vector().CopyToVector()[plant.num_positions() :]
