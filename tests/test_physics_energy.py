"""Joint power and work at the physics rate (``info["joint_power_substeps"]``,
:func:`quadlab.measure.metrics.physics_rate_energy`) and at the control rate
(``info["joint_power"]``), each against an independent computation.

The reference steps the same MuJoCo model itself, one physics step at a time, from the
environment's starting state with the controls the environment applied, and reads the joint
velocities after every step. Two deliberate bugs must fail the comparisons: joint power from
the joint velocity at the end of the control step, at either rate.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from quadlab.analysis.shipped import results_root
from quadlab.measure.metrics import physics_rate_energy, positive_work, rollout_metrics, substep_power
from quadlab.measure.rollout import load_rollouts, random_policy, run_episode, save_rollouts
from quadlab.sim.constants import G
from quadlab.sim.env import PlanarQuadrupedEnv
from quadlab.sim.model import build_model

STEPS = 150
SEED = 7
#: The environment's power comes from angle changes, the reference's from velocities: in
#: MuJoCo's Euler step the two agree to rounding (measured: 1e-13 relative).
RTOL = 1e-9


def _env() -> PlanarQuadrupedEnv:
    return PlanarQuadrupedEnv(gait="none", episode_steps=STEPS)


def reference(state: np.ndarray, ctrl: np.ndarray, frame_skip: int) -> dict[str, np.ndarray]:
    """Step a freshly built default model from ``state`` (MuJoCo's integration state) with the
    applied controls ``ctrl`` (T, 12): per control step and joint, the positive work at the
    physics rate (sum over its physics steps of max(torque x qvel, 0) x timestep), the joint
    velocities at the end of the step, and the joint angles after every control step."""
    model = build_model()
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    dof = model.jnt_dofadr[model.actuator_trnid[:, 0]]  # each actuator's joint, by MuJoCo's own tables
    qadr = model.jnt_qposadr[model.actuator_trnid[:, 0]]
    gear, h = model.actuator_gear[:, 0], model.opt.timestep
    work = np.zeros(ctrl.shape)
    end_velocity = np.zeros(ctrl.shape)
    angles = np.zeros((len(ctrl) + 1, ctrl.shape[1]))
    angles[0] = data.qpos[qadr]
    for t, u in enumerate(ctrl):
        data.ctrl[:] = u
        for _ in range(frame_skip):
            mujoco.mj_step(model, data)
            work[t] += np.maximum(gear * u * data.qvel[dof], 0.0) * h
        end_velocity[t] = data.qvel[dof]
        angles[t + 1] = data.qpos[qadr]
    return {"work": work, "end_velocity": end_velocity, "angles": angles, "x": np.array(data.qpos[0]), "h": h}


def rhythmic_policy(dim: int, dt: float, seed: int = 3):
    """2 Hz sinusoids, one phase per action entry, with uniform noise on top: the body moves
    forward (about 4 m in 150 steps), and the noise makes joints reverse within control steps."""
    rng = np.random.default_rng(seed)
    phase = np.arange(dim) * np.pi / dim
    step = [0]

    def act(obs):
        step[0] += 1
        return np.clip(0.9 * np.sin(2 * np.pi * 2.0 * step[0] * dt + phase) + 0.3 * rng.uniform(-1, 1, dim), -1, 1)

    return act


def recorded(env) -> tuple:
    """A rollout of ``env`` and the reference computation of the same episode."""
    base = env.unwrapped
    env.reset(seed=SEED)
    state = np.empty(mujoco.mj_stateSize(base.model, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(base.model, base.data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    policy = rhythmic_policy(env.action_space.shape[0], base.dt)
    rollout, _ = run_episode(policy, env, seed=SEED)  # resets to the same state
    return rollout, reference(state, rollout.ctrl, base.frame_skip)


@pytest.fixture(scope="module")
def episode():
    rollout, ref = recorded(_env())
    assert rollout.steps == STEPS and not rollout.unstable and rollout.x_position[-1] > 1.0
    assert float(ref["x"]) == rollout.x_position[-1]  # the reference ran the very same episode
    return rollout, ref


class EndVelocitySubsteps(gym.Wrapper):
    """The first mutant: power at every physics step from the joint velocity at the end of the
    control step (what the environment would report if it read ``qvel`` once per step)."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        end = info["torque"] * info["joint_velocity"]
        info["joint_power_substeps"] = np.repeat(end[None, :], self.env.unwrapped.frame_skip, axis=0)
        return obs, reward, terminated, truncated, info


class EndVelocityPower(gym.Wrapper):
    """The second mutant: control-rate joint power from the end-of-step joint velocity."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["joint_power"] = info["torque"] * info["joint_velocity"]
        return obs, reward, terminated, truncated, info


def relative_error(value: float, target: float) -> float:
    return abs(value - target) / abs(target)


# -- (a) against the independent computation ------------------------------------------------


def test_physics_rate_positive_work_matches_an_independent_mujoco_computation(episode):
    rollout, ref = episode
    got = physics_rate_energy(rollout)
    want = float(ref["work"].sum())
    assert relative_error(got["positive_work"], want) < RTOL
    # step by step and joint by joint too, not only in the sum
    per_step = np.clip(rollout.joint_power_substeps, 0.0, None).sum(axis=1) * ref["h"]
    np.testing.assert_allclose(per_step, ref["work"], rtol=1e-7, atol=1e-9)
    d = rollout_metrics(rollout)["distance"]
    assert got["distance"] == d
    assert got["energy_per_metre"] == pytest.approx(want / d, rel=RTOL)
    assert got["cost_of_transport"] == pytest.approx(want / (rollout.mass * G * d), rel=RTOL)


# -- (b) the end-of-step-velocity mutant fails (a) --------------------------------------------


def test_the_end_of_step_velocity_mutant_fails_the_comparison(episode):
    rollout, ref = episode
    want = float(ref["work"].sum())
    # the mutant's number, computed from the reference's own end-of-step velocities ...
    mutant = float(np.sum(np.clip(rollout.torque * ref["end_velocity"], 0.0, None)) * rollout.dt)
    assert relative_error(mutant, want) > 1e3 * RTOL
    assert relative_error(mutant, want) > 0.01  # not a rounding matter: over 1 % off
    # ... and the mutant as an environment: its substep power no longer averages to the
    # step's power (refused), and its work, taken anyway, fails the comparison of (a)
    mutated, _ = recorded(EndVelocitySubsteps(_env()))
    with pytest.raises(ValueError, match="disagrees with joint_power"):
        physics_rate_energy(mutated)
    forced = float(np.sum(np.clip(mutated.joint_power_substeps, 0.0, None)) * ref["h"])
    assert relative_error(forced, want) > 1e3 * RTOL


# -- (c) the physics-rate work is never below the control-rate work -------------------------------


def test_physics_rate_work_is_never_below_the_control_rate_work(episode):
    """sum_k max(x_k, 0) >= max(sum_k x_k, 0): per joint and control step, the positive work
    over the physics steps is at least the positive part of the step's net work, which is the
    control-rate positive work (the torque is constant over the step)."""
    rollout, _ = episode
    sub, h = rollout.joint_power_substeps, rollout.dt / rollout.joint_power_substeps.shape[1]
    physics = np.clip(sub, 0.0, None).sum(axis=1) * h
    control = np.clip(rollout.joint_power, 0.0, None) * rollout.dt
    assert (physics >= control - 1e-9).all()
    np.testing.assert_allclose(sub.mean(axis=1), rollout.joint_power, rtol=1e-9, atol=1e-9)  # same net work
    reversing = physics > control + 1e-6  # joints that reverse within a step: strictly more
    assert reversing.any() and not reversing.all()
    p, c = physics_rate_energy(rollout), rollout_metrics(rollout)
    assert p["positive_work"] > c["positive_work"] and p["abs_work"] > c["abs_work"]
    assert p["cost_of_transport"] > c["cost_of_transport"]


# -- (d) the control-rate joint power is the mean joint speed's -------------------------------


def test_control_rate_joint_power_is_torque_times_the_mean_joint_speed(episode):
    """info["joint_power"] is torque x (angle change over the step) / dt, by the reference's
    angles, so the positive work of the history is the reference's; the end-of-step velocity
    mutant of it fails that."""
    rollout, ref = episode
    mean_speed = np.diff(ref["angles"], axis=0) / rollout.dt
    np.testing.assert_allclose(rollout.joint_power, rollout.torque * mean_speed, rtol=1e-9, atol=1e-9)
    want = float(np.sum(np.clip(rollout.torque * mean_speed, 0.0, None)) * rollout.dt)
    assert relative_error(positive_work(rollout), want) < RTOL
    end = rollout.torque * ref["end_velocity"]
    assert np.abs(end - rollout.joint_power).max() > 1.0  # W: the end velocity is another number
    mutated, _ = recorded(EndVelocityPower(_env()))
    assert relative_error(positive_work(mutated), want) > 0.01


def test_info_joint_power_follows_the_angles_step_by_step():
    env = _env()
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    qpos = env.data.qpos
    for _ in range(20):
        before = qpos[3:].copy()
        _, _, _, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        speed = (qpos[3:] - before) / env.dt
        np.testing.assert_allclose(info["joint_power"], info["torque"] * speed, rtol=1e-12, atol=1e-12)
        assert info["joint_power_substeps"].shape == (env.frame_skip, 12)


# -- what has no physics-rate power ----------------------------------------------------------


def test_a_saved_rollout_has_no_physics_rate_power_and_says_so(episode, tmp_path):
    rollout, _ = episode
    save_rollouts([rollout], tmp_path / "r.npz")
    loaded = load_rollouts(tmp_path / "r.npz")[0]
    assert loaded.joint_power_substeps is None  # the file format is unchanged
    with pytest.raises(ValueError, match="replay"):
        physics_rate_energy(loaded)
    env = _env()
    env.unwrapped.substep_contacts = False
    off, _ = run_episode(random_policy(env, seed=3), env, seed=SEED, max_steps=5)
    assert off.joint_power_substeps is None


def test_substep_power_refuses_a_wrong_shape(episode):
    import dataclasses

    rollout, _ = episode
    with pytest.raises(ValueError, match="shape"):
        substep_power(dataclasses.replace(rollout, joint_power_substeps=rollout.joint_power_substeps[:-1]))


# -- a shipped run, replayed -----------------------------------------------------------------


def test_a_shipped_run_replays_to_its_stored_energy_and_gives_the_physics_rate_one():
    """One short episode of a shipped SAC run that this kind of machine replays to its
    recorded numbers (tests/test_integrity.py): the replay's control-rate work is the stored
    one (float16 power), and the physics-rate work lies above it."""
    from quadlab.analysis.claims import PHYSICS_ENERGY_COLUMNS, model_mass, replay_physics_energy

    folder = results_root() / "gallop-v3-default-s0-3706c11a"
    frame = replay_physics_energy(folder, episodes=[0], max_steps=60)
    assert list(frame.columns) == list(PHYSICS_ENERGY_COLUMNS) and len(frame) == 1
    row = frame.iloc[0]
    assert row["steps"] == 60 and row["eval_seed"] == 1_000_000
    assert isinstance(row["matched"], (bool, np.bool_)) and (row["problem"] is None) == bool(row["matched"])
    assert row["distance"] == pytest.approx(row["distance_stored"], abs=1e-3)
    assert row["positive_work"] == pytest.approx(row["positive_work_stored"], rel=2e-3)
    assert row["positive_work_physics"] > row["positive_work"]
    assert row["abs_work_physics"] > row["abs_work"]
    assert row["cost_of_transport_physics"] == pytest.approx(
        row["positive_work_physics"] / (model_mass() * G * row["distance"]), rel=1e-3
    )
    with pytest.raises(ValueError, match="episodes must be"):
        replay_physics_energy(folder, episodes=[3])
