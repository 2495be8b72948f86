"""The shipped full-length results, as the chapters read them.

:func:`results_root` finds the repository's ``results/`` folder from any working folder (a
chapter runs in ``book/``); :func:`load_experiment` loads whatever is finished of one
experiment into an :class:`ExperimentResults`: histories, final rollouts, timings and the
state of every run. Any number of finished runs, zero included, is fine, so a chapter can
say how many of its runs exist while the sweep is still computing.

Results are always the full-length runs (``quick=False``) unless a caller asks for the
quick-mode ones explicitly; quick-mode runs have other ids and only demonstrate the machinery.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from quadlab.runs.config import RunConfig

if TYPE_CHECKING:
    from quadlab.measure.rollout import Rollout


#: Environment variable that overrides where :func:`results_root` looks.
RESULTS_ENV = "QUADLAB_RESULTS"


def results_root(start: str | Path | None = None) -> Path:
    """The folder that holds the shipped run results (``<repository>/results``).

    ``$QUADLAB_RESULTS`` wins when it is set. Otherwise the repository is found by walking
    up from ``start`` (default: the working folder, ``book/`` when a chapter runs) to the
    first folder with a ``pyproject.toml`` and a ``quadlab`` package folder; failing that,
    the repository that holds this installed package (an editable install); failing that,
    ``<start>/results``. The folder need not exist (then no run is finished).
    """
    override = os.environ.get(RESULTS_ENV, "").strip()
    if override:
        return Path(override).expanduser().resolve()
    here = Path(start if start is not None else Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "pyproject.toml").is_file() and (folder / "quadlab").is_dir():
            return folder / "results"
    repo = Path(__file__).resolve().parent.parent
    if (repo / "pyproject.toml").is_file():
        return repo / "results"
    return here / "results"


@dataclass(frozen=True)
class TrainingCost:
    """What training the finished runs of one experiment cost, from their manifests
    (:meth:`ExperimentResults.training_cost`): ``n_runs`` finished of ``n_total``,
    ``minutes_min``, ``minutes_median``, ``minutes_max`` per run, the median ``steps_per_s``,
    ``core_hours`` spent on the finished runs and ``grid_core_hours``, the whole grid at the
    median run's time."""

    experiment: str
    n_runs: int
    n_total: int
    minutes_min: float
    minutes_median: float
    minutes_max: float
    steps_per_s: float
    core_hours: float
    grid_core_hours: float

    def summary(self) -> str:
        """One line: runs, minutes per run, steps/s and core-hours (or that none is measured)."""
        if self.n_runs == 0:
            return f"no finished run with a measured training time (0 of {self.n_total} runs of {self.experiment})"
        return (
            f"{self.n_runs} of {self.n_total} runs finished; each took {self.minutes_min:.0f} to "
            f"{self.minutes_max:.0f} minutes (median {self.minutes_median:.0f}), median "
            f"{self.steps_per_s:.0f} steps/s, {self.core_hours:.0f} core-hours in all"
        )

    def grid_text(self, cores: int = 2) -> str:
        """What the whole grid costs, in words: "about N core-hours, some M hours on two
        cores", or that it is not measured yet."""
        if self.n_runs == 0:
            return "not measured yet: no run of it has finished"
        on = "two cores" if cores == 2 else f"{cores} cores"
        return f"about {self.grid_core_hours:.0f} core-hours, some {self.grid_core_hours / cores:.0f} hours on {on}"


@dataclass
class ExperimentResults:
    """The finished runs of one experiment, as :func:`load_experiment` found them.

    Attributes: ``name``, ``configs`` (every run of the experiment, finished or not),
    ``history`` (tidy evaluation history of the finished runs,
    :func:`quadlab.runs.results.load_history`), ``rollouts`` (run id -> final evaluation
    rollouts of the finished runs) and ``results_dir``.
    """

    name: str
    configs: list[RunConfig]
    history: pd.DataFrame
    rollouts: dict[str, list[Rollout]]
    results_dir: Path
    quick: bool = False

    @property
    def n_total(self) -> int:
        """Number of runs in the experiment."""
        return len(self.configs)

    @property
    def finished(self) -> list[RunConfig]:
        """The configurations of the finished runs, in the experiment's order."""
        return [c for c in self.configs if c.run_id in self.rollouts]

    @property
    def n_finished(self) -> int:
        return len(self.finished)

    def seeds_by_condition(self) -> pd.DataFrame:
        """One row per condition: ``condition``, ``finished`` and ``total`` runs (seeds)."""
        rows: dict[str, dict[str, Any]] = {}
        done = set(self.rollouts)
        for c in self.configs:
            row = rows.setdefault(c.condition, {"condition": c.condition, "finished": 0, "total": 0})
            row["total"] += 1
            row["finished"] += int(c.run_id in done)
        return pd.DataFrame(list(rows.values()), columns=["condition", "finished", "total"])

    def first_run(self, condition: str) -> RunConfig | None:
        """The finished run of ``condition`` with the lowest seed, or ``None``."""
        runs = sorted((c for c in self.finished if c.condition == condition), key=lambda c: c.seed)
        return runs[0] if runs else None

    def first_rollouts(self, labels: Mapping[str, str]) -> dict[str, Rollout]:
        """For each condition in ``labels`` (condition -> label) with a finished run: the first
        final evaluation episode of its lowest-seed run, keyed ``"<label> (seed <s>)"``, in the
        order of ``labels`` (the input :func:`quadlab.analysis.plots.figure_3` takes)."""
        out: dict[str, Rollout] = {}
        for condition, label in labels.items():
            cfg = self.first_run(condition)
            if cfg is not None and self.rollouts[cfg.run_id]:
                out[f"{label} (seed {cfg.seed})"] = self.rollouts[cfg.run_id][0]
        return out

    def timings(self) -> pd.DataFrame:
        """Per finished run: ``condition, seed, train_minutes, steps_per_s, torch_threads``."""
        from quadlab.runs.results import read_manifest

        rows = []
        for c in self.finished:
            t = read_manifest(self.results_dir / c.run_id).get("timings", {})
            wall = t.get("train_wall_s")
            rows.append(
                {
                    "condition": c.condition,
                    "seed": c.seed,
                    "train_minutes": wall / 60 if wall else math.nan,
                    "steps_per_s": t.get("steps_per_s") or math.nan,
                    "torch_threads": t.get("torch_threads"),
                }
            )
        return pd.DataFrame(rows, columns=["condition", "seed", "train_minutes", "steps_per_s", "torch_threads"])

    def claims(self, experiment: str | None = None) -> pd.DataFrame:
        """The claims table of these runs
        (:func:`quadlab.analysis.claims.claims_table` of the history and the physics-rate
        rollouts: one Holm family), or only its rows of one ``experiment`` set ("gait-spec",
        "trot-gallop" or "springs"). The selected rows keep the ``p_holm`` of the whole
        family, so that a chapter shows the numbers of chapter 8 and ``quadlab claims``;
        correcting within one chapter's rows would be a smaller, laxer family than the plan's."""
        from quadlab.analysis.claims import claims_table

        table = claims_table(self.history, self.rollouts)
        if experiment is None:
            return table
        sets = list(dict.fromkeys(table["experiment"]))
        if experiment not in sets:
            raise ValueError(f"unknown experiment set {experiment!r} of the claims table; allowed: {sets}")
        return table[table["experiment"] == experiment].reset_index(drop=True)

    def training_cost(self) -> TrainingCost:
        """The measured cost of the finished runs (:class:`TrainingCost`). With none (a
        student's own results folder, say) every number is NaN, ``n_runs`` is 0 and the texts
        say so: a chapter prints no cost it did not measure, and does not fail either."""
        t = self.timings().dropna(subset=["train_minutes", "steps_per_s"])
        if t.empty:
            nan = math.nan
            return TrainingCost(self.name, 0, self.n_total, nan, nan, nan, nan, nan, nan)
        minutes = t["train_minutes"]
        return TrainingCost(
            experiment=self.name,
            n_runs=len(t),
            n_total=self.n_total,
            minutes_min=float(minutes.min()),
            minutes_median=float(minutes.median()),
            minutes_max=float(minutes.max()),
            steps_per_s=float(t["steps_per_s"].median()),
            core_hours=float(minutes.sum() / 60),
            grid_core_hours=float(self.n_total * minutes.median() / 60),
        )

    def status(self, cache_dir: str | Path | None = None) -> pd.DataFrame:
        """The state of every run (``done``, ``partial`` or ``missing``), as
        ``quadlab status`` prints it (:func:`quadlab.runs.results.run_state`)."""
        from quadlab.runs.results import run_state

        # strict=False: one corrupt run is a row of its own, not an error that hides the others
        rows = [
            run_state(c, self.results_dir, Path(cache_dir) if cache_dir else None, strict=False) for c in self.configs
        ]
        return pd.DataFrame(rows).drop(columns=["run_id"])

    def status_grid(self, cache_dir: str | Path | None = None) -> pd.DataFrame:
        """:meth:`status` as one row per condition and one column per seed: "done",
        "partial (N steps)" or "missing"."""
        status = self.status(cache_dir)
        if status.empty:
            return pd.DataFrame()

        def cell(row) -> str:
            return f"partial ({int(row['steps']):,} steps)" if row["state"] == "partial" else str(row["state"])

        status["cell"] = [cell(r) for _, r in status.iterrows()]
        grid = status.pivot(index="condition", columns="seed", values="cell")
        grid = grid.loc[list(dict.fromkeys(status["condition"]))]
        grid.columns = [f"seed {s}" for s in grid.columns]
        return grid


def load_experiment(name: str, results_dir: str | Path | None = None, quick: bool = False) -> ExperimentResults:
    """Load whatever is finished of experiment ``name`` (see :mod:`quadlab.runs.experiments`).

    ``results_dir`` defaults to :func:`results_root`. ``quick=False`` (the default) reads the
    full-length runs whatever the quick-mode switch says: quick-mode runs have other ids and
    are never mistaken for them. Any number of finished runs, zero included, is fine;
    a run folder that does not verify raises :class:`quadlab.runs.results.ResultMismatch`.
    The rollouts carry foot contacts at the physics rate (0.01 s): recorded with the run, or
    for runs recorded before those existed, from their checksummed replay
    (:mod:`quadlab.analysis.replay`); a run with neither keeps its control-rate contacts.
    """
    from quadlab.analysis import load_rollouts_by_run
    from quadlab.runs.experiments import experiment_configs
    from quadlab.runs.results import load_history

    root = Path(results_dir) if results_dir is not None else results_root()
    configs = experiment_configs(name, quick=quick)
    history = load_history(configs, root)
    rollouts = load_rollouts_by_run(configs, root, physics_contacts=True)
    return ExperimentResults(name, configs, history, rollouts, root, quick)


__all__ = [
    "RESULTS_ENV",
    "results_root",
    "ExperimentResults",
    "TrainingCost",
    "load_experiment",
]
