"""The gait classifier on synthetic contact patterns sampled at the physics rate (0.01 s).

Each pattern is built from its definition -- stride period, duty factor, each foot's phase
offset, optionally steps per stride and timing jitter -- so the lags and the label it must
get are known. Lags are recovered within LAG_TOL: one sample of 0.01 s is 0.025 of the
0.4 s stride, and a touchdown is seen at the first sample after it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import numpy as np
import pandas as pd
import pytest

from quadlab.analysis.gait_runs import gait_labels, gait_table, modal_labels
from quadlab.measure.gait_analysis import (
    GAIT_LABELS,
    GALLOP_KINDS,
    LAG_PAIRS,
    LAG_SPREADS,
    MAX_LAG_SPREAD,
    MIN_PHASE,
    MIXED_FREQUENCY_RATIO,
    analyze_gait,
    circular_distance,
    circular_spread,
    classify_gait,
    debounce,
    gallop_kind,
    rollout_contacts,
    stride_lags,
    touchdowns,
)
from quadlab.measure.metrics import episode_record
from quadlab.measure.rollout import Rollout
from quadlab.sim.constants import FEET, FRAME_SKIP, PHYSICS_DT

DT = PHYSICS_DT  # 0.01 s
PERIOD = 0.4  # s: 40 samples, 2.5 Hz, as the learned gaits (2.5-4 Hz)
LAG_TOL = 0.03  # stride fractions: a little over one sample (0.025)
JITTER = 0.01  # s, standard deviation of every touchdown and lift-off time
SEEDS = range(5)


def synthetic_contacts(
    period: float | Sequence[float],
    duty: float,
    offsets: dict[str, float],
    n_strides: int = 30,
    dt: float = DT,
    jitter: float = 0.0,
    seed: int = 0,
    steps_per_stride: dict[str, int] | None = None,
) -> np.ndarray:
    """Contacts (T, 4) of an ideal gait sampled every ``dt`` seconds.

    Stride ``n`` lasts ``period`` s (or ``period[n]`` for a sequence, one per stride) and
    starts where stride ``n - 1`` ends; foot ``f`` steps ``steps_per_stride[f]`` times (default
    1) in it, landing at ``offsets[f]`` of the stride after each of its equal substrides'
    starts and staying down for ``duty`` of its substride. With ``jitter`` every touchdown and
    lift-off moves by a normal deviate of that standard deviation (s). Samples are taken at
    ``(k + 1/2) dt`` so that no event falls on a sample. One stride of lead-in comes first so
    that the record starts mid-gait.
    """
    durations = np.full(n_strides + 2, float(period)) if np.isscalar(period) else np.asarray(period, dtype=float)
    starts = np.concatenate(([0.0], np.cumsum(durations)))
    rng = np.random.default_rng(seed)
    t = (np.arange(int(starts[-1] / dt)) + 0.5) * dt
    out = np.zeros((t.size, len(FEET)), dtype=bool)
    for k, foot in enumerate(FEET):
        m = (steps_per_stride or {}).get(foot, 1)
        for s, d in zip(starts[:-1], durations):
            for q in range(m):
                on = s + offsets[foot] * d + q * d / m
                off = on + duty * d / m
                if jitter:
                    on, off = on + rng.normal(0, jitter), off + rng.normal(0, jitter)
                    off = max(off, on + dt)
                out[(t >= on) & (t < off), k] = True
    return out[int(durations[0] / dt) :]  # drop the lead-in stride


def expected_lags(offsets: dict[str, float]) -> dict[str, float]:
    """Lag "j after i" of every LAG_PAIRS entry: (offset_j - offset_i) mod 1."""
    return {name: (offsets[j] - offsets[i]) % 1.0 for name, (i, j) in LAG_PAIRS.items()}


# Hildebrand's (1965, 1977) footfall patterns by phase offset (fraction of a stride).
PATTERNS: dict[str, tuple[dict[str, float], float, str, str]] = {
    # name: (offsets, duty factor, label, gallop kind)
    "trot": ({"LF": 0.0, "RH": 0.0, "RF": 0.5, "LH": 0.5}, 0.4, "trot-like", ""),
    "pace": ({"LF": 0.0, "LH": 0.0, "RF": 0.5, "RH": 0.5}, 0.4, "trot-like", ""),
    "bound": ({"LH": 0.0, "RH": 0.0, "LF": 0.5, "RF": 0.5}, 0.35, "bound", ""),
    "half-bound": ({"LH": 0.0, "RH": 0.0, "LF": 0.45, "RF": 0.65}, 0.3, "half-bound", ""),
    "pronk": ({f: 0.1 for f in FEET}, 0.35, "pronk", ""),
    "transverse gallop": ({"LH": 0.0, "RH": 0.2, "LF": 0.5, "RF": 0.7}, 0.3, "gallop", "transverse"),
    "rotary gallop": ({"LH": 0.0, "RH": 0.2, "RF": 0.5, "LF": 0.7}, 0.3, "gallop", "rotary"),
}


def check_lags(s, offsets: dict[str, float], tol: float = LAG_TOL) -> None:
    for name, want in expected_lags(offsets).items():
        got = getattr(s, name)
        assert circular_distance(got, want) <= tol, f"{name}: got {got:.3f}, want {want:.3f}"


# --------------------------------------------------------------------------- the generator


def test_generator_makes_what_it_is_asked_for():
    c = synthetic_contacts(PERIOD, 0.4, PATTERNS["bound"][0], n_strides=10)
    assert c.shape == (10 * 40 + 40, 4)  # n_strides + 1 trailing stride, lead-in dropped
    assert c[:400].mean(axis=0) == pytest.approx([0.4] * 4)  # the duty factor
    tds = touchdowns(c)
    assert np.diff(tds[0]).tolist() == [40] * (len(tds[0]) - 1)  # one landing per 40 samples
    assert (tds[0][0] - tds[2][0]) % 40 == 20  # fore half a stride after hind


# --------------------------------------------------------------------------- clean patterns


@pytest.mark.parametrize("name", list(PATTERNS))
def test_clean_pattern_label_and_lags(name):
    offsets, duty, label, kind = PATTERNS[name]
    s = analyze_gait(synthetic_contacts(PERIOD, duty, offsets), DT)
    assert s.label == label
    assert s.gallop_kind == kind
    check_lags(s, offsets)
    assert s.stride_period == pytest.approx(PERIOD)
    assert s.fore_frequency == pytest.approx(1 / PERIOD, rel=0.01)
    assert s.hind_frequency == pytest.approx(1 / PERIOD, rel=0.01)
    assert s.frequency_ratio == pytest.approx(1.0, abs=0.01)
    assert s.max_spread == pytest.approx(0.0, abs=1e-9)  # every stride has the same lags
    assert all(d == pytest.approx(duty, abs=0.02) for d in s.duty_factor.values())
    assert label in GAIT_LABELS and kind in ("", *GALLOP_KINDS)


@pytest.mark.parametrize("name", list(PATTERNS))
@pytest.mark.parametrize("seed", SEEDS)
def test_jittered_pattern_keeps_its_label(name, seed):
    offsets, duty, label, kind = PATTERNS[name]
    s = analyze_gait(synthetic_contacts(PERIOD, duty, offsets, n_strides=40, jitter=JITTER, seed=seed), DT)
    assert s.label == label
    assert s.gallop_kind == kind
    check_lags(s, offsets)
    # Jitter of 0.01 s in a 0.4 s stride scatters each lag by about sqrt(2) x 0.025 = 0.035.
    assert 0.005 < s.max_spread < MAX_LAG_SPREAD


def test_lags_are_measured_with_each_strides_own_duration():
    # Strides lengthen from 0.25 to 0.55 s; RF always lands 0.25 of its stride after LF.
    # A lag divided by the median stride would run from 0.16 to 0.34.
    periods = np.linspace(0.25, 0.55, 32)
    offsets = {"LF": 0.0, "RF": 0.25, "LH": 0.5, "RH": 0.75}
    contacts = synthetic_contacts(periods, 0.3, offsets)
    s = analyze_gait(contacts, DT)
    assert s.lag_fore_lr == pytest.approx(0.25, abs=LAG_TOL)
    assert s.spread_fore_lr < 0.02  # only the 0.01 s sampling scatters them
    lf, rf = touchdowns(contacts)[:2]
    by_median = (rf[: len(lf)] - lf[: len(rf)]) / np.median(np.diff(lf))
    assert circular_spread(by_median) > 0.04  # what the median stride would have made of it


def test_pronk_and_trot_differ_only_by_lags_not_by_rate():
    # Same rate, same duty: the label comes from the lags alone.
    trot = analyze_gait(synthetic_contacts(PERIOD, 0.4, PATTERNS["trot"][0]), DT)
    pronk = analyze_gait(synthetic_contacts(PERIOD, 0.4, PATTERNS["pronk"][0]), DT)
    assert trot.stride_frequency == pytest.approx(pronk.stride_frequency)
    assert (trot.label, pronk.label) == ("trot-like", "pronk")


# --------------------------------------------------------------------------- mixed frequency


@pytest.mark.parametrize(
    "steps, ratio, period",
    [({"LH": 2, "RH": 2}, 2.0, 0.6), ({"LF": 2, "RF": 2}, 0.5, 0.6), ({"LH": 3, "RH": 3, "LF": 2, "RF": 2}, 1.5, 0.9)],
    ids=["hind twice per fore stride", "fore twice per hind stride", "hind 3 per 2 fore"],
)
@pytest.mark.parametrize("jitter", [0.0, JITTER])
def test_pairs_stepping_at_different_rates_are_mixed_frequency(steps, ratio, period, jitter):
    # The pairs' own lags are a bound's (each pair's feet together), but at the control rate
    # and with the stride taken from the busiest foot such records were called "pronk".
    offsets = {"LH": 0.0, "RH": 0.0, "LF": 0.5, "RF": 0.5}
    # The faster pair steps every 0.3 s, so that 0.01 s of jitter is as large as elsewhere.
    contacts = synthetic_contacts(period, 0.4, offsets, n_strides=30, jitter=jitter, steps_per_stride=steps)
    s = analyze_gait(contacts, DT)
    assert s.label == "mixed-frequency"
    assert s.frequency_ratio == pytest.approx(ratio, rel=0.03)
    assert s.hind_frequency / s.fore_frequency == pytest.approx(s.frequency_ratio)
    slower = min(s.fore_frequency, s.hind_frequency)
    # The stride is the slower pair's, which holds the whole pattern.
    assert s.stride_frequency == pytest.approx(slower, rel=0.05)
    assert s.lag_fore_lr == pytest.approx(0.0, abs=LAG_TOL) or s.lag_fore_lr > 1 - LAG_TOL
    assert circular_distance(s.lag_hind_lr, 0.0) <= LAG_TOL
    assert s.gallop_kind == ""


def test_the_mixed_frequency_threshold():
    offsets = {"LH": 0.0, "RH": 0.0, "LF": 0.5, "RF": 0.5}

    def ratio_pattern(hind: int, fore: int) -> np.ndarray:
        steps = {"LH": hind, "RH": hind, "LF": fore, "RF": fore}
        return synthetic_contacts(fore * PERIOD, 0.4, offsets, n_strides=60 // fore, steps_per_stride=steps)

    # 4 hind steps per 3 fore strides (1.33) is mixed; 6 per 5 (1.2) is under the threshold,
    # and its fore-hind lag drifts from stride to stride: no gait.
    four_three = analyze_gait(ratio_pattern(4, 3), DT)
    assert four_three.frequency_ratio == pytest.approx(4 / 3, rel=0.02)
    assert four_three.frequency_ratio > MIXED_FREQUENCY_RATIO
    assert four_three.label == "mixed-frequency"
    six_five = analyze_gait(ratio_pattern(6, 5), DT)
    assert six_five.frequency_ratio == pytest.approx(1.2, rel=0.02)
    assert six_five.frequency_ratio < MIXED_FREQUENCY_RATIO
    assert six_five.spread_fore_hind > MAX_LAG_SPREAD
    assert six_five.label == "unclassified"
    # One foot's record cut short changes its rate by one stride in 30, not the label.
    one_short = synthetic_contacts(PERIOD, 0.35, offsets)
    one_short[-60:, 0] = False
    assert analyze_gait(one_short, DT).label == "bound"


# --------------------------------------------------------------------------- noise


@pytest.mark.parametrize("p", [0.3, 0.5, 0.7])
@pytest.mark.parametrize("seed", SEEDS)
def test_random_contacts_are_not_a_gait(p, seed):
    contacts = np.random.default_rng(seed).random((2000, 4)) < p
    s = analyze_gait(contacts, DT)
    assert s.label == "unclassified"
    assert s.n_strides >= 2  # enough strides: it is the lags' spread that decides
    assert s.max_spread > MAX_LAG_SPREAD


@pytest.mark.parametrize("mean_s", [0.05, 0.1, 0.2])
@pytest.mark.parametrize("seed", SEEDS)
def test_random_stance_and_swing_durations_are_not_a_gait(mean_s, seed):
    # Each foot switches between stance and swing after exponentially distributed times:
    # touchdowns as frequent as a gait's, but no rhythm between the feet.
    rng = np.random.default_rng(seed)
    contacts = np.zeros((2000, 4), dtype=bool)
    for k in range(4):
        i, state = 0, bool(rng.random() < 0.5)
        while i < len(contacts):
            n = max(1, round(rng.exponential(mean_s) / DT))
            contacts[i : i + n, k] = state
            i, state = i + n, not state
    s = analyze_gait(contacts, DT)
    assert s.label == "unclassified"
    assert s.max_spread > MAX_LAG_SPREAD


def test_consistent_pairs_but_random_fore_hind_timing_is_unclassified():
    # Each pair's feet land together (a bound's pairs), but the hind pair lands at a random
    # time of each fore stride: the fore-hind lag has no consistent value.
    rng = np.random.default_rng(3)
    base = synthetic_contacts(PERIOD, 0.3, {f: 0.0 for f in FEET}, n_strides=40)
    contacts = base.copy()
    contacts[:, 2:] = False
    for start in range(0, len(base) - 40, 40):
        shift = int(rng.integers(0, 40))
        seg = base[start : start + 40, 0]
        end = min(start + shift + 40, len(base))
        contacts[start + shift : end, 2] = seg[: end - start - shift]
        contacts[start + shift : end, 3] = seg[: end - start - shift]
    s = analyze_gait(contacts, DT)
    assert s.spread_fore_lr == pytest.approx(0.0, abs=1e-9)
    assert s.spread_fore_hind > MAX_LAG_SPREAD
    assert s.label == "unclassified"


# --------------------------------------------------------------------------- chatter


def test_debounce_fills_short_gaps_and_drops_short_touches():
    col = np.array([1, 0, 0, 0, 1, 1, 0, 0, 1, 1, 1, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 0, 1, 1], dtype=bool)
    contacts = np.repeat(col[:, None], 4, axis=1)
    got = debounce(contacts, DT, min_phase=0.03)[:, 0].astype(int).tolist()
    # The gaps at 6-7 (two samples) and 11 (one) are filled; the touches at 16 (one sample)
    # and 20-21 (two) are dropped; the bouts at either end are kept (their length is unknown).
    assert got == [1, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1]
    assert debounce(contacts, 0.05).tolist() == contacts.tolist()  # control rate: unchanged
    assert debounce(contacts, DT, min_phase=0).tolist() == contacts.tolist()
    assert MIN_PHASE == pytest.approx(0.03)


def test_chatter_does_not_change_the_gait():
    offsets = PATTERNS["bound"][0]
    clean = synthetic_contacts(PERIOD, 0.35, offsets)
    noisy = clean.copy()
    rng = np.random.default_rng(0)
    for k in range(4):
        stance = np.flatnonzero(clean[1:-1, k]) + 1
        swing = np.flatnonzero(~clean[1:-1, k]) + 1
        noisy[rng.choice(stance, 40, replace=False), k] = False  # one-sample lift-offs
        swing = swing[(swing > 3) & (swing < len(clean) - 4)]
        taps: list[int] = []
        for t in rng.permutation(swing):  # one-sample touches in swing, apart from stance and
            if len(taps) < 20 and not clean[t - 3 : t + 4, k].any() and all(abs(t - u) > 3 for u in taps):
                taps.append(int(t))  # from each other (a touch, a 0.01 s gap, a touch is 0.03 s)
        noisy[taps, k] = True
    assert sum(len(td) for td in touchdowns(noisy)) > 2 * sum(len(td) for td in touchdowns(clean))
    s = analyze_gait(noisy, DT)
    assert s.label == "bound"
    check_lags(s, offsets)
    reference = analyze_gait(clean, DT)
    assert s.stride_period == reference.stride_period
    assert abs(s.n_strides - reference.n_strides) <= 1  # a lift-off at a stance's first sample moves it
    assert analyze_gait(noisy, DT, min_phase=0).label != "bound"  # without cleaning it fails


# --------------------------------------------------------------------------- pieces


def test_stride_lags_use_each_stride_and_skip_strides_without_a_landing():
    td_i = np.array([0, 10, 30, 40, 60])
    td_j = np.array([5, 35, 70])
    # strides [0,10): 5 -> 0.5; [10,30): none; [30,40): 35 -> 0.5; [40,60): none
    assert stride_lags(td_i, td_j).tolist() == [0.5, 0.5]
    assert stride_lags(np.array([3]), td_j).size == 0
    assert stride_lags(td_i, np.array([], dtype=int)).size == 0
    assert stride_lags(np.array([0, 10]), np.array([0])).tolist() == [0.0]  # same sample: lag 0


def test_circular_spread():
    assert circular_spread([0.3] * 5) == 0.0
    assert circular_spread([0.98, 0.02]) == pytest.approx(circular_spread([0.48, 0.52]))
    small = np.random.default_rng(0).normal(0.0, 0.02, 5000) % 1.0
    assert circular_spread(small) == pytest.approx(0.02, rel=0.05)  # like the ordinary SD
    assert circular_spread([0.0, 0.5]) == math.inf
    assert math.isnan(circular_spread([]))


@pytest.mark.parametrize(
    "fore, hind, kind",
    [
        (0.2, 0.2, "transverse"),
        (0.8, 0.8, "transverse"),
        (0.8, 0.2, "rotary"),
        (0.2, 0.7, "rotary"),
        (0.0, 0.2, ""),
        (0.5, 0.2, ""),
        (math.nan, 0.2, ""),
    ],
)
def test_gallop_kind(fore, hind, kind):
    assert gallop_kind(fore, hind) == kind


def test_classify_gait_keeps_its_rules():
    assert classify_gait(0.2, 0.2, 0.5, 0.7) == "gallop"
    assert classify_gait(0.8, 0.2, 0.7, 0.5) == "gallop"
    assert "mixed-frequency" in GAIT_LABELS and "gallop" in GAIT_LABELS
    assert set(LAG_SPREADS) == set(LAG_PAIRS)


# --------------------------------------------------------------------------- rollouts


def fake_rollout(substeps: np.ndarray | None, control: np.ndarray) -> Rollout:
    n = len(control)
    return Rollout(
        velocity=np.full(n, 3.0),
        x_position=np.arange(n) * 0.15,
        torso_height=np.full(n, 0.5),
        ctrl=np.zeros((n, 12)),
        torque=np.zeros((n, 12)),
        joint_power=np.zeros((n, 12)),
        foot_contact=control,
        foot_force=control * 100.0,
        reward=np.zeros(n),
        dt=DT * FRAME_SKIP,
        target_speed=3.0,
        energy_weight=0.1,
        mass=52.0,
        gear=np.ones(12),
        foot_contact_substeps=substeps,
        foot_force_substeps=None if substeps is None else substeps * 100.0,
    )


def two_to_one_rollout() -> Rollout:
    """Hind twice per fore stride at 0.01 s; its control-rate samples, every fifth, alias it."""
    fine = synthetic_contacts(
        0.35, 0.4, {"LH": 0.0, "RH": 0.0, "LF": 0.5, "RF": 0.5}, n_strides=40, steps_per_stride={"LH": 2, "RH": 2}
    )
    fine = fine[: len(fine) // FRAME_SKIP * FRAME_SKIP]
    sub = fine.reshape(-1, FRAME_SKIP, 4)
    return fake_rollout(sub, sub[:, -1].copy())


def test_rollout_contacts_prefers_the_physics_rate():
    r = two_to_one_rollout()
    contacts, dt, rate = rollout_contacts(r)
    assert (rate, dt) == ("physics", pytest.approx(DT))
    assert contacts.shape == (r.steps * FRAME_SKIP, 4)
    assert np.array_equal(contacts[FRAME_SKIP - 1 :: FRAME_SKIP], r.foot_contact)
    old = fake_rollout(None, r.foot_contact)
    contacts, dt, rate = rollout_contacts(old)
    assert (rate, dt) == ("control", pytest.approx(0.05))
    assert contacts is not None and np.array_equal(contacts, r.foot_contact)


def test_episode_record_labels_at_the_physics_rate_and_says_so():
    r = two_to_one_rollout()
    fine = episode_record(r)
    assert (fine["contact_rate"], fine["label"]) == ("physics", "mixed-frequency")
    assert fine["frequency_ratio"] == pytest.approx(2.0, rel=0.03)
    fine_only = analyze_gait(r.foot_contact_substeps.reshape(-1, 4), DT)
    assert fine["n_strides"] == fine_only.n_strides and fine["duty_LH"] == fine_only.duty_factor["LH"]
    coarse = episode_record(fake_rollout(None, r.foot_contact))
    coarse_only = analyze_gait(r.foot_contact, 0.05)
    assert coarse["contact_rate"] == "control"
    assert coarse["duty_LH"] == coarse_only.duty_factor["LH"] != fine["duty_LH"]


def test_episode_records_froude_number_uses_the_standing_hip_height():
    from quadlab.measure.body import standing_hip_height

    r = two_to_one_rollout()
    rec = episode_record(r)
    assert rec["mean_speed"] > 0
    assert rec["froude"] == pytest.approx(rec["mean_speed"] ** 2 / (9.81 * standing_hip_height()), rel=1e-3)
    assert episode_record(r, hip_height=0.5)["froude"] == pytest.approx(rec["mean_speed"] ** 2 / (9.81 * 0.5), rel=1e-3)


def test_rollout_contacts_refuses_inconsistent_records():
    r = two_to_one_rollout()
    bad = fake_rollout(r.foot_contact_substeps[:-1], r.foot_contact)
    with pytest.raises(ValueError, match=re.escape(f"T = {r.steps}")):
        rollout_contacts(bad)
    flipped = r.foot_contact_substeps.copy()
    flipped[3, -1, 0] = ~flipped[3, -1, 0]
    with pytest.raises(ValueError, match="disagrees with foot_contact"):
        rollout_contacts(fake_rollout(flipped, r.foot_contact))


def test_bad_min_phase_raises():
    with pytest.raises(ValueError, match=r"min_phase .*-0\.01"):
        debounce(np.zeros((5, 4), dtype=bool), DT, min_phase=-0.01)
    with pytest.raises(ValueError, match=r"min_phase .*nan"):
        analyze_gait(np.zeros((5, 4), dtype=bool), DT, min_phase=math.nan)


# --------------------------------------------------------------------------- runs


def pattern_rollout(name: str, seed: int = 0) -> Rollout:
    offsets, duty, _, _ = PATTERNS[name]
    fine = synthetic_contacts(0.35, duty, offsets, n_strides=30, jitter=0.005, seed=seed)
    sub = fine[: len(fine) // FRAME_SKIP * FRAME_SKIP].reshape(-1, FRAME_SKIP, 4)
    return fake_rollout(sub, sub[:, -1].copy())


def test_gait_labels_and_table_record_the_rate():
    rollouts = {
        "a": [pattern_rollout("bound"), pattern_rollout("rotary gallop")],
        "b": [fake_rollout(None, pattern_rollout("trot").foot_contact)],
    }
    labels = gait_labels(rollouts)
    assert labels["label"].tolist() == ["bound", "gallop", labels["label"].iloc[2]]
    assert labels["gallop_kind"].tolist()[:2] == ["", "rotary"]
    assert labels["contact_rate"].tolist() == ["physics", "physics", "control"]
    table = gait_table(rollouts, {})
    assert table["contact_rate"].tolist() == ["physics", "control"]
    assert table.iloc[0]["gallop_kind"] == "rotary" and table.iloc[1]["gallop_kind"] == ""
    for spread in LAG_SPREADS.values():
        assert 0 < table.iloc[0][spread] < MAX_LAG_SPREAD
    assert table.iloc[0]["frequency_ratio"] == pytest.approx(1.0, abs=0.02)


def test_modal_labels_take_the_most_common_label_and_break_ties_by_episode_order():
    labels = pd.DataFrame(
        {
            "run_id": ["r2", "r2", "r2", "r1", "r1", "r1", "r1", "r3", "r3", "r3"],
            "episode": [0, 1, 2, 3, 2, 1, 0, 2, 1, 0],
            "label": ["pronk", "bound", "bound", "gallop", "trot-like", "gallop", "trot-like", "a", "b", "c"],
            "contact_rate": ["physics"] * 10,
        }
    )
    modal = modal_labels(labels)
    assert modal["run_id"].tolist() == ["r1", "r2", "r3"]
    # r1: 2-2 tie between gallop and trot-like; episode 0 is trot-like
    assert modal.set_index("run_id")["label"].to_dict() == {"r1": "trot-like", "r2": "bound", "r3": "c"}
    assert modal["tied"].tolist() == [True, False, True]
    assert modal["fraction"].tolist() == pytest.approx([0.5, 2 / 3, 1 / 3])
    assert modal["n_episodes"].tolist() == [4, 3, 3]
    assert modal["contact_rate"].tolist() == ["physics"] * 3
    # the rows' order does not matter, only the episodes'
    shuffled = modal_labels(labels.sample(frac=1.0, random_state=1))
    pd.testing.assert_frame_equal(shuffled, modal)
    assert "contact_rate" not in modal_labels(labels.drop(columns="contact_rate"))
    with pytest.raises(ValueError, match=r"lack columns \['episode'\]"):
        modal_labels(labels.drop(columns="episode"))


def test_a_gait_table_without_runs_still_has_its_columns():
    empty = gait_table({}, [])
    assert empty.empty and {"condition", "majority", "lag_fore_lr", "spread_hind_lr", "frequency_ratio"} <= set(
        empty.columns
    )
    r = two_to_one_rollout()
    assert list(gait_table({"x": [r]}, []).columns) == list(empty.columns)
