"""Where a result came from: the code's git commit, package versions, and time stamps."""

from __future__ import annotations

import subprocess
import time
from importlib import metadata
from pathlib import Path

from quadlab._version import __version__

#: Packages whose versions every manifest records.
PACKAGES = ("mujoco", "gymnasium", "stable-baselines3", "torch", "numpy", "pandas")


#: The form of :func:`timestamp` (local time with its UTC offset), for the readers that parse it.
TIMESTAMP_FORMAT = "%Y-%m-%dT%H:%M:%S%z"


def timestamp() -> str:
    """Local time with its UTC offset, as every manifest, checkpoint and sweep log records it."""
    return time.strftime(TIMESTAMP_FORMAT)


def quadlab_version() -> str:
    """The installed quadlab version (from the package metadata)."""
    return __version__


def _read_git_commit() -> str:
    root = Path(__file__).resolve().parents[2]  # the repository (quadlab/runs/ -> ../..)
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--", "quadlab"],
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
        return out + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


# Read once, when this process imports the library: a long-lived sweep worker keeps the code
# it imported, so the commit checked out when a later run starts may not be the code training it.
_COMMIT_AT_IMPORT = _read_git_commit()


def git_commit() -> str:
    """The git commit (``-dirty`` if ``quadlab/`` had uncommitted changes) of the code this
    process imported, or "unknown" outside a git checkout."""
    return _COMMIT_AT_IMPORT


def package_versions() -> dict[str, str]:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "missing"
    return out
