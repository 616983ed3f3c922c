"""``vsadmit sweep`` (a parameter sweep from a YAML spec), ``vsadmit sweep-plot`` (its figures) and
``vsadmit studies`` (the sweeps of studies/*.yaml and the report of what they show)."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from drake_vsadmit.cli.arguments import WORKERS, Subparsers, path
from drake_vsadmit.cli.exit_codes import EXIT_BAD_INPUT
from drake_vsadmit.cli.outputs import output_file, output_folder
from drake_vsadmit.config import ConfigError
from drake_vsadmit.files.lock import FolderLock


def add_sweep_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit sweep``: its flags, handled by :func:`cmd_sweep`."""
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
    sweep.add_argument("spec", type=path, help="the sweep spec (YAML)")
    sweep.add_argument(
        "--out", type=path, default=None, metavar="DIR", help="output folder (default: results/sweeps/<spec name>)"
    )
    where = sweep.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=WORKERS, default=None, help="worker processes (default: all cores; 1: in this process)"
    )
    where.add_argument(
        "--dask-scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on an existing Dask cluster, e.g. tcp://host:8786",
    )
    where.add_argument(
        "--dask-local", type=WORKERS, default=None, metavar="N",
        help="run on a Dask LocalCluster on 127.0.0.1 with N single-threaded worker processes",
    )  # fmt: skip
    sweep.add_argument("--save-timeseries", action="store_true", help="also write each run's timeseries.npz")
    sweep.add_argument("--no-plot", action="store_true", help="skip the figures at the end (vsadmit sweep-plot)")
    sweep.set_defaults(func=cmd_sweep)


def cmd_sweep(args: argparse.Namespace) -> int:
    from drake_vsadmit.running.batch import make_executor  # noqa: PLC0415
    from drake_vsadmit.running.sweep import run_sweep  # noqa: PLC0415

    executor = make_executor(workers=args.workers, dask_scheduler=args.dask_scheduler, dask_local=args.dask_local)
    out = Path(args.out) if args.out else Path("results") / "sweeps" / Path(args.spec).stem
    result = run_sweep(Path(args.spec), out, executor=executor, save_timeseries=args.save_timeseries)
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


def add_sweep_plot_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit sweep-plot``: its flags, handled by :func:`cmd_sweep_plot`."""
    sweep_plot = sub.add_parser(
        "sweep-plot",
        parents=[common],
        help="the figures of a sweep folder: each metric against each swept field, heatmaps for two fields",
        description="Draw DIR/figures/vs_<field>.png (every metric against the field, one line per controller with "
        "its 95 % interval over seeds) and, when two fields are swept, DIR/figures/heatmap_<metric>.png, from "
        "DIR/summary.csv and DIR/spec.yaml.",
    )
    sweep_plot.add_argument("dir", type=path, help="a sweep folder written by `vsadmit sweep`")
    sweep_plot.set_defaults(func=cmd_sweep_plot)


def cmd_sweep_plot(args: argparse.Namespace) -> int:
    from drake_vsadmit.reports.sweep_figures import write_sweep_figures  # noqa: PLC0415

    written = write_sweep_figures(Path(args.dir))
    if not written:
        print(f"vsadmit sweep-plot: nothing to plot in {args.dir} (no finished ok run, or no swept field or metric "
              "that varies)", file=sys.stderr)  # fmt: skip
        return EXIT_BAD_INPUT
    print(f"wrote {len(written)} figures in {written[0].parent}")
    return 0


def add_studies_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit studies``: its flags, handled by :func:`cmd_studies`."""
    studies = sub.add_parser(
        "studies",
        parents=[common],
        help="the studies of studies/*.yaml (camera rate and latency, stiffness, friction, torque limits, noise, "
        "rendered camera) and docs/studies.md",
        description="Run (or resume) the sweeps of studies/*.yaml into OUT/<spec>/ and write the report of what "
        "they show (tables, figures, paragraphs computed from the runs).",
    )
    studies.add_argument("--out", type=path, default="results/studies", help="sweep folders (default: results/studies)")
    studies.add_argument("--doc", type=path, default="docs/studies.md", help="the report (default: docs/studies.md)")
    studies.add_argument("--only", action="append", metavar="NAME", help="run only this study (repeatable)")
    studies.add_argument("--workers", type=WORKERS, default=None, help="worker processes (default: all cores)")
    studies.add_argument("--no-scaling", action="store_true", help="skip the runs-per-minute measurement")
    studies.add_argument("--doc-only", action="store_true", help="rewrite the report from OUT without running")
    studies.set_defaults(func=cmd_studies)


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
    output_file(Path(args.doc), "--doc")
    if args.doc_only:
        _has_study_results(out, STUDIES)
    else:
        output_folder(out, "--out", batch=True)
    # One `vsadmit studies` writes a studies folder at a time (its sweeps lock their own folders inside it).
    with contextlib.nullcontext() if args.doc_only else FolderLock(out):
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
