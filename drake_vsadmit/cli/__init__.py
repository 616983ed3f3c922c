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
The parser and the dispatch are :mod:`~drake_vsadmit.cli.commands`; this module imports nothing heavy, so that
the ``vsadmit`` script's own import of it is instant and :func:`main` loads the rest with Ctrl-C held
(drake_vsadmit.files.process.signals_held): a Ctrl-C in the seconds pydrake takes to import ends the command
with 130 and its one line, not with the signal itself.
"""

from __future__ import annotations

import signal
import sys

from drake_vsadmit.cli.exit_codes import EXIT_BAD_INPUT, EXIT_CODES, EXIT_INTERRUPTED, EXIT_OK, EXIT_RUN_FAILED
from drake_vsadmit.files.process import exit_interrupted, ignore_late_signals, signals_held

__all__ = ["EXIT_BAD_INPUT", "EXIT_CODES", "EXIT_INTERRUPTED", "EXIT_OK", "EXIT_RUN_FAILED", "build_parser", "main"]


def main(argv: list[str] | None = None) -> int:
    """The command line; its exit code follows EXIT_CODES (README "Exit codes").  Called without ``argv`` it is
    the program (the ``vsadmit`` script, ``python -m drake_vsadmit``): once its command is done, a late Ctrl-C
    no longer changes the exit code (drake_vsadmit.files.process.ignore_late_signals), and an interrupted one
    ends at once with 130 (drake_vsadmit.files.process.exit_interrupted)."""
    held: list[int] = []
    code = None
    try:
        with signals_held() as held:
            import matplotlib  # noqa: PLC0415

            matplotlib.use("Agg")  # the command line only writes files; notebooks keep their own backend
            from drake_vsadmit.cli import commands  # noqa: PLC0415  (config, and with it pydrake)
        if not held:
            code = commands.run(argv)
    except KeyboardInterrupt as e:  # in the instant between the handlers of signals_held and of commands.run
        held.append(signal.SIGTERM if str(e) == "SIGTERM" else signal.SIGINT)
    if code is None:
        words = [a for a in (sys.argv[1:] if argv is None else argv) if not a.startswith("-")]
        how = "SIGTERM" if held[0] == signal.SIGTERM else "interrupted"
        print(f"vsadmit{' ' + words[0] if words else ''}: {how} while starting; nothing was run", file=sys.stderr)
        code = EXIT_INTERRUPTED
    if argv is None:
        ignore_late_signals()
        if code == EXIT_INTERRUPTED:
            exit_interrupted(code)
    return code


def __getattr__(name: str) -> object:
    """``build_parser``, ``SUBCOMMANDS``: :mod:`~drake_vsadmit.cli.commands`'s, imported when first asked for."""
    if name in ("build_parser", "SUBCOMMANDS"):
        from drake_vsadmit.cli import commands  # noqa: PLC0415

        return getattr(commands, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
