"""How a claim of the paper is decided: the comparison kinds (one :class:`Check` subclass each, implemented
once), the evidence shown beside a verdict (:class:`Listing`, :class:`Template`, :class:`Improvements`), the
:class:`Claim` that holds them and :func:`evaluate`, which turns a claim and the metrics of the runs into a
:class:`Verdict`.  The claims themselves are data, in :mod:`drake_vsadmit.reports.claims`.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping
from dataclasses import KW_ONLY, dataclass
from typing import ClassVar

from drake_vsadmit.analysis.metrics import NOT_COVERED_KEY
from drake_vsadmit.analysis.statistics import Summary, improvement_interval, summarize
from drake_vsadmit.config import CONTROLLERS
from drake_vsadmit.reports.published import paper_number, paper_values

CONTROLLER_NAMES = {name: choice.label for name, choice in CONTROLLERS.items()}

#: A run group and a controller: the key of :func:`drake_vsadmit.running.paper_suite.group_metrics`.
Run = tuple[str, str]

HOLDS = "holds"
DOES_NOT_HOLD = "does not hold"


def metric_summary(groups: Mapping[Run, list[dict]], group: str, controller: str, key: str) -> Summary:
    """Mean and CI of metric ``key`` over the runs of (group, controller); missing values count as NaN."""
    runs = groups.get((group, controller), [])
    return summarize([r.get(key, math.nan) if r.get(key) is not None else math.nan for r in runs])


def summary_text(s: Summary, fmt: str = "{:.3g}") -> str:
    """Mean [CI], with the number of runs when there is more than one."""
    return s.text(fmt) + (f" (n={s.n})" if s.n > 1 else "")


@dataclass(frozen=True)
class RunData:
    """What the claims are evaluated on: the metrics by run, and numbers derived from the configuration
    (:func:`derived_values`) that the evidence quotes."""

    groups: Mapping[Run, list[dict]]
    derived: Mapping[str, float]

    def summary(self, run: Run, metric: str) -> Summary:
        return metric_summary(self.groups, run[0], run[1], metric)


# ----------------------------------------------------------------------------------------------------------
# The comparison kinds


def _less(a: Summary, b: Summary) -> str:
    """'yes' if a < b beyond the CIs, 'overlap' if only the means are ordered, 'no' otherwise."""
    if not (a.n and b.n and math.isfinite(a.mean) and math.isfinite(b.mean)):
        return "no"
    if a.high < b.low:
        return "yes"
    return "overlap" if a.mean < b.mean else "no"


def _order_verdict(pairs: list[tuple[Summary, Summary]]) -> str:
    """'holds' if a < b beyond the CIs for every pair, 'inconclusive' if only the means are ordered."""
    results = [_less(a, b) for a, b in pairs]
    if all(r == "yes" for r in results):
        return HOLDS
    if all(r in ("yes", "overlap") for r in results):
        return "inconclusive (means ordered, CIs overlap)"
    return DOES_NOT_HOLD


def _holds(ok: bool) -> str:
    return HOLDS if ok else DOES_NOT_HOLD


_OPS: dict[str, Callable[[float, float], bool]] = {
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
}


@dataclass(frozen=True)
class Check:
    """One comparison of a claim on one metric; each subclass is a comparison kind.  ``name`` (default: the
    kind) is how the claim's rules refer to it.  A missing run has a NaN mean, which compares false."""

    kind: ClassVar[str] = ""
    metric: str
    _: KW_ONLY
    name: str = ""

    @property
    def key(self) -> str:
        return self.name or self.kind

    def runs(self) -> tuple[Run, ...]:
        """The runs the comparison reads (of ``metric``)."""
        raise NotImplementedError

    def verdict(self, data: RunData, paper: Mapping[str, float]) -> str:
        """The result: holds, does not hold, or (some kinds) inconclusive; ``paper``: the claim's paper values."""
        raise NotImplementedError


@dataclass(frozen=True)
class Ordered(Check):
    """For every pair (a, b), a < b beyond the 95 % CIs; only the means ordered is inconclusive."""

    kind: ClassVar[str] = "ordered"
    pairs: tuple[tuple[Run, Run], ...]

    def runs(self) -> tuple[Run, ...]:
        return tuple(run for pair in self.pairs for run in pair)

    def verdict(self, data: RunData, paper: Mapping[str, float]) -> str:
        return _order_verdict([(data.summary(a, self.metric), data.summary(b, self.metric)) for a, b in self.pairs])


@dataclass(frozen=True)
class WithinPaper(Check):
    """Every run's mean ``op`` ``factor`` × the claim's paper value for its controller (``op`` "<=" or "<")."""

    kind: ClassVar[str] = "within_paper"
    among: tuple[Run, ...]
    factor: float = 1.0
    op: str = "<="

    def runs(self) -> tuple[Run, ...]:
        return self.among

    def verdict(self, data: RunData, paper: Mapping[str, float]) -> str:
        compare = _OPS[self.op]
        return _holds(all(compare(data.summary(r, self.metric).mean, self.factor * paper[r[1]]) for r in self.among))


@dataclass(frozen=True)
class Bound(Check):
    """Every run's mean ``op`` ``bound`` (below a bound with "<" or "<=", above one with ">" or ">=")."""

    kind: ClassVar[str] = "bound"
    among: tuple[Run, ...]
    bound: float
    op: str = "<="

    def runs(self) -> tuple[Run, ...]:
        return self.among

    def verdict(self, data: RunData, paper: Mapping[str, float]) -> str:
        compare = _OPS[self.op]
        return _holds(all(compare(data.summary(r, self.metric).mean, self.bound) for r in self.among))


@dataclass(frozen=True)
class RatioAbove(Check):
    """mean(a) > ``ratio`` × mean(b)."""

    kind: ClassVar[str] = "ratio_above"
    a: Run
    b: Run
    ratio: float

    def runs(self) -> tuple[Run, ...]:
        return (self.a, self.b)

    def verdict(self, data: RunData, paper: Mapping[str, float]) -> str:
        return _holds(data.summary(self.a, self.metric).mean > self.ratio * data.summary(self.b, self.metric).mean)


@dataclass(frozen=True)
class FasterThan(Check):
    """mean(a) < mean(b) (a time metric: a is faster); ``or_equal``: mean(a) ≤ mean(b)."""

    kind: ClassVar[str] = "faster_than"
    a: Run
    b: Run
    or_equal: bool = False

    def runs(self) -> tuple[Run, ...]:
        return (self.a, self.b)

    def verdict(self, data: RunData, paper: Mapping[str, float]) -> str:
        compare = operator.le if self.or_equal else operator.lt
        return _holds(compare(data.summary(self.a, self.metric).mean, data.summary(self.b, self.metric).mean))


@dataclass(frozen=True)
class SimilarWithin(Check):
    """|mean(a) − mean(b)| ≤ ``tolerance`` × mean(b) (b's mean taken as at least 1e-9)."""

    kind: ClassVar[str] = "similar_within"
    a: Run
    b: Run
    tolerance: float

    def runs(self) -> tuple[Run, ...]:
        return (self.a, self.b)

    def verdict(self, data: RunData, paper: Mapping[str, float]) -> str:
        a, b = data.summary(self.a, self.metric).mean, data.summary(self.b, self.metric).mean
        return _holds(abs(a - b) <= self.tolerance * max(b, 1e-9))


@dataclass(frozen=True)
class ImprovesBy(Check):
    """a improves on every b of ``over`` by at least ``fraction``, judged on the 95 % CI of the improvement
    itself, I = 1 − ā/b̄ (:func:`~drake_vsadmit.analysis.statistics.improvement_interval`): holds when every
    interval lies at or above the fraction; does not hold when one lies below it; "consistent" when the
    intervals span it (the data neither confirm nor refute the claimed size)."""

    kind: ClassVar[str] = "improves_by"
    a: Run
    over: tuple[Run, ...]
    fraction: float

    def runs(self) -> tuple[Run, ...]:
        return (self.a, *self.over)

    def improvements(self, data: RunData) -> list[Summary]:
        a = data.summary(self.a, self.metric).values
        return [improvement_interval(a, data.summary(b, self.metric).values) for b in self.over]

    def verdict(self, data: RunData, paper: Mapping[str, float]) -> str:
        gains = self.improvements(data)
        if not all(g.n for g in gains):
            return DOES_NOT_HOLD
        if all(g.low >= self.fraction for g in gains):
            return HOLDS
        if any(g.high < self.fraction for g in gains):
            return DOES_NOT_HOLD
        spans = ", ".join(
            f"{CONTROLLER_NAMES[b[1]]} {100 * g.mean:.0f} % [{100 * g.low:.0f}, {100 * g.high:.0f}]"
            for b, g in zip(self.over, gains, strict=True)
        )
        return f"consistent (the 95 % CI of the improvement spans {100 * self.fraction:g} %: over {spans})"


#: The comparison kinds, by name.
CHECK_KINDS: dict[str, type[Check]] = {
    k.kind: k for k in (Ordered, WithinPaper, Bound, RatioAbove, FasterThan, SimilarWithin, ImprovesBy)
}


# ----------------------------------------------------------------------------------------------------------
# The evidence: our numbers, as text


@dataclass(frozen=True)
class Listing:
    """``item`` for each run, joined by "; ", then ``suffix``.  In ``item``, {name} is the controller's name and
    {value} our mean [CI]; ``suffix`` may quote :func:`derived_values` by name."""

    metric: str
    among: tuple[Run, ...]
    item: str = "{name} {value}"
    suffix: str = ""

    def reads(self) -> tuple[tuple[Run, str], ...]:
        return tuple((run, self.metric) for run in self.among)

    def render(self, data: RunData) -> str:
        items = (
            self.item.format(name=CONTROLLER_NAMES[c], value=summary_text(data.summary((g, c), self.metric)))
            for g, c in self.among
        )
        return "; ".join(items) + self.suffix.format(**data.derived)


@dataclass(frozen=True)
class Template:
    """``text`` with placeholders: each of ``values`` (placeholder, run, metric) is our mean [CI] of that
    metric; any other placeholder is one of :func:`derived_values`."""

    text: str
    values: tuple[tuple[str, Run, str], ...] = ()

    def reads(self) -> tuple[tuple[Run, str], ...]:
        return tuple((run, metric) for _, run, metric in self.values)

    def render(self, data: RunData) -> str:
        shown = {p: summary_text(data.summary(run, metric)) for p, run, metric in self.values}
        return self.text.format(**data.derived, **shown)


@dataclass(frozen=True)
class Improvements:
    """The improvement 1 − ā/b̄ of ``check.a`` over each run of ``check.over``, with its 95 % CI, in percent."""

    check: ImprovesBy

    def reads(self) -> tuple[tuple[Run, str], ...]:
        return tuple((run, self.check.metric) for run in self.check.runs())

    def render(self, data: RunData) -> str:
        items = []
        for (_, c), g in zip(self.check.over, self.check.improvements(data), strict=True):
            if not g.n:
                value = "n/a"
            elif g.n == 1:
                value = f"{100 * g.mean:.0f} %"
            else:
                value = f"{100 * g.mean:.0f} % [{100 * g.low:.0f}, {100 * g.high:.0f}]"
            items.append(f"over {CONTROLLER_NAMES[c]} {value}")
        return "improvement " + "; ".join(items)


#: A part of a claim's evidence: every kind has ``reads()`` and ``render(data)``.
Evidence = Listing | Template | Improvements


# ----------------------------------------------------------------------------------------------------------
# Claims and verdicts


@dataclass(frozen=True)
class Rule:
    """The verdict ``verdict`` when every check named in ``needs`` holds."""

    needs: tuple[str, ...]
    verdict: str


@dataclass(frozen=True)
class Claim:
    """One claim of the paper.

    ``text`` may quote the paper's values as {ltasmc}, {asmc}, {pvfc}: those of ``paper`` = (case, metric) in
    :data:`PAPER_VALUES`, which are also what :class:`WithinPaper` checks compare with.  The verdict: the first
    of ``rules`` whose checks all hold, else ``otherwise`` (the checks' results fill {name} placeholders);
    without rules, "holds" if every check holds, else the first check's result that is not "holds".
    """

    id: str
    where: str
    text: str
    checks: tuple[Check, ...]
    evidence: tuple[Evidence, ...]
    paper: tuple[str, str] | None = None
    rules: tuple[Rule, ...] = ()
    otherwise: str = DOES_NOT_HOLD

    @property
    def paper_values(self) -> dict[str, float]:
        """The paper's values the claim quotes, by controller."""
        return paper_values(*self.paper) if self.paper else {}

    @property
    def statement(self) -> str:
        """The claim's text with the paper's values filled in."""
        return self.text.format(**{c: paper_number(v) for c, v in self.paper_values.items()})

    def check_reads(self) -> tuple[tuple[Run, str], ...]:
        """The (run, metric) values the verdict depends on."""
        return tuple((run, check.metric) for check in self.checks for run in check.runs())

    def evidence_reads(self) -> tuple[tuple[Run, str], ...]:
        """The (run, metric) values the evidence shows."""
        return tuple(read for part in self.evidence for read in part.reads())

    @property
    def metrics(self) -> tuple[str, ...]:
        """Every metric key the claim reads."""
        return tuple(dict.fromkeys(m for _, m in self.check_reads() + self.evidence_reads()))

    @property
    def groups(self) -> tuple[str, ...]:
        """Every run group the claim reads."""
        return tuple(dict.fromkeys(run[0] for run, _ in self.check_reads() + self.evidence_reads()))


@dataclass
class Verdict:
    """The verdict on one claim: the claim as stated, where the paper makes it, the verdict, our numbers."""

    claim: str
    where: str
    verdict: str
    evidence: str
    claim_id: str = ""


def combine(claim: Claim, results: Mapping[str, str]) -> str:
    """The claim's verdict from its checks' results, by check name (see :class:`Claim`)."""
    if not claim.rules:
        return next((r for r in results.values() if r != HOLDS), HOLDS)
    for rule in claim.rules:
        if all(results[name] == HOLDS for name in rule.needs):
            return rule.verdict
    return claim.otherwise.format(**results)


def not_simulated(claim: Claim, data: RunData) -> tuple[str, str]:
    """Why the claim cannot be judged on ``data``, as (a run that does not cover the window of a check's metric,
    a run a check reads that is missing or failed); empty strings if it can.  Not covered is what
    ``metrics.json["not_covered"]`` records (e.g. a run of 0.5 s and a metric of the steady window 10-20 s): such
    a metric is NaN like a time that never converged, and only this record tells the two apart."""
    missing = ""
    for check in claim.checks:
        for group, controller in check.runs():
            runs = data.groups.get((group, controller), [])
            if not runs:
                missing = missing or f"no finished run of {group} / {controller}"
            for metrics in runs:
                reason = (metrics.get(NOT_COVERED_KEY) or {}).get(check.metric)
                if reason:
                    return f"{check.metric} of {group} / {controller}: {reason}", missing
    return "", missing


def evaluate(claim: Claim, data: RunData) -> Verdict:
    """The verdict on one claim, with our numbers as evidence; "not evaluated" when a run the claim needs is
    missing, failed, or does not cover the window of its metric (:func:`not_simulated`), or when a number the
    evidence shows is missing."""
    results = {check.key: check.verdict(data, claim.paper_values) for check in claim.checks}
    verdict = combine(claim, results)
    evidence = "; ".join(part.render(data) for part in claim.evidence)
    uncovered, missing = not_simulated(claim, data)
    if uncovered:
        verdict = f"not evaluated ({uncovered})"
    elif "n/a" in evidence:
        verdict = f"not evaluated (missing data: {evidence.count('n/a')} value(s) n/a)"
    elif missing:
        verdict = f"not evaluated ({missing})"
    return Verdict(claim.statement, claim.where, verdict, evidence, claim.id)
