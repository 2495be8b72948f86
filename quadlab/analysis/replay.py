"""Physics-rate foot contacts for runs recorded before they existed, by exact replay.

Rollouts recorded before quadlab 0.3 hold the foot contacts once per control step (0.05 s),
too coarse for the learned strides of 5-8 control steps (see
:mod:`quadlab.measure.gait_analysis`). Evaluation is deterministic, so the final evaluation
episodes can be run again: the saved policy, the run's configuration and the evaluation
seeds ``EVAL_SEED_OFFSET + 1000 x seed + k`` (:func:`quadlab.runs.training.evaluate_policy_rows`)
give the same episodes bit for bit, and this time the environment reports the contacts at
every physics step (0.01 s).

:func:`replay_run` re-runs them and refuses (:class:`~quadlab.runs.errors.ResultMismatch`)
unless the replay reproduces what the run stored: every foot contact identical, the
velocity identical at the float32 precision it is stored at, the controls at their int8
precision, and the same length and ending. :func:`write_physics_contacts` then writes

==========================  ===================================================================
file                        content
==========================  ===================================================================
``physics_contacts.npz``    per episode ``i``: ``i/foot_contact_substeps`` bool (T, 5, 4) and
                            ``i/foot_force_substeps`` float16 (T, 5, 4) N, compressed (about
                            30 kB a run)
``physics_contacts.json``   its own SHA-256, the SHA-256 of the ``rollouts.npz`` it was derived
                            from, the run id, the evaluation seeds, the quadlab version, the
                            git commit and package versions of the code that replayed it
==========================  ===================================================================

into the run folder, atomically, beside the files the manifest checksums (which are left
untouched, so :func:`~quadlab.runs.results.verify_run` still passes).
:func:`load_physics_rollouts` returns a run's rollouts with physics-rate contacts, from its
``rollouts.npz`` when they are there and else from the derived file after checking both
checksums. ``scripts/replay_contacts.py`` (:func:`replay_missing`) does every run of a
results folder that lacks them.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from quadlab.measure.rollout import Rollout, load_rollouts
from quadlab.runs.errors import ResultMismatch
from quadlab.util.io import atomic_write_bytes, atomic_write_json, sha256

#: The derived file and its sidecar, inside a run folder.
DERIVED_FILE = "physics_contacts.npz"
SIDECAR_FILE = "physics_contacts.json"
#: Version of the derived file's layout; :func:`verify_physics_contacts` reads only this one.
DERIVED_FORMAT = 1

__all__ = [
    "DERIVED_FILE",
    "DERIVED_FORMAT",
    "SIDECAR_FILE",
    "has_physics_contacts",
    "load_physics_rollouts",
    "replay_missing",
    "replay_run",
    "verify_physics_contacts",
    "write_physics_contacts",
]


def has_physics_contacts(rollouts: list[Rollout]) -> bool:
    """Whether every rollout holds contacts and forces at the physics rate."""
    return bool(rollouts) and all(
        r.foot_contact_substeps is not None and r.foot_force_substeps is not None for r in rollouts
    )


def _differs(replayed: Rollout, stored: Rollout) -> str | None:
    """How a replayed episode differs from the stored one, or None if it reproduces it."""
    if replayed.steps != stored.steps:
        return f"{replayed.steps} steps, stored {stored.steps}"
    if replayed.unstable != stored.unstable:
        return f"unstable={replayed.unstable}, stored {stored.unstable}"
    contact = (np.asarray(replayed.foot_contact, dtype=bool) != stored.foot_contact).any(axis=1)
    if contact.any():
        return f"foot contacts differ at {int(contact.sum())} steps, first at step {int(np.argmax(contact))}"
    v_new, v_old = replayed.velocity.astype(np.float32), stored.velocity.astype(np.float32)
    if not np.array_equal(v_new, v_old):
        step = int(np.argmax(v_new != v_old))
        return f"velocity differs at float32 precision, first at step {step} ({v_new[step]!r} vs {v_old[step]!r})"
    ctrl = replayed.to_arrays()["ctrl_int8"] != np.round(stored.ctrl * 127).astype(np.int8)
    if ctrl.any():
        return f"controls differ at int8 precision at {int(ctrl.any(axis=1).sum())} steps"
    return None


def replay_run(folder: str | Path) -> list[Rollout]:
    """Re-run a run's final evaluation episodes with its saved policy, exactly as training
    evaluated them, and return the replayed rollouts (with physics-rate contacts).

    The folder is verified first (:func:`~quadlab.runs.results.verify_run`). Raises
    :class:`~quadlab.runs.results.ResultMismatch` with a one-line reason when the replay does not reproduce the
    stored rollouts (other code, other package versions, or an altered file). The shipped
    runs trained and evaluated with one torch thread (their manifests' ``torch_threads``);
    a caller that replays them sets the same (``torch.set_num_threads(1)``).
    """
    from quadlab.runs.config import RunConfig, eval_seed, make_env
    from quadlab.runs.results import load_policy, verify_run
    from quadlab.runs.training import evaluate_policy_rows

    folder = Path(folder)
    manifest = verify_run(folder)
    cfg = RunConfig.from_dict(manifest["config"])
    stored = load_rollouts(folder / "rollouts.npz")
    if len(stored) != cfg.eval_episodes:
        raise ResultMismatch(
            f"{folder.name}: rollouts.npz holds {len(stored)} episodes, its configuration evaluates {cfg.eval_episodes}"
        )
    policy = load_policy(folder)
    _, replayed = evaluate_policy_rows(policy, make_env(cfg), cfg, 0, 0.0, return_rollouts=True)
    for k, (new, old) in enumerate(zip(replayed, stored)):
        seed = eval_seed(cfg.seed, k)
        problem = _differs(new, old)
        if problem is not None:
            raise ResultMismatch(
                f"{folder.name}: the replay of evaluation episode {k} (seed {seed}) does not reproduce "
                f"rollouts.npz: {problem}"
            )
    return replayed


def write_physics_contacts(folder: str | Path, replayed: list[Rollout]) -> dict[str, Any]:
    """Write ``physics_contacts.npz`` and its sidecar ``physics_contacts.json`` into a run
    folder from replayed rollouts (:func:`replay_run`); return the sidecar.

    Each file is written to a temporary name and renamed; the sidecar comes last, so a crash
    between the two leaves a derived file that :func:`verify_physics_contacts` refuses (and
    :func:`replay_missing` writes again). Nothing the manifest checksums is touched.
    """
    from quadlab.runs.config import RunConfig, eval_seed
    from quadlab.runs.provenance import git_commit, package_versions, quadlab_version, timestamp
    from quadlab.runs.results import verify_run

    folder = Path(folder)
    manifest = verify_run(folder)
    cfg = RunConfig.from_dict(manifest["config"])
    if not has_physics_contacts(replayed):
        raise ValueError(f"{folder.name}: the rollouts to write must all hold physics-rate contacts and forces")
    arrays: dict[str, np.ndarray] = {"n": np.array(len(replayed))}
    for i, r in enumerate(replayed):
        arrays[f"{i}/foot_contact_substeps"] = np.asarray(r.foot_contact_substeps, dtype=bool)
        arrays[f"{i}/foot_force_substeps"] = np.asarray(r.foot_force_substeps).astype(np.float16)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]  # the stub mistakes **arrays for allow_pickle
    data = buf.getvalue()
    atomic_write_bytes(folder / DERIVED_FILE, data)
    sidecar = {
        "format": DERIVED_FORMAT,
        "file": DERIVED_FILE,
        "sha256": hashlib.sha256(data).hexdigest(),
        "derived_from": "rollouts.npz",
        "source_sha256": sha256(folder / "rollouts.npz"),
        "run_id": folder.name,
        "episodes": len(replayed),
        "eval_seeds": [eval_seed(cfg.seed, k) for k in range(len(replayed))],
        "frame_skip": int(np.asarray(replayed[0].foot_contact_substeps).shape[1]),
        "quadlab_version": quadlab_version(),
        "git_commit": git_commit(),
        "packages": package_versions(),
        "created": timestamp(),
        "how": "final evaluation episodes replayed with the saved policy (quadlab.analysis.replay)",
    }
    atomic_write_json(folder / SIDECAR_FILE, sidecar)
    return sidecar


def verify_physics_contacts(folder: str | Path) -> dict[str, Any]:
    """Check a run folder's derived file against its sidecar and its source; return the sidecar.

    Raises :class:`~quadlab.runs.results.ResultMismatch` with a one-line reason when the sidecar is unreadable or
    names another run, when ``physics_contacts.npz`` is missing or its SHA-256 is not the
    sidecar's, or when ``rollouts.npz`` is not the file it was derived from (its SHA-256 is
    neither the sidecar's nor the manifest's). Raises FileNotFoundError when there is no
    sidecar at all (the run was never replayed).
    """
    folder = Path(folder)
    path = folder / SIDECAR_FILE
    if not path.is_file():
        raise FileNotFoundError(
            f"{folder.name}: no {SIDECAR_FILE}; its rollouts predate physics-rate contacts and it was not "
            f"replayed (run scripts/replay_contacts.py)"
        )
    try:
        side = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise ResultMismatch(f"{folder.name}: {SIDECAR_FILE} does not read as JSON ({err})") from None
    if not isinstance(side, dict) or side.get("format") != DERIVED_FORMAT:
        got = side.get("format") if isinstance(side, dict) else type(side).__name__
        raise ResultMismatch(f"{folder.name}: {SIDECAR_FILE} has format {got!r}, this quadlab reads {DERIVED_FORMAT}")
    if side.get("run_id") != folder.name:
        raise ResultMismatch(f"{folder.name}: {SIDECAR_FILE} is for run {side.get('run_id')!r}")
    derived = folder / DERIVED_FILE
    if not derived.is_file():
        raise ResultMismatch(f"{folder.name}: {SIDECAR_FILE} describes {DERIVED_FILE}, which is missing")
    digest = sha256(derived)
    if digest != side.get("sha256"):
        raise ResultMismatch(
            f"{folder.name}: {DERIVED_FILE} has checksum {digest[:12]}..., its sidecar records "
            f"{str(side.get('sha256'))[:12]}...; the file was altered"
        )
    source = sha256(folder / "rollouts.npz")
    manifest_source = _manifest_checksum(folder)
    if source != side.get("source_sha256") or source != manifest_source:
        raise ResultMismatch(
            f"{folder.name}: rollouts.npz has checksum {source[:12]}..., but {DERIVED_FILE} was derived from "
            f"{str(side.get('source_sha256'))[:12]}... (manifest: {str(manifest_source)[:12]}...); "
            "the source was altered"
        )
    return side


def _manifest_checksum(folder: Path) -> str | None:
    from quadlab.runs.results import read_manifest

    return read_manifest(folder)["files"].get("rollouts.npz")


def _attach(folder: Path, rollouts: list[Rollout]) -> list[Rollout]:
    """The rollouts with the derived file's physics-rate contacts and forces (checked)."""
    verify_physics_contacts(folder)
    try:
        return _attach_verified(folder, rollouts)
    except (OSError, EOFError, KeyError, TypeError, IndexError, zipfile.BadZipFile, zlib.error) as err:
        # a damaged file whose checksums were updated with it: say so in one line
        raise ResultMismatch(f"{folder.name}: {DERIVED_FILE} does not read ({type(err).__name__}: {err})") from None
    except ValueError as err:
        if isinstance(err, ResultMismatch):
            raise
        raise ResultMismatch(f"{folder.name}: {DERIVED_FILE} does not read ({type(err).__name__}: {err})") from None


def _attach_verified(folder: Path, rollouts: list[Rollout]) -> list[Rollout]:
    with np.load(folder / DERIVED_FILE, allow_pickle=False) as z:
        n = int(z["n"])
        if n != len(rollouts):
            raise ResultMismatch(f"{folder.name}: {DERIVED_FILE} holds {n} episodes, rollouts.npz {len(rollouts)}")
        out = []
        for i, r in enumerate(rollouts):
            contact = np.asarray(z[f"{i}/foot_contact_substeps"], dtype=bool)
            force = np.asarray(z[f"{i}/foot_force_substeps"], dtype=np.float64)
            if contact.shape != force.shape or contact.ndim != 3 or contact.shape[0] != r.steps:
                raise ResultMismatch(
                    f"{folder.name}: episode {i} of {DERIVED_FILE} has shape {contact.shape}, "
                    f"its rollout {r.steps} steps"
                )
            if not np.array_equal(contact[:, -1], r.foot_contact):
                raise ResultMismatch(
                    f"{folder.name}: episode {i} of {DERIVED_FILE} does not end each step with rollouts.npz's contact"
                )
            out.append(dataclasses.replace(r, foot_contact_substeps=contact, foot_force_substeps=force))
    return out


def load_physics_rollouts(folder: str | Path, fallback: bool = False) -> list[Rollout]:
    """A run's final evaluation rollouts with physics-rate contacts and forces.

    The folder is verified (:func:`~quadlab.runs.results.verify_run`). Rollouts that hold
    physics-rate contacts already are returned as stored; otherwise they come from the
    derived ``physics_contacts.npz`` after :func:`verify_physics_contacts` (a mismatch raises
    :class:`~quadlab.runs.results.ResultMismatch`). A run never replayed raises FileNotFoundError, or with
    ``fallback`` returns its control-rate rollouts.
    """
    from quadlab.runs.results import verify_run

    folder = Path(folder)
    verify_run(folder)
    rollouts = load_rollouts(folder / "rollouts.npz")
    if has_physics_contacts(rollouts):
        return rollouts
    if fallback and not (folder / SIDECAR_FILE).exists():
        return rollouts
    return _attach(folder, rollouts)


def replay_missing(results_dir: str | Path, progress: bool = False) -> list[dict[str, Any]]:
    """Write the derived file for every run folder in ``results_dir`` that lacks physics-rate
    contacts; one row per run folder: ``run_id``, ``state`` ("has physics contacts", "already
    replayed", "replayed" or "failed"), ``bytes`` (the derived file's size) and ``problem``.

    A derived file that exists but does not verify is replayed again; a replay that does not
    reproduce the stored rollouts is a "failed" row with the reason, and the others go on.
    Folders whose names start with "." (temporaries, locks) are skipped.
    """
    from quadlab.runs.results import verify_run

    results_dir = Path(results_dir)
    if not results_dir.is_dir():
        raise ValueError(f"results_dir must be a folder of run folders, got {str(results_dir)!r}")
    rows = []
    for folder in sorted(p for p in results_dir.iterdir() if p.is_dir() and not p.name.startswith(".")):
        if not (folder / "manifest.json").is_file():
            continue
        row: dict[str, Any] = {"run_id": folder.name, "state": "", "bytes": 0, "problem": None}
        try:
            verify_run(folder)
            if has_physics_contacts(load_rollouts(folder / "rollouts.npz")):
                row["state"] = "has physics contacts"
            else:
                try:
                    verify_physics_contacts(folder)
                    row["state"] = "already replayed"
                except (FileNotFoundError, ResultMismatch):
                    write_physics_contacts(folder, replay_run(folder))
                    verify_physics_contacts(folder)
                    row["state"] = "replayed"
                row["bytes"] = (folder / DERIVED_FILE).stat().st_size
        except ResultMismatch as err:
            row["state"], row["problem"] = "failed", str(err)
        if progress:
            size = f" ({row['bytes'] / 1000:.1f} kB)" if row["bytes"] else ""
            print(
                f"{row['run_id']}: {row['state']}{size}" + (f": {row['problem']}" if row["problem"] else ""), flush=True
            )
        rows.append(row)
    return rows
