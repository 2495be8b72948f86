"""Integrity of what the library reads back (issue 28, sections 1 and 3), hostile-input style.

Every file the library reads is data: a payload planted in any of them (with its checksum
rewritten, so that the checksums are no help) is refused in one line and never runs: each
payload would create a marker file, which must not exist afterwards. A checkpoint that is
not a whole checkpoint of the run asked for is refused, nothing is trained, and the run
restarts only when asked (``restart=True``, ``quadlab train --restart``). The shipped runs,
migrated to the data-only layout, still evaluate to their recorded numbers.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import pickle
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from quadlab.cli import main
from quadlab.runs import training
from quadlab.runs.checkpoints import CheckpointRefused, evaluation_steps
from quadlab.runs.config import RunConfig
from quadlab.runs.errors import ResultMismatch
from quadlab.runs.results import (
    FORMAT,
    load_final_rollouts,
    load_history,
    load_policy,
    read_manifest,
    run_files,
    verify_run,
)
from quadlab.runs.training import train_run
from quadlab.util.io import atomic_write_json, sha256

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "results"


def _migration_script():
    spec = importlib.util.spec_from_file_location("migrate_results", ROOT / "scripts" / "migrate_results.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


migrate = _migration_script()


class Payload:
    """Unpickled by a loader that runs code, it creates the file ``marker``."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def one_line(err: BaseException | str, *words: str) -> str:
    text = str(err)
    assert "\n" not in text and "Traceback" not in text, text
    for word in words:
        assert word in text, (word, text)
    return text


def reseal(folder: Path, name: str) -> None:
    """Record ``name``'s new checksum in the run's manifest: the checksums no longer help."""
    m = read_manifest(folder)
    m["files"][name] = sha256(folder / name)
    atomic_write_json(folder / "manifest.json", m)


def reseal_checkpoint(folder: Path, name: str, **changes) -> None:
    state = json.loads((folder / "state.json").read_text())
    if (folder / name).exists():
        state["files"][name] = sha256(folder / name)
    state.update(changes)
    atomic_write_json(folder / "state.json", state)


def quick(**kw) -> RunConfig:
    return RunConfig(**kw).quick()


class _Killed(Exception):
    pass


def _checkpoint(cfg: RunConfig, base: Path, kills: int) -> Path:
    """Train ``cfg`` until its ``kills``-th checkpoint (then the process "dies"); the cache."""
    original = training.Checkpoints.save

    def save_then_die(self, *args):
        raise _Killed(original(self, *args))

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(training.Checkpoints, "save", save_then_die)
        for _ in range(kills):
            with pytest.raises(_Killed):
                train_run(cfg, base / "results", base / "cache", progress=False)
    return base / "cache"


# -- module fixtures: two quick result folders, two checkpoints -----------------------------

SAC = quick(gait="gallop", seed=7)
PPO = quick(algo="ppo", gait="trot", seed=7)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("runs")
    for cfg in (SAC, PPO):
        train_run(cfg, base / "results", base / "cache", progress=False)
    return base / "results"


@pytest.fixture
def run(runs, tmp_path):
    """A fresh copy of a finished run: ``run("sac")`` or ``run("ppo")``."""

    def copy(algo: str, into: str = "results") -> Path:
        cfg = SAC if algo == "sac" else PPO
        return Path(shutil.copytree(runs / cfg.run_id, tmp_path / into / cfg.run_id))

    return copy


@pytest.fixture(scope="module")
def caches(tmp_path_factory):
    """Pristine caches with one checkpoint each: SAC at step 400 (evaluated at 200 and 400),
    PPO at step 512."""
    return {
        "sac": _checkpoint(SAC, tmp_path_factory.mktemp("sac-ckpt"), kills=2),
        "ppo": _checkpoint(PPO, tmp_path_factory.mktemp("ppo-ckpt"), kills=1),
    }


@pytest.fixture
def checkpoint(caches, tmp_path):
    """A fresh copy of a checkpoint: ``checkpoint("sac")`` -> (cfg, its step folder, cache)."""

    def copy(algo: str):
        cfg = SAC if algo == "sac" else PPO
        cache = Path(shutil.copytree(caches[algo], tmp_path / f"cache-{algo}"))
        folder = next((cache / "checkpoints" / cfg.run_id).glob("step-*"))
        return cfg, folder, cache

    return copy


def refused_resume(cfg: RunConfig, cache: Path, tmp_path: Path, *words: str) -> str:
    """Resuming is refused in one line naming ``words`` and how to restart; nothing trained."""
    with pytest.raises(CheckpointRefused) as err:
        train_run(cfg, tmp_path / "out", cache, progress=False)
    assert not (tmp_path / "out" / cfg.run_id).exists()
    return one_line(err.value, *words, "restart=True", "--restart")


# -- the payloads are real ------------------------------------------------------------------


def test_the_payloads_run_under_a_loader_that_runs_code(tmp_path):
    """Control: each planted form really runs under the loaders the library no longer uses."""
    marker = tmp_path / "PWNED"
    torch.save({"w": torch.zeros(1), "payload": Payload(marker)}, tmp_path / "p.pt")
    torch.load(tmp_path / "p.pt", weights_only=False)
    assert marker.exists()
    marker.unlink()
    np.savez(tmp_path / "o.npz", a=np.array([Payload(marker)], dtype=object))
    with np.load(tmp_path / "o.npz", allow_pickle=True) as z:
        z["a"]
    assert marker.exists()


# -- result folders: a payload in each file kind --------------------------------------------


@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_a_payload_added_to_a_valid_policy_file_never_runs(run, tmp_path, capsys, algo):
    folder, marker = run(algo), tmp_path / "PWNED"
    state = torch.load(folder / "policy.pt", weights_only=True)
    torch.save({**state, "extra": Payload(marker)}, folder / "policy.pt")
    reseal(folder, "policy.pt")
    with pytest.raises(ResultMismatch) as err:
        load_policy(folder)
    one_line(err.value, folder.name, "policy.pt", "io.open", "refused")
    # ... nor through the command line (evaluate prints nothing but the one-line error)
    assert main(["evaluate", str(folder), "--episodes", "1"]) == 2
    out, text = capsys.readouterr()
    assert out == "" and text.startswith("quadlab evaluate: error: ") and "policy.pt" in text
    assert len(text.strip().splitlines()) == 1
    assert not marker.exists()


@pytest.mark.filterwarnings("ignore:Detected pickle protocol")  # torch's note on the bare pickle
def test_a_policy_file_that_is_a_bare_pickle_or_has_other_weights_is_refused(run, tmp_path):
    folder, marker = run("sac"), tmp_path / "PWNED"
    (folder / "policy.pt").write_bytes(pickle.dumps(Payload(marker)))
    reseal(folder, "policy.pt")
    one_line(pytest.raises(ResultMismatch, load_policy, folder).value, "policy.pt", "not a plain tensor file")
    torch.save({"mu.weight": torch.zeros(3, 3)}, folder / "policy.pt")
    reseal(folder, "policy.pt")
    one_line(pytest.raises(ResultMismatch, load_policy, folder).value, "policy.pt holds ['mu.weight']")
    assert not marker.exists()


def test_a_payload_in_the_normalisation_never_runs_and_bad_statistics_are_refused(run, tmp_path):
    folder, marker = run("ppo"), tmp_path / "PWNED"
    with np.load(folder / "normalization.npz") as z:
        good = {k: z[k] for k in z.files}
    np.savez(folder / "normalization.npz", **{**good, "mean": np.array([Payload(marker)], dtype=object)})
    reseal(folder, "normalization.npz")
    one_line(pytest.raises(ResultMismatch, load_policy, folder).value, "normalization.npz", "not plain arrays")
    np.savez(folder / "normalization.npz", **{**good, "var": np.full_like(good["var"], np.nan)})
    reseal(folder, "normalization.npz")
    one_line(pytest.raises(ResultMismatch, load_policy, folder).value, "normalization.npz", "finite")
    assert not marker.exists()


def test_a_payload_in_the_rollouts_never_runs(run, tmp_path):
    from quadlab.analysis.replay import replay_run

    folder, marker = run("sac"), tmp_path / "PWNED"
    with np.load(folder / "rollouts.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["0/velocity"] = np.array([Payload(marker)], dtype=object)
    np.savez(folder / "rollouts.npz", **arrays)
    reseal(folder, "rollouts.npz")
    one_line(pytest.raises(ValueError, load_final_rollouts, SAC, folder.parent).value, "rollouts.npz")
    one_line(pytest.raises(ValueError, replay_run, folder).value, "rollouts.npz")
    assert not marker.exists()


def test_a_payload_in_the_history_or_the_physics_contacts_never_runs(run, tmp_path):
    from quadlab.analysis.replay import DERIVED_FILE, SIDECAR_FILE, load_physics_rollouts

    folder, marker = run("sac"), tmp_path / "PWNED"
    (folder / "history.csv").write_bytes(pickle.dumps(Payload(marker)))
    reseal(folder, "history.csv")
    one_line(pytest.raises(ResultMismatch, load_history, [SAC], folder.parent).value, "history.csv")
    # a shipped run's derived physics-rate contacts, replaced by an object array and resealed
    shipped = next(p for p in sorted(SHIPPED.iterdir()) if (p / SIDECAR_FILE).exists())
    other = Path(shutil.copytree(shipped, tmp_path / "shipped" / shipped.name))
    np.savez(other / DERIVED_FILE, n=np.array(3), **{"0/foot_contact_substeps": np.array([Payload(marker)])})
    side = json.loads((other / SIDECAR_FILE).read_text())
    atomic_write_json(other / SIDECAR_FILE, {**side, "sha256": sha256(other / DERIVED_FILE)})
    one_line(pytest.raises(ResultMismatch, load_physics_rollouts, other).value, DERIVED_FILE)
    assert not marker.exists()


def test_an_altered_manifest_is_refused_in_one_line(run):
    folder = run("ppo")
    m = read_manifest(folder)
    atomic_write_json(folder / "manifest.json", {**m, "policy": {**m["policy"], "net_arch": {"pi": [8], "vf": [8]}}})
    one_line(pytest.raises(ResultMismatch, verify_run, folder).value, "policy architecture", "altered")
    atomic_write_json(folder / "manifest.json", {**m, "files": {**m["files"], "vecnormalize.pkl": "0" * 64}})
    assert verify_run(folder)  # an extra checksum names a file that is never read
    assert not (folder / "vecnormalize.pkl").exists()


# -- old-layout (pickle) folders and the migration ------------------------------------------


def _make_format_1(folder: Path, cfg: RunConfig, marker: Path | None = None) -> dict:
    """Turn a format-2 folder back into what format 1 held: SB3's ``policy.save`` file (and for
    PPO ``vecnormalize.pkl``), the old manifest. With ``marker``, the old files carry a payload."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from quadlab.runs.config import make_env

    policy = load_policy(folder)
    network = getattr(policy, "policy", policy)
    network.save(str(folder / "policy.pt"))
    if marker is not None:
        saved = torch.load(folder / "policy.pt", weights_only=False)
        saved["data"]["payload"] = Payload(marker)
        torch.save(saved, folder / "policy.pt")
    m = read_manifest(folder)
    m.pop("policy")
    files = {name: sha256(folder / name) for name in run_files(cfg.algo)}
    if cfg.algo == "ppo":
        venv = VecNormalize(DummyVecEnv([lambda: make_env(cfg)]), clip_obs=policy.clip_obs, epsilon=policy.epsilon)
        venv.obs_rms.mean, venv.obs_rms.var = policy.mean.copy(), policy.var.copy()
        with np.load(folder / "normalization.npz") as z:
            venv.obs_rms.count = float(z["count"])
        venv.save(str(folder / "vecnormalize.pkl"))
        files["vecnormalize.pkl"] = sha256(folder / "vecnormalize.pkl")
    atomic_write_json(folder / "manifest.json", {**m, "format": 1, "files": files})
    return {k: v.clone() for k, v in network.state_dict().items()}


@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_an_old_layout_folder_is_refused_then_migrated_with_the_same_weights(run, algo):
    folder = run(algo)
    cfg = SAC if algo == "sac" else PPO
    weights = _make_format_1(folder, cfg)
    for load in (verify_run, load_policy):
        one_line(pytest.raises(ResultMismatch, load, folder).value, "format 1", "scripts/migrate_results.py")
    line = migrate.migrate_run(folder, replay=False)
    assert "migrated" in line and verify_run(folder)["format"] == FORMAT
    assert not (folder / "vecnormalize.pkl").exists()
    loaded = load_policy(folder)
    state = getattr(loaded, "policy", loaded).state_dict()
    assert all(torch.equal(state[k], weights[k]) for k in weights)
    assert "already" in migrate.migrate_run(folder, replay=False)  # idempotent


def test_a_migration_stopped_halfway_is_finished_by_the_next_call(run, monkeypatch):
    folder = run("ppo")
    _make_format_1(folder, PPO)
    monkeypatch.setattr(migrate, "_finish", lambda folder, manifest: (_ for _ in ()).throw(_Killed()))
    with pytest.raises(_Killed):  # stopped after the new manifest, before the renames
        migrate.migrate_run(folder, replay=False)
    assert (folder / migrate.NEW_POLICY).exists() and (folder / "vecnormalize.pkl").exists()
    monkeypatch.undo()
    assert "policy.pt put in place" in migrate.migrate_run(folder, replay=False)
    assert verify_run(folder) and not (folder / "vecnormalize.pkl").exists()


def test_the_migration_runs_no_payload_of_an_old_folder(run, tmp_path):
    marker = tmp_path / "PWNED"
    folder = run("ppo")
    _make_format_1(folder, PPO, marker=marker)  # the payload in the old policy file's data
    one_line(pytest.raises(migrate.MigrationError, migrate.migrate_run, folder).value, "io.open", "refused")
    other = run("ppo", into="other")
    _make_format_1(other, PPO)
    (other / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    m = read_manifest(other)
    m["files"]["vecnormalize.pkl"] = sha256(other / "vecnormalize.pkl")
    atomic_write_json(other / "manifest.json", m)
    one_line(pytest.raises(migrate.MigrationError, migrate.migrate_run, other).value, "vecnormalize.pkl", "refused")
    assert not marker.exists()
    assert read_manifest(folder)["format"] == read_manifest(other)["format"] == 1  # both left as they were


# -- checkpoints: a payload in each file kind, and resumes that would lose data -------------


@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_a_payload_in_a_checkpoints_model_file_never_runs(checkpoint, tmp_path, algo):
    cfg, folder, cache = checkpoint(algo)
    marker = tmp_path / "PWNED"
    data = torch.load(folder / "model.pt", weights_only=True)
    data["parameters"]["policy"]["extra"] = Payload(marker)
    torch.save(data, folder / "model.pt")
    reseal_checkpoint(folder, "model.pt")
    refused_resume(cfg, cache, tmp_path, "model.pt", "io.open")
    assert not marker.exists()


@pytest.mark.parametrize("algo, name", [("sac", "replay.npz"), ("sac", "resume.npz"), ("ppo", "resume.npz")])
def test_a_payload_in_a_checkpoints_arrays_never_runs(checkpoint, tmp_path, algo, name):
    cfg, folder, cache = checkpoint(algo)
    marker = tmp_path / "PWNED"
    with np.load(folder / name) as z:
        arrays = {k: z[k] for k in z.files}
    arrays[next(iter(arrays))] = np.array([Payload(marker)], dtype=object)
    np.savez(folder / name, **arrays)
    reseal_checkpoint(folder, name)
    refused_resume(cfg, cache, tmp_path, name, "not plain arrays")
    assert not marker.exists()


def test_a_checkpoint_of_another_run_is_refused(checkpoint, tmp_path):
    cfg, folder, cache = checkpoint("sac")  # a gallop checkpoint, filed under a trot run's id
    trot = dataclasses.replace(cfg, gait="trot")
    shutil.move(str(folder.parent), str(folder.parent.with_name(trot.run_id)))
    text = refused_resume(trot, cache, tmp_path, f"checkpoint of run {cfg.run_id!r}")
    assert trot.run_id in text


def test_a_truncated_checkpoint_history_is_refused_and_never_shortens_a_run(checkpoint, tmp_path):
    cfg, folder, cache = checkpoint("sac")
    frame = pd.read_csv(folder / "history.csv")
    assert frame["timesteps"].tolist() == evaluation_steps(cfg, 400) == [200, 400]
    frame.iloc[:1].to_csv(folder / "history.csv", index=False)
    refused_resume(cfg, cache, tmp_path, "history.csv has checksum", "cut short")
    reseal_checkpoint(folder, "history.csv", history_rows=1)  # checksums rewritten: still refused
    refused_resume(cfg, cache, tmp_path, "history.csv has 1 rows", "step 400 has 2 (2 evaluations")


def test_a_missing_resume_state_or_nan_physics_is_refused(checkpoint, tmp_path):
    cfg, folder, cache = checkpoint("sac")
    saved = (folder / "resume.json").read_bytes()
    (folder / "resume.json").unlink()
    refused_resume(cfg, cache, tmp_path, "resume.json is missing")
    (folder / "resume.json").write_bytes(saved)
    with np.load(folder / "resume.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["physics"][3] = np.nan
    np.savez(folder / "resume.npz", **arrays)
    reseal_checkpoint(folder, "resume.npz")
    refused_resume(cfg, cache, tmp_path, "NaN")


def test_an_old_format_checkpoint_or_a_hostile_pointer_is_refused(checkpoint, tmp_path):
    cfg, folder, cache = checkpoint("ppo")
    state = json.loads((folder / "state.json").read_text())
    (folder / "model.zip").write_bytes(b"PK")  # what format 1 held, with no checksums
    atomic_write_json(folder / "state.json", {k: state[k] for k in ("timesteps", "wall_time", "segments")})
    refused_resume(cfg, cache, tmp_path, "checkpoint format 1")
    atomic_write_json(folder.parent / "latest.json", {"folder": "../../../elsewhere"})
    refused_resume(cfg, cache, tmp_path, "latest.json", "step-<steps>")


def test_a_refused_checkpoint_restarts_only_when_asked(checkpoint, tmp_path):
    cfg, folder, cache = checkpoint("ppo")
    (folder / "resume.npz").write_bytes(b"cut")
    refused_resume(cfg, cache, tmp_path, "resume.npz has checksum")
    assert folder.exists(), "a refused checkpoint is left as it was"
    manifest = train_run(cfg, tmp_path / "out", cache, progress=False, restart=True)
    assert manifest["timings"]["resumed_from_steps"] == []
    history = pd.read_csv(tmp_path / "out" / cfg.run_id / "history.csv")
    assert history["timesteps"].tolist() == evaluation_steps(cfg, cfg.total_steps) == [256, 512, 768, 1024]


def test_the_command_line_refuses_a_bad_checkpoint_in_one_line_and_restarts_when_asked(tmp_path, capsys):
    cfg = quick(algo="ppo", gait="trot", seed=8)
    pointer = tmp_path / "cache" / "checkpoints" / cfg.run_id / "latest.json"
    pointer.parent.mkdir(parents=True)
    pointer.write_text('{"folder": ')  # cut short
    argv = ["train", "--algo", "ppo", "--gait", "trot", "--seed", "8", "--quick"]
    argv += ["--results", str(tmp_path / "out"), "--cache", str(tmp_path / "cache")]
    assert main(argv) == 2
    _, err = capsys.readouterr()
    one_line(err.strip(), "quadlab train: error: ", "latest.json", "--restart")
    assert main([*argv, "--restart"]) == 0
    assert verify_run(tmp_path / "out" / cfg.run_id)


def test_a_resumed_run_keeps_every_evaluation(checkpoint, tmp_path):
    cfg, folder, cache = checkpoint("ppo")
    manifest = train_run(cfg, tmp_path / "out", cache, progress=False)
    assert manifest["timings"]["resumed_from_steps"] == [512]
    history = pd.read_csv(tmp_path / "out" / cfg.run_id / "history.csv")
    assert history["timesteps"].tolist() == evaluation_steps(cfg, manifest["timings"]["steps"])


# -- the shipped runs -----------------------------------------------------------------------


def test_every_shipped_run_is_data_only_and_verifies():
    folders = sorted(p for p in SHIPPED.iterdir() if p.is_dir())
    assert len(folders) >= 160
    for folder in folders:
        m = verify_run(folder)
        assert m["format"] == FORMAT and not (folder / "vecnormalize.pkl").exists(), folder.name
        assert not list(folder.glob("*.pkl")) and not list(folder.glob("*.zip")), folder.name


@pytest.mark.parametrize(
    "run_id", ["gallop-v3-default-s0-3706c11a", "trot-v5-default-s1-eeceba06", "ppo-gallop-v1-default-s0-edae5006"]
)
def test_shipped_runs_reevaluate_to_their_recorded_numbers(monkeypatch, run_id):
    """The migrated policy's deterministic evaluation episodes give the manifest's final
    evaluation and the stored rollouts' distance and energy (float16 power: 1e-3).

    Three runs that this kind of machine replays to the recorded numbers: the episodes are
    chaotic, and about half the shipped runs drift from their recordings here in the last
    bits of the physics, with the old pickle loader exactly as with the new one (the
    migration compared both loaders' replays of all 160 runs, bit for bit)."""
    from quadlab.measure.metrics import rollout_metrics
    from quadlab.measure.rollout import load_rollouts
    from quadlab.runs.config import make_env
    from quadlab.runs.training import evaluate_policy_rows

    monkeypatch.setenv("QUADLAB_QUICK", "0")
    folder = SHIPPED / run_id
    m = verify_run(folder)
    cfg = RunConfig.from_dict(m["config"])
    _, replayed = evaluate_policy_rows(load_policy(folder), make_env(cfg), cfg, 0, 0.0, return_rollouts=True)
    for new, old in zip(replayed, load_rollouts(folder / "rollouts.npz"), strict=True):
        a, b = rollout_metrics(new), rollout_metrics(old)
        assert new.steps == old.steps
        assert a["distance"] == pytest.approx(b["distance"], abs=1e-3)
        assert a["abs_work"] == pytest.approx(b["abs_work"], rel=1e-3)
    mean = pd.DataFrame([rollout_metrics(r) for r in replayed]).mean()
    for key in ("distance", "abs_work", "energy_per_metre", "return"):
        assert mean[key] == pytest.approx(m["final_evaluation"][key], rel=1e-6), key


def test_a_sweep_reports_a_refused_checkpoint_in_one_line(tmp_path, monkeypatch):
    """A sweep worker whose run's checkpoint is refused reports it as a one-line failure
    naming --restart, without a traceback (the other runs of the sweep go on)."""
    import importlib

    from quadlab.runs import training
    from quadlab.runs.checkpoints import CheckpointRefused
    from quadlab.runs.config import RunConfig

    def refuse(*args, **kwargs):
        raise CheckpointRefused("checkpoint x not resumed for run y: its checksums do not match; pass restart=True")

    sweep_module = importlib.import_module("quadlab.runs.sweep")  # quadlab.runs.sweep is also a function
    monkeypatch.setattr(training, "train_or_verify", refuse)
    cfg = RunConfig(total_steps=200, eval_every=100)
    outcome = sweep_module._train((cfg.to_dict(), str(tmp_path / "r"), str(tmp_path / "c"), False, 0))
    assert outcome["outcome"] == "failed" and "traceback" not in outcome
    assert "restart=True" in outcome["reason"] and "\n" not in outcome["reason"]
