"""Gait by measured phase (the analysis plan's amendment of 2026-12-19, rules 2 and 3): phase
relations as circular means with bootstrap intervals, labels only where the intervals decide,
the stall rule, the claims table's ``gait_rule="phase"`` and the band sensitivity.

The contact records are synthetic, at the physics rate (0.01 s), with footfalls of known phase
and a known jitter; the last test reads one shipped run.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from test_claims_statistics import seeds, synthetic_history

from quadlab.analysis import claims as C
from quadlab.analysis.gait_runs import gait_table, phase_table, relabel_phases, stalled_runs
from quadlab.analysis.shipped import results_root
from quadlab.measure import gait_analysis as GA
from quadlab.measure.rollout import Rollout, load_rollouts
from quadlab.sim.constants import FEET

PERIOD = 40  # physics steps per stride: 0.4 s
FRAME_SKIP = 5
JITTER = (-1, 0, 1)  # touchdown shifts in physics steps, cycling stride by stride: the mean lag stays exact


def footfalls(
    phases: dict[str, float],
    strides: int = 60,
    duty: float = 0.4,
    jittered: tuple[str, ...] = (),
    periods: dict[str, int] | None = None,
    shift: int = 0,
) -> np.ndarray:
    """(strides x PERIOD, 4) contacts at 0.01 s: foot f lands at ``n x period + phase x
    period`` (+ the jitter of stride n for the feet in ``jittered``) and stays down for
    ``duty`` of a stride. ``shift`` rotates the jitter cycle (another episode)."""
    n_samples = strides * PERIOD
    out = np.zeros((n_samples, len(FEET)), dtype=bool)
    stance = round(duty * PERIOD)
    for k, foot in enumerate(FEET):
        period = (periods or {}).get(foot, PERIOD)
        for n in range(-1, n_samples // period + 1):
            start = n * period + round(phases[foot] * period)
            if foot in jittered:
                start += JITTER[(n + shift) % len(JITTER)]
            lo, hi = max(start, 0), min(start + stance, n_samples)
            if lo < hi:
                out[lo:hi, k] = True
    return out


def physics_rollout(contacts: np.ndarray, speed: float = 2.0, target: float = 3.0) -> Rollout:
    """A rollout whose physics-rate contacts are ``contacts`` (0.01 s, FRAME_SKIP per step)."""
    sub = contacts.reshape(-1, FRAME_SKIP, len(FEET))
    n = len(sub)
    return Rollout(
        velocity=np.full(n, speed),
        x_position=np.arange(1, n + 1) * speed * 0.05,
        torso_height=np.full(n, 0.5),
        ctrl=np.zeros((n, 12)),
        torque=np.zeros((n, 12)),
        joint_power=np.ones((n, 12)),
        foot_contact=sub[:, -1].copy(),
        foot_force=sub[:, -1] * 100.0,
        reward=np.zeros(n),
        dt=0.05,
        target_speed=target,
        energy_weight=0.1,
        mass=52.04,
        gear=np.ones(12),
        foot_contact_substeps=sub,
        foot_force_substeps=sub * 100.0,
    )


TROT = {"LF": 0.0, "RF": 0.5, "LH": 0.5, "RH": 0.0}  # diagonal pairs together
PACE = {"LF": 0.0, "RF": 0.5, "LH": 0.0, "RH": 0.5}  # lateral pairs together
BOUND = {"LF": 0.0, "RF": 0.0, "LH": 0.5, "RH": 0.5}
PRONK = {"LF": 0.0, "RF": 0.0, "LH": 0.0, "RH": 0.0}
HALF_BOUND = {"LF": 0.0, "RF": 0.0, "LH": 0.5, "RH": 0.7}
GALLOP_04 = {"LF": 0.0, "RF": 0.4, "LH": 0.5, "RH": 0.9}  # both pairs 0.4 apart: on the antiphase band's edge


def episodes(phases: dict[str, float], jittered=("RF", "LH", "RH"), n: int = 3, **kwargs) -> list[Rollout]:
    return [physics_rollout(footfalls(phases, jittered=jittered, shift=k, **kwargs)) for k in range(n)]


def phases_of(rollouts: list[Rollout], **kwargs) -> GA.RunPhases:
    eps = []
    for r in rollouts:
        contacts, dt, rate = GA.rollout_contacts(r)
        assert rate == "physics" and dt == pytest.approx(0.01)
        eps.append(GA.episode_phases(contacts, dt))
    return GA.run_phases(eps, **kwargs)


# --------------------------------------------------------------------------- intervals


def test_phase_interval_of_known_lags_wraps_round_zero():
    est = GA.phase_interval([[0.98, 0.02, 0.99, 0.01], [0.0, 0.97, 0.03]], n_boot=500)
    assert GA.circular_distance(est.mean, 0.0) < 1e-9
    assert est.lo < 0.0 < est.hi < 0.05 and est.lo > -0.05  # unwrapped round the mean
    assert (est.n_strides, est.n_episodes) == (7, 2)
    assert GA.phase_interval([[0.98, 0.02, 0.99, 0.01]], n_boot=500, seed=4) == GA.phase_interval(
        [[0.98, 0.02, 0.99, 0.01]], n_boot=500, seed=4
    )  # deterministic for a seed


def test_phase_interval_without_strides_or_with_cancelling_lags_is_nan():
    none = GA.phase_interval([[], [math.nan]])
    assert math.isnan(none.mean) and math.isnan(none.lo) and none.n_strides == 0
    cancel = GA.phase_interval([[0.0, 0.5]])
    assert math.isnan(cancel.mean) and math.isnan(cancel.hi)
    with pytest.raises(ValueError, match="n_boot"):
        GA.phase_interval([[0.1, 0.2]], n_boot=0)


def test_the_interval_covers_the_true_phase_about_95_percent_of_the_time():
    """Three episodes of 80 strides whose lags scatter by 0.03 round 0.3: the plan's
    bootstrap over strides within episodes covers 0.3 in about 95 % of 200 simulated runs
    (binomial sd 1.5 %)."""
    rng = np.random.default_rng(11)
    covered = 0
    for k in range(200):
        lags = [(0.3 + 0.03 * rng.standard_normal(80)) % 1.0 for _ in range(3)]
        est = GA.phase_interval(lags, n_boot=500, seed=k)
        covered += est.lo <= 0.3 <= est.hi
    assert 0.90 <= covered / 200 <= 0.99


def strides_only_interval(lags_by_episode, level=0.95):
    """An independent computation of the plan's interval: the normal (delta-method) interval
    of the direction of the summed unit vectors, with each episode's strides resampled within
    it. The sum over an episode of ``n`` strides drawn with replacement has the covariance of
    ``n`` times that episode's own spread, so the angle of the total has variance
    ``sum_e n_e Var_e(Im(z e^{-i theta})) / |S|^2``; in stride fractions, divided by 2 pi."""
    from scipy import stats

    units = [np.exp(2j * np.pi * np.asarray(e, dtype=float)) for e in lags_by_episode]
    total = sum(z.sum() for z in units)
    theta = np.angle(total)
    across = sum(z.size * np.var((z * np.exp(-1j * theta)).imag) for z in units)
    sd = math.sqrt(across) / abs(total) / (2 * math.pi)
    mean = (theta / (2 * math.pi)) % 1.0
    half = stats.norm.ppf(0.5 + level / 2) * sd
    return mean, mean - half, mean + half


def test_the_default_interval_is_a_bootstrap_over_strides_within_episodes():
    """Three episodes whose mean lags differ (0.38, 0.40, 0.42; strides scatter by 0.01 round
    them). The plan's bootstrap keeps the episodes and resamples the strides within each: its
    interval is the independent strides-within-episodes interval (a delta-method one and a
    plain loop over replicates), to Monte Carlo error. Resampling the episodes too (the
    option), or the pooled strides without regard to their episodes, gives another interval:
    the episodes' differences widen it, and the comparison tells them apart."""
    rng = np.random.default_rng(2)
    lags = [(c + 0.01 * rng.standard_normal(100)) % 1.0 for c in (0.38, 0.40, 0.42)]
    default = GA.phase_interval(lags, n_boot=4000)
    mean, lo, hi = strides_only_interval(lags)
    assert default.mean == pytest.approx(mean, abs=1e-12)
    width = hi - lo
    assert default.lo == pytest.approx(lo, abs=0.1 * width) and default.hi == pytest.approx(hi, abs=0.1 * width)
    # a plain loop, replicate by replicate, with another generator
    loop_rng, replicates = np.random.default_rng(99), []
    for _ in range(2000):
        drawn = np.concatenate([e[loop_rng.integers(0, e.size, e.size)] for e in lags])
        replicates.append((GA.circular_mean(drawn) - mean + 0.5) % 1.0 - 0.5)
    loop_lo, loop_hi = mean + np.quantile(replicates, [0.025, 0.975])
    assert default.lo == pytest.approx(loop_lo, abs=0.1 * width) and default.hi == pytest.approx(
        loop_hi, abs=0.1 * width
    )
    # what the default is not
    both = GA.phase_interval(lags, n_boot=1000, resample_episodes=True)
    assert both.width > 3 * default.width and both.lo < 0.385 and both.hi > 0.415
    pooled_rng = np.random.default_rng(5)
    everything = np.concatenate(lags)
    pooled = [
        (GA.circular_mean(everything[pooled_rng.integers(0, everything.size, everything.size)]) - mean + 0.5) % 1.0
        - 0.5
        for _ in range(2000)
    ]
    pooled_width = float(np.diff(np.quantile(pooled, [0.025, 0.975]))[0])
    assert pooled_width > 1.5 * default.width  # the strata matter: pooled resampling is not the plan's


@pytest.mark.parametrize(
    ("lo", "hi", "centre", "band", "where"),
    [
        (-0.03, 0.02, 0.0, 0.05, "inside"),
        (0.97, 1.02, 0.0, 0.05, "inside"),  # the same arc, written past 1
        (0.93, 0.97, 0.0, 0.05, "straddles"),
        (0.2, 0.3, 0.0, 0.1, "outside"),
        (0.2, 0.3, 0.5, 0.1, "outside"),
        (0.38, 0.41, 0.5, 0.1, "straddles"),
        (0.41, 0.59, 0.5, 0.1, "inside"),
        (0.3, 0.39, 0.5, 0.1, "outside"),
        (0.1, 0.95, 0.0, 0.1, "straddles"),  # a wide arc reaching round to the band
        (math.nan, math.nan, 0.0, 0.1, "straddles"),
    ],
)
def test_band_relation(lo, hi, centre, band, where):
    est = GA.PhaseEstimate((lo + hi) / 2 % 1.0, lo, hi, 10, 1)
    assert GA.band_relation(est, centre, band) == where


# --------------------------------------------------------------------------- labels


@pytest.mark.parametrize(
    ("pattern", "label"),
    [(TROT, "trot-like"), (PACE, "trot-like"), (BOUND, "bound"), (PRONK, "pronk"), (HALF_BOUND, "half-bound")],
)
def test_clean_gaits_are_named_at_every_band(pattern, label):
    run = phases_of(episodes(pattern))
    for est in run.estimates.values():
        assert est.lo <= est.mean <= est.hi and est.width < 0.02  # 1-sample jitter: narrow intervals
    assert {band: run.label(band) for band in GA.SENSITIVITY_BANDS} == dict.fromkeys(GA.SENSITIVITY_BANDS, label)


def test_the_measured_phases_are_the_footfalls_phases():
    run = phases_of(episodes(GALLOP_04))
    expected = {"lag_fore_lr": 0.4, "lag_hind_lr": 0.4, "lag_fore_hind": 0.5}  # RF-LF, RH-LH, LF-LH
    for name, value in expected.items():
        assert GA.circular_distance(run.estimates[name].mean, value) < 2e-3, name
    assert run.estimates["lag_fore_lr"].n_strides >= 3 * 58 and run.estimates["lag_fore_lr"].n_episodes == 3


def test_a_gallop_on_the_band_edge_is_ambiguous_and_its_label_moves_with_the_band():
    """Both pairs 0.4 stride apart, jittered by one sample: the interval of each straddles
    the antiphase band's edge at band 0.1 (0.4), lies outside it at 0.05 (a gallop) and
    inside it at 0.15 (both pairs in antiphase, fore-hind 0.5: trot-like)."""
    run = phases_of(episodes(GALLOP_04))
    fore = run.estimates["lag_fore_lr"]
    assert fore.lo < 0.4 < fore.hi
    assert GA.band_relation(fore, 0.5, 0.1) == "straddles"
    assert run.label(0.1) == GA.AMBIGUOUS
    assert run.label(0.05) == "gallop" and run.label(0.075) == "gallop"
    assert run.label(0.125) == "trot-like" and run.label(0.15) == "trot-like"
    # the old rule, comparing the mean lags with the tolerance, gives a name all the same
    old = GA.classify_gait(fore.mean, run.estimates["lag_hind_lr"].mean, 0.5, 0.9)
    assert old in {"gallop", "trot-like"}


def test_lags_that_scatter_give_wide_intervals_and_no_gait():
    rng = np.random.default_rng(5)
    out = []
    for k in range(3):
        phases = dict(TROT)
        contacts = footfalls(phases, shift=k)
        # the right fore foot lands anywhere in the stride: no rhythm with the left one
        rf = FEET.index("RF")
        contacts[:, rf] = False
        for n in range(60):
            start = n * PERIOD + int(rng.integers(0, PERIOD))
            contacts[start : min(start + 16, len(contacts)), rf] = True
        out.append(physics_rollout(contacts))
    run = phases_of(out)
    assert run.estimates["lag_fore_lr"].width > 0.2
    assert run.label(0.1) == GA.AMBIGUOUS and run.label(0.15) == GA.AMBIGUOUS


def test_feet_at_different_rates_standing_and_too_few_strides():
    mixed = phases_of(episodes(BOUND, jittered=(), periods={"LH": 20, "RH": 20}, duty=0.2))
    assert mixed.foot_frequency_ratio == pytest.approx(2.0, rel=0.02)
    assert mixed.label() == "mixed-frequency"
    standing = phases_of([physics_rollout(np.ones((400, 4), dtype=bool))] * 2)
    assert standing.standing and standing.label() == "standing"
    short = phases_of([physics_rollout(footfalls(TROT, strides=2)[:60])])
    assert short.label() == "unclassified"


# --------------------------------------------------------------------------- the run table and the stall rule


def test_phase_table_and_relabel_give_the_same_labels_as_the_run_phases():
    runs = {"trot": episodes(TROT), "gallop04": episodes(GALLOP_04), "bound": episodes(BOUND)}
    table = phase_table(runs, n_boot=500)
    assert table["run_id"].tolist() == ["bound", "gallop04", "trot"]
    assert table.set_index("run_id")["label"].to_dict() == {
        "bound": "bound",
        "gallop04": "ambiguous",
        "trot": "trot-like",
    }
    assert table["contact_rate"].eq("physics").all() and table["band"].eq(0.1).all()
    assert table.set_index("run_id")["left_right_in_phase"].to_dict() == {
        "bound": True,
        "gallop04": False,
        "trot": False,
    }
    # the run table's intervals are the plan's (strides within episodes), not the two-stage option's
    strides = phase_table(runs, n_boot=500, resample_episodes=False)
    pd.testing.assert_frame_equal(table, strides)
    two_stage = phase_table(runs, n_boot=500, resample_episodes=True)
    assert not np.allclose(two_stage["lag_fore_lr_lo"], table["lag_fore_lr_lo"])
    wide = relabel_phases(table, 0.15)
    assert wide.set_index("run_id")["label"]["gallop04"] == "trot-like" and wide["band"].eq(0.15).all()
    assert table.set_index("run_id")["label"]["gallop04"] == "ambiguous"  # the original is untouched
    with pytest.raises(ValueError, match="band"):
        relabel_phases(table, 0.3)


def test_the_stall_rule_is_a_quarter_of_the_target_distance():
    runs = {"slow": episodes(TROT, n=1), "fast": episodes(TROT, n=1)}
    target = 3.0 * runs["slow"][0].steps * 0.05  # target speed times the episode's duration
    table = stalled_runs({"slow": 0.25 * target - 0.01, "fast": 0.25 * target + 0.01}, runs).set_index("run_id")
    assert table.loc["slow", "stalled"] and not table.loc["fast", "stalled"]
    assert table.loc["slow", "target_distance"] == pytest.approx(target)
    assert not stalled_runs({}, runs)["stalled"].any()  # no final distance: not judged


# --------------------------------------------------------------------------- the claims table


@pytest.fixture(scope="module")
def judged():
    """Gallop map: 3 bounds (in phase). Trot map: 2 trots and the edge-of-band gallop. No map:
    a half-bound, a pronk and a run that stalls (final distance 5 m of a target of 72 m)."""
    h = synthetic_history(
        {
            "none-v3-default": seeds([100, 104, 5]),
            "gallop-v3-default": seeds([100, 101, 102]),
            "trot-v3-default": seeds([110, 111, 112]),
        }
    )
    patterns = {
        "gallop-v3-default": [BOUND, BOUND, BOUND],
        "trot-v3-default": [TROT, PACE, GALLOP_04],
        "none-v3-default": [HALF_BOUND, PRONK, TROT],
    }
    ids = h.drop_duplicates("run_id")[["run_id", "condition", "seed"]]
    rollouts = {r: episodes(patterns[c][s]) for r, c, s in ids.itertuples(index=False)}
    return h, rollouts


def gait_row(table: pd.DataFrame, start: str) -> pd.Series:
    match = table[table["claim"].str.startswith(start)]
    assert len(match) == 1
    return match.iloc[0]


def test_the_phase_rule_counts_ambiguous_runs_as_misses_and_leaves_stalled_runs_out(judged):
    h, rollouts = judged
    table = C.claims_table(h, rollouts, gait_rule="phase")
    assert list(table.columns) == list(C.PHASE_CLAIMS_COLUMNS)
    trot = gait_row(table, "trot specification gives")
    assert (trot["n_a"], trot["hits"], trot["ambiguous"], trot["excluded"]) == (3, 2, 1, 0)
    none = gait_row(table, "no specification")
    assert (none["n_a"], none["hits"], none["ambiguous"], none["excluded"]) == (2, 1, 0, 1)  # the pronk is clean
    gallop = gait_row(table, "gallop specification moves")
    assert gallop["verdict"] == C.BY_CONSTRUCTION and gallop["hits"] == 3 and pd.isna(gallop["ambiguous"])
    assert pd.isna(table.loc[table["test"] == "welch", "excluded"]).all()
    # the stalled run stays in the distance rows
    assert table.loc[table["metric"] == "distance", "n_a"].notna().all()


def test_the_default_rule_is_unchanged(judged):
    h, rollouts = judged
    default = C.claims_table(h, rollouts)
    assert list(default.columns) == list(C.CLAIMS_COLUMNS)
    assert gait_row(default, "no specification")["n_a"] == 3  # no stall rule
    assert gait_row(default, "trot specification gives")["comparison"].endswith("modal gait trot-like")
    with pytest.raises(ValueError, match="gait_rule"):
        C.claims_table(h, rollouts, gait_rule="lags")
    with pytest.raises(ValueError, match="phase_band"):
        C.claims_table(h, rollouts, phase_band=0.05)


def test_band_sensitivity_gives_each_gait_rows_verdict_at_each_band(judged):
    h, rollouts = judged
    table = C.gait_band_sensitivity(h, rollouts)
    assert len(table) == 3 * len(GA.SENSITIVITY_BANDS)
    assert set(table["verdict"]) <= set(C.VERDICTS)
    trot = table[table["claim"].str.startswith("trot specification gives")].set_index("band")
    assert trot.loc[0.05, "hits"] == 2 and trot.loc[0.05, "ambiguous"] == 0  # the edge run is a gallop
    assert trot.loc[0.1, "hits"] == 2 and trot.loc[0.1, "ambiguous"] == 1
    assert trot.loc[0.15, "hits"] == 3  # and at a wide band a trot
    at_plan = gait_row(C.claims_table(h, rollouts, gait_rule="phase"), "trot specification gives")
    assert trot.loc[0.1, "p_holm"] == pytest.approx(at_plan["p_holm"], nan_ok=True)
    assert trot.loc[0.1, "verdict"] == at_plan["verdict"]


# --------------------------------------------------------------------------- a shipped run


def test_a_shipped_runs_phases_agree_with_its_per_episode_lags():
    """A shipped PPO run that stored its contacts at the physics rate: the pooled circular
    means lie within 0.005 stride of the per-episode lags' mean that the gait table reports,
    each interval holds its mean, and where no interval comes within 0.005 of a band edge the
    phase rule names the gait the lag rule names from the same means."""
    run_id = "ppo-none-v3-default-s4-9f414cda"
    rollouts = load_rollouts(results_root() / run_id / "rollouts.npz")
    assert all(r.foot_contact_substeps is not None for r in rollouts)
    phases = phase_table({run_id: rollouts}, n_boot=500).iloc[0]
    lags = gait_table({run_id: rollouts}, {}).iloc[0]
    edges = []
    for name in GA.PHASE_LAGS:
        mean, lo, hi = phases[name], phases[f"{name}_lo"], phases[f"{name}_hi"]
        assert GA.circular_distance(mean, lags[name]) < 0.005, name
        assert lo <= mean <= hi and hi - lo < 0.05
        for edge in (0.1, 0.4, 0.6, 0.9):
            edges.append(min(GA.circular_distance(lo, edge), GA.circular_distance(hi, edge)))
    if min(edges) > 0.005 and phases["foot_frequency_ratio"] < GA.MIXED_FREQUENCY_RATIO:
        diagonal = (phases["lag_hind_lr"] - phases["lag_fore_hind"]) % 1.0
        lag_rule = GA.classify_gait(phases["lag_fore_lr"], phases["lag_hind_lr"], phases["lag_fore_hind"], diagonal)
        assert phases["label"] == lag_rule


def test_band_sensitivity_in_the_amended_family(judged):
    """In the amended family (the plan's rule 1) a gait row of 3 or 2 moving runs cannot
    decide at any band; the gallop map's row stays "by construction"."""
    h, rollouts = judged
    table = C.gait_band_sensitivity(h, rollouts, bands=(0.05, 0.1), family="amended")
    verdicts = table.groupby("claim")["verdict"].agg(set).to_dict()
    assert verdicts["trot specification gives a trot-like gait"] == {"cannot decide at 3 runs"}
    assert verdicts["no specification gives no single clean symmetric gait"] == {"cannot decide at 2 runs"}
    assert verdicts["gallop specification moves left and right in phase"] == {C.BY_CONSTRUCTION}
    assert table["p_holm"].isna().all()
    with pytest.raises(ValueError, match="family"):
        C.gait_band_sensitivity(h, rollouts, family="smaller")
