"""The book players' exports and MuJoCo for the browser, made once per test session
(tests/test_web_*.py share them).

An export reads and verifies a run folder, loads its policy and resets its environment (about
0.2 s a run once torch is imported); the web tests need the fourteen the players offer, and
several need the same ones. :func:`export` caches each document by run id: the tests read it
and copy it (``copy.deepcopy``) before they damage it.
"""

from __future__ import annotations

import atexit
import functools
import importlib.util
import shutil
import tempfile
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "results"


@functools.cache
def export(run_id: str) -> dict[str, Any]:
    """``quadlab.web.export.export_policy`` of the shipped run ``run_id`` (cached)."""
    from quadlab.web.export import export_policy

    return export_policy(RESULTS / run_id)


@functools.cache
def player_set() -> tuple[str, ...]:
    """The run ids of the shipped runs the book's players offer (empty without results)."""
    from quadlab.web.export import player_runs

    return tuple(run.name for run in player_runs(RESULTS))


def fetch_web_assets():
    """scripts/fetch_web_assets.py as a module."""
    spec = importlib.util.spec_from_file_location("fetch_web_assets", REPO / "scripts" / "fetch_web_assets.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@functools.cache
def mujoco_js() -> Path:
    """The vendored classic-script mujoco-js: the book's copy when it is current, else the
    pinned tarball (cache or registry, sha512-checked) unpacked into a temporary folder."""
    fwa = fetch_web_assets()
    vendored = fwa.VENDOR.parent / fwa.MUJOCO_PATH
    if fwa.is_current() and vendored.is_file():
        return vendored
    pkg = next(p for p in fwa.PACKAGES if p["name"] == "mujoco-js")
    into = Path(tempfile.mkdtemp(prefix="quadlab-mujoco-js-"))
    atexit.register(shutil.rmtree, into, True)
    fwa.unpack(pkg, fwa.tarball(pkg), into)
    return into / pkg["target"] / pkg["classic"]
