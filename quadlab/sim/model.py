"""The planar quadruped model and its variations.

The MJCF file ``assets/planar_quadruped.xml`` holds the default body. Every variation the
book studies (the paper's three joint-spring conditions, stiffness and damping scales,
per-joint values, body masses) is applied here through :class:`mujoco.MjSpec`, so no XML
is ever edited by hand.

Joint and actuator order (the reference's): left hind thigh, shin, foot; left fore thigh,
shin, foot; then the same six on the right. Foot order for contacts: LF, RF, LH, RH (the
order of gait diagrams).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from importlib import resources
from typing import Any

import mujoco
import numpy as np

from quadlab.sim.constants import BODY_NAMES, FEET, JOINT_KINDS, JOINT_NAMES, LIMBS, SEGMENTS, SIDES
from quadlab.util.validate import finite_number

__all__ = [
    "BODY_NAMES",
    "FEET",
    "JOINT_KINDS",
    "JOINT_NAMES",
    "JOINT_PROPERTIES",
    "LIMBS",
    "MAX_DAMPING_SCALE",
    "MAX_STIFFNESS_SCALE",
    "SEGMENTS",
    "SIDES",
    "SPRING_CONDITIONS",
    "build_model",
    "joint_table",
    "model_spec",
    "total_mass",
]

MODEL_FILE = "planar_quadruped.xml"

#: Damping (N·m·s/rad) per joint kind for the paper's joint-spring conditions, as in the
#: authors' released models. Stiffness is the same in all three (the paper's text says both
#: were changed; the released files change only damping).
SPRING_CONDITIONS: dict[str, dict[str, float]] = {
    "default": {
        "hind_thigh": 6.0,
        "hind_shin": 4.5,
        "hind_foot": 3.0,
        "fore_thigh": 4.5,
        "fore_shin": 3.0,
        "fore_foot": 1.5,
    },
    "min": {
        "hind_thigh": 7.5,
        "hind_shin": 6.0,
        "hind_foot": 4.5,
        "fore_thigh": 6.0,
        "fore_shin": 4.5,
        "fore_foot": 3.0,
    },
    "max": {
        "hind_thigh": 4.5,
        "hind_shin": 3.0,
        "hind_foot": 1.5,
        "fore_thigh": 3.5,
        "fore_shin": 2.0,
        "fore_foot": 0.5,
    },
}
JOINT_PROPERTIES = ("stiffness", "damping", "armature")

# The scales the 0.01 s integrator handles, measured with random and zero policies (gaits none
# and gallop, 1000 steps, torso and joint speeds against scale 1's 1.6 m/s and 15 rad/s).
# Stiffness is explicit in the integrator: it blows up from 38 (the foot spring's omega x dt
# passes 2 at 36); 10 keeps six steps per period of the fastest spring. Damping is implicit and
# never trips MuJoCo's checks, but from 5000 the locked legs make the torso pitch and bounce
# ever faster (pitch rate 2.9 rad/s at 3000, 9.5 at 1e4, 94 at 1e5; 2e4 m/s at 1e6); up to
# 3000 all is as at 100, so 1000 leaves a margin of three.
#: Largest ``stiffness_scale`` accepted.
MAX_STIFFNESS_SCALE = 10.0
#: Largest ``damping_scale`` accepted.
MAX_DAMPING_SCALE = 1000.0


def _kind_of(joint: str) -> str:
    return f"{'hind' if joint[1] == 'h' else 'fore'}_{joint.split('_')[1]}"


def _joints_for(key: str) -> list[str]:
    """Resolve a per-joint override key: a joint name, a joint kind, or 'all'."""
    if key in JOINT_NAMES:
        return [key]
    if key in JOINT_KINDS:
        return [j for j in JOINT_NAMES if _kind_of(j) == key]
    if key == "all":
        return list(JOINT_NAMES)
    raise ValueError(f"unknown joint {key!r}; allowed: 'all', one of {list(JOINT_KINDS)} or {list(JOINT_NAMES)}")


def model_spec(
    springs: str = "default",
    stiffness_scale: float = 1.0,
    damping_scale: float = 1.0,
    joints: Mapping[str, Mapping[str, float]] | None = None,
    body_masses: Mapping[str, float] | None = None,
) -> mujoco.MjSpec:
    """Return an editable :class:`mujoco.MjSpec` of the quadruped with variations applied.

    :param springs: joint-spring condition, ``"min"``, ``"default"`` or ``"max"`` (the damping
        sets of the authors' released models; see :data:`SPRING_CONDITIONS`).
    :param stiffness_scale: factor on every leg joint's stiffness, applied after ``springs``;
        in ``[0, MAX_STIFFNESS_SCALE]`` (10), where the integrator is stable.
    :param damping_scale: factor on every leg joint's damping, applied after ``springs``; in
        ``[0, MAX_DAMPING_SCALE]`` (1000), where the motion stays physical.
    :param joints: per-joint values that replace the above, keyed by a joint name
        (``"lh_thigh"``), a joint kind for both sides (``"hind_thigh"``) or ``"all"``;
        each value maps ``"stiffness"``, ``"damping"`` or ``"armature"`` to a number
        (at least 0; stiffness at most ``MAX_STIFFNESS_SCALE`` times the joint's released
        stiffness, damping at most ``MAX_DAMPING_SCALE`` times its default damping).
    :param body_masses: new total mass in kg for named bodies (``"torso"`` includes head, tail
        and ears, scaled together; a leg segment such as ``"lh_thigh"``).
    """
    if springs not in SPRING_CONDITIONS:
        raise ValueError(f"unknown spring condition {springs!r}; allowed: {sorted(SPRING_CONDITIONS)}")
    stiffness_scale = _scale("stiffness_scale", stiffness_scale, MAX_STIFFNESS_SCALE)
    damping_scale = _scale("damping_scale", damping_scale, MAX_DAMPING_SCALE)
    xml = resources.files("quadlab.sim.assets").joinpath(MODEL_FILE).read_text()
    spec = mujoco.MjSpec.from_string(xml)

    damping = SPRING_CONDITIONS[springs]
    for name in JOINT_NAMES:
        joint = spec.joint(name)
        joint.stiffness = _poly(joint.stiffness[0] * stiffness_scale)
        joint.damping = _poly(damping[_kind_of(name)] * damping_scale)

    reference = mujoco.MjSpec.from_string(xml)  # the released values, for the per-joint bounds
    for key, values in _mapping("joints", joints, "joint -> {property: value}").items():
        if not isinstance(values, Mapping):
            raise ValueError(
                f"joints[{key!r}] must be a mapping of property to value "
                f"(e.g. {{'damping': 3.0}}; properties {list(JOINT_PROPERTIES)}), got {values!r}"
            )
        for name in _joints_for(key):
            joint = spec.joint(name)
            for prop, value in values.items():
                if prop not in JOINT_PROPERTIES:
                    raise ValueError(f"unknown joint property {prop!r} for {key!r}; allowed: {list(JOINT_PROPERTIES)}")
                value = finite_number(f"{prop} of {key}", value, minimum=0)
                if prop != "armature":  # the bounds of the scales, per joint (see their comment)
                    base = (
                        float(reference.joint(name).stiffness[0])
                        if prop == "stiffness"
                        else SPRING_CONDITIONS["default"][_kind_of(name)]
                    )
                    factor = MAX_STIFFNESS_SCALE if prop == "stiffness" else MAX_DAMPING_SCALE
                    if value > factor * base:
                        raise ValueError(
                            f"{prop} of {name} (from {key!r}) must be at most {factor * base:g} "
                            f"({factor:g} x its released {base:g}, the range the 0.01 s integrator "
                            f"handles); got {value!r}"
                        )
                setattr(joint, prop, value if prop == "armature" else _poly(value))

    for body_name, mass in _mapping("body_masses", body_masses, "body name -> mass in kg").items():
        if body_name not in BODY_NAMES:
            raise ValueError(f"unknown body {body_name!r}; allowed: {list(BODY_NAMES)}")
        mass = finite_number(f"mass of {body_name}", mass, above=0)
        body = spec.body(body_name)
        geoms = [g for g in body.geoms]
        total = sum(g.mass for g in geoms)
        for g in geoms:
            g.mass = g.mass * mass / total
    return spec


def _mapping(name: str, value: Any, shape: str) -> Mapping:
    """``value`` (None: empty) if it is a mapping; a list or a number is refused with its name."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a mapping ({shape}) or None, got {value!r}")
    return value


def _scale(name: str, value: Any, maximum: float) -> float:
    number = finite_number(name, value, minimum=0)
    if number > maximum:  # the shared wording, now with the upper bound
        finite_number(name, value, minimum=0, maximum=maximum)
    return number


def _poly(value: float) -> np.ndarray:
    # MuJoCo 4 stores joint stiffness and damping as polynomial coefficients; we use the
    # linear term only.
    return np.array([value, 0.0, 0.0])


def build_model(**kwargs) -> mujoco.MjModel:
    """Compile the quadruped (see :func:`model_spec` for the keyword arguments)."""
    return model_spec(**kwargs).compile()


def total_mass(model: mujoco.MjModel) -> float:
    """Total mass of the robot in kg."""
    return float(np.sum(model.body_mass))


def joint_table(model: mujoco.MjModel) -> list[dict[str, Any]]:
    """One row per leg joint: range, stiffness, damping, armature, gear, and the
    linearised natural frequency and damping ratio of the joint alone (its child
    segments' inertia about the joint axis at the spring's rest angle, body fixed)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rows = []
    for i, name in enumerate(JOINT_NAMES):
        jid = model.joint(name).id
        dof = model.jnt_dofadr[jid]
        # Effective inertia about the joint: diagonal of the joint-space mass matrix
        # (includes armature), which for a fixed torso is the subtree's inertia.
        inertia = _dof_inertia(model, data, dof)
        k = float(model.jnt_stiffness[jid])
        c = float(model.dof_damping[dof])
        omega = math.sqrt(k / inertia) if k > 0 else 0.0
        rows.append(
            {
                "joint": name,
                "range_lo": float(model.jnt_range[jid][0]),
                "range_hi": float(model.jnt_range[jid][1]),
                "stiffness": k,
                "damping": c,
                "armature": float(model.dof_armature[dof]),
                "gear": float(model.actuator_gear[i][0]),
                "inertia": inertia,
                "natural_frequency_hz": omega / (2 * math.pi),
                "damping_ratio": c / (2 * math.sqrt(k * inertia)) if k > 0 else float("inf"),
                "max_static_deflection": float(model.actuator_gear[i][0]) / k if k > 0 else float("inf"),
            }
        )
    return rows


def _dof_inertia(model: mujoco.MjModel, data: mujoco.MjData, dof: int) -> float:
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    return float(full[dof, dof])
