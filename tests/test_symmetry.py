"""quadlab.studies.symmetry: left-right records and the hind-swapped twin."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import quadlab
from quadlab import GaitMap, make_gait
from quadlab.measure.rollout import random_policy
from quadlab.sim.model import JOINT_NAMES
from quadlab.studies import symmetry
from quadlab.studies.controllers import RHYTHMS, sine_policy


def test_a_copy_makes_the_right_legs_replicate_the_left_ones():
    env = gym.make(quadlab.ENV_ID, gait="gallop")
    rec = symmetry.left_right_record(env, random_policy(env, 0), seed=0, steps=120)
    assert rec.left.shape == rec.right.shape == (121, 6) and rec.time.shape == (121,)
    assert rec.copy_error[0] > 1e-3, "the reset noise makes the two sides differ at first"
    assert rec.copy_error[-1] < 1e-9
    assert rec.time[1] == pytest.approx(env.unwrapped.dt)


def test_a_negation_does_not_mirror_the_motion():
    env = gym.make(quadlab.ENV_ID, gait="trot", reset_noise_scale=0.0)
    rec = symmetry.left_right_record(env, sine_policy(env, **RHYTHMS["trot"]), seed=0, steps=60)
    assert rec.mirror_error[0] == 0.0
    assert rec.mirror_error[20:].min() > 0.01


def test_left_right_record_validates_steps():
    env = gym.make(quadlab.ENV_ID, gait="gallop")
    with pytest.raises(ValueError, match="steps"):
        symmetry.left_right_record(env, random_policy(env), steps=0)


def test_hind_swap_action_maps_of_the_named_gaits():
    np.testing.assert_array_equal(symmetry.hind_swap_action_map("trot"), np.diag([-1, -1, -1, 1, 1, 1.0]))
    np.testing.assert_array_equal(symmetry.hind_swap_action_map("gallop"), np.eye(6))
    s = symmetry.hind_swap_action_map("none")
    lh, rh = JOINT_NAMES.index("lh_thigh"), JOINT_NAMES.index("rh_thigh")
    assert s[lh, rh] == 1 and s[rh, lh] == 1 and s[lh, lh] == 0
    for name in ("trot", "gallop", "none", "trot-12d"):
        m = make_gait(name).now
        p = symmetry._hind_swap_controls()
        np.testing.assert_allclose(m @ symmetry.hind_swap_action_map(name), p @ m, atol=1e-12)


def test_hind_swap_action_map_refuses_delays_and_impossible_maps():
    with pytest.raises(ValueError, match="delay"):
        symmetry.hind_swap_action_map("delayed-gallop")
    only_left_hind = np.zeros((12, 1))
    only_left_hind[JOINT_NAMES.index("lh_thigh"), 0] = 1.0
    with pytest.raises(ValueError, match="no action"):
        symmetry.hind_swap_action_map(GaitMap("left-hind-hip", only_left_hind))


def test_the_hind_swapped_twin_of_a_trot_is_the_same_motion():
    twin = symmetry.hind_swap_twin("trot", steps=150)
    assert twin.state_error.shape == (150,) and twin.state_error.max() < 1e-9
    np.testing.assert_array_equal(twin.contacts, twin.relabelled_twin_contacts)
    assert twin.distance == pytest.approx(twin.twin_distance, abs=1e-9)
    assert twin.distance > 1.0, "the trot rhythm moves the body forward"


def test_hind_swap_twin_takes_a_policy_factory():
    twin = symmetry.hind_swap_twin("none", policy=lambda env: random_policy(env, 3), steps=40)
    assert twin.state_error.max() < 1e-9


def test_time_below_needs_the_error_to_stay_below():
    rec = symmetry.LeftRightRecord(np.arange(5) * 0.5, np.zeros((5, 6)), np.zeros((5, 6)))
    rec.right[:, 0] = [1.0, 1e-3, 1.0, 1e-8, 0.0]
    assert rec.time_below(1e-6) == 1.5
    assert rec.time_below(10.0) == 0.0
    rec.right[-1, 0] = 1.0
    assert np.isnan(rec.time_below(1e-6))
    assert rec.time_below(10.0, "mirror") == 0.0
    with pytest.raises(ValueError, match="copy"):
        rec.time_below(1.0, "sideways")
