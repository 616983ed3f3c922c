"""FrictionCompensation: the cancelling torque, the observer's maths against Drake's forward dynamics."""

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.systems import FrictionCompensation
from drake_vsadmit.systems.friction_compensation import (
    contact_cancelling_torque,
    external_torque_sample,
    low_pass_step,
    tangential_part,
    tip_force_from_joint_torque,
)

CONFIG = Config()
Q0 = np.array(CONFIG.robot.q0_rad)


@pytest.fixture(scope="module")
def model():
    return ArmModel.from_config(CONFIG)


def test_observer_recovers_a_tip_force_from_drakes_forward_dynamics(model):
    """Drake accelerates the arm under a torque and a force at the tip; the observer's sample y and the least
    squares give that force back (the signs of C q̇, g and J_tip are Drake's)."""
    plant, ctx = model.plant, model.context
    rng = np.random.default_rng(1)
    q, v, tau = Q0 + rng.uniform(-0.2, 0.2, 6), rng.uniform(-0.5, 0.5, 6), rng.uniform(-5, 5, 6)
    f_W = np.array([1.5, -2.0, 10.0])
    model.set_state(q, v)
    frame = model.contact_frame
    force = ExternallyAppliedSpatialForce()
    force.body_index = frame.body().index()
    force.p_BoBq_B = frame.GetFixedPoseInBodyFrame().translation()
    force.F_Bq_W = SpatialForce(np.zeros(3), f_W)
    plant.get_applied_spatial_force_input_port().FixValue(ctx, [force])
    plant.get_actuation_input_port().FixValue(ctx, tau)
    qdd = plant.get_generalized_acceleration_output_port().Eval(ctx)
    _, J_tip = model.tip_kinematics(q, v)
    M = model.mass_matrix()
    y = external_torque_sample(M, qdd, plant.CalcBiasTerm(ctx), plant.CalcGravityGeneralizedForces(ctx), tau)
    np.testing.assert_allclose(y, J_tip.T @ f_W, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(tip_force_from_joint_torque(J_tip, y), f_W, rtol=1e-8)
    # and the cancelling torque is minus the force's joint torque
    np.testing.assert_allclose(contact_cancelling_torque(J_tip, f_W), -y, rtol=1e-9, atol=1e-9)


def test_low_pass_is_exact_for_a_held_input():
    x = np.zeros(2)
    for _ in range(100):
        x = low_pass_step(x, np.array([1.0, -2.0]), 50.0, 1e-3)
    np.testing.assert_allclose(x, np.array([1.0, -2.0]) * (1 - np.exp(-50.0 * 0.1)), rtol=1e-12)


def test_tangential_part():
    np.testing.assert_allclose(tangential_part(np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.0, 1.0])), [1, 2, 0])


def test_measured_wrench_adds_minus_jacobian_transpose_times_the_reading(model):
    block = FrictionCompensation(model=model, mode="measured_wrench")
    context = block.CreateDefaultContext()
    q, v = Q0 + 0.05, np.full(6, 0.1)
    tau_in, f_t = np.arange(6.0), np.array([-3.0, 1.0, 0.0])
    block.GetInputPort("tau").FixValue(context, tau_in)
    block.GetInputPort("state").FixValue(context, np.concatenate((q, v)))
    block.GetInputPort("f_t_meas_W").FixValue(context, f_t)
    np.testing.assert_array_equal(block.GetOutputPort("tau").Eval(context), tau_in)  # nothing before a tick
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context))
    _, J_tip = model.tip_kinematics(q, v)
    np.testing.assert_allclose(block.GetOutputPort("tau").Eval(context), tau_in - J_tip.T @ f_t, rtol=1e-12)
    np.testing.assert_allclose(block.GetOutputPort("f_t_estimate_W").Eval(context), f_t)


def test_bad_mode_is_refused(model):
    with pytest.raises(ValueError, match="mode must be one of"):
        FrictionCompensation(model=model, mode="magic")
