"""Markdown helpers shared by every generated table (reports, metric tables)."""

from __future__ import annotations

import math


def md_cell(text: object) -> str:
    """Text for a Markdown table cell: a literal '|' (as in |F - F_d|) must not split the cell."""
    return str(text).replace("|", "\\|")


def format_number(x: object, fmt: str = "{:.3g}") -> str:
    """``fmt`` applied to a finite number; "n/a" for None, NaN and ±inf."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return fmt.format(x)
