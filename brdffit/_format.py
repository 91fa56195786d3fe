"""Numbers for people: a value rounded to its uncertainty.

The rule is the one of the GUM (JCGM 100:2008, §7.2.6) and of Bevington &
Robinson: the standard error keeps two significant digits and the value is
rounded to the same decimal place, so ``0.0126318 ± 0.000428`` reads
``0.01263 ± 0.00043``.  Numbers whose fixed-point form would need more than
``MAX_DECIMALS`` decimals, or that reach ``10**SCI_FROM``, are written in
scientific notation, each with its own exponent but the same absolute place.

Only text for people goes through here (reports, notebook tables, the CLI's
summary); JSON, CSV and ``.npz`` keep every digit.  ``tests/unit/test_format.py``
checks the rounding against the ``uncertainties`` package.
"""

from __future__ import annotations

import math

ERROR_DIGITS = 2
MAX_DECIMALS = 6
SCI_FROM = 6
PLAIN_DIGITS = 6


def _exponent(x: float) -> int:
    return math.floor(math.log10(abs(x)))


def _known(error: float | None) -> bool:
    return error is not None and math.isfinite(error) and error > 0


def decimal_place(error: float | None, digits: int = ERROR_DIGITS) -> int | None:
    """The decimal place (digits after the point; negative for tens, hundreds …) that keeps
    ``digits`` significant digits of ``error``; ``None`` when the error is unknown, zero or infinite."""
    if error is None or not _known(error):
        return None
    place = digits - 1 - _exponent(error)
    # rounding can carry into a new digit (0.00996 → 0.010): the place then moves one to the left
    if abs(round(error, place)) >= 10 ** (digits - place):
        place -= 1
    return place


def scientific(reference: float, place: int | None) -> bool:
    """Whether numbers of magnitude ``reference`` rounded to ``place`` read better as ``1.23e-05``."""
    if place is None:
        return False
    big = reference != 0.0 and math.isfinite(reference) and _exponent(reference) >= SCI_FROM
    return big or place > MAX_DECIMALS


def format_at(x: float, place: int | None, sci: bool | None = None) -> str:
    """``x`` rounded to decimal ``place`` (see ``decimal_place``); six significant digits when ``None``.

    ``sci`` chooses scientific notation (by default from ``x`` itself, see ``scientific``), so that
    numbers printed side by side (a value and its error, an interval) share one notation.
    """
    if x is None:
        return "—"
    x = float(x)
    if not math.isfinite(x):
        return str(x)
    if place is None:
        return f"{x:.{PLAIN_DIGITS}g}"
    if sci is None:
        sci = scientific(x, place)
    if sci:
        magnitude = _exponent(x) if x != 0.0 else -place
        return f"{x:.{max(place + magnitude, 0)}e}"
    if place < 0:
        return f"{round(x, place):.0f}"
    return f"{x:.{place}f}"


def rounded_to(spread: float | None, *extremes: float, digits: int = ERROR_DIGITS):
    """A formatter of numbers to ``digits`` significant digits of ``spread`` (an error, a posterior's
    standard deviation), in the one notation that the largest of ``extremes`` reads best in, so that
    an estimate, its interval and its spread printed side by side share their decimal place."""
    place = decimal_place(spread, digits)
    sci = scientific(max((abs(float(x)) for x in extremes), default=0.0), place)
    return lambda x: format_at(x, place, sci)


def round_to_error(value: float, error: float | None, digits: int = ERROR_DIGITS) -> tuple[str, str | None]:
    """``(value, error)`` as text: the error to ``digits`` significant digits, the value to the same place.

    An unknown, zero or infinite error gives the value to six significant digits and ``None``.
    """
    place = decimal_place(error, digits)
    if place is None or error is None:  # (an error of None has no place)
        return format_at(value, None), None
    sci = scientific(max(abs(value), error), place)
    return format_at(value, place, sci), format_at(error, place, sci)


def value_with_error(value: float, error: float | None, digits: int = ERROR_DIGITS) -> str:
    """``"0.01263 ± 0.00043"``, or the value alone when its error is unknown."""
    text, error_text = round_to_error(value, error, digits)
    return text if error_text is None else f"{text} ± {error_text}"


def relative_percent(value: float, error: float | None) -> str:
    """The error as a percentage of the value, to two significant digits (``"3.4%"``)."""
    if error is None or not _known(error) or not value or not math.isfinite(value):
        return ""
    return f"{100.0 * error / abs(value):.2g}%"
