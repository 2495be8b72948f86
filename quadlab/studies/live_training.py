"""A live training run for the classroom: the paper's networks, a budget of minutes.

:func:`demo_config` sizes the run (3,000 steps outside quick mode, a minute or two on one
core; seconds in quick mode), :func:`describe_budget` says it in words and
:func:`train_demo` trains it in a temporary folder, so nothing is written into the
repository, and returns a :class:`DemoRun`.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from quadlab.analysis.tables import format_setting
from quadlab.runs.config import RunConfig
from quadlab.util.quick import is_quick

if TYPE_CHECKING:
    from quadlab.measure.rollout import Rollout


#: Budget of the live demonstration run outside quick mode (a minute or two on one core).
DEMO_STEPS = 3000


DEMO_EVAL_EVERY = 500


def demo_config(gait: str = "gallop", **overrides: Any) -> RunConfig:
    """A short live training run with the paper's networks and settings.

    Outside quick mode: :data:`DEMO_STEPS` steps (the first ``learning_starts`` = 1000 of
    them random), one full-length evaluation episode every :data:`DEMO_EVAL_EVERY` steps,
    no checkpoints; a minute or two on one core. In quick mode: :meth:`RunConfig.quick`
    (600 steps, small networks, seconds). ``overrides`` are applied first (in quick mode the
    quick budgets then win, as with :func:`quadlab.runs.config.default_config`).
    """
    if is_quick():
        return RunConfig(gait=gait, **overrides).quick()
    settings = {
        "total_steps": DEMO_STEPS,
        "eval_every": DEMO_EVAL_EVERY,
        "eval_episodes": 1,
        "checkpoint_every": DEMO_STEPS,
        **overrides,
    }
    return RunConfig(gait=gait, **settings)


def describe_budget(config: RunConfig) -> str:
    """A run's budget in words, e.g. "3,000 steps, networks of 256 × 256 units, 1000-step
    episodes", with "(quick mode)" appended for a quick-mode budget."""
    reference = RunConfig()
    quick = config.hidden == reference.quick().hidden and config.total_steps <= reference.quick().total_steps
    text = (
        f"{config.total_steps:,} steps, networks of {format_setting(config.hidden)} units, "
        f"{config.episode_steps}-step episodes"
    )
    return text + (" (quick mode)" if quick else "")


@dataclass
class DemoRun:
    """A finished live run: its configuration, evaluation history (as
    :func:`quadlab.runs.results.load_history` gives it), manifest, final rollouts and policy."""

    config: RunConfig
    history: pd.DataFrame
    manifest: dict[str, Any]
    rollouts: list[Rollout]
    policy: Any

    @property
    def wall_s(self) -> float:
        return float(self.manifest["timings"]["train_wall_s"])

    @property
    def steps_per_s(self) -> float:
        return float(self.manifest["timings"]["steps_per_s"])


def train_demo(config: RunConfig, threads: int = 1) -> DemoRun:
    """Train ``config`` with :func:`quadlab.runs.training.train_run` in a temporary folder (results
    and checkpoints are deleted afterwards; nothing is written into the repository) with
    ``threads`` torch threads, as the sweep does, and return what it produced."""
    import torch

    from quadlab.runs.results import load_final_rollouts, load_history, load_policy
    from quadlab.runs.training import train_run

    previous = torch.get_num_threads()
    torch.set_num_threads(int(threads))
    try:
        with tempfile.TemporaryDirectory(prefix="quadlab-demo-") as tmp:
            results, cache = Path(tmp) / "results", Path(tmp) / "cache"
            manifest = train_run(config, results, cache, progress=False)
            history = load_history([config], results)
            rollouts = load_final_rollouts(config, results)
            policy = load_policy(results / config.run_id)
    finally:
        torch.set_num_threads(previous)
    return DemoRun(config, history, manifest, rollouts, policy)


__all__ = [
    "DEMO_STEPS",
    "DEMO_EVAL_EVERY",
    "demo_config",
    "describe_budget",
    "DemoRun",
    "train_demo",
]
