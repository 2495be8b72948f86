"""The quick-mode switch: one flag that shrinks every budget for tests, CI and notebooks.

Set the environment variable ``QUADLAB_QUICK=1`` (or call :func:`set_quick`). Library code
asks :func:`is_quick` when it picks a default budget; explicit arguments always win.
"""

from __future__ import annotations

import os

_ENV = "QUADLAB_QUICK"
_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"", "0", "false", "no", "off"}


def is_quick() -> bool:
    """True when quick mode is on (``QUADLAB_QUICK`` is 1/true/yes/on)."""
    value = os.environ.get(_ENV, "").strip().lower()
    if value in _TRUE:
        return True
    if value in _FALSE:
        return False
    raise ValueError(f"{_ENV}={value!r} is not understood; use one of {sorted(_TRUE | _FALSE)}")


def set_quick(on: bool = True) -> None:
    """Turn quick mode on or off for this process and the processes it starts."""
    os.environ[_ENV] = "1" if on else "0"
