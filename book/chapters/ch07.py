"""Chapter 7, "Joint springs": what the paper's three spring conditions do, passively and in the runs.

The chapter (``book/07_joint_springs.ipynb``) argues, section by section:

- "What a swing costs the motor": driving the held left hind thigh at half torque, a resonant
  swing costs more positive work per rad² than a slow one (the damper is fed at full speed),
  while resonance buys amplitude (:func:`swing_numbers`, from the simulated swings at
  :data:`DRIVE_FREQUENCIES`);
- "What learning made of it: paper Fig. 5": the learned gallops stride below every natural
  frequency of the leg joints, whatever the damping;
- the claims rows of the study (SAC, three seeds) as one table with a verdict and a why
  (:func:`claims_table`): every row on the paper's side, none resolved after the correction;
  PPO at ten seeds (chapter 9) agrees in direction.

:func:`numbers` computes every value the chapter glues; :data:`SENTENCES` are the chapter's
sentences about the results, each with its test on ``numbers()``.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import numpy as np
import pandas as pd

from chapters.common import Sentence
from chapters.common import p_text as _p

CONDITIONS = ("gallop-v3-min", "gallop-v3-default", "gallop-v3-max")
#: The claims rows of this chapter in the claims tables (``experiment`` column).
EXPERIMENT = "springs"
#: The joint the chapter drives, the drive frequencies (Hz) and what counts as a slow swing.
JOINT = "lh_thigh"
DRIVE_FREQUENCIES = np.linspace(1.5, 7.0, 28)
SLOW_HZ = 2.0
NAN = math.nan
#: Words for a row's direction: (the paper's, the other), by measure.
_DIRECTION = {"distance": ("farther", "shorter")}
_UNITS = {"distance": " m", "energy_per_metre": " J/m", "index_per_metre": " /m", "energy_index": ""}
_MEASURES = {
    "distance": "distance",
    "energy_index": "energy index",
    "energy_per_metre": "positive work per metre",
    "index_per_metre": "energy index per metre",
    "cost_of_transport": "cost of transport",
}


# ----------------------------------------------------------------------------- the held leg


def swing_numbers(frequencies: np.ndarray, swings: list) -> dict[str, Any]:
    """What the driven swings of the default hind thigh (one ``DrivenSwing`` per frequency of
    ``frequencies``) say: the cost per rad² of a slow and of a resonant swing, the amplitude
    bought at resonance, and the linear theory's numbers beside them."""
    from quadlab.analysis.tables import left_joint_table

    cost = np.array([s.cost_per_rad2 for s in swings])
    amplitude = np.array([s.amplitude for s in swings])
    k, c, f_n, zeta = left_joint_table().loc[JOINT, ["stiffness", "damping", "natural_frequency_hz", "damping_ratio"]]
    slow = frequencies <= SLOW_HZ
    cost_slow, cost_resonant = float(cost[slow].mean()), float(np.interp(f_n, frequencies, cost))
    return {
        "ch07_fn_thigh": f"{f_n:.2f}",
        "ch07_fn": float(f_n),
        "ch07_zeta_thigh": f"{zeta:.2f}",
        "ch07_zeta": float(zeta),
        "ch07_cost_slow": f"{cost_slow:.0f}",
        "ch07_cost_resonant": f"{cost_resonant:.0f}",
        "ch07_resonant_over_slow": cost_resonant / cost_slow,
        "ch07_cost_rises_above_resonance": bool(np.all(np.diff(cost[frequencies >= f_n]) > 0)),
        "ch07_amp_slow": f"{amplitude[slow].mean():.2f}",
        "ch07_amp_peak": f"{amplitude.max():.2f}",
        "ch07_peak_over_slow": float(amplitude.max() / amplitude[slow].mean()),
        "ch07_f_amp_peak": f"{frequencies[amplitude.argmax()]:.1f}",
        "ch07_f_amp_peak_hz": float(frequencies[amplitude.argmax()]),
        "ch07_k_thigh": f"{k:.0f}",
        "ch07_pi_c_wn": f"{np.pi * c * 2 * np.pi * f_n:.0f}",
        "ch07_two_pi_zeta": f"{2 * np.pi * zeta:.1f}",
        "ch07_zeta_even": f"{1 / (2 * np.pi):.2f}",
        "_frequencies": frequencies,
        "_cost": cost,
    }


@cache
def _simulated() -> dict[str, Any]:
    from quadlab.analysis.tables import left_joint_table
    from quadlab.studies.passive import held_model
    from quadlab.studies.resonance import driven_swing

    model = held_model()
    swings = [driven_swing(JOINT, f, ctrl=0.5, model=model) for f in DRIVE_FREQUENCIES]
    out = swing_numbers(DRIVE_FREQUENCIES, swings)
    band = left_joint_table()["natural_frequency_hz"]
    out["ch07_band_lo"], out["ch07_band_hi"] = f"{band.min():.2f}", f"{band.max():.2f}"
    out["ch07_band_min_hz"] = float(band.min())
    return out


# ----------------------------------------------------------------------------- the runs


@cache
def _experiment(name: str, results_dir: str | None):
    """The finished runs of experiment ``name``, or None when there are none to read."""
    from quadlab.analysis.shipped import load_experiment

    try:
        found = load_experiment(name, results_dir)
    except Exception:  # no shipped results, or a student's folder that does not verify
        return None
    return found if found.n_finished else None


def learner_claims(experiment: str, results_dir: str | None = None) -> pd.DataFrame:
    """This chapter's rows of one learner's claims table ("paper" for SAC, "paper-ppo" for
    PPO), with the whole family's ``p_holm``: the table the "What holds up" box reads."""
    import findings

    try:
        table = findings.learner_table(experiment, results_dir)
    except Exception:  # no runs to read
        table = pd.DataFrame()
    if "experiment" not in table:
        return pd.DataFrame(columns=["claim", "metric", "verdict"])
    return table[table["experiment"] == EXPERIMENT].reset_index(drop=True)


def _on_the_papers_side(table: pd.DataFrame) -> bool:
    """Every row's effect on the side the paper reports (False without rows)."""
    if table.empty or "effect" not in table:
        return False
    return bool((np.sign(table["effect"] - table["null"]) == table["expected_sign"]).all())


def _claims_numbers(results_dir: str | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for learner, experiment in (("sac", "paper"), ("ppo", "paper-ppo")):
        table = learner_claims(experiment, results_dir)
        resolved = table[table["verdict"].isin(["supported", "contradicted"])]
        out[f"ch07_{learner}_n_rows"] = len(table)
        out[f"ch07_{learner}_n_resolved"] = len(resolved)
        out[f"ch07_{learner}_paper_side"] = _on_the_papers_side(table)
        out[f"ch07_{learner}_no_data"] = int((table["verdict"] == "no data").sum()) if len(table) else 1
        out[f"ch07_{learner}_n_uncorrected"] = int((table["p"] < 0.05).sum()) if "p" in table else 0
        out[f"ch07_{learner}_resolved"] = (
            "; ".join(
                f"{_MEASURES.get(r.metric, r.metric)}, {_comparison(r.comparison)}" for r in resolved.itertuples()
            )
            or "none"
        )
    return out


def _comparison(text: str) -> str:
    """ "gallop v3 max - gallop v3 min" as "max - min" (the spring conditions by name)."""
    for old, new in (("gallop v3 max", "max"), ("gallop v3 min", "min"), ("gallop v3", "default")):
        text = text.replace(old, new)
    return text


def _strides(results_dir: str | None, simulated: dict[str, Any]) -> dict[str, Any]:
    """Section "What learning made of it": the learned gallops' stride frequencies."""
    from quadlab.analysis import gait_table

    found = _experiment("springs", results_dir)
    gaits = gait_table(found.rollouts, found.configs) if found else pd.DataFrame(columns=["condition"])
    strides = gaits["stride_frequency"].dropna() if "stride_frequency" in gaits else pd.Series(dtype=float)
    if strides.empty:
        empty = dict.fromkeys(("ch07_stride_lo", "ch07_stride_hi", "ch07_stride_share", "ch07_stride_cost"), "n/a")
        return empty | {"ch07_n_gallops": 0, "ch07_stride_max": NAN, "ch07_strides_overlap": False}
    lo, hi, f_n = strides.min(), strides.max(), simulated["ch07_fn"]
    ranges = gaits.groupby("condition")["stride_frequency"].agg(["min", "max"])
    cost = np.interp([lo, hi], simulated["_frequencies"], simulated["_cost"])
    return {
        "ch07_n_gallops": len(strides),
        "ch07_stride_lo": f"{lo:.1f}",
        "ch07_stride_hi": f"{hi:.1f}",
        "ch07_stride_max": float(hi),
        "ch07_stride_share": f"{lo / f_n:.2f} to {hi / f_n:.2f}",
        "ch07_stride_cost": f"{cost[0]:.0f} to {cost[1]:.0f}",
        # the conditions' ranges share a stretch: the damping does not move the stride
        "ch07_strides_overlap": bool(ranges["min"].max() <= ranges["max"].min()) and len(ranges) == len(CONDITIONS),
    }


@cache
def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every value chapter 7 glues, by name, from the runs in ``results_dir`` (the shipped
    ones by default); names starting with "_" are not glued. Missing runs give NaN or "n/a"."""
    from quadlab.runs.experiments import experiment_configs

    simulated = _simulated()
    found = _experiment("springs", results_dir)
    out: dict[str, Any] = {k: v for k, v in simulated.items() if not k.startswith("_")}
    out["ch07_n_finished"] = found.n_finished if found else 0
    out["ch07_n_total"] = len(experiment_configs("springs"))
    out.update(_strides(results_dir, simulated))
    out.update(_claims_numbers(results_dir))
    return out


# ----------------------------------------------------------------------------- the claims table


def _measured(row: pd.Series) -> str:
    if row["verdict"] == "no data":
        return "–"
    unit, digits = _UNITS.get(row["metric"], ""), 2 if row["metric"] == "cost_of_transport" else 1
    e, lo, hi = (f"{row[k]:+,.{digits}f}" for k in ("effect", "ci_lo", "ci_hi"))
    return f"{e}{unit} [{lo}, {hi}]"


def _why(row: pd.Series) -> str:
    """One line on why the row has its verdict."""
    if row["verdict"] == "no data":
        return "no finished runs"
    ours = np.sign(row["effect"] - row["null"]) == row["expected_sign"]
    paper, other = _DIRECTION.get(row["metric"], ("cheaper", "costlier"))
    word = f"{paper}, the paper's way" if ours else f"{other}, against the paper"
    if row["verdict"] in ("supported", "contradicted"):
        return f"{word}; Holm p below 0.05"
    if row["p"] < 0.05:
        return f"{word}; Welch p {row['p']:.3f}, not after Holm"
    return f"{word}, within the seeds' spread (Welch p {row['p']:.2f})"


def claims_table(results_dir: str | None = None, experiment: str = "paper") -> pd.DataFrame:
    """This chapter's claims rows of one learner (SAC by default) as the page shows them: the
    claim (after its common "more spring effect"), the measure, the effect with its 95 %
    interval, the Holm-adjusted p, the verdict and why."""
    rows = [
        {
            "more spring effect ...": str(row["claim"]).removeprefix("more spring effect "),
            "measure": _MEASURES.get(row["metric"], row["metric"]),
            "effect [95 % interval]": _measured(row),
            "Holm p": _p(row.get("p_holm", NAN)),
            "verdict": row["verdict"],
            "why": _why(row),
        }
        for _, row in learner_claims(experiment, results_dir).iterrows()
    ]
    columns = ["more spring effect ...", "measure", "effect [95 % interval]", "Holm p", "verdict", "why"]
    return pd.DataFrame(rows, columns=columns).set_index("more spring effect ...")


# ----------------------------------------------------------------------------- the sentences

SENTENCES: tuple[Sentence, ...] = (
    # What a swing costs the motor
    Sentence(
        "Resonance is *not* where a swing is cheapest.",
        lambda n: n["ch07_resonant_over_slow"] > 1.3,
    ),
    Sentence(
        "above resonance the cost keeps rising",
        lambda n: n["ch07_cost_rises_above_resonance"],
    ),
    Sentence(
        "so the damper's bill at resonance is larger than the spring's at low frequency",
        lambda n: 2 * np.pi * n["ch07_zeta"] > 1,
    ),
    Sentence(
        "the same half torque swings the thigh {glue:text}`ch07_amp_peak` rad near "
        "{glue:text}`ch07_f_amp_peak` Hz and only {glue:text}`ch07_amp_slow` rad at 1.5 to 2 Hz",
        lambda n: n["ch07_peak_over_slow"] > 1.2,
    ),
    # What learning made of it
    Sentence(
        "all {glue:text}`ch07_n_gallops` runs step at {glue:text}`ch07_stride_lo` to "
        "{glue:text}`ch07_stride_hi` strides per second, below every natural frequency of the leg joints",
        lambda n: n["ch07_n_gallops"] == n["ch07_n_finished"] > 0 and n["ch07_stride_max"] < n["ch07_band_min_hz"],
    ),
    Sentence(
        "The damping condition does not move the stride: the three conditions' stride frequencies overlap",
        lambda n: n["ch07_strides_overlap"],
    ),
    Sentence(
        "on the cheap side of resonance and not at the amplitude peak",
        lambda n: n["ch07_stride_max"] < min(n["ch07_fn"], n["ch07_f_amp_peak_hz"]),
    ),
    # The claims
    Sentence(
        "every one of its {glue:text}`ch07_sac_n_rows` rows lies on the side the paper reports",
        lambda n: n["ch07_sac_paper_side"] and n["ch07_sac_no_data"] == 0,
    ),
    Sentence(
        "but none is resolved after the correction",
        lambda n: n["ch07_sac_n_resolved"] == 0 and n["ch07_sac_n_rows"] > 0,
    ),
    Sentence(
        "With PPO at ten seeds every row again lies on the paper's side",
        lambda n: n["ch07_ppo_paper_side"] and n["ch07_ppo_no_data"] == 0,
    ),
    # Summary
    Sentence(
        "the runs of both learners go farther and spend less with less damping",
        lambda n: n["ch07_sac_paper_side"] and n["ch07_ppo_paper_side"],
    ),
    Sentence(
        "at a damping ratio of {glue:text}`ch07_zeta_thigh` a resonant swing of the hind thigh costs more "
        "positive work per rad² than a slow one",
        lambda n: n["ch07_resonant_over_slow"] > 1.3,
    ),
    Sentence(
        "The learned gallops stride below every joint's natural frequency, whatever the damping",
        lambda n: n["ch07_stride_max"] < n["ch07_band_min_hz"],
    ),
)
