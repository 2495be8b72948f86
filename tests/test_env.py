import math

import gymnasium as gym
import numpy as np
import pytest

import quadlab
from quadlab.measure.metrics import distance, energy_index
from quadlab.measure.rollout import random_policy, run_episode
from quadlab.sim.env import OBSERVATION_LAYOUT, PlanarQuadrupedEnv
from quadlab.sim.gaits import GaitMap, make_gait


def make(**kwargs):
    return gym.make(quadlab.ENV_ID, **kwargs)


@pytest.mark.parametrize(
    "gait, dim", [("none", 12), ("gallop", 6), ("trot", 6), ("gallop-12d", 12), ("trot-12d", 12), ("delayed-gallop", 6)]
)
def test_spaces_per_gait(gait, dim):
    env = make(gait=gait)
    assert env.action_space.shape == (dim,)
    assert env.observation_space.shape == (29,) == (len(OBSERVATION_LAYOUT),)
    obs, info = env.reset(seed=0)
    assert obs.shape == (29,)


def _applied(env, action):
    env.step(np.asarray(action, dtype=np.float32))
    return env.unwrapped.data.ctrl.copy()


def test_applied_controls_per_gait_mapping():
    a6 = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    a12 = np.concatenate([a6, [0.9] * 6])
    cases = {
        "none": (a12, a12),
        "gallop": (a6, np.concatenate([a6, a6])),
        "trot": (a6, np.concatenate([a6, -a6])),
        "gallop-12d": (a12, np.concatenate([a6, a6])),
        "trot-12d": (a12, np.concatenate([a6, -a6])),
    }
    for gait, (action, expected) in cases.items():
        env = make(gait=gait)
        env.reset(seed=0)
        np.testing.assert_allclose(_applied(env, action), expected, atol=1e-6, err_msg=gait)


def test_delayed_gallop_repeats_left_controls_n_steps_later():
    env = make(gait="delayed-gallop", gait_delay=3)
    env.reset(seed=0)
    actions = [np.full(6, 0.1 * (k + 1)) for k in range(6)]
    ctrls = [_applied(env, a) for a in actions]
    for k, (a, u) in enumerate(zip(actions, ctrls)):
        np.testing.assert_allclose(u[:6], a, atol=1e-6)
        expected_right = actions[k - 3] if k >= 3 else np.zeros(6)
        np.testing.assert_allclose(u[6:], expected_right, atol=1e-6)
    env.reset(seed=0)  # the delay line starts empty again
    np.testing.assert_allclose(_applied(env, actions[0])[6:], 0.0)


def test_user_defined_gait_map():
    # Fore legs copy, hind legs negate: a user's own "half" specification.
    now = np.zeros((12, 6))
    now[:6] = np.eye(6)
    now[6:9, 0:3] = -np.eye(3)
    now[9:12, 3:6] = np.eye(3)
    env = make(gait=GaitMap("mixed", now))
    env.reset(seed=0)
    u = _applied(env, np.ones(6) * 0.5)
    np.testing.assert_allclose(u, [0.5] * 6 + [-0.5] * 3 + [0.5] * 3)


def test_reward_and_energy_index_match_an_independent_computation():
    env = make(gait="trot", target_speed=3.0)
    env.reset(seed=1)
    base = env.unwrapped
    rng = np.random.default_rng(0)
    for _ in range(20):
        x0 = base.data.qpos[0]
        _, reward, _, _, info = env.step(rng.uniform(-1, 1, 6).astype(np.float32))
        u = base.data.ctrl
        v = (base.data.qpos[0] - x0) / 0.05
        assert info["x_velocity"] == pytest.approx(v)
        assert info["energy_index"] == pytest.approx(float(np.sum(u**2)))
        assert reward == pytest.approx(-abs(v - 3.0) - 0.1 * np.sum(u**2))
        np.testing.assert_allclose(info["torque"], u * base.gear)


def test_distance_equals_root_displacement_and_episode_length():
    env = make(gait="gallop")
    obs, _ = env.reset(seed=3)
    x_start = env.unwrapped.data.qpos[0]
    rollout, _ = run_episode(random_policy(env, 0), env, seed=3)
    assert rollout.steps == 1000
    assert distance(rollout) == pytest.approx(rollout.x_position[-1] - x_start, abs=1e-9)
    assert energy_index(rollout) == pytest.approx(np.sum(rollout.ctrl**2))


def test_identical_seeds_give_identical_rollouts():
    def roll():
        env = make(gait="none")
        r, _ = run_episode(random_policy(env, 7), env, seed=11, max_steps=200)
        return r

    a, b = roll(), roll()
    np.testing.assert_array_equal(a.x_position, b.x_position)
    np.testing.assert_array_equal(a.foot_contact, b.foot_contact)
    c_env = make(gait="none")
    c, _ = run_episode(random_policy(c_env, 7), c_env, seed=12, max_steps=200)
    assert not np.array_equal(a.x_position, c.x_position)


def test_reset_noise_is_in_the_reference_range():
    env = PlanarQuadrupedEnv()
    env.reset(seed=0)
    d = env.data.qpos - env.init_qpos
    assert np.abs(d).max() <= 0.1 and np.abs(d).max() > 0.01


def test_info_reports_contacts_forces_and_power():
    env = make(gait="gallop")
    env.reset(seed=0)
    for _ in range(40):
        _, _, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    assert info["foot_contact"].dtype == bool and info["foot_contact"].shape == (4,)
    assert info["foot_contact"].all(), "standing still, all four feet touch the floor"
    # The feet carry the body's weight (52.04 kg) between them.
    assert info["foot_force"].sum() == pytest.approx(52.04 * 9.81, rel=0.15)
    assert info["joint_velocity"].shape == (12,) and info["joint_power"].shape == (12,)


def test_gymnasium_and_sb3_checkers_pass():
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    for gait in ("none", "trot"):
        gym_check(PlanarQuadrupedEnv(gait=gait), skip_render_check=True)
        sb3_check(PlanarQuadrupedEnv(gait=gait), warn=True)


@pytest.mark.parametrize("steps_before", [0, 5])
def test_unstable_simulation_ends_the_episode_with_a_flag(steps_before):
    env = make(gait="none")
    env.reset(seed=0)
    for _ in range(steps_before):
        env.step(np.zeros(12, dtype=np.float32))
    env.unwrapped.data.qvel[5] = np.inf  # MuJoCo resets a diverged state itself
    obs, reward, terminated, truncated, info = env.step(np.zeros(12, dtype=np.float32))
    assert terminated and info["unstable"] and np.isfinite(obs).all() and math.isfinite(reward)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(12, dtype=np.float32))
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.zeros(12, dtype=np.float32))
    assert not terminated and not info["unstable"]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"gait": "canter"}, "canter"),
        ({"springs": "stiff"}, "stiff"),
        ({"target_speed": -1.0}, "-1.0"),
        ({"target_speed": math.nan}, "nan"),
        ({"target_speed": math.inf}, "inf"),
        ({"stiffness_scale": -2.0}, "-2.0"),
        ({"damping_scale": math.inf}, "inf"),
        ({"body_masses": {"torso": -1.0}}, "-1.0"),
        ({"gait": "delayed-gallop", "gait_delay": -1}, "-1"),
        ({"gait": "delayed-gallop", "gait_delay": 1.5}, "1.5"),
        ({"gait": "delayed-gallop", "gait_delay": True}, "True"),
        ({"gait": "trot", "gait_delay": 3}, "trot"),
        ({"episode_steps": 0}, "0"),
    ],
)
def test_bad_environment_input_names_the_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PlanarQuadrupedEnv(**kwargs)


@pytest.mark.parametrize(
    "action, match",
    [
        (np.zeros(12), r"\(12,\).*\(6,\)"),
        (np.zeros((1, 6)), r"\(1, 6\)"),
        (np.array([0, 0, np.nan, 0, 0, 0]), "NaN"),
        (np.array([0, 0, 0, np.inf, 0, 0]), "inf"),
    ],
)
def test_bad_actions_name_the_value(action, match):
    env = PlanarQuadrupedEnv(gait="gallop")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


def test_out_of_range_actions_are_saturated_like_the_motors():
    env = PlanarQuadrupedEnv(gait="trot")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([2.0, -3.0, 0, 0, 0, 0]))
    np.testing.assert_allclose(env.data.ctrl[:2], [1.0, -1.0])
    np.testing.assert_allclose(env.data.ctrl[6:8], [-1.0, 1.0])
    assert info["energy_index"] == pytest.approx(4.0)


def test_gait_map_validation():
    with pytest.raises(ValueError, match=r"\(11, 6\)"):
        GaitMap("bad", np.zeros((11, 6)))
    with pytest.raises(ValueError, match="delay"):
        make_gait("delayed-gallop", delay=-2)


@pytest.mark.parametrize("gait", ["trot", "delayed-gallop"])
def test_get_state_and_set_state_continue_an_episode_exactly(gait):
    a, b = PlanarQuadrupedEnv(gait=gait), PlanarQuadrupedEnv(gait=gait)
    rng = np.random.default_rng(0)
    a.reset(seed=1)
    for _ in range(23):
        a.step(rng.uniform(-1, 1, a.action_space.shape))
    b.reset(seed=7)  # another episode entirely
    b.set_state(a.get_state())
    for _ in range(40):
        action = rng.uniform(-1, 1, a.action_space.shape)
        (oa, ra, *_), (ob, rb, *_) = a.step(action), b.step(action)
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
    assert a.np_random.random() == b.np_random.random(), "the generator continues too"


def test_set_state_refuses_a_state_of_another_shape():
    env = PlanarQuadrupedEnv(gait="delayed-gallop")
    env.reset(seed=0)
    state = env.get_state()
    with pytest.raises(ValueError, match="physics state has shape"):
        env.set_state({**state, "physics": state["physics"][:-1]})
    before = env.get_state()["physics"].copy()
    moved = {**state, "physics": state["physics"] + 1.0}
    with pytest.raises(ValueError, match="delay line must have shape"):
        env.set_state({**moved, "delay_line": state["delay_line"][:1]})
    np.testing.assert_array_equal(env.get_state()["physics"], before)  # nothing half-restored
