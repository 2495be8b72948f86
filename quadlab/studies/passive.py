"""Passive dynamics of the quadruped: what the body does while its motors are off.

The leg joints are torsional springs with dampers (:func:`quadlab.sim.model.joint_table`), so
the unpowered body is a set of coupled, damped oscillators standing on a floor. This module
measures that body in simulation:

==============================  =========================================================
function                        what it does
==============================  =========================================================
:func:`drop_test`               release the body from its start pose (torso at 0.7 m) with
                                zero torque and record how it settles
:func:`held_model`              the body with its torso fixed in the air (legs hang free)
:func:`free_vibration`          deflect one joint, release it, record the decaying swing
                                (torso held in the air, or standing on the floor)
:func:`fit_damped_oscillation`  natural frequency and damping ratio of a decaying swing
:func:`held_deflection`         quasi-static deflection of one joint under a constant
                                motor command (torso held)
:func:`forced_amplitude`        steady-state swing of a linear joint driven by a sine torque
==============================  =========================================================

Every function takes the model variations of :func:`quadlab.sim.model.model_spec`
(``springs``, ``stiffness_scale``, ``damping_scale``, ``joints``, ``body_masses``) as
keyword arguments. Simulations run at the model's physics step (0.01 s), with all motor
controls zero unless said otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from quadlab.sim.model import FEET, JOINT_NAMES, build_model, model_spec
from quadlab.util.validate import finite_number

ROOT_JOINTS = ("rootx", "rootz", "rooty")
#: Height of the torso (m) in :func:`held_model`: the feet hang well clear of the floor.
HELD_HEIGHT = 1.5
SUPPORTS = ("held", "standing")


# --------------------------------------------------------------------------- drop test


@dataclass
class DropTest:
    """A record of the unpowered body released from its start pose.

    Arrays have one row per physics step: ``time`` (s), ``torso_height`` (m, of the torso
    body's origin), ``pitch`` (rad), ``joint_angles`` (T, 12) in actuator order and
    ``foot_contact`` (T, 4) in LF, RF, LH, RH order. ``final_qpos`` is the full position
    vector at the end (set ``data.qpos`` to it to render the settled pose).
    """

    time: np.ndarray
    torso_height: np.ndarray
    pitch: np.ndarray
    joint_angles: np.ndarray
    foot_contact: np.ndarray
    final_qpos: np.ndarray

    @property
    def settled_height(self) -> float:
        """Mean torso height over the last 0.5 s of the record (m)."""
        dt = float(self.time[1] - self.time[0]) if len(self.time) > 1 else 1.0
        tail = max(1, int(round(0.5 / dt)))
        return float(np.mean(self.torso_height[-tail:]))

    def settling_time(self, tolerance: float = 0.01) -> float:
        """First time (s) after which the torso height stays within ``tolerance`` (m) of
        :attr:`settled_height` until the end of the record."""
        outside = np.flatnonzero(np.abs(self.torso_height - self.settled_height) > tolerance)
        if outside.size == 0:
            return float(self.time[0])
        last = outside[-1] + 1
        return float(self.time[last]) if last < len(self.time) else math.nan


def _touching(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    # The four touch sensors come first in sensordata, in FEET order.
    return data.sensordata[: len(FEET)] > 0.0


def drop_test(duration: float = 6.0, model: mujoco.MjModel | None = None, **model_kwargs) -> DropTest:
    """Release the body from the model's start pose (torso at 0.7 m, every joint at its
    spring's rest angle, no velocity) with all motors off, and record ``duration`` s.

    Pass a compiled ``model`` or the keyword arguments of :func:`quadlab.sim.model.model_spec`
    (for example ``stiffness_scale=0.5`` or ``body_masses={"torso": 40}``). Deterministic:
    no noise is added to the start state.
    """
    if model is None:
        model = build_model(**model_kwargs)
    elif model_kwargs:
        raise ValueError("pass either a compiled model or model keyword arguments, not both")
    duration = finite_number("duration", duration, above=0)
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    steps = int(round(duration / model.opt.timestep))
    torso = model.body("torso").id
    joint_adr = [model.jnt_qposadr[model.joint(j).id] for j in JOINT_NAMES]
    pitch_adr = model.jnt_qposadr[model.joint("rooty").id]
    height = np.empty(steps)
    pitch = np.empty(steps)
    angles = np.empty((steps, len(JOINT_NAMES)))
    contact = np.empty((steps, len(FEET)), dtype=bool)
    for k in range(steps):
        mujoco.mj_step(model, data)
        height[k] = data.xpos[torso, 2]
        pitch[k] = data.qpos[pitch_adr]
        angles[k] = data.qpos[joint_adr]
        contact[k] = _touching(model, data)
    time = (np.arange(steps) + 1) * model.opt.timestep
    return DropTest(
        time=time,
        torso_height=height,
        pitch=pitch,
        joint_angles=angles,
        foot_contact=contact,
        final_qpos=data.qpos.copy(),
    )


# --------------------------------------------------------------------------- free vibration


def held_model(height: float = HELD_HEIGHT, **model_kwargs) -> mujoco.MjModel:
    """The quadruped with its torso fixed in the air at ``height`` m (the three root joints
    removed), so the legs hang free and no foot reaches the floor."""
    height = finite_number("height", height, above=0)
    spec = model_spec(**model_kwargs)
    for name in ROOT_JOINTS:
        spec.delete(spec.joint(name))
    spec.body("torso").pos = [0.0, 0.0, float(height)]
    return spec.compile()


@dataclass
class OscillationFit:
    """A damped oscillation ``x(t) = offset + A exp(-zeta w t) cos(w sqrt(1 - zeta^2) t + phi)``.

    ``natural_frequency_hz`` is ``w / 2 pi``, ``damped_frequency_hz`` the frequency at
    which the swing actually oscillates, ``offset`` the level it decays to and
    ``residual_rms`` the root-mean-square misfit of the one-step prediction, relative to the
    RMS of the signal (0 for an exact damped sinusoid).
    """

    natural_frequency_hz: float
    damping_ratio: float
    damped_frequency_hz: float
    offset: float
    residual_rms: float


def fit_damped_oscillation(x: np.ndarray, dt: float) -> OscillationFit:
    """Fit one damped oscillation to samples ``x`` taken every ``dt`` seconds.

    Linear prediction (Prony's method for a single mode): a sampled damped sinusoid plus a
    constant obeys ``x[n+1] = a1 x[n] + a2 x[n-1] + c`` exactly; ``a1``, ``a2`` and ``c``
    are found by least squares, and the roots ``z`` of ``z^2 - a1 z - a2`` give the
    continuous-time poles ``s = log(z) / dt = -zeta w +- i w sqrt(1 - zeta^2)``.
    Raises ValueError when the record is too short or does not oscillate (real roots).
    """
    x = np.asarray(x, dtype=float)
    dt = float(dt)
    if x.ndim != 1 or x.size < 8:
        raise ValueError(f"need a 1-D record of at least 8 samples, got shape {x.shape}")
    dt = finite_number("dt", dt, above=0)
    if not np.all(np.isfinite(x)):
        raise ValueError("the record contains NaN or inf")
    design = np.column_stack([x[1:-1], x[:-2], np.ones(x.size - 2)])
    target = x[2:]
    (a1, a2, c), *_ = np.linalg.lstsq(design, target, rcond=None)
    roots = np.roots([1.0, -a1, -a2]).astype(complex)
    if np.all(np.abs(roots.imag) < 1e-12) or np.any(np.abs(roots) <= 0):
        raise ValueError("the record does not oscillate (the fitted poles are real)")
    s = np.log(roots[np.argmax(roots.imag)]) / dt
    omega = abs(s)
    zeta = -s.real / omega
    offset = c / (1.0 - a1 - a2) if abs(1.0 - a1 - a2) > 1e-12 else math.nan
    residual = target - design @ np.array([a1, a2, c])
    scale = np.sqrt(np.mean(np.square(x - np.mean(x)))) or 1.0
    return OscillationFit(
        natural_frequency_hz=float(omega / (2 * math.pi)),
        damping_ratio=float(zeta),
        damped_frequency_hz=float(s.imag / (2 * math.pi)),
        offset=float(offset),
        residual_rms=float(np.sqrt(np.mean(np.square(residual))) / scale),
    )


@dataclass
class FreeVibration:
    """One joint's free swing after a deflection: ``time`` (s, from the release) and
    ``angle`` (rad, measured from the joint's angle just before the deflection)."""

    joint: str
    support: str
    deflection: float
    time: np.ndarray
    angle: np.ndarray

    def fit(self) -> OscillationFit:
        """:func:`fit_damped_oscillation` of the recorded swing."""
        return fit_damped_oscillation(self.angle, float(self.time[1] - self.time[0]))


def free_vibration(
    joint: str,
    deflection: float = 0.1,
    duration: float = 1.0,
    support: str = "held",
    settle: float = 6.0,
    **model_kwargs,
) -> FreeVibration:
    """Deflect one leg joint by ``deflection`` rad from rest, release it with no velocity
    and all motors off, and record its angle for ``duration`` s.

    ``support="held"``: the torso is fixed in the air (:func:`held_model`), the legs hang
    free -- the situation that :func:`quadlab.sim.model.joint_table` linearises, apart from the
    other joints of the leg, which are free to move here. ``support="standing"``: the body
    first settles on its feet for ``settle`` s (a :func:`drop_test`), then the joint is
    deflected; the floor then takes part in the motion.
    """
    if joint not in JOINT_NAMES:
        raise ValueError(f"unknown joint {joint!r}; allowed: {list(JOINT_NAMES)}")
    if support not in SUPPORTS:
        raise ValueError(f"support must be one of {SUPPORTS}, got {support!r}")
    duration = finite_number("duration", duration, above=0)
    settle = finite_number("settle", settle, minimum=0)
    model = held_model(**model_kwargs) if support == "held" else build_model(**model_kwargs)
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    mujoco.mj_step(model, data, nstep=max(1, int(round(settle / model.opt.timestep))))
    adr = model.jnt_qposadr[model.joint(joint).id]
    rest = float(data.qpos[adr])
    data.qpos[adr] += float(deflection)
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    steps = int(round(duration / model.opt.timestep))
    angle = np.empty(steps + 1)
    angle[0] = float(deflection)
    for k in range(steps):
        mujoco.mj_step(model, data)
        angle[k + 1] = data.qpos[adr] - rest
    time = np.arange(steps + 1) * model.opt.timestep
    return FreeVibration(joint=joint, support=support, deflection=float(deflection), time=time, angle=angle)


def held_deflection(joint: str, ctrl: float = 1.0, duration: float = 3.0, **model_kwargs) -> float:
    """Quasi-static deflection (rad) of ``joint`` when its motor holds the constant command
    ``ctrl`` (in [-1, 1]; torque = gear x ctrl) for ``duration`` s, torso held in the air.

    Measured from the angle the joint takes with its motor off, so gravity's sag cancels.
    For a spring of stiffness ``k`` the answer is about ``gear * ctrl / k``.
    """
    if joint not in JOINT_NAMES:
        raise ValueError(f"unknown joint {joint!r}; allowed: {list(JOINT_NAMES)}")
    if not -1.0 <= ctrl <= 1.0:
        raise ValueError(f"ctrl must be in [-1, 1], got {ctrl!r}")
    model = held_model(**model_kwargs)
    adr = model.jnt_qposadr[model.joint(joint).id]
    steps = max(1, int(round(duration / model.opt.timestep)))
    angles = []
    for command in (0.0, float(ctrl)):
        data = mujoco.MjData(model)
        mujoco.mj_resetData(model, data)
        data.ctrl[model.actuator(joint).id] = command
        mujoco.mj_step(model, data, nstep=steps)
        angles.append(float(data.qpos[adr]))
    return angles[1] - angles[0]


def forced_amplitude(
    stiffness: float, damping: float, inertia: float, torque: float, frequency_hz: float | np.ndarray
) -> float | np.ndarray:
    """Steady-state swing amplitude (rad) of ``I q'' + c q' + k q = torque sin(2 pi f t)``:
    ``torque / sqrt((k - I w^2)^2 + (c w)^2)`` with ``w = 2 pi f``.

    At ``f = 0`` this is the static deflection ``torque / k``; near the natural frequency
    ``sqrt(k / I) / 2 pi`` the spring and the inertia cancel and only the damper resists.
    """
    omega = 2 * math.pi * np.asarray(frequency_hz, dtype=float)
    amplitude = torque / np.sqrt((stiffness - inertia * omega**2) ** 2 + (damping * omega) ** 2)
    return float(amplitude) if np.ndim(amplitude) == 0 else amplitude
