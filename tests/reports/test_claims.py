"""The claim table: consistent with the check kinds and the metrics, quoting the paper's values it uses, and
its verdicts on synthetic outcomes."""

from __future__ import annotations

import string

from drake_vsadmit.analysis.metrics import METRICS
from drake_vsadmit.config import Config, replace
from drake_vsadmit.reports.claims import CLAIMS
from drake_vsadmit.reports.published import PAPER_VALUES, paper_number
from drake_vsadmit.reports.results import verdicts
from drake_vsadmit.reports.verdicts import CHECK_KINDS, WithinPaper
from drake_vsadmit.running.paper_suite import PAPER_CONTROLLERS
from tests.reports.outcomes import outcome as _outcome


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


def test_a_run_too_short_for_the_windows_leaves_the_claims_not_evaluated():
    """`vsadmit paper --duration 0.5`: every claim whose metrics need a window the runs did not reach is "not
    evaluated", not "does not hold"."""
    from drake_vsadmit.analysis.metrics import uncovered_metrics  # noqa: PLC0415

    uncovered = uncovered_metrics(0.5, Config())
    runs = {run for claim in CLAIMS for check in claim.checks for run in check.runs()}
    outcomes = [_outcome(g, c, **{m: float("nan") for m in METRICS}, not_covered=uncovered) for g, c in runs]
    judged = 0
    for claim, v in zip(CLAIMS, verdicts(outcomes), strict=True):
        if all(check.metric in uncovered for check in claim.checks):
            assert v.verdict.startswith("not evaluated (") and "the run ends at 0.5 s" in v.verdict, v
            judged += 1
    assert judged >= len(CLAIMS) // 2
