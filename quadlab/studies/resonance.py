"""Driven joints: resonance, damping and what a swing costs the motor.

A joint spring stores energy that a well-timed torque gets back. :func:`energy_return` is
the share of a free swing's energy that survives half a cycle; :func:`driven_swing`
simulates one joint of the held body under a sine torque and measures its swing and the
motor's work per cycle (:class:`DrivenSwing`); :func:`linear_swing_cost` is the same for a
linear spring-damper-inertia joint, in closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from quadlab.sim.model import JOINT_NAMES
from quadlab.util.validate import finite_number, integer


def energy_return(damping_ratio: float | np.ndarray) -> float | np.ndarray:
    """Share of a free spring-damper's energy left after half a swing,
    ``exp(-2 pi zeta / sqrt(1 - zeta^2))`` (the amplitude falls by
    ``exp(-pi zeta / sqrt(1 - zeta^2))`` from one extreme to the next, the energy by its
    square). 0 for a critically damped or overdamped joint (``zeta >= 1``)."""
    z = np.asarray(damping_ratio, dtype=float)
    if np.any(z < 0) or not np.all(np.isfinite(z)):
        raise ValueError(f"damping ratios must be finite and >= 0, got {damping_ratio!r}")
    under = z < 1
    out = np.zeros_like(z)
    out[under] = np.exp(-2 * math.pi * z[under] / np.sqrt(1 - z[under] ** 2))
    return float(out) if out.ndim == 0 else out


@dataclass
class DrivenSwing:
    """One joint driven by ``torque = gear * ctrl * sin(2 pi f t)`` with the torso held.

    ``amplitude`` is half the peak-to-peak swing (rad) in the measured cycles;
    ``positive_work`` and ``net_work`` are the motor's work per cycle (J), counting only
    the pushing part, and pushing minus braking; ``torque`` is the torque amplitude (N·m).
    """

    joint: str
    frequency_hz: float
    torque: float
    amplitude: float
    positive_work: float
    net_work: float

    @property
    def cost_per_rad2(self) -> float:
        """Positive work per cycle divided by the squared swing amplitude (J/rad²): what a
        given swing costs the motor at this frequency."""
        return self.positive_work / self.amplitude**2 if self.amplitude > 0 else math.nan


def driven_swing(
    joint: str,
    frequency_hz: float,
    ctrl: float = 0.5,
    cycles: int = 4,
    settle: float = 2.0,
    model: mujoco.MjModel | None = None,
    **model_kwargs,
) -> DrivenSwing:
    """Drive ``joint`` of the held body (:func:`quadlab.studies.passive.held_model`: torso fixed in
    the air, legs free) with a sine command of amplitude ``ctrl`` at ``frequency_hz``, let
    the start transient die out for ``settle`` s, then measure ``cycles`` cycles. At half
    torque (the default) the thighs and shins stay inside their ranges even at resonance
    with the least damping (``springs="max"``); the fore foot, whose range is short, does not.

    Pass a compiled held ``model`` (reused across calls) or the keyword arguments of
    :func:`quadlab.sim.model.model_spec`. Joint power is torque times the joint's velocity at
    every physics step (0.01 s).
    """
    from quadlab.studies.passive import held_model

    if joint not in JOINT_NAMES:
        raise ValueError(f"unknown joint {joint!r}; allowed: {list(JOINT_NAMES)}")
    frequency_hz = finite_number("frequency_hz", frequency_hz, above=0)
    ctrl = finite_number("ctrl", ctrl, above=0, maximum=1)
    cycles = integer("cycles", cycles)
    settle = finite_number("settle", settle, minimum=0)
    if model is None:
        model = held_model(**model_kwargs)
    elif model_kwargs:
        raise ValueError("pass either a compiled model or model keyword arguments, not both")
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    act = model.actuator(joint).id
    gear = float(model.actuator_gear[act][0])
    adr = model.jnt_qposadr[model.joint(joint).id]
    dof = model.jnt_dofadr[model.joint(joint).id]
    dt = model.opt.timestep
    n_settle = int(round(settle / dt))
    n_measure = max(1, int(round(cycles / frequency_hz / dt)))
    omega = 2 * math.pi * frequency_hz
    angles = np.empty(n_measure)
    power = np.empty(n_measure)
    for k in range(n_settle + n_measure):
        u = ctrl * math.sin(omega * data.time)
        data.ctrl[act] = u
        mujoco.mj_step(model, data)
        if k >= n_settle:
            i = k - n_settle
            angles[i] = data.qpos[adr]
            power[i] = gear * u * data.qvel[dof]
    measured_cycles = n_measure * dt * frequency_hz
    return DrivenSwing(
        joint=joint,
        frequency_hz=frequency_hz,
        torque=gear * ctrl,
        amplitude=float(0.5 * (angles.max() - angles.min())),
        positive_work=float(np.sum(np.clip(power, 0.0, None)) * dt / measured_cycles),
        net_work=float(np.sum(power) * dt / measured_cycles),
    )


def linear_swing_cost(
    stiffness: float, damping: float, inertia: float, frequency_hz: float | np.ndarray
) -> float | np.ndarray:
    """Positive motor work per cycle per squared swing amplitude (J/rad²) for the linear
    joint ``I q'' + c q' + k q = tau0 sin(w t)`` in steady state.

    With ``Z = sqrt((k - I w^2)^2 + (c w)^2)`` and ``a = c w / Z`` (the sine of the angle by
    which the swing lags the torque), the work per cycle is ``tau0 q0 (sqrt(1 - a^2) +
    a (pi/2 + arcsin a))`` with ``q0 = tau0 / Z``, so per ``q0^2`` it is
    ``Z (sqrt(1 - a^2) + a (pi/2 + arcsin a))``. At resonance (``a = 1``) this is
    ``pi c w``: only the damper is paid for; away from it the motor also pushes against the
    spring or the inertia and is paid back only by braking, which it cannot store.
    """
    omega = 2 * math.pi * np.asarray(frequency_hz, dtype=float)
    z = np.sqrt((stiffness - inertia * omega**2) ** 2 + (damping * omega) ** 2)
    a = np.clip(damping * omega / z, 0.0, 1.0)
    cost = z * (np.sqrt(1 - a**2) + a * (math.pi / 2 + np.arcsin(a)))
    return float(cost) if np.ndim(cost) == 0 else cost


__all__ = [
    "energy_return",
    "DrivenSwing",
    "driven_swing",
    "linear_swing_cost",
]
