"""quadlab.analysis.shipped: finding and loading the shipped full-length results."""

from __future__ import annotations

import importlib.util
import io
import json
import math
import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

from quadlab.analysis import shipped, tables
from quadlab.cli import main as cli_main
from quadlab.runs.config import RunConfig
from quadlab.runs.experiments import experiment_configs
from quadlab.runs.training import train_run
from quadlab.studies import clips

REPO = Path(__file__).resolve().parent.parent


def test_results_root_finds_the_repository_from_the_book_folder(monkeypatch):
    monkeypatch.delenv(shipped.RESULTS_ENV, raising=False)
    assert shipped.results_root(REPO / "book") == REPO / "results"
    assert shipped.results_root(REPO) == REPO / "results"


def _fake_repository(folder: Path, runs: tuple[str, ...] | None = ("run-a", "run-b")) -> Path:
    """A folder that looks like a clone: pyproject.toml, quadlab/, and (unless ``runs`` is
    None) a results folder of run folders that have a manifest, plus a sweep's lock file and
    half-written run, which are never results."""
    (folder / "quadlab").mkdir(parents=True)
    (folder / "quadlab" / "__init__.py").write_text("")
    (folder / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    if runs is not None:
        (folder / "results").mkdir()
        for run in runs:
            (folder / "results" / run).mkdir(parents=True)
            (folder / "results" / run / "manifest.json").write_text(json.dumps({"run_id": run}))
        (folder / "results" / ".run-c.lock").write_text("")
        (folder / "results" / ".run-c.tmp-1" / "manifest.json").parent.mkdir(parents=True)
        (folder / "results" / ".run-c.tmp-1" / "manifest.json").write_text("{}")
    return folder


@pytest.fixture
def nowhere(tmp_path, monkeypatch):
    """No shipped results anywhere: no override, no editable repository, an empty data home.
    Returns the (missing) per-user folder that ``quadlab fetch-results`` fills."""
    monkeypatch.delenv(shipped.RESULTS_ENV, raising=False)
    monkeypatch.setattr(shipped, "_PACKAGE_REPOSITORY", tmp_path / "site-packages")
    monkeypatch.setattr(shipped.sys, "platform", "linux")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    monkeypatch.chdir(tmp_path)  # not inside the repository
    assert shipped.user_results_dir() == tmp_path / "data" / "quadlab" / "results"
    return shipped.user_results_dir()


def test_results_root_walks_up_to_a_repository_and_obeys_the_override(tmp_path, monkeypatch):
    monkeypatch.delenv(shipped.RESULTS_ENV, raising=False)
    _fake_repository(tmp_path)
    deep = tmp_path / "book" / "sub"
    deep.mkdir(parents=True)
    assert shipped.results_root(deep) == tmp_path / "results"
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.setenv(shipped.RESULTS_ENV, str(tmp_path / "elsewhere"))
    assert shipped.results_root(deep) == (tmp_path / "elsewhere").resolve()


def test_outside_the_repository_an_editable_install_finds_its_repositorys_results(tmp_path, monkeypatch):
    # quadlab/analysis/shipped.py -> the repository, not quadlab/ (the bug of issue 27)
    monkeypatch.delenv(shipped.RESULTS_ENV, raising=False)
    assert shipped._PACKAGE_REPOSITORY == REPO
    assert shipped.results_root(tmp_path) == REPO / "results"


def test_no_shipped_results_anywhere_is_one_line_naming_the_step_and_where_it_looked(tmp_path, nowhere):
    clone = _fake_repository(tmp_path / "clone", runs=None)  # a repository without results/
    with pytest.raises(shipped.ShippedResultsMissing) as missing:
        shipped.results_root(clone / "book")
    message = str(missing.value)
    assert "\n" not in message
    assert message.startswith("no shipped results found: run `quadlab fetch-results` (or set QUADLAB_RESULTS")
    for place in (clone / "book", clone / "results", nowhere):
        assert str(place) in message, place
    # the loaders the chapters and the grader call stop with it too, instead of finding no run
    with pytest.raises(shipped.ShippedResultsMissing, match="run `quadlab fetch-results`"):
        shipped.load_experiment("gait-spec")
    with pytest.raises(shipped.ShippedResultsMissing, match="run `quadlab fetch-results`"):
        shipped.shipped_run("gallop-v3-default-s0-3706c11a")
    # a student's own results folder (given, and empty or not there yet) is no error
    assert shipped.load_experiment("gait-spec", tmp_path / "mine").n_finished == 0


def test_an_override_that_names_no_folder_says_so(tmp_path, monkeypatch):
    monkeypatch.setenv(shipped.RESULTS_ENV, str(tmp_path / "typo"))
    with pytest.raises(shipped.ShippedResultsMissing, match=rf"QUADLAB_RESULTS={tmp_path / 'typo'}: no such folder"):
        shipped.results_root()


def test_shipped_run_finds_a_run_and_names_one_that_is_missing(monkeypatch):
    monkeypatch.delenv(shipped.RESULTS_ENV, raising=False)
    cfg = RunConfig(gait="trot", target_speed=5.0, seed=1)  # the run the A1 grader records from
    assert shipped.shipped_run(cfg) == REPO / "results" / cfg.run_id
    with pytest.raises(shipped.ShippedResultsMissing, match=r"run trot-v5-default-s1-0 is not in the shipped results"):
        shipped.shipped_run("trot-v5-default-s1-0")


def _fetch(capsys, *argv):
    code = cli_main(["fetch-results", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out.strip(), err.strip()


def test_fetch_results_from_a_clone_puts_them_where_results_root_looks(tmp_path, nowhere, capsys):
    clone = _fake_repository(tmp_path / "clone")
    assert _fetch(capsys, "--from", clone) == (0, f"2 shipped runs copied into {nowhere}", "")
    assert sorted(p.name for p in nowhere.iterdir()) == ["run-a", "run-b"], "no lock file, no half-written run"
    assert shipped.results_root(tmp_path) == nowhere
    assert not [p for p in nowhere.parent.iterdir() if p.name.startswith(".")], "no scratch folder left behind"
    code, out, _ = _fetch(capsys, "--from", clone)
    assert (code, out) == (0, f"2 shipped runs are already in {nowhere} (--replace fetches them again)")
    shutil.rmtree(clone / "results" / "run-b")
    assert _fetch(capsys, "--from", clone / "results", "--replace")[1] == f"1 shipped runs copied into {nowhere}"
    assert [p.name for p in nowhere.iterdir()] == ["run-a"]


def _archive_entries(top: str) -> dict[str, bytes]:
    return {
        f"{top}results/run-a/manifest.json": b"{}",
        f"{top}results/run-a/history.csv": b"step\n",
        f"{top}results/.run-b.lock": b"",
        f"{top}README.md": b"not a result",
        f"{top}results/../../escaped.txt": b"must not be written",
    }


@pytest.mark.parametrize("kind, how", [("tar.gz", "--from"), ("zip", "--from"), ("tar.gz", "--url")])
def test_fetch_results_from_a_repository_archive(tmp_path, nowhere, capsys, kind, how):
    """A GitHub archive (``<name>-<ref>/results/...``) or an archive of a results folder; by
    --url as by --from (a file:// address here: the tests have no network)."""
    archive = tmp_path / f"quadlab-main.{kind}"
    entries = _archive_entries("quadlab-0123abc/" if kind == "tar.gz" else "")
    if kind == "zip":
        with zipfile.ZipFile(archive, "w") as z:
            for name, data in entries.items():
                z.writestr(name, data)
    else:
        with tarfile.open(archive, "w:gz") as t:
            for name, data in entries.items():
                info = tarfile.TarInfo(name)
                info.size = len(data)
                t.addfile(info, io.BytesIO(data))
    target = tmp_path / "mine" / "results"
    given = archive.as_uri() if how == "--url" else archive
    assert _fetch(capsys, how, given, "--to", target) == (0, f"1 shipped runs copied into {target}", "")
    assert sorted(str(p.relative_to(target)) for p in target.rglob("*")) == [
        "run-a",
        "run-a/history.csv",
        "run-a/manifest.json",
    ]
    assert not list(tmp_path.rglob("escaped.txt"))


def test_fetch_results_refuses_in_one_line_what_it_cannot_use(tmp_path, nowhere, capsys, monkeypatch):
    def refused(*argv):
        code, out, err = _fetch(capsys, *argv)
        assert code == 2 and out == "" and len(err.splitlines()) == 1, (code, out, err)
        assert err.startswith("quadlab fetch-results: error: "), err
        return err

    assert "no such file or folder" in refused("--from", tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    assert "no run folder (one with a manifest.json)" in refused("--from", tmp_path / "empty")
    (tmp_path / "notes.txt").write_text("x")
    assert "neither a folder nor a .zip or .tar.gz archive" in refused("--from", tmp_path / "notes.txt")
    clone = _fake_repository(tmp_path / "clone")
    assert "which is no run folder; give a new or empty folder" in refused(
        "--from", clone, "--to", tmp_path, "--replace"
    )
    assert (tmp_path / "notes.txt").is_file(), "a folder that is not a results folder is never replaced"
    assert "--url file:///nowhere.zip: cannot download it" in refused("--url", "file:///nowhere.zip")
    monkeypatch.setattr(shipped, "install_origin", lambda: str(tmp_path / "empty"))  # `pip install` of a bare copy
    assert f"installed from ({tmp_path / 'empty'}): no run folder" in refused()
    monkeypatch.setattr(shipped, "install_origin", lambda: None)
    err = refused()
    assert "installed from neither a clone nor GitHub, so: give --from a clone of the repository" in err
    assert not nowhere.exists(), "a failed fetch leaves nothing that results_root would take for the results"


class _Distribution:
    def __init__(self, direct_url):
        self.direct_url = direct_url

    def read_text(self, name):
        assert name == "direct_url.json"
        return None if self.direct_url is None else json.dumps(self.direct_url)


_BUILT_HERE = _Distribution(None)  # a source tree's quadlab.egg-info: pip recorded no origin


@pytest.mark.parametrize(
    "direct_url, origin",
    [
        ({"url": "file:///home/me/my%20quadlab", "dir_info": {}}, "/home/me/my quadlab"),
        (
            {"url": "https://github.com/owner/quadlab.git", "vcs_info": {"vcs": "git", "commit_id": "abc123"}},
            "https://github.com/owner/quadlab/archive/abc123.tar.gz",
        ),
        ({"url": "https://gitlab.com/owner/quadlab.git", "vcs_info": {"vcs": "git", "commit_id": "abc123"}}, None),
        ({"url": "file:///srv/quadlab", "vcs_info": {"vcs": "git", "commit_id": "abc123"}}, "/srv/quadlab"),
        ({"url": "file:///tmp/quadlab-0.2.0-py3-none-any.whl", "archive_info": {}}, None),
        (None, None),
    ],
)
def test_install_origin_is_where_pip_installed_quadlab_from(monkeypatch, direct_url, origin):
    from importlib import metadata

    monkeypatch.setattr(metadata, "distributions", lambda name: [_BUILT_HERE, _Distribution(direct_url)])
    assert shipped.install_origin() == origin


def test_this_environments_install_is_the_repository():
    assert shipped.install_origin() == str(REPO)


def _python(code: str, cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


def test_a_notebook_copied_to_an_empty_folder_finds_the_shipped_runs(tmp_path):
    """The editable install of ``make env``: a copy of a chapter anywhere reads the repository's runs."""
    env = {k: v for k, v in os.environ.items() if k != shipped.RESULTS_ENV}
    env["XDG_DATA_HOME"] = str(tmp_path / "data")
    code = "from quadlab.analysis.shipped import results_root; print(results_root())"
    done = _python(code, tmp_path, env)
    assert done.returncode == 0 and done.stdout.strip() == str(REPO / "results"), done.stderr


def _installed_copy(tmp_path: Path) -> tuple[Path, dict[str, str]]:
    """quadlab installed as a copy (not editable) and an empty working folder outside the
    repository: the folder and the environment to run Python in."""
    site = tmp_path / "site-packages"
    shutil.copytree(REPO / "quadlab", site / "quadlab", ignore=shutil.ignore_patterns("__pycache__"))
    work = tmp_path / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != shipped.RESULTS_ENV}
    env.update(PYTHONPATH=str(site), XDG_DATA_HOME=str(tmp_path / "data"), QUADLAB_QUICK="1")
    return work, env


def test_the_set_up_cell_of_a_copied_notebook_prints_the_step_when_the_runs_are_missing(tmp_path):
    spec = importlib.util.spec_from_file_location("notebook_setup", REPO / "scripts" / "notebook_setup.py")
    setup = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(setup)
    work, env = _installed_copy(tmp_path)
    done = _python(setup.setup_source(""), work, env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("no shipped results found: run `quadlab fetch-results`"), done.stdout
    assert len(done.stdout.splitlines()) == 1


def test_an_installed_copy_outside_the_repository_stops_with_the_step_then_reads_what_it_fetched(tmp_path):
    """No silent fallback, and after the documented step the runs are there."""
    work, env = _installed_copy(tmp_path)
    site = tmp_path / "site-packages"
    clone = _fake_repository(tmp_path / "clone", runs=())
    shutil.copytree(
        REPO / "results" / "gallop-v3-default-s0-3706c11a", clone / "results" / "gallop-v3-default-s0-3706c11a"
    )
    code = f"""
import quadlab.analysis.shipped as shipped
assert shipped.__file__.startswith({str(site)!r}), shipped.__file__
from quadlab.measure.rollout import load_rollouts

try:
    shipped.load_experiment("gait-spec")
except shipped.ShippedResultsMissing as missing:
    print(missing)
else:
    raise SystemExit("no error without shipped results")
from quadlab.cli import main
assert main(["fetch-results", "--from", {str(clone)!r}]) == 0
# what assignment A1 reads: the recorded episode of this run
episodes = load_rollouts(shipped.shipped_run("gallop-v3-default-s0-3706c11a") / "rollouts.npz")
print(len(episodes), shipped.results_root())
"""
    done = _python(code, work, env)
    assert done.returncode == 0, done.stderr
    message, fetched, loaded = done.stdout.strip().splitlines()
    assert message.startswith("no shipped results found: run `quadlab fetch-results`"), message
    data = tmp_path / "data" / "quadlab" / "results"
    assert fetched == f"1 shipped runs copied into {data}"
    assert loaded == f"3 {data}"


def test_load_experiment_with_no_finished_run(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADLAB_CACHE", str(tmp_path / "cache"))
    e = shipped.load_experiment("gait-spec", tmp_path / "results")
    assert e.n_total == 9 and e.n_finished == 0 and e.finished == []
    assert e.history.empty and e.rollouts == {}
    assert all(c.total_steps == 400_000 for c in e.configs), "full-length runs unless asked otherwise"
    seeds = e.seeds_by_condition()
    assert seeds["total"].tolist() == [3, 3, 3] and seeds["finished"].tolist() == [0, 0, 0]
    assert set(e.status()["state"]) == {"missing"}
    assert e.timings().empty
    cost = e.training_cost()
    assert cost.n_runs == 0 and math.isnan(cost.steps_per_s) and math.isnan(cost.grid_core_hours)
    assert cost.summary() == "no finished run with a measured training time (0 of 9 runs of gait-spec)"
    assert e.first_rollouts({"gallop-v3-default": "gallop"}) == {}
    assert tables.convergence_table(e.history).empty


@pytest.mark.slow
def test_load_experiment_reads_finished_runs_and_never_mixes_quick_and_full(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADLAB_CACHE", str(tmp_path / "cache"))
    results = tmp_path / "results"
    quick = {c.condition: c for c in experiment_configs("gait-spec", quick=True) if c.seed == 0}
    for condition in ("gallop-v3-default", "trot-v3-default"):
        train_run(quick[condition], results, tmp_path / "cache", progress=False)

    full = shipped.load_experiment("gait-spec", results)
    assert full.n_finished == 0, "quick-mode runs must not count as full-length ones"

    e = shipped.load_experiment("gait-spec", results, quick=True)
    assert e.n_finished == 2 and {c.condition for c in e.finished} == {"gallop-v3-default", "trot-v3-default"}
    assert set(e.history["run_id"]) == {c.run_id for c in e.finished}
    assert e.seeds_by_condition().set_index("condition")["finished"].to_dict() == {
        "none-v3-default": 0,
        "gallop-v3-default": 1,
        "trot-v3-default": 1,
    }
    first = e.first_rollouts({"none-v3-default": "none", "trot-v3-default": "trot", "gallop-v3-default": "gallop"})
    assert list(first) == ["trot (seed 0)", "gallop (seed 0)"]
    timings = e.timings()
    assert len(timings) == 2 and (timings["train_minutes"] > 0).all() and (timings["steps_per_s"] > 0).all()
    cost = e.training_cost()
    assert (cost.n_runs, cost.n_total) == (2, 9) and cost.steps_per_s == timings["steps_per_s"].median()
    assert cost.core_hours == pytest.approx(timings["train_minutes"].sum() / 60)
    assert cost.grid_core_hours == pytest.approx(9 * timings["train_minutes"].median() / 60)
    assert cost.summary().startswith("2 of 9 runs finished; each took ")
    assert e.status().set_index("condition")["state"].value_counts().to_dict() == {"missing": 7, "done": 2}

    clip = clips.gait_clip("gallop", e, seconds=0.5, warmup=0.1, size=(64, 48))
    assert clip.source == "learned" and clip.run_id == quick["gallop-v3-default"].run_id
    assert "learned" in clip.title and len(clip.frames) == 10 and clip.frames[0].shape == (48, 64, 3)
    assert clips.gait_clip("none", e, seconds=0.5) is None

    table = tables.convergence_table(e.history, labels={"gallop-v3-default": "gallop", "trot-v3-default": "trot"})
    assert list(table.index) == ["gallop", "trot"] and (table["seeds"] == 1).all()


def test_status_grid_has_one_row_per_condition_and_a_column_per_seed(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADLAB_CACHE", str(tmp_path / "cache"))
    grid = shipped.load_experiment("springs", tmp_path / "results").status_grid(tmp_path / "cache")
    assert list(grid.index) == ["gallop-v3-min", "gallop-v3-default", "gallop-v3-max"]
    assert list(grid.columns) == ["seed 0", "seed 1", "seed 2"]
    assert (grid == "missing").all().all()


def test_a_chapters_claims_keep_the_whole_familys_holm_p(tmp_path, monkeypatch):
    from quadlab.analysis.claims import claims_table

    monkeypatch.setenv("QUADLAB_CACHE", str(tmp_path / "cache"))
    paper = shipped.load_experiment("paper")  # the shipped SAC runs
    if paper.n_finished == 0:
        pytest.skip("no shipped SAC run in this checkout")
    whole = paper.claims()
    assert whole.equals(claims_table(paper.history, paper.rollouts))
    spec = paper.claims("gait-spec")
    assert set(spec["experiment"]) == {"gait-spec"}
    assert spec["p_holm"].tolist() == pytest.approx(
        whole.loc[whole["experiment"] == "gait-spec", "p_holm"].tolist(), nan_ok=True
    )
    # correcting within the chapter's rows alone would be laxer: a smaller family
    three = ["none-v3-default", "gallop-v3-default", "trot-v3-default"]
    alone = claims_table(paper.history[paper.history["condition"].isin(three)], paper.rollouts)
    alone = alone[alone["experiment"] == "gait-spec"]["p_holm"].to_numpy()
    tested = spec["p_holm"].notna().to_numpy()
    assert (alone[tested] <= spec["p_holm"].to_numpy()[tested] + 1e-12).all()
    with pytest.raises(ValueError, match="unknown experiment set 'gaits'"):
        paper.claims("gaits")
