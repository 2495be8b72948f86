"""The Gymnasium environment: the planar quadruped running at a target speed."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from quadlab.sim.constants import (
    FEET,
    FRAME_SKIP,
    JOINT_NAMES,
    MAX_ANGULAR_SPEED,
    MAX_ENERGY_WEIGHT,
    MAX_FRAME_SKIP,
    MAX_TARGET_SPEED,
    MAX_TORSO_SPEED,
    PHYSICS_DT,
)
from quadlab.sim.gaits import GaitMap, resolve_gait
from quadlab.sim.model import build_model, total_mass
from quadlab.util.validate import finite_number, integer

#: The id to pass to ``gymnasium.make`` (registered by :func:`~quadlab.sim.env.register_envs`).
ENV_ID = "quadlab/PlanarQuadruped-v0"

#: Names of the 29 observation entries, in order (recorded in every artifact's manifest).
OBSERVATION_LAYOUT: tuple[str, ...] = (
    ("rootz", "rooty") + JOINT_NAMES + ("rootx_vel", "rootz_vel", "rooty_vel") + tuple(f"{j}_vel" for j in JOINT_NAMES)
)

# MuJoCo's warnings for a diverged state; it resets the state itself when one fires.
_BAD_STATE = tuple(
    int(w)
    for w in (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)
)


class PlanarQuadrupedEnv(gym.Env):
    """A planar four-legged cheetah that must run forward at a target speed cheaply.

    The body is the paper's "FullCheetahHeavy" (52.04 kg, 12 spring-loaded leg joints, see
    :mod:`quadlab.sim.model`). The policy's action passes through a gait mode specification
    (:mod:`quadlab.sim.gaits`) that produces the 12 applied motor controls.

    **Action space**: ``Box(-1, 1, (action_dim,))`` with ``action_dim`` 12 for ``gait="none"``
    and the ``-12d`` variants, 6 for ``"gallop"``, ``"trot"`` and ``"delayed-gallop"`` (the
    left hind thigh, shin, foot, left fore thigh, shin, foot).

    **Applied controls** (``env.unwrapped.data.ctrl``, in [-1, 1]): left hind thigh, shin,
    foot, left fore thigh, shin, foot, then the same on the right. Joint torque = gear x
    control, gears 85, 40, 20, 70, 40, 20 N·m.

    **Observation space** (29 values, :data:`OBSERVATION_LAYOUT`):

    =====  =======================================  ======
    index  observation                              unit
    =====  =======================================  ======
    0      torso height (rootz)                     m
    1      torso pitch (rooty)                      rad
    2-13   the 12 leg joint angles, actuator order  rad
    14     forward velocity of the torso (rootx)    m/s
    15     vertical velocity of the torso           m/s
    16     pitch rate                               rad/s
    17-28  the 12 leg joint velocities              rad/s
    =====  =======================================  ======

    The torso's x position is left out, so the policy cannot see how far it has run.

    **Reward** (paper Eq. 1), per control step of ``dt = frame_skip x 0.01 s``::

        reward = -|v - target_speed| - energy_weight * sum_i u_i^2

    where ``v`` is the torso's x displacement over the step divided by ``dt`` and ``u`` the
    12 applied controls (after the gait mapping, so both sides are paid for).

    **Starting state**: the model's initial pose (torso at z = 0.7) with uniform noise in
    ``[-reset_noise_scale, reset_noise_scale]`` on every position and
    ``reset_noise_scale x N(0, 1)`` on every velocity.

    **Episode end**: truncated after ``episode_steps`` control steps (1000, i.e. 50 s);
    no early termination, except ``terminated=True`` with ``info["unstable"] = True`` when the
    simulation diverges: a non-finite state or MuJoCo's bad-acceleration warning, or a finite
    but impossible one, a torso faster than :data:`~quadlab.sim.constants.MAX_TORSO_SPEED`
    (30 m/s) or a pitch or joint rate above :data:`~quadlab.sim.constants.MAX_ANGULAR_SPEED`
    (300 rad/s). The state is then reset to the model's initial pose (as MuJoCo does for a
    diverged one), ``x_velocity`` is 0, and the episode must be reset before the next step.

    **Info** each step:

    =====================  ==============================================================
    key                    meaning
    =====================  ==============================================================
    x_velocity             forward velocity v over the step (m/s)
    x_position             torso x position after the step (m)
    reward_forward         -abs(v - target_speed)
    reward_ctrl            -energy_weight * energy_index
    energy_index           sum of squared applied controls this step (paper Eq. 3 term)
    torque                 the 12 joint torques (N·m), gear x control
    joint_velocity         the 12 joint velocities after the step (rad/s)
    joint_power            torque x (joint angle change over the step) / dt (W), per joint
    foot_contact           bool[4], floor contact of LF, RF, LH, RH
    foot_force             float[4], normal contact force on each foot (N)
    foot_contact_substeps  bool[frame_skip, 4], floor contact at every physics step of the
                           control step (row k at k x 0.01 s after its start; the last row is
                           ``foot_contact``)
    foot_force_substeps    float[frame_skip, 4], the normal forces likewise (N)
    joint_power_substeps   float[frame_skip, 12], torque x (joint angle change over each
                           physics step) / timestep (W): the power at the physics rate, whose
                           positive part summed over the substeps is the positive work
                           (:func:`quadlab.measure.metrics.physics_rate_energy`)
                           (these three absent when ``env.substep_contacts`` is set False)
    unstable               True when the step diverged (the episode then terminates)
    =====================  ==============================================================

    With ``env.measurements = False`` the step's ``info`` holds ``unstable`` alone (for a
    learner that reads nothing else; the trajectory and the reward are the same).

    **Info at reset**: the keys above that exist before a step, for the starting state:
    ``x_position``, ``joint_velocity``, ``foot_contact``, ``foot_force`` and ``unstable``
    (always False).

    **Version History** (the ``-v0`` of ``quadlab/PlanarQuadruped-v0``). The rule: any change to
    the dynamics (body, model file, integrator settings, gait maps), the observation, the
    action, the reward or the termination that changes a trajectory for the same seed and
    actions bumps the version (``-v0`` to ``-v1``); ``tests/test_env_regression.py`` holds such
    trajectories and fails on one. Additions to ``info`` do not, and neither does refusing
    arguments that could never be simulated.

    * v0: the paper's "FullCheetahHeavy" planar quadruped (52.04 kg, 12 spring-loaded leg
      joints; 0.01 s physics steps, 5 per control step), 29 observations, 12 or 6 actions
      through the gait maps of :mod:`quadlab.sim.gaits`, the reward of paper Eq. 1, truncation
      after ``episode_steps`` and termination only on divergence. Changes within v0, none of
      which alters a trajectory of a valid input (the regression test shows it): finite but
      impossible speeds count as divergence (blow-ups that used to run on); stiffness and
      damping scales outside the integrator's range, non-finite gait maps and delays above
      ``MAX_GAIT_DELAY`` are refused, and so are target speeds above 30 m/s, energy weights
      above 100, frame skips above 100 and gait-map entries beyond 1000 in magnitude (gait maps
      keep read-only copies; applied controls are always clipped to [-1, 1]); reset returns an
      info dict; ``metadata["render_fps"]``
      follows ``dt``; ``info`` reports contacts at every physics step
      (``foot_contact_substeps``, ``foot_force_substeps``) and the joint power there
      (``joint_power_substeps``).

    :param gait: a gait name from :data:`quadlab.sim.gaits.GAITS` or a :class:`~quadlab.sim.gaits.GaitMap`.
    :param target_speed: target forward speed in m/s (the paper uses 3 and 5), at most
        :data:`~quadlab.sim.constants.MAX_TARGET_SPEED` (30).
    :param energy_weight: weight of the squared-control cost (0.1 in the paper), at most
        :data:`~quadlab.sim.constants.MAX_ENERGY_WEIGHT` (100).
    :param springs: joint-spring condition, ``"min"``, ``"default"`` or ``"max"``.
    :param stiffness_scale: factor on every leg joint's stiffness, 0 to 10 (the integrator's range).
    :param damping_scale: factor on every leg joint's damping, 0 to 1000.
    :param joints: per-joint overrides, see :func:`quadlab.sim.model.model_spec`.
    :param body_masses: body mass overrides in kg, see :func:`quadlab.sim.model.model_spec`.
    :param gait_delay: delay in control steps for ``gait="delayed-gallop"`` (default 15, at most
        :data:`~quadlab.sim.gaits.MAX_GAIT_DELAY`).
    :param frame_skip: physics steps of 0.01 s per control step (5, so dt = 0.05 s), at most
        :data:`~quadlab.sim.constants.MAX_FRAME_SKIP` (100).
    :param episode_steps: control steps per episode (1000). (Named so that it does not clash
        with ``gym.make``'s own ``max_episode_steps``, which adds a TimeLimit wrapper.)
    :param reset_noise_scale: scale of the starting-state noise (0.1).
    :param render_mode: ``None`` or ``"rgb_array"``.
    :param width: rendered frame width in pixels (480).
    :param height: rendered frame height in pixels (480).
    :param camera: camera name for rendering (``"track"`` follows the torso).
    :param fast_render: keep shadows and multisampling off (fast on software renderers).
    """

    # The class's rate is the default dt's; each instance sets its own from its dt.
    metadata = {"render_modes": ["rgb_array"], "render_fps": round(1.0 / (PHYSICS_DT * FRAME_SKIP))}

    def __init__(
        self,
        gait: str | GaitMap = "none",
        target_speed: float = 3.0,
        energy_weight: float = 0.1,
        springs: str = "default",
        stiffness_scale: float = 1.0,
        damping_scale: float = 1.0,
        joints: Mapping[str, Mapping[str, float]] | None = None,
        body_masses: Mapping[str, float] | None = None,
        gait_delay: int | None = None,
        frame_skip: int = FRAME_SKIP,
        episode_steps: int = 1000,
        reset_noise_scale: float = 0.1,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera: str = "track",
        fast_render: bool = True,
    ) -> None:
        self.gait = resolve_gait(gait, gait_delay)
        self.target_speed = finite_number("target_speed", target_speed, minimum=0, maximum=MAX_TARGET_SPEED)
        self.energy_weight = finite_number("energy_weight", energy_weight, minimum=0, maximum=MAX_ENERGY_WEIGHT)
        self.reset_noise_scale = finite_number("reset_noise_scale", reset_noise_scale, minimum=0)
        integer("frame_skip", frame_skip, maximum=MAX_FRAME_SKIP)
        integer("episode_steps", episode_steps)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.frame_skip = int(frame_skip)
        self.episode_steps = int(episode_steps)
        self.render_mode = render_mode

        self.model = build_model(
            springs=springs,
            stiffness_scale=stiffness_scale,
            damping_scale=damping_scale,
            joints=joints,
            body_masses=body_masses,
        )
        self.data = mujoco.MjData(self.model)
        self.dt = self.model.opt.timestep * self.frame_skip
        self._dt_check = self.dt - 0.5 * self.model.opt.timestep
        self._inv_dt = 1.0 / self.dt
        self.metadata = {**self.metadata, "render_fps": int(np.round(1.0 / self.dt))}  # as Gymnasium's MuJoCo envs
        # |qvel| bounds: torso x and z (m/s), then pitch and the 12 joints (rad/s).
        self._speed_limit = np.array([MAX_TORSO_SPEED] * 2 + [MAX_ANGULAR_SPEED] * (self.model.nv - 2))
        self.mass = total_mass(self.model)
        self.gear = self.model.actuator_gear[:, 0].copy()
        if camera not in [self.model.camera(i).name for i in range(self.model.ncam)]:
            raise ValueError(f"unknown camera {camera!r}")
        self.camera = camera
        self.width, self.height, self.fast_render = int(width), int(height), bool(fast_render)
        self._renderer: mujoco.Renderer | None = None

        self._mapper = self.gait.mapper()
        self._touch = slice(0, len(FEET))  # the four touch sensors come first in sensordata
        self._substep_forces = np.zeros((self.frame_skip, len(FEET)))
        self._substep_angles = np.zeros((self.frame_skip + 1, self.model.nq - 3))
        self._inv_timestep = 1.0 / self.model.opt.timestep
        self._touch_view = self.data.sensordata[self._touch]  # a view: follows every step
        #: Read the touch sensors at every physics step (``info["foot_contact_substeps"]``).
        #: A learner that never reads them may set this False: one ``mj_step`` call per
        #: control step instead of ``frame_skip`` is about 7 % faster, same trajectory.
        self.substep_contacts = True
        #: Return the measurements in ``info``. A learner that reads only ``unstable`` (PPO's
        #: training copies) may set this False: ``info`` is then ``{"unstable": ...}`` and the
        #: step skips computing the rest. Same trajectory, same reward.
        self.measurements = True
        self.init_qpos = self.data.qpos.copy()
        self.init_qvel = self.data.qvel.copy()
        self.action_space = spaces.Box(-1.0, 1.0, (self.gait.action_dim,), dtype=np.float32)
        self._action_shape = (self.gait.action_dim,)
        self.observation_space = spaces.Box(-np.inf, np.inf, (len(OBSERVATION_LAYOUT),), dtype=np.float64)
        self._steps = 0
        self._diverged = False

    # -- Gymnasium API -------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        noise = self.reset_noise_scale
        self.data.qpos[:] = self.init_qpos + self.np_random.uniform(-noise, noise, self.model.nq)
        self.data.qvel[:] = self.init_qvel + noise * self.np_random.standard_normal(self.model.nv)
        mujoco.mj_forward(self.model, self.data)
        self._mapper.reset()
        self._steps = 0
        self._diverged = False
        self._warnings_at_reset = self._bad_state_warnings()
        touch = self.data.sensordata[self._touch]
        info = {
            "x_position": float(self.data.qpos[0]),
            "joint_velocity": self.data.qvel[3:].copy(),
            "foot_contact": touch > 0.0,
            "foot_force": touch.copy(),
            "unstable": False,
        }
        return self._observation(), info

    def step(self, action):
        if self._diverged:
            raise RuntimeError("the simulation diverged; call reset() before stepping again")
        a = self._check_action(action)
        model, data = self.model, self.data
        u = self._mapper(a)
        data.ctrl[:] = u
        qpos = data.qpos
        x_before = qpos[0]
        measurements = self.measurements
        q_before = qpos[3:].copy() if measurements else qpos[3:]  # (a view, unused then)
        t_before = data.time
        # One physics step at a time, to read the touch sensors at every one of them (a stride
        # is only 5-8 control steps long). MuJoCo computes sensors in the forward pass at the
        # start of a step, so row k is the contact at t_before + k x timestep, and the last
        # row is what ``foot_contact`` reports. Same trajectory as ``nstep=frame_skip``.
        forces, touch_now = self._substep_forces, self._touch_view
        if self.substep_contacts:
            # The joint angles after every physics step too, for the power at the physics rate.
            angles = self._substep_angles
            angles[0] = q_before
            for k in range(self.frame_skip):
                mujoco.mj_step(model, data)
                forces[k] = touch_now
                angles[k + 1] = qpos[3:]
        else:
            mujoco.mj_step(model, data, nstep=self.frame_skip)
            forces[-1] = touch_now
        self._steps += 1

        # MuJoCo resets the state (and its clock) itself when positions, velocities or
        # accelerations blow up (its bad-qpos/qvel/qacc warnings), so a clock that did not
        # advance by a full control step means the simulation diverged. Only a reset in the
        # very first physics step of an episode leaves the clock looking right, so the first
        # step also reads the warning counters (they cost more than the clock).
        unstable = data.time < t_before + self._dt_check
        if self._steps == 1 and not unstable:
            unstable = self._bad_state_warnings() != self._warnings_at_reset
        if not unstable and (np.abs(data.qvel) > self._speed_limit).any():
            # Finite but impossible: a blow-up MuJoCo has not caught (yet). Reset the state as
            # MuJoCo does for a diverged one, so that the last observation is an ordinary one.
            mujoco.mj_resetData(model, data)
            mujoco.mj_forward(model, data)
            unstable = True
        x_after = qpos[0]
        velocity = 0.0 if unstable else (x_after - x_before) * self._inv_dt
        energy_index = float(u @ u)
        reward_forward = -abs(velocity - self.target_speed)
        reward_ctrl = -self.energy_weight * energy_index
        if unstable:
            self._diverged = True
        truncated = self._steps >= self.episode_steps
        reward = reward_forward + reward_ctrl
        if not measurements:
            return self._observation(), reward, unstable, truncated, {"unstable": unstable}
        torque = self.gear * u  # joint torque in N·m (motor force times gear)
        touch = forces[-1]
        info = {
            "x_velocity": velocity,
            "x_position": float(x_after),
            "reward_forward": reward_forward,
            "reward_ctrl": reward_ctrl,
            "energy_index": energy_index,
            "torque": torque,
            "joint_velocity": data.qvel[3:].copy(),
            "joint_power": torque * ((qpos[3:] - q_before) * self._inv_dt),
            "foot_contact": touch > 0.0,
            "foot_force": touch.copy(),
            "unstable": unstable,
        }
        if self.substep_contacts:
            info["foot_contact_substeps"] = forces > 0.0
            info["foot_force_substeps"] = forces.copy()
            # MuJoCo's semi-implicit Euler step moves a joint by timestep x its new velocity, so
            # the angle change over a physics step is that step's exact mean joint speed.
            speeds = np.diff(self._substep_angles, axis=0) * self._inv_timestep
            info["joint_power_substeps"] = torque * speeds
        return self._observation(), reward, unstable, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            raise RuntimeError("create the environment with render_mode='rgb_array' to render")
        if self._renderer is None:
            if not self.fast_render:
                self.model.vis.quality.shadowsize = 4096
                self.model.vis.quality.offsamples = 4
            self._renderer = mujoco.Renderer(self.model, self.height, self.width)
        self._renderer.update_scene(self.data, camera=self.camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- exact checkpoints ---------------------------------------------------------------

    def get_state(self) -> dict[str, Any]:
        """Everything that decides how the episode goes on: MuJoCo's integration state
        (time, positions, velocities, controls, the solver's warm start), its warning
        counters, the step counter, the gait's delay line and the random generator.
        Arrays and JSON-able values only; :meth:`set_state` puts it back, after which the
        environment continues exactly as it would have."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        physics = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, physics, spec)
        return {
            "physics": physics,
            "warnings": np.array([w.number for w in self.data.warning], dtype=np.int64),
            "delay_line": self._mapper.delay_line,
            "steps": int(self._steps),
            "diverged": bool(self._diverged),
            "warnings_at_reset": int(getattr(self, "_warnings_at_reset", 0)),
            "rng": self.np_random.bit_generator.state,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state taken with :meth:`get_state` (of an environment with the same
        model and gait)."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        physics = np.asarray(state["physics"], dtype=np.float64)
        if physics.shape != (mujoco.mj_stateSize(self.model, spec),):
            raise ValueError(
                f"physics state has shape {physics.shape}, this model needs ({mujoco.mj_stateSize(self.model, spec)},)"
            )
        if not np.isfinite(physics).all():  # a state the simulation never reaches: refused, not run on
            raise ValueError(
                f"physics state has NaN or inf at {np.flatnonzero(~np.isfinite(physics))[:5].tolist()}; "
                "allowed: finite values"
            )
        warnings = np.asarray(state["warnings"])
        if warnings.shape != (len(self.data.warning),):
            raise ValueError(f"warnings must have shape ({len(self.data.warning)},), got {warnings.shape}")
        self._mapper.delay_line = state["delay_line"]  # checks its shape before anything changes
        mujoco.mj_setState(self.model, self.data, physics, spec)
        for warning, number in zip(self.data.warning, warnings):
            warning.number = int(number)
        self._steps = int(state["steps"])
        self._diverged = bool(state["diverged"])
        self._warnings_at_reset = int(state["warnings_at_reset"])
        self.np_random.bit_generator.state = state["rng"]

    # -- helpers -------------------------------------------------------------------------

    def _bad_state_warnings(self) -> int:
        return sum(self.data.warning[w].number for w in _BAD_STATE)

    def _observation(self) -> np.ndarray:
        return np.concatenate((self.data.qpos[1:], self.data.qvel))

    def _check_action(self, action) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self._action_shape:
            raise ValueError(
                f"action has shape {a.shape}; gait {self.gait.name!r} expects shape {self.action_space.shape}"
            )
        peak = np.abs(a).max()
        if not peak <= 1.0:  # also true for NaN
            if not math.isfinite(peak):
                raise ValueError(f"action contains NaN or inf: {a.tolist()}; allowed: finite values in [-1, 1]")
            a = np.clip(a, -1.0, 1.0)  # the motors saturate: what is applied is the clipped value
        return a


def register_envs() -> None:
    """Register ``quadlab/PlanarQuadruped-v0`` with Gymnasium (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="quadlab.sim.env:PlanarQuadrupedEnv", disable_env_checker=False)
