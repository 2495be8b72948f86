"""Checkpoints of a run in training: saved every so often, outside git, resumed exactly."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import pandas as pd

from quadlab.runs.config import HISTORY_COLUMNS, RunConfig
from quadlab.runs.learners import learner
from quadlab.runs.provenance import timestamp
from quadlab.util.io import atomic_write_json


def default_cache_dir() -> Path:
    return Path(os.environ.get("QUADLAB_CACHE", Path.home() / ".cache" / "quadlab"))


class Checkpoints:
    """Model, learner state (SAC: the replay buffer; PPO: the normalisation and every
    environment), and history so far, saved every so often for one run.

    Each checkpoint is written into its own folder ``step-N``; the file ``latest.json`` (written
    atomically) names the complete one, so a kill while saving leaves the previous checkpoint
    in force. A checkpoint also holds the training environment's state and the random
    generators' states (``resume.json``, ``resume.npz``), taken between two environment
    steps, so that a resumed run continues exactly as the uninterrupted run would have.
    Older checkpoints without them resume from a fresh episode instead.

    Only one process may write a run's checkpoints: :func:`~quadlab.runs.training.train_run`
    holds the lock :attr:`lock_path` while it trains.
    """

    def __init__(self, root: Path) -> None:
        self.root = Path(root)

    @property
    def lock_path(self) -> Path:
        """The run's lock file, beside its checkpoint folder (which :meth:`clear` removes)."""
        return self.root.with_name(f".{self.root.name}.lock")

    def latest(self) -> Path | None:
        pointer = self.root / "latest.json"
        if not pointer.exists():
            return None
        folder = self.root / json.loads(pointer.read_text())["folder"]
        return folder if folder.exists() else None

    def save(self, model, history: list[dict], wall_time: float, segments: list[dict] | None = None) -> Path:
        """Write a checkpoint; ``segments`` is the run's training provenance so far (see
        :func:`~quadlab.runs.training.train_run`), carried over to the manifest of the finished run."""
        steps = int(model.num_timesteps)
        folder = self.root / f"step-{steps}"
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        model.save(folder / "model.zip")
        learner(_algo_of(model)).save_state(model, folder)
        pd.DataFrame(history, columns=HISTORY_COLUMNS).to_csv(folder / "history.csv", index=False, float_format="%.8g")
        atomic_write_json(
            folder / "state.json", {"timesteps": steps, "wall_time": wall_time, "segments": segments or []}
        )
        previous = self.latest()
        atomic_write_json(self.root / "latest.json", {"folder": folder.name, "timesteps": steps})
        if previous is not None and previous != folder:
            shutil.rmtree(previous, ignore_errors=True)
        return folder

    def load(self, folder: Path, cfg: RunConfig):
        """The model, history so far, wall time and segments of a checkpoint of run ``cfg``."""
        model = learner(cfg.algo).load_model(folder, cfg)
        history = pd.read_csv(folder / "history.csv").to_dict("records")
        state = json.loads((folder / "state.json").read_text())
        # Checkpoints from before segments were recorded: the first segment is unknown.
        segments = state.get("segments") or [{"started": None, "from_steps": 0, "commit": None}]
        return model, history, float(state["wall_time"]), segments

    def write_progress(self, steps: int, wall_time: float) -> None:
        """A small note of how far a running run is (read by ``quadlab status``)."""
        atomic_write_json(
            self.root / "progress.json", {"timesteps": steps, "wall_time": wall_time, "updated": timestamp()}
        )

    def progress(self) -> dict[str, Any] | None:
        path = self.root / "progress.json"
        return json.loads(path.read_text()) if path.exists() else None

    def clear(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)


def _algo_of(model) -> str:
    """The learner of an SB3 model: its class name, lower case (``SAC`` -> ``"sac"``)."""
    return type(model).__name__.lower()
