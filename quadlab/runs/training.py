"""Train one run, top to bottom: build the learner, evaluate on a schedule, checkpoint,
resume after a crash, and write the result folder.

:func:`train_run` trains a :class:`~quadlab.runs.config.RunConfig` with its learner
(Stable-Baselines3's SAC, :mod:`quadlab.runs.sac`, the paper's; or PPO over many environments,
:mod:`quadlab.runs.ppo`; see :mod:`quadlab.runs.learners`), evaluates the deterministic
policy every ``eval_every`` steps on a separate environment, checkpoints every
``checkpoint_every`` steps into a cache folder outside git (:mod:`quadlab.runs.checkpoints`),
resumes from the latest checkpoint after a crash, and finally writes the run's result
folder (:mod:`quadlab.runs.results`) under a temporary name that is renamed when complete.

Two processes never train one run at once: while a run trains, its process holds two locks,
``<results>/.<run_id>.lock`` (the result folder and its temporary ``.<run_id>.tmp-<pid>``) and
``<cache>/checkpoints/.<run_id>.lock`` (its checkpoints), so sweeps that share either folder
meet safely; a run whose lock is taken raises :class:`RunBusy` instead of training.
"""

from __future__ import annotations

import glob
import shutil
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from quadlab.measure.metrics import rollout_metrics
from quadlab.measure.rollout import run_episode
from quadlab.runs import results
from quadlab.runs.checkpoints import Checkpoints, default_cache_dir
from quadlab.runs.config import HISTORY_METRICS, RunConfig, eval_seed, make_env
from quadlab.runs.learners import learner
from quadlab.runs.provenance import git_commit, timestamp
from quadlab.sim.env import PlanarQuadrupedEnv
from quadlab.util.io import LockHeld, exclusive_lock, writable_folder


def evaluate_policy_rows(
    model, env: PlanarQuadrupedEnv, cfg: RunConfig, timesteps: int, wall_time: float, return_rollouts: bool = False
):
    """Deterministic evaluation episodes: history rows (and the rollouts if asked). ``model``
    is anything with ``predict`` (for PPO: the policy with its normalisation,
    :func:`quadlab.runs.ppo.current_policy`).

    Without rollouts to return, the episodes skip the physics-rate contacts (no history
    column reads them; same trajectory, and a quarter less time per evaluation)."""
    seeds = [eval_seed(cfg.seed, k) for k in range(cfg.eval_episodes)]
    base: Any = env.unwrapped
    substep_contacts = getattr(base, "substep_contacts", True)
    base.substep_contacts = substep_contacts and return_rollouts
    try:
        rollouts = [run_episode(model, env, seed=seed)[0] for seed in seeds]
    finally:
        base.substep_contacts = substep_contacts
    rows = []
    for k, (seed, r) in enumerate(zip(seeds, rollouts)):
        m = rollout_metrics(r)
        rows.append(
            {
                "timesteps": timesteps,
                "wall_time": wall_time,
                "episode": k,
                "eval_seed": seed,
                **{name: m[name] for name in HISTORY_METRICS},
            }
        )
    return (rows, rollouts) if return_rollouts else rows


# -- training -----------------------------------------------------------------------------


def _callback(
    cfg: RunConfig,
    eval_env,
    history: list,
    checkpoints: Checkpoints,
    clock: dict,
    progress: bool,
    position: int,
    segments: list[dict],
    resumed_at: int | None = None,
    on_evaluation: Callable[[list[dict]], None] | None = None,
):
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    impl = learner(cfg.algo)
    on_policy = cfg.algo == "ppo"
    per_rollout = cfg.ppo_n_envs * cfg.ppo_n_steps if on_policy else 1  # steps between rollout starts

    class EvaluateAndCheckpoint(BaseCallback):
        """Evaluate every ``eval_every`` steps and checkpoint every ``checkpoint_every``.

        SAC steps one environment at a time: it evaluates after every ``eval_every``-th step
        and checkpoints before the next. PPO's steps come ``ppo_n_envs`` at a time and its
        policy changes only between rollouts, so it evaluates and checkpoints at the start of
        the first rollout at or after each multiple (and evaluates once more at the end).
        """

        def _on_training_start(self) -> None:
            self.evaluated = int(self.model.num_timesteps) // cfg.eval_every
            self.bar = tqdm(
                total=cfg.total_steps,
                initial=int(self.model.num_timesteps),
                desc=cfg.run_id[:40],
                position=position,
                leave=False,
                disable=not progress,
                mininterval=2.0,
                unit="step",
            )

        def _evaluate(self, steps: int) -> None:
            rows = evaluate_policy_rows(impl.current_policy(self.model), eval_env, cfg, steps, clock["elapsed"]())
            history.extend(rows)
            checkpoints.write_progress(steps, clock["elapsed"]())
            self.bar.set_postfix(distance=f"{np.mean([r['distance'] for r in rows]):.1f}")
            self.evaluated = steps // cfg.eval_every
            if on_evaluation is not None:
                on_evaluation(history)

        def _on_step(self) -> bool:
            steps = int(self.model.num_timesteps)
            self.bar.update(self.training_env.num_envs)
            if not on_policy and steps % cfg.eval_every == 0:
                self._evaluate(steps)
            return True

        def _on_rollout_start(self) -> None:
            # Between two environment steps (SAC, train_freq=1: before each one) or two
            # rollouts (PPO, after the update) the model, its buffers, the environments and the
            # random generators agree; nothing of the next step is done yet.
            steps = int(self.model.num_timesteps)
            if on_policy and steps // cfg.eval_every > self.evaluated:
                self._evaluate(steps)
            # Due when the steps since the last rollout start crossed a multiple (SAC's
            # rollouts are one step, so that is every multiple itself).
            due = steps // cfg.checkpoint_every > (steps - per_rollout) // cfg.checkpoint_every
            if due and 0 < steps < cfg.total_steps and steps != resumed_at:
                checkpoints.save(self.model, history, clock["elapsed"](), segments)

        def _on_training_end(self) -> None:
            steps = int(self.model.num_timesteps)
            if on_policy and steps // cfg.eval_every > self.evaluated:
                self._evaluate(steps)
            self.bar.close()

    return EvaluateAndCheckpoint()


class RunBusy(ValueError):
    """Another process is training this run: it holds the run's lock."""


def run_lock_path(results_dir: Path, run_id: str) -> Path:
    """The lock held while ``run_id`` is trained into ``results_dir`` (removed on release)."""
    return Path(results_dir) / f".{run_id}.lock"


def remove_temporaries(results_dir: Path, run_id: str) -> None:
    """Remove the run's half-assembled result folders (``.<run_id>.tmp-<pid>``); only for the
    holder of the run's lock, as no other process may be writing them then."""
    for tmp in Path(results_dir).glob(f".{glob.escape(run_id)}.tmp-*"):
        shutil.rmtree(tmp, ignore_errors=True)


def train_run(
    cfg: RunConfig,
    results_dir: str | Path,
    cache_dir: str | Path | None = None,
    progress: bool = True,
    position: int = 0,
    on_evaluation: Callable[[list[dict]], None] | None = None,
    restart: bool = False,
) -> dict[str, Any]:
    """Train ``cfg`` (or resume it) and write its result folder ``results_dir/<run_id>``.

    Returns the run's manifest. A run whose folder is already complete and verified is not
    trained again. Raises ``ValueError`` before training if the results or cache folder is not
    writable, :class:`RunBusy` if another process is training the run, and
    :class:`~quadlab.runs.checkpoints.CheckpointRefused` if its checkpoint is not a whole one of
    this run (altered, cut short, another run's, an older format); ``restart=True`` discards the
    checkpoint, whatever it is, and trains from step 0. ``on_evaluation``, if given, is called
    with the history so far (a list of row dicts) after every evaluation, e.g. to redraw a
    learning curve while the run trains.
    """
    return train_or_verify(cfg, results_dir, cache_dir, progress, position, on_evaluation, restart)[0]


def train_or_verify(
    cfg: RunConfig,
    results_dir: str | Path,
    cache_dir: str | Path | None = None,
    progress: bool = True,
    position: int = 0,
    on_evaluation: Callable[[list[dict]], None] | None = None,
    restart: bool = False,
) -> tuple[dict[str, Any], bool]:
    """:func:`train_run`, and whether this call trained the run (``False``: it was complete)."""
    if not isinstance(cfg, RunConfig):  # a dict would fail later on a missing attribute
        raise ValueError(
            f"the run must be a RunConfig, got {type(cfg).__name__} (for a dict of settings: RunConfig.from_dict(...))"
        )
    results_dir = Path(results_dir)
    final = results_dir / cfg.run_id
    if final.exists():
        return results.verify_run(final), False
    writable_folder(results_dir, "results")
    cache = writable_folder(cache_dir or default_cache_dir(), "cache")
    checkpoints = Checkpoints(cache / "checkpoints" / cfg.run_id, cfg)
    with ExitStack() as held:
        for lock in (run_lock_path(results_dir, cfg.run_id), checkpoints.lock_path):
            try:
                held.enter_context(exclusive_lock(lock))
            except LockHeld as err:
                raise RunBusy(f"run {cfg.run_id} is being trained by another process ({err})") from None
        if final.exists():  # finished by the process that held the lock before us
            return results.verify_run(final), False
        remove_temporaries(results_dir, cfg.run_id)  # left by a killed process
        try:
            if restart:  # asked for: whatever the checkpoint holds is discarded
                checkpoints.clear()
            return _train_claimed(cfg, final, checkpoints, progress, position, on_evaluation), True
        finally:
            remove_temporaries(results_dir, cfg.run_id)  # a failed write leaves no half folder


@contextmanager
def _unchecked_distributions() -> Iterator[None]:
    """Turn off torch's argument checks of distributions (``validate_args``) while learning.

    SB3 builds a ``Normal`` for every batch, and checking its mean and spread for NaN costs a
    few per cent of a PPO run; the checks only raise, so the numbers are the same bits. A NaN
    action still fails loudly, in the environment's own action check."""
    import torch

    before = torch.distributions.Distribution._validate_args
    torch.distributions.Distribution.set_default_validate_args(False)
    try:
        yield
    finally:
        torch.distributions.Distribution.set_default_validate_args(before)


def _train_claimed(
    cfg: RunConfig,
    final: Path,
    checkpoints: Checkpoints,
    progress: bool,
    position: int,
    on_evaluation: Callable[[list[dict]], None] | None = None,
) -> dict[str, Any]:
    """Train (or resume) and write the run; the caller holds the run's locks."""
    import torch

    eval_env = make_env(cfg)
    latest = checkpoints.latest()
    if latest is not None:
        model, history, wall_before, segments = checkpoints.load(latest, cfg)
    else:
        model, history, wall_before, segments = learner(cfg.algo).make_model(cfg), [], 0.0, []
    start = time.perf_counter()
    clock = {"elapsed": lambda: wall_before + time.perf_counter() - start}
    commit = git_commit()  # the code that trains, not whatever is checked out at the end
    # One segment per process that trained the run: when it started, from which step, and
    # with which code, so a run resumed across sessions records every commit it ran under.
    resumed_at = int(model.num_timesteps) if latest is not None else None
    segments = [*segments, {"started": timestamp(), "from_steps": int(model.num_timesteps), "commit": commit}]

    remaining = cfg.total_steps - int(model.num_timesteps)
    if remaining > 0:
        with _unchecked_distributions():
            model.learn(
                total_timesteps=remaining,
                reset_num_timesteps=latest is None,
                callback=_callback(
                    cfg, eval_env, history, checkpoints, clock, progress, position, segments, resumed_at, on_evaluation
                ),
            )
    train_wall = clock["elapsed"]()

    steps = int(model.num_timesteps)  # PPO ends at a whole rollout, at or after total_steps
    _, rollouts = evaluate_policy_rows(
        learner(cfg.algo).current_policy(model), eval_env, cfg, steps, train_wall, return_rollouts=True
    )
    manifest = results.write_run(
        final,
        cfg,
        model,
        history,
        rollouts,
        commit=commit,
        timings={
            "started": segments[0]["started"] or segments[-1]["started"],
            "finished": timestamp(),
            "train_wall_s": train_wall,
            "steps": steps,
            "steps_per_s": steps / train_wall if train_wall else None,
            "torch_threads": torch.get_num_threads(),
            "resumed_from_steps": [seg["from_steps"] for seg in segments[1:]],
            "segments": segments,
        },
    )
    checkpoints.clear()
    return manifest
