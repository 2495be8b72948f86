"""The gait of each run's final policy: labels per episode, each run's modal label, duty
factors, lags and their spread, stride rates per pair.

Episodes are labelled by :func:`quadlab.measure.metrics.episode_record`, from the contacts at
the physics rate (0.01 s) when the rollouts hold them and at the control rate (0.05 s)
otherwise; the ``contact_rate`` columns say which. Rollouts recorded before the physics-rate
contacts existed get them from the run folder's derived file (:mod:`quadlab.analysis.replay`)
with :func:`load_rollouts_by_run`'s ``physics_contacts=True``.

The unit of inference is the run, not the episode: a run's final episodes share one policy
and differ only in their starting noise, so :func:`modal_labels` reduces them to one label
per run.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from quadlab.measure.rollout import Rollout
    from quadlab.runs.config import RunConfig

# --------------------------------------------------------------------------- gaits


def load_rollouts_by_run(
    configs: Iterable[RunConfig], results_dir: str | Path, physics_contacts: bool = False
) -> dict[str, list[Rollout]]:
    """Final evaluation rollouts of every finished run (run id -> rollouts); unfinished runs
    are skipped.

    With ``physics_contacts``, rollouts recorded without physics-rate contacts get them from
    the run's derived ``physics_contacts.npz`` (checked against its checksums, see
    :func:`quadlab.analysis.replay.load_physics_rollouts`); a run that has no such file keeps
    its control-rate contacts, and the ``contact_rate`` columns of :func:`gait_table` and
    :func:`gait_labels` show it.
    """
    from quadlab.runs.results import load_final_rollouts

    found = [cfg for cfg in configs if (Path(results_dir) / cfg.run_id).exists()]
    if not physics_contacts:
        return {cfg.run_id: load_final_rollouts(cfg, results_dir) for cfg in found}
    from quadlab.analysis.replay import load_physics_rollouts

    return {cfg.run_id: load_physics_rollouts(Path(results_dir) / cfg.run_id, fallback=True) for cfg in found}


def _modal(ordered: Sequence[str]) -> tuple[str, int, bool]:
    """The most common of ``ordered`` (ties: the tied one that comes first), its count, and
    whether another label was as common."""
    counts = Counter(ordered)
    top = max(counts.values())
    tied = sum(1 for n in counts.values() if n == top) > 1
    return next(lab for lab in ordered if counts[lab] == top), top, tied


def _rates(rates: Iterable[str]) -> str:
    """The contact rates used, each once, in the order met ("physics", "control", or both)."""
    return ", ".join(dict.fromkeys(rates))


def _finite_mean(records: Sequence[Mapping[str, Any]], name: str) -> float:
    values = [rec[name] for rec in records if math.isfinite(rec[name])]
    return float(np.mean(values)) if values else math.nan


def gait_table(
    rollouts_by_run: Mapping[str, Sequence[Rollout]], configs: Iterable[RunConfig] | Mapping[str, RunConfig]
) -> pd.DataFrame:
    """Per run: ``run_id, condition, seed, n_episodes, labels`` (each final episode's gait label,
    comma-separated), ``majority`` (the most common label; ties go to the first episode's, as
    in :func:`modal_labels`), ``majority_fraction``, ``contact_rate`` (the rate its episodes
    were labelled at), mean duty factors ``duty_LF`` ... ``duty_RH``, circular-mean lags
    ``lag_fore_lr, lag_hind_lr, lag_fore_hind, lag_diagonal``, the mean of each lag's spread
    across strides (``spread_fore_lr`` ...), the mean ``stride_frequency``,
    ``fore_frequency``, ``hind_frequency`` and ``frequency_ratio`` (hind over fore), and
    ``gallop_kind`` (the most common kind among its gallop episodes, "" if none galloped), and
    ``condition_key`` (the exact condition, :attr:`~quadlab.runs.config.RunConfig.condition_key`).
    Runs without a configuration in ``configs`` get their condition from the run id (and no key)."""
    from quadlab.measure.gait_analysis import LAG_PAIRS, LAG_SPREADS, circular_mean
    from quadlab.measure.metrics import episode_record
    from quadlab.sim.model import FEET

    by_id = dict(configs) if isinstance(configs, Mapping) else {c.run_id: c for c in configs}
    rows = []
    for run_id, rollouts in rollouts_by_run.items():
        records = [episode_record(r) for r in rollouts]
        labels = [rec["label"] for rec in records]
        cfg = by_id.get(run_id)
        row: dict[str, Any] = {
            "run_id": run_id,
            "condition": cfg.condition if cfg is not None else run_id.rsplit("-", 2)[0],
            "seed": cfg.seed if cfg is not None else math.nan,
            "n_episodes": len(records),
            "labels": ", ".join(labels),
        }
        if labels:
            row["majority"], top, _ = _modal(labels)
            row["majority_fraction"] = top / len(labels)
        else:
            row["majority"], row["majority_fraction"] = "no episodes", math.nan
        row["contact_rate"] = _rates(rec["contact_rate"] for rec in records)

        for foot in FEET:
            row[f"duty_{foot}"] = _finite_mean(records, f"duty_{foot}")
        for lag in LAG_PAIRS:
            row[lag] = circular_mean([rec[lag] for rec in records if math.isfinite(rec[lag])])
        for spread in LAG_SPREADS.values():
            row[spread] = _finite_mean(records, spread)
        for name in ("stride_frequency", "fore_frequency", "hind_frequency", "frequency_ratio"):
            row[name] = _finite_mean(records, name)
        kinds = [rec["gallop_kind"] for rec in records if rec["gallop_kind"]]
        row["gallop_kind"] = _modal(kinds)[0] if kinds else ""
        row["condition_key"] = cfg.condition_key if cfg is not None else None
        rows.append(row)
    columns = [
        "run_id", "condition", "seed", "n_episodes", "labels", "majority", "majority_fraction", "contact_rate",
        *[f"duty_{foot}" for foot in FEET], *LAG_PAIRS, *LAG_SPREADS.values(),
        "stride_frequency", "fore_frequency", "hind_frequency", "frequency_ratio", "gallop_kind", "condition_key",
    ]  # fmt: skip
    return pd.DataFrame(rows, columns=columns)  # the same columns when no run is finished


def gait_labels(rollouts: Mapping[str, Sequence[Rollout]]) -> pd.DataFrame:
    """One row per run and final evaluation episode: ``run_id, episode, label`` (the label of
    :func:`quadlab.measure.metrics.episode_record`, i.e. of the whole episode), its
    ``gallop_kind`` ("" unless a gallop), ``left_right_in_phase`` (both pairs' left and right
    feet land together, :func:`quadlab.measure.gait_analysis.left_right_in_phase`) and the
    ``contact_rate`` it was labelled at."""
    from quadlab.measure.gait_analysis import left_right_in_phase
    from quadlab.measure.metrics import episode_record

    rows = []
    for run_id, rs in rollouts.items():
        for k, r in enumerate(rs):
            rec = episode_record(r)
            in_phase = left_right_in_phase(rec["lag_fore_lr"], rec["lag_hind_lr"])
            rows.append([run_id, k, rec["label"], rec["gallop_kind"], in_phase, rec["contact_rate"]])
    columns = ["run_id", "episode", "label", "gallop_kind", "left_right_in_phase", "contact_rate"]
    return pd.DataFrame(rows, columns=columns)


def modal_labels(labels: pd.DataFrame) -> pd.DataFrame:
    """Each run's modal gait label over its episodes, one row per run (sorted by run id):
    ``run_id, label, n_episodes, fraction`` (of its episodes with that label), ``tied``
    (another label was as common) and, when ``labels`` has the column, ``contact_rate``.

    ``labels`` has rows ``run_id, episode, label`` (as :func:`gait_labels` gives). A tie goes
    to the tied label of the earliest episode (the rule of :func:`gait_table`'s
    ``majority``), so the answer depends only on the episodes, never on how a dictionary or a
    sort orders labels; ``tied`` marks the runs where that rule decided.
    """
    missing = {"run_id", "episode", "label"} - set(labels.columns)
    if missing:
        raise ValueError(f"gait labels lack columns {sorted(missing)}; expected run_id, episode, label")
    with_rate = "contact_rate" in labels.columns
    columns = ["run_id", "label", "n_episodes", "fraction", "tied"] + (["contact_rate"] if with_rate else [])
    rows = []
    for run_id, g in labels.sort_values(["run_id", "episode"], kind="stable").groupby("run_id", sort=True):
        ordered = [str(lab) for lab in g["label"]]
        label, top, tied = _modal(ordered)
        row = [run_id, label, len(ordered), top / len(ordered), tied]
        if with_rate:
            row.append(_rates(str(rate) for rate in g["contact_rate"]))
        rows.append(row)
    return pd.DataFrame(rows, columns=columns)


# --------------------------------------------------------------------------- gait by measured phase

#: A run whose final distance is below this fraction of its target distance (target speed
#: times the episode's duration) does not move and has no gait (the analysis plan's amendment
#: of 2026-12-19, rule 3).
STALL_FRACTION = 0.25


def _phase_columns() -> list[str]:
    from quadlab.measure.gait_analysis import PHASE_LAGS

    columns = ["run_id", "n_episodes", "contact_rate"]
    for lag in PHASE_LAGS:
        columns += [lag, f"{lag}_lo", f"{lag}_hi", f"{lag}_strides"]
    return [*columns, "foot_frequency_ratio", "standing", "band", "label", "left_right_in_phase"]


def phase_table(
    rollouts_by_run: Mapping[str, Sequence[Rollout]],
    band: float | None = None,
    level: float | None = None,
    n_boot: int | None = None,
    seed: int = 0,
    resample_episodes: bool = False,
) -> pd.DataFrame:
    """Per run, its gait by measured phase (the analysis plan's amended gait rule,
    :func:`quadlab.measure.gait_analysis.run_phases`): one row per run, sorted by run id.

    Columns: ``run_id, n_episodes, contact_rate`` (the rate its contacts were read at; the plan
    reads them at the physics rate, which :func:`load_rollouts_by_run`'s ``physics_contacts``
    gives), then for each relation of :data:`~quadlab.measure.gait_analysis.PHASE_LAGS`
    (``lag_fore_lr``: RF after LF, ``lag_hind_lr``: RH after LH, ``lag_fore_hind``: LF after
    LH) its circular mean over the run's strides and final episodes, the ends ``_lo`` and
    ``_hi`` of its bootstrap interval (unwrapped around the mean, see
    :class:`~quadlab.measure.gait_analysis.PhaseEstimate`) and its number of ``_strides``;
    ``foot_frequency_ratio`` (fastest foot's stride frequency over the slowest's), ``standing``,
    ``band``, the ``label`` at that band (:func:`~quadlab.measure.gait_analysis.phase_gait_label`,
    "ambiguous" when the intervals do not decide) and ``left_right_in_phase`` (both left-right
    intervals inside the in-phase band). :func:`relabel_phases` labels the same intervals at
    another band. ``band`` defaults to the plan's 0.1, ``level`` to 0.95, ``n_boot`` to 2000;
    the intervals come from a bootstrap over strides within episodes, as the plan says
    (``resample_episodes`` adds the episodes to what is resampled,
    :func:`~quadlab.measure.gait_analysis.phase_interval`).
    """
    from quadlab.measure.gait_analysis import (
        PHASE_BAND,
        PHASE_BOOTSTRAP,
        PHASE_LAGS,
        PHASE_LEVEL,
        episode_phases,
        rollout_contacts,
        run_phases,
    )

    rows = []
    for run_id in sorted(rollouts_by_run):
        episodes, rates = [], []
        for r in rollouts_by_run[run_id]:
            contacts, dt, rate = rollout_contacts(r)
            episodes.append(episode_phases(contacts, dt))
            rates.append(rate)
        phases = run_phases(
            episodes,
            PHASE_LEVEL if level is None else level,
            PHASE_BOOTSTRAP if n_boot is None else n_boot,
            seed,
            resample_episodes,
        )
        row: dict[str, Any] = {"run_id": run_id, "n_episodes": len(episodes), "contact_rate": _rates(rates)}
        for lag in PHASE_LAGS:
            est = phases.estimates[lag]
            row.update({lag: est.mean, f"{lag}_lo": est.lo, f"{lag}_hi": est.hi, f"{lag}_strides": est.n_strides})
        row["foot_frequency_ratio"] = phases.foot_frequency_ratio
        row["standing"] = phases.standing
        rows.append(row)
    table = pd.DataFrame(rows, columns=_phase_columns()[:-3])
    return relabel_phases(table, PHASE_BAND if band is None else band)


def relabel_phases(table: pd.DataFrame, band: float) -> pd.DataFrame:
    """A copy of a :func:`phase_table` with ``band``, ``label`` and ``left_right_in_phase``
    for another band half-width (the intervals do not depend on it)."""
    from quadlab.measure.gait_analysis import PHASE_LAGS, PhaseEstimate, phase_gait_label
    from quadlab.util.validate import finite_number

    band = finite_number("band", band, above=0, below=0.25)  # the in-phase and antiphase bands must not meet
    missing = set(_phase_columns()[:-3]) - set(table.columns)
    if missing:
        raise ValueError(f"a phase table lacks columns {sorted(missing)}; make it with phase_table")
    out = table.copy()
    labels, in_phase = [], []
    for _, row in out.iterrows():
        estimates = {
            lag: PhaseEstimate(
                float(row[lag]), float(row[f"{lag}_lo"]), float(row[f"{lag}_hi"]), int(row[f"{lag}_strides"]), 0
            )
            for lag in PHASE_LAGS
        }
        labels.append(phase_gait_label(estimates, band, float(row["foot_frequency_ratio"]), bool(row["standing"])))
        in_phase.append(all(_inside(estimates[lag], band) for lag in ("lag_fore_lr", "lag_hind_lr")))
    out["band"] = band
    out["label"] = pd.Series(labels, index=out.index, dtype=object)
    out["left_right_in_phase"] = pd.Series(in_phase, index=out.index, dtype=bool)
    return out[_phase_columns()]


def _inside(estimate: Any, band: float) -> bool:
    from quadlab.measure.gait_analysis import band_relation

    return band_relation(estimate, 0.0, band) == "inside"


def stalled_runs(
    final_distance: Mapping[str, float],
    rollouts_by_run: Mapping[str, Sequence[Rollout]],
    fraction: float = STALL_FRACTION,
) -> pd.DataFrame:
    """The plan's stall rule, per run: ``run_id, final_distance, target_distance, stalled``.

    ``final_distance`` maps run id to its final distance (m; the mean over its last
    evaluations, :func:`quadlab.analysis.claims.run_finals`). The target distance is the
    target speed times the episode's duration, read from the run's final rollouts (the longest
    of them: 1000 steps of 0.05 s, 50 s, for the shipped runs). A run is ``stalled`` when its
    final distance is below ``fraction`` (a quarter) of that; a run without rollouts or
    without a finite final distance is not judged (``stalled`` False, distances NaN where
    missing). One row per run of ``rollouts_by_run``, sorted by run id.
    """
    from quadlab.util.validate import finite_number

    fraction = finite_number("fraction", fraction, minimum=0, maximum=1)
    rows = []
    for run_id in sorted(rollouts_by_run):
        rs = rollouts_by_run[run_id]
        target = max((r.target_speed * r.steps * r.dt for r in rs), default=math.nan)
        dist = float(final_distance.get(run_id, math.nan))
        stalled = bool(math.isfinite(dist) and math.isfinite(target) and dist < fraction * target)
        rows.append([run_id, dist, target, stalled])
    return pd.DataFrame(rows, columns=["run_id", "final_distance", "target_distance", "stalled"])
