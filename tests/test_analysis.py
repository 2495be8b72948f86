"""quadlab.analysis on synthetic histories and rollouts whose answers are known."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from quadlab import analysis as A
from quadlab.measure.rollout import Rollout
from quadlab.runs.config import RunConfig

STEPS = np.arange(1000, 40_001, 1000)
METRICS = ("distance", "energy_index", "energy_per_metre", "cost_of_transport", "positive_work")
PAPER_CONDITIONS = (
    "none-v3-default",
    "gallop-v3-default",
    "trot-v3-default",
    "gallop-v5-default",
    "trot-v5-default",
    "gallop-v3-min",
    "gallop-v3-max",
)


def rising(final: float, tau: float):
    """A learning curve that rises to ``final`` with time constant ``tau`` steps."""
    return lambda t, seed: final * (1 - np.exp(-t / tau))


def make_history(
    curves: dict, seeds=(0, 1, 2), episodes: int = 3, noise: float = 0.0, steps=STEPS, rng_seed: int = 0
) -> pd.DataFrame:
    """A tidy history like load_history's. ``curves`` maps a condition to a function
    ``(timesteps, seed) -> value`` (used for every metric) or to a dict metric -> function."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    for cond, spec in curves.items():
        fns = spec if isinstance(spec, dict) else {m: spec for m in METRICS}
        gait, speed, springs = cond.split("-")
        for seed in seeds:
            run_id = f"{cond}-s{seed}-00000000"
            values = {m: f(np.asarray(steps, dtype=float), seed) for m, f in fns.items()}
            for i, t in enumerate(steps):
                for k in range(episodes):
                    row = {
                        "run_id": run_id,
                        "condition": cond,
                        "gait": gait,
                        "target_speed": float(speed[1:]),
                        "springs": springs,
                        "seed": seed,
                        "timesteps": int(t),
                        "wall_time": float(t),
                        "episode": k,
                        "eval_seed": 1000 * seed + k,
                    }
                    for m in METRICS:
                        base = values[m][i] if m in values else 0.0
                        row[m] = base + noise * rng.standard_normal()
                    rows.append(row)
    return pd.DataFrame(rows)


def constant(value: float, seed_spread: float = 0.0):
    return lambda t, seed: np.full_like(t, value + seed_spread * (seed - 1))


# --------------------------------------------------------------------------- curves


def test_per_run_curves_average_the_episodes():
    h = make_history({"gallop-v3-default": constant(2.0)}, seeds=(0,), episodes=2, steps=[100, 200])
    h.loc[h["episode"] == 0, "distance"] = [1.0, 3.0]
    h.loc[h["episode"] == 1, "distance"] = [2.0, 5.0]
    c = A.per_run_curves(h, "distance")
    assert list(c["timesteps"]) == [100, 200]
    assert c["value"].tolist() == [1.5, 4.0]
    assert set(c.columns) >= {"run_id", "condition", "seed", "timesteps", "value"}


def test_learning_curves_mean_std_and_band_across_seeds():
    h = make_history({"trot-v3-default": lambda t, s: t / 1000 + 2.0 * s}, episodes=2)
    lc = A.learning_curves(h, "distance")
    assert list(lc.columns) == ["condition", "timesteps", "mean", "std", "lo", "hi", "n_seeds"]
    first = lc.iloc[0]
    assert first["timesteps"] == 1000 and first["n_seeds"] == 3
    assert first["mean"] == pytest.approx(1.0 + 2.0)  # seeds add 0, 2, 4
    assert first["std"] == pytest.approx(2.0)  # sample std of 0, 2, 4
    assert first["lo"] == pytest.approx(1.0) and first["hi"] == pytest.approx(5.0)


def test_learning_curves_single_seed_has_zero_band():
    lc = A.learning_curves(make_history({"trot-v3-default": constant(1.0)}, seeds=(0,)), "distance")
    assert (lc["std"] == 0).all() and (lc["n_seeds"] == 1).all()


def test_unknown_metric_is_named():
    with pytest.raises(ValueError, match="speediness"):
        A.per_run_curves(make_history({"trot-v3-default": constant(1.0)}), "speediness")


def test_final_values_keep_episode_rows_of_the_last_window():
    h = make_history({"gallop-v3-default": lambda t, s: t}, episodes=3)
    fv = A.final_values(h, "distance", window=4)
    assert len(fv) == 3 * 4 * 3  # runs x evaluations x episodes
    assert fv["timesteps"].min() == STEPS[-4]
    assert set(fv.columns) >= {"run_id", "episode", "value"}
    assert A.final_values(h, "distance", window=1000)["timesteps"].nunique() == len(STEPS)
    with pytest.raises(ValueError, match="window"):
        A.final_values(h, "distance", window=0)


# --------------------------------------------------------------------------- convergence


def test_faster_condition_has_larger_auc_and_fewer_steps_to_90():
    h = make_history({"gallop-v3-default": rising(100, 2000), "none-v3-default": rising(100, 12_000)}, noise=1.0)
    conv = A.convergence(h, "distance")
    fast = conv[conv["condition"] == "gallop-v3-default"]
    slow = conv[conv["condition"] == "none-v3-default"]
    assert fast["auc"].min() > slow["auc"].max()
    assert fast["steps_to_fraction"].max() < slow["steps_to_fraction"].min()
    # a noiseless exponential reaches 90 % of its final value near tau * ln 10
    exact = A.convergence(make_history({"gallop-v3-default": rising(100, 2000)}, seeds=(0,)))
    assert exact["steps_to_fraction"].iloc[0] == pytest.approx(2000 * math.log(10), abs=1500)
    assert exact["final"].iloc[0] == pytest.approx(100, rel=1e-3)
    assert exact["auc"].iloc[0] == pytest.approx(np.mean(100 * (1 - np.exp(-STEPS / 2000))))


def test_steps_to_fraction_on_a_step_curve():
    t = np.arange(1, 21) * 10
    v = np.where(t >= 100, 10.0, 0.0)
    # centred mean of 5: at t=90 the window is (0,0,0,10,10)/5 = 4 ... reaches 9 only at t=120
    assert A.steps_to_fraction(t, v, final=10.0, fraction=0.9) == 120.0
    assert A.steps_to_fraction(t, v, final=10.0, fraction=0.9, smooth=1) == 100.0
    assert math.isnan(A.steps_to_fraction(t, v, final=100.0))  # never gets there
    assert math.isnan(A.steps_to_fraction([], [], final=1.0))


def test_steps_to_fraction_uses_the_improvement_when_final_is_not_positive():
    t = np.arange(1, 11) * 100.0
    v = np.linspace(-10.0, -1.0, 10)  # rises from -10 to -1: 90 % of the way is -1.9
    assert A.steps_to_fraction(t, v, final=-1.0, smooth=1) == 1000.0
    assert A.steps_to_fraction(t, v, final=-2.0, smooth=1) == 900.0  # -10 + 0.9 * 8 = -2.8
    # a falling curve (an energy) approaches its final value from above
    e = np.linspace(100.0, 10.0, 10)
    assert A.steps_to_fraction(t, e, final=10.0, smooth=1) == 1000.0  # 100 - 0.9 * 90 = 19
    assert A.steps_to_fraction(t, e, final=20.0, smooth=1) == 900.0  # 100 - 0.9 * 80 = 28


def test_convergence_summary_has_a_ci_across_seeds():
    h = make_history({"gallop-v3-default": lambda t, s: (100 + 10 * s) * (1 - np.exp(-t / 3000))})
    s = A.convergence_summary(h, n_boot=2000)
    row = s.iloc[0]
    assert row["n_seeds"] == 3 and row["n_reached"] == 3
    assert row["final_lo"] < row["final"] < row["final_hi"]
    assert row["final"] == pytest.approx(110, rel=1e-2)
    assert row["final_lo"] >= 99.9 and row["final_hi"] <= 120.0


# --------------------------------------------------------------------------- bootstrap


def test_bootstrap_ci_contains_the_true_mean_and_shrinks_with_more_data():
    rng = np.random.default_rng(1)
    small, large = rng.normal(5.0, 1.0, 10), rng.normal(5.0, 1.0, 1000)
    est_s, lo_s, hi_s = A.bootstrap_ci(small, n_boot=4000)
    est_l, lo_l, hi_l = A.bootstrap_ci(large, n_boot=4000)
    assert lo_s < 5.0 < hi_s and lo_l < 5.0 < hi_l
    assert est_s == pytest.approx(small.mean()) and lo_s < est_s < hi_s
    assert (hi_l - lo_l) < 0.3 * (hi_s - lo_s)  # width ~ 1/sqrt(n): 10x the samples, ~1/3 the width


def test_bootstrap_ci_is_reproducible_and_handles_edge_cases():
    v = np.arange(10.0)
    assert A.bootstrap_ci(v, seed=3) == A.bootstrap_ci(v, seed=3)
    assert A.bootstrap_ci([4.0]) == (4.0, 4.0, 4.0)
    assert all(math.isnan(x) for x in A.bootstrap_ci([]))
    assert A.bootstrap_ci([1.0, np.nan, 3.0], n_boot=100)[0] == 2.0  # NaN dropped
    med = A.bootstrap_ci(v, statistic=np.median, n_boot=500)
    no_axis = A.bootstrap_ci(v, statistic=lambda x: float(np.median(x)), n_boot=500)
    assert med[0] == no_axis[0] == 4.5
    for bad in (95, 1, 0):  # a level must lie strictly inside (0, 1)
        with pytest.raises(ValueError, match=r"^level must be a finite number > 0 and < 1, got "):
            A.bootstrap_ci(v, level=bad)
    with pytest.raises(ValueError, match="n_boot"):
        A.bootstrap_ci(v, n_boot=0)


def test_bootstrap_diff_of_two_samples():
    rng = np.random.default_rng(2)
    est, lo, hi = A.bootstrap_diff(rng.normal(3, 0.1, 20), rng.normal(1, 0.1, 20), n_boot=2000)
    assert est == pytest.approx(2.0, abs=0.1) and 1.8 < lo < est < hi < 2.2


def episodes_frame(run_means, episodes: int = 10, spread: float = 1.0, seed: int = 0, prefix: str = "r"):
    rng = np.random.default_rng(seed)
    return pd.DataFrame(
        [
            {"run_id": f"{prefix}{i}", "episode": k, "value": m + spread * rng.standard_normal()}
            for i, m in enumerate(run_means)
            for k in range(episodes)
        ]
    )


def test_hierarchical_bootstrap_on_identical_groups_is_centred_on_zero():
    a = episodes_frame([1.0, 2.0, 3.0])
    est, lo, hi = A.hierarchical_bootstrap_diff(a, a.copy(), n_boot=4000)
    assert est == 0.0
    assert lo < 0 < hi
    assert abs(lo + hi) < 0.25 * (hi - lo)  # roughly symmetric about 0


def test_hierarchical_bootstrap_finds_a_clear_difference():
    a = episodes_frame([10.0, 10.5, 9.5], seed=1, prefix="a")
    b = episodes_frame([5.0, 5.5, 4.5], seed=2, prefix="b")
    est, lo, hi = A.hierarchical_bootstrap_diff(a, b, n_boot=4000)
    assert 3.0 < lo < est < hi < 7.0
    assert est == pytest.approx(5.0, abs=0.6)


def test_hierarchical_bootstrap_counts_seeds_not_episodes():
    # Runs far apart, episodes within a run nearly equal: pooling the 300 episodes as if they
    # were independent would give a narrow interval; resampling seeds must not.
    a = episodes_frame([0.0, 5.0, 10.0, 15.0, 20.0], episodes=100, spread=0.01)
    est, lo, hi = A.hierarchical_bootstrap(a, n_boot=4000)
    _, plo, phi = A.bootstrap_ci(a["value"], n_boot=4000)
    assert est == pytest.approx(10.0, abs=0.01)
    assert (hi - lo) > 5 * (phi - plo)
    # the mean of 5 seeds drawn from {0, 5, ..., 20}: sd sqrt(50 / 5), a 95 % width near 12.4
    assert lo < 10 < hi and 10 < hi - lo < 15


def test_hierarchical_bootstrap_also_resamples_episodes_within_runs():
    one_run = episodes_frame([5.0], episodes=50, spread=1.0, seed=3)
    est, lo, hi = A.hierarchical_bootstrap(one_run, n_boot=4000)
    _, plo, phi = A.bootstrap_ci(one_run["value"], n_boot=4000)
    assert lo < 5.0 < hi
    assert (hi - lo) == pytest.approx(phi - plo, rel=0.15)  # one run: the plain bootstrap


def test_hierarchical_bootstrap_empty_group_gives_nan():
    empty = pd.DataFrame(columns=["run_id", "episode", "value"])
    assert all(math.isnan(x) for x in A.hierarchical_bootstrap_diff(episodes_frame([1.0]), empty))
    with pytest.raises(ValueError, match="run_id"):
        A.hierarchical_bootstrap_diff(pd.DataFrame({"value": [1.0]}), empty)


# --------------------------------------------------------------------------- claims


def test_verdict_rules():
    assert A.verdict(2.0, 0.01, +1) == "supported"
    assert A.verdict(-2.0, 0.01, +1) == "contradicted"
    assert A.verdict(-2.0, 0.01, -1) == "supported"
    assert A.verdict(2.0, 0.2, +1) == "not resolved"
    assert A.verdict(0.9, 0.01, +1, null=0.5) == "supported"
    assert A.verdict(0.1, 0.01, +1, null=0.5) == "contradicted"
    assert A.verdict(2.0, math.nan, +1) == "not resolved"  # no test: fewer than 2 runs, or no spread
    assert A.verdict(2.0, 0.04, +1, alpha=0.01) == "not resolved"
    assert A.verdict(math.nan, math.nan, +1) == "no data"
    with pytest.raises(ValueError, match="expected_sign must be"):
        A.verdict(1.0, 0.01, 0)


def test_one_run_per_group_is_not_resolved_without_a_test():
    h = paper_history(+1)
    claims = A.claims_table(h[h["seed"] == 0])
    assert (claims["verdict"] == "not resolved").all(), claims[["comparison", "verdict"]]
    assert claims[["p", "p_perm", "p_holm", "ci_lo", "ci_hi"]].isna().all().all()
    assert claims["effect"].notna().all() and (claims[["n_a", "n_b"]] == 1).all().all()
    two = A.claims_table(h[h["seed"] < 2])  # two runs a group: tested
    assert two["p"].notna().all() and (two[["n_a", "n_b"]] == 2).all().all()
    with pytest.raises(ValueError, match="alpha"):
        A.claims_table(h, alpha=1.5)


def paper_history(direction: int, seed_spread: float = 0.5, rng_seed: int = 0) -> pd.DataFrame:
    """Every paper condition; ``direction=+1`` makes every claim clearly true, -1 clearly false,
    0 makes all conditions equal."""
    d = direction
    dist_final = {
        "none-v3-default": 100,
        "gallop-v3-default": 100,
        "trot-v3-default": 100 + 10 * d,
        "gallop-v5-default": 160 + 10 * d,
        "trot-v5-default": 160,
        "gallop-v3-min": 100 - 10 * d,
        "gallop-v3-max": 100 + 10 * d,
    }
    tau = {c: 2000 if (c != "none-v3-default" or d == 0) else 2000 + 8000 * d for c in dist_final}
    if d < 0:
        tau = {c: 10_000 for c in dist_final} | {"none-v3-default": 2000}
    energy = {
        "none-v3-default": 50,
        "gallop-v3-default": 50,
        "trot-v3-default": 50 + 10 * d,
        "gallop-v5-default": 60,
        "trot-v5-default": 60 + 10 * d,
        "gallop-v3-min": 50 + 10 * d,
        "gallop-v3-max": 50 - 10 * d,
    }

    def spec(c):  # seeds differ a little in final value and (by 10 %) in how fast they get there
        return {
            "distance": lambda t, s: (
                (dist_final[c] + seed_spread * (s - 1)) * (1 - np.exp(-t / (tau[c] * (1 + 0.1 * (s - 1)))))
            ),
            **{m: constant(energy[c], seed_spread) for m in METRICS[1:]},
        }

    return make_history({c: spec(c) for c in PAPER_CONDITIONS}, noise=0.5, rng_seed=rng_seed)


def test_clearly_true_claims_are_supported():
    claims = A.claims_table(paper_history(+1))
    assert list(claims.columns[:3]) == ["claim", "experiment", "metric"]
    assert {"comparison", "expected_sign", "effect", "ci_lo", "ci_hi", "p", "p_holm", "n_a", "n_b", "verdict"} <= set(
        claims.columns
    )
    assert (claims["verdict"] == "supported").all(), claims[["comparison", "metric", "verdict"]]
    assert (claims[["n_a", "n_b"]] == 3).all().all()
    assert len(claims) == 4 + 2 + 8 + 3 + 4  # the energies under four metrics (index_per_metre added)
    assert (claims["p_holm"] >= claims["p"]).all()
    assert (np.sign(claims["effect"]) == claims["expected_sign"]).all()
    row = claims[(claims["comparison"] == "trot v3 - gallop v3") & (claims["metric"] == "distance")].iloc[0]
    assert row["effect"] == pytest.approx(10.0, abs=0.5) and row["ci_lo"] < 10 < row["ci_hi"]


def test_clearly_false_claims_are_contradicted():
    claims = A.claims_table(paper_history(-1))
    assert (claims["verdict"] == "contradicted").all(), claims[["comparison", "metric", "verdict"]]


def test_overlapping_conditions_are_not_resolved():
    claims = A.claims_table(paper_history(0, seed_spread=20.0))
    final = claims[claims["statistic"].isin(["final", "auc"])]
    assert (final["verdict"] == "not resolved").all(), final[["comparison", "verdict"]]


def test_missing_conditions_give_no_data_rows():
    h = paper_history(+1)
    partial = h[h["condition"].isin(["none-v3-default", "gallop-v3-default", "trot-v3-default"])]
    claims = A.claims_table(partial)
    assert len(claims) == 21  # every claim still has its row
    missing = claims[claims["experiment"] != "gait-spec"]
    present = claims[claims["experiment"] == "gait-spec"]
    assert (present["verdict"] == "supported").all()
    trot_gallop_v3 = missing["comparison"].isin(["trot v3 - gallop v3", "gallop v3 - trot v3"])
    assert trot_gallop_v3.sum() == 5  # distance and the four energies at v3
    assert (missing.loc[~trot_gallop_v3, "verdict"] == "no data").all()
    assert missing.loc[~trot_gallop_v3, ["effect", "ci_lo", "ci_hi"]].isna().all().all()
    assert (missing.loc[trot_gallop_v3, "verdict"] == "supported").all()  # both conditions present
    assert (A.claims_table(h.iloc[0:0])["verdict"] == "no data").all()


# --------------------------------------------------------------------------- gaits


def cyclic_contacts(phases: dict[str, tuple[int, int]], period: int = 10, cycles: int = 12) -> np.ndarray:
    """(T, 4) contacts: each foot (LF, RF, LH, RH) in stance from ``start`` for ``length`` steps
    of every cycle."""
    t = np.arange(period * cycles)
    return np.stack([((t - phases[f][0]) % period) < phases[f][1] for f in ("LF", "RF", "LH", "RH")], axis=1)


BOUND = cyclic_contacts({"LF": (0, 5), "RF": (0, 5), "LH": (5, 5), "RH": (5, 5)})
TROT = cyclic_contacts({"LF": (0, 5), "RF": (5, 5), "LH": (5, 5), "RH": (0, 5)})
ROTARY = cyclic_contacts({"LF": (0, 4), "RF": (2, 4), "LH": (5, 4), "RH": (7, 4)})


def fake_rollout(contacts: np.ndarray, speed: float = 2.0) -> Rollout:
    n = len(contacts)
    return Rollout(
        velocity=np.full(n, speed),
        x_position=np.arange(n) * speed * 0.05,
        torso_height=np.full(n, 0.5),
        ctrl=np.zeros((n, 12)),
        torque=np.zeros((n, 12)),
        joint_power=np.ones((n, 12)),
        foot_contact=contacts,
        foot_force=contacts * 100.0,
        reward=np.zeros(n),
        dt=0.05,
        target_speed=3.0,
        energy_weight=0.1,
        mass=52.04,
        gear=np.ones(12),
    )


def test_synthetic_contact_patterns_have_the_expected_labels():
    labels = A.gait_labels({"b": [fake_rollout(BOUND)], "t": [fake_rollout(TROT)], "r": [fake_rollout(ROTARY)]})
    assert labels["label"].tolist() == ["bound", "trot-like", "gallop"]


def test_gait_claims_from_rollouts():
    h = paper_history(+1)
    run_ids = h.drop_duplicates("run_id").set_index("run_id")["condition"]
    pattern = {"gallop-v3-default": BOUND, "trot-v3-default": TROT, "none-v3-default": ROTARY}
    good = {r: [fake_rollout(pattern[c])] * 3 for r, c in run_ids.items() if c in pattern}
    claims = A.claims_table(h, good)
    gait = claims[claims["statistic"] == "fraction of runs"]
    assert len(gait) == 3 and (gait["null"] == 0.5).all() and (gait["test"] == "binomial").all()
    assert (gait["effect"] == 1.0).all() and (gait["hits"] == 3).all() and (gait["n_a"] == 3).all()
    # the gallop map's gait is by construction (not tested); 3 of 3 runs give p = 0.25: not resolved
    assert gait["verdict"].tolist() == ["by construction", "not resolved", "not resolved"]
    assert gait["p"].tolist() == pytest.approx([0.25] * 3) and math.isnan(gait["p_holm"].iloc[0])
    # swap the patterns: gallop trots, trot bounds, none bounds cleanly -> no run has its gait
    swap = {"gallop-v3-default": TROT, "trot-v3-default": BOUND, "none-v3-default": BOUND}
    bad = {r: [fake_rollout(swap[c])] * 3 for r, c in run_ids.items() if c in swap}
    with pytest.warns(UserWarning, match="do not move left and right in phase"):
        gait = A.claims_table(h, bad).query("statistic == 'fraction of runs'")
    assert (gait["effect"] == 0.0).all() and (gait["hits"] == 0).all()
    # a gallop-map run out of phase breaks the construction: flagged, never "by construction"
    assert gait["verdict"].tolist() == ["not resolved", "not resolved", "not resolved"]
    # rollouts=None leaves the gait rows out
    assert "fraction of runs" not in set(A.claims_table(h, None)["statistic"])


def test_gait_table_majority_duty_factors_and_lags():
    cfg = RunConfig(gait="gallop", seed=4)
    table = A.gait_table(
        {
            cfg.run_id: [fake_rollout(BOUND), fake_rollout(BOUND), fake_rollout(TROT)],
            "trot-v3-default-s1-abcdef12": [fake_rollout(TROT)],
        },
        [cfg],
    )
    row = table.iloc[0]
    assert row["condition"] == "gallop-v3-default" and row["seed"] == 4
    assert row["labels"] == "bound, bound, trot-like" and row["majority"] == "bound"
    assert row["majority_fraction"] == pytest.approx(2 / 3)
    assert row["duty_LF"] == pytest.approx(0.5)
    assert table.iloc[1]["condition"] == "trot-v3-default" and table.iloc[1]["majority"] == "trot-like"
    assert table.iloc[1]["lag_fore_lr"] == pytest.approx(0.5)
    assert table.iloc[1]["lag_diagonal"] == pytest.approx(0.0)


def test_bootstrap_coverage_is_too_low_with_three_values_and_near_nominal_with_many():
    three = A.bootstrap_coverage(3, trials=2000, n_boot=1000)
    many = A.bootstrap_coverage(40, trials=1000, n_boot=1000)
    assert 0.70 < three < 0.80
    assert 0.91 < many < 0.98
    assert A.bootstrap_coverage(3, groups=2, trials=1000, n_boot=500) < 0.9
    assert A.bootstrap_coverage(3, trials=300, n_boot=200, seed=1) == A.bootstrap_coverage(
        3, trials=300, n_boot=200, seed=1
    )
    for bad in ({"n_values": 1}, {"n_values": 3, "groups": 3}, {"n_values": 3, "level": 1.0}):
        with pytest.raises(ValueError):
            A.bootstrap_coverage(**bad)


# --------------------------------------------------------------------------- late change


def test_late_change_compares_the_last_window_with_one_steps_earlier():
    # a linear curve t / 1000: the last 3 evaluations (38k..40k) average 39, the 3 at or
    # before 40k - 10k (28k..30k) average 29, so the change is 39 / 29 - 1
    linear = {"gallop-v3-default": lambda t, s: t / 1000}
    out = A.late_change(make_history(linear, seeds=(0,)), steps=10_000, window=3)
    assert list(out.columns) == ["run_id", "condition", "seed", "earlier", "final", "change"]
    row = out.iloc[0]
    assert (row["earlier"], row["final"]) == pytest.approx((29.0, 39.0))
    assert row["change"] == pytest.approx(39 / 29 - 1)
    # a levelled-off curve changes by (almost) nothing
    flat = A.late_change(make_history({"trot-v3-default": rising(100, 2000)}), steps=10_000)
    assert len(flat) == 3 and (flat["change"].abs() < 1e-3).all()


def test_late_change_of_a_run_shorter_than_the_steps_is_nan_and_bad_steps_are_refused():
    short = A.late_change(make_history({"gallop-v3-default": constant(1.0)}, seeds=(0,)), steps=50_000)
    assert math.isnan(short.iloc[0]["earlier"]) and math.isnan(short.iloc[0]["change"])
    with pytest.raises(ValueError, match="steps must be a positive integer, got 0"):
        A.late_change(make_history({"gallop-v3-default": constant(1.0)}), steps=0)


# --------------------------------------------------------------------------- energy during learning


def test_energy_during_learning_finds_the_peak_the_fall_and_when_a_run_moves():
    # the index rises to a peak at 10k steps and falls back to a quarter of it by the end;
    # the distance passes 50 m at 25k; the return is -(distance gap + energy term)
    def index(t, seed):
        return np.where(t <= 10_000, t / 100, 100 - 75 * (t - 10_000) / 30_000)

    curves = {"gallop-v3-default": {"energy_index": index, "distance": lambda t, s: 4 * t / 1000 - 50}}
    h = make_history(curves, seeds=(0,))
    h["return"] = -(1000 - h["distance"]) - 0.1 * h["energy_index"]
    out = A.energy_during_learning(h, energy_weight=0.1, early=(5_000, 15_000), smooth=1, window=1)
    assert list(out.columns) == ["condition", "seed", *A.curves.ENERGY_DURING_LEARNING_COLUMNS]
    row = out.iloc[0]
    assert row["peak_at"] == 10_000 and row["peak"] == pytest.approx(100.0)
    assert row["final"] == pytest.approx(25.0) and row["fall"] == pytest.approx(0.75)
    assert row["moving_at"] == 26_000  # 4 * 26 - 50 = 54 > 50, 4 * 25 - 50 = 50 is not
    early = h[(h["timesteps"] >= 5_000) & (h["timesteps"] <= 15_000)]
    share = 0.1 * early["energy_index"].mean() / -early["return"].mean()
    assert row["early_energy_share"] == pytest.approx(share)
    assert row["early_distance"] == pytest.approx(early["distance"].mean())


def test_energy_during_learning_of_no_runs_is_an_empty_table_and_bad_input_is_refused():
    h = make_history({"gallop-v3-default": constant(1.0)}, seeds=(0,))
    h["return"] = -1.0
    empty = A.energy_during_learning(h.iloc[:0], energy_weight=0.1)
    assert empty.empty and list(empty.columns) == ["condition", "seed", *A.curves.ENERGY_DURING_LEARNING_COLUMNS]
    never = A.energy_during_learning(h, energy_weight=0.1)
    assert math.isnan(never.iloc[0]["moving_at"])
    with pytest.raises(ValueError, match="early must be"):
        A.energy_during_learning(h, energy_weight=0.1, early=(100, 10))
    with pytest.raises(ValueError, match="return"):
        A.energy_during_learning(h.drop(columns="return"), energy_weight=0.1)
