import math

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import quadlab
from quadlab.measure.metrics import METRICS, evaluate, rollout_metrics
from quadlab.measure.rollout import Rollout, load_rollouts, random_policy, run_episode, save_rollouts, zero_policy


def synthetic(T=100, v=2.0, u=0.5, power=10.0):
    contact = np.zeros((T, 4), dtype=bool)
    contact[:, :2] = (np.arange(T) % 10 < 4)[:, None]  # fore pair together
    contact[:, 2:] = ((np.arange(T) + 5) % 10 < 4)[:, None]  # hind pair, half a stride off
    joint_power = np.full((T, 12), power)
    joint_power[:, 6:] = -power  # right side absorbs
    return Rollout(
        velocity=np.full(T, v),
        x_position=np.cumsum(np.full(T, v * 0.05)),
        torso_height=np.full(T, 0.5),
        ctrl=np.full((T, 12), u),
        torque=np.full((T, 12), 10 * u),
        joint_power=joint_power,
        foot_contact=contact,
        foot_force=contact * 100.0,
        reward=np.full(T, -1.0),
        dt=0.05,
        target_speed=3.0,
        energy_weight=0.1,
        mass=50.0,
        gear=np.full(12, 10.0),
    )


def test_metrics_on_a_synthetic_rollout_with_known_answers():
    m = rollout_metrics(synthetic())
    assert m["distance"] == pytest.approx(100 * 2.0 * 0.05)  # Eq. 2: 10 m
    assert m["tracking_score"] == pytest.approx(100 * (3.0 - 1.0))  # released code's score
    assert m["energy_index"] == pytest.approx(100 * 12 * 0.25)  # Eq. 3
    assert m["torque_squared"] == pytest.approx(100 * 12 * 25.0 * 0.05)
    assert m["abs_work"] == pytest.approx(100 * 12 * 10.0 * 0.05)
    assert m["positive_work"] == pytest.approx(100 * 6 * 10.0 * 0.05)
    assert m["energy_per_metre"] == pytest.approx(300.0 / 10.0)
    assert m["cost_of_transport"] == pytest.approx(300.0 / (50.0 * 9.81 * 10.0))
    assert m["mean_speed"] == pytest.approx(2.0)
    assert m["return"] == pytest.approx(-100.0)
    assert list(m) == list(METRICS)


def test_cost_of_transport_is_undefined_without_forward_motion():
    m = rollout_metrics(synthetic(v=0.0))
    assert math.isnan(m["cost_of_transport"]) and math.isnan(m["energy_per_metre"])


def test_evaluate_returns_one_tidy_row_per_episode_for_callables_and_sb3_models():
    env = gym.make(quadlab.ENV_ID, gait="gallop", episode_steps=60)
    frame = evaluate(zero_policy(env), env, episodes=2, seed=5)
    assert isinstance(frame, pd.DataFrame) and len(frame) == 2
    assert list(frame["seed"]) == [5, 6]
    for col in ("distance", "energy_index", "cost_of_transport", "duty_LF", "label", "lag_fore_lr"):
        assert col in frame
    assert (frame["energy_index"] == 0).all()

    class Predictor:  # anything with SB3's predict signature
        def predict(self, obs, deterministic=True):
            return np.full(6, 0.3, dtype=np.float32), None

    frame2 = evaluate(Predictor(), env, episodes=1)
    assert frame2["energy_index"].iloc[0] == pytest.approx(60 * 12 * 0.09)
    with pytest.raises(ValueError, match="episodes"):
        evaluate(Predictor(), env, episodes=0)
    with pytest.raises(ValueError, match="predict"):
        evaluate(42, env)


def test_rollouts_round_trip_compactly(tmp_path):
    env = gym.make(quadlab.ENV_ID, gait="trot", episode_steps=1000)
    rollouts = [run_episode(random_policy(env, s), env, seed=s)[0] for s in range(3)]
    path = tmp_path / "r.npz"
    save_rollouts(rollouts, path)
    # Random actions are the worst case for compression (a trained gallop's three episodes
    # take about 55 kB, 19 kB of them the physics-rate contacts and forces).
    assert path.stat().st_size < 320_000, "three recorded episodes must stay compact"
    back = load_rollouts(path)
    assert len(back) == 3
    assert back[1].foot_contact_substeps.shape == (rollouts[1].steps, 5, 4)
    np.testing.assert_array_equal(back[1].foot_contact_substeps, rollouts[1].foot_contact_substeps)
    np.testing.assert_array_equal(back[1].foot_contact_substeps[:, -1], back[1].foot_contact)
    np.testing.assert_allclose(back[1].foot_force_substeps, rollouts[1].foot_force_substeps, rtol=1e-3, atol=1e-2)
    np.testing.assert_array_equal(back[1].foot_contact, rollouts[1].foot_contact)
    np.testing.assert_allclose(back[1].velocity, rollouts[1].velocity)
    np.testing.assert_allclose(back[1].ctrl, rollouts[1].ctrl, atol=0.5 / 127 + 1e-9)
    np.testing.assert_allclose(back[1].x_position, rollouts[1].x_position, atol=1e-4)
    np.testing.assert_allclose(back[1].torque, rollouts[1].torque, atol=85 * 0.5 / 127 + 1e-9)
    a, b = rollout_metrics(rollouts[2]), rollout_metrics(back[2])
    assert b["distance"] == pytest.approx(a["distance"])
    assert b["energy_index"] == pytest.approx(a["energy_index"], rel=1e-2)
    assert b["positive_work"] == pytest.approx(a["positive_work"], rel=1e-2)


def test_rollouts_recorded_before_physics_rate_contacts_still_load(tmp_path):
    env = gym.make(quadlab.ENV_ID, gait="gallop", episode_steps=50)
    rollout = run_episode(random_policy(env, 0), env, seed=0)[0]
    arrays = rollout.to_arrays()
    del arrays["foot_contact_substeps"], arrays["foot_force_substeps"]
    old = type(rollout).from_arrays(arrays)
    assert old.foot_contact_substeps is None and old.foot_force_substeps is None
    np.testing.assert_array_equal(old.foot_contact, rollout.foot_contact)


def test_physics_rate_contacts_match_stepping_one_physics_step_at_a_time():
    """Row k of a control step is the touch sensor at its k-th physics step, read from an
    independent copy of the model stepped by hand."""
    import mujoco

    env = gym.make(quadlab.ENV_ID, gait="none", episode_steps=200)
    base = env.unwrapped
    env.reset(seed=3)
    shadow = mujoco.MjData(base.model)
    rng = np.random.default_rng(0)
    for _ in range(200):
        state = np.empty(mujoco.mj_stateSize(base.model, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(base.model, base.data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_setState(base.model, shadow, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        action = rng.uniform(-1, 1, 12)
        _, _, terminated, truncated, info = env.step(action)
        shadow.ctrl[:] = base.data.ctrl
        expected = []
        for _ in range(base.frame_skip):
            mujoco.mj_step(base.model, shadow)
            expected.append(shadow.sensordata[:4].copy())
        np.testing.assert_array_equal(info["foot_force_substeps"], np.array(expected))
        np.testing.assert_array_equal(info["foot_contact_substeps"], np.array(expected) > 0)
        np.testing.assert_array_equal(info["foot_contact_substeps"][-1], info["foot_contact"])
        assert terminated is False
    assert info["foot_contact_substeps"].any(), "the feet touched the floor at some point"


def test_turning_physics_rate_contacts_off_keeps_the_trajectory():
    envs = [gym.make(quadlab.ENV_ID, gait="gallop", episode_steps=300).unwrapped for _ in range(2)]
    envs[1].substep_contacts = False
    for env in envs:
        env.reset(seed=5)
    rng = np.random.default_rng(1)
    for _ in range(300):
        action = rng.uniform(-1, 1, 6)
        (o0, r0, *_, i0), (o1, r1, *_, i1) = (env.step(action) for env in envs)
        np.testing.assert_array_equal(o0, o1)
        assert r0 == r1
        np.testing.assert_array_equal(i0["foot_contact"], i1["foot_contact"])
    assert "foot_contact_substeps" in i0 and "foot_contact_substeps" not in i1
