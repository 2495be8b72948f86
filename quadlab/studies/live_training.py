"""A live training run for the classroom: a gait learned while you watch.

:func:`demo_config` sizes the run: PPO (:mod:`quadlab.runs.ppo`) with the gallop map,
:data:`DEMO_STEPS` steps outside quick mode (a few minutes on one core, enough to run 100 m
in a 50 s evaluation), seconds in quick mode. :func:`train_demo` trains it in a temporary
folder, so nothing is written into the repository, redrawing its learning curve after every
evaluation (:class:`LiveCurve`: a figure updated in place in a notebook, a printed line
elsewhere), and returns a :class:`DemoRun`, whose :meth:`DemoRun.clip` films the learned gait.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from quadlab.runs.config import RunConfig, make_env
from quadlab.util.quick import is_quick

if TYPE_CHECKING:
    from quadlab.measure.rollout import Rollout
    from quadlab.studies.clips import Clip

#: Budget of the live run outside quick mode, in steps (so that it learns whatever the
#: machine's load). At 600k, 8 of 10 seeds had first run 100 m (at 360k to 561k steps);
#: seeds 0 and 1 had not (``python -m quadlab.bench live``, 2026-12-19), hence 800k.
DEMO_STEPS = 800_000
#: Steps between the live run's evaluations (one 50 s episode each).
DEMO_EVAL_EVERY = 20_000
#: The live run's seed (``python -m quadlab.bench live`` checks that it, and at least 9 of 10
#: seeds, run 100 m within :data:`DEMO_STEPS`). On 2026-12-19 seeds 1-9 did, at 360k to 741k
#: steps, and seed 0 did not (57.6 m at 800k); 2 is the lowest seed that got there with a
#: margin (401k steps).
DEMO_SEED = 2


def demo_config(gait: str = "gallop", algo: str = "ppo", **overrides: Any) -> RunConfig:
    """A short live training run.

    Outside quick mode: :data:`DEMO_STEPS` steps of ``algo`` (PPO by default, the learner
    that learns a gait in minutes; ``"sac"`` gives the paper's learner, which needs far longer),
    one full-length evaluation episode every :data:`DEMO_EVAL_EVERY` steps, no checkpoints.
    In quick mode: :meth:`RunConfig.quick <quadlab.runs.config.RunConfig.quick>` (seconds).
    ``overrides`` are applied first (in quick mode the quick budgets then win, as with
    :func:`quadlab.runs.config.default_config`).
    """
    if is_quick():
        return RunConfig(gait=gait, algo=algo, **{"seed": DEMO_SEED, **overrides}).quick()
    settings = {
        "seed": DEMO_SEED,
        "total_steps": DEMO_STEPS,
        "eval_every": DEMO_EVAL_EVERY,
        "eval_episodes": 1,
        "checkpoint_every": DEMO_STEPS,
        **overrides,
    }
    return RunConfig(gait=gait, algo=algo, **settings)


class LiveCurve:
    """Redraws a run's learning curve (distance per evaluation against wall time) after every
    evaluation: in a notebook, one figure updated in place; elsewhere (or with
    ``figure=False``), one printed line per evaluation. Pass it as ``on_evaluation``.
    ``episode_s``, the evaluation episodes' length in simulated seconds, labels the distance
    axis ("distance in 5 s (m)" for a quick run's 100-step episodes)."""

    def __init__(
        self, title: str, target: float | None = 100.0, figure: bool | None = None, episode_s: float | None = None
    ) -> None:
        self.title, self.target = title, target
        #: The y-axis label: the distance of one evaluation episode, in its length when known
        #: (``episode_s``, simulated seconds; :func:`train_demo` passes the run's own).
        self.ylabel = "distance per evaluation (m)" if episode_s is None else f"distance in {episode_s:g} s (m)"
        self.figure = _in_notebook() if figure is None else bool(figure)
        self.lines: list[str] = []
        self._handle: Any = None
        self._started = time.perf_counter()
        if self.figure:
            import matplotlib.pyplot as plt
            from IPython.display import display

            self.fig, self.ax = plt.subplots(figsize=(6.4, 2.4), dpi=150)
            plt.close(self.fig)  # shown through the display handle only, not again by the backend
            self._handle = display(self.fig, display_id=True)

    def __call__(self, history: list[dict]) -> None:
        curve = _curve(history)
        last = curve.iloc[-1]
        line = f"{int(last['timesteps']):>9,} steps  {last['wall_time']:6.0f} s  distance {last['distance']:6.1f} m"
        self.lines.append(line)
        if not self.figure:
            print(line, flush=True)
            return
        ax = self.ax
        ax.clear()
        ax.plot(curve["wall_time"] / 60, curve["distance"], marker="o", ms=3)
        if self.target is not None:
            ax.axhline(self.target, color="0.5", ls="--", lw=1, label=f"{self.target:g} m")
            ax.legend(loc="lower right", fontsize="small")
        ax.set_xlabel("wall time (min)")
        ax.set_ylabel(self.ylabel)
        ax.set_title(f"{self.title}: {line.split('distance')[1].strip()} after {last['wall_time']:.0f} s")
        self.fig.tight_layout()
        self._handle.update(self.fig)


def _in_notebook() -> bool:
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and "IPKernelApp" in shell.config


def _curve(history: list[dict] | pd.DataFrame) -> pd.DataFrame:
    frame = pd.DataFrame(history)
    return (
        frame.groupby("timesteps", sort=True)
        .agg(distance=("distance", "mean"), wall_time=("wall_time", "max"))
        .reset_index()
    )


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

    def first_reach(self, metres: float = 100.0) -> tuple[float, float]:
        """``(wall seconds, steps)`` of the first evaluation that ran ``metres``; NaNs if none did."""
        from quadlab.analysis.curves import time_to_reach

        reach = time_to_reach(self.history, metres).iloc[0]
        return float(reach["wall_time"]), float(reach["timesteps"])

    def clip(self, seconds: float | None = None, size: tuple[int, int] = (320, 240)) -> Clip:
        """A video of the learned gait (``seconds`` after a short warm-up; 2 s in quick mode,
        5 s otherwise), for :func:`quadlab.studies.clips.show_clips`."""
        from quadlab.measure.render import render_episode
        from quadlab.runs.config import make_env
        from quadlab.studies.clips import Clip

        seconds = (2.0 if is_quick() else 5.0) if seconds is None else float(seconds)
        env = make_env(self.config, render_mode="rgb_array", width=int(size[0]), height=int(size[1]))
        skip = int(round(1.0 / env.dt))
        frames, _ = render_episode(self.policy, env, seed=0, steps=skip + int(round(seconds / env.dt)))
        env.close()
        title = f"{self.config.gait}: the live run's policy after {self.config.total_steps:,} steps"
        return Clip(self.config.gait, frames[skip + 1 :], 1.0 / env.dt, "learned", title, self.config.run_id)


def train_demo(config: RunConfig, threads: int = 1, live: bool | LiveCurve = True) -> DemoRun:
    """Train ``config`` with :func:`quadlab.runs.training.train_run` in a temporary folder (results
    and checkpoints are deleted afterwards; nothing is written into the repository) with
    ``threads`` torch threads, as the sweep does, and return what it produced. With ``live``
    (default), the learning curve is redrawn after every evaluation (:class:`LiveCurve`)."""
    import torch

    from quadlab.runs.results import load_final_rollouts, load_history, load_policy
    from quadlab.runs.training import train_run

    curve = live if isinstance(live, LiveCurve) else None
    if live and curve is None:
        env = make_env(config)  # for the length of an episode in seconds, the curve's label
        curve = LiveCurve(f"live run ({config.gait})", episode_s=config.episode_steps * env.dt)
        env.close()
    previous = torch.get_num_threads()
    torch.set_num_threads(int(threads))
    try:
        with tempfile.TemporaryDirectory(prefix="quadlab-demo-") as tmp:
            results, cache = Path(tmp) / "results", Path(tmp) / "cache"
            manifest = train_run(config, results, cache, progress=False, on_evaluation=curve)
            history = load_history([config], results)
            rollouts = load_final_rollouts(config, results)
            policy = load_policy(results / config.run_id)
    finally:
        torch.set_num_threads(previous)
    return DemoRun(config, history, manifest, rollouts, policy)


__all__ = [
    "DEMO_STEPS",
    "DEMO_EVAL_EVERY",
    "DEMO_SEED",
    "DemoRun",
    "LiveCurve",
    "demo_config",
    "train_demo",
]
