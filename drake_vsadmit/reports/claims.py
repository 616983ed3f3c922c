"""The paper's claims (Section 5.4 and the abstract) as data: :data:`CLAIMS`.

Each claim is one :class:`~drake_vsadmit.reports.verdicts.Claim`: where the paper makes it, its text, the
paper's values it quotes (from :data:`~drake_vsadmit.reports.published.PAPER_VALUES`, the one home of the
paper's numbers), the comparisons that decide it (the check kinds of :mod:`drake_vsadmit.reports.verdicts`) and
the numbers shown as evidence; :func:`derived_values` gives the numbers of the evidence that come from the
configuration.  Adding a claim is adding an entry to :data:`CLAIMS`.
"""

from __future__ import annotations

from collections.abc import Mapping

from drake_vsadmit.analysis.metrics import FORCE_TOLERANCE_FRACTION, STEADY_WINDOW_S
from drake_vsadmit.config import Config, replace
from drake_vsadmit.reports import path_lag
from drake_vsadmit.reports.published import PAPER_ABSTRACT_IMPROVEMENT, paper_values
from drake_vsadmit.reports.verdicts import (
    HOLDS,
    Bound,
    Claim,
    FasterThan,
    Improvements,
    ImprovesBy,
    Listing,
    Ordered,
    RatioAbove,
    Rule,
    Run,
    SimilarWithin,
    Template,
    WithinPaper,
)
from drake_vsadmit.running.paper_suite import FORCE_COMMANDS_N, PAPER_CONTROLLERS, force_group


def _force_config(configs: Mapping[str, Config], force_N: float) -> Config:
    """The configuration of the Case 1 runs at ``force_N`` (the ``case1`` group at its own command)."""
    case1 = configs.get("case1") or Config()
    if force_N == case1.trajectory.force_N:
        return case1
    return configs.get(force_group(force_N)) or replace(case1, **{"trajectory.force_N": force_N})


#: The force commands of the path-following evidence, Case 1's own in the middle [N].
PATH_FORCES_N = tuple(sorted((*FORCE_COMMANDS_N, Config().trajectory.force_N)))


def derived_values(configs: Mapping[str, Config] | None = None) -> dict[str, float]:
    """Numbers of the evidence that come from the configuration, by name: the tolerance of the
    force-convergence metric [N] (Case 1's force command), the force time constant (1 + k_p)/k_j [s] of the
    literal admittance ρ = 1, with the gains of the ρ = 1 run, and the along-track errors the path-lag model
    predicts [m] (:mod:`~drake_vsadmit.reports.path_lag`) at each force command.  ``configs``: by run group
    (default: Config())."""
    configs = configs or {}
    case1 = configs.get("case1") or Config()
    admittance = (configs.get("case1_rho1") or Config()).admittance
    depth = path_lag.nominal_feature_depth_m(case1)
    out = {
        "force_tolerance_N": FORCE_TOLERANCE_FRACTION * case1.trajectory.force_N,
        "literal_force_time_constant_s": (1.0 + admittance.k_p) / admittance.k_j,
        "feature_depth_m": depth,
        "delay_lead_m": path_lag.delay_lead_m(case1),
    }
    for i, force_N in enumerate(PATH_FORCES_N):
        config = _force_config(configs, force_N)
        out[f"pvfc_depth_lag_{i}_m"] = path_lag.pvfc_depth_lag_m(config, depth)
        out[f"pvfc_along_track_{i}_m"] = path_lag.predicted_along_track_m(config, P, depth)
    return out


L, A, P, NOADM = "ltasmc", "asmc", "pvfc", "ltasmc-noadm"
STEADY_WINDOW_TEXT = f"{STEADY_WINDOW_S[0]:g}–{STEADY_WINDOW_S[1]:g} s"
#: What "seriously" and "significantly reduced" are taken to mean for chattering: a factor of 10.
CHATTER_RATIO = 10.0
TV, HF = "torque_total_variation_Nm_per_s", "torque_power_above_50Hz_Nm2"


def _force_run(i: int, controller: str) -> Run:
    force_N = PATH_FORCES_N[i]
    return ("case1", controller) if force_N == Config().trajectory.force_N else (force_group(force_N), controller)


_FORCES_TEXT = "/".join(f"{f:g}" for f in PATH_FORCES_N)
#: Why PVFC's tangential error is small in Case 1, and that it moves with the force command (path_lag's model).
PVFC_CANCELLATION = Template(
    "mean along-track error (+ ahead of p_d) at F_d = " + _FORCES_TEXT + " N: PVFC "
    + "/".join(f"{{pvfc_{i}}}" for i in range(len(PATH_FORCES_N))) + " m, predicted "
    + "/".join(f"{{pvfc_along_track_{i}_m:.2g}}" for i in range(len(PATH_FORCES_N)))
    + " m; LTASMC " + "/".join(f"{{ltasmc_{i}}}" for i in range(len(PATH_FORCES_N)))
    + " m, predicted {delay_lead_m:.2g} m at every force. Every controller tracks features one tick old and so "
    "leads by v·T_ctrl = {delay_lead_m:.2g} m; PVFC tracks the surface's features and presses δ = F_d/K_e past "
    "them, so its D-term brakes the faster-moving features of a camera δ nearer the plane (Z = {feature_depth_m:.3g}"
    " m): a lag (K_dv/K_pv)(δ/Z)·v of " + "/".join(f"{{pvfc_depth_lag_{i}_m:.2g}}" for i in range(len(PATH_FORCES_N)))
    + " m. PVFC's small error at Case 1's force is that lag cancelling the lead, not better path following: it "
    "moves with `trajectory.force_N`",
    tuple(
        (f"{c}_{i}", _force_run(i, c), "mean_along_track_error_m")
        for c in (P, L)
        for i in range(len(PATH_FORCES_N))
    ),
)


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
    check = ImprovesBy(metric, runs[0], runs[1:], PAPER_ABSTRACT_IMPROVEMENT)
    return Claim(
        f"abstract.{group}.{metric}",
        group,
        f"LTASMC improves {what} by {100 * PAPER_ABSTRACT_IMPROVEMENT:g} % over both baselines (abstract)",
        (check,),
        (Listing(metric, runs), Improvements(check))
        + ((PVFC_CANCELLATION,) if (group, metric) == ("case1", "rms_tangential_error_m") else ()),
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
        evidence=(
            Listing("max_tangential_error_m", _runs("case1"), "{name} max tangential {value} m"),
            PVFC_CANCELLATION,
        ),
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
            Bound("saturated_time_s", _runs("case2", L), bound=0.0, op=">"),
            FasterThan("convergence_time_s", ("case1", L), ("case2", L)),
        ),
        evidence=(
            Template(
                "saturated for {sat} s; convergence Case 2 {case2} s vs Case 1 {case1} s",
                (
                    ("sat", ("case2", L), "saturated_time_s"),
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
