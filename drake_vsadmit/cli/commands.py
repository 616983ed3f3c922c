"""The ``vsadmit`` parser (one subparser per entry of :data:`SUBCOMMANDS`) and the dispatch of its subcommand, with
the one exit-code rule (the package docstring)."""

from __future__ import annotations

import argparse
import signal
import sys

from drake_vsadmit.cli.arguments import Parser
from drake_vsadmit.cli.diagram import add_diagram_parser
from drake_vsadmit.cli.exit_codes import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_RUN_FAILED
from drake_vsadmit.cli.lcm import add_cell_parser, add_control_parser
from drake_vsadmit.cli.paper import add_compare_parser, add_paper_parser
from drake_vsadmit.cli.run import add_replay_parser, add_run_parser
from drake_vsadmit.cli.sweep import add_studies_parser, add_sweep_parser, add_sweep_plot_parser
from drake_vsadmit.config import ConfigError
from drake_vsadmit.files.lock import FolderError
from drake_vsadmit.files.process import Terminated, interrupt_received, sigterm_as_interrupt, tolerant_std_streams

#: Every subcommand's ``add_*_parser``, in the order ``vsadmit --help`` lists them.
SUBCOMMANDS = (
    add_run_parser,
    add_replay_parser,
    add_compare_parser,
    add_paper_parser,
    add_diagram_parser,
    add_sweep_parser,
    add_sweep_plot_parser,
    add_studies_parser,
    add_cell_parser,
    add_control_parser,
)


def build_parser() -> argparse.ArgumentParser:
    """The ``vsadmit`` parser: ``--debug`` on every level and one subparser per entry of :data:`SUBCOMMANDS`."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show the Python traceback of an error")
    parser = Parser(
        prog="vsadmit",
        parents=[common],
        description="Reproduce Huang et al. (2024), vision-based adaptive LT sliding-mode admittance control, "
        "in Drake.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for add_parser in SUBCOMMANDS:
        add_parser(sub, common)
    return parser


def run(argv: list[str] | None = None) -> int:
    """Parse ``argv`` and run its subcommand; the exit code follows EXIT_CODES (README "Exit codes")."""
    with tolerant_std_streams(), sigterm_as_interrupt():
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as e:  # argparse: --help (0) or a bad flag (2, its one line already printed)
            return int(e.code or 0)
        except KeyboardInterrupt as e:
            return _interrupted(None, signal.SIGTERM if isinstance(e, Terminated) else signal.SIGINT)
        return _dispatch(args)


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
        return _interrupted(args.command, signal.SIGTERM if isinstance(e, Terminated) else signal.SIGINT)
    except Exception as e:  # the last net: one line, the traceback with --debug
        if args.debug:
            raise
        if interrupt_received() is not None:
            # What a signal broke on its way (ImportError: initialization failed, from a compiled module whose
            # initialisation it cut short) is the interruption, not a failure of its own.
            return _interrupted(args.command, interrupt_received())
        if isinstance(e, OSError) and e.filename is not None:  # the environment: a read-only or full disk, ...
            print(f"vsadmit {args.command}: cannot use {str(e.filename)!r}: {e.strerror}", file=sys.stderr)
            return EXIT_BAD_INPUT
        first = (str(e).strip().splitlines() or [""])[0] if not isinstance(e, OSError) else str(e)
        print(f"vsadmit {args.command}: {type(e).__name__}: {first} (--debug shows the traceback)", file=sys.stderr)
        return EXIT_RUN_FAILED


def _interrupted(command: str | None, signum: int) -> int:
    """The one line of Ctrl-C or SIGTERM (``signum``) and its exit code."""
    how = "SIGTERM" if signum == signal.SIGTERM else "interrupted"
    print(f"vsadmit{' ' + command if command else ''}: {how}; what was computed is kept", file=sys.stderr)
    return EXIT_INTERRUPTED
