"""Guards for the book's prose: checks that a sentence still matches the results it describes.

A chapter's text says things such as "none of the 23 rows is supported". When the book is
built (``make book``, which sets ``QUADLAB_BOOK_BUILD=1``) a guard that fails stops the build,
so the shipped text can never drift from the shipped results. A student who re-runs the
chapter with runs of their own gets different numbers, and that is the point of re-running
it: outside the book build a failing guard prints a one-line note instead of raising.

    check_prose(n_supported == 0, "none of the 23 rows is supported",
                found=f"{n_supported} rows are supported")
"""

from __future__ import annotations

import os

_ENV = "QUADLAB_BOOK_BUILD"


class ProseMismatch(AssertionError):
    """The book's text no longer matches the results it describes (raised in the book build)."""


def building_book() -> bool:
    """True while the book itself is being built (``QUADLAB_BOOK_BUILD=1``)."""
    return os.environ.get(_ENV, "").strip() == "1"


def check_prose(ok: bool, sentence: str, found: str = "") -> None:
    """Check that ``sentence``, as the text states it, still holds (``ok``).

    In the book build a failure raises :class:`ProseMismatch` naming the sentence; anywhere
    else it prints a note, so a chapter re-run with other runs goes on. Returns nothing, so
    that a cell ending with a check shows no output.
    """
    if ok:
        return
    detail = f"; the results give {found}" if found else ""
    message = f"the text says {sentence!r}, which these results do not bear out{detail}"
    if building_book():
        raise ProseMismatch(f"{message} (update the sentence or the results before building the book)")
    print(f"Note: {message}. The shipped runs agree with the text; yours may differ.")
