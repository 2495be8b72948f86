"""The energy-speed curves of experiment ``energy-speed``: what a metre costs at each speed.

Hoyt & Taylor (1981, *Nature* 292:239) measured the oxygen uptake of horses walking,
trotting and galloping on a treadmill, including at speeds the animals would not have
chosen in that gait. Per metre, each gait was cheapest at one speed, the speeds the horses
chose by themselves lay near those minima, and the cost curves of two gaits crossed near
the speed at which the horses changed gait. The paper reproduced here asks, in its
Discussion, whether a learned robot gait has such a curve; experiment ``energy-speed``
trains PPO with no gait specification, the gallop map and the trot map at target speeds
1 to 6 m/s (5 seeds each), and this module reads its runs as ``book/analysis_plan.md``
("The energy-speed curves") fixes before the runs exist.

=================================  ===========================================================
function                           what it gives
=================================  ===========================================================
:func:`run_table`                  per run: reached speed, cost of transport and index per
                                   metre of its final episodes (ratios of sums), Froude number
:func:`cell_table`                 per gait and target speed: run-level means, 95 % t intervals
:func:`t_interval`                 the mean and 95 % Student t interval of a few values
:func:`fit_quadratic`              least-squares quadratic of cost against reached speed
:func:`curve_minimum`              the speed of least fitted cost in a range, or its edge
:func:`curve_crossings`            where two fitted curves are equal inside a range
:func:`estimates_table`            minimum per gait, crossovers per pair, bootstrap intervals
:func:`analyse_energy_speed`       all of the above from a history, as :class:`EnergySpeed`
:func:`stalled_runs`               the runs far slower than the other seeds of their cell
:func:`plot_energy_speed`          the figure: both measures against reached speed
:func:`write_tables`               the three tables as CSV files
=================================  ===========================================================

**Per run** (the unit of inference; its episodes are not replicates): the final window is
its last 10 evaluations with all their episodes (:func:`quadlab.analysis.curves.final_values`).
The reached speed is the mean over those episodes of each episode's mean forward speed
(distance over duration), not the target. The cost of transport is the summed positive joint
work over ``m g`` times the summed distance, and the paper's index per metre the summed
energy index (Eq. 3, squared controls) over the summed distance: ratios of sums, so that one
stalled episode with almost no distance adds its small work and its small distance instead
of an enormous ratio (the per-episode means are in the table beside them). The mass is the
run's model's (:func:`quadlab.sim.model.total_mass`).

**Speed and size.** The Froude number ``Fr = v^2 / (g h)`` (Alexander & Jayes 1983, *J.
Zool.* 201:135) makes a speed comparable across bodies: animals of different sizes move in
similar ways at equal Froude numbers, and quadrupeds change from trot to gallop at about
2 to 3. ``h`` is one number for the body, the standing hip height of
:func:`quadlab.measure.body.standing_hip_height` (0.473 m for the default model).

**Speed of minimum cost.** Per gait, a least-squares quadratic of the run-level cost against
the reached speed through all the gait's runs; it needs runs at 3 or more target speeds. Its
vertex is the speed of minimum cost when the curve opens upward and the vertex lies inside
the range of reached speeds; otherwise the cheapest speed of the fitted curve in that range
is one end of it, and the estimate is reported "at the lower edge" or "at the upper edge".

**Crossovers.** The speeds inside the range two gaits share where their quadratics are equal
(none, one or two).

**Intervals.** Percentile bootstrap over runs: each replicate resamples the runs with
replacement within every (gait, target speed) cell, refits, and takes the cheapest speed in
its own reached range and its crossovers; 2000 replicates, seeded per gait so that one
gait's numbers do not change when another gait's runs arrive. The minimum's interval is over
all replicates, those whose cheapest speed is an edge counted at that edge, and
``fraction_without`` is the fraction of replicates with no minimum inside their range. A
crossover's interval is over the replicates that have one (the one nearest the estimate);
``fraction_without`` is the fraction that have none in the common range. A cell with one run
does not vary in the bootstrap, so with such cells the intervals are too narrow; the tables
say so. Even with 5 runs in each of 6 cells a percentile bootstrap is somewhat narrow: in 160
synthetic data sets (two known quadratics crossing at 4 m/s, 4 % noise per run, as in
``tests/test_energy_speed.py``) the nominal 95 % intervals held the true minimum in 88 % and
the true crossover in 93 % of them. These are estimates to be read against Hoyt & Taylor,
not tests, and are not part of the claims family.

Anything can be missing while the sweep runs: cells with no run or one run, a gait with
fewer than 3 target speeds. Nothing fails for that; what cannot be estimated is NaN, and
the ``note`` columns (and :meth:`EnergySpeed.summary`) say why.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from quadlab.analysis.curves import check_pooling, final_values
from quadlab.analysis.statistics import t_interval
from quadlab.measure.metrics import cost_of_transport
from quadlab.sim.constants import G
from quadlab.util.validate import finite_number, integer

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from quadlab.runs.config import RunConfig

#: Evaluations at the end of a run whose episodes make its final window.
FINAL_EVALUATIONS = 10
#: Bootstrap replicates of the intervals (the analysis plan's number).
N_BOOT = 2000
#: Target speeds with runs a gait needs before a quadratic is fitted through its runs.
MIN_SPEEDS_FOR_FIT = 3
#: The gaits of experiment ``energy-speed``, in the order of tables and legends.
GAITS = ("none", "gallop", "trot")
#: Legend names and colours (those of paper Fig. 2: no specification blue, trot orange,
#: gallop green).
GAIT_LABELS = {"none": "no specification", "gallop": "gallop", "trot": "trot"}
GAIT_COLOURS = {"none": "tab:blue", "trot": "tab:orange", "gallop": "tab:green"}
#: The two cost measures, each a ratio of sums over a run's final episodes, and their labels.
MEASURES: dict[str, str] = {
    "cost_of_transport": "cost of transport, ΣW⁺ / (m g Σd)",
    "index_per_metre": "energy index per metre, ΣΣu² / Σd (1/m)",
}
#: Columns a history needs (:func:`quadlab.runs.results.load_history`).
HISTORY_COLUMNS = ("run_id", "gait", "target_speed", "seed", "timesteps", "episode")
_SUMMED = ("distance", "positive_work", "energy_index", "mean_speed")
#: Columns of :func:`run_table`, one row per run.
RUN_COLUMNS = [
    "run_id",
    "gait",
    "target_speed",
    "seed",
    "n_evaluations",
    "n_episodes",
    "reached_speed",
    "froude",
    "distance",
    "mass",
    "cost_of_transport",
    "index_per_metre",
    "cost_of_transport_episode_mean",
    "index_per_metre_episode_mean",
    "note",
]
_CELL_VALUES = ("reached_speed", *MEASURES)
CELL_COLUMNS = [
    "gait",
    "target_speed",
    "n_runs",
    *[f"{m}{s}" for m in _CELL_VALUES for s in ("", "_lo", "_hi")],
    "note",
]
#: Columns of :func:`estimates_table`, one row per estimate.
ESTIMATE_COLUMNS = [
    "measure",
    "estimate",
    "gaits",
    "speed",
    "speed_lo",
    "speed_hi",
    "froude",
    "froude_lo",
    "froude_hi",
    "where",
    "fraction_without",
    "cost",
    "n_runs",
    "n_speeds",
    "range_lo",
    "range_hi",
    "a",
    "b",
    "c",
    "n_boot",
    "note",
]
#: ``where`` of an estimate.
INSIDE, LOWER_EDGE, UPPER_EDGE, NOT_ESTIMATED, NONE_IN_RANGE = (
    "inside",
    "at the lower edge",
    "at the upper edge",
    "not estimated",
    "none in the common range",
)


# --------------------------------------------------------------------------- per run


def _check_history(history: pd.DataFrame) -> None:
    if not isinstance(history, pd.DataFrame):
        raise ValueError(f"history must be a pandas DataFrame (load_history), got {type(history).__name__}")
    missing = [c for c in (*HISTORY_COLUMNS, *_SUMMED) if c not in history.columns]
    if missing:
        raise ValueError(f"history has no column(s) {missing}; it needs {[*HISTORY_COLUMNS, *_SUMMED]}")


def _hip_height(hip_height: float | None) -> float:
    if hip_height is None:
        from quadlab.measure.body import standing_hip_height

        return standing_hip_height()
    return finite_number("hip_height", hip_height, above=0)


def froude(speed: Any, hip_height: float) -> np.ndarray:
    """Froude number ``v^2 / (g h)`` of one speed or an array of speeds (m/s), elementwise;
    a NaN speed gives NaN. (:func:`quadlab.measure.gait_analysis.froude_number` is the
    scalar version with its checks.)"""
    hip_height = finite_number("hip_height", hip_height, above=0)
    v = np.asarray(speed, dtype=float)
    return v**2 / (G * hip_height)


def run_masses(configs: Iterable[RunConfig]) -> dict[str, float]:
    """Total mass (kg) of each run's model, by run id (one model built per distinct body)."""
    from quadlab.sim.model import build_model, total_mass

    by_body: dict[tuple, float] = {}
    out = {}
    for cfg in configs:
        key = cfg.body_masses
        if key not in by_body:
            by_body[key] = total_mass(build_model(body_masses=dict(key) or None))
        out[cfg.run_id] = by_body[key]
    return out


def _masses(mass: float | Mapping[str, float] | None, run_ids: Sequence[str]) -> dict[str, float]:
    if mass is None:
        from quadlab.sim.model import build_model, total_mass

        default = total_mass(build_model())
        return dict.fromkeys(run_ids, default)
    if isinstance(mass, Mapping):
        missing = [r for r in run_ids if r not in mass]
        if missing:
            raise ValueError(f"mass has no entry for run(s) {missing[:3]}; give a mass (kg) for every run")
        return {r: finite_number(f"mass[{r!r}]", mass[r], above=0) for r in run_ids}
    value = finite_number("mass", mass, above=0)
    return dict.fromkeys(run_ids, value)


def run_table(
    history: pd.DataFrame,
    mass: float | Mapping[str, float] | None = None,
    hip_height: float | None = None,
    window: int = FINAL_EVALUATIONS,
) -> pd.DataFrame:
    """One row per run of ``history``: its final window (the episodes of its last ``window``
    evaluations) reduced to the numbers of the energy-speed curves.

    Columns :data:`RUN_COLUMNS`: ``reached_speed`` (m/s, the mean of the episodes' mean
    speeds), ``froude`` (of the reached speed), ``distance`` (summed, m), ``mass`` (kg),
    ``cost_of_transport`` (summed positive work / (m g summed distance)), ``index_per_metre``
    (summed energy index / summed distance), the same two as means of per-episode ratios
    (``*_episode_mean``, episodes without forward distance left out), and a ``note`` for a run
    whose cost cannot be computed (no forward distance in its final window).

    ``mass``: kg for every run, a mapping run id -> kg (:func:`run_masses`), or None for the
    default model's mass. ``hip_height``: m, None for
    :func:`quadlab.measure.body.standing_hip_height`.
    """
    _check_history(history)
    # A gait's curve pools its runs over the target speeds: nothing else may differ.
    check_pooling(history, "gait", ignore=("target_speed",))
    window = integer("window", window)
    h = _hip_height(hip_height)
    if history.empty:
        return pd.DataFrame(columns=RUN_COLUMNS)
    keys = ["run_id", "timesteps", "episode"]
    final = None
    for metric in _SUMMED:
        values = final_values(history, metric, window)[[*keys, "value"]].rename(columns={"value": metric})
        final = values if final is None else final.merge(values, on=keys, how="outer")
    assert final is not None
    meta = history.drop_duplicates("run_id").set_index("run_id")[["gait", "target_speed", "seed"]]
    masses = _masses(mass, list(meta.index))
    rows = []
    for run_id, ep in final.groupby("run_id", sort=True):
        m = masses[str(run_id)]
        d, work, index = (ep[c].to_numpy(dtype=float) for c in ("distance", "positive_work", "energy_index"))
        ok = np.isfinite(d) & np.isfinite(work) & np.isfinite(index)
        d_sum = float(d[ok].sum())
        moved = ok & (d > 0)
        speed = float(np.nanmean(ep["mean_speed"])) if ep["mean_speed"].notna().any() else math.nan
        rows.append(
            {
                "run_id": run_id,
                "gait": meta.at[run_id, "gait"],
                "target_speed": float(meta.at[run_id, "target_speed"]),
                "seed": int(meta.at[run_id, "seed"]),
                "n_evaluations": int(ep["timesteps"].nunique()),
                "n_episodes": int(ok.sum()),
                "reached_speed": speed,
                "froude": float(froude(speed, h)),
                "distance": d_sum,
                "mass": m,
                "cost_of_transport": cost_of_transport(float(work[ok].sum()), m, d_sum),
                "index_per_metre": float(index[ok].sum()) / d_sum if d_sum > 0 else math.nan,
                "cost_of_transport_episode_mean": (
                    float(np.mean(work[moved] / (m * G * d[moved]))) if moved.any() else math.nan
                ),
                "index_per_metre_episode_mean": float(np.mean(index[moved] / d[moved])) if moved.any() else math.nan,
                "note": "" if d_sum > 0 else "no forward distance in the final window: no cost",
            }
        )
    return _order(pd.DataFrame(rows, columns=RUN_COLUMNS), ["gait", "target_speed", "seed"])


def _order(frame: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Rows in the order of :data:`GAITS` (other gaits after them, by name), then ``by``."""
    rank = {g: i for i, g in enumerate(GAITS)}
    key = frame["gait"].map(lambda g: (rank.get(g, len(GAITS)), str(g)))
    return frame.assign(_key=key).sort_values(["_key", *by[1:]]).drop(columns="_key").reset_index(drop=True)


# --------------------------------------------------------------------------- per cell


def cell_table(
    runs: pd.DataFrame, grid: Iterable[tuple[str, float]] | None = None, level: float = 0.95
) -> pd.DataFrame:
    """Per (gait, target speed): ``n_runs`` and, for the reached speed and both cost
    measures, the run-level mean with its ``level`` t interval (:func:`t_interval`; columns
    ``<value>``, ``<value>_lo``, ``<value>_hi``). ``grid`` lists the cells the experiment
    has (e.g. every (gait, target speed) of its configurations): those without a finished run
    get a row too, with ``n_runs`` 0. ``note`` says why an interval is missing."""
    missing = [c for c in ("gait", "target_speed", *_CELL_VALUES) if c not in runs.columns]
    if missing:
        raise ValueError(f"runs has no column(s) {missing}; pass the table of run_table")
    cells = {(str(g), float(v)): runs[(runs["gait"] == g) & (runs["target_speed"] == v)] for g, v in grid or ()}
    for (g, v), group in runs.groupby(["gait", "target_speed"], sort=False):
        cells[(str(g), float(v))] = group
    rows = []
    for (g, v), group in cells.items():
        row: dict[str, Any] = {"gait": g, "target_speed": v, "n_runs": len(group)}
        for name in _CELL_VALUES:
            row[name], row[f"{name}_lo"], row[f"{name}_hi"] = t_interval(group[name], level)
        n_cost = int(group["cost_of_transport"].notna().sum())
        row["note"] = (
            "no finished run"
            if len(group) == 0
            else "no run with a cost"
            if n_cost == 0
            else "1 run: no interval"
            if n_cost == 1
            else ""
        )
        rows.append(row)
    return _order(pd.DataFrame(rows, columns=CELL_COLUMNS), ["gait", "target_speed"])


# --------------------------------------------------------------------------- curves


def _design(speed: np.ndarray) -> np.ndarray:
    return np.stack([speed**2, speed, np.ones_like(speed)], axis=-1)


def fit_quadratic(speed: ArrayLike, cost: ArrayLike) -> np.ndarray:
    """Least-squares coefficients ``(a, b, c)`` of ``cost = a v^2 + b v + c`` through the
    points (highest power first, as :func:`numpy.polyval` takes them). Needs 3 or more
    distinct finite speeds."""
    v = np.asarray(speed, dtype=float)
    y = np.asarray(cost, dtype=float)
    if v.shape != y.shape or v.ndim != 1:
        raise ValueError(f"speed and cost must be 1-D and of one length, got shapes {v.shape} and {y.shape}")
    if not (np.isfinite(v).all() and np.isfinite(y).all()):
        raise ValueError("speed and cost must be finite; drop the runs without a cost first")
    if np.unique(v).size < 3:
        raise ValueError(f"a quadratic needs 3 or more distinct speeds, got {np.unique(v).size}")
    coef, *_ = np.linalg.lstsq(_design(v), y, rcond=None)
    return coef


def _argmin_on_range(coef: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cheapest speed of each fitted curve (rows of ``coef``) on ``[lo, hi]``, and whether it
    is the vertex strictly inside the range (else it is the cheaper end)."""
    a, b, c = coef[..., 0], coef[..., 1], coef[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(a > 0, -b / (2 * a), np.nan)
    inside = (a > 0) & (vertex > lo) & (vertex < hi)
    at_lo = a * lo**2 + b * lo + c
    at_hi = a * hi**2 + b * hi + c
    edge = np.where(at_hi < at_lo, hi, lo)
    return np.where(inside, vertex, edge), inside


def curve_minimum(coef: ArrayLike, lo: float, hi: float) -> tuple[float, str]:
    """The speed of least cost of the quadratic ``coef`` (``a, b, c``) on ``[lo, hi]`` and
    where it is: :data:`INSIDE` (the vertex of an upward-opening curve strictly inside the
    range), else the cheaper end, :data:`LOWER_EDGE` or :data:`UPPER_EDGE` (a monotone
    curve, one opening downward, or a vertex outside the range). NaN coefficients give
    ``(nan, NOT_ESTIMATED)``."""
    c = np.asarray(coef, dtype=float)
    if c.shape != (3,):
        raise ValueError(f"coef must be the 3 coefficients (a, b, c), got shape {c.shape}")
    lo = finite_number("lo", lo)
    hi = finite_number("hi", hi, minimum=lo)
    if not np.isfinite(c).all():
        return math.nan, NOT_ESTIMATED
    speed, inside = _argmin_on_range(c, np.asarray(lo), np.asarray(hi))
    where = INSIDE if inside else UPPER_EDGE if speed == hi and hi > lo else LOWER_EDGE
    return float(speed), where


def curve_crossings(coef_a: ArrayLike, coef_b: ArrayLike, lo: float, hi: float) -> np.ndarray:
    """Sorted speeds in ``[lo, hi]`` where the quadratics ``coef_a`` and ``coef_b`` are
    equal: none, one or two (none also when the two curves are the same curve)."""
    d = np.asarray(coef_a, dtype=float) - np.asarray(coef_b, dtype=float)
    if d.shape != (3,):
        raise ValueError(f"coefficients must be 3 numbers (a, b, c) each, got a difference of shape {d.shape}")
    lo = finite_number("lo", lo)
    hi = finite_number("hi", hi, minimum=lo)
    if not np.isfinite(d).all():
        return np.array([])
    return _crossings(d, lo, hi)


def _crossings(d: np.ndarray, lo: float, hi: float) -> np.ndarray:
    scale = max(abs(lo), abs(hi), 1.0)
    terms = np.abs(d) * np.array([scale**2, scale, 1.0])  # each term's size on the range
    if terms.max() == 0:
        return np.array([])
    trimmed = np.where(terms < 1e-12 * terms.max(), 0.0, d)
    nonzero = np.flatnonzero(trimmed)
    roots = np.roots(trimmed[nonzero[0] :]) if nonzero[0] < 2 else np.array([])
    real = roots[np.abs(roots.imag) <= 1e-9 * scale].real
    return np.sort(real[(real >= lo) & (real <= hi)])


# --------------------------------------------------------------------------- estimates


@dataclass
class _GaitFit:
    """One gait's runs for one measure, its fit and its bootstrap replicates."""

    gait: str
    speed: np.ndarray
    cost: np.ndarray
    n_speeds: int
    coef: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    boot_coef: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    boot_lo: np.ndarray = field(default_factory=lambda: np.empty(0))
    boot_hi: np.ndarray = field(default_factory=lambda: np.empty(0))
    singles: int = 0

    @property
    def fitted(self) -> bool:
        return bool(np.isfinite(self.coef).all())

    @property
    def lo(self) -> float:
        return float(self.speed.min()) if self.speed.size else math.nan

    @property
    def hi(self) -> float:
        return float(self.speed.max()) if self.speed.size else math.nan


def _gait_seed(seed: int, gait: str, measure: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(gait.encode()), zlib.crc32(measure.encode())])


def _fit_gait(runs: pd.DataFrame, gait: str, measure: str, n_boot: int, seed: int) -> _GaitFit:
    g = runs[(runs["gait"] == gait) & runs[measure].notna() & runs["reached_speed"].notna()]
    g = g.sort_values(["target_speed", "seed"])
    cells = g["target_speed"].to_numpy(dtype=float)
    fit = _GaitFit(
        gait, g["reached_speed"].to_numpy(dtype=float), g[measure].to_numpy(dtype=float), len(np.unique(cells))
    )
    if fit.n_speeds < MIN_SPEEDS_FOR_FIT or np.unique(fit.speed).size < 3:
        return fit
    fit.coef = fit_quadratic(fit.speed, fit.cost)
    # Resample runs with replacement within each target-speed cell: indices into the runs.
    starts = np.flatnonzero(np.r_[True, cells[1:] != cells[:-1]])
    sizes = np.diff(np.r_[starts, cells.size])
    fit.singles = int((sizes == 1).sum())
    rng = _gait_seed(seed, gait, measure)
    draws = np.concatenate(
        [start + rng.integers(0, size, size=(n_boot, size)) for start, size in zip(starts, sizes)], axis=1
    )
    v, y = fit.speed[draws], fit.cost[draws]
    fit.boot_coef = np.linalg.pinv(_design(v)) @ y[..., None]
    fit.boot_coef = fit.boot_coef[..., 0]
    fit.boot_lo, fit.boot_hi = v.min(axis=1), v.max(axis=1)
    return fit


def _percentile_interval(values: np.ndarray, level: float) -> tuple[float, float]:
    values = values[np.isfinite(values)]
    if values.size == 0:
        return math.nan, math.nan
    lo, hi = np.quantile(values, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def _note_singles(*fits: _GaitFit) -> str:
    singles = sum(f.singles for f in fits)
    if not singles:
        return ""
    return f"{singles} cell(s) with 1 run do not vary in the bootstrap: interval too narrow"


def _minimum_row(fit: _GaitFit, measure: str, h: float, level: float, n_boot: int) -> dict[str, Any]:
    row: dict[str, Any] = {
        "measure": measure,
        "estimate": "speed of minimum",
        "gaits": fit.gait,
        "n_runs": int(fit.speed.size),
        "n_speeds": fit.n_speeds,
        "range_lo": fit.lo,
        "range_hi": fit.hi,
        "n_boot": 0,
    }
    if not fit.fitted:
        row.update(where=NOT_ESTIMATED, note=_why_no_fit(fit))
        return row
    speed, where = curve_minimum(fit.coef, fit.lo, fit.hi)
    boot, inside = _argmin_on_range(fit.boot_coef, fit.boot_lo, fit.boot_hi)
    lo, hi = _percentile_interval(boot, level)
    row.update(
        speed=speed,
        speed_lo=lo,
        speed_hi=hi,
        where=where,
        fraction_without=float(1 - inside.mean()),
        cost=float(np.polyval(fit.coef, speed)),
        a=float(fit.coef[0]),
        b=float(fit.coef[1]),
        c=float(fit.coef[2]),
        n_boot=n_boot,
        note=_note_singles(fit),
    )
    return _with_froude(row, h)


def _why_no_fit(fit: _GaitFit) -> str:
    if fit.speed.size == 0:
        return "no finished run with a cost"
    return (
        f"runs at {fit.n_speeds} target speed{'s' if fit.n_speeds != 1 else ''}; a quadratic needs {MIN_SPEEDS_FOR_FIT}"
    )


def _with_froude(row: dict[str, Any], h: float) -> dict[str, Any]:
    for suffix in ("", "_lo", "_hi"):
        value = row.get(f"speed{suffix}", math.nan)
        row[f"froude{suffix}"] = float(froude(value, h))
    return row


def _crossover_rows(a: _GaitFit, b: _GaitFit, measure: str, h: float, level: float, n_boot: int) -> list[dict]:
    base: dict[str, Any] = {
        "measure": measure,
        "estimate": "crossover",
        "gaits": f"{a.gait} = {b.gait}",
        "n_runs": int(a.speed.size + b.speed.size),
        "n_speeds": min(a.n_speeds, b.n_speeds),
        "n_boot": 0,
    }
    if not (a.fitted and b.fitted):
        unfit = " or ".join(f.gait for f in (a, b) if not f.fitted)
        return [{**base, "where": NOT_ESTIMATED, "note": f"no curve for {unfit} (see its minimum)"}]
    lo, hi = max(a.lo, b.lo), min(a.hi, b.hi)
    base.update(range_lo=lo, range_hi=hi)
    if lo > hi:
        return [{**base, "where": NOT_ESTIMATED, "note": "the two gaits' reached speeds do not overlap"}]
    roots = _crossings(a.coef - b.coef, lo, hi)
    boot_lo = np.maximum(a.boot_lo, b.boot_lo)
    boot_hi = np.minimum(a.boot_hi, b.boot_hi)
    boot_roots = [
        _crossings(da, l, u) if l <= u else np.array([])
        for da, l, u in zip(a.boot_coef - b.boot_coef, boot_lo, boot_hi)
    ]
    without = float(np.mean([r.size == 0 for r in boot_roots]))
    note = _note_singles(a, b)
    if roots.size == 0:
        return [{**base, "where": NONE_IN_RANGE, "fraction_without": without, "n_boot": n_boot, "note": note}]
    rows = []
    for root in roots:
        nearest = np.array([r[np.argmin(np.abs(r - root))] if r.size else np.nan for r in boot_roots])
        r_lo, r_hi = _percentile_interval(nearest, level)
        row = {
            **base,
            "speed": float(root),
            "speed_lo": r_lo,
            "speed_hi": r_hi,
            "where": INSIDE,
            "fraction_without": without,
            "cost": float(np.polyval(a.coef, root)),
            "n_boot": n_boot,
            "note": note,
        }
        rows.append(_with_froude(row, h))
    return rows


def estimates_table(
    runs: pd.DataFrame,
    hip_height: float | None = None,
    n_boot: int = N_BOOT,
    level: float = 0.95,
    seed: int = 0,
    gaits: Sequence[str] | None = None,
) -> pd.DataFrame:
    """The speed of minimum cost per gait and the crossovers of every pair of gaits, for
    both cost measures, with percentile-bootstrap intervals (see the module docstring).

    One row per estimate, columns :data:`ESTIMATE_COLUMNS`: ``speed`` (m/s) with
    ``speed_lo``/``speed_hi``, the same as Froude numbers, ``where`` (:data:`INSIDE`, an edge,
    :data:`NOT_ESTIMATED` or :data:`NONE_IN_RANGE`), ``fraction_without`` (replicates without
    a minimum inside their range, or without a crossover), ``cost`` (the fitted cost there),
    ``n_runs``, ``n_speeds`` (target speeds with runs), the range, the quadratic's ``a, b,
    c`` (minimum rows) and a ``note``. ``gaits`` defaults to :data:`GAITS`; a gait without
    runs gets its rows, NaN, with a note.
    """
    missing = [c for c in ("gait", "target_speed", "seed", "reached_speed", *MEASURES) if c not in runs.columns]
    if missing:
        raise ValueError(f"runs has no column(s) {missing}; pass the table of run_table")
    n_boot = integer("n_boot", n_boot)
    level = finite_number("level", level, above=0, below=1)
    seed = integer("seed", seed, minimum=0)
    h = _hip_height(hip_height)
    gaits = list(GAITS if gaits is None else gaits)
    rows: list[dict[str, Any]] = []
    for measure in MEASURES:
        fits = [_fit_gait(runs, g, measure, n_boot, seed) for g in gaits]
        rows += [_minimum_row(f, measure, h, level, n_boot) for f in fits]
        for i, a in enumerate(fits):
            for b in fits[i + 1 :]:
                rows += _crossover_rows(a, b, measure, h, level, n_boot)
    out = pd.DataFrame(rows, columns=ESTIMATE_COLUMNS)
    out["note"] = out["note"].fillna("")
    return out


# --------------------------------------------------------------------------- all of it


@dataclass
class EnergySpeed:
    """The energy-speed analysis of one set of runs (:func:`analyse_energy_speed`)."""

    runs: pd.DataFrame
    cells: pd.DataFrame
    estimates: pd.DataFrame
    hip_height: float
    n_total: int | None = None
    level: float = 0.95

    def summary(self) -> list[str]:
        """What was estimated and what could not be, one line each (``quadlab figures``
        prints these)."""
        n = len(self.runs)
        total = f" of {self.n_total}" if self.n_total is not None else ""
        lines = [f"energy-speed: {n}{total} runs finished; hip height h = {self.hip_height:.3f} m"]
        filled = self.cells[self.cells["n_runs"] > 0]
        for gait, g in filled.groupby("gait", sort=False):
            speeds = ", ".join(f"{v:g} ({k})" for v, k in zip(g["target_speed"], g["n_runs"]))
            lines.append(f"  {gait}: target speed (runs) {speeds}")
        empty = int((self.cells["n_runs"] == 0).sum())
        if empty:
            lines.append(f"  {empty} of {len(self.cells)} cells have no finished run")
        for _, r in self.runs[self.runs["note"] != ""].iterrows():
            lines.append(f"  run {r['run_id']}: {r['note']}")
        for _, e in self.estimates.iterrows():
            label = MEASURES[e["measure"]].split(",")[0]
            if np.isfinite(e["speed"]):
                ci = f" [{e['speed_lo']:.2f}, {e['speed_hi']:.2f}]" if np.isfinite(e["speed_lo"]) else ""
                value = f"{e['speed']:.2f} m/s{ci} (Fr {e['froude']:.2f}), {e['where']}"
            else:
                value = f"NaN ({e['where']})"
            without = (
                f"; {100 * e['fraction_without']:.0f} % of replicates without one in range"
                if np.isfinite(e["fraction_without"])
                else ""
            )
            note = f"; {e['note']}" if e["note"] else ""
            lines.append(f"  {label}, {e['estimate']} {e['gaits']}: {value}{without}{note}")
        return lines


#: A run "stalled" when its reached speed is below this share of its cell's median run.
STALLED_SHARE = 0.5


def stalled_runs(runs: pd.DataFrame, share: float = STALLED_SHARE) -> pd.DataFrame:
    """The rows of ``runs`` (a :func:`run_table`) whose reached speed is below ``share`` of
    the median run of their (gait, target speed) cell, with that median as ``cell_median``:
    seeds that did not learn to run. The plan keeps them in every fit; this names them, and
    ``estimates_table(runs.drop(stalled_runs(runs).index))`` shows how much they move the
    estimates (a reading aid, not part of the plan)."""
    share = finite_number("share", share, above=0, below=1)
    if runs.empty:
        return runs.assign(cell_median=pd.Series(dtype=float))
    median = runs.groupby(["gait", "target_speed"])["reached_speed"].transform("median")
    low = (median > 0) & (runs["reached_speed"] < share * median)
    return runs[low].assign(cell_median=median[low])


def analyse_energy_speed(
    history: pd.DataFrame,
    configs: Sequence[RunConfig] | None = None,
    hip_height: float | None = None,
    n_boot: int = N_BOOT,
    seed: int = 0,
    level: float = 0.95,
) -> EnergySpeed:
    """:func:`run_table`, :func:`cell_table` and :func:`estimates_table` of ``history`` (a
    :func:`quadlab.runs.results.load_history` table). ``configs`` (the experiment's
    configurations, finished or not) give each run's mass and the grid of cells, so that
    empty cells are listed; without them the default model's mass is used."""
    h = _hip_height(hip_height)
    masses = run_masses(configs) if configs is not None else None
    runs = run_table(history, mass=masses, hip_height=h)
    grid = list(dict.fromkeys((c.gait, float(c.target_speed)) for c in configs)) if configs is not None else None
    cells = cell_table(runs, grid, level)
    gaits = list(dict.fromkeys([*GAITS, *[str(g) for g in runs["gait"]]]))
    if configs is not None:
        gaits = [g for g in gaits if g in {c.gait for c in configs} or g in set(runs["gait"])]
    estimates = estimates_table(runs, h, n_boot=n_boot, level=level, seed=seed, gaits=gaits)
    return EnergySpeed(runs, cells, estimates, h, len(configs) if configs is not None else None, level)


# --------------------------------------------------------------------------- figure


def plot_energy_speed(result: EnergySpeed, title: str | None = None) -> Figure:
    """Cost of transport (top) and energy index per metre (bottom) against the reached
    speed, one colour per gait: each run as a dot, each (gait, target speed) cell's mean with
    its 95 % t interval in both directions, the fitted quadratic over the gait's reached
    range, and its speed of minimum cost as a star (inside the range) or a triangle (at an
    edge) with the bootstrap interval as a horizontal bar. The top axis gives Froude numbers.
    A gait that cannot be fitted says so in the legend. Made without pyplot."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    runs, cells, est = result.runs, result.cells, result.estimates
    h = result.hip_height
    fig = Figure(figsize=(7.2, 8.6), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    gaits = [g for g in dict.fromkeys([*GAITS, *runs["gait"]]) if g in set(runs["gait"]) or g in set(est["gaits"])]
    legend: list[Any] = []
    for ax, measure in zip(axes, MEASURES):
        for gait in gaits:
            colour = GAIT_COLOURS.get(gait, "0.3")
            r = runs[(runs["gait"] == gait) & runs[measure].notna()]
            ax.plot(r["reached_speed"], r[measure], "o", ms=3.5, color=colour, alpha=0.45, mec="none")
            c = cells[(cells["gait"] == gait) & (cells["n_runs"] > 0)]
            if len(c):
                ax.errorbar(
                    c["reached_speed"],
                    c[measure],
                    xerr=_bar(c, "reached_speed"),
                    yerr=_bar(c, measure),
                    fmt="s",
                    ms=5,
                    color=colour,
                    mec="k",
                    mew=0.6,
                    capsize=2.5,
                    lw=1,
                )
                for x, y, target in zip(c["reached_speed"], c[measure], c["target_speed"]):
                    if np.isfinite(x) and np.isfinite(y):  # which target speed the mean belongs to
                        ax.annotate(
                            f"{target:g}", (x, y), xytext=(4, 3), textcoords="offset points", fontsize="small",
                            color=colour,
                        )  # fmt: skip
            row = est[(est["measure"] == measure) & (est["estimate"] == "speed of minimum") & (est["gaits"] == gait)]
            if row.empty or not np.isfinite(row["a"].iloc[0]):
                continue
            e = row.iloc[0]
            v = np.linspace(e["range_lo"], e["range_hi"], 100)
            ax.plot(v, np.polyval([e["a"], e["b"], e["c"]], v), "-", color=colour, lw=1.6)
            marker = "*" if e["where"] == INSIDE else "^" if e["where"] == UPPER_EDGE else "v"
            err = [[max(e["speed"] - e["speed_lo"], 0)], [max(e["speed_hi"] - e["speed"], 0)]]
            ax.errorbar(
                [e["speed"]], [e["cost"]], xerr=err, fmt=marker, ms=13 if marker == "*" else 9, color=colour,
                mec="k", mew=0.8, ecolor="k", elinewidth=1.4, capsize=5, capthick=1.4, zorder=5,
            )  # fmt: skip
        crossings = est[(est["measure"] == measure) & (est["estimate"] == "crossover") & np.isfinite(est["speed"])]
        for _, e in crossings.iterrows():  # a dotted line, its interval a grey band, named at the top
            ax.axvline(e["speed"], ls=":", color="0.25", lw=1.1, zorder=1)
            if np.isfinite(e["speed_lo"]):
                ax.axvspan(e["speed_lo"], e["speed_hi"], color="0.5", alpha=0.13, lw=0, zorder=0)
            ax.annotate(
                e["gaits"], (e["speed"], 1), xycoords=("data", "axes fraction"), xytext=(2, -3),
                textcoords="offset points", rotation=90, ha="left", va="top", fontsize="small", color="0.25",
            )  # fmt: skip
        ax.set_ylabel(MEASURES[measure])
        ax.grid(alpha=0.3)
    for gait in gaits:
        legend.append(Line2D([], [], color=GAIT_COLOURS.get(gait, "0.3"), lw=6, label=_gait_legend(gait, runs, est)))
    grey = "0.35"
    legend += [
        Line2D([], [], ls="", marker="o", ms=4, color=grey, alpha=0.6, label="one run (final 10 evaluations)"),
        Line2D(
            [],
            [],
            ls="-",
            marker="s",
            ms=5,
            color=grey,
            mec="k",
            label="mean of a target speed (its number, m/s) ± 95 % t",
        ),
        Line2D([], [], ls="-", color=grey, lw=1.6, label="least-squares quadratic through the runs"),
        Line2D([], [], ls="-", marker="*", ms=11, color=grey, mec="k", label="speed of minimum ± 95 % bootstrap"),
        Line2D([], [], ls="", marker="^", ms=8, color=grey, mec="k", label="cheapest at the edge of the range"),
        Line2D([], [], ls=":", color="0.25", label="two gaits' curves cross (grey: 95 % bootstrap)"),
    ]
    axes[-1].set_xlabel("reached speed v (m/s): mean forward speed of the final episodes")
    top = axes[0].secondary_xaxis(
        "top",
        functions=(
            lambda v: np.sign(v) * np.asarray(v) ** 2 / (G * h),
            lambda fr: np.sign(fr) * np.sqrt(np.abs(fr) * G * h),
        ),
    )
    top.set_xlabel(f"Froude number v² / (g h), h = {h:.3f} m (standing hip height)")
    fastest = np.nanmax([*runs["reached_speed"].to_numpy(dtype=float), 1.0])
    axes[0].set_xlim(0, 1.05 * fastest + 0.1)
    fig.legend(handles=legend, loc="outside lower center", ncols=2, fontsize="medium", frameon=False)
    total = f" of {result.n_total}" if result.n_total is not None else ""
    empty = int((cells["n_runs"] == 0).sum())
    default = f"Energy-speed curves ({len(runs)}{total} runs" + (
        f"; {empty} of {len(cells)} cells without a finished run)" if empty else ")"
    )
    fig.suptitle(title or default, fontsize="medium")
    if runs.empty:
        for ax in axes:
            ax.text(0.5, 0.5, "no finished runs", transform=ax.transAxes, ha="center", va="center", color="0.45")
    return fig


def _bar(frame: pd.DataFrame, name: str) -> np.ndarray:
    """Error-bar lengths (2 x n) from ``<name>_lo``/``<name>_hi``; 0 where there is no interval."""
    mean = frame[name].to_numpy(dtype=float)
    lo = np.nan_to_num(mean - frame[f"{name}_lo"].to_numpy(dtype=float), nan=0.0)
    hi = np.nan_to_num(frame[f"{name}_hi"].to_numpy(dtype=float) - mean, nan=0.0)
    return np.vstack([np.maximum(lo, 0), np.maximum(hi, 0)])


def _gait_legend(gait: str, runs: pd.DataFrame, est: pd.DataFrame) -> str:
    n = int((runs["gait"] == gait).sum())
    if n == 0:
        return f"{GAIT_LABELS.get(gait, gait)}: no finished run"
    speeds = int(runs.loc[runs["gait"] == gait, "target_speed"].nunique())
    label = (
        f"{GAIT_LABELS.get(gait, gait)} ({n} run{'s' if n != 1 else ''}, {speeds} speed{'s' if speeds != 1 else ''})"
    )
    row = est[(est["estimate"] == "speed of minimum") & (est["gaits"] == gait)]
    if len(row) and (row["where"] == NOT_ESTIMATED).all():
        label += f": no curve (needs {MIN_SPEEDS_FOR_FIT} speeds)"
    return label


# --------------------------------------------------------------------------- files


def write_tables(result: EnergySpeed, out_dir: str | Path, name: str = "energy_speed") -> list[Path]:
    """Write ``<name>_runs.csv``, ``<name>_cells.csv`` and ``<name>_estimates.csv`` into
    ``out_dir`` (each atomically; the folder is made if needed) and return their paths.
    ``quadlab figures energy-speed`` writes them beside ``<name>.png``."""
    from quadlab.util.io import atomic_write_text

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for suffix, table in (("runs", result.runs), ("cells", result.cells), ("estimates", result.estimates)):
        path = out / f"{name}_{suffix}.csv"
        atomic_write_text(path, table.to_csv(index=False, float_format="%.6g"))
        paths.append(path)
    return paths


__all__ = [
    "CELL_COLUMNS",
    "ESTIMATE_COLUMNS",
    "FINAL_EVALUATIONS",
    "GAITS",
    "GAIT_COLOURS",
    "GAIT_LABELS",
    "INSIDE",
    "LOWER_EDGE",
    "MEASURES",
    "MIN_SPEEDS_FOR_FIT",
    "NONE_IN_RANGE",
    "NOT_ESTIMATED",
    "N_BOOT",
    "RUN_COLUMNS",
    "STALLED_SHARE",
    "UPPER_EDGE",
    "EnergySpeed",
    "analyse_energy_speed",
    "cell_table",
    "curve_crossings",
    "curve_minimum",
    "estimates_table",
    "fit_quadratic",
    "froude",
    "plot_energy_speed",
    "run_masses",
    "run_table",
    "stalled_runs",
    "t_interval",
    "write_tables",
]
