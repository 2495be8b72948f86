"""Chapter 10, "Energy and speed": what a metre costs at each speed, cell by cell.

The chapter asks the question the paper points to in its Discussion (Hoyt & Taylor 1981): does
each learned gait have a speed at which a metre is cheapest, and do two gaits' costs cross
where an animal would change gait? It reads experiment ``energy-speed`` (PPO with no map, the
gallop map and the trot map at target speeds 1 to 6 m/s, five seeds each) by the amendment of
2026-12-19 to ``book/analysis_plan.md`` (item 5, "Energy-speed by cells"):

* **the cells first**: per map and target speed, the mean over runs with its 95 % t interval
  (:func:`quadlab.analysis.energy_speed.cell_table`), for the reached speed, the cost of
  transport and the paper's index per metre (both ratios of sums over a run's final episodes);
* **the maps compared cell by cell** (:func:`comparisons`): Welch's test of every pair of maps
  at every target speed for both measures, one Holm family for the study;
* **merge** (:func:`merge_from`): two maps' costs of transport merge from a target upward when,
  at every cell from there, the 90 % Welch interval of their difference lies within
  :data:`MERGE_MARGIN` (two one-sided tests at 5 %);
* **curve estimates** (speed of minimum cost, crossover of two fitted quadratics, from
  :func:`quadlab.analysis.energy_speed.estimates_table`) only with their measured coverage
  (:func:`coverage`: how often the nominal 95 % bootstrap interval holds the truth in data sets
  simulated like these runs) and their range when each run in turn is left out
  (:func:`leave_one_out`).

Chapter 6 ("Speeds 3 and 5") asks whether speed 3 is a "running trot", past the trot's cheapest
speed; this chapter answers it. :func:`numbers` gives every value chapter 10 glues,
:func:`tables` its three tables, and :data:`SENTENCES` its sentences about the shipped runs,
each with its test (``tests/test_chapter_sentences.py``).

Of what is computed here, :func:`comparisons`, :func:`merge_from`, :func:`coverage` and
:func:`leave_one_out` are what a researcher would call on any energy-speed grid; they belong in
``quadlab.analysis.energy_speed`` and are here until the library carries item 5 of the plan.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from chapters.common import Numbers, Sentence

STUDY = "energy-speed"
#: The two cost measures, in the order of the tables, and how the text names them.
MEASURES = {"cost_of_transport": "cost of transport", "index_per_metre": "index per metre"}
#: The pairs of maps compared in every cell (first minus second).
PAIRS = (("gallop", "trot"), ("none", "gallop"), ("none", "trot"))
#: Plan, amendment of 2026-12-19, item 5: the equivalence margin of "merge" (cost of
#: transport) and the level of the Welch interval that must lie within it.
MERGE_MARGIN = 0.05
MERGE_LEVEL = 0.90
ALPHA = 0.05
#: The coverage simulation: data sets, bootstrap replicates per data set, its seed.
COVERAGE_SETS = 400
COVERAGE_BOOT = 500
COVERAGE_SEED = 10
#: The maps whose curves the chapter reads (the free policy has cells and comparisons only).
CURVE_GAITS = ("gallop", "trot")
NAMES = {"none": "free policy", "gallop": "gallop map", "trot": "trot map"}

# --------------------------------------------------------------------------- loading


@cache
def _analysis(results_dir: str | None):
    """The library's energy-speed analysis of whatever runs have finished (none is fine), with
    its curve estimates for the gallop and trot maps only (the chapter reads no curve of the
    free policy), and the study's configurations."""
    from quadlab.analysis import energy_speed as es
    from quadlab.analysis.shipped import ShippedResultsMissing, results_root
    from quadlab.runs.experiments import experiment_configs
    from quadlab.runs.results import ResultMismatch, load_history

    configs = experiment_configs(STUDY, quick=False)
    try:
        root = Path(results_dir) if results_dir is not None else results_root()
        history = load_history(configs, root)
    except (ShippedResultsMissing, ResultMismatch, OSError):
        history = load_history([], ".")  # no runs: the tables' columns, no rows
    h = _hip_height()
    runs = es.run_table(history, mass=es.run_masses(configs), hip_height=h)
    grid = list(dict.fromkeys((c.gait, float(c.target_speed)) for c in configs))
    estimates = es.estimates_table(runs, h, gaits=CURVE_GAITS)
    return es.EnergySpeed(runs, es.cell_table(runs, grid), estimates, h, len(configs)), configs


def _hip_height() -> float:
    from quadlab.measure.body import standing_hip_height

    return standing_hip_height()


# --------------------------------------------------------------------------- cell by cell


def comparisons(runs: pd.DataFrame) -> pd.DataFrame:
    """Every pair of :data:`PAIRS` at every target speed, for both measures: Welch's
    difference (first map minus second) with its 95 % and :data:`MERGE_LEVEL` intervals and p,
    Holm-corrected over all of them together (one family for the study), the verdict
    ("<map> cheaper" when Holm p < :data:`ALPHA`, else "not resolved") and, for the cost of
    transport, whether the difference is shown to lie within :data:`MERGE_MARGIN`."""
    from quadlab.analysis import holm, welch_test

    rows = []
    for measure in MEASURES:
        for target in sorted(runs["target_speed"].unique()):
            cell = runs[runs["target_speed"] == target]
            for a, b in PAIRS:
                va, vb = (cell.loc[cell["gait"] == g, measure] for g in (a, b))
                w, w90 = welch_test(va, vb), welch_test(va, vb, MERGE_LEVEL)
                rows.append(
                    {
                        "measure": measure,
                        "target_speed": float(target),
                        "pair": f"{a} - {b}",
                        "a": a,
                        "b": b,
                        "effect": w.effect,
                        "ci_lo": w.ci_lo,
                        "ci_hi": w.ci_hi,
                        "p": w.p,
                        "lo90": w90.ci_lo,
                        "hi90": w90.ci_hi,
                        "n_a": w.n_a,
                        "n_b": w.n_b,
                    }
                )
    columns = ["measure", "target_speed", "pair", "a", "b", "effect", "ci_lo", "ci_hi", "p", "lo90", "hi90"]
    out = pd.DataFrame(rows, columns=[*columns, "n_a", "n_b"])
    out["p_holm"] = holm(out["p"]) if len(out) else pd.Series(dtype=float)
    cheaper = np.where(out["effect"] < 0, out["a"], out["b"])
    verdicts = [
        "no data" if not np.isfinite(ph) else f"{NAMES[c]} cheaper" if ph < ALPHA else "not resolved"
        for c, ph in zip(cheaper, out["p_holm"])
    ]
    out["verdict"] = pd.Series(verdicts, index=out.index, dtype=object)
    out["equivalent"] = (
        (out["measure"] == "cost_of_transport") & (out["lo90"] >= -MERGE_MARGIN) & (out["hi90"] <= MERGE_MARGIN)
    )
    return out


def merge_from(table: pd.DataFrame, a: str = "gallop", b: str = "trot") -> float:
    """The lowest target speed from which every cell shows the two maps' costs of transport
    equal within :data:`MERGE_MARGIN` (the plan's "merge"); NaN if none does."""
    rows = table[(table["measure"] == "cost_of_transport") & (table["pair"] == f"{a} - {b}")]
    rows = rows.sort_values("target_speed")
    start = math.nan
    for target, equivalent in zip(rows["target_speed"][::-1], rows["equivalent"][::-1]):
        if not equivalent:
            break
        start = float(target)
    return start


# --------------------------------------------------------------------------- curve estimates


def _fit(v: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least-squares quadratics ``(a, b, c)`` through the last axis of ``v``, ``y`` (batched;
    the normal equations from power sums, which a few hundred thousand fits of 30 points need)."""
    powers = [np.ones_like(v), v, v * v]
    s = [p.sum(axis=-1) for p in (*powers, powers[2] * v, powers[2] * powers[2])]  # sums of v^0 .. v^4
    t = [(p * y).sum(axis=-1) for p in powers]  # sums of v^0 y .. v^2 y
    xtx = np.stack(
        [np.stack([s[4], s[3], s[2]], -1), np.stack([s[3], s[2], s[1]], -1), np.stack([s[2], s[1], s[0]], -1)], -2
    )
    return np.linalg.solve(xtx, np.stack([t[2], t[1], t[0]], -1)[..., None])[..., 0]


def _cheapest(coef: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The cheapest speed of each quadratic on [lo, hi]: its vertex inside, else an end (as
    :func:`quadlab.analysis.energy_speed.curve_minimum`, batched)."""
    a, b, c = coef[..., 0], coef[..., 1], coef[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(a > 0, -b / (2 * a), np.nan)
    inside = (a > 0) & (vertex > lo) & (vertex < hi)
    edge = np.where(a * hi**2 + b * hi + c < a * lo**2 + b * lo + c, hi, lo)
    return np.where(inside, vertex, edge)


def _roots(d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The two roots of each quadratic ``d`` (last axis 2), NaN where none lies in [lo, hi]."""
    a, b, c = d[..., 0], d[..., 1], d[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.where(b * b - 4 * a * c >= 0, b * b - 4 * a * c, np.nan))
        quadratic = np.abs(a) > 1e-12
        r = np.stack(
            [np.where(quadratic, (-b - root) / (2 * a), -c / b), np.where(quadratic, (-b + root) / (2 * a), np.nan)],
            axis=-1,
        )
    ok = np.isfinite(r) & (r >= np.asarray(lo)[..., None]) & (r <= np.asarray(hi)[..., None])
    return np.where(ok, r, np.nan)


def _nearest(r: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Of each pair of roots, the one nearest ``x`` (NaN where neither exists)."""
    distance = np.where(np.isfinite(r), np.abs(r - np.asarray(x)[..., None]), np.inf)
    pick = np.take_along_axis(r, distance.argmin(axis=-1)[..., None], axis=-1)[..., 0]
    return np.where(np.isfinite(distance).any(axis=-1), pick, np.nan)


def _gait_points(runs: pd.DataFrame, gait: str, measure: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    g = runs[(runs["gait"] == gait) & runs[measure].notna() & runs["reached_speed"].notna()]
    g = g.sort_values(["target_speed", "seed"])
    v, y, cells = (g[c].to_numpy(dtype=float) for c in ("reached_speed", measure, "target_speed"))
    return v, y, cells


def _fittable(v: np.ndarray, cells: np.ndarray) -> bool:
    from quadlab.analysis.energy_speed import MIN_SPEEDS_FOR_FIT

    return np.unique(cells).size >= MIN_SPEEDS_FOR_FIT and np.unique(v).size >= 3


def _estimate(fits: dict[str, np.ndarray], ranges: dict[str, tuple[float, float]], kind: str, near: float) -> float:
    """One estimate from fitted curves: the trot's or gallop's cheapest speed (``kind`` a map),
    or the gallop-trot crossover nearest ``near`` (``kind`` "crossover")."""
    if kind != "crossover":
        lo, hi = ranges[kind]
        return float(_cheapest(fits[kind], np.asarray(lo), np.asarray(hi)))
    lo, hi = max(ranges["gallop"][0], ranges["trot"][0]), min(ranges["gallop"][1], ranges["trot"][1])
    return float(_nearest(_roots(fits["gallop"] - fits["trot"], np.asarray(lo), np.asarray(hi)), np.asarray(near)))


def leave_one_out(runs: pd.DataFrame, measure: str, kind: str, near: float = math.nan) -> tuple[float, float]:
    """The smallest and largest estimate (a map's cheapest speed, or the gallop-trot
    crossover nearest ``near``) when each run of the maps involved is left out in turn and the
    curves are fitted again. NaN if an estimate cannot be made."""
    points = {g: _gait_points(runs, g, measure) for g in CURVE_GAITS}
    involved = CURVE_GAITS if kind == "crossover" else (kind,)
    if not all(_fittable(v, c) for v, _, c in points.values()):
        return math.nan, math.nan
    values = []
    for gait in involved:
        v, y, cells = points[gait]
        for i in range(v.size):
            keep = np.arange(v.size) != i
            if not _fittable(v[keep], cells[keep]):
                continue
            dropped = {**points, gait: (v[keep], y[keep], cells[keep])}
            fits = {g: _fit(pv, py) for g, (pv, py, _) in dropped.items()}
            ranges = {g: (float(pv.min()), float(pv.max())) for g, (pv, _, _) in dropped.items()}
            values.append(_estimate(fits, ranges, kind, near))
    finite = [x for x in values if np.isfinite(x)]
    if not finite or len(finite) < len(values):
        return (min(finite), max(finite)) if finite else (math.nan, math.nan)
    return min(finite), max(finite)


def _resample(cells: np.ndarray, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    """Indices of runs drawn with replacement within each target-speed cell."""
    out = np.empty((*shape, cells.size), dtype=int)
    for target in np.unique(cells):
        members = np.flatnonzero(cells == target)
        out[..., members] = rng.choice(members, size=(*shape, members.size))
    return out


def coverage(
    runs: pd.DataFrame, measure: str, sets: int = COVERAGE_SETS, boot: int = COVERAGE_BOOT
) -> dict[str, float]:
    """How often the library's nominal 95 % percentile-bootstrap intervals of the curve
    estimates hold the true value, in ``sets`` data sets simulated like the runs: by estimate,
    ``"gallop"`` and ``"trot"`` (each map's cheapest speed) and ``"crossover"`` (of the gallop
    and trot curves).

    The truth is the curves fitted to the runs (the shipped estimates are the true values).
    Each simulated data set keeps the runs' reached speeds and cells and gives each run the
    true curve's cost plus a residual drawn at random from that map's residuals (so runs that
    stalled, with their large residuals, come up as often as in the runs). The interval is the
    library's: runs resampled within their cells, ``boot`` replicates, the cheapest speed (an
    end of the replicate's range counts) or the replicate's crossover nearest the data set's.
    A data set whose curves do not cross counts as a miss. NaN where the truth has no minimum
    strictly inside the range (nothing to cover) or no crossover."""
    out = dict.fromkeys((*CURVE_GAITS, "crossover"), math.nan)
    points = {g: _gait_points(runs, g, measure) for g in CURVE_GAITS}
    if not all(_fittable(v, c) for v, _, c in points.values()):
        return out
    truth_fit = {g: _fit(v, y) for g, (v, y, _) in points.items()}
    rng = np.random.default_rng([COVERAGE_SEED, sorted(MEASURES).index(measure)])
    sims = {}
    for gait, (v, y, cells) in points.items():
        fitted = np.polyval(truth_fit[gait], v)
        ys = fitted + (y - fitted)[rng.integers(0, v.size, size=(sets, v.size))]
        draw = _resample(cells, (sets, boot), rng)
        vb, yb = v[draw], ys[np.arange(sets)[:, None, None], draw]
        sims[gait] = (_fit(np.broadcast_to(v, ys.shape), ys), _fit(vb, yb), vb.min(axis=-1), vb.max(axis=-1))
        a, b = truth_fit[gait][:2]
        lo, hi = float(v.min()), float(v.max())
        if a > 0 and lo < -b / (2 * a) < hi:
            out[gait] = _covered(_cheapest(*sims[gait][1:]), np.zeros(sets), -b / (2 * a))
    lo = max(float(v.min()) for v, _, _ in points.values())
    hi = min(float(v.max()) for v, _, _ in points.values())
    roots = _roots(truth_fit["gallop"] - truth_fit["trot"], np.asarray(lo), np.asarray(hi))
    if np.isfinite(roots).any():
        truth = float(roots[np.isfinite(roots)][0])
        (ga, gb, ga_lo, ga_hi), (ta, tb, ta_lo, ta_hi) = sims["gallop"], sims["trot"]
        estimate = _nearest(_roots(ga - ta, np.full(sets, lo), np.full(sets, hi)), np.full(sets, truth))
        replicates = _nearest(
            _roots(gb - tb, np.maximum(ga_lo, ta_lo), np.minimum(ga_hi, ta_hi)), np.repeat(estimate[:, None], boot, 1)
        )
        out["crossover"] = _covered(replicates, estimate, truth)
    return out


def _covered(replicates: np.ndarray, estimate: np.ndarray, truth: float) -> float:
    """The share of data sets (rows) with an estimate whose 95 % percentile interval over its
    replicates holds ``truth``."""
    lo, hi = _nan_quantiles(replicates, 0.025), _nan_quantiles(replicates, 0.975)
    return float(np.mean(np.isfinite(estimate) & (lo <= truth) & (truth <= hi)))


def _nan_quantiles(x: np.ndarray, q: float) -> np.ndarray:
    """``np.nanquantile(x, q, axis=1)`` (linear interpolation), vectorised; NaN for a row
    with no finite value."""
    ordered = np.sort(x, axis=1)  # NaN last
    n = np.isfinite(x).sum(axis=1)
    position = q * np.maximum(n - 1, 0)
    below = np.floor(position).astype(int)
    above = np.minimum(below + 1, np.maximum(n - 1, 0))
    rows = np.arange(x.shape[0])
    value = ordered[rows, below] + (position - below) * (ordered[rows, above] - ordered[rows, below])
    return np.where(n > 0, value, np.nan)


# --------------------------------------------------------------------------- the chapter's numbers

_DIGITS = {"cost_of_transport": 2, "index_per_metre": 1, "reached_speed": 2}
_NAN = math.nan


def _f(x: Any, digits: int = 2) -> str:
    return f"{x:.{digits}f}" if isinstance(x, (int, float, np.floating)) and np.isfinite(x) else "n/a"


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %" if np.isfinite(x) else "n/a"


def _minmax(values: pd.Series, fn: str) -> float:
    values = values.dropna()
    return float(getattr(values, fn)()) if len(values) else _NAN


@cache
def _computed(results_dir: str | None) -> dict[str, Any]:
    """Everything the chapter needs, computed once per results folder."""
    result, configs = _analysis(results_dir)
    runs = result.runs
    table = comparisons(runs)
    est = result.estimates
    curves = []
    for measure in MEASURES:
        covered = coverage(runs, measure)
        for kind in (*CURVE_GAITS, "crossover"):
            gaits = "gallop = trot" if kind == "crossover" else kind
            which = "crossover" if kind == "crossover" else "speed of minimum"
            rows = est[(est["measure"] == measure) & (est["estimate"] == which) & (est["gaits"] == gaits)]
            for _, row in rows.iterrows():
                near = float(row["speed"])
                lo, hi = leave_one_out(runs, measure, kind, near) if np.isfinite(near) else (_NAN, _NAN)
                curves.append(
                    {
                        "measure": measure,
                        "kind": kind,
                        "speed": near,
                        "speed_lo": row["speed_lo"],
                        "speed_hi": row["speed_hi"],
                        "where": row["where"],
                        "coverage": covered[kind] if row["where"] == "inside" else _NAN,
                        "loo_lo": lo,
                        "loo_hi": hi,
                    }
                )
    columns = ["measure", "kind", "speed", "speed_lo", "speed_hi", "where", "coverage", "loo_lo", "loo_hi"]
    return {"result": result, "configs": configs, "comparisons": table, "curves": pd.DataFrame(curves, columns=columns)}


def _cell(cells: pd.DataFrame, gait: str, target: float) -> pd.Series:
    row = cells[(cells["gait"] == gait) & (cells["target_speed"] == target)]
    return row.iloc[0] if len(row) else pd.Series(dtype=float)


def _value(row: pd.Series, name: str) -> float:
    value = row.get(name, _NAN)
    return float(value) if value is not None and pd.notna(value) else _NAN


def _with_interval(row: pd.Series, value: str) -> str:
    d = _DIGITS[value]
    return f"{_f(_value(row, value), d)} ({_f(_value(row, value + '_lo'), d)} to {_f(_value(row, value + '_hi'), d)})"


def _comparison(table: pd.DataFrame, measure: str, target: float, pair: str = "gallop - trot") -> pd.Series:
    row = table[(table["measure"] == measure) & (table["target_speed"] == target) & (table["pair"] == pair)]
    return row.iloc[0] if len(row) else pd.Series(dtype=float)


def _curve(curves: pd.DataFrame, measure: str, kind: str) -> pd.Series:
    rows = curves[(curves["measure"] == measure) & (curves["kind"] == kind)]
    return rows.iloc[0] if len(rows) else pd.Series(dtype=float)


def _by_target(cells: pd.DataFrame, gait: str, measure: str) -> pd.Series:
    return cells[cells["gait"] == gait].set_index("target_speed")[measure].astype(float).dropna()


def _argmin(values: pd.Series) -> float:
    return float(values.idxmin()) if len(values) else _NAN


def _family_of_pair(table: pd.DataFrame, pair: str) -> pd.DataFrame:
    """The rows of one pair of maps, Holm-corrected as a family of their own."""
    from quadlab.analysis import holm

    rows = table[table["pair"] == pair].copy()
    rows["p_holm_alone"] = holm(rows["p"]) if len(rows) else pd.Series(dtype=float)
    return rows


def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every value chapter 10 glues, by name, and the few more its sentences are tested on
    (NaN or "n/a" where the runs do not give them; nothing raises for a partial grid)."""
    c = _computed(None if results_dir is None else str(results_dir))
    result, table, curves = c["result"], c["comparisons"], c["curves"]
    runs, cells = result.runs, result.cells
    filled = cells[cells["n_runs"] > 0]
    out: dict[str, Any] = {
        "ch10_n_runs": len(runs),
        "ch10_n_total": result.n_total,
        "ch10_total_steps": f"{c['configs'][0].total_steps:,}" if c["configs"] else "n/a",
        "ch10_n_tests": int(table["p"].notna().sum()),
        "ch10_n_resolved": int(table["verdict"].str.endswith("cheaper").sum()),
        "ch10_coverage_sets": COVERAGE_SETS,
        "ch10_merge_margin": f"{MERGE_MARGIN:.2f}",
    }
    # the cells
    for gait in ("none", "gallop", "trot"):
        for measure in MEASURES:
            by = _by_target(filled, gait, measure)
            out[f"ch10_{gait}_{measure}_argmin"] = f"{_argmin(by):g}" if len(by) else "n/a"
            slow, rest = by[by.index <= 2.0], by[by.index >= 3.0]
            # positive when every cell from target 3 up costs more than both of targets 1 and 2
            out[f"ch10_{gait}_{measure}_slow_margin_value"] = _minmax(rest, "min") - _minmax(slow, "max")
    for gait, target in (("gallop", 1.0), ("gallop", 2.0), ("gallop", 3.0), ("trot", 3.0), ("trot", 4.0)):
        row = _cell(cells, gait, target)
        for measure in MEASURES:
            out[f"ch10_{gait}_{target:g}_{measure}"] = _with_interval(row, measure)
            for s in ("", "_lo", "_hi"):
                out[f"ch10_{gait}_{target:g}_{measure}{s}_value"] = _value(row, measure + s)
    out["ch10_trot_3_speed"] = _f(_value(_cell(cells, "trot", 3.0), "reached_speed"))
    out["ch10_trot_3_speed_value"] = _value(_cell(cells, "trot", 3.0), "reached_speed")
    trot = runs[runs["gait"] == "trot"]
    for target in (1.0, 6.0):  # the trot cells at the ends: each with one far slower run
        cell = trot[(trot["target_speed"] == target) & trot["index_per_metre"].notna()]
        worst = cell.loc[cell["index_per_metre"].idxmax()] if len(cell) else pd.Series(dtype=float)
        out[f"ch10_trot_{target:g}_slow_speed"] = _f(_value(worst, "reached_speed"))
        out[f"ch10_trot_{target:g}_slow_ipm"] = _f(_value(worst, "index_per_metre"), 1)
        out[f"ch10_trot_{target:g}_slow_ipm_value"] = _value(worst, "index_per_metre")
        out[f"ch10_trot_{target:g}_median_ipm"] = _f(_minmax(cell["index_per_metre"], "median"), 1)
        out[f"ch10_trot_{target:g}_median_ipm_value"] = _minmax(cell["index_per_metre"], "median")
        rest = cell.drop(worst.name) if len(cell) else cell
        out[f"ch10_trot_{target:g}_without_ipm"] = _f(_minmax(rest["index_per_metre"], "mean"), 1)
        out[f"ch10_trot_{target:g}_without_ipm_value"] = _minmax(rest["index_per_metre"], "mean")
    # the fastest cell
    speeds = filled["reached_speed"]
    top = filled.loc[speeds.idxmax()] if speeds.notna().any() else pd.Series(dtype=float)
    top_speed = _value(top, "reached_speed")
    out["ch10_top_speed"] = _f(top_speed)
    out["ch10_top_speed_value"] = top_speed
    out["ch10_top_froude_value"] = top_speed**2 / (9.81 * result.hip_height)
    out["ch10_top_froude"] = _f(out["ch10_top_froude_value"], 1)
    out["ch10_top_target"] = f"{top['target_speed']:g}" if len(top) else "n/a"
    out["ch10_top_map"] = NAMES.get(top.get("gait"), "n/a") if len(top) else "n/a"
    fast = filled[filled["target_speed"] >= 4.0]["reached_speed"]
    out["ch10_fast_speeds"] = f"{_f(_minmax(fast, 'min'), 1)} to {_f(_minmax(fast, 'max'), 1)}"
    # cell by cell
    gt = table[table["pair"] == "gallop - trot"]
    for measure in MEASURES:
        for target in (1.0, 2.0, 3.0, 4.0, 5.0, 6.0):
            row, d = _comparison(table, measure, target), _DIGITS[measure]
            key = f"ch10_gt_{measure}_{target:g}"
            effect, lo, hi = (_f(_value(row, name), d) for name in ("effect", "ci_lo", "ci_hi"))
            out[key] = f"{effect} ({lo} to {hi})"
            out[f"{key}_p"] = _f(_value(row, "p"), 3)
            out[f"{key}_holm"] = _f(_value(row, "p_holm"), 2)
            for name in ("effect", "p", "p_holm"):
                out[f"{key}_{name}_value"] = _value(row, name)
    out["ch10_gt_n_resolved"] = int(gt["verdict"].str.endswith("cheaper").sum())
    out["ch10_gt_n_tested"] = int(gt["p"].notna().sum())
    out["ch10_gt_uncorrected"] = _rows_text(gt[gt["p"] < ALPHA])
    out["ch10_resolved"] = _rows_text(table[table["verdict"].str.endswith("cheaper")])
    upper = gt[(gt["measure"] == "cost_of_transport") & (gt["target_speed"] >= 3.0)]
    out["ch10_cot_gap_from_3_value"] = _minmax(upper["effect"].abs(), "max")
    out["ch10_cot_gap_from_3"] = _f(out["ch10_cot_gap_from_3_value"])
    bound = np.maximum(upper["lo90"].abs(), upper["hi90"].abs()) if len(upper) else pd.Series(dtype=float)
    out["ch10_cot_bound_from_3_value"] = _minmax(bound, "max")
    out["ch10_cot_bound_from_3"] = _f(out["ch10_cot_bound_from_3_value"])
    out["ch10_cot_p_from_3_min"] = _minmax(upper["p"], "min")
    merge = merge_from(table)
    out["ch10_merge_from"] = f"{merge:g}" if np.isfinite(merge) else "none"
    alone = _family_of_pair(table, "gallop - trot")
    row5 = alone[(alone["measure"] == "index_per_metre") & (alone["target_speed"] == 5.0)]
    out["ch10_gt_family_size"] = len(alone)
    out["ch10_gt_alone_holm_ipm_5_value"] = float(row5["p_holm_alone"].iloc[0]) if len(row5) else _NAN
    out["ch10_gt_alone_holm_ipm_5"] = _f(out["ch10_gt_alone_holm_ipm_5_value"], 3)
    free = _family_of_pair(table, "none - gallop")  # exercise 3: the free policy against the gallop map
    out["ch10_ex3_survivors"] = _rows_text(free[free["p_holm_alone"] < ALPHA])
    out["ch10_ex3_in_family"] = _rows_text(free[free["p_holm"] < ALPHA])
    # the curve estimates
    for measure in MEASURES:
        for kind in (*CURVE_GAITS, "crossover"):
            row, key = _curve(curves, measure, kind), f"ch10_{kind}_{measure}"
            out[f"{key}_speed"] = _f(_value(row, "speed"))
            out[f"{key}_ci"] = f"{_f(_value(row, 'speed_lo'))} to {_f(_value(row, 'speed_hi'))}"
            out[f"{key}_coverage"] = _pct(_value(row, "coverage"))
            out[f"{key}_loo"] = f"{_f(_value(row, 'loo_lo'))} to {_f(_value(row, 'loo_hi'))}"
            out[f"{key}_where"] = row.get("where", "not estimated")
            for name in ("speed", "coverage", "loo_lo", "loo_hi"):
                out[f"{key}_{name}_value"] = _value(row, name)
    out["ch10_coverage_max_value"] = _minmax(curves["coverage"], "max")
    out["ch10_coverage_min_value"] = _minmax(curves["coverage"], "min")
    out["ch10_coverage_max"] = _pct(out["ch10_coverage_max_value"])
    out["ch10_coverage_min"] = _pct(out["ch10_coverage_min_value"])
    inside = curves[curves["where"] == "inside"]
    out["ch10_loo_width_min_value"] = _minmax(inside["loo_hi"] - inside["loo_lo"], "min")
    # exercise 4: the trot map's index-per-metre minimum without its two far-off runs
    out["ch10_trot_ipm_min_two_out_value"] = _two_out_minimum(runs)
    # exercise 5: runs per map for a 90 % interval within the margin, from the cells' spread
    upper_runs = runs[(runs["target_speed"] >= 3.0) & runs["gait"].isin(CURVE_GAITS)]
    sd = upper_runs.groupby(["gait", "target_speed"])["cost_of_transport"].std().pow(2).mean() ** 0.5
    out["ch10_merge_runs_needed_value"] = 2 * (1.645 * sd / MERGE_MARGIN) ** 2 if np.isfinite(sd) else _NAN
    return out


def _rows_text(rows: pd.DataFrame) -> str:
    """Comparison rows as "measure target (pair): cheaper map" joined by "; " (or "none"), for
    the sentences' tests: ``cost_of_transport 2 (gallop - trot): gallop``."""
    parts = [
        f"{r['measure']} {r['target_speed']:g} ({r['pair']}): {r['a'] if r['effect'] < 0 else r['b']}"
        for _, r in rows.iterrows()
    ]
    return "; ".join(sorted(parts)) or "none"


def _two_out_minimum(runs: pd.DataFrame) -> float:
    from quadlab.analysis.energy_speed import curve_minimum, fit_quadratic

    trot = runs[(runs["gait"] == "trot") & runs["index_per_metre"].notna()]
    ends = trot[trot["target_speed"].isin([1.0, 6.0])]
    if ends["target_speed"].nunique() < 2:
        return _NAN
    kept = trot.drop(ends.groupby("target_speed")["index_per_metre"].idxmax())
    if kept["target_speed"].nunique() < 3:
        return _NAN
    coef = fit_quadratic(kept["reached_speed"], kept["index_per_metre"])
    return curve_minimum(coef, kept["reached_speed"].min(), kept["reached_speed"].max())[0]


# --------------------------------------------------------------------------- the chapter's tables


def tables(results_dir: str | None = None) -> dict[str, pd.DataFrame]:
    """The chapter's three tables, glued as figures: the cells, the gallop-trot comparisons
    cell by cell, and the curve estimates with their measured coverage."""
    c = _computed(None if results_dir is None else str(results_dir))
    return {
        "ch10_cells_table": _cells_table(c["result"].cells),
        "ch10_comparisons_table": _comparisons_table(c["comparisons"]),
        "ch10_curves_table": _curves_table(c["curves"]),
    }


def _interval_text(row: pd.Series, name: str, digits: int) -> str:
    mean, lo, hi = (_f(_value(row, name + s), digits) for s in ("", "_lo", "_hi"))
    return f"{mean} [{lo}, {hi}]"


def _cells_table(cells: pd.DataFrame) -> pd.DataFrame:
    targets = sorted(cells["target_speed"].unique())
    out = {}
    for measure, name in MEASURES.items():
        for gait in ("none", "gallop", "trot"):
            out[(name, NAMES[gait])] = [
                _interval_text(_cell(cells, gait, t), measure, _DIGITS[measure]) for t in targets
            ]
    frame = pd.DataFrame(out, index=pd.Index([f"{t:g}" for t in targets], name="target (m/s)"))
    frame.columns = pd.MultiIndex.from_tuples(list(out))
    return frame


def _comparisons_table(table: pd.DataFrame) -> pd.DataFrame:
    targets = sorted(table["target_speed"].unique())
    out = {}
    for measure, name in MEASURES.items():
        rows = [_comparison(table, measure, t) for t in targets]
        d = _DIGITS[measure]
        out[(name, "gallop - trot [95 %]")] = [
            f"{_f(_value(r, 'effect'), d)} [{_f(_value(r, 'ci_lo'), d)}, {_f(_value(r, 'ci_hi'), d)}]" for r in rows
        ]
        out[(name, "p")] = [_f(_value(r, "p"), 3) for r in rows]
        out[(name, "Holm p")] = [_f(_value(r, "p_holm"), 2) for r in rows]
        out[(name, "verdict")] = [r.get("verdict", "no data") for r in rows]
    frame = pd.DataFrame(out, index=pd.Index([f"{t:g}" for t in targets], name="target (m/s)"))
    frame.columns = pd.MultiIndex.from_tuples(list(out))
    return frame


def _curves_table(curves: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for _, r in curves.iterrows():
        inside = r["where"] == "inside"
        rows.append(
            {
                "measure": MEASURES[r["measure"]],
                "estimate": "gallop = trot crossing"
                if r["kind"] == "crossover"
                else f"{NAMES[r['kind']]}, lowest point",
                "speed (m/s)": _f(r["speed"]) if inside else f"{_f(r['speed'])} ({r['where']})",
                "nominal 95 % interval": f"{_f(r['speed_lo'])} to {_f(r['speed_hi'])}",
                "measured coverage": _pct(r["coverage"]) if inside else "nothing to cover",
                "one run left out": f"{_f(r['loo_lo'])} to {_f(r['loo_hi'])}",
            }
        )
    columns = ["measure", "estimate", "speed (m/s)", "nominal 95 % interval", "measured coverage", "one run left out"]
    return pd.DataFrame(rows, columns=columns).set_index(["measure", "estimate"])


# --------------------------------------------------------------------------- the sentences


def _v(n: Numbers, name: str) -> float:
    """A number of :func:`numbers` as a float (NaN for "n/a"), for the sentences' tests."""
    value = n.get(name, _NAN)
    try:
        return float(value)
    except (TypeError, ValueError):
        return _NAN


def _inside(n: Numbers, value: str, cell: str) -> bool:
    return _v(n, f"{cell}_lo_value") <= _v(n, value) <= _v(n, f"{cell}_hi_value")


def _slow_end(n: Numbers, measure: str, gaits=("none", "gallop", "trot")) -> bool:
    """Every map's cells from target 3 up cost more than its cells at targets 1 and 2."""
    return all(_v(n, f"ch10_{g}_{measure}_slow_margin_value") > 0 for g in gaits)


def _gt(n: Numbers, measure: str, target: int, what: str = "effect") -> float:
    return _v(n, f"ch10_gt_{measure}_{target}_{what}_value")


_COT, _IPM = "cost_of_transport", "index_per_metre"


def _gallop_dips_at_2(n: Numbers) -> bool:
    """The gallop map's cost of transport is lowest at target 2, inside target 1's interval."""
    return n["ch10_gallop_cost_of_transport_argmin"] == "2" and _inside(
        n, "ch10_gallop_2_cost_of_transport_value", "ch10_gallop_1_cost_of_transport"
    )


def _trot_at_best_at_3(n: Numbers) -> bool:
    """The trot map's index per metre is lowest at target 3, clearly below target 4's."""
    return n["ch10_trot_index_per_metre_argmin"] == "3" and _v(n, "ch10_trot_3_index_per_metre_hi_value") < _v(
        n, "ch10_trot_4_index_per_metre_lo_value"
    )


SENTENCES: tuple[Sentence, ...] = (
    Sentence(
        "By the cost of transport no map has a cheapest speed in the middle of its range. Each map's runs cost "
        "less at targets 1 and 2 than at any target from 3 up",
        lambda n: _slow_end(n, _COT),
    ),
    Sentence(
        "the free policy's mean is lowest at target {glue:text}`ch10_none_cost_of_transport_argmin`",
        lambda n: n["ch10_none_cost_of_transport_argmin"] in ("1", "2"),
    ),
    Sentence(
        "The gallop map's means dip at target 2, {glue:text}`ch10_gallop_2_cost_of_transport` against "
        "{glue:text}`ch10_gallop_1_cost_of_transport` at target 1 (means with 95 % t intervals): a dip well "
        "inside the slower cell's interval, not a minimum",
        _gallop_dips_at_2,
    ),
    Sentence(
        "The same holds for its index per metre",
        lambda n: (
            n["ch10_gallop_index_per_metre_argmin"] == "2"
            and _inside(n, "ch10_gallop_2_index_per_metre_value", "ch10_gallop_1_index_per_metre")
        ),
    ),
    Sentence(
        "By the index per metre the trot map's cells dip in the middle of the range.",
        lambda n: n["ch10_trot_index_per_metre_argmin"] not in ("1", "6", "n/a"),
    ),
    Sentence(
        "and higher at target 4, {glue:text}`ch10_trot_4_index_per_metre`, with intervals that do not overlap",
        _trot_at_best_at_3,
    ),
    Sentence(
        "Its means at targets 1 and 6 are higher still, but each rests on one run",
        lambda n: (
            all(_v(n, f"ch10_trot_{t}_slow_ipm_value") > 2 * _v(n, f"ch10_trot_{t}_median_ipm_value") for t in (1, 6))
            and _v(n, "ch10_trot_1_without_ipm_value") < _v(n, "ch10_trot_4_index_per_metre_value")
        ),
    ),
    Sentence(
        "the rise from target 3 to the faster targets stays, while the slow side of the dip becomes shallow",
        lambda n: (
            _v(n, "ch10_trot_3_index_per_metre_value")
            < _v(n, "ch10_trot_1_without_ipm_value")
            < _v(n, "ch10_trot_4_index_per_metre_value")
            < _v(n, "ch10_trot_6_without_ipm_value")
        ),
    ),
    Sentence(
        "No difference between the gallop and the trot map survives the correction.",
        lambda n: n["ch10_gt_n_resolved"] == 0 and n["ch10_gt_n_tested"] == 12,
    ),
    Sentence(
        "only one does: by the cost of transport the free policy is cheaper than the trot map at target 1",
        lambda n: n["ch10_resolved"] == "cost_of_transport 1 (none - trot): none",
    ),
    Sentence(
        "Before the correction the two maps part in three cells, in opposite directions by the two measures. "
        "By the cost of transport the gallop map is cheaper at target 2",
        lambda n: (
            n["ch10_gt_uncorrected"]
            == "cost_of_transport 2 (gallop - trot): gallop; index_per_metre 3 (gallop - trot): trot; "
            "index_per_metre 5 (gallop - trot): trot"
        ),
    ),
    Sentence(
        "By the index per metre the trot map is cheaper at target 3",
        lambda n: _gt(n, _IPM, 3) > 0 and _gt(n, _IPM, 3, "p") < ALPHA,
    ),
    Sentence(
        "The family decides the last of these: had it held only the {glue:text}`ch10_gt_family_size` gallop-trot "
        "comparisons, target 5's Holm p would be {glue:text}`ch10_gt_alone_holm_ipm_5`. The plan names one family "
        "for the study, so it stays not resolved.",
        lambda n: _v(n, "ch10_gt_alone_holm_ipm_5_value") < ALPHA <= _gt(n, _IPM, 5, "p_holm"),
    ),
    Sentence(
        "From target 3 up the two maps' mean costs of transport differ by at most "
        "{glue:text}`ch10_cot_gap_from_3`, so the two curves look as if they merge rather than cross.",
        lambda n: _v(n, "ch10_cot_gap_from_3_value") <= MERGE_MARGIN and _v(n, "ch10_cot_p_from_3_min") > 0.5,
    ),
    Sentence(
        "These intervals reach ±{glue:text}`ch10_cot_bound_from_3`: with five runs a map the curves are not shown "
        "to merge, nor to differ.",
        lambda n: (
            n["ch10_merge_from"] == "none"
            and _v(n, "ch10_cot_bound_from_3_value") > MERGE_MARGIN
            and _v(n, "ch10_cot_p_from_3_min") > ALPHA
        ),
    ),
    Sentence(
        "Every interval that has something to cover held the truth less often than its label says.",
        lambda n: _v(n, "ch10_coverage_max_value") < 0.95,
    ),
    Sentence(
        "The crossing of the two maps' cost of transport curves, at "
        "{glue:text}`ch10_crossover_cost_of_transport_speed` m/s, has the worst interval",
        lambda n: _v(n, "ch10_crossover_cost_of_transport_coverage_value") == _v(n, "ch10_coverage_min_value"),
    ),
    Sentence(
        "the cells above show no crossing at all, only two curves that come together from target 3 up",
        lambda n: _gt(n, _COT, 1) < 0 and _gt(n, _COT, 2) < 0 and _v(n, "ch10_cot_p_from_3_min") > 0.5,
    ),
    Sentence(
        "The gallop map's curves are lowest at the slow edge of its range by both measures, where the cells dip "
        "at target 2 instead",
        lambda n: (
            n["ch10_gallop_cost_of_transport_where"] == "at the lower edge"
            and n["ch10_gallop_index_per_metre_where"] == "at the lower edge"
            and n["ch10_gallop_cost_of_transport_argmin"] == n["ch10_gallop_index_per_metre_argmin"] == "2"
        ),
    ),
    Sentence(
        "Read against the horses, neither measure shows their order.",
        lambda n: _gt(n, _COT, 1) < 0 and _gt(n, _COT, 2) < 0 and all(_gt(n, _IPM, t) > 0 for t in (3, 4, 5)),
    ),
    Sentence(
        "By the cost of transport the gallop map is the cheaper one at the slow end, if anything, and the two cost "
        "the same within five runs' resolution from target 3 up; by the index per metre the trot map is the "
        "cheaper one in the middle of the range.",
        lambda n: (
            _gt(n, _COT, 1) < 0
            and _gt(n, _COT, 2) < 0
            and _v(n, "ch10_cot_p_from_3_min") > ALPHA
            and all(_gt(n, _IPM, t) > 0 for t in (3, 4, 5))
        ),
    ),
    Sentence(
        "For this learner the guess does not fit.",
        lambda n: _trot_at_best_at_3(n) and _gt(n, _IPM, 3) > 0 and _gt(n, _COT, 3, "p") > ALPHA,
    ),
    Sentence(
        "is the lowest of any of the trot map's cells and below the gallop map's, "
        "{glue:text}`ch10_gallop_3_index_per_metre` (Holm p {glue:text}`ch10_gt_index_per_metre_3_holm` in the "
        "study's family, so not resolved)",
        lambda n: (
            n["ch10_trot_index_per_metre_argmin"] == "3" and _gt(n, _IPM, 3) > 0 and _gt(n, _IPM, 3, "p_holm") >= ALPHA
        ),
    ),
    Sentence(
        "By the cost of transport the two maps cost the same there within their intervals",
        lambda n: (
            _v(n, "ch10_trot_3_cost_of_transport_lo_value") <= _v(n, "ch10_gallop_3_cost_of_transport_hi_value")
            and _v(n, "ch10_gallop_3_cost_of_transport_lo_value") <= _v(n, "ch10_trot_3_cost_of_transport_hi_value")
        ),
    ),
    Sentence(
        "but these trots are not past their best there, and the gallop map does not beat them.",
        lambda n: _trot_at_best_at_3(n) and _gt(n, _IPM, 3) > 0 and _gt(n, _COT, 3, "p") > ALPHA,
    ),
    Sentence(
        "No map's cell averaged 4 m/s at any target speed.",
        lambda n: _v(n, "ch10_top_speed_value") < 4.0,
    ),
    Sentence(
        "The curves therefore end at the upper edge of the Froude numbers of 2 to 3",
        lambda n: 2.5 < _v(n, "ch10_top_froude_value") < 3.5,
    ),
    Sentence(
        "no difference between the gallop and the trot map survives the study's correction",
        lambda n: n["ch10_gt_n_resolved"] == 0,
    ),
    Sentence(
        "no learned map has a horse's curve by the cost of transport: each is cheapest at the slow end",
        lambda n: _slow_end(n, _COT),
    ),
    Sentence(
        "single runs move their minima and crossings by tenths of a metre per second",
        lambda n: _v(n, "ch10_loo_width_min_value") >= 0.1,
    ),
    # exercises
    Sentence(
        "the gallop map's cost of transport is lowest at targets 1 and 2, where the two cells cannot be told apart",
        lambda n: _gallop_dips_at_2(n) and _slow_end(n, _COT, ("gallop",)),
    ),
    Sentence(
        "Within this family of twelve the free policy's cost of transport at target 6 is below the gallop map's "
        "after the correction; in the chapter's family of {glue:text}`ch10_n_tests` it is not.",
        lambda n: (
            n["ch10_ex3_survivors"] == "cost_of_transport 6 (none - gallop): none" and n["ch10_ex3_in_family"] == "none"
        ),
    ),
    Sentence(
        "outside the range that leaving one run out gives ({glue:text}`ch10_trot_index_per_metre_loo` m/s): two of "
        "thirty runs set the trot curve's minimum.",
        lambda n: _v(n, "ch10_trot_ipm_min_two_out_value") < _v(n, "ch10_trot_index_per_metre_loo_lo_value") - 0.1,
    ),
    Sentence(
        "Five runs are far too few",
        lambda n: _v(n, "ch10_merge_runs_needed_value") > 2 * 5,
    ),
    # summary
    Sentence(
        "By the cost of transport no map has a cheapest speed inside its range: each is cheapest at target 1 or 2. "
        "The gallop map's cells dip at target 2, inside target 1's interval, while its fitted curve is lowest at "
        "its slowest runs.",
        lambda n: (
            _slow_end(n, _COT)
            and _gallop_dips_at_2(n)
            and n["ch10_gallop_cost_of_transport_where"] == "at the lower edge"
        ),
    ),
    Sentence(
        "By the index per metre the trot map's cells are lowest at target 3, and its rise at targets 1 and 6 rests "
        "on one slow run each.",
        lambda n: (
            n["ch10_trot_index_per_metre_argmin"] == "3"
            and all(
                _v(n, f"ch10_trot_{t}_slow_ipm_value") > 2 * _v(n, f"ch10_trot_{t}_median_ipm_value") for t in (1, 6)
            )
        ),
    ),
    Sentence(
        "No difference between the gallop and the trot map survives the study's Holm correction, by either measure.",
        lambda n: n["ch10_gt_n_resolved"] == 0,
    ),
    Sentence(
        "but five runs a map cannot show that the curves merge",
        lambda n: n["ch10_merge_from"] == "none",
    ),
    Sentence(
        "For this learner speed 3 is no running trot: by the index per metre the trot map is at its best there and "
        "below the gallop map, though not after the correction.",
        lambda n: (
            n["ch10_trot_index_per_metre_argmin"] == "3" and _gt(n, _IPM, 3) > 0 and _gt(n, _IPM, 3, "p_holm") >= ALPHA
        ),
    ),
    Sentence(
        "No cell reached 4 m/s, so the curves end near a Froude number of 3.",
        lambda n: _v(n, "ch10_top_speed_value") < 4.0 and 2.5 < _v(n, "ch10_top_froude_value") < 3.5,
    ),
)
