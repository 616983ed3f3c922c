"""Command line: ``vsadmit run`` (one case), ``vsadmit paper`` (the main job of ``make run``), ``vsadmit sweep``.

Argument parsing only; everything it runs is a function of the package.  Exit codes, the same in every command
(:data:`EXIT_CODES`): 0 done; 1 a run failed, its (partial) run folder written with why; 2 bad input or
environment (a flag, a ``--set``, a case file, a run folder, an output path that is a file, read-only or in use
by another command), one line on stderr naming the thing, the value and what is allowed, before anything is
run; 130 interrupted (Ctrl-C or SIGTERM), what was computed kept.  ``--debug`` shows the Python traceback
instead of the one line.  Every output folder is locked for the command's life (drake_vsadmit.files.lock);
stdout and stderr that fail (a closed ``| head``) lose no result (drake_vsadmit.files.process).

A subcommand is one function ``add_<name>_parser(sub, common)`` that adds its parser to ``sub`` (with
``parents=[common]``, its flags, and ``set_defaults(func=cmd_<name>)``), beside its handler ``cmd_<name>(args)
-> int`` (the exit code), in the module of this package it belongs with: :mod:`~drake_vsadmit.cli.run`
(``run``, ``replay``), :mod:`~drake_vsadmit.cli.paper` (``paper``, ``compare``), :mod:`~drake_vsadmit.cli.sweep`
(``sweep``, ``sweep-plot``, ``studies``), :mod:`~drake_vsadmit.cli.diagram`, :mod:`~drake_vsadmit.cli.lcm`
(``cell``, ``control``), or a new one.  Listing it in
:data:`SUBCOMMANDS` makes it part of ``vsadmit``.  Handlers import what they run inside the function, so that
``vsadmit --help`` and a bad flag stay fast; output paths are checked with :mod:`~drake_vsadmit.cli.outputs`.
"""

from __future__ import annotations

import argparse
import sys

from drake_vsadmit.cli.arguments import Parser
from drake_vsadmit.cli.diagram import add_diagram_parser
from drake_vsadmit.cli.exit_codes import EXIT_BAD_INPUT, EXIT_CODES, EXIT_INTERRUPTED, EXIT_OK, EXIT_RUN_FAILED
from drake_vsadmit.cli.lcm import add_cell_parser, add_control_parser
from drake_vsadmit.cli.paper import add_compare_parser, add_paper_parser
from drake_vsadmit.cli.run import add_replay_parser, add_run_parser
from drake_vsadmit.cli.sweep import add_studies_parser, add_sweep_parser, add_sweep_plot_parser
from drake_vsadmit.config import ConfigError
from drake_vsadmit.files.lock import FolderError
from drake_vsadmit.files.process import Terminated, sigterm_as_interrupt, tolerant_std_streams

__all__ = ["EXIT_BAD_INPUT", "EXIT_CODES", "EXIT_INTERRUPTED", "EXIT_OK", "EXIT_RUN_FAILED", "build_parser", "main"]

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
