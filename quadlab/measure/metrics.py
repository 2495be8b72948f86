"""What the paper measures, and what a biomechanist would measure, from a rollout.

========================  ==================================================  ========
metric                    definition                                          unit
========================  ==================================================  ========
distance                  sum_t v(t) dt (paper Eq. 2)                         m
tracking_score            sum_t (v_target - abs(v(t) - v_target)): the        m/s·step
                          released plotting code's "performance"
energy_index              sum_t sum_i u_i(t)^2 (paper Eq. 3)                  --
torque_squared            sum_t sum_i (gear_i u_i)^2 dt                       N²m²s
abs_work                  sum_t sum_i abs(P_i(t)) dt,                         J
                          P = torque x joint speed
positive_work             sum_t sum_i max(P_i(t), 0) dt                       J
energy_per_metre          positive_work / distance                            J/m
cost_of_transport         positive_work / (m g distance)                      --
mean_speed                distance / (T dt)                                   m/s
return                    sum_t reward(t) (paper Eq. 1)                       --
========================  ==================================================  ========

Joint power uses the mean joint speed over each control step (the angle change divided by
dt), so the work over a step is exact while the motor torque is constant and the joint does
not reverse within the 0.05 s step.

**At the physics rate** (:func:`physics_rate_energy`, the analysis plan's amendment of
2026-12-19, rule 4) the same sums run over the physics steps of ``h = dt / frame_skip``
(0.01 s): positive work ``sum_t sum_k sum_i max(P_ik(t), 0) h`` with ``P_ik(t)`` the torque
times the angle change over physics step ``k`` divided by ``h`` (the environment's
``info["joint_power_substeps"]``). The torque is constant over a control step, so the mean of
the five ``P_ik(t)`` is ``P_i(t)``, and since ``sum_k max(x_k, 0) >= max(sum_k x_k, 0)``, the
control-rate positive work is never above the physics-rate one; it is below it by the work
of the joints that reverse within a control step.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
import pandas as pd

from quadlab.measure.gait_analysis import analyze_gait, rollout_contacts
from quadlab.measure.rollout import Rollout, run_episode
from quadlab.sim.constants import G
from quadlab.util.validate import integer

#: Metric names in the order of :func:`rollout_metrics`.
METRICS: tuple[str, ...] = (
    "distance",
    "tracking_score",
    "energy_index",
    "torque_squared",
    "abs_work",
    "positive_work",
    "energy_per_metre",
    "cost_of_transport",
    "mean_speed",
    "return",
    "steps",
)


def distance(r: Rollout) -> float:
    return float(np.sum(r.velocity) * r.dt)


def tracking_score(r: Rollout) -> float:
    return float(np.sum(r.target_speed - np.abs(r.velocity - r.target_speed)))


def energy_index(r: Rollout) -> float:
    return float(np.sum(np.square(r.ctrl)))


def torque_squared(r: Rollout) -> float:
    return float(np.sum(np.square(r.torque)) * r.dt)


def abs_work(r: Rollout) -> float:
    return float(np.sum(np.abs(r.joint_power)) * r.dt)


def positive_work(r: Rollout) -> float:
    return float(np.sum(np.clip(r.joint_power, 0.0, None)) * r.dt)


def substep_power(r: Rollout) -> np.ndarray:
    """The rollout's joint power at every physics step, ``(T, frame_skip, 12)`` W
    (``Rollout.joint_power_substeps``), checked against its control-rate power: the mean over
    the physics steps of a control step is that step's ``joint_power`` (the torque is constant
    over a control step), to the float16 precision a saved ``joint_power`` has.

    Raises ValueError for a rollout without it (one loaded from a file, or recorded with
    ``env.substep_contacts`` off), of the wrong shape, or disagreeing with ``joint_power``.
    """
    sub = r.joint_power_substeps
    if sub is None:
        raise ValueError(
            "the rollout holds no physics-rate joint power (joint_power_substeps is None: loaded from a file, "
            "or recorded with env.substep_contacts off); replay the episode "
            "(quadlab.analysis.claims.replay_physics_energy)"
        )
    sub = np.asarray(sub, dtype=np.float64)
    power = np.asarray(r.joint_power, dtype=np.float64)
    if sub.ndim != 3 or sub.shape[0] != r.steps or sub.shape[1] < 1 or sub.shape[2:] != power.shape[1:]:
        raise ValueError(
            f"joint_power_substeps must have shape (T, frame_skip, {power.shape[1] if power.ndim == 2 else 12}) "
            f"with T = {r.steps} control steps, got {sub.shape}"
        )
    # float16 keeps 11 significant bits: a saved joint_power is within 2^-11 of its value. The
    # last step of a diverged episode is left out: the environment resets the state before it
    # reports that step's control-rate power.
    checked = slice(0, r.steps - 1) if r.unstable else slice(None)
    if not np.allclose(sub[checked].mean(axis=1), power[checked], rtol=2.0**-10, atol=1e-6):
        raise ValueError(
            "joint_power_substeps disagrees with joint_power: the mean over the physics steps of a "
            "control step must be the control step's power"
        )
    return sub


def physics_rate_energy(r: Rollout) -> dict[str, float]:
    """Positive work, absolute work, energy per metre and cost of transport of one rollout
    summed over the physics steps (:func:`substep_power`) rather than the control steps.

    Keys as in :func:`rollout_metrics` (``positive_work``, ``abs_work``, ``energy_per_metre``,
    ``cost_of_transport``) and ``distance`` (the same in both). ``positive_work`` is
    ``sum_t sum_k sum_i max(P_ik(t), 0) h`` with ``h = dt / frame_skip``: never below the
    control-rate value, and above it by the work of joints that reverse within a control step.
    Raises ValueError for a rollout without physics-rate power.
    """
    sub = substep_power(r)
    h = r.dt / sub.shape[1]
    d = distance(r)
    pw = float(np.sum(np.clip(sub, 0.0, None)) * h)
    return {
        "distance": d,
        "positive_work": pw,
        "abs_work": float(np.sum(np.abs(sub)) * h),
        "energy_per_metre": pw / d if d > 0 else math.nan,
        "cost_of_transport": cost_of_transport(pw, r.mass, d),
    }


def cost_of_transport(work: float, mass: float, dist: float) -> float:
    """Dimensionless cost of transport ``work / (m g d)``; NaN when the body did not move
    forward (a cost per distance is meaningless then)."""
    return work / (mass * G * dist) if dist > 0 else math.nan


def rollout_metrics(r: Rollout) -> dict[str, float]:
    """Every metric of the module table for one rollout."""
    d = distance(r)
    pw = positive_work(r)
    return {
        "distance": d,
        "tracking_score": tracking_score(r),
        "energy_index": energy_index(r),
        "torque_squared": torque_squared(r),
        "abs_work": abs_work(r),
        "positive_work": pw,
        "energy_per_metre": pw / d if d > 0 else math.nan,
        "cost_of_transport": cost_of_transport(pw, r.mass, d),
        "mean_speed": d / (r.steps * r.dt) if r.steps else math.nan,
        "return": float(np.sum(r.reward)),
        "steps": r.steps,
    }


@lru_cache(maxsize=1)
def _default_hip_height() -> float:
    from quadlab.measure.body import standing_hip_height

    return standing_hip_height()


def episode_record(r: Rollout, hip_height: float | None = None) -> dict[str, Any]:
    """Metrics plus gait analysis of one rollout, as one flat row.

    The gait is analysed from the contacts at the physics rate (0.01 s) when the rollout
    holds them, else at the control rate (:func:`~quadlab.measure.gait_analysis.rollout_contacts`);
    ``contact_rate`` says which ("physics" or "control"). The Froude number's ``hip_height``
    (m) defaults to the standing hip height of the default body
    (:func:`quadlab.measure.body.standing_hip_height`), the ``h`` the chapters and the
    energy-speed curves use; pass the body's own for a heavier torso or other springs.
    """
    row: dict[str, Any] = rollout_metrics(r)
    hip_height = _default_hip_height() if hip_height is None else hip_height
    contacts, contact_dt, rate = rollout_contacts(r)
    gait = analyze_gait(contacts, contact_dt, speed=row["mean_speed"], hip_height=hip_height)
    row.update(gait.as_dict())
    row["contact_rate"] = rate
    row["unstable"] = r.unstable
    return row


def evaluate(
    policy: Any, env, episodes: int = 3, seed: int = 0, return_rollouts: bool = False
) -> pd.DataFrame | tuple[pd.DataFrame, list[Rollout]]:
    """Run ``episodes`` deterministic episodes (seeds ``seed``, ``seed + 1``, ...) and return
    one tidy row per episode: the metrics, the gait summary, and the episode's seed.

    ``policy`` is anything with SB3's ``predict`` or a plain callable ``obs -> action``.
    """
    integer("episodes", episodes)
    integer("seed", seed, minimum=0)
    rows, rollouts = [], []
    for k in range(episodes):
        r, _ = run_episode(policy, env, seed=seed + k)
        rows.append({"episode": k, "seed": seed + k, **episode_record(r)})
        rollouts.append(r)
    frame = pd.DataFrame(rows)
    return (frame, rollouts) if return_rollouts else frame
