"""What the body itself measures, without a policy: the standing hip height.

The Froude number ``v^2 / (g h)`` (Alexander & Jayes 1983, J. Zool. 201:135) needs one
length ``h`` per body, the height of the hips of the animal standing still. For this robot
the legs are springs, so the standing height is not the height of the straight legs in the
model file: :func:`standing_hip_height` lets the unpowered body settle on its springs from
the model's start pose and reads the height of the four hip joints. It lives in this layer
so that the analysis (the energy-speed curves) and the chapters' studies use the same
number; :mod:`quadlab.studies.energetics` re-exports it.

Other heights one could take give other numbers, and are not ``h``: the hips in the model's
start pose, before any load, are at 0.70 m above a floor the feet do not touch; with every
joint at its spring's rest angle the hips stand 0.59 (fore) to 0.62 m (hind) above the lowest
foot; after 3 s of settling they are at 0.485 m and still sinking (8 mm in the next second);
after the default 6 s they are at 0.473 m, within 1 mm of their final height (0.4725 m).
"""

from __future__ import annotations

import mujoco
import numpy as np

from quadlab.sim.model import build_model
from quadlab.util.validate import finite_number

#: Seconds the unpowered body settles before its hip height is read.
SETTLE_SECONDS = 6.0
#: The four hip joints (thigh hinges), left and right, hind and fore.
HIP_JOINTS = tuple(f"{side}{limb}_thigh" for side in "lr" for limb in "hf")


def standing_hip_height(duration: float = SETTLE_SECONDS, **model_kwargs) -> float:
    """Mean height (m) of the four hip joints after the unpowered body has settled on its
    springs for ``duration`` s from the model's start pose (torso at 0.7 m, joints at their
    springs' rest angles, no velocity, no noise): the ``h`` of the Froude number.

    ``model_kwargs`` are those of :func:`quadlab.sim.model.model_spec` (a heavier torso
    sinks further). Deterministic; the same state as the end of
    :func:`quadlab.studies.passive.drop_test` of the same ``duration``.
    """
    duration = finite_number("duration", duration, above=0)
    model = build_model(**model_kwargs)
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    for _ in range(int(round(duration / model.opt.timestep))):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)  # the joint anchors of the final state
    return float(np.mean([data.joint(name).xanchor[2] for name in HIP_JOINTS]))


__all__ = ["HIP_JOINTS", "SETTLE_SECONDS", "standing_hip_height"]
