"""Self-describing run results: write them, verify them, load them as tidy tables.

A run's folder ``<results>/<run_id>/`` holds:

=====================  ==========================================================================
file                   content
=====================  ==========================================================================
``history.csv``        the evaluation history, one row per evaluation episode
``policy.pt``          the final deterministic policy's weights: the ``state_dict`` of SB3's SAC
                       ``Actor``, or for PPO of its ``ActorCriticPolicy`` (tensors only, read with
                       ``torch.load(weights_only=True)``; the manifest's ``policy`` entry says how)
``normalization.npz``  PPO only: the observation statistics the policy was trained with
``rollouts.npz``       recorded evaluation episodes of the final policy (speeds, controls, joint
                       power, foot contacts and forces; see :class:`quadlab.measure.rollout.Rollout`)
``manifest.json``      configuration, seed, quadlab version, git commit, package versions,
                       observation layout, learner, policy architecture, status, timings and
                       the SHA-256 of every file above
=====================  ==========================================================================

No file is a pickle: each reads back as data (tensors, arrays, CSV, JSON), never as code (see
:mod:`quadlab.util.safe_files`). Format 1 folders held SB3's pickles (``policy.pt`` saved by
``policy.save``, PPO's ``vecnormalize.pkl``); :func:`verify_run` refuses them, and
``scripts/migrate_results.py`` converts them in place without unpickling anything.

The checksums guard against accidents (a file cut short, overwritten, mixed up between runs),
not against a malicious folder: whoever can edit a file can edit ``manifest.json`` too. What
keeps a malicious folder harmless is that nothing in it is run: every file is read as data.

The folder is assembled under a temporary name and renamed when complete, so a folder with a
run's id is always whole. :func:`verify_run` refuses a folder whose manifest does not match
this code (another observation layout or action size, a different format) or whose files
are missing or altered.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd

from quadlab.measure.rollout import Rollout, load_rollouts, save_rollouts
from quadlab.runs.config import HISTORY_COLUMNS, RunConfig
from quadlab.runs.errors import ResultMismatch, learner_of, refuse_other_learner
from quadlab.runs.learners import learner
from quadlab.runs.provenance import git_commit, package_versions, quadlab_version
from quadlab.sim.env import OBSERVATION_LAYOUT
from quadlab.util.io import atomic_write_json, sha256

#: Version of a result folder's layout: 2 holds no pickles (1 did; see scripts/migrate_results.py).
FORMAT = 2
#: The files of a SAC run (the paper's learner); :func:`run_files` gives any learner's.
RUN_FILES = ("history.csv", "policy.pt", "rollouts.npz")

__all__ = [
    "FORMAT",
    "RUN_FILES",
    "ResultMismatch",
    "load_final_rollouts",
    "load_history",
    "load_policy",
    "read_manifest",
    "run_files",
    "run_state",
    "verify_run",
    "write_run",
]


def run_files(algo: str) -> tuple[str, ...]:
    """The checksummed files of a result folder made by learner ``algo``."""
    return ("history.csv", "rollouts.npz", *learner(algo).POLICY_FILES)


def write_run(
    final: Path,
    cfg: RunConfig,
    model,
    history: list[dict],
    rollouts: list[Rollout],
    timings: dict[str, Any],
    commit: str | None = None,
) -> dict[str, Any]:
    """Write a finished run into ``final`` (assembled in a temporary folder, then renamed)."""
    from quadlab.measure.metrics import rollout_metrics

    final = Path(final)
    tmp = final.with_name(f".{final.name}.tmp-{os.getpid()}")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    frame = pd.DataFrame(history, columns=HISTORY_COLUMNS)
    frame.to_csv(tmp / "history.csv", index=False, float_format="%.8g")
    learner(cfg.algo).save_policy(model, tmp)
    save_rollouts(rollouts, tmp / "rollouts.npz")
    final_metrics = pd.DataFrame([rollout_metrics(r) for r in rollouts]).mean().to_dict()
    manifest = {
        "format": FORMAT,
        "run_id": cfg.run_id,
        "condition": cfg.condition,
        "seed": cfg.seed,
        "config": cfg.to_dict(),
        "status": "done",
        "quadlab_version": quadlab_version(),
        "git_commit": commit or git_commit(),
        "packages": package_versions(),
        "observation_layout": list(OBSERVATION_LAYOUT),
        "action_dim": int(model.action_space.shape[0]),
        "learner": cfg.algo,
        "policy": learner(cfg.algo).policy_spec(cfg),
        "history_rows": len(frame),
        "final_evaluation": final_metrics,
        "timings": timings,
        "files": {name: sha256(tmp / name) for name in run_files(cfg.algo)},
    }
    atomic_write_json(tmp / "manifest.json", manifest)
    os.replace(tmp, final)  # atomic: the folder appears complete or not at all
    return manifest


#: Manifest entries that readers use directly, each a JSON object.
_MANIFEST_OBJECTS = ("config", "timings", "files", "final_evaluation")
_JSON_TYPES = {
    dict: "object",
    list: "array",
    str: "string",
    int: "number",
    float: "number",
    bool: "boolean",
    type(None): "null",
}


def _json_type(value: Any) -> str:
    return _JSON_TYPES.get(type(value), type(value).__name__)


def read_manifest(folder: str | Path) -> dict[str, Any]:
    """A run folder's manifest: a JSON object with the entries every reader uses.

    Raises :class:`ResultMismatch` with a one-line reason when the folder or its manifest is
    missing or unreadable, is not JSON, or is not a quadlab manifest.
    """
    folder = Path(folder)
    path = folder / "manifest.json"
    if not folder.is_dir():
        raise ResultMismatch(f"run folder {folder} " + ("is a file" if folder.exists() else "does not exist"))
    if not path.is_file():
        what = "no manifest.json" if not path.exists() else "a manifest.json that is not a file"
        raise ResultMismatch(f"{folder} has {what}; it is not a complete quadlab run")
    try:
        m = json.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise ResultMismatch(f"{path} cannot be read ({err.strerror})") from None
    except ValueError as err:  # not JSON, or bytes that are not even text
        raise ResultMismatch(f"{path} is not valid JSON ({err})") from None
    except RecursionError:  # JSON nested deeper than the parser goes: no manifest is
        raise ResultMismatch(f"{path} is nested too deeply to read; it is not a quadlab manifest") from None
    if not isinstance(m, dict):
        raise ResultMismatch(f"{path} holds a JSON {_json_type(m)}, not an object; it is not a quadlab manifest")
    for key in _MANIFEST_OBJECTS:
        if key not in m:
            raise ResultMismatch(f"{path} has no {key!r} entry; the manifest was altered")
        if not isinstance(m[key], dict):
            raise ResultMismatch(
                f"{path}: {key!r} is a JSON {_json_type(m[key])}, expected an object; the manifest was altered"
            )
    return m


def verify_run(folder: str | Path) -> dict[str, Any]:
    """Check a run folder against this code and its own checksums; return its manifest.

    Raises :class:`ResultMismatch` naming what does not match.
    """
    folder = Path(folder)
    m = read_manifest(folder)
    if m.get("format") == 1:
        raise ResultMismatch(
            f"{folder.name}: result format 1 (SB3 pickles, which run code when loaded), this quadlab reads {FORMAT}; "
            f"convert it with: python scripts/migrate_results.py {folder.parent}"
        )
    if m.get("format") != FORMAT:
        raise ResultMismatch(f"{folder.name}: result format {m.get('format')!r}, this quadlab reads {FORMAT}")
    if m.get("observation_layout") != list(OBSERVATION_LAYOUT):
        raise ResultMismatch(
            f"{folder.name}: made with observation layout {m.get('observation_layout')!r}, but this quadlab "
            f"({quadlab_version()}) observes {list(OBSERVATION_LAYOUT)}; retrain the run"
        )
    try:
        cfg = RunConfig.from_dict(m["config"])
    except (KeyError, TypeError, ValueError) as err:
        raise ResultMismatch(f"{folder.name}: its configuration does not load ({err})") from None
    if cfg.run_id != folder.name or m.get("run_id") != folder.name:
        raise ResultMismatch(
            f"{folder.name}: its configuration gives run id {cfg.run_id!r}; the manifest or the folder was "
            "altered, or an earlier quadlab made it, whose ids counted settings the run does not read "
            "(the other learner's settings, a spelled-out default); retrain it under the new id"
        )
    from quadlab.sim.gaits import make_gait

    expected_dim = make_gait(cfg.gait, cfg.gait_delay if cfg.gait == "delayed-gallop" else None).action_dim
    if m.get("action_dim") != expected_dim:
        raise ResultMismatch(
            f"{folder.name}: action size {m.get('action_dim')} but gait {cfg.gait!r} has {expected_dim}"
        )
    # Manifests from before PPO have no "learner": they are SAC's, as their config says.
    if m.get("learner", "sac") != cfg.algo:
        raise ResultMismatch(
            f"{folder.name}: the manifest's learner {m.get('learner')!r} is not its "
            f"configuration's ({cfg.algo!r}); the manifest was altered"
        )
    if m.get("policy") != learner(cfg.algo).policy_spec(cfg):
        raise ResultMismatch(
            f"{folder.name}: the manifest's policy architecture is not the one its configuration builds; "
            "the manifest was altered"
        )
    for name in run_files(cfg.algo):
        path = folder / name
        if not path.is_file():
            raise ResultMismatch(f"{folder.name}: file {name} is " + ("not a file" if path.exists() else "missing"))
        try:
            digest = sha256(path)
        except OSError as err:
            raise ResultMismatch(f"{folder.name}: {name} cannot be read ({err.strerror})") from None
        if digest != m["files"].get(name):
            raise ResultMismatch(
                f"{folder.name}: {name} has checksum {digest[:12]}..., the manifest "
                f"records {str(m['files'].get(name))[:12]}...; the file was altered"
            )
    return m


def run_state(
    cfg: RunConfig, results_dir: Path, cache_dir: Path | None = None, *, strict: bool = True
) -> dict[str, Any]:
    """``done`` (verified), ``partial`` (a checkpoint exists) or ``missing``, with steps and time
    (a done run also has ``started`` and ``finished``, its manifest's starting and finishing times).

    A run folder that does not verify (or a checkpoint that does not read) raises, unless
    ``strict`` is false: then its state is ``corrupt``, and every row has a ``problem`` entry,
    the one-line reason or None, so that one bad run does not hide the state of the others.
    """
    from quadlab.runs.checkpoints import Checkpoints, default_cache_dir

    folder = Path(results_dir) / cfg.run_id
    row: dict[str, Any] = {
        "run_id": cfg.run_id,
        "condition": cfg.condition,
        "seed": cfg.seed,
        "total_steps": cfg.total_steps,
    }
    if not strict:
        row["problem"] = None
    corrupt = {"state": "corrupt", "steps": 0, "wall_s": 0.0, "checkpoint_steps": 0}
    if folder.exists():
        try:
            m = verify_run(folder)
        except ResultMismatch as err:
            if strict:
                raise
            return {**row, **corrupt, "problem": str(err)}
        return {
            **row,
            "state": "done",
            "steps": cfg.total_steps,
            "wall_s": m["timings"].get("train_wall_s"),
            "checkpoint_steps": cfg.total_steps,
            "started": m["timings"].get("started"),
            "finished": m["timings"].get("finished"),
        }
    checkpoints = Checkpoints(Path(cache_dir or default_cache_dir()) / "checkpoints" / cfg.run_id)
    try:
        latest, progress = checkpoints.latest(), checkpoints.progress()
        saved = json.loads((latest / "state.json").read_text())["timesteps"] if latest is not None else 0
        steps = progress["timesteps"] if progress else saved
        wall = progress["wall_time"] if progress else None
    except (OSError, ValueError, KeyError, TypeError) as err:  # a checkpoint cut short or altered
        if strict:
            raise
        return {
            **row,
            **corrupt,
            "problem": f"{cfg.run_id}: its checkpoint in {checkpoints.root} does not read "
            f"({type(err).__name__}: {err})",
        }
    if progress is not None or latest is not None:
        return {**row, "state": "partial", "steps": steps, "wall_s": wall, "checkpoint_steps": saved}
    return {**row, "state": "missing", "steps": 0, "wall_s": 0.0, "checkpoint_steps": 0}


def _config_columns(cfg: RunConfig) -> dict[str, Any]:
    return {
        "run_id": cfg.run_id,
        "condition": cfg.condition,
        "gait": cfg.gait,
        "target_speed": cfg.target_speed,
        "springs": cfg.springs,
        "seed": cfg.seed,
        # every setting but the seed, exactly: analysis refuses to pool runs that differ in it
        "condition_key": cfg.condition_key,
    }


def load_history(configs: Iterable[RunConfig], results_dir: str | Path) -> pd.DataFrame:
    """All evaluation histories of the given runs as one tidy DataFrame.

    Runs that are not finished are skipped and listed in ``frame.attrs["missing"]``; a run
    that does not verify raises :class:`ResultMismatch`.
    """
    frames, missing = [], []
    for cfg in configs:
        folder = Path(results_dir) / cfg.run_id
        if not folder.exists():
            missing.append(cfg.run_id)
            continue
        verify_run(folder)
        h = _read_history(folder)
        for k, v in _config_columns(cfg).items():
            h[k] = v
        frames.append(h)
    columns = list(_config_columns(RunConfig())) + list(HISTORY_COLUMNS)
    frame = pd.concat(frames, ignore_index=True)[columns] if frames else pd.DataFrame(columns=columns)
    frame.attrs["missing"] = missing
    return frame


def _read_history(folder: Path) -> pd.DataFrame:
    """A run's history.csv, checked: its columns, numbers in every metric column. (Its
    checksum only says that the file is the one the manifest names, not that it reads.)"""
    try:
        h = pd.read_csv(folder / "history.csv")
    except (ValueError, UnicodeDecodeError, OSError) as err:  # pandas' ParserError is a ValueError
        raise ResultMismatch(f"{folder.name}: history.csv does not read as a table ({_first_line(err)})") from None
    if list(h.columns) != list(HISTORY_COLUMNS):
        raise ResultMismatch(
            f"{folder.name}: history.csv has columns {list(h.columns)[:12]}, expected {list(HISTORY_COLUMNS)}"
        )
    text = [c for c in HISTORY_COLUMNS if not pd.api.types.is_numeric_dtype(h[c])]
    if text:
        raise ResultMismatch(f"{folder.name}: history.csv has values that are not numbers in column {text[0]!r}")
    return h


def _first_line(err: BaseException) -> str:
    lines = str(err).strip().splitlines()
    return f"{type(err).__name__}: {lines[0]}" if lines else type(err).__name__


def load_final_rollouts(cfg: RunConfig, results_dir: str | Path) -> list[Rollout]:
    """The recorded evaluation episodes of a run's final policy (verified first)."""
    folder = Path(results_dir) / cfg.run_id
    verify_run(folder)
    try:
        return load_rollouts(folder / "rollouts.npz")
    except ValueError as err:
        raise ResultMismatch(f"{folder.name}: {err}") from None


def load_policy(folder: str | Path, algo: str | None = None):
    """The final policy of a run, verified first; it has ``predict``: SB3's SAC ``Actor``, or
    for PPO a :class:`~quadlab.runs.ppo.NormalizedPolicy` (the network with its observation
    normalisation). With ``algo``, a run made by another learner is refused."""
    folder = Path(folder)
    m = verify_run(folder)
    made_by = learner_of(m["config"])
    if algo is not None:
        refuse_other_learner(folder, made_by, algo)
    return learner(made_by).load_policy(folder, RunConfig.from_dict(m["config"]))
