"""Gait diagrams and gait classification from foot-contact records.

Every function takes ``contacts``, a ``(T, 4)`` boolean array with one row per control step
and columns in :data:`quadlab.sim.model.FEET` order (LF, RF, LH, RH), and ``dt``, the control
step in seconds (0.05 in the environment).

Phases are fractions of a stride in ``[0, 1)``. A lag "j after i" is the time from a
touchdown of foot ``i`` to the next touchdown of foot ``j``, divided by the stride period.
Lags are averaged on the circle, so 0.98 and 0.02 average to 0.0, not 0.5.

The model is planar: the left and right legs of a pair share one plane, so a trot (diagonal
pairs in phase) and a pace (lateral pairs in phase) are dynamically the same motion, and
:func:`classify_gait` calls both "trot-like".
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from quadlab.sim.constants import FEET, G
from quadlab.util.validate import finite_number

if TYPE_CHECKING:  # matplotlib is imported only when a plot is drawn
    from matplotlib.axes import Axes

#: Bar colours, matching the leg colours of the model (left legs orange, right legs blue).
LEFT_COLOUR = "#ee8c33"
RIGHT_COLOUR = "#3373d9"
FOOT_COLOURS: dict[str, str] = {f: LEFT_COLOUR if f.startswith("L") else RIGHT_COLOUR for f in FEET}

#: Every label :func:`classify_gait` and :func:`analyze_gait` can return.
GAIT_LABELS: tuple[str, ...] = (
    "bound",
    "pronk",
    "half-bound",
    "gallop",
    "trot-like",
    "unclassified",
    "standing",
)

#: The foot pairs (i, j) of the four lags: "j after i".
LAG_PAIRS: dict[str, tuple[str, str]] = {
    "lag_fore_lr": ("LF", "RF"),
    "lag_hind_lr": ("LH", "RH"),
    "lag_fore_hind": ("LH", "LF"),
    "lag_diagonal": ("LF", "RH"),
}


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
    - both left-right pairs neither in phase nor in antiphase: "gallop";
    - anything else, or any NaN lag: "unclassified".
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


# --------------------------------------------------------------------------- summary


@dataclass
class GaitSummary:
    """Periodic measures of one gait record; NaN where they cannot be measured.

    Lags are "second foot after first foot" as fractions of a stride in [0, 1):
    ``lag_fore_lr`` RF after LF, ``lag_hind_lr`` RH after LH, ``lag_fore_hind`` LF after LH,
    ``lag_diagonal`` RH after LF.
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

    def as_dict(self) -> dict[str, float | int | str]:
        """Flat dict (duty factors as duty_LF, ...) for one row of a pandas DataFrame."""
        row = asdict(self)
        duty = row.pop("duty_factor")
        return {**{f"duty_{foot}": duty.get(foot, math.nan) for foot in FEET}, **row}


def _mean_lag(td_i: np.ndarray, td_j: np.ndarray, steps_per_stride: float) -> float:
    """Circular mean lag of foot j after foot i over the strides of foot i in the record."""
    lags = []
    # A stride of i runs from one of its touchdowns to the next, so its last touchdown
    # starts a stride that leaves the record and is skipped.
    for t_i in td_i[:-1]:
        later = td_j[td_j >= t_i]
        if later.size:
            lags.append(((later[0] - t_i) / steps_per_stride) % 1.0)
    return circular_mean(lags)


def analyze_gait(
    contacts: np.ndarray,
    dt: float,
    speed: float | None = None,
    hip_height: float | None = None,
    min_strides: int = 2,
) -> GaitSummary:
    """Measure and classify the gait of a contact record.

    The reference foot is the one with most touchdowns (ties: first in FEET order); a
    stride is the span between two of its successive touchdowns, and the stride period is
    the median span. ``speed`` is the mean forward speed (m/s), for stride length and,
    with ``hip_height`` (m), the Froude number.

    With fewer than ``min_strides`` strides the periodic measures are NaN and the label is
    "unclassified", or "standing" when all four feet are in contact at every step.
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

    summary = GaitSummary(duty_factor=duty_factors(arr))
    if speed is not None and hip_height is not None:
        # Froude needs no stride, so it is reported even for a standing record.
        summary.froude = froude_number(speed, hip_height)

    tds = touchdowns(arr)
    ref = int(np.argmax([len(td) for td in tds]))  # argmax takes the first on ties
    td_ref = tds[ref]
    summary.n_strides = max(len(td_ref) - 1, 0)
    if summary.n_strides < min_strides:
        summary.label = "standing" if arr.all() else "unclassified"
        return summary

    steps_per_stride = float(np.median(np.diff(td_ref)))
    summary.stride_period = steps_per_stride * dt
    summary.stride_frequency = 1.0 / summary.stride_period
    if speed is not None:
        summary.stride_length = speed * summary.stride_period

    index = {foot: k for k, foot in enumerate(FEET)}
    for name, (i, j) in LAG_PAIRS.items():
        setattr(summary, name, _mean_lag(tds[index[i]], tds[index[j]], steps_per_stride))

    flights = _flight_starts(arr)
    in_window = (flights >= td_ref[0]) & (flights < td_ref[-1])
    summary.flight_phases_per_stride = float(in_window.sum()) / summary.n_strides

    summary.label = classify_gait(summary.lag_fore_lr, summary.lag_hind_lr, summary.lag_fore_hind, summary.lag_diagonal)
    return summary
