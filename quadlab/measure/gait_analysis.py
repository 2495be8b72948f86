"""Gait diagrams and gait classification from foot-contact records.

Every function takes ``contacts``, a ``(T, 4)`` boolean array with one row per sample and
columns in :data:`quadlab.sim.model.FEET <quadlab.sim.constants.FEET>` order (LF, RF, LH, RH), and ``dt``, the time
between rows in seconds: 0.05 for the environment's control steps (``Rollout.foot_contact``)
or 0.01 for its physics steps (``Rollout.foot_contact_substeps``, flattened by
:func:`rollout_contacts`). Prefer the physics rate: a stride of the learned gaits lasts only
5-8 control steps, so one control-rate sample is 0.12-0.2 of a stride, coarser than the
classifier's tolerance of 0.1.

Phases are fractions of a stride in ``[0, 1)``. A lag "j after i" is measured stride by
stride: in each stride of foot ``i`` (from one of its touchdowns to the next) it is the time
to the first touchdown of foot ``j`` in that stride divided by *that stride's* duration.
The per-stride lags are averaged on the circle (so 0.98 and 0.02 average to 0.0, not 0.5),
and their *spread* is the circular standard deviation ``sqrt(-2 ln R) / 2 pi`` in stride
fractions, ``R`` the mean resultant length (Mardia & Jupp 2000, *Directional Statistics*,
ch. 2): 0 when every stride has the same lag, about 0.04 for touchdowns jittered by
0.01 s in a 0.35 s stride, infinite when the lags cancel out.

Before anything is measured the record is cleaned of contact chatter (:func:`debounce`):
a foot that leaves the floor for less than :data:`MIN_PHASE` (0.03 s) stays in stance, and a
touch shorter than that is not a step. At 0.01 s the learned gaits show such one- or
two-sample taps and bounces by the thousand; at the control rate nothing is that short and
nothing changes.

The labels follow the footfall definitions of Hildebrand (1965, "Symmetrical gaits of
horses", *Science* 150; 1977, "Analysis of asymmetrical gaits", *J. Mammalogy* 58) and
Alexander (1984, "The gaits of bipedal and quadrupedal animals", *Int. J. Robotics Research*
3(2)): the phase of each foot of a pair relative to the other, and of the fore pair relative
to the hind pair, name the gait (:func:`classify_gait`, :data:`GAIT_LABELS`).

The model is planar: the left and right legs of a pair share one plane, so a trot (diagonal
pairs in phase) and a pace (lateral pairs in phase) are dynamically the same motion, and
:func:`classify_gait` calls both "trot-like". For the same reason a transverse and a rotary
gallop differ only in which hind leg is named left; both are labelled "gallop" and
:func:`gallop_kind` (``GaitSummary.gallop_kind``) says which footfall order it was.

**Gait by measured phase** (the analysis plan's amendment of 2026-12-19, rule 2): instead of
comparing a mean lag with a tolerance, :func:`run_phases` measures each run's three phase
relations (:data:`PHASE_LAGS`) as circular means over its strides and episodes with bootstrap
intervals (:func:`phase_interval`), and :func:`phase_gait_label` names a gait only when every
interval it needs lies inside its band (0.1 stride around 0 or 0.5, :data:`PHASE_BAND`);
otherwise the run is "ambiguous" (:data:`AMBIGUOUS`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from quadlab.sim.constants import FEET, G
from quadlab.util.validate import finite_number

if TYPE_CHECKING:  # matplotlib is imported only when a plot is drawn
    from matplotlib.axes import Axes

    from quadlab.measure.rollout import Rollout

#: Bar colours, matching the leg colours of the model (left legs orange, right legs blue).
LEFT_COLOUR = "#ee8c33"
RIGHT_COLOUR = "#3373d9"
FOOT_COLOURS: dict[str, str] = {f: LEFT_COLOUR if f.startswith("L") else RIGHT_COLOUR for f in FEET}

#: Every label :func:`classify_gait` and :func:`analyze_gait` can return. All but the last
#: three name a gait by its lags (:func:`classify_gait`); "mixed-frequency" is a record whose
#: feet step at clearly different rates (e.g. the hind pair twice per fore stride, see
#: :data:`MIXED_FREQUENCY_RATIO`), so that no single stride holds one step of each foot;
#: "unclassified" is anything else (lags that fit no gait, lags that scatter from stride to
#: stride, too few strides); "standing" is all four feet down throughout.
GAIT_LABELS: tuple[str, ...] = (
    "bound",
    "pronk",
    "half-bound",
    "gallop",
    "trot-like",
    "mixed-frequency",
    "unclassified",
    "standing",
)

#: The two footfall orders of a gallop (:func:`gallop_kind`).
GALLOP_KINDS: tuple[str, ...] = ("transverse", "rotary")

#: The foot pairs (i, j) of the four lags: "j after i".
LAG_PAIRS: dict[str, tuple[str, str]] = {
    "lag_fore_lr": ("LF", "RF"),
    "lag_hind_lr": ("LH", "RH"),
    "lag_fore_hind": ("LH", "LF"),
    "lag_diagonal": ("LF", "RH"),
}

#: The :class:`GaitSummary` field holding each lag's spread across strides.
LAG_SPREADS: dict[str, str] = {lag: "spread_" + lag.removeprefix("lag_") for lag in LAG_PAIRS}

#: The two pairs whose stride frequencies :class:`GaitSummary` reports.
FOOT_PAIRS: dict[str, tuple[str, str]] = {"fore": ("LF", "RF"), "hind": ("LH", "RH")}

#: The rates :func:`rollout_contacts` reads contacts at.
CONTACT_RATES: tuple[str, ...] = ("physics", "control")

#: Shortest stance or swing (s) that counts (:func:`debounce`). Measured on the 63 final
#: episodes of the 21 shipped SAC runs replayed at 0.01 s: touches of one or two samples are
#: common (3,374) and of three to five rare (58), lift-offs of one sample common (3,118) and
#: of two rare (14), while the gaits' stance phases last 0.06 s and more.
MIN_PHASE = 0.03

#: Largest spread (circular standard deviation of the per-stride lags, stride fractions) a
#: lag may have for the record to get a gait's name. It equals the classifier's default
#: tolerance: lags that scatter by more than the window in which a lag counts as "in phase"
#: are not described by their mean. Measured: the shipped runs' lags scatter by 0.06 at most
#: (physics rate), those of ideal gaits with 0.01 s of timing jitter in a 0.35-0.4 s stride
#: by under 0.06, those of random contacts by 0.17 and more (tests/test_gait_classifier.py).
MAX_LAG_SPREAD = 0.1

#: Feet whose stride frequencies differ by this factor or more step at different rates: the
#: record is "mixed-frequency". 1.25 is a 5:4 rhythm; one skipped or extra step in the 125
#: strides of an episode changes a ratio by about 1 %.
MIXED_FREQUENCY_RATIO = 1.25


# --------------------------------------------------------------------------- validation


def _check_contacts(contacts: object) -> np.ndarray:
    """Return ``contacts`` as a (T, 4) bool array, or raise ValueError."""
    arr = np.asarray(contacts)
    if arr.ndim != 2 or arr.shape[1] != len(FEET) or arr.shape[0] < 1:
        raise ValueError(
            f"contacts must be a 2-D array with at least one row and {len(FEET)} columns "
            f"({', '.join(FEET)}), got shape {arr.shape}"
        )
    if arr.dtype != bool:
        # Accept 0/1 numbers (e.g. a saved int array) but nothing else: a float force
        # array passed by mistake would otherwise be silently thresholded.
        if not np.issubdtype(arr.dtype, np.number) or not np.isin(arr, (0, 1)).all():
            raise ValueError(
                f"contacts must be boolean (or only 0/1), got dtype {arr.dtype} "
                f"with values such as {arr.ravel()[:4].tolist()}"
            )
        arr = arr.astype(bool)
    return arr


def _check_positive(name: str, value: float) -> float:
    return finite_number(name, value, above=0)


def _check_tol(tol: float) -> float:
    tol = float(tol)
    # Above 0.25 "in phase" and "antiphase" windows would overlap.
    if not 0 < tol < 0.25:
        raise ValueError(f"tol must be in the open interval (0, 0.25), got {tol!r}")
    return tol


# --------------------------------------------------------------------------- circular helpers


def circular_distance(x: float, y: float) -> float:
    """Distance between two phases on the unit circle, in [0, 0.5]."""
    d = abs(x - y) % 1.0
    return min(d, 1.0 - d)


def circular_mean(phases: np.ndarray | list[float]) -> float:
    """Mean of phases (fractions of a cycle) on the circle, in [0, 1).

    NaN for no phases, or when they cancel out (e.g. 0.0 and 0.5) and no mean exists.
    """
    phases = np.asarray(phases, dtype=float)
    if phases.size == 0:
        return math.nan
    z = np.exp(2j * np.pi * phases).mean()
    if abs(z) < 1e-9:
        return math.nan
    mean = (np.angle(z) / (2 * np.pi)) % 1.0
    # A tiny negative angle wraps to exactly 1.0 in floating point; keep the [0, 1) promise.
    return 0.0 if mean >= 1.0 else float(mean)


# --------------------------------------------------------------------------- diagram data


def _runs(column: np.ndarray) -> list[tuple[int, int]]:
    """(start index, length) of every run of True values."""
    padded = np.concatenate(([False], column, [False])).astype(np.int8)
    edges = np.diff(padded)
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    return [(int(s), int(e - s)) for s, e in zip(starts, ends)]


def stance_intervals(contacts: np.ndarray, dt: float) -> dict[str, list[tuple[float, float]]]:
    """(start time, duration) in s of every stance phase of each foot.

    This is the data of a Hildebrand gait diagram, in the form ``Axes.broken_barh`` takes.
    A step in contact counts for its whole duration ``dt``.
    """
    arr = _check_contacts(contacts)
    dt = _check_positive("dt", dt)
    return {foot: [(start * dt, length * dt) for start, length in _runs(arr[:, k])] for k, foot in enumerate(FEET)}


def plot_gait_diagram(
    contacts: np.ndarray,
    dt: float,
    ax: Axes | None = None,
    title: str | None = None,
    t_start: float = 0.0,
    t_end: float | None = None,
) -> Axes:
    """Draw a gait diagram: one row of stance bars per foot, LF on top, RH at the bottom.

    Left feet are orange and right feet blue, as in the model. ``t_start``/``t_end`` set
    the visible time window (default: the whole record). Returns the Axes.
    """
    intervals = stance_intervals(contacts, dt)
    n_steps = np.asarray(contacts).shape[0]
    t_start = finite_number("t_start", t_start)
    t_end = n_steps * float(dt) if t_end is None else finite_number("t_end", t_end)
    if t_end <= t_start:
        raise ValueError(f"t_end must be greater than t_start={t_start!r}, got {t_end!r}")

    if ax is None:
        import matplotlib.pyplot as plt  # pyplot so the figure shows in notebooks

        _, ax = plt.subplots(figsize=(8, 2.2))
    for row, foot in enumerate(FEET):
        ax.broken_barh(intervals[foot], (row - 0.35, 0.7), facecolors=FOOT_COLOURS[foot])
    ax.set_yticks(range(len(FEET)), labels=list(FEET))
    ax.set_ylim(len(FEET) - 0.5, -0.5)  # inverted: row 0 (LF) on top
    ax.set_xlim(t_start, t_end)
    ax.set_xlabel("time (s)")
    if title is not None:
        ax.set_title(title)
    return ax


# --------------------------------------------------------------------------- simple measures


def duty_factors(contacts: np.ndarray) -> dict[str, float]:
    """Fraction of steps each foot spends in stance."""
    arr = _check_contacts(contacts)
    return {foot: float(arr[:, k].mean()) for k, foot in enumerate(FEET)}


def touchdowns(contacts: np.ndarray) -> list[np.ndarray]:
    """Step indices where each foot goes from swing to stance, in FEET order.

    Step 0 is never a touchdown: a foot already down when the record starts may have
    landed at any earlier time, so its timing is unknown.
    """
    arr = _check_contacts(contacts)
    return [np.flatnonzero(arr[1:, k] & ~arr[:-1, k]) + 1 for k in range(len(FEET))]


def froude_number(speed: float, hip_height: float, g: float = G) -> float:
    """Froude number v^2 / (g h): speed made comparable across body sizes."""
    speed = finite_number("speed", speed)
    hip_height = _check_positive("hip_height", hip_height)
    g = _check_positive("g", g)
    return speed**2 / (g * hip_height)


def _flight_starts(arr: np.ndarray) -> np.ndarray:
    """Step indices where a flight phase (no foot in contact) begins."""
    airborne = np.asarray(~arr.any(axis=1))
    return np.array([s for s, _ in _runs(airborne)], dtype=int)


# --------------------------------------------------------------------------- physics rate


def rollout_contacts(rollout: Rollout) -> tuple[np.ndarray, float, str]:
    """A rollout's foot contacts at the finest rate it holds: ``(contacts, dt, rate)``.

    With physics-rate records (``foot_contact_substeps``, shape ``(T, frame_skip, 4)``) the
    contacts are those rows in time order, ``(T * frame_skip, 4)``, ``dt`` is the physics
    step (``rollout.dt / frame_skip``) and ``rate`` is "physics"; otherwise they are the
    control-rate ``foot_contact`` with ``rollout.dt`` and "control" (rollouts recorded before
    quadlab 0.3; :mod:`quadlab.analysis.replay` recovers theirs). Row ``k`` of control step
    ``t`` is the contact at ``(t + k / frame_skip) x dt``, so the flattened rows are evenly
    spaced. A physics-rate record whose last row of each step is not ``foot_contact`` (the
    environment's promise) is refused with ValueError.
    """
    control = _check_contacts(rollout.foot_contact)
    dt = _check_positive("dt", rollout.dt)
    sub = rollout.foot_contact_substeps
    if sub is None:
        return control, dt, "control"
    sub = np.asarray(sub)
    if sub.ndim != 3 or sub.shape[0] != control.shape[0] or sub.shape[1] < 1 or sub.shape[2] != len(FEET):
        raise ValueError(
            f"foot_contact_substeps must have shape (T, frame_skip, {len(FEET)}) with T = "
            f"{control.shape[0]} control steps, got {sub.shape}"
        )
    flat = _check_contacts(sub.reshape(-1, len(FEET)))
    if not np.array_equal(flat[sub.shape[1] - 1 :: sub.shape[1]], control):
        raise ValueError(
            "foot_contact_substeps disagrees with foot_contact: the last physics step of each "
            "control step must be the control step's contact"
        )
    return flat, dt / sub.shape[1], "physics"


def debounce(contacts: np.ndarray, dt: float, min_phase: float = MIN_PHASE) -> np.ndarray:
    """The contacts without chatter: swing gaps, then stance bouts, shorter than ``min_phase``
    seconds are removed.

    First every lift-off shorter than ``min_phase`` is filled (the foot had no time to swing),
    then every touch shorter than ``min_phase`` is dropped (it carried no step): a closing
    followed by an opening, in image-processing terms (so a touch, a gap shorter than
    ``min_phase`` and a touch are one stance of their combined length). Bouts that touch the
    start or end of the record are kept whatever their length, since their true length is
    unknown. With
    ``min_phase <= dt`` nothing changes; ``min_phase=0`` turns the cleaning off.
    """
    arr = _check_contacts(contacts)
    dt = _check_positive("dt", dt)
    min_phase = finite_number("min_phase", min_phase, minimum=0)
    # A bout of n samples lasts n * dt; the tolerance keeps 3 x 0.01 s from counting as short.
    shortest = math.ceil(min_phase / dt - 1e-9)
    if shortest <= 1:
        return arr
    out = arr.copy()
    n = out.shape[0]
    for k in range(out.shape[1]):
        for value in (False, True):  # fill short gaps, then drop short touches
            column = out[:, k] == value
            for start, length in _runs(column):
                if length < shortest and start > 0 and start + length < n:
                    out[start : start + length, k] = not value
    return out


def circular_spread(phases: np.ndarray | list[float]) -> float:
    """Circular standard deviation of phases, in fractions of a cycle: ``sqrt(-2 ln R) / 2 pi``.

    ``R`` is the length of the mean of the phases as unit vectors (the mean resultant length;
    Mardia & Jupp 2000, *Directional Statistics*, ch. 2). 0 for identical phases (or one
    phase), close to the ordinary standard deviation for phases that scatter little, ``inf``
    when they cancel out; NaN for no phases.
    """
    phases = np.asarray(phases, dtype=float)
    if phases.size == 0:
        return math.nan
    r = float(abs(np.exp(2j * np.pi * phases).mean()))
    if r < 1e-12:
        return math.inf
    if r >= 1.0:  # identical phases (r may round to just above 1)
        return 0.0
    return math.sqrt(-2.0 * math.log(r)) / (2 * math.pi)


def stride_lags(td_i: np.ndarray, td_j: np.ndarray) -> np.ndarray:
    """Per-stride lags of foot j after foot i, each as a fraction of its own stride.

    ``td_i`` and ``td_j`` are sorted touchdown indices (:func:`touchdowns`). Stride ``n`` of
    foot i runs from ``td_i[n]`` to ``td_i[n + 1]``; its lag is the time to foot j's first
    touchdown in ``[td_i[n], td_i[n + 1])`` divided by that stride's duration, in ``[0, 1)``.
    A stride in which foot j does not land gives no lag, so the result may be shorter than
    ``len(td_i) - 1``.
    """
    td_i = np.asarray(td_i)
    td_j = np.asarray(td_j)
    if td_i.size < 2 or td_j.size == 0:
        return np.zeros(0)
    starts, ends = td_i[:-1], td_i[1:]
    idx = np.searchsorted(td_j, starts, side="left")
    landed = idx < td_j.size
    first = td_j[np.minimum(idx, td_j.size - 1)]
    landed &= first < ends
    return ((first - starts) / (ends - starts))[landed].astype(float)


def foot_frequency(td: np.ndarray, dt: float) -> float:
    """Stride frequency (Hz) of one foot: strides per second between its first and last
    touchdown, i.e. the inverse of its mean stride; NaN with fewer than two touchdowns."""
    td = np.asarray(td)
    dt = _check_positive("dt", dt)
    if td.size < 2:
        return math.nan
    return float((td.size - 1) / ((td[-1] - td[0]) * dt))


def _pair_frequency(freqs: dict[str, float], pair: tuple[str, str]) -> float:
    values = [freqs[f] for f in pair if math.isfinite(freqs[f])]
    return float(np.mean(values)) if values else math.nan


# --------------------------------------------------------------------------- classification


def classify_gait(
    lag_fore_lr: float,
    lag_hind_lr: float,
    lag_fore_hind: float,
    lag_diagonal: float,
    tol: float = 0.1,
) -> str:
    """Name the gait from its four lags (fractions of a stride).

    With ``d`` the circular distance and "in phase" meaning ``d(lag, 0) <= tol``:

    - both left-right pairs in phase: "pronk" if fore and hind are in phase too, else "bound";
    - exactly one left-right pair in phase: "half-bound";
    - both left-right pairs in antiphase (``d(lag, 0.5) <= tol``) and either the diagonal
      pair (LF, RH) in phase (trot) or the lateral pair (LH, LF) in phase (pace):
      "trot-like" -- in a planar model trot and pace are the same motion;
    - both left-right pairs neither in phase nor in antiphase: "gallop" (Hildebrand 1977's
      asymmetrical gait; :func:`gallop_kind` tells transverse from rotary);
    - anything else, or any NaN lag: "unclassified".

    These are the symmetrical (trot, pace: each pair's feet half a stride apart; Hildebrand
    1965) and asymmetrical gaits (a pair's feet together or nearly so; Hildebrand 1977,
    Alexander 1984) by their lags alone. Whether the lags hold stride after stride, and
    whether all feet step at one rate, is :func:`analyze_gait`'s business.
    """
    tol = _check_tol(tol)
    lags = (lag_fore_lr, lag_hind_lr, lag_fore_hind, lag_diagonal)
    if any(lag is None or not math.isfinite(float(lag)) for lag in lags):
        return "unclassified"

    def in_phase(lag: float) -> bool:
        return circular_distance(lag, 0.0) <= tol

    def antiphase(lag: float) -> bool:
        return circular_distance(lag, 0.5) <= tol

    fore_in, hind_in = in_phase(lag_fore_lr), in_phase(lag_hind_lr)
    if fore_in and hind_in:
        return "pronk" if in_phase(lag_fore_hind) else "bound"
    if fore_in != hind_in:
        return "half-bound"
    if antiphase(lag_fore_lr) and antiphase(lag_hind_lr):
        if in_phase(lag_diagonal) or in_phase(lag_fore_hind):
            return "trot-like"
        return "unclassified"
    if not antiphase(lag_fore_lr) and not antiphase(lag_hind_lr):
        return "gallop"
    return "unclassified"


def left_right_in_phase(lag_fore_lr: float, lag_hind_lr: float, tol: float = 0.1) -> bool:
    """Whether the left and right feet of both pairs land together: ``d(lag, 0) <= tol`` for
    the fore and the hind pair's left-right lag (False when either lag is NaN). The gallop
    map makes this true by construction whatever the pairs' rhythm (bound, pronk or a pattern
    whose pairs step at different rates), which is what the claims table's row for the
    gallop map checks."""
    tol = _check_tol(tol)
    lags = (lag_fore_lr, lag_hind_lr)
    if any(lag is None or not math.isfinite(float(lag)) for lag in lags):
        return False
    return all(circular_distance(float(lag), 0.0) <= tol for lag in lags)


def gallop_kind(lag_fore_lr: float, lag_hind_lr: float) -> str:
    """ "transverse" or "rotary": the footfall order of a gallop, from its left-right lags.

    In each pair the foot that lands second is the leading one (Hildebrand 1977). When the
    same side leads in both pairs (e.g. LH, RH, LF, RF) the sequence crosses the body once,
    a transverse gallop (horses); when opposite sides lead (LH, RH, RF, LF) it goes round
    the body, a rotary gallop (cheetahs, dogs at speed). RF after LF (and RH after LH) less
    than half a stride means the right foot leads. "" when a pair has no leading foot (a
    lag of exactly 0 or 0.5, or NaN). In this planar model the two differ only in which hind
    leg is called left, as trot and pace do (see the module docstring).
    """
    sides = []
    for lag in (lag_fore_lr, lag_hind_lr):
        lag = float(lag)
        if not math.isfinite(lag):
            return ""
        s = math.sin(2 * math.pi * lag)
        if abs(s) < 1e-12:
            return ""
        sides.append(s > 0)
    return "transverse" if sides[0] == sides[1] else "rotary"


# --------------------------------------------------------------------------- summary


@dataclass
class GaitSummary:
    """Periodic measures of one gait record; NaN where they cannot be measured.

    Lags are "second foot after first foot" as fractions of a stride in [0, 1):
    ``lag_fore_lr`` RF after LF, ``lag_hind_lr`` RH after LH, ``lag_fore_hind`` LF after LH,
    ``lag_diagonal`` RH after LF; each is the circular mean of the per-stride lags and its
    ``spread_...`` (``spread_fore_lr`` and so on) their circular standard deviation in stride
    fractions. ``fore_frequency`` and ``hind_frequency`` are the pairs' stride frequencies
    (Hz, the mean of their two feet's), ``frequency_ratio`` hind over fore (2 when the hind
    pair steps twice per fore stride). ``stride_period`` and ``stride_frequency`` are those
    of the pair that steps less often, whose stride holds the whole pattern. ``gallop_kind``
    is "transverse" or "rotary" for a gallop, else "".
    """

    duty_factor: dict[str, float] = field(default_factory=dict)
    n_strides: int = 0
    stride_period: float = math.nan  # s
    stride_frequency: float = math.nan  # Hz
    stride_length: float = math.nan  # m
    lag_fore_lr: float = math.nan
    lag_hind_lr: float = math.nan
    lag_fore_hind: float = math.nan
    lag_diagonal: float = math.nan
    flight_phases_per_stride: float = math.nan
    froude: float = math.nan
    label: str = "unclassified"
    spread_fore_lr: float = math.nan
    spread_hind_lr: float = math.nan
    spread_fore_hind: float = math.nan
    spread_diagonal: float = math.nan
    fore_frequency: float = math.nan  # Hz
    hind_frequency: float = math.nan  # Hz
    frequency_ratio: float = math.nan  # hind / fore
    gallop_kind: str = ""

    def as_dict(self) -> dict[str, float | int | str]:
        """Flat dict (duty factors as duty_LF, ...) for one row of a pandas DataFrame."""
        row = asdict(self)
        duty = row.pop("duty_factor")
        return {**{f"duty_{foot}": duty.get(foot, math.nan) for foot in FEET}, **row}

    @property
    def max_spread(self) -> float:
        """The largest of the four spreads (NaN if none was measured)."""
        spreads = [getattr(self, s) for s in LAG_SPREADS.values() if not math.isnan(getattr(self, s))]
        return max(spreads) if spreads else math.nan


def _too_spread(*spreads: float) -> bool:
    return any(s > MAX_LAG_SPREAD for s in spreads if not math.isnan(s))


def analyze_gait(
    contacts: np.ndarray,
    dt: float,
    speed: float | None = None,
    hip_height: float | None = None,
    min_strides: int = 2,
    min_phase: float = MIN_PHASE,
) -> GaitSummary:
    """Measure and classify the gait of a contact record.

    The record is first cleaned of bouts shorter than ``min_phase`` seconds
    (:func:`debounce`); duty factors, touchdowns and flight phases are those of the cleaned
    record. Each foot's stride frequency is its strides per second; each pair's is the mean
    of its two feet's. The strides counted (``n_strides``) and the stride period (the median
    of their durations) are those of the pair that steps less often, of its foot with more
    touchdowns (ties: first in FEET order): when the hind pair steps twice per fore stride,
    the stride is the fore pair's, which holds the whole pattern. Lags are measured stride by
    stride (:func:`stride_lags`). ``speed`` is the mean forward speed (m/s), for stride length
    and, with ``hip_height`` (m), the Froude number.

    The label, in this order:

    1. fewer than ``min_strides`` strides: "standing" when all four feet are in contact at
       every sample, else "unclassified", with the periodic measures NaN;
    2. a left-right lag whose spread exceeds :data:`MAX_LAG_SPREAD`: "unclassified" (the feet
       of a pair keep no rhythm with each other, as in noise);
    3. feet whose stride frequencies differ by :data:`MIXED_FREQUENCY_RATIO` or more:
       "mixed-frequency";
    4. a fore-hind or diagonal lag whose spread exceeds :data:`MAX_LAG_SPREAD`: "unclassified";
    5. otherwise :func:`classify_gait` of the four mean lags, and for a gallop its
       :func:`gallop_kind`.

    Flight phases are counted when they begin inside the analysed strides.
    """
    arr = _check_contacts(contacts)
    dt = _check_positive("dt", dt)
    if isinstance(min_strides, bool) or not isinstance(min_strides, (int, np.integer)) or min_strides < 1:
        raise ValueError(f"min_strides must be an integer >= 1, got {min_strides!r}")
    if speed is not None:
        speed = finite_number("speed", speed)
    if hip_height is not None:
        hip_height = _check_positive("hip_height", hip_height)
    arr = debounce(arr, dt, min_phase)

    summary = GaitSummary(duty_factor=duty_factors(arr))
    if speed is not None and hip_height is not None:
        # Froude needs no stride, so it is reported even for a standing record.
        summary.froude = froude_number(speed, hip_height)

    tds = touchdowns(arr)
    index = {foot: k for k, foot in enumerate(FEET)}
    freqs = {foot: foot_frequency(tds[index[foot]], dt) for foot in FEET}
    pair_freq = {name: _pair_frequency(freqs, pair) for name, pair in FOOT_PAIRS.items()}
    # The slower pair holds the whole pattern; a pair with no stride at all counts as slowest.
    slower = min(FOOT_PAIRS, key=lambda name: -math.inf if math.isnan(pair_freq[name]) else pair_freq[name])
    ref = max(FOOT_PAIRS[slower], key=lambda foot: len(tds[index[foot]]))  # max takes the first on ties
    td_ref = tds[index[ref]]
    summary.n_strides = max(len(td_ref) - 1, 0)
    if summary.n_strides < min_strides:
        summary.label = "standing" if arr.all() else "unclassified"
        return summary

    summary.stride_period = float(np.median(np.diff(td_ref))) * dt
    summary.stride_frequency = 1.0 / summary.stride_period
    if speed is not None:
        summary.stride_length = speed * summary.stride_period
    summary.fore_frequency, summary.hind_frequency = pair_freq["fore"], pair_freq["hind"]
    summary.frequency_ratio = summary.hind_frequency / summary.fore_frequency

    for name, (i, j) in LAG_PAIRS.items():
        lags = stride_lags(tds[index[i]], tds[index[j]])
        setattr(summary, name, circular_mean(lags))
        setattr(summary, LAG_SPREADS[name], circular_spread(lags))

    flights = _flight_starts(arr)
    in_window = (flights >= td_ref[0]) & (flights < td_ref[-1])
    summary.flight_phases_per_stride = float(in_window.sum()) / summary.n_strides

    finite = [f for f in freqs.values() if math.isfinite(f)]
    if _too_spread(summary.spread_fore_lr, summary.spread_hind_lr):
        summary.label = "unclassified"
    elif len(finite) > 1 and max(finite) >= MIXED_FREQUENCY_RATIO * min(finite):
        summary.label = "mixed-frequency"
    elif _too_spread(summary.spread_fore_hind, summary.spread_diagonal):
        summary.label = "unclassified"
    else:
        summary.label = classify_gait(
            summary.lag_fore_lr, summary.lag_hind_lr, summary.lag_fore_hind, summary.lag_diagonal
        )
        if summary.label == "gallop":
            summary.gallop_kind = gallop_kind(summary.lag_fore_lr, summary.lag_hind_lr)
    return summary


# --------------------------------------------------------------------------- phases with intervals

#: The three phase relations of the analysis plan's gait rule (its amendment of 2026-12-19,
#: rule 2): fore left against fore right, hind left against hind right, and fore against hind
#: on the left, each "j after i" as in :data:`LAG_PAIRS`.
PHASE_LAGS: dict[str, tuple[str, str]] = {
    name: LAG_PAIRS[name] for name in ("lag_fore_lr", "lag_hind_lr", "lag_fore_hind")
}

#: Half-width (stride fractions) of the bands around 0 ("in phase") and 0.5 ("antiphase") in
#: which an interval must lie for a relation to count (the plan's 0.1).
PHASE_BAND = 0.1

#: The band half-widths at which the chapters report each gait verdict (the plan names 0.05,
#: 0.10 and 0.15; the verdict at 0.10 is the one that counts).
SENSITIVITY_BANDS: tuple[float, ...] = (0.05, 0.075, 0.1, 0.125, 0.15)

#: The label of a record whose intervals do not decide its gait (:func:`phase_gait_label`).
AMBIGUOUS = "ambiguous"

#: Every label :func:`phase_gait_label` can return.
PHASE_LABELS: tuple[str, ...] = (*GAIT_LABELS, AMBIGUOUS)

#: Bootstrap replicates and the level of the phase intervals.
PHASE_BOOTSTRAP = 2000
PHASE_LEVEL = 0.95


@dataclass(frozen=True)
class EpisodePhases:
    """What one episode's contacts give the phase rule: the per-stride lags of each
    :data:`PHASE_LAGS` relation (:func:`stride_lags`, in stride fractions), each foot's number
    of strides and the time they span (s), and whether all four feet stayed down throughout.
    Made by :func:`episode_phases`."""

    lags: dict[str, np.ndarray]
    strides: dict[str, int]
    stride_time: dict[str, float]
    standing: bool


def episode_phases(contacts: np.ndarray, dt: float, min_phase: float = MIN_PHASE) -> EpisodePhases:
    """The stride-by-stride lags of one contact record, cleaned of chatter first
    (:func:`debounce`), as :func:`analyze_gait` measures them."""
    arr = debounce(_check_contacts(contacts), _check_positive("dt", dt), min_phase)
    tds = touchdowns(arr)
    index = {foot: k for k, foot in enumerate(FEET)}
    lags = {name: stride_lags(tds[index[i]], tds[index[j]]) for name, (i, j) in PHASE_LAGS.items()}
    strides = {foot: max(len(tds[index[foot]]) - 1, 0) for foot in FEET}
    span = {foot: float((tds[index[foot]][-1] - tds[index[foot]][0]) * dt) if strides[foot] else 0.0 for foot in FEET}
    return EpisodePhases(lags=lags, strides=strides, stride_time=span, standing=bool(arr.all()))


@dataclass(frozen=True)
class PhaseEstimate:
    """A phase relation's circular mean over strides and episodes with its bootstrap interval.

    ``mean`` is in [0, 1); ``lo`` and ``hi`` are the interval's ends, unwrapped around the mean
    (each within half a stride of it, so ``lo`` may be below 0 and ``hi`` above 1: an interval
    from 0.97 to 1.02 crosses 0). NaN where nothing was measured, or where the strides' lags
    cancel out. ``n_strides`` and ``n_episodes`` count what went in.
    """

    mean: float
    lo: float
    hi: float
    n_strides: int
    n_episodes: int

    @property
    def width(self) -> float:
        return self.hi - self.lo


def phase_interval(
    lags_by_episode: Sequence[np.ndarray | Sequence[float]],
    level: float = PHASE_LEVEL,
    n_boot: int = PHASE_BOOTSTRAP,
    seed: int = 0,
    resample_episodes: bool = False,
) -> PhaseEstimate:
    """The circular mean of per-stride lags pooled over episodes (each stride counts once),
    with a percentile bootstrap interval at ``level``.

    By default, as the analysis plan's amended gait rule says ("a bootstrap over strides
    within episodes"), each replicate keeps every episode and draws, within each, as many of
    its strides as it has, with replacement, and takes the circular mean of what it drew: the
    episodes are strata, so the interval measures how well the strides pin down the phase of
    these episodes. With ``resample_episodes`` each replicate first draws the episodes with
    replacement as well, a two-stage bootstrap (Davison & Hinkley 1997, *Bootstrap Methods
    and their Application*, sec. 3.8), which adds the episodes' differences from one another
    to the interval; it is an option, not the plan's rule. The interval holds the central
    ``level`` of the replicates' deviations from the mean, measured on the circle. Episodes
    without strides carry nothing and are left out. Deterministic for a given ``seed``.
    """
    level = finite_number("level", level, above=0, below=1)
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 1:
        raise ValueError(f"n_boot must be an integer >= 1, got {n_boot!r}")
    episodes = [np.asarray(e, dtype=float).ravel() for e in lags_by_episode]
    episodes = [e[np.isfinite(e)] for e in episodes]
    episodes = [e for e in episodes if e.size]
    n = sum(e.size for e in episodes)
    mean = circular_mean(np.concatenate(episodes)) if n else math.nan
    if not math.isfinite(mean):
        return PhaseEstimate(mean, math.nan, math.nan, n, len(episodes))
    rng = np.random.default_rng(seed)
    units = [np.exp(2j * np.pi * e) for e in episodes]
    m = len(units)
    sums = np.zeros(n_boot, dtype=complex)
    counts = np.zeros(n_boot)
    picks = rng.integers(0, m, size=(n_boot, m)) if resample_episodes else np.tile(np.arange(m), (n_boot, 1))
    for slot in range(m):
        for e, z in enumerate(units):
            rows = np.flatnonzero(picks[:, slot] == e)
            if rows.size:
                sums[rows] += z[rng.integers(0, z.size, size=(rows.size, z.size))].sum(axis=1)
                counts[rows] += z.size
    defined = np.abs(sums) > 1e-9 * counts
    tail = (1.0 - level) / 2
    if (~defined).mean() > tail:  # too many replicates whose lags cancel out: no interval
        return PhaseEstimate(mean, math.nan, math.nan, n, m)
    deviation = (np.angle(sums[defined]) / (2 * np.pi) - mean + 0.5) % 1.0 - 0.5
    lo, hi = np.quantile(deviation, [tail, 1.0 - tail])
    return PhaseEstimate(mean, mean + float(lo), mean + float(hi), n, m)


def band_relation(estimate: PhaseEstimate, centre: float, band: float = PHASE_BAND) -> str:
    """Where an interval lies against the band ``centre +/- band`` on the circle: "inside"
    (wholly within it, ends included), "outside" (no point in common) or "straddles" (it
    crosses an edge of the band, or it is NaN)."""
    band = _check_tol(band)
    lo, hi = estimate.lo, estimate.hi
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
        return "straddles"
    if hi - lo >= 1.0:
        return "straddles"
    start = (lo - centre + 0.5) % 1.0 - 0.5  # the interval as [start, end] around the centre
    end = start + (hi - lo)
    if start >= -band and end <= band:
        return "inside"
    if (start > band or end < -band) and end < 1.0 - band:
        return "outside"
    return "straddles"


def _possible(estimate: PhaseEstimate, centre: float, band: float) -> tuple[bool, ...]:
    """The truth values "the relation is within band of centre" that the interval allows."""
    where = band_relation(estimate, centre, band)
    return (True,) if where == "inside" else (False,) if where == "outside" else (False, True)


def _phase_tree(fore_in: bool, fore_anti: bool, hind_in: bool, hind_anti: bool, fh_in: bool, fh_anti: bool) -> str:
    """:func:`classify_gait`'s decision in terms of the three relations of :data:`PHASE_LAGS`.

    With the hind pair in antiphase (RH half a stride after LH), the diagonal pair LF, RH lands
    together exactly when LF lands half a stride after LH, so "trot-like" (a trot or a pace)
    is "fore-hind in phase or in antiphase"."""
    if fore_in and hind_in:
        return "pronk" if fh_in else "bound"
    if fore_in != hind_in:
        return "half-bound"
    if fore_anti and hind_anti:
        return "trot-like" if fh_in or fh_anti else "unclassified"
    if not fore_anti and not hind_anti:
        return "gallop"
    return "unclassified"


@dataclass(frozen=True)
class RunPhases:
    """A run's phase relations over its episodes (:func:`run_phases`): an estimate per
    :data:`PHASE_LAGS` relation, each foot's stride frequency (Hz, strides over the time they
    span, pooled over episodes), and whether every episode stood still on four feet."""

    estimates: dict[str, PhaseEstimate]
    foot_frequency: dict[str, float]
    standing: bool

    @property
    def foot_frequency_ratio(self) -> float:
        """The fastest foot's stride frequency over the slowest's (NaN with fewer than two)."""
        finite = [f for f in self.foot_frequency.values() if math.isfinite(f) and f > 0]
        return max(finite) / min(finite) if len(finite) > 1 else math.nan

    def label(self, band: float = PHASE_BAND, min_strides: int = 2) -> str:
        """The gait by :func:`phase_gait_label`."""
        return phase_gait_label(self.estimates, band, self.foot_frequency_ratio, self.standing, min_strides)

    def left_right_in_phase(self, band: float = PHASE_BAND) -> bool:
        """Whether both pairs' left-right intervals lie inside the in-phase band."""
        pairs = ("lag_fore_lr", "lag_hind_lr")
        return all(band_relation(self.estimates[name], 0.0, band) == "inside" for name in pairs)


def run_phases(
    episodes: Sequence[EpisodePhases],
    level: float = PHASE_LEVEL,
    n_boot: int = PHASE_BOOTSTRAP,
    seed: int = 0,
    resample_episodes: bool = False,
) -> RunPhases:
    """Pool a run's episodes (:func:`episode_phases`) into one :class:`RunPhases`: each
    relation's :func:`phase_interval` over its strides and episodes (``resample_episodes``
    as there: off, the plan's bootstrap over strides within episodes)."""
    estimates = {
        name: phase_interval([ep.lags[name] for ep in episodes], level, n_boot, seed, resample_episodes)
        for name in PHASE_LAGS
    }
    freq = {}
    for foot in FEET:
        strides = sum(ep.strides[foot] for ep in episodes)
        span = sum(ep.stride_time[foot] for ep in episodes)
        freq[foot] = strides / span if strides and span > 0 else math.nan
    standing = bool(episodes) and all(ep.standing for ep in episodes)
    return RunPhases(estimates=estimates, foot_frequency=freq, standing=standing)


def phase_gait_label(
    estimates: Mapping[str, PhaseEstimate],
    band: float = PHASE_BAND,
    foot_frequency_ratio: float = math.nan,
    standing: bool = False,
    min_strides: int = 2,
) -> str:
    """The gait from the intervals of the three :data:`PHASE_LAGS` relations (the plan's
    amended gait rule), or "ambiguous".

    A relation is "in phase" when its interval lies inside ``0 +/- band`` and "in antiphase"
    inside ``0.5 +/- band``, "not" either when the interval lies wholly outside that band,
    and undecided when it straddles an edge. The label is :func:`classify_gait`'s rule
    (``_phase_tree``) applied to every combination the intervals allow; when they all
    give one label that is the label, else the run is "ambiguous". Before that, in this
    order: a relation with fewer than ``min_strides`` strides gives "standing" (``standing``:
    all feet down throughout) or "unclassified"; feet whose stride frequencies differ by
    :data:`MIXED_FREQUENCY_RATIO` or more give "mixed-frequency" (the pairs then share no
    stride in which a fore-hind lag is defined).
    """
    band = _check_tol(band)
    missing = set(PHASE_LAGS) - set(estimates)
    if missing:
        raise ValueError(f"estimates lack {sorted(missing)}; expected {list(PHASE_LAGS)}")
    if any(estimates[name].n_strides < min_strides for name in PHASE_LAGS):
        return "standing" if standing else "unclassified"
    if math.isfinite(foot_frequency_ratio) and foot_frequency_ratio >= MIXED_FREQUENCY_RATIO:
        return "mixed-frequency"
    options = [(_possible(estimates[name], 0.0, band), _possible(estimates[name], 0.5, band)) for name in PHASE_LAGS]
    labels = {
        _phase_tree(fi, fa, hi, ha, xi, xa)
        for fi in options[0][0]
        for fa in options[0][1]
        for hi in options[1][0]
        for ha in options[1][1]
        for xi in options[2][0]
        for xa in options[2][1]
        if not (fi and fa) and not (hi and ha) and not (xi and xa)  # one point cannot be near both
    }
    return labels.pop() if len(labels) == 1 else AMBIGUOUS
