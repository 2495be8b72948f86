"""quadlab.analysis.shipped: finding and loading the shipped full-length results."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from quadlab.analysis import shipped, tables
from quadlab.runs.experiments import experiment_configs
from quadlab.runs.training import train_run
from quadlab.studies import clips

REPO = Path(__file__).resolve().parent.parent


def test_results_root_finds_the_repository_from_the_book_folder(monkeypatch):
    monkeypatch.delenv(shipped.RESULTS_ENV, raising=False)
    assert shipped.results_root(REPO / "book") == REPO / "results"
    assert shipped.results_root(REPO) == REPO / "results"


def test_results_root_walks_up_to_a_repository_and_obeys_the_override(tmp_path, monkeypatch):
    monkeypatch.delenv(shipped.RESULTS_ENV, raising=False)
    (tmp_path / "quadlab").mkdir()
    (tmp_path / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    deep = tmp_path / "book" / "sub"
    deep.mkdir(parents=True)
    assert shipped.results_root(deep) == tmp_path / "results"
    monkeypatch.setenv(shipped.RESULTS_ENV, str(tmp_path / "elsewhere"))
    assert shipped.results_root(deep) == (tmp_path / "elsewhere").resolve()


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
    assert cost.grid_text() == "not measured yet: no run of it has finished"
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
    assert (
        cost.grid_text()
        == f"about {cost.grid_core_hours:.0f} core-hours, some {cost.grid_core_hours / 2:.0f} hours on two cores"
    )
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
