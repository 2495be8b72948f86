"""The paper's claims as one table: effect, interval, tests and a verdict per claim.

This module carries out the committed analysis plan, ``book/analysis_plan.md``:

* **The unit is the run** (one seed of one condition). A run's final value of a metric is
  the mean over its last 10 evaluations, each evaluation the mean over its episodes.
* **Ratio metrics are ratios of sums** over a run's final episodes (every episode of its
  last 10 evaluations), so one stalled episode with little distance cannot dominate:
  ``energy_per_metre`` = summed positive work / summed distance, ``index_per_metre`` = summed
  energy index (the paper's squared controls, Eq. 3) / summed distance, ``cost_of_transport``
  = summed positive work / (m g summed distance), m the model's total mass. The per-episode
  mean of the same ratio (the definition the history's columns use) is reported beside it
  in ``effect_episode_mean``, the difference of the groups' means of the runs' per-episode
  means.
* **Tests**: Welch's (1947) t-test on the run-level values
  (:func:`quadlab.analysis.statistics.welch_test`): the difference of means, its 95 % Welch
  interval and two-sided ``p``; the exact permutation ``p`` beside it (``p_perm``,
  :func:`quadlab.analysis.statistics.permutation_p`). The gait rows count runs: a run's gait
  is its modal label over its final evaluation episodes
  (:func:`quadlab.analysis.gait_runs.modal_labels`); the fraction of runs with the
  intended gait gets a Clopper-Pearson (1934) interval and an exact binomial test against
  one half (:func:`quadlab.analysis.statistics.binomial_test`).
* **Multiplicity**: Holm's (1979) step-down correction over the rows of one table that have
  a test (``p_holm``, :func:`quadlab.analysis.statistics.holm`); the row true by construction
  is left out of the family.
* **Verdicts** (:func:`verdict`): "supported" when ``p_holm`` < 0.05 and the effect lies on
  the side the paper claims, "contradicted" when ``p_holm`` < 0.05 and it lies on the other
  side, "not resolved" otherwise (also when a group has fewer than 2 runs, or neither group
  any spread: then there is no test), "by construction" for the gallop map's left-right phase
  (a warning, and "not resolved", if a gallop-map run is not in phase), "no data" when a
  condition the row compares has no finished run.

The rules of the plan's amendment of 2026-12-19 are options here, off by default so that the
tables print what they printed before:

* ``claims_table(..., family="amended")`` (rule 1): the cost-of-transport rows, which repeat
  the work-per-metre rows' tests, read :data:`SAME_TEST`, and rows whose smallest attainable p
  at their number of runs is above the level (:func:`smallest_attainable_p`; a gait row of 3
  runs) read "cannot decide at n runs"; both leave the Holm family, as Tarone (1990) does for
  discrete tests.
* ``claims_table(..., energy_rate="physics", physics_energy=...)`` (rule 4) judges the work
  per metre and cost of transport rows from :func:`physics_energy_table`, each run's final
  evaluation replayed and its work summed over the physics steps; the shipped runs' table is
  ``book/data/physics_energy/`` (``scripts/physics_energy_table.py``, read back and checked
  against the runs' manifests by :func:`load_physics_energy`).

* ``claims_table(..., gait_rule="phase")`` labels each run's gait by its measured phase
  relations with intervals (rule 2, :func:`quadlab.analysis.gait_runs.phase_table`): a run
  whose intervals do not decide is "ambiguous" and counts as a run without the intended gait;
  runs that do not move (rule 3, :func:`quadlab.analysis.gait_runs.stalled_runs`) leave the
  gait rows, and two more columns count both. :func:`gait_band_sensitivity` gives each gait
  row's verdict at band half-widths from 0.05 to 0.15 stride.
* :func:`replay_physics_energy` replays a run's final evaluation episodes and sums its work
  over the physics steps (rule 4, :func:`quadlab.measure.metrics.physics_rate_energy`), beside
  the control-rate numbers the history holds, saying whether the replay reproduced the run.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from quadlab.analysis.curves import check_pooling, convergence, per_run_curves
from quadlab.analysis.gait_runs import gait_labels, modal_labels, phase_table, relabel_phases, stalled_runs
from quadlab.analysis.statistics import binomial_test, holm, permutation_p, welch_test
from quadlab.sim.constants import G
from quadlab.sim.model import build_model, total_mass
from quadlab.util.validate import finite_number, integer

if TYPE_CHECKING:
    from quadlab.measure.rollout import Rollout

#: Gait labels that count as one clean, left-right symmetric gait.
CLEAN_SYMMETRIC_GAITS: frozenset[str] = frozenset({"bound", "pronk", "trot-like"})
#: The intended gait labels of the trot specification. The gallop map's row asks only that
#: left and right move in phase (:data:`IN_PHASE`): a copy of the left torques in a planar
#: body guarantees that, not a bound or pronk (its pairs may step at different rates).
INTENDED_GAITS: dict[str, frozenset[str]] = {"trot": frozenset({"trot-like"})}
#: The modal "label" of a gallop-map run whose left and right feet land together.
IN_PHASE = "in phase"
#: The verdict words of the plan.
SUPPORTED, CONTRADICTED, NOT_RESOLVED = "supported", "contradicted", "not resolved"
BY_CONSTRUCTION, NO_DATA = "by construction", "no data"
#: Every verdict a row of the claims table can get, in this order.
VERDICTS: tuple[str, ...] = (SUPPORTED, CONTRADICTED, NOT_RESOLVED, BY_CONSTRUCTION, NO_DATA)
#: Family-wise error rate of the verdicts (Holm-adjusted p below it decides).
ALPHA = 0.05
#: Runs a group needs for a test; with fewer a row is "not resolved" without a test.
MIN_RUNS = 2
#: Final values are the mean over a run's last ``FINAL_EVALUATIONS`` evaluations.
FINAL_EVALUATIONS = 10
#: Metrics that are ratios of sums over a run's final episodes: numerator column, and whether
#: the denominator is the summed distance times the weight m g (else the summed distance).
RATIO_METRICS: dict[str, tuple[str, bool]] = {
    "energy_per_metre": ("positive_work", False),
    "index_per_metre": ("energy_index", False),
    "cost_of_transport": ("positive_work", True),
}
#: The energy metrics every energy claim is tested under, in the table's order.
ENERGY_METRICS: tuple[str, ...] = ("energy_index", "energy_per_metre", "index_per_metre", "cost_of_transport")
#: Columns of :func:`claims_table`, in order.
CLAIMS_COLUMNS: tuple[str, ...] = (
    "claim",
    "experiment",
    "metric",
    "statistic",
    "comparison",
    "expected_sign",
    "null",
    "test",
    "effect",
    "ci_lo",
    "ci_hi",
    "p",
    "p_perm",
    "p_holm",
    "df",
    "n_a",
    "n_b",
    "hits",
    "effect_episode_mean",
    "verdict",
)
#: The gait rules of :func:`claims_table`: the modal label of each run's episodes (the plan as
#: first committed) and the measured phase with intervals (its amendment of 2026-12-19).
GAIT_RULES: tuple[str, ...] = ("modal", "phase")
#: Columns of :func:`claims_table` with ``gait_rule="phase"``: :data:`CLAIMS_COLUMNS` and, for
#: the gait rows, the moving runs whose intervals did not decide (``ambiguous``) and the runs
#: left out by the stall rule (``excluded``).
PHASE_CLAIMS_COLUMNS: tuple[str, ...] = (*CLAIMS_COLUMNS, "ambiguous", "excluded")
#: The Holm families of :func:`claims_table`: every row with a test (the plan as first
#: committed) or the amended family of 2026-12-19, rule 1 (duplicate rows and rows that cannot
#: decide at their number of runs left out). An amended table has one more column,
#: ``in_family``.
FAMILIES: tuple[str, ...] = ("original", "amended")
#: Where :func:`claims_table` takes the energy rows that rest on the joint power from: the
#: history (``control``: control-rate power, the plan's last 10 evaluations), or a
#: :func:`physics_energy_table` of the runs' replayed final evaluations, at the physics rate
#: (``physics``, the amendment's rule 4) or at the control rate of the same episodes
#: (``control-replay``, which isolates the rate from the change of episodes).
ENERGY_RATES: tuple[str, ...] = ("control", "physics", "control-replay")
#: The energy metrics made from the joint power (positive work): the ones the rate changes.
#: The energy index and the index per metre are squared controls and stay as they are.
POWER_METRICS: tuple[str, ...] = ("energy_per_metre", "cost_of_transport")
#: The amended family's verdict of a cost-of-transport row: the cost of transport is work per
#: metre over the fixed weight m g, so the row repeats its work-per-metre row's test.
SAME_TEST = "same test as work per metre"
#: The start of the amended family's verdict of a row whose smallest attainable p at its
#: number of runs is above the level: "cannot decide at 3 runs" (:func:`cannot_decide`).
CANNOT_DECIDE = "cannot decide"

# --------------------------------------------------------------------------- verdicts


def verdict(effect: float, p_holm: float, expected_sign: int, null: float = 0.0, alpha: float = ALPHA) -> str:
    """ "supported" when ``p_holm < alpha`` and ``effect - null`` has the sign
    ``expected_sign`` (+1 or -1), "contradicted" when ``p_holm < alpha`` and it has the
    other sign, else "not resolved" (a NaN ``p_holm``, i.e. no test, included). "no data"
    when ``effect`` is NaN (a condition without finished runs). The rows "by construction"
    are named by :func:`claims_table` itself, not here."""
    if expected_sign not in (1, -1):
        raise ValueError(f"expected_sign must be +1 or -1, got {expected_sign!r}")
    alpha = finite_number("alpha", alpha, above=0, below=1)
    if not math.isfinite(effect):
        return NO_DATA
    if not (math.isfinite(p_holm) and p_holm < alpha) or effect == null:
        return NOT_RESOLVED
    return SUPPORTED if np.sign(effect - null) == expected_sign else CONTRADICTED


def smallest_attainable_p(test: str, n_a: int, n_b: int | None = None, null: float = 0.5) -> float:
    """The smallest two-sided ``p`` a claims row's test can give at its numbers of runs,
    whatever the runs do (the quantity Tarone's (1990) rule for discrete tests uses).

    ``binomial`` (the gait rows: ``n_a`` runs, the fraction against ``null``): the smallest
    exact two-sided binomial ``p`` over every possible count, as
    :func:`quadlab.analysis.statistics.binomial_test` computes it; against one half it is
    ``2 / 2**n`` (0.25 at 3 runs, 0.0625 at 5, 0.031 at 6). ``welch`` (``n_a`` and ``n_b``
    runs): 0, since Welch's t statistic is continuous and unbounded, so its ``p`` comes as close
    to 0 as the data allow (the infimum; NaN below 2 runs a group, where there is no test).
    NaN for ``n_a = 0``.
    """
    if test == "binomial":
        n = integer("n_a", n_a, minimum=0)
        if n == 0:
            return math.nan
        null = finite_number("null", null, above=0, below=1)
        from scipy import stats

        return min(float(stats.binomtest(k, n, null).pvalue) for k in range(n + 1))
    if test == "welch":
        a = integer("n_a", n_a, minimum=0)
        b = integer("n_b", n_b, minimum=0)
        return 0.0 if a >= MIN_RUNS and b >= MIN_RUNS else math.nan
    raise ValueError(f"test must be 'binomial' or 'welch', got {test!r}")


def cannot_decide(n_runs: int) -> str:
    """The amended family's verdict of a row that cannot decide at ``n_runs`` runs."""
    return f"{CANNOT_DECIDE} at {int(n_runs)} run" + ("" if int(n_runs) == 1 else "s")


# --------------------------------------------------------------------------- run-level values


@lru_cache(maxsize=1)
def model_mass() -> float:
    """Total mass (kg) of the quadruped the claims' conditions use
    (:func:`quadlab.sim.model.total_mass` of the default model; the spring conditions
    change the joints' damping, not the mass)."""
    return total_mass(build_model())


def _final_episodes(history: pd.DataFrame, window: int) -> pd.DataFrame:
    """The rows of every episode of each run's last ``window`` evaluations (the rows
    :func:`quadlab.analysis.final_values` keeps)."""
    rank = history.groupby("run_id")["timesteps"].rank(method="dense", ascending=False)
    return history[rank <= window]


def run_finals(history: pd.DataFrame, metric: str, window: int = FINAL_EVALUATIONS) -> pd.DataFrame:
    """One row per run: ``run_id, condition, value`` and ``episode_mean``.

    For a metric of the history, ``value`` is the run's final value (the mean over its last
    ``window`` evaluations of each evaluation's episode mean) and ``episode_mean`` is NaN.
    For a ratio metric of :data:`RATIO_METRICS` (``index_per_metre`` is not a history
    column; it is made here), ``value`` is the ratio of the sums over the run's final
    episodes (NaN if the summed distance is not positive) and ``episode_mean`` is the mean
    over those episodes of the episode's own ratio (episodes without forward distance left
    out).
    """
    integer("window", window)
    columns = ["run_id", "condition", "value", "episode_mean"]
    if history.empty:
        return pd.DataFrame(columns=columns)
    if metric in RATIO_METRICS:
        numerator, weighted = RATIO_METRICS[metric]
        missing = {numerator, "distance"} - set(history.columns)
        if missing:
            raise ValueError(f"history lacks columns {sorted(missing)}, needed for {metric}")
        weight = model_mass() * G if weighted else 1.0
        last = _final_episodes(history, window)
        rows = []
        for (run_id, condition), g in last.groupby(["run_id", "condition"], sort=True):
            num, dist = g[numerator].to_numpy(dtype=float), g["distance"].to_numpy(dtype=float)
            ok = np.isfinite(num) & np.isfinite(dist)
            total = float(dist[ok].sum())
            value = float(num[ok].sum()) / (weight * total) if total > 0 else math.nan
            moving = ok & (dist > 0)
            per_episode = num[moving] / (weight * dist[moving])
            rows.append([run_id, condition, value, float(per_episode.mean()) if per_episode.size else math.nan])
        return pd.DataFrame(rows, columns=columns)
    curves = per_run_curves(history, metric).dropna(subset=["value"])
    rows = [
        [run_id, c["condition"].iloc[0], float(c["value"].iloc[-window:].mean()), math.nan]
        for run_id, c in curves.groupby("run_id", sort=True)
    ]
    return pd.DataFrame(rows, columns=columns)


# --------------------------------------------------------------------------- rows


def _short(condition: str) -> str:
    """'gallop-v3-default' -> 'gallop v3'; 'gallop-v3-max' -> 'gallop v3 max'."""
    gait, speed, *rest = condition.split("-")
    springs = "-".join(rest)
    return f"{gait} {speed}" + ("" if springs == "default" else f" {springs}")


def _row(claim: str, experiment: str, metric: str, statistic: str, comparison: str, sign: int, **values) -> dict:
    row: dict[str, Any] = dict.fromkeys(CLAIMS_COLUMNS, math.nan)
    row.update(
        claim=claim,
        experiment=experiment,
        metric=metric,
        statistic=statistic,
        comparison=comparison,
        expected_sign=sign,
        null=0.0,
        test="welch",
        hits=pd.NA,
        verdict=None,
    )
    row.update(values)
    return row


def _diff_row(
    claim: str,
    experiment: str,
    per_run: pd.DataFrame,
    column: str,
    metric: str,
    statistic: str,
    a: str,
    b: str,
    sign: int,
    episode_column: str | None = None,
) -> dict[str, Any]:
    """A row comparing conditions ``a - b`` on the per-run values in ``column``."""
    ga, gb = per_run[per_run["condition"] == a], per_run[per_run["condition"] == b]
    va, vb = ga[column].to_numpy(dtype=float), gb[column].to_numpy(dtype=float)
    w = welch_test(va, vb)
    tested = w.n_a >= MIN_RUNS and w.n_b >= MIN_RUNS
    episode_effect = math.nan
    if episode_column is not None:
        ea, eb = ga[episode_column].dropna(), gb[episode_column].dropna()
        if len(ea) and len(eb):
            episode_effect = float(ea.mean() - eb.mean())
    return _row(
        claim,
        experiment,
        metric,
        statistic,
        f"{_short(a)} - {_short(b)}",
        sign,
        effect=w.effect,
        ci_lo=w.ci_lo,
        ci_hi=w.ci_hi,
        p=w.p,
        p_perm=permutation_p(va, vb) if tested else math.nan,
        df=w.df,
        n_a=w.n_a,
        n_b=w.n_b,
        effect_episode_mean=episode_effect,
    )


def _condition_of(run_id: str, history: pd.DataFrame) -> str:
    match = history.loc[history["run_id"] == run_id, "condition"]
    if len(match):
        return str(match.iloc[0])
    base = run_id.rsplit("-", 2)[0]  # run ids are "[<learner>-]<condition>-s<seed>-<hash>"
    return base.split("-", 1)[1] if base.startswith("ppo-") else base


def _gait_rows(history: pd.DataFrame, rollouts: Mapping[str, Sequence[Rollout]]) -> list[dict[str, Any]]:
    labels = gait_labels(rollouts)
    modal = modal_labels(labels)
    # The gallop map's row asks only what the copy guarantees: left and right in phase. Which
    # in-phase rhythm comes out (bound, pronk, pairs at different rates) is the learner's.
    phase = labels.assign(label=np.where(labels["left_right_in_phase"], IN_PHASE, "not in phase"))
    modal_phase = modal_labels(phase[["run_id", "episode", "label"]]) if len(labels) else modal
    for frame in (modal, modal_phase):
        frame["condition"] = [_condition_of(r, history) for r in frame["run_id"]]
    specs = [
        (
            "gallop specification moves left and right in phase",
            "gallop-v3-default",
            modal_phase,
            lambda lab: lab == IN_PHASE,
            "left and right feet in phase",
            True,
        ),
        (
            "trot specification gives a trot-like gait",
            "trot-v3-default",
            modal,
            lambda lab: lab in INTENDED_GAITS["trot"],
            "trot-like",
            False,
        ),
        (
            "no specification gives no single clean symmetric gait",
            "none-v3-default",
            modal,
            lambda lab: lab not in CLEAN_SYMMETRIC_GAITS,
            "not bound/pronk/trot-like",
            False,
        ),
    ]
    rows = []
    for claim, condition, table, is_hit, what, by_construction in specs:
        g = table[table["condition"] == condition]
        hits = int(sum(is_hit(lab) for lab in g["label"]))
        b = binomial_test(hits, len(g), 0.5)
        named = None
        if by_construction and len(g):
            if hits < len(g):  # the copy failed somewhere: a bug to see, not a verdict to print
                missed = sorted(g.loc[[not is_hit(lab) for lab in g["label"]], "run_id"])
                warnings.warn(
                    f"gallop-map runs {missed} do not move left and right in phase, which the map "
                    "guarantees; the row is 'not resolved' until the cause is found",
                    stacklevel=3,
                )
            named = BY_CONSTRUCTION if hits == len(g) else NOT_RESOLVED
        rows.append(
            _row(
                claim,
                "gait-spec",
                "gait label",
                "fraction of runs",
                f"{_short(condition)} runs with modal gait {what}",
                +1,
                null=0.5,
                test="binomial",
                effect=b.fraction,
                ci_lo=b.ci_lo,
                ci_hi=b.ci_hi,
                p=b.p if len(g) >= MIN_RUNS else math.nan,  # one run: no test, as for a difference
                n_a=len(g),
                n_b=pd.NA,
                hits=hits,
                verdict=named,
            )
        )
    return rows


def _phase_gait_rows(
    history: pd.DataFrame, rollouts: Mapping[str, Sequence[Rollout]], phases: pd.DataFrame, window: int
) -> list[dict[str, Any]]:
    """The three gait rows by measured phase (the plan's amended rules 2 and 3): ``phases`` is
    a :func:`~quadlab.analysis.gait_runs.phase_table` of ``rollouts`` at the band to judge with."""
    from quadlab.measure.gait_analysis import AMBIGUOUS

    finals = run_finals(history, "distance", window)
    stall = stalled_runs(dict(zip(finals["run_id"], finals["value"])), rollouts)
    stalled = set(stall.loc[stall["stalled"], "run_id"])
    table = phases.assign(condition=[_condition_of(r, history) for r in phases["run_id"]])
    band = float(table["band"].iloc[0]) if len(table) else math.nan
    specs: list[tuple[str, str, Callable[[pd.Series], bool], str, bool]] = [
        (
            "gallop specification moves left and right in phase",
            "gallop-v3-default",
            lambda row: bool(row["left_right_in_phase"]),
            "left and right feet in phase",
            True,
        ),
        (
            "trot specification gives a trot-like gait",
            "trot-v3-default",
            lambda row: row["label"] in INTENDED_GAITS["trot"],
            "trot-like",
            False,
        ),
        (
            "no specification gives no single clean symmetric gait",
            "none-v3-default",
            lambda row: row["label"] not in CLEAN_SYMMETRIC_GAITS and row["label"] != AMBIGUOUS,
            "not bound/pronk/trot-like",
            False,
        ),
    ]
    rows = []
    for claim, condition, is_hit, what, by_construction in specs:
        g = table[table["condition"] == condition]
        moving = g[~g["run_id"].isin(stalled)]
        hit = [is_hit(row) for _, row in moving.iterrows()]
        hits = int(sum(hit))
        b = binomial_test(hits, len(moving), 0.5)
        named = None
        if by_construction and len(moving):
            if hits < len(moving):
                missed = sorted(moving.loc[[not h for h in hit], "run_id"])
                warnings.warn(
                    f"gallop-map runs {missed} do not move left and right in phase by their intervals at band "
                    f"{band:g}, which the map guarantees; the row is 'not resolved' until the cause is found",
                    stacklevel=3,
                )
            named = BY_CONSTRUCTION if hits == len(moving) else NOT_RESOLVED
        rows.append(
            _row(
                claim,
                "gait-spec",
                "gait by phase",
                "fraction of moving runs",
                f"{_short(condition)} moving runs with gait {what} (phase, band {band:g})",
                +1,
                null=0.5,
                test="binomial",
                effect=b.fraction,
                ci_lo=b.ci_lo,
                ci_hi=b.ci_hi,
                p=b.p if len(moving) >= MIN_RUNS else math.nan,
                n_a=len(moving),
                n_b=pd.NA,
                hits=hits,
                verdict=named,
                ambiguous=pd.NA if by_construction else int((moving["label"] == AMBIGUOUS).sum()),
                excluded=len(g) - len(moving),
            )
        )
    return rows


# --------------------------------------------------------------------------- the table


def claims_table(
    history: pd.DataFrame,
    rollouts: Mapping[str, Sequence[Rollout]] | None = None,
    window: int = FINAL_EVALUATIONS,
    alpha: float = ALPHA,
    gait_rule: str = "modal",
    phase_band: float | None = None,
    family: str = "original",
    energy_rate: str = "control",
    physics_energy: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """One row per claim of the paper, judged as ``book/analysis_plan.md`` fixes it.

    ``history`` is the tidy history of the runs of one table (one learner, one experiment
    set: :func:`quadlab.runs.results.load_history`); ``rollouts`` maps run id to its final
    evaluation rollouts and adds the three gait rows (without it they are left out, and so out
    of the family). The plan labels gaits from contacts at the physics rate: pass
    ``load_rollouts_by_run(configs, results_dir, physics_contacts=True)``, as ``quadlab
    claims`` does (the rollouts of
    :func:`quadlab.analysis.load_experiment <quadlab.analysis.shipped.load_experiment>` keep
    the contacts they were recorded with, at the control rate for runs older than
    physics-rate contacts).
    A run's gait is :func:`quadlab.analysis.gait_runs.modal_labels` of its episodes' labels
    (ties: the earliest episode's label).
    ``window`` is the number of last evaluations that make a final value (the plan's 10);
    ``alpha`` the family-wise level of the verdicts.

    ``gait_rule`` says how the gait rows judge a run's gait: ``"modal"`` (the default, the
    plan as first committed) by its episodes' modal label; ``"phase"`` (the plan's amendment
    of 2026-12-19, rules 2 and 3) by its measured phase relations with intervals
    (:func:`quadlab.analysis.gait_runs.phase_table` at band ``phase_band``, default 0.1): a
    run gets the intended gait only when its intervals decide it, "ambiguous" runs count as
    runs without it, and runs whose final distance is below a quarter of their target distance
    (:func:`quadlab.analysis.gait_runs.stalled_runs`) are left out of the gait rows (they
    stay in every other row). The table then has :data:`PHASE_CLAIMS_COLUMNS`: ``ambiguous``
    and ``excluded`` count those runs in each gait row (<NA> elsewhere, and ``ambiguous`` <NA>
    in the gallop map's row, which asks only whether left and right land together). The gait
    rows' ``n_a`` is then the number of moving runs.

    ``family`` says which rows make the Holm family: ``"original"`` (the default) every row
    with a test but the one by construction; ``"amended"`` (the plan's amendment of
    2026-12-19, rule 1) leaves out as well each cost-of-transport row whose work-per-metre row
    compares the same conditions (verdict :data:`SAME_TEST`: the same test, with the same ``p``;
    checked to 1e-9, else the row stays in with a warning) and each row whose smallest attainable
    ``p`` at its number of runs (:func:`smallest_attainable_p`) is above ``alpha`` (verdict
    "cannot decide at n runs", :func:`cannot_decide`: a gait row of 3 or 5 runs). Their
    ``p_holm`` is NaN; the column ``in_family`` says which rows the family holds.

    ``energy_rate`` says where the energy rows that rest on the joint power
    (:data:`POWER_METRICS`: work per metre, cost of transport) take each run's value from:
    ``"control"`` (the default) the history, at the control rate over the last ``window``
    evaluations; ``"physics"`` (the plan's amendment, rule 4) ``physics_energy``, a
    :func:`physics_energy_table` (:func:`load_physics_energy`), whose values are ratios of sums
    over each run's final evaluation episodes replayed with its final policy, the work summed
    over the physics steps; ``"control-replay"`` the same episodes' control-rate values (the
    comparison that shows what the rate alone changes). Those rows' ``statistic`` then says so;
    every run of ``history`` must be in ``physics_energy``. The energy index rows stay as they
    are (squared controls have no physics rate).

    Columns (:data:`CLAIMS_COLUMNS`):

    ``claim, experiment, metric, statistic, comparison``
        what is compared: ``comparison`` "a - b" names the conditions of the difference;
        ``statistic`` is ``final`` (final value or ratio of sums), ``auc``,
        ``steps_to_fraction`` or ``fraction of runs``.
    ``expected_sign, null``
        the claim holds if ``effect - null`` has the sign ``expected_sign``; ``null`` is 0
        for differences and 0.5 for the gait fractions.
    ``test``
        ``welch`` (difference rows) or ``binomial`` (gait rows).
    ``effect, ci_lo, ci_hi, p, df``
        difference rows: the difference of the run-level means, its 95 % Welch interval,
        Welch's two-sided ``p`` and its degrees of freedom; gait rows: the fraction of runs
        whose modal label is the intended one, its 95 % Clopper-Pearson interval and the
        exact two-sided binomial ``p`` against one half (``df`` NaN). With fewer than 2 runs
        in a group there is no test: ``p`` is NaN (a difference keeps its ``effect``, a
        fraction its interval).
    ``p_perm``
        the exact permutation ``p`` over all relabellings of the runs (difference rows).
    ``p_holm``
        Holm's adjustment of ``p`` over the rows of this table that have a test, the row
        "by construction" left out (NaN for rows without a test).
    ``n_a, n_b``
        runs in each group (gait rows: ``n_a`` runs with rollouts, ``n_b`` <NA>).
    ``hits``
        gait rows: runs with the intended modal gait (<NA> elsewhere).
    ``effect_episode_mean``
        ratio metrics: the difference of the groups' means of the per-run *per-episode*
        means of the ratio, beside the ratio of sums in ``effect`` (NaN for other rows).
    ``verdict``
        "supported", "contradicted", "not resolved", "by construction" or "no data"; in an
        amended family also :data:`SAME_TEST` and "cannot decide at n runs".

    The claims, with the sign the paper expects:

    1. Gait specification speeds up learning (paper Fig. 2): per-run AUC of distance (mean of the
       learning curve), spec - none (+); steps to 90 % of the run's final distance, none - spec
       (+). A run whose smoothed curve never gets to 90 % has no steps value and is left out.
    2. Specification imposes the intended gait (paper Fig. 3), with ``rollouts`` only: the gallop
       map's runs move left and right in phase by construction (it copies the left legs'
       commands to the right legs; the row is shown, not tested, and which in-phase rhythm
       comes out, bound, pronk or pairs at different rates, is left to the gait table); the
       trot map's runs are "trot-like"; with no specification, most runs are NOT one clean
       symmetric gait (bound, pronk or trot-like).
    3. Final distance at v3 (paper Fig. 4): trot - gallop (+).
    4. Final distance at v5 (paper Fig. 4): gallop - trot (+).
    5. Gallop uses less energy than trot at v3 and v5 (paper Fig. 4): gallop - trot (-) under the
       paper's energy index (Eq. 3; a sum over a fixed number of steps), energy per metre,
       index per metre and cost of transport.
    6. More spring effect, more performance and less energy (paper Fig. 5): final distance max - min,
       max - default and default - min (+); energy max - min (-) under the four energies.
    """
    if gait_rule not in GAIT_RULES:
        raise ValueError(f"gait_rule must be one of {list(GAIT_RULES)}, got {gait_rule!r}")
    if gait_rule == "modal" and phase_band is not None:
        raise ValueError("phase_band applies to gait_rule='phase' only")
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {list(FAMILIES)}, got {family!r}")
    if energy_rate not in ENERGY_RATES:
        raise ValueError(f"energy_rate must be one of {list(ENERGY_RATES)}, got {energy_rate!r}")
    if energy_rate == "control" and physics_energy is not None:
        raise ValueError("physics_energy applies to energy_rate='physics' or 'control-replay' only")
    if energy_rate != "control" and physics_energy is None:
        raise ValueError(
            f"energy_rate={energy_rate!r} needs physics_energy, a physics_energy_table of the runs "
            "(load_physics_energy(results_dir=...) reads the shipped one)"
        )
    _check_inputs(history, rollouts, window, alpha)
    power = None if physics_energy is None else _power_finals(history, physics_energy, energy_rate)
    if gait_rule == "modal":
        gait = None if rollouts is None else _gait_rows(history, rollouts)
        return _table(history, gait, window, alpha, CLAIMS_COLUMNS, family, power, energy_rate)
    gait = None
    if rollouts is not None:
        gait = _phase_gait_rows(history, rollouts, phase_table(rollouts, band=phase_band), window)
    return _table(history, gait, window, alpha, PHASE_CLAIMS_COLUMNS, family, power, energy_rate)


def _check_inputs(history: Any, rollouts: Any, window: int, alpha: float) -> None:
    if not isinstance(history, pd.DataFrame):
        raise ValueError(f"history must be a pandas DataFrame (load_history), got {type(history).__name__}")
    if rollouts is not None and not isinstance(rollouts, Mapping):
        raise ValueError(f"rollouts must be a mapping of run id to rollouts or None, got {type(rollouts).__name__}")
    integer("window", window)
    finite_number("alpha", alpha, above=0, below=1)
    check_pooling(history)  # one table, one setting per condition: never two learners pooled


#: The ``statistic`` of the power rows under each energy rate other than the control rate.
_POWER_STATISTIC = {
    "physics": "final evaluation, physics rate",
    "control-replay": "final evaluation, control rate (replayed)",
}
#: The columns of a :func:`physics_energy_table` that :func:`claims_table` reads per rate.
_RATE_SUFFIX = {"physics": "_physics", "control-replay": ""}


def _power_finals(history: pd.DataFrame, table: Any, rate: str) -> dict[str, pd.DataFrame]:
    """The run-level values of :data:`POWER_METRICS` from a :func:`physics_energy_table`, as
    :func:`run_finals` gives them (``run_id, condition, value, episode_mean``)."""
    if not isinstance(table, pd.DataFrame):
        raise ValueError(f"physics_energy must be a DataFrame (physics_energy_table), got {type(table).__name__}")
    suffix = _RATE_SUFFIX[rate]
    needed = ["run_id", *(f"{m}{suffix}{end}" for m in POWER_METRICS for end in ("", "_episode_mean"))]
    missing = [c for c in needed if c not in table.columns]
    if missing:
        raise ValueError(f"physics_energy lacks columns {missing}; make it with physics_energy_table")
    if table["run_id"].duplicated().any():
        raise ValueError(
            f"physics_energy lists runs twice: {sorted(set(table.loc[table['run_id'].duplicated(), 'run_id']))}"
        )
    runs = history.drop_duplicates("run_id")[["run_id", "condition"]].sort_values("run_id")
    absent = sorted(set(runs["run_id"]) - set(table["run_id"]))
    if absent:
        shown = ", ".join(absent[:5]) + (f" and {len(absent) - 5} more" if len(absent) > 5 else "")
        raise ValueError(
            f"physics_energy lacks {len(absent)} run(s) of the history ({shown}); "
            "compute them with physics_energy_table (scripts/physics_energy_table.py)"
        )
    merged = runs.merge(table[needed], on="run_id", how="left", validate="one_to_one")
    return {
        metric: pd.DataFrame(
            {
                "run_id": merged["run_id"].to_numpy(),
                "condition": merged["condition"].to_numpy(),
                "value": merged[f"{metric}{suffix}"].to_numpy(dtype=float),
                "episode_mean": merged[f"{metric}{suffix}_episode_mean"].to_numpy(dtype=float),
            }
        )
        for metric in POWER_METRICS
    }


def _amended_verdicts(out: pd.DataFrame, alpha: float) -> list[Any]:
    """The verdicts the amended family names before Holm (rule 1 of the plan's amendment):
    :data:`SAME_TEST` for a cost-of-transport row whose work-per-metre row compares the same
    conditions with the same ``p``, "cannot decide at n runs" for a row whose smallest
    attainable ``p`` is above ``alpha``; the others as given (None: judged by Holm)."""
    given = list(out["verdict"])
    p = out["p"].to_numpy(dtype=float)
    for i, row in enumerate(out.to_dict("records")):
        if isinstance(given[i], str) or not math.isfinite(p[i]):
            continue
        if row["metric"] == "cost_of_transport":
            partner = out[
                (out["metric"] == "energy_per_metre")
                & (out["claim"] == row["claim"])
                & (out["comparison"] == row["comparison"])
                & (out["experiment"] == row["experiment"])
            ]
            if len(partner) == 1:
                q = float(partner["p"].iloc[0])
                if math.isfinite(q) and math.isclose(q, p[i], rel_tol=1e-9, abs_tol=1e-300):
                    given[i] = SAME_TEST
                    continue
                warnings.warn(
                    f"the cost-of-transport row {row['claim']!r} ({row['comparison']}) has p {p[i]:.6g}, its "
                    f"work-per-metre row {q:.6g}: not the same test, so it stays in the family",
                    stacklevel=4,
                )
        n_b = None if pd.isna(row["n_b"]) else int(row["n_b"])
        floor = smallest_attainable_p(str(row["test"]), int(row["n_a"]), n_b, float(row["null"]))
        if math.isfinite(floor) and floor > alpha:
            given[i] = cannot_decide(int(row["n_a"]) if n_b is None else min(int(row["n_a"]), n_b))
    return given


def _table(
    history: pd.DataFrame,
    gait_rows: list[dict[str, Any]] | None,
    window: int,
    alpha: float,
    columns: Sequence[str] = CLAIMS_COLUMNS,
    family: str = "original",
    power: Mapping[str, pd.DataFrame] | None = None,
    energy_rate: str = "control",
) -> pd.DataFrame:
    """The claims table with ``gait_rows`` after the convergence rows (none without them);
    ``power`` replaces the history's run-level values of the power metrics."""
    rows: list[dict[str, Any]] = []
    conv = convergence(history, "distance", 0.9, window)
    none, gallop3, trot3 = "none-v3-default", "gallop-v3-default", "trot-v3-default"
    gallop5, trot5 = "gallop-v5-default", "trot-v5-default"
    smin, smax = "gallop-v3-min", "gallop-v3-max"
    for spec, name in ((gallop3, "gallop"), (trot3, "trot")):
        rows.append(
            _diff_row(
                f"{name} specification speeds up learning (AUC)",
                "gait-spec",
                conv,
                "auc",
                "distance",
                "auc",
                spec,
                none,
                +1,
            )
        )
    for spec, name in ((gallop3, "gallop"), (trot3, "trot")):
        rows.append(
            _diff_row(
                f"{name} specification reaches 90 % of its final distance sooner",
                "gait-spec",
                conv,
                "steps_to_fraction",
                "distance",
                "steps_to_fraction",
                none,
                spec,
                +1,
            )
        )
    if gait_rows is not None:
        rows.extend(gait_rows)
    finals = {m: run_finals(history, m, window) for m in ("distance", *ENERGY_METRICS)}
    if power is not None:
        finals.update(power)

    def final_row(claim: str, experiment: str, metric: str, a: str, b: str, sign: int) -> dict[str, Any]:
        episode = "episode_mean" if metric in RATIO_METRICS else None
        statistic = _POWER_STATISTIC[energy_rate] if power is not None and metric in POWER_METRICS else "final"
        return _diff_row(claim, experiment, finals[metric], "value", metric, statistic, a, b, sign, episode)

    rows.append(
        final_row("trot runs slightly farther than gallop at speed 3", "trot-gallop", "distance", trot3, gallop3, 1)
    )
    rows.append(final_row("gallop runs farther than trot at speed 5", "trot-gallop", "distance", gallop5, trot5, 1))
    for metric in ENERGY_METRICS:
        for g, t, speed in ((gallop3, trot3, 3), (gallop5, trot5, 5)):
            rows.append(
                final_row(f"gallop uses less energy than trot at speed {speed}", "trot-gallop", metric, g, t, -1)
            )
    for a, b, what in (
        (smax, smin, "max than min"),
        (smax, gallop3, "max than default"),
        (gallop3, smin, "default than min"),
    ):
        rows.append(final_row(f"more spring effect runs farther ({what})", "springs", "distance", a, b, +1))
    for metric in ENERGY_METRICS:
        rows.append(final_row("more spring effect uses less energy (max than min)", "springs", metric, smax, smin, -1))

    out = pd.DataFrame(rows, columns=list(columns))
    named = _amended_verdicts(out, alpha) if family == "amended" else list(out["verdict"])
    in_family = np.array([not isinstance(v, str) for v in named], dtype=bool) & np.isfinite(
        out["p"].to_numpy(dtype=float)
    )
    p_holm = np.full(len(out), math.nan)
    p_holm[in_family] = holm(out.loc[in_family, "p"].to_numpy(dtype=float))
    out["p_holm"] = p_holm
    out["verdict"] = [
        given if isinstance(given, str) else verdict(float(e), float(ph), int(s), float(nl), alpha)
        for given, e, ph, s, nl in zip(named, out["effect"], out["p_holm"], out["expected_sign"], out["null"])
    ]
    for column in ("n_a", "n_b", "hits", "ambiguous", "excluded"):
        if column in out.columns:
            out[column] = out[column].astype("Int64")
    if family == "amended":
        out["in_family"] = in_family
    return out


# --------------------------------------------------------------------------- the amended rules


def gait_band_sensitivity(
    history: pd.DataFrame,
    rollouts: Mapping[str, Sequence[Rollout]],
    bands: Sequence[float] | None = None,
    window: int = FINAL_EVALUATIONS,
    alpha: float = ALPHA,
    family: str = "original",
) -> pd.DataFrame:
    """Each gait row's verdict under the phase rule as the band half-width changes (the plan's
    amendment of 2026-12-19, rule 2: the verdict at 0.1 is the one that counts).

    For each band of ``bands`` (default :data:`~quadlab.measure.gait_analysis.SENSITIVITY_BANDS`,
    0.05 to 0.15 stride) the whole table is judged again with ``gait_rule="phase"`` at that
    band, so each verdict's ``p_holm`` is adjusted over that table's family; the phase
    intervals are measured once. One row per gait row and band: ``claim, band, n_a`` (moving
    runs), ``hits, ambiguous, excluded, effect, ci_lo, ci_hi, p, p_holm, verdict``. ``family``
    as in :func:`claims_table` (``"amended"``: rule 1's family, in which a gait row of fewer than
    6 moving runs cannot decide).
    """
    from quadlab.measure.gait_analysis import SENSITIVITY_BANDS

    if family not in FAMILIES:
        raise ValueError(f"family must be one of {list(FAMILIES)}, got {family!r}")
    _check_inputs(history, rollouts, window, alpha)
    if not isinstance(rollouts, Mapping):
        raise ValueError("rollouts are needed for the gait rows (a mapping of run id to rollouts)")
    bands = SENSITIVITY_BANDS if bands is None else tuple(bands)
    phases = phase_table(rollouts)
    columns = ["claim", "band", "n_a", "hits", "ambiguous", "excluded", "effect", "ci_lo", "ci_hi", "p", "p_holm"]
    frames = []
    for band in bands:
        gait = _phase_gait_rows(history, rollouts, relabel_phases(phases, band), window)
        table = _table(history, gait, window, alpha, PHASE_CLAIMS_COLUMNS, family)
        rows = table[table["test"] == "binomial"].assign(band=float(band))
        frames.append(rows[[*columns, "verdict"]])
    if not frames:
        return pd.DataFrame(columns=[*columns, "verdict"])
    return pd.concat(frames, ignore_index=True)


def _prefix(r: Rollout, steps: int) -> Rollout:
    """The first ``steps`` control steps of a rollout (an episode cut short never diverged)."""
    import dataclasses

    if steps >= r.steps:
        return r
    cut: dict[str, Any] = {
        name: None if getattr(r, name) is None else getattr(r, name)[:steps]
        for name in (
            "velocity", "x_position", "torso_height", "ctrl", "torque", "joint_power", "foot_contact",
            "foot_force", "reward", "foot_contact_substeps", "foot_force_substeps", "joint_power_substeps",
        )
    }  # fmt: skip
    return dataclasses.replace(r, unstable=False, **cut)


#: Columns of :func:`replay_physics_energy`.
PHYSICS_ENERGY_COLUMNS: tuple[str, ...] = (
    "run_id",
    "episode",
    "eval_seed",
    "steps",
    "mass",
    "matched",
    "problem",
    "distance",
    "distance_stored",
    "positive_work",
    "positive_work_stored",
    "positive_work_physics",
    "abs_work",
    "abs_work_physics",
    "energy_per_metre",
    "energy_per_metre_physics",
    "cost_of_transport",
    "cost_of_transport_physics",
)


def replay_physics_energy(
    run_dir: str | Path, episodes: Sequence[int] | None = None, max_steps: int | None = None
) -> pd.DataFrame:
    """A run's energy at the physics rate, from a replay of its final evaluation episodes.

    The rollout files hold the joint power once per control step only, so the physics-rate
    work (:func:`quadlab.measure.metrics.physics_rate_energy`) needs the episodes run again:
    the saved policy, the run's configuration and the evaluation seeds, with one torch thread
    as the shipped runs used (set for the replay and put back after), as
    :func:`quadlab.analysis.replay.replay_run` does. ``episodes`` picks final evaluation
    episodes (default all), ``max_steps`` cuts each replay short (for a quick check; the
    stored episode is then compared over the same steps).

    One row per episode (:data:`PHYSICS_ENERGY_COLUMNS`; ``mass`` is the model's, kg):
    ``matched`` says whether the replay reproduced the stored episode (contacts, velocity at
    float32, controls at int8, length and ending, as :func:`~quadlab.analysis.replay.replay_run`
    demands; ``problem`` says how it differs otherwise), ``distance``, and each of
    ``positive_work, abs_work, energy_per_metre, cost_of_transport`` at the control rate (as
    the history computes them) and with ``_physics`` at the physics rate. Where ``matched`` is
    False the numbers describe the replayed episode, not the stored one: on another machine
    than the one that recorded them most shipped runs drift from their recordings in the last
    bits of the physics, and ``distance_stored`` and ``positive_work_stored`` (the stored
    episode's, over the same steps, from its float16 power) show how far. The folder is
    verified first (:func:`quadlab.runs.results.verify_run`).
    """
    import torch

    from quadlab.analysis.replay import _differs
    from quadlab.measure.metrics import physics_rate_energy, rollout_metrics
    from quadlab.measure.rollout import load_rollouts, run_episode
    from quadlab.runs.config import RunConfig, eval_seed, make_env
    from quadlab.runs.results import load_policy, verify_run

    folder = Path(run_dir)
    manifest = verify_run(folder)
    cfg = RunConfig.from_dict(manifest["config"])
    stored = load_rollouts(folder / "rollouts.npz")
    which = list(range(len(stored))) if episodes is None else [int(k) for k in episodes]
    bad = [k for k in which if not 0 <= k < len(stored)]
    if bad:
        raise ValueError(f"episodes must be in 0..{len(stored) - 1} (rollouts.npz holds {len(stored)}), got {bad}")
    if max_steps is not None:
        integer("max_steps", max_steps)
    policy = load_policy(folder)
    env = make_env(cfg)
    threads = torch.get_num_threads()
    torch.set_num_threads(int((manifest.get("timings") or {}).get("torch_threads") or 1))
    rows = []
    try:
        for k in which:
            seed = eval_seed(cfg.seed, k)
            new, _ = run_episode(policy, env, seed=seed, max_steps=max_steps)
            old = stored[k] if max_steps is None else _prefix(stored[k], max_steps)
            problem = _differs(new, old)
            control, physics, kept = rollout_metrics(new), physics_rate_energy(new), rollout_metrics(old)
            row: dict[str, Any] = {
                "run_id": folder.name,
                "episode": k,
                "eval_seed": seed,
                "steps": new.steps,
                "mass": new.mass,
                "matched": problem is None,
                "problem": problem,
                "distance": control["distance"],
                "distance_stored": kept["distance"],
                "positive_work_stored": kept["positive_work"],
            }
            for name in ("positive_work", "abs_work", "energy_per_metre", "cost_of_transport"):
                row[name], row[f"{name}_physics"] = control[name], physics[name]
            rows.append(row)
    finally:
        torch.set_num_threads(threads)
    return pd.DataFrame(rows, columns=list(PHYSICS_ENERGY_COLUMNS))


# --------------------------------------------------------------------------- energy at the physics rate, per run

#: Columns of :func:`physics_energy_table`, one row per run. ``episodes`` final evaluation
#: episodes were replayed (``episodes_matched`` of them bit for bit, see
#: :func:`replay_physics_energy`); ``distance`` and ``positive_work`` are means over them, of
#: the replay (``_stored``: of the stored episodes, from their float16 power); the ratios are
#: ratios of sums over them, the ``_episode_mean`` columns the mean of each episode's ratio
#: (episodes without forward distance left out), at the control rate and with ``_physics`` at
#: the physics rate.
PHYSICS_TABLE_COLUMNS: tuple[str, ...] = (
    "run_id",
    "condition",
    "learner",
    "seed",
    "episodes",
    "episodes_matched",
    "steps",
    "mass",
    "distance",
    "distance_stored",
    "positive_work",
    "positive_work_physics",
    "positive_work_stored",
    "energy_per_metre",
    "energy_per_metre_physics",
    "cost_of_transport",
    "cost_of_transport_physics",
    "energy_per_metre_episode_mean",
    "energy_per_metre_physics_episode_mean",
    "cost_of_transport_episode_mean",
    "cost_of_transport_physics_episode_mean",
)
#: Where the shipped runs' table lives, in the repository (``scripts/physics_energy_table.py``
#: writes it): not under ``results/``, whose every folder is a run.
PHYSICS_ENERGY_DIR = Path(__file__).resolve().parents[2] / "book" / "data" / "physics_energy"
PHYSICS_ENERGY_CSV, PHYSICS_ENERGY_META = "physics_energy.csv", "physics_energy.json"
#: Version of the table's files; :func:`load_physics_energy` reads only this one.
PHYSICS_ENERGY_FORMAT = 1
#: The protocol the metadata records (what each row is made of).
PHYSICS_ENERGY_PROTOCOL: dict[str, Any] = {
    "policy": "each run's final policy (policy.pt, loaded without pickles), deterministic actions",
    "episodes": "the final evaluation's episodes: the run's eval_episodes (3 for the shipped runs), "
    "the episodes rollouts.npz holds",
    "eval_seeds": "1000000 + 1000 x run seed + episode (quadlab.runs.config.eval_seed)",
    "torch_threads": "the run's manifest timings.torch_threads (1 for the shipped runs)",
    "episode_steps": "the run's episode_steps (1000 control steps of 0.05 s)",
    "physics_rate": "joint power torque x (angle change over each physics step of 0.01 s) / 0.01 s; "
    "positive work = sum over steps, physics steps and joints of max(power, 0) x 0.01 s",
    "control_rate": "the same episodes' joint power over each control step of 0.05 s, as the history",
    "ratios": "energy_per_metre = summed positive work / summed distance; cost_of_transport = the same "
    "over the model's weight m g; _episode_mean: the mean of the episodes' own ratios",
}


def _run_folders_of(results_dir: Path, runs: Sequence[str] | None) -> list[Path]:
    if not results_dir.is_dir():
        raise ValueError(f"results_dir must be a folder of run folders, got {str(results_dir)!r}")
    if runs is None:  # a sweep's locks and half-written runs are hidden; a run has a manifest
        return sorted(p for p in results_dir.iterdir() if not p.name.startswith(".") and (p / "manifest.json").exists())
    if isinstance(runs, str):
        raise ValueError(f"runs must be a list of run ids, got the string {runs!r}")
    folders = [results_dir / str(r) for r in runs]
    missing = [f.name for f in folders if not (f / "manifest.json").is_file()]
    if missing:
        raise ValueError(f"no run folder with a manifest in {results_dir} for {missing}")
    if len(set(folders)) != len(folders):
        raise ValueError("runs lists a run twice")
    return sorted(folders)


def _physics_row(folder: Path) -> dict[str, Any]:
    """One run's row of :func:`physics_energy_table`."""
    from quadlab.runs.config import RunConfig
    from quadlab.runs.errors import ResultMismatch, learner_of
    from quadlab.runs.results import read_manifest

    manifest = read_manifest(folder)
    cfg = RunConfig.from_dict(manifest["config"])
    episodes = replay_physics_energy(folder)
    if len(episodes) != cfg.eval_episodes:
        raise ResultMismatch(
            f"{folder.name}: rollouts.npz holds {len(episodes)} episodes, its configuration evaluates "
            f"{cfg.eval_episodes}"
        )
    masses = set(episodes["mass"])
    if len(masses) != 1:
        raise ResultMismatch(f"{folder.name}: its episodes' models weigh {sorted(masses)} kg")
    mass = float(masses.pop())
    dist = episodes["distance"].to_numpy(dtype=float)
    total = float(dist.sum())
    moving = dist > 0
    row: dict[str, Any] = {
        "run_id": folder.name,
        "condition": cfg.condition,
        "learner": learner_of(manifest["config"]),
        "seed": cfg.seed,
        "episodes": len(episodes),
        "episodes_matched": int(episodes["matched"].sum()),
        "steps": int(episodes["steps"].sum()),
        "mass": mass,
    }
    for name in ("distance", "distance_stored", "positive_work", "positive_work_physics", "positive_work_stored"):
        row[name] = float(episodes[name].mean())
    for suffix in ("", "_physics"):
        work = episodes[f"positive_work{suffix}"].to_numpy(dtype=float)
        for metric, weight in (("energy_per_metre", 1.0), ("cost_of_transport", mass * G)):
            row[f"{metric}{suffix}"] = float(work.sum()) / (weight * total) if total > 0 else math.nan
            ratio = work[moving] / (weight * dist[moving])
            row[f"{metric}{suffix}_episode_mean"] = float(ratio.mean()) if ratio.size else math.nan
    return row


def physics_energy_table(
    results_dir: str | Path,
    runs: Sequence[str] | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> pd.DataFrame:
    """Each run's energy at the physics rate beside the control rate, from its final policy
    (the analysis plan's amendment of 2026-12-19, rule 4): one row per run
    (:data:`PHYSICS_TABLE_COLUMNS`), sorted by run id.

    For every run folder of ``results_dir`` (those with a manifest; ``runs`` picks run ids)
    the final evaluation's episodes are replayed with the run's final policy
    (:func:`replay_physics_energy`: verified first, its evaluation seeds, its torch threads;
    :data:`PHYSICS_ENERGY_PROTOCOL`), and their positive work, work per metre and cost of
    transport are summed at the physics rate and at the control rate of the same episodes.
    ``episodes_matched`` counts the episodes the replay reproduced bit for bit; where it is
    below ``episodes`` the numbers are the replay's (this machine's physics drifts from the
    recording's in its last bits), and ``distance_stored``, ``positive_work_stored`` say how
    far the recorded episodes lie. ``progress(i, n, run_id)`` is called after each run.
    Slow: a few seconds a run (three episodes of 1000 steps; the 164 shipped runs take 8-13 minutes).
    """
    folders = _run_folders_of(Path(results_dir), runs)
    rows = []
    for i, folder in enumerate(folders):
        rows.append(_physics_row(folder))
        if progress is not None:
            progress(i + 1, len(folders), folder.name)
    out = pd.DataFrame(rows, columns=list(PHYSICS_TABLE_COLUMNS))
    for column in ("seed", "episodes", "episodes_matched", "steps"):
        out[column] = out[column].astype("int64")
    for column in PHYSICS_TABLE_COLUMNS[7:]:
        out[column] = out[column].astype(float)
    return out


def write_physics_energy(
    table: pd.DataFrame,
    results_dir: str | Path,
    folder: str | Path | None = None,
    wall_s: float | None = None,
) -> dict[str, Any]:
    """Write a :func:`physics_energy_table` as ``physics_energy.csv`` and its metadata
    ``physics_energy.json`` into ``folder`` (default :data:`PHYSICS_ENERGY_DIR`); return the
    metadata: the format, the CSV's SHA-256, the quadlab version, git commit, packages and
    platform of the code that replayed the runs, the date, ``wall_s`` (how long it took), the
    protocol (:data:`PHYSICS_ENERGY_PROTOCOL`) and, per run, the SHA-256 of its
    ``manifest.json`` in ``results_dir`` (what :func:`load_physics_energy` checks). Each file is
    written atomically, the metadata last."""
    import platform

    from quadlab.runs.provenance import git_commit, package_versions, quadlab_version, timestamp
    from quadlab.util.io import atomic_write_bytes, atomic_write_json, sha256

    if not isinstance(table, pd.DataFrame) or list(table.columns) != list(PHYSICS_TABLE_COLUMNS):
        raise ValueError("table must be a physics_energy_table (its columns, in order)")
    results_dir = Path(results_dir)
    runs = {}
    for run_id in table["run_id"]:
        manifest = results_dir / str(run_id) / "manifest.json"
        if not manifest.is_file():
            raise ValueError(f"{run_id}: no manifest.json in {results_dir}")
        runs[str(run_id)] = sha256(manifest)
    # floats as their shortest exact repr: the cost of transport must stay the work per metre
    # over m g to the last bit, or its row's p drifts from the work-per-metre row's
    data = table.to_csv(index=False, lineterminator="\n").encode()
    target = PHYSICS_ENERGY_DIR if folder is None else Path(folder)
    atomic_write_bytes(target / PHYSICS_ENERGY_CSV, data)
    meta = {
        "format": PHYSICS_ENERGY_FORMAT,
        "what": "per run: final evaluation episodes replayed with the final policy, positive work, work per "
        "metre and cost of transport at the physics rate and at the control rate "
        "(quadlab.analysis.claims.physics_energy_table)",
        "file": PHYSICS_ENERGY_CSV,
        "sha256": hashlib.sha256(data).hexdigest(),
        "columns": list(PHYSICS_TABLE_COLUMNS),
        "quadlab_version": quadlab_version(),
        "git_commit": git_commit(),
        "packages": package_versions(),
        "platform": platform.platform(),
        "created": timestamp(),
        "wall_s": None if wall_s is None else round(float(wall_s), 1),
        "protocol": PHYSICS_ENERGY_PROTOCOL,
        "runs": runs,
    }
    atomic_write_json(target / PHYSICS_ENERGY_META, meta)
    return meta


def load_physics_energy(folder: str | Path | None = None, results_dir: str | Path | None = None) -> pd.DataFrame:
    """A :func:`physics_energy_table` written by :func:`write_physics_energy` (default: the
    shipped one, :data:`PHYSICS_ENERGY_DIR`), checked against the runs it describes.

    Raises :class:`~quadlab.runs.errors.ResultMismatch` naming what does not match: metadata
    of another format, a CSV whose SHA-256 is not the metadata's or whose runs or columns are
    not the metadata's, and any run whose folder in ``results_dir`` (default: the shipped
    results, :func:`~quadlab.analysis.shipped.results_root`, as ``quadlab claims`` passes it) is missing or has a
    ``manifest.json`` other than the one the table was computed from (the run was retrained or
    altered since). FileNotFoundError when the files are not there.
    """
    from quadlab.runs.errors import ResultMismatch
    from quadlab.util.io import sha256

    source = PHYSICS_ENERGY_DIR if folder is None else Path(folder)
    meta_path, csv_path = source / PHYSICS_ENERGY_META, source / PHYSICS_ENERGY_CSV
    for path in (meta_path, csv_path):
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such file; write it with scripts/physics_energy_table.py")
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except ValueError as err:
        raise ResultMismatch(f"{meta_path.name} does not read as JSON ({err})") from None
    if not isinstance(meta, dict) or meta.get("format") != PHYSICS_ENERGY_FORMAT:
        got = meta.get("format") if isinstance(meta, dict) else type(meta).__name__
        raise ResultMismatch(f"{meta_path.name} has format {got!r}, this quadlab reads {PHYSICS_ENERGY_FORMAT}")
    data = csv_path.read_bytes()
    if hashlib.sha256(data).hexdigest() != meta.get("sha256"):
        raise ResultMismatch(
            f"{csv_path.name} has checksum {hashlib.sha256(data).hexdigest()[:12]}..., its metadata records "
            f"{str(meta.get('sha256'))[:12]}...; the table was altered"
        )
    text, whole = ("run_id", "condition", "learner"), ("seed", "episodes", "episodes_matched", "steps")
    try:
        table = pd.read_csv(
            io.BytesIO(data),
            dtype={c: str if c in text else "int64" if c in whole else float for c in PHYSICS_TABLE_COLUMNS},
        )
    except ValueError as err:
        raise ResultMismatch(f"{csv_path.name} does not read as a physics-rate energy table ({err})") from None
    if list(table.columns) != list(PHYSICS_TABLE_COLUMNS) or meta.get("columns") != list(PHYSICS_TABLE_COLUMNS):
        raise ResultMismatch(
            f"{csv_path.name} has columns {list(table.columns)}, expected {list(PHYSICS_TABLE_COLUMNS)}"
        )
    runs = meta.get("runs")
    if not isinstance(runs, dict) or sorted(runs) != sorted(table["run_id"]):
        raise ResultMismatch(f"{csv_path.name} lists other runs than {meta_path.name} records")
    if results_dir is None:  # the shipped results live above this layer (quadlab.analysis.shipped)
        raise ValueError("load_physics_energy needs results_dir: the results folder the table describes")
    root = Path(results_dir)
    bad = []
    for run_id, digest in sorted(runs.items()):
        manifest = root / run_id / "manifest.json"
        if not manifest.is_file():
            bad.append(f"{run_id} (not in {root})")
        elif sha256(manifest) != digest:
            bad.append(f"{run_id} (manifest.json is not the one the table was computed from)")
    if bad:
        shown = "; ".join(bad[:5]) + (f"; and {len(bad) - 5} more" if len(bad) > 5 else "")
        raise ResultMismatch(
            f"the physics-rate energy table {csv_path} does not match the runs it describes: {shown}; "
            "compute it again with scripts/physics_energy_table.py"
        )
    return table
