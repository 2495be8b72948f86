"""Tests of quadlab.studies.controllers: the open-loop sine rhythm."""

import gymnasium as gym
import numpy as np
import pytest

import quadlab  # noqa: F401  (registers the environment)
from quadlab.measure.metrics import rollout_metrics
from quadlab.measure.rollout import run_episode
from quadlab.studies.controllers import RHYTHMS, sine_policy


def make(gait, **kw):
    return gym.make("quadlab/PlanarQuadruped-v0", gait=gait, **kw)


def test_sine_policy_follows_the_simulation_clock():
    env = make("gallop")
    policy = sine_policy(env, frequency_hz=2.0, amplitude=0.5, phase=[0, 0.25, 0.5, 0, 0, 0], offset=0.1)
    obs, _ = env.reset(seed=0)
    a0 = policy(obs)
    assert a0.shape == (6,)
    np.testing.assert_allclose(a0[:3], [0.1, 0.6, 0.1], atol=1e-12)  # sin(0), sin(pi/2), sin(pi)
    env.step(a0)  # t = 0.05 s
    np.testing.assert_allclose(policy(obs)[0], 0.1 + 0.5 * np.sin(2 * np.pi * 2.0 * 0.05), atol=1e-12)
    env.reset(seed=1)  # the clock restarts
    np.testing.assert_allclose(policy(obs), a0, atol=1e-12)


def test_sine_policy_clips_and_validates():
    env = make("none")
    policy = sine_policy(env, frequency_hz=1.0, amplitude=2.0, phase=0.25)
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(policy(obs), np.ones(12))
    with pytest.raises(ValueError, match="amplitude"):
        sine_policy(env, 1.0, amplitude=[1.0, 2.0])
    with pytest.raises(ValueError, match="amplitude"):
        sine_policy(env, 1.0, amplitude=-1.0)
    with pytest.raises(ValueError, match="frequency"):
        sine_policy(env, float("nan"))


@pytest.mark.parametrize("gait", sorted(RHYTHMS))
def test_rhythms_move_the_body_forward(gait):
    env = make(gait)
    rollout, _ = run_episode(sine_policy(env, **RHYTHMS[gait]), env, seed=0, max_steps=200)
    m = rollout_metrics(rollout)
    assert not rollout.unstable
    assert m["mean_speed"] > 0.8  # the passive body does not move at all
    assert m["energy_index"] == pytest.approx(200 * 12 * 0.5, rel=0.02)  # mean of sin^2 is 1/2
