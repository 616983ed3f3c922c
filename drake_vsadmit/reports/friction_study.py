"""Study 3, friction while polishing (docs/studies.md): where the paper's law loses the force, set beside what the
friction loop predicts (:mod:`drake_vsadmit.analysis.friction_prediction`), and what the remedies of
``control.friction_compensation`` (our extension) reach.

The sweeps: ``studies/friction_fine.yaml`` (the paper's law, μ from 0 to 0.3 and 0.5, Case 1),
``studies/friction_remedies_case1.yaml`` (each remedy at μ = 0, 0.1, 0.3, 0.5, Case 1) and
``studies/friction_remedies_case3.yaml`` (the paper's law and each remedy with Case 3's noise and saturation).
Every number is computed from their ``summary.csv`` rows; the predictions from the model alone.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from drake_vsadmit.analysis.friction_prediction import FrictionLoop, friction_loop
from drake_vsadmit.config import CONTROLLERS, FRICTION_COMPENSATIONS, case_path, load_config, replace
from drake_vsadmit.files.atomic import write_atomic
from drake_vsadmit.reports.study_analyses import Rows
from drake_vsadmit.reports.study_analyses import as_number as _num
from drake_vsadmit.reports.study_analyses import controller_label as _label

FINE, CASE1, CASE3 = "friction_fine", "friction_remedies_case1", "friction_remedies_case3"
MU = "surface.friction"
MODE = "control.friction_compensation"
#: The polisher's goal for measured_wrench at μ = 0.5, Case 1: rms tangential error and rms force error.
GOAL_TANGENTIAL_M, GOAL_FORCE_N = 1e-4, 0.02


def _controllers(rows: Rows) -> list[str]:
    present = {r["controller"] for r in rows}
    return [c for c in CONTROLLERS if c in present]


def _mode(row: dict[str, str]) -> str:
    return row.get(MODE) or "none"


def _window_text(rows: Rows) -> str:
    """The steady window the runs' metrics were taken over, from their own rows ("[5, 18] s")."""
    starts = {_num(r.get("steady_window_start_s")) for r in rows} - {math.nan}
    ends = {_num(r.get("steady_window_end_s")) for r in rows} - {math.nan}
    finite_starts = [x for x in starts if math.isfinite(x)]
    finite_ends = [x for x in ends if math.isfinite(x)]
    if not finite_starts or not finite_ends:
        return "(not recorded)"
    return f"[{min(finite_starts):g}, {max(finite_ends):g}] s"


def lost_regulation(row: dict[str, str], force_N: float) -> bool:
    """A run lost force regulation when it failed, lost contact after touching, or its force left [0, 2 F_d]
    (max |F − F_d| ≥ F_d) in the steady window."""
    return (
        row.get("status") != "ok"
        or _num(row.get("contact_lost_s")) > 0
        or not _num(row.get("max_force_error_N")) < force_N
    )


def measured_boundary(rows: Rows, force_N: float) -> tuple[float, float]:
    """(the largest μ below which every run kept regulation, the smallest μ that lost it; inf if none did)."""
    by_mu = sorted(rows, key=lambda r: _num(r[MU]))
    first_lost = next((_num(r[MU]) for r in by_mu if lost_regulation(r, force_N)), math.inf)
    kept = [_num(r[MU]) for r in by_mu if _num(r[MU]) < first_lost]
    return (max(kept) if kept else math.nan), first_lost


def _fmt(x: float, scale: float = 1.0, digits: str = ".3g") -> str:
    return "n/a" if not math.isfinite(x) else format(x * scale, digits)


def _predictions(controllers: list[str]) -> dict[str, FrictionLoop]:
    config = load_config(case_path(1))
    return {c: friction_loop(replace(config, controller=c), c) for c in controllers}


def prediction_table(loops: dict[str, FrictionLoop]) -> str:
    lines = [
        "| controller | κ [1/s²] | compliance along the path [mm/N] | max nᵀCĉ [mm/N] | loop gain per unit μ | "
        "μ at g = 1 (loop alone) | g* (with the force loop) | predicted μ* | tangential error per unit μ [mm] | "
        "rms force error per unit μ [N] | measured_wrench: moment's tangential error per unit μ [mm] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c, r in loops.items():
        lines.append(
            f"| {_label(c)} | {r.stiffness_per_s2:g} | {_fmt(r.tangential_compliance_m_per_N, 1e3)} | "
            f"{_fmt(r.max_coupling_m_per_N, 1e3)} | {_fmt(r.max_gain_per_mu)} | {_fmt(r.critical_mu_static)} | "
            f"{_fmt(r.critical_gain)} | {_fmt(r.critical_mu)} | {_fmt(r.rms_lag_per_mu_m, 1e3)} | "
            f"{_fmt(r.rms_force_error_per_mu_N)} | {_fmt(r.rms_moment_lag_per_mu_m, 1e3)} |"
        )
    return "\n".join(lines) + "\n"


def fine_table(rows: Rows, loops: dict[str, FrictionLoop], force_N: float) -> str:
    lines = [
        "| controller | μ | rms tangential error [mm] (predicted) | rms F − F_d [N] (predicted below μ*) | "
        "max \\|F − F_d\\| [N] | contact lost [s] | max \\|τ\\| [Nm] | regulation |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in _controllers(rows):
        loop = loops[c]
        for r in sorted((r for r in rows if r["controller"] == c), key=lambda r: _num(r[MU])):
            mu = _num(r[MU])
            f_pred = _fmt(loop.rms_force_error_per_mu_N * mu) if mu < loop.critical_mu else "beyond μ*"
            lines.append(
                f"| {_label(c)} | {mu:g} | {_fmt(_num(r.get('rms_tangential_error_m')), 1e3)} "
                f"({_fmt(loop.rms_lag_per_mu_m * mu, 1e3)}) | {_fmt(_num(r.get('rms_force_error_N')))} ({f_pred}) | "
                f"{_fmt(_num(r.get('max_force_error_N')))} | {_fmt(_num(r.get('contact_lost_s')), 1, '.3f')} | "
                f"{_fmt(_num(r.get('max_abs_torque_Nm')))} | {'lost' if lost_regulation(r, force_N) else 'kept'} |"
            )
    return "\n".join(lines) + "\n"


def _cell(r: dict[str, str] | None, force_N: float) -> str:
    if r is None:
        return "not run"
    if r.get("status") != "ok":
        return "failed"
    contact = "kept" if _num(r.get("contact_lost_s")) == 0 else f"lost {_num(r.get('contact_lost_s')):.2f} s"
    return (
        f"{_fmt(_num(r.get('rms_tangential_error_m')), 1e3)} mm; {_fmt(_num(r.get('rms_force_error_N')))} N; "
        f"{contact}; {_fmt(_num(r.get('max_abs_torque_Nm')))} Nm"
    )


def remedies_table(rows: Rows, force_N: float) -> str:
    """Rows (controller, remedy), columns μ: rms tangential error; rms F − F_d; contact; max |τ|."""
    mus = sorted({_num(r[MU]) for r in rows})
    lines = ["| controller | friction_compensation | " + " | ".join(f"μ = {m:g}" for m in mus) + " |",
             "|---|---|" + "---|" * len(mus)]  # fmt: skip
    for c in _controllers(rows):
        for mode in FRICTION_COMPENSATIONS:
            cells = [next((r for r in rows if r["controller"] == c and _mode(r) == mode and _num(r[MU]) == m), None)
                     for m in mus]  # fmt: skip
            if all(x is None for x in cells):
                continue
            lines.append(f"| {_label(c)} | `{mode}` | " + " | ".join(_cell(x, force_N) for x in cells) + " |")
    return "\n".join(lines) + "\n"


def _boundary_text(lo: float, hi: float) -> str:
    if math.isinf(hi):
        return f"kept up to μ = {lo:g}"
    return f"lost at μ = {hi:g}" + (f" (kept at {lo:g})" if math.isfinite(lo) else "")


def boundary_summary(fine: Rows, remedies: Rows, loops: dict[str, FrictionLoop], force_N: float) -> str:
    """Per controller and remedy: where regulation is lost (measured, and for the paper's law predicted)."""
    lines = []
    for c in _controllers(fine + remedies):
        parts = []
        if any(r["controller"] == c for r in fine):
            lo, hi = measured_boundary([r for r in fine if r["controller"] == c], force_N)
            parts.append(f"`none` {_boundary_text(lo, hi)} (predicted μ* = {loops[c].critical_mu:.3g})")
        for mode in FRICTION_COMPENSATIONS[1:]:
            sel = [r for r in remedies if r["controller"] == c and _mode(r) == mode]
            if sel:
                lo, hi = measured_boundary(sel, force_N)
                parts.append(f"`{mode}` {_boundary_text(lo, hi)}")
        lines.append(f"- {_label(c)}: " + "; ".join(parts) + ".")
    return "\n".join(lines) + "\n"


def goal_text(rows: Rows, force_N: float) -> str:
    """The issue's goal for measured_wrench at μ = 0.5 in Case 1, per controller, checked."""
    out = []
    for c in _controllers(rows):
        r = next((r for r in rows if r["controller"] == c and _mode(r) == "measured_wrench" and _num(r[MU]) == 0.5),
                 None)  # fmt: skip
        if r is None:
            out.append(f"{_label(c)}: not run")
            continue
        tang, force = _num(r.get("rms_tangential_error_m")), _num(r.get("rms_force_error_N"))
        met = tang <= GOAL_TANGENTIAL_M and force <= GOAL_FORCE_N and not lost_regulation(r, force_N)
        out.append(
            f"{_label(c)} {tang * 1e3:.3f} mm and {force:.3g} N, contact "
            f"{'kept' if _num(r.get('contact_lost_s')) == 0 else 'lost'}, max |τ| "
            f"{_num(r.get('max_abs_torque_Nm')):.3g} Nm ({'goal met' if met else 'goal not met'})"
        )
    return "; ".join(out)


def friction_figure(fine: Rows, loops: dict[str, FrictionLoop], path: Path) -> Path:
    """rms F − F_d and rms tangential error against μ, measured (markers) and predicted (lines)."""
    import io  # noqa: PLC0415

    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for c in _controllers(fine):
        sel = sorted((r for r in fine if r["controller"] == c and _num(r[MU]) > 0), key=lambda r: _num(r[MU]))
        mu = [_num(r[MU]) for r in sel]
        line = axes[0].loglog(mu, [_num(r.get("rms_force_error_N")) for r in sel], "o", label=f"{_label(c)}")[0]
        grid = [m for m in mu if m < loops[c].critical_mu]
        axes[0].loglog(grid, [loops[c].rms_force_error_per_mu_N * m for m in grid], "-", color=line.get_color())
        axes[0].axvline(loops[c].critical_mu, color=line.get_color(), ls=":")
        axes[1].loglog(mu, [1e3 * _num(r.get("rms_tangential_error_m")) for r in sel], "o", color=line.get_color(),
                       label=_label(c))  # fmt: skip
        axes[1].loglog(mu, [1e3 * loops[c].rms_lag_per_mu_m * m for m in mu], "-", color=line.get_color())
    axes[0].set(xlabel="μ", ylabel="rms F − F_d [N]", title="force (lines: predicted; dotted: μ*)")
    axes[1].set(xlabel="μ", ylabel="rms tangential error [mm]", title="path (lines: predicted)")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    data = buffer.getvalue()
    return write_atomic(path, lambda f: f.write(data))


def analyze_friction(data: dict[str, Rows], fig_dir: Path) -> str:
    """The section: the mechanism's numbers, the fine sweep against them, the remedies, the goal."""
    force_N = load_config(case_path(1)).trajectory.force_N
    fine = data.get(FINE, [])
    case1 = data.get(CASE1, [])
    loops = _predictions(_controllers(fine + case1) or ["ltasmc", "asmc", "pvfc"])
    parts = [
        "**What the model predicts** (`python -m drake_vsadmit.analysis.friction_prediction`; the mechanism in "
        "[modelling.md](modelling.md#friction-why-the-papers-law-loses-the-force-and-our-remedies)): the tip "
        "compliance of each controller's feature PD at the circle's poses, the loop gain friction closes through "
        "the surface, the μ* at which the force loop around it goes unstable, and the errors below it.\n",
        prediction_table(loops),
        f"A run *loses regulation* when it loses contact after touching or its force leaves [0, 2 F_d] "
        f"(max |F − F_d| ≥ {force_N:g} N) in the steady window. Where each controller loses it:\n",
        boundary_summary(fine, case1, loops, force_N),
    ]
    if fine:
        fig = friction_figure(fine, loops, fig_dir / "friction.png")
        parts += [
            f"**The paper's law, fine sweep** (Case 1, the steady window {_window_text(fine)} covers a full "
            "turn of the circle):\n",
            fine_table(fine, loops, force_N),
            f"![friction, measured and predicted]({os.path.relpath(fig, fig_dir.parent)})\n",
        ]
    if case1:
        parts += [
            "**The remedies, Case 1** (each cell: rms tangential error; rms F − F_d; contact; max |τ| commanded. "
            "The paper's law's cells are the fine sweep's):\n",
            remedies_table(case1 + [r for r in fine if _num(r[MU]) in {_num(x[MU]) for x in case1}], force_N),
            f"The goal for `measured_wrench` at μ = 0.5 (rms tangential error ≤ {GOAL_TANGENTIAL_M * 1e3:g} mm, "
            f"rms force error ≤ {GOAL_FORCE_N:g} N, contact kept; Case 1 has no torque limit): "
            + goal_text(case1, force_N) + ".\n",
        ]
    return "\n".join(parts)


def analyze_friction_case3(data: dict[str, Rows], fig_dir: Path) -> str:
    """The paper's law and the remedies with Case 3's noise, disturbance, inertia error and saturation."""
    config = load_config(case_path(3))
    force_N = config.trajectory.force_N
    rows = data.get(CASE3, [])
    limit = max(abs(x) for x in config.saturation.tau_max_Nm + config.saturation.tau_min_Nm)
    lines = []
    for c in _controllers(rows):
        parts = []
        for mode in FRICTION_COMPENSATIONS:
            sel = [r for r in rows if r["controller"] == c and _mode(r) == mode]
            if sel:
                lo, hi = measured_boundary(sel, force_N)
                parts.append(f"`{mode}` {_boundary_text(lo, hi)}")
        lines.append(f"- {_label(c)}: " + "; ".join(parts) + ".")
    return (
        f"Case 3 (one seed; the commanded torque is saturated at ±{limit:g} Nm, so max |τ| above it is what the "
        "controller asked for). Each cell: rms tangential error; rms F − F_d; contact; max |τ| commanded.\n\n"
        + remedies_table(rows, force_N) + "\nWhere each loses regulation:\n\n" + "\n".join(lines) + "\n"
    )
