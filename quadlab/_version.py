"""The installed version of quadlab, read from the package metadata (``pyproject.toml`` is
the one place it is written)."""

from __future__ import annotations

from importlib import metadata

try:
    __version__ = metadata.version("quadlab")
except metadata.PackageNotFoundError:  # imported from a source tree that was never installed
    __version__ = "0+unknown"
