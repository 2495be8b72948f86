"""Chapter 9, "Two learners, one question": the paper's claims with SAC at 3 seeds and PPO at 10.

The paper trained one learner, SAC; the book ran every claim again with PPO at ten seeds
(``paper-ppo``). The chapter says why a second learner, what ten seeds buy (the power of
Welch's test, simulated), shows the two claims tables as one curated table (claim by claim,
each learner's verdict and why, and whether the learners agree), then says where they agree,
where they part and what might make them part, and which runs did not learn.

The verdicts and their one-line reasons are those of the "What holds up" box
(:func:`findings.learner_cell` on :func:`findings.learner_table`, the claims tables of
:func:`quadlab.analysis.claims.claims_table`). Whether the learners agree on a claim is read
measure by measure from :func:`quadlab.analysis.tables.learners_side_by_side`'s "learners
agree" column, so the table's last column and the sentences about partings use one rule.

Defined in chapter 9: :func:`comparison_table` (section "The claims, learner by learner"),
:func:`command_saturation` (section "Where they part"), :func:`welch_power` and
:func:`detectable_effect` (section "What ten seeds buy").
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import findings
import numpy as np
import pandas as pd

from chapters.common import Sentence

#: The learners as the box names them: label, experiment, seeds per condition in the plan.
LEARNERS = findings.LEARNERS
SAC, PPO = (label for label, _, _ in LEARNERS)
_EXPERIMENT = {label: experiment for label, experiment, _ in LEARNERS}
#: Power the text asks of a test, and the family-wise level of the plan.
POWER, ALPHA = 0.8, 0.05
#: A command this close to its bound of 1 counts as saturated.
SATURATED = 0.99
#: The Fig. 2 conditions (chapter 5), where the learners' gaits are compared.
FIGURE_2 = ("none-v3-default", "gallop-v3-default", "trot-v3-default")

_LEARNING = "specification speeds up learning (AUC)"
_SOONER = "specification reaches 90 % of its final distance sooner"
_ENERGY = "gallop uses less energy than trot at speed {}"
_NAN = math.nan


# --------------------------------------------------------------------------- loading


def _results(results_dir: str | None) -> str | None:
    return None if results_dir is None else str(results_dir)


@cache
def _experiment(name: str, results_dir: str | None):
    from quadlab.analysis.shipped import load_experiment

    return load_experiment(name, results_dir)


def experiment(label: str, results_dir: str | None = None):
    """One learner's finished runs (:func:`quadlab.analysis.shipped.load_experiment`, loaded once)."""
    return _experiment(_EXPERIMENT[label], _results(results_dir))


@cache
def _claims(label: str, results_dir: str | None) -> pd.DataFrame:
    found = _experiment(_EXPERIMENT[label], results_dir)
    if found.history.empty:
        return pd.DataFrame(columns=["claim", "experiment", "metric", "verdict"])
    return found.claims()


def claims(label: str, results_dir: str | None = None) -> pd.DataFrame:
    """One learner's claims table: :func:`quadlab.analysis.claims.claims_table` of its finished
    runs, as the box computes it (:func:`findings.learner_table`)."""
    return _claims(label, _results(results_dir))


def _rows(table: pd.DataFrame, claim: str, metric: str | None = None) -> pd.DataFrame:
    found = table[table["claim"] == claim] if "claim" in table else table.iloc[0:0]
    return found if metric is None else found[found["metric"] == metric]


def _value(table: pd.DataFrame, claim: str, metric: str, column: str) -> Any:
    rows = _rows(table, claim, metric)
    if len(rows) != 1 or column not in rows:
        return _NAN
    value = rows.iloc[0][column]
    return _NAN if value is None or (isinstance(value, float) and math.isnan(value)) else value


def _float(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return _NAN


# --------------------------------------------------------------------------- the table


@cache
def measure_comparison(results_dir: str | None = None) -> pd.DataFrame:
    """Per (claim, metric) of both claims tables: ``experiment``, ``different verdicts`` (the
    "no" of :func:`quadlab.analysis.tables.learners_side_by_side`'s "learners agree") and
    ``opposite directions``: the effects on opposite sides of the null, with an uncorrected p
    below 0.05 in at least one learner, on a row where the column does not say "yes"."""
    from quadlab.analysis.tables import learners_side_by_side

    tables = {label: claims(label, results_dir) for label, _, _ in LEARNERS}
    columns = ["experiment", "different verdicts", "opposite directions"]
    if any(t.empty for t in tables.values()):
        return pd.DataFrame(columns=columns)
    agree = learners_side_by_side(tables)["learners agree"]
    keyed = {label: t.set_index(["claim", "metric"]) for label, t in tables.items()}
    rows = {}
    for key, value in agree.items():
        if value == "no data" or not all(key in t.index for t in keyed.values()):
            continue
        found = [t.loc[key] for t in keyed.values()]
        sides = {np.sign(_float(r["effect"]) - _float(r["null"])) for r in found}
        pointed = min(_float(r["p"]) for r in found) < ALPHA
        rows[key] = {
            "experiment": found[0]["experiment"],
            "different verdicts": value == "no",
            "opposite directions": value != "yes" and sides == {1.0, -1.0} and pointed,
        }
    frame = pd.DataFrame.from_dict(rows, orient="index", columns=columns)
    frame.index = pd.MultiIndex.from_tuples(frame.index, names=["claim", "metric"])
    return frame


def how_they_compare(claim: str, results_dir: str | None = None) -> str:
    """The table's last column for one claim: "agree", or the measures on which the learners'
    effects point in opposite directions and those on which their verdicts differ."""
    compared = measure_comparison(_results(results_dir))
    rows = compared[compared.index.get_level_values("claim") == claim]
    if rows.empty:
        return "no data"
    names = findings._METRIC_NAMES  # noqa: SLF001 (the box's names of the measures)
    parts = []
    for column in ("opposite directions", "different verdicts"):
        metrics = [names.get(metric, metric) for (_, metric), hit in rows[column].items() if hit]
        if metrics:
            parts.append(f"{column} by {' and '.join(metrics)}")
    return "; ".join(parts) if parts else "agree"


def comparison_table(results_dir: str | None = None) -> pd.DataFrame:
    """The chapter's one table: per claim of the paper, each learner's verdict and why (the
    box's line), and how the two compare (:func:`how_they_compare`)."""
    results = _results(results_dir)
    tables = {label: claims(label, results) for label, _, _ in LEARNERS}
    order = list(dict.fromkeys(c for t in tables.values() if "claim" in t for c in t["claim"]))
    heads = {label: f"{label}, {seeds} seeds" for label, _, seeds in LEARNERS}
    rows = []
    for claim in order:
        row = {"the paper's claim": claim}
        for label, table in tables.items():
            row[heads[label]] = findings.learner_cell(_rows(table, claim))
        row["the two learners"] = how_they_compare(claim, results)
        rows.append(row)
    columns = ["the paper's claim", *heads.values(), "the two learners"]
    return pd.DataFrame(rows, columns=columns).set_index("the paper's claim")


def comparison_view(results_dir: str | None = None):
    """:func:`comparison_table` as the page shows it: every cell in full, no index column."""
    table = comparison_table(results_dir).reset_index()
    return table.style.hide(axis="index").set_table_attributes('class="dataframe"')


def partings(results_dir: str | None = None) -> dict[str, list[str]]:
    """The claims on which the learners part: ``"direction"``, those with a measure whose
    effects point in opposite directions; ``"verdict only"``, those whose verdicts differ on
    some measure while every measure's effects point the same way."""
    compared = measure_comparison(_results(results_dir))
    by_claim = compared.groupby(level="claim", sort=False)[["different verdicts", "opposite directions"]].any()
    return {
        "direction": list(by_claim.index[by_claim["opposite directions"]]),
        "verdict only": list(by_claim.index[by_claim["different verdicts"] & ~by_claim["opposite directions"]]),
    }


# --------------------------------------------------------------------------- power


def welch_power(n: int, effects: np.ndarray, alpha: float, trials: int = 8000, seed: int = 0) -> np.ndarray:
    """How often Welch's test on ``n`` runs against ``n`` finds p below ``alpha``, when the
    groups' means differ by each of ``effects`` standard deviations (normal runs, equal spread)."""
    from scipy import stats

    rng = np.random.default_rng(seed)
    effects = np.asarray(effects, dtype=float)
    a = rng.normal(0.0, 1.0, (trials, n))
    b = rng.normal(0.0, 1.0, (trials, n))
    p = stats.ttest_ind(a[None] + effects[:, None, None], b[None], axis=-1, equal_var=False).pvalue
    return (p < alpha).mean(axis=-1)


def detectable_effect(n: int, alpha: float, power: float = POWER, step: float = 0.05, most: float = 20.0) -> float:
    """The smallest difference (in standard deviations, to ``step``) that Welch's test on
    ``n`` runs against ``n`` finds with at least ``power`` (NaN beyond ``most``); a bisection,
    since the power grows with the difference (the same simulated runs for every difference)."""
    low, high = 0.0, most
    if welch_power(n, np.array([high]), alpha)[0] < power:
        return _NAN
    while high - low > step / 2:
        mid = (low + high) / 2
        low, high = (low, mid) if welch_power(n, np.array([mid]), alpha)[0] >= power else (mid, high)
    return round(high / step) * step


def seeds_needed(effect: float, alpha: float, power: float = POWER, most: int = 40) -> int:
    """The fewest runs per group with which Welch's test finds ``effect`` standard deviations
    with at least ``power`` (0 when ``most`` runs are not enough)."""
    for n in range(2, most + 1):
        if welch_power(n, np.array([effect]), alpha)[0] >= power:
            return n
    return 0


# --------------------------------------------------------------------------- runs


def command_saturation(label: str, results_dir: str | None = None) -> pd.Series:
    """Per condition, the mean over its runs of the share of motor commands within 1 % of a
    bound in the final evaluation episodes (``ctrl`` of the recorded rollouts)."""
    found = _experiment(_EXPERIMENT[label], _results(results_dir))
    shares: dict[str, list[float]] = {}
    for config in found.finished:
        rollouts = found.rollouts.get(config.run_id) or []
        if rollouts:
            ctrl = np.concatenate([np.asarray(r.ctrl, dtype=float) for r in rollouts])
            shares.setdefault(config.condition, []).append(float((np.abs(ctrl) >= SATURATED).mean()))
    return pd.Series({c: float(np.mean(v)) for c, v in shares.items()}, dtype=float)


def _gaits(label: str, results_dir: str | None) -> pd.DataFrame:
    from quadlab.analysis import gait_table

    found = _experiment(_EXPERIMENT[label], results_dir)
    if not found.rollouts:
        return pd.DataFrame(columns=["condition", "majority", "frequency_ratio"])
    return gait_table(found.rollouts, found.configs)


def _span(values: pd.Series) -> str:
    if values.empty:
        return "n/a"
    low, high = f"{values.min():.1f}", f"{values.max():.1f}"
    return low if low == high else f"{low} to {high}"


def _lagging(label: str, results_dir: str | None) -> pd.DataFrame:
    from quadlab.analysis.tables import lagging_runs

    return lagging_runs(_experiment(_EXPERIMENT[label], results_dir).history)


# --------------------------------------------------------------------------- the numbers


def _learner_numbers(label: str, seeds: int, results: str | None) -> dict[str, Any]:
    key = label.lower()
    found = _experiment(_EXPERIMENT[label], results)
    cost = found.training_cost()
    table = claims(label, results)
    verdicts = table["verdict"].astype(str) if "verdict" in table else pd.Series(dtype=str)
    tested = table[verdicts.isin(["supported", "contradicted", "not resolved"])] if len(table) else table
    steps = {c.total_steps for c in found.configs}
    return {
        f"{key}_seeds": seeds,
        f"{key}_runs": found.n_finished,
        f"{key}_total": found.n_total,
        f"{key}_steps": f"{steps.pop():,}" if len(steps) == 1 else "n/a",
        f"{key}_minutes": cost.minutes_median,
        f"{key}_rate": cost.steps_per_s,
        f"{key}_core_hours": cost.core_hours,
        f"{key}_tested": len(tested),
        f"{key}_resolved": int(verdicts.isin(["supported", "contradicted"]).sum()),
        f"{key}_supported": int((verdicts == "supported").sum()),
        f"{key}_contradicted": int((verdicts == "contradicted").sum()),
        f"{key}_min_holm": _float(tested["p_holm"].min()) if len(tested) else _NAN,
    }


def _claim_numbers(results: str | None) -> dict[str, Any]:
    sac, ppo = claims(SAC, results), claims(PPO, results)
    n: dict[str, Any] = {}
    for key, table in (("sac", sac), ("ppo", ppo)):
        n[f"{key}_trot_auc"] = _float(_value(table, f"trot {_LEARNING}", "distance", "effect"))
        n[f"{key}_trot_auc_p"] = _float(_value(table, f"trot {_LEARNING}", "distance", "p"))
        n[f"{key}_gallop_auc"] = _float(_value(table, f"gallop {_LEARNING}", "distance", "effect"))
        # steps to 90 %: the claim's difference is "none - map", so positive is sooner
        n[f"{key}_trot_sooner_k"] = _float(_value(table, f"trot {_SOONER}", "distance", "effect")) / 1000
        n[f"{key}_trot_later_k"] = -n[f"{key}_trot_sooner_k"]
        n[f"{key}_trot_steps_p"] = _float(_value(table, f"trot {_SOONER}", "distance", "p"))
        n[f"{key}_gallop_sooner_k"] = _float(_value(table, f"gallop {_SOONER}", "distance", "effect")) / 1000
        n[f"{key}_gallop_auc_holm"] = _float(_value(table, f"gallop {_LEARNING}", "distance", "p_holm"))
        far_3 = "trot runs slightly farther than gallop at speed 3"
        n[f"{key}_far_3"] = _float(_value(table, far_3, "distance", "effect"))
        n[f"{key}_far_3_p"] = _float(_value(table, far_3, "distance", "p"))
        n[f"{key}_far_3_holm"] = _float(_value(table, far_3, "distance", "p_holm"))
        far_5 = "gallop runs farther than trot at speed 5"
        n[f"{key}_far_5"] = _float(_value(table, far_5, "distance", "effect"))
        n[f"{key}_far_5_p"] = _float(_value(table, far_5, "distance", "p"))
        n[f"{key}_far_5_holm"] = _float(_value(table, far_5, "distance", "p_holm"))
        for speed in (3, 5):
            for metric, short in (("energy_index", "index"), ("index_per_metre", "ipm")):
                for column, suffix in (("effect", ""), ("p", "_p"), ("p_holm", "_holm")):
                    value = _value(table, _ENERGY.format(speed), metric, column)
                    n[f"{key}_{short}_{speed}{suffix}"] = _float(value)
        trot_like = "trot specification gives a trot-like gait"
        n[f"{key}_trot_like"] = _float(_value(table, trot_like, "gait label", "hits"))
        n[f"{key}_trot_like_n"] = _float(_value(table, trot_like, "gait label", "n_a"))
        n[f"{key}_trot_like_holm"] = _float(_value(table, trot_like, "gait label", "p_holm"))
        free = "no specification gives no single clean symmetric gait"
        n[f"{key}_free_unclean"] = _float(_value(table, free, "gait label", "hits"))
        n[f"{key}_free_n"] = _float(_value(table, free, "gait label", "n_a"))
        work = [
            _float(_value(table, _ENERGY.format(v), m, "p"))
            for v in (3, 5)
            for m in ("energy_per_metre", "cost_of_transport")
        ]
        n[f"{key}_work_p_min"] = min(work) if all(np.isfinite(work)) else _NAN
        springs = table[table["experiment"] == "springs"] if "experiment" in table else table.iloc[0:0]
        n[f"{key}_springs_rows"] = len(springs)
        on_side = np.sign(springs["effect"].astype(float) - springs["null"].astype(float))
        n[f"{key}_springs_on_side"] = int((on_side == springs["expected_sign"]).sum()) if len(springs) else 0
        n[f"{key}_springs_resolved"] = (
            int(springs["verdict"].isin(["supported", "contradicted"]).sum()) if len(springs) else 0
        )
    n["work_p_min"] = min(n["sac_work_p_min"], n["ppo_work_p_min"])
    spring_index = "more spring effect uses less energy (max than min)"
    n["ppo_springs_index_verdict"] = str(_value(ppo, spring_index, "energy_index", "verdict"))
    n["ppo_springs_index_holm"] = _float(_value(ppo, spring_index, "energy_index", "p_holm"))
    max_min = "more spring effect runs farther (max than min)"
    n["ppo_max_min_p"] = _float(_value(ppo, max_min, "distance", "p"))
    n["ppo_max_min_holm"] = _float(_value(ppo, max_min, "distance", "p_holm"))
    n["ppo_max_min_perm"] = _float(_value(ppo, max_min, "distance", "p_perm"))
    n["ppo_max_min_verdict"] = str(_value(ppo, max_min, "distance", "verdict"))
    return n


def _table_numbers(results: str | None) -> dict[str, Any]:
    table = comparison_table(results)
    how = table["the two learners"] if len(table) else pd.Series(dtype=str)
    parted = partings(results)
    return {
        "n_claims": int((how != "no data").sum()),
        "n_agree": int((how == "agree").sum()),
        "n_part_direction": len(parted["direction"]),
        "n_part_verdict_only": len(parted["verdict only"]),
        "parting_in_direction": "; ".join(parted["direction"]),
        "parting_by_verdict_only": "; ".join(parted["verdict only"]),
    }


def _gait_numbers(results: str | None) -> dict[str, Any]:
    n: dict[str, Any] = {}
    for label in (SAC, PPO):
        key = label.lower()
        gaits = _gaits(label, results)
        for condition, short in (("trot-v3-default", "trot"), ("gallop-v3-default", "gallop")):
            runs = gaits[gaits["condition"] == condition]
            mixed = runs[runs["majority"] == "mixed-frequency"]
            n[f"{key}_{short}_gait_runs"] = len(runs)
            n[f"{key}_{short}_mixed"] = len(mixed)
            n[f"{key}_{short}_ratio"] = _span(mixed["frequency_ratio"].dropna())
        fig2 = gaits[gaits["condition"].isin(FIGURE_2)]
        n[f"{key}_fig2_runs"] = len(fig2)
        n[f"{key}_fig2_mixed"] = int((fig2["majority"] == "mixed-frequency").sum())
        saturation = command_saturation(label, results)
        n[f"{key}_sat_min"] = float(saturation.min()) if len(saturation) else _NAN
        n[f"{key}_sat_max"] = float(saturation.max()) if len(saturation) else _NAN
        for condition in ("gallop-v3-default", "trot-v3-default", "gallop-v5-default", "trot-v5-default"):
            gait, speed = condition.split("-")[:2]
            n[f"{key}_sat_{gait}_{speed[1:]}"] = float(saturation.get(condition, _NAN))
        lagging = _lagging(label, results)
        n[f"{key}_n_lagging"] = len(lagging)
        n[f"{key}_lagging_conditions"] = ", ".join(sorted(set(lagging["condition"]))) or "none"
    return n


def _power_numbers(tested: int) -> dict[str, Any]:
    first = ALPHA / tested if tested else _NAN
    n: dict[str, Any] = {"holm_first": first}
    for seeds in (3, 10):
        n[f"mde_{seeds}"] = detectable_effect(seeds, ALPHA)
        n[f"mde_{seeds}_holm"] = detectable_effect(seeds, first) if tested else _NAN
    return n


def _setting_numbers() -> dict[str, Any]:
    from quadlab.runs.config import RunConfig
    from quadlab.sim.gaits import make_gait

    reference = RunConfig()
    return {
        "map_actions": make_gait("gallop").action_dim,
        "free_actions": make_gait("none").action_dim,
        "ppo_envs": reference.ppo_n_envs,
        "ppo_log_std": reference.ppo_log_std_init,
        "ppo_spread": math.exp(reference.ppo_log_std_init),
        "ppo_ent_coef": reference.ppo_ent_coef,
    }


@cache
def _numbers(results: str | None) -> dict[str, Any]:
    n: dict[str, Any] = {}
    for label, _, seeds in LEARNERS:
        n.update(_learner_numbers(label, seeds, results))
    n.update(_claim_numbers(results))
    n.update(_table_numbers(results))
    n.update(_gait_numbers(results))
    n.update(_power_numbers(max(n["sac_tested"], n["ppo_tested"])))
    n.update(_setting_numbers())
    return n


def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every value chapter 9's text glues, by name (NaN or "n/a" where runs are missing)."""
    return dict(_numbers(_results(results_dir)))


@cache
def _exercise_numbers(results: str | None) -> dict[str, Any]:
    from quadlab.analysis import run_finals, welch_test

    n = _numbers(results)
    out: dict[str, Any] = {"ex_seeds_needed": seeds_needed(1.5, n["holm_first"])}
    finals = run_finals(_experiment("paper-ppo", results).history, "distance")
    lagging = _lagging(PPO, results)
    dropped = set(lagging.loc[lagging["condition"] == "gallop-v3-min", "run_id"])
    low = finals[(finals["condition"] == "gallop-v3-min") & ~finals["run_id"].isin(dropped)]["value"]
    high = finals[finals["condition"] == "gallop-v3-max"]["value"]
    if len(low) >= 2 and len(high) >= 2 and dropped:
        test = welch_test(high, low)
        out.update(ex_drop_effect=test.effect, ex_drop_p=test.p)
    else:
        out.update(ex_drop_effect=_NAN, ex_drop_p=_NAN)
    return out


def exercise_numbers(results_dir: str | None = None) -> dict[str, Any]:
    """The values only the exercise solutions quote (glued by the chapter's solution cell)."""
    return dict(_exercise_numbers(_results(results_dir)))


# --------------------------------------------------------------------------- the sentences

#: The claims on which the learners' effects point in opposite directions, and those on which
#: only their verdicts differ, as the chapter names them.
IN_DIRECTION = (
    f"trot {_LEARNING}",
    f"trot {_SOONER}",
    "gallop runs farther than trot at speed 5",
    _ENERGY.format(3),
    _ENERGY.format(5),
)
BY_VERDICT_ONLY = ("trot specification gives a trot-like gait", "more spring effect uses less energy (max than min)")


def _both(n, test) -> bool:
    return all(test(n, key) for key in ("sac", "ppo"))


def _named(n, key: str, claims: tuple[str, ...]) -> bool:
    return set(filter(None, str(n[key]).split("; "))) == set(claims)


def _springs_agree(n) -> bool:
    return _both(n, lambda n, k: n[f"{k}_springs_rows"] > 0 and n[f"{k}_springs_on_side"] == n[f"{k}_springs_rows"])


def _trot_does_not_trot(n) -> bool:
    return _both(n, lambda n, k: n[f"{k}_trot_like"] < n[f"{k}_trot_like_n"] / 2)


def _gallop_learns_as_fast(n) -> bool:
    return _both(n, lambda n, k: n[f"{k}_gallop_auc"] > 0 and n[f"{k}_gallop_sooner_k"] > 0)


def _same_work(n) -> bool:
    return n["work_p_min"] > 0.1


SENTENCES: tuple[Sentence, ...] = (
    # Why a second learner
    Sentence("It needs more steps, but each costs far less computation", lambda n: n["ppo_rate"] > 10 * n["sac_rate"]),
    # What ten seeds buy
    Sentence(
        "With ten seeds the same test finds a difference less than half that size",
        lambda n: n["mde_10_holm"] < n["mde_3_holm"] / 2 and n["mde_10"] < n["mde_3"] / 2,
    ),
    Sentence(
        "Three seeds resolve only differences many times the spread between seeds",
        lambda n: n["mde_3_holm"] > 5 and n["mde_3"] > 3,
    ),
    Sentence(
        "the PPO table resolves {glue:text}`ppo_resolved` rows and the SAC table {glue:text}`sac_resolved`",
        lambda n: n["ppo_resolved"] > n["sac_resolved"],
    ),
    # The table
    Sentence(
        "the learners agree on {glue:text}`n_agree` of the {glue:text}`n_claims` claims",
        lambda n: 0 < n["n_agree"] < n["n_claims"],
    ),
    Sentence(
        "On {glue:text}`n_part_verdict_only` more their verdicts differ while every measure points the same way, "
        "and on {glue:text}`n_part_direction` they point in opposite directions",
        lambda n: n["n_agree"] + n["n_part_verdict_only"] + n["n_part_direction"] == n["n_claims"],
    ),
    # Where they agree
    Sentence("Both learners put every spring row on the side the paper reports", _springs_agree),
    Sentence(
        "Three SAC seeds resolve none of these rows; ten PPO seeds resolve one of them, the energy index of "
        "maximum against minimum spring effect",
        lambda n: (
            n["sac_springs_resolved"] == 0
            and n["ppo_springs_resolved"] == 1
            and n["ppo_springs_index_verdict"] == "supported"
        ),
    ),
    Sentence(
        "That is one of the two claims whose verdicts differ only because ten runs decide what three cannot",
        lambda n: _named(n, "parting_by_verdict_only", BY_VERDICT_ONLY),
    ),
    Sentence("Neither learner makes the paper's trot map trot", _trot_does_not_trot),
    Sentence(
        "at ten seeds it is contradicted (Holm p = {glue:text}`ppo_trot_like_holm:.3f`), at three not resolved",
        lambda n: n["ppo_trot_like_holm"] < ALPHA <= n["sac_trot_like_holm"],
    ),
    Sentence(
        "In most runs of both learners the free policy, too, settles on no single clean symmetric gait",
        lambda n: _both(n, lambda n, k: n[f"{k}_free_unclean"] > n[f"{k}_free_n"] / 2),
    ),
    Sentence(
        "The gallop map learns at least as fast as no map, by both measures and under both learners",
        _gallop_learns_as_fast,
    ),
    Sentence(
        "At speed 3 the trot map's runs went slightly farther than the gallop map's under both learners",
        lambda n: _both(n, lambda n, k: n[f"{k}_far_3"] > 0 and n[f"{k}_far_3_p"] < ALPHA),
    ),
    Sentence(
        "neither resolved after the correction",
        lambda n: _both(n, lambda n, k: n[f"{k}_far_3_holm"] >= ALPHA),
    ),
    Sentence(
        "Positive work per metre and the cost of transport tell the two maps apart at neither speed, under "
        "neither learner",
        _same_work,
    ),
    # Where they part
    Sentence(
        "The learners point in opposite directions on the trot map's learning, by both measures, on the "
        "distance at speed 5, and on the paper's energy index at both speeds",
        lambda n: _named(n, "parting_in_direction", IN_DIRECTION),
    ),
    Sentence(
        "On learning speed they part on the trot map only: with SAC it learned more slowly than no map by both "
        "measures, with PPO faster",
        lambda n: n["sac_trot_auc"] < 0 < n["ppo_trot_auc"] and n["sac_trot_sooner_k"] < 0 < n["ppo_trot_sooner_k"],
    ),
    Sentence("The gallop map's two rows point the same way under both learners", _gallop_learns_as_fast),
    Sentence(
        "With PPO the trot map's runs went farther at speed 5, the reverse of the paper's claim",
        lambda n: n["ppo_far_5"] < 0 and n["ppo_far_5_holm"] < ALPHA,
    ),
    Sentence(
        "on the paper's side and far from resolved",
        lambda n: n["sac_far_5"] > 0 and n["sac_far_5_holm"] > 0.5,
    ),
    Sentence(
        "the SAC gallops spent less of the paper's index than the trots at both speeds",
        lambda n: n["sac_index_3"] < 0 and n["sac_index_5"] < 0,
    ),
    Sentence(
        "PPO's gallops spent more at speed 3 and about the same at speed 5",
        lambda n: n["ppo_index_3"] > 0 and n["ppo_index_3_p"] < ALPHA and n["ppo_index_5_p"] > 0.5,
    ),
    Sentence(
        "Per metre the PPO gallop costs more index at both speeds before the correction, and after it at speed 5 only",
        lambda n: (
            n["ppo_ipm_3"] > 0
            and n["ppo_ipm_3_p"] < ALPHA <= n["ppo_ipm_3_holm"]
            and n["ppo_ipm_5"] > 0
            and n["ppo_ipm_5_holm"] < ALPHA
        ),
    ),
    Sentence("Since both learners find the same work per metre for the two maps", _same_work),
    Sentence(
        "PPO's runs often step their fore and hind pairs at different rates",
        lambda n: n["ppo_fig2_mixed"] > n["ppo_fig2_runs"] / 2,
    ),
    Sentence(
        "so in some of them the fore pair is the faster one",
        lambda n: n["ppo_trot_ratio"] != "n/a" and float(n["ppo_trot_ratio"].split(" to ")[0]) < 1,
    ),
    Sentence(
        "and none of SAC's runs of the same three conditions",
        lambda n: n["sac_fig2_runs"] > 0 and n["sac_fig2_mixed"] == 0,
    ),
    Sentence(
        "PPO's final policies hold a motor command at its bound far more often than SAC's",
        lambda n: n["ppo_sat_min"] > 5 * n["sac_sat_max"],
    ),
    Sentence(
        "and its gallop-map runs more often than its trot-map runs at both speeds",
        lambda n: n["ppo_sat_gallop_3"] > n["ppo_sat_trot_3"] and n["ppo_sat_gallop_5"] > n["ppo_sat_trot_5"],
    ),
    # Runs that did not learn
    Sentence("none of SAC's runs fell that far short", lambda n: n["sac_n_lagging"] == 0 < n["ppo_n_lagging"]),
    Sentence(
        "One of them is a minimum-spring gallop",
        lambda n: "gallop-v3-min" in n["ppo_lagging_conditions"].split(", "),
    ),
    Sentence(
        "so the permutation p ({glue:text}`ppo_max_min_perm:.2g`) is far smaller, and the row stays not resolved",
        lambda n: n["ppo_max_min_verdict"] == "not resolved" and n["ppo_max_min_perm"] < n["ppo_max_min_p"] / 4,
    ),
    # Summary
    Sentence("Three seeds resolve none of the rows", lambda n: n["sac_tested"] > 0 and n["sac_resolved"] == 0),
    Sentence(
        "The learners agree on the springs' direction, on the gallop map's learning, on the trot map not trotting "
        "and on the work per metre of the two maps",
        lambda n: _springs_agree(n) and _gallop_learns_as_fast(n) and _trot_does_not_trot(n) and _same_work(n),
    ),
    Sentence(
        "They point in opposite directions on the trot map's learning, the distance at speed 5 and the paper's "
        "energy index",
        lambda n: _named(n, "parting_in_direction", IN_DIRECTION),
    ),
    Sentence(
        "PPO's policies hold their commands at the bounds far more often than SAC's",
        lambda n: n["ppo_sat_min"] > 5 * n["sac_sat_max"],
    ),
)
