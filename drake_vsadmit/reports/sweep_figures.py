"""``vsadmit sweep-plot``: the figures of a sweep folder, from its spec.yaml and summary.csv.

- ``figures/vs_<field>.png`` for each swept field: one panel per metric, the metric against the field, one line
  per controller: the mean and 95 % interval (Student t, :func:`drake_vsadmit.analysis.statistics.summarize`) over the
  runs at that value, i.e. over the seeds and, when other fields are swept too, over their values (the
  marginal effect of the field);
- ``figures/heatmap_<metric>.png`` when exactly two fields are swept: the mean of the metric over the seeds in
  each cell of the two fields, one panel per controller, one colour scale for all.

Only runs with status ok count; metrics with no finite value, or the same value in every run (nothing to
show), are left out.  Matplotlib draws off-screen (Agg canvas); every PNG is written atomically.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from drake_vsadmit.analysis.metrics import METRICS
from drake_vsadmit.analysis.statistics import summarize
from drake_vsadmit.config import ConfigError
from drake_vsadmit.files.atomic import write_atomic
from drake_vsadmit.running.run_folder import STATUS_OK
from drake_vsadmit.running.sweep import FIGURES_DIR, SPEC_FILE, SUMMARY_FILE, load_summary

COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:gray")
#: Panels per row of a vs_<field> figure.
PANEL_COLUMNS = 4
#: Largest heatmap (cells along either axis) whose cells are annotated with their value.
ANNOTATE_UP_TO = 10


def _number(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def _axis_values(rows: list[dict[str, str]], column: str) -> tuple[list[str], bool]:
    """The distinct values of a column, sorted if they are all numbers (then True), else in order of appearance."""
    values = list(dict.fromkeys(r[column] for r in rows))
    numeric = all(math.isfinite(_number(v)) for v in values)
    return (sorted(values, key=_number) if numeric else values), numeric


def _label(text: str) -> str:
    x = _number(text)
    return f"{x:.4g}" if math.isfinite(x) else text


def plotted_metrics(rows: list[dict[str, str]]) -> list[str]:
    """The metrics worth a panel: finite somewhere, and not the same in every run."""
    out = []
    for key in METRICS:
        values = {v for v in (_number(r.get(key, "")) for r in rows) if math.isfinite(v)}
        if len(values) > 1:
            out.append(key)
    return out


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    return write_atomic(path, lambda f: fig.savefig(f, format="png", dpi=90))


def plot_metric_against(rows: list[dict[str, str]], field: str, metric: str, controllers: list[str], ax) -> None:
    """One panel: ``metric`` against ``field``, mean and 95 % interval per controller."""
    values, numeric = _axis_values(rows, field)
    xs = np.array([_number(v) for v in values]) if numeric else np.arange(len(values), dtype=float)
    for i, controller in enumerate(controllers):
        mine = [r for r in rows if r["controller"] == controller]
        stats = [summarize([_number(r[metric]) for r in mine if r[field] == v]) for v in values]
        mean = np.array([s.mean for s in stats])
        if not np.isfinite(mean).any():
            continue
        color = COLORS[i % len(COLORS)]
        ax.plot(xs, mean, "o-", color=color, lw=1.2, ms=3, label=controller)
        ax.fill_between(xs, [s.low for s in stats], [s.high for s in stats], color=color, alpha=0.2, lw=0)
    if numeric and len(xs) > 1 and xs.min() > 0 and xs.max() / xs.min() >= 100:
        ax.set_xscale("log")
    if not numeric:
        ax.set_xticks(xs, [_label(v) for v in values], rotation=30, fontsize=7)
    ax.set_xlabel(field)
    ax.set_title(METRICS[metric].heading, fontsize=8)
    ax.tick_params(labelsize=7)


def plot_heatmap(
    rows: list[dict[str, str]], fields: tuple[str, str], metric: str, controller: str, ax, vmin: float, vmax: float
):
    """One panel: the mean of ``metric`` over the seeds in each (fields[0], fields[1]) cell of a controller."""
    (x_field, y_field) = fields
    x_values, _ = _axis_values(rows, x_field)
    y_values, _ = _axis_values(rows, y_field)
    mine = [r for r in rows if r["controller"] == controller]
    grid = np.full((len(y_values), len(x_values)), np.nan)
    for j, y in enumerate(y_values):
        for i, x in enumerate(x_values):
            grid[j, i] = summarize([_number(r[metric]) for r in mine if r[x_field] == x and r[y_field] == y]).mean
    image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", vmin=vmin, vmax=vmax, cmap="viridis")
    ax.set_xticks(range(len(x_values)), [_label(v) for v in x_values], rotation=30, fontsize=7)
    ax.set_yticks(range(len(y_values)), [_label(v) for v in y_values], fontsize=7)
    ax.set_xlabel(x_field)
    ax.set_ylabel(y_field)
    ax.set_title(controller, fontsize=9)
    if len(x_values) <= ANNOTATE_UP_TO and len(y_values) <= ANNOTATE_UP_TO:
        for j in range(len(y_values)):
            for i in range(len(x_values)):
                if math.isfinite(grid[j, i]):
                    light = vmax > vmin and (grid[j, i] - vmin) / (vmax - vmin) > 0.6  # viridis is light at the top
                    color = "k" if light else "w"
                    ax.text(i, j, f"{grid[j, i]:.3g}", ha="center", va="center", fontsize=6, color=color)
    return image


def write_sweep_figures(out_dir: Path | str) -> list[Path]:
    """Write the figures of a sweep folder into DIR/figures (module docstring); returns the files written."""
    out_dir = Path(out_dir)
    spec, all_rows = load_summary(out_dir)
    needed = ["status", "controller", *spec.swept_fields]
    missing = [c for c in needed if all_rows and c not in all_rows[0]]
    if missing:
        raise ConfigError(
            f"invalid sweep folder {str(out_dir)!r}: its {SUMMARY_FILE} has no column {missing[0]!r}; allowed: the "
            f"{SUMMARY_FILE} that `vsadmit sweep` wrote for its {SPEC_FILE}"
        )
    figures = out_dir / FIGURES_DIR
    if figures.exists() and not figures.is_dir():
        raise ConfigError(f"invalid sweep folder {str(out_dir)!r}: {str(figures)!r} is a file; allowed: a folder")
    rows = [r for r in all_rows if r["status"] == STATUS_OK]
    metrics = plotted_metrics(rows)
    fields = spec.swept_fields
    if not rows or not metrics or not fields:
        return []
    controllers = [c for c in spec.controllers if any(r["controller"] == c for r in rows)]
    written = []
    n_rows = math.ceil(len(metrics) / PANEL_COLUMNS)
    for field in fields:
        n_cols = min(PANEL_COLUMNS, len(metrics))
        fig = Figure(figsize=(4.0 * n_cols, 3.0 * n_rows), layout="constrained")
        axes = fig.subplots(n_rows, n_cols, squeeze=False).ravel()
        for ax, metric in zip(axes, metrics, strict=False):
            plot_metric_against(rows, field, metric, controllers, ax)
        for ax in axes[len(metrics) :]:
            ax.set_visible(False)
        handles, labels = axes[0].get_legend_handles_labels()
        if handles:
            fig.legend(handles, labels, loc="outside upper right", fontsize=8)
        fig.suptitle(f"{len(rows)} runs against {field}: mean and 95 % interval over seeds and other swept fields")
        written.append(_save(fig, figures / f"vs_{field}.png"))
    if len(fields) == 2:
        for metric in metrics:
            values = [_number(r[metric]) for r in rows]
            finite = [v for v in values if math.isfinite(v)]
            fig = Figure(figsize=(4.0 * len(controllers) + 1.0, 3.6), layout="constrained")
            axes = fig.subplots(1, len(controllers), squeeze=False).ravel()
            image = None
            for ax, controller in zip(axes, controllers, strict=True):
                image = plot_heatmap(rows, fields, metric, controller, ax, min(finite), max(finite))
            fig.colorbar(image, ax=list(axes), label=METRICS[metric].heading)
            fig.suptitle(f"{METRICS[metric].heading}: mean over seeds")
            written.append(_save(fig, figures / f"heatmap_{metric}.png"))
    return written
