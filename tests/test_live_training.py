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
    assert live_training.demo_config("trot", seed=5) == RunConfig(algo="ppo", gait="trot", seed=5).quick()
    seed = live_training.DEMO_SEED  # the benchmarked seed (python -m quadlab.bench live)
    assert live_training.demo_config("trot", algo="sac") == RunConfig(gait="trot", seed=seed).quick()
    monkeypatch.setenv("QUADLAB_QUICK", "0")
    cfg = live_training.demo_config("gallop")
    assert cfg.algo == "ppo", "the classroom run uses the fast learner"
    assert cfg.seed == live_training.DEMO_SEED
    assert cfg.total_steps == live_training.DEMO_STEPS and cfg.eval_every == live_training.DEMO_EVAL_EVERY
    assert cfg.ppo_hidden == (128, 128) and cfg.ppo_n_envs == 16 and cfg.episode_steps == 1000
    assert cfg.eval_episodes == 1 and cfg.checkpoint_every >= cfg.total_steps, "no checkpoints"
    assert live_training.demo_config("gallop", total_steps=40_000, checkpoint_every=40_000).total_steps == 40_000


def test_train_demo_trains_in_a_temporary_folder_and_restores_threads(monkeypatch):
    monkeypatch.setenv("QUADLAB_QUICK", "1")
    before = torch.get_num_threads()
    listing = sorted(p.name for p in (REPO / "results").iterdir()) if (REPO / "results").exists() else []
    curve = live_training.LiveCurve("test", figure=False)
    run = live_training.train_demo(live_training.demo_config("gallop"), live=curve)
    assert torch.get_num_threads() == before
    cfg = run.config
    assert run.history["timesteps"].nunique() == cfg.total_steps // cfg.eval_every
    # the curve was redrawn (here: printed) after every evaluation, as the run went
    assert len(curve.lines) == cfg.total_steps // cfg.eval_every and "distance" in curve.lines[-1]
    assert len(run.history) == (cfg.total_steps // cfg.eval_every) * cfg.eval_episodes
    assert run.wall_s > 0 and run.steps_per_s > 0 and run.manifest["timings"]["torch_threads"] == 1
    assert len(run.rollouts) == cfg.eval_episodes and run.rollouts[0].steps == cfg.episode_steps
    obs = np.zeros(29)
    assert run.policy.predict(obs, deterministic=True)[0].shape == (6,)
    after = sorted(p.name for p in (REPO / "results").iterdir()) if (REPO / "results").exists() else []
    assert after == listing, "the live run writes nothing into the repository's results"
    clip = run.clip(seconds=0.5)
    assert clip.source == "learned" and len(clip.frames) == 10 and clip.frames[0].shape == (240, 320, 3)


def test_live_curve_draws_a_figure_when_asked(monkeypatch):
    import IPython.display

    shown = []

    class Handle:
        def update(self, fig):
            shown.append(len(fig.axes[0].lines))

    monkeypatch.setattr(IPython.display, "display", lambda *a, **k: Handle())
    curve = live_training.LiveCurve("test", figure=True)
    rows = [{"timesteps": t, "wall_time": t / 100, "distance": t / 10} for t in (100, 200)]
    curve(rows[:1])
    curve(rows)
    assert shown == [2, 2], "one distance line and the 100 m line, redrawn at each evaluation"
    assert curve.lines[-1].split() == ["200", "steps", "2", "s", "distance", "20.0", "m"]
