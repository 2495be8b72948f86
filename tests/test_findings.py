"""book/findings.py: the "What holds up" box states the claims tables' verdicts, claim by claim.

The box opens the index and chapter 1. These tests rebuild both learners' claims tables from
the shipped runs and check every line of the box against them.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "book"))
import findings  # noqa: E402

RESULTS = str(ROOT / "results")


@pytest.fixture(scope="module")
def box():
    return findings.holds_up(RESULTS)


def test_every_claim_of_both_tables_has_a_line(box):
    for _label, experiment, _ in findings.LEARNERS:
        table = findings.learner_table(experiment, RESULTS)
        assert not table.empty, f"no shipped runs of {experiment}"
        assert {f.claim for f in box} >= set(table["claim"])


def test_each_line_states_the_table_s_verdicts(box):
    for label, experiment, _ in findings.LEARNERS:
        table = findings.learner_table(experiment, RESULTS)
        for f in box:
            verdicts = set(table.loc[table["claim"] == f.claim, "verdict"])
            line = f.verdicts[label]
            if len(verdicts) == 1:
                assert line.startswith(verdicts.pop()), (label, f.claim, line)
            else:  # every resolved measure is named, and the rest counted
                for verdict in verdicts - {"not resolved"}:
                    assert verdict in line, (label, f.claim, line)
                assert "not resolved by the other" in line, (label, f.claim, line)


def test_headline_counts_are_the_tables(box):
    text = findings.headline(RESULTS)
    for label, experiment, seeds in findings.LEARNERS:
        counts = findings.verdict_counts(findings.learner_table(experiment, RESULTS))
        tested = sum(v for k, v in counts.items() if k != "by construction")
        assert f"{label} at {seeds} seeds: {counts['supported']} of {tested} rows supported" in text
        assert f"{counts['contradicted']} contradicted, {counts['not resolved']} not resolved" in text


def test_links_go_to_chapters_that_exist(box):
    for f in box:
        assert (ROOT / "book" / f"{f.chapter}.ipynb").is_file(), f.chapter


def test_the_index_and_chapter_1_open_with_the_box():
    assert "```{what-holds-up}" in (ROOT / "book" / "index.md").read_text()
    chapter = (ROOT / "book" / "01_introduction.ipynb").read_text()
    assert "holds_up_html()" in chapter
