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
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from quadlab.analysis.curves import check_pooling, convergence, per_run_curves
from quadlab.analysis.gait_runs import gait_labels, modal_labels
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


# --------------------------------------------------------------------------- the table


def claims_table(
    history: pd.DataFrame,
    rollouts: Mapping[str, Sequence[Rollout]] | None = None,
    window: int = FINAL_EVALUATIONS,
    alpha: float = ALPHA,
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
        "supported", "contradicted", "not resolved", "by construction" or "no data".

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
    if not isinstance(history, pd.DataFrame):
        raise ValueError(f"history must be a pandas DataFrame (load_history), got {type(history).__name__}")
    if rollouts is not None and not isinstance(rollouts, Mapping):
        raise ValueError(f"rollouts must be a mapping of run id to rollouts or None, got {type(rollouts).__name__}")
    integer("window", window)
    alpha = finite_number("alpha", alpha, above=0, below=1)
    check_pooling(history)  # one table, one setting per condition: never two learners pooled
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
    if rollouts is not None:
        rows.extend(_gait_rows(history, rollouts))
    finals = {m: run_finals(history, m, window) for m in ("distance", *ENERGY_METRICS)}

    def final_row(claim: str, experiment: str, metric: str, a: str, b: str, sign: int) -> dict[str, Any]:
        episode = "episode_mean" if metric in RATIO_METRICS else None
        return _diff_row(claim, experiment, finals[metric], "value", metric, "final", a, b, sign, episode)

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

    out = pd.DataFrame(rows, columns=list(CLAIMS_COLUMNS))
    in_family = out["verdict"].isna().to_numpy() & np.isfinite(out["p"].to_numpy(dtype=float))
    p_holm = np.full(len(out), math.nan)
    p_holm[in_family] = holm(out.loc[in_family, "p"].to_numpy(dtype=float))
    out["p_holm"] = p_holm
    out["verdict"] = [
        given if isinstance(given, str) else verdict(float(e), float(ph), int(s), float(nl), alpha)
        for given, e, ph, s, nl in zip(out["verdict"], out["effect"], out["p_holm"], out["expected_sign"], out["null"])
    ]
    for column in ("n_a", "n_b", "hits"):
        out[column] = out[column].astype("Int64")
    return out
