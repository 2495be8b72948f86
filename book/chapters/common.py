"""The pieces every chapter module shares: a sentence with its test, and gluing the numbers."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

Numbers = Mapping[str, Any]


@dataclass(frozen=True)
class Sentence:
    """A sentence of a chapter about its results, and what must hold for it to be true.

    ``text`` is a passage of the chapter's markdown, word for word (line breaks and runs of
    spaces aside, glue references included); ``holds`` takes the chapter's ``numbers()``.
    """

    text: str
    holds: Callable[[Numbers], bool]


def glue_numbers(numbers: Numbers, names: Iterable[str] | None = None) -> None:
    """Glue each number (or the ``names`` given) under its name, showing nothing (in
    JupyterLab, one script fills them all into the rendered text)."""
    from quadlab.util.live_glue import glue_all

    glue_all({name: numbers[name] for name in (numbers if names is None else names)})


def formatted(x: Any, spec: str) -> str:
    """``x`` formatted with ``spec``, or "n/a" for a missing number."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return "n/a"
    return format(x, spec) if math.isfinite(x) else "n/a"


def p_text(x: Any) -> str:
    """A p value for a table: two decimals, three below 0.01."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return "n/a"
    return formatted(x, ".3f" if x < 0.01 else ".2f")
