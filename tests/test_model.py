import math

import mujoco
import numpy as np
import pytest

from quadlab.sim.model import JOINT_KINDS, JOINT_NAMES, SPRING_CONDITIONS, build_model, joint_table, total_mass


def test_total_mass_is_the_reference_52_04_kg():
    assert total_mass(build_model()) == pytest.approx(52.04, abs=1e-9)


def test_passive_body_settles_on_four_feet_at_about_0_48_m():
    model = build_model()
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=1000)  # 10 s with zero control
    z = data.xpos[model.body("torso").id, 2]
    assert z == pytest.approx(0.48, abs=0.02)
    assert np.all(data.sensordata[:4] > 0), "all four feet should carry weight"
    assert abs(data.qvel).max() < 1e-2, "the body should be at rest"


def test_reference_joint_numbers_and_actuator_order():
    model = build_model()
    assert [model.actuator(i).name for i in range(model.nu)] == list(JOINT_NAMES)
    assert [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)] == list(JOINT_NAMES)
    stiff = {r["joint"]: r["stiffness"] for r in joint_table(model)}
    assert stiff["lh_thigh"] == 240 and stiff["rf_foot"] == 60
    gears = model.actuator_gear[:, 0]
    np.testing.assert_array_equal(gears, [85, 40, 20, 70, 40, 20] * 2)
    assert model.opt.timestep == 0.01
    np.testing.assert_allclose(model.dof_armature[3:], 0.1)
    np.testing.assert_allclose(model.dof_armature[:3], 0.0)
    assert model.geom("floor").friction[0] == 0.8


@pytest.mark.parametrize("springs", sorted(SPRING_CONDITIONS))
def test_spring_conditions_set_the_reference_damping(springs):
    model = build_model(springs=springs)
    for name in JOINT_NAMES:
        kind = JOINT_KINDS[JOINT_NAMES.index(name) % 6]
        dof = model.jnt_dofadr[model.joint(name).id]
        assert model.dof_damping[dof] == SPRING_CONDITIONS[springs][kind]


def test_scales_overrides_and_masses():
    base = build_model()
    model = build_model(
        stiffness_scale=0.5,
        damping_scale=2.0,
        joints={"hind_foot": {"stiffness": 10.0}, "lf_shin": {"damping": 0.25}},
        body_masses={"torso": 40.0},
    )
    j = model.joint("lh_thigh").id
    assert model.jnt_stiffness[j] == 120.0
    assert model.dof_damping[model.jnt_dofadr[j]] == 12.0
    assert model.jnt_stiffness[model.joint("lh_foot").id] == 10.0
    assert model.jnt_stiffness[model.joint("rh_foot").id] == 10.0
    assert model.dof_damping[model.jnt_dofadr[model.joint("lf_shin").id]] == 0.25
    assert model.body_mass[model.body("torso").id] == pytest.approx(40.0)
    assert total_mass(model) == pytest.approx(total_mass(base) + 40.0 - 34.04)


def test_natural_frequencies_match_the_reference_range():
    rows = joint_table(build_model())
    freqs = [r["natural_frequency_hz"] for r in rows]
    zetas = [r["damping_ratio"] for r in rows]
    # Reference: about 3.3-5.3 Hz and damping ratios 0.26-0.42 (joint alone, body fixed).
    assert 2.5 < min(freqs) and max(freqs) < 6.5
    assert 0.2 < min(zetas) and max(zetas) < 0.5


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"springs": "soft"}, "soft"),
        ({"stiffness_scale": -1.0}, "-1.0"),
        ({"damping_scale": math.nan}, "nan"),
        ({"joints": {"lh_thigh": {"stiffness": -3.0}}}, "-3.0"),
        ({"joints": {"knee": {"damping": 1.0}}}, "knee"),
        ({"joints": {"lh_thigh": {"spring": 1.0}}}, "spring"),
        ({"body_masses": {"torso": -5.0}}, "-5.0"),
        ({"body_masses": {"torso": math.inf}}, "inf"),
        ({"body_masses": {"tail": 1.0}}, "tail"),
    ],
)
def test_bad_model_input_names_the_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        build_model(**kwargs)
