"""Run a list of training runs: locally on every core, or on a Ray cluster.

Local: a process pool with one worker per core, each limited to one torch thread (a SAC
gradient step on small networks gains little from a second thread, and two-thread BLAS
collapses when the other core is busy). Finished runs (verified by checksum) are skipped;
interrupted runs resume from their last checkpoint.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import shutil
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from quadlab.runs.checkpoints import default_cache_dir
from quadlab.runs.config import RunConfig
from quadlab.util.validate import integer

BACKENDS = ("local", "ray")


def _worker_init() -> None:
    import torch

    torch.set_num_threads(1)
    os.environ.setdefault("OMP_NUM_THREADS", "1")


def _train(args: tuple[dict[str, Any], str, str, bool, int]) -> dict[str, Any]:
    from quadlab.runs.training import train_run

    cfg_dict, results_dir, cache_dir, progress, position = args
    _worker_init()
    return train_run(RunConfig.from_dict(cfg_dict), results_dir, cache_dir, progress=progress, position=position)


def _clean_stale_temporaries(results_dir: Path) -> None:
    # Folders of runs that were being assembled when a previous sweep was killed.
    for tmp in results_dir.glob(".*.tmp-*"):
        shutil.rmtree(tmp, ignore_errors=True)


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


def default_workers() -> int:
    """Runs at a time when none is asked for: one single-threaded process per core."""
    return os.cpu_count() or 1


def sweep(configs: list[RunConfig], results_dir: str | Path = "results", cache_dir: str | Path | None = None,
          workers: int | None = None, backend: str = "local", address: str | None = None,
          progress: bool = True, on_done: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """Train every run of ``configs`` that is not complete yet; return the new manifests."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; allowed: {list(BACKENDS)}")
    if workers is not None:
        workers = integer("workers", workers)
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    cache = str(Path(cache_dir) if cache_dir else default_cache_dir())
    _clean_stale_temporaries(results_dir)
    # Seed-major order: every condition gets its first seed before any gets a second, so a
    # sweep stopped early still covers the whole grid.
    order = {id(c): i for i, c in enumerate(configs)}
    todo = sorted(pending_runs(configs, results_dir), key=lambda c: (c.seed, order[id(c)]))
    if not todo:
        return []
    if backend == "ray":
        return _sweep_ray(todo, results_dir, cache, address, on_done)
    workers = min(workers or default_workers(), len(todo))
    jobs = [(cfg.to_dict(), str(results_dir), cache, progress, i % workers) for i, cfg in enumerate(todo)]
    done = []
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_worker_init) as pool:
        futures = [pool.submit(_train, job) for job in jobs]
        for future in as_completed(futures):
            manifest = future.result()
            done.append(manifest)
            if on_done:
                on_done(manifest)
    return done


def _sweep_ray(todo: list[RunConfig], results_dir: Path, cache: str, address: str | None,
               on_done: Callable[[dict[str, Any]], None] | None) -> list[dict[str, Any]]:
    try:
        import ray
    except ImportError:
        raise RuntimeError("the Ray backend needs Ray: pip install 'quadlab[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        ray.init(address=address, include_dashboard=False, log_to_driver=False,
                 runtime_env={"env_vars": {"QUADLAB_QUICK": os.environ.get("QUADLAB_QUICK", "0")}})
    try:
        remote = ray.remote(num_cpus=1)(_train)
        pending = [remote.remote((cfg.to_dict(), str(results_dir.resolve()), cache, False, 0)) for cfg in todo]
        done = []
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            manifest = ray.get(ready[0])
            done.append(manifest)
            if on_done:
                on_done(manifest)
        return done
    finally:
        if started_here:
            ray.shutdown()
