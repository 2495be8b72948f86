"""Chapter 9's table and what it says about the two learners, checked against the claims tables.

Issue 29 found the side-by-side tables saying "learners agree: yes" on rows that the list
under them called "opposite directions", and chapter 8 saying "on the learning rows they
point in opposite directions" where only the trot map's two did. Chapter 9's table has one
column for how the learners compare; here it is recomputed from the raw claims rows (not from
the library's ``learners_side_by_side``), so a slip in either shows. The sentences that name
the partings are in ``book/chapters/ch09.py``'s SENTENCES.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
CHAPTER = ROOT / "book" / "09_two_learners.ipynb"
RESULTS = str(ROOT / "results")
sys.path.insert(0, str(ROOT / "book"))

from chapters import ch09  # noqa: E402


@pytest.fixture(scope="module")
def tables():
    from quadlab.analysis.shipped import ShippedResultsMissing

    try:
        found = {label: ch09.experiment(label, RESULTS) for label in (ch09.SAC, ch09.PPO)}
    except ShippedResultsMissing as missing:
        pytest.skip(str(missing))
    if any(e.n_finished < e.n_total for e in found.values()):
        pytest.skip("the chapter describes the complete grids")
    return {label: ch09.claims(label, RESULTS) for label in found}


def _text() -> str:
    cells = json.loads(CHAPTER.read_text())["cells"]
    return re.sub(r"\s+", " ", " ".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown"))


def _expected_column(sac, ppo) -> dict[str, str]:
    """The last column, from the rows: per measure, opposite sides of the null with an
    uncorrected p below 0.05 in either learner ("opposite directions"), and differing verdicts."""
    names = {"distance": "distance", "energy_index": "energy index", "energy_per_metre": "work per metre",
             "index_per_metre": "index per metre", "cost_of_transport": "cost of transport",
             "gait label": "gait labels"}  # fmt: skip
    a, b = (t.set_index(["claim", "metric"]) for t in (sac, ppo))
    out = {}
    for claim in dict.fromkeys(sac["claim"]):
        opposite, verdicts = [], []
        for key in a.index[a.index.get_level_values(0) == claim]:
            x, y = a.loc[key], b.loc[key]
            sides = {np.sign(float(x["effect"]) - float(x["null"])), np.sign(float(y["effect"]) - float(y["null"]))}
            pointed = min(float(x["p"]), float(y["p"])) < 0.05
            if x["verdict"] != y["verdict"]:
                verdicts.append(names[key[1]])
            if sides == {1.0, -1.0} and pointed and not (x["verdict"] == y["verdict"] != "not resolved"):
                opposite.append(names[key[1]])
        parts = [f"{what} by {' and '.join(found)}" for what, found in
                 (("opposite directions", opposite), ("different verdicts", verdicts)) if found]  # fmt: skip
        out[claim] = "; ".join(parts) or "agree"
    return out


def test_the_learners_column_says_agree_exactly_where_no_measure_parts(tables):
    table = ch09.comparison_table(RESULTS)
    expected = _expected_column(tables[ch09.SAC], tables[ch09.PPO])
    assert table["the two learners"].to_dict() == expected
    # the claims the chapter names as parting, and how, are those of the column
    parted = ch09.partings(RESULTS)
    assert set(parted["direction"]) == {c for c, v in expected.items() if "opposite directions" in v}
    assert set(parted["verdict only"]) == {
        c for c, v in expected.items() if "different verdicts" in v and "opposite" not in v
    }


def test_the_table_gives_the_box_s_verdicts(tables):
    """Each learner's cell is the box's (findings.learner_cell) and starts with the verdicts
    of its claim's rows."""
    table = ch09.comparison_table(RESULTS)
    for label, column in ((ch09.SAC, "SAC, 3 seeds"), (ch09.PPO, "PPO, 10 seeds")):
        for claim, cell in table[column].items():
            verdicts = set(tables[label].loc[tables[label]["claim"] == claim, "verdict"])
            assert any(cell.startswith(v) for v in verdicts), (label, claim, cell)


def test_the_power_cell_uses_the_size_of_the_claims_family(tables):
    """The power figure's dashed curves are at Holm's first step for a family of m rows; m is
    typed in the cell, so it must be the number of rows with a test in each table."""
    code = [
        "".join(c["source"]) for c in json.loads(CHAPTER.read_text())["cells"] if "ttest_ind" in "".join(c["source"])
    ]
    (m,) = {int(x) for cell in code for x in re.findall(r"^m = (\d+)", cell, re.M)}
    for table in tables.values():
        assert m == int(table["verdict"].isin(["supported", "contradicted", "not resolved"]).sum())
    n = ch09.numbers(RESULTS)
    assert n["holm_first"] == pytest.approx(0.05 / m)


def test_the_exercise_solutions_say_what_their_numbers_show(tables):
    """Exercise 3: "far more than the paper's three"; exercise 4: without the failed run "the
    difference shrinks" and "Welch's p falls"."""
    text = _text()
    n, ex = ch09.numbers(RESULTS), ch09.exercise_numbers(RESULTS)
    assert "far more than the paper's three" in text and ex["ex_seeds_needed"] > 3 * 3
    assert "Without it the difference shrinks to" in text and "Welch's p falls to" in text
    effect = float(tables[ch09.PPO].set_index(["claim", "metric"]).loc[
        ("more spring effect runs farther (max than min)", "distance"), "effect"])  # fmt: skip
    assert ex["ex_drop_effect"] < effect and ex["ex_drop_p"] < n["ppo_max_min_p"]
    assert "the failed run widened the spread of its group more than it moved the mean" in text
