"""TorqueDriver and GravityOffset: the latch, the watchdog's hold, and the gravity convention of real drivers."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import ArmModel
from drake_vsadmit.systems.gravity_offset import GravityOffset
from drake_vsadmit.systems.torque_driver import TorqueDriver, command_is_fresh, gravity_torque, hold_torque

MODEL = ArmModel.from_config(Config())
N = MODEL.num_joints
Q = np.array([0.3, -0.4, 0.5, 0.2, -1.2, 0.6])
V = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.1])


def test_fresh_up_to_the_expiry_and_never_before_a_command():
    assert command_is_fresh(1.05, 1.0, 0.05)
    assert not command_is_fresh(1.0501, 1.0, 0.05)
    assert command_is_fresh(1.0, 1.001, 0.05)  # stamped ahead of the cell's clock
    assert not command_is_fresh(1.0, float("nan"), 0.05)


def test_hold_torque_balances_gravity_at_rest():
    """With v = 0 the hold is g(q): the arm's forward dynamics M q̈ = τ + τ_g(q) - C v give q̈ = 0."""
    plant, ctx = MODEL.plant, MODEL.plant.CreateDefaultContext()
    plant.SetPositions(ctx, Q)
    tau = hold_torque(gravity_torque(MODEL, Q), np.zeros(N), np.full(N, 2.0))
    plant.get_actuation_input_port().FixValue(ctx, tau)
    qdd = plant.EvalTimeDerivatives(ctx).get_vector().CopyToVector()[N:]
    np.testing.assert_allclose(qdd, 0.0, atol=1e-9)
    np.testing.assert_array_equal(hold_torque(np.zeros(N), V, np.full(N, 2.0)), -2.0 * V)


def _driver_diagram(command_time_s: float, adds_gravity: bool):
    builder = DiagramBuilder()
    driver = builder.AddSystem(
        TorqueDriver(
            model=MODEL, period_s=1e-3, expiry_s=0.05, damping_Nm_s_per_rad=np.full(N, 2.0), adds_gravity=adds_gravity
        )  # fmt: skip
    )
    for name, value in (("tau_commanded", np.arange(N, dtype=float)), ("command_time_s", [command_time_s]),
                        ("state", np.concatenate([Q, V]))):  # fmt: skip
        builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(), driver.GetInputPort(name))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    return simulator, driver


@pytest.mark.parametrize("adds_gravity", [False, True])
def test_driver_applies_a_fresh_command_and_adds_gravity_when_told(adds_gravity):
    simulator, driver = _driver_diagram(0.0, adds_gravity)
    simulator.AdvanceTo(0.0305)
    ctx = driver.GetMyContextFromRoot(simulator.get_context())
    expected = np.arange(N, dtype=float) + (gravity_torque(MODEL, Q) if adds_gravity else 0.0)
    np.testing.assert_array_equal(driver.GetOutputPort("tau").Eval(ctx), expected)
    assert driver.GetOutputPort("holding").Eval(ctx)[0] == 0.0


def test_driver_holds_once_the_command_is_older_than_the_expiry():
    simulator, driver = _driver_diagram(0.0, adds_gravity=False)
    simulator.AdvanceTo(0.0515)  # the latch at t = 0.051: the command of t = 0 is 51 ms old
    ctx = driver.GetMyContextFromRoot(simulator.get_context())
    np.testing.assert_allclose(driver.GetOutputPort("tau").Eval(ctx), gravity_torque(MODEL, Q) - 2.0 * V, rtol=1e-15)
    assert driver.GetOutputPort("holding").Eval(ctx)[0] == 1.0


def test_gravity_offsets_cancel():
    """The controller's -g(q) and the driver's +g(q) of the same model give back τ (to rounding)."""
    builder = DiagramBuilder()
    minus = builder.AddSystem(GravityOffset(model=MODEL, sign=-1.0))
    plus = builder.AddSystem(GravityOffset(model=ArmModel.from_config(Config()), sign=1.0))
    tau = np.linspace(-3.0, 3.0, N)
    state = builder.AddSystem(ConstantVectorSource(np.concatenate([Q, V]))).get_output_port()
    builder.Connect(builder.AddSystem(ConstantVectorSource(tau)).get_output_port(), minus.GetInputPort("tau"))
    builder.Connect(minus.GetOutputPort("tau"), plus.GetInputPort("tau"))
    builder.Connect(state, minus.GetInputPort("state"))
    builder.Connect(state, plus.GetInputPort("state"))
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    g = gravity_torque(MODEL, Q)
    np.testing.assert_array_equal(minus.GetOutputPort("tau").Eval(minus.GetMyContextFromRoot(ctx)), tau - g)
    np.testing.assert_allclose(plus.GetOutputPort("tau").Eval(plus.GetMyContextFromRoot(ctx)), tau, atol=1e-12)
    with pytest.raises(ValueError, match="sign"):
        GravityOffset(model=MODEL, sign=2.0)
