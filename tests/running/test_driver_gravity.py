"""``robot.driver_adds_gravity``: the controller sends τ - g(q), the arm's driver adds g(q): the same motion.

Predicted difference: rounding only.  The arm receives (τ - g(q)) + g(q) with the same URDF's g, so each torque
differs from τ by a few ulps of |g| (about 1e-15 Nm for |g| ~ 10 Nm); over 0.3 s of a stable loop that stays far
below the 1e-9 the regression tests hold.  (With Case 3's inertia error the controller's g would be its model's;
here both models are the URDF's: Case 1.)
"""

import numpy as np

from drake_vsadmit.config import case_path, load_config, replace
from drake_vsadmit.running.simulate import run_simulation
from drake_vsadmit.station.diagram import build_diagram

DURATION_S = 0.3


def test_same_motion_with_the_driver_adding_gravity():
    config = load_config(case_path("case1"))
    plain = run_simulation(config, duration_s=DURATION_S).timeseries
    offset = run_simulation(replace(config, **{"robot.driver_adds_gravity": True}), duration_s=DURATION_S).timeseries
    for key in ("q", "v", "F_n", "tau_applied", "s"):
        np.testing.assert_allclose(offset[key], plain[key], rtol=1e-9, atol=1e-9, err_msg=key)


def test_the_offsets_are_in_the_diagram_only_when_asked():
    config = load_config(case_path("case1"))
    names = build_diagram(replace(config, **{"robot.driver_adds_gravity": True}), log=False).diagram
    systems = {s.get_name() for s in names.GetSystems()}
    assert {"gravity_offset", "driver_gravity"} <= systems
    assert not {"gravity_offset", "driver_gravity"} & {
        s.get_name() for s in build_diagram(config, log=False).diagram.GetSystems()
    }
