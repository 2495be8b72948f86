"""The gait of each run's final policy: labels per episode, duty factors, lags, stride rate."""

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


def load_rollouts_by_run(configs: Iterable[RunConfig], results_dir: str | Path) -> dict[str, list[Rollout]]:
    """Final evaluation rollouts of every finished run (run id -> rollouts); unfinished runs
    are skipped."""
    from quadlab.runs.results import load_final_rollouts

    return {
        cfg.run_id: load_final_rollouts(cfg, results_dir)
        for cfg in configs
        if (Path(results_dir) / cfg.run_id).exists()
    }


def gait_table(
    rollouts_by_run: Mapping[str, Sequence[Rollout]], configs: Iterable[RunConfig] | Mapping[str, RunConfig]
) -> pd.DataFrame:
    """Per run: ``run_id, condition, seed, n_episodes, labels`` (each final episode's gait label,
    comma-separated), ``majority`` (the most common label; ties go to the first episode's),
    ``majority_fraction``, mean duty factors ``duty_LF`` ... ``duty_RH``, circular-mean lags
    ``lag_fore_lr, lag_hind_lr, lag_fore_hind, lag_diagonal`` and the mean ``stride_frequency``.
    Runs without a configuration in ``configs`` get their condition from the run id."""
    from quadlab.measure.gait_analysis import LAG_PAIRS, circular_mean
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
            counts = Counter(labels)
            top = max(counts.values())
            row["majority"] = next(lab for lab in labels if counts[lab] == top)
            row["majority_fraction"] = top / len(labels)
        else:
            row["majority"], row["majority_fraction"] = "no episodes", math.nan
        for foot in FEET:
            row[f"duty_{foot}"] = float(np.mean([rec[f"duty_{foot}"] for rec in records])) if records else math.nan
        for lag in LAG_PAIRS:
            values = [rec[lag] for rec in records if math.isfinite(rec[lag])]
            row[lag] = circular_mean(values)
        freqs = [rec["stride_frequency"] for rec in records if math.isfinite(rec["stride_frequency"])]
        row["stride_frequency"] = float(np.mean(freqs)) if freqs else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def gait_labels(rollouts: Mapping[str, Sequence[Rollout]]) -> pd.DataFrame:
    """One row per run and final evaluation episode: ``run_id, episode, label`` (the label of
    :func:`quadlab.measure.metrics.episode_record`, i.e. of the whole episode)."""
    from quadlab.measure.metrics import episode_record

    rows = [
        {"run_id": run_id, "episode": k, "label": episode_record(r)["label"]}
        for run_id, rs in rollouts.items()
        for k, r in enumerate(rs)
    ]
    return pd.DataFrame(rows, columns=["run_id", "episode", "label"])
