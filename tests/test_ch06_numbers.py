"""Chapter 6's numbers (``book/chapters/ch06.py``) on a student's results: a folder with no run,
or with some of the study's runs, gives "n/a" or NaN where a number cannot be computed, never
an error. (The sentences are checked against the shipped runs in
``tests/test_chapter_sentences.py``.)"""

from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "book"))

from chapters import ch06  # noqa: E402


def test_numbers_of_an_empty_folder_are_not_available(tmp_path):
    numbers = ch06.numbers(str(tmp_path))
    assert numbers["ch06_n_finished"] == 0 and numbers["ch06_n_total"] == 12
    assert numbers["ch06_v5_reached"] == "n/a" and numbers["ch06_shortest"] == "n/a"
    assert math.isnan(numbers["sac_share_index_per_metre_5_value"])
    assert numbers["ch06_froude_3"] == "1.9", "the Froude numbers of the targets need no run"
    assert ch06.claims_table(str(tmp_path)).empty or (ch06.claims_table(str(tmp_path))["verdict"] == "no data").all()
    for sentence in ch06.SENTENCES:
        sentence.holds(numbers)  # false on no runs, perhaps, but never an error


def test_numbers_of_the_speed_3_runs_alone(tmp_path):
    from quadlab.analysis.shipped import ShippedResultsMissing, results_root
    from quadlab.runs.experiments import experiment_configs

    try:
        root = results_root()
    except ShippedResultsMissing as missing:
        pytest.skip(str(missing))
    for cfg in experiment_configs("trot-gallop", quick=False):
        if cfg.target_speed == 3.0 and (root / cfg.run_id).exists():
            shutil.copytree(root / cfg.run_id, tmp_path / cfg.run_id)
    numbers = ch06.numbers(str(tmp_path))
    assert numbers["ch06_n_finished"] == 6
    assert numbers["ch06_v5_reached"] == "n/a" and numbers["ch06_fast_runs"] == 0
    assert numbers["sac_share_energy_index_3"] != "n/a" and numbers["sac_share_energy_index_5"] == "n/a"
