"""The pieces every chapter module shares: a sentence with its test, and gluing the numbers."""

from __future__ import annotations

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
