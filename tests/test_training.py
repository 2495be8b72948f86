import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import kill_when, sweep_command

from quadlab.runs.config import HISTORY_COLUMNS, RunConfig
from quadlab.runs.experiments import experiment_configs
from quadlab.runs.results import RUN_FILES, ResultMismatch, load_history, load_policy, verify_run
from quadlab.runs.training import train_run

ROOT = Path(__file__).resolve().parent.parent


def quick(**kw):
    return RunConfig(**kw).quick()


@pytest.fixture(scope="module")
def one_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("run")
    cfg = quick(gait="trot", seed=3)
    manifest = train_run(cfg, base / "results", base / "cache", progress=False)
    return cfg, base / "results" / cfg.run_id, manifest, base


def test_a_quick_run_end_to_end(one_run):
    cfg, folder, manifest, base = one_run
    assert sorted(p.name for p in folder.iterdir()) == sorted(RUN_FILES + ("manifest.json",))
    assert verify_run(folder) == manifest
    assert manifest["status"] == "done" and manifest["seed"] == 3
    assert manifest["config"] == cfg.to_dict()
    assert manifest["action_dim"] == 6 and len(manifest["observation_layout"]) == 29
    for key in ("mujoco", "stable-baselines3", "torch"):
        assert manifest["packages"][key] != "missing"
    history = pd.read_csv(folder / "history.csv")
    assert list(history.columns) == list(HISTORY_COLUMNS)
    assert len(history) == cfg.total_steps // cfg.eval_every * cfg.eval_episodes
    assert list(history["timesteps"].unique()) == [200, 400, 600]
    assert (folder / "policy.pt").stat().st_size < 1_000_000
    assert (folder / "rollouts.npz").stat().st_size < 200_000
    assert not (base / "cache" / "checkpoints" / cfg.run_id).exists(), "checkpoints are removed when done"
    policy = load_policy(folder)
    action, _ = policy.predict(np.zeros(29), deterministic=True)
    assert action.shape == (6,)


def test_a_finished_run_is_not_trained_again(one_run):
    cfg, folder, manifest, base = one_run
    before = (folder / "manifest.json").stat().st_mtime_ns
    assert train_run(cfg, base / "results", base / "cache", progress=False) == manifest
    assert (folder / "manifest.json").stat().st_mtime_ns == before


def test_pending_runs_skips_finished_runs_given_a_str_or_a_path(one_run):
    from quadlab.runs.sweep import pending_runs

    cfg, _, _, base = one_run
    other = quick(gait="gallop", seed=3)
    for results in (base / "results", str(base / "results")):
        assert [c.run_id for c in pending_runs([cfg, other], results)] == [other.run_id]


def test_identical_seeds_give_identical_histories(tmp_path):
    import torch

    torch.set_num_threads(1)
    cfg = quick(gait="gallop", seed=5)
    histories = []
    for name in ("a", "b"):
        train_run(cfg, tmp_path / name, tmp_path / f"cache-{name}", progress=False)
        histories.append(pd.read_csv(tmp_path / name / cfg.run_id / "history.csv").drop(columns="wall_time"))
    pd.testing.assert_frame_equal(histories[0], histories[1])
    other = quick(gait="gallop", seed=6)
    train_run(other, tmp_path / "c", tmp_path / "cache-c", progress=False)
    h3 = pd.read_csv(tmp_path / "c" / other.run_id / "history.csv").drop(columns="wall_time")
    assert not np.allclose(h3["distance"], histories[0]["distance"])


class _Killed(Exception):
    pass


def _die_after_each_checkpoint(monkeypatch):
    """Make every checkpoint the last act of its process (raises _Killed with the folder);
    returns the real ``Checkpoints.save`` to put back."""
    from quadlab.runs import training

    original = training.Checkpoints.save

    def save_then_die(self, *args):
        raise _Killed(original(self, *args))

    monkeypatch.setattr(training.Checkpoints, "save", save_then_die)
    return original


@pytest.mark.parametrize("gait", ["gallop", "delayed-gallop"])
def test_a_run_resumed_from_a_checkpoint_continues_exactly(tmp_path, monkeypatch, gait):
    """Interrupted right after a checkpoint in the middle of an episode (step 250 of
    100-step episodes) and resumed, a run ends with the same history and the same policy,
    bit for bit, as the uninterrupted run."""
    import dataclasses

    import torch

    from quadlab.runs import training

    torch.set_num_threads(1)
    cfg = dataclasses.replace(quick(gait=gait, seed=2), checkpoint_every=250)
    train_run(cfg, tmp_path / "straight", tmp_path / "cache-straight", progress=False)

    # killed right after the checkpoint at 250, resumed, killed again after the one at 500
    original = _die_after_each_checkpoint(monkeypatch)
    for steps in (250, 500):
        with pytest.raises(_Killed):
            train_run(cfg, tmp_path / "resumed", tmp_path / "cache-resumed", progress=False)
        saved = tmp_path / "cache-resumed" / "checkpoints" / cfg.run_id / f"step-{steps}"
        assert (saved / "resume.json").exists() and (saved / "resume.npz").exists()
    monkeypatch.setattr(training.Checkpoints, "save", original)
    manifest = train_run(cfg, tmp_path / "resumed", tmp_path / "cache-resumed", progress=False)
    timings = manifest["timings"]
    assert timings["resumed_from_steps"] == [250, 500]
    # every process that trained the run is on record, with the code it ran
    segments = timings["segments"]
    assert [seg["from_steps"] for seg in segments] == [0, 250, 500]
    assert all(seg["commit"] == manifest["git_commit"] for seg in segments)
    assert timings["started"] == segments[0]["started"] <= segments[2]["started"]

    straight, resumed = (tmp_path / name / cfg.run_id for name in ("straight", "resumed"))
    pd.testing.assert_frame_equal(
        pd.read_csv(straight / "history.csv").drop(columns="wall_time"),
        pd.read_csv(resumed / "history.csv").drop(columns="wall_time"),
    )
    a, b = (load_policy(folder).state_dict() for folder in (straight, resumed))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_a_checkpoint_from_older_code_is_refused_and_restarts_only_when_asked(tmp_path, monkeypatch):
    """Checkpoints written by older code (SB3 pickles, no checksums, no configuration, maybe
    no environment/generator state) are refused in one line instead of resuming from a fresh
    episode to another result; ``restart=True`` trains the run from step 0.
    (tests/test_integrity.py refuses every other kind of bad checkpoint.)"""
    import dataclasses

    from quadlab.runs import training
    from quadlab.runs.checkpoints import CheckpointRefused

    cfg = dataclasses.replace(quick(seed=4), checkpoint_every=250)
    original = _die_after_each_checkpoint(monkeypatch)
    with pytest.raises(_Killed) as killed:
        train_run(cfg, tmp_path / "results", tmp_path / "cache", progress=False)
    folder = killed.value.args[0]
    for name in ("resume.json", "resume.npz"):
        (folder / name).unlink()
    state = json.loads((folder / "state.json").read_text())
    (folder / "state.json").write_text(json.dumps({k: state[k] for k in ("timesteps", "wall_time")}))
    monkeypatch.setattr(training.Checkpoints, "save", original)
    with pytest.raises(
        CheckpointRefused, match=r"checkpoint format 1, .* pass restart=True \(quadlab train --restart\)"
    ):
        train_run(cfg, tmp_path / "results", tmp_path / "cache", progress=False)
    assert folder.exists() and not (tmp_path / "results" / cfg.run_id).exists()
    manifest = train_run(cfg, tmp_path / "results", tmp_path / "cache", progress=False, restart=True)
    timings = manifest["timings"]
    assert timings["resumed_from_steps"] == [] and len(timings["segments"]) == 1
    assert len(load_history([cfg], tmp_path / "results")) == 3


def test_tampered_results_are_refused(one_run, tmp_path):
    import shutil

    cfg, folder, _, _ = one_run

    def tampered(edit):
        copy = tmp_path / f"case{len(list(tmp_path.iterdir()))}" / folder.name
        shutil.copytree(folder, copy)
        edit(copy)
        return copy

    def edit_history(p):
        text = (p / "history.csv").read_text().replace(",0.", ",1.", 1)
        (p / "history.csv").write_text(text)

    def edit_layout(p):
        m = json.loads((p / "manifest.json").read_text())
        m["observation_layout"] = m["observation_layout"][::-1]
        (p / "manifest.json").write_text(json.dumps(m))

    def edit_config(p):
        m = json.loads((p / "manifest.json").read_text())
        m["config"]["target_speed"] = 5.0
        (p / "manifest.json").write_text(json.dumps(m))

    for edit, match in [
        (edit_history, "history.csv.*altered"),
        (edit_layout, "observation layout"),
        (lambda p: (p / "policy.pt").unlink(), "policy.pt is missing"),
        (edit_config, "run id"),
        (lambda p: (p / "manifest.json").unlink(), "manifest"),
    ]:
        bad = tampered(edit)
        with pytest.raises(ResultMismatch, match=match):
            verify_run(bad)
    with pytest.raises(ResultMismatch):
        load_history([cfg], bad.parent)


def test_history_loader_reports_missing_runs(one_run):
    cfg, folder, _, base = one_run
    frame = load_history([cfg, quick(gait="none", seed=9)], base / "results")
    assert set(frame["run_id"]) == {cfg.run_id}
    assert frame.attrs["missing"] == [quick(gait="none", seed=9).run_id]
    assert {"gait", "target_speed", "springs", "seed", "distance"} <= set(frame.columns)


def test_named_experiments_and_user_grids(tmp_path):
    assert len(experiment_configs("gait-spec", quick=False)) == 9
    assert len(experiment_configs("trot-gallop", quick=False)) == 12
    assert len(experiment_configs("springs", quick=False)) == 9
    paper = experiment_configs("paper", quick=False)
    assert len(paper) == 21 and len({c.run_id for c in paper}) == 21
    assert len({c.condition for c in paper}) == 7
    assert all(c.total_steps == 400_000 for c in paper)
    assert all(c.total_steps == 600 for c in experiment_configs("paper", quick=True))
    grid = tmp_path / "grid.yaml"
    grid.write_text(
        "seeds: [0, 1]\nbase: {energy_weight: 0.05}\n"
        "grid: {gait: [gallop, trot], target_speed: [4.0]}\n"
        "conditions: [{gait: none, target_speed: 2.0}]\n"
    )
    configs = experiment_configs(str(grid), quick=False)
    assert len(configs) == 6 and all(c.energy_weight == 0.05 for c in configs)
    pyfile = tmp_path / "grid.py"
    pyfile.write_text("from quadlab import RunConfig\nCONFIGS = [RunConfig(gait='trot', seed=s) for s in (0, 1)]\n")
    assert [c.seed for c in experiment_configs(str(pyfile), quick=False)] == [0, 1]
    with pytest.raises(ValueError, match="nonsense"):
        experiment_configs("nonsense")
    bad = tmp_path / "bad.yaml"
    bad.write_text("grid: {gait: [canter]}\n")
    with pytest.raises(ValueError, match="canter"):
        experiment_configs(str(bad))


def test_run_config_rejects_bad_values():
    for kw, match in [
        ({"gait": "amble"}, "amble"),
        ({"springs": "soft"}, "soft"),
        ({"target_speed": -3.0}, "-3.0"),
        ({"total_steps": 0}, "total_steps"),
        ({"seed": -1}, "seed"),
    ]:
        with pytest.raises(ValueError, match=match):
            RunConfig(**kw)
    with pytest.raises(ValueError, match="colour"):
        RunConfig.from_dict({"colour": "red"})


def _cli(*args, **kw):
    env = {**os.environ, "QUADLAB_QUICK": "1"}
    return subprocess.run(
        [sys.executable, "-m", "quadlab.cli", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=kw.get("cwd", ROOT),
        timeout=kw.get("timeout", 120),
    )


def test_cli_errors_name_the_bad_value(tmp_path):
    r = _cli("sweep", "not-an-experiment", "--results", str(tmp_path))
    assert r.returncode == 2 and "not-an-experiment" in r.stderr and "gait-spec" in r.stderr
    r = _cli("train", "--gait", "canter")
    assert r.returncode == 2 and "canter" in r.stderr and "gallop" in r.stderr
    r = _cli("train", "--springs", "soft")
    assert r.returncode == 2 and "soft" in r.stderr and "max" in r.stderr
    r = _cli("sweep", "paper", "--backend", "slurm")
    assert r.returncode == 2 and "slurm" in r.stderr
    for sub in ("train", "sweep", "status", "evaluate", "video", "figures"):
        assert _cli(sub, "--help").returncode == 0


def test_cli_status_evaluate_and_video(one_run, tmp_path):
    cfg, folder, _, base = one_run
    r = _cli("evaluate", str(folder), "--episodes", "1")
    assert r.returncode == 0, r.stderr
    assert "distance" in r.stdout
    out = tmp_path / "clip.mp4"
    r = _cli("video", str(folder), "-o", str(out), "--steps", "10", "--size", "64", "48")
    assert r.returncode == 0, r.stderr
    assert 0 < out.stat().st_size < 200_000
    r = _cli("status", "gait-spec", "--results", str(base / "results"), "--cache", str(tmp_path / "c"))
    assert r.returncode == 0 and "missing" in r.stdout


def test_status_summary_counts_runs_and_reports_throughput():
    import pandas as pd

    from quadlab.cli import _status_summary

    table = pd.DataFrame(
        {
            "state": ["done", "done", "partial", "missing"],
            "steps": [400_000, 400_000, 100_000, 0],
            "total_steps": [400_000] * 4,
            "wall_min": [90.0, 110.0, 25.0, 0.0],
        }
    )
    lines = _status_summary(table, workers=2).splitlines()
    assert lines[0] == "4 runs: 2 done, 1 partial, 1 missing"
    # 900k steps in 225 run-minutes = 3.75 run-hours: 66.7 steps/s per run
    assert lines[1] == "steps trained: 900,000 of 1,600,000 (56 %) in 3.8 run-hours, 67 steps/s per run"
    assert lines[2] == "finished runs: median 100 min each"
    # 700k steps left at 2 x 66.7 steps/s: 5250 s
    assert lines[3] == "left: 700,000 steps, about 1.5 h of wall time at that rate with 2 runs at a time"
    # with finishing times, the rate is the latest runs': here the latest 10 of 12 took 30 min each
    many = pd.DataFrame(
        {
            "state": ["done"] * 12 + ["missing"] * 4,
            "steps": [400_000] * 12 + [0] * 4,
            "total_steps": [400_000] * 16,
            "wall_min": [200.0, 200.0] + [30.0] * 10 + [0.0] * 4,
            "finished": [f"2026-12-15T{h:02d}:00:00+0000" for h in range(12)] + [None] * 4,
        }
    )
    lines = _status_summary(many, workers=2).splitlines()
    assert (
        lines[3] == "the latest 10 finished runs (to 2026-12-15T11:00:00+0000): median 30 min each, 222 steps/s per run"
    )
    # 1.6M steps left at 2 x 222.2 steps/s: 1 h
    assert lines[4] == "left: 1,600,000 steps, about 1.0 h of wall time at the recent rate with 2 runs at a time"
    # every run done: the calendar span from the first start to the last finish
    complete = many.iloc[:12].assign(started=[f"2026-12-15T{h:02d}:30:00+0000" for h in range(12)])
    complete.loc[0, "started"] = "2026-12-14T23:00:00+0000"
    assert _status_summary(complete, workers=2).splitlines()[-1] == (
        "all runs finished: first started 2026-12-14T23:00:00+0000, last finished 2026-12-15T11:00:00+0000 "
        "(12.0 h of calendar time)"
    )
    assert "all runs finished" not in _status_summary(complete.assign(started=None), workers=2)
    nothing = table.assign(state="missing", steps=0, wall_min=0.0)
    assert _status_summary(nothing).splitlines() == [
        "4 runs: 0 done, 0 partial, 4 missing",
        "steps trained: 0 of 1,600,000 (0 %)",
    ]


def _grid_file(tmp_path, n=4, steps=1200):
    path = tmp_path / "grid.py"
    path.write_text(
        "import dataclasses\nfrom quadlab import RunConfig\n"
        f"CONFIGS = [dataclasses.replace(RunConfig(gait=g, seed=s).quick(), total_steps={steps})"
        f" for s in range({n // 2}) for g in ('gallop', 'trot')]\n"
    )
    return path


def test_sweep_survives_sigkill_and_resumes(tmp_path):
    grid = _grid_file(tmp_path)
    results, cache = tmp_path / "results", tmp_path / "cache"
    cmd = sweep_command(grid, results, cache, "--workers", "2", "--no-progress")
    # The grid file carries its own small budgets; quick mode would shrink them further.
    env = {**os.environ, "QUADLAB_QUICK": "0"}

    def finished():
        return [p for p in results.glob("*") if not p.name.startswith(".")] if results.exists() else []

    ready = kill_when(cmd, lambda: finished() and list(cache.glob("checkpoints/*/latest.json")), env, ROOT)
    assert ready, "the sweep never had a finished run and a checkpointed one at the same time"
    done = finished()
    finished_before = {p.name: (p / "manifest.json").read_text() for p in done}
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    from quadlab.runs.experiments import experiment_configs as grid_configs

    configs = grid_configs(str(grid), quick=False)
    for cfg in configs:
        verify_run(results / cfg.run_id)  # every run complete, no corrupt file
    for name, text in finished_before.items():  # none that had finished ran twice
        assert (results / name / "manifest.json").read_text() == text
    resumed = [
        json.loads((results / c.run_id / "manifest.json").read_text())["timings"]["resumed_from_steps"] for c in configs
    ]
    assert any(resumed), "at least one interrupted run resumed from its checkpoint"
    assert not list(results.glob(".*")), "no temporary folder is left"
    assert f"{len(configs) - len(finished_before)} runs trained" in r.stdout
    stamp = r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d[+-]\d{4} "  # every line is time-stamped
    lines = r.stdout.splitlines()
    assert lines and all(
        re.match(stamp + r"(\S+: \d+ runs -> |done \S+ in \d+ s|\d+ runs trained)", line) for line in lines
    ), r.stdout


def _free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_ray_backend_on_a_local_cluster(tmp_path):
    pytest.importorskip("ray")
    ray_bin = Path(sys.executable).parent / "ray"
    port = _free_port()
    # Ray clusters require a token; the test makes its own, used by the cluster and the client.
    token = tmp_path / "ray_token"
    token.write_text(__import__("secrets").token_hex(32))
    env = {
        **os.environ,
        "RAY_USAGE_STATS_ENABLED": "0",
        "QUADLAB_QUICK": "0",
        "RAY_AUTH_TOKEN_PATH": str(token),
        "RAY_AUTH_MODE": "token",
    }
    start = subprocess.run(
        [
            str(ray_bin),
            "start",
            "--head",
            "--node-ip-address=127.0.0.1",
            f"--port={port}",
            "--num-cpus=2",
            "--include-dashboard=false",
            "--disable-usage-stats",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=180,
    )
    assert start.returncode == 0, start.stderr
    try:
        grid = _grid_file(tmp_path, n=2, steps=400)
        r = subprocess.run(
            [
                sys.executable,
                "-m",
                "quadlab.cli",
                "sweep",
                str(grid),
                "--backend",
                "ray",
                "--address",
                f"127.0.0.1:{port}",
                "--results",
                str(tmp_path / "results"),
                "--cache",
                str(tmp_path / "cache"),
            ],
            capture_output=True,
            text=True,
            env=env,
            cwd=ROOT,
            timeout=300,
        )
        assert r.returncode == 0, r.stderr[-3000:]
        from quadlab.runs.experiments import experiment_configs as grid_configs

        for cfg in grid_configs(str(grid), quick=False):
            verify_run(tmp_path / "results" / cfg.run_id)
        assert "2 runs trained" in r.stdout
    finally:
        subprocess.run([str(ray_bin), "stop", "--force"], capture_output=True, env=env, timeout=120)


def test_git_commit_is_the_code_imported_not_a_later_checkout(monkeypatch):
    from quadlab.runs import provenance

    at_import = provenance.git_commit()
    assert at_import == "unknown" or re.fullmatch(r"[0-9a-f]{40}(-dirty)?", at_import)

    def no_git(*args, **kwargs):  # a later checkout must not be asked
        raise AssertionError("git_commit ran git again")

    monkeypatch.setattr(provenance.subprocess, "run", no_git)
    assert provenance.git_commit() == at_import


def test_history_evaluations_without_physics_rate_contacts_give_the_same_rows(one_run):
    """The history's evaluations skip the physics-rate contacts (for speed); their rows must
    be those of the full episodes, and the final rollouts must still have the contacts."""
    from quadlab.measure.metrics import rollout_metrics
    from quadlab.measure.rollout import run_episode
    from quadlab.runs.config import EVAL_SEED_OFFSET, HISTORY_METRICS, make_env
    from quadlab.runs.training import evaluate_policy_rows

    cfg, folder, _, _ = one_run
    policy = load_policy(folder)
    env = make_env(cfg)
    rows = evaluate_policy_rows(policy, env, cfg, 7, 1.5)
    assert env.substep_contacts, "the environment's own setting is put back"
    full_rows, rollouts = evaluate_policy_rows(policy, env, cfg, 7, 1.5, return_rollouts=True)
    assert rows == full_rows
    assert all(r.foot_contact_substeps is not None for r in rollouts)
    for k, row in enumerate(rows):
        r, _ = run_episode(policy, make_env(cfg), seed=EVAL_SEED_OFFSET + 1000 * cfg.seed + k)
        m = rollout_metrics(r)
        assert [row[name] for name in HISTORY_METRICS] == [m[name] for name in HISTORY_METRICS]
    env.substep_contacts = False
    r, _ = run_episode(policy, env, seed=1)
    assert r.foot_contact_substeps is None and r.foot_force_substeps is None
