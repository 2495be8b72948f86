"""The second learner, PPO over many environments in one process (quick mode: seconds)."""

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from helpers import kill_when, sweep_command

from quadlab.measure.metrics import evaluate
from quadlab.runs.config import RunConfig, make_env
from quadlab.runs.results import ResultMismatch, load_policy, read_manifest, verify_run
from quadlab.runs.training import train_run

ROOT = Path(__file__).resolve().parent.parent


def quick_ppo(**kw):
    return RunConfig(algo="ppo", **kw).quick()


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    torch.set_num_threads(1)
    base = tmp_path_factory.mktemp("ppo")
    cfg = quick_ppo(gait="gallop", seed=1)
    manifest = train_run(cfg, base / "results", base / "cache", progress=False)
    return cfg, base / "results" / cfg.run_id, manifest


def test_a_quick_ppo_run_end_to_end(ppo_run):
    cfg, folder, manifest = ppo_run
    assert folder.name.startswith("ppo-gallop-v3-default-s1-")
    assert manifest["config"]["algo"] == "ppo" and manifest["learner"] == "ppo"
    assert set(manifest["files"]) == {"history.csv", "rollouts.npz", "policy.pt", "normalization.npz"}
    assert not list(folder.glob("*.pkl")), "no pickle in a result folder"
    verify_run(folder)
    history = pd.read_csv(folder / "history.csv")
    # one evaluation at the first rollout boundary at or after every multiple of eval_every
    rollout = cfg.ppo_n_envs * cfg.ppo_n_steps
    steps = sorted(history["timesteps"].unique())
    assert steps == [k * rollout for k in range(1, cfg.total_steps // rollout + 1)]
    assert history["wall_time"].is_monotonic_increasing
    assert manifest["timings"]["steps"] == cfg.total_steps


def test_a_ppo_policy_is_evaluated_with_its_saved_normalisation(ppo_run):
    cfg, folder, manifest = ppo_run
    policy = load_policy(folder)
    with np.load(folder / "normalization.npz") as z:
        assert np.array_equal(policy.mean, z["mean"]) and np.array_equal(policy.var, z["var"])
    assert not np.allclose(policy.mean, 0), "the statistics were learnt, not left at their start"
    # the final evaluation re-simulates from the loaded policy and its statistics
    env = make_env(cfg)
    from quadlab.measure.rollout import run_episode
    from quadlab.runs.config import EVAL_SEED_OFFSET

    rollout, _ = run_episode(policy, env, seed=EVAL_SEED_OFFSET + 1000 * cfg.seed)
    recorded = manifest["final_evaluation"]["distance"]
    assert rollout.x_position[-1] - rollout.x_position[0] + rollout.velocity[0] * rollout.dt == pytest.approx(
        recorded, rel=1e-6, abs=1e-6
    )
    # without the normalisation the same network acts differently
    raw_action, _ = policy.policy.predict(env.reset(seed=0)[0].astype(np.float32), deterministic=True)
    action, _ = policy.predict(env.reset(seed=0)[0])
    assert not np.allclose(raw_action, action)
    frame = evaluate(policy, env, episodes=1, seed=0)
    assert np.isfinite(frame["distance"]).all()


def test_a_ppo_result_loads_in_plain_sb3_with_its_normalisation(ppo_run):
    """The recipe of quadlab.runs.ppo's docstring: build the policy with the recorded
    architecture, load the tensors with torch.load(weights_only=True), normalise as VecNormalize."""
    from stable_baselines3.common.policies import ActorCriticPolicy

    cfg, folder, manifest = ppo_run
    assert manifest["policy"]["net_arch"] == {"pi": list(cfg.ppo_hidden), "vf": list(cfg.ppo_hidden)}
    env = make_env(cfg)
    policy = ActorCriticPolicy(
        env.observation_space,
        env.action_space,
        lambda _: 0.0,
        net_arch=manifest["policy"]["net_arch"],
        log_std_init=manifest["policy"]["log_std_init"],
    )
    policy.load_state_dict(torch.load(folder / "policy.pt", weights_only=True))
    z = np.load(folder / "normalization.npz")
    obs = env.reset(seed=5)[0]
    obs_n = np.clip((obs - z["mean"]) / np.sqrt(z["var"] + z["epsilon"]), -z["clip_obs"], z["clip_obs"])
    plain, _ = policy.predict(obs_n.astype(np.float32), deterministic=True)
    ours, _ = load_policy(folder).predict(obs)
    np.testing.assert_allclose(plain, ours, rtol=1e-6)


def test_a_ppo_result_loaded_as_sac_is_refused_and_the_reverse(ppo_run, tmp_path):
    from quadlab.runs import ppo, sac

    _, folder, _ = ppo_run
    with pytest.raises(ResultMismatch, match=r"was trained with ppo, not sac"):
        load_policy(folder, algo="sac")
    with pytest.raises(ResultMismatch, match=r"was trained with ppo, not sac"):
        sac.load_policy(folder)
    sac_cfg = RunConfig(gait="trot", seed=0).quick()
    train_run(sac_cfg, tmp_path / "results", tmp_path / "cache", progress=False)
    sac_folder = tmp_path / "results" / sac_cfg.run_id
    with pytest.raises(ResultMismatch, match=r"was trained with sac, not ppo"):
        load_policy(sac_folder, algo="ppo")
    with pytest.raises(ResultMismatch, match=r"was trained with sac, not ppo"):
        ppo.load_policy(sac_folder)
    assert read_manifest(sac_folder)["learner"] == "sac"


def test_a_manifest_whose_learner_does_not_match_its_config_is_refused(ppo_run, tmp_path):
    import shutil

    _, folder, _ = ppo_run
    copy = tmp_path / folder.name
    shutil.copytree(folder, copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["learner"] = "sac"
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ResultMismatch, match="learner"):
        verify_run(copy)


class _Killed(Exception):
    pass


def test_a_ppo_run_resumed_from_a_checkpoint_continues_exactly(tmp_path, monkeypatch):
    """Killed right after each checkpoint and resumed, a PPO run ends with the same history and
    policy, bit for bit, as the uninterrupted run (every environment's state, the normalisation
    and the random generators are in the checkpoint)."""
    from quadlab.runs import training

    torch.set_num_threads(1)
    cfg = dataclasses.replace(quick_ppo(gait="trot", seed=2), checkpoint_every=256)
    train_run(cfg, tmp_path / "straight", tmp_path / "cache-straight", progress=False)
    original = training.Checkpoints.save

    def save_then_die(self, *args):
        raise _Killed(original(self, *args))

    monkeypatch.setattr(training.Checkpoints, "save", save_then_die)
    for _ in range(2):
        with pytest.raises(_Killed):
            train_run(cfg, tmp_path / "resumed", tmp_path / "cache-resumed", progress=False)
    monkeypatch.setattr(training.Checkpoints, "save", original)
    manifest = train_run(cfg, tmp_path / "resumed", tmp_path / "cache-resumed", progress=False)
    assert manifest["timings"]["resumed_from_steps"] == [256, 512]
    straight, resumed = (tmp_path / name / cfg.run_id for name in ("straight", "resumed"))
    pd.testing.assert_frame_equal(
        pd.read_csv(straight / "history.csv").drop(columns="wall_time"),
        pd.read_csv(resumed / "history.csv").drop(columns="wall_time"),
    )
    a, b = (load_policy(f) for f in (straight, resumed))
    sa, sb = a.policy.state_dict(), b.policy.state_dict()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    assert np.array_equal(a.mean, b.mean) and np.array_equal(a.var, b.var)


def test_a_ppo_sweep_survives_sigkill_and_resumes(tmp_path):
    grid = tmp_path / "grid.py"
    grid.write_text(
        "import dataclasses\nfrom quadlab import RunConfig\n"
        "CONFIGS = [dataclasses.replace(RunConfig(algo='ppo', gait=g, seed=0).quick(), total_steps=4096,"
        " checkpoint_every=512) for g in ('gallop', 'trot')]\n"
    )
    results, cache = tmp_path / "results", tmp_path / "cache"
    cmd = sweep_command(grid, results, cache, "--workers", "2", "--no-progress")
    env = {**os.environ, "QUADLAB_QUICK": "0"}
    ready = kill_when(cmd, lambda: list(cache.glob("checkpoints/*/latest.json")), env, ROOT)
    assert ready, "no checkpoint was written before the kill"
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    from quadlab.runs.experiments import experiment_configs

    configs = experiment_configs(str(grid), quick=False)
    manifests = [verify_run(results / c.run_id) for c in configs]
    assert any(m["timings"]["resumed_from_steps"] for m in manifests)
    assert not list(results.glob(".*tmp*"))


def test_cli_trains_ppo(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "quadlab.cli",
            "train",
            "--algo",
            "ppo",
            "--gait",
            "gallop",
            "--seed",
            "0",
            "--quick",
            "--results",
            str(tmp_path / "r"),
            "--cache",
            str(tmp_path / "c"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    run_id = json.loads(r.stdout)["run_id"]
    assert run_id.startswith("ppo-gallop-v3-default-s0-")
    verify_run(tmp_path / "r" / run_id)


def test_training_environments_pass_a_lean_info_and_learn_the_same():
    """PPO's training copies drop the per-step measurements from ``info`` (for speed); the
    learner must not notice: the same weights as with the full info."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from quadlab.runs.ppo import make_ppo, make_vec_env

    torch.set_num_threads(1)
    cfg = quick_ppo(gait="trot", seed=2)
    lean = make_vec_env(cfg)
    lean.reset()
    _, _, _, infos = lean.step(np.zeros((cfg.ppo_n_envs, 6)))
    assert set(infos[0]) - {"TimeLimit.truncated"} == {"unstable"}  # the second is SB3's
    full = VecNormalize(
        DummyVecEnv([lambda: Monitor(make_env(cfg)) for _ in range(cfg.ppo_n_envs)]),
        norm_obs=True,
        norm_reward=True,
        clip_obs=10.0,
        gamma=cfg.gamma,
    )
    weights = []
    for venv in (make_vec_env(cfg), full):
        model = make_ppo(cfg, venv)
        model.learn(2 * cfg.ppo_n_envs * cfg.ppo_n_steps)
        weights.append(torch.cat([p.detach().flatten() for p in model.policy.parameters()]))
    assert torch.equal(weights[0], weights[1])


def test_the_fast_deterministic_action_is_sb3s_to_the_bit(ppo_run):
    """``NormalizedPolicy`` computes the deterministic action without SB3's per-call overhead;
    it must give exactly what ``policy.predict`` gives, one observation or a batch, in or
    beyond the clipping range."""
    _, folder, _ = ppo_run
    policy = load_policy(folder)
    rng = np.random.default_rng(0)
    for scale in (0.1, 1.0, 10.0, 1000.0):
        for shape in ((29,), (5, 29)):
            obs = rng.normal(size=shape) * scale
            fast, _ = policy.predict(obs, deterministic=True)
            slow, _ = policy.policy.predict(policy.normalize(obs), deterministic=True)
            assert fast.dtype == slow.dtype and fast.shape == slow.shape
            np.testing.assert_array_equal(fast, slow)
    stochastic, _ = policy.predict(rng.normal(size=29), deterministic=False)
    assert stochastic.shape == (6,)
