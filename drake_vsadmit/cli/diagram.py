"""``vsadmit diagram``: the system diagrams (Graphviz) of every controller configuration."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drake_vsadmit.cli.arguments import Subparsers, path
from drake_vsadmit.cli.outputs import output_folder


def add_diagram_parser(sub: Subparsers, common: argparse.ArgumentParser) -> None:
    """``vsadmit diagram``: its flags, handled by :func:`cmd_diagram`."""
    diagram = sub.add_parser(
        "diagram",
        parents=[common],
        help="render the system diagrams (Graphviz) of every controller configuration",
        description="Write diagrams/system_<controller>.{dot,svg,png} (the top-level Diagram) and "
        "diagrams/controller_<controller>.{dot,svg,png} (the controller block with its ports) from Drake's "
        "GetGraphvizString(). Rendering needs Graphviz's `dot` (Debian: apt-get install graphviz).",
    )
    diagram.add_argument("--out", type=path, default="diagrams", help="output folder (default: diagrams)")
    diagram.add_argument("--dot-only", action="store_true", help="write only the .dot text (no Graphviz needed)")
    diagram.set_defaults(func=cmd_diagram)


def cmd_diagram(args: argparse.Namespace) -> int:
    from drake_vsadmit.reports.system_diagrams import GraphvizMissingError, write_diagrams  # noqa: PLC0415

    output_folder(Path(args.out), "--out")  # a file or a read-only folder, named before anything is built
    try:
        written = write_diagrams(Path(args.out), dot_only=args.dot_only)
    except GraphvizMissingError as e:
        print(f"vsadmit diagram: {e}", file=sys.stderr)
        return 2
    print("wrote " + ", ".join(str(p) for p in written))
    return 0
