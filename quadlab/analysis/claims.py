"""The paper's claims as one table: effect, confidence interval and a verdict per claim."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import pandas as pd

from quadlab.analysis.curves import convergence, final_values
from quadlab.analysis.gait_runs import gait_labels
from quadlab.analysis.statistics import bootstrap_diff, hierarchical_bootstrap, hierarchical_bootstrap_diff
from quadlab.util.validate import integer

if TYPE_CHECKING:
    from quadlab.measure.rollout import Rollout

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

# --------------------------------------------------------------------------- claims


#: Seeds per group a verdict needs: the paper's design. Fewer give intervals that hold little or
#: none of the seed-to-seed spread (chapter 6 measures how often even three miss).
MIN_SEEDS_FOR_VERDICT = 3


def verdict(
    lo: float, hi: float, expected_sign: int, n_seeds: int, null: float = 0.0, min_seeds: int = MIN_SEEDS_FOR_VERDICT
) -> str:
    """ "confirmed" if the CI ``[lo, hi]`` lies beyond ``null`` on the expected side,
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


def _claim_row(
    claim: str,
    experiment: str,
    metric: str,
    statistic: str,
    comparison: str,
    expected_sign: int,
    est: tuple[float, float, float],
    n_a: int,
    n_b: int,
    null: float = 0.0,
) -> dict[str, Any]:
    effect, lo, hi = est  # the verdict is added by claims_table, which knows min_seeds
    return {
        "claim": claim,
        "experiment": experiment,
        "metric": metric,
        "statistic": statistic,
        "comparison": comparison,
        "expected_sign": expected_sign,
        "null": null,
        "effect": effect,
        "ci_lo": lo,
        "ci_hi": hi,
        "n_runs_a": n_a,
        "n_runs_b": n_b,
    }


def _short(condition: str) -> str:
    """'gallop-v3-default' -> 'gallop v3'; 'gallop-v3-max' -> 'gallop v3 max'."""
    gait, speed, *rest = condition.split("-")
    springs = "-".join(rest)
    return f"{gait} {speed}" + ("" if springs == "default" else f" {springs}")


def _per_run_diff(
    claim: str,
    experiment: str,
    per_run: pd.DataFrame,
    column: str,
    metric: str,
    a: str,
    b: str,
    sign: int,
    n_boot: int,
    seed: int,
) -> dict[str, Any]:
    va = per_run.loc[per_run["condition"] == a, column].dropna().to_numpy()
    vb = per_run.loc[per_run["condition"] == b, column].dropna().to_numpy()
    est = bootstrap_diff(va, vb, n_boot=n_boot, seed=seed)
    return _claim_row(claim, experiment, metric, column, f"{_short(a)} - {_short(b)}", sign, est, len(va), len(vb))


def _final_diff(
    claim: str,
    experiment: str,
    history: pd.DataFrame,
    metric: str,
    a: str,
    b: str,
    sign: int,
    window: int,
    n_boot: int,
    seed: int,
) -> dict[str, Any]:
    fv = final_values(history, metric, window)
    fa, fb = fv[fv["condition"] == a], fv[fv["condition"] == b]
    est = hierarchical_bootstrap_diff(fa, fb, n_boot=n_boot, seed=seed)
    return _claim_row(
        claim,
        experiment,
        metric,
        "final",
        f"{_short(a)} - {_short(b)}",
        sign,
        est,
        fa["run_id"].nunique(),
        fb["run_id"].nunique(),
    )


def _condition_of(run_id: str, history: pd.DataFrame) -> str:
    match = history.loc[history["run_id"] == run_id, "condition"]
    if len(match):
        return str(match.iloc[0])
    return run_id.rsplit("-", 2)[0]  # run ids are "<condition>-s<seed>-<hash>"


def _gait_fraction_rows(
    history: pd.DataFrame, rollouts: Mapping[str, Sequence[Rollout]], n_boot: int, seed: int
) -> list[dict[str, Any]]:
    labels = gait_labels(rollouts)
    labels["condition"] = [_condition_of(r, history) for r in labels["run_id"]]
    specs = [
        (
            "gallop specification gives a bound (or pronk)",
            "gallop-v3-default",
            lambda lab: lab in INTENDED_GAITS["gallop"],
            "bound or pronk",
        ),
        (
            "trot specification gives a trot-like gait",
            "trot-v3-default",
            lambda lab: lab in INTENDED_GAITS["trot"],
            "trot-like",
        ),
        (
            "no specification gives no single clean symmetric gait",
            "none-v3-default",
            lambda lab: lab not in CLEAN_SYMMETRIC_GAITS,
            "not bound/pronk/trot-like",
        ),
    ]
    rows = []
    for claim, condition, is_hit, what in specs:
        g = labels[labels["condition"] == condition]
        frame = pd.DataFrame(
            {"run_id": g["run_id"], "episode": g["episode"], "value": [float(is_hit(lab)) for lab in g["label"]]}
        )
        est = hierarchical_bootstrap(frame, n_boot=n_boot, seed=seed)
        n = g["run_id"].nunique()
        rows.append(
            _claim_row(
                claim,
                "gait-spec",
                "gait label",
                "fraction",
                f"{_short(condition)} episodes: {what}",
                +1,
                est,
                n,
                n,
                null=0.5,
            )
        )
    return rows


def claims_table(
    history: pd.DataFrame,
    rollouts: Mapping[str, Sequence[Rollout]] | None = None,
    window: int = 10,
    n_boot: int = 10_000,
    seed: int = 0,
    min_seeds: int = MIN_SEEDS_FOR_VERDICT,
) -> pd.DataFrame:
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
        rows.append(
            _per_run_diff(
                f"{name} specification speeds up learning (AUC)",
                "gait-spec",
                conv,
                "auc",
                "distance",
                spec,
                none,
                +1,
                n_boot,
                seed,
            )
        )
    for spec, name in ((gallop3, "gallop"), (trot3, "trot")):
        rows.append(
            _per_run_diff(
                f"{name} specification reaches 90 % of its final distance sooner",
                "gait-spec",
                conv,
                "steps_to_fraction",
                "distance",
                none,
                spec,
                +1,
                n_boot,
                seed,
            )
        )
    if rollouts is not None:
        rows.extend(_gait_fraction_rows(history, rollouts, n_boot, seed))
    rows.append(
        _final_diff(
            "trot runs slightly farther than gallop at speed 3",
            "trot-gallop",
            history,
            "distance",
            trot3,
            gallop3,
            +1,
            window,
            n_boot,
            seed,
        )
    )
    rows.append(
        _final_diff(
            "gallop runs farther than trot at speed 5",
            "trot-gallop",
            history,
            "distance",
            gallop5,
            trot5,
            +1,
            window,
            n_boot,
            seed,
        )
    )
    for metric in ("energy_index", "energy_per_metre", "cost_of_transport"):
        for g, t, speed in ((gallop3, trot3, 3), (gallop5, trot5, 5)):
            rows.append(
                _final_diff(
                    f"gallop uses less energy than trot at speed {speed}",
                    "trot-gallop",
                    history,
                    metric,
                    g,
                    t,
                    -1,
                    window,
                    n_boot,
                    seed,
                )
            )
    for a, b, what in (
        (smax, smin, "max than min"),
        (smax, gallop3, "max than default"),
        (gallop3, smin, "default than min"),
    ):
        rows.append(
            _final_diff(
                f"more spring effect runs farther ({what})",
                "springs",
                history,
                "distance",
                a,
                b,
                +1,
                window,
                n_boot,
                seed,
            )
        )
    for metric in ("energy_index", "energy_per_metre", "cost_of_transport"):
        rows.append(
            _final_diff(
                "more spring effect uses less energy (max than min)",
                "springs",
                history,
                metric,
                smax,
                smin,
                -1,
                window,
                n_boot,
                seed,
            )
        )
    out = pd.DataFrame(rows)
    out["verdict"] = [
        verdict(r.ci_lo, r.ci_hi, r.expected_sign, min(r.n_runs_a, r.n_runs_b), r.null, min_seeds)
        for r in out.itertuples()
    ]
    return out
