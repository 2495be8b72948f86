"""Chapter 8, "Beyond the paper": the phase-delayed gallop, 6-D or 12-D actions, a study of your own.

Most of chapter 8 is about machinery that needs no shipped results: the delayed gallop's map
and the lag a delay gives (:func:`quadlab.studies.delays.stride_lag_of_delay`), the delay line
as hidden state, the 12-D action of the released code and SAC's entropy target, and a study
file run with ``quadlab sweep``. Its numbers about results are few: the training rate of the
book's SAC runs (the cost of a study, section "Your own study") and, in "Open questions", the
energy rows of both learners' claims tables and the speeds the speed-5 runs reached. The claims
themselves, with both learners, are chapter 9's (:mod:`chapters.ch09`, whose loaded runs and
claims tables this module shares).

Defined in chapter 8: the sentences of sections "A gallop with a phase delay" and "Open
questions", and the numbers of exercise 4 (:func:`exercise_numbers`).
"""

from __future__ import annotations

import math
import tempfile
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from chapters import ch09
from chapters.common import Sentence

_ENERGY = "gallop uses less energy than trot at speed {}"
_NAN = math.nan
#: Exercise 4's study file: the 6-D and 12-D gallop at two speeds, five seeds.
EXERCISE_GRID = """\
seeds: [0, 1, 2, 3, 4]
grid: {gait: [gallop, gallop-12d], target_speed: [3.0, 5.0]}
"""


def _results(results_dir: str | None) -> str | None:
    return None if results_dir is None else str(results_dir)


def _value(table: pd.DataFrame, claim: str, metric: str, column: str) -> float:
    if "claim" not in table:
        return _NAN
    rows = table[(table["claim"] == claim) & (table["metric"] == metric)]
    try:
        return float(rows.iloc[0][column]) if len(rows) == 1 else _NAN
    except (TypeError, ValueError):
        return _NAN


def _energy_numbers(results: str | None) -> dict[str, Any]:
    n: dict[str, Any] = {}
    sac, ppo = ch09.claims(ch09.SAC, results), ch09.claims(ch09.PPO, results)
    energy = sac[sac["experiment"] == "trot-gallop"] if "experiment" in sac else sac.iloc[0:0]
    energy = energy[energy["claim"].str.startswith("gallop uses less energy")] if len(energy) else energy
    n["sac_energy_rows"] = len(energy)
    n["sac_energy_unresolved"] = int((energy["verdict"] == "not resolved").sum()) if len(energy) else 0
    for speed in (3, 5):
        claim = _ENERGY.format(speed)
        n[f"sac_index_{speed}"] = _value(sac, claim, "energy_index", "effect")
        for column, suffix in (("effect", ""), ("p", "_p"), ("p_holm", "_holm")):
            n[f"ppo_ipm_{speed}{suffix}"] = _value(ppo, claim, "index_per_metre", column)
        n[f"work_p_{speed}"] = min(_value(table, claim, "energy_per_metre", "p") for table in (sac, ppo))
    return n


def _speed_numbers(results: str | None) -> dict[str, Any]:
    """The fastest final mean speed among the runs at the highest target speed (5 m/s)."""
    from quadlab.analysis import run_finals

    fastest, target = [], _NAN
    for label in (ch09.SAC, ch09.PPO):
        found = ch09.experiment(label, results)
        target = max(c.target_speed for c in found.configs)
        fast = {c.condition for c in found.configs if c.target_speed == target}
        if found.history.empty:
            continue
        finals = run_finals(found.history, "mean_speed")
        fastest += list(finals[finals["condition"].isin(fast)]["value"].dropna())
    return {"v5_fastest": max(fastest) if fastest else _NAN, "v5_target": target}


def _delay_numbers() -> dict[str, Any]:
    from quadlab.studies.delays import stride_lag_of_delay

    return {"lag_one_step": stride_lag_of_delay(1, 4.0), "lag_15_at_4": stride_lag_of_delay(15, 4.0)}


@cache
def _numbers(results: str | None) -> dict[str, Any]:
    rate = ch09.experiment(ch09.SAC, results).training_cost().steps_per_s
    n: dict[str, Any] = {"ch08_rate": rate}
    named = {**_energy_numbers(results), **_speed_numbers(results), **_delay_numbers()}
    n.update({f"ch08_{name}": value for name, value in named.items()})
    return n


def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every value chapter 8's text glues, by name (NaN where runs are missing)."""
    return dict(_numbers(_results(results_dir)))


def exercise_numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Exercise 4's cost: the runs of :data:`EXERCISE_GRID` at the book's SAC rate."""
    from quadlab.runs.experiments import experiment_configs

    rate = numbers(results_dir)["ch08_rate"]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "six_or_twelve_at_two_speeds.yaml"
        path.write_text(EXERCISE_GRID)
        steps = sum(c.total_steps for c in experiment_configs(str(path), quick=False))
    hours = steps / rate / 3600 if rate and np.isfinite(rate) else _NAN
    return {"ex_core_hours": hours, "ex_hours_two_cores": hours / 2}


SENTENCES: tuple[Sentence, ...] = (
    # A gallop with a phase delay
    Sentence(
        "At 4 Hz a delay of 15 steps (0.75 s) is exactly three strides",
        lambda n: n["ch08_lag_15_at_4"] == 0.0,
    ),
    # Open questions
    Sentence(
        "Three SAC seeds leave every one of these rows not resolved",
        lambda n: n["ch08_sac_energy_rows"] > 0 and n["ch08_sac_energy_unresolved"] == n["ch08_sac_energy_rows"],
    ),
    Sentence(
        "With ten PPO seeds the gallop costs more index per metre than the trot at speed 5, after the "
        "correction for the family",
        lambda n: n["ch08_ppo_ipm_5"] > 0 and n["ch08_ppo_ipm_5_holm"] < ch09.ALPHA,
    ),
    Sentence(
        "and points the same way at speed 3 without surviving it",
        lambda n: n["ch08_ppo_ipm_3"] > 0 and n["ch08_ppo_ipm_3_p"] < ch09.ALPHA <= n["ch08_ppo_ipm_3_holm"],
    ),
    Sentence(
        "work per metre tells the two apart at neither speed, under neither learner",
        lambda n: min(n["ch08_work_p_3"], n["ch08_work_p_5"]) > 0.1,
    ),
    Sentence(
        "Whether the SAC gallops' lower index holds up needs more SAC seeds",
        lambda n: (
            n["ch08_sac_index_3"] < 0
            and n["ch08_sac_index_5"] < 0
            and n["ch08_sac_energy_unresolved"] == n["ch08_sac_energy_rows"]
        ),
    ),
    Sentence(
        "The speed-5 runs settled well below their target",
        lambda n: n["ch08_v5_fastest"] < 0.85 * n["ch08_v5_target"],
    ),
)
