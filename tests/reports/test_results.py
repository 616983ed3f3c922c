"""Verdict logic, the run matrix and the saved outcomes of `vsadmit paper`."""

from __future__ import annotations

import math
import string

from drake_vsadmit import cli
from drake_vsadmit.analysis.metrics import METRICS
from drake_vsadmit.analysis.statistics import summarize
from drake_vsadmit.config import Config, replace
from drake_vsadmit.reports.claims import (
    CHECK_KINDS,
    CLAIMS,
    HOLDS,
    PAPER_VALUES,
    Bound,
    Check,
    Claim,
    FasterThan,
    ImprovesBy,
    Listing,
    Ordered,
    RatioAbove,
    Rule,
    RunData,
    SimilarWithin,
    Template,
    WithinPaper,
    _less,
    _order_verdict,
    combine,
    paper_number,
)
from drake_vsadmit.reports.results import TABLE_METRICS, comparison_table, verdicts
from drake_vsadmit.running.paper_suite import (
    PAPER_CONTROLLERS,
    RunOutcome,
    RunSpec,
    group_metrics,
    load_outcomes,
    paper_runs,
    save_outcomes,
)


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


# ----------------------------------------------------------------------------------------------------------
# The comparison kinds, each on synthetic outcomes that make it hold and not hold

INCONCLUSIVE = "inconclusive (means ordered, CIs overlap)"


def _data(*runs: tuple[str, str, list[float]], metric: str = "m") -> RunData:
    """RunData with one outcome per value: runs are (group, controller, values of ``metric``)."""
    outs = [_outcome(g, c, seed=i, **{metric: v}) for g, c, values in runs for i, v in enumerate(values)]
    return RunData(group_metrics(outs), {})


def _verdict(check: Check, *runs: tuple[str, str, list[float]], paper: dict | None = None) -> str:
    return check.verdict(_data(*runs), paper or {})


G_L, G_A, G_P = ("g", "ltasmc"), ("g", "asmc"), ("g", "pvfc")
TIGHT_LOW, TIGHT_HIGH, WIDE = [1.0, 1.1, 0.9], [2.0, 2.1, 1.9], [0.0, 3.0, 2.5]


def test_check_ordered():
    check = Ordered("m", ((G_L, G_A), (G_A, G_P)))
    assert _verdict(check, (*G_L, [0.5]), (*G_A, TIGHT_LOW), (*G_P, TIGHT_HIGH)) == HOLDS
    assert _verdict(check, (*G_L, [0.5]), (*G_A, TIGHT_LOW), (*G_P, WIDE)) == INCONCLUSIVE
    assert _verdict(check, (*G_L, [0.5]), (*G_A, TIGHT_HIGH), (*G_P, TIGHT_LOW)) == "does not hold"
    assert _verdict(check, (*G_L, [0.5]), (*G_A, TIGHT_LOW)) == "does not hold"  # a run missing


def test_check_within_paper():
    paper = {"ltasmc": 0.6, "asmc": 0.8}
    check = WithinPaper("m", (G_L, G_A))
    assert _verdict(check, (*G_L, [0.6]), (*G_A, [0.5, 0.7]), paper=paper) == HOLDS  # at the value holds
    assert _verdict(check, (*G_L, [0.61]), (*G_A, [0.5]), paper=paper) == "does not hold"
    assert _verdict(WithinPaper("m", (G_L, G_A), factor=1.1), (*G_L, [0.65]), (*G_A, [0.85]), paper=paper) == HOLDS
    assert _verdict(WithinPaper("m", (G_L,), op="<"), (*G_L, [0.6]), paper=paper) == "does not hold"
    assert _verdict(check, (*G_L, [0.6]), paper=paper) == "does not hold"  # ASMC missing


def test_check_bound():
    below = Bound("m", (G_L, G_A), bound=1.0)
    assert _verdict(below, (*G_L, [0.9]), (*G_A, [1.0])) == HOLDS
    assert _verdict(below, (*G_L, [0.9]), (*G_A, [1.1])) == "does not hold"
    above = Bound("m", (G_L,), bound=0.0, op=">")
    assert _verdict(above, (*G_L, [0.02])) == HOLDS
    assert _verdict(above, (*G_L, [0.0])) == "does not hold"
    assert _verdict(above, (*G_L, [math.nan])) == "does not hold"  # never reached


def test_check_ratio_above():
    check = RatioAbove("m", G_A, G_L, ratio=10.0)
    assert _verdict(check, (*G_A, [11.0]), (*G_L, [1.0])) == HOLDS
    assert _verdict(check, (*G_A, [10.0]), (*G_L, [1.0])) == "does not hold"  # strictly above
    assert _verdict(check, (*G_A, [11.0])) == "does not hold"


def test_check_faster_than():
    check = FasterThan("m", G_L, G_A)
    assert _verdict(check, (*G_L, [0.9]), (*G_A, [1.0])) == HOLDS
    assert _verdict(check, (*G_L, [1.0]), (*G_A, [1.0])) == "does not hold"
    assert _verdict(FasterThan("m", G_L, G_A, or_equal=True), (*G_L, [1.0]), (*G_A, [1.0])) == HOLDS
    assert _verdict(FasterThan("m", G_L, G_A, or_equal=True), (*G_L, [1.1]), (*G_A, [1.0])) == "does not hold"


def test_check_similar_within():
    check = SimilarWithin("m", G_L, G_A, tolerance=0.1)
    assert _verdict(check, (*G_L, [1.05]), (*G_A, [1.0])) == HOLDS
    assert _verdict(check, (*G_L, [0.95]), (*G_A, [1.0])) == HOLDS
    assert _verdict(check, (*G_L, [1.2]), (*G_A, [1.0])) == "does not hold"
    assert _verdict(check, (*G_L, [1.0])) == "does not hold"


def test_check_improves_by():
    check = ImprovesBy("m", G_L, (G_A, G_P), fraction=0.5)
    base = ((*G_A, TIGHT_HIGH), (*G_P, [4.0, 4.1, 3.9]))
    assert _verdict(check, (*G_L, [0.5, 0.6, 0.4]), *base) == HOLDS
    assert _verdict(check, (*G_L, [0.0, 1.5, 0.6]), *base) == "inconclusive (means only)"  # mean 0.7 ≤ 1 only
    assert _verdict(check, (*G_L, [1.5, 1.6, 1.4]), *base) == "does not hold"
    assert _verdict(check, (*G_L, [0.5]), base[0]) == "does not hold"  # PVFC missing


def test_every_kind_is_tested_and_registered():
    tested = {Ordered, WithinPaper, Bound, RatioAbove, FasterThan, SimilarWithin, ImprovesBy}
    assert set(CHECK_KINDS.values()) == tested
    assert all(CHECK_KINDS[k.kind] is k for k in tested)


# ----------------------------------------------------------------------------------------------------------
# The claim table


def _placeholders(text: str) -> set[str]:
    return {name for _, name, _, _ in string.Formatter().parse(text) if name}


def test_claim_table_is_consistent():
    assert len({c.id for c in CLAIMS}) == len(CLAIMS)
    for claim in CLAIMS:
        keys = [check.key for check in claim.checks]
        assert len(set(keys)) == len(keys), claim.id
        assert all(type(check) in CHECK_KINDS.values() for check in claim.checks), claim.id
        assert all(set(rule.needs) <= set(keys) for rule in claim.rules), claim.id
        assert _placeholders(claim.otherwise) <= set(keys), claim.id
        assert set(claim.metrics) <= set(METRICS), claim.id
        # Every number a verdict depends on is shown, so that a missing one makes it "not evaluated".
        assert set(claim.check_reads()) <= set(claim.evidence_reads()), claim.id
        assert "{" not in claim.statement, claim.id
        for check in claim.checks:
            if isinstance(check, WithinPaper):
                assert {c for _, c in check.runs()} <= set(claim.paper_values), claim.id


def test_claims_quote_the_paper_values_they_use():
    quoting = [c for c in CLAIMS if c.paper]
    assert len(quoting) == 7
    for claim in quoting:
        case, metric = claim.paper
        assert claim.paper_values == {c: v[metric] for (k, c), v in PAPER_VALUES.items() if k == case and metric in v}
        assert all(paper_number(v) in claim.statement for v in claim.paper_values.values()), claim.statement
    assert paper_number(1e-4) == "1e-4" and paper_number(0.017) == "0.017" and paper_number(1.0) == "1"


def test_rules_combine_the_checks():
    def claim(rules=(), otherwise="does not hold"):
        return Claim("x", "Case 1", "claim", (Bound("m", (G_L,), 1.0, name="a"),), (), rules=rules,
                     otherwise=otherwise)  # fmt: skip

    assert combine(claim(), {"a": HOLDS, "b": HOLDS}) == HOLDS
    assert combine(claim(), {"a": HOLDS, "b": INCONCLUSIVE, "c": "does not hold"}) == INCONCLUSIVE
    rules = (Rule(("a", "b"), HOLDS), Rule(("a",), "only a"))
    assert combine(claim(rules), {"a": HOLDS, "b": HOLDS}) == HOLDS
    assert combine(claim(rules), {"a": HOLDS, "b": "does not hold"}) == "only a"
    assert combine(claim(rules, "b says {b}"), {"a": "does not hold", "b": INCONCLUSIVE}) == f"b says {INCONCLUSIVE}"


def test_verdicts_cover_every_rule_of_the_approach_claim():
    def case1(conv, conv10):
        return [_outcome("case1", c, convergence_time_s=t, convergence_time_10mm_s=t10)
                for c, t, t10 in zip(PAPER_CONTROLLERS, conv, conv10, strict=True)]  # fmt: skip

    def verdict(outs):
        return {v.claim_id: v for v in verdicts(outs)}["case1.approach_time"].verdict

    assert verdict(case1((0.5, 0.55, 0.75), (0.3, 0.3, 0.5))) == "holds"
    assert verdict(case1((1.0, 1.1, 1.6), (0.65, 0.6, 0.85))).startswith("holds in the ordering; the times hold only")
    assert verdict(case1((1.0, 1.1, 1.6), (0.7, 0.6, 0.85))).startswith("holds only in the ordering")
    assert verdict(case1((1.0, 1.7, 1.6), (0.5, 0.5, 0.5))) == "does not hold"


def test_case3_times_and_ordering_are_reported_apart():
    outs = [_outcome("case3", c, seed=s, convergence_time_s=t + 0.01 * s)
            for c, t in zip(PAPER_CONTROLLERS, (1.0, 1.5, 2.0), strict=True) for s in range(3)]  # fmt: skip
    v = {v.claim_id: v for v in verdicts(outs)}["case3.approach_time"]
    assert v.verdict == "times do not hold; ordering holds"
    assert "LTASMC 1.01 [0.985, 1.03] (n=3) s" in v.evidence


def test_evidence_takes_the_force_gains_and_command_from_the_configuration():
    default = {v.claim_id: v for v in verdicts([])}
    assert "(1 + k_p)/k_j = 12.75 s" in default["case1_rho1.force_time"].evidence  # Config(): 0.02, 0.08
    assert "(|F − F_d| < 0.5 N)" in default["case1.force_time"].evidence
    configs = {"case1_rho1": replace(Config(), **{"admittance.k_p": 0.1, "admittance.k_j": 0.2}),
               "case1": replace(Config(), **{"trajectory.force_N": 20.0})}  # fmt: skip
    changed = {v.claim_id: v for v in verdicts([], configs)}
    assert "(1 + k_p)/k_j = 5.50 s" in changed["case1_rho1.force_time"].evidence
    assert "(|F − F_d| < 1 N)" in changed["case1.force_time"].evidence


def test_a_new_claim_is_one_entry():
    claim = Claim(
        "case2.saturates",
        "Case 2",
        "The torque saturates",
        (Bound("saturated_fraction", (("case2", "ltasmc"),), bound=0.0, op=">"),),
        (Template("saturated fraction {sat}", (("sat", ("case2", "ltasmc"), "saturated_fraction"),)),
         Listing("saturated_fraction", (("case2", "ltasmc"),))),
    )  # fmt: skip
    (v,) = verdicts([_outcome("case2", "ltasmc", saturated_fraction=0.25)], claims=(claim,))
    assert (v.claim, v.where, v.verdict, v.evidence) == ("The torque saturates", "Case 2", "holds",
                                                         "saturated fraction 0.25; LTASMC 0.25")  # fmt: skip
    (missing,) = verdicts([], claims=(claim,))
    assert missing.verdict == "not evaluated (missing data: 2 value(s) n/a)"


def test_comparison_table_labels_come_from_the_metrics_table():
    assert set(TABLE_METRICS) <= set(METRICS)
    table = comparison_table({}, "case1", ("ltasmc",))
    assert "| approach convergence, 1 mm [s] | n/a (paper 0.6) |" in table
    assert "| max \\|F − F_d\\|, steady window 5–20 s [N] | n/a (paper 0.01) |" in table
    assert "| fraction of ticks saturated | n/a |" in table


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
