"""The analyses of the studies (:mod:`drake_vsadmit.reports.studies`): each turns the ``summary.csv`` rows of a
study's sweeps into a table, a figure and a paragraph whose every number is computed from the runs.

1. camera rate x latency: where each controller stops converging or exceeds 0.5 N of force error, and the
   steady tangential error against the kinematic lag the delay alone predicts;
2. surface stiffness 1e3, 1e4, 1e5 N/m with the admittance tuned for 1e4 (3, friction: its own module,
   :mod:`drake_vsadmit.reports.friction_study`);
4. torque limits with and without the auxiliary dynamic model;
5. pixel and force noise x0, x1, x4, x16;
and real pixels against the analytic camera (the rendered camera, 30 Hz and 1 kHz).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from drake_vsadmit.analysis.metrics import METRICS
from drake_vsadmit.analysis.statistics import Summary, summarize
from drake_vsadmit.config import CONTROLLERS, load_config
from drake_vsadmit.files.atomic import write_atomic
from drake_vsadmit.files.markdown import md_cell
from drake_vsadmit.running.sweep_spec import load_spec

#: The sweep specs of the studies, ``<name>.yaml``.
STUDIES_DIR = Path(__file__).resolve().parents[2] / "studies"
#: A run "works" (study 1) when it completes, converges to 1 mm in the approach and keeps the force error below this.
FORCE_ERROR_LIMIT_N = 0.5

#: Rows of a sweep's summary.csv, as text.
Rows = list[dict[str, str]]


def as_number(text: object) -> float:
    try:
        return float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan


def controller_label(controller: str) -> str:
    return CONTROLLERS[controller].label if controller in CONTROLLERS else controller


def _select(rows: Rows, **where: object) -> Rows:
    def matches(r: dict[str, str]) -> bool:
        return all(as_number(r[k]) == v if isinstance(v, float) else r[k] == v for k, v in where.items())

    return [r for r in rows if matches(r)]


def _summary(rows: Rows, metric: str) -> Summary:
    return summarize([as_number(r.get(metric)) for r in rows if r.get("status") == "ok"])


def _cell(s: Summary, fmt: str = "{:.3g}") -> str:
    return s.text(fmt)


def _works(row: dict[str, str]) -> bool:
    return (
        row["status"] == "ok"
        and math.isfinite(as_number(row.get("convergence_time_s")))
        and as_number(row.get("max_force_error_N")) <= FORCE_ERROR_LIMIT_N
    )


def _savefig(fig, path: Path) -> Path:
    import io  # noqa: PLC0415

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    import matplotlib.pyplot as plt  # noqa: PLC0415

    plt.close(fig)
    data = buffer.getvalue()
    return write_atomic(path, lambda f: f.write(data))


def figure_ref(path: Path, doc_dir: Path, caption: str) -> str:
    return f"![{caption}]({os.path.relpath(path, doc_dir)})\n"


# ----------------------------------------------------------------------------------------------------------
# Study 1: camera rate x latency


def closed_form_feature_age_s(rate_period_s: float, latency_s: float, control_period_s: float) -> float:
    """The mean age of the features the controller uses, from the camera's delivery rule (docs/modelling.md,
    'Sampling and latency'): the latency rounded up to the control grid, L' = ⌈L/T⌉ T, one control tick (a
    delivered frame is used from the next tick) and, on average, half of the time a frame is held beyond that
    tick, (T_cam − T)/2: L' + (T_cam + T)/2.  At 1 kHz it is T, not the L + T_cam/2 + T of a continuous hold."""
    T = control_period_s
    rounded = math.ceil(latency_s / T - 1e-9) * T
    return rounded + 0.5 * (rate_period_s + T)


def _predicted_lag_m(age_s: float, config) -> float:
    """The rms tangential error that the delay alone predicts on the circle: a controller that tracks delayed
    features leads the path by v × (the mean age of the features it uses, the logged ``feature_age_s``)."""
    tr = config.trajectory
    return tr.circle_radius_m * abs(tr.circle_rate_rad_per_s) * age_s


def analyze_camera(data: dict[str, Rows], fig_dir: Path) -> str:
    import matplotlib.pyplot as plt  # noqa: PLC0415

    parts = []
    for spec_name, rows in data.items():
        config = load_config(_case_file(spec_name))
        periods = sorted({as_number(r["camera.sample_period_s"]) for r in rows})
        latencies = sorted({as_number(r["camera.latency_s"]) for r in rows})
        controllers = [c for c in CONTROLLERS if any(r["controller"] == c for r in rows)]
        seeds = len({r["seed"] for r in rows})
        parts.append(f"\n**{config.case}** ({seeds} seed{'s' if seeds > 1 else ''} per cell). Each cell: runs that "
                     f"work (complete, converge to 1 mm in the approach, max |F − F_d| ≤ {FORCE_ERROR_LIMIT_N} N) / "
                     "runs; max |F − F_d| [N], mean over seeds.\n")
        fig, axes = plt.subplots(1, len(controllers), figsize=(4.5 * len(controllers), 3.6), squeeze=False)
        failing: dict[str, list[str]] = {}
        lag_ratios: dict[str, list[float]] = {}
        age_errors: list[float] = []
        for ci, c in enumerate(controllers):
            header = "| rate \\ latency | " + " | ".join(f"{1e3 * lat:g} ms" for lat in latencies) + " |"
            lines = [f"*{controller_label(c)}*\n", header, "|---|" + "---|" * len(latencies)]
            for period in periods:
                cells = []
                for lat in latencies:
                    cell_rows = _select(rows, controller=c, **{"camera.sample_period_s": period,
                                                               "camera.latency_s": lat})
                    works = sum(_works(r) for r in cell_rows)
                    force = _summary(cell_rows, "max_force_error_N")
                    cells.append(f"{works}/{len(cell_rows)}; {force.text('{:.2g}') if force.n else 'n/a'}")
                    if works < len(cell_rows):
                        failing.setdefault(c, []).append(f"{1 / period:.0f} Hz + {1e3 * lat:g} ms")
                    tangential = _summary(cell_rows, "rms_tangential_error_m")
                    age = _summary(cell_rows, "mean_feature_age_s")
                    if age.n:
                        closed = closed_form_feature_age_s(period, lat, config.control.period_s)
                        age_errors.append(abs(age.mean / closed - 1.0))
                    if tangential.n and age.n and works == len(cell_rows):
                        lag_ratios.setdefault(c, []).append(tangential.mean / _predicted_lag_m(age.mean, config))
                lines.append(f"| {1 / period:.0f} Hz | " + " | ".join(cells) + " |")
            parts.append("\n".join(lines) + "\n")
            ax = axes[0, ci]
            for period in periods:
                means = [_summary(_select(rows, controller=c, **{"camera.sample_period_s": period,
                                                                 "camera.latency_s": lat}), "max_force_error_N").mean
                         for lat in latencies]
                ax.plot([1e3 * lat for lat in latencies], means, "o-", label=f"{1 / period:.0f} Hz")
            ax.axhline(FORCE_ERROR_LIMIT_N, color="k", lw=0.8, ls="--")
            ax.set_yscale("log")
            ax.set(title=controller_label(c), xlabel="latency [ms]", ylabel="max |F − F_d| [N]")
            ax.legend(fontsize=8)
        fig.suptitle(f"{config.case}: force error against camera latency, one line per camera rate")
        fig.tight_layout()
        path = _savefig(fig, fig_dir / f"camera_rate_latency_{config.case}.png")
        parts.append(figure_ref(path, fig_dir.parent, f"{config.case} camera rate x latency"))
        sentences = []
        for c in controllers:
            bad = failing.get(c, [])
            where = ", ".join(bad) if bad else "none of the combinations"
            sentences.append(f"{controller_label(c)} fails at {where}")
        text = "; ".join(sentences) + "."
        if lag_ratios:
            ratio_text = "; ".join(
                f"{controller_label(c)} {min(v):.2f}–{max(v):.2f}" for c, v in lag_ratios.items() if v
            )
            text += (
                " Where a controller works, its rms tangential error divided by the kinematic lag the delay "
                "alone predicts, v × (the mean logged age of the features it used, `mean_feature_age_s`), is: "
                + ratio_text + " (1 means the error is the delay's and nothing else)."
            )
        if age_errors:
            T = config.control.period_s
            continuous = (0.5 * T + T) / closed_form_feature_age_s(T, 0.0, T)
            text += (
                f" The logged mean ages agree with the delivery rule's L' + (T_cam + T_ctrl)/2 (L' the latency "
                f"rounded up to the control tick) to within {100 * max(age_errors):.2g} % in every cell; the "
                f"continuous-hold estimate L + T_cam/2 + T_ctrl would be {continuous:.2g}× too old at "
                f"{1 / T:.0f} Hz."
            )
        parts.append(text + "\n")
    return "\n".join(parts)


def _case_file(spec_name: str) -> Path:
    from drake_vsadmit.config import case_path  # noqa: PLC0415

    spec = load_spec(STUDIES_DIR / f"{spec_name}.yaml")
    return case_path(spec.case)


# ----------------------------------------------------------------------------------------------------------
# Studies 2-5 and the rendered camera: one table per study of metrics against the swept value


def _table(rows: Rows, field: str, values: list[float], labels: list[str], metrics: tuple[str, ...]) -> str:
    controllers = [c for c in CONTROLLERS if any(r["controller"] == c for r in rows)]
    header = "| controller | metric | " + " | ".join(md_cell(label) for label in labels) + " |"
    lines = [header, "|---|---|" + "---|" * len(values)]
    for c in controllers:
        for key in metrics:
            m = METRICS[key]
            cells = [_cell(_summary(_select(rows, controller=c, **{field: v}), key), m.fmt) for v in values]
            row = " | ".join(md_cell(x) for x in cells)
            lines.append(f"| {controller_label(c)} | {md_cell(m.heading)} | {row} |")
    return "\n".join(lines) + "\n"


def _lines_figure(rows: Rows, field: str, values: list[float], labels: list[str], metrics: tuple[str, ...],
                  path: Path, xlabel: str, log_y: tuple[bool, ...]) -> Path:
    import matplotlib.pyplot as plt  # noqa: PLC0415

    controllers = [c for c in CONTROLLERS if any(r["controller"] == c for r in rows)]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.5 * len(metrics), 3.6), squeeze=False)
    x = np.arange(len(values))
    for ax, key, log in zip(axes[0], metrics, log_y, strict=True):
        for c in controllers:
            s = [_summary(_select(rows, controller=c, **{field: v}), key) for v in values]
            mean = np.array([q.mean for q in s])
            low = np.array([q.low for q in s])
            high = np.array([q.high for q in s])
            ax.plot(x, mean, "o-", label=controller_label(c))
            if any(q.n > 1 for q in s):
                ax.fill_between(x, low, high, alpha=0.2)
        ax.set_xticks(x, labels)
        ax.set(xlabel=xlabel, ylabel=METRICS[key].heading)
        if log:
            ax.set_yscale("log")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _savefig(fig, path)


def _best(rows: Rows, field: str, value: float, metric: str) -> tuple[str, float]:
    """The controller with the smallest mean of ``metric`` at ``field = value``."""
    by = {}
    for c in CONTROLLERS:
        s = _summary(_select(rows, controller=c, **{field: value}), metric)
        if s.n:
            by[c] = s.mean
    best = min(by, key=by.get)
    return best, by[best]


def analyze_stiffness(data: dict[str, Rows], fig_dir: Path) -> str:
    rows = data["stiffness"]
    field = "surface.stiffness_N_per_m"
    values = sorted({as_number(r[field]) for r in rows})
    labels = [f"{v:.0e} N/m" for v in values]
    metrics = ("force_convergence_time_s", "max_force_error_N", "rms_force_error_N", "max_abs_torque_Nm")
    table = _table(rows, field, values, labels, metrics)
    fig = _lines_figure(rows, field, values, labels, metrics[:3], fig_dir / "stiffness.png", "surface K_e",
                        (False, True, True))
    model_k = load_config(_case_file("stiffness")).admittance.model_stiffness_N_per_m
    sentences = []
    for c in [c for c in CONTROLLERS if any(r["controller"] == c for r in rows)]:
        conv = [_summary(_select(rows, controller=c, **{field: v}), "force_convergence_time_s").mean for v in values]
        err = [_summary(_select(rows, controller=c, **{field: v}), "rms_force_error_N").mean for v in values]
        sentences.append(
            f"{controller_label(c)}: force settling "
            + ", ".join(f"{t:.2f} s" if math.isfinite(t) else "never" for t in conv)
            + " and rms force error " + ", ".join(f"{e:.2g} N" for e in err)
        )
    return (
        f"The admittance keeps K_e = {model_k:.0e} N/m (K_a = K_e/ρ); the surface is "
        + ", ".join(labels) + ". " + "; ".join(sentences) + " (in the order of the stiffnesses).\n\n" + table
        + "\n" + figure_ref(fig, fig_dir.parent, "stiffness mismatch")
    )


def analyze_torque(data: dict[str, Rows], fig_dir: Path) -> str:
    rows = data["torque_limit"]
    for r in rows:  # one number per run for the limit: the first joint's (all joints have the same limit)
        enabled = r["saturation.enabled"].strip().lower() in ("true", "1")
        r["limit"] = str(as_number(r["saturation.tau_max_Nm"].strip("[]").split(",")[0]) if enabled else math.inf)
    values = sorted({as_number(r["limit"]) for r in rows})
    labels = [f"±{v:g} Nm" if math.isfinite(v) else "none" for v in values]
    metrics = ("convergence_time_s", "convergence_time_x_s", "convergence_time_y_s", "convergence_time_z_s",
               "saturated_time_s")
    table = _table(rows, "limit", values, labels, metrics)
    fig = _lines_figure(rows, "limit", values, labels, metrics[:1] + metrics[-1:], fig_dir / "torque_limit.png",
                        "torque limit", (False, False))
    gains = []
    for v, label in zip(values, labels, strict=True):
        times = {}
        for c in ("ltasmc", "ltasmc-noadm"):
            runs = _select(rows, controller=c, limit=v)
            mean = _summary(runs, "convergence_time_s").mean
            failed = any(r.get("status") != "ok" for r in runs)
            times[c] = mean if math.isfinite(mean) else ("fails" if failed else "does not converge")
        with_adm, without = times["ltasmc"], times["ltasmc-noadm"]
        if isinstance(with_adm, float) and isinstance(without, float):
            gains.append(f"{label}: {without - with_adm:+.3f} s")
        else:
            shown = {c: t if isinstance(t, str) else f"{t:.3f} s" for c, t in times.items()}
            gains.append(f"{label}: with the ADM {shown['ltasmc']}, without {shown['ltasmc-noadm']}")
    return (
        "What the ADM buys, as the 1 mm approach convergence time without it minus with it (positive: the ADM "
        "converges sooner): " + "; ".join(gains) + ".\n\n" + _adm_failures(rows) + _adm_gains_check(data, rows)
        + table + "\n" + figure_ref(fig, fig_dir.parent, "torque limits")
    )


def _failure_text(row: dict[str, str]) -> str:
    """How a run failed, in words: its peak normal force and when, then the error that stopped it."""
    peak, when = as_number(row.get("max_normal_force_N", "")), as_number(row.get("max_normal_force_time_s", ""))
    pushed = f"drives the tool into the surface, F_n up to {peak:.3g} N at {when:.3g} s, then " if peak > 0 else ""
    return pushed + f"stops: {row.get('error') or 'failed'}"


def _adm_failures(rows: Rows) -> str:
    """A sentence per failed run of the torque-limit sweep: what went wrong, and why the ADM makes it (the ADM
    closes a PD on the saturation error, eqs. 27–28, of gains h₁ + h₂ and h₁h₂ in place of the loop's λ + φ and
    λφ: v's ξ terms are (λ + φ − h₁ − h₂) ξ̇′₁ + (λφ − h₁h₂) ξ′₁)."""
    failed = [r for r in rows if r.get("status") != "ok"]
    if not failed:
        return ""
    config = load_config(_case_file("torque_limit"))
    lt, adm = config.ltasmc, config.auxiliary_dynamics
    lam, phi, h1, h2 = lt.lambda_[0], lt.phi[0], adm.h1[0], adm.h2[0]
    items = []
    for r in failed:
        label = f"±{as_number(r['limit']):g} Nm" if math.isfinite(as_number(r["limit"])) else "no limit"
        items.append(f"{controller_label(r['controller'])} at {label} {_failure_text(r)}")
    return (
        "Failed: " + "; ".join(items) + f". Why: the ADM closes a PD on the saturation error (eqs. 27–28) whose "
        f"gains h₁ + h₂ = {h1 + h2:g} 1/s and h₁h₂ = {h1 * h2:g} 1/s² (h₁ = {h1:g}, h₂ = {h2:g}) replace the "
        f"feature loop's λ + φ = {lam + phi:g} and λφ = {lam * phi:g}; the torque law's ξ terms are "
        f"(λ + φ − h₁ − h₂) ξ̇′₁ + (λφ − h₁h₂) ξ′₁ = {lam + phi - h1 - h2:g} ξ̇′₁ {lam * phi - h1 * h2:+g} ξ′₁. "
        "While the limit binds, the lost torque builds up in ξ′₁, and the law drives the features (and the tool) "
        "after it, far past the surface.\n\n"
    )


def _adm_gains_check(data: dict[str, Rows], rows: Rows) -> str:
    """The run with h₁ + h₂ = λ + φ, h₁h₂ = λφ at the tightest limit, against the run without the ADM there."""
    check = data.get("torque_limit_adm_gains") or []
    if not check:
        return ""
    tight = min(as_number(r["limit"]) for r in rows)
    without = _summary(_select(rows, controller="ltasmc-noadm", limit=tight), "convergence_time_s")
    r = check[0]
    h1, h2 = r["auxiliary_dynamics.h1"].strip("[]").split(",")[0], r["auxiliary_dynamics.h2"].strip("[]").split(",")[0]
    got = as_number(r.get("convergence_time_s", ""))
    result = f"converges in {got:.3f} s" if math.isfinite(got) else _failure_text(r)
    return (
        f"Check ([`studies/torque_limit_adm_gains.yaml`](../studies/torque_limit_adm_gains.yaml)): with "
        f"h₁ = {as_number(h1):g}, h₂ = {as_number(h2):g}, so that h₁ + h₂ = λ + φ and h₁h₂ = λφ and the ADM's terms "
        f"cancel, LTASMC with the ADM at ±{tight:g} Nm {result}; without the ADM it converges in "
        f"{without.text('{:.3f}')} s.\n\n"
    )


def analyze_noise(data: dict[str, Rows], fig_dir: Path) -> str:
    rows = data["noise"]
    field = "camera.pixel_noise_std_px"
    values = sorted({as_number(r[field]) for r in rows})
    base = values[1] if len(values) > 1 else 1.0
    labels = [f"×{v / base:.0f}" for v in values]
    metrics = ("rms_force_error_N", "max_force_error_N", "torque_total_variation_Nm_per_s",
               "torque_power_above_50Hz_Nm2")
    table = _table(rows, field, values, labels, metrics)
    fig = _lines_figure(rows, field, values, labels, metrics[:1] + metrics[2:3] + metrics[3:],
                        fig_dir / "noise.png", "noise (× the paper's σ)", (True, True, True))
    worst = values[-1]
    best_force, v_force = _best(rows, field, worst, "rms_force_error_N")
    best_tv, v_tv = _best(rows, field, worst, "torque_total_variation_Nm_per_s")
    return (
        f"At ×{worst / base:.0f} the paper's noise the smallest rms force error is {controller_label(best_force)}'s "
        f"({v_force:.2g} N) and the least chattering (torque total variation) {controller_label(best_tv)}'s "
        f"({v_tv:.3g} Nm/s).\n\n" + table + "\n" + figure_ref(fig, fig_dir.parent, "noise")
    )


def analyze_pixels(data: dict[str, Rows], fig_dir: Path) -> str:
    parts = [
        "Each cell: the metric with the analytic camera and with the rendered one (RgbdSensor + marker detector) at "
        "the same frame rate; `realtime_factor` is simulated seconds per wall-clock second (the cost of rendering). "
        "Case 3's analytic camera has its 0.025 px noise, the rendered one the detector's own error.\n"
    ]
    for spec_name, rows in data.items():
        case = load_config(_case_file(spec_name)).case
        periods = sorted({as_number(r["camera.sample_period_s"]) for r in rows}, reverse=True)
        header = "| controller | camera | metric | " + " | ".join(
            f"analytic {1 / p:.0f} Hz | rendered {1 / p:.0f} Hz" for p in periods) + " |"
        lines = [f"\n**{case}**\n", header, "|---|---|---|" + "---|---|" * len(periods)]
        for c in [c for c in CONTROLLERS if any(r["controller"] == c for r in rows)]:
            for key in ("convergence_time_s", "max_force_error_N", "rms_force_error_N", "max_tangential_error_m",
                        "realtime_factor"):
                cells = []
                for p in periods:
                    for mode in ("analytic", "rendered"):
                        s = _summary(_select(rows, controller=c, **{"camera.mode": mode,
                                                                    "camera.sample_period_s": p}), key)
                        cells.append(_cell(s, METRICS[key].fmt))
                heading = md_cell(METRICS[key].heading)
                lines.append(f"| {controller_label(c)} | | {heading} | " + " | ".join(cells) + " |")
        parts.append("\n".join(lines) + "\n")
    return "\n".join(parts)
