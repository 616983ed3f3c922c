"""The report of `vsadmit paper`: verdicts from outcomes, a new claim, the comparison table, the run matrix and the
saved outcomes."""

from __future__ import annotations

import math

from drake_vsadmit import cli
from drake_vsadmit.analysis.metrics import METRICS
from drake_vsadmit.reports.results import TABLE_METRICS, comparison_table, verdicts
from drake_vsadmit.reports.verdicts import Bound, Claim, Listing, Template
from drake_vsadmit.running.paper_suite import (
    PAPER_CONTROLLERS,
    RunOutcome,
    RunSpec,
    group_metrics,
    load_outcomes,
    paper_runs,
    save_outcomes,
)
from tests.reports.outcomes import outcome as _outcome


def test_verdicts_follow_the_numbers_and_report_missing_data():
    outs = [
        _outcome("case1", c, convergence_time_s=t) for c, t in zip(PAPER_CONTROLLERS, (0.5, 0.55, 0.75), strict=True)
    ]
    first = {v.claim: v for v in verdicts(outs)}[
        "Position errors of LTASMC and ASMC converge within 0.6 s, PVFC " + "within 0.8 s (slower)"
    ]
    assert first.verdict == "holds" and "0.5 s" in first.evidence
    slow = [_outcome("case1", c, convergence_time_s=t) for c, t in zip(PAPER_CONTROLLERS, (1.0, 1.1, 1.6), strict=True)]
    v = {v.claim: v for v in verdicts(slow)}
    assert v[first.claim].verdict.startswith("holds only in the ordering")
    missing = [v for v in verdicts([]) if v.where == "Case 3"]
    assert missing and all(v.verdict.startswith("not evaluated") for v in missing)


def test_a_new_claim_is_one_entry():
    claim = Claim(
        "case2.saturates",
        "Case 2",
        "The torque saturates",
        (Bound("saturated_time_s", (("case2", "ltasmc"),), bound=0.0, op=">"),),
        (Template("saturated for {sat} s", (("sat", ("case2", "ltasmc"), "saturated_time_s"),)),
         Listing("saturated_time_s", (("case2", "ltasmc"),))),
    )  # fmt: skip
    (v,) = verdicts([_outcome("case2", "ltasmc", saturated_time_s=0.25)], claims=(claim,))
    assert (v.claim, v.where, v.verdict, v.evidence) == ("The torque saturates", "Case 2", "holds",
                                                         "saturated for 0.25 s; LTASMC 0.25")  # fmt: skip
    (missing,) = verdicts([], claims=(claim,))
    assert missing.verdict == "not evaluated (missing data: 2 value(s) n/a)"


def test_comparison_table_labels_come_from_the_metrics_table():
    assert set(TABLE_METRICS) <= set(METRICS)
    table = comparison_table({}, "case1", ("ltasmc",))
    assert "| approach convergence, 1 mm [s] | n/a (paper 0.6) |" in table
    assert "| max \\|F − F_d\\|, steady window 5–20 s [N] | n/a (paper 0.01) |" in table
    assert "| time with a joint's command saturated [s] | n/a |" in table


def test_comparison_table_puts_the_paper_value_and_ratio_beside_ours():
    outs = [_outcome("case1", "ltasmc", seed=s, convergence_time_s=1.2) for s in range(3)]
    table = comparison_table(group_metrics(outs), "case1", ("ltasmc",))
    assert "1.200 [1.200, 1.200] (paper 0.6, ×2)" in table
    assert "| runs (seeds) | 3 |" in table


def test_paper_run_matrix():
    specs = paper_runs(seeds=3)
    names = [s.name for s in specs]
    assert len(names) == len(set(names))
    for group in ("case3", "case1_noise"):
        for c in PAPER_CONTROLLERS:
            seeds = sorted(s.seed for s in specs if s.group == group and s.controller == c)
            assert seeds == [0, 1, 2]
    assert {s.controller for s in specs if s.group == "case2"} == {"ltasmc", "ltasmc-noadm"}
    # Only seed 0 of the statistical runs keeps its time series (disk), every deterministic run does.
    assert all(s.save_timeseries == (s.seed == 0) for s in specs)
    assert specs[0].config().controller == specs[0].controller


def test_outcomes_round_trip(tmp_path):
    outs = [_outcome("case3", "pvfc", seed=2, convergence_time_s=math.nan, max_force_error_N=0.1)]
    outs.append(
        RunOutcome(
            RunSpec("case1_rho1", "case1", "ltasmc", changes=(("admittance.rho", 1.0),)),
            {},
            None,
            error="RuntimeError: boom",
        )
    )
    save_outcomes(outs, tmp_path / "runs.json")
    back = load_outcomes(tmp_path / "runs.json")
    assert back[0].spec == outs[0].spec and back[1].spec == outs[1].spec
    assert math.isnan(back[0].metrics["convergence_time_s"]) and back[0].metrics["max_force_error_N"] == 0.1
    assert back[1].error == "RuntimeError: boom"


def test_compare_runs_every_controller_of_a_case(tmp_path, capsys):
    assert (
        cli.main(["compare", "--case", "2", "--duration", "0.2", "--out", str(tmp_path), "--no-plot", "--workers", "1"])
        == 0
    )
    table = capsys.readouterr().out
    assert "LTASMC w/o ADM" in table and (tmp_path / "case2" / "comparison.md").is_file()
    assert cli.main(["compare", "--case", "7"]) == 2


def test_paper_writes_the_report_and_can_rerender_it_without_simulating(tmp_path):
    report = tmp_path / "docs" / "results.md"
    args = ["paper", "--duration", "0.05", "--seeds", "1", "--out", str(tmp_path / "res"), "--report", str(report),
            "--no-plot", "--workers", "2"]  # fmt: skip
    assert cli.main(args) == 0
    text = report.read_text()
    assert "## Verdicts" in text and "(docs/results.md" not in text
    assert (report.parent / "figures" / "fig4_case1.png").is_file()
    report.unlink()
    assert cli.main(["paper", "--out", str(tmp_path / "res"), "--report", str(report), "--report-only"]) == 0
    again = report.read_text()
    assert "re-rendered" in again
    # Same verdicts and tables: only the first paragraph (how it was generated) differs.
    assert again.split("## Verdicts", 1)[1] == text.split("## Verdicts", 1)[1]


def test_comparison_says_not_simulated_for_a_window_the_runs_did_not_reach():
    """`vsadmit compare --duration 0.2`: the steady window was never simulated, which is not "not reached"."""
    why = {"max_force_error_N": "the run ends at 0.2 s, before the steady window starts at 5 s"}
    short = [_outcome("case1", "ltasmc", max_force_error_N=math.nan, convergence_time_s=math.nan, not_covered=why)]
    table = comparison_table(group_metrics(short), "case1", ("ltasmc",))
    row = "| max \\|F − F_d\\|, steady window 5–20 s [N] | not simulated (the runs end before its window) (paper"
    assert row in table
    assert "| approach convergence, 1 mm [s] | not reached (paper 0.6) |" in table  # covered, never converged
