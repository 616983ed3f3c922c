"""The verdict logic: each comparison kind on synthetic outcomes that make it hold and not hold, and the rules
that combine a claim's checks."""

from __future__ import annotations

import math

from drake_vsadmit.analysis.statistics import summarize
from drake_vsadmit.reports.verdicts import (
    CHECK_KINDS,
    HOLDS,
    Bound,
    Check,
    Claim,
    FasterThan,
    ImprovesBy,
    Ordered,
    RatioAbove,
    Rule,
    RunData,
    SimilarWithin,
    WithinPaper,
    _less,
    _order_verdict,
    combine,
    evaluate,
)
from drake_vsadmit.running.paper_suite import group_metrics
from tests.reports.outcomes import outcome as _outcome

INCONCLUSIVE = "inconclusive (means ordered, CIs overlap)"


def test_ordering_needs_separated_intervals():
    a, b = summarize([1.0, 1.1, 0.9]), summarize([2.0, 2.1, 1.9])
    assert _less(a, b) == "yes" and _less(b, a) == "no"
    wide = summarize([0.0, 3.0, 1.5])
    assert _less(a, wide) == "overlap"
    assert _order_verdict([(a, b)]) == "holds"
    assert _order_verdict([(a, wide)]).startswith("inconclusive")
    assert _order_verdict([(b, a)]) == "does not hold"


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
    # Mean 0.7: an improvement of 65 % over ASMC, but the spread of three runs puts its CI across 50 %.
    spanning = _verdict(check, (*G_L, [0.0, 1.5, 0.6]), *base)
    assert spanning.startswith("consistent (the 95 % CI of the improvement spans 50 %: over ASMC 65 % [")
    assert _verdict(check, (*G_L, [1.5, 1.6, 1.4]), *base) == "does not hold"
    assert _verdict(check, (*G_L, [0.5]), base[0]) == "does not hold"  # PVFC missing


def test_every_kind_is_tested_and_registered():
    tested = {Ordered, WithinPaper, Bound, RatioAbove, FasterThan, SimilarWithin, ImprovesBy}
    assert set(CHECK_KINDS.values()) == tested
    assert all(CHECK_KINDS[k.kind] is k for k in tested)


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


def test_a_window_the_run_did_not_simulate_is_not_evaluated():
    """A metric NaN because its window was not simulated is not a NaN that never converged: not evaluated."""
    claim = Claim("x", "Case 1", "claim", (Bound("m", (G_L,), 1.0),), ())
    short = {"m": math.nan, "not_covered": {"m": "the run ends at 0.5 s, before the steady window starts at 10 s"}}
    verdict = evaluate(claim, RunData(group_metrics([_outcome(*G_L, **short)]), {}))
    assert verdict.verdict == "not evaluated (m of g / ltasmc: the run ends at 0.5 s, before the steady window " \
        "starts at 10 s)"
    never = evaluate(claim, RunData(group_metrics([_outcome(*G_L, m=math.nan)]), {}))  # covered, never reached
    assert never.verdict == "does not hold"
    missing = evaluate(claim, RunData({}, {}))
    assert missing.verdict == "not evaluated (no finished run of g / ltasmc)"
