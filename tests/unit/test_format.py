"""Values rounded to their uncertainty, checked against the ``uncertainties`` package."""

from __future__ import annotations

import math
import re

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from uncertainties import ufloat

from brdffit._format import decimal_place, format_at, relative_percent, round_to_error, value_with_error


@pytest.mark.parametrize(
    ("value", "error", "expected"),
    [
        (0.0126318, 0.000428, ("0.01263", "0.00043")),
        (0.2, 0.00996, ("0.200", "0.010")),  # the error's rounding carries into a new digit
        (12345.6, 123.0, ("12350", "120")),
        (1.5, 0.25, ("1.50", "0.25")),
        (-3.14159, 0.0021, ("-3.1416", "0.0021")),
        (1.23456e-5, 4.3e-7, ("1.235e-05", "4.3e-07")),
        (2.5e7, 3.1e5, ("2.500e+07", "3.1e+05")),
        (0.0, 0.012, ("0.000", "0.012")),
    ],
)
def test_worked_examples(value, error, expected):
    assert round_to_error(value, error) == expected


@pytest.mark.parametrize("error", [None, 0.0, math.nan, math.inf, -1.0])
def test_an_unknown_error_keeps_six_significant_digits(error):
    assert round_to_error(0.0126318, error) == ("0.0126318", None)
    assert value_with_error(0.0126318, error) == "0.0126318"
    assert relative_percent(0.0126318, error) == ""


def test_text_forms():
    assert value_with_error(0.0126318, 0.000428) == "0.01263 ± 0.00043"
    assert relative_percent(0.0126318, 0.000428) == "3.4%"
    assert format_at(math.nan, 3) == "nan" and format_at(None, 3) == "—"


def _parse_uncertainties(text: str) -> tuple[float, float]:
    """``'0.01263+/-0.00043'`` or ``'(1.235+/-0.043)e-05'`` → (value, error) as floats."""
    match = re.fullmatch(r"\(?([-+0-9.]+)\+/-([0-9.]+)\)?(?:e([-+]\d+))?", text)
    assert match, text
    scale = 10.0 ** int(match[3] or 0)
    return float(match[1]) * scale, float(match[2]) * scale


@settings(max_examples=300, deadline=None)
@given(
    mantissa=st.floats(1.0, 9.99),
    exponent=st.integers(-9, 8),
    relative=st.floats(1e-4, 0.5),
    negative=st.booleans(),
)
def test_the_rounding_agrees_with_uncertainties(mantissa, exponent, relative, negative):
    value = (-1 if negative else 1) * mantissa * 10.0**exponent
    error = abs(value) * relative
    # an exact tie at the last kept digit may go either way (round half even or not): leave it out
    for x in (value, error):
        scaled = abs(x) * 10.0 ** decimal_place(error)
        assume(abs(scaled - math.floor(scaled) - 0.5) > 1e-6)
    ours = [float(t) for t in round_to_error(value, error)]
    theirs = _parse_uncertainties(f"{ufloat(value, error):.2u}")
    assert ours == pytest.approx(theirs, rel=1e-9, abs=0.0)
    # the error keeps two significant digits: its last digit sits at the value's last place
    place = decimal_place(error)
    assert round(ours[1] * 10.0**place) == pytest.approx(ours[1] * 10.0**place, abs=1e-6)
    assert 10 <= round(ours[1] * 10.0**place) <= 99
