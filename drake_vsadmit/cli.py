"""Command line: ``vsadmit run`` (one case) and ``vsadmit paper`` (the main job of ``make run``)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import yaml

from drake_vsadmit.config import CONTROLLERS, Config, ConfigError, case_path, dump_config, load_config, replace

TIMESERIES_KEYS = (
    "t",
    "q",
    "v",
    "tau_cmd",
    "tau_applied",
    "s",
    "s_true",
    "s_d",
    "s_r",
    "F_n",
    "F_meas",
    "F_d",
    "p_tool",
    "p_d",
    "p_r",
    "X_WC",
    "k",
    "xi",
    "r",
    "e_c",
)


def _json_value(x: object) -> object:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def resolve_config(
    case: str,
    controller: str | None = None,
    duration: float | None = None,
    seed: int | None = None,
    rho: float | None = None,
    overrides: list[str] | None = None,
) -> Config:
    """The configuration of a case file with command-line changes applied (and validated)."""
    config = load_config(case_path(case))
    changes: dict[str, object] = {}
    if controller is not None:
        changes["controller"] = controller
    if duration is not None:
        changes["simulation.duration_s"] = float(duration)
    if seed is not None:
        changes["seed"] = int(seed)
    if rho is not None:
        changes["admittance.rho"] = float(rho)
    for item in overrides or []:
        if "=" not in item:
            raise ConfigError(f"--set expects KEY=VALUE (dotted key, YAML value), got {item!r}")
        key, value = item.split("=", 1)
        changes[key.strip()] = yaml.safe_load(value)
    return replace(config, **changes) if changes else config


def run_case(config: Config, out_dir: Path, plot: bool = True, tag: str = "") -> dict[str, object]:
    """Simulate ``config`` and write metrics.json, timeseries.npz, config.yaml and figures into out_dir."""
    from drake_vsadmit.metrics import compute_metrics  # noqa: PLC0415 (heavy imports only when running)
    from drake_vsadmit.simulate import run_simulation  # noqa: PLC0415

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "config.yaml").write_text(dump_config(config))
    result = run_simulation(config)
    ts = result.timeseries
    metrics: dict[str, object] = dict(compute_metrics(ts, config))
    metrics.update(
        wall_time_s=result.wall_time_s,
        sim_time_s=result.sim_time_s,
        realtime_factor=result.realtime_factor,
        integrator=result.integrator,
        accuracy=config.simulation.simulator.accuracy,
        steps=result.steps,
        case=config.case,
        controller=config.controller,
        seed=config.seed,
        rho=config.admittance.rho,
    )
    (out_dir / "metrics.json").write_text(json.dumps({k: _json_value(v) for k, v in metrics.items()}, indent=2) + "\n")
    np.savez_compressed(out_dir / "timeseries.npz", **{k: ts[k] for k in TIMESERIES_KEYS})
    if plot:
        from drake_vsadmit.plots import write_case_figures  # noqa: PLC0415

        write_case_figures(ts, config, out_dir, tag=tag)
    return metrics


METRICS_TABLE_KEYS = (
    ("convergence_time_s", "convergence (1 mm) [s]", "{:.3f}"),
    ("image_convergence_time_s", "image convergence (1 px) [s]", "{:.3f}"),
    ("max_force_error_N", "max |F - F_d| [N]", "{:.2e}"),
    ("rms_force_error_N", "rms F error [N]", "{:.2e}"),
    ("max_tangential_error_m", "max tangential error [m]", "{:.2e}"),
    ("rms_tangential_error_m", "rms tangential error [m]", "{:.2e}"),
    ("max_error_vs_reference_m", "max |p - p_r| [m]", "{:.2e}"),
    ("torque_total_variation_Nm_per_s", "torque TV [Nm/s]", "{:.3g}"),
    ("max_abs_torque_Nm", "max |tau| [Nm]", "{:.3g}"),
    ("saturated_fraction", "saturated fraction", "{:.3f}"),
    ("final_force_error_N", "final |F - F_d| [N]", "{:.2e}"),
    ("realtime_factor", "real-time factor", "{:.2f}"),
)


def metrics_table(rows: dict[str, dict[str, object]]) -> str:
    """A Markdown table, one column per run."""
    names = list(rows)
    lines = ["| metric | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for key, label, fmt in METRICS_TABLE_KEYS:
        cells = []
        for name in names:
            v = rows[name].get(key)
            cells.append("n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt.format(v))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


#: The runs of ``vsadmit paper`` at present: Case 1 calibrated, and the literal readings of paper-notes 5.
PAPER_RUNS = (
    ("case1_ltasmc", "case1", {}),
    ("case1_ltasmc_rho1", "case1", {"admittance.rho": 1.0}),
    ("case1_ltasmc_literal", "case1_literal", {}),
)


def cmd_run(args: argparse.Namespace) -> int:
    config = resolve_config(args.case, args.controller, args.duration, args.seed, args.rho, args.set)
    out = Path(args.out) if args.out else Path("results") / f"{config.case}_{config.controller}"
    metrics = run_case(config, out, plot=not args.no_plot)
    print(metrics_table({out.name: metrics}))
    print(f"wrote {out}/metrics.json, timeseries.npz, config.yaml" + ("" if args.no_plot else " and figures"))
    return 0


def cmd_paper(args: argparse.Namespace) -> int:
    out = Path(args.out)
    rows: dict[str, dict[str, object]] = {}
    for name, case, changes in PAPER_RUNS:
        config = resolve_config(case, duration=args.duration)
        if changes:
            config = replace(config, **changes)
        print(f"== {name}: {config.case}, controller {config.controller}, rho {config.admittance.rho:g}", flush=True)
        rows[name] = run_case(config, out / name, plot=not args.no_plot, tag=name)
        print(f"   wall {rows[name]['wall_time_s']:.1f} s", flush=True)
    table = metrics_table(rows)
    (out / "metrics.md").write_text(
        "# Metrics of `vsadmit paper`\n\nGenerated by `vsadmit paper`; definitions in docs/modelling.md.\n\n" + table
    )
    print(table)
    print(f"wrote {out}/metrics.md and one folder per run")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vsadmit",
        description="Reproduce Huang et al. (2024), vision-based adaptive LT sliding-mode admittance control, "
        "in Drake.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run",
        help="simulate one case and write metrics, time series and figures",
        description="Simulate one case file (cases/caseN.yaml) and write DIR/metrics.json, "
        "DIR/timeseries.npz, DIR/config.yaml and PNG figures.",
    )
    run.add_argument("--case", default="1", help="case number (cases/caseN.yaml) or a YAML path (default: 1)")
    run.add_argument("--controller", choices=CONTROLLERS, default=None, help="controller (default: the case file's)")
    run.add_argument("--out", default=None, help="output folder (default: results/<case>_<controller>)")
    run.add_argument("--duration", type=float, default=None, help="simulated time [s] (default: the case's, 20)")
    run.add_argument("--seed", type=int, default=None, help="seed of every random draw (default: the case's, 0)")
    run.add_argument(
        "--rho",
        type=float,
        default=None,
        help="admittance stiffness ratio K_e/K_a (default 200; 1 = the paper's literal K_a = K_e)",
    )
    run.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override any configuration field, e.g. --set ltasmc.mu=[100,100,100,100,100,100,100,100]",
    )
    run.add_argument("--no-plot", action="store_true", help="skip the figures")
    run.set_defaults(func=cmd_run)
    paper = sub.add_parser(
        "paper",
        help="the main job: the paper's runs, with figures and a metrics table",
        description="Run the paper's cases (at present Case 1 with the calibrated and the "
        "literal admittance) and write results/<run>/ and results/metrics.md.",
    )
    paper.add_argument("--out", default="results", help="output folder (default: results)")
    paper.add_argument("--duration", type=float, default=None, help="simulated time per run [s] (default 20)")
    paper.add_argument("--no-plot", action="store_true", help="skip the figures")
    paper.set_defaults(func=cmd_paper)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as e:
        print(f"vsadmit: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
