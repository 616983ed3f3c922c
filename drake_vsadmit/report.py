"""The paper's numbers and claims (Section 5.4, abstract), our numbers next to them, and a verdict on each.

``write_results`` renders ``docs/results.md`` from the outcomes of ``vsadmit paper``; the file is generated,
never edited by hand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_vsadmit.cli import md_cell
from drake_vsadmit.experiments import RunOutcome, Summary, group_metrics, summarize

#: The paper's reported values, by (case, controller) -> metric -> value (Section 5.4).
PAPER_VALUES: dict[tuple[str, str], dict[str, float]] = {
    ("case1", "ltasmc"): {"convergence_time_s": 0.6, "max_force_error_N": 0.01, "force_convergence_time_s": 0.5,
                          "max_tangential_error_m": 1e-4},
    ("case1", "asmc"): {"convergence_time_s": 0.6, "max_force_error_N": 0.017, "force_convergence_time_s": 1.0,
                        "max_tangential_error_m": 1e-4},
    ("case1", "pvfc"): {"convergence_time_s": 0.8, "max_force_error_N": 0.025, "force_convergence_time_s": 0.5,
                        "max_tangential_error_m": 1e-4},
    ("case3", "ltasmc"): {"convergence_time_s": 0.7, "max_force_error_N": 0.1},
    ("case3", "asmc"): {"convergence_time_s": 0.8, "max_force_error_N": 0.2},
    ("case3", "pvfc"): {"convergence_time_s": 0.9, "max_force_error_N": 0.5},
}  # fmt: skip

#: Metrics shown in the comparison tables: key, label, format.
TABLE_METRICS = (
    ("convergence_time_s", "approach convergence, 1 mm [s]", "{:.3f}"),
    ("convergence_time_10mm_s", "approach convergence, 10 mm [s]", "{:.3f}"),
    ("image_convergence_time_s", "image convergence, 1 px [s]", "{:.3f}"),
    ("force_convergence_time_s", "force convergence after 3 s, 5 % [s]", "{:.3f}"),
    ("max_force_error_N", "max |F − F_d|, 5–20 s [N]", "{:.3g}"),
    ("rms_force_error_N", "rms F − F_d, 5–20 s [N]", "{:.3g}"),
    ("max_tangential_error_m", "max tangential error, 5–20 s [m]", "{:.3g}"),
    ("rms_tangential_error_m", "rms tangential error, 5–20 s [m]", "{:.3g}"),
    ("max_error_vs_reference_m", "max ‖p − p_r‖, 5–20 s [m]", "{:.3g}"),
    ("torque_total_variation_Nm_per_s", "torque total variation [Nm/s]", "{:.3g}"),
    ("torque_power_above_50Hz_Nm2", "torque power above 50 Hz [Nm²]", "{:.3g}"),
    ("max_abs_torque_Nm", "max |τ| commanded [Nm]", "{:.3g}"),
    ("saturated_fraction", "fraction of ticks saturated", "{:.3f}"),
    ("joint_limit_margin_rad", "smallest distance to a joint limit [rad]", "{:.3f}"),
)

CONTROLLER_NAMES = {"ltasmc": "LTASMC", "ltasmc-noadm": "LTASMC w/o ADM", "asmc": "ASMC", "pvfc": "PVFC"}


def metric_summary(groups: dict, group: str, controller: str, key: str) -> Summary:
    runs = groups.get((group, controller), [])
    return summarize([r.get(key, math.nan) if r.get(key) is not None else math.nan for r in runs])


def comparison_table(groups: dict, group: str, controllers: tuple[str, ...], case: str | None = None) -> str:
    """Markdown: one row per metric, per controller our mean [95 % CI] (paper value, ratio ours/paper)."""
    case = case or group
    header = "| metric | " + " | ".join(CONTROLLER_NAMES.get(c, c) for c in controllers) + " |"
    lines = [header, "|---|" + "---|" * len(controllers)]
    for key, label, fmt in TABLE_METRICS:
        cells = []
        for c in controllers:
            s = metric_summary(groups, group, c, key)
            cell = s.text(fmt)
            paper = PAPER_VALUES.get((case, c), {}).get(key)
            if paper is not None:
                ratio = f", ×{s.mean / paper:.2g}" if s.n and math.isfinite(s.mean) else ""
                cell += f" (paper {paper:g}{ratio})"
            cells.append(cell)
        lines.append(f"| {md_cell(label)} | " + " | ".join(md_cell(c) for c in cells) + " |")
    n = [len(groups.get((group, c), [])) for c in controllers]
    lines.append("| runs (seeds) | " + " | ".join(str(k) for k in n) + " |")
    return "\n".join(lines) + "\n"


@dataclass
class Verdict:
    claim: str
    where: str
    verdict: str
    evidence: str


def _s(groups: dict, group: str, c: str, key: str) -> Summary:
    return metric_summary(groups, group, c, key)


def _fmt(s: Summary, fmt: str = "{:.3g}") -> str:
    return s.text(fmt) + (f" (n={s.n})" if s.n > 1 else "")


def _less(a: Summary, b: Summary) -> str:
    """'yes' if a < b beyond the CIs, 'overlap' if only the means are ordered, 'no' otherwise."""
    if not (a.n and b.n and math.isfinite(a.mean) and math.isfinite(b.mean)):
        return "no"
    if a.high < b.low:
        return "yes"
    return "overlap" if a.mean < b.mean else "no"


def _order_verdict(pairs: list[tuple[Summary, Summary]]) -> str:
    results = [_less(a, b) for a, b in pairs]
    if all(r == "yes" for r in results):
        return "holds"
    if all(r in ("yes", "overlap") for r in results):
        return "inconclusive (means ordered, CIs overlap)"
    return "does not hold"


def verdicts(outcomes: list[RunOutcome]) -> list[Verdict]:
    """One verdict per claim of Section 5.4 and the abstract, with our numbers."""
    g = group_metrics(outcomes)
    out: list[Verdict] = []
    L, A, P = "ltasmc", "asmc", "pvfc"

    def add(claim: str, where: str, verdict: str, evidence: str) -> None:
        if "n/a" in evidence:  # a run this claim needs is missing, failed, or too short for the metric
            verdict = "not evaluated (missing data: " + evidence.count("n/a").__str__() + " value(s) n/a)"
        out.append(Verdict(claim, where, verdict, evidence))

    # Case 1
    conv = {c: _s(g, "case1", c, "convergence_time_s") for c in (L, A, P)}
    ok = conv[L].mean <= 0.6 and conv[A].mean <= 0.6 and conv[P].mean <= 0.8
    order = _less(conv[L], conv[P]) == "yes" and _less(conv[A], conv[P]) == "yes"
    c10 = {c: _s(g, "case1", c, "convergence_time_10mm_s") for c in (L, A, P)}
    near10 = all(c10[c].n and c10[c].mean <= 1.1 * t for c, t in ((L, 0.6), (A, 0.6), (P, 0.8)))
    if ok and order:
        v = "holds"
    elif order:
        v = (
            "holds in the ordering; the times hold only under a 1 cm criterion (within 10 %)"
            if near10
            else "holds only in the ordering (PVFC slowest), not in the times"
        )
    else:
        v = "does not hold"
    add("Position errors of LTASMC and ASMC converge within 0.6 s, PVFC within 0.8 s (slower)", "Case 1", v,
        "; ".join(f"{CONTROLLER_NAMES[c]} {_fmt(conv[c])} s" for c in (L, A, P)) + " (1 mm criterion); "
        + "; ".join(f"{CONTROLLER_NAMES[c]} {_fmt(c10[c])} s" for c in (L, A, P)) + " (1 cm)")  # fmt: skip
    fc = {c: _s(g, "case1", c, "force_convergence_time_s") for c in (L, A, P)}
    ok = fc[L].mean <= 0.5 * 1.2 and fc[P].mean <= 0.5 * 1.2 and fc[A].mean >= fc[L].mean
    add(
        "After the force command, PVFC and LTASMC converge in about 0.5 s, ASMC in about 1 s",
        "Case 1",
        "holds" if ok else "does not hold",
        "; ".join(f"{CONTROLLER_NAMES[c]} {_fmt(fc[c])} s" for c in (L, A, P)) + " (|F − F_d| < 0.5 N)",
    )
    rho1 = _s(g, "case1_rho1", L, "force_convergence_time_s")
    rho1_end = _s(g, "case1_rho1", L, "final_force_error_N")
    lit = _s(g, "case1_literal", L, "final_force_error_N")
    k_p, k_j = 0.02, 0.08  # the paper's force-law gains (Section 5.3)
    add(
        "Force convergence of about 0.5–1 s under the paper's literal admittance (ρ = 1)",
        "Case 1, reading ρ = 1",
        "does not hold" if not (rho1.n and rho1.mean <= 1.0) else "holds",
        f"ρ = 1: settling to 5 % {_fmt(rho1)} (s), |F − F_d| still {_fmt(rho1_end)} N at the end of the run; "
        f"fully literal (ρ = 1, D_e, B_e): {_fmt(lit)} N at the end; predicted time constant (1 + k_p)/k_j = "
        f"{(1 + k_p) / k_j:.2f} s",
    )
    fe = {c: _s(g, "case1", c, "max_force_error_N") for c in (L, A, P)}
    add(
        "Maximal force errors LTASMC 0.01 N < ASMC 0.017 N < PVFC 0.025 N",
        "Case 1",
        _order_verdict([(fe[L], fe[A]), (fe[A], fe[P])]),
        "; ".join(f"{CONTROLLER_NAMES[c]} {_fmt(fe[c])} N" for c in (L, A, P)) + " (max over 5–20 s)",
    )
    te = {c: _s(g, "case1", c, "max_tangential_error_m") for c in (L, A, P)}
    ok = all(te[c].n and te[c].mean < 1e-4 for c in (L, A, P))
    add(
        "Position errors of the three controllers within 1e-4 m",
        "Case 1",
        "holds (tangential error; the normal error is the commanded ~1 mm penetration)" if ok else "does not hold",
        "; ".join(f"{CONTROLLER_NAMES[c]} max tangential {_fmt(te[c])} m" for c in (L, A, P)),
    )
    tv = {c: _s(g, "case1", c, "torque_total_variation_Nm_per_s") for c in (L, A)}
    hf = {c: _s(g, "case1", c, "torque_power_above_50Hz_Nm2") for c in (L, A)}
    tv_static = _s(g, "case1_asmc_static", A, "torque_total_variation_Nm_per_s")
    serious = tv[A].mean > 10 * tv[L].mean and hf[A].mean > 10 * hf[L].mean
    serious_static = tv_static.n and tv_static.mean > 10 * tv[L].mean
    add(
        "ASMC chatters seriously; LTASMC's chattering is significantly reduced",
        "Case 1",
        ("holds" if serious_static else "holds only under the reading k̇ = a|r| (not the literal k = a|r|)")
        if serious
        else "does not hold",
        f"torque TV: LTASMC {_fmt(tv[L])}, ASMC (k̇ = a|r|) {_fmt(tv[A])}, ASMC static {_fmt(tv_static)} Nm/s; "
        f"power above 50 Hz: LTASMC {_fmt(hf[L])}, ASMC {_fmt(hf[A])} Nm²",
    )
    # Case 2
    for axis in "xyz":
        with_adm = _s(g, "case2", L, f"convergence_time_{axis}_s")
        without = _s(g, "case2", "ltasmc-noadm", f"convergence_time_{axis}_s")
        claim = (
            "With the ADM the error converges faster than without"
            if axis != "z"
            else "With and without the ADM the convergence is similar"
        )
        if axis != "z":
            v = "holds" if with_adm.mean < without.mean else "does not hold"
        else:
            v = "holds" if abs(with_adm.mean - without.mean) <= 0.1 * max(without.mean, 1e-9) else "does not hold"
        add(
            f"{claim} ({axis}-axis)",
            "Case 2",
            v,
            f"1 mm settling of |e_{axis}|: with ADM {_fmt(with_adm)} s, without {_fmt(without)} s",
        )
    sat = _s(g, "case2", L, "saturated_fraction")
    c1 = _s(g, "case1", L, "convergence_time_s")
    c2 = _s(g, "case2", L, "convergence_time_s")
    add(
        "Torques are bounded by the saturation and convergence is slower than in Case 1",
        "Case 2",
        "holds" if sat.mean > 0 and c2.mean > c1.mean else "does not hold",
        f"saturated fraction of ticks {_fmt(sat)}; convergence Case 2 {_fmt(c2)} s vs Case 1 {_fmt(c1)} s",
    )
    # Case 3
    conv3 = {c: _s(g, "case3", c, "convergence_time_s") for c in (L, A, P)}
    times_ok = conv3[L].mean <= 0.7 and conv3[A].mean <= 0.8 and conv3[P].mean <= 0.9
    order = _order_verdict([(conv3[L], conv3[A]), (conv3[A], conv3[P])])
    add(
        "Convergence times LTASMC 0.7 s < ASMC 0.8 s < PVFC 0.9 s",
        "Case 3",
        "holds" if times_ok and order == "holds" else (f"times do not hold; ordering {order}"),
        "; ".join(f"{CONTROLLER_NAMES[c]} {_fmt(conv3[c])} s" for c in (L, A, P)),
    )
    tv3 = {c: _s(g, "case3", c, "torque_total_variation_Nm_per_s") for c in (L, A, P)}
    hf3 = {c: _s(g, "case3", c, "torque_power_above_50Hz_Nm2") for c in (L, A, P)}
    add(
        "LTASMC has the smallest chattering (torque total variation)",
        "Case 3",
        _order_verdict([(tv3[L], tv3[A]), (tv3[L], tv3[P])]),
        "; ".join(f"{CONTROLLER_NAMES[c]} {_fmt(tv3[c])} Nm/s" for c in (L, A, P)),
    )
    add(
        "LTASMC has the smallest chattering (torque power above 50 Hz)",
        "Case 3",
        _order_verdict([(hf3[L], hf3[A]), (hf3[L], hf3[P])]),
        "; ".join(f"{CONTROLLER_NAMES[c]} {_fmt(hf3[c])} Nm²" for c in (L, A, P)),
    )
    fe3 = {c: _s(g, "case3", c, "max_force_error_N") for c in (L, A, P)}
    add(
        "Maximal force errors LTASMC 0.1 N (smallest) < ASMC 0.2 N < PVFC 0.5 N",
        "Case 3",
        _order_verdict([(fe3[L], fe3[A]), (fe3[L], fe3[P])]),
        "; ".join(f"{CONTROLLER_NAMES[c]} {_fmt(fe3[c])} N" for c in (L, A, P)),
    )
    # Abstract
    for group in ("case1", "case3", "case1_noise"):
        for key, what in (
            ("rms_tangential_error_m", "path following (rms tangential error)"),
            ("rms_force_error_N", "force precision (rms force error)"),
        ):
            lt = _s(g, group, L, key)
            others = {c: _s(g, group, c, key) for c in (A, P)}
            half = all(lt.n and o.n and lt.high <= 0.5 * o.low for o in others.values())
            means_half = all(lt.n and o.n and lt.mean <= 0.5 * o.mean for o in others.values())
            v = "holds" if half else ("inconclusive (means only)" if means_half else "does not hold")
            add(
                f"LTASMC improves {what} by 50 % over both baselines (abstract)",
                group,
                v,
                f"LTASMC {_fmt(lt)}; " + "; ".join(f"{CONTROLLER_NAMES[c]} {_fmt(o)}" for c, o in others.items()),
            )
    return out


def verdict_table(vs: list[Verdict]) -> str:
    lines = ["| claim | where | verdict | our numbers (mean [95 % CI]) |", "|---|---|---|---|"]
    for v in vs:
        lines.append(f"| {md_cell(v.claim)} | {v.where} | **{md_cell(v.verdict)}** | {md_cell(v.evidence)} |")
    return "\n".join(lines) + "\n"


def _num(x: object, fmt: str = "{:.3g}") -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def stability_section(outcomes: list[RunOutcome]) -> str:
    """A compact table per LTASMC run of the stability check (drake_vsadmit/stability.py)."""
    runs = [o for o in outcomes if o.stability is not None]
    if not runs:
        return "No stability check was run.\n"
    header = "| quantity | " + " | ".join(o.spec.group for o in runs) + " |"
    lines = [header, "|---|" + "---|" * len(runs)]

    def row(label: str, get) -> None:
        lines.append(f"| {md_cell(label)} | " + " | ".join(get(o.stability) for o in runs) + " |")

    def check(d: dict, which: str, key: str, field: str, fmt: str = "{:.3g}") -> str:
        return _num((d.get(which) or {}).get(key, {}).get(field), fmt)

    row("k̄ (max over the run of |J_s M⁻¹ τ_d|), max entry [px/s²]", lambda d: _num(max(d["k_bar"] or [0.0])))
    row("ζ = ½ k̄ᵀ μ k̄", lambda d: _num(d["zeta"]))
    row("Θ as the paper defines it (min over the run)", lambda d: _num(d["theta_paper_min"]))
    row("Θ consistent with V of eq. 44: min(2λ(Φ), λ(μ))", lambda d: _num(d["theta_consistent"]))
    for key, label in (("window", "steady window"), ("after_transient", "after the 3 s transient")):
        row(
            f"V̇ + ΘV ≤ ζ holds, paper's Θ, {label} (fraction)", lambda d, k=key: check(d, "checks", k, "fraction_holds")
        )
        row(f"max violation V̇ + ΘV − ζ, paper's Θ, {label}", lambda d, k=key: check(d, "checks", k, "max_violation"))
        row(
            f"V̇ + ΘV ≤ ζ holds, consistent Θ, {label} (fraction)",
            lambda d, k=key: check(d, "checks_consistent", k, "fraction_holds"),
        )
    row("largest Θ that holds over the window (observed)", lambda d: check(d, "checks", "window", "theta_observed"))
    row("bound (49) on ‖r‖ (paper's Θ, λ_min(M̄) on range(J_s))", lambda d: _num(d["r_bound_eq49"]))
    row("bound on ‖r‖ with the consistent Θ", lambda d: _num(d["r_bound_consistent"]))
    row("observed max ‖r‖ in the window [px/s]", lambda d: _num(d["max_norm_r_window"]))
    row("observed max |r_i| in the window [px/s]", lambda d: _num(d["max_abs_r_window"]))
    row(
        "k̄ from the residual |ṙ + K sgn r + Φ r|, max entry",
        lambda d: _num(max([x for x in (d.get("k_bar_residual_window") or []) if x is not None] or [math.nan])),
    )
    row("bound on ‖r‖, consistent Θ, residual k̄", lambda d: _num(d.get("r_bound_consistent_residual")))
    return "\n".join(lines) + "\n"  # fmt: skip


def _figures(out_root: Path, config_by_group: dict) -> list[tuple[str, Path]]:
    """Draw the paper's figures from the saved time series under out_root; returns (caption, path)."""
    from drake_vsadmit import plots  # noqa: PLC0415

    def load(group: str, c: str):
        p = out_root / group / c / "timeseries.npz"
        return plots.load_timeseries(p) if p.exists() else None

    figs: list[tuple[str, Path]] = []
    c1 = {c: ts for c in plots.PAPER_ORDER if (ts := load("case1", c)) is not None}
    c3 = {c: ts for c in plots.PAPER_ORDER if (ts := load("case3", c)) is not None}
    fdir = out_root / "figures"
    if c1:
        figs.append(
            ("Fig. 4: Case 1", plots.save(plots.fig4_case1(c1, config_by_group.get("case1")), fdir / "fig4_case1.png"))
        )
        figs.append(
            (
                "Adaptive gains k(t), Case 1 (not in the paper)",
                plots.save(plots.fig_gains(c1), fdir / "gains_case1.png"),
            )
        )
    if c1 or c3:
        figs.append(
            (
                "Fig. 5: force against command, Cases 1 and 3",
                plots.save(plots.fig5_force(c1, c3), fdir / "fig5_force.png"),
            )
        )
    adm, noadm = load("case2", "ltasmc"), load("case2", "ltasmc-noadm")
    if adm is not None and noadm is not None:
        cfg2 = config_by_group["case2"]
        figs.append(
            (
                "Fig. 6: Case 2 errors with and without ADM",
                plots.save(plots.fig6_case2_errors(adm, noadm), fdir / "fig6_case2_errors.png"),
            )
        )
        figs.append(
            (
                "Fig. 7: Case 2 torques with and without ADM",
                plots.save(plots.fig7_case2_torques(adm, noadm, cfg2), fdir / "fig7_case2_torques.png"),
            )
        )
        figs.append(
            (
                "ADM state and commanded vs applied torque, Case 2 (not in the paper)",
                plots.save(plots.fig_adm_state_and_torques(adm, cfg2), fdir / "case2_adm_state_torques.png"),
            )
        )
    if c3:
        figs.append(
            (
                "Fig. 8: Case 3 errors and torques",
                plots.save(plots.fig8_case3(c3, config_by_group.get("case3")), fdir / "fig8_case3.png"),
            )
        )
    return figs  # fmt: skip


def two_pole_settling_time(e0: float, a: float, b: float, tol: float) -> float:
    """Time after which e(t) = e0 (b e^{-a t} - a e^{-b t}) / (b - a) stays below tol: the response from rest
    of a second-order error dynamics with real poles -a, -b (a < b); e is decreasing, so bisection works."""
    if a > b:
        a, b = b, a

    def e(t: float) -> float:
        if abs(b - a) < 1e-12:
            return e0 * (1.0 + a * t) * math.exp(-a * t)
        return e0 * (b * math.exp(-a * t) - a * math.exp(-b * t)) / (b - a)

    lo, hi = 0.0, 1.0
    while e(hi) > tol:
        hi *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if e(mid) > tol else (lo, mid)
    return hi


def _chatter_sentence(g: dict) -> str:
    tv = {c: _s(g, "case1", c, "torque_total_variation_Nm_per_s") for c in ("ltasmc", "asmc", "pvfc")}
    if not all(x.n for x in tv.values()):
        return "- **Chattering.** Not evaluated (a Case 1 run is missing)."
    smoother = "smoother than" if tv["pvfc"].mean < tv["ltasmc"].mean else "rougher than"
    return (
        f"- **Chattering.** Case 1 torque total variation: ASMC (k̇ = a|r|) {tv['asmc'].text()}, LTASMC "
        f"{tv['ltasmc'].text()}, PVFC {tv['pvfc'].text()} Nm/s. The growing gain of the conventional law never "
        "decreases, so its discontinuous term K sgn(r) grows; LTASMC's leakage keeps K ≈ |r|/μ tiny, so it "
        f"behaves like a smooth computed-torque PD, and PVFC (no switching term at all) is {smoother} it."
    )


def _stability_sentence(stability: dict) -> str:
    def frac(group: str) -> str:
        d = stability.get(group)
        f = None if d is None else ((d.get("checks") or {}).get("window") or {}).get("fraction_holds")
        return "n/a" if f is None else f"{100 * f:.0f} %"

    zeta = (stability.get("case3") or {}).get("zeta")
    return (
        "- **Stability bound.** With k̄ from the disturbance actually injected, k̄ = 0 in Cases 1 and 2, so ζ = 0 "
        f"and eq. (39) demands V̇ ≤ −ΘV; it holds in {frac('case1')} (Case 1) and {frac('case2')} (Case 2) of the "
        "steady-window samples: sampling, latency and the part of r outside range(J_s) (8 features, 6 joints) act "
        "as a disturbance that τ_d does not contain. In Case 3 it holds in "
        f"{frac('case3')} of them, with ζ = {_num(zeta)} from the injected disturbance: trivially, as bound (49) "
        "is orders of magnitude above the observed ‖r‖ (table below)."
    )


def _explanations(g: dict, config, stability: dict | None = None) -> str:
    """Where our numbers differ from the paper's, what the paper's own gains predict (computed here)."""
    from drake_vsadmit.geometry.trajectory import desired_tool_position  # noqa: PLC0415
    from drake_vsadmit.robot import ArmModel  # noqa: PLC0415

    model = ArmModel.from_config(config)
    model.set_state(config.robot.q0_rad, config.robot.v0_rad_per_s)
    p0 = model.contact_frame.CalcPoseInWorld(model.context).translation()
    e0 = float(np.linalg.norm(p0 - desired_tool_position(0.0, config.trajectory)[0]))
    lam, phi = min(config.ltasmc.lambda_), min(config.ltasmc.phi)
    pv = config.pvfc
    disc = math.sqrt(max(pv.K_dv**2 - 4 * pv.K_pv, 0.0))
    a_pv, b_pv = (pv.K_dv - disc) / 2, (pv.K_dv + disc) / 2
    t_lt = {tol: two_pole_settling_time(e0, lam, phi, tol) for tol in (1e-3, 1e-2)}
    t_pv = {tol: two_pole_settling_time(e0, a_pv, b_pv, tol) for tol in (1e-3, 1e-2)}
    ours = {c: _s(g, "case1", c, "convergence_time_s") for c in ("ltasmc", "asmc", "pvfc")}
    ours10 = {c: _s(g, "case1", c, "convergence_time_10mm_s") for c in ("ltasmc", "asmc", "pvfc")}
    tr = config.trajectory
    v_circle = tr.circle_radius_m * abs(tr.circle_rate_rad_per_s)
    T = config.camera.sample_period_s
    k_p, k_j = config.admittance.k_p, config.admittance.k_j
    tau_rho = {rho: (1.0 / rho + k_p) / k_j for rho in (config.admittance.rho, 1.0)}
    lines = [
        f"- **Approach times.** The tool starts {e0 * 100:.1f} cm from p_d(0) (paper-notes 11). With the paper's "
        f"gains the sliding dynamics r = ė + λe, ṙ ≈ −φr (μ = 200 keeps K ≈ |r|/μ small, paper-notes 10) give the "
        f"error response e0 (φe^(−λt) − λe^(−φt))/(φ − λ) with λ = {lam:g}, φ = {phi:g}: it is below 1 mm after "
        f"{t_lt[1e-3]:.2f} s and below 1 cm after {t_lt[1e-2]:.2f} s. PVFC's PD (K_pv = {pv.K_pv:g}, "
        f"K_dv = {pv.K_dv:g}) has poles −{a_pv:.2f} and −{b_pv:.2f}: {t_pv[1e-3]:.2f} s to 1 mm, "
        f"{t_pv[1e-2]:.2f} s to 1 cm. We measure, to 1 mm: LTASMC {ours['ltasmc'].text()} s, ASMC "
        f"{ours['asmc'].text()} s, PVFC {ours['pvfc'].text()} s, and to 1 cm: {ours10['ltasmc'].text()}, "
        f"{ours10['asmc'].text()}, {ours10['pvfc'].text()} s. The paper's 0.6 s and 0.8 s are not reachable to "
        "1 mm with its own gains from this start; they are close to what a 1 cm criterion gives (the paper does "
        "not state its criterion).",
        f"- **Tangential error.** The camera sample reaches the controller one period T = {T * 1e3:g} ms late "
        f"(docs/modelling.md, Sampling), so on the circle (speed {v_circle * 1e3:.0f} mm/s) a controller that "
        f"tracks the delayed features leads the path by v·T = {v_circle * T:.1e} m: the tangential error of "
        "LTASMC and ASMC. It is below the paper's 1e-4 m but it is a property of the sampling, not of the law.",
        f"- **Force convergence.** With perfect tracking the force error decays with time constant "
        f"(1/ρ + k_p)/k_j: {tau_rho[config.admittance.rho]:.2f} s for our calibrated ρ = "
        f"{config.admittance.rho:g} (faster still with D_a, see modelling.md) and {tau_rho[1.0]:.2f} s for the "
        "literal ρ = 1, which cannot give the paper's 0.5–1 s (paper-notes 5). PVFC's force loop is its own PI "
        f"(K_pf = {pv.K_pf:g}, K_if = {pv.K_if:g}) against the vision PD, hence its slower force convergence.",
        _chatter_sentence(g),
        _stability_sentence(stability or {}),
    ]
    return "\n".join(lines) + "\n"


def write_results(
    outcomes: list[RunOutcome], out_root: Path, report_path: Path, command: str, wall_time_s: float, seeds: int
) -> Path:
    """Render docs/results.md (and the figures) from the outcomes of ``vsadmit paper``."""
    import os  # noqa: PLC0415

    g = group_metrics(outcomes)
    configs = {o.spec.group: o.spec.config() for o in outcomes if o.spec.seed == 0}
    import shutil  # noqa: PLC0415

    figs = _figures(out_root, configs)
    rel = Path(os.path.relpath(out_root, report_path.parent))
    # The paper's figures go beside the report too, so that the report is readable where it is committed.
    fig_dir = report_path.parent / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    for _, p in figs:
        shutil.copyfile(p, fig_dir / p.name)
    failed = [o for o in outcomes if o.error]
    vs = verdicts(outcomes)
    parts = [
        "# Results: our reproduction against the paper\n",
        f"Generated by `{command}` (do not edit by hand). Wall time of the whole command: {wall_time_s:.0f} s on "
        f"{os.cpu_count()} cores. Case 3 and Case 1-with-noise: {seeds} seeds per controller (0 … {seeds - 1}); "
        "every other run is deterministic and was run once. Numbers are mean [95 % CI, Student t] over the seeds; "
        "metric definitions are in [modelling.md](modelling.md#metrics-metricspy-vsadmit-runs-metricsjson). "
        "Where our reproduction disagrees with the paper, the verdict says so; nothing was tuned to agree.\n",
    ]
    if failed:
        parts.append("## Runs that failed\n\n" + "\n".join(f"- {o.spec.name}: {o.error}" for o in failed) + "\n")
    parts += [
        "## Verdicts on the paper's claims (Section 5.4 and the abstract)\n",
        verdict_table(vs),
        "## Case 1: no uncertainty, no disturbance, no saturation\n",
        "Our value (the paper's value, ratio ours/paper where the paper gives one).\n",
        comparison_table(g, "case1", ("ltasmc", "asmc", "pvfc")),
        "\n### Case 1, readings where the paper is ambiguous\n",
        "ASMC with the literal static gain k = a|r|; LTASMC with the literal admittance stiffness ρ = 1; LTASMC "
        "with the fully literal admittance (ρ = 1, D_e = 0.57 N·s/m, B_e = 0.001 kg); LTASMC with the paper's "
        "first-order feature mapping e_s = L_s e_p.\n",
        _readings_table(g),
        "\n## Case 1 with noise switched on (control experiment)\n",
        f"Pixel and force noise σ = 0.025 px / 0.025 N as in Case 3, nothing else; {seeds} seeds.\n",
        comparison_table(g, "case1_noise", ("ltasmc", "asmc", "pvfc"), case="case1_noise"),
        "\n## Case 2: saturation ±8 Nm, approach phase\n",
        comparison_table(g, "case2", ("ltasmc", "ltasmc-noadm")),
        "\nPer-axis 1 mm settling time during the approach [s]:\n",
        _axis_table(g),
        "\n## Case 3: saturation ±12 Nm, inertia error, image/force noise, torque disturbance\n",
        comparison_table(g, "case3", ("ltasmc", "asmc", "pvfc")),
        "\n## Why our numbers differ from the paper's, where we know\n",
        _explanations(g, configs["case1"], {o.spec.group: o.stability for o in outcomes if o.stability})
        if "case1" in configs
        else "No Case 1 run.\n",
        "\n## Stability claim (eqs. 39, 44, 47, 49) checked along the LTASMC runs\n",
        "V = ½ rᵀr + ½ (k − k̄)ᵀ(k − k̄) with k̄ from the disturbance actually injected; Θ and ζ as the paper "
        "defines them with M̄ restricted to range(J_s) (paper-notes 1). See `drake_vsadmit/stability.py`.\n",
        stability_section(outcomes),
        "## Figures\n",
        "\n".join(f"### {cap}\n\n![{cap}](figures/{p.name})\n" for cap, p in figs) + "\n",
        f"\nPer-run figures, metrics.json, timeseries.npz and config.yaml are under `{rel}/<group>/<controller>/`.\n",
    ]
    report_path.parent.mkdir(parents=True, exist_ok=True)
    report_path.write_text("\n".join(parts))
    return report_path


def _readings_table(g: dict) -> str:
    rows = (
        ("ASMC, k = a|r| (static)", "case1_asmc_static", "asmc"),
        ("LTASMC, ρ = 1", "case1_rho1", "ltasmc"),
        ("LTASMC, literal admittance", "case1_literal", "ltasmc"),
        ("LTASMC, first-order mapping", "case1_first_order", "ltasmc"),
    )
    keys = (
        "convergence_time_s",
        "force_convergence_time_s",
        "max_force_error_N",
        "final_force_error_N",
        "max_tangential_error_m",
        "torque_total_variation_Nm_per_s",
    )
    lines = ["| run | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys)]
    for label, group, c in rows:
        lines.append(f"| {md_cell(label)} | " + " | ".join(_s(g, group, c, k).text() for k in keys) + " |")
    return "\n".join(lines) + "\n"  # fmt: skip


def _axis_table(g: dict) -> str:
    lines = ["| controller | x | y | z |", "|---|---|---|---|"]
    for c in ("ltasmc", "ltasmc-noadm"):
        cells = [_s(g, "case2", c, f"convergence_time_{a}_s").text("{:.3f}") for a in "xyz"]
        lines.append(f"| {CONTROLLER_NAMES[c]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
