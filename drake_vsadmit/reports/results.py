"""The paper's numbers and claims (Section 5.4, abstract), our numbers next to them, and a verdict on each.

``write_results`` renders ``docs/results.md`` from the outcomes of ``vsadmit paper``; the file is generated,
never edited by hand.  The claims are data, in :mod:`drake_vsadmit.reports.claims`, the paper's values in
:mod:`drake_vsadmit.reports.published`, the comparisons behind each verdict in
:mod:`drake_vsadmit.reports.verdicts`; metric labels, units and formats come from
:data:`drake_vsadmit.analysis.metrics.METRICS`.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from drake_vsadmit.analysis.metrics import METRICS, NOT_COVERED_KEY, STEADY_WINDOW_S
from drake_vsadmit.config import Config
from drake_vsadmit.files.atomic import write_atomic, write_text_atomic
from drake_vsadmit.files.markdown import format_number, md_cell
from drake_vsadmit.reports.claims import CLAIMS, derived_values
from drake_vsadmit.reports.published import PAPER_VALUES, paper_number, paper_values
from drake_vsadmit.reports.verdicts import CONTROLLER_NAMES, Claim, RunData, Verdict, evaluate, metric_summary
from drake_vsadmit.running.paper_suite import (
    FAULT_DURATION_S,
    FAULT_SCENARIOS,
    PAPER_CONTROLLERS,
    RunOutcome,
    fault_group,
    group_metrics,
)

#: Metrics shown in the comparison tables, by key of METRICS (which has their labels, units and formats).
TABLE_METRICS = (
    "convergence_time_s",
    "convergence_time_10mm_s",
    "image_convergence_time_s",
    "force_convergence_time_s",
    "max_force_error_N",
    "rms_force_error_N",
    "max_tangential_error_m",
    "rms_tangential_error_m",
    "max_error_vs_reference_m",
    "torque_total_variation_Nm_per_s",
    "torque_power_above_50Hz_Nm2",
    "max_abs_torque_Nm",
    "saturated_time_s",
    "joint_limit_margin_rad",
)
#: The steady window as the tables show it beside the metrics measured over it.
STEADY_WINDOW_NOTE = f"{STEADY_WINDOW_S[0]:g}–{STEADY_WINDOW_S[1]:g} s"


def table_label(key: str) -> str:
    """The metric's heading from METRICS ("label [unit]"), with the span of the steady window after the
    labels of metrics measured over it ("…, steady window 5–20 s [N]")."""
    metric = METRICS[key]
    if "steady window" in metric.label:
        metric = dataclasses.replace(metric, label=f"{metric.label} {STEADY_WINDOW_NOTE}")
    return metric.heading


def comparison_table(groups: dict, group: str, controllers: tuple[str, ...], case: str | None = None) -> str:
    """Markdown: one row per metric, per controller our mean [95 % CI] (paper value, ratio ours/paper)."""
    case = case or group
    header = "| metric | " + " | ".join(CONTROLLER_NAMES.get(c, c) for c in controllers) + " |"
    lines = [header, "|---|" + "---|" * len(controllers)]
    for key in TABLE_METRICS:
        cells = []
        for c in controllers:
            s = metric_summary(groups, group, c, key)
            runs = groups.get((group, c), [])
            # NaN from a window the runs did not reach is not a criterion never reached (metrics.json not_covered).
            uncovered = bool(runs) and all(key in (r.get(NOT_COVERED_KEY) or {}) for r in runs)
            cell = "not simulated (the runs end before its window)" if uncovered else s.text(METRICS[key].fmt)
            paper = PAPER_VALUES.get((case, c), {}).get(key)
            if paper is not None:
                ratio = f", ×{s.mean / paper:.2g}" if s.n and math.isfinite(s.mean) else ""
                cell += f" (paper {paper:g}{ratio})"
            cells.append(cell)
        lines.append(f"| {md_cell(table_label(key))} | " + " | ".join(md_cell(c) for c in cells) + " |")
    n = [len(groups.get((group, c), [])) for c in controllers]
    lines.append("| runs (seeds) | " + " | ".join(str(k) for k in n) + " |")
    return "\n".join(lines) + "\n"


def verdicts(
    outcomes: list[RunOutcome], configs: Mapping[str, Config] | None = None, claims: tuple[Claim, ...] = CLAIMS
) -> list[Verdict]:
    """One verdict per claim (default: every claim of Section 5.4 and the abstract), with our numbers.

    ``configs``: the runs' configurations by group, for the numbers the evidence derives from them (default:
    ``Config()``, see :func:`drake_vsadmit.reports.claims.derived_values`).
    """
    data = RunData(group_metrics(outcomes), derived_values(configs))
    return [evaluate(claim, data) for claim in claims]


def verdict_table(vs: list[Verdict]) -> str:
    lines = ["| claim | where | verdict | our numbers (mean [95 % CI]) |", "|---|---|---|---|"]
    for v in vs:
        lines.append(f"| {md_cell(v.claim)} | {v.where} | **{md_cell(v.verdict)}** | {md_cell(v.evidence)} |")
    return "\n".join(lines) + "\n"


def stability_section(outcomes: list[RunOutcome]) -> str:
    """A compact table per LTASMC run of the stability check (drake_vsadmit/analysis/stability.py)."""
    runs = [o for o in outcomes if o.stability is not None]
    if not runs:
        return "No stability check was run.\n"
    header = "| quantity | " + " | ".join(o.spec.group for o in runs) + " |"
    lines = [header, "|---|" + "---|" * len(runs)]

    def row(label: str, get) -> None:
        lines.append(f"| {md_cell(label)} | " + " | ".join(get(o.stability) for o in runs) + " |")

    def check(d: dict, which: str, key: str, field: str, fmt: str = "{:.3g}") -> str:
        return format_number((d.get(which) or {}).get(key, {}).get(field), fmt)

    row("k̄ (max over the run of |J_s M⁻¹ τ_d|), max entry [px/s²]", lambda d: format_number(max(d["k_bar"] or [0.0])))
    row("ζ = ½ k̄ᵀ μ k̄", lambda d: format_number(d["zeta"]))
    row("Θ as the paper defines it (min over the run)", lambda d: format_number(d["theta_paper_min"]))
    row("Θ consistent with V of eq. 44: min(2λ(Φ), λ(μ))", lambda d: format_number(d["theta_consistent"]))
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
    row("bound (49) on ‖r‖ (paper's Θ, λ_min(M̄) on range(J_s))", lambda d: format_number(d["r_bound_eq49"]))
    row("bound on ‖r‖ with the consistent Θ", lambda d: format_number(d["r_bound_consistent"]))
    row("observed max ‖r‖ in the window [px/s]", lambda d: format_number(d["max_norm_r_window"]))
    row("observed max |r_i| in the window [px/s]", lambda d: format_number(d["max_abs_r_window"]))
    row(
        "k̄ from the residual |ṙ + K sgn r + Φ r|, max entry",
        lambda d: format_number(max([x for x in d.get("k_bar_residual_window") or [] if x is not None] or [math.nan])),
    )
    row("bound on ‖r‖, consistent Θ, residual k̄", lambda d: format_number(d.get("r_bound_consistent_residual")))
    return "\n".join(lines) + "\n"  # fmt: skip


def _figures(out_root: Path, config_by_group: dict) -> list[tuple[str, Path]]:
    """Draw the paper's figures from the saved time series under out_root; returns (caption, path)."""
    from drake_vsadmit.analysis import plots  # noqa: PLC0415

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
    tv = {c: metric_summary(g, "case1", c, "torque_total_variation_Nm_per_s") for c in ("ltasmc", "asmc", "pvfc")}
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
        f"{frac('case3')} of them, with ζ = {format_number(zeta)} from the injected disturbance: trivially, as "
        "bound (49) is orders of magnitude above the observed ‖r‖ (table below)."
    )


def _explanations(g: dict, config, stability: dict | None = None) -> str:
    """Where our numbers differ from the paper's, what the paper's own gains predict (computed here)."""
    from drake_vsadmit.geometry.trajectory import desired_tool_position  # noqa: PLC0415
    from drake_vsadmit.model.robot import ArmModel  # noqa: PLC0415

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
    ours = {c: metric_summary(g, "case1", c, "convergence_time_s") for c in ("ltasmc", "asmc", "pvfc")}
    ours10 = {c: metric_summary(g, "case1", c, "convergence_time_10mm_s") for c in ("ltasmc", "asmc", "pvfc")}
    tr = config.trajectory
    v_circle = tr.circle_radius_m * abs(tr.circle_rate_rad_per_s)
    T = config.camera.sample_period_s
    k_p, k_j = config.admittance.k_p, config.admittance.k_j
    tau_rho = {rho: (1.0 / rho + k_p) / k_j for rho in (config.admittance.rho, 1.0)}
    paper_t = {c: paper_number(v) for c, v in paper_values("case1", "convergence_time_s").items()}
    paper_force = paper_values("case1", "force_convergence_time_s").values()
    paper_tangential = max(paper_values("case1", "max_tangential_error_m").values())
    lines = [
        f"- **Approach times.** The tool starts {e0 * 100:.1f} cm from p_d(0) (modelling.md, 'Initial step'). "
        f"With the paper's gains the sliding dynamics r = ė + λe, ṙ ≈ −φr (μ = 200 keeps K ≈ |r|/μ small, "
        f"modelling.md, 'μ = 200') give the "
        f"error response e0 (φe^(−λt) − λe^(−φt))/(φ − λ) with λ = {lam:g}, φ = {phi:g}: it is below 1 mm after "
        f"{t_lt[1e-3]:.2f} s and below 1 cm after {t_lt[1e-2]:.2f} s. PVFC's PD (K_pv = {pv.K_pv:g}, "
        f"K_dv = {pv.K_dv:g}) has poles −{a_pv:.2f} and −{b_pv:.2f}: {t_pv[1e-3]:.2f} s to 1 mm, "
        f"{t_pv[1e-2]:.2f} s to 1 cm. We measure, to 1 mm: LTASMC {ours['ltasmc'].text()} s, ASMC "
        f"{ours['asmc'].text()} s, PVFC {ours['pvfc'].text()} s, and to 1 cm: {ours10['ltasmc'].text()}, "
        f"{ours10['asmc'].text()}, {ours10['pvfc'].text()} s. The paper's {paper_t['ltasmc']} s and "
        f"{paper_t['pvfc']} s are not reachable to "
        "1 mm with its own gains from this start; they are close to what a 1 cm criterion gives (the paper does "
        "not state its criterion).",
        f"- **Tangential error.** The camera sample reaches the controller one period T = {T * 1e3:g} ms late "
        f"(modelling.md, 'Sampling and latency'), so on the circle (speed {v_circle * 1e3:.0f} mm/s) a controller that "
        f"tracks the delayed features leads the path by v·T = {v_circle * T:.1e} m: the tangential error of "
        f"LTASMC and ASMC. It is below the paper's {paper_number(paper_tangential)} m but it is a property of the "
        "sampling, not of the law.",
        f"- **Force convergence.** With perfect tracking the force error decays with time constant "
        f"(1/ρ + k_p)/k_j: {tau_rho[config.admittance.rho]:.2f} s for our calibrated ρ = "
        f"{config.admittance.rho:g} (faster still with D_a, see modelling.md) and {tau_rho[1.0]:.2f} s for the "
        f"literal ρ = 1, which cannot give the paper's {paper_number(min(paper_force))}–"
        f"{paper_number(max(paper_force))} s (modelling.md, 'Stiffness ratio ρ'). PVFC's force loop is its own PI "
        f"(K_pf = {pv.K_pf:g}, K_if = {pv.K_if:g}) against the vision PD, hence its slower force convergence.",
        _chatter_sentence(g),
        _stability_sentence(stability or {}),
    ]
    return "\n".join(lines) + "\n"


def write_results(
    outcomes: list[RunOutcome], out_root: Path, report_path: Path, command: str, wall_time_s: float, seeds: int,
    rerendered_from: Path | None = None,
) -> Path:
    """Render docs/results.md (and the figures) from the outcomes of ``vsadmit paper``; ``rerendered_from``: the
    runs.json a ``--report-only`` rendering read (the header then says so)."""
    g = group_metrics(outcomes)
    configs = {o.spec.group: o.spec.config() for o in outcomes if o.spec.seed == 0}
    figs = _figures(out_root, configs)
    rel = Path(os.path.relpath(out_root, report_path.parent))
    # The paper's figures go beside the report too, so that the report is readable where it is committed.
    for _, p in figs:
        _copy_atomic(p, report_path.parent / "figures" / p.name)
    failed = [o for o in outcomes if o.error]
    vs = verdicts(outcomes, configs)
    parts = [
        "# Results: our reproduction against the paper\n",
        f"Generated by `{command}` (do not edit by hand)"
        + (f"; re-rendered from `{rerendered_from}` by `vsadmit paper --report-only`, without simulating"
           if rerendered_from is not None else "")
        + f". Wall time of the whole command: {wall_time_s:.0f} s on "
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
        "\n## Faults: what a real cell does to the loop\n",
        _faults_section(g),
        "\n## Why our numbers differ from the paper's, where we know\n",
        _explanations(g, configs["case1"], {o.spec.group: o.stability for o in outcomes if o.stability})
        if "case1" in configs
        else "No Case 1 run.\n",
        "\n## Stability claim (eqs. 39, 44, 47, 49) checked along the LTASMC runs\n",
        "V = ½ rᵀr + ½ (k − k̄)ᵀ(k − k̄) with k̄ from the disturbance actually injected; Θ and ζ as the paper "
        "defines them with M̄ restricted to range(J_s) (modelling.md, 'Computed-torque form'). "
        "See `drake_vsadmit/analysis/stability.py`.\n",
        stability_section(outcomes),
        "## Figures\n",
        "\n".join(f"### {cap}\n\n![{cap}](figures/{p.name})\n" for cap, p in figs) + "\n",
        f"\nPer-run figures, metrics.json, timeseries.npz and config.yaml are under `{rel}/<group>/<controller>/`.\n",
    ]
    return write_text_atomic(report_path, "\n".join(parts))


def _copy_atomic(source: Path, target: Path) -> Path:
    """Copy a file, atomically (:func:`drake_vsadmit.files.atomic.write_atomic`)."""
    data = Path(source).read_bytes()
    return write_atomic(target, lambda f: f.write(data))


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
        lines.append(f"| {md_cell(label)} | " + " | ".join(metric_summary(g, group, c, k).text() for k in keys) + " |")
    return "\n".join(lines) + "\n"  # fmt: skip


def _axis_table(g: dict) -> str:
    lines = ["| controller | x | y | z |", "|---|---|---|---|"]
    for c in ("ltasmc", "ltasmc-noadm"):
        keys = (f"convergence_time_{a}_s" for a in "xyz")
        cells = [metric_summary(g, "case2", c, key).text(METRICS[key].fmt) for key in keys]
        lines.append(f"| {CONTROLLER_NAMES[c]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


#: The metrics of the faults table: the steady window's, and the force step's (the settling after the command and
#: the peak normal force, where a force dropout at the step shows).
FAULT_METRICS = ("rms_force_error_N", "max_force_error_N", "max_tangential_error_m", "max_abs_torque_Nm",
                 "force_convergence_time_s", "max_normal_force_N")


def _faults_section(g: dict) -> str:
    """One row per fault of paper_suite.FAULT_SCENARIOS, LTASMC against the baselines: Case 1, FAULT_DURATION_S
    runs (the steady window covers a full turn of the circle); each cell the metric with the fault, and its ratio
    to the same run without it."""
    base = {c: {k: metric_summary(g, fault_group("none"), c, k) for k in FAULT_METRICS} for c in PAPER_CONTROLLERS}
    if not any(s.n for per in base.values() for s in per.values()):
        return "No fault runs.\n"
    lines = [
        f"Case 1, {FAULT_DURATION_S:g} s runs, steady window from {STEADY_WINDOW_S[0]:g} s; each cell: the metric "
        "with the fault (× its value without). The faults (`faults:`, docs/modelling.md \"Faults\"): "
        + "; ".join(f"**{name}** " + ", ".join(f"`{k} = {v}`" for k, v in changes)
                    for name, changes in FAULT_SCENARIOS.items() if changes)
        + ".\n",
        "| fault | metric | " + " | ".join(CONTROLLER_NAMES[c] for c in PAPER_CONTROLLERS) + " |",
        "|---|---|" + "---|" * len(PAPER_CONTROLLERS),
    ]
    for name in FAULT_SCENARIOS:
        for key in FAULT_METRICS:
            cells = []
            for c in PAPER_CONTROLLERS:
                s = metric_summary(g, fault_group(name), c, key)
                b = base[c][key]
                cell = format_number(s.mean if s.n else None, METRICS[key].fmt)
                if name != "none" and s.n and b.n and b.mean:
                    cell += f" (×{s.mean / b.mean:.2g})"
                cells.append(cell)
            row = " | ".join(md_cell(x) for x in cells)
            lines.append(f"| {name} | {md_cell(METRICS[key].heading)} | {row} |")
    return "\n".join(lines) + "\n"
