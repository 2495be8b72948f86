"""quadlab.sim refuses what it cannot simulate and says when a simulation went wrong:
implausible speeds end an episode as unstable, stiffness and damping scales stay in the range
the integrator handles, gait maps are finite with a bounded delay; plus reset's info, the
render rate, the constants the model must agree with, and the env's version history."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadlab.sim import constants
from quadlab.sim.env import ENV_ID, PlanarQuadrupedEnv
from quadlab.sim.gaits import MAX_GAIT_DELAY, GaitMap, make_gait
from quadlab.sim.model import MAX_DAMPING_SCALE, MAX_STIFFNESS_SCALE, build_model

SPEED_LIMIT = np.array([constants.MAX_TORSO_SPEED] * 2 + [constants.MAX_ANGULAR_SPEED] * 13)


def rollout(env: PlanarQuadrupedEnv, steps: int, policy: str = "random", seed: int = 0):
    """Yield (info, terminated, |qvel|) per step for a random or zero policy."""
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    dim = env.action_space.shape[0]
    for _ in range(steps):
        action = rng.uniform(-1, 1, dim) if policy == "random" else np.zeros(dim)
        _, _, terminated, _, info = env.step(action)
        yield info, terminated, np.abs(env.data.qvel)
        if terminated:
            return


# -- 1a. finite but impossible motion is flagged ---------------------------------------------


def _huge_damping(model):  # implicit damping far beyond the integrator: the torso shoots off
    model.dof_damping[3:] = 6e6


def _stiff_foot_spring(model):  # a spring too stiff for the 0.01 s step: it rings up over steps
    model.jnt_stiffness[model.joint("lh_foot").id] = 5e3


@pytest.mark.parametrize("edit", [_huge_damping, _stiff_foot_spring], ids=["huge-damping", "stiff-foot-spring"])
def test_implausible_speeds_end_the_episode_as_unstable(edit):
    # model_spec refuses such values (the next test); edited into the compiled model, they
    # are what the runtime check is for
    env = PlanarQuadrupedEnv(gait="none")
    edit(env.model)
    steps = list(rollout(env, 200))
    info, terminated, _ = steps[-1]
    assert terminated and info["unstable"] and info["x_velocity"] == 0.0
    for info, _, speed in steps[:-1]:  # no step reported as fine had an impossible speed
        assert not info["unstable"] and np.all(speed <= SPEED_LIMIT)
    obs = env._observation()  # reset like MuJoCo's own divergence handling: an ordinary state
    assert np.all(np.abs(obs[14:]) <= SPEED_LIMIT)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(12))


@pytest.mark.parametrize(
    ("joints", "message"),
    [
        ({"all": {"damping": 6e6}}, r"damping of lh_thigh \(from 'all'\) must be at most 6000 \(1000 x its released 6"),
        ({"lh_foot": {"stiffness": 5e3}}, r"stiffness of lh_foot \(from 'lh_foot'\) must be at most 1200 \(10 x"),
    ],
)
def test_per_joint_values_beyond_the_integrators_range_are_refused(joints, message):
    with pytest.raises(ValueError, match=message):
        PlanarQuadrupedEnv(gait="none", joints=joints)


def test_an_impossible_velocity_set_by_hand_is_flagged_after_one_step():
    env = PlanarQuadrupedEnv(gait="trot")
    env.reset(seed=0)
    env.data.qvel[0] = 10 * constants.MAX_TORSO_SPEED  # finite, so MuJoCo does not object
    _, reward, terminated, _, info = env.step(np.zeros(6))
    assert terminated and info["unstable"] and math.isfinite(reward)
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.zeros(6))
    assert not terminated and not info["unstable"]


@pytest.mark.parametrize("gait", ["none", "gallop", "trot"])
@pytest.mark.parametrize("springs", ["default", "min", "max"])
def test_the_speed_bounds_never_trigger_in_normal_running(gait, springs):
    # Trained policies reach 4.7 m/s and 15 rad/s; random ones 1.6 m/s and 15 rad/s here.
    env = PlanarQuadrupedEnv(gait=gait, springs=springs)
    for policy in ("random", "zero"):
        peak = np.zeros(15)
        for info, terminated, speed in rollout(env, 1000, policy):
            assert not terminated and not info["unstable"]
            peak = np.maximum(peak, speed)
        assert np.all(peak < SPEED_LIMIT / 5), peak


@pytest.mark.parametrize(
    "stiffness_scale, damping_scale",
    [(0, 0), (0, MAX_DAMPING_SCALE), (MAX_STIFFNESS_SCALE, 0), (MAX_STIFFNESS_SCALE, MAX_DAMPING_SCALE)],
)
def test_the_corners_of_the_allowed_scales_stay_plausible(stiffness_scale, damping_scale):
    env = PlanarQuadrupedEnv(gait="none", springs="min", stiffness_scale=stiffness_scale, damping_scale=damping_scale)
    for info, _, speed in rollout(env, 300):
        assert not info["unstable"] and np.all(speed < SPEED_LIMIT / 5)


def test_the_speed_bounds_lie_far_beyond_the_energy_a_joint_can_hold():
    # The derivation in constants.py, from the model: motor work over a joint's range plus its
    # spring's energy at the far limit, into the smallest inertia a leg joint has (its armature).
    model = build_model()
    energies, inertia = [], []
    for i, name in enumerate(constants.JOINT_NAMES):
        j = model.joint(name).id
        lo, hi = model.jnt_range[j]
        energies.append(model.actuator_gear[i, 0] * (hi - lo) + 0.5 * model.jnt_stiffness[j] * max(-lo, hi) ** 2)
        inertia.append(model.dof_armature[model.jnt_dofadr[j]])
    joint_speed = math.sqrt(2 * max(energies) / min(inertia))
    mass = float(model.body_mass.sum())
    torso_speed = math.sqrt(2 * (sum(energies) + mass * constants.G * 0.7) / mass)
    assert 70 < joint_speed < 75 and 8.5 < torso_speed < 9.5  # the numbers quoted in constants.py
    assert constants.MAX_ANGULAR_SPEED >= 4 * joint_speed
    assert constants.MAX_TORSO_SPEED >= 3 * torso_speed


# -- 1b. scales the integrator cannot handle are refused ------------------------------------


@pytest.mark.parametrize(
    "name, bad, limit",
    [
        ("damping_scale", 1e6, "1000"),
        ("damping_scale", 1000.5, "1000"),
        ("stiffness_scale", 38.0, "10"),
        ("stiffness_scale", 10.01, "10"),
    ],
)
def test_scales_beyond_the_integrators_range_are_refused(name, bad, limit):
    message = rf"^{name} must be a finite number >= 0 (and )?<= {limit}, got {bad!r}$"
    with pytest.raises(ValueError, match=message):
        build_model(**{name: bad})
    with pytest.raises(ValueError, match=message):
        PlanarQuadrupedEnv(**{name: bad})


def test_the_edges_of_the_scale_range_are_accepted():
    assert (MAX_STIFFNESS_SCALE, MAX_DAMPING_SCALE) == (10.0, 1000.0)
    model = build_model(stiffness_scale=MAX_STIFFNESS_SCALE, damping_scale=MAX_DAMPING_SCALE)
    assert model.jnt_stiffness[model.joint("lh_thigh").id] == 2400.0
    build_model(stiffness_scale=0, damping_scale=0)


# -- 2. gait maps: finite entries, bounded delay ---------------------------------------------


@pytest.mark.parametrize(
    "where, value", [("now", math.nan), ("now", math.inf), ("delayed", -math.inf), ("delayed", math.nan)]
)
def test_gait_maps_with_nan_or_inf_are_refused(where, value):
    now, delayed = np.eye(12, 6), np.zeros((12, 6))
    (now if where == "now" else delayed)[7, 2] = value
    with pytest.raises(ValueError, match=rf"^GaitMap.{where} must contain finite numbers, got {value!r} at \[7, 2\]$"):
        GaitMap("bad", now, delayed=delayed, delay=1)


@pytest.mark.parametrize("delay", [MAX_GAIT_DELAY + 1, 5000, 10**9])
def test_absurd_gait_delays_are_refused_with_the_allowed_range(delay):
    message = rf"^delay must be an integer number of control steps >= 0 and <= {MAX_GAIT_DELAY}, got {delay}$"
    with pytest.raises(ValueError, match=message):
        make_gait("delayed-gallop", delay=delay)
    with pytest.raises(ValueError, match=message):
        PlanarQuadrupedEnv(gait="delayed-gallop", gait_delay=delay)


def test_the_largest_gait_delay_is_the_default_episode_length_and_works():
    assert MAX_GAIT_DELAY == 1000 == PlanarQuadrupedEnv().episode_steps
    mapper = make_gait("delayed-gallop", delay=MAX_GAIT_DELAY).mapper()
    assert mapper.delay_line.shape == (MAX_GAIT_DELAY, 6)


# -- 3. reset's info ---------------------------------------------------------------------


def test_reset_returns_the_step_info_that_exists_before_a_step():
    env = PlanarQuadrupedEnv(gait="trot")
    obs, info = env.reset(seed=3)
    assert set(info) == {"x_position", "joint_velocity", "foot_contact", "foot_force", "unstable"}
    assert set(info) <= set(env.step(np.zeros(6))[4])
    obs, info = env.reset(seed=3)
    assert info["x_position"] == env.data.qpos[0] and abs(info["x_position"]) <= 0.1
    np.testing.assert_array_equal(info["joint_velocity"], obs[17:])
    assert info["foot_contact"].dtype == bool and info["foot_contact"].shape == (4,)
    assert info["foot_force"].shape == (4,) and info["unstable"] is False
    info["joint_velocity"][:] = 99.0  # a copy, not a view of the simulation
    assert not np.any(env.data.qvel == 99.0)


def test_reset_info_leaves_the_episode_unchanged():
    a, b = PlanarQuadrupedEnv(gait="gallop"), PlanarQuadrupedEnv(gait="gallop")
    a.reset(seed=5)
    b.reset(seed=5)
    b.reset(seed=5)
    action = np.full(6, 0.3)
    np.testing.assert_array_equal(a.step(action)[0], b.step(action)[0])


# -- 4. render rate follows dt --------------------------------------------------------------


@pytest.mark.parametrize("frame_skip, fps", [(5, 20), (2, 50), (3, 33), (10, 10)])
def test_render_fps_follows_dt(frame_skip, fps):
    env = PlanarQuadrupedEnv(frame_skip=frame_skip)
    assert env.metadata["render_fps"] == fps == int(np.round(1.0 / env.dt))
    assert PlanarQuadrupedEnv.metadata["render_fps"] == 20  # the class's, for the default dt


# -- 5. constants the model must agree with --------------------------------------------------


def test_the_model_uses_the_constants_gravity_and_time_step():
    env = PlanarQuadrupedEnv()
    np.testing.assert_array_equal(env.model.opt.gravity, [0.0, 0.0, -constants.G])
    assert env.model.opt.timestep == constants.PHYSICS_DT
    assert env.frame_skip == constants.FRAME_SKIP
    assert env.dt == pytest.approx(constants.PHYSICS_DT * constants.FRAME_SKIP, rel=1e-15)


# -- 6. versioning ---------------------------------------------------------------------------


def test_the_docstring_has_a_version_history_with_the_rule_and_v0():
    doc = PlanarQuadrupedEnv.__doc__
    assert "Version History" in doc and ENV_ID.endswith("-v0")
    history = doc.split("Version History", 1)[1]
    assert "v0" in history and "bump" in history and "info" in history
