"""Chapter 6, "Trot versus gallop": is the trot or the gallop cheaper at speeds 3 and 5?

The chapter repeats the paper's second study (paper Fig. 4) with the book's SAC runs of
experiment ``trot-gallop`` (the gallop and the trot map at target speeds 3 and 5, three seeds
each), and judges its claims with the SAC claims table of the analysis plan
(``quadlab.analysis.claims_table``; its Holm family is all the paper's claims, experiment
``paper``). It adds what the paper does not report: the energy per metre, how fast the "speed
5" runs really ran, and one stumbling episode's weight in a per-metre mean.

Defined here: :func:`numbers` (every value the chapter glues), :func:`tables` (its curated
claims table) and :data:`SENTENCES` (its sentences about the shipped runs, each with its test;
``tests/test_chapter_sentences.py``). The same claims with PPO at ten seeds are chapter 9's
(``chapters/ch09.py``), the cost across six target speeds chapter 10's (``chapters/ch10.py``).
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from chapters.common import Numbers, Sentence

STUDY = "trot-gallop"
ALPHA = 0.05
#: The conditions of the study, in the order of paper Fig. 4's legend.
CONDITIONS = ("gallop-v3-default", "trot-v3-default", "gallop-v5-default", "trot-v5-default")
#: A run "stumbled" at speed 5 when one of its final episodes covered less than this share of
#: its median episode's distance.
STUMBLE_SHARE = 0.5
#: How the claims table names the measures (the cost of transport repeats work per metre).
MEASURES = {
    "distance": "distance (m)",
    "energy_index": "energy index",
    "index_per_metre": "index per metre",
    "energy_per_metre": "work per metre (J/m)",
}
_NAN = math.nan

# --------------------------------------------------------------------------- loading


@cache
def _study(results_dir: str | None):
    """The study's runs (history and status) and the SAC claims table of experiment ``paper``,
    or what there is of them: no results folder gives empty tables."""
    from quadlab.analysis.shipped import ShippedResultsMissing, load_experiment
    from quadlab.runs.results import ResultMismatch

    try:
        study = load_experiment(STUDY, results_dir)
        claims = load_experiment("paper", results_dir).claims()
    except (ShippedResultsMissing, ResultMismatch, OSError, ValueError):
        return None, pd.DataFrame()
    return study, claims


@cache
def _hip_height() -> float:
    from quadlab.measure.body import standing_hip_height

    return standing_hip_height()


def _froude(v: float) -> float:
    from quadlab.sim.constants import G

    return v**2 / (G * _hip_height())


# --------------------------------------------------------------------------- helpers


def _f(x: Any, digits: int = 2) -> str:
    return f"{x:.{digits}f}" if isinstance(x, (int, float, np.floating)) and np.isfinite(x) else "n/a"


def _share(x: float) -> str:
    return f"{100 * x:+.1f} %" if np.isfinite(x) else "n/a"


def _row(claims: pd.DataFrame, speed: int | None, metric: str, claim: str | None = None) -> pd.Series:
    """The study's claims row of ``metric`` at ``speed`` (or named ``claim``); empty if none."""
    if claims.empty:
        return pd.Series(dtype=object)
    rows = claims[(claims["experiment"] == STUDY) & (claims["metric"] == metric)]
    if claim is not None:
        rows = rows[rows["claim"] == claim]
    if speed is not None:
        rows = rows[rows["claim"].str.endswith(f"speed {speed}")]
    return rows.iloc[0] if len(rows) == 1 else pd.Series(dtype=object)


def _num(row: pd.Series, name: str) -> float:
    value = row.get(name, _NAN)
    try:
        return float(value)
    except (TypeError, ValueError):
        return _NAN


def _shares(history: pd.DataFrame) -> dict[tuple[str, int], float]:
    """Each SAC difference (gallop minus trot) as a share of the trot's mean final value."""
    from quadlab.analysis import run_finals

    out = {}
    for metric in ("energy_index", "index_per_metre", "energy_per_metre"):
        finals = run_finals(history, metric).groupby("condition")["value"].mean() if len(history) else pd.Series()
        for speed in (3, 5):
            trot = finals.get(f"trot-v{speed}-default", _NAN)
            out[metric, speed] = (finals.get(f"gallop-v{speed}-default", _NAN) - trot) / trot
    return out


def _amended_family_changes(claims: pd.DataFrame) -> int:
    """How many of the study's verdicts would change under the plan's amendment of
    2026-12-19, item 1: the cost-of-transport rows (the work-per-metre tests again) and rows
    that cannot reach p < 0.05 at their number of runs (a binomial of 3 runs) leave the family."""
    from quadlab.analysis import holm

    if claims.empty:
        return 0
    smallest_p = np.where(claims["test"] == "binomial", 2 * 0.5 ** claims["n_a"].astype(float), 0.0)
    family = claims["p"].notna() & (claims["metric"] != "cost_of_transport") & (smallest_p <= ALPHA)
    p_holm = pd.Series(np.nan, index=claims.index)
    p_holm[family] = holm(claims.loc[family, "p"])
    ours = claims[(claims["experiment"] == STUDY) & family]
    resolved_now = ours["verdict"].isin(["supported", "contradicted"])
    resolved_then = p_holm[ours.index] < ALPHA
    return int((resolved_now != resolved_then).sum())


# --------------------------------------------------------------------------- the numbers


@cache
def _numbers(results_dir: str | None) -> dict[str, Any]:
    from quadlab.analysis import late_change
    from quadlab.analysis.tables import final_table, per_run_final

    study, claims = _study(results_dir)
    history = study.history if study is not None else pd.DataFrame()
    n: dict[str, Any] = {
        "ch06_n_finished": study.n_finished if study is not None else 0,
        "ch06_n_total": study.n_total if study is not None else 12,
        "ch06_hip_height_value": _hip_height(),
        "ch06_froude_3_value": _froude(3.0),
        "ch06_froude_5_value": _froude(5.0),
        "ch06_complete": study is not None and study.n_finished == study.n_total,
    }
    n["ch06_froude_3"] = _f(n["ch06_froude_3_value"], 1)
    n["ch06_froude_5"] = _f(n["ch06_froude_5_value"], 1)

    # speed 5 was not reached
    has_runs = len(history) > 0
    table = final_table(history, conditions=list(CONDITIONS), metrics=("mean_speed",)) if has_runs else None
    fast = [c for c in CONDITIONS[2:] if table is not None and c in table.index]
    reached = table.loc[fast, "mean_speed"] if fast else pd.Series(dtype=float)
    share = reached / 5.0
    late = late_change(history, "distance", steps=100_000) if has_runs else pd.DataFrame(columns=["condition"])
    late_fast = late[late["condition"].isin(fast)]["change"] if len(late) else pd.Series(dtype=float)
    froude = reached.map(_froude)
    n["ch06_v5_reached"] = f"{_f(reached.min(), 1)} to {_f(reached.max(), 1)}" if len(reached) else "n/a"
    n["ch06_v5_share_value"] = float(share.max()) if len(share) else _NAN
    n["ch06_v5_share"] = f"{100 * n['ch06_v5_share_value']:.0f}" if len(share) else "n/a"
    n["ch06_v5_froude"] = f"{_f(froude.min(), 1)} to {_f(froude.max(), 1)}" if len(froude) else "n/a"
    n["ch06_v5_froude_min_value"] = float(froude.min()) if len(froude) else _NAN
    n["ch06_v5_froude_max_value"] = float(froude.max()) if len(froude) else _NAN
    n["ch06_v5_late_value"] = float(late_fast.max()) if late_fast.notna().any() else _NAN
    n["ch06_v5_late"] = f"{100 * n['ch06_v5_late_value']:.0f}" if np.isfinite(n["ch06_v5_late_value"]) else "n/a"
    gallop_5, trot_5 = (reached.get(c, _NAN) for c in CONDITIONS[2:])
    n["ch06_v5_gallop_faster"] = bool(gallop_5 > trot_5)

    # the energy at speed 5, episode by episode
    fast_history = history[history["target_speed"] == 5.0] if has_runs else history
    if len(fast_history):
        mean_ep = per_run_final(fast_history, metrics=("energy_per_metre",))
        median_ep = per_run_final(fast_history, metrics=("energy_per_metre", "distance"), statistic="median")
        shortest = per_run_final(fast_history, metrics=("distance",), statistic="min")
        stumbled = shortest["distance"] < STUMBLE_SHARE * median_ep["distance"]
        by_condition = median_ep.groupby("condition")["energy_per_metre"].mean()
        lift = (mean_ep["energy_per_metre"] / median_ep["energy_per_metre"])[stumbled]
        n.update(
            ch06_fast_runs=len(mean_ep),
            ch06_short_runs=int(stumbled.sum()),
            ch06_shortest=_f(shortest["distance"].min(), 0),
            ch06_stumble_lift_value=float(lift.min()) if len(lift) else _NAN,
            ch06_gallop_jm_value=float(by_condition.get(CONDITIONS[2], _NAN)),
            ch06_trot_jm_value=float(by_condition.get(CONDITIONS[3], _NAN)),
        )
    else:
        n.update(ch06_fast_runs=0, ch06_short_runs=0, ch06_shortest="n/a", ch06_stumble_lift_value=_NAN)
        n.update(ch06_gallop_jm_value=_NAN, ch06_trot_jm_value=_NAN)
    n["ch06_gallop_jm"] = _f(n["ch06_gallop_jm_value"], 0)
    n["ch06_trot_jm"] = _f(n["ch06_trot_jm_value"], 0)

    # the claims rows, for the sentences about them
    for metric in (*MEASURES, "cost_of_transport"):
        for speed in (3, 5):
            row = _row(claims, speed, metric)
            for name in ("effect", "ci_lo", "ci_hi", "p", "p_holm", "expected_sign"):
                n[f"ch06_{metric}_{speed}_{name}"] = _num(row, name)
            n[f"ch06_{metric}_{speed}_verdict"] = row.get("verdict", "no data")
    ours = claims[claims["experiment"] == STUDY] if len(claims) else claims
    n["ch06_n_rows"] = len(ours)
    n["ch06_n_not_resolved"] = int((ours["verdict"] == "not resolved").sum()) if len(ours) else 0
    shown = ours[ours["metric"] != "cost_of_transport"] if len(ours) else ours
    n["ch06_n_shown"] = len(shown)
    n["ch06_n_paper_way"] = int((np.sign(shown["effect"]) == shown["expected_sign"]).sum()) if len(shown) else 0
    excludes = (shown["ci_lo"] > shown["null"]) | (shown["ci_hi"] < shown["null"]) if len(shown) else []
    n["ch06_excluding_zero"] = (
        "; ".join(sorted(f"{m} {c.split()[-1]}" for m, c in zip(shown["metric"][excludes], shown["claim"][excludes])))
        or "none"
    )
    n["ch06_amended_changes"] = _amended_family_changes(claims)
    n["ch06_n_family"] = int(claims["p_holm"].notna().sum()) if len(claims) else 0

    # the summary's shares: gallop minus trot over the trot, per measure and speed
    for (metric, speed), value in _shares(history).items():
        n[f"sac_share_{metric}_{speed}"] = _share(value)
        n[f"sac_share_{metric}_{speed}_value"] = value
    return n


def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every value chapter 6 glues, by name, and the few more its sentences are tested on (NaN,
    "n/a" or 0 where the runs do not give them)."""
    return dict(_numbers(None if results_dir is None else str(Path(results_dir))))


# --------------------------------------------------------------------------- the claims table


def _why(row: pd.Series) -> str:
    """One short reason for a row's verdict."""
    if row["verdict"] in ("supported", "contradicted"):
        return f"Holm p < {ALPHA:g}"
    if not np.isfinite(row["p"]):
        return "no test"
    if row["p"] < ALPHA:
        return f"p < {ALPHA:g}, not after Holm"
    return "interval holds 0"


def _short_claim(row: pd.Series) -> str:
    """The claim in a few words: "trot runs farther at speed 3" (the difference it tests is the
    first-named gait minus the other)."""
    claim = str(row["claim"])
    for long in ("slightly ", " than gallop", " than trot"):
        claim = claim.replace(long, "")
    return claim


def claims_table(results_dir: str | None = None) -> pd.DataFrame:
    """The study's rows of the SAC claims table, curated: per claim and measure, the difference
    with its 95 % Welch interval, p and Holm p, whether the estimate points the paper's way, the
    verdict and why. The cost of transport's rows are left out: it is work per metre divided by
    the robot's weight, so its tests are the work-per-metre tests again."""
    _, claims = _study(None if results_dir is None else str(Path(results_dir)))
    columns = ["difference [95 %]", "p", "Holm p", "direction", "verdict", "why"]
    if claims.empty:
        return pd.DataFrame(columns=columns)
    ours = claims[(claims["experiment"] == STUDY) & claims["metric"].isin(list(MEASURES))]
    order = {m: i for i, m in enumerate(MEASURES)}
    claim_order = {c: i for i, c in enumerate(dict.fromkeys(ours["claim"]))}
    ours = ours.assign(_claim=ours["claim"].map(claim_order), _metric=ours["metric"].map(order))
    ours = ours.sort_values(["_claim", "_metric"], kind="stable")
    rows, index = [], []
    for _, r in ours.iterrows():
        digits = 0 if r["metric"] in ("energy_index", "energy_per_metre") else 1
        index.append((_short_claim(r), MEASURES[r["metric"]]))
        rows.append(
            {
                "difference [95 %]": f"{r['effect']:.{digits}f} [{r['ci_lo']:.{digits}f}, {r['ci_hi']:.{digits}f}]",
                "p": _f(r["p"], 3),
                "Holm p": _f(r["p_holm"], 2),
                "direction": "the paper's" if np.sign(r["effect"]) == r["expected_sign"] else "the other",
                "verdict": r["verdict"],
                "why": _why(r),
            }
        )
    return pd.DataFrame(rows, columns=columns, index=pd.MultiIndex.from_tuples(index, names=["claim", "measure"]))


def tables(results_dir: str | None = None) -> dict[str, pd.DataFrame]:
    """The chapter's curated table, glued as a figure."""
    return {"ch06_claims_table": claims_table(results_dir)}


# --------------------------------------------------------------------------- the sentences


def _v(n: Numbers, name: str) -> float:
    try:
        return float(n.get(name, _NAN))
    except (TypeError, ValueError):
        return _NAN


def _gap(n: Numbers) -> float:
    """How far the faster speed-5 condition stayed below its target, as a share of it."""
    return 1 - _v(n, "ch06_v5_share_value")


def _claim(n: Numbers, metric: str, speed: int, name: str = "effect") -> float:
    return _v(n, f"ch06_{metric}_{speed}_{name}")


def _not_resolved(n: Numbers, metric: str, speed: int) -> bool:
    return n.get(f"ch06_{metric}_{speed}_verdict") == "not resolved"


SENTENCES: tuple[Sentence, ...] = (
    Sentence(
        "Speed 3 sits close to the lower edge of the Froude range in which mammals change from trot to gallop, speed "
        "5 far above it.",
        lambda n: 1.8 < _v(n, "ch06_froude_3_value") < 2.2 and _v(n, "ch06_froude_5_value") > 4.0,
    ),
    # what three seeds can settle: the claims table
    Sentence(
        "Three seeds per map resolve none of the study's rows after the correction.",
        lambda n: n["ch06_n_rows"] > 0 and n["ch06_n_not_resolved"] == n["ch06_n_rows"],
    ),
    Sentence(
        "Of the {glue:text}`ch06_n_shown` rows in the table, {glue:text}`ch06_n_paper_way` point the paper's way; "
        "the one that does not is positive work per metre at speed 5",
        lambda n: (
            n["ch06_n_paper_way"] == n["ch06_n_shown"] - 1
            and _claim(n, "energy_per_metre", 5) > 0
            and _claim(n, "energy_per_metre", 3) < 0
        ),
    ),
    Sentence(
        "Before the correction the intervals of two rows exclude zero: the trot map's extra distance at speed 3 and "
        "the gallop map's lower energy index at speed 5.",
        lambda n: n["ch06_excluding_zero"] == "distance 3; energy_index 5",
    ),
    Sentence(
        "it changes no verdict of this chapter",
        lambda n: n["ch06_amended_changes"] == 0,
    ),
    # speed 5 was not reached
    Sentence(
        "Neither speed-5 condition came near its target",
        lambda n: _gap(n) > 0.15,
    ),
    Sentence(
        "far less than the gap",
        lambda n: _v(n, "ch06_v5_late_value") < _gap(n) / 2,
    ),
    Sentence(
        "the upper edge of the range in which mammals switch from trot to gallop",
        lambda n: 2.5 < _v(n, "ch06_v5_froude_min_value") and _v(n, "ch06_v5_froude_max_value") < 3.5,
    ),
    # the energy at speed 5, episode by episode
    Sentence(
        "Under the paper's index the gallop is cheaper than the trot at speed 5 as well, with a Welch interval clear "
        "of zero, though not after the correction for the family of claims.",
        lambda n: (
            _claim(n, "energy_index", 5) < 0
            and _claim(n, "energy_index", 5, "ci_hi") < 0
            and _not_resolved(n, "energy_index", 5)
        ),
    ),
    Sentence(
        "Per metre of positive work and in the cost of transport the point estimates lie on the trot's side.",
        lambda n: all(
            _claim(n, m, 5) > 0 and _not_resolved(n, m, 5) for m in ("energy_per_metre", "cost_of_transport")
        ),
    ),
    Sentence(
        "had such an episode: in its final evaluations it once covered only",
        lambda n: n["ch06_short_runs"] == 1,
    ),
    Sentence(
        "that episode alone lifts its mean cost per metre well above its median one",
        lambda n: _v(n, "ch06_stumble_lift_value") > 1.2,
    ),
    Sentence(
        "Taking each run's median episode removes the outlier, but not the result",
        lambda n: _v(n, "ch06_gallop_jm_value") >= _v(n, "ch06_trot_jm_value"),
    ),
    Sentence("The gallop also ran a little faster than the trot", lambda n: bool(n["ch06_v5_gallop_faster"])),
    Sentence(
        "points the paper's way for the measure the paper chose, though three seeds do not resolve it after the "
        "correction, and the other way for work per metre and the cost of transport",
        lambda n: (
            _claim(n, "energy_index", 5) < 0
            and _not_resolved(n, "energy_index", 5)
            and _claim(n, "energy_per_metre", 5) > 0
            and _claim(n, "cost_of_transport", 5) > 0
        ),
    ),
    # summary
    Sentence(
        'the "speed 5" runs stopped well short of 5 m/s',
        lambda n: _gap(n) > 0.15,
    ),
    Sentence(
        "By the paper's index per episode the SAC gallop spent less than the trot at both speeds",
        lambda n: _v(n, "sac_share_energy_index_3_value") < 0 and _v(n, "sac_share_energy_index_5_value") < 0,
    ),
    Sentence(
        "per metre of that index it stays cheaper",
        lambda n: _v(n, "sac_share_index_per_metre_3_value") < 0 and _v(n, "sac_share_index_per_metre_5_value") < 0,
    ),
    Sentence(
        "at speed 5 its advantage per metre is larger than per episode",
        lambda n: _v(n, "sac_share_index_per_metre_5_value") < _v(n, "sac_share_energy_index_5_value") < 0,
    ),
    Sentence(
        "By positive work per metre it is cheaper at speed 3 and dearer at speed 5",
        lambda n: _v(n, "sac_share_energy_per_metre_3_value") < 0 < _v(n, "sac_share_energy_per_metre_5_value"),
    ),
    Sentence(
        "by each run's median episode the gallop still does more work per metre than the trot",
        lambda n: _v(n, "ch06_gallop_jm_value") > _v(n, "ch06_trot_jm_value"),
    ),
    Sentence(
        "Three seeds resolve none of these differences after the correction.",
        lambda n: n["ch06_n_rows"] > 0 and n["ch06_n_not_resolved"] == n["ch06_n_rows"],
    ),
)
