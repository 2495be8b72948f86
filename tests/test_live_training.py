"""quadlab.studies.live_training: the classroom training run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from quadlab.runs.config import RunConfig
from quadlab.studies import live_training

REPO = Path(__file__).resolve().parent.parent


def test_demo_config_is_quick_in_quick_mode_and_short_otherwise(monkeypatch):
    monkeypatch.setenv("QUADLAB_QUICK", "1")
    assert live_training.demo_config("trot", seed=2) == RunConfig(gait="trot", seed=2).quick()
    monkeypatch.setenv("QUADLAB_QUICK", "0")
    cfg = live_training.demo_config("gallop")
    assert cfg.total_steps == live_training.DEMO_STEPS and cfg.eval_every == live_training.DEMO_EVAL_EVERY
    assert cfg.hidden == (256, 256) and cfg.batch_size == 256 and cfg.episode_steps == 1000
    assert cfg.eval_episodes == 1 and cfg.checkpoint_every >= cfg.total_steps, "no checkpoints"
    assert live_training.demo_config("gallop", total_steps=2000, checkpoint_every=2000).total_steps == 2000


def test_train_demo_trains_in_a_temporary_folder_and_restores_threads(monkeypatch):
    monkeypatch.setenv("QUADLAB_QUICK", "1")
    before = torch.get_num_threads()
    listing = sorted(p.name for p in (REPO / "results").iterdir()) if (REPO / "results").exists() else []
    run = live_training.train_demo(live_training.demo_config("gallop"))
    assert torch.get_num_threads() == before
    cfg = run.config
    assert run.history["timesteps"].nunique() == cfg.total_steps // cfg.eval_every
    assert len(run.history) == (cfg.total_steps // cfg.eval_every) * cfg.eval_episodes
    assert run.wall_s > 0 and run.steps_per_s > 0 and run.manifest["timings"]["torch_threads"] == 1
    assert len(run.rollouts) == cfg.eval_episodes and run.rollouts[0].steps == cfg.episode_steps
    obs = np.zeros(29)
    assert run.policy.predict(obs, deterministic=True)[0].shape == (6,)
    after = sorted(p.name for p in (REPO / "results").iterdir()) if (REPO / "results").exists() else []
    assert after == listing, "the live run writes nothing into the repository's results"


def test_describe_budget():
    assert live_training.describe_budget(RunConfig().quick()).endswith("(quick mode)")
    text = live_training.describe_budget(RunConfig(total_steps=3000))
    assert text == "3,000 steps, networks of 256 × 256 units, 1000-step episodes"
