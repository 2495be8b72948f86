"""The simulated body and task, the small core of the library.

============================  =================================================================
module                        what it holds
============================  =================================================================
:mod:`.constants`             names and orders of joints, bodies and feet; time steps; gravity
:mod:`.model`                 the MJCF body and its variations through ``mujoco.MjSpec``
:mod:`.gaits`                 gait mode specification: one linear map with an optional delay
:mod:`.env`                   the Gymnasium environment ``quadlab/PlanarQuadruped-v0``
============================  =================================================================

Nothing here imports from the layers above (measure, runs, analysis, studies).
"""

from quadlab.sim.env import ENV_ID, OBSERVATION_LAYOUT, PlanarQuadrupedEnv, register_envs
from quadlab.sim.gaits import GAITS, GaitMap, make_gait
from quadlab.sim.model import SPRING_CONDITIONS, build_model

__all__ = [
    "ENV_ID",
    "GAITS",
    "OBSERVATION_LAYOUT",
    "SPRING_CONDITIONS",
    "GaitMap",
    "PlanarQuadrupedEnv",
    "build_model",
    "make_gait",
    "register_envs",
]
