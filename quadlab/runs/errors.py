"""The library's error for results that do not match the code reading them."""

from __future__ import annotations


class ResultMismatch(ValueError):
    """A stored result does not match this code or has been altered (or was made by another
    learner than the one asked for)."""
