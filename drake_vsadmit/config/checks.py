"""The error a bad configuration raises and the checks each section's ``validate`` is made of.

Every check names the field by its dotted path (``camera.features_W_m[2]``), the value and what is allowed, in
one line: ``invalid configuration: <field> = <value>; allowed: <what>``.
"""

import math
from collections.abc import Callable


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the field and what is allowed."""


def require(cond: bool, name: str, value: object, allowed: str) -> None:
    """Raise :class:`ConfigError` for the field ``name`` holding ``value`` unless ``cond``."""
    if not cond:
        raise ConfigError(f"invalid configuration: {name} = {value!r}; allowed: {allowed}")


def finite(x: object) -> bool:
    """Whether ``x`` is a finite int or float (not a bool, which YAML and Python would let through as 0/1)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))


def positive(name: str, x: float) -> None:
    require(finite(x) and x > 0, name, x, "a finite number > 0")


def nonnegative(name: str, x: float) -> None:
    require(finite(x) and x >= 0, name, x, "a finite number >= 0")


def vector(name: str, v: list, n: int | None, each: Callable[[str, float], None] | None = None) -> None:
    """A list of numbers, exactly ``n`` of them (unless None), each passing ``each`` (:func:`positive`,
    :func:`nonnegative`) or else finite; elements are named ``name[i]``."""
    require(isinstance(v, list), name, v, "a list of numbers")
    if n is not None:
        require(len(v) == n, name, v, f"a list of exactly {n} numbers (got {len(v)})")
    for i, x in enumerate(v):
        if each is not None:
            each(f"{name}[{i}]", x)
        else:
            require(finite(x), f"{name}[{i}]", x, "a finite number")


def windows(name: str, value: list, width: int) -> None:
    """Time windows ``[start_s, duration_s]`` (``width`` 2) or ``[feature, start_s, duration_s]`` (3)."""
    require(isinstance(value, list), name, value, "a list of windows")
    for i, w in enumerate(value):
        what = "[start_s, duration_s]" if width == 2 else "[feature 1..N, start_s, duration_s]"
        require(isinstance(w, list) and len(w) == width, f"{name}[{i}]", w, what)
        require(all(finite(x) for x in w), f"{name}[{i}]", w, f"{what}, finite numbers")
        start, duration = w[-2], w[-1]
        require(start >= 0 and duration > 0, f"{name}[{i}]", w, f"{what} with start >= 0 and duration > 0")
