"""quadlab.analysis.replay: physics-rate contacts for old runs by exact replay, on a quick SAC
run trained into a temporary folder and then made "old" (its rollouts stripped of their
physics-rate arrays, as rollouts recorded before quadlab 0.3 are)."""

from __future__ import annotations

import dataclasses
import io
import json
import shutil

import numpy as np
import pytest
import torch

from quadlab.analysis.gait_runs import gait_table, load_rollouts_by_run
from quadlab.analysis.replay import (
    DERIVED_FILE,
    SIDECAR_FILE,
    load_physics_rollouts,
    replay_missing,
    replay_run,
    verify_physics_contacts,
    write_physics_contacts,
)
from quadlab.measure.rollout import load_rollouts, save_rollouts
from quadlab.runs.config import EVAL_SEED_OFFSET, RunConfig
from quadlab.runs.errors import ResultMismatch
from quadlab.runs.results import read_manifest, run_files, verify_run
from quadlab.runs.training import train_run
from quadlab.util.io import atomic_write_json, sha256

torch.set_num_threads(1)


def reseal(folder, rollouts) -> None:
    """Save ``rollouts`` as the folder's rollouts.npz and record its checksum in the manifest,
    as if the run had been written that way (verify_run then passes)."""
    save_rollouts(rollouts, folder / "rollouts.npz")
    manifest = read_manifest(folder)
    manifest["files"]["rollouts.npz"] = sha256(folder / "rollouts.npz")
    atomic_write_json(folder / "manifest.json", manifest)
    verify_run(folder)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A quick SAC run as written (with physics-rate contacts): (cfg, folder, rollouts)."""
    base = tmp_path_factory.mktemp("replay")
    cfg = RunConfig(gait="gallop", seed=2).quick()
    train_run(cfg, base / "results", base / "cache", progress=False)
    folder = base / "results" / cfg.run_id
    return cfg, folder, load_rollouts(folder / "rollouts.npz")


@pytest.fixture
def old_run(trained, tmp_path):
    """A copy of the trained run whose rollouts lack physics-rate contacts."""
    cfg, folder, full = trained
    copy = tmp_path / "results" / folder.name
    shutil.copytree(folder, copy)
    reseal(copy, [dataclasses.replace(r, foot_contact_substeps=None, foot_force_substeps=None) for r in full])
    assert load_rollouts(copy / "rollouts.npz")[0].foot_contact_substeps is None
    return cfg, copy, full


def checksums(folder) -> dict[str, str]:
    return {name: sha256(folder / name) for name in (*run_files("sac"), "manifest.json")}


def test_the_replay_reproduces_the_run_exactly(old_run):
    cfg, folder, full = old_run
    replayed = replay_run(folder)
    assert len(replayed) == cfg.eval_episodes == len(full)
    for new, old in zip(replayed, full):
        assert np.array_equal(new.foot_contact, old.foot_contact)
        assert np.array_equal(new.velocity.astype(np.float32), old.velocity.astype(np.float32))
        # the physics-rate arrays the training run recorded, exactly
        assert np.array_equal(new.foot_contact_substeps, old.foot_contact_substeps)
        assert np.array_equal(new.foot_force_substeps.astype(np.float16), old.foot_force_substeps.astype(np.float16))


def test_write_and_load_the_derived_file(old_run):
    cfg, folder, full = old_run
    before = checksums(folder)
    rows = replay_missing(folder.parent)
    assert [(r["run_id"], r["state"]) for r in rows] == [(folder.name, "replayed")]
    assert checksums(folder) == before, "no checksummed file is touched"
    verify_run(folder)
    assert 0 < rows[0]["bytes"] == (folder / DERIVED_FILE).stat().st_size < 20_000  # 1 x 100 steps
    side = json.loads((folder / SIDECAR_FILE).read_text())
    assert side["sha256"] == sha256(folder / DERIVED_FILE)
    assert side["source_sha256"] == sha256(folder / "rollouts.npz") == read_manifest(folder)["files"]["rollouts.npz"]
    assert side["run_id"] == folder.name
    assert side["eval_seeds"] == [EVAL_SEED_OFFSET + 1000 * cfg.seed + k for k in range(cfg.eval_episodes)]
    assert side["quadlab_version"] and side["git_commit"]
    with np.load(folder / DERIVED_FILE) as z:
        assert z["0/foot_contact_substeps"].dtype == bool and z["0/foot_force_substeps"].dtype == np.float16
        assert z["0/foot_contact_substeps"].shape == (100, 5, 4)

    loaded = load_physics_rollouts(folder)
    for new, old in zip(loaded, full):
        assert np.array_equal(new.foot_contact_substeps, old.foot_contact_substeps)
        assert np.array_equal(new.foot_force_substeps, old.foot_force_substeps.astype(np.float16).astype(np.float64))
        assert np.array_equal(new.velocity, old.velocity)
    # done and valid: not replayed again
    mtime = (folder / DERIVED_FILE).stat().st_mtime_ns
    assert replay_missing(folder.parent)[0]["state"] == "already replayed"
    assert (folder / DERIVED_FILE).stat().st_mtime_ns == mtime
    # and the gait tables label it at the physics rate
    by_run = load_rollouts_by_run([cfg], folder.parent, physics_contacts=True)
    assert gait_table(by_run, [cfg])["contact_rate"].tolist() == ["physics"]
    assert gait_table(load_rollouts_by_run([cfg], folder.parent), [cfg])["contact_rate"].tolist() == ["control"]


def test_a_run_never_replayed(old_run):
    cfg, folder, _ = old_run
    with pytest.raises(FileNotFoundError, match="replay_contacts.py"):
        load_physics_rollouts(folder)
    assert load_physics_rollouts(folder, fallback=True)[0].foot_contact_substeps is None


def test_a_run_with_physics_contacts_needs_no_replay(trained, tmp_path):
    cfg, folder, full = trained
    copy = tmp_path / folder.name
    shutil.copytree(folder, copy)
    assert replay_missing(tmp_path)[0]["state"] == "has physics contacts"
    assert not (copy / DERIVED_FILE).exists()
    assert np.array_equal(load_physics_rollouts(copy)[0].foot_contact_substeps, full[0].foot_contact_substeps)


def tampered_npz(path, change) -> None:
    """Rewrite an .npz with ``change(arrays)`` applied (a valid file with other contents)."""
    with np.load(path) as z:
        arrays = {k: z[k].copy() for k in z.files}
    change(arrays)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    path.write_bytes(buf.getvalue())


def test_a_tampered_derived_file_is_refused(old_run):
    cfg, folder, _ = old_run
    write_physics_contacts(folder, replay_run(folder))

    def flip(arrays):
        arrays["0/foot_contact_substeps"][10, -1, 0] ^= True  # the last physics step of step 10

    tampered_npz(folder / DERIVED_FILE, flip)
    with pytest.raises(ResultMismatch, match=r"physics_contacts\.npz has checksum .* the file was altered"):
        load_physics_rollouts(folder)
    # A sidecar made to match the altered file does not hide it here: the file no longer ends
    # each control step with rollouts.npz's contact. (A change to the other physics steps with
    # a sidecar to match would pass: the checksums catch accidents, not forgery.)
    side = json.loads((folder / SIDECAR_FILE).read_text())
    atomic_write_json(folder / SIDECAR_FILE, {**side, "sha256": sha256(folder / DERIVED_FILE)})
    with pytest.raises(ResultMismatch, match="does not end each step"):
        load_physics_rollouts(folder)
    atomic_write_json(folder / SIDECAR_FILE, {**side, "run_id": "another-run"})
    with pytest.raises(ResultMismatch, match="is for run 'another-run'"):
        verify_physics_contacts(folder)
    (folder / DERIVED_FILE).unlink()
    atomic_write_json(folder / SIDECAR_FILE, side)
    with pytest.raises(ResultMismatch, match="which is missing"):
        load_physics_rollouts(folder)
    (folder / SIDECAR_FILE).write_text("{not json")
    with pytest.raises(ResultMismatch, match="does not read as JSON"):
        load_physics_rollouts(folder, fallback=True)  # a broken sidecar is no reason to fall back
    # replay_missing writes a broken derived file again
    assert replay_missing(folder.parent)[0]["state"] == "replayed"
    load_physics_rollouts(folder)


def test_a_tampered_source_is_refused(old_run):
    cfg, folder, _ = old_run
    write_physics_contacts(folder, replay_run(folder))
    stored = load_rollouts(folder / "rollouts.npz")
    # Re-sealed with a new manifest checksum, so that verify_run passes: the derived file is
    # still refused, since it was derived from another rollouts.npz.
    reseal(folder, [dataclasses.replace(stored[0], velocity=stored[0].velocity + 0.5)])
    with pytest.raises(ResultMismatch, match="the source was altered"):
        load_physics_rollouts(folder)
    # Altered without the manifest: verify_run refuses it first.
    (folder / "rollouts.npz").write_bytes((folder / "rollouts.npz").read_bytes()[:-10])
    with pytest.raises(ResultMismatch, match="rollouts.npz has checksum"):
        load_physics_rollouts(folder)


def test_a_replay_that_does_not_reproduce_the_run_is_refused(old_run):
    cfg, folder, _ = old_run
    stored = load_rollouts(folder / "rollouts.npz")
    contact = stored[0].foot_contact.copy()
    contact[40, 1] = ~contact[40, 1]
    reseal(folder, [dataclasses.replace(stored[0], foot_contact=contact)])
    with pytest.raises(
        ResultMismatch, match=r"episode 0 .* does not reproduce rollouts\.npz: foot contacts differ at 1 steps"
    ):
        replay_run(folder)
    # one float32 step of velocity is enough
    v = stored[0].velocity.astype(np.float32)
    v[7] = np.nextafter(v[7], np.float32(np.inf))
    reseal(folder, [dataclasses.replace(stored[0], velocity=v.astype(np.float64))])
    with pytest.raises(ResultMismatch, match="velocity differs at float32 precision, first at step 7"):
        replay_run(folder)
    rows = replay_missing(folder.parent)
    assert rows[0]["state"] == "failed" and "velocity differs" in rows[0]["problem"]
    assert not (folder / DERIVED_FILE).exists() and not (folder / SIDECAR_FILE).exists()
    # a policy from another run: its manifest checksum no longer matches, refused before replay
    (folder / "policy.pt").write_bytes(b"not a policy")
    with pytest.raises(ResultMismatch, match="policy.pt has checksum"):
        replay_run(folder)


def test_bad_results_dir_raises(tmp_path):
    with pytest.raises(ValueError, match="results_dir must be a folder"):
        replay_missing(tmp_path / "nowhere")
    assert replay_missing(tmp_path) == []
