"""Hand-made controllers: baselines that need no learning.

A learned policy is only impressive next to something simpler. The controllers here are
*open loop*: they ignore the observation and play a fixed rhythm on the motors, reading
the time from the environment's simulation clock (``env.unwrapped.data.time``, which
``reset`` sets back to zero), so one policy object serves any number of episodes.

:data:`RHYTHMS` holds two rhythms that move the body forward, one for the ``"gallop"`` and
one for the ``"trot"`` gait mapping, both driven at a frequency inside the band of the
joints' natural frequencies (about 3.3-5.3 Hz, :func:`quadlab.sim.model.joint_table`).
"""

from __future__ import annotations

import math

import numpy as np

from quadlab.measure.rollout import Policy
from quadlab.util.validate import finite_number

#: Open-loop rhythms for the 6-D gait mappings, keyed by gait name. ``phase`` is in cycles
#: for the left hind thigh, shin, foot, left fore thigh, shin, foot. They were found by a
#: small random search (120 phase patterns at 2-4 Hz, then 60 local perturbations, each
#: scored by the distance covered in 10 s from reset seed 0); they are reasonable, not
#: optimal.
RHYTHMS: dict[str, dict[str, object]] = {
    "gallop": {"frequency_hz": 4.0, "amplitude": 1.0, "phase": (0.0, 0.41, 0.0, 0.49, 0.48, 0.57)},
    "trot": {"frequency_hz": 3.0, "amplitude": 1.0, "phase": (0.0, 0.41, 0.14, 0.05, 0.70, 0.86)},
}


def _per_action(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    try:
        arr = np.broadcast_to(arr, shape).copy()
    except ValueError:
        raise ValueError(
            f"{name} must be a number or {shape[0]} numbers (one per action), got shape {arr.shape}"
        ) from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def sine_policy(env, frequency_hz: float, amplitude=1.0, phase=0.0, offset=0.0) -> Policy:
    """An open-loop sine rhythm on every action dimension::

        a_i(t) = clip(offset_i + amplitude_i * sin(2 pi (f t + phase_i)), -1, 1)

    with ``t`` the simulation time at the start of the control step (s) and ``phase`` in
    cycles (0.5 is half a period). ``amplitude``, ``phase`` and ``offset`` are one number
    for all dimensions or one per action dimension (6 for the gallop and trot mappings,
    12 for ``gait="none"``). The observation is ignored.

    Example: ``sine_policy(env, **RHYTHMS["gallop"])`` for an env made with
    ``gait="gallop"``.
    """
    frequency_hz = finite_number("frequency_hz", frequency_hz, minimum=0)
    shape = env.action_space.shape
    amp = _per_action("amplitude", amplitude, shape)
    if np.any(amp < 0):
        raise ValueError(f"amplitude must be >= 0, got {amp.tolist()}")
    ph = _per_action("phase", phase, shape)
    off = _per_action("offset", offset, shape)
    base = env.unwrapped
    two_pi = 2.0 * math.pi

    def policy(obs: np.ndarray) -> np.ndarray:
        t = base.data.time
        return np.clip(off + amp * np.sin(two_pi * (frequency_hz * t + ph)), -1.0, 1.0)

    return policy
