"""Statistics of the learning curves and the paper's claims, with honest uncertainty.

Every function takes the tidy history of :func:`quadlab.results.load_history` (one row per
evaluation episode: ``run_id``, ``condition``, ``seed``, ``timesteps``, ``episode`` and one
column per metric) and returns a pandas DataFrame or a tuple of numbers.

=============================  ===========================================================
function                       what it gives
=============================  ===========================================================
:func:`per_run_curves`         each run's curve: the mean over its evaluation episodes
:func:`learning_curves`        mean, std and band (mean +- std) across seeds per condition
:func:`final_values`           episode-level rows of each run's last ``window`` evaluations
:func:`convergence`            per run: final value, steps to 90 % of it, and the AUC
:func:`convergence_summary`    per condition: those three with 95 % bootstrap CIs over seeds
:func:`late_change`            per run: how much the curve still changed over its last steps
:func:`bootstrap_ci`           percentile bootstrap of one sample
:func:`bootstrap_diff`         percentile bootstrap of a difference of two samples
:func:`hierarchical_bootstrap` seeds, then episodes within seeds, resampled
:func:`claims_table`           one row per claim of the paper, with a verdict
:func:`gait_table`             gait labels, duty factors and lags of each run's final policy
=============================  ===========================================================

Seeds are the experimental units: three seeds per condition give a wide confidence
interval, and the claims table says "not resolved with 3 seeds" rather than pretend. Even
so, a percentile bootstrap of so few values is too narrow: for normal data its nominal 95 %
interval covers the true mean about 75 % of the time with 3 values, and a difference of two
groups of 3 only about 80 % of the time (two simulations gave 78-84 %; about 92 % with 10
values each). Read a "confirmed" or
"contradicted" from 3 seeds as strong evidence only when the interval is far from the null.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from quadlab.validate import finite_number, integer

if TYPE_CHECKING:
    from quadlab.rollout import Rollout
    from quadlab.training import RunConfig

#: Centred rolling window (in evaluations) that smooths a curve before steps-to-fraction.
SMOOTH_EVALUATIONS = 5
#: Gait labels that count as one clean, left-right symmetric gait.
CLEAN_SYMMETRIC_GAITS: frozenset[str] = frozenset({"bound", "pronk", "trot-like"})
#: The intended gait labels of each gait specification (a copy of the left torques in a
#: planar body is kinematically a bound, or a pronk if fore and hind legs move together).
INTENDED_GAITS: dict[str, frozenset[str]] = {
    "gallop": frozenset({"bound", "pronk"}),
    "trot": frozenset({"trot-like"}),
}
#: Verdicts besides "not resolved with N seeds".
CONFIRMED, CONTRADICTED, NO_DATA = "confirmed", "contradicted", "no data"

_RUN_COLUMNS = ("run_id", "condition", "seed")
_BOOT_CHUNK = 1000  # bootstrap replicates drawn at a time (bounds the memory)


# --------------------------------------------------------------------------- curves


def _check_metric(history: pd.DataFrame, metric: str) -> None:
    if metric not in history.columns:
        numeric = [c for c in history.columns if c not in {"run_id", "condition", "gait", "springs"}]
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
    curves = (history.groupby([*cols, "timesteps"], sort=True, dropna=False)[metric]
              .mean().rename("value").reset_index())
    return curves.sort_values(["run_id", "timesteps"], ignore_index=True)


def learning_curves(history: pd.DataFrame, metric: str, by: str = "condition") -> pd.DataFrame:
    """Mean and spread across seeds of the per-run curves.

    Returns columns ``[by, timesteps, mean, std, lo, hi, n_seeds]``: ``std`` is the sample
    standard deviation across runs (0 when only one run has that evaluation), ``lo``/``hi``
    are ``mean -+ std`` and ``n_seeds`` the number of runs averaged at that step.
    """
    columns = [by, "timesteps", "mean", "std", "lo", "hi", "n_seeds"]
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
    :func:`hierarchical_bootstrap_diff` can resample seeds and then episodes within seeds.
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


def steps_to_fraction(timesteps: Sequence[float], values: Sequence[float], final: float,
                      fraction: float = 0.9, smooth: int = SMOOTH_EVALUATIONS) -> float:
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


def convergence(history: pd.DataFrame, metric: str = "distance", fraction: float = 0.9,
                window: int = 10) -> pd.DataFrame:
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
        rows.append({
            "run_id": run_id, "condition": c["condition"].iloc[0], "seed": c["seed"].iloc[0],
            "n_evaluations": len(c), "start": float(c["value"].iloc[0]), "final": final,
            "steps_to_fraction": steps_to_fraction(c["timesteps"], c["value"], final, fraction),
            "auc": float(c["value"].mean()),
        })
    return pd.DataFrame(rows, columns=columns)


def convergence_summary(history: pd.DataFrame, metric: str = "distance", fraction: float = 0.9,
                        window: int = 10, n_boot: int = 10_000, level: float = 0.95,
                        seed: int = 0) -> pd.DataFrame:
    """Per condition: the mean across seeds of ``final``, ``steps_to_fraction`` and ``auc``
    with a percentile-bootstrap CI over seeds (columns ``<name>``, ``<name>_lo``,
    ``<name>_hi``), and ``n_seeds``. Runs that never reached the fraction are left out of
    its mean (``n_reached`` counts those that did)."""
    per_run = convergence(history, metric, fraction, window)
    rows = []
    for condition, g in per_run.groupby("condition", sort=True):
        row: dict[str, Any] = {"condition": condition, "n_seeds": len(g),
                               "n_reached": int(g["steps_to_fraction"].notna().sum())}
        for name in ("final", "steps_to_fraction", "auc"):
            est, lo, hi = bootstrap_ci(g[name].to_numpy(), n_boot=n_boot, level=level, seed=seed)
            row.update({name: est, f"{name}_lo": lo, f"{name}_hi": hi})
        rows.append(row)
    names = [f"{n}{s}" for n in ("final", "steps_to_fraction", "auc") for s in ("", "_lo", "_hi")]
    return pd.DataFrame(rows, columns=["condition", "n_seeds", "n_reached", *names])


def late_change(history: pd.DataFrame, metric: str = "distance", steps: int = 100_000,
                window: int = 10) -> pd.DataFrame:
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
        rows.append({"run_id": run_id, "condition": c["condition"].iloc[0],
                     "seed": c["seed"].iloc[0], "earlier": earlier, "final": final,
                     "change": change})
    return pd.DataFrame(rows, columns=columns)


# --------------------------------------------------------------------------- bootstrap


def _check_boot(n_boot: int, level: float) -> None:
    integer("n_boot", n_boot)
    finite_number("level", level, above=0, below=1)


def _percentiles(replicates: np.ndarray, level: float) -> tuple[float, float]:
    alpha = (1 - level) / 2
    lo, hi = np.quantile(replicates, [alpha, 1 - alpha])
    return float(lo), float(hi)


def _clean(values: Iterable[float]) -> np.ndarray:
    v = np.asarray(list(values) if not isinstance(values, np.ndarray) else values, dtype=float).ravel()
    return v[np.isfinite(v)]


def _resampled_statistic(v: np.ndarray, statistic: Callable, n_boot: int,
                         rng: np.random.Generator) -> np.ndarray:
    idx = rng.integers(0, v.size, size=(n_boot, v.size))
    try:  # numpy reductions take axis=; anything else is applied replicate by replicate
        reps = np.asarray(statistic(v[idx], axis=1), dtype=float)
        if reps.shape == (n_boot,):
            return reps
    except TypeError:
        pass
    return np.array([statistic(v[i]) for i in idx], dtype=float)


def bootstrap_ci(values: Iterable[float], statistic: Callable = np.mean, n_boot: int = 10_000,
                 level: float = 0.95, seed: int = 0) -> tuple[float, float, float]:
    """``(estimate, lo, hi)``: ``statistic`` of ``values`` and its percentile-bootstrap
    confidence interval at ``level``. Non-finite values are dropped; no values give NaNs and
    one value gives a zero-width interval."""
    _check_boot(n_boot, level)
    v = _clean(values)
    if v.size == 0:
        return math.nan, math.nan, math.nan
    estimate = float(statistic(v))
    reps = _resampled_statistic(v, statistic, n_boot, np.random.default_rng(seed))
    return (estimate, *_percentiles(reps, level))


def bootstrap_diff(a: Iterable[float], b: Iterable[float], n_boot: int = 10_000, level: float = 0.95,
                   seed: int = 0) -> tuple[float, float, float]:
    """``(estimate, lo, hi)`` of ``mean(a) - mean(b)`` for two independent samples (e.g. one
    value per seed), each resampled with replacement on its own. NaNs if either is empty."""
    _check_boot(n_boot, level)
    va, vb = _clean(a), _clean(b)
    if va.size == 0 or vb.size == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    reps = (_resampled_statistic(va, np.mean, n_boot, rng) - _resampled_statistic(vb, np.mean, n_boot, rng))
    return (float(va.mean() - vb.mean()), *_percentiles(reps, level))


def _runs_matrix(frame: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """Values padded into a (runs, max episodes) matrix, and each run's episode count."""
    missing = {"run_id", "value"} - set(frame.columns)
    if missing:
        raise ValueError(f"expected columns run_id, episode, value; missing {sorted(missing)}")
    f = frame[np.isfinite(frame["value"].to_numpy(dtype=float))]
    groups = [g.to_numpy(dtype=float) for _, g in f.groupby("run_id", sort=True)["value"]]
    counts = np.array([len(g) for g in groups], dtype=int)
    matrix = np.full((len(groups), counts.max() if len(groups) else 0), np.nan)
    for i, g in enumerate(groups):
        matrix[i, : len(g)] = g
    return matrix, counts


def _hierarchical_replicates(matrix: np.ndarray, counts: np.ndarray, n_boot: int,
                             rng: np.random.Generator) -> np.ndarray:
    """Bootstrap means: draw runs with replacement, then episodes within each drawn run; the
    replicate is the mean of the drawn runs' episode means (every seed weighs the same)."""
    k, width = matrix.shape
    reps = np.empty(n_boot)
    for start in range(0, n_boot, _BOOT_CHUNK):
        m = min(_BOOT_CHUNK, n_boot - start)
        runs = rng.integers(0, k, size=(m, k))                                  # (m, k)
        n = counts[runs]                                                       # (m, k)
        episodes = np.floor(rng.random((m, k, width)) * n[..., None]).astype(int)
        draws = matrix[runs[..., None], episodes]                              # (m, k, width)
        used = np.arange(width)[None, None, :] < n[..., None]
        run_means = np.where(used, draws, 0.0).sum(axis=2) / n
        reps[start:start + m] = run_means.mean(axis=1)
    return reps


def hierarchical_bootstrap(a: pd.DataFrame, n_boot: int = 10_000, level: float = 0.95,
                           seed: int = 0) -> tuple[float, float, float]:
    """``(estimate, lo, hi)`` of the mean of ``a`` (columns ``run_id, episode, value``): the
    mean of the per-run means, with a two-level bootstrap (runs, then episodes in runs)."""
    _check_boot(n_boot, level)
    matrix, counts = _runs_matrix(a)
    if counts.size == 0:
        return math.nan, math.nan, math.nan
    estimate = float(np.mean(np.nansum(matrix, axis=1) / counts))
    reps = _hierarchical_replicates(matrix, counts, n_boot, np.random.default_rng(seed))
    return (estimate, *_percentiles(reps, level))


def hierarchical_bootstrap_diff(a: pd.DataFrame, b: pd.DataFrame, n_boot: int = 10_000,
                                seed: int = 0, level: float = 0.95) -> tuple[float, float, float]:
    """``(estimate, lo, hi)`` of ``mean(a) - mean(b)``, where ``a`` and ``b`` have columns
    ``run_id, episode, value`` (e.g. from :func:`final_values`).

    Each group's mean is the mean of its per-run means. Each replicate resamples the runs
    (seeds) of each group with replacement, then the episode rows within every drawn run,
    so both the seed-to-seed and the episode-to-episode spread enter the interval. NaNs if
    either group is empty.
    """
    _check_boot(n_boot, level)
    ma, ca = _runs_matrix(a)
    mb, cb = _runs_matrix(b)
    if ca.size == 0 or cb.size == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    estimate = float(np.mean(np.nansum(ma, axis=1) / ca) - np.mean(np.nansum(mb, axis=1) / cb))
    reps = _hierarchical_replicates(ma, ca, n_boot, rng) - _hierarchical_replicates(mb, cb, n_boot, rng)
    return (estimate, *_percentiles(reps, level))


def bootstrap_coverage(n_values: int, groups: int = 1, trials: int = 2000, n_boot: int = 2000,
                       level: float = 0.95, seed: int = 0) -> float:
    """Fraction of ``trials`` in which the percentile-bootstrap CI at ``level`` of the mean
    of ``n_values`` standard normal values (``groups=1``), or of the difference of the means
    of two such samples (``groups=2``), contains the true value 0.

    A method with honest intervals would give ``level``; with a handful of values the
    percentile bootstrap gives intervals that are too narrow.
    """
    integer("n_values", n_values, minimum=2)
    if groups not in (1, 2):
        raise ValueError(f"groups must be 1 or 2, got {groups!r}")
    integer("trials", trials)
    _check_boot(n_boot, level)
    rng = np.random.default_rng(seed)
    alpha = (1 - level) / 2
    hits, chunk = 0, 100

    def boot_means(x: np.ndarray) -> np.ndarray:  # x: (m, n) -> (m, n_boot)
        m = x.shape[0]
        idx = rng.integers(0, n_values, size=(m, n_boot, n_values))
        return x[np.arange(m)[:, None, None], idx].mean(axis=2)

    for start in range(0, trials, chunk):
        m = min(chunk, trials - start)
        reps = boot_means(rng.standard_normal((m, n_values)))
        if groups == 2:
            reps = reps - boot_means(rng.standard_normal((m, n_values)))
        lo, hi = np.quantile(reps, [alpha, 1 - alpha], axis=1)
        hits += int(np.sum((lo <= 0.0) & (hi >= 0.0)))
    return hits / trials


# --------------------------------------------------------------------------- claims


#: Seeds per group a verdict needs: the paper's design. Fewer give intervals that hold little or
#: none of the seed-to-seed spread (chapter 6 measures how often even three miss).
MIN_SEEDS_FOR_VERDICT = 3


def verdict(lo: float, hi: float, expected_sign: int, n_seeds: int, null: float = 0.0,
            min_seeds: int = MIN_SEEDS_FOR_VERDICT) -> str:
    """"confirmed" if the CI ``[lo, hi]`` lies beyond ``null`` on the expected side,
    "contradicted" if it lies beyond it on the other side, else "not resolved with N seeds";
    also "not resolved with N seeds" whatever the CI while ``n_seeds < min_seeds`` (a partial
    sweep), and "no data" without a number."""
    if n_seeds == 0 or not (math.isfinite(lo) and math.isfinite(hi)):
        return NO_DATA
    unresolved = f"not resolved with {n_seeds} seed{'s' if n_seeds != 1 else ''}"
    if n_seeds < max(min_seeds, 2):  # one seed holds no seed-to-seed spread at all
        return unresolved
    lo_s, hi_s = sorted((expected_sign * (lo - null), expected_sign * (hi - null)))
    if lo_s > 0:
        return CONFIRMED
    if hi_s < 0:
        return CONTRADICTED
    return unresolved


def _claim_row(claim: str, experiment: str, metric: str, statistic: str, comparison: str,
               expected_sign: int, est: tuple[float, float, float], n_a: int, n_b: int,
               null: float = 0.0) -> dict[str, Any]:
    effect, lo, hi = est  # the verdict is added by claims_table, which knows min_seeds
    return {"claim": claim, "experiment": experiment, "metric": metric, "statistic": statistic,
            "comparison": comparison, "expected_sign": expected_sign, "null": null,
            "effect": effect, "ci_lo": lo, "ci_hi": hi, "n_runs_a": n_a, "n_runs_b": n_b}


def _short(condition: str) -> str:
    """'gallop-v3-default' -> 'gallop v3'; 'gallop-v3-max' -> 'gallop v3 max'."""
    gait, speed, *rest = condition.split("-")
    springs = "-".join(rest)
    return f"{gait} {speed}" + ("" if springs == "default" else f" {springs}")


def _per_run_diff(claim: str, experiment: str, per_run: pd.DataFrame, column: str, metric: str,
                  a: str, b: str, sign: int, n_boot: int, seed: int) -> dict[str, Any]:
    va = per_run.loc[per_run["condition"] == a, column].dropna().to_numpy()
    vb = per_run.loc[per_run["condition"] == b, column].dropna().to_numpy()
    est = bootstrap_diff(va, vb, n_boot=n_boot, seed=seed)
    return _claim_row(claim, experiment, metric, column, f"{_short(a)} - {_short(b)}", sign, est,
                      len(va), len(vb))


def _final_diff(claim: str, experiment: str, history: pd.DataFrame, metric: str, a: str, b: str,
                sign: int, window: int, n_boot: int, seed: int) -> dict[str, Any]:
    fv = final_values(history, metric, window)
    fa, fb = fv[fv["condition"] == a], fv[fv["condition"] == b]
    est = hierarchical_bootstrap_diff(fa, fb, n_boot=n_boot, seed=seed)
    return _claim_row(claim, experiment, metric, "final", f"{_short(a)} - {_short(b)}", sign, est,
                      fa["run_id"].nunique(), fb["run_id"].nunique())


def _condition_of(run_id: str, history: pd.DataFrame) -> str:
    match = history.loc[history["run_id"] == run_id, "condition"]
    if len(match):
        return str(match.iloc[0])
    return run_id.rsplit("-", 2)[0]  # run ids are "<condition>-s<seed>-<hash>"


def gait_labels(rollouts: Mapping[str, Sequence[Rollout]]) -> pd.DataFrame:
    """One row per run and final evaluation episode: ``run_id, episode, label`` (the label of
    :func:`quadlab.metrics.episode_record`, i.e. of the whole episode)."""
    from quadlab.metrics import episode_record

    rows = [{"run_id": run_id, "episode": k, "label": episode_record(r)["label"]}
            for run_id, rs in rollouts.items() for k, r in enumerate(rs)]
    return pd.DataFrame(rows, columns=["run_id", "episode", "label"])


def _gait_fraction_rows(history: pd.DataFrame, rollouts: Mapping[str, Sequence[Rollout]],
                        n_boot: int, seed: int) -> list[dict[str, Any]]:
    labels = gait_labels(rollouts)
    labels["condition"] = [_condition_of(r, history) for r in labels["run_id"]]
    specs = [
        ("gallop specification gives a bound (or pronk)", "gallop-v3-default",
         lambda lab: lab in INTENDED_GAITS["gallop"], "bound or pronk"),
        ("trot specification gives a trot-like gait", "trot-v3-default",
         lambda lab: lab in INTENDED_GAITS["trot"], "trot-like"),
        ("no specification gives no single clean symmetric gait", "none-v3-default",
         lambda lab: lab not in CLEAN_SYMMETRIC_GAITS, "not bound/pronk/trot-like"),
    ]
    rows = []
    for claim, condition, is_hit, what in specs:
        g = labels[labels["condition"] == condition]
        frame = pd.DataFrame({"run_id": g["run_id"], "episode": g["episode"],
                              "value": [float(is_hit(lab)) for lab in g["label"]]})
        est = hierarchical_bootstrap(frame, n_boot=n_boot, seed=seed)
        n = g["run_id"].nunique()
        rows.append(_claim_row(claim, "gait-spec", "gait label", "fraction",
                               f"{_short(condition)} episodes: {what}", +1, est, n, n, null=0.5))
    return rows


def claims_table(history: pd.DataFrame, rollouts: Mapping[str, Sequence[Rollout]] | None = None,
                 window: int = 10, n_boot: int = 10_000, seed: int = 0,
                 min_seeds: int = MIN_SEEDS_FOR_VERDICT) -> pd.DataFrame:
    """One row per claim of the paper, with the effect, its 95 % CI and a verdict.

    Columns: ``claim, experiment, metric, statistic, comparison, expected_sign, null, effect,
    ci_lo, ci_hi, n_runs_a, n_runs_b, verdict``. ``effect`` is the difference "a - b" named in
    ``comparison`` (or a fraction, for the gait rows); the claim holds if its sign is
    ``expected_sign``. Verdicts (see :func:`verdict`): "confirmed" when the CI excludes
    ``null`` on the expected side, "contradicted" when it excludes it on the other side,
    "not resolved with N seeds" (N = the smaller group) otherwise, and also whenever a group
    has fewer than ``min_seeds`` runs (the paper's 3, so a partial sweep resolves nothing
    early), "no data" when a condition has no finished run yet.

    1. Gait specification speeds up learning (Fig. 2): AUC of distance, spec - none (+), and
       steps to 90 % of the final distance, none - spec (+); per-run values, bootstrap over seeds.
    2. Specification imposes the intended gait (Fig. 3), only when ``rollouts`` (run id -> final
       evaluation rollouts) is given: the fraction of final episodes labelled "bound" or
       "pronk" for gallop (a copy of the left torques in a planar body is kinematically a
       bound), "trot-like" for trot, and, for no specification, the fraction that is NOT one
       clean symmetric gait (bound, pronk or trot-like). Confirmed if the CI's lower end is
       above ``null`` = 0.5, i.e. most episodes show it; hierarchical bootstrap over runs and
       episodes.
    3.-4. Final distance (Fig. 4): trot - gallop at v3 (+), gallop - trot at v5 (+).
    5. Gallop uses less energy than trot at v3 and v5 (Fig. 4): gallop - trot (-) under the
       paper's energy index (Eq. 3), then under energy per metre and cost of transport: the
       energy index is a sum over a fixed number of steps, so a run that covers more distance
       with the same effort looks no better by it.
    6. More spring effect, more performance and less energy (Fig. 5): final distance max - min,
       max - default and default - min (+); energy max - min (-) under all three energies.

    Final values are the last ``window`` evaluations of each run, episode by episode, with
    the hierarchical bootstrap (:func:`hierarchical_bootstrap_diff`).
    """
    integer("min_seeds", min_seeds)
    rows: list[dict[str, Any]] = []
    conv = convergence(history, "distance", 0.9, window)
    none, gallop3, trot3 = "none-v3-default", "gallop-v3-default", "trot-v3-default"
    gallop5, trot5 = "gallop-v5-default", "trot-v5-default"
    smin, smax = "gallop-v3-min", "gallop-v3-max"
    for spec, name in ((gallop3, "gallop"), (trot3, "trot")):
        rows.append(_per_run_diff(f"{name} specification speeds up learning (AUC)", "gait-spec", conv,
                                  "auc", "distance", spec, none, +1, n_boot, seed))
    for spec, name in ((gallop3, "gallop"), (trot3, "trot")):
        rows.append(_per_run_diff(f"{name} specification reaches 90 % of its final distance sooner",
                                  "gait-spec", conv, "steps_to_fraction", "distance", none, spec, +1,
                                  n_boot, seed))
    if rollouts is not None:
        rows.extend(_gait_fraction_rows(history, rollouts, n_boot, seed))
    rows.append(_final_diff("trot runs slightly farther than gallop at speed 3", "trot-gallop",
                            history, "distance", trot3, gallop3, +1, window, n_boot, seed))
    rows.append(_final_diff("gallop runs farther than trot at speed 5", "trot-gallop",
                            history, "distance", gallop5, trot5, +1, window, n_boot, seed))
    for metric in ("energy_index", "energy_per_metre", "cost_of_transport"):
        for g, t, speed in ((gallop3, trot3, 3), (gallop5, trot5, 5)):
            rows.append(_final_diff(f"gallop uses less energy than trot at speed {speed}", "trot-gallop",
                                    history, metric, g, t, -1, window, n_boot, seed))
    for a, b, what in ((smax, smin, "max than min"), (smax, gallop3, "max than default"),
                       (gallop3, smin, "default than min")):
        rows.append(_final_diff(f"more spring effect runs farther ({what})", "springs",
                                history, "distance", a, b, +1, window, n_boot, seed))
    for metric in ("energy_index", "energy_per_metre", "cost_of_transport"):
        rows.append(_final_diff("more spring effect uses less energy (max than min)", "springs",
                                history, metric, smax, smin, -1, window, n_boot, seed))
    out = pd.DataFrame(rows)
    out["verdict"] = [verdict(r.ci_lo, r.ci_hi, r.expected_sign, min(r.n_runs_a, r.n_runs_b),
                              r.null, min_seeds) for r in out.itertuples()]
    return out


# --------------------------------------------------------------------------- gaits


def load_rollouts_by_run(configs: Iterable[RunConfig], results_dir: str | Path) -> dict[str, list[Rollout]]:
    """Final evaluation rollouts of every finished run (run id -> rollouts); unfinished runs
    are skipped."""
    from quadlab.results import load_final_rollouts

    return {cfg.run_id: load_final_rollouts(cfg, results_dir) for cfg in configs
            if (Path(results_dir) / cfg.run_id).exists()}


def gait_table(rollouts_by_run: Mapping[str, Sequence[Rollout]],
               configs: Iterable[RunConfig] | Mapping[str, RunConfig]) -> pd.DataFrame:
    """Per run: ``run_id, condition, seed, n_episodes, labels`` (each final episode's gait label,
    comma-separated), ``majority`` (the most common label; ties go to the first episode's),
    ``majority_fraction``, mean duty factors ``duty_LF`` ... ``duty_RH``, circular-mean lags
    ``lag_fore_lr, lag_hind_lr, lag_fore_hind, lag_diagonal`` and the mean ``stride_frequency``.
    Runs without a configuration in ``configs`` get their condition from the run id."""
    from quadlab.gait_analysis import LAG_PAIRS, circular_mean
    from quadlab.metrics import episode_record
    from quadlab.model import FEET

    by_id = dict(configs) if isinstance(configs, Mapping) else {c.run_id: c for c in configs}
    rows = []
    for run_id, rollouts in rollouts_by_run.items():
        records = [episode_record(r) for r in rollouts]
        labels = [rec["label"] for rec in records]
        cfg = by_id.get(run_id)
        row: dict[str, Any] = {
            "run_id": run_id,
            "condition": cfg.condition if cfg is not None else run_id.rsplit("-", 2)[0],
            "seed": cfg.seed if cfg is not None else math.nan,
            "n_episodes": len(records), "labels": ", ".join(labels),
        }
        if labels:
            counts = Counter(labels)
            top = max(counts.values())
            row["majority"] = next(lab for lab in labels if counts[lab] == top)
            row["majority_fraction"] = top / len(labels)
        else:
            row["majority"], row["majority_fraction"] = "no episodes", math.nan
        for foot in FEET:
            row[f"duty_{foot}"] = float(np.mean([rec[f"duty_{foot}"] for rec in records])) if records else math.nan
        for lag in LAG_PAIRS:
            values = [rec[lag] for rec in records if math.isfinite(rec[lag])]
            row[lag] = circular_mean(values)
        freqs = [rec["stride_frequency"] for rec in records if math.isfinite(rec["stride_frequency"])]
        row["stride_frequency"] = float(np.mean(freqs)) if freqs else math.nan
        rows.append(row)
    return pd.DataFrame(rows)
