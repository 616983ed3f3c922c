"""Command line: ``vsadmit run`` (one case) and ``vsadmit paper`` (the main job of ``make run``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from drake_vsadmit.config import CONTROLLERS, ConfigError, resolve_config
from drake_vsadmit.experiments import CASE_CONTROLLERS


def _changes(args: argparse.Namespace) -> dict[str, object]:
    """The configuration changes that ``vsadmit run``'s own flags stand for (``--set`` comes on top)."""
    changes: dict[str, object] = {}
    if args.controller is not None:
        changes["controller"] = args.controller
    if args.duration is not None:
        changes["simulation.duration_s"] = float(args.duration)
    if args.seed is not None:
        changes["seed"] = int(args.seed)
    if args.rho is not None:
        changes["admittance.rho"] = float(args.rho)
    return changes


def cmd_run(args: argparse.Namespace) -> int:
    from drake_vsadmit.metrics import metrics_table  # noqa: PLC0415 (heavy imports only when running)
    from drake_vsadmit.runs import run_case  # noqa: PLC0415

    config = resolve_config(args.case, _changes(args), args.set or [])
    out = Path(args.out) if args.out else Path("results") / f"{config.case}_{config.controller}"
    metrics = run_case(config, out, plot=not args.no_plot).metrics
    if args.replay:
        from drake_vsadmit.replay import write_replay  # noqa: PLC0415

        print(f"wrote {write_replay(out, out / 'replay.html')}")
    print(metrics_table({out.name: metrics}))
    print(f"wrote {out}/metrics.json, timeseries.npz, config.yaml" + ("" if args.no_plot else " and figures"))
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from drake_vsadmit.experiments import RunSpec, group_metrics, run_all  # noqa: PLC0415
    from drake_vsadmit.fileio import write_text_atomic  # noqa: PLC0415
    from drake_vsadmit.report import comparison_table  # noqa: PLC0415

    case = str(args.case).removeprefix("case")
    if case not in CASE_CONTROLLERS:
        raise ConfigError(f"--case must be one of {sorted(CASE_CONTROLLERS)}, got {args.case!r}")
    specs = [
        RunSpec(f"case{case}", f"case{case}", c, seed=seed, duration_s=args.duration, save_timeseries=seed == 0)
        for seed in range(args.seeds)
        for c in CASE_CONTROLLERS[case]
    ]
    out = Path(args.out)
    outcomes = run_all(specs, out, workers=args.workers, plot=not args.no_plot)
    for o in outcomes:
        if o.error:
            print(f"FAILED {o.spec.name}: {o.error}", file=sys.stderr)
    table = comparison_table(group_metrics(outcomes), f"case{case}", CASE_CONTROLLERS[case])
    print(table)
    write_text_atomic(out / f"case{case}" / "comparison.md", table)
    return 1 if any(o.error for o in outcomes) else 0


def _report_path(args: argparse.Namespace) -> Path:
    return Path(args.report) if args.report else Path(args.out) / "results.md"


def cmd_paper(args: argparse.Namespace) -> int:
    import time  # noqa: PLC0415

    from drake_vsadmit.experiments import load_outcomes, paper_runs, run_all, save_outcomes  # noqa: PLC0415
    from drake_vsadmit.fileio import write_json_atomic, write_text_atomic  # noqa: PLC0415
    from drake_vsadmit.metrics import metrics_table  # noqa: PLC0415
    from drake_vsadmit.report import write_results  # noqa: PLC0415

    start = time.perf_counter()
    out = Path(args.out)
    runs_file = out / "runs.json"
    command = ("vsadmit paper " + " ".join(sys.argv[2:])) if sys.argv[1:2] == ["paper"] else "vsadmit paper"
    if args.report_only:
        if not runs_file.is_file():
            raise ConfigError(f"--report-only needs {runs_file} from an earlier `vsadmit paper --out {out}`")
        outcomes = load_outcomes(runs_file)
        seeds = 1 + max(o.spec.seed for o in outcomes)
        info = json.loads((out / "run_info.json").read_text())
        command = f"{info['command']}` (report re-rendered from {runs_file} by `vsadmit paper --report-only"
        report = write_results(outcomes, out, _report_path(args), command, float(info["wall_time_s"]), seeds)
        print(f"rewrote {report} from {runs_file}")
        return 0
    specs = paper_runs(seeds=args.seeds, duration_s=args.duration)
    print(f"vsadmit paper: {len(specs)} runs on {args.workers or 'all'} worker processes", flush=True)
    outcomes = run_all(specs, out, workers=args.workers, plot=not args.no_plot, progress=lambda m: print(m, flush=True))
    out.mkdir(parents=True, exist_ok=True)
    save_outcomes(outcomes, runs_file)
    rows = {o.spec.name: o.metrics for o in outcomes if o.spec.seed == 0 and not o.error}
    write_text_atomic(
        out / "metrics.md",
        "# Metrics of the seed-0 runs of `vsadmit paper`\n\nDefinitions in docs/modelling.md.\n\n"
        + metrics_table(rows),
    )
    wall = time.perf_counter() - start
    write_json_atomic(out / "run_info.json", {"wall_time_s": wall, "command": command.strip()}, indent=None)
    report = write_results(outcomes, out, _report_path(args), command.strip(), wall, args.seeds)
    print(
        f"wrote {report}, {out}/metrics.md, figures in {out}/figures and one folder per run "
        f"({time.perf_counter() - start:.0f} s)"
    )
    return 1 if any(o.error for o in outcomes) else 0


def cmd_replay(args: argparse.Namespace) -> int:
    from drake_vsadmit.replay import write_replay  # noqa: PLC0415

    html = Path(args.html) if args.html else Path(args.dir) / "replay.html"
    try:
        path = write_replay(Path(args.dir), html, fps=args.fps)
    except (FileNotFoundError, KeyError) as e:
        print(f"vsadmit replay: {args.dir} is not a run folder of `vsadmit run` ({e})", file=sys.stderr)
        return 2
    print(f"wrote {path} (open it in a browser; it needs no server and no network)")
    return 0


def cmd_diagram(args: argparse.Namespace) -> int:
    from drake_vsadmit.graphviz import GraphvizMissingError, write_diagrams  # noqa: PLC0415

    try:
        written = write_diagrams(Path(args.out), dot_only=args.dot_only)
    except GraphvizMissingError as e:
        print(f"vsadmit diagram: {e}", file=sys.stderr)
        return 3
    print("wrote " + ", ".join(str(p) for p in written))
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
    run.add_argument(
        "--controller", choices=list(CONTROLLERS), default=None, help="controller (default: the case file's)"
    )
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
    run.add_argument("--replay", action="store_true", help="also write DIR/replay.html, a 3-D replay (Meshcat)")
    run.set_defaults(func=cmd_run)
    replay = sub.add_parser(
        "replay",
        help="write a self-contained 3-D replay (HTML) of a saved run",
        description="Replay the run saved in DIR (config.yaml, timeseries.npz from `vsadmit run`) in Meshcat and "
        "write a self-contained HTML page: arm, surface, the four features, the camera frustum, the tool path "
        "and the desired path. It opens offline in a browser.",
    )
    replay.add_argument("dir", help="a run folder written by `vsadmit run` or `vsadmit paper`")
    replay.add_argument("--html", default=None, help="output file (default: DIR/replay.html)")
    replay.add_argument("--fps", type=float, default=30.0, help="frames per second of the recording (default 30)")
    replay.set_defaults(func=cmd_replay)
    compare = sub.add_parser(
        "compare",
        help="run every controller of one case and compare with the paper",
        description="Run every controller of case N (1: LTASMC, ASMC, PVFC; 2: LTASMC with and without ADM; "
        "3: LTASMC, ASMC, PVFC) and print our metrics next to the paper's values with the ratio.",
    )
    compare.add_argument("--case", required=True, help="1, 2 or 3")
    compare.add_argument("--seeds", type=int, default=1, help="seeds per controller (default 1)")
    compare.add_argument("--duration", type=float, default=None, help="simulated time per run [s] (default 20)")
    compare.add_argument("--out", default="results", help="output folder (default: results)")
    compare.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    compare.add_argument("--no-plot", action="store_true", help="skip the per-run figures")
    compare.set_defaults(func=cmd_compare)
    paper = sub.add_parser(
        "paper",
        help="the main job: all three cases, all controllers, figures, docs/results.md",
        description="Reproduce Section 5: Cases 1-3 with LTASMC, ASMC and PVFC (and LTASMC without ADM in Case "
        "2), the ambiguous readings, Case 3 and Case 1-with-noise over --seeds seeds in parallel processes; "
        "write results/<group>/<controller>/, results/figures/ (Figs. 4-8) and the report docs/results.md.",
    )
    paper.add_argument(
        "--seeds", type=int, default=6, help="seeds per controller in Case 3 and Case 1 with noise (default 6)"
    )
    paper.add_argument("--out", default="results", help="output folder (default: results)")
    paper.add_argument(
        "--report",
        default=None,
        help="report path (default: OUT/results.md; `make report` writes the committed docs/results.md)",
    )
    paper.add_argument("--duration", type=float, default=None, help="simulated time per run [s] (default 20)")
    paper.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    paper.add_argument("--no-plot", action="store_true", help="skip the per-run figures (paper figures are drawn)")
    paper.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite the report and figures from OUT/runs.json of an earlier run, without simulating",
    )
    paper.set_defaults(func=cmd_paper)
    diagram = sub.add_parser(
        "diagram",
        help="render the system diagrams (Graphviz) of every controller configuration",
        description="Write diagrams/system_<controller>.{dot,svg,png} (the top-level Diagram) and "
        "diagrams/controller_<controller>.{dot,svg,png} (the controller block with its ports) from Drake's "
        "GetGraphvizString(). Rendering needs Graphviz's `dot` (Debian: apt-get install graphviz).",
    )
    diagram.add_argument("--out", default="diagrams", help="output folder (default: diagrams)")
    diagram.add_argument("--dot-only", action="store_true", help="write only the .dot text (no Graphviz needed)")
    diagram.set_defaults(func=cmd_diagram)
    return parser


def main(argv: list[str] | None = None) -> int:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")  # the command line only writes files; notebooks keep their own backend
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as e:
        print(f"vsadmit: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
