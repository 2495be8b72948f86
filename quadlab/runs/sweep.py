"""Run a list of training runs: locally on every core, or on a Ray cluster.

Local: a process pool with one worker per core, each limited to one torch thread (a SAC
gradient step on small networks gains little from a second thread, and two-thread BLAS
collapses when the other core is busy). Finished runs (verified by checksum) are skipped;
interrupted runs resume from their last checkpoint.

Sweeps may share a results folder and a cache: each run is trained by the process that holds
its lock (see :mod:`quadlab.runs.training`), and the others skip it and say so on stderr.
A run that fails does not stop the others: the sweep trains and keeps every run it can and
then raises one :class:`SweepError` that names every failed run with its reason (its
traceback is printed on stderr when it fails). A later sweep retries only those runs.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
import traceback
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import suppress
from pathlib import Path
from typing import Any

from quadlab.runs.checkpoints import default_cache_dir
from quadlab.runs.config import RunConfig
from quadlab.runs.provenance import timestamp
from quadlab.util.io import LockHeld, exclusive_lock, writable_folder
from quadlab.util.validate import integer

BACKENDS = ("local", "ray")


class SweepError(ValueError):
    """Some runs of a sweep failed; the others were trained and kept.

    ``failures`` maps each failed run id to a one-line reason; ``done`` holds the manifests
    of the runs that this sweep trained.
    """

    def __init__(self, failures: dict[str, str], done: list[dict[str, Any]], total: int) -> None:
        lines = [f"{len(failures)} of {total} runs failed:"] + [f"  {rid}: {why}" for rid, why in failures.items()]
        super().__init__("\n".join(lines))
        self.failures, self.done = failures, done


def _worker_init() -> None:
    import torch

    torch.set_num_threads(1)
    os.environ.setdefault("OMP_NUM_THREADS", "1")


def _one_line(err: BaseException) -> str:
    text = str(err).strip()
    return f"{type(err).__name__}: {text.splitlines()[0]}" if text else type(err).__name__


def _train(args: tuple[dict[str, Any], str, str, bool, int]) -> dict[str, Any]:
    """Train one run in a worker. The outcome comes back as plain data (``trained``,
    ``complete``, ``busy`` or ``failed``), so that both backends report it alike and no
    exception has to survive pickling."""
    from quadlab.runs.training import RunBusy, train_or_verify

    cfg_dict, results_dir, cache_dir, progress, position = args
    _worker_init()
    cfg = RunConfig.from_dict(cfg_dict)
    try:
        manifest, trained = train_or_verify(cfg, results_dir, cache_dir, progress=progress, position=position)
    except RunBusy as err:
        return {"run_id": cfg.run_id, "outcome": "busy", "reason": str(err)}
    except Exception as err:
        return {
            "run_id": cfg.run_id,
            "outcome": "failed",
            "reason": _one_line(err),
            "traceback": traceback.format_exc(),
        }
    return {"run_id": cfg.run_id, "outcome": "trained" if trained else "complete", "manifest": manifest}


def _note(message: str) -> None:
    print(f"{timestamp()} {message}", file=sys.stderr, flush=True)


class _Outcomes:
    """What the runs of one sweep came to, reported as each arrives."""

    def __init__(self, total: int, on_done: Callable[[dict[str, Any]], None] | None) -> None:
        self.total, self.on_done = total, on_done
        self.done: list[dict[str, Any]] = []
        self.failures: dict[str, str] = {}

    def add(self, outcome: dict[str, Any]) -> None:
        run_id, kind = outcome["run_id"], outcome["outcome"]
        if kind == "trained":
            self.done.append(outcome["manifest"])
            if self.on_done:
                self.on_done(outcome["manifest"])
        elif kind == "complete":
            _note(f"skipped: run {run_id} was finished meanwhile by another process")
        elif kind == "busy":
            _note(f"skipped: {outcome['reason']}")
        else:
            self.failures[run_id] = outcome["reason"]
            _note(f"failed {run_id}: {outcome['reason']}\n{outcome.get('traceback', '')}".rstrip())

    def add_crash(self, run_id: str, err: BaseException) -> None:
        """A worker that died instead of answering (killed, out of memory, a lost Ray node)."""
        self.add({"run_id": run_id, "outcome": "failed", "reason": _one_line(err)})

    def result(self) -> list[dict[str, Any]]:
        if self.failures:
            raise SweepError(self.failures, self.done, self.total)
        return self.done


def _clean_stale_temporaries(results_dir: Path) -> None:
    """Remove what killed processes left in the results folder: half-assembled run folders
    (``.<run_id>.tmp-<pid>``) and lock files (``.<run_id>.lock``) of runs that nobody trains
    now. Whether anybody does is told by the run's lock, not by the pid in the name: pids are
    reused, and on a cluster they are another machine's."""
    from quadlab.runs.training import remove_temporaries, run_lock_path

    for path in [*results_dir.glob(".*.tmp-*"), *results_dir.glob(".*.lock")]:
        run_id = path.name[1:].rsplit(".tmp-", 1)[0] if ".tmp-" in path.name else path.name[1 : -len(".lock")]
        # Taking the lock proves its holder gone; releasing it removes the lock file.
        with suppress(LockHeld), exclusive_lock(run_lock_path(results_dir, run_id)):
            remove_temporaries(results_dir, run_id)


def pending_runs(configs: list[RunConfig], results_dir: str | Path) -> list[RunConfig]:
    """Runs without a complete result; complete ones are verified (a bad one raises)."""
    from quadlab.runs.results import verify_run

    results_dir = Path(results_dir)
    todo = []
    for cfg in configs:
        folder = results_dir / cfg.run_id
        if folder.exists():
            verify_run(folder)
        else:
            todo.append(cfg)
    return todo


def sweep_summary(total: int, already: int, trained: int, left: int) -> str:
    """The last line of a sweep: of ``total`` runs, how many it ``trained``, how many were
    ``already`` complete when it started, how many another process finished meanwhile (the
    rest), and how many are ``left`` without a result (another process still trains them)."""
    others = total - already - trained - left
    if min(already, trained, left, others) < 0:
        raise ValueError(f"run counts do not add up: total {total}, already {already}, trained {trained}, left {left}")
    parts = [f"{trained} runs trained", f"{already} were already complete"]
    if others:
        parts.append(f"{others} finished by another process meanwhile")
    if left:
        parts.append(f"{left} still without a result (another process is training them)")
    return ", ".join(parts)


def default_workers() -> int:
    """Runs at a time when none is asked for: one single-threaded process per core."""
    return os.cpu_count() or 1


def sweep(
    configs: list[RunConfig],
    results_dir: str | Path = "results",
    cache_dir: str | Path | None = None,
    workers: int | None = None,
    backend: str = "local",
    address: str | None = None,
    progress: bool = True,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Train every run of ``configs`` that is not complete yet; return the manifests of the
    runs this sweep trained (``on_done`` is called with each as it finishes).

    Runs that another process is training are skipped. Raises ``ValueError`` before any
    training if the results or cache folder is not writable, and :class:`SweepError` at the
    end if any run failed (the others are trained and kept all the same).
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; allowed: {list(BACKENDS)}")
    if workers is not None:
        workers = integer("workers", workers)
    results_dir = Path(results_dir)
    # Seed-major order: every condition gets its first seed before any gets a second, so a
    # sweep stopped early still covers the whole grid.
    order = {id(c): i for i, c in enumerate(configs)}
    todo = sorted(pending_runs(configs, results_dir), key=lambda c: (c.seed, order[id(c)]))
    if not todo:
        return []
    writable_folder(results_dir, "results")
    cache = str(writable_folder(Path(cache_dir) if cache_dir else default_cache_dir(), "cache"))
    _clean_stale_temporaries(results_dir)
    outcomes = _Outcomes(len(todo), on_done)
    if backend == "ray":
        _sweep_ray(todo, results_dir, cache, address, outcomes)
        return outcomes.result()
    workers = min(workers or default_workers(), len(todo))
    jobs = {cfg.run_id: (cfg.to_dict(), str(results_dir), cache, progress, i % workers) for i, cfg in enumerate(todo)}
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_worker_init) as pool:
        futures = {pool.submit(_train, job): run_id for run_id, job in jobs.items()}
        for future in as_completed(futures):
            try:
                outcome = future.result()
            except Exception as err:  # the worker died (BrokenProcessPool); _train catches the rest
                outcomes.add_crash(futures[future], err)
            else:
                outcomes.add(outcome)
    return outcomes.result()


def _sweep_ray(todo: list[RunConfig], results_dir: Path, cache: str, address: str | None, outcomes: _Outcomes) -> None:
    try:
        import ray
    except ImportError:
        raise RuntimeError("the Ray backend needs Ray: pip install 'quadlab[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        ray.init(
            address=address,
            include_dashboard=False,
            log_to_driver=False,
            runtime_env={"env_vars": {"QUADLAB_QUICK": os.environ.get("QUADLAB_QUICK", "0")}},
        )
    try:
        remote = ray.remote(num_cpus=1)(_train)
        # Absolute paths: the workers do not share the driver's working directory.
        folders = (str(results_dir.resolve()), str(Path(cache).resolve()))
        refs = {remote.remote((cfg.to_dict(), *folders, False, 0)): cfg.run_id for cfg in todo}
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            try:
                outcome = ray.get(ready[0])
            except Exception as err:  # the worker or its node died; _train catches the rest
                outcomes.add_crash(refs[ready[0]], getattr(err, "cause", None) or err)
            else:
                outcomes.add(outcome)
    finally:
        if started_here:
            ray.shutdown()
