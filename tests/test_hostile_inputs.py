"""Hostile input that used to give a silently wrong result or a raw traceback, and now gives a
clear one-line error or the correct result (issue 28, section 4): gait maps, YAML and Python
grid files, damaged result folders, a full disk, long names, a closed pipe, wrong types at the
API, values without bounds, an empty --results, an unreachable Ray cluster, a corrupt run in a
sweep, a stale lock of a finished run, learners without data.

The run folders are copies of a shipped result, read in full mode.
"""

from __future__ import annotations

import errno
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import assert_user_error, cli

from quadlab.cli import build_parser, main
from quadlab.runs.config import RunConfig
from quadlab.runs.experiments import experiment_configs
from quadlab.sim.constants import BODY_NAMES
from quadlab.sim.env import PlanarQuadrupedEnv
from quadlab.sim.gaits import MAX_GAIT_ENTRY, GaitMap
from quadlab.sim.model import build_model

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "results"
RUN = "gallop-v3-default-s0-3706c11a"  # in the gait-spec and springs experiments


@pytest.fixture(autouse=True)
def full_mode(monkeypatch):
    monkeypatch.setenv("QUADLAB_QUICK", "0")


@pytest.fixture
def results(tmp_path):
    folder = tmp_path / "results"
    shutil.copytree(SHIPPED / RUN, folder / RUN)
    return folder


def _rechecksum(folder: Path, name: str) -> None:
    """Record the file's new checksum in the manifest, as if the damage had been made there."""
    path = folder / "manifest.json"
    m = json.loads(path.read_text())
    m["files"][name] = hashlib.sha256((folder / name).read_bytes()).hexdigest()
    path.write_text(json.dumps(m))


# -- gait maps -------------------------------------------------------------------------------


def test_entries_near_the_float_limit_are_refused_not_turned_into_nan():
    now = np.zeros((12, 6))
    now[0, 0], now[0, 1] = 1e308, -1e308  # finite, but inf - inf = nan for the action (1, 1)
    with pytest.raises(ValueError, match=r"^GaitMap.now entries must be at most 1000 in magnitude, got 1e\+308 at"):
        GaitMap("huge", now)
    with pytest.raises(ValueError, match=r"^GaitMap.delayed entries must be at most 1000"):
        GaitMap("huge", np.eye(12, 6), delayed=now, delay=1)


def test_the_largest_entries_give_a_finite_reward_and_applied_controls_in_range():
    now = np.zeros((12, 6))
    now[:6] = MAX_GAIT_ENTRY * np.eye(6)
    now[6:] = -MAX_GAIT_ENTRY * np.eye(6)
    env = PlanarQuadrupedEnv(gait=GaitMap("loud", now))
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(np.full(6, 0.9))
    assert math.isfinite(reward) and np.all(np.abs(env.data.ctrl) <= 1.0)
    assert info["energy_index"] <= 12.0


def test_a_gait_maps_arrays_are_read_only_copies():
    mine = np.eye(12, 6)
    delayed = np.zeros((12, 6))
    g = GaitMap("mine", mine, delayed=delayed, delay=2)
    mine[0, 0] = 5.0  # the caller's array stays the caller's
    assert g.now[0, 0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        g.now[0, 0] = math.nan
    with pytest.raises(ValueError, match="read-only"):
        g.now *= 5
    with pytest.raises(ValueError, match="read-only"):
        g.delayed[0, 0] = 1.0


def test_applied_controls_are_clipped_whatever_the_map_holds():
    g = GaitMap("gallop-like", np.vstack([np.eye(6), np.eye(6)]))
    object.__setattr__(g, "now", 5 * np.vstack([np.eye(6), np.eye(6)]))  # forced past every check
    u = g.mapper()(np.ones(6))
    assert np.all(u == 1.0) and float(u @ u) == 12.0


def test_a_map_that_is_not_numbers_is_refused_in_one_line():
    with pytest.raises(ValueError, match=r"^GaitMap.now must be a \(12, action_dim\) array of numbers, got"):
        GaitMap("text", [["a"] * 6] * 12)


# -- YAML grids ------------------------------------------------------------------------------


def _grid_error(tmp_path, text: str) -> str:
    path = tmp_path / "grid.yaml"
    path.write_text(text)
    with pytest.raises(ValueError) as info:
        experiment_configs(str(path), quick=False)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: "), message
    return message


@pytest.mark.parametrize(
    "text, words",
    [
        ("seeds: [0]\ngrid: {gait: [gallop]}\ngrid: {gait: [trot]}\n", ["the key 'grid' is given twice", "2 and 3"]),
        ("seeds: [0]\nbase:\n  gait: trot\n  gait: none\nconditions: [{}]\n", ["the key 'gait' of base", "3 and 4"]),
        ("conditions: [{gait: trot, gait: none}]\n", ["the key 'gait' of conditions[0] is given twice"]),
        ("seeds: [007, 010]\ngrid: {gait: [gallop]}\n", ["seeds[0] = 007", "leading zero", "octal"]),
        ("seeds: [1, 010]\ngrid: {gait: [gallop]}\n", ["seeds[1] = 010", "octal (8)", "decimal (10)"]),
        ("base: {target_speed: 3:00}\ngrid: {gait: [gallop]}\n", ["base.target_speed = 3:00", "base-60", "(180)"]),
        ("base: {total_steps: 1_000}\ngrid: {gait: [gallop]}\n", ["base.total_steps = 1_000", "underscores"]),
        ("grid: {gait: [gallop], target_speed: [3, 4_0.5]}\n", ["grid.target_speed[1] = 4_0.5"]),
        ("base: {target_speed: !!float fast}\ngrid: {gait: [gallop]}\n", ["base.target_speed = fast", "float"]),
    ],
)
def test_grid_files_that_yaml_reads_otherwise_than_they_look_are_refused(tmp_path, text, words):
    message = _grid_error(tmp_path, text)
    for word in words:
        assert word in message, (word, message)


def test_grid_files_are_read_as_yaml_12_writes_numbers(tmp_path):
    path = tmp_path / "grid.yaml"
    path.write_text(
        "name: '007'\nseeds: [0, 7]\nbase: {learning_rate: 1e-3, target_speed: 4, energy_weight: .5}\n"
        "grid: {gait: [gallop, 'none']}\n"
    )
    configs = experiment_configs(str(path), quick=False)
    assert {(c.gait, c.seed, c.learning_rate, c.target_speed, c.energy_weight) for c in configs} == {
        (g, s, 0.001, 4.0, 0.5) for g in ("gallop", "none") for s in (0, 7)
    }
    # "yes" is no boolean in YAML 1.2: text, refused as a gait like any other unknown one
    assert "unknown gait 'yes'" in _grid_error(tmp_path, "grid: {gait: [yes]}\n")


def test_a_grid_nested_too_deeply_is_refused_in_one_line(tmp_path):
    assert "nested too deeply" in _grid_error(tmp_path, "grid: " + "[" * 5000 + "]" * 5000 + "\n")


def test_seeds_of_2_to_the_32_are_refused_by_grids_runconfig_and_the_cli(tmp_path, capsys):
    assert "seeds: 4294967296 is too large; a seed must be <= 4294967295" in _grid_error(
        tmp_path, "seeds: [0, 4294967296]\ngrid: {gait: [gallop]}\n"
    )
    with pytest.raises(ValueError, match=r"^seed must be an integer >= 0 and <= 4294967295, got 4294967296$"):
        RunConfig(seed=2**32)
    assert RunConfig(seed=2**32 - 1).seed == 2**32 - 1
    code, _, err = cli(capsys, "train", "--seed", 2**32, "--results", tmp_path / "r")
    assert_user_error(code, err, "train", "--seed must be an integer >= 0 and <= 4294967295")


# -- Python grid files -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "body, words",
    [
        ("import sys\nsys.exit(0)\n", ["exited (SystemExit: 0) instead of defining CONFIGS"]),
        ("import sys\nsys.exit('stop')\n", ["SystemExit: 'stop'"]),
        ("x = 1\nCONFIGS = [1 / 0]\n", ["failed at line 2: ZeroDivisionError: division by zero"]),
        ("import not_a_module_anywhere\n", ["at line 1: ModuleNotFoundError"]),
        ("CONFIGS = [\n", ["SyntaxError"]),
        ("raise KeyError('gait')\n", ["KeyError: 'gait'"]),
    ],
)
@pytest.mark.parametrize("command", ["sweep", "status", "claims"])
def test_python_grid_files_that_exit_or_raise_are_reported_in_one_line(tmp_path, capsys, body, words, command):
    grid = tmp_path / "grid.py"
    grid.write_text(body)
    (tmp_path / "results").mkdir()
    code, out, err = cli(capsys, command, grid, "--results", tmp_path / "results")
    assert_user_error(code, err, command, str(grid), *words)


def test_that_python_grid_files_are_run_is_documented():
    import quadlab.cli
    import quadlab.runs.experiments

    assert "A Python grid file is **run**" in quadlab.runs.experiments.__doc__
    assert ".py" in quadlab.cli.__doc__ and "run as a Python script" in quadlab.cli.__doc__
    sub = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    for command in ("sweep", "status", "claims"):
        assert "a .py file is run" in " ".join(sub[command].format_help().split())


# -- damaged result folders ------------------------------------------------------------------


def _deep_manifest(folder: Path) -> None:
    (folder / "manifest.json").write_text('{"config": ' * 200_000 + "1" + "}" * 200_000)


def test_a_manifest_nested_200000_levels_deep_is_one_line_in_status_evaluate_and_claims(results, capsys):
    _deep_manifest(results / RUN)
    code, out, err = cli(capsys, "status", "springs", "--results", results, "--cache", results.parent / "c")
    assert code == 0 and "Traceback" not in err and "nested too deeply" in out and "corrupt" in out
    code, _, err = cli(capsys, "evaluate", results / RUN, "--episodes", 1)
    assert_user_error(code, err, "evaluate", "manifest.json", "nested too deeply")
    code, _, err = cli(capsys, "claims", "springs", "--results", results)
    assert_user_error(code, err, "claims", "nested too deeply")


@pytest.mark.parametrize(
    "content, word",
    [
        (b"\x00\xff\x00 not a table at all \xfe", "history.csv"),
        (b"a,b\n1,2\n", "columns"),
        (b"", "does not read as a table"),
    ],
    ids=["binary", "other-columns", "empty"],
)
def test_a_damaged_history_with_an_updated_checksum_is_one_line(results, capsys, content, word):
    (results / RUN / "history.csv").write_bytes(content)
    _rechecksum(results / RUN, "history.csv")
    code, _, err = cli(capsys, "claims", "springs", "--results", results)
    assert_user_error(code, err, "claims", RUN, word)


def test_a_history_with_text_in_a_number_column_is_one_line(results, capsys):
    path = results / RUN / "history.csv"
    lines = path.read_text().splitlines()
    cells = lines[1].split(",")
    cells[-1] = "lots"
    path.write_text("\n".join([lines[0], ",".join(cells), *lines[2:]]) + "\n")
    _rechecksum(results / RUN, "history.csv")
    code, _, err = cli(capsys, "claims", "springs", "--results", results)
    assert_user_error(code, err, "claims", RUN, "not numbers in column 'return'")


@pytest.mark.parametrize(
    "damage",
    [lambda b: b"PK\x03\x04" + b"\x00" * 64, lambda b: b[: len(b) // 2], lambda b: b"not a zip file"],
    ids=["zip-header-only", "cut-short", "text"],
)
def test_a_damaged_rollouts_file_with_an_updated_checksum_is_one_line(results, capsys, damage):
    path = results / RUN / "rollouts.npz"
    path.write_bytes(damage(path.read_bytes()))
    _rechecksum(results / RUN, "rollouts.npz")
    code, _, err = cli(capsys, "claims", "springs", "--results", results)
    assert_user_error(code, err, "claims", "rollouts.npz", "does not read as recorded rollouts")


# -- a full disk, long names, a closed pipe ----------------------------------------------------


@pytest.mark.parametrize(
    "error, words",
    [
        (OSError(errno.ENOSPC, "No space left on device", "/cache/checkpoints/x/step-200/replay.npz"), ["No space"]),
        (RuntimeError("[enforce fail at inline_container.cc:664] . unexpected pos 4416 vs 4304"), ["disk full"]),
        (OSError(errno.EDQUOT, "Disk quota exceeded", "/results/x/policy.pt"), ["quota", "policy.pt"]),
    ],
    ids=["enospc-cache", "torch-unexpected-pos", "quota"],
)
def test_a_full_disk_while_training_is_one_line(tmp_path, capsys, monkeypatch, error, words):
    import quadlab.runs.training

    def fail(*args, **kwargs):
        raise error

    monkeypatch.setattr(quadlab.runs.training, "train_run", fail)
    code, _, err = cli(capsys, "train", "--quick", "--results", tmp_path / "r", "--cache", tmp_path / "c")
    assert_user_error(code, err, "train", *words)


def test_a_full_disk_in_a_sweep_worker_is_a_failure_without_traceback(monkeypatch):
    import importlib

    import quadlab.runs.training

    sweep_module = importlib.import_module("quadlab.runs.sweep")  # the package exports a function sweep

    def fail(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", "/results/.x.tmp-1/rollouts.npz")

    monkeypatch.setattr(quadlab.runs.training, "train_or_verify", fail)
    monkeypatch.setattr(sweep_module, "_worker_init", lambda: None)
    outcome = sweep_module._train((RunConfig().to_dict(), "/results", "/cache", False, 0))
    assert outcome["outcome"] == "failed" and "traceback" not in outcome
    assert outcome["reason"] == f"{os.strerror(errno.ENOSPC)}: /results/.x.tmp-1/rollouts.npz"


def test_run_ids_stay_short_enough_for_a_file_name_and_its_lock_and_temporary(tmp_path, capsys):
    masses = {name: 1.2345678901234567 for name in BODY_NAMES}
    cfg = RunConfig(gait="delayed-gallop", gait_delay=999, target_speed=3.0999999046325684, body_masses=masses,
                    stiffness_scale=0.7000000000000001, damping_scale=0.30000000000000004,
                    energy_weight=0.30000000000000004, seed=2**32 - 1)  # fmt: skip
    assert len(cfg.condition) > 255 and len(cfg.run_id) <= 200
    other = RunConfig(**{**cfg.to_dict(), "energy_weight": 0.4})
    assert other.run_id != cfg.run_id  # the cut label still ends with the settings' hash
    for name in (cfg.run_id, f".{cfg.run_id}.lock", f".{cfg.run_id}.tmp-4194304"):
        (tmp_path / name).mkdir()  # the file system takes every name made of the id
    grid = tmp_path / "long.py"
    grid.write_text(f"from quadlab.runs.config import RunConfig\nCONFIGS = [RunConfig.from_dict({cfg.to_dict()!r})]\n")
    code, out, err = cli(capsys, "status", grid, "--results", tmp_path, "--cache", tmp_path / "c")
    assert code == 0 and "corrupt" in out and err == ""  # the folder made above has no manifest


@pytest.mark.parametrize("option", ["--results", "--cache"])
def test_paths_beyond_the_file_systems_limits_are_refused_before_any_work(capsys, option):
    for path, words in (("x/" * 2500, "a path of 5000 characters; at most 4095"), ("a" * 300, "a name of 300 bytes")):
        with pytest.raises(SystemExit) as info:
            main(["status", "gait-spec", option, path])
        assert info.value.code == 2
        last = capsys.readouterr().err.strip().splitlines()[-1]
        assert last.startswith("quadlab status: error: argument") and words in last, last


def test_a_grid_file_name_too_long_to_look_up_is_one_line(tmp_path, capsys):
    code, _, err = cli(capsys, "status", "a" * 300 + ".yaml", "--results", tmp_path)
    assert_user_error(code, err, "status", "cannot be looked up (File name too long)")


def test_a_reader_that_goes_away_ends_the_command_quietly(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "quadlab.cli", "status", "gait-spec", "--results", str(SHIPPED)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "QUADLAB_QUICK": "0", "QUADLAB_CACHE": str(tmp_path)},
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # `| head` that has read enough: every write now fails with EPIPE
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141 and err == ""


def test_a_broken_pipe_inside_the_command_is_quiet_too(monkeypatch, capsys):
    class Gone:
        def write(self, text):
            raise BrokenPipeError(errno.EPIPE, "Broken pipe")

        def flush(self):
            raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", Gone())
    assert main(["status", "gait-spec", "--results", str(SHIPPED)]) == 141
    assert capsys.readouterr().err == ""


# -- wrong types at the API --------------------------------------------------------------------


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda: build_model(body_masses=[("torso", 40.0)]), "body_masses must be a mapping"),
        (lambda: PlanarQuadrupedEnv(body_masses=[40.0]), "body_masses must be a mapping"),
        (lambda: build_model(joints={"lh_thigh": 5.0}), "joints['lh_thigh'] must be a mapping of property"),
        (lambda: build_model(joints=[("lh_thigh", {"damping": 1})]), "joints must be a mapping"),
        (lambda: RunConfig(body_masses=[40.0, 2.0]), "body_masses must be a mapping of body name"),
    ],
)
def test_wrong_types_for_the_body_are_one_line_errors(call, words):
    with pytest.raises(ValueError) as info:
        call()
    assert words in str(info.value) and "\n" not in str(info.value)


def test_wrong_types_at_the_analysis_and_training_api_are_one_line_errors(tmp_path):
    from quadlab.analysis import claims_table
    from quadlab.runs.training import train_run

    with pytest.raises(ValueError, match=r"^history must be a pandas DataFrame \(load_history\), got NoneType$"):
        claims_table(None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^rollouts must be a mapping of run id to rollouts or None, got list$"):
        claims_table(pd.DataFrame(), [])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^the run must be a RunConfig, got dict \(for a dict of settings: Run"):
        train_run({"gait": "trot"}, tmp_path)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^experiment must be a name or a grid file's path"):
        experiment_configs(None)  # type: ignore[arg-type]
    assert not any(tmp_path.iterdir())  # nothing made


# -- values without bounds -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "settings, message",
    [
        ({"target_speed": 1e300}, "target_speed must be a finite number >= 0 and <= 30, got 1e+300"),
        ({"energy_weight": 1e300}, "energy_weight must be a finite number >= 0 and <= 100, got 1e+300"),
        ({"target_speed": "5_0"}, "target_speed must be a finite number >= 0 and <= 30, got '5_0'"),
        ({"learning_rate": " 1e-3"}, "learning_rate must be a finite number > 0, got ' 1e-3'"),
        ({"ent_coef": "auto_1_0"}, "ent_coef must be 'auto', 'auto_<initial value > 0>' or a finite number > 0, "),
        ({"gamma": 10**400}, "gamma must be a finite number > 0 and <= 1, got 1000000000000000000000"),
    ],
)
def test_values_that_would_fail_mid_training_are_refused_when_the_run_is_made(settings, message):
    with pytest.raises(ValueError) as info:
        RunConfig(**settings)
    assert str(info.value).startswith(message) and "\n" not in str(info.value)


def test_the_bounds_themselves_are_accepted_and_plain_text_numbers_still_read():
    assert RunConfig(target_speed=30, energy_weight=100).target_speed == 30.0
    assert RunConfig(target_speed="5").target_speed == 5.0 and RunConfig(ent_coef="auto_0.5").ent_coef == "auto_0.5"
    env = PlanarQuadrupedEnv(gait="trot", target_speed=30, energy_weight=100, frame_skip=100, episode_steps=2)
    env.reset(seed=0)
    _, reward, *_ = env.step(np.ones(6))
    assert math.isfinite(reward) and reward >= -30 - 100 * 12 - 1


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"frame_skip": 10**9}, "frame_skip must be a positive integer and <= 100, got 1000000000"),
        ({"target_speed": 1e300}, "target_speed must be a finite number >= 0 and <= 30, got 1e+300"),
        ({"energy_weight": 1e300}, "energy_weight must be a finite number >= 0 and <= 100, got 1e+300"),
    ],
)
def test_the_environment_refuses_them_too_before_allocating_anything(kwargs, message):
    start = time.perf_counter()
    with pytest.raises(ValueError) as info:
        PlanarQuadrupedEnv(**kwargs)
    assert str(info.value) == message and time.perf_counter() - start < 5


# -- other faults ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["status", "gait-spec", "--results", ""],
        ["sweep", "gait-spec", "--cache", ""],
        ["train", "--results", ""],
        ["figures", "gait-spec", "-o", ""],
    ],
)
def test_an_empty_path_is_refused_not_read_as_the_working_folder(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "an empty path" in capsys.readouterr().err.strip().splitlines()[-1]
    assert not any(tmp_path.iterdir())  # nothing written into the working folder


def test_an_empty_results_folder_is_refused_by_the_library_too(tmp_path, monkeypatch):
    from quadlab.runs.sweep import sweep

    monkeypatch.chdir(tmp_path)
    for kwargs in ({"results_dir": ""}, {"results_dir": "r", "cache_dir": " "}):
        with pytest.raises(ValueError, match=r"_dir is an empty path; give a folder"):
            sweep([RunConfig().quick()], **kwargs)
    assert not any(tmp_path.iterdir())


def test_an_unreachable_ray_address_is_refused_in_seconds_not_minutes(tmp_path, capsys):
    import socket
    import threading

    from quadlab.runs.sweep import check_ray_address, sweep

    start = time.perf_counter()
    with pytest.raises(ValueError, match=r"^--address 127.0.0.1:1: no Ray cluster answers there \(Connection refused"):
        sweep([RunConfig().quick()], tmp_path / "r", tmp_path / "c", backend="ray", address="127.0.0.1:1")
    assert not (tmp_path / "r").exists()  # refused before anything was made
    with socket.create_server(("127.0.0.1", 0)) as silent:  # accepts (the kernel's backlog), never answers
        address = f"127.0.0.1:{silent.getsockname()[1]}"
        with pytest.raises(ValueError, match=r"no Ray cluster answers there \(timed out, waited at most 0.5 s\)"):
            check_ray_address(address, timeout=0.5)
    assert time.perf_counter() - start < 10

    with socket.create_server(("127.0.0.1", 0)) as grpc_like:  # answers HTTP/2 as Ray's GCS does

        def answer() -> None:
            conn, _ = grpc_like.accept()
            with conn:
                conn.recv(24)
                conn.sendall(b"\x00\x00\x00\x04\x00\x00\x00\x00\x00")

        threading.Thread(target=answer, daemon=True).start()
        check_ray_address(f"ray://127.0.0.1:{grpc_like.getsockname()[1]}", timeout=5)
    with pytest.raises(ValueError, match=r"must be HOST:PORT"):
        check_ray_address("my-cluster")
    check_ray_address("auto")  # Ray's own: left to Ray
    code, _, err = cli(capsys, "sweep", "gait-spec", "--address", "127.0.0.1:1", "--results", tmp_path / "r")
    assert_user_error(code, err, "sweep", "--address 127.0.0.1:1 is only used with --backend ray")


def _tiny(**kw) -> RunConfig:
    """A SAC run that trains in well under a second (the worker's start costs more)."""
    return RunConfig(
        total_steps=60, eval_every=60, eval_episodes=1, episode_steps=10, checkpoint_every=1000,
        batch_size=8, buffer_size=100, learning_starts=30, hidden=(8,), **kw,
    )  # fmt: skip


def test_one_corrupt_run_folder_does_not_block_the_sweep(tmp_path, capfd):
    from quadlab.runs.sweep import SweepError, sweep

    results, cache = tmp_path / "results", tmp_path / "cache"
    bad, good = _tiny(gait="trot"), _tiny(gait="gallop")
    (results / bad.run_id).mkdir(parents=True)
    (results / bad.run_id / "manifest.json").write_text("[1, 2]")
    with pytest.raises(SweepError) as info:
        sweep([bad, good], results, cache, workers=1, progress=False)
    assert set(info.value.failures) == {bad.run_id} and "remove it to train the run again" in str(info.value)
    assert [m["run_id"] for m in info.value.done] == [good.run_id]
    assert (results / good.run_id / "manifest.json").is_file()
    assert (results / bad.run_id / "manifest.json").read_text() == "[1, 2]"  # left as it is
    assert "Traceback" not in capfd.readouterr().err


def test_a_kill_between_the_final_rename_and_the_checkpoint_clear_leaves_nothing_for_good(results):
    from quadlab.runs.sweep import sweep
    from quadlab.util.io import LockHeld, exclusive_lock

    cache = results.parent / "cache"
    cfg = RunConfig(gait="gallop", seed=0)
    assert cfg.run_id == RUN
    stale = [results / f".{RUN}.lock", cache / "checkpoints" / f".{RUN}.lock"]
    for lock in stale:
        lock.parent.mkdir(parents=True, exist_ok=True)
        lock.write_text("pid 4000000 on a-machine-that-was-killed\n")
    (cache / "checkpoints" / RUN / "step-20000").mkdir(parents=True)
    assert sweep([cfg], results, cache, progress=False) == []  # nothing to train...
    assert not any(p.exists() for p in stale) and not (cache / "checkpoints" / RUN).exists()  # ...and no leftovers
    # a lock that a live process holds stays
    (cache / "checkpoints" / RUN / "step-20000").mkdir(parents=True)
    with exclusive_lock(stale[1]):
        sweep([cfg], results, cache, progress=False)
        assert (cache / "checkpoints" / RUN).exists()
        with pytest.raises(LockHeld):
            with exclusive_lock(stale[1]):
                pass


def test_learners_without_data_are_not_said_to_agree():
    from quadlab.analysis import claims_table
    from quadlab.analysis.tables import learners_side_by_side
    from quadlab.runs.config import HISTORY_COLUMNS

    empty = claims_table(pd.DataFrame(columns=["run_id", "condition", "seed", *HISTORY_COLUMNS]))
    assert set(empty["verdict"]) == {"no data"}
    assert set(learners_side_by_side({"SAC": empty, "PPO": empty})["learners agree"]) == {"no data"}


@pytest.mark.parametrize("flag", ["--from", "--to"])
def test_fetch_results_refuses_an_empty_path(flag, capsys):
    from quadlab.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main(["fetch-results", flag, ""])
    assert exit_info.value.code == 2
    assert "an empty path" in capsys.readouterr().err
