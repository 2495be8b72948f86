"""Chapter 1, the introduction: the robot's scale, and what training the paper's grid cost.

The chapter (``book/01_introduction.ipynb``) measures the body the paper's experiments use:
its mass, the height of its hips after it has settled on its springs (section "A first look
at the robot"), the Froude numbers of the paper's two target speeds, and the weight times
distance of one episode, which sets the scale of a cost of transport. Section "How to read
and run this book" quotes what the book's own SAC runs of the paper's grid cost, read from
their manifests (:meth:`quadlab.analysis.shipped.ExperimentResults.training_cost`). The
exercises ask for a gallop threshold, an overnight grid and a heavier torso.

    from chapters import ch01
    ch01.numbers()["ch01_froude_3"]   # speed 3 in dynamically similar terms
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

from chapters.common import Sentence

#: The paper's two target speeds (m/s) and the length of one episode (s).
SPEEDS = (3.0, 5.0)
EPISODE_S = 50.0
#: The Froude range in which mammals switch from trot to gallop (Alexander and Jayes).
TROT_GALLOP_FROUDE = (2.0, 3.0)
#: The torso of the heavier body of exercise 5 (kg).
HEAVY_TORSO_KG = 60.0
#: The names only the exercises' solutions quote: the chapter glues them in its cell tagged
#: ``solution``, which the student edition drops with the solutions.
SOLUTION_NAMES = (
    "ch01_mgd_kj",
    "ch01_ex_cot_5kj",
    "ch01_ex_v_fr25",
    "ch01_ex_rate_needed",
    "ch01_ex_grid_hours",
    "ch01_ex_heavy_h",
    "ch01_ex_heavy_froude_3",
)


@cache
def _body() -> dict[str, float]:
    """The robot's mass and standing hip heights (deterministic, a fraction of a second)."""
    from quadlab.measure.body import standing_hip_height
    from quadlab.sim.model import build_model, total_mass

    return {
        "mass": float(total_mass(build_model())),
        "hip_height": standing_hip_height(),
        "heavy_hip_height": standing_hip_height(body_masses={"torso": HEAVY_TORSO_KG}),
    }


@cache
def _paper_grid(results_dir: str | None) -> dict[str, float]:
    """Runs, steps and training cost of the paper's grid (NaN where no run is measured)."""
    from quadlab.analysis.shipped import ShippedResultsMissing, load_experiment

    try:
        paper = load_experiment("paper", results_dir)
    except ShippedResultsMissing:
        nan = math.nan
        return dict.fromkeys(("grid_steps", "run_steps", "min", "max", "median", "rate", "core_hours"), nan) | {
            "n_configs": 0,
            "n_runs": 0,
        }
    cost = paper.training_cost()
    return {
        "n_configs": len(paper.configs),
        "grid_steps": float(sum(c.total_steps for c in paper.configs)),
        "run_steps": max((c.total_steps for c in paper.configs), default=math.nan),
        "n_runs": cost.n_runs,
        "min": cost.minutes_min,
        "max": cost.minutes_max,
        "median": cost.minutes_median,
        "rate": cost.steps_per_s,
        "core_hours": cost.core_hours,
    }


def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every number chapter 1 glues, by name (``results_dir``: the runs, default the shipped)."""
    from quadlab.sim.constants import G

    body, grid = _body(), _paper_grid(results_dir)
    mass, h, heavy_h = body["mass"], body["hip_height"], body["heavy_hip_height"]
    weight_distance = mass * G * SPEEDS[0] * EPISODE_S  # J over one episode at speed 3
    return {
        # how to read and run the book: what the shipped runs of the paper's grid cost
        "ch01_n_runs": grid["n_runs"],
        "ch01_run_minutes_min": grid["min"],
        "ch01_run_minutes_max": grid["max"],
        "ch01_run_minutes_median": grid["median"],
        "ch01_steps_per_s": grid["rate"],
        "ch01_core_hours": grid["core_hours"],
        # a first look at the robot
        "ch01_mass": mass,
        "ch01_hip_height": h,
        "ch01_froude_3": SPEEDS[0] ** 2 / (G * h),
        "ch01_froude_5": SPEEDS[1] ** 2 / (G * h),
        "ch01_work_cot_tenth_kj": 0.1 * weight_distance / 1000,
        # exercises and their solutions
        "ch01_ex_grid_runs": grid["n_configs"],
        "ch01_ex_run_steps": grid["run_steps"],
        "ch01_mgd_kj": weight_distance / 1000,
        "ch01_ex_cot_5kj": 5000.0 / weight_distance,
        "ch01_ex_v_fr25": math.sqrt(2.5 * G * h),
        "ch01_ex_rate_needed": grid["grid_steps"] / (2 * 12 * 3600),
        "ch01_ex_grid_hours": grid["grid_steps"] / (2 * grid["rate"] * 3600),
        "ch01_ex_heavy_h": heavy_h,
        "ch01_ex_heavy_froude_3": SPEEDS[0] ** 2 / (G * heavy_h),
    }


SENTENCES = (
    Sentence(
        "Speed 3, at a Froude number of {glue:text}`ch01_froude_3:.2f`, lies just below the range where "
        "mammals switch from trot to gallop",
        lambda n: TROT_GALLOP_FROUDE[0] - 0.5 < n["ch01_froude_3"] < TROT_GALLOP_FROUDE[0],
    ),
    Sentence(
        "speed 5, at {glue:text}`ch01_froude_5:.1f`, well above it",
        lambda n: n["ch01_froude_5"] > TROT_GALLOP_FROUDE[1] + 0.5,
    ),
    Sentence(
        "The paper's lower target speed, 3, is just below this",
        lambda n: SPEEDS[0] < n["ch01_ex_v_fr25"] < SPEEDS[0] + 0.5,
    ),
    Sentence(
        "= {glue:text}`ch01_ex_grid_hours:.1f` hours on two cores: more than a night",
        lambda n: n["ch01_ex_grid_hours"] > 12,
    ),
    Sentence(
        "The heavier body sinks further on the same springs",
        lambda n: n["ch01_ex_heavy_h"] < n["ch01_hip_height"],
    ),
    Sentence(
        "the same speed counts as faster for the lower body, and it moves into the trot-gallop range",
        lambda n: (
            n["ch01_froude_3"] < n["ch01_ex_heavy_froude_3"]
            and TROT_GALLOP_FROUDE[0] <= n["ch01_ex_heavy_froude_3"] <= TROT_GALLOP_FROUDE[1]
        ),
    ),
)
