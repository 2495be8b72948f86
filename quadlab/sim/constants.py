"""Constants of the simulated quadruped, defined once: names and orders of its joints, bodies
and feet, the physics and control time steps, and gravity.

The model file (``assets/planar_quadruped.xml``) must agree with the numbers here; the tests
check that it does.
"""

from __future__ import annotations

#: Gravitational acceleration (m/s^2), as in the model's ``<option gravity>``.
G = 9.81
#: Physics time step (s), as in the model's ``<option timestep>``.
PHYSICS_DT = 0.01
#: Physics steps per control step: the policy acts every ``FRAME_SKIP * PHYSICS_DT`` = 0.05 s.
FRAME_SKIP = 5

SIDES = ("l", "r")
LIMBS = ("h", "f")
SEGMENTS = ("thigh", "shin", "foot")
#: The 12 leg joints in actuator order: left hind, left fore, right hind, right fore.
JOINT_NAMES: tuple[str, ...] = tuple(
    f"{side}{limb}_{seg}" for side in SIDES for limb in LIMBS for seg in SEGMENTS
)
#: The six joint kinds, shared by the left and right copy ("hind_thigh" -> lh_thigh, rh_thigh).
JOINT_KINDS: tuple[str, ...] = tuple(
    f"{'hind' if limb == 'h' else 'fore'}_{seg}" for limb in LIMBS for seg in SEGMENTS
)
#: Feet in gait-diagram order.
FEET: tuple[str, ...] = ("LF", "RF", "LH", "RH")
BODY_NAMES: tuple[str, ...] = ("torso",) + tuple(f"{s}{l}_{g}" for s in SIDES for l in LIMBS for g in SEGMENTS)
