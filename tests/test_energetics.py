"""quadlab.studies.energetics: energy against distance, yardsticks and the hip height."""

from __future__ import annotations

import pandas as pd
import pytest
from matplotlib.figure import Figure

from quadlab.studies import energetics


def test_standing_hip_height_and_a_heavier_torso():
    h = energetics.standing_hip_height()
    assert 0.45 < h < 0.50
    assert energetics.standing_hip_height(body_masses={"torso": 60.0}) < h - 0.03


def test_open_loop_energy_rows_and_the_energy_index_of_a_sine():
    table = energetics.open_loop_energy(amplitudes=(0.5, 1.0), gaits=("gallop",), episode_steps=200)
    assert list(table["amplitude"]) == [0.5, 1.0]
    assert set(table.columns) >= {
        "name",
        "gait",
        "distance",
        "energy_index",
        "energy_index_per_metre",
        "positive_work",
        "energy_per_metre",
        "cost_of_transport",
    }
    # twelve motors playing A sin: sum of squares 12 * A^2 / 2 per step
    assert table["energy_index"].tolist() == pytest.approx([6 * 0.25 * 200, 6 * 200], rel=0.02)
    moving = table[table["distance"] > 0]
    assert (moving["energy_index_per_metre"] == moving["energy_index"] / moving["distance"]).all()
    assert table.loc[table["distance"] <= 0, "energy_index_per_metre"].isna().all()


def test_plot_energy_vs_distance():
    per_run = pd.DataFrame(
        {
            "condition": ["gallop-v3-default"] * 2 + ["trot-v3-default"],
            "distance": [150.0, 140.0, -1.0],
            "energy_index": [4000.0, 3900.0, 10.0],
            "positive_work": [50e3, 48e3, 100.0],
        }
    )
    yard = pd.DataFrame({"gait": ["gallop"], "distance": [90.0], "energy_index": [6000.0], "positive_work": [7e4]})
    fig = energetics.plot_energy_vs_distance(per_run, yard, labels={"gallop-v3-default": "gallop"})
    assert isinstance(fig, Figure) and len(fig.axes) == 2
    left = fig.axes[0]
    texts = [t.get_text() for t in left.get_legend().get_texts()]
    assert texts[0] == "gallop (n = 2)"  # the run that went backwards is left out
    assert not any("trot" in t for t in texts[:-1])
    assert any("hand-made" in t for t in texts)
    assert any(line.get_linestyle() == "--" for line in left.get_lines())  # equal-cost lines
    blank = energetics.plot_energy_vs_distance()
    assert all(ax.texts[0].get_text() == "nothing to draw" for ax in blank.axes)
