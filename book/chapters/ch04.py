"""Chapter 4, learning with SAC: the settings, what the shipped runs cost, and the page's own runs.

The chapter (``book/04_learning_with_sac.ipynb``) derives SAC, trains the from-scratch loop
(:mod:`quadlab.runs.sac_scratch`) beside the library's SAC on an easier task (section "SAC from
scratch"), trains a live PPO run (section "A live run"), and reads from the shipped runs how
long SAC took to learn and what the paper's grid cost ("What the paper's grid costs"; the
learning curves themselves are chapter 5's, section "Paper Fig. 2"). :func:`numbers` computes
what comes from the settings (:class:`quadlab.runs.config.RunConfig`) and from the shipped
runs. The page's own runs differ from build to build (their budget is smaller in quick mode,
their timing depends on the machine), so the chapter glues what they did in the cells after
them; :func:`live_outcome` words the live run's result for the section's heading.

    from chapters import ch04
    ch04.numbers()["sac_reach_min"]   # minutes before the first shipped SAC run ran 100 m
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

from chapters.common import Sentence

#: The shipped gallop runs' first return this much better than standing still (a tenth).
BETTER_THAN_STANDING = 0.10
#: The distance a live run must cover in one 50 s evaluation to count as running (m).
RUN_METRES = 100.0
#: By how much in return a classroom run must end above its start to have learnt.
LEARN_MARGIN = 2.0
#: The names only the exercises' solutions quote: the chapter glues them in its cell tagged
#: ``solution``, which the student edition drops with the solutions.
SOLUTION_NAMES = ("ex_runs", "ex_core_s", "ex_core_h", "ex_two_core_h")


def _settings() -> dict[str, Any]:
    """What the reference settings say (the defaults of every full-length run)."""
    import quadlab
    from quadlab.runs.config import RunConfig

    ref = RunConfig()
    dt = quadlab.PlanarQuadrupedEnv().dt
    rollout = ref.ppo_n_envs * ref.ppo_n_steps
    return {
        "recap_gamma": ref.gamma,
        "recap_horizon": 1 / (1 - ref.gamma),
        "recap_horizon_s": dt / (1 - ref.gamma),
        "ref_standing": -ref.target_speed * ref.episode_steps,  # |0 - v_target| at every step
        "first_tenth_pct": 100 * BETTER_THAN_STANDING,
        "ref_speed": ref.target_speed,
        "ref_energy": ref.energy_weight,
        "ppo_envs": ref.ppo_n_envs,
        "ppo_steps": ref.ppo_n_steps,
        "ppo_rollout": rollout,
        "ppo_batch": ref.ppo_batch_size,
        "ppo_epochs": ref.ppo_epochs,
        "ppo_clip": ref.ppo_clip_range,
        "ppo_lambda": ref.ppo_gae_lambda,
        "ppo_updates": ref.ppo_epochs * (rollout // ref.ppo_batch_size),
        "ex_steps": ref.total_steps,
        "learn_margin": LEARN_MARGIN,
    }


def _load(name: str, results_dir: str | None):
    from quadlab.analysis.shipped import ShippedResultsMissing, load_experiment

    try:
        return load_experiment(name, results_dir)
    except ShippedResultsMissing:
        return None


@cache
def _shipped(results_dir: str | None) -> dict[str, Any]:
    """What the shipped runs say: when they learnt, what they cost, how many are finished."""
    from quadlab.analysis.curves import time_to_reach

    nan = math.nan
    out: dict[str, Any] = {}
    gait_spec, paper = _load("gait-spec", results_dir), _load("paper", results_dir)
    history = gait_spec.history if gait_spec is not None else None
    if history is not None and len(history):
        standing = _settings()["ref_standing"]
        gallop = history.query("gait == 'gallop'")
        tenth = time_to_reach(gallop, (1 - BETTER_THAN_STANDING) * standing, metric="return")["timesteps"]
        reach = time_to_reach(history, RUN_METRES)["wall_time"] / 60
        out |= {
            "first_tenth_min": float(tenth.min()),
            "first_tenth_max": float(tenth.max()),
            "first_tenth_reached": int(tenth.notna().sum()),
            "first_tenth_runs": len(tenth),
            "sac_reach_min": float(reach.min()),
            "sac_reach_max": float(reach.max()),
            "sac_reached": int(reach.notna().sum()),
            "sac_runs": len(reach),
        }
    else:
        out |= dict.fromkeys(("first_tenth_min", "first_tenth_max", "sac_reach_min", "sac_reach_max"), nan)
        out |= dict.fromkeys(("first_tenth_reached", "first_tenth_runs", "sac_reached", "sac_runs"), 0)
    if gait_spec is not None:
        seeds = gait_spec.seeds_by_condition()
        out |= {
            "ex_conditions": len(seeds),
            "ex_seeds": int(seeds["total"].max()) if len(seeds) else 0,
            "ex_runs": gait_spec.n_total,
        }
    else:
        out |= dict.fromkeys(("ex_conditions", "ex_seeds", "ex_runs"), 0)
    if paper is not None:
        cost, rates = paper.training_cost(), paper.timings()["steps_per_s"].dropna()
        counts = paper.status()["state"].value_counts()
        out |= {
            "paper_done": int(counts.get("done", 0)),
            "paper_total": paper.n_total,
            "paper_conditions": len(paper.seeds_by_condition()),
            "grid_runs_timed": cost.n_runs,
            "grid_core_hours": cost.grid_core_hours,
            "grid_two_core_hours": cost.grid_core_hours / 2,
            "ex_rate": float(rates.median()) if len(rates) else nan,
            "ex_rate_runs": len(rates),
        }
    else:
        out |= dict.fromkeys(("grid_core_hours", "grid_two_core_hours", "ex_rate"), nan)
        out |= dict.fromkeys(("paper_done", "paper_total", "paper_conditions", "grid_runs_timed", "ex_rate_runs"), 0)
    return out


def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every number chapter 4 glues from the settings and the shipped runs, by name (the
    page's own runs are glued where they run)."""
    n = _settings() | _shipped(results_dir)
    core_s = n["ex_runs"] * n["ex_steps"] / n["ex_rate"] if n["ex_runs"] else math.nan
    return n | {"ex_core_s": core_s, "ex_core_h": core_s / 3600, "ex_two_core_h": core_s / 3600 / 2}


def live_outcome(demo: Any, metres: float = RUN_METRES) -> str:
    """What the page's live run did, for the section's heading: "it ran 100 m after 412,000
    steps", or "it did not reach 100 m in its 2,000 steps" (``demo``: a
    :class:`quadlab.studies.live_training.DemoRun`)."""
    _, steps = demo.first_reach(metres)
    if math.isnan(steps):
        return f"it did not reach {metres:g} m in its {demo.config.total_steps:,} steps"
    return f"it ran {metres:g} m after {steps:,.0f} steps"


def both_learned(*curves: Any, margin: float = LEARN_MARGIN) -> str:
    """ "yes" if every learning curve (a return per evaluation, in order) ends, by the mean of
    its last two evaluations, more than ``margin`` above its first evaluation; "no" otherwise."""
    gains = [float(c.iloc[-2:].mean() - c.iloc[0]) for c in curves]
    return "yes" if all(g > margin for g in gains) else "no"


SENTENCES = (
    Sentence(
        "between {glue:text}`first_tenth_min:,.0f` and {glue:text}`first_tenth_max:,.0f` steps, depending on the "
        "seed: a run of a few thousand steps at the reference settings would show a flat line",
        lambda n: n["first_tenth_reached"] == n["first_tenth_runs"] > 1 and n["first_tenth_min"] > 10_000,
    ),
    Sentence(
        "(all {glue:text}`sac_runs` gait-specification runs, from their shipped histories), too long to watch in class",
        lambda n: n["sac_reached"] == n["sac_runs"] > 0 and n["sac_reach_min"] > 10,
    ),
    Sentence(
        "The paper's grid of 7 conditions times 3 seeds, 21 runs, therefore costs more than a day of one core's time",
        lambda n: (n["paper_conditions"], n["paper_total"]) == (7, 21) and n["grid_core_hours"] > 24,
    ),
)
