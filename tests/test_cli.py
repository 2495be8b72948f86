"""The ``quadlab`` command on bad input: one line ``quadlab <command>: error: ...`` on stderr,
exit status 2, no traceback, and nothing trained or rendered first.

The run folders are copies of a shipped result (training one would take far longer); they
are read in full mode, since the shipped runs are not quick-mode runs.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import assert_user_error, cli

from quadlab.cli import build_parser, main
from quadlab.runs.config import RunConfig
from quadlab.runs.results import ResultMismatch, read_manifest, run_state, verify_run

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "results"
RUN = "gallop-v3-default-s0-3706c11a"  # in the gait-spec and springs experiments
OTHER = "gallop-v3-min-s0-d80d8ad7"  # in springs


@pytest.fixture(autouse=True)
def full_mode(monkeypatch):
    monkeypatch.setenv("QUADLAB_QUICK", "0")


@pytest.fixture
def results(tmp_path):
    """A results folder with two verified runs of the springs experiment."""
    folder = tmp_path / "results"
    for run in (RUN, OTHER):
        shutil.copytree(SHIPPED / run, folder / run)
    return folder


def _edit_manifest(change):
    def edit(folder: Path) -> None:
        path = folder / "manifest.json"
        path.write_text(json.dumps(change(json.loads(path.read_text()))))

    return edit


def _without(key):
    return _edit_manifest(lambda m: {k: v for k, v in m.items() if k != key})


def _manifest_folder(folder: Path) -> None:
    (folder / "manifest.json").unlink()
    (folder / "manifest.json").mkdir()


# Each corruption and a word the one-line reason must contain.
BAD_MANIFESTS = {
    "json-list": (_edit_manifest(lambda m: [1, 2]), "array"),
    "no-config": (_without("config"), "config"),
    "no-timings": (_without("timings"), "timings"),
    "config-not-object": (_edit_manifest(lambda m: {**m, "config": "gallop"}), "config"),
    "timings-null": (_edit_manifest(lambda m: {**m, "timings": None}), "timings"),
    "manifest-is-a-folder": (_manifest_folder, "manifest.json"),
    "not-json": (lambda f: (f / "manifest.json").write_bytes(b"\x80{"), "manifest.json"),
}


@pytest.mark.parametrize("case", BAD_MANIFESTS)
def test_verify_run_and_read_manifest_give_one_line_reasons(results, case):
    edit, word = BAD_MANIFESTS[case]
    edit(results / RUN)
    for reader in (read_manifest, verify_run):
        with pytest.raises(ResultMismatch, match=word) as info:
            reader(results / RUN)
        assert "\n" not in str(info.value)


def test_verify_run_refuses_a_run_file_that_is_a_folder(results):
    (results / RUN / "policy.pt").unlink()
    (results / RUN / "policy.pt").mkdir()
    with pytest.raises(ResultMismatch, match="policy.pt"):
        verify_run(results / RUN)


@pytest.mark.parametrize("case", BAD_MANIFESTS)
@pytest.mark.parametrize("command", ["evaluate", "video"])
def test_evaluate_and_video_refuse_a_bad_manifest_in_one_line(results, tmp_path, capsys, case, command):
    edit, word = BAD_MANIFESTS[case]
    edit(results / RUN)
    extra = ["-o", tmp_path / "clip.mp4"] if command == "video" else ["--episodes", "1"]
    code, out, err = cli(capsys, command, results / RUN, *extra)
    assert_user_error(code, err, command, RUN, word)
    assert not (tmp_path / "clip.mp4").exists()


@pytest.mark.parametrize("command", ["evaluate", "video"])
def test_evaluate_and_video_name_a_run_folder_that_is_not_there(tmp_path, capsys, command):
    extra = ["-o", tmp_path / "clip.mp4"] if command == "video" else []
    code, _, err = cli(capsys, command, tmp_path / "nowhere", *extra)
    assert_user_error(code, err, command, "nowhere", "does not exist")


def test_a_corrupt_manifest_through_the_real_command_prints_no_traceback(results):
    (results / RUN / "manifest.json").write_text("[1, 2]")
    r = subprocess.run(
        [sys.executable, "-m", "quadlab.cli", "evaluate", str(results / RUN)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env={**os.environ},
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == [
        f"quadlab evaluate: error: {results / RUN / 'manifest.json'} holds "
        "a JSON array, not an object; it is not a quadlab manifest"
    ]


def test_argparse_errors_keep_their_usage_line():
    r = subprocess.run(
        [sys.executable, "-m", "quadlab.cli", "evaluate", "somewhere", "--episodes", "abc"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.startswith("usage: quadlab evaluate")
    assert "argument --episodes: invalid int value: 'abc'" in r.stderr


# -- status ---------------------------------------------------------------------------


@pytest.mark.parametrize("case", BAD_MANIFESTS)
def test_status_shows_a_corrupt_run_and_the_rest_normally(results, tmp_path, capsys, case):
    edit, word = BAD_MANIFESTS[case]
    edit(results / RUN)
    code, out, err = cli(capsys, "status", "springs", "--results", results, "--cache", tmp_path / "cache")
    assert code == 0, err
    table = [line.split() for line in out.splitlines()]
    states = {(row[0], row[1]): row[3] for row in table if len(row) > 3 and row[0].startswith("gallop-")}
    assert states[("gallop-v3-default", "0")] == "corrupt"
    assert states[("gallop-v3-min", "0")] == "done"
    assert sorted(states.values()).count("missing") == 7
    notes = [line for line in out.splitlines() if line.startswith("corrupt: ")]
    assert len(notes) == 1 and RUN in notes[0] and word in notes[0]
    assert "9 runs: 1 done, 0 partial, 7 missing, 1 corrupt" in out


def test_run_state_reports_a_corrupt_run_only_when_asked(results):
    (results / RUN / "manifest.json").write_text("[]")
    cfg = RunConfig(gait="gallop", target_speed=3.0)
    assert cfg.run_id == RUN
    with pytest.raises(ResultMismatch):
        run_state(cfg, results)
    row = run_state(cfg, results, strict=False)
    assert row["state"] == "corrupt" and "array" in row["problem"] and row["steps"] == 0
    assert run_state(RunConfig(gait="gallop", springs="min"), results, strict=False)["problem"] is None


def test_status_shows_a_run_whose_checkpoint_does_not_read_as_corrupt(results, tmp_path, capsys):
    cfg = RunConfig(gait="gallop", springs="max", seed=2)
    pointer = tmp_path / "cache" / "checkpoints" / cfg.run_id / "latest.json"
    pointer.parent.mkdir(parents=True)
    pointer.write_text('{"folder": ')  # cut short
    code, out, err = cli(capsys, "status", "springs", "--results", results, "--cache", tmp_path / "cache")
    assert code == 0, err
    notes = [line for line in out.splitlines() if line.startswith("corrupt: ")]
    assert len(notes) == 1 and cfg.run_id in notes[0] and "checkpoint" in notes[0]
    assert "9 runs: 2 done, 0 partial, 6 missing, 1 corrupt" in out


def test_status_on_a_missing_results_folder_says_so_in_one_line(tmp_path, capsys):
    code, out, err = cli(capsys, "status", "springs", "--results", tmp_path / "nowhere")
    assert_user_error(code, err, "status", tmp_path / "nowhere", "does not exist")
    assert out == ""


# -- paths that are files where a folder is needed --------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["train", "--results", "{file}"],
        ["train", "--results", "{file}/inside"],
        ["train", "--results", "{tmp}/trained", "--cache", "{file}"],
        ["sweep", "springs", "--results", "{file}"],
        ["status", "springs", "--results", "{file}"],
        ["status", "springs", "--results", "{results}", "--cache", "{file}"],
        ["figures", "springs", "--results", "{file}", "-o", "{tmp}/figs"],
        ["figures", "springs", "--results", "{results}", "-o", "{file}"],
        ["video", "{results}/" + RUN, "-o", "{file}/clip.mp4"],
    ],
    ids=[
        "train-results",
        "train-results-inside-a-file",
        "train-cache",
        "sweep-results",
        "status-results",
        "status-cache",
        "figures-results",
        "figures-output",
        "video-output-inside-a-file",
    ],
)
def test_a_file_where_a_folder_is_needed_is_refused_before_any_work(results, tmp_path, capsys, argv):
    file = tmp_path / "a-file"
    file.write_text("not a folder")
    argv = [a.format(file=file, results=results, tmp=tmp_path) for a in argv]
    code, out, err = cli(capsys, *argv, *(["--quick"] if argv[0] in ("train", "sweep") else []))
    assert_user_error(code, err, argv[0], file, "is a file")
    assert file.read_text() == "not a folder"


def test_figures_on_a_missing_results_folder(tmp_path, capsys):
    code, _, err = cli(capsys, "figures", "springs", "--results", tmp_path / "nowhere", "-o", tmp_path / "figs")
    assert_user_error(code, err, "figures", tmp_path / "nowhere", "does not exist")


# -- values out of range ----------------------------------------------------------------


@pytest.mark.parametrize(
    "option, words",
    [
        (["-o", "{tmp}/clip.txt"], ["clip.txt", ".txt", ".mp4", ".webm", ".gif"]),
        (["-o", "{tmp}/clip"], ["clip", "no suffix", ".mp4"]),
        (["-o", "{tmp}"], ["is a folder", ".mp4"]),
        (["-o", "{tmp}/clip.mp4", "--size", "0", "0"], ["--size", "positive integer", "got 0"]),
        (["-o", "{tmp}/clip.mp4", "--size", "-64", "48"], ["--size", "positive integer", "got -64"]),
        (["-o", "{tmp}/clip.mp4", "--size", "64", "0"], ["--size", "positive integer", "got 0"]),
        (["-o", "{tmp}/clip.mp4", "--steps", "0"], ["--steps", "positive integer", "got 0"]),
        (["-o", "{tmp}/clip.mp4", "--steps", "-3"], ["--steps", "positive integer", "got -3"]),
        (["-o", "{tmp}/clip.mp4", "--seed", "-1"], ["--seed", "integer >= 0", "got -1"]),
    ],
    ids=[
        "txt",
        "no-suffix",
        "folder",
        "size-0-0",
        "size-negative",
        "height-0",
        "steps-0",
        "steps-negative",
        "seed-negative",
    ],
)
def test_video_refuses_bad_output_names_and_values(results, tmp_path, capsys, option, words):
    option = [o.format(tmp=tmp_path) for o in option]
    code, _, err = cli(capsys, "video", results / RUN, *option)
    assert_user_error(code, err, "video", *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"], "nothing written"


def test_video_writes_a_gif(results, tmp_path, capsys):
    out = tmp_path / "clip.gif"
    code, stdout, err = cli(capsys, "video", results / RUN, "-o", out, "--steps", "4", "--size", "64", "48")
    assert code == 0, err
    assert out.read_bytes()[:4] == b"GIF8" and "5 frames" in stdout
    assert not list(tmp_path.glob(".*tmp*")), "no temporary file is left behind"


@pytest.mark.parametrize(
    "argv, words",
    [
        (["evaluate", "{run}", "--episodes", "0"], ["--episodes", "positive integer", "got 0"]),
        (["evaluate", "{run}", "--episodes", "-2"], ["--episodes", "positive integer", "got -2"]),
        (["evaluate", "{run}", "--seed", "-1"], ["--seed", "integer >= 0", "got -1"]),
        (["train", "--seed", "-1"], ["--seed", "integer >= 0", "got -1"]),
        (["train", "--steps", "0"], ["--steps", "positive integer", "got 0"]),
        (["train", "--steps", "-5"], ["--steps", "positive integer", "got -5"]),
        (["train", "--threads", "0"], ["--threads", "positive integer", "got 0"]),
        (["train", "--eval-every", "0"], ["--eval-every", "positive integer", "got 0"]),
        (["train", "--eval-episodes", "0"], ["--eval-episodes", "positive integer", "got 0"]),
    ],
    ids=[
        "evaluate-episodes-0",
        "evaluate-episodes-negative",
        "evaluate-seed-negative",
        "train-seed-negative",
        "train-steps-0",
        "train-steps-negative",
        "train-threads-0",
        "train-eval-every-0",
        "train-eval-episodes-0",
    ],
)
def test_evaluate_and_train_refuse_values_out_of_range(results, tmp_path, capsys, argv, words):
    argv = [a.format(run=results / RUN) for a in argv]
    if argv[0] == "train":
        argv += ["--quick", "--results", str(tmp_path / "trained"), "--cache", str(tmp_path / "cache")]
    code, _, err = cli(capsys, *argv)
    assert_user_error(code, err, argv[0], *words)
    assert not (tmp_path / "trained").exists() and not (tmp_path / "cache").exists()


# -- what is not a user error keeps its traceback ---------------------------------------


def test_an_os_error_about_a_path_the_user_did_not_give_is_not_hidden(monkeypatch, results):
    import quadlab.cli

    def broken(args):
        raise FileNotFoundError(2, "No such file or directory", "/opt/quadlab-internal/asset.xml")

    monkeypatch.setattr(quadlab.cli, "_dispatch", broken)
    with pytest.raises(FileNotFoundError):
        main(["evaluate", str(results / RUN)])


@pytest.mark.parametrize("where", ["inside-the-run", "above-the-output"])
def test_an_os_error_about_a_path_the_user_gave_is_one_line(monkeypatch, results, tmp_path, capsys, where):
    import quadlab.cli

    def denied(args):
        path = args.run / "policy.pt" if where == "inside-the-run" else args.output.parent
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(quadlab.cli, "_dispatch", denied)
    code, _, err = cli(capsys, "video", results / RUN, "-o", tmp_path / "new" / "clip.mp4")
    word = "policy.pt" if where == "inside-the-run" else str(tmp_path / "new")
    assert_user_error(code, err, "video", word, "Permission denied")


def test_module_docstring_lists_the_real_subcommands():
    import quadlab.cli

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    commands = set(sub.choices)
    first = quadlab.cli.__doc__.splitlines()[0]
    listed = {w.strip(" .,") for w in first.split(":", 1)[1].split(",")}
    assert listed == commands
