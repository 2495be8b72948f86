"""Checkpoints of a run in training: saved every so often, outside git, resumed exactly.

A checkpoint folder ``step-N`` holds, besides the learner's files (SAC: ``model.pt``,
``replay.npz``, ``resume.json``, ``resume.npz``; PPO: ``model.pt``, ``resume.json``,
``resume.npz``; none of them a pickle, see :mod:`quadlab.util.safe_files`), the history so far
(``history.csv``) and, written last, ``state.json``: the format, the run's id and
configuration, the steps, the number of history rows and the SHA-256 of every other file.

:meth:`Checkpoints.load` resumes only a checkpoint that is whole and of this very run; any
other (another run's, an altered or cut-short file, a history with fewer evaluations than its
steps imply, an older format, an environment state that does not load) is refused with a
one-line :class:`CheckpointRefused`, and nothing is trained. ``restart=True`` (``quadlab train
--restart``) discards it and trains the run from step 0: the only way a run restarts.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from quadlab.runs.config import HISTORY_COLUMNS, RunConfig
from quadlab.runs.learners import learner
from quadlab.runs.provenance import quadlab_version, timestamp
from quadlab.sim.env import OBSERVATION_LAYOUT
from quadlab.util.io import atomic_write_json, sha256
from quadlab.util.safe_files import UnsafeFile, read_json

#: Version of a checkpoint's layout; 1 (no ``format`` entry) held SB3 pickles and no checksums.
CHECKPOINT_FORMAT = 2
_FOLDER = re.compile(r"step-[0-9]+")


def default_cache_dir() -> Path:
    return Path(os.environ.get("QUADLAB_CACHE", Path.home() / ".cache" / "quadlab"))


class CheckpointRefused(ValueError):
    """A checkpoint that is not a whole checkpoint of the run asked for: not resumed."""


def evaluation_steps(cfg: RunConfig, upto: int) -> list[int]:
    """The steps at which training evaluates ``cfg`` up to step ``upto`` (inclusive).

    SAC evaluates after every ``eval_every``-th step; PPO at the first rollout start at or after
    each multiple (rollouts of ``ppo_n_envs x ppo_n_steps`` steps): both are the rollout starts
    ``s`` where ``s // eval_every`` went up (``quadlab.runs.training._callback``)."""
    per_rollout = cfg.ppo_n_envs * cfg.ppo_n_steps if cfg.algo == "ppo" else 1
    s = np.arange(per_rollout, upto + 1, per_rollout, dtype=np.int64)
    return s[s // cfg.eval_every > (s - per_rollout) // cfg.eval_every].tolist()


class Checkpoints:
    """Model, learner state (SAC: the replay buffer; PPO: the normalisation and every
    environment), and history so far, saved every so often for one run.

    Each checkpoint is written into its own folder ``step-N``; the file ``latest.json`` (written
    atomically) names the complete one, so a kill while saving leaves the previous checkpoint
    in force. A checkpoint also holds the training environment's state and the random
    generators' states (``resume.json``, ``resume.npz``), taken between two environment
    steps, so that a resumed run continues exactly as the uninterrupted run would have.

    Only one process may write a run's checkpoints: :func:`~quadlab.runs.training.train_run`
    holds the lock :attr:`lock_path` while it trains.
    """

    def __init__(self, root: Path, cfg: RunConfig | None = None) -> None:
        self.root = Path(root)
        self.cfg = cfg  # the run whose checkpoints these are; needed to save

    @property
    def lock_path(self) -> Path:
        """The run's lock file, beside its checkpoint folder (which :meth:`clear` removes)."""
        return self.root.with_name(f".{self.root.name}.lock")

    def latest(self) -> Path | None:
        """The checkpoint folder ``latest.json`` names, or None if there is no checkpoint.

        Raises :class:`CheckpointRefused` if ``latest.json`` does not read or names anything
        but a ``step-N`` folder of its own."""
        pointer = self.root / "latest.json"
        if not pointer.exists():
            return None
        try:
            name = read_json(pointer)["folder"]
        except (UnsafeFile, KeyError, TypeError) as err:
            raise CheckpointRefused(f"checkpoint pointer {pointer} does not read ({err}); {_RESTART}") from None
        if not isinstance(name, str) or not _FOLDER.fullmatch(name):
            raise CheckpointRefused(
                f"checkpoint pointer {pointer} names {name!r}; allowed: a folder step-<steps>; {_RESTART}"
            )
        folder = self.root / name
        return folder if folder.exists() else None

    def save(self, model, history: list[dict], wall_time: float, segments: list[dict] | None = None) -> Path:
        """Write a checkpoint; ``segments`` is the run's training provenance so far (see
        :func:`~quadlab.runs.training.train_run`), carried over to the manifest of the finished run."""
        cfg = self.cfg
        if cfg is None:
            raise ValueError("Checkpoints made without the run's configuration cannot save")
        steps = int(model.num_timesteps)
        folder = self.root / f"step-{steps}"
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        impl = learner(cfg.algo)
        impl.save_state(model, folder)
        pd.DataFrame(history, columns=HISTORY_COLUMNS).to_csv(folder / "history.csv", index=False, float_format="%.8g")
        names = ("history.csv", *impl.CHECKPOINT_FILES)
        atomic_write_json(
            folder / "state.json",
            {
                "format": CHECKPOINT_FORMAT,
                "run_id": cfg.run_id,
                "config": cfg.to_dict(),
                "learner": cfg.algo,
                "observation_layout": list(OBSERVATION_LAYOUT),
                "quadlab_version": quadlab_version(),
                "saved": timestamp(),
                "timesteps": steps,
                "wall_time": wall_time,
                "segments": segments or [],
                "history_rows": len(history),
                "files": {name: sha256(folder / name) for name in names},
            },
        )
        previous = self.latest()
        atomic_write_json(self.root / "latest.json", {"folder": folder.name, "timesteps": steps})
        if previous is not None and previous != folder:
            shutil.rmtree(previous, ignore_errors=True)
        return folder

    def load(self, folder: Path, cfg: RunConfig):
        """The model, history so far, wall time and segments of a checkpoint of run ``cfg``.

        Raises :class:`CheckpointRefused` (one line) unless the checkpoint is whole and of
        ``cfg``; nothing else is changed then."""
        folder = Path(folder)
        try:
            state = self._check(folder, cfg)
            history = _read_history(folder, cfg, state)
            model = learner(cfg.algo).load_model(folder, cfg)
        except CheckpointRefused:
            raise
        except (UnsafeFile, ValueError, KeyError, TypeError, IndexError, OSError) as err:
            raise _refused(folder, cfg, f"it does not load ({' '.join(str(err).split())[:240]})") from None
        if int(model.num_timesteps) != state["timesteps"]:
            raise _refused(
                folder, cfg, f"its model is at step {model.num_timesteps}, state.json says {state['timesteps']}"
            )
        return model, history, float(state["wall_time"]), list(state["segments"])

    def _check(self, folder: Path, cfg: RunConfig) -> dict[str, Any]:
        """state.json, once it shows ``folder`` is a whole checkpoint of ``cfg`` in this format."""
        try:
            state = read_json(folder / "state.json")
        except UnsafeFile as err:
            raise _refused(folder, cfg, str(err)) from None
        if not isinstance(state, dict):
            raise _refused(folder, cfg, "its state.json is not a JSON object")
        if state.get("format") != CHECKPOINT_FORMAT:
            got = state.get("format", 1)
            raise _refused(
                folder, cfg, f"it has checkpoint format {got!r}, this quadlab resumes {CHECKPOINT_FORMAT} only"
            )
        if state.get("run_id") != cfg.run_id:
            raise _refused(folder, cfg, f"it is a checkpoint of run {state.get('run_id')!r}")
        if state.get("config") != cfg.to_dict():
            other = state["config"] if isinstance(state.get("config"), dict) else {}
            differ = sorted(k for k, v in cfg.to_dict().items() if other.get(k, object()) != v)
            raise _refused(folder, cfg, f"its configuration differs in {differ or 'its fields'}")
        if state.get("learner") != cfg.algo or state.get("observation_layout") != list(OBSERVATION_LAYOUT):
            raise _refused(folder, cfg, "it was made with another learner or observation layout")
        files = state.get("files")
        expected = {"history.csv", *learner(cfg.algo).CHECKPOINT_FILES}
        if not isinstance(files, dict) or set(files) != expected:
            raise _refused(
                folder, cfg, f"its state.json lists files {sorted(files or {})}, expected {sorted(expected)}"
            )
        for name in sorted(expected):
            path = folder / name
            if not path.is_file():
                raise _refused(folder, cfg, f"{name} is missing")
            digest = sha256(path)
            if digest != files[name]:
                raise _refused(
                    folder,
                    cfg,
                    f"{name} has checksum {digest[:12]}..., state.json records {str(files[name])[:12]}...; "
                    "the file was altered or cut short",
                )
        for key, kind in (("timesteps", int), ("history_rows", int), ("wall_time", (int, float)), ("segments", list)):
            if not isinstance(state.get(key), kind) or isinstance(state.get(key), bool):
                raise _refused(folder, cfg, f"its state.json has no valid {key!r}")
        if not 0 < state["timesteps"] < cfg.total_steps or folder.name != f"step-{state['timesteps']}":
            raise _refused(folder, cfg, f"its steps {state['timesteps']} do not fit folder {folder.name}")
        return state

    def write_progress(self, steps: int, wall_time: float) -> None:
        """A small note of how far a running run is (read by ``quadlab status``)."""
        atomic_write_json(
            self.root / "progress.json", {"timesteps": steps, "wall_time": wall_time, "updated": timestamp()}
        )

    def progress(self) -> dict[str, Any] | None:
        path = self.root / "progress.json"
        return read_json(path) if path.exists() else None

    def clear(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)


def _read_history(folder: Path, cfg: RunConfig, state: dict[str, Any]) -> list[dict]:
    """The checkpoint's history, refused unless it holds every evaluation its steps imply."""
    frame = pd.read_csv(folder / "history.csv")
    if list(frame.columns) != list(HISTORY_COLUMNS):
        raise _refused(folder, cfg, f"its history.csv has columns {list(frame.columns)}")
    due = evaluation_steps(cfg, state["timesteps"])
    rows = len(due) * cfg.eval_episodes
    have = frame["timesteps"].tolist()
    if len(frame) != state["history_rows"] or have != [s for s in due for _ in range(cfg.eval_episodes)]:
        raise _refused(
            folder,
            cfg,
            f"its history.csv has {len(frame)} rows, a run at step {state['timesteps']} has {rows} "
            f"({len(due)} evaluations of {cfg.eval_episodes} episodes)",
        )
    return frame.to_dict("records")


def _refused(folder: Path, cfg: RunConfig, reason: str) -> CheckpointRefused:
    return CheckpointRefused(f"checkpoint {folder} not resumed for run {cfg.run_id}: {reason}; {_RESTART}")


_RESTART = "to discard it and train from step 0, pass restart=True (quadlab train --restart)"
