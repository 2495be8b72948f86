"""Argument checks shared by the library: one wording for every bad-value error.

Each check returns the cleaned value or raises ``ValueError`` naming the argument, what is
allowed and the value it got, e.g. ``target_speed must be a finite number >= 0, got -1``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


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
    ``True`` is not a speed."""
    bounds = ((">=", minimum), (">", above), ("<=", maximum), ("<", below))
    allowed = "a finite number " + " and ".join(f"{op} {bound:g}" for op, bound in bounds if bound is not None)
    allowed = allowed.rstrip()
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {allowed}, got {value!r}") from None
    if (
        not math.isfinite(number)
        or (minimum is not None and number < minimum)
        or (above is not None and number <= above)
        or (maximum is not None and number > maximum)
        or (below is not None and number >= below)
    ):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return number


def integer(name: str, value: Any, minimum: int = 1) -> int:
    """``value`` as an int, which must be a whole number (not a bool, not a float) and
    ``>= minimum`` (default 1: a positive integer)."""
    allowed = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return int(value)


__all__ = ["finite_number", "integer"]
