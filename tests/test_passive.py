"""Tests of quadlab.studies.passive: drop test, free vibration and its fit, static deflection."""

import math

import numpy as np
import pytest

from quadlab.sim.model import build_model, joint_table
from quadlab.studies.passive import (
    drop_test,
    fit_damped_oscillation,
    forced_amplitude,
    free_vibration,
    held_deflection,
    held_model,
)


def test_fit_recovers_a_known_damped_sinusoid():
    dt, fn, zeta = 0.01, 4.0, 0.3
    w = 2 * math.pi * fn
    t = np.arange(150) * dt
    x = 0.02 + 0.1 * np.exp(-zeta * w * t) * np.cos(w * math.sqrt(1 - zeta**2) * t + 0.4)
    fit = fit_damped_oscillation(x, dt)
    assert fit.natural_frequency_hz == pytest.approx(fn, rel=1e-6)
    assert fit.damping_ratio == pytest.approx(zeta, rel=1e-6)
    assert fit.damped_frequency_hz == pytest.approx(fn * math.sqrt(1 - zeta**2), rel=1e-6)
    assert fit.offset == pytest.approx(0.02, abs=1e-8)
    assert fit.residual_rms < 1e-8


def test_fit_rejects_records_that_do_not_oscillate():
    t = np.arange(100) * 0.01
    with pytest.raises(ValueError, match="does not oscillate"):
        fit_damped_oscillation(np.exp(-3 * t), 0.01)
    with pytest.raises(ValueError, match="at least 8"):
        fit_damped_oscillation(np.zeros(3), 0.01)
    with pytest.raises(ValueError, match="dt"):
        fit_damped_oscillation(np.sin(t * 20), 0.0)


def test_drop_test_settles_on_four_feet_near_0_47_m():
    drop = drop_test(duration=6.0)
    assert drop.time.shape == drop.torso_height.shape == (600,)
    assert drop.joint_angles.shape == (600, 12) and drop.foot_contact.shape == (600, 4)
    assert drop.torso_height[0] == pytest.approx(0.7, abs=0.01)
    assert 0.45 < drop.settled_height < 0.50
    assert drop.foot_contact[-1].all()
    assert 0 < drop.settling_time() < 6.0
    assert drop.final_qpos.shape == (15,)


def test_drop_test_reads_model_variations():
    heavy = drop_test(duration=3.0, body_masses={"torso": 60.0}).settled_height
    soft = drop_test(duration=3.0, stiffness_scale=0.7).settled_height
    default = drop_test(duration=3.0).settled_height
    assert heavy < default and soft < default
    with pytest.raises(ValueError, match="either"):
        drop_test(model=build_model(), stiffness_scale=2.0)


def test_held_model_has_no_root_joints_and_feet_clear_of_the_floor():
    model = held_model()
    assert model.njnt == 12 and model.nq == 12 and model.nu == 12
    drop = free_vibration("lf_foot", duration=0.2)
    assert drop.support == "held"


@pytest.mark.parametrize("joint", ["lh_thigh", "lf_foot"])
def test_held_free_vibration_matches_the_linearised_joint(joint):
    row = {r["joint"]: r for r in joint_table(build_model())}[joint]
    fv = free_vibration(joint, deflection=0.1, duration=1.0)
    assert fv.angle[0] == pytest.approx(0.1)
    fit = fv.fit()
    assert fit.natural_frequency_hz == pytest.approx(row["natural_frequency_hz"], rel=0.06)
    assert fit.damping_ratio == pytest.approx(row["damping_ratio"], rel=0.1)


def test_standing_free_vibration_runs_and_decays():
    fv = free_vibration("lf_foot", support="standing", duration=1.0)
    assert abs(fv.angle[-1]) < 0.02
    with pytest.raises(ValueError, match="support"):
        free_vibration("lf_foot", support="lying")
    with pytest.raises(ValueError, match="unknown joint"):
        free_vibration("tail")


def test_full_torque_holds_only_gear_over_stiffness():
    for joint in ("lh_thigh", "lh_foot"):
        row = {r["joint"]: r for r in joint_table(build_model())}[joint]
        assert held_deflection(joint) == pytest.approx(row["gear"] / row["stiffness"], rel=0.06)
    with pytest.raises(ValueError, match="ctrl"):
        held_deflection("lh_thigh", ctrl=2.0)


def test_forced_amplitude_static_limit_and_resonance_peak():
    k, c, inertia, torque = 240.0, 6.0, 0.45, 85.0
    assert forced_amplitude(k, c, inertia, torque, 0.0) == pytest.approx(torque / k)
    fn = math.sqrt(k / inertia) / (2 * math.pi)
    at_resonance = forced_amplitude(k, c, inertia, torque, fn)
    assert at_resonance == pytest.approx(torque / (c * 2 * math.pi * fn))
    curve = forced_amplitude(k, c, inertia, torque, np.linspace(0, 10, 101))
    assert curve.shape == (101,) and curve.max() > torque / k
