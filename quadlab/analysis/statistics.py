"""Small-sample statistics for comparing runs: Welch's t, exact permutation p, Holm's
correction, Clopper-Pearson intervals and binomial tests, and the bootstrap intervals used
for descriptive bands; with simulations of how often the intervals cover the truth.

=================================  ==========================================================
function                           what it gives
=================================  ==========================================================
:func:`welch_test`                 difference of two means, its 95 % Welch t interval and
                                   two-sided p (Welch 1947)
:func:`permutation_p`              exact two-sided permutation p over all relabellings
:func:`holm`                       Holm's (1979) step-down adjusted p values
:func:`binomial_test`              a fraction, its Clopper-Pearson (1934) interval and the
                                   exact two-sided binomial p
:func:`clopper_pearson`            the Clopper-Pearson interval alone
:func:`welch_coverage`             simulated coverage of the Welch interval of a difference
:func:`bootstrap_ci` and others    percentile-bootstrap intervals (descriptive)
:func:`bootstrap_coverage`         simulated coverage of the percentile bootstrap
=================================  ==========================================================

**Which one the claims use, and why.** The claims table (:mod:`quadlab.analysis.claims`, as
fixed in ``book/analysis_plan.md``) tests run-level values (one number per seed) with
:func:`welch_test`, reports :func:`permutation_p` beside it, adjusts within the table with
:func:`holm`, and judges the gait rows (runs with the intended gait) with
:func:`binomial_test`. Seeds are the experimental units and there are few of them. A
percentile bootstrap of so few values is too narrow: for normal data its nominal 95 %
interval covers the true mean about 75 % of the time with 3 values, and a difference of two
groups of 3 only about 80 % of the time (two simulations gave 78-84 %; about 92 % with 10
values each; :func:`bootstrap_coverage` measures it). The Welch interval uses the t
distribution with the Welch-Satterthwaite degrees of freedom and covers about 95 % already
at 3 values per group (:func:`welch_coverage`). The bootstrap functions stay for the
descriptive intervals of the chapters' tables (e.g.
:func:`quadlab.analysis.convergence_summary <quadlab.analysis.curves.convergence_summary>`),
where an interval is read as a band, not as a test.

The t and binomial distributions come from :mod:`scipy.stats`; Holm's correction and the
exact permutation enumeration are written here (SciPy has no Holm correction).

References: B. L. Welch (1947), "The generalization of 'Student's' problem when several
different population variances are involved", *Biometrika* 34, 28-35. S. Holm (1979), "A
simple sequentially rejective multiple test procedure", *Scandinavian Journal of Statistics*
6, 65-70. C. J. Clopper and E. S. Pearson (1934), "The use of confidence or fiducial limits
illustrated in the case of the binomial", *Biometrika* 26, 404-413.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Iterable
from typing import NamedTuple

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
    ``run_id, episode, value`` (e.g. from :func:`~quadlab.analysis.curves.final_values`).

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


# --------------------------------------------------------------------------- tests for few runs


class WelchResult(NamedTuple):
    """What :func:`welch_test` gives: ``effect = mean(a) - mean(b)``, its interval
    ``[ci_lo, ci_hi]``, the two-sided ``p``, the Welch-Satterthwaite degrees of freedom
    ``df`` and the number of finite values in each group."""

    effect: float
    ci_lo: float
    ci_hi: float
    p: float
    df: float
    n_a: int
    n_b: int


def t_interval(values: Iterable[float], level: float = 0.95) -> tuple[float, float, float]:
    """The mean of the finite ``values`` and its ``level`` Student t interval
    (``mean -+ t_{(1+level)/2, n-1} s / sqrt(n)``, :data:`scipy.stats.t`). One value gives
    the value and NaN bounds, none gives three NaN."""
    from scipy import stats

    level = finite_number("level", level, above=0, below=1)
    v = np.asarray([x for x in values if x is not None], dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(v.mean())
    if v.size == 1:
        return mean, math.nan, math.nan
    half = float(stats.t.ppf(0.5 + level / 2, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))
    return mean, mean - half, mean + half


def _check_level(level: float) -> float:
    return finite_number("level", level, above=0, below=1)


def welch_test(a: Iterable[float], b: Iterable[float], level: float = 0.95) -> WelchResult:
    """Welch's (1947) two-sample t-test of ``mean(a) - mean(b)``, with its two-sided ``p``
    and its ``level`` confidence interval from the t distribution with the
    Welch-Satterthwaite degrees of freedom; the two groups may have different variances.

    Computed by ``scipy.stats.ttest_ind(a, b, equal_var=False)`` and its
    ``confidence_interval(level)``. Non-finite values are dropped first. Where the test is
    undefined the result says so with NaN rather than with a number that means nothing:

    * a group with no value: ``effect``, interval, ``p`` and ``df`` are NaN;
    * a group with one value: ``effect`` is the difference of the means, the rest NaN (one
      value holds no spread to judge the difference against);
    * zero variance in both groups: likewise ``effect`` only (with no spread at all the t
      statistic is 0/0 or infinite: identical deterministic values are not a sample).

    ``n_a`` and ``n_b`` are always the numbers of finite values used.
    """
    level = _check_level(level)
    va, vb = _clean(a), _clean(b)
    nan = math.nan
    if va.size == 0 or vb.size == 0:
        return WelchResult(nan, nan, nan, nan, nan, int(va.size), int(vb.size))
    effect = float(va.mean() - vb.mean())
    if va.size < 2 or vb.size < 2 or (np.ptp(va) == 0 and np.ptp(vb) == 0):
        return WelchResult(effect, nan, nan, nan, nan, int(va.size), int(vb.size))
    from scipy import stats

    with warnings.catch_warnings():
        if np.ptp(va) == 0 or np.ptp(vb) == 0:  # one constant group: its variance is exactly 0,
            # which SciPy computes right but warns about as "nearly identical" data
            warnings.filterwarnings("ignore", "Precision loss occurred", RuntimeWarning)
        res = stats.ttest_ind(va, vb, equal_var=False)
        ci = res.confidence_interval(confidence_level=level)
    return WelchResult(effect, float(ci.low), float(ci.high), float(res.pvalue), float(res.df), va.size, vb.size)


#: Largest number of relabellings :func:`permutation_p` enumerates (C(20, 10) = 184,756 for
#: ten runs against ten; C(24, 12) = 2.7 million would take seconds and much memory).
MAX_RELABELLINGS = 1_000_000
_RELABEL_CHUNK = 50_000


def permutation_p(a: Iterable[float], b: Iterable[float], max_relabellings: int = MAX_RELABELLINGS) -> float:
    """Exact two-sided permutation ``p`` of the difference of means of two groups.

    Every one of the C(n_a + n_b, n_a) ways to relabel the pooled values into a group of
    n_a and a group of n_b is enumerated here (not sampled, and not through SciPy); ``p`` is
    the fraction of relabellings whose ``|mean(a*) - mean(b*)|`` is at least the observed
    one (the observed labelling included, so ``p >= 1 / C``; ties within a relative 1e-9
    count as at least). With 3 values against 3 there are 20 relabellings and the observed one
    and its mirror image always tie, so ``p`` cannot go below 0.1. Under the null hypothesis
    that the labels do not matter (exchangeable values) this ``p`` is exact for any
    distribution, which the t-test's is not; with so few runs it is coarse, hence reported
    beside Welch's ``p``, not instead of it.

    Non-finite values are dropped; NaN if either group is then empty. Raises ValueError when
    there are more than ``max_relabellings`` relabellings.
    """
    integer("max_relabellings", max_relabellings)
    va, vb = _clean(a), _clean(b)
    if va.size == 0 or vb.size == 0:
        return math.nan
    pooled = np.concatenate([va, vb])
    n, k = pooled.size, va.size
    total = math.comb(n, k)
    if total > max_relabellings:
        raise ValueError(
            f"permutation_p: {k} against {n - k} values give {total:,} relabellings; "
            f"allowed at most max_relabellings={max_relabellings:,}"
        )
    observed = abs(float(va.mean() - vb.mean()))
    tolerance = 1e-9 * max(observed, float(np.max(np.abs(pooled))), 1e-300)
    grand = float(pooled.sum())
    combos = itertools.combinations(range(n), k)
    hits = 0
    while True:
        block = np.fromiter(itertools.chain.from_iterable(itertools.islice(combos, _RELABEL_CHUNK)), dtype=np.intp)
        if block.size == 0:
            break
        sum_a = pooled[block.reshape(-1, k)].sum(axis=1)
        diff = sum_a / k - (grand - sum_a) / (n - k)
        hits += int(np.count_nonzero(np.abs(diff) >= observed - tolerance))
    return hits / total


def holm(p_values: Iterable[float]) -> np.ndarray:
    """Holm's (1979) step-down adjusted p values, in the order given.

    With the m finite p values sorted, p_(1) <= ... <= p_(m), the adjusted value of the i-th
    is ``max_{j <= i} min(1, (m - j + 1) p_(j))``; rejecting every hypothesis whose adjusted p
    is below alpha controls the family-wise error rate at alpha under any dependence between
    the tests. NaN entries (rows without a test) stay NaN and do not count in m. Written here
    in a few lines because SciPy has no Holm correction (and statsmodels, which has one, is not
    a dependency). Raises ValueError for a value outside [0, 1].
    """
    p = np.asarray(list(p_values) if not isinstance(p_values, np.ndarray) else p_values, dtype=float).ravel()
    bad = p[np.isfinite(p) & ((p < 0) | (p > 1))]
    if bad.size or np.isinf(p).any():
        value = bad[0] if bad.size else p[np.isinf(p)][0]
        raise ValueError(f"holm: p values must lie in [0, 1] (or be NaN for no test), got {value!r}")
    out = np.full(p.shape, math.nan)
    finite = np.flatnonzero(np.isfinite(p))
    m = finite.size
    if m:
        order = finite[np.argsort(p[finite], kind="stable")]
        stepped = np.minimum(1.0, (m - np.arange(m)) * p[order])
        out[order] = np.maximum.accumulate(stepped)
    return out


def _check_count(k: int, n: int) -> None:
    integer("n", n, minimum=0)
    integer("k", k, minimum=0)
    if k > n:
        raise ValueError(f"k must be an integer in [0, n={n}], got {k!r}")


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The Clopper-Pearson (1934) ``level`` interval of a binomial proportion from ``k``
    successes in ``n`` trials: the exact interval, the set of proportions that a two-sided
    binomial test at ``1 - level`` (split equally between the tails) does not reject; its
    coverage is at least ``level`` for every true proportion. The lower end is 0 when
    ``k = 0`` and the upper end 1 when ``k = n``; ``(nan, nan)`` for ``n = 0``.
    Computed by ``scipy.stats.binomtest(k, n).proportion_ci(level, method="exact")``."""
    _check_count(k, n)
    level = _check_level(level)
    if n == 0:
        return math.nan, math.nan
    from scipy import stats

    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=level, method="exact")
    return float(ci.low), float(ci.high)


class BinomialResult(NamedTuple):
    """What :func:`binomial_test` gives: ``fraction = k / n``, its Clopper-Pearson interval
    ``[ci_lo, ci_hi]``, the exact two-sided ``p`` against ``p0``, and ``k`` and ``n``."""

    fraction: float
    ci_lo: float
    ci_hi: float
    p: float
    k: int
    n: int


def binomial_test(k: int, n: int, p0: float = 0.5, level: float = 0.95) -> BinomialResult:
    """``k`` successes in ``n`` trials against the proportion ``p0``: the fraction, its
    Clopper-Pearson (1934) interval at ``level`` (:func:`clopper_pearson`) and the exact
    two-sided binomial ``p`` of ``scipy.stats.binomtest`` (the probability under ``p0`` of
    every count no more likely than ``k``). With 3 of 3 against one half, ``p = 0.25``:
    three runs can never make a gait claim significant. NaN everything for ``n = 0``."""
    _check_count(k, n)
    p0 = finite_number("p0", p0, above=0, below=1)
    if n == 0:
        return BinomialResult(math.nan, math.nan, math.nan, math.nan, int(k), 0)
    from scipy import stats

    lo, hi = clopper_pearson(k, n, level)
    return BinomialResult(k / n, lo, hi, float(stats.binomtest(int(k), int(n), p0).pvalue), int(k), int(n))


def welch_coverage(
    n_values: int, trials: int = 4000, level: float = 0.95, sd_ratio: float = 1.0, seed: int = 0
) -> float:
    """Fraction of ``trials`` in which the Welch (1947) interval at ``level`` of the
    difference of the means of two samples of ``n_values`` normal values each contains the
    true difference 0. The first sample is standard normal, the second has standard
    deviation ``sd_ratio`` (Welch's interval is meant for unequal variances too).

    All trials are drawn and evaluated at once (arrays of shape ``(trials, n_values)``);
    the interval is the textbook one, ``mean difference -+ t_{df, (1 + level)/2} * se`` with
    the Welch-Satterthwaite ``df``, i.e. what :func:`welch_test` computes trial by trial.
    An honest interval gives about ``level``; compare :func:`bootstrap_coverage`.
    """
    integer("n_values", n_values, minimum=2)
    integer("trials", trials)
    level = _check_level(level)
    sd_ratio = finite_number("sd_ratio", sd_ratio, above=0)
    from scipy import stats

    rng = np.random.default_rng(seed)
    a = rng.standard_normal((trials, n_values))
    b = sd_ratio * rng.standard_normal((trials, n_values))
    va, vb = a.var(axis=1, ddof=1) / n_values, b.var(axis=1, ddof=1) / n_values
    se = np.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (n_values - 1) + vb**2 / (n_values - 1))
    half = stats.t.ppf((1 + level) / 2, df) * se
    diff = a.mean(axis=1) - b.mean(axis=1)
    return float(np.mean(np.abs(diff) <= half))
