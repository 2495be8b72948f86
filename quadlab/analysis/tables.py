"""Tables of results, claims and settings: the numbers a page or the CLI shows, as compact tables.

=================================  ==========================================================
function                           what it gives
=================================  ==========================================================
:func:`per_run_final`              each run's final values (mean, or median, min or max, of
                                   the episodes of its last evaluations)
:func:`final_table`                per condition: seeds, mean and standard deviation across
                                   seeds of the final values
:func:`convergence_table`          steps to 90 %, AUC and final value per condition, with CIs
:func:`claims_view`                rows of the claims table, compact enough for a page
:func:`claims_text`                a claims table as aligned plain text (``quadlab claims``)
:func:`verdict_counts`             how many claims rows have each verdict
:func:`sac_settings_table`         the reference SAC settings, read from :class:`~quadlab.runs.config.RunConfig`
:func:`left_joint_table`           the joint table of the six left joints
=================================  ==========================================================
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from quadlab.runs.config import RunConfig
from quadlab.sim.model import JOINT_NAMES, build_model

#: Final values are the mean of each run's last ``FINAL_WINDOW`` evaluations, as in
#: :func:`quadlab.analysis.claims_table <quadlab.analysis.claims.claims_table>`.
FINAL_WINDOW = 10


#: Metrics of the final-values tables, in display order.
FINAL_METRICS: tuple[str, ...] = (
    "distance",
    "mean_speed",
    "energy_index",
    "positive_work",
    "energy_per_metre",
    "cost_of_transport",
)
#: How :func:`per_run_final` may summarise a run's final episodes.
EPISODE_STATISTICS: tuple[str, ...] = ("mean", "median", "min", "max")


# --------------------------------------------------------------------------- final values


def per_run_final(
    history: pd.DataFrame, metrics: Sequence[str] = FINAL_METRICS, window: int = FINAL_WINDOW, statistic: str = "mean"
) -> pd.DataFrame:
    """One row per run: ``run_id, condition, seed`` and each metric summarised over the
    episodes of the run's last ``window`` evaluations (NaN episodes left out).

    ``statistic`` is how the episodes are summarised: ``"mean"`` (the final values of the
    claims table), or ``"median"``, ``"min"`` or ``"max"`` to see whether one odd episode
    (a fall, a stall) drives a run's mean.
    """
    from quadlab.analysis import final_values

    if statistic not in EPISODE_STATISTICS:
        raise ValueError(f"statistic must be one of {list(EPISODE_STATISTICS)}, got {statistic!r}")
    columns = ["run_id", "condition", "seed", *metrics]
    if history.empty:
        return pd.DataFrame(columns=columns)
    out: pd.DataFrame | None = None
    for metric in metrics:
        fv = final_values(history, metric, window)
        grouped = fv.groupby(["run_id", "condition", "seed"], sort=True)["value"]
        values = grouped.agg(statistic).rename(metric)
        out = values.to_frame() if out is None else out.join(values, how="outer")
    if out is None:  # no metrics asked for
        return pd.DataFrame(columns=columns)
    return out.reset_index()[columns]


def lagging_runs(history: pd.DataFrame, metric: str = "distance", fraction: float = 0.5) -> pd.DataFrame:
    """The runs whose final ``metric`` (mean over the episodes of their last evaluations, as
    :func:`per_run_final`) is below ``fraction`` of the median of their condition's runs: the
    seeds that did not learn what the others did. Columns ``run_id, condition, seed, <metric>,
    condition_median, share`` (of the median), lowest share first. The plan keeps such runs in
    every test (no seed is replaced); this says which they are, since a t-test on a few runs
    feels one of them."""
    from quadlab.analysis.curves import check_pooling
    from quadlab.util.validate import finite_number

    fraction = finite_number("fraction", fraction, above=0, below=1)
    check_pooling(history)
    finals = per_run_final(history, metrics=(metric,))
    columns = ["run_id", "condition", "seed", metric, "condition_median", "share"]
    if finals.empty:
        return pd.DataFrame(columns=columns)
    finals["condition_median"] = finals.groupby("condition")[metric].transform("median")
    finals["share"] = finals[metric] / finals["condition_median"]
    low = finals[(finals["condition_median"] > 0) & (finals["share"] < fraction)]
    return low.sort_values(["share", "run_id"], ignore_index=True)[columns]


def final_table(
    history: pd.DataFrame,
    conditions: Sequence[str] | None = None,
    metrics: Sequence[str] = FINAL_METRICS,
    window: int = FINAL_WINDOW,
) -> pd.DataFrame:
    """Per condition (rows in the order of ``conditions``; those without finished runs are
    left out): ``seeds`` and, for each metric, the mean across seeds of the per-run final
    values (:func:`per_run_final`) and their sample standard deviation (``<metric> sd``;
    NaN with one seed)."""
    from quadlab.analysis.curves import check_pooling

    check_pooling(history)
    per_run = per_run_final(history, metrics, window)
    order = list(conditions) if conditions is not None else list(dict.fromkeys(per_run["condition"]))
    rows = []
    for cond in order:
        g = per_run[per_run["condition"] == cond]
        if g.empty:
            continue
        row: dict[str, Any] = {"condition": cond, "seeds": len(g)}
        for metric in metrics:
            values = g[metric].dropna()
            row[metric] = float(values.mean()) if len(values) else math.nan
            row[f"{metric} sd"] = float(values.std(ddof=1)) if len(values) > 1 else math.nan
        rows.append(row)
    columns = ["condition", "seeds", *[c for m in metrics for c in (m, f"{m} sd")]]
    return pd.DataFrame(rows, columns=columns).set_index("condition")


# --------------------------------------------------------------------------- convergence and claims


def _with_ci(est: float, lo: float, hi: float, digits: int) -> str:
    """ "est [lo, hi]"; a dash without an estimate, dashes for an interval there is not
    (e.g. a claims row with one run in a group)."""
    if not math.isfinite(est):
        return "–"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{est:,.{digits}f} [–, –]"
    return f"{est:,.{digits}f} [{lo:,.{digits}f}, {hi:,.{digits}f}]"


def convergence_table(
    history: pd.DataFrame,
    metric: str = "distance",
    labels: Mapping[str, str] | None = None,
    interval: str = "t",
    **kwargs: Any,
) -> pd.DataFrame:
    """:func:`quadlab.analysis.convergence_summary <quadlab.analysis.curves.convergence_summary>`
    as a table to read: one row per condition (named by ``labels`` when given), each estimate
    written "mean [95 % CI]". The interval is Student's t over the runs' values by default
    (``interval="t"``, as the analysis plan computes intervals over runs; a percentile
    bootstrap of three runs is too narrow); ``interval="bootstrap"`` gives the bootstrap.

    Columns: ``seeds``, ``reached 90 %`` (seeds whose smoothed curve got there),
    ``steps to 90 %``, ``AUC`` (mean of the curve over training) and ``final`` (mean of the
    last evaluations). ``kwargs`` go to ``convergence_summary``. Empty without runs.
    """
    from quadlab.analysis import convergence_summary

    summary = convergence_summary(history, metric, interval=interval, **kwargs)
    columns = ["seeds", "reached 90 %", "steps to 90 %", f"AUC ({metric})", f"final ({metric})"]
    rows = {}
    for _, r in summary.iterrows():
        name = (labels or {}).get(r["condition"], r["condition"])
        rows[name] = [
            int(r["n_seeds"]),
            int(r["n_reached"]),
            _with_ci(r["steps_to_fraction"], r["steps_to_fraction_lo"], r["steps_to_fraction_hi"], 0),
            _with_ci(r["auc"], r["auc_lo"], r["auc_hi"], 1),
            _with_ci(r["final"], r["final_lo"], r["final_hi"], 1),
        ]
    table = pd.DataFrame.from_dict(rows, orient="index", columns=columns)
    table.index.name = "condition"
    if labels:
        order = [labels[c] for c in labels if labels[c] in table.index]
        table = table.loc[order + [i for i in table.index if i not in order]]
    return table


def _runs_text(row: Any) -> str:
    """ "a vs b" finished runs of a difference row; "k of n" runs of a gait row."""
    n_a = row["n_a"]
    if pd.isna(row.get("n_b", pd.NA)) and not pd.isna(row.get("hits", pd.NA)):
        return f"{int(row['hits'])} of {int(n_a)}"
    return f"{int(n_a)} vs {int(row['n_b'])}"


def _p_text(p: Any) -> str:
    return f"{p:.3g}" if isinstance(p, (int, float)) and math.isfinite(p) else "–"


def claims_view(claims: pd.DataFrame, digits: int = 3) -> pd.DataFrame:
    """Rows of :func:`quadlab.analysis.claims_table <quadlab.analysis.claims.claims_table>`
    made compact enough for a page: the claim as the index, then ``comparison``,
    ``effect [95 % CI]`` (a dash without data),
    ``runs`` ("a vs b", finished runs on each side; "k of n" runs with the intended gait for
    the gait rows), ``p (Holm)`` (the Holm-adjusted p the verdict rests on; a dash for a row
    without a test) and ``verdict``."""
    rows = []
    for _, r in claims.iterrows():
        rows.append(
            {
                "claim": r["claim"],
                "comparison": r["comparison"],
                "effect [95 % CI]": _with_ci(r["effect"], r["ci_lo"], r["ci_hi"], digits),
                "runs": _runs_text(r),
                "p (Holm)": _p_text(r["p_holm"]),
                "verdict": r["verdict"],
            }
        )
    columns = ["claim", "comparison", "effect [95 % CI]", "runs", "p (Holm)", "verdict"]
    return pd.DataFrame(rows, columns=columns).set_index("claim")


def _number(x: float) -> str:
    return f"{x:.3g}" if isinstance(x, (int, float)) and math.isfinite(x) else "n/a"


#: Columns of :func:`claims_text`, the aligned text table ``quadlab claims`` prints.
CLAIMS_TEXT_COLUMNS: tuple[str, ...] = (
    "claim",
    "metric",
    "comparison",
    "effect",
    "ci_lo",
    "ci_hi",
    "p",
    "p_perm",
    "p_holm",
    "n_a",
    "n_b",
    "verdict",
)


def claims_text(claims: pd.DataFrame, columns: Sequence[str] = CLAIMS_TEXT_COLUMNS, digits: int = 4) -> str:
    """A claims table as aligned plain text, one line per row under a header: text columns
    left-aligned, numbers right-aligned with ``digits`` significant digits, and a dash for
    a missing number (no data, no test, or no second group). Ends with a newline."""
    missing = [c for c in columns if c not in claims.columns]
    if missing:
        raise ValueError(f"claims table lacks columns {missing}; expected the output of quadlab.analysis.claims_table")

    def cell(x: Any) -> str:
        if isinstance(x, str):
            return x
        if x is None or pd.isna(x):
            return "–"
        if isinstance(x, (int, np.integer)):
            return str(int(x))
        return f"{float(x):.{digits}g}"

    numeric = {c: pd.api.types.is_numeric_dtype(claims[c]) for c in columns}
    cells = [[cell(x) for x in claims[c]] for c in columns]
    widths = [max([len(c), *(len(v) for v in col)]) for c, col in zip(columns, cells)]

    def line(values: Sequence[str]) -> str:
        parts = [v.rjust(w) if numeric[c] else v.ljust(w) for c, v, w in zip(columns, values, widths)]
        return "  ".join(parts).rstrip()

    out = [line(list(columns))] + [line([col[i] for col in cells]) for i in range(len(claims))]
    return "\n".join(out) + "\n"


def verdict_counts(claims: pd.DataFrame) -> dict[str, int]:
    """Number of claims rows with each verdict of :data:`quadlab.analysis.VERDICTS <quadlab.analysis.claims.VERDICTS>`
    ("supported", "contradicted", "not resolved", "by construction", "no data"), in that
    order, zeros included."""
    from quadlab.analysis.claims import VERDICTS

    v = claims["verdict"].astype(str)
    return {name: int((v == name).sum()) for name in VERDICTS}


def _opposite_directions(rows: Sequence[Any], alpha: float) -> bool:
    """Whether claims rows of several learners (one per learner, all "not resolved") put their
    effects on opposite sides of the null, with an uncorrected p below ``alpha`` in at least one."""
    if {r["verdict"] for r in rows} != {"not resolved"}:
        return False
    sides = {
        int(np.sign(r["effect"] - r.get("null", 0.0)))
        for r in rows
        if isinstance(r["effect"], (int, float)) and math.isfinite(r["effect"])
    }
    p_values = [r.get("p", math.nan) for r in rows]
    pointed = any(isinstance(p, (int, float)) and math.isfinite(p) and p < alpha for p in p_values)
    return sides >= {1, -1} and pointed


def learners_side_by_side(claims: Mapping[str, pd.DataFrame], digits: int = 3, alpha: float = 0.05) -> pd.DataFrame:
    """The same claims judged for several learners (name -> a :func:`~quadlab.analysis.claims.claims_table` of its
    runs), one row per claim and measure: for each learner ``<name> effect [95 % CI]``,
    ``<name> runs``, ``<name> p (Holm)`` and ``<name> verdict``, then ``learners agree``:
    "no" when the verdicts differ, "same verdict, opposite directions" when no learner
    resolves the row but their effects lie on opposite sides of the null with an uncorrected
    p below ``alpha`` in at least one, "no data" when none has data, and "yes"
    otherwise. Each learner's table is its own Holm family, so a learner with more seeds can
    resolve what another cannot; a claim missing from one learner's table shows as "no data"
    there."""
    if not claims:
        raise ValueError("claims must name at least one learner's claims table")
    keys = ["claim", "metric"]
    frames = []
    for name, table in claims.items():
        view = claims_view(table, digits).reset_index()
        view.insert(1, "metric", table["metric"].to_numpy())
        view = view.drop(columns=["comparison"]).set_index(keys)
        frames.append(view.add_prefix(f"{name} "))
    order = list(dict.fromkeys(k for table in claims.values() for k in zip(table["claim"], table["metric"])))
    side = pd.concat(frames, axis=1).reindex(pd.MultiIndex.from_tuples(order, names=keys))
    verdicts = side[[f"{name} verdict" for name in claims]].fillna("no data")
    side[[f"{name} verdict" for name in claims]] = verdicts
    # no learner with data is no agreement either
    nothing = (verdicts == "no data").all(axis=1)
    agree = np.where(nothing, "no data", np.where(verdicts.nunique(axis=1) == 1, "yes", "no")).astype(object)
    indexed = {name: table.set_index(keys) for name, table in claims.items()}
    for i, key in enumerate(side.index):
        if agree[i] != "yes" or not all(key in t.index for t in indexed.values()):
            continue
        if _opposite_directions([t.loc[key] for t in indexed.values()], alpha):
            agree[i] = "same verdict, opposite directions"
    side["learners agree"] = agree
    return side


# --------------------------------------------------------------------------- settings and the body


#: What each reference setting of :class:`~quadlab.runs.config.RunConfig` means, in the order of the table.
SAC_SETTINGS: dict[str, str] = {
    "hidden": "hidden layers: actor and each of two critics",
    "learning_rate": "Adam step size: actor, critics, temperature",
    "gamma": "discount factor γ",
    "tau": "target-network smoothing τ per gradient step",
    "batch_size": "transitions per gradient step",
    "buffer_size": "replay buffer capacity (transitions)",
    "gradient_steps": "gradient steps per environment step",
    "learning_starts": "random actions before learning starts",
    "ent_coef": "temperature α ('auto': tuned to a target)",
    "total_steps": "environment steps per run",
    "eval_every": "steps between evaluations (one 'epoch')",
    "eval_episodes": "deterministic episodes per evaluation",
    "checkpoint_every": "steps between checkpoints",
    "episode_steps": "control steps per episode (0.05 s each)",
    "energy_weight": "weight of the squared controls (Eq. 1)",
    "target_speed": "target speed of Eq. 1 (m/s)",
}


def format_setting(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple):
        return " × ".join(format_setting(v) for v in value) if value else "()"
    return str(value)


def sac_settings_table(config: RunConfig | None = None) -> pd.DataFrame:
    """The settings of :data:`SAC_SETTINGS`: the value in ``config`` (default: the reference
    ``RunConfig()``, the paper's settings), the value in its quick-mode version, and the
    meaning. Values are formatted as text (one column mixes numbers and names)."""
    cfg = config if config is not None else RunConfig()
    quick = cfg.quick()
    rows = [
        {
            "setting": name,
            "reference": format_setting(getattr(cfg, name)),
            "quick mode": format_setting(getattr(quick, name)),
            "meaning": meaning,
        }
        for name, meaning in SAC_SETTINGS.items()
    ]
    return pd.DataFrame(rows).set_index("setting")


def left_joint_table(**model_kwargs) -> pd.DataFrame:
    """:func:`quadlab.sim.model.joint_table` of the six left leg joints as a DataFrame indexed by
    joint name (the right legs repeat the left legs' numbers), for the model variation given
    by the keyword arguments of :func:`quadlab.sim.model.model_spec`."""
    from quadlab.sim.model import joint_table

    table = pd.DataFrame(joint_table(build_model(**model_kwargs))).set_index("joint")
    return table.loc[list(JOINT_NAMES[:6])]


# --------------------------------------------------------------------------- gait maps as text


__all__ = [
    "FINAL_WINDOW",
    "FINAL_METRICS",
    "per_run_final",
    "final_table",
    "convergence_table",
    "claims_view",
    "CLAIMS_TEXT_COLUMNS",
    "claims_text",
    "verdict_counts",
    "SAC_SETTINGS",
    "format_setting",
    "sac_settings_table",
    "left_joint_table",
    "lagging_runs",
    "learners_side_by_side",
    "learner_table",
]


# --------------------------------------------------------------------------- learners


def learner_table(
    histories: Mapping[str, pd.DataFrame],
    conditions: Sequence[str] | None = None,
    metres: float = 100.0,
    window: int = FINAL_WINDOW,
) -> pd.DataFrame:
    """Learners side by side per condition: one row per (learner, condition) with the number
    of runs, the budget (``steps``, the largest evaluated step; ``wall_min``, the median run's
    wall time in minutes, evaluations included), the final ``distance``, ``return`` and
    ``energy_index`` (each run's mean over its last ``window`` evaluations, then the mean
    across runs), and the wall time at which runs first ran ``metres`` (``reach_min``: median
    across runs; ``reach_min_lo``/``_hi``: the fastest and slowest; NaN where none did).
    ``histories`` maps a learner's name to its tidy history (:func:`quadlab.runs.results.load_history`).
    """
    from quadlab.analysis.curves import check_pooling, time_to_reach

    rows = []
    for name, history in histories.items():
        if history.empty:
            continue
        check_pooling(history)
        finals = per_run_final(history, ("distance", "return", "energy_index"), window)
        reach = time_to_reach(history, metres)
        for condition in conditions if conditions is not None else sorted(history["condition"].unique()):
            h = history[history["condition"] == condition]
            if h.empty:
                continue
            f = finals[finals["condition"] == condition]
            r = reach.loc[reach["condition"] == condition, "wall_time"] / 60
            rows.append(
                {
                    "learner": name,
                    "condition": condition,
                    "runs": int(h["run_id"].nunique()),
                    "steps": int(h["timesteps"].max()),
                    "wall_min": float(h.groupby("run_id")["wall_time"].max().median() / 60),
                    "distance": float(f["distance"].mean()),
                    "return": float(f["return"].mean()),
                    "energy_index": float(f["energy_index"].mean()),
                    "reach_min": float(r.median()),
                    "reach_min_lo": float(r.min()),
                    "reach_min_hi": float(r.max()),
                }
            )
    return pd.DataFrame(rows)
