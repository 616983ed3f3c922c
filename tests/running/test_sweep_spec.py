"""The sweep spec and plan: random draws that follow the seed rule, zip fields that vary together (the
refusals of bad specs are checked through the command, in test_sweep.py)."""

from __future__ import annotations

import pytest
import yaml

from drake_vsadmit.config import ConfigError
from drake_vsadmit.running.sweep_spec import RandomAxis, parse_spec, plan_sweep


def test_random_draws_follow_the_seed_rule():
    axis = RandomAxis("admittance.rho", "loguniform", (10.0, 1000.0), samples=8)
    draws = axis.draw(0)
    assert draws == axis.draw(0) and draws != axis.draw(1)
    assert all(10.0 <= x <= 1000.0 for x in draws) and len(set(draws)) == 8
    assert RandomAxis("admittance.rho", "loguniform", (10.0, 1000.0), samples=3).draw(0) == draws[:3]
    base = {"case": 1, "controllers": ["ltasmc", "asmc"], "seeds": [0, 5], "duration_s": 0.1}
    one = {"admittance.rho": {"uniform": [50, 500], "samples": 3}}
    two = {"trajectory.force_N": {"normal": [10, 1]}, **one, "asmc.law": {"choice": ["integral", "static"]}}
    plan_one = plan_sweep(parse_spec(yaml.safe_dump({**base, "random": one})))
    plan_two = plan_sweep(parse_spec(yaml.safe_dump({**base, "random": two, "grid": {"admittance.k_j": [0.04, 0.08]}})))
    assert len(plan_one.runs) == 3 * 2 * 2 and len(plan_two.runs) == 2 * 3 * 1 * 1 * 2 * 2
    rho_one = sorted({dict(r.point)["admittance.rho"] for r in plan_one.runs})
    rho_two = sorted({dict(r.point)["admittance.rho"] for r in plan_two.runs})
    assert rho_one == rho_two  # another field added does not change this one's draws
    assert all(50 <= x <= 500 for x in rho_one)
    for run in plan_two.runs:  # the draws are in the configurations, the swept values as the configuration holds them
        point = dict(run.point)
        assert run.config.admittance.rho == point["admittance.rho"] and run.config.asmc.law == point["asmc.law"]
        assert run.config.trajectory.force_N == point["trajectory.force_N"] != 10.0
    assert len({r.run_id for r in plan_two.runs}) == len(plan_two.runs)

def test_zip_fields_vary_together():

    spec = parse_spec(
        "case: 1\ncontrollers: [ltasmc]\nduration_s: 0.05\n"
        "grid: {admittance.rho: [100, 200]}\n"
        "zip:\n  saturation.tau_max_Nm: [[6, 6, 6, 6, 6, 6], [8, 8, 8, 8, 8, 8]]\n"
        "  saturation.tau_min_Nm: [[-6, -6, -6, -6, -6, -6], [-8, -8, -8, -8, -8, -8]]\n"
    )
    plan = plan_sweep(spec)
    assert len(plan.runs) == 4  # 2 grid values x 2 zip points, not 2 x 2 x 2
    pairs = {(r.config.saturation.tau_max_Nm[0], r.config.saturation.tau_min_Nm[0]) for r in plan.runs}
    assert pairs == {(6.0, -6.0), (8.0, -8.0)}
    assert spec.swept_fields == ("admittance.rho", "saturation.tau_max_Nm", "saturation.tau_min_Nm")
    with pytest.raises(ConfigError, match="lists of one length"):
        parse_spec("case: 1\ncontrollers: [ltasmc]\nzip: {seed_a.x: [1, 2], seed_b.y: [1]}\n")
