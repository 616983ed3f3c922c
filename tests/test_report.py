"""Statistics over seeds, verdict logic, the run matrix and the saved outcomes of `vsadmit paper`."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from drake_vsadmit import cli
from drake_vsadmit.experiments import (
    PAPER_CONTROLLERS,
    RunOutcome,
    RunSpec,
    load_outcomes,
    paper_runs,
    save_outcomes,
    summarize,
)
from drake_vsadmit.report import _less, _order_verdict, comparison_table, verdicts


def test_summary_is_mean_and_student_t_interval():
    x = [1.0, 2.0, 4.0, 7.0]
    s = summarize(x)
    half = stats.t.ppf(0.975, 3) * np.std(x, ddof=1) / 2.0
    assert s.mean == pytest.approx(3.5) and s.n == 4
    assert (s.low, s.high) == pytest.approx((3.5 - half, 3.5 + half))


def test_summary_covers_the_true_mean_95_percent_of_the_time():
    rng = np.random.default_rng(0)
    trials, n = 2000, 6
    covered = sum(s.low <= 1.0 <= s.high for s in (summarize(list(rng.normal(1.0, 0.3, n))) for _ in range(trials)))
    # Binomial(2000, 0.95): 5 standard deviations are ±0.024.
    assert abs(covered / trials - 0.95) < 5 * math.sqrt(0.95 * 0.05 / trials)


def test_summary_counts_out_runs_that_did_not_reach_the_criterion():
    s = summarize([1.0, math.nan, 3.0])
    assert s.n == 2 and s.mean == 2.0 and len(s.values) == 3
    none = summarize([math.nan, math.nan])
    assert none.n == 0 and none.text() == "not reached"
    assert summarize([]).text() == "n/a"


def test_ordering_needs_separated_intervals():
    a, b = summarize([1.0, 1.1, 0.9]), summarize([2.0, 2.1, 1.9])
    assert _less(a, b) == "yes" and _less(b, a) == "no"
    wide = summarize([0.0, 3.0, 1.5])
    assert _less(a, wide) == "overlap"
    assert _order_verdict([(a, b)]) == "holds"
    assert _order_verdict([(a, wide)]).startswith("inconclusive")
    assert _order_verdict([(b, a)]) == "does not hold"


def _outcome(group, controller, seed=0, **metrics):
    return RunOutcome(RunSpec(group, group, controller, seed=seed), metrics, None)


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


def test_comparison_table_puts_the_paper_value_and_ratio_beside_ours():
    outs = [_outcome("case1", "ltasmc", seed=s, convergence_time_s=1.2) for s in range(3)]
    from drake_vsadmit.experiments import group_metrics  # noqa: PLC0415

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
    args = ["paper", "--duration", "0.2", "--seeds", "1", "--out", str(tmp_path / "res"), "--report", str(report),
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
