"""The from-scratch SAC of chapter 4 (quadlab.runs.sac_scratch): it learns, a control that
cannot learn does not, it repeats exactly given its seed, and bad settings are refused."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from quadlab.runs.config import HISTORY_COLUMNS, RunConfig
from quadlab.runs.sac_scratch import LOSS_COLUMNS, Args, train

#: An easy version of the task that SAC improves on within seconds: a slower target speed,
#: cheaper effort and 5 s episodes (the paper's task needs tens of thousands of steps).
EASY = RunConfig(gait="gallop", target_speed=1.0, energy_weight=0.01, episode_steps=100)
#: Small networks, a quicker learning rate and a low starting temperature.
FAST = {
    "total_steps": 2000,
    "eval_every": 500,
    "eval_episodes": 1,
    "learning_starts": 500,
    "batch_size": 64,
    "hidden": (32, 32),
    "learning_rate": 1e-3,
    "alpha": 0.05,
    "buffer_size": 10_000,
}


def returns(history) -> np.ndarray:
    return history.groupby("timesteps")["return"].mean().to_numpy()


@pytest.fixture(scope="module")
def learnt():
    torch.set_num_threads(1)
    return train(Args(seed=0, **FAST), EASY, return_actor=True)


def test_it_learns_the_easy_task(learnt):
    history, _ = learnt
    r = returns(history)
    # the untrained actor stands nearly still: about -100 over 100 steps at target speed 1
    assert -102 < r[0] < -98
    # Every update changes the actor (with a frozen one the evaluations repeat exactly, see
    # the control below); learning shows as a return clearly above the start, on average over
    # the evaluations after the first update and at the last two (seeds 0-3: 4 to 8 higher).
    after = r[2:]  # the evaluations at steps 1000, 1500 and 2000
    assert after.mean() > r[0] + 3, r
    assert np.all(after[-2:] > r[0]), r
    assert history["distance"].iloc[-1] > 0.5


def test_the_history_has_the_run_columns_and_finite_losses(learnt):
    history, actor = learnt
    assert list(history.columns) == [*HISTORY_COLUMNS, *LOSS_COLUMNS]
    assert sorted(history["timesteps"].unique()) == list(range(0, 2001, 500))
    assert history["wall_time"].is_monotonic_increasing
    # no update before learning_starts (step 500), then finite losses, temperature and entropy
    assert history.loc[history["timesteps"] <= 500, list(LOSS_COLUMNS)].isna().all().all()
    later = history.loc[history["timesteps"] > 500, list(LOSS_COLUMNS)]
    assert np.isfinite(later.to_numpy()).all() and (later["alpha"] > 0).all()
    action = actor.act(np.zeros(29, np.float32))
    assert action.shape == (6,) and np.all(np.abs(action) <= 1)


def test_a_control_with_learning_rate_zero_does_not_improve():
    torch.set_num_threads(1)
    history = train(
        Args(seed=0, **(FAST | {"total_steps": 400, "eval_every": 200, "learning_starts": 200, "learning_rate": 0.0})),
        EASY,
    )
    r = returns(history)
    # the networks never change, so the deterministic evaluation repeats exactly
    assert np.all(r == r[0]), r
    assert np.isfinite(history["critic_loss"].dropna()).all()


def test_a_run_repeats_exactly_given_its_seed():
    settings = FAST | {"total_steps": 300, "eval_every": 300, "learning_starts": 250, "hidden": (16, 16)}
    a, b, c = (train(Args(seed=s, **settings), EASY).drop(columns="wall_time") for s in (3, 3, 4))
    assert a.equals(b)
    assert not a["return"].equals(c["return"])


def test_from_config_copies_a_runs_settings():
    assert Args.from_config(RunConfig()) == Args()
    quick = Args.from_config(RunConfig().quick())
    assert (quick.total_steps, quick.hidden, quick.batch_size) == (600, (32, 32), 32)
    assert Args.from_config(RunConfig(ent_coef="auto_0.1")).alpha == 0.1
    fixed = Args.from_config(RunConfig(ent_coef=0.2), seed=5)
    assert (fixed.alpha, fixed.autotune, fixed.seed) == (0.2, False, 5)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"total_steps": 0}, "total_steps must be a positive integer, got 0"),
        ({"learning_rate": -1e-3}, "learning_rate must be a finite number >= 0, got -0.001"),
        ({"gamma": 1.5}, "gamma must be a finite number > 0 and <= 1, got 1.5"),
        ({"alpha": 0}, "alpha must be a finite number > 0, got 0"),
        ({"hidden": ()}, "hidden must be a non-empty tuple of positive integers, got ()"),
        ({"hidden": (64, 0)}, "hidden must be a positive integer, got 0"),
        ({"batch_size": 512, "buffer_size": 100}, "buffer_size must be at least batch_size (512), got 100"),
        ({"eval_every": 10, "total_steps": 5}, "eval_every must be at most total_steps (5), got 10"),
        ({"autotune": "yes"}, "autotune must be True or False, got 'yes'"),
        ({"learning_starts": 1.5}, "learning_starts must be an integer >= 0, got 1.5"),
    ],
)
def test_bad_arguments_are_refused_in_one_line(change, message):
    with pytest.raises(ValueError) as err:
        Args(**change)
    assert str(err.value) == message and "\n" not in str(err.value)


def test_args_are_a_frozen_dataclass():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Args().seed = 1  # type: ignore[misc]
