"""Run a policy for an episode and keep what the metrics and gait analysis need.

A *policy* is anything with Stable-Baselines3's ``predict(obs, deterministic=True)`` or a
plain callable ``obs -> action``.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

Policy = Callable[[np.ndarray], np.ndarray]


def as_policy(policy: Any, deterministic: bool = True) -> Policy:
    """Wrap an SB3 model/policy (anything with ``predict``) or a callable as ``obs -> action``."""
    if hasattr(policy, "predict"):
        return lambda obs: policy.predict(obs, deterministic=deterministic)[0]
    if callable(policy):
        return policy
    raise ValueError(f"policy must have a predict() method or be callable, got {type(policy).__name__}")


def zero_policy(env) -> Policy:
    """The policy that never pushes: all controls zero (the passive body)."""
    shape = env.action_space.shape
    return lambda obs: np.zeros(shape)


def random_policy(env, seed: int = 0) -> Policy:
    """Uniformly random actions, the way SAC explores before it has learnt anything."""
    rng = np.random.default_rng(seed)
    low, high = env.action_space.low, env.action_space.high
    return lambda obs: rng.uniform(low, high)


@dataclass
class Rollout:
    """One episode, step by step (``T`` control steps).

    Arrays: ``velocity`` (T,), ``x_position`` (T,), ``torso_height`` (T,), ``ctrl`` (T, 12)
    applied controls, ``torque`` (T, 12) N·m, ``joint_power`` (T, 12) W, ``foot_contact``
    (T, 4) bool in LF, RF, LH, RH order, ``foot_force`` (T, 4) N, ``reward`` (T,).
    At physics rate, ``foot_contact_substeps`` (T, frame_skip, 4) bool and
    ``foot_force_substeps`` (T, frame_skip, 4) N (row k of step t at ``(t + k / frame_skip) x
    dt`` after the start; ``None`` in rollouts recorded before quadlab 0.3, see
    :mod:`quadlab.analysis.replay`). Also ``dt``, ``target_speed``, ``energy_weight``,
    ``mass``, ``gear`` (12,) and ``unstable``.

    ``joint_power_substeps`` (T, frame_skip, 12) W is the joint power at every physics step
    (the environment's ``info["joint_power_substeps"]``), for the work at the physics rate
    (:func:`quadlab.measure.metrics.physics_rate_energy`). It lives in memory only:
    :meth:`to_arrays` leaves it out, so the rollout files keep their format, and a loaded
    rollout has ``None`` (a replay of the episode recovers it, see
    :func:`quadlab.analysis.claims.replay_physics_energy`).
    """

    velocity: np.ndarray
    x_position: np.ndarray
    torso_height: np.ndarray
    ctrl: np.ndarray
    torque: np.ndarray
    joint_power: np.ndarray
    foot_contact: np.ndarray
    foot_force: np.ndarray
    reward: np.ndarray
    dt: float
    target_speed: float
    energy_weight: float
    mass: float
    gear: np.ndarray
    unstable: bool = False
    foot_contact_substeps: np.ndarray | None = None
    foot_force_substeps: np.ndarray | None = None
    joint_power_substeps: np.ndarray | None = None

    @property
    def steps(self) -> int:
        return len(self.velocity)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The rollout as a few compact arrays (about 55 bytes per step).

        What can be recomputed is left out: positions are the running sum of velocity x dt,
        torques are gear x control and rewards follow from Eq. 1. Controls are stored as
        int8 (steps of 1/127), per-joint power and foot forces as float16.
        """
        arrays = {
            "x_start": np.float64(self.x_position[0] - self.velocity[0] * self.dt) if self.steps else np.float64(0.0),
            "velocity": self.velocity.astype(np.float32),
            "torso_height": self.torso_height.astype(np.float16),
            "ctrl_int8": np.round(np.clip(self.ctrl, -1, 1) * 127).astype(np.int8),
            "gear": np.asarray(self.gear, dtype=np.float64),
            "joint_power": self.joint_power.astype(np.float16),
            "foot_contact": self.foot_contact.astype(bool),
            "foot_force": self.foot_force.astype(np.float16),
            "scalars": np.array([self.dt, self.target_speed, self.energy_weight, self.mass, float(self.unstable)]),
        }
        if self.foot_contact_substeps is not None:
            arrays["foot_contact_substeps"] = np.asarray(self.foot_contact_substeps, dtype=bool)
        if self.foot_force_substeps is not None:
            arrays["foot_force_substeps"] = np.asarray(self.foot_force_substeps).astype(np.float16)
        return arrays

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> Rollout:
        dt, target, weight, mass, unstable = (float(x) for x in arrays["scalars"])
        velocity = np.asarray(arrays["velocity"], dtype=np.float64)
        ctrl = np.asarray(arrays["ctrl_int8"], dtype=np.float64) / 127.0
        gear = np.asarray(arrays["gear"], dtype=np.float64)
        return cls(
            velocity=velocity,
            x_position=float(arrays["x_start"]) + np.cumsum(velocity * dt),
            torso_height=np.asarray(arrays["torso_height"], dtype=np.float64),
            ctrl=ctrl,
            torque=ctrl * gear,
            joint_power=np.asarray(arrays["joint_power"], dtype=np.float64),
            foot_contact=np.asarray(arrays["foot_contact"], dtype=bool),
            foot_force=np.asarray(arrays["foot_force"], dtype=np.float64),
            reward=-np.abs(velocity - target) - weight * np.sum(ctrl**2, axis=1),
            dt=dt,
            target_speed=target,
            energy_weight=weight,
            mass=mass,
            gear=gear,
            unstable=bool(unstable),
            foot_contact_substeps=_optional(arrays, "foot_contact_substeps", bool),
            foot_force_substeps=_optional(arrays, "foot_force_substeps", np.float64),
        )


def _optional(arrays: dict[str, np.ndarray], name: str, dtype: Any) -> np.ndarray | None:
    return np.asarray(arrays[name], dtype=dtype) if name in arrays else None


def run_episode(
    policy: Any, env, seed: int | None = None, max_steps: int | None = None, render: bool = False
) -> tuple[Rollout, list[np.ndarray]]:
    """Roll ``policy`` out for one episode of ``env`` (a quadlab environment, wrapped or not).

    Returns the :class:`Rollout` and the rendered frames (empty unless ``render``; the env
    must then have ``render_mode="rgb_array"``). An environment with ``substep_contacts``
    turned off gives a rollout without physics-rate contacts and power (those fields are
    None).
    """
    act = as_policy(policy)
    base = env.unwrapped
    obs, _ = env.reset(seed=seed)
    torso = base.model.body("torso").id
    cols: dict[str, list] = {
        k: []
        for k in (
            "velocity",
            "x_position",
            "torso_height",
            "ctrl",
            "torque",
            "joint_power",
            "foot_contact",
            "foot_force",
            "foot_contact_substeps",
            "foot_force_substeps",
            "joint_power_substeps",
            "reward",
        )
    }
    frames: list[np.ndarray] = []
    if render:
        frames.append(env.render())
    unstable = False
    limit = max_steps if max_steps is not None else base.episode_steps
    substeps = getattr(base, "substep_contacts", True)  # else the rollout has no physics-rate contacts (None)
    for _ in range(limit):
        obs, reward, terminated, truncated, info = env.step(act(obs))
        cols["velocity"].append(info["x_velocity"])
        cols["x_position"].append(info["x_position"])
        cols["torso_height"].append(base.data.xpos[torso, 2])
        cols["ctrl"].append(base.data.ctrl.copy())
        cols["torque"].append(info["torque"])
        cols["joint_power"].append(info["joint_power"])
        cols["foot_contact"].append(info["foot_contact"])
        cols["foot_force"].append(info["foot_force"])
        if substeps:
            cols["foot_contact_substeps"].append(info["foot_contact_substeps"])
            cols["foot_force_substeps"].append(info["foot_force_substeps"])
            cols["joint_power_substeps"].append(info["joint_power_substeps"])
        cols["reward"].append(reward)
        if render:
            frames.append(env.render())
        if terminated or truncated:
            unstable = bool(info["unstable"])
            break
    arrays: dict[str, Any] = {k: np.asarray(v) for k, v in cols.items()}
    if not substeps:
        arrays["foot_contact_substeps"] = arrays["foot_force_substeps"] = arrays["joint_power_substeps"] = None
    rollout = Rollout(
        **arrays,
        dt=base.dt,
        target_speed=base.target_speed,
        energy_weight=base.energy_weight,
        mass=base.mass,
        gear=base.gear.copy(),
        unstable=unstable,
    )
    return rollout, frames


def save_rollouts(rollouts: list[Rollout], path: str | Path) -> None:
    """Save rollouts compactly (float16 for per-joint arrays) in one compressed ``.npz``,
    written to a temporary name and renamed so a crash never leaves half a file."""
    from quadlab.util.io import atomic_write_bytes

    arrays: dict[str, np.ndarray] = {"n": np.array(len(rollouts))}
    for i, r in enumerate(rollouts):
        for k, v in r.to_arrays().items():
            arrays[f"{i}/{k}"] = v
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]  # the stub mistakes **arrays for allow_pickle
    atomic_write_bytes(Path(path), buf.getvalue())


def load_rollouts(path: str | Path) -> list[Rollout]:
    """Load rollouts saved by :func:`save_rollouts`.

    A file that does not read as such (not a zip, cut short, missing arrays, arrays of the
    wrong shape: a checksum updated over a damaged file says nothing about its content)
    raises a one-line ``ValueError`` naming the file; a missing one ``FileNotFoundError``."""
    import zipfile
    import zlib

    try:
        with np.load(path, allow_pickle=False) as z:
            n = int(z["n"])
            names = {k.split("/", 1)[1] for k in z.files if "/" in k}
            return [Rollout.from_arrays({k: z[f"{i}/{k}"] for k in names}) for i in range(n)]
    except FileNotFoundError:
        raise
    except (OSError, EOFError, ValueError, KeyError, TypeError, IndexError, zipfile.BadZipFile, zlib.error) as err:
        text = str(err).strip().splitlines()
        why = f"{type(err).__name__}: {text[0]}" if text else type(err).__name__
        raise ValueError(f"{path} does not read as recorded rollouts ({why})") from None
