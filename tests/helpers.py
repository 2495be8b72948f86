"""Small helpers shared by the test modules (imported as ``from helpers import ...``)."""

from __future__ import annotations

import sys
from pathlib import Path


def sweep_command(grid: Path, results: Path, cache: Path, *options: str) -> list[str]:
    """The ``quadlab sweep`` command line of a test: a grid file into its own folders."""
    return [
        sys.executable,
        "-m",
        "quadlab.cli",
        "sweep",
        str(grid),
        "--results",
        str(results),
        "--cache",
        str(cache),
        *options,
    ]
