"""Delayed actions: the phase lag a delay gives, and the hidden state it adds.

The ``delayed-gallop`` map drives the right legs with the left legs' torques of some steps
ago. :func:`stride_lag_of_delay` is the left-right lag that delay gives at a stride
frequency; :func:`hidden_state_divergence` shows that the delay line is state the
observation does not contain: the same observation and the same actions, different futures.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd

from quadlab.util.validate import integer


def stride_lag_of_delay(
    delay_steps: int | np.ndarray, stride_frequency_hz: float | np.ndarray, dt: float = 0.05
) -> float | np.ndarray:
    """The left-right phase lag (fraction of a stride, in [0, 1)) that a delay of
    ``delay_steps`` control steps of ``dt`` s produces in a rhythm of ``stride_frequency_hz``:
    ``(delay_steps * dt * f) mod 1``."""
    cycles = np.asarray(delay_steps, dtype=float) * dt * np.asarray(stride_frequency_hz, dtype=float)
    lag = np.mod(np.round(cycles, 9), 1.0)  # 15 steps x 0.05 s x 4 Hz is 3 cycles, not 2.999...
    return float(lag) if np.ndim(lag) == 0 else lag


def hidden_state_divergence(
    gait: str = "delayed-gallop", gait_delay: int | None = None, warmup: int = 40, horizon: int = 40, seed: int = 0
) -> pd.DataFrame:
    """Same observation and same actions, yet different futures?

    Two copies of the environment are driven for ``warmup`` control steps with different
    random actions; then the physical state of the first (every MuJoCo state variable) is
    copied into the second, so both produce identical observations, and both receive the
    same random actions for ``horizon`` steps. Returns one row per step after the copy:
    ``step`` and ``max_abs_obs_difference``. With a gait whose controls depend only on the
    current action (``gallop``, ``trot``, ...) the difference stays exactly zero; with
    ``delayed-gallop`` the copies still hold different delay lines (the last actions, which
    the observation does not contain) and their futures part, from the first step on if
    ``warmup`` is at least the delay (before that, both delay lines still begin with the
    zeros of the episode start).
    """
    from quadlab.sim.env import PlanarQuadrupedEnv

    integer("warmup", warmup)
    integer("horizon", horizon)
    rng = np.random.default_rng(seed)
    envs = [PlanarQuadrupedEnv(gait=gait, gait_delay=gait_delay) for _ in range(2)]
    dim = envs[0].action_space.shape
    for k, env in enumerate(envs):
        env.reset(seed=seed + k)
    for _ in range(warmup):
        for env in envs:
            env.step(rng.uniform(-1, 1, dim))
    first, second = (env.unwrapped for env in envs)
    mujoco.mj_copyData(second.data, second.model, first.data)
    rows = []
    for step in range(1, horizon + 1):
        action = rng.uniform(-1, 1, dim)
        obs = [env.step(action)[0] for env in envs]
        rows.append({"step": step, "max_abs_obs_difference": float(np.max(np.abs(obs[0] - obs[1])))})
    for env in envs:
        env.close()
    return pd.DataFrame(rows)


__all__ = [
    "stride_lag_of_delay",
    "hidden_state_divergence",
]
