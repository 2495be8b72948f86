"""Argument checks shared by the library: one wording for every bad-value error.

Each check returns the cleaned value or raises ``ValueError`` naming the argument, what is
allowed and the value it got, e.g. ``target_speed must be a finite number >= 0, got -1``.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

# A number written as text: plain decimal or exponent notation. Python's float() also reads
# "5_0" (as 50), " 5 " and "infinity"; a setting read from a file must mean what it shows.
_DECIMAL = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def decimal_text(text: str) -> float | None:
    """``text`` as a float if it is a plain decimal number ("3", "-0.5", "1e-3"), else None."""
    return float(text) if _DECIMAL.fullmatch(text) else None


def finite_number(
    name: str,
    value: Any,
    minimum: float | None = None,
    *,
    above: float | None = None,
    maximum: float | None = None,
    below: float | None = None,
) -> float:
    """``value`` as a float, which must be finite, ``>= minimum``, ``> above``,
    ``<= maximum`` and ``< below`` (each bound only when given). Booleans are refused:
    ``True`` is not a speed; so is text other than a plain decimal number ("5_0" is not 50)."""
    bounds = ((">=", minimum), (">", above), ("<=", maximum), ("<", below))
    allowed = "a finite number " + " and ".join(f"{op} {bound:g}" for op, bound in bounds if bound is not None)
    allowed = allowed.rstrip()
    refused = ValueError(f"{name} must be {allowed}, got {_shown(value)}")
    if isinstance(value, (bool, np.bool_, bytes)):
        raise refused
    number: Any = decimal_text(value) if isinstance(value, str) else value
    try:
        number = float(number)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int beyond float's range
        raise refused from None
    if (
        not math.isfinite(number)
        or (minimum is not None and number < minimum)
        or (above is not None and number <= above)
        or (maximum is not None and number > maximum)
        or (below is not None and number >= below)
    ):
        raise refused
    return number


def integer(name: str, value: Any, minimum: int = 1, maximum: int | None = None) -> int:
    """``value`` as an int, which must be a whole number (not a bool, not a float),
    ``>= minimum`` (default 1: a positive integer) and ``<= maximum`` when that is given."""
    allowed = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
    if maximum is not None:
        allowed += f" and <= {maximum}"
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, np.integer))
        or value < minimum
        or (maximum is not None and value > maximum)
    ):
        raise ValueError(f"{name} must be {allowed}, got {_shown(value)}")
    return int(value)


def _shown(value: Any) -> str:
    """``repr(value)``, cut short: an error line must stay one readable line."""
    text = repr(value)
    return text if len(text) <= 80 else f"{text[:60]}... ({len(text)} characters)"


__all__ = ["decimal_text", "finite_number", "integer"]
