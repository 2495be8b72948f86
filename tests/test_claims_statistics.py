"""The claims' statistics (book/analysis_plan.md): Welch's t, the exact permutation p, Holm,
Clopper-Pearson and the binomial test, the Welch interval's coverage, the claims table on
synthetic histories whose answers are known, and ``quadlab claims``.

Every history and rollout here is synthetic, made in this file; only the command-line test
reads copies of two shipped runs.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from test_analysis import fake_rollout

from quadlab import analysis as A
from quadlab.analysis import statistics as S
from quadlab.cli import main
from quadlab.sim.constants import G

# --------------------------------------------------------------------------- Welch


def test_welch_matches_a_hand_computed_case_with_whole_degrees_of_freedom():
    # equal sizes and variances (1 each): se^2 = 1/3 + 1/3, df = (2/3)^2 / (2 (1/3)^2 / 2) = 4
    r = S.welch_test([0.0, 1.0, 2.0], [3.0, 4.0, 5.0])
    se = math.sqrt(2 / 3)
    t4 = 2.7764451051977934  # the 97.5 % point of Student's t with 4 degrees of freedom (tables: 2.776)
    assert r.effect == pytest.approx(-3.0) and r.df == pytest.approx(4.0)
    assert (r.ci_lo, r.ci_hi) == pytest.approx((-3 - t4 * se, -3 + t4 * se))
    # two-sided p from the closed form of the t distribution with 4 degrees of freedom
    t = 3 / se
    u = t * t / 4
    cdf = 0.5 + 3 / 8 * (t / math.sqrt(1 + u)) * (1 - u / (3 * (1 + u)))
    assert r.p == pytest.approx(2 * (1 - cdf), rel=1e-9)
    assert (r.n_a, r.n_b) == (3, 3)


def test_welch_degrees_of_freedom_with_unequal_variances():
    # variances 1 and 7/3: s_a^2/n = 1/3, s_b^2/n = 7/9; df = (10/9)^2 / ((1/9 + 49/81) / 2) = 100/29
    r = S.welch_test([1.0, 2.0, 3.0], [4.0, 5.0, 7.0])
    assert r.effect == pytest.approx(-10 / 3)
    assert r.df == pytest.approx(100 / 29)
    half = stats.t.ppf(0.975, 100 / 29) * math.sqrt(10 / 9)
    assert (r.ci_lo, r.ci_hi) == pytest.approx((-10 / 3 - half, -10 / 3 + half))


def test_welch_agrees_with_scipy_on_random_groups_of_unequal_size_and_spread():
    rng = np.random.default_rng(3)
    a, b = rng.normal(1.0, 1.0, size=4), rng.normal(0.0, 3.0, size=7)
    ref = stats.ttest_ind(a, b, equal_var=False)
    ci = ref.confidence_interval(0.9)
    r = S.welch_test(a, b, level=0.9)
    assert r.p == pytest.approx(ref.pvalue) and r.df == pytest.approx(ref.df)
    assert (r.ci_lo, r.ci_hi) == pytest.approx((ci.low, ci.high))
    assert r.effect == pytest.approx(a.mean() - b.mean())
    assert S.welch_test(b, a).effect == pytest.approx(-r.effect)  # the sign is a - b


def test_welch_without_a_spread_to_judge_by_gives_nan():
    empty = S.welch_test([], [1.0, 2.0])
    assert math.isnan(empty.effect) and math.isnan(empty.p) and (empty.n_a, empty.n_b) == (0, 2)
    one = S.welch_test([5.0], [1.0, 2.0])
    assert one.effect == pytest.approx(3.5) and math.isnan(one.p) and math.isnan(one.ci_lo)
    flat = S.welch_test([2.0, 2.0, 2.0], [1.0, 1.0, 1.0])
    assert flat.effect == 1.0 and all(math.isnan(x) for x in (flat.p, flat.ci_lo, flat.ci_hi, flat.df))
    one_flat = S.welch_test([2.0, 2.0, 2.0], [1.0, 1.5, 0.5])  # one constant group: still a test
    assert one_flat.df == pytest.approx(2.0) and 0 < one_flat.p < 0.1
    dropped = S.welch_test([1.0, 2.0, math.nan, math.inf], [4.0, 5.0])
    assert dropped.n_a == 2 and dropped.effect == pytest.approx(-3.0)
    with pytest.raises(ValueError, match="level must be"):
        S.welch_test([1, 2], [3, 4], level=95)


# --------------------------------------------------------------------------- permutation p


def brute_force_permutation_p(a, b) -> float:
    """Every split of the pooled values into groups of len(a) and len(b), by a plain loop."""
    pooled = list(a) + list(b)
    observed = abs(np.mean(a) - np.mean(b))
    splits = list(itertools.combinations(range(len(pooled)), len(a)))
    hits = 0
    for chosen in splits:
        x = [pooled[i] for i in chosen]
        y = [pooled[i] for i in range(len(pooled)) if i not in chosen]
        hits += abs(np.mean(x) - np.mean(y)) >= observed - 1e-12
    return hits / len(splits)


def test_permutation_p_is_exact_on_cases_enumerated_by_hand():
    # 1..6 split 3 + 3: 20 splits; |diff| >= 7/3 needs a group sum <= 7 or >= 14:
    # {1,2,3}, {1,2,4}, {3,5,6}, {4,5,6}: 4 of 20
    assert S.permutation_p([1, 2, 4], [3, 5, 6]) == pytest.approx(4 / 20)
    # the most extreme split of 3 against 3 and its mirror: 2 of 20, the smallest p possible
    assert S.permutation_p([1, 2, 3], [4, 5, 6]) == pytest.approx(0.1)
    # 2 against 2: |diff| of the six splits is 2, 1, 0, 0, 1, 2
    assert S.permutation_p([1, 2], [3, 4]) == pytest.approx(2 / 6)
    assert S.permutation_p([1, 1, 1], [1, 1, 1]) == 1.0
    assert math.isnan(S.permutation_p([], [1, 2]))


def test_permutation_p_matches_a_brute_force_loop():
    rng = np.random.default_rng(7)
    for size_a, size_b in ((3, 3), (4, 5), (2, 6)):
        a, b = rng.normal(size=size_a), rng.normal(0.8, size=size_b)
        assert S.permutation_p(a, b) == pytest.approx(brute_force_permutation_p(a, b))


def test_permutation_p_refuses_too_many_relabellings():
    with pytest.raises(ValueError, match=r"184,756 relabellings; allowed at most max_relabellings=1,000"):
        S.permutation_p(np.arange(10.0), np.arange(10.0) + 1, max_relabellings=1000)


# --------------------------------------------------------------------------- Holm


def test_holm_on_a_textbook_example():
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1: 0.02, 0.03, 0.06, 0.04 -> running max
    adjusted = S.holm([0.01, 0.04, 0.03, 0.005])
    assert adjusted.tolist() == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert (adjusted < 0.05).tolist() == [True, False, False, True]  # Holm rejects two of four
    assert S.holm([0.01, 0.011, 0.5]).tolist() == pytest.approx([0.03, 0.03, 0.5])  # step-down stays monotone
    assert S.holm([0.4, 0.9]).tolist() == pytest.approx([0.8, 0.9])
    assert S.holm([0.6, 0.7]).tolist() == [1.0, 1.0]  # capped at 1


def test_holm_leaves_rows_without_a_test_out_of_the_family():
    adjusted = S.holm([math.nan, 0.02, 0.01])
    assert math.isnan(adjusted[0]) and adjusted[1:].tolist() == pytest.approx([0.02, 0.02])
    assert S.holm([]).size == 0
    for bad in (1.5, -0.1, math.inf):
        with pytest.raises(ValueError, match=r"p values must lie in \[0, 1\]"):
            S.holm([0.01, bad])


# --------------------------------------------------------------------------- Clopper-Pearson, binomial


def test_clopper_pearson_on_known_values():
    # at k = 0 and k = n the interval has a closed form: 1 - (alpha/2)^(1/n) and (alpha/2)^(1/n)
    assert S.clopper_pearson(0, 10) == pytest.approx((0.0, 1 - 0.025**0.1))
    assert S.clopper_pearson(10, 10) == pytest.approx((0.025**0.1, 1.0))
    assert S.clopper_pearson(3, 3) == pytest.approx((0.29240177, 1.0))
    assert S.clopper_pearson(5, 10) == pytest.approx((0.187086, 0.812914), abs=1e-6)  # tabulated
    lo90, hi90 = S.clopper_pearson(5, 10, level=0.9)
    assert 0.187086 < lo90 < 0.5 < hi90 < 0.812914
    assert all(math.isnan(x) for x in S.clopper_pearson(0, 0))
    with pytest.raises(ValueError, match=r"k must be an integer in \[0, n=3\], got 4"):
        S.clopper_pearson(4, 3)


def test_binomial_test_against_one_half():
    assert S.binomial_test(3, 3).p == pytest.approx(0.25)  # three runs can never be significant
    assert S.binomial_test(0, 3).p == pytest.approx(0.25)
    assert S.binomial_test(10, 10).p == pytest.approx(2 / 1024)
    assert S.binomial_test(8, 10).p == pytest.approx(2 * (45 + 10 + 1) / 1024)
    r = S.binomial_test(8, 10)
    assert r.fraction == 0.8 and (r.k, r.n) == (8, 10) and (r.ci_lo, r.ci_hi) == S.clopper_pearson(8, 10)
    assert math.isnan(S.binomial_test(0, 0).p)
    with pytest.raises(ValueError, match="p0 must be"):
        S.binomial_test(1, 2, p0=1.0)


# --------------------------------------------------------------------------- coverage


@pytest.mark.parametrize("n", [3, 10])
def test_the_welch_interval_covers_about_95_percent(n):
    assert 0.93 <= S.welch_coverage(n, trials=4000) <= 0.97


def test_welch_covers_with_unequal_spreads_where_the_percentile_bootstrap_does_not():
    assert 0.93 <= S.welch_coverage(3, trials=4000, sd_ratio=4.0) <= 0.97
    assert S.bootstrap_coverage(3, groups=2, trials=1000, n_boot=1000) < 0.88  # about 80 %
    with pytest.raises(ValueError, match="n_values must be an integer >= 2"):
        S.welch_coverage(1)


# --------------------------------------------------------------------------- synthetic histories

EVALUATIONS = 12


def synthetic_history(runs: dict[str, list[dict[str, float]]], episodes: int = 3) -> pd.DataFrame:
    """A tidy history in the layout of ``load_history``. ``runs`` maps a condition to one
    dict per seed with that run's ``distance``, ``positive_work`` and ``energy_index`` per
    episode, the same at every evaluation; the per-episode ratios follow from them."""
    mass = A.claims.model_mass()
    rows = []
    for condition, seeds in runs.items():
        gait, speed, springs = condition.split("-")
        for seed, values in enumerate(seeds):
            for i in range(1, EVALUATIONS + 1):
                for k in range(episodes):
                    d, pw = values["distance"], values["positive_work"]
                    rows.append(
                        {
                            "run_id": f"{condition}-s{seed}-synthetic",
                            "condition": condition,
                            "gait": gait,
                            "target_speed": float(speed[1:]),
                            "springs": springs,
                            "seed": seed,
                            "timesteps": 1000 * i,
                            "episode": k,
                            "distance": d,
                            "positive_work": pw,
                            "energy_index": values["energy_index"],
                            "energy_per_metre": pw / d,
                            "cost_of_transport": pw / (mass * G * d),
                        }
                    )
    return pd.DataFrame(rows)


def seeds(distances, work=None, index=None):
    """One dict per seed; the work and the energy index default to 600 J and 3000 in every run."""
    work = [600.0] * len(distances) if work is None else work
    index = [3000.0] * len(distances) if index is None else index
    assert len(work) == len(index) == len(distances)
    return [{"distance": d, "positive_work": w, "energy_index": e} for d, w, e in zip(distances, work, index)]


def cyclic_contacts(phases: dict[str, tuple[int, int]], period: int = 10, cycles: int = 12) -> np.ndarray:
    """(T, 4) contacts of feet LF, RF, LH, RH: each in stance for ``length`` steps from ``start``."""
    t = np.arange(period * cycles)
    return np.stack([((t - phases[f][0]) % period) < phases[f][1] for f in ("LF", "RF", "LH", "RH")], axis=1)


BOUND = cyclic_contacts({"LF": (0, 5), "RF": (0, 5), "LH": (5, 5), "RH": (5, 5)})
TROT = cyclic_contacts({"LF": (0, 5), "RF": (5, 5), "LH": (5, 5), "RH": (0, 5)})
ROTARY = cyclic_contacts({"LF": (0, 4), "RF": (2, 4), "LH": (5, 4), "RH": (7, 4)})


def rollouts_for(history: pd.DataFrame, patterns: dict[str, np.ndarray], episodes: int = 3) -> dict:
    runs = history.drop_duplicates("run_id").set_index("run_id")["condition"]
    return {r: [fake_rollout(patterns[c])] * episodes for r, c in runs.items() if c in patterns}


def row(claims: pd.DataFrame, metric: str, comparison: str) -> pd.Series:
    match = claims[(claims["metric"] == metric) & (claims["comparison"] == comparison)]
    assert len(match) == 1, (metric, comparison)
    return match.iloc[0]


@pytest.fixture(scope="module")
def paper_like():
    """Five of the seven conditions (no spring runs), three seeds each."""
    h = synthetic_history(
        {
            "none-v3-default": seeds([100, 104, 96]),
            "gallop-v3-default": seeds([100, 101, 102], work=(500, 700, 600), index=(2900, 3100, 3000)),
            "trot-v3-default": seeds([110, 111, 112], work=(640, 560, 600), index=(3050, 2950, 3000)),
            "gallop-v5-default": seeds([150, 151, 152]),
            "trot-v5-default": seeds([170, 171, 172]),
        }
    )
    rollouts = rollouts_for(h, {"gallop-v3-default": BOUND, "trot-v3-default": TROT, "none-v3-default": ROTARY})
    return h, A.claims_table(h, rollouts)


def test_claims_table_has_the_plan_columns_and_rows(paper_like):
    _, claims = paper_like
    assert tuple(claims.columns) == A.CLAIMS_COLUMNS
    assert {"claim", "experiment", "metric", "comparison", "effect", "ci_lo", "ci_hi", "p", "p_perm", "p_holm"} | {
        "n_a",
        "n_b",
        "verdict",
        "expected_sign",
        "statistic",
    } <= set(claims.columns)
    assert len(claims) == 4 + 3 + 2 + 8 + 3 + 4
    assert set(claims["verdict"]) <= set(A.VERDICTS)
    energy = claims[claims["claim"].str.startswith("gallop uses less energy")]
    assert energy["metric"].tolist() == [m for m in A.claims.ENERGY_METRICS for _ in (3, 5)]


def test_a_clear_difference_is_supported_with_welch_on_run_level_values(paper_like):
    _, claims = paper_like
    r = row(claims, "distance", "trot v3 - gallop v3")
    w = S.welch_test([110, 111, 112], [100, 101, 102])  # the runs' final values
    assert r["verdict"] == "supported" and r["test"] == "welch"
    assert (r["effect"], r["ci_lo"], r["ci_hi"], r["p"], r["df"]) == pytest.approx(
        (w.effect, w.ci_lo, w.ci_hi, w.p, w.df)
    )
    assert r["p_perm"] == pytest.approx(0.1)  # 3 against 3: the permutation p cannot go lower
    assert (r["n_a"], r["n_b"]) == (3, 3) and pd.isna(r["hits"])


def test_a_clear_difference_the_other_way_is_contradicted(paper_like):
    _, claims = paper_like
    r = row(claims, "distance", "gallop v5 - trot v5")
    assert r["effect"] == pytest.approx(-20.0) and r["expected_sign"] == 1
    assert r["p_holm"] < 0.05 and r["verdict"] == "contradicted"


def test_overlapping_groups_and_groups_without_spread_are_not_resolved(paper_like):
    _, claims = paper_like
    overlap = row(claims, "energy_per_metre", "gallop v3 - trot v3")
    assert overlap["p"] > 0.05 and overlap["verdict"] == "not resolved"
    # constant learning curves reach 90 % at the first evaluation in every run: no spread, no test
    steps = claims[claims["statistic"] == "steps_to_fraction"]
    assert steps["p"].isna().all() and steps["p_holm"].isna().all()
    assert (steps["effect"] == 0).all() and (steps["verdict"] == "not resolved").all()


def test_the_gallop_maps_gait_is_by_construction_and_out_of_the_holm_family(paper_like):
    _, claims = paper_like
    gait = claims[claims["test"] == "binomial"].set_index("claim")
    gallop = gait.loc["gallop specification moves left and right in phase"]
    assert gallop["verdict"] == "by construction" and math.isnan(gallop["p_holm"])
    assert gallop["effect"] == 1.0 and gallop["hits"] == 3 and gallop["p"] == pytest.approx(0.25)
    trot = gait.loc["trot specification gives a trot-like gait"]
    assert trot["verdict"] == "not resolved" and (trot["ci_lo"], trot["ci_hi"]) == pytest.approx((0.29240177, 1))
    family = claims["p_holm"].notna()
    assert not family[claims["verdict"] == "by construction"].any()
    assert claims.loc[family, "p_holm"].tolist() == pytest.approx(S.holm(claims.loc[family, "p"]).tolist())
    assert family.sum() == claims["p"].notna().sum() - 1  # every tested row but the one by construction


# The gallop map keeps each pair's feet together; here the hind pair steps twice per fore stride.
HIND_TWICE = np.stack(
    [(np.arange(120) % 10) < 5, (np.arange(120) % 10) < 5, (np.arange(120) % 5) < 2, (np.arange(120) % 5) < 2], axis=1
)


def test_the_gallop_row_counts_in_phase_runs_whatever_their_rhythm():
    h = synthetic_history({"gallop-v3-default": seeds([100, 101, 102])})
    labels = A.gait_labels(rollouts_for(h, {"gallop-v3-default": HIND_TWICE}))
    assert set(labels["label"]) == {"mixed-frequency"} and labels["left_right_in_phase"].all()
    claims = A.claims_table(h, rollouts_for(h, {"gallop-v3-default": HIND_TWICE}))
    gallop = claims.set_index("claim").loc["gallop specification moves left and right in phase"]
    assert (gallop["hits"], gallop["n_a"], gallop["verdict"]) == (3, 3, "by construction")


def test_a_gallop_run_out_of_phase_is_flagged_and_not_called_by_construction():
    h = synthetic_history({"gallop-v3-default": seeds([100, 101, 102])})
    with pytest.warns(UserWarning, match="do not move left and right in phase"):
        claims = A.claims_table(h, rollouts_for(h, {"gallop-v3-default": TROT}))
    gallop = claims.set_index("claim").loc["gallop specification moves left and right in phase"]
    assert (gallop["hits"], gallop["verdict"]) == (0, "not resolved") and math.isnan(gallop["p_holm"])


def test_conditions_without_runs_give_no_data(paper_like):
    history, claims = paper_like
    springs = claims[claims["experiment"] == "springs"]
    assert len(springs) == 7 and (springs["verdict"] == "no data").all()
    assert springs[["effect", "p", "p_holm"]].isna().all().all()
    assert A.claims_table(history.iloc[0:0])["verdict"].eq("no data").all()


def test_gait_rows_with_ten_runs_are_resolved_both_ways():
    h = synthetic_history({"none-v3-default": seeds([100] * 10), "trot-v3-default": seeds([100] * 10)})
    good = A.claims_table(h, rollouts_for(h, {"trot-v3-default": TROT, "none-v3-default": ROTARY}))
    gait = good[good["test"] == "binomial"].set_index("claim")
    trot, none = (
        gait.loc["trot specification gives a trot-like gait"],
        gait.loc["no specification gives no single clean symmetric gait"],
    )
    assert trot["hits"] == 10 and trot["p"] == pytest.approx(2 / 1024)
    assert trot["p_holm"] == pytest.approx(2 * 2 / 1024)  # the family: these two rows (the rest: no spread)
    assert (trot["verdict"], none["verdict"]) == ("supported", "supported")
    assert gait.loc["gallop specification moves left and right in phase", "verdict"] == "no data"
    bad = A.claims_table(h, rollouts_for(h, {"trot-v3-default": BOUND, "none-v3-default": TROT}))
    gait = bad[bad["test"] == "binomial"]
    assert gait["verdict"].tolist() == ["no data", "contradicted", "contradicted"]


def test_a_run_gait_is_its_modal_label_with_ties_to_the_earliest_episode():
    h = synthetic_history({"trot-v3-default": seeds([100, 100, 100])})
    run_ids = sorted(h["run_id"].unique())
    episodes = {
        run_ids[0]: [TROT, BOUND, BOUND, TROT],  # 2 against 2, episode 0 trots: a trot-like run
        run_ids[1]: [BOUND, TROT, TROT, BOUND],  # 2 against 2, episode 0 bounds: a bound
        run_ids[2]: [BOUND, TROT, TROT, TROT],  # 3 of 4 trot-like
    }
    rollouts = {r: [fake_rollout(c) for c in contacts] for r, contacts in episodes.items()}
    claims = A.claims_table(h, rollouts).set_index("claim")
    trot = claims.loc["trot specification gives a trot-like gait"]
    assert (trot["hits"], trot["n_a"]) == (2, 3) and trot["effect"] == pytest.approx(2 / 3)


# --------------------------------------------------------------------------- run-level values


def test_final_value_is_the_mean_of_the_last_ten_evaluation_means():
    rows = [
        {"run_id": "r", "condition": "c", "seed": 0, "timesteps": 1000 * i, "episode": k, "distance": i + (-1) ** k}
        for i in range(1, 16)
        for k in range(2)
    ]
    finals = A.run_finals(pd.DataFrame(rows), "distance", window=10)
    assert finals["value"].tolist() == pytest.approx([np.mean(range(6, 16))])  # evaluations 6..15
    assert finals["episode_mean"].isna().all()


def test_ratio_metrics_are_ratios_of_sums_with_the_episode_mean_beside():
    # the last two evaluations: one stalled episode (0.5 m) among 10 m ones; an earlier one is ignored
    distance = [[1.0, 1.0], [10.0, 10.0], [10.0, 0.5]]
    work, index = 100.0, 20.0
    rows = [
        {
            "run_id": "r",
            "condition": "c",
            "seed": 0,
            "timesteps": 1000 * (i + 1),
            "episode": k,
            "distance": d,
            "positive_work": 9999.0 if i == 0 else work,
            "energy_index": index,
            "energy_per_metre": (9999.0 if i == 0 else work) / d,
            "cost_of_transport": math.nan,
        }
        for i, evaluation in enumerate(distance)
        for k, d in enumerate(evaluation)
    ]
    h = pd.DataFrame(rows)
    metre = A.run_finals(h, "energy_per_metre", window=2).iloc[0]
    assert metre["value"] == pytest.approx(4 * work / 30.5)
    assert metre["episode_mean"] == pytest.approx((10 + 10 + 10 + 200) / 4)  # the stalled episode dominates
    assert A.run_finals(h, "index_per_metre", window=2).iloc[0]["value"] == pytest.approx(4 * index / 30.5)
    cot = A.run_finals(h, "cost_of_transport", window=2).iloc[0]
    assert cot["value"] == pytest.approx(4 * work / (A.claims.model_mass() * G * 30.5))
    assert A.claims.model_mass() == pytest.approx(52.04)
    with pytest.raises(ValueError, match="positive_work"):
        A.run_finals(h.drop(columns="positive_work"), "energy_per_metre")


def test_energy_rows_carry_the_per_episode_mean_beside_the_ratio_of_sums(paper_like):
    _, claims = paper_like
    ratio = claims[claims["metric"].isin(["energy_per_metre", "index_per_metre", "cost_of_transport"])]
    others = claims[~claims.index.isin(ratio.index)]
    assert others["effect_episode_mean"].isna().all()
    present = ratio[ratio["verdict"] != "no data"]
    # one distance per run here, so the two definitions agree
    assert present["effect_episode_mean"].tolist() == pytest.approx(present["effect"].tolist())


# --------------------------------------------------------------------------- quadlab claims

SHIPPED = Path(__file__).resolve().parent.parent / "results"


@pytest.fixture
def two_runs(tmp_path, monkeypatch):
    """A results folder with copies of two shipped gait-spec runs (seed 0 of gallop and none)."""
    monkeypatch.setenv("QUADLAB_QUICK", "0")  # the shipped runs are full-length runs
    folder = tmp_path / "results"
    for pattern in ("gallop-v3-default-s0-*", "none-v3-default-s0-*"):
        (run,) = SHIPPED.glob(pattern)
        shutil.copytree(run, folder / run.name)
    return folder


def test_claims_command_prints_every_column_as_csv(two_runs, capsys):
    assert main(["claims", "gait-spec", "--results", str(two_runs), "--csv"]) == 0
    out, err = capsys.readouterr()
    table = list(csv.DictReader(io.StringIO(out)))
    assert tuple(table[0]) == A.CLAIMS_COLUMNS and err == ""
    assert len(table) == 4 + 3 + 2 + 8 + 3 + 4
    by_claim = {(r["claim"], r["metric"]): r for r in table}
    auc = by_claim[("gallop specification speeds up learning (AUC)", "distance")]
    assert (auc["n_a"], auc["n_b"], auc["p"], auc["verdict"]) == ("1", "1", "", "not resolved")  # one run each
    assert float(auc["effect"]) != 0
    gallop = by_claim[("gallop specification moves left and right in phase", "gait label")]
    assert gallop["verdict"] == "by construction" and gallop["n_b"] == ""
    assert {r["verdict"] for r in table} <= set(A.VERDICTS)


def test_claims_command_prints_an_aligned_text_table(two_runs, capsys):
    assert main(["claims", "gait-spec", "--results", str(two_runs)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:3] == ["claim", "metric", "comparison"] and lines[0].rstrip().endswith("verdict")
    assert len(lines) == 1 + 24
    start = lines[0].index("verdict")
    assert {line[start:].strip() for line in lines[1:]} <= set(A.VERDICTS)


def test_claims_command_errors_are_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("QUADLAB_QUICK", "0")
    cases = [
        (["claims", "paper", "--results", str(tmp_path / "nowhere")], ["does not exist"]),
        (["claims", "nonsense", "--results", str(tmp_path)], ["unknown experiment 'nonsense'"]),
        (["claims", "springs", "--results", str(tmp_path)], ["none of its 9 runs is finished"]),
    ]
    for argv, words in cases:
        assert main(argv) == 2
        out, err = capsys.readouterr()
        lines = err.strip().splitlines()
        assert out == "" and len(lines) == 1 and lines[0].startswith("quadlab claims: error: "), err
        for word in words:
            assert word in lines[0], (word, lines[0])
