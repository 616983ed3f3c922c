"""``vsadmit cell`` and ``vsadmit control``: the two halves of the boundary as processes on the LCM bus
(docs/deploy.md).  Both take ``vsadmit run``'s configuration flags, ``--lcm-url`` and ``--lockstep``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drake_vsadmit.cli.arguments import POSITIVE, Subparsers, path
from drake_vsadmit.config import CONTROLLERS, Config, ConfigError, resolve_config
from drake_vsadmit.config.lcm import check_lcm_url
from drake_vsadmit.files.lock import FolderLock


def _add_lcm_arguments(p: argparse.ArgumentParser, process: str) -> None:
    """The flags the two processes share."""
    p.add_argument("--case", type=path, default="1", help="case number (cases/caseN.yaml) or a YAML path (default: 1)")
    p.add_argument("--controller", choices=list(CONTROLLERS), default=None, help="controller (default: the case's)")
    p.add_argument("--duration", type=POSITIVE, default=None, help="simulated time [s] (default: the case's, 20)")
    p.add_argument(
        "--out", type=path, default=None, help=f"output folder (default: results/lcm/<case>_<controller>_{process})"
    )
    p.add_argument("--overwrite", action="store_true", help="replace the run in a non-empty --out folder")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override any configuration field")
    p.add_argument("--lcm-url", default=None, help="the LCM bus URL (default: the configuration's lcm.url)")
    p.add_argument("--lockstep", action="store_true", help="the cell advances one period per command (for tests)")


def add_cell_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit cell``: its flags, handled by :func:`cmd_cell`."""
    cell = sub.add_parser(
        "cell",
        parents=[common],
        help="the simulated cell as a process on the LCM bus (run `vsadmit control` beside it)",
        description="Simulate the cell (arm, surface, camera, wrist sensor and the arm's driver) in real time, "
        "publish its status, wrench and features on LCM, apply the commands, hold the arm when they stop; "
        "write the run folder of the true plant (docs/deploy.md).",
    )
    _add_lcm_arguments(cell, "cell")
    cell.set_defaults(func=cmd_cell)


def add_control_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit control``: its flags, handled by :func:`cmd_control`."""
    control = sub.add_parser(
        "control",
        parents=[common],
        help="the controller as a process on the LCM bus, driven by `vsadmit cell`'s status",
        description="Run the control blocks on the cell's LCM messages and publish the torque commands; write a "
        "run folder with the real-time figures (metrics.json's realtime section; docs/deploy.md).",
    )
    _add_lcm_arguments(control, "control")
    control.set_defaults(func=cmd_control)


def _config(args: argparse.Namespace) -> Config:
    changes: dict[str, object] = {}
    if args.controller is not None:
        changes["controller"] = args.controller
    if args.duration is not None:
        changes["simulation.duration_s"] = float(args.duration)
    if args.lcm_url is not None:
        check_lcm_url("--lcm-url", args.lcm_url)
    config = resolve_config(args.case, changes, args.set or [])
    url, flag = (args.lcm_url, "--lcm-url") if args.lcm_url is not None else (config.lcm.url, "lcm.url")
    if url.startswith("memq://"):  # LCM's in-memory bus joins the threads of one process: the two never meet
        raise ConfigError(
            f"invalid {flag} {url!r}: memq is a bus inside one process, and the cell and the controller are two "
            "processes (each would wait lcm.start_timeout_s for the other, then blame it); allowed: a bus between "
            "processes, e.g. udpm://239.255.76.67:7667?ttl=0"
        )
    return config


def _out(args: argparse.Namespace, config: Config, process: str) -> Path:
    from drake_vsadmit.running.run_folder import check_out_dir  # noqa: PLC0415

    out = Path(args.out) if args.out else Path("results") / "lcm" / f"{config.case}_{config.controller}_{process}"
    return check_out_dir(out, overwrite=args.overwrite)


def cmd_cell(args: argparse.Namespace) -> int:
    from drake_vsadmit.running.lcm_cell import run_cell  # noqa: PLC0415
    from drake_vsadmit.running.run_folder import clear_run_folder, is_run_folder  # noqa: PLC0415

    config = _config(args)
    out = _out(args, config, "cell")
    with FolderLock(out):
        if args.overwrite and is_run_folder(out):
            clear_run_folder(out)
        metrics = run_cell(config, out, lockstep=args.lockstep, url=args.lcm_url)
    if metrics["status"] != "ok":
        print(f"vsadmit cell: {metrics['failure']['reason']}; what it simulated is in {out}", file=sys.stderr)
        return 1
    held = f"; the driver held the arm for {metrics['hold_ticks']} ticks" if metrics["hold_ticks"] else ""
    print(f"wrote {out} ({metrics['sim_time_s']:.3f} s simulated in {metrics['wall_time_s']:.1f} s{held})")
    return 0


def cmd_control(args: argparse.Namespace) -> int:
    from drake_vsadmit.running.lcm_control import run_control  # noqa: PLC0415
    from drake_vsadmit.running.run_folder import clear_run_folder, is_run_folder  # noqa: PLC0415

    config = _config(args)
    out = _out(args, config, "control")
    with FolderLock(out):
        if args.overwrite and is_run_folder(out):
            clear_run_folder(out)
        metrics = run_control(config, out, url=args.lcm_url)
    if metrics["status"] != "ok":
        print(f"vsadmit control: {metrics['failure']['reason']}; what it computed is in {out}", file=sys.stderr)
        return 1
    rt = metrics["realtime"]
    print(
        f"wrote {out} ({rt['ticks']} ticks; compute p50 {rt['compute_us_p50']:.0f} µs, p99 "
        f"{rt['compute_us_p99']:.0f} µs, late {100 * rt['late_tick_fraction']:.1f} %)"
    )
    return 0
