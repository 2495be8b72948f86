"""Chapter 5, "Gait mode specification": what the paper's gait maps do to learning and to the gait.

The chapter (``book/05_gait_specification.ipynb``) argues, section by section:

- "What a copy does to a planar body": under the gallop map the right legs replicate the left
  ones after a short transient (``copy_time``), so the paper's gallop is kinematically a bound;
- "Paper Fig. 2": the trot map's runs stand still for a long time and learn more slowly than
  the free policy's, the gallop map's a little faster; the chapter's intervals over three runs
  are Student's t, because a percentile bootstrap of three values under-covers
  (``ch05_boot_coverage``);
- "The energy during learning": in every run the energy index peaks and then falls, the peak
  coming when a run learns to move;
- "Paper Fig. 3": the gait each map gives (the SAC runs' labels), and what "mixed-frequency"
  means, checked against the PPO trot-map runs that carry the label;
- "The claims of this chapter": the SAC claims rows, as one table with a verdict and a why
  (:func:`claims_table`);
- "Where the runs part from the paper": the trot map's learning rows point against the paper
  before the correction, and the free policies move the two legs of a pair nearly together.

:func:`numbers` computes every value the chapter glues; :data:`SENTENCES` are the chapter's
sentences about the results, each with its test on ``numbers()``.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import numpy as np
import pandas as pd

from chapters.common import Numbers, Sentence
from chapters.common import formatted as _f
from chapters.common import p_text as _p

GALLOP, TROT, FREE = "gallop-v3-default", "trot-v3-default", "none-v3-default"
CONDITIONS = (FREE, TROT, GALLOP)
#: The claims rows of this chapter in the claims tables (``experiment`` column).
EXPERIMENT = "gait-spec"
#: The stretch of training the chapter calls "early" (steps), and what counts as moving (m).
EARLY, MOVING = (20_000, 100_000), 50.0
#: Claims of the learning rows, by map and measure.
SOONER = "specification reaches 90 % of its final distance sooner"
AUC = "specification speeds up learning (AUC)"
TROT_LIKE = "trot specification gives a trot-like gait"
NAN = math.nan


# ----------------------------------------------------------------------------- loading


@cache
def _experiment(name: str, results_dir: str | None):
    """The finished runs of experiment ``name``, or None when there are none to read."""
    from quadlab.analysis.shipped import load_experiment

    try:
        found = load_experiment(name, results_dir)
    except Exception:  # no shipped results, or a student's folder that does not verify
        return None
    return found if found.n_finished else None


@cache
def _gaits(name: str, results_dir: str | None) -> pd.DataFrame:
    from quadlab.analysis import gait_table

    found = _experiment(name, results_dir)
    if found is None:
        return pd.DataFrame(columns=["condition", "seed", "majority", "frequency_ratio"])
    gaits = gait_table(found.rollouts, found.configs)
    return gaits[gaits["condition"].isin(CONDITIONS)].reset_index(drop=True)


def learner_claims(experiment: str, results_dir: str | None = None) -> pd.DataFrame:
    """This chapter's rows of one learner's claims table ("paper" for SAC, "paper-ppo" for
    PPO): the whole table is one Holm family, so the rows keep the family's ``p_holm``. The
    table is the one the book's "What holds up" box reads (``findings.learner_table``)."""
    import findings

    try:
        table = findings.learner_table(experiment, results_dir)
    except Exception:  # no runs to read
        return pd.DataFrame(columns=["claim", "experiment", "verdict"])
    if "experiment" not in table:
        return pd.DataFrame(columns=["claim", "experiment", "verdict"])
    return table[table["experiment"] == EXPERIMENT].set_index("claim")


def _row(table: pd.DataFrame, claim: str) -> pd.Series:
    if claim in table.index:
        return table.loc[claim]
    return pd.Series({"effect": NAN, "p": NAN, "p_holm": NAN, "verdict": "no data", "hits": NAN, "n_a": NAN})


# ----------------------------------------------------------------------------- pieces


def _k_range(steps: pd.Series) -> str:
    """ "40k to 90k" (thousands of steps), "n/a" without runs."""
    steps = steps.dropna()
    if steps.empty:
        return "n/a"
    return f"{steps.min() / 1000:.0f}k to {steps.max() / 1000:.0f}k"


def copy_time(steps: int = 200) -> float:
    """Seconds after which the gallop map's left-right difference stays below 1e-6 rad, driven
    by random actions from seed 0 (the figure of section "What a copy does to a planar body")."""
    import gymnasium as gym

    import quadlab
    from quadlab.measure.rollout import random_policy
    from quadlab.studies import symmetry

    env = gym.make(quadlab.ENV_ID, gait="gallop")
    return symmetry.left_right_record(env, random_policy(env, 0), seed=0, steps=steps).time_below(1e-6, "copy")


@cache
def _simulated() -> dict[str, Any]:
    """The numbers that come from the model, not from the runs."""
    from quadlab import make_gait
    from quadlab.analysis import bootstrap_coverage
    from quadlab.measure.gait_analysis import MIXED_FREQUENCY_RATIO

    # SAC's target entropy is minus the action dimension; six dead dimensions hold at most 6 log 2
    live, dead = make_gait("gallop").action_dim, make_gait("gallop-12d").action_dim - make_gait("gallop").action_dim
    return {
        "ch05_paper_per_dim": f"{-live / live:.0f}",
        "ch05_live_per_dim": f"{(-(live + dead) - dead * math.log(2)) / live:.1f}",
        "copy_time": copy_time(),
        # how often a percentile bootstrap's nominal 95 % interval of a mean of three values holds the mean
        "ch05_boot_coverage": bootstrap_coverage(3, trials=2000, n_boot=1000, seed=0),
        "ch05_mixed_ratio": f"{MIXED_FREQUENCY_RATIO:g}",
    }


def _energy(results_dir: str | None) -> dict[str, Any]:
    """Section "The energy during learning": the energy index's peak and fall per run."""
    from quadlab.analysis import energy_during_learning

    found = _experiment("gait-spec", results_dir)
    if found is None:
        texts = ("fall_range", "peak_others", "peak_trot", "start_others", "start_trot", "trot_early_energy")
        texts += ("others_early_energy", "trot_energy_share", "trot_early_distance", "distance_drop")
        values = ("fall_min", "trot_start_first", "trot_peak_first", "others_peak_last", "others_start_last")
        values += ("trot_energy_share_max", "distance_kept", "others_distance_at_peak")
        return (
            {"ch05_n_runs": 0, "ch05_n_fell": 0}
            | dict.fromkeys((f"ch05_{k}" for k in texts), "n/a")
            | dict.fromkeys((f"ch05_{k}" for k in values), NAN)
        )
    weight = found.configs[0].energy_weight
    learning = energy_during_learning(found.history, energy_weight=weight, early=EARLY, moving=MOVING)
    kept = _distance_after_the_peak(found.history, learning)
    trot, others = learning[learning["condition"] == TROT], learning[learning["condition"] != TROT]
    fall = 100 * learning["fall"]
    return {
        "ch05_n_runs": len(learning),
        "ch05_n_fell": int((fall > 10).sum()),
        "ch05_fall_min": float(fall.min()),
        "ch05_fall_range": f"{fall.min():.0f} to {fall.max():.0f}",
        "ch05_peak_others": _k_range(others["peak_at"]),
        "ch05_peak_trot": _k_range(trot["peak_at"]),
        "ch05_start_others": _k_range(others["moving_at"]),
        "ch05_start_trot": _k_range(trot["moving_at"]),
        "ch05_trot_start_first": float(trot["moving_at"].min()),
        "ch05_trot_peak_first": float(trot["peak_at"].min()),
        "ch05_others_peak_last": float(others["peak_at"].max()),
        "ch05_others_start_last": float(others["moving_at"].max()),
        "ch05_trot_early_energy": _f(trot["early_energy_index"].mean(), ".0f"),
        "ch05_others_early_energy": _f(others["early_energy_index"].mean(), ".0f"),
        "ch05_trot_energy_share": _f(100 * trot["early_energy_share"].max(), ".0f"),
        "ch05_trot_energy_share_max": float(trot["early_energy_share"].max()),
        "ch05_trot_early_distance": _f(trot["early_distance"].max(), ".0f"),
        # the least share of its best smoothed distance after the energy peak a run ends with
        "ch05_distance_kept": float(kept["kept"].min()),
        "ch05_distance_drop": _f(100 * (1 - kept["kept"].min()), ".0f"),
        # the most a free or gallop-map run's smoothed distance at its energy peak is of its final one
        "ch05_others_distance_at_peak": float(kept.loc[kept["condition"] != TROT, "at_peak"].max()),
    }


def _distance_after_the_peak(history: pd.DataFrame, learning: pd.DataFrame, smooth: int = 10) -> pd.DataFrame:
    """Per run: its final distance (mean of the last ``smooth`` evaluations) over the best of its
    smoothed distance after its energy peak (``kept``), and its smoothed distance at the peak
    over its final distance (``at_peak``). The smoothing is ``energy_during_learning``'s."""
    curves = history.groupby(["condition", "seed", "timesteps"])["distance"].mean()
    rows = []
    for run in learning.itertuples():
        curve = curves.loc[(run.condition, run.seed)]
        smoothed = curve.rolling(smooth, min_periods=1, center=True).mean()
        final = float(curve.iloc[-smooth:].mean())
        after = smoothed.loc[run.peak_at :]
        rows.append(
            {
                "condition": run.condition,
                "kept": final / float(after.max()),
                "at_peak": float(smoothed.loc[run.peak_at]) / final,
            }
        )
    return pd.DataFrame(rows, columns=["condition", "kept", "at_peak"])


def _labels(results_dir: str | None) -> dict[str, Any]:
    """Section "Paper Fig. 3": the SAC runs' gaits (each run's modal label) per condition,
    and the hind-over-fore stride ratios of PPO's mixed-frequency trot-map runs."""
    gaits = _gaits("gait-spec", results_dir)

    def runs(condition: str, labels: tuple[str, ...] | None = None) -> int:
        these = gaits[gaits["condition"] == condition]
        return int(len(these) if labels is None else these["majority"].isin(labels).sum())

    clean = ("bound", "pronk", "trot-like")
    out: dict[str, Any] = {
        "ch05_gallop_runs": runs(GALLOP),
        "ch05_gallop_pronk": runs(GALLOP, ("pronk",)),
        "ch05_gallop_bound": runs(GALLOP, ("bound",)),
        "ch05_trot_runs": runs(TROT),
        "ch05_trot_like": runs(TROT, ("trot-like",)),
        "ch05_trot_unclassified": runs(TROT, ("unclassified",)),
        "ch05_free_runs": runs(FREE),
        "ch05_free_clean": runs(FREE, clean),
        "ch05_sac_mixed": int((gaits["majority"] == "mixed-frequency").sum()),
    }
    # the unclassified trot-map runs: how far their fore-hind lag is from a trot's (0.5) and a pace's (0)
    from quadlab.measure.gait_analysis import circular_distance

    odd = gaits[(gaits["condition"] == TROT) & (gaits["majority"] == "unclassified")]
    lags = odd["lag_fore_hind"].dropna() if "lag_fore_hind" in odd else pd.Series(dtype=float)
    out["ch05_trot_fore_hind"] = "n/a" if lags.empty else f"{lags.min():.2f} to {lags.max():.2f}"
    out["ch05_trot_odd_apart"] = min(
        (min(circular_distance(lag, 0.0), circular_distance(lag, 0.5)) for lag in lags), default=NAN
    )
    ppo = _gaits("paper-ppo", results_dir)
    mixed = ppo[(ppo["condition"] == TROT) & (ppo["majority"] == "mixed-frequency")]["frequency_ratio"].dropna()
    out["ch05_ppo_trot_mixed"] = len(mixed)
    out["ch05_ppo_trot_runs"] = int((ppo["condition"] == TROT).sum())
    out["ch05_ppo_ratio_min"] = float(mixed.min()) if len(mixed) else NAN
    out["ch05_ppo_ratio_max"] = float(mixed.max()) if len(mixed) else NAN
    out["ch05_ppo_ratio_lo"] = _f(mixed.min() if len(mixed) else NAN, ".1f")
    out["ch05_ppo_ratio_hi"] = _f(mixed.max() if len(mixed) else NAN, ".1f")
    # every such run's pairs differ by the label's factor, one way or the other
    spread = np.maximum(mixed, 1 / mixed) if len(mixed) else pd.Series(dtype=float)
    out["ch05_ppo_ratio_least_apart"] = float(spread.min()) if len(spread) else NAN
    out["ch05_mixed_rule_fits"] = _mixed_rule_fits(pd.concat([gaits, ppo], ignore_index=True))
    return out


def _mixed_rule_fits(gaits: pd.DataFrame) -> bool:
    """Whether the rule the chapter states fits the labelled runs: the fore and hind pairs of
    every mixed-frequency run step at rates that differ by the label's factor or more, those of
    every run with a gait's name by less (False without such runs)."""
    from quadlab.measure.gait_analysis import MIXED_FREQUENCY_RATIO

    ratio = gaits["frequency_ratio"]
    apart = np.maximum(ratio, 1 / ratio)
    mixed = gaits["majority"] == "mixed-frequency"
    named = gaits["majority"].isin(["bound", "pronk", "half-bound", "gallop", "trot-like"])
    if not mixed.any() or not named.any():
        return False
    return bool((apart[mixed] >= MIXED_FREQUENCY_RATIO).all() and (apart[named] < MIXED_FREQUENCY_RATIO).all())


def _learning(results_dir: str | None) -> dict[str, Any]:
    """Sections "The claims of this chapter" and "Where the runs part from the paper"."""
    sac, ppo = learner_claims("paper", results_dir), learner_claims("paper-ppo", results_dir)
    out: dict[str, Any] = {
        "n_claims": len(sac),
        "n_supported": int((sac["verdict"] == "supported").sum()),
        "ch05_n_resolved": int(sac["verdict"].isin(["supported", "contradicted"]).sum()),
        "ch05_no_data": int((sac["verdict"] == "no data").sum()) if len(sac) else 1,
        "ch05_n_opposite": _n_opposite(sac),
    }
    for learner, table in (("sac", sac), ("ppo", ppo)):
        for gait in ("trot", "gallop"):
            for key, claim in (("auc", AUC), ("sooner", SOONER)):
                row = _row(table, f"{gait} {claim}")
                name = f"ch05_{learner}_{gait}_{key}"
                out[f"{name}_effect"] = float(row["effect"])
                out[f"{name}_p"] = float(row["p"])
                out[f"{name}_verdict"] = str(row["verdict"])
    trot_auc = _row(sac, f"trot {AUC}")
    out["trot_auc_p"] = _f(trot_auc["p"], ".3f")
    out["trot_auc_p_holm"] = _f(trot_auc["p_holm"], ".2f")
    out["ch05_trot_later"] = _f(-out["ch05_sac_trot_sooner_effect"] / 1000, ".0f")
    out["ch05_trot_auc"] = _f(-out["ch05_sac_trot_auc_effect"], ".0f")
    return out


def _n_opposite(table: pd.DataFrame) -> int:
    """Rows that point the other way from the paper: contradicted, or Welch p below 0.05 with
    the other sign before the correction."""
    if table.empty or "effect" not in table:
        return 0
    tested = table[table["verdict"].isin(["supported", "contradicted", "not resolved"])]
    against = np.sign(tested["effect"] - tested["null"]) == -tested["expected_sign"]
    return int(((tested["verdict"] == "contradicted") | ((tested["p"] < 0.05) & against)).sum())


def _free_pairs(results_dir: str | None) -> dict[str, Any]:
    """Section "Where the runs part from the paper": how far the free policies' left and right
    feet of each pair land from landing together (stride fractions)."""
    from quadlab.measure.gait_analysis import circular_distance

    free = _gaits("gait-spec", results_dir)
    free = free[free["condition"] == FREE]
    if free.empty:
        return {"free_pairs": 0, "free_pairs_near": 0}
    apart = [circular_distance(lag, 0.0) for lag in (*free["lag_fore_lr"], *free["lag_hind_lr"])]
    return {"free_pairs": len(apart), "free_pairs_near": int(sum(a < 0.25 for a in apart))}


@cache
def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every value chapter 5 glues, by name, from the runs in ``results_dir`` (the shipped
    ones by default). Missing runs give NaN or "n/a"."""
    found = _experiment("gait-spec", results_dir)
    from quadlab.runs.experiments import experiment_configs

    out: dict[str, Any] = {
        "spec_done": found.n_finished if found else 0,
        "spec_total": len(experiment_configs("gait-spec")),
    }
    out.update(_simulated())
    out.update(_energy(results_dir))
    out.update(_labels(results_dir))
    out.update(_learning(results_dir))
    out.update(_free_pairs(results_dir))
    return out


# ----------------------------------------------------------------------------- the claims table


def _measured(row: pd.Series) -> str:
    """The row's effect and 95 % interval, in the units of its measure."""
    if row["verdict"] == "no data":
        return "–"
    if row["statistic"] == "auc":
        return f"{row['effect']:+.1f} m [{row['ci_lo']:+.1f}, {row['ci_hi']:+.1f}]"
    if row["statistic"] == "steps_to_fraction":
        return f"{row['effect'] / 1000:+.0f}k steps [{row['ci_lo'] / 1000:+.0f}k, {row['ci_hi'] / 1000:+.0f}k]"
    return f"{int(row['hits'])} of {int(row['n_a'])} runs [{row['ci_lo']:.2f}, {row['ci_hi']:.2f}]"


def _why(row: pd.Series) -> str:
    """One line on why the row has its verdict."""
    if row["verdict"] == "no data":
        return "no finished runs"
    if row["verdict"] == "by construction":
        return "the map gives the two sides the same commands"
    resolved = row["verdict"] in ("supported", "contradicted")
    if row["test"] == "binomial":
        tail = "differs from one half after Holm" if resolved else "too few runs to tell from one half"
        return f"{int(row['hits'])} of {int(row['n_a'])} runs; {tail}"
    way = "the paper's way" if np.sign(row["effect"]) == row["expected_sign"] else "against the paper"
    speed = "faster" if row["effect"] > 0 else "slower"
    if resolved:
        return f"{speed}, {way}; Holm p below 0.05"
    if row["p"] < 0.05:
        return f"{speed}, {way}; Welch p {row['p']:.3f}, not after Holm"
    return f"within the seeds' spread (Welch p {row['p']:.2f})"


#: Shorter words for the claims' names in the table (the claims tables' own names stay the index
#: of ``learner_claims``).
_SHORT = (
    ("no specification gives no single clean symmetric gait", "no map: no single clean symmetric gait"),
    ("speeds up learning (AUC)", "learns faster (AUC)"),
    ("reaches 90 % of its final distance sooner", "reaches 90 % sooner"),
    ("specification", "map"),
)


def _short(claim: str) -> str:
    for old, new in _SHORT:
        claim = claim.replace(old, new)
    return claim


def claims_table(results_dir: str | None = None, experiment: str = "paper") -> pd.DataFrame:
    """This chapter's claims rows of one learner (SAC by default) as the page shows them: the
    claim, what was measured with its 95 % interval, the Holm-adjusted p, the verdict, and why."""
    table = learner_claims(experiment, results_dir)
    rows = [
        {
            "the paper's claim": _short(str(claim)),
            "measured [95 % interval]": _measured(row),
            "Holm p": _p(row.get("p_holm", NAN)) if row["verdict"] != "by construction" else "–",
            "verdict": row["verdict"],
            "why": _why(row),
        }
        for claim, row in table.iterrows()
    ]
    columns = ["the paper's claim", "measured [95 % interval]", "Holm p", "verdict", "why"]
    return pd.DataFrame(rows, columns=columns).set_index("the paper's claim")


# ----------------------------------------------------------------------------- the sentences


def _trot_against_the_paper_before_holm(n: Numbers, learner: str = "sac") -> bool:
    """Both trot-map learning rows point against the paper, Welch p below 0.05, and stay not resolved."""
    trot = [f"ch05_{learner}_trot_{key}" for key in ("auc", "sooner")]
    return all(n[f"{k}_effect"] < 0 and n[f"{k}_p"] < 0.05 and n[f"{k}_verdict"] == "not resolved" for k in trot)


SENTENCES: tuple[Sentence, ...] = (
    # Six outputs or twelve?
    Sentence(
        "the live half is left with a much stricter target",
        lambda n: float(n["ch05_live_per_dim"]) < 2 * float(n["ch05_paper_per_dim"]),
    ),
    # What a copy does to a planar body
    Sentence(
        "falls below $10^{-6}$ rad for good after {glue:text}`copy_time:.2f` s",
        lambda n: 0 < n["copy_time"] < 10,
    ),
    # Paper Fig. 2
    Sentence(
        "a percentile bootstrap of three values holds the true mean in only "
        "{glue:text}`ch05_boot_coverage:.0%` of samples where it promises 95 %",
        lambda n: n["ch05_boot_coverage"] < 0.85,
    ),
    Sentence(
        "The gallop map's runs cover a little more ground over learning than the free policy's and "
        "reach 90 % at about the same time",
        lambda n: n["ch05_sac_gallop_auc_effect"] > 0 and n["ch05_sac_gallop_sooner_p"] > 0.05,
    ),
    Sentence(
        "The trot map's runs are the slow ones: they reach 90 % {glue:text}`ch05_trot_later`k steps later",
        lambda n: n["ch05_sac_trot_sooner_effect"] < 0 and n["ch05_sac_trot_auc_effect"] < 0,
    ),
    # The energy during learning
    Sentence(
        "In all {glue:text}`ch05_n_runs` runs the energy index rises to a peak and then falls",
        lambda n: n["ch05_n_runs"] == n["ch05_n_fell"] == n["spec_done"] > 0 and n["ch05_fall_min"] > 10,
    ),
    Sentence(
        "while the distance stays near its best",
        lambda n: n["ch05_distance_kept"] > 0.8,
    ),
    Sentence(
        "{glue:text}`ch05_peak_others` steps, while the distance is still rising",
        lambda n: n["ch05_others_distance_at_peak"] < 1,
    ),
    Sentence(
        "With the trot map it comes only at {glue:text}`ch05_peak_trot` steps",
        lambda n: n["ch05_trot_peak_first"] > n["ch05_others_peak_last"],
    ),
    Sentence(
        "The trot-map runs first pass 50 m at {glue:text}`ch05_start_trot` steps, against "
        "{glue:text}`ch05_start_others` for every other run",
        lambda n: n["ch05_trot_start_first"] > n["ch05_others_start_last"],
    ),
    Sentence(
        "the energy term is at most {glue:text}`ch05_trot_energy_share` % of the return while they stand",
        lambda n: n["ch05_trot_energy_share_max"] < 0.10,
    ),
    # Paper Fig. 3
    Sentence(
        "Under the copy every gallop-map run keeps left and right in phase",
        lambda n: n["ch05_gallop_pronk"] + n["ch05_gallop_bound"] == n["ch05_gallop_runs"] > 0,
    ),
    Sentence(
        "the other trot-map runs are unclassified",
        lambda n: n["ch05_trot_like"] + n["ch05_trot_unclassified"] == n["ch05_trot_runs"] > 0,
    ),
    Sentence(
        "neither the half stride of a trot nor the zero of a pace",
        lambda n: n["ch05_trot_odd_apart"] > 0.1,
    ),
    Sentence(
        "Only {glue:text}`ch05_free_clean` of the {glue:text}`ch05_free_runs` free runs settles on a clean",
        lambda n: n["ch05_free_clean"] < n["ch05_free_runs"] / 2,
    ),
    Sentence(
        "the trot map gives the alternation a negation pushes towards, but rarely the trot",
        lambda n: n["ch05_trot_like"] < n["ch05_trot_runs"] / 2,
    ),
    Sentence(
        "by the rule that one foot steps at least {glue:text}`ch05_mixed_ratio` times as often as another",
        lambda n: n["ch05_mixed_rule_fits"],
    ),
    Sentence(
        "None of the SAC runs of this chapter has that label, but most of PPO's trot-map runs do",
        lambda n: n["ch05_sac_mixed"] == 0 < n["spec_done"] and n["ch05_ppo_trot_mixed"] > n["ch05_ppo_trot_runs"] / 2,
    ),
    Sentence(
        "They step at hind-over-fore ratios from {glue:text}`ch05_ppo_ratio_lo` to "
        "{glue:text}`ch05_ppo_ratio_hi`, so in some of them the fore pair is the faster one",
        lambda n: (
            n["ch05_ppo_ratio_min"] < 1 < n["ch05_ppo_ratio_max"]
            and n["ch05_ppo_ratio_least_apart"] >= float(n["ch05_mixed_ratio"])
        ),
    ),
    # The claims of this chapter
    Sentence(
        "and none of them is resolved",
        lambda n: n["ch05_n_resolved"] == 0 and n["ch05_no_data"] == 0,
    ),
    # Where the runs part from the paper
    Sentence(
        "Two of this chapter's rows point the other way from the paper before the correction: the trot map's",
        lambda n: n["ch05_n_opposite"] == 2 and _trot_against_the_paper_before_holm(n),
    ),
    Sentence(
        "the trot map learns *more slowly* than no map at all, by both measures",
        _trot_against_the_paper_before_holm,
    ),
    Sentence(
        "while the gallop map, with the same six action entries, learns faster by AUC",
        lambda n: n["ch05_sac_gallop_auc_effect"] > 0,
    ),
    Sentence(
        "the ten-seed PPO runs point the other way: with PPO the trot map learns faster than the free policy "
        "by both measures",
        lambda n: n["ch05_ppo_trot_auc_effect"] > 0 and n["ch05_ppo_trot_sooner_effect"] > 0,
    ),
    Sentence(
        "left and right legs move nearly together",
        lambda n: n["free_pairs_near"] > n["free_pairs"] / 2,
    ),
    # Summary
    Sentence(
        "its runs stand almost still until {glue:text}`ch05_start_trot` steps",
        lambda n: n["ch05_trot_start_first"] > n["ch05_others_start_last"],
    ),
    Sentence(
        "with PPO at ten seeds the trot map learns faster, so the delay belongs to the learner and the map together",
        lambda n: n["ch05_ppo_trot_auc_effect"] > 0 and n["ch05_ppo_trot_sooner_effect"] > 0,
    ),
)
