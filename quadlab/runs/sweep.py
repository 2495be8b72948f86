"""Run a list of training runs: locally on every core, or on a Ray cluster.

Local: a process pool with one worker per core, each limited to one torch thread (a SAC
gradient step on small networks gains little from a second thread, and two-thread BLAS
collapses when the other core is busy). Finished runs (verified by checksum) are skipped;
interrupted runs resume from their last checkpoint.

Sweeps may share a results folder and a cache: each run is trained by the process that holds
its lock (see :mod:`quadlab.runs.training`), and the others skip it and say so on stderr.
A run that fails does not stop the others: the sweep trains and keeps every run it can and
then raises one :class:`SweepError` that names every failed run with its reason (its
traceback is printed on stderr when it fails, unless the reason is the machine's, such as a
full disk). A later sweep retries only those runs. A run folder that does not verify is one
such failure: it is left as it is (remove it to train the run again), and the other runs train.

A killed process may leave lock files and temporary folders in the results folder and, if it
was killed between writing a run's result and clearing its checkpoints, those checkpoints in
the cache; every sweep removes what no live process holds, finished runs' leftovers included.
"""

from __future__ import annotations

import errno
import multiprocessing as mp
import os
import socket
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import suppress
from pathlib import Path
from typing import Any

from quadlab.runs.checkpoints import CheckpointRefused, default_cache_dir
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


#: Errors of the machine, not of the code: a full disk or quota, a read-only file system, a
#: path the file system cannot hold.
_SYSTEM_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.ENAMETOOLONG)


def system_problem(err: BaseException) -> str | None:
    """A one-line reason if ``err`` is the machine's: a disk that is full, over quota or
    read-only, or a name too long (an ``OSError``), or torch's writer failing with "unexpected
    pos", which is how a full disk shows when it saves; else None."""
    if isinstance(err, OSError) and err.errno in _SYSTEM_ERRNOS:
        name = str(err.filename) if err.filename is not None else ""
        shown = name if len(name) <= 160 else f"{name[:80]}...{name[-60:]} ({len(name)} characters)"
        return f"{os.strerror(err.errno)}" + (f": {shown}" if shown else "")
    if isinstance(err, RuntimeError) and "unexpected pos" in str(err):  # torch.save's zip writer
        return f"a file could not be written completely ({_one_line(err)[:160]}); is the disk full?"
    return None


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
    except CheckpointRefused as err:  # the run's own checkpoint, refused in one line: no traceback
        return {"run_id": cfg.run_id, "outcome": "failed", "reason": _one_line(err)}
    except Exception as err:
        problem = system_problem(err)
        if problem is not None:  # the machine's problem, not a bug: no traceback
            return {"run_id": cfg.run_id, "outcome": "failed", "reason": problem}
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


def _clean_stale_temporaries(results_dir: Path, cache: Path | None = None, finished: Sequence[RunConfig] = ()) -> None:
    """Remove what killed processes left in the results folder: half-assembled run folders
    (``.<run_id>.tmp-<pid>``) and lock files (``.<run_id>.lock``) of runs that nobody trains
    now; and in ``cache``, the checkpoints and checkpoint locks of ``finished`` runs (a process
    killed after writing a run's result but before clearing them leaves them for good
    otherwise). Whether anybody holds a run is told by its lock, not by the pid in the name:
    pids are reused, and on a cluster they are another machine's."""
    from quadlab.runs.checkpoints import Checkpoints
    from quadlab.runs.training import remove_temporaries, run_lock_path

    # Best effort (OSError: a folder this process may read but not change): leftovers cost
    # space, not correctness.
    if results_dir.is_dir():
        for path in [*results_dir.glob(".*.tmp-*"), *results_dir.glob(".*.lock")]:
            run_id = path.name[1:].rsplit(".tmp-", 1)[0] if ".tmp-" in path.name else path.name[1 : -len(".lock")]
            # Taking the lock proves its holder gone; releasing it removes the lock file.
            with suppress(LockHeld, OSError), exclusive_lock(run_lock_path(results_dir, run_id)):
                remove_temporaries(results_dir, run_id)
    if cache is None:
        return
    for cfg in finished:
        checkpoints = Checkpoints(cache / "checkpoints" / cfg.run_id)
        if checkpoints.root.exists() or checkpoints.lock_path.exists():
            with suppress(LockHeld, OSError), exclusive_lock(checkpoints.lock_path):
                checkpoints.clear()  # the run's result is verified: its checkpoints are spent


def pending_runs(
    configs: list[RunConfig], results_dir: str | Path, corrupt: dict[str, str] | None = None
) -> list[RunConfig]:
    """Runs without a complete result; complete ones are verified. A folder that does not
    verify raises, or with ``corrupt`` (a dict) is entered there (run id -> one-line reason)
    and is neither pending nor complete, so that one bad folder does not stop a sweep."""
    from quadlab.runs.results import ResultMismatch, verify_run

    results_dir = Path(results_dir)
    todo = []
    for cfg in configs:
        folder = results_dir / cfg.run_id
        if folder.exists():
            try:
                verify_run(folder)
            except ResultMismatch as err:
                if corrupt is None:
                    raise
                corrupt[cfg.run_id] = f"{err}; the folder is left as it is: remove it to train the run again"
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
    if backend == "ray" and address is not None:
        check_ray_address(address)  # before anything else: Ray itself retries for minutes
    for what, folder in (("results_dir", results_dir), ("cache_dir", cache_dir)):
        if isinstance(folder, str) and not folder.strip():  # Path("") would be the working folder
            raise ValueError(f"{what} is an empty path; give a folder (. for the working folder)")
    results_dir = Path(results_dir)
    # Seed-major order: every condition gets its first seed before any gets a second, so a
    # sweep stopped early still covers the whole grid.
    order = {id(c): i for i, c in enumerate(configs)}
    corrupt: dict[str, str] = {}
    todo = sorted(pending_runs(configs, results_dir, corrupt), key=lambda c: (c.seed, order[id(c)]))
    for run_id, why in corrupt.items():
        _note(f"skipped {run_id}: {why}")
    finished = [c for c in configs if c not in todo and c.run_id not in corrupt]
    cache_root = Path(cache_dir) if cache_dir else default_cache_dir()
    if not todo:  # leftovers of finished runs only (no cache folder is made for them)
        _clean_stale_temporaries(results_dir, cache_root if cache_root.is_dir() else None, finished)
        if corrupt:
            raise SweepError(corrupt, [], len(corrupt))
        return []
    writable_folder(results_dir, "results")
    cache = str(writable_folder(cache_root, "cache"))
    _clean_stale_temporaries(results_dir, Path(cache), finished)
    outcomes = _Outcomes(len(todo) + len(corrupt), on_done)
    outcomes.failures.update(corrupt)  # reported with the others at the end; the rest trains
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


#: Seconds to wait for a Ray cluster's address to answer before refusing it.
RAY_CONNECT_TIMEOUT_S = 10.0
# What a client sends first on an HTTP/2 connection; Ray's head (GCS, and the ray:// client
# server) speaks gRPC over HTTP/2 and answers with a SETTINGS frame (frame type 4).
_HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n"
_HTTP2_SETTINGS = 0x4


def check_ray_address(address: str, timeout: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """Refuse, in one line, a Ray address (``HOST:PORT`` or ``ray://HOST:PORT``) where nothing
    answers as Ray's gRPC server within ``timeout`` seconds: ``ray.init`` would retry it for
    minutes. A TCP connection alone proves little (a proxy or firewall may accept it), so the
    server must also answer HTTP/2's opening. ``"auto"`` and ``"local"`` are left to Ray."""
    if address in ("auto", "local"):
        return
    rest = address.removeprefix("ray://")
    host, sep, port_text = rest.rpartition(":")
    host = host.strip("[]")  # an IPv6 address in brackets
    if not sep or not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise ValueError(f"--address {address!r} must be HOST:PORT (or ray://HOST:PORT, auto, local)")
    deadline = time.monotonic() + timeout
    try:
        with socket.create_connection((host, int(port_text)), timeout=timeout) as conn:
            conn.settimeout(max(deadline - time.monotonic(), 0.01))
            conn.sendall(_HTTP2_PREFACE)
            head = b""
            while len(head) < 9:  # one frame header: length (3), type (1), flags (1), stream (4)
                chunk = conn.recv(9 - len(head))
                if not chunk:
                    break
                head += chunk
    except OSError as err:
        why = "timed out" if isinstance(err, TimeoutError) else (err.strerror or str(err) or type(err).__name__)
        raise ValueError(
            f"--address {address}: no Ray cluster answers there ({why}, waited at most {timeout:g} s); "
            "is the head node started (ray start --head) and the port open?"
        ) from None
    if len(head) < 9 or head[3] != _HTTP2_SETTINGS:
        raise ValueError(
            f"--address {address}: no Ray cluster answers there (the port accepts connections but does not "
            "speak gRPC); is it the head node's GCS port (6379) or its ray:// client port (10001)?"
        )


def _sweep_ray(todo: list[RunConfig], results_dir: Path, cache: str, address: str | None, outcomes: _Outcomes) -> None:
    try:
        import ray
    except ImportError:
        raise RuntimeError("the Ray backend needs Ray: pip install 'quadlab[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        try:
            ray.init(
                address=address,
                include_dashboard=False,
                log_to_driver=False,
                runtime_env={"env_vars": {"QUADLAB_QUICK": os.environ.get("QUADLAB_QUICK", "0")}},
            )
        except ConnectionError as err:  # something answered, but not a Ray cluster
            raise ValueError(f"--address {address}: Ray could not connect ({_one_line(err)})") from None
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
