"""Sweeps that meet: two at once on one results folder, an unwritable folder, failing runs."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from helpers import sweep_command

from quadlab.runs.config import RunConfig
from quadlab.runs.results import verify_run
from quadlab.runs.sweep import sweep, sweep_summary
from quadlab.runs.training import train_run

ROOT = Path(__file__).resolve().parent.parent


def quick(**kw):
    return RunConfig(**kw).quick()


def _wait_for(path: Path, proc: subprocess.Popen, timeout: float = 120) -> None:
    deadline = time.time() + timeout
    while not path.exists():
        if proc.poll() is not None:
            pytest.fail(f"the process ended (rc {proc.returncode}) before {path} appeared")
        if time.time() > deadline:
            pytest.fail(f"{path} never appeared")
        time.sleep(0.1)


def _leftovers(results: Path) -> list[str]:
    return sorted(p.name for p in results.glob(".*"))


def test_a_lock_is_refused_while_held_and_leaves_no_file(tmp_path):
    from quadlab.util.io import LockHeld, exclusive_lock

    path = tmp_path / "locks" / ".run.lock"
    with exclusive_lock(path):
        with pytest.raises(LockHeld, match=f"^{path} is held by pid {os.getpid()} on "):
            with exclusive_lock(path):
                pass
    assert not path.exists(), "released, the lock file is removed"
    path.write_text("pid 1 on elsewhere\n")  # left by a killed holder: taken over
    with exclusive_lock(path):
        assert path.read_text().startswith(f"pid {os.getpid()} ")
    assert not path.exists()


# A run that stays in training for as long as the test needs: it pauses, with its locks held,
# right after its first progress note (step 200).
_HOLDER = textwrap.dedent("""
    import ast, sys, time
    from quadlab.runs import training
    from quadlab.runs.config import RunConfig

    original = training.Checkpoints.write_progress

    def write_then_pause(self, steps, wall_time):
        original(self, steps, wall_time)
        time.sleep(600)

    training.Checkpoints.write_progress = write_then_pause
    training.train_run(RunConfig.from_dict(ast.literal_eval(sys.argv[1])), sys.argv[2], sys.argv[3], progress=False)
""")


def test_a_sweep_skips_a_run_that_another_process_is_training(tmp_path, capfd):
    """A second sweep leaves a run that another process is training, and that process's
    half-assembled result folder, alone; it trains the rest and says what it skipped. Once
    that process is gone (killed), the next sweep resumes the run and removes its leftovers."""
    busy, free = quick(gait="trot", seed=0), quick(gait="gallop", seed=0)
    results, cache = tmp_path / "results", tmp_path / "cache"
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLDER, repr(busy.to_dict()), str(results), str(cache)],
        cwd=ROOT,
        start_new_session=True,
    )
    try:
        _wait_for(cache / "checkpoints" / busy.run_id / "progress.json", holder)
        # what the holder would be writing when it assembles its result, and what a killed
        # process left of the other run
        in_progress = results / f".{busy.run_id}.tmp-{holder.pid}"
        (in_progress / "history.csv").parent.mkdir(parents=True)
        (in_progress / "history.csv").write_text("timesteps\n")
        dead = subprocess.run(
            [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
        ).stdout.strip()
        (results / f".{free.run_id}.tmp-{dead}").mkdir()

        done = sweep([busy, free], results, cache, workers=1, progress=False)

        assert [m["run_id"] for m in done] == [free.run_id], "only the free run is trained"
        verify_run(results / free.run_id)
        assert not (results / busy.run_id).exists()
        assert (in_progress / "history.csv").exists(), "another process's result in progress is kept"
        assert not (results / f".{free.run_id}.tmp-{dead}").exists(), "a dead process's leftover is removed"
        err = capfd.readouterr().err
        assert busy.run_id in err and "another process" in err, err
    finally:
        os.killpg(holder.pid, signal.SIGKILL)
        holder.wait()

    done = sweep([busy, free], results, cache, workers=1, progress=False)
    assert [m["run_id"] for m in done] == [busy.run_id]
    verify_run(results / busy.run_id)
    assert _leftovers(results) == [], "no temporary folder or lock file is left"


def test_two_sweeps_of_one_grid_at_once_train_each_run_once(tmp_path):
    """Two ``quadlab sweep`` processes on one grid, results folder and cache: both end without
    error, each run is trained by one of them, every run verifies, nothing temporary is left."""
    grid = tmp_path / "grid.yaml"
    grid.write_text("seeds: [0]\ngrid: {gait: [gallop, trot]}\n")
    results, cache = tmp_path / "results", tmp_path / "cache"
    cmd = sweep_command(grid, results, cache, "--quick", "--workers", "1", "--no-progress")
    first = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The second starts while the first trains its first run.
    _wait_for(cache / "checkpoints", first)
    second = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    outputs = [p.communicate(timeout=300) for p in (first, second)]
    for p, (_, err) in zip((first, second), outputs):
        assert p.returncode == 0, err[-3000:]

    from quadlab.runs.experiments import experiment_configs

    configs = experiment_configs(str(grid), quick=True)
    assert len(configs) == 2
    trained = " ".join(out for out, _ in outputs)
    # Neither run was complete when either sweep started; one that ends first may see the other
    # still training (not "already complete", as the summary once said).
    for out, _ in outputs:
        assert "runs trained, 0 were already complete" in out.strip().splitlines()[-1], out
    for cfg in configs:
        verify_run(results / cfg.run_id)
        assert trained.count(f"done {cfg.run_id} ") == 1, trained
    assert _leftovers(results) == [], "no temporary folder or lock file is left"


def _under_a_file(tmp_path: Path, name: str) -> Path:
    """A folder that cannot be made, for root too: its parent is a regular file."""
    blocker = tmp_path / f"{name}-is-a-file"
    blocker.write_text("")
    return blocker / name


@pytest.mark.parametrize("entry", ["train_run", "sweep"])
def test_an_unwritable_results_or_cache_folder_is_refused_before_training(tmp_path, entry):
    cfg = quick(seed=1)

    def call(results, cache):
        if entry == "train_run":
            return train_run(cfg, results, cache, progress=False)
        return sweep([cfg], results, cache, workers=1, progress=False)

    for kind in ("results", "cache"):
        bad = _under_a_file(tmp_path, kind)
        folders = {"results": tmp_path / "results", "cache": tmp_path / "cache", kind: bad}
        start = time.perf_counter()
        with pytest.raises(ValueError, match=f"^{kind} folder {bad} is not writable") as err:
            call(folders["results"], folders["cache"])
        assert "\n" not in str(err.value)
        assert time.perf_counter() - start < 2, "refused up front, not after training"
        assert not (tmp_path / "cache" / "checkpoints" / cfg.run_id).exists(), "nothing was trained"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_results_folder_is_refused_before_training(tmp_path):
    results = tmp_path / "results"
    results.mkdir(mode=0o500)
    try:
        with pytest.raises(ValueError, match=f"^results folder {results} is not writable"):
            train_run(quick(seed=1), results, tmp_path / "cache", progress=False)
    finally:
        results.chmod(0o700)


def test_the_cli_names_an_unwritable_results_folder(tmp_path):
    bad = _under_a_file(tmp_path, "results")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "quadlab.cli",
            "sweep",
            "gait-spec",
            "--quick",
            "--results",
            str(bad),
            "--cache",
            str(tmp_path / "cache"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("quadlab sweep: error: ") and str(bad) in lines[0], r.stderr


def _break(cache: Path, cfg: RunConfig) -> None:
    """Make ``cfg`` fail while it trains: a file where its checkpoint folder must go."""
    (cache / "checkpoints").mkdir(parents=True, exist_ok=True)
    (cache / "checkpoints" / cfg.run_id).write_text("not a folder\n")


def _check_failures(err, good: RunConfig, bad: list[RunConfig], results: Path) -> None:
    lines = str(err).splitlines()
    assert lines[0] == f"{len(bad)} of {len(bad) + 1} runs failed:", lines
    assert sorted(line.split(":")[0].strip() for line in lines[1:]) == sorted(c.run_id for c in bad)
    assert all("FileExistsError" in line for line in lines[1:]), lines
    from quadlab.runs.sweep import SweepError

    assert isinstance(err, SweepError) and isinstance(err, ValueError)
    assert set(err.failures) == {c.run_id for c in bad}
    assert [m["run_id"] for m in err.done] == [good.run_id]
    verify_run(results / good.run_id)  # the good run finished and was kept
    assert _leftovers(results) == []


def test_a_sweep_with_failing_runs_finishes_the_rest_and_names_every_failure(tmp_path):
    results, cache = tmp_path / "results", tmp_path / "cache"
    bad = [quick(gait="gallop", seed=0), quick(gait="trot", seed=0)]
    good = quick(gait="none", seed=0)
    for cfg in bad:
        _break(cache, cfg)
    with pytest.raises(Exception) as info:
        sweep([*bad, good], results, cache, workers=1, progress=False)
    _check_failures(info.value, good, bad, results)
    # a later sweep retries only the failed runs
    from quadlab.runs.sweep import pending_runs

    assert {c.run_id for c in pending_runs([*bad, good], results)} == {c.run_id for c in bad}


@pytest.mark.slow
def test_the_ray_backend_names_every_failure_too(tmp_path):
    pytest.importorskip("ray")
    results, cache = tmp_path / "results", tmp_path / "cache"
    bad = [quick(gait="gallop", seed=0), quick(gait="trot", seed=0)]
    good = quick(gait="none", seed=0)
    for cfg in bad:
        _break(cache, cfg)
    with pytest.raises(Exception) as info:
        sweep([*bad, good], results, cache, backend="ray", progress=False)
    _check_failures(info.value, good, bad, results)


def test_the_sweep_summary_tells_trained_complete_and_other_processes_runs_apart():
    assert sweep_summary(5, 2, 3, 0) == "3 runs trained, 2 were already complete"
    assert sweep_summary(5, 1, 2, 1) == (
        "2 runs trained, 1 were already complete, 1 finished by another process meanwhile, "
        "1 still without a result (another process is training them)"
    )
    with pytest.raises(ValueError, match="do not add up: total 2, already 2, trained 1, left 0"):
        sweep_summary(2, 2, 1, 0)
