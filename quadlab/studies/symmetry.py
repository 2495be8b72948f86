"""Left and right in a planar body: what the gait maps do to the two sides.

:func:`left_right_record` records the left joints and their right partners step by step
(:class:`LeftRightRecord`: does a copy of the torques make the right legs repeat the left
ones?). :func:`hind_swap_action_map` and :func:`hind_swap_twin` relabel the hind legs left
<-> right and run the twin beside the original: in a planar body that MuJoCo treats alike
on both sides, a trot and a pace are the same motion under another name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadlab.sim.gaits import GaitMap, resolve_gait
from quadlab.sim.model import FEET


def _qpos_index(model, joint: str) -> int:
    return int(model.jnt_qposadr[model.joint(joint).id])


def _qvel_index(model, joint: str) -> int:
    return int(model.jnt_dofadr[model.joint(joint).id])


_SIDE_JOINTS = [f"{limb}_{seg}" for limb in ("h", "f") for seg in ("thigh", "shin", "foot")]


@dataclass
class LeftRightRecord:
    """Joint angles (rad) of the six left joints and their six right partners at every
    control step, the starting state included: ``time`` (T,), ``left`` and ``right`` (T, 6),
    columns hind thigh, shin, foot, fore thigh, shin, foot."""

    time: np.ndarray
    left: np.ndarray
    right: np.ndarray
    joints: tuple[str, ...] = tuple(_SIDE_JOINTS)

    @property
    def copy_error(self) -> np.ndarray:
        """max over the six pairs of ``|q_left - q_right|``: 0 when the right legs replicate the
        left ones (what a copy of the torques, paper Eq. 4, aims at)."""
        return np.abs(self.left - self.right).max(axis=1)

    def time_below(self, threshold: float, error: str = "copy") -> float:
        """First time (s) from which ``copy_error`` (or ``mirror_error``) stays below
        ``threshold`` to the end of the record; NaN if it does not end below it."""
        if error not in ("copy", "mirror"):
            raise ValueError(f"error must be 'copy' or 'mirror', got {error!r}")
        values = self.copy_error if error == "copy" else self.mirror_error
        above = np.flatnonzero(values >= threshold)
        if above.size == 0:
            return float(self.time[0])
        if above[-1] == len(values) - 1:
            return math.nan
        return float(self.time[above[-1] + 1])

    @property
    def mirror_error(self) -> np.ndarray:
        """max over the six pairs of ``|q_left + q_right|``: 0 when the right legs are the left
        ones' mirror image (what a negation of the torques, Eq. 5, would aim at)."""
        return np.abs(self.left + self.right).max(axis=1)


def left_right_record(env, policy: Any, seed: int | None = 0, steps: int = 200) -> LeftRightRecord:
    """Run ``policy`` (a callable ``obs -> action`` or anything with ``predict``) in ``env`` for
    ``steps`` control steps from ``reset(seed=seed)`` and record the left and right joint
    angles. The reset noise makes left and right differ at the start."""
    from quadlab.measure.rollout import as_policy

    if not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    act = as_policy(policy)
    base = env.unwrapped
    left_idx = [_qpos_index(base.model, f"l{j}") for j in _SIDE_JOINTS]
    right_idx = [_qpos_index(base.model, f"r{j}") for j in _SIDE_JOINTS]
    obs, _ = env.reset(seed=seed)
    time, left, right = [], [], []

    def record() -> None:
        time.append(base.data.time)
        left.append(base.data.qpos[left_idx].copy())
        right.append(base.data.qpos[right_idx].copy())

    record()
    for _ in range(int(steps)):
        obs, _, terminated, truncated, _ = env.step(act(obs))
        record()
        if terminated or truncated:
            break
    return LeftRightRecord(np.asarray(time), np.asarray(left), np.asarray(right))


# --------------------------------------------------------------------------- trot versus pace


#: Columns of a contact record (FEET order LF, RF, LH, RH) after relabelling the hind legs.
HIND_SWAP_FEET: tuple[int, ...] = tuple(FEET.index(f) for f in ("LF", "RF", "RH", "LH"))


def _hind_swap_controls() -> np.ndarray:
    """12 x 12 permutation of the controls that exchanges the left and right hind legs."""
    from quadlab.sim.model import JOINT_NAMES

    swapped = [name.replace("lh_", "@").replace("rh_", "lh_").replace("@", "rh_") for name in JOINT_NAMES]
    perm = np.zeros((len(JOINT_NAMES), len(JOINT_NAMES)))
    for i, name in enumerate(swapped):
        perm[i, JOINT_NAMES.index(name)] = 1.0
    return perm


def hind_swap_action_map(gait: str | GaitMap) -> np.ndarray:
    """The matrix ``S`` (action_dim x action_dim) with ``M @ S == P @ M``: the action ``S a``
    produces the controls of action ``a`` with the left and right hind legs exchanged
    (``M`` is the gait's map, ``P`` the exchange). For the trot map it negates the hind
    actions, for the gallop map it is the identity. Raises ValueError for a map with a
    delay or one under which no action can produce the exchanged controls."""
    g = resolve_gait(gait)
    if g.delayed is not None:
        raise ValueError(f"gait {g.name!r} has a delay; relabelling is defined here for delay-free maps only")
    m, p = g.now, _hind_swap_controls()
    s = np.linalg.pinv(m) @ p @ m
    whole = np.round(s)
    s = np.where(np.abs(s - whole) < 1e-9, whole, s) + 0.0  # exact 0, 1, -1 for the named maps
    if not np.allclose(m @ s, p @ m, atol=1e-9):
        raise ValueError(f"under gait {g.name!r} no action produces the hind-relabelled controls")
    return s


@dataclass
class TwinRun:
    """A run and its twin with the hind legs relabelled (see :func:`hind_swap_twin`).

    ``state_error`` (T,): max over all coordinates of the difference between the twin's
    state and the run's state with hind legs exchanged (0 means: the same motion).
    ``contacts`` and ``twin_contacts`` (T, 4): foot contacts in FEET order. ``dt``: control
    step (s). ``distance`` and ``twin_distance``: distance covered (m).
    """

    state_error: np.ndarray
    contacts: np.ndarray
    twin_contacts: np.ndarray
    dt: float
    distance: float
    twin_distance: float
    action_map: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))

    @property
    def relabelled_twin_contacts(self) -> np.ndarray:
        """The twin's contacts with its hind columns exchanged back: equals ``contacts``
        when the twin is the same motion."""
        return self.twin_contacts[:, list(HIND_SWAP_FEET)]


def hind_swap_twin(
    gait: str | GaitMap = "trot",
    policy: Callable[[Any], Any] | None = None,
    seed: int = 0,
    steps: int = 400,
    **env_kwargs: Any,
) -> TwinRun:
    """Simulate ``gait`` with ``policy`` and, next to it, a twin that starts from the same
    state with the left and right hind legs exchanged and is driven at every step by
    ``S @ action`` (:func:`hind_swap_action_map`). If MuJoCo treats the two hind legs alike,
    the twin is the same motion with the hind labels exchanged: a trot (LF with RH) in the
    run is a pace (LF with LH) in the twin.

    ``policy`` is a callable ``env -> (obs -> action)``; default: the gait's open-loop rhythm
    from :data:`quadlab.studies.controllers.RHYTHMS` (uniformly random actions for other gaits).
    """
    import mujoco

    from quadlab.measure.rollout import as_policy, random_policy
    from quadlab.sim.env import PlanarQuadrupedEnv
    from quadlab.studies.controllers import RHYTHMS, sine_policy

    env = PlanarQuadrupedEnv(gait=gait, **env_kwargs)
    twin = PlanarQuadrupedEnv(gait=gait, **env_kwargs)
    s = hind_swap_action_map(env.gait)
    if policy is not None:
        act = as_policy(policy(env))
    elif isinstance(gait, str) and gait in RHYTHMS:
        act = sine_policy(env, **RHYTHMS[gait])
    else:
        act = random_policy(env, seed)
    model = env.model
    qperm, vperm = np.arange(model.nq), np.arange(model.nv)
    for seg in ("thigh", "shin", "foot"):
        lq, rq = _qpos_index(model, f"lh_{seg}"), _qpos_index(model, f"rh_{seg}")
        lv, rv = _qvel_index(model, f"lh_{seg}"), _qvel_index(model, f"rh_{seg}")
        qperm[[lq, rq]], vperm[[lv, rv]] = [rq, lq], [rv, lv]
    obs, _ = env.reset(seed=seed)
    twin.reset(seed=seed)
    twin.data.qpos[:] = env.data.qpos[qperm]
    twin.data.qvel[:] = env.data.qvel[vperm]
    mujoco.mj_forward(twin.model, twin.data)
    x0, tx0 = env.data.qpos[0], twin.data.qpos[0]
    errors, contacts, twin_contacts = [], [], []
    for _ in range(int(steps)):
        a = np.asarray(act(obs), dtype=np.float64)
        obs, _, term, trunc, info = env.step(a)
        _, _, tterm, ttrunc, tinfo = twin.step(np.clip(s @ a, -1.0, 1.0))
        errors.append(float(np.max(np.abs(env.data.qpos[qperm] - twin.data.qpos))))
        contacts.append(info["foot_contact"])
        twin_contacts.append(tinfo["foot_contact"])
        if term or trunc or tterm or ttrunc:
            break
    return TwinRun(
        np.asarray(errors),
        np.asarray(contacts),
        np.asarray(twin_contacts),
        env.dt,
        float(env.data.qpos[0] - x0),
        float(twin.data.qpos[0] - tx0),
        s,
    )


__all__ = [
    "LeftRightRecord",
    "left_right_record",
    "HIND_SWAP_FEET",
    "hind_swap_action_map",
    "TwinRun",
    "hind_swap_twin",
]
