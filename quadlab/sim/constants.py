"""Constants of the simulated quadruped, defined once: names and orders of its joints, bodies
and feet, the physics and control time steps, gravity, and the speeds beyond which a state is
a numerical blow-up rather than motion.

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
#: Largest ``frame_skip`` accepted: a control step of 1 s already spans several strides (and
#: the per-step contact arrays grow with it; 1e9 would not fit in memory).
MAX_FRAME_SKIP = 100

SIDES = ("l", "r")
LIMBS = ("h", "f")
SEGMENTS = ("thigh", "shin", "foot")
#: The 12 leg joints in actuator order: left hind, left fore, right hind, right fore.
JOINT_NAMES: tuple[str, ...] = tuple(f"{side}{limb}_{seg}" for side in SIDES for limb in LIMBS for seg in SEGMENTS)
#: The six joint kinds, shared by the left and right copy ("hind_thigh" -> lh_thigh, rh_thigh).
JOINT_KINDS: tuple[str, ...] = tuple(f"{'hind' if limb == 'h' else 'fore'}_{seg}" for limb in LIMBS for seg in SEGMENTS)
#: Feet in gait-diagram order.
FEET: tuple[str, ...] = ("LF", "RF", "LH", "RH")
BODY_NAMES: tuple[str, ...] = ("torso",) + tuple(f"{s}{l}_{g}" for s in SIDES for l in LIMBS for g in SEGMENTS)

# Speeds no motion of this body can reach, only a numerical blow-up (the environment then ends
# the episode as unstable). A joint holds at most its motor's work over the joint's range plus
# its spring's energy at the far limit: 266 J for the hind thigh (85 N·m x 1.57 rad +
# 240/2 N·m/rad x 1.05^2), which would spin the smallest inertia a leg joint has (its 0.1 kg·m^2
# armature) at 73 rad/s. All twelve joints' energy plus a fall from the starting height (2060 J)
# would move the whole 52 kg body at 8.9 m/s. Measured: trained policies reach 4.7 m/s and
# 15 rad/s, random ones 2.5 m/s and 47 rad/s (with no joint damping at all), while blow-ups run
# to thousands. The bounds sit 4x and 3x above the estimates, beyond any real motion.
#: Largest torso speed (m/s), forward or vertical: also a cheetah's top speed.
MAX_TORSO_SPEED = 30.0
#: Largest angular speed (rad/s) of the torso's pitch and of each leg joint.
MAX_ANGULAR_SPEED = 300.0

# Bounds of the reward's settings. Beyond them nothing more can be learned, and values near the
# float limit (1e300) overflow the reward and then the learner ("action contains NaN").
#: Largest target speed (m/s): the torso cannot go faster (a faster torso is a blow-up).
MAX_TARGET_SPEED = MAX_TORSO_SPEED
#: Largest energy weight: at 100 the energy term (up to 1200 per step) outweighs the largest
#: speed error (60 per step) twenty times over, so the task is only to stand still.
MAX_ENERGY_WEIGHT = 100.0
