"""What every subcommand's parser is made of: the parser class whose errors are one line, and argparse types
for the numbers flags take."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable


class Parser(argparse.ArgumentParser):
    """argparse, with its errors as one line and exit code 2 (like every other bad input)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: {message}\n")


def number(
    kind: type, minimum: float, strict: bool, maximum: float | None = None, why: str = ""
) -> Callable[[str], object]:
    """An argparse type: a number of ``kind`` > minimum (strict) or >= minimum, finite, and at most ``maximum``
    (``why``: the reason for the maximum, in the message)."""
    allowed = f"{'an integer' if kind is int else 'a number'} {'>' if strict else '>='} {minimum:g}"
    if maximum is not None:
        allowed += f" and <= {maximum:g}" + (f" ({why})" if why else "")

    def parse(text: str) -> object:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}; allowed: {allowed}") from None
        if not (math.isfinite(value) and (value > minimum if strict else value >= minimum)):
            raise argparse.ArgumentTypeError(f"{text!r}; allowed: {allowed}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"{text!r}; allowed: {allowed}")
        return value

    parse.__name__ = allowed  # what argparse names in "invalid <type> value"
    return parse


#: A finite number > 0 (durations, rates, ratios).
POSITIVE = number(float, 0.0, strict=True)
#: An integer >= 1 (seeds per controller, worker processes).
COUNT = number(int, 1, strict=False)
#: The most seeds per controller of compare and paper: each is a run, so 10**4 is days on a workstation.
MAX_SEEDS = 10**4
SEEDS = number(int, 1, strict=False, maximum=MAX_SEEDS, why="each seed is one more run per controller")
#: The most local worker processes: each holds its own pydrake (about 200 MB); beyond a few per core they only
#: compete for the cores.
MAX_WORKERS = 4 * (os.cpu_count() or 1)
WORKERS = number(int, 1, strict=False, maximum=MAX_WORKERS,
                 why=f"4 per core on these {os.cpu_count() or 1} cores; each is a process of about 200 MB")  # fmt: skip
#: An integer >= 0 (a seed).
NATURAL = number(int, 0, strict=False)


def path(text: str) -> str:
    """An argparse type: a path that is not empty (nor only spaces).  ``Path("")`` is ``.``: an empty ``--out``
    (an unset shell variable, ``--out "$OUT"``) would write into the current folder or the default one."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}; allowed: a non-empty path")
    return text


path.__name__ = "a non-empty path"

#: What ``build_parser`` hands each subcommand's ``add_*_parser``: the subparsers of ``vsadmit`` and the parent
#: parser of the flags every subcommand has (``--debug``).
Subparsers = argparse._SubParsersAction  # noqa: SLF001 (argparse has no public name for it)
