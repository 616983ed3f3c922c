"""Command line: ``vsadmit run`` (one case), ``vsadmit paper`` (the main job of ``make run``), ``vsadmit sweep``.

Argument parsing only; everything it runs is a function of the package.  Exit codes, the same in every command
(:data:`EXIT_CODES`): 0 done; 1 a run failed, its (partial) run folder written with why; 2 bad input or
environment (a flag, a ``--set``, a case file, a run folder, an output path that is a file, read-only or in use
by another command), one line on stderr naming the thing, the value and what is allowed, before anything is
run; 130 interrupted (Ctrl-C or SIGTERM), what was computed kept.  ``--debug`` shows the Python traceback
instead of the one line.  Every output folder is locked for the command's life (drake_vsadmit.files.lock);
stdout and stderr that fail (a closed ``| head``) lose no result (drake_vsadmit.files.process).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from drake_vsadmit.config import CONTROLLERS, ConfigError, resolve_config
from drake_vsadmit.files.lock import FolderError, FolderLock
from drake_vsadmit.files.process import Terminated, sigterm_as_interrupt, tolerant_std_streams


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
    from drake_vsadmit.analysis.metrics import metrics_table  # noqa: PLC0415 (heavy imports only when running)
    from drake_vsadmit.running.run_folder import BUILD_SYSTEM, check_out_dir, is_run_folder, run_case  # noqa: PLC0415

    config = resolve_config(args.case, _changes(args), args.set or [])
    out = Path(args.out) if args.out else Path("results") / "runs" / f"{config.case}_{config.controller}"
    if args.camera_video and config.camera.mode != "rendered":
        raise ConfigError("invalid --camera-video: it records the rendered camera; add --set camera.mode=rendered")
    check_out_dir(out, overwrite=args.overwrite)  # the whole command is valid before the folder is touched
    with FolderLock(out):
        had_run = is_run_folder(out)
        meshcat = _start_meshcat() if args.meshcat else None
        record = run_case(
            config,
            out,
            plot=not args.no_plot,
            strict=args.strict,
            overwrite=args.overwrite,
            meshcat=meshcat,
            camera_video=args.camera_video,
        )
        for w in record.metrics["warnings"]:
            print(f"vsadmit run: warning ({w['code']}): {w['message']}", file=sys.stderr)
        if not record.ok:
            if (record.metrics.get("failure") or {}).get("system") != BUILD_SYSTEM:
                kept = f"what it computed is in {out}"
            elif had_run:
                kept = f"nothing was simulated; the run already in {out} is left as it was"
            else:
                kept = f"nothing was simulated; {out}/metrics.json says why"
            print(f"vsadmit run: the run failed: {record.failure_message}; {kept}", file=sys.stderr)
            return 1
        if args.replay:
            from drake_vsadmit.reports.replay import write_replay  # noqa: PLC0415

            print(f"wrote {write_replay(out, out / 'replay.html')}")
    print(metrics_table({out.name: record.metrics}))
    print(f"wrote {out}/metrics.json, timeseries.npz, config.yaml" + ("" if args.no_plot else " and figures"))
    if args.camera_video:
        print(f"wrote {out}/camera.gif (rendered frames, detected features as rings, desired as squares)")
    if meshcat is not None and sys.stdin.isatty():
        input(f"The run is shown at {meshcat.web_url()}; press Enter to close it. ")
    return 0


def _start_meshcat():
    """A Meshcat server on localhost for ``--meshcat`` (prints where to open it)."""
    from pydrake.geometry import Meshcat, MeshcatParams  # noqa: PLC0415

    meshcat = Meshcat(MeshcatParams(host="localhost"))
    print(f"vsadmit run: Meshcat is at {meshcat.web_url()} (open it in a browser on this machine)", flush=True)
    return meshcat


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
    _output_folder(Path(args.out), "--out")
    with FolderLock(_output_folder(out, "--out")):
        outcomes = run_all(specs, out, workers=args.workers, plot=not args.no_plot)
        for o in outcomes:
            if o.error:
                print(f"FAILED {o.spec.name}: {o.error}", file=sys.stderr)
        table = comparison_table(group_metrics(outcomes), f"case{case}", CASE_CONTROLLERS[case])
        print(table)
        write_text_atomic(out / "comparison.md", table)
    return 1 if any(o.error for o in outcomes) else 0


def _output_folder(path: Path, flag: str) -> Path:
    """``path`` as an output folder: not a file, created if new, writable; ConfigError naming it otherwise."""
    from drake_vsadmit.running.run_folder import check_writable  # noqa: PLC0415

    if path.exists() and not path.is_dir():
        raise ConfigError(f"invalid {flag} {str(path)!r}: it is a file; allowed: a folder (new or existing)")
    return check_writable(path, flag)


def _output_file(path: Path, flag: str) -> Path:
    """``path`` as an output file: not a folder, in a folder that can be written; ConfigError naming it otherwise."""
    if path.is_dir():
        raise ConfigError(f"invalid {flag} {str(path)!r}: it is a folder; allowed: a file path")
    if path.parent.exists() and not path.parent.is_dir():
        raise ConfigError(f"invalid {flag} {str(path)!r}: {str(path.parent)!r} is a file, not a folder")
    _output_folder(path.parent, flag)
    return path


def _report_path(args: argparse.Namespace) -> Path:
    return Path(args.report) if args.report else Path(args.out) / "results.md"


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
        command = f"{info['command']}` (report re-rendered from {runs_file} by `vsadmit paper --report-only"
        report_path = _output_file(_report_path(args), "--report")
        with FolderLock(_output_folder(out, "--out")):
            report = write_results(outcomes, out, report_path, command, float(info["wall_time_s"]), seeds)
        print(f"rewrote {report} from {runs_file}")
        return 0
    _output_folder(out, "--out")
    report_path = _output_file(_report_path(args), "--report")
    specs = paper_runs(seeds=args.seeds, duration_s=args.duration)
    with FolderLock(_output_folder(out, "--out")):
        print(f"vsadmit paper: {len(specs)} runs on {args.workers or 'all'} worker processes", flush=True)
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


def _read_run_info(path: Path) -> dict:
    try:
        info = json.loads(path.read_text())
        return {"command": str(info["command"]), "wall_time_s": float(info["wall_time_s"])}
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ConfigError(f"invalid run folder: {path} is missing or corrupt ({type(e).__name__}: {e})") from None


def cmd_replay(args: argparse.Namespace) -> int:
    from drake_vsadmit.reports.replay import write_replay  # noqa: PLC0415

    html = Path(args.html) if args.html else Path(args.dir) / "replay.html"
    if not Path(args.dir).is_dir():
        raise ConfigError(f"invalid run folder {args.dir!r}: not a run folder of `vsadmit run` (no such folder)")
    _output_file(html, "--html")
    try:
        path = write_replay(Path(args.dir), html, fps=args.fps)
    except (FileNotFoundError, KeyError) as e:
        raise ConfigError(f"invalid run folder {args.dir!r}: not a run folder of `vsadmit run` ({e})") from None
    print(f"wrote {path} (open it in a browser; it needs no server and no network)")
    return 0


def cmd_diagram(args: argparse.Namespace) -> int:
    from drake_vsadmit.reports.system_diagrams import GraphvizMissingError, write_diagrams  # noqa: PLC0415

    try:
        written = write_diagrams(Path(args.out), dot_only=args.dot_only)
    except GraphvizMissingError as e:
        print(f"vsadmit diagram: {e}", file=sys.stderr)
        return 2
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from drake_vsadmit.running.sweep import make_executor, run_sweep  # noqa: PLC0415

    executor = make_executor(workers=args.workers, dask_scheduler=args.dask_scheduler, dask_local=args.dask_local)
    out = Path(args.out) if args.out else Path("results") / "sweeps" / Path(args.spec).stem
    result = run_sweep(Path(args.spec), out, executor=executor, save_timeseries=args.save_timeseries, plot=False)
    if not args.no_plot:
        from drake_vsadmit.reports.sweep_figures import write_sweep_figures  # noqa: PLC0415

        result.figures = write_sweep_figures(out)
    for row in result.failed_rows:
        print(f"vsadmit sweep: run {row['run_id']} ({row['controller']}, seed {row['seed']}) failed: {row['error']}",
              file=sys.stderr)  # fmt: skip
    n = len(result.figures)
    figures = f", {n} figure{'' if n == 1 else 's'} in {out}/figures" if n else ""
    print(
        f"wrote {out}/summary.csv ({len(result.rows)} runs: {result.ran} run now, {result.skipped} found finished; "
        f"{len(result.failed_rows)} failed){figures}"
    )
    return 1 if result.failed_rows else 0


def cmd_sweep_plot(args: argparse.Namespace) -> int:
    from drake_vsadmit.reports.sweep_figures import write_sweep_figures  # noqa: PLC0415

    written = write_sweep_figures(Path(args.dir))
    if not written:
        print(f"vsadmit sweep-plot: nothing to plot in {args.dir} (no finished ok run, or no swept field or metric "
              "that varies)", file=sys.stderr)  # fmt: skip
        return EXIT_BAD_INPUT
    print(f"wrote {len(written)} figures in {written[0].parent}")
    return 0


def cmd_studies(args: argparse.Namespace) -> int:
    import time  # noqa: PLC0415

    from drake_vsadmit.reports.studies import (  # noqa: PLC0415
        STUDIES,
        measure_scaling,
        record_camera_video,
        run_studies,
        write_studies_doc,
    )

    known = [s.name for s in STUDIES]
    unknown = [n for n in args.only or [] if n not in known]
    if unknown:
        raise ConfigError(f"invalid --only {unknown[0]!r}; allowed: {known}")
    start = time.perf_counter()
    out = Path(args.out)
    _output_file(Path(args.doc), "--doc")
    if args.doc_only:
        _has_study_results(out, STUDIES)
    else:
        _output_folder(out, "--out")
    runs = [] if args.doc_only else run_studies(out, names=args.only, workers=args.workers)
    if not args.doc_only and (not args.only or "pixels" in args.only):
        record_camera_video(out)
    scaling = [] if args.doc_only or args.no_scaling else measure_scaling(out)
    command = "vsadmit studies " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["studies"] else "vsadmit studies"
    doc = write_studies_doc(out, Path(args.doc), runs, scaling, command.strip(), time.perf_counter() - start)
    failed = sum(r.failed for r in runs)
    print(f"wrote {doc} ({time.perf_counter() - start:.0f} s; {sum(r.runs for r in runs)} runs, {failed} failed)")
    return 0


def _has_study_results(out: Path, studies: tuple) -> None:
    """``studies --doc-only`` must have something to report: at least one study folder with its summary.csv."""
    if not out.is_dir():
        raise ConfigError(f"invalid --out {str(out)!r}: no such folder; --doc-only reports the studies run there")
    if not any((out / spec / "summary.csv").is_file() for study in studies for spec in study.specs):
        raise ConfigError(
            f"invalid --out {str(out)!r}: no study there has a summary.csv; --doc-only would report every study "
            "as not run (run `vsadmit studies` first)"
        )


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors as one line and exit code 2 (like every other bad input)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: {message}\n")


def _number(kind: type, minimum: float, strict: bool) -> object:
    """An argparse type: a number of ``kind`` > minimum (strict) or >= minimum, finite."""
    allowed = f"{'an integer' if kind is int else 'a number'} {'>' if strict else '>='} {minimum:g}"

    def parse(text: str) -> object:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}; allowed: {allowed}") from None
        if not (math.isfinite(value) and (value > minimum if strict else value >= minimum)):
            raise argparse.ArgumentTypeError(f"{text!r}; allowed: {allowed}")
        return value

    parse.__name__ = allowed  # what argparse names in "invalid <type> value"
    return parse


_POSITIVE = _number(float, 0.0, strict=True)
_COUNT = _number(int, 1, strict=False)
_NATURAL = _number(int, 0, strict=False)


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show the Python traceback of an error")
    parser = _Parser(
        prog="vsadmit",
        parents=[common],
        description="Reproduce Huang et al. (2024), vision-based adaptive LT sliding-mode admittance control, "
        "in Drake.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser(
        "run",
        parents=[common],
        help="simulate one case and write metrics, time series and figures",
        description="Simulate one case file (cases/caseN.yaml) and write DIR/metrics.json, "
        "DIR/timeseries.npz, DIR/config.yaml and PNG figures.",
    )
    run.add_argument("--case", default="1", help="case number (cases/caseN.yaml) or a YAML path (default: 1)")
    run.add_argument(
        "--controller", choices=list(CONTROLLERS), default=None, help="controller (default: the case file's)"
    )
    run.add_argument("--out", default=None, help="output folder (default: results/runs/<case>_<controller>)")
    run.add_argument(
        "--overwrite", action="store_true", help="replace the run in a non-empty --out folder (it is cleared first)"
    )
    run.add_argument(
        "--strict", action="store_true", help="a run the health monitor warns about fails (exit code 1)"
    )
    run.add_argument("--duration", type=_POSITIVE, default=None, help="simulated time [s] (default: the case's, 20)")
    run.add_argument("--seed", type=_NATURAL, default=None, help="seed of every random draw (default: the case's, 0)")
    run.add_argument(
        "--rho",
        type=_POSITIVE,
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
    run.add_argument(
        "--meshcat", action="store_true", help="show the run live in Meshcat on localhost (arm, features, frustum)"
    )
    run.add_argument(
        "--camera-video",
        action="store_true",
        help="write DIR/camera.gif: the rendered camera's frames with detected and desired features "
        "(needs --set camera.mode=rendered)",
    )
    run.set_defaults(func=cmd_run)
    replay = sub.add_parser(
        "replay",
        parents=[common],
        help="write a self-contained 3-D replay (HTML) of a saved run",
        description="Replay the run saved in DIR (config.yaml, timeseries.npz from `vsadmit run`) in Meshcat and "
        "write a self-contained HTML page: arm, surface, the four features, the camera frustum, the tool path "
        "and the desired path. It opens offline in a browser.",
    )
    replay.add_argument("dir", help="a run folder written by `vsadmit run` or `vsadmit paper`")
    replay.add_argument("--html", default=None, help="output file (default: DIR/replay.html)")
    replay.add_argument("--fps", type=_POSITIVE, default=30.0, help="frames per second of the recording (default 30)")
    replay.set_defaults(func=cmd_replay)
    compare = sub.add_parser(
        "compare",
        parents=[common],
        help="run every controller of one case and compare with the paper",
        description="Run every controller of case N (1: LTASMC, ASMC, PVFC; 2: LTASMC with and without ADM; "
        "3: LTASMC, ASMC, PVFC) and print our metrics next to the paper's values with the ratio.",
    )
    compare.add_argument("--case", required=True, help="1, 2 or 3")
    compare.add_argument("--seeds", type=_COUNT, default=1, help="seeds per controller (default 1)")
    compare.add_argument("--duration", type=_POSITIVE, default=None, help="simulated time per run [s] (default 20)")
    compare.add_argument(
        "--out", default="results/compare", help="output folder (default: results/compare; OUT/caseN/ per case)"
    )
    compare.add_argument("--workers", type=_COUNT, default=None, help="worker processes (default: all cores)")
    compare.add_argument("--no-plot", action="store_true", help="skip the per-run figures")
    compare.set_defaults(func=cmd_compare)
    paper = sub.add_parser(
        "paper",
        parents=[common],
        help="the main job: all three cases, all controllers, figures, docs/results.md",
        description="Reproduce Section 5: Cases 1-3 with LTASMC, ASMC and PVFC (and LTASMC without ADM in Case "
        "2), the ambiguous readings, Case 3 and Case 1-with-noise over --seeds seeds in parallel processes; "
        "write results/<group>/<controller>/, results/figures/ (Figs. 4-8) and the report docs/results.md.",
    )
    paper.add_argument(
        "--seeds", type=_COUNT, default=6, help="seeds per controller in Case 3 and Case 1 with noise (default 6)"
    )
    paper.add_argument("--out", default="results", help="output folder (default: results)")
    paper.add_argument(
        "--report",
        default=None,
        help="report path (default: OUT/results.md; `make report` writes the committed docs/results.md)",
    )
    paper.add_argument("--duration", type=_POSITIVE, default=None, help="simulated time per run [s] (default 20)")
    paper.add_argument("--workers", type=_COUNT, default=None, help="worker processes (default: all cores)")
    paper.add_argument("--no-plot", action="store_true", help="skip the per-run figures (paper figures are drawn)")
    paper.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite the report and figures from OUT/runs.json of an earlier run, without simulating",
    )
    paper.set_defaults(func=cmd_paper)
    diagram = sub.add_parser(
        "diagram",
        parents=[common],
        help="render the system diagrams (Graphviz) of every controller configuration",
        description="Write diagrams/system_<controller>.{dot,svg,png} (the top-level Diagram) and "
        "diagrams/controller_<controller>.{dot,svg,png} (the controller block with its ports) from Drake's "
        "GetGraphvizString(). Rendering needs Graphviz's `dot` (Debian: apt-get install graphviz).",
    )
    diagram.add_argument("--out", default="diagrams", help="output folder (default: diagrams)")
    diagram.add_argument("--dot-only", action="store_true", help="write only the .dot text (no Graphviz needed)")
    diagram.set_defaults(func=cmd_diagram)
    sweep = sub.add_parser(
        "sweep",
        parents=[common],
        help="a parameter sweep from a YAML spec, on worker processes or a Dask cluster (resumable)",
        description="Run every combination of a spec's grid values and random draws for its controllers and seeds "
        "(spec format: drake_vsadmit/running/sweep.py, README 'Parameter sweeps'). Every run is validated before the "
        "first "
        "starts. Writes DIR/runs/<run_id>/ (config.yaml, metrics.json), DIR/summary.csv, DIR/figures/. Running the "
        "same command again skips the finished runs and reruns failed or missing ones.",
    )
    sweep.add_argument("spec", help="the sweep spec (YAML)")
    sweep.add_argument(
        "--out", default=None, metavar="DIR", help="output folder (default: results/sweeps/<spec name>)"
    )
    where = sweep.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=_COUNT, default=None, help="worker processes (default: all cores; 1: in this process)"
    )
    where.add_argument(
        "--dask-scheduler", default=None, metavar="ADDRESS", help="run on an existing Dask cluster, e.g. tcp://host:8786"
    )
    where.add_argument(
        "--dask-local", type=_COUNT, default=None, metavar="N",
        help="run on a Dask LocalCluster on 127.0.0.1 with N single-threaded worker processes",
    )  # fmt: skip
    sweep.add_argument("--save-timeseries", action="store_true", help="also write each run's timeseries.npz")
    sweep.add_argument("--no-plot", action="store_true", help="skip the figures at the end (vsadmit sweep-plot)")
    sweep.set_defaults(func=cmd_sweep)
    sweep_plot = sub.add_parser(
        "sweep-plot",
        parents=[common],
        help="the figures of a sweep folder: each metric against each swept field, heatmaps for two fields",
        description="Draw DIR/figures/vs_<field>.png (every metric against the field, one line per controller with "
        "its 95 % interval over seeds) and, when two fields are swept, DIR/figures/heatmap_<metric>.png, from "
        "DIR/summary.csv and DIR/spec.yaml.",
    )
    sweep_plot.add_argument("dir", help="a sweep folder written by `vsadmit sweep`")
    sweep_plot.set_defaults(func=cmd_sweep_plot)
    studies = sub.add_parser(
        "studies",
        parents=[common],
        help="the studies of studies/*.yaml (camera rate and latency, stiffness, friction, torque limits, noise, "
        "rendered camera) and docs/studies.md",
        description="Run (or resume) the sweeps of studies/*.yaml into OUT/<spec>/ and write the report of what "
        "they show (tables, figures, paragraphs computed from the runs).",
    )
    studies.add_argument("--out", default="results/studies", help="sweep folders (default: results/studies)")
    studies.add_argument("--doc", default="docs/studies.md", help="the report (default: docs/studies.md)")
    studies.add_argument("--only", action="append", metavar="NAME", help="run only this study (repeatable)")
    studies.add_argument("--workers", type=_COUNT, default=None, help="worker processes (default: all cores)")
    studies.add_argument("--no-scaling", action="store_true", help="skip the runs-per-minute measurement")
    studies.add_argument("--doc-only", action="store_true", help="rewrite the report from OUT without running")
    studies.set_defaults(func=cmd_studies)
    return parser


def main(argv: list[str] | None = None) -> int:
    """The command line; its exit code follows EXIT_CODES (README "Exit codes")."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")  # the command line only writes files; notebooks keep their own backend
    with tolerant_std_streams(), sigterm_as_interrupt():
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as e:  # argparse: --help (0) or a bad flag (2, its one line already printed)
            return int(e.code or 0)
        except KeyboardInterrupt:
            return EXIT_INTERRUPTED
        return _dispatch(args)


#: The one exit-code rule of every command.
EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_CODES = {
    EXIT_OK: "done",
    EXIT_RUN_FAILED: "a run failed (its folder is kept and says why)",
    EXIT_BAD_INPUT: "bad input or environment (one line naming the thing); nothing was run",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C or SIGTERM); what was computed is kept",
}


def _dispatch(args: argparse.Namespace) -> int:
    try:
        return args.func(args)
    except (ConfigError, FolderError) as e:
        if args.debug:
            raise
        print(f"vsadmit {args.command}: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as e:
        if args.debug:
            raise
        how = "SIGTERM" if isinstance(e, Terminated) else "interrupted"
        print(f"vsadmit {args.command}: {how}; what was computed is kept", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as e:  # the environment: a read-only or full disk, a path that is not a folder
        if args.debug:
            raise
        if e.filename is None:
            print(f"vsadmit {args.command}: {type(e).__name__}: {e} (--debug shows the traceback)", file=sys.stderr)
            return EXIT_RUN_FAILED
        print(f"vsadmit {args.command}: cannot use {str(e.filename)!r}: {e.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as e:  # the last net: one line, the traceback with --debug
        if args.debug:
            raise
        first = (str(e).strip().splitlines() or [""])[0]
        print(f"vsadmit {args.command}: {type(e).__name__}: {first} (--debug shows the traceback)", file=sys.stderr)
        return EXIT_RUN_FAILED


if __name__ == "__main__":
    sys.exit(main())
