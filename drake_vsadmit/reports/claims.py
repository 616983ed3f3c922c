"""The paper's claims (Section 5.4 and the abstract) as data, and the comparisons that decide their verdicts.

Each claim is one :class:`Claim` of :data:`CLAIMS`: where the paper makes it, its text, the paper's values it
quotes (from :data:`PAPER_VALUES`, the one home of the paper's numbers), the comparisons that decide it (one
:class:`Check` subclass per comparison kind, each implemented once) and the numbers shown as evidence.
:func:`evaluate` turns a claim and the metrics of the runs into a :class:`Verdict`.  Adding a claim is adding
an entry to :data:`CLAIMS`.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping
from dataclasses import KW_ONLY, dataclass
from typing import ClassVar

import numpy as np

from drake_vsadmit.analysis.metrics import FORCE_TOLERANCE_FRACTION, STEADY_WINDOW_S
from drake_vsadmit.analysis.statistics import Summary, summarize
from drake_vsadmit.config import CONTROLLERS, Config
from drake_vsadmit.running.paper_suite import PAPER_CONTROLLERS

#: The paper's reported values, by (case, controller) -> metric -> value (Section 5.4).
PAPER_VALUES: dict[tuple[str, str], dict[str, float]] = {
    ("case1", "ltasmc"): {
        "convergence_time_s": 0.6,
        "max_force_error_N": 0.01,
        "force_convergence_time_s": 0.5,
        "max_tangential_error_m": 1e-4,
    },
    ("case1", "asmc"): {
        "convergence_time_s": 0.6,
        "max_force_error_N": 0.017,
        "force_convergence_time_s": 1.0,
        "max_tangential_error_m": 1e-4,
    },
    ("case1", "pvfc"): {
        "convergence_time_s": 0.8,
        "max_force_error_N": 0.025,
        "force_convergence_time_s": 0.5,
        "max_tangential_error_m": 1e-4,
    },
    ("case3", "ltasmc"): {"convergence_time_s": 0.7, "max_force_error_N": 0.1},
    ("case3", "asmc"): {"convergence_time_s": 0.8, "max_force_error_N": 0.2},
    ("case3", "pvfc"): {"convergence_time_s": 0.9, "max_force_error_N": 0.5},
}
#: The abstract's one number: LTASMC improves path following and force precision by 50 % over the baselines.
PAPER_ABSTRACT_IMPROVEMENT = 0.5

CONTROLLER_NAMES = {name: choice.label for name, choice in CONTROLLERS.items()}

#: A run group and a controller: the key of :func:`drake_vsadmit.running.paper_suite.group_metrics`.
Run = tuple[str, str]

HOLDS = "holds"
DOES_NOT_HOLD = "does not hold"


def paper_values(case: str, metric: str) -> dict[str, float]:
    """The paper's value of ``metric`` in ``case``, by controller (the controllers it gives one for)."""
    return {c: v[metric] for (k, c), v in PAPER_VALUES.items() if k == case and metric in v}


def paper_number(x: float) -> str:
    """A paper's value as the paper prints it: 0.6, 0.017, 1, 1e-4."""
    if x != 0 and abs(x) < 1e-3:
        return np.format_float_scientific(x, trim="-", exp_digits=1)
    return f"{x:g}"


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


def derived_values(configs: Mapping[str, Config] | None = None) -> dict[str, float]:
    """Numbers of the evidence that come from the configuration, by name: the tolerance of the
    force-convergence metric [N] (Case 1's force command) and the force time constant (1 + k_p)/k_j [s] of the
    literal admittance ρ = 1, with the gains of the ρ = 1 run.  ``configs``: by run group (default: Config())."""
    configs = configs or {}
    case1 = configs.get("case1") or Config()
    admittance = (configs.get("case1_rho1") or Config()).admittance
    return {
        "force_tolerance_N": FORCE_TOLERANCE_FRACTION * case1.trajectory.force_N,
        "literal_force_time_constant_s": (1.0 + admittance.k_p) / admittance.k_j,
    }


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
    """a is below (1 − ``fraction``) × b for every b of ``over``: beyond the CIs (a.high ≤ (1 − f) b.low) holds;
    only in the means is inconclusive."""

    kind: ClassVar[str] = "improves_by"
    a: Run
    over: tuple[Run, ...]
    fraction: float

    def runs(self) -> tuple[Run, ...]:
        return (self.a, *self.over)

    def verdict(self, data: RunData, paper: Mapping[str, float]) -> str:
        a = data.summary(self.a, self.metric)
        others = [data.summary(b, self.metric) for b in self.over]
        keep = 1.0 - self.fraction
        if all(a.n and b.n and a.high <= keep * b.low for b in others):
            return HOLDS
        if all(a.n and b.n and a.mean <= keep * b.mean for b in others):
            return "inconclusive (means only)"
        return DOES_NOT_HOLD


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


#: A part of a claim's evidence: both kinds have ``reads()`` and ``render(data)``.
Evidence = Listing | Template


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


def evaluate(claim: Claim, data: RunData) -> Verdict:
    """The verdict on one claim, with our numbers as evidence; "not evaluated" when a number the evidence
    shows is missing (a run the claim needs is missing, failed, or is too short for the metric)."""
    results = {check.key: check.verdict(data, claim.paper_values) for check in claim.checks}
    verdict = combine(claim, results)
    evidence = "; ".join(part.render(data) for part in claim.evidence)
    if "n/a" in evidence:
        verdict = f"not evaluated (missing data: {evidence.count('n/a')} value(s) n/a)"
    return Verdict(claim.statement, claim.where, verdict, evidence, claim.id)


# ----------------------------------------------------------------------------------------------------------
# The table

L, A, P, NOADM = "ltasmc", "asmc", "pvfc", "ltasmc-noadm"
STEADY_WINDOW_TEXT = f"{STEADY_WINDOW_S[0]:g}–{STEADY_WINDOW_S[1]:g} s"
#: What "seriously" and "significantly reduced" are taken to mean for chattering: a factor of 10.
CHATTER_RATIO = 10.0
TV, HF = "torque_total_variation_Nm_per_s", "torque_power_above_50Hz_Nm2"


def _runs(group: str, *controllers: str) -> tuple[Run, ...]:
    """(group, c) for each controller (default: the paper's three)."""
    return tuple((group, c) for c in controllers or PAPER_CONTROLLERS)


def _case2_axis_claim(axis: str) -> Claim:
    metric, adm, noadm = f"convergence_time_{axis}_s", ("case2", L), ("case2", NOADM)
    if axis == "z":
        text, check = "With and without the ADM the convergence is similar", SimilarWithin(metric, adm, noadm, 0.1)
    else:
        text, check = "With the ADM the error converges faster than without", FasterThan(metric, adm, noadm)
    evidence = Template(
        f"1 mm settling of |e_{axis}|: with ADM {{adm}} s, without {{noadm}} s",
        (("adm", adm, metric), ("noadm", noadm, metric)),
    )
    return Claim(f"case2.adm_{axis}", "Case 2", f"{text} ({axis}-axis)", (check,), (evidence,))


def _abstract_claim(group: str, metric: str, what: str) -> Claim:
    runs = _runs(group)
    return Claim(
        f"abstract.{group}.{metric}",
        group,
        f"LTASMC improves {what} by {100 * PAPER_ABSTRACT_IMPROVEMENT:g} % over both baselines (abstract)",
        (ImprovesBy(metric, runs[0], runs[1:], PAPER_ABSTRACT_IMPROVEMENT),),
        (Listing(metric, runs),),
    )


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "case1.approach_time",
        "Case 1",
        "Position errors of LTASMC and ASMC converge within {ltasmc} s, PVFC within {pvfc} s (slower)",
        paper=("case1", "convergence_time_s"),
        checks=(
            WithinPaper("convergence_time_s", _runs("case1"), name="times"),
            Ordered("convergence_time_s", ((("case1", L), ("case1", P)), (("case1", A), ("case1", P))), name="order"),
            WithinPaper("convergence_time_10mm_s", _runs("case1"), factor=1.1, name="times_10mm"),
        ),
        rules=(
            Rule(("times", "order"), HOLDS),
            Rule(
                ("order", "times_10mm"),
                "holds in the ordering; the times hold only under a 1 cm criterion (within 10 %)",
            ),
            Rule(("order",), "holds only in the ordering (PVFC slowest), not in the times"),
        ),
        evidence=(
            Listing("convergence_time_s", _runs("case1"), "{name} {value} s", " (1 mm criterion)"),
            Listing("convergence_time_10mm_s", _runs("case1"), "{name} {value} s", " (1 cm)"),
        ),
    ),
    Claim(
        "case1.force_time",
        "Case 1",
        "After the force command, PVFC and LTASMC converge in about {pvfc} s, ASMC in about {asmc} s",
        paper=("case1", "force_convergence_time_s"),
        checks=(
            WithinPaper("force_convergence_time_s", _runs("case1", L, P), factor=1.2),
            FasterThan("force_convergence_time_s", ("case1", L), ("case1", A), or_equal=True),
        ),
        evidence=(
            Listing(
                "force_convergence_time_s", _runs("case1"), "{name} {value} s", " (|F − F_d| < {force_tolerance_N:g} N)"
            ),
        ),
    ),
    Claim(
        "case1_rho1.force_time",
        "Case 1, reading ρ = 1",
        "Force convergence of about {ltasmc}–{asmc} s under the paper's literal admittance (ρ = 1)",
        paper=("case1", "force_convergence_time_s"),
        checks=(
            Bound(
                "force_convergence_time_s",
                _runs("case1_rho1", L),
                bound=max(paper_values("case1", "force_convergence_time_s").values()),
            ),
        ),
        evidence=(
            Template(
                f"ρ = 1: settling to {100 * FORCE_TOLERANCE_FRACTION:g} % {{settling}} (s), |F − F_d| still "
                "{final} N at the end of the run; fully literal (ρ = 1, D_e, B_e): {literal} N at the end; "
                "predicted time constant (1 + k_p)/k_j = {literal_force_time_constant_s:.2f} s",
                (
                    ("settling", ("case1_rho1", L), "force_convergence_time_s"),
                    ("final", ("case1_rho1", L), "final_force_error_N"),
                    ("literal", ("case1_literal", L), "final_force_error_N"),
                ),
            ),
        ),
    ),
    Claim(
        "case1.max_force_error",
        "Case 1",
        "Maximal force errors LTASMC {ltasmc} N < ASMC {asmc} N < PVFC {pvfc} N",
        paper=("case1", "max_force_error_N"),
        checks=(Ordered("max_force_error_N", ((("case1", L), ("case1", A)), (("case1", A), ("case1", P)))),),
        evidence=(
            Listing("max_force_error_N", _runs("case1"), "{name} {value} N", f" (max over {STEADY_WINDOW_TEXT})"),
        ),
    ),
    Claim(
        "case1.tangential_error",
        "Case 1",
        "Position errors of the three controllers within {ltasmc} m",
        paper=("case1", "max_tangential_error_m"),
        checks=(WithinPaper("max_tangential_error_m", _runs("case1"), op="<"),),
        rules=(
            Rule(("within_paper",), "holds (tangential error; the normal error is the commanded ~1 mm penetration)"),
        ),
        evidence=(Listing("max_tangential_error_m", _runs("case1"), "{name} max tangential {value} m"),),
    ),
    Claim(
        "case1.chattering",
        "Case 1",
        "ASMC chatters seriously; LTASMC's chattering is significantly reduced",
        checks=(
            RatioAbove(TV, ("case1", A), ("case1", L), CHATTER_RATIO, name="tv"),
            RatioAbove(HF, ("case1", A), ("case1", L), CHATTER_RATIO, name="hf"),
            RatioAbove(TV, ("case1_asmc_static", A), ("case1", L), CHATTER_RATIO, name="static"),
        ),
        rules=(
            Rule(("tv", "hf", "static"), HOLDS),
            Rule(("tv", "hf"), "holds only under the reading k̇ = a|r| (not the literal k = a|r|)"),
        ),
        evidence=(
            Template(
                "torque TV: LTASMC {tv_lt}, ASMC (k̇ = a|r|) {tv_asmc}, ASMC static {tv_static} Nm/s; "
                "power above 50 Hz: LTASMC {hf_lt}, ASMC {hf_asmc} Nm²",
                (
                    ("tv_lt", ("case1", L), TV),
                    ("tv_asmc", ("case1", A), TV),
                    ("tv_static", ("case1_asmc_static", A), TV),
                    ("hf_lt", ("case1", L), HF),
                    ("hf_asmc", ("case1", A), HF),
                ),
            ),
        ),
    ),
    *(_case2_axis_claim(axis) for axis in "xyz"),
    Claim(
        "case2.saturation",
        "Case 2",
        "Torques are bounded by the saturation and convergence is slower than in Case 1",
        checks=(
            Bound("saturated_fraction", _runs("case2", L), bound=0.0, op=">"),
            FasterThan("convergence_time_s", ("case1", L), ("case2", L)),
        ),
        evidence=(
            Template(
                "saturated fraction of ticks {sat}; convergence Case 2 {case2} s vs Case 1 {case1} s",
                (
                    ("sat", ("case2", L), "saturated_fraction"),
                    ("case2", ("case2", L), "convergence_time_s"),
                    ("case1", ("case1", L), "convergence_time_s"),
                ),
            ),
        ),
    ),
    Claim(
        "case3.approach_time",
        "Case 3",
        "Convergence times LTASMC {ltasmc} s < ASMC {asmc} s < PVFC {pvfc} s",
        paper=("case3", "convergence_time_s"),
        checks=(
            WithinPaper("convergence_time_s", _runs("case3"), name="times"),
            Ordered("convergence_time_s", ((("case3", L), ("case3", A)), (("case3", A), ("case3", P))), name="order"),
        ),
        rules=(Rule(("times", "order"), HOLDS),),
        otherwise="times do not hold; ordering {order}",
        evidence=(Listing("convergence_time_s", _runs("case3"), "{name} {value} s"),),
    ),
    Claim(
        "case3.chattering_tv",
        "Case 3",
        "LTASMC has the smallest chattering (torque total variation)",
        checks=(Ordered(TV, ((("case3", L), ("case3", A)), (("case3", L), ("case3", P)))),),
        evidence=(Listing(TV, _runs("case3"), "{name} {value} Nm/s"),),
    ),
    Claim(
        "case3.chattering_hf",
        "Case 3",
        "LTASMC has the smallest chattering (torque power above 50 Hz)",
        checks=(Ordered(HF, ((("case3", L), ("case3", A)), (("case3", L), ("case3", P)))),),
        evidence=(Listing(HF, _runs("case3"), "{name} {value} Nm²"),),
    ),
    Claim(
        "case3.max_force_error",
        "Case 3",
        "Maximal force errors LTASMC {ltasmc} N (smallest) < ASMC {asmc} N < PVFC {pvfc} N",
        paper=("case3", "max_force_error_N"),
        checks=(Ordered("max_force_error_N", ((("case3", L), ("case3", A)), (("case3", L), ("case3", P)))),),
        evidence=(Listing("max_force_error_N", _runs("case3"), "{name} {value} N"),),
    ),
    *(
        _abstract_claim(group, metric, what)
        for group in ("case1", "case3", "case1_noise")
        for metric, what in (
            ("rms_tangential_error_m", "path following (rms tangential error)"),
            ("rms_force_error_N", "force precision (rms force error)"),
        )
    ),
)
