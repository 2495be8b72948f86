"""The library's error for results that do not match the code reading them, and the one
check that a result folder was made by the learner asked for."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


class ResultMismatch(ValueError):
    """A stored result does not match this code or has been altered (or was made by another
    learner than the one asked for)."""


def learner_of(config: Any) -> str:
    """The learner a run configuration (a manifest's ``config``) names; manifests from before
    PPO have no ``algo`` and are SAC's."""
    return config.get("algo", "sac") if isinstance(config, dict) else "sac"


def refuse_other_learner(folder: str | Path, made_by: str, algo: str) -> None:
    """Raise :class:`ResultMismatch` if the run in ``folder`` was made by ``made_by``, not ``algo``."""
    if made_by != algo:
        raise ResultMismatch(f"{Path(folder).name} was trained with {made_by}, not {algo}")


def check_made_by(folder: str | Path, algo: str) -> None:
    """Refuse a result folder whose manifest says another learner than ``algo`` made it."""
    path = Path(folder) / "manifest.json"
    if path.is_file():
        try:
            manifest = json.loads(path.read_text())
        except (ValueError, RecursionError) as err:  # RecursionError: JSON nested too deeply
            raise ResultMismatch(f"{path} does not read as a manifest ({type(err).__name__})") from None
        config = manifest.get("config", {}) if isinstance(manifest, dict) else {}
        refuse_other_learner(folder, learner_of(config), algo)


def config_of_folder(folder: str | Path) -> Any:
    """The :class:`~quadlab.runs.config.RunConfig` a result folder's manifest records (for
    loaders called without one); :class:`ResultMismatch` if it does not read."""
    from quadlab.runs.config import RunConfig

    path = Path(folder) / "manifest.json"
    try:
        return RunConfig.from_dict(json.loads(path.read_text(encoding="utf-8"))["config"])
    except (OSError, ValueError, KeyError, TypeError, RecursionError) as err:
        raise ResultMismatch(f"{Path(folder).name}: its manifest's configuration does not load ({err})") from None
