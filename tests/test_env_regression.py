"""Fixed-seed trajectory regression: the environment's dynamics must not change silently.

Each case runs :class:`PlanarQuadrupedEnv` from a fixed seed with a deterministic action
sequence (sinusoids, one phase per action entry) for 200 control steps and compares a few
summary numbers with the reference in ``tests/data/env_regression.json``. The reference was
made with the code as it stood before the sim hardening commit; any change to the dynamics,
observation, action mapping or reward moves these numbers far beyond the tolerance (and must
bump the environment id's version, see the env's "Version History").

Regenerate the reference only for an intended, versioned change::

    .venv/bin/python tests/test_env_regression.py
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from quadlab.sim.env import PlanarQuadrupedEnv

REFERENCE = Path(__file__).parent / "data" / "env_regression.json"
STEPS = 200
SEED = 42
#: name -> environment arguments
CASES: dict[str, dict] = {
    "none-default": {"gait": "none"},
    "gallop-default": {"gait": "gallop"},
    "trot-default": {"gait": "trot"},
    "gallop-max": {"gait": "gallop", "springs": "max"},
}
# The same MuJoCo build re-simulates bit for bit; the slack only absorbs the last bits of
# another CPU's floating point. Measured: a damping change of 1e-6 (relative) moves these
# numbers by up to 1e-5, one of 1e-9 by 1e-8, so any real change of the dynamics fails.
RTOL, ATOL = 1e-9, 1e-12


def actions(dim: int, dt: float) -> np.ndarray:
    """Deterministic actions: 0.9 sin(2 pi 1.5 Hz t + i pi / dim) for entry i."""
    t = np.arange(STEPS)[:, None] * dt
    phase = np.arange(dim)[None, :] * math.pi / dim
    return 0.9 * np.sin(2 * math.pi * 1.5 * t + phase)


def summarise(kwargs: dict) -> dict[str, object]:
    env = PlanarQuadrupedEnv(**kwargs)
    obs, _ = env.reset(seed=SEED)
    observations = [obs]
    reward_sum = energy_sum = 0.0
    info: dict = {}
    for a in actions(env.action_space.shape[0], env.dt):
        obs, reward, terminated, truncated, info = env.step(a)
        assert not (terminated or truncated)
        observations.append(obs)
        reward_sum += reward
        energy_sum += info["energy_index"]
    obs_all = np.array(observations)
    return {
        "final_x": float(info["x_position"]),
        "reward_sum": float(reward_sum),
        "energy_sum": float(energy_sum),
        "obs_sum": float(obs_all.sum()),
        "obs_abs_sum": float(np.abs(obs_all).sum()),
        "final_obs": [float(v) for v in obs_all[-1]],
    }


@pytest.fixture(scope="module")
def reference() -> dict:
    return json.loads(REFERENCE.read_text())


@pytest.mark.parametrize("case", list(CASES))
def test_fixed_seed_trajectory_matches_the_reference(case, reference):
    got, want = summarise(CASES[case]), reference[case]
    for key in ("final_x", "reward_sum", "energy_sum", "obs_sum", "obs_abs_sum"):
        assert got[key] == pytest.approx(want[key], rel=RTOL, abs=ATOL), key
    np.testing.assert_allclose(got["final_obs"], want["final_obs"], rtol=RTOL, atol=ATOL)


def test_reference_covers_every_case(reference):
    assert sorted(reference) == sorted(CASES)


if __name__ == "__main__":
    REFERENCE.write_text(json.dumps({name: summarise(kw) for name, kw in CASES.items()}, indent=1) + "\n")
    print(f"wrote {REFERENCE}")
