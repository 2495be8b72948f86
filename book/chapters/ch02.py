"""Chapter 2, the quadruped: the passive body, its joints as damped springs, and resonance.

The chapter (``book/02_quadruped.ipynb``) takes the model apart with the library's passive
studies (:mod:`quadlab.studies.passive`, :mod:`quadlab.studies.resonance`): the masses and the
joint table (sections "Masses" and "Joints, springs and motors"), the collision filter that
puts left and right legs in one plane, the drop test, each joint's predicted and simulated
free vibration ("Each joint is a damped spring"), the deflection a motor can hold and what a
resonant swing buys ("Weak motors, strong springs"), the paper's three spring conditions,
and drop tests with one setting changed ("Explore the passive body"). Everything here is
deterministic physics, no training, so the numbers are the same in every build.

    from chapters import ch02
    ch02.numbers()["ch02_settled_height"]   # where the unpowered body comes to rest (m)
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np

from chapters.common import Sentence

#: A 0.1 rad deflection released, one second recorded (the chapter's free vibrations).
DEFLECTION, SWING_S = 0.1, 1.0
#: The frequency of a "very slow" swing and of a slow one (Hz).
QUASI_STATIC_HZ, SLOW_HZ = 0.05, 1.5
#: The drop tests of "Explore the passive body": one setting changed at a time.
SETTINGS = {
    "stiffness_scale": (0.5, 2.0),
    "damping_scale": (0.25, 3.0),
    "torso_mass": (20.0, 60.0),
}
#: The names only the exercises' solutions quote: the chapter glues them in its cell tagged
#: ``solution``, which the student edition drops with the solutions.
SOLUTION_NAMES = (
    "ch02_ex_foot_own_inertia",
    "ch02_ex_hind_foot_bare",
    "ch02_ex_fore_foot_bare",
    "ch02_ex_thigh_bare",
    "ch02_ex_max_zetas",
    "ch02_ex_per_swing",
    "ch02_ex_after_five",
    "ch02_ex_heavy_settled",
    "ch02_ex_heavy_lower_cm",
    "ch02_ex_sag_cm",
    "ch02_ex_heavy_sag_cm",
    "ch02_ex_sag_ratio",
    "ch02_ex_legs_mass",
    "ch02_ex_mass",
    "ch02_ex_heavy_mass",
    "ch02_ex_mass_ratio",
    "ch02_ex_scale_threshold",
    "ch02_ex_soft_cost_res",
    "ch02_ex_soft_cost_slow",
)


def _table(**model_kwargs):
    import pandas as pd

    from quadlab.sim.model import build_model, joint_table

    return pd.DataFrame(joint_table(build_model(**model_kwargs))).set_index("joint")


def _drop(**kwargs):
    from quadlab.studies.passive import drop_test

    if "torso_mass" in kwargs:
        kwargs = {"body_masses": {"torso": kwargs.pop("torso_mass")}, **kwargs}
    return drop_test(**kwargs)


def _body(n: dict[str, Any]) -> None:
    """Masses, the joint table, the collision filter (sections "Masses" to "Left and right")."""
    from quadlab.sim.model import build_model, total_mass

    model = build_model()
    masses = {model.body(i).name: float(model.body_mass[i]) for i in range(1, model.nbody)}
    legs = [sum(masses[f"{leg}_{seg}"] for seg in ("thigh", "shin", "foot")) for leg in ("lh", "lf", "rh", "rf")]
    table = _table()
    left, right = table.iloc[:6], table.iloc[6:]
    robot = [model.geom(i) for i in range(model.ngeom) if model.geom(i).name != "floor"]
    n |= {
        "ch02_torso_mass": masses["torso"],
        "ch02_mass": total_mass(model),
        "ch02_leg_masses": legs,
        "ch02_legs_share": sum(legs) / total_mass(model),
        "ch02_right_repeats_left": bool(np.allclose(left.to_numpy(), right.to_numpy())),
        "ch02_thigh_k": float(left.loc["lh_thigh", "stiffness"]),
        "ch02_thigh_gear": float(left.loc["lh_thigh", "gear"]),
        "ch02_strongest_spring": str(left["stiffness"].idxmax()),
        "ch02_strongest_motor": str(left["gear"].idxmax()),
        "ch02_weakest": sorted({str(left["stiffness"].idxmin()), str(left["gear"].idxmin())}),
        "ch02_damping_per_stiffness": sorted({round(float(r), 6) for r in table["damping"] / table["stiffness"]}),
        "ch02_robot_geoms_inert": all(int(g.conaffinity[0]) == 0 for g in robot),
        "ch02_floor_conaffinity": int(model.geom("floor").conaffinity[0]),
        "ch02_fn_min": float(left["natural_frequency_hz"].min()),
        "ch02_fn_max": float(left["natural_frequency_hz"].max()),
        "ch02_zeta_min": float(left["damping_ratio"].min()),
        "ch02_zeta_max": float(left["damping_ratio"].max()),
        "ch02_foot_armature": float(left.loc["lf_foot", "armature"]),
    }


def _drop_test(n: dict[str, Any]) -> None:
    """The milestones of the drop test, read off its record (section "Passive dynamics")."""
    import mujoco

    from quadlab.sim.model import build_model

    drop = _drop()
    height, t = drop.torso_height, drop.time
    k_touch = int(np.argmax(drop.foot_contact.any(axis=1)))  # first foot contact
    k_low = k_touch + int(np.argmax(np.diff(height[k_touch:]) >= 0))  # lowest point of the bounce
    k_high = k_low + int(np.argmax(np.diff(height[k_low:]) <= 0))  # top of the rebound
    model = build_model()
    start, end = mujoco.MjData(model), mujoco.MjData(model)
    mujoco.mj_forward(model, start)
    end.qpos[:] = drop.final_qpos
    mujoco.mj_forward(model, end)
    slide = {
        f: float(end.body(f).xpos[0] - start.body(f).xpos[0]) for f in ("lf_foot", "rf_foot", "lh_foot", "rh_foot")
    }
    n |= {
        "ch02_touch_time": float(t[k_touch]),
        "ch02_touch_height": float(height[k_touch]),
        "ch02_low_height": float(height[k_low]),
        "ch02_low_time": float(t[k_low]),
        "ch02_rebound_height": float(height[k_high]),
        "ch02_slide_min_cm": 100 * min(abs(d) for d in slide.values()),
        "ch02_slide_max_cm": 100 * max(abs(d) for d in slide.values()),
        "ch02_fore_feet_forward": slide["lf_foot"] > 0 and slide["rf_foot"] > 0,
        "ch02_hind_feet_back": slide["lh_foot"] < 0 and slide["rh_foot"] < 0,
        "ch02_settled_height": drop.settled_height,
        "ch02_settled_on_four_feet": bool(drop.foot_contact[-1].all()),
    }


def _vibrations(n: dict[str, Any]) -> None:
    """Predicted against simulated free swings, held and standing ("Each joint is a damped spring")."""
    from quadlab.sim.model import JOINT_NAMES
    from quadlab.studies.passive import free_vibration

    left = _table().iloc[:6]
    fits = {j: free_vibration(j, deflection=DEFLECTION, duration=SWING_S).fit() for j in JOINT_NAMES[:6]}
    fn_error = [fits[j].natural_frequency_hz / left.loc[j, "natural_frequency_hz"] - 1 for j in left.index]
    zeta_error = [fits[j].damping_ratio / left.loc[j, "damping_ratio"] - 1 for j in left.index]
    standing = {
        j: free_vibration(j, deflection=DEFLECTION, duration=SWING_S, support="standing").fit().damping_ratio
        for j in ("lh_thigh", "lf_foot")
    }
    n |= {
        "ch02_fn_error_max": float(np.max(np.abs(fn_error))),
        "ch02_zeta_error_max": float(np.max(np.abs(zeta_error))),
        "ch02_thigh_zeta_held": float(fits["lh_thigh"].damping_ratio),
        "ch02_thigh_zeta_standing": float(standing["lh_thigh"]),
    }


def _motors(n: dict[str, Any]) -> None:
    """Held deflections, the resonance gain and the cost of a swing ("Weak motors, strong springs")."""
    from quadlab.studies.passive import forced_amplitude, held_deflection
    from quadlab.studies.resonance import linear_swing_cost

    left = _table().iloc[:6]
    held = np.array([held_deflection(j, ctrl=1.0) for j in left.index])
    share = 2 * held / (left["range_hi"] - left["range_lo"]).to_numpy()
    others = share[left.index != "lf_foot"]
    f_n = left["natural_frequency_hz"]

    def gain(f):
        return forced_amplitude(left.stiffness, left.damping, left.inertia, left.gear, f) / left.max_static_deflection

    thigh = left.loc["lh_thigh"]

    def cost(f):
        return float(linear_swing_cost(thigh.stiffness, thigh.damping, thigh.inertia, f))

    n |= {
        "ch02_static_min": float(held.min()),
        "ch02_static_max": float(held.max()),
        "ch02_static_min_deg": float(np.degrees(held.min())),
        "ch02_static_max_deg": float(np.degrees(held.max())),
        "ch02_share_min": float(others.min()),
        "ch02_share_max": float(others.max()),
        "ch02_share_fore_foot": float(share[list(left.index).index("lf_foot")]),
        "ch02_gain_fn_min": float(gain(f_n).min()),
        "ch02_gain_fn_max": float(gain(f_n).max()),
        "ch02_gain_2fn": float(gain(2 * f_n).mean()),
        "ch02_gain_2fn_max": float(gain(2 * f_n).max()),
        "ch02_cost_quasi": cost(QUASI_STATIC_HZ),
        "ch02_cost_slow": cost(SLOW_HZ),
        "ch02_cost_res": cost(thigh.natural_frequency_hz),
        "ch02_thigh_fn": float(thigh.natural_frequency_hz),
        "ch02_two_pi_zeta": float(2 * np.pi * thigh.damping_ratio),
    }


def _conditions(n: dict[str, Any]) -> None:
    """The paper's three spring conditions, as released (section "The paper's three spring conditions")."""
    from quadlab.sim.model import SPRING_CONDITIONS

    tables = {s: _table(springs=s).iloc[:6] for s in SPRING_CONDITIONS}
    zeta = {s: t["damping_ratio"].to_numpy() for s, t in tables.items()}
    stiffness = {s: t["stiffness"].to_numpy() for s, t in tables.items()}
    n |= {
        "ch02_conditions_same_stiffness": all(np.array_equal(k, stiffness["default"]) for k in stiffness.values()),
        "ch02_min_effect_more_damped": bool(
            (zeta["min"] > zeta["default"]).all() and (zeta["default"] > zeta["max"]).all()
        ),
        "ch02_zeta_min_effect_max": float(zeta["min"].max()),
        "ch02_zeta_min_effect_max_joint": str(tables["min"]["damping_ratio"].idxmax()),
        "ch02_zeta_max_effect_min": float(zeta["max"].min()),
        "ch02_zeta_max_effect_min_joint": str(tables["max"]["damping_ratio"].idxmin()),
        "ch02_max_effect_fore_foot_damping": float(tables["max"].loc["lf_foot", "damping"]),
    }


def _settings(n: dict[str, Any]) -> None:
    """Drop tests with one setting changed at a time (section "Explore the passive body")."""
    base = _drop().settled_height
    settled = {(name, v): _drop(**{name: v}).settled_height for name, values in SETTINGS.items() for v in values}
    n |= {
        "ch02_soft_drop_cm": 100 * (base - settled["stiffness_scale", 0.5]),
        "ch02_stiff_rise_cm": 100 * (settled["stiffness_scale", 2.0] - base),
        "ch02_heavy_drop_cm": 100 * (base - settled["torso_mass", 60.0]),
        "ch02_damping_shift_cm": 100 * max(abs(settled["damping_scale", s] - base) for s in SETTINGS["damping_scale"]),
    }


def _exercises(n: dict[str, Any]) -> None:
    """The numbers of the exercises and of their solutions."""
    from quadlab.sim.model import build_model, joint_table
    from quadlab.studies.resonance import linear_swing_cost

    left = _table().iloc[:6]
    foot = left.loc["lf_foot"]
    bare = np.sqrt(left.stiffness / (left.inertia - left.armature)) / (2 * np.pi)
    max_zeta = _table(springs="max")["damping_ratio"].iloc[:6]
    per_swing = float(np.exp(-2 * np.pi * max_zeta.min() / np.sqrt(1 - max_zeta.min() ** 2)))
    heavy_torso = 2 * n["ch02_torso_mass"]
    heavy = _drop(torso_mass=heavy_torso).settled_height
    sag, heavy_sag = n["ch02_touch_height"] - n["ch02_settled_height"], n["ch02_touch_height"] - heavy
    legs_mass = sum(n["ch02_leg_masses"])
    thigh = left.loc["lh_thigh"]
    scale = 1 / (2 * np.pi * thigh.damping_ratio)  # the damping_scale at which 2 pi zeta = 1
    soft = joint_table(build_model(damping_scale=0.5 * scale))[0]

    def soft_cost(f):
        return float(linear_swing_cost(soft["stiffness"], soft["damping"], soft["inertia"], f))

    n |= {
        "ch02_ex_foot_k": float(foot.stiffness),
        "ch02_ex_foot_inertia": float(foot.inertia),
        "ch02_ex_foot_fn": float(foot.natural_frequency_hz),
        "ch02_ex_heavy_torso": heavy_torso,
        "ch02_ex_foot_own_inertia": float(foot.inertia - foot.armature),
        "ch02_ex_hind_foot_bare": float(bare["lh_foot"]),
        "ch02_ex_fore_foot_bare": float(bare["lf_foot"]),
        "ch02_ex_thigh_bare": float(bare[["lh_thigh", "lf_thigh"]].mean()),
        "ch02_ex_max_zetas": ", ".join(f"{z:.2f}" for z in max_zeta),
        "ch02_ex_least_damped_max": str(max_zeta.idxmin()),
        "ch02_ex_per_swing": per_swing,
        "ch02_ex_after_five": per_swing**5,
        "ch02_ex_heavy_settled": heavy,
        "ch02_ex_heavy_lower_cm": 100 * (n["ch02_settled_height"] - heavy),
        "ch02_ex_sag_cm": 100 * sag,
        "ch02_ex_heavy_sag_cm": 100 * heavy_sag,
        "ch02_ex_sag_ratio": heavy_sag / sag,
        "ch02_ex_legs_mass": legs_mass,
        "ch02_ex_mass": n["ch02_mass"],
        "ch02_ex_heavy_mass": heavy_torso + legs_mass,
        "ch02_ex_mass_ratio": (heavy_torso + legs_mass) / n["ch02_mass"],
        "ch02_ex_scale_threshold": float(scale),
        "ch02_ex_soft_cost_res": soft_cost(soft["natural_frequency_hz"]),
        "ch02_ex_soft_cost_slow": soft_cost(QUASI_STATIC_HZ),
    }


@cache
def _numbers() -> dict[str, Any]:
    n: dict[str, Any] = {}
    for part in (_body, _drop_test, _vibrations, _motors, _conditions, _settings, _exercises):
        part(n)
    return n


def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every number chapter 2 glues, by name (physics only: ``results_dir`` is not read)."""
    return dict(_numbers())


SENTENCES = (
    Sentence(
        "each leg weighs 4.5 kg (thigh 3 kg, shin 1 kg, foot 0.5 kg). The legs therefore make up about a third "
        "of the robot's mass",
        lambda n: all(m == 4.5 for m in n["ch02_leg_masses"]) and 0.3 < n["ch02_legs_share"] < 0.37,
    ),
    Sentence(
        "The hind thigh (the hip) is the strongest joint on both counts, with a 240 N·m/rad spring and an 85 N·m "
        "motor, and the feet are the weakest. Damping is always 2.5 % of the stiffness",
        lambda n: (
            n["ch02_strongest_spring"] == n["ch02_strongest_motor"] == "lh_thigh"
            and (n["ch02_thigh_k"], n["ch02_thigh_gear"]) == (240.0, 85.0)
            and all(j.endswith("_foot") for j in n["ch02_weakest"])
            and n["ch02_damping_per_stiffness"] == [0.025]
        ),
    ),
    Sentence(
        "The right legs repeat the left legs' numbers",
        lambda n: n["ch02_right_repeats_left"],
    ),
    Sentence(
        "every body geom has `conaffinity` 0 while only the floor has 1",
        lambda n: n["ch02_robot_geoms_inert"] and n["ch02_floor_conaffinity"] == 1,
    ),
    Sentence(
        "the hind feet backwards and the fore feet forwards",
        lambda n: n["ch02_hind_feet_back"] and n["ch02_fore_feet_forward"],
    ),
    Sentence(
        "The body comes to rest on all four feet",
        lambda n: n["ch02_settled_on_four_feet"],
    ),
    Sentence(
        "is clearly underdamped (damping ratios {glue:text}`ch02_zeta_min:.2f` to {glue:text}`ch02_zeta_max:.2f`): "
        "a plucked leg swings back through its rest angle",
        lambda n: n["ch02_zeta_max"] < 0.5,
    ),
    Sentence(
        "the motion is much more strongly damped",
        lambda n: n["ch02_thigh_zeta_standing"] > 1.5 * n["ch02_thigh_zeta_held"],
    ),
    Sentence(
        "That is what resonance buys: amplitude for a given torque",
        lambda n: n["ch02_gain_fn_min"] > 1 > n["ch02_gain_2fn_max"],
    ),
    Sentence(
        "It does not buy a cheaper swing, at least not in this body",
        lambda n: n["ch02_cost_res"] > n["ch02_cost_slow"] > n["ch02_thigh_k"],
    ),
    Sentence(
        "The damper outweighs what the spring saves",
        lambda n: n["ch02_two_pi_zeta"] > 1,
    ),
    Sentence(
        "only the damping differs between the three conditions; the stiffness is the same in all of them",
        lambda n: n["ch02_conditions_same_stiffness"],
    ),
    Sentence(
        '"Minimum spring effect" is therefore *more* damping (up to ζ = {glue:text}`ch02_zeta_min_effect_max:.2f` '
        'at the hind foot), and "maximum spring effect" *less* (down to ζ = '
        "{glue:text}`ch02_zeta_max_effect_min:.2f` at the fore foot)",
        lambda n: (
            n["ch02_min_effect_more_damped"]
            and n["ch02_zeta_min_effect_max_joint"] == "lh_foot"
            and n["ch02_zeta_max_effect_min_joint"] == "lf_foot"
        ),
    ),
    Sentence(
        "half the stiffness lowers the resting torso",
        lambda n: n["ch02_soft_drop_cm"] > 0 and n["ch02_stiff_rise_cm"] > 0 and n["ch02_heavy_drop_cm"] > 0,
    ),
    Sentence(
        "Damping does not change where the body rests",
        lambda n: n["ch02_damping_shift_cm"] < 1,
    ),
    Sentence(
        "The fore foot (damping 0.5 N·m·s/rad) is the least damped",
        lambda n: n["ch02_ex_least_damped_max"] == "lf_foot" and n["ch02_max_effect_fore_foot_damping"] == 0.5,
    ),
    Sentence(
        "For this load the standing body behaves roughly like a linear spring",
        lambda n: abs(n["ch02_ex_sag_ratio"] - n["ch02_ex_mass_ratio"]) < 0.15,
    ),
    Sentence(
        "With half that scale the thigh's swing costs {glue:text}`ch02_ex_soft_cost_res:.0f` J/rad² at resonance "
        "against {glue:text}`ch02_ex_soft_cost_slow:.0f` for a very slow one",
        lambda n: n["ch02_ex_soft_cost_res"] < n["ch02_ex_soft_cost_slow"],
    ),
)
