"""Chapter 10's own computations (``book/chapters/ch10.py``): the cell-by-cell comparisons, the
"merge" rule, the curve estimates' coverage and leave-one-run-out range, and numbers that do
not fail on a student's partial or empty results.

The sentences of the chapter are checked against the shipped runs in
``tests/test_chapter_sentences.py``; here the machinery behind them is checked on data made up
in this file, where the truth is known.
"""

from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "book"))

from chapters import ch10  # noqa: E402

from quadlab.analysis.energy_speed import curve_crossings, curve_minimum, fit_quadratic  # noqa: E402


def _runs(curves: dict[str, tuple[float, float, float]], noise: float = 0.02, seeds: int = 5, seed: int = 0):
    """A run table like ``energy_speed.run_table``'s: per map, target speeds 1-6, ``seeds`` runs
    each reaching 0.9 x the target, both costs on the map's known quadratic times (1 + noise)."""
    rng = np.random.default_rng(seed)
    rows = []
    for gait, coef in curves.items():
        for target in (1.0, 2.0, 3.0, 4.0, 5.0, 6.0):
            for s in range(seeds):
                v = 0.9 * target + rng.normal(0, 0.05)
                cost = np.polyval(coef, v) * (1 + rng.normal(0, noise))
                rows.append(
                    {"gait": gait, "target_speed": target, "seed": s, "reached_speed": v,
                     "cost_of_transport": cost, "index_per_metre": 40 * cost}
                )  # fmt: skip
    return pd.DataFrame(rows)


TROT = (0.06, -0.42, 0.06 * 3.5**2 + 0.8)  # cheapest at 3.5 m/s
GALLOP = (TROT[0], TROT[1] - 0.05, TROT[2] + 0.20)  # crosses the trot at 4.0 m/s


def test_the_batched_fit_and_quantiles_are_the_library_and_numpy_ones():
    rng = np.random.default_rng(1)
    v, y = rng.uniform(0.5, 4, (7, 30)), rng.normal(size=(7, 30))
    for k in range(7):
        assert ch10._fit(v[k], y[k]) == pytest.approx(fit_quadratic(v[k], y[k]))
    assert ch10._fit(v, y) == pytest.approx(np.stack([fit_quadratic(a, b) for a, b in zip(v, y)]))
    x = rng.normal(size=(40, 25))
    x[x > 1.3] = np.nan
    x[5] = np.nan
    with np.errstate(all="ignore"), pytest.warns(RuntimeWarning):
        expected = np.nanquantile(x, 0.025, axis=1)
    assert np.allclose(ch10._nan_quantiles(x, 0.025), expected, equal_nan=True)


def test_cheapest_speed_and_crossings_agree_with_the_library():
    for coef in (TROT, GALLOP, (0.0, -0.1, 1.5), (-0.05, 0.2, 1.0)):
        speed, _ = curve_minimum(coef, 0.8, 5.2)
        assert float(ch10._cheapest(np.array(coef), np.asarray(0.8), np.asarray(5.2))) == pytest.approx(speed)
    d = np.subtract(GALLOP, TROT)
    roots = ch10._roots(d, np.asarray(0.8), np.asarray(5.2))
    assert roots[np.isfinite(roots)] == pytest.approx(curve_crossings(GALLOP, TROT, 0.8, 5.2))


def test_comparisons_are_one_holm_family_and_name_the_cheaper_map():
    runs = _runs({"none": TROT, "gallop": GALLOP, "trot": TROT})
    table = ch10.comparisons(runs)
    assert len(table) == 3 * 6 * 2 and table["p"].notna().all()
    assert (table["p_holm"] >= table["p"]).all()
    slow = table[(table["pair"] == "gallop - trot") & (table["target_speed"] == 1.0)].iloc[0]
    # at 0.9 m/s the gallop curve lies 0.2 - 0.045 above the trot's: clearly dearer
    assert slow["effect"] > 0 and slow["verdict"] == "trot map cheaper"
    same = table[table["pair"] == "none - trot"]
    assert (same["verdict"] == "not resolved").all(), "two maps on one curve are never told apart"


def test_merge_needs_every_cell_from_there_within_the_margin():
    table = pd.DataFrame(
        {
            "measure": "cost_of_transport",
            "pair": "gallop - trot",
            "target_speed": [1.0, 2.0, 3.0, 4.0],
            "equivalent": [True, False, True, True],
        }
    )
    assert ch10.merge_from(table) == 3.0
    assert math.isnan(ch10.merge_from(table.assign(equivalent=[True, True, True, False])))
    runs = _runs({"gallop": TROT, "trot": TROT}, noise=0.002, seeds=12)
    merged = ch10.comparisons(runs)
    assert ch10.merge_from(merged) == 1.0, "one curve with little noise merges from the first target"
    assert math.isnan(ch10.merge_from(ch10.comparisons(_runs({"gallop": GALLOP, "trot": TROT}))))


def test_coverage_is_measured_and_nothing_to_cover_is_nan():
    runs = _runs({"gallop": GALLOP, "trot": TROT}, noise=0.03)
    covered = ch10.coverage(runs, "cost_of_transport", sets=60, boot=200)
    assert 0.6 <= covered["trot"] <= 1.0 and 0.6 <= covered["crossover"] <= 1.0
    falling = _runs({"gallop": (0.0, -0.1, 1.5), "trot": TROT})
    assert math.isnan(ch10.coverage(falling, "cost_of_transport", sets=20, boot=50)["gallop"])


def test_leaving_one_run_out_brackets_the_estimate():
    runs = _runs({"gallop": GALLOP, "trot": TROT}, noise=0.03)
    v = runs[runs["gait"] == "trot"]
    speed, _ = curve_minimum(fit_quadratic(v["reached_speed"], v["cost_of_transport"]), 0.5, 6)
    lo, hi = ch10.leave_one_out(runs, "cost_of_transport", "trot")
    assert lo <= speed <= hi and hi - lo < 0.5
    lo, hi = ch10.leave_one_out(runs, "cost_of_transport", "crossover", near=4.0)
    assert lo <= 4.2 and hi >= 3.8


@pytest.fixture(scope="module")
def partial(tmp_path_factory):
    """A results folder with a few of the shipped energy-speed runs: two maps, three targets."""
    from quadlab.analysis.shipped import ShippedResultsMissing, results_root
    from quadlab.runs.experiments import experiment_configs

    try:
        root = results_root()
    except ShippedResultsMissing as missing:
        pytest.skip(str(missing))
    folder = tmp_path_factory.mktemp("partial")
    for cfg in experiment_configs("energy-speed", quick=False):
        if cfg.gait in ("gallop", "trot") and cfg.target_speed in (1.0, 2.0, 3.0) and cfg.seed < 2:
            if (root / cfg.run_id).exists():
                shutil.copytree(root / cfg.run_id, folder / cfg.run_id)
    return folder


def test_numbers_and_tables_of_a_partial_grid_do_not_fail(partial):
    numbers = ch10.numbers(str(partial))
    assert numbers["ch10_n_runs"] == 12 and numbers["ch10_n_total"] == 90
    assert numbers["ch10_none_cost_of_transport_argmin"] == "n/a"
    assert numbers["ch10_top_target"] in ("1", "2", "3")
    tables = ch10.tables(str(partial))
    assert list(tables["ch10_cells_table"].index) == ["1", "2", "3", "4", "5", "6"]
    assert set(tables) == {"ch10_cells_table", "ch10_comparisons_table", "ch10_curves_table"}


def test_numbers_of_an_empty_folder_are_not_available(tmp_path):
    numbers = ch10.numbers(str(tmp_path))
    assert numbers["ch10_n_runs"] == 0 and numbers["ch10_n_tests"] == 0
    assert numbers["ch10_trot_index_per_metre_coverage"] == "n/a"
    assert numbers["ch10_merge_from"] == "none"
    for sentence in ch10.SENTENCES:
        sentence.holds(numbers)  # a sentence may be false on no runs, but its test must not fail
