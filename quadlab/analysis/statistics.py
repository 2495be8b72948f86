"""Bootstrap confidence intervals over seeds (and episodes within seeds), and a simulation
of how often they cover the truth.

Seeds are the experimental units. A percentile bootstrap of so few values is too narrow: for
normal data its nominal 95 % interval covers the true mean about 75 % of the time with 3
values, and a difference of two groups of 3 only about 80 % of the time (two simulations
gave 78-84 %; about 92 % with 10 values each). :func:`bootstrap_coverage` measures it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np
import pandas as pd

from quadlab.util.validate import finite_number, integer

_BOOT_CHUNK = 1000  # bootstrap replicates drawn at a time (bounds the memory)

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


def _resampled_statistic(v: np.ndarray, statistic: Callable, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    idx = rng.integers(0, v.size, size=(n_boot, v.size))
    try:  # numpy reductions take axis=; anything else is applied replicate by replicate
        reps = np.asarray(statistic(v[idx], axis=1), dtype=float)
        if reps.shape == (n_boot,):
            return reps
    except TypeError:
        pass
    return np.array([statistic(v[i]) for i in idx], dtype=float)


def bootstrap_ci(
    values: Iterable[float], statistic: Callable = np.mean, n_boot: int = 10_000, level: float = 0.95, seed: int = 0
) -> tuple[float, float, float]:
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


def bootstrap_diff(
    a: Iterable[float], b: Iterable[float], n_boot: int = 10_000, level: float = 0.95, seed: int = 0
) -> tuple[float, float, float]:
    """``(estimate, lo, hi)`` of ``mean(a) - mean(b)`` for two independent samples (e.g. one
    value per seed), each resampled with replacement on its own. NaNs if either is empty."""
    _check_boot(n_boot, level)
    va, vb = _clean(a), _clean(b)
    if va.size == 0 or vb.size == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    reps = _resampled_statistic(va, np.mean, n_boot, rng) - _resampled_statistic(vb, np.mean, n_boot, rng)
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


def _hierarchical_replicates(
    matrix: np.ndarray, counts: np.ndarray, n_boot: int, rng: np.random.Generator
) -> np.ndarray:
    """Bootstrap means: draw runs with replacement, then episodes within each drawn run; the
    replicate is the mean of the drawn runs' episode means (every seed weighs the same)."""
    k, width = matrix.shape
    reps = np.empty(n_boot)
    for start in range(0, n_boot, _BOOT_CHUNK):
        m = min(_BOOT_CHUNK, n_boot - start)
        runs = rng.integers(0, k, size=(m, k))  # (m, k)
        n = counts[runs]  # (m, k)
        episodes = np.floor(rng.random((m, k, width)) * n[..., None]).astype(int)
        draws = matrix[runs[..., None], episodes]  # (m, k, width)
        used = np.arange(width)[None, None, :] < n[..., None]
        run_means = np.where(used, draws, 0.0).sum(axis=2) / n
        reps[start : start + m] = run_means.mean(axis=1)
    return reps


def hierarchical_bootstrap(
    a: pd.DataFrame, n_boot: int = 10_000, level: float = 0.95, seed: int = 0
) -> tuple[float, float, float]:
    """``(estimate, lo, hi)`` of the mean of ``a`` (columns ``run_id, episode, value``): the
    mean of the per-run means, with a two-level bootstrap (runs, then episodes in runs)."""
    _check_boot(n_boot, level)
    matrix, counts = _runs_matrix(a)
    if counts.size == 0:
        return math.nan, math.nan, math.nan
    estimate = float(np.mean(np.nansum(matrix, axis=1) / counts))
    reps = _hierarchical_replicates(matrix, counts, n_boot, np.random.default_rng(seed))
    return (estimate, *_percentiles(reps, level))


def hierarchical_bootstrap_diff(
    a: pd.DataFrame, b: pd.DataFrame, n_boot: int = 10_000, seed: int = 0, level: float = 0.95
) -> tuple[float, float, float]:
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


def bootstrap_coverage(
    n_values: int, groups: int = 1, trials: int = 2000, n_boot: int = 2000, level: float = 0.95, seed: int = 0
) -> float:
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
