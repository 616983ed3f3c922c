"""``vsadmit run`` (one case into a run folder) and ``vsadmit replay`` (a saved run folder as a 3-D replay)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drake_vsadmit.cli.arguments import NATURAL, POSITIVE, Subparsers, path
from drake_vsadmit.cli.outputs import output_file
from drake_vsadmit.config import CONTROLLERS, ConfigError, resolve_config
from drake_vsadmit.files.lock import FolderLock


def add_run_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit run``: its flags, handled by :func:`cmd_run`."""
    run = sub.add_parser(
        "run",
        parents=[common],
        help="simulate one case and write metrics, time series and figures",
        description="Simulate one case file (cases/caseN.yaml) and write DIR/metrics.json, "
        "DIR/timeseries.npz, DIR/config.yaml and PNG figures.",
    )
    run.add_argument(
        "--case", type=path, default="1", help="case number (cases/caseN.yaml) or a YAML path (default: 1)"
    )
    run.add_argument(
        "--controller", choices=list(CONTROLLERS), default=None, help="controller (default: the case file's)"
    )
    run.add_argument("--out", type=path, default=None, help="output folder (default: results/runs/<case>_<controller>)")
    run.add_argument(
        "--overwrite", action="store_true", help="replace the run in a non-empty --out folder (it is cleared first)"
    )
    run.add_argument("--strict", action="store_true", help="a run the health monitor warns about fails (exit code 1)")
    run.add_argument("--duration", type=POSITIVE, default=None, help="simulated time [s] (default: the case's, 20)")
    run.add_argument("--seed", type=NATURAL, default=None, help="seed of every random draw (default: the case's, 0)")
    run.add_argument(
        "--rho",
        type=POSITIVE,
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


def add_replay_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit replay``: its flags, handled by :func:`cmd_replay`."""
    replay = sub.add_parser(
        "replay",
        parents=[common],
        help="write a self-contained 3-D replay (HTML) of a saved run",
        description="Replay the run saved in DIR (config.yaml, timeseries.npz from `vsadmit run`) in Meshcat and "
        "write a self-contained HTML page: arm, surface, the four features, the camera frustum, the tool path "
        "and the desired path. It opens offline in a browser.",
    )
    replay.add_argument("dir", type=path, help="a run folder written by `vsadmit run` or `vsadmit paper`")
    replay.add_argument("--html", type=path, default=None, help="output file (default: DIR/replay.html)")
    replay.add_argument("--fps", type=POSITIVE, default=30.0, help="frames per second of the recording (default 30)")
    replay.set_defaults(func=cmd_replay)


def cmd_replay(args: argparse.Namespace) -> int:
    from drake_vsadmit.reports.replay import write_replay  # noqa: PLC0415

    html = Path(args.html) if args.html else Path(args.dir) / "replay.html"
    if not Path(args.dir).is_dir():
        raise ConfigError(f"invalid run folder {args.dir!r}: not a run folder of `vsadmit run` (no such folder)")
    output_file(html, "--html")
    try:
        path = write_replay(Path(args.dir), html, fps=args.fps)
    except (FileNotFoundError, KeyError) as e:
        raise ConfigError(f"invalid run folder {args.dir!r}: not a run folder of `vsadmit run` ({e})") from None
    print(f"wrote {path} (open it in a browser; it needs no server and no network)")
    return 0
