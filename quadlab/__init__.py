"""quadlab: deep reinforcement learning for a planar quadruped, gait mode specification and
trot-gallop energetics, reproducing Chai & Hayashibe (EMBC 2021).

The library is layered; each layer imports only from the layers below it::

    cli, bench     the command line and the benchmarks
    studies        the chapters' studies (passive body, resonance, symmetry, ...)
    analysis       curves, statistics, claims, tables, plots, shipped results
    runs           run configurations, training, checkpoints, results, sweeps
    measure        rollouts, metrics, gait analysis, rendering
    sim            constants, model, gait maps, the environment (the small core)
    util           argument checks, atomic writes, the quick-mode switch

``make test`` enforces this order (import-linter, ``[tool.importlinter]`` in pyproject.toml).
Importing quadlab registers the environment ``quadlab/PlanarQuadruped-v0`` with Gymnasium.
"""

from __future__ import annotations

import os as _os
import sys as _sys

# Headless Linux (a server, CI, a container) has no display for MuJoCo's default GLFW
# renderer; EGL (Mesa's software renderer) works there. It must be chosen before mujoco
# is first imported. Laptops with a display keep MuJoCo's own default.
if _sys.platform.startswith("linux") and not _os.environ.get("DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")

from quadlab._version import __version__  # noqa: E402
from quadlab.analysis.claims import claims_table  # noqa: E402
from quadlab.analysis.shipped import load_experiment  # noqa: E402
from quadlab.measure.metrics import evaluate  # noqa: E402
from quadlab.runs.config import RunConfig  # noqa: E402
from quadlab.runs.training import train_run  # noqa: E402
from quadlab.sim.env import ENV_ID, OBSERVATION_LAYOUT, PlanarQuadrupedEnv, register_envs  # noqa: E402
from quadlab.sim.gaits import GAITS, GaitMap, make_gait  # noqa: E402
from quadlab.util.quick import is_quick, set_quick  # noqa: E402

register_envs()


def __getattr__(name: str):
    # quadlab.play (quadlab/web/play.py), imported on first use: the player's exporter loads
    # torch and Stable-Baselines3, which a plain ``import quadlab`` does not.
    if name == "play":
        from quadlab.web.play import play

        return play
    raise AttributeError(f"module 'quadlab' has no attribute {name!r}")


__all__ = [
    "ENV_ID",
    "GAITS",
    "OBSERVATION_LAYOUT",
    "GaitMap",
    "PlanarQuadrupedEnv",
    "RunConfig",
    "__version__",
    "claims_table",
    "evaluate",
    "is_quick",
    "load_experiment",
    "make_gait",
    "register_envs",
    "set_quick",
    "train_run",
]
