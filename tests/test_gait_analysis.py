"""Tests for quadlab.measure.gait_analysis on synthetic contact patterns with known answers."""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display in tests

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba

try:  # the repo may not be installed; fall back to its root so the tests run in place
    import quadlab  # noqa: F401
except ImportError:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from quadlab.measure.gait_analysis import (
    GAIT_LABELS,
    GaitSummary,
    analyze_gait,
    circular_distance,
    circular_mean,
    classify_gait,
    duty_factors,
    froude_number,
    plot_gait_diagram,
    stance_intervals,
    touchdowns,
)
from quadlab.sim.model import FEET

DT = 0.05
PERIOD = 20  # steps: 1.0 s at DT, i.e. 1 Hz


def pattern(onsets: dict[str, int], duty: float = 0.4, period: int = PERIOD, n_strides: int = 5) -> np.ndarray:
    """Periodic contacts: foot f is in stance for duty*period steps from step onsets[f] mod period."""
    t = np.arange(period * n_strides)
    stance_steps = round(duty * period)
    return np.stack([((t - onsets[f]) % period) < stance_steps for f in FEET], axis=1)


# Onsets all >= 1 so that every foot starts the record in swing and its first landing counts.
BOUND = pattern({"LH": 2, "RH": 2, "LF": 12, "RF": 12})
PRONK = pattern({"LH": 2, "RH": 2, "LF": 2, "RF": 2})
TROT = pattern({"LF": 2, "RH": 2, "RF": 12, "LH": 12})
PACE = pattern({"LF": 2, "LH": 2, "RF": 12, "RH": 12})
TRANSVERSE_GALLOP = pattern({"LH": 2, "RH": 5, "LF": 12, "RF": 15})  # 3 steps = 0.15 stride
ROTARY_GALLOP = pattern({"LH": 2, "RH": 5, "RF": 12, "LF": 15})  # RF leads: lag 0.85
HALF_BOUND = pattern({"LH": 2, "RH": 2, "LF": 10, "RF": 14})  # fore split by 4 steps = 0.2


def phase_close(a: float, b: float, tol: float = 1e-9) -> bool:
    return circular_distance(a, b) <= tol


# --------------------------------------------------------------------------- diagram data


def test_stance_intervals_tiny_array():
    contacts = np.array([[1, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 0, 1]], dtype=bool)
    got = stance_intervals(contacts, 0.5)
    assert list(got) == list(FEET)
    assert got["LF"] == [(0.0, 1.0), (1.5, 0.5)]
    assert got["RF"] == [(1.0, 1.0)]
    assert got["LH"] == [(0.0, 0.5)]
    assert got["RH"] == [(1.5, 0.5)]


def test_stance_intervals_accepts_0_1_ints_and_empty_foot():
    contacts = np.zeros((3, 4), dtype=int)
    contacts[:, 0] = 1
    got = stance_intervals(contacts, 0.1)
    assert got["LF"] == [(0.0, pytest.approx(0.3))]
    assert got["RF"] == got["LH"] == got["RH"] == []


def test_touchdowns_skip_first_step_stance():
    contacts = np.array([[1, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 0, 1]], dtype=bool)
    got = touchdowns(contacts)
    assert [td.tolist() for td in got] == [[3], [2], [], [3]]


def test_duty_factors_exact():
    assert duty_factors(BOUND) == {f: 0.4 for f in FEET}
    contacts = np.array([[1, 0, 1, 1], [1, 0, 0, 1], [0, 0, 0, 1], [1, 1, 0, 1]], dtype=bool)
    assert duty_factors(contacts) == {"LF": 0.75, "RF": 0.25, "LH": 0.25, "RH": 1.0}


# --------------------------------------------------------------------------- analysis of patterns


def test_bound():
    s = analyze_gait(BOUND, DT)
    assert s.label == "bound"
    assert s.n_strides == 4  # 5 touchdowns of the reference foot inside 5 periods
    assert phase_close(s.lag_fore_lr, 0.0)
    assert phase_close(s.lag_hind_lr, 0.0)
    assert s.lag_fore_hind == pytest.approx(0.5)
    assert s.lag_diagonal == pytest.approx(0.5)
    # Hind stance [2, 10), fore stance [12, 20): airborne at 10-11 and 18-21 (wrapping).
    assert s.flight_phases_per_stride == pytest.approx(2.0)
    assert s.duty_factor == {f: 0.4 for f in FEET}


def test_pronk():
    s = analyze_gait(PRONK, DT)
    assert s.label == "pronk"
    for lag in (s.lag_fore_lr, s.lag_hind_lr, s.lag_fore_hind, s.lag_diagonal):
        assert phase_close(lag, 0.0)
    assert s.flight_phases_per_stride == pytest.approx(1.0)


def test_trot_like():
    s = analyze_gait(TROT, DT)
    assert s.label == "trot-like"
    assert s.lag_fore_lr == pytest.approx(0.5)
    assert s.lag_hind_lr == pytest.approx(0.5)
    assert phase_close(s.lag_diagonal, 0.0)
    assert s.flight_phases_per_stride == pytest.approx(2.0)


def test_pace_is_also_trot_like():
    # Planar model: lateral pairs in phase is the same motion as diagonal pairs in phase.
    s = analyze_gait(PACE, DT)
    assert phase_close(s.lag_fore_hind, 0.0)
    assert s.lag_diagonal == pytest.approx(0.5)
    assert s.label == "trot-like"


@pytest.mark.parametrize(
    "contacts, fore_lr, hind_lr",
    [(TRANSVERSE_GALLOP, 0.15, 0.15), (ROTARY_GALLOP, 0.85, 0.15)],
    ids=["transverse", "rotary"],
)
def test_gallop(contacts, fore_lr, hind_lr):
    s = analyze_gait(contacts, DT)
    assert s.lag_fore_lr == pytest.approx(fore_lr)
    assert s.lag_hind_lr == pytest.approx(hind_lr)
    assert s.label == "gallop"


def test_half_bound():
    s = analyze_gait(HALF_BOUND, DT)
    assert phase_close(s.lag_hind_lr, 0.0)
    assert s.lag_fore_lr == pytest.approx(0.2)
    assert s.label == "half-bound"


def test_stride_frequency_length_and_froude():
    s = analyze_gait(BOUND, DT, speed=2.0, hip_height=0.5)
    assert s.stride_period == pytest.approx(PERIOD * DT)
    assert s.stride_period == pytest.approx(1.0)
    assert s.stride_frequency == pytest.approx(1.0)
    assert s.stride_frequency == pytest.approx(1.0 / s.stride_period)
    assert s.stride_length == pytest.approx(2.0)
    assert s.froude == pytest.approx(4.0 / (9.81 * 0.5))


def test_stride_length_nan_without_speed():
    s = analyze_gait(BOUND, DT)
    assert math.isnan(s.stride_length)
    assert math.isnan(s.froude)


def test_stride_is_the_slower_pairs_and_unequal_rates_are_mixed_frequency():
    # LF lands every 10 steps, the others every 20. The stride used to come from the foot with
    # most touchdowns (LF), which made such records look like a 10-step gait; now it is the
    # slower pair's (here the hind pair's, 20 steps), whose stride holds the whole pattern,
    # and feet stepping at clearly different rates are "mixed-frequency".
    contacts = pattern({"LF": 1, "RF": 1, "LH": 1, "RH": 1}, duty=0.25, period=20, n_strides=4)
    contacts[:, 0] = pattern({f: 1 for f in FEET}, duty=0.5, period=10, n_strides=8)[:, 0]
    s = analyze_gait(contacts, DT)
    assert s.stride_period == pytest.approx(20 * DT)
    assert s.fore_frequency == pytest.approx((2.0 + 1.0) / 2)  # LF 2 Hz, RF 1 Hz
    assert s.hind_frequency == pytest.approx(1.0)
    assert s.label == "mixed-frequency"


def test_circular_mean_wraps_around():
    mean = circular_mean([0.98, 0.02] * 5)
    assert 0.0 <= mean < 1.0
    assert phase_close(mean, 0.0, 1e-9)
    assert abs(np.mean([0.98, 0.02]) - 0.5) < 1e-12  # the linear mean would say antiphase
    assert phase_close(circular_mean([0.9, 0.1, 0.0]), 0.0)
    assert circular_mean([0.2, 0.3]) == pytest.approx(0.25)
    assert math.isnan(circular_mean([]))
    assert math.isnan(circular_mean([0.0, 0.5]))  # cancels out: no mean direction


def test_lag_mean_wraps_around_in_a_record():
    # RF lands one step after LF (0.02) in some strides and one step before the next
    # LF landing (0.98) in others: the mean lag must be ~0, not ~0.4.
    period, t_total = 50, 300
    contacts = np.zeros((t_total, 4), dtype=bool)
    for start in (5, 55, 105, 155, 205, 255):
        contacts[start : start + 10, [0, 2, 3]] = True  # LF, LH, RH
    for start in (6, 104, 156, 254):
        contacts[start : start + 10, 1] = True  # RF
    s = analyze_gait(contacts, DT)
    assert s.stride_period == pytest.approx(period * DT)
    assert 0.0 <= s.lag_fore_lr < 1.0
    assert phase_close(s.lag_fore_lr, 0.0, 0.01)


def test_too_few_strides_is_nan_and_unclassified():
    contacts = pattern({"LH": 2, "RH": 2, "LF": 12, "RF": 12}, n_strides=2)  # 2 landings: 1 stride
    s = analyze_gait(contacts, DT)
    assert s.n_strides == 1
    assert s.label == "unclassified"
    for value in (
        s.stride_period,
        s.stride_frequency,
        s.lag_fore_lr,
        s.lag_hind_lr,
        s.lag_fore_hind,
        s.lag_diagonal,
        s.flight_phases_per_stride,
    ):
        assert math.isnan(value)
    assert s.duty_factor == {f: 0.4 for f in FEET}  # not periodic: still measured
    assert analyze_gait(contacts, DT, min_strides=1).label == "bound"


def test_always_in_contact_is_standing():
    s = analyze_gait(np.ones((40, 4), dtype=bool), DT, speed=0.0, hip_height=0.5)
    assert s.label == "standing"
    assert s.n_strides == 0
    assert s.duty_factor == {f: 1.0 for f in FEET}
    assert math.isnan(s.stride_period) and math.isnan(s.lag_fore_lr)
    assert s.froude == 0.0


def test_never_in_contact_is_unclassified():
    assert analyze_gait(np.zeros((40, 4), dtype=bool), DT).label == "unclassified"


def test_as_dict_is_flat():
    row = analyze_gait(BOUND, DT, speed=1.0).as_dict()
    assert [k for k in row if k.startswith("duty_")] == [f"duty_{f}" for f in FEET]
    assert "duty_factor" not in row
    assert row["label"] == "bound"
    assert row["n_strides"] == 4
    assert row["stride_length"] == pytest.approx(1.0)
    assert all(not isinstance(v, (dict, list)) for v in row.values())
    assert GaitSummary().as_dict()["label"] == "unclassified"


# --------------------------------------------------------------------------- classify_gait


@pytest.mark.parametrize(
    "lags, label",
    [
        ((0.0, 0.0, 0.0, 0.0), "pronk"),
        ((0.97, 0.03, 0.02, 0.99), "pronk"),
        ((0.0, 0.0, 0.5, 0.5), "bound"),
        ((0.05, 0.0, 0.3, 0.3), "bound"),
        ((0.2, 0.0, 0.5, 0.6), "half-bound"),
        ((0.0, 0.5, 0.5, 0.5), "half-bound"),
        ((0.15, 0.15, 0.5, 0.6), "gallop"),
        ((0.85, 0.15, 0.5, 0.4), "gallop"),
        ((0.5, 0.5, 0.5, 0.0), "trot-like"),
        ((0.5, 0.5, 0.0, 0.5), "trot-like"),  # pace
        ((0.5, 0.5, 0.25, 0.75), "unclassified"),  # antiphase pairs, neither trot nor pace
        ((0.5, 0.2, 0.5, 0.0), "unclassified"),  # one antiphase, one in between
        ((math.nan, 0.0, 0.0, 0.0), "unclassified"),
        ((0.0, 0.0, 0.0, math.nan), "unclassified"),
    ],
)
def test_classify_gait(lags, label):
    assert classify_gait(*lags) == label
    assert label in GAIT_LABELS


def test_classify_gait_tolerance():
    assert classify_gait(0.15, 0.15, 0.5, 0.6, tol=0.1) == "gallop"
    assert classify_gait(0.15, 0.15, 0.5, 0.6, tol=0.2) == "bound"
    assert classify_gait(0.1, 0.0, 0.5, 0.5, tol=0.1) == "bound"  # boundary counts as in phase


def test_froude_number():
    assert froude_number(3.0, 0.6) == pytest.approx(9.0 / (9.81 * 0.6))
    assert froude_number(2.0, 1.0, g=4.0) == pytest.approx(1.0)


# --------------------------------------------------------------------------- plot


def test_plot_gait_diagram_rows_colours_and_title():
    ax = plot_gait_diagram(BOUND, DT, title="bound")
    try:
        assert [t.get_text() for t in ax.get_yticklabels()] == list(FEET)
        # LF must be drawn on top: its tick sits higher on screen than RH's.
        ticks = ax.get_yticks()
        y_screen = ax.transData.transform([(0, y) for y in ticks])[:, 1]
        assert y_screen[0] > y_screen[1] > y_screen[2] > y_screen[3]
        colours = [tuple(c.get_facecolor()[0]) for c in ax.collections]
        assert colours == [to_rgba(c) for c in ("#ee8c33", "#3373d9", "#ee8c33", "#3373d9")]
        assert ax.get_title() == "bound"
        assert ax.get_xlabel() == "time (s)"
        assert ax.get_xlim() == pytest.approx((0.0, len(BOUND) * DT))
    finally:
        plt.close(ax.figure)


def test_plot_gait_diagram_on_given_axes_and_window():
    fig, ax = plt.subplots()
    try:
        got = plot_gait_diagram(TROT, DT, ax=ax, t_start=1.0, t_end=3.0)
        assert got is ax
        assert ax.get_xlim() == pytest.approx((1.0, 3.0))
        assert ax.get_title() == ""
    finally:
        plt.close(fig)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "contacts, shown",
    [
        (np.zeros(8, dtype=bool), "(8,)"),
        (np.zeros((10, 3), dtype=bool), "(10, 3)"),
        (np.zeros((2, 4, 1), dtype=bool), "(2, 4, 1)"),
        (np.zeros((0, 4), dtype=bool), "(0, 4)"),
        (np.full((5, 4), 2), "int"),
        (np.full((5, 4), 0.5), "float"),
    ],
)
def test_bad_contacts_raise(contacts, shown):
    for call in (
        lambda: stance_intervals(contacts, DT),
        lambda: duty_factors(contacts),
        lambda: touchdowns(contacts),
        lambda: analyze_gait(contacts, DT),
        lambda: plot_gait_diagram(contacts, DT),
    ):
        with pytest.raises(ValueError, match=re.escape(shown)):
            call()


@pytest.mark.parametrize("dt", [0.0, -0.05, math.nan, math.inf])
def test_bad_dt_raises(dt):
    with pytest.raises(ValueError, match=r"dt .*" + re.escape(repr(float(dt)))):
        stance_intervals(BOUND, dt)
    with pytest.raises(ValueError, match=r"dt .*" + re.escape(repr(float(dt)))):
        analyze_gait(BOUND, dt)


@pytest.mark.parametrize("tol", [0.0, 0.25, 0.3, -0.1, math.nan])
def test_bad_tol_raises(tol):
    with pytest.raises(ValueError, match=r"tol .*\(0, 0\.25\).*" + re.escape(repr(float(tol)))):
        classify_gait(0.0, 0.0, 0.0, 0.0, tol=tol)


def test_other_bad_values_raise():
    with pytest.raises(ValueError, match=r"hip_height .*-0\.5"):
        froude_number(1.0, -0.5)
    with pytest.raises(ValueError, match=r"speed .*nan"):
        froude_number(math.nan, 0.5)
    with pytest.raises(ValueError, match=r"hip_height .*0\.0"):
        analyze_gait(BOUND, DT, speed=1.0, hip_height=0.0)
    with pytest.raises(ValueError, match=r"min_strides .*0"):
        analyze_gait(BOUND, DT, min_strides=0)
    with pytest.raises(ValueError, match=r"t_end .*0\.5"):
        plot_gait_diagram(BOUND, DT, t_start=1.0, t_end=0.5)
