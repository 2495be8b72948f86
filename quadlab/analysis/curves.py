"""Learning curves of a set of runs: per-run curves, bands across seeds, final values,
convergence (steps to a fraction of the final value, area under the curve) and late change.

Every function takes the tidy history of :func:`quadlab.runs.results.load_history` (one row
per evaluation episode: ``run_id``, ``condition``, ``seed``, ``timesteps``, ``episode`` and one
column per metric) and returns a pandas DataFrame or a number.

The ``condition`` label is short and leaves settings out (the learner, its settings); the
history's ``condition_key`` column holds each run's exact condition. Every function that pools
runs by condition first calls :func:`check_pooling`, which refuses (one line, naming the
setting) to pool runs whose settings differ in anything but the seed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from quadlab.analysis.statistics import bootstrap_ci, t_interval
from quadlab.runs.config import condition_differences
from quadlab.util.validate import finite_number, integer

#: Centred rolling window (in evaluations) that smooths a curve before steps-to-fraction.
SMOOTH_EVALUATIONS = 5
#: Columns that name a run in every table.
RUN_COLUMNS = ("run_id", "condition", "seed")
_RUN_COLUMNS = RUN_COLUMNS
#: The history's column of each run's exact condition (:attr:`~quadlab.runs.config.RunConfig.condition_key`).
CONDITION_KEY = "condition_key"

# --------------------------------------------------------------------------- pooling


def check_pooling(history: pd.DataFrame, by: str | Sequence[str] = "condition", ignore: Sequence[str] = ()) -> None:
    """Refuse to pool runs that differ in more than the seed: within each group of ``by``
    (default: the condition label), every run must have one condition key, settings in
    ``ignore`` aside (e.g. the target speed along an energy-speed curve).

    Raises a one-line ``ValueError`` naming the group, the settings that differ and two runs.
    A history without a ``condition_key`` column (one made by hand) is not checked."""
    if not isinstance(history, pd.DataFrame):
        raise ValueError(f"history must be a pandas DataFrame (load_history), got {type(history).__name__}")
    cols = [by] if isinstance(by, str) else list(by)
    if history.empty or CONDITION_KEY not in history.columns or "run_id" not in history.columns:
        return
    if any(c not in history.columns for c in cols):
        return
    runs = history.drop_duplicates("run_id")[["run_id", *cols, CONDITION_KEY]]
    if ignore:
        cache: dict[str, str] = {}
        runs = runs.assign(**{CONDITION_KEY: [_without(k, ignore, cache) for k in runs[CONDITION_KEY]]})
    counts = runs.groupby(cols, sort=False, dropna=False)[CONDITION_KEY].nunique()
    if not (counts > 1).any():
        return
    group = counts[counts > 1].index[0]
    values = group if isinstance(group, tuple) else (group,)
    mask = np.logical_and.reduce([(runs[c] == v).to_numpy() for c, v in zip(cols, values)])
    members = runs[mask]
    a = members.iloc[0]
    b = members[members[CONDITION_KEY] != a[CONDITION_KEY]].iloc[0]
    diffs = condition_differences(a[CONDITION_KEY], b[CONDITION_KEY])
    name, va, vb = diffs[0]
    names = ", ".join(d[0] for d in diffs)
    label = " and ".join(f"{c} {v!r}" for c, v in zip(cols, values))
    raise ValueError(
        f"{label} would pool runs whose settings differ in {names} ({name} is {va!r} in run {a['run_id']} and "
        f"{vb!r} in run {b['run_id']}); analyse such runs apart (one learner, one setting per table)"
    )


def _without(key: str, ignore: Sequence[str], cache: dict[str, str]) -> str:
    if key not in cache:
        settings = {k: v for k, v in json.loads(key).items() if k not in ignore}
        cache[key] = json.dumps(settings, sort_keys=True, separators=(",", ":"))
    return cache[key]


# --------------------------------------------------------------------------- curves


def _check_metric(history: pd.DataFrame, metric: str) -> None:
    if not isinstance(history, pd.DataFrame):
        raise ValueError(f"history must be a pandas DataFrame (load_history), got {type(history).__name__}")
    if metric not in history.columns:
        ignored = {"run_id", "condition", "gait", "springs", CONDITION_KEY}
        numeric = [c for c in history.columns if c not in ignored]
        raise ValueError(f"history has no column {metric!r}; metrics: {numeric}")


def per_run_curves(history: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Each run's learning curve: ``metric`` averaged over the evaluation episodes of every
    evaluation. Columns ``run_id, condition, seed, timesteps, value``, sorted by run and step.
    NaN episodes (e.g. a cost of transport of a run that did not move) are left out of the mean.
    """
    _check_metric(history, metric)
    cols = [c for c in _RUN_COLUMNS if c in history.columns]
    if history.empty:
        return pd.DataFrame(columns=[*cols, "timesteps", "value"])
    curves = history.groupby([*cols, "timesteps"], sort=True, dropna=False)[metric].mean().rename("value").reset_index()
    return curves.sort_values(["run_id", "timesteps"], ignore_index=True)


def time_to_reach(history: pd.DataFrame, threshold: float = 100.0, metric: str = "distance") -> pd.DataFrame:
    """Per run, the first evaluation whose mean ``metric`` (over its episodes) reaches
    ``threshold``: columns ``run_id, condition, seed, timesteps, wall_time`` (NaN for a run
    that never gets there). ``wall_time`` is the run's own clock at that evaluation (training
    and evaluation so far, as the history records it)."""
    _check_metric(history, metric)
    threshold = finite_number("threshold", threshold)
    cols = [c for c in _RUN_COLUMNS if c in history.columns]
    out = []
    for key, run in history.groupby(cols, sort=True, dropna=False):
        evals = run.groupby("timesteps", sort=True).agg(value=(metric, "mean"), wall_time=("wall_time", "max"))
        hit = evals[evals["value"] >= threshold]
        row = dict(zip(cols, key if isinstance(key, tuple) else (key,)))
        row["timesteps"] = float(hit.index[0]) if len(hit) else math.nan
        row["wall_time"] = float(hit["wall_time"].iloc[0]) if len(hit) else math.nan
        out.append(row)
    return pd.DataFrame(out, columns=[*cols, "timesteps", "wall_time"])


def learning_curves(history: pd.DataFrame, metric: str, by: str = "condition") -> pd.DataFrame:
    """Mean and spread across seeds of the per-run curves.

    Returns columns ``[by, timesteps, mean, std, lo, hi, n_seeds]``: ``std`` is the sample
    standard deviation across runs (0 when only one run has that evaluation), ``lo``/``hi``
    are ``mean -+ std`` and ``n_seeds`` the number of runs averaged at that step.
    """
    columns = [by, "timesteps", "mean", "std", "lo", "hi", "n_seeds"]
    check_pooling(history, by)
    curves = per_run_curves(history, metric)
    if by not in curves.columns and by in history.columns:
        curves = curves.merge(history[["run_id", by]].drop_duplicates(), on="run_id")
    if curves.empty:
        return pd.DataFrame(columns=columns)
    grouped = curves.dropna(subset=["value"]).groupby([by, "timesteps"])["value"]
    out = grouped.agg(mean="mean", std="std", n_seeds="count").reset_index()
    out["std"] = out["std"].fillna(0.0)
    out["lo"] = out["mean"] - out["std"]
    out["hi"] = out["mean"] + out["std"]
    out["n_seeds"] = out["n_seeds"].astype(int)
    return out[columns]


def _last_steps(history: pd.DataFrame, window: int) -> pd.DataFrame:
    """The rows of each run's last ``window`` evaluations (all of them if it has fewer)."""
    integer("window", window)
    rank = history.groupby("run_id")["timesteps"].rank(method="dense", ascending=False)
    return history[rank <= window]


def final_values(history: pd.DataFrame, metric: str, window: int = 10) -> pd.DataFrame:
    """``metric`` of every evaluation episode in each run's last ``window`` evaluations.

    Episode-level rows (columns ``run_id, condition, seed, timesteps, episode, value``) so that
    :func:`~quadlab.analysis.statistics.hierarchical_bootstrap_diff` can resample seeds and then episodes within seeds.
    NaN values are dropped.
    """
    _check_metric(history, metric)
    cols = [c for c in (*_RUN_COLUMNS, "timesteps", "episode") if c in history.columns]
    if history.empty:
        return pd.DataFrame(columns=[*cols, "value"])
    last = _last_steps(history, window)
    out = last[cols].copy()
    out["value"] = last[metric].to_numpy(dtype=float)
    return out.dropna(subset=["value"]).sort_values(["run_id", "timesteps", "episode"], ignore_index=True)


# --------------------------------------------------------------------------- convergence


def steps_to_fraction(
    timesteps: Sequence[float],
    values: Sequence[float],
    final: float,
    fraction: float = 0.9,
    smooth: int = SMOOTH_EVALUATIONS,
) -> float:
    """First timestep at which the curve, smoothed by a centred rolling mean of ``smooth``
    evaluations, has covered ``fraction`` of the way to ``final``.

    For a rising curve with ``final > 0`` the target is ``fraction * final`` (the way from 0).
    Otherwise (``final <= 0``, or a falling curve such as an energy) the way is measured from
    the first evaluation ``start``: the target is ``start + fraction * (final - start)``,
    approached from the side the curve comes from. NaN if the smoothed curve never gets there
    or the curve is empty; the first timestep if it starts there.
    """
    t = np.asarray(timesteps, dtype=float)
    v = np.asarray(values, dtype=float)
    if t.size == 0 or not math.isfinite(final):
        return math.nan
    smoothed = pd.Series(v).rolling(smooth, center=True, min_periods=1).mean().to_numpy()
    start = float(v[0])
    rising = final >= start
    threshold = fraction * final if (final > 0 and rising) else start + fraction * (final - start)
    reached = smoothed >= threshold if rising else smoothed <= threshold
    hits = np.flatnonzero(reached)
    return float(t[hits[0]]) if hits.size else math.nan


def convergence(
    history: pd.DataFrame, metric: str = "distance", fraction: float = 0.9, window: int = 10
) -> pd.DataFrame:
    """Per run: ``final`` (mean of the curve's last ``window`` evaluations),
    ``steps_to_fraction`` (see :func:`steps_to_fraction`; smaller is faster) and ``auc`` (the
    mean of the per-run curve over all its evaluations: the area under the learning curve
    divided by the training length, for evenly spaced evaluations; larger is faster for a
    rising metric). Also ``start`` (first evaluation) and ``n_evaluations``.
    """
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction must be in (0, 1], got {fraction!r}")
    columns = [*_RUN_COLUMNS, "n_evaluations", "start", "final", "steps_to_fraction", "auc"]
    curves = per_run_curves(history, metric)
    rows = []
    for run_id, c in curves.groupby("run_id", sort=True):
        c = c.dropna(subset=["value"])
        if c.empty:
            continue
        final = float(c["value"].iloc[-window:].mean())
        rows.append(
            {
                "run_id": run_id,
                "condition": c["condition"].iloc[0],
                "seed": c["seed"].iloc[0],
                "n_evaluations": len(c),
                "start": float(c["value"].iloc[0]),
                "final": final,
                "steps_to_fraction": steps_to_fraction(c["timesteps"], c["value"], final, fraction),
                "auc": float(c["value"].mean()),
            }
        )
    return pd.DataFrame(rows, columns=columns)


def convergence_summary(
    history: pd.DataFrame,
    metric: str = "distance",
    fraction: float = 0.9,
    window: int = 10,
    n_boot: int = 10_000,
    level: float = 0.95,
    seed: int = 0,
    interval: str = "bootstrap",
) -> pd.DataFrame:
    """Per condition: the mean across seeds of ``final``, ``steps_to_fraction`` and ``auc``
    with a CI over seeds (columns ``<name>``, ``<name>_lo``, ``<name>_hi``), and ``n_seeds``.
    ``interval`` is ``"bootstrap"`` (percentile bootstrap over seeds, ``n_boot`` replicates)
    or ``"t"`` (Student's t over the runs' values, as the analysis plan computes intervals over
    runs; :func:`quadlab.analysis.statistics.t_interval`). Runs that never reached the
    fraction are left out of its mean (``n_reached`` counts those that did)."""
    if interval not in ("bootstrap", "t"):
        raise ValueError(f"interval must be 'bootstrap' or 't', got {interval!r}")
    check_pooling(history)
    per_run = convergence(history, metric, fraction, window)
    rows = []
    for condition, g in per_run.groupby("condition", sort=True):
        row: dict[str, Any] = {
            "condition": condition,
            "n_seeds": len(g),
            "n_reached": int(g["steps_to_fraction"].notna().sum()),
        }
        for name in ("final", "steps_to_fraction", "auc"):
            if interval == "t":
                est, lo, hi = t_interval(g[name].to_numpy(), level=level)
            else:
                est, lo, hi = bootstrap_ci(g[name].to_numpy(), n_boot=n_boot, level=level, seed=seed)
            row.update({name: est, f"{name}_lo": lo, f"{name}_hi": hi})
        rows.append(row)
    names = [f"{n}{s}" for n in ("final", "steps_to_fraction", "auc") for s in ("", "_lo", "_hi")]
    return pd.DataFrame(rows, columns=["condition", "n_seeds", "n_reached", *names])


def late_change(
    history: pd.DataFrame, metric: str = "distance", steps: int = 100_000, window: int = 10
) -> pd.DataFrame:
    """Is a run still improving? Per run, ``earlier`` is the mean of its curve over the last
    ``window`` evaluations at least ``steps`` before its final evaluation, ``final`` the mean of
    its last ``window`` evaluations, and ``change`` the relative change ``final / earlier - 1``.

    Columns ``run_id, condition, seed, earlier, final, change``. A run shorter than ``steps``
    has NaN ``earlier`` and ``change``. A curve that has levelled off has a ``change`` near 0.
    """
    integer("steps", steps, minimum=1)
    integer("window", window, minimum=1)
    columns = [*_RUN_COLUMNS, "earlier", "final", "change"]
    rows = []
    for run_id, c in per_run_curves(history, metric).groupby("run_id", sort=True):
        c = c.dropna(subset=["value"])
        if c.empty:
            continue
        before = c[c["timesteps"] <= c["timesteps"].iloc[-1] - steps]
        earlier = float(before["value"].iloc[-window:].mean()) if len(before) else math.nan
        final = float(c["value"].iloc[-window:].mean())
        change = final / earlier - 1 if earlier else math.nan
        rows.append(
            {
                "run_id": run_id,
                "condition": c["condition"].iloc[0],
                "seed": c["seed"].iloc[0],
                "earlier": earlier,
                "final": final,
                "change": change,
            }
        )
    return pd.DataFrame(rows, columns=columns)


#: Columns of :func:`energy_during_learning`, after the run columns ``condition, seed``.
ENERGY_DURING_LEARNING_COLUMNS = (
    "peak_at",
    "peak",
    "final",
    "fall",
    "moving_at",
    "early_distance",
    "early_energy_index",
    "early_energy_share",
)


def energy_during_learning(
    history: pd.DataFrame,
    energy_weight: float,
    early: tuple[int, int] = (20_000, 100_000),
    moving: float = 50.0,
    smooth: int = 10,
    window: int = 10,
) -> pd.DataFrame:
    """Does a run's energy index peak early, then fall (the paper's reading of paper Fig. 2)?

    Per run, from its curves (episodes averaged per evaluation, then smoothed over a centred
    window of ``smooth`` evaluations): ``peak_at``, the step at which the smoothed energy
    index is largest, and ``peak``, its value there; ``final``, the mean of the last
    ``window`` evaluations; ``fall``, the share of the peak lost by the end (``1 - final /
    peak``); ``moving_at``, the first step at which the smoothed distance exceeds ``moving``
    metres (NaN if it never does). Over the steps in ``early`` (inclusive):
    ``early_distance``, the mean distance per episode, ``early_energy_index``, the mean
    index, and ``early_energy_share``, the share of the
    (negative) return that the energy term ``energy_weight * index`` makes up.

    One row per run, columns ``condition, seed`` and :data:`ENERGY_DURING_LEARNING_COLUMNS`;
    an empty history gives an empty table with those columns.
    """
    finite_number("energy_weight", energy_weight, minimum=0.0)
    integer("smooth", smooth, minimum=1)
    integer("window", window, minimum=1)
    finite_number("moving", moving)
    start, stop = early
    if not start < stop:
        raise ValueError(f"early must be (start, stop) with start < stop, got {early!r}")
    for metric in ("distance", "energy_index", "return"):
        _check_metric(history, metric)
    check_pooling(history)
    evaluations = history.groupby(["condition", "seed", "timesteps"])[["distance", "energy_index", "return"]].mean()
    rows = []
    for (condition, seed), run in evaluations.groupby(level=["condition", "seed"], sort=True):
        run = run.droplevel(["condition", "seed"])
        smoothed = run.rolling(smooth, min_periods=1, center=True).mean()
        peak = float(smoothed["energy_index"].max())
        final = float(run["energy_index"].iloc[-window:].mean())
        stretch = run.loc[start:stop]
        early_return = float(stretch["return"].mean())
        early_index = float(stretch["energy_index"].mean())
        moved = smoothed.index[(smoothed["distance"] > moving).to_numpy()]
        rows.append(
            {
                "condition": condition,
                "seed": seed,
                "peak_at": int(smoothed["energy_index"].idxmax()),
                "peak": peak,
                "final": final,
                "fall": 1 - final / peak if peak else math.nan,
                "moving_at": float(moved.min()) if len(moved) else math.nan,
                "early_distance": float(stretch["distance"].mean()),
                "early_energy_index": early_index,
                "early_energy_share": energy_weight * early_index / -early_return if early_return < 0 else math.nan,
            }
        )
    return pd.DataFrame(rows, columns=["condition", "seed", *ENERGY_DURING_LEARNING_COLUMNS])
