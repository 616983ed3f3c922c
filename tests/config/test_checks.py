"""The checks sections are made of: one line naming the field, the value and what is allowed."""

import math

import pytest

from drake_vsadmit.config.checks import ConfigError, finite, nonnegative, positive, require, vector, windows


def test_require_names_field_value_and_what_is_allowed():
    require(True, "a.b", 1, "anything")
    with pytest.raises(ConfigError) as info:
        require(False, "a.b", "x", "a number")
    assert str(info.value) == "invalid configuration: a.b = 'x'; allowed: a number"


@pytest.mark.parametrize(
    ("x", "ok"),
    [
        (1, True),
        (-2.5, True),
        (0.0, True),
        (math.nan, False),
        (math.inf, False),
        (True, False),
        ("1", False),
        (None, False),
        ([1.0], False),
    ],
)
def test_finite_takes_only_finite_ints_and_floats(x, ok):
    assert finite(x) is ok


def test_positive_and_nonnegative_bounds():
    positive("p", 1e-300)
    nonnegative("n", 0.0)
    with pytest.raises(ConfigError, match=r"^invalid configuration: p = 0; allowed: a finite number > 0$"):
        positive("p", 0)
    with pytest.raises(ConfigError, match=r"^invalid configuration: n = -1e-300; allowed: a finite number >= 0$"):
        nonnegative("n", -1e-300)


def test_vector_checks_length_then_each_element_by_index():
    vector("v", [1.0, -2.0], 2)
    vector("v", [], None)
    with pytest.raises(ConfigError, match=r"^invalid configuration: v = 3; allowed: a list of numbers$"):
        vector("v", 3, 2)
    with pytest.raises(ConfigError, match=r"v = \[1\.0\]; allowed: a list of exactly 2 numbers \(got 1\)"):
        vector("v", [1.0], 2)
    with pytest.raises(ConfigError, match=r"v\[1\] = nan; allowed: a finite number$"):
        vector("v", [1.0, math.nan], 2)
    with pytest.raises(ConfigError, match=r"v\[2\] = 0\.0; allowed: a finite number > 0"):
        vector("v", [1.0, 2.0, 0.0], 3, each=positive)
    vector("v", [0.0, 0.0], 2, each=nonnegative)


@pytest.mark.parametrize(
    ("value", "width", "message"),
    [
        ([[0.0, 1.0], [2.0, 0.5]], 2, None),
        ([[1, 0.0, 1.0]], 3, None),
        ({"a": 1}, 2, "w = {'a': 1}; allowed: a list of windows"),
        ([[0.0, 1.0, 2.0]], 2, "w[0] = [0.0, 1.0, 2.0]; allowed: [start_s, duration_s]"),
        ([[0.0, math.inf]], 2, "w[0] = [0.0, inf]; allowed: [start_s, duration_s], finite numbers"),
        ([[0.0, 1.0], [-1.0, 1.0]], 2, "w[1] = [-1.0, 1.0]; allowed: [start_s, duration_s] with start >= 0 and"),
        ([[1, 0.0, 0.0]], 3, "w[0] = [1, 0.0, 0.0]; allowed: [feature 1..N, start_s, duration_s] with start >= 0"),
    ],
)
def test_windows(value, width, message):
    if message is None:
        windows("w", value, width)
        return
    with pytest.raises(ConfigError) as info:
        windows("w", value, width)
    assert str(info.value).startswith(f"invalid configuration: {message}")
