"""quadlab.analysis.tables: the tables the chapters show."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from test_analysis import constant, make_history, rising

from quadlab import analysis
from quadlab.analysis import tables
from quadlab.runs.config import RunConfig


def test_convergence_table_formats_estimates_with_intervals():
    h = make_history({"gallop-v3-default": rising(100, 2000), "none-v3-default": rising(90, 8000)})
    table = tables.convergence_table(h, labels={"none-v3-default": "none", "gallop-v3-default": "gallop"}, n_boot=200)
    assert list(table.index) == ["none", "gallop"], "rows follow the order of the labels"
    assert list(table.columns) == ["seeds", "reached 90 %", "steps to 90 %", "AUC (distance)", "final (distance)"]
    assert (table["seeds"] == 3).all() and (table["reached 90 %"] == 3).all()
    steps = {k: float(v.split(" [")[0].replace(",", "")) for k, v in table["steps to 90 %"].items()}
    assert steps["gallop"] < steps["none"]
    assert table.loc["gallop", "final (distance)"].count("[") == 1


def test_sac_settings_table_is_read_from_run_config():
    table = tables.sac_settings_table()
    assert list(table.index) == list(tables.SAC_SETTINGS)
    assert table.loc["hidden", "reference"] == "256 × 256"
    assert table.loc["total_steps", "reference"] == "400,000"
    assert table.loc["learning_rate", "reference"] == "0.0003"
    assert table.loc["ent_coef", "reference"] == "auto"
    assert table.loc["total_steps", "quick mode"] == f"{RunConfig().quick().total_steps:,}"
    assert table.loc["batch_size", "reference"] == f"{RunConfig().batch_size:,}"


def test_claims_view_is_compact_and_keeps_the_verdicts():
    from quadlab.analysis import claims_table

    h = make_history({"gallop-v3-default": rising(100, 2000), "none-v3-default": rising(90, 8000)}, noise=1.0)
    claims = claims_table(h)
    view = tables.claims_view(claims[claims["experiment"] == "gait-spec"])
    assert list(view.columns) == ["comparison", "effect [95 % CI]", "runs", "p (Holm)", "verdict"]
    assert view.index[0] == "gallop specification speeds up learning (AUC)"
    assert view.iloc[0]["runs"] == "3 vs 3" and view.iloc[0]["effect [95 % CI]"].count("[") == 1
    trot = view.loc["trot specification speeds up learning (AUC)"]
    assert trot["effect [95 % CI]"] == "–" and trot["verdict"] == "no data" and trot["runs"] == "0 vs 3"
    assert trot["p (Holm)"] == "–" and float(view.iloc[0]["p (Holm)"]) < 0.05


def test_per_run_final_averages_the_last_evaluations_of_each_run():
    h = make_history({"gallop-v3-default": lambda t, s: t / 1000 + s}, seeds=(0, 1), episodes=2)
    per_run = tables.per_run_final(h, metrics=("distance",), window=3)
    assert list(per_run.columns) == ["run_id", "condition", "seed", "distance"]
    assert len(per_run) == 2
    # steps end at 40k: the last three evaluations are 38, 39, 40 (thousand), mean 39, plus the seed
    assert per_run.set_index("seed")["distance"].to_dict() == pytest.approx({0: 39.0, 1: 40.0})


def test_per_run_final_can_summarise_episodes_by_median_min_or_max():
    h = make_history({"gallop-v5-default": constant(200.0)}, seeds=(0,), episodes=3)
    h.loc[h.index[-1], "distance"] = 4.0  # one failed episode in the very last evaluation
    by = {
        stat: tables.per_run_final(h, metrics=("distance",), window=2, statistic=stat)["distance"].iloc[0]
        for stat in tables.EPISODE_STATISTICS
    }
    assert by["mean"] == pytest.approx((5 * 200 + 4) / 6)
    assert by["median"] == 200.0 and by["min"] == 4.0 and by["max"] == 200.0
    with pytest.raises(ValueError, match=r"statistic must be one of \['mean', 'median', 'min', 'max'\], got 'mode'"):
        tables.per_run_final(h, statistic="mode")


def test_final_table_gives_mean_and_sd_across_seeds_in_the_asked_order():
    h = make_history({"trot-v3-default": constant(10.0, seed_spread=2.0), "gallop-v3-default": constant(5.0)})
    table = tables.final_table(
        h, conditions=["gallop-v3-default", "none-v3-default", "trot-v3-default"], metrics=("distance", "energy_index")
    )
    assert list(table.index) == ["gallop-v3-default", "trot-v3-default"]  # no runs: left out
    assert list(table.columns) == ["seeds", "distance", "distance sd", "energy_index", "energy_index sd"]
    assert table.loc["trot-v3-default", "seeds"] == 3
    assert table.loc["trot-v3-default", "distance"] == pytest.approx(10.0)
    assert table.loc["trot-v3-default", "distance sd"] == pytest.approx(2.0)  # seeds give 8, 10, 12
    assert table.loc["gallop-v3-default", "distance sd"] == pytest.approx(0.0)


def test_final_tables_of_an_empty_history_are_empty_with_columns():
    empty = make_history({"gallop-v3-default": constant(1.0)}).iloc[0:0]
    assert tables.per_run_final(empty).empty
    table = tables.final_table(empty, metrics=("distance",))
    assert table.empty and list(table.columns) == ["seeds", "distance", "distance sd"]


def test_single_seed_has_no_sd():
    h = make_history({"gallop-v3-default": constant(3.0)}, seeds=(0,))
    assert math.isnan(tables.final_table(h, metrics=("distance",)).loc["gallop-v3-default", "distance sd"])


def test_verdict_counts():
    h = make_history({"gallop-v3-default": constant(100.0), "trot-v3-default": constant(90.0)}, noise=1.0)
    claims = analysis.claims_table(h)
    counts = tables.verdict_counts(claims)
    assert list(counts) == ["supported", "contradicted", "not resolved", "by construction", "no data"]
    assert sum(counts.values()) == len(claims)
    assert counts["contradicted"] >= 1 and counts["no data"] >= 1


def test_left_joint_table():
    t = tables.left_joint_table(springs="max")
    assert list(t.index) == ["lh_thigh", "lh_shin", "lh_foot", "lf_thigh", "lf_shin", "lf_foot"]
    assert t.loc["lh_thigh", "damping"] == 4.5
    soft = tables.left_joint_table(stiffness_scale=0.25)
    ratio = soft["natural_frequency_hz"] / tables.left_joint_table()["natural_frequency_hz"]
    assert np.allclose(ratio, 0.5)


def test_learner_table_puts_learners_side_by_side():
    def history(run, condition, wall_scale, distances):
        rows = []
        for k, d in enumerate(distances):
            for episode in range(2):
                rows.append(
                    {
                        "run_id": run,
                        "condition": condition,
                        "seed": 0,
                        "timesteps": 1000 * (k + 1),
                        "wall_time": 60.0 * wall_scale * (k + 1),
                        "episode": episode,
                        "distance": d,
                        "return": -d,
                        "energy_index": 10.0,
                    }
                )
        return pd.DataFrame(rows)

    sac = history("s", "gallop-v3-default", 10, [20, 60, 120, 130])
    ppo = pd.concat(
        [
            history("p0", "gallop-v3-default", 1, [50, 110, 140, 140]),
            history("p1", "gallop-v3-default", 1, [40, 90, 100, 150]),
        ]
    )
    table = tables.learner_table({"sac": sac, "ppo": ppo}, window=2).set_index("learner")
    assert table.loc["sac", "reach_min"] == 30.0 and table.loc["sac", "steps"] == 4000
    assert table.loc["ppo", "runs"] == 2 and table.loc["ppo", "reach_min_lo"] == 2.0
    assert table.loc["ppo", "reach_min_hi"] == 3.0 and table.loc["ppo", "reach_min"] == 2.5
    assert table.loc["ppo", "distance"] == pytest.approx((140 + 125) / 2)
    assert table.loc["sac", "wall_min"] == 40.0


def _claims(rows):
    base = {"comparison": "a - b", "ci_lo": np.nan, "ci_hi": np.nan, "p_holm": np.nan, "n_a": 3, "n_b": 3}
    return pd.DataFrame([{**base, **r} for r in rows])


def test_learners_side_by_side_lines_up_claims_and_says_where_verdicts_differ():
    sac = _claims(
        [
            {"claim": "x", "metric": "distance", "effect": 1.0, "verdict": "not resolved"},
            {"claim": "y", "metric": "energy_index", "effect": -2.0, "verdict": "supported"},
        ]
    )
    ppo = _claims(
        [
            {"claim": "y", "metric": "energy_index", "effect": -1.0, "verdict": "supported", "n_a": 10, "n_b": 10},
            {"claim": "x", "metric": "distance", "effect": 3.0, "verdict": "supported", "n_a": 10, "n_b": 10},
        ]
    )
    side = tables.learners_side_by_side({"SAC": sac, "PPO": ppo})
    assert list(side.index) == [("x", "distance"), ("y", "energy_index")]  # the first table's order
    assert side.loc[("x", "distance"), "SAC verdict"] == "not resolved"
    assert side.loc[("x", "distance"), "PPO verdict"] == "supported"
    assert side.loc[("x", "distance"), "PPO runs"] == "10 vs 10"
    assert list(side["learners agree"]) == ["no", "yes"]
    only_sac = tables.learners_side_by_side({"SAC": sac, "PPO": ppo.iloc[:1]})
    assert only_sac.loc[("x", "distance"), "PPO verdict"] == "no data"
    with pytest.raises(ValueError, match="at least one"):
        tables.learners_side_by_side({})


def _claims_rows(*rows):
    columns = ["claim", "metric", "comparison", "effect", "null", "p", "p_holm", "n_a", "n_b", "verdict"]
    return pd.DataFrame(rows, columns=columns)


def test_lagging_runs_are_those_far_below_their_conditions_median():
    def by_seed(values):
        return lambda t, seed: np.full_like(t, values[seed])

    h = make_history(
        {"gallop-v3-default": by_seed([100.0, 104.0, 30.0]), "trot-v3-default": by_seed([60.0, 50.0, 58.0])}
    )
    low = tables.lagging_runs(h)
    assert low["run_id"].tolist() == ["gallop-v3-default-s2-00000000"]
    assert low["share"].iloc[0] == pytest.approx(0.3) and low["condition_median"].iloc[0] == pytest.approx(100.0)
    assert tables.lagging_runs(h, fraction=0.9)["run_id"].tolist() == [
        "gallop-v3-default-s2-00000000",
        "trot-v3-default-s1-00000000",
    ]
    assert tables.lagging_runs(h.iloc[0:0]).empty
    with pytest.raises(ValueError, match="fraction"):
        tables.lagging_runs(h, fraction=1.5)
