"""``vsadmit paper`` (the paper's Section 5: every case and controller, figures and the report) and
``vsadmit compare`` (the controllers of one case against the paper's numbers)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from drake_vsadmit.cli.arguments import POSITIVE, SEEDS, WORKERS, Subparsers, path
from drake_vsadmit.cli.outputs import output_file, output_folder
from drake_vsadmit.config import ConfigError
from drake_vsadmit.files.lock import FolderLock


def add_compare_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit compare``: its flags, handled by :func:`cmd_compare`."""
    compare = sub.add_parser(
        "compare",
        parents=[common],
        help="run every controller of one case and compare with the paper",
        description="Run every controller of case N (1: LTASMC, ASMC, PVFC; 2: LTASMC with and without ADM; "
        "3: LTASMC, ASMC, PVFC) and print our metrics next to the paper's values with the ratio.",
    )
    compare.add_argument("--case", type=path, required=True, help="1, 2 or 3")
    compare.add_argument("--seeds", type=SEEDS, default=1, help="seeds per controller (default 1)")
    compare.add_argument("--duration", type=POSITIVE, default=None, help="simulated time per run [s] (default 20)")
    compare.add_argument(
        "--out",
        type=path,
        default="results/compare",
        help="output folder (default: results/compare; OUT/caseN/ per case)",
    )
    compare.add_argument("--workers", type=WORKERS, default=None, help="worker processes (default: all cores)")
    compare.add_argument("--no-plot", action="store_true", help="skip the per-run figures")
    compare.set_defaults(func=cmd_compare)


def cmd_compare(args: argparse.Namespace) -> int:
    from drake_vsadmit.files.atomic import write_text_atomic  # noqa: PLC0415
    from drake_vsadmit.reports.results import comparison_table  # noqa: PLC0415
    from drake_vsadmit.running.paper_suite import CASE_CONTROLLERS, RunSpec, group_metrics, run_all  # noqa: PLC0415

    case = str(args.case).removeprefix("case")
    if case not in CASE_CONTROLLERS:
        raise ConfigError(f"invalid --case {args.case!r}; allowed: one of {sorted(CASE_CONTROLLERS)}")
    specs = [
        RunSpec(f"case{case}", f"case{case}", c, seed=seed, duration_s=args.duration, save_timeseries=seed == 0)
        for seed in range(args.seeds)
        for c in CASE_CONTROLLERS[case]
    ]
    out = Path(args.out) / f"case{case}"
    output_folder(Path(args.out), "--out", batch=True)
    with FolderLock(output_folder(out, "--out", batch=True)):
        print(f"vsadmit compare: {len(specs)} runs on {args.workers or 'all'} worker processes", flush=True)
        outcomes = run_all(specs, out, workers=args.workers, plot=not args.no_plot)
        for o in outcomes:
            if o.error:
                print(f"FAILED {o.spec.name}: {o.error}", file=sys.stderr)
        table = comparison_table(group_metrics(outcomes), f"case{case}", CASE_CONTROLLERS[case])
        print(table)
        write_text_atomic(out / "comparison.md", table)
    return 1 if any(o.error for o in outcomes) else 0


def add_paper_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit paper``: its flags, handled by :func:`cmd_paper`."""
    paper = sub.add_parser(
        "paper",
        parents=[common],
        help="the main job: all three cases, all controllers, figures, docs/results.md",
        description="Reproduce Section 5: Cases 1-3 with LTASMC, ASMC and PVFC (and LTASMC without ADM in Case "
        "2), the ambiguous readings, Case 3 and Case 1-with-noise over --seeds seeds in parallel processes; "
        "write results/<group>/<controller>/, results/figures/ (Figs. 4-8) and the report docs/results.md.",
    )
    paper.add_argument(
        "--seeds", type=SEEDS, default=6, help="seeds per controller in Case 3 and Case 1 with noise (default 6)"
    )
    paper.add_argument("--out", type=path, default="results", help="output folder (default: results)")
    paper.add_argument(
        "--report",
        type=path,
        default=None,
        help="report path (default: OUT/results.md; `make report` writes the committed docs/results.md)",
    )
    paper.add_argument("--duration", type=POSITIVE, default=None, help="simulated time per run [s] (default 20)")
    paper.add_argument("--workers", type=WORKERS, default=None, help="worker processes (default: all cores)")
    paper.add_argument("--no-plot", action="store_true", help="skip the per-run figures (paper figures are drawn)")
    paper.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite the report and figures from OUT/runs.json of an earlier run, without simulating",
    )
    paper.set_defaults(func=cmd_paper)


def cmd_paper(args: argparse.Namespace) -> int:
    import time  # noqa: PLC0415

    from drake_vsadmit.analysis.metrics import metrics_table  # noqa: PLC0415
    from drake_vsadmit.files.atomic import write_json_atomic, write_text_atomic  # noqa: PLC0415
    from drake_vsadmit.reports.results import write_results  # noqa: PLC0415
    from drake_vsadmit.running.paper_suite import load_outcomes, paper_runs, run_all, save_outcomes  # noqa: PLC0415

    start = time.perf_counter()
    out = Path(args.out)
    runs_file = out / "runs.json"
    if out.exists() and not out.is_dir():
        raise ConfigError(f"invalid --out {str(out)!r}: it is a file; allowed: a folder (new or existing)")
    command = ("vsadmit paper " + " ".join(sys.argv[2:])) if sys.argv[1:2] == ["paper"] else "vsadmit paper"
    if args.report_only:
        if not runs_file.is_file():
            raise ConfigError(f"--report-only needs {runs_file} from an earlier `vsadmit paper --out {out}`")
        outcomes = load_outcomes(runs_file)
        if not outcomes:
            raise ConfigError(f"invalid {str(runs_file)!r}: it lists no runs; run `vsadmit paper --out {out}` again")
        seeds = 1 + max(o.spec.seed for o in outcomes)
        info = _read_run_info(out / "run_info.json")
        command = info["command"]
        report_path = output_file(_report_path(args), "--report")
        with FolderLock(output_folder(out, "--out", batch=True)):
            report = write_results(outcomes, out, report_path, command, float(info["wall_time_s"]), seeds,
                                   rerendered_from=runs_file)
        print(f"rewrote {report} from {runs_file}")
        return 0
    output_folder(out, "--out", batch=True)
    report_path = output_file(_report_path(args), "--report")
    specs = paper_runs(seeds=args.seeds, duration_s=args.duration)
    with FolderLock(output_folder(out, "--out", batch=True)):
        print(f"vsadmit paper: {len(specs)} runs", flush=True)
        progress = lambda m: print(m, flush=True)  # noqa: E731
        outcomes = run_all(specs, out, workers=args.workers, plot=not args.no_plot, progress=progress)
        save_outcomes(outcomes, runs_file)
        rows = {o.spec.name: o.metrics for o in outcomes if o.spec.seed == 0 and not o.error}
        write_text_atomic(
            out / "metrics.md",
            "# Metrics of the seed-0 runs of `vsadmit paper`\n\nDefinitions in docs/modelling.md.\n\n"
            + metrics_table(rows),
        )
        wall = time.perf_counter() - start
        write_json_atomic(out / "run_info.json", {"wall_time_s": wall, "command": command.strip()}, indent=None)
        report = write_results(outcomes, out, report_path, command.strip(), wall, args.seeds)
    print(
        f"wrote {report}, {out}/metrics.md, figures in {out}/figures and one folder per run "
        f"({time.perf_counter() - start:.0f} s)"
    )
    return 1 if any(o.error for o in outcomes) else 0


def _report_path(args: argparse.Namespace) -> Path:
    return Path(args.report) if args.report else Path(args.out) / "results.md"


def _read_run_info(path: Path) -> dict:
    try:
        info = json.loads(path.read_text())
        return {"command": str(info["command"]), "wall_time_s": float(info["wall_time_s"])}
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ConfigError(f"invalid run folder: {path} is missing or corrupt ({type(e).__name__}: {e})") from None
