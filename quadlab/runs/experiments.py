"""The paper's experiments as named grids, and users' own grids from YAML or Python files.

=============  ================================================  ==========
name           conditions (each with seeds 0, 1, 2)              paper
=============  ================================================  ==========
gait-spec      none, gallop, trot at target speed 3              Fig. 2, 3
trot-gallop    gallop and trot at target speeds 3 and 5          Fig. 4
springs        gallop at speed 3, spring conditions min/default  Fig. 5
               /max
paper          the union: 7 conditions x 3 seeds = 21 runs
=============  ================================================  ==========

A user grid is a YAML file such as::

    seeds: [0, 1, 2]
    base: {total_steps: 200000}          # settings shared by every run
    grid: {gait: [gallop, trot], target_speed: [3.0, 4.0]}   # every combination
    conditions: [{gait: none, target_speed: 4.0}]            # and/or an explicit list

or a Python file defining ``CONFIGS``, a list of :class:`~quadlab.runs.config.RunConfig` or dicts.
In quick mode (``QUADLAB_QUICK=1`` or ``quick=True``) every run's budget shrinks to seconds.
"""

from __future__ import annotations

import itertools
import runpy
from pathlib import Path
from typing import Any

import yaml

from quadlab.runs.config import RunConfig
from quadlab.util.quick import is_quick

SEEDS = (0, 1, 2)
_CONDITIONS: dict[str, list[dict[str, Any]]] = {
    "gait-spec": [{"gait": g, "target_speed": 3.0} for g in ("none", "gallop", "trot")],
    "trot-gallop": [{"gait": g, "target_speed": v} for g in ("gallop", "trot") for v in (3.0, 5.0)],
    "springs": [{"gait": "gallop", "target_speed": 3.0, "springs": s} for s in ("min", "default", "max")],
}
EXPERIMENTS: tuple[str, ...] = (*_CONDITIONS, "paper")


def _dedup(configs: list[RunConfig]) -> list[RunConfig]:
    seen, out = set(), []
    for cfg in configs:
        if cfg.run_id not in seen:
            seen.add(cfg.run_id)
            out.append(cfg)
    return out


def _build(conditions: list[dict[str, Any]], seeds, base: dict[str, Any], quick: bool) -> list[RunConfig]:
    configs = []
    for cond in conditions:
        for seed in seeds:
            cfg = RunConfig.from_dict({**base, **cond, "seed": int(seed)})
            configs.append(cfg.quick() if quick else cfg)
    return _dedup(configs)


def _from_file(path: Path, quick: bool, seeds) -> list[RunConfig]:
    if path.suffix == ".py":
        items = runpy.run_path(str(path)).get("CONFIGS")
        if not isinstance(items, list) or not items:
            raise ValueError(f"{path} must define CONFIGS, a non-empty list of RunConfig or dicts")
        configs = [c if isinstance(c, RunConfig) else RunConfig.from_dict(c) for c in items]
        return _dedup([c.quick() if quick else c for c in configs])
    spec = yaml.safe_load(path.read_text()) or {}
    if not isinstance(spec, dict):
        raise ValueError(f"{path}: expected a mapping with 'grid' and/or 'conditions', got {type(spec).__name__}")
    unknown = set(spec) - {"name", "seeds", "base", "grid", "conditions"}
    if unknown:
        raise ValueError(f"{path}: unknown keys {sorted(unknown)}; allowed: name, seeds, base, grid, conditions")
    conditions = list(spec.get("conditions") or [])
    grid = spec.get("grid") or {}
    if grid:
        keys = list(grid)
        conditions += [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]
    if not conditions:
        raise ValueError(f"{path}: no runs defined; give 'grid' and/or 'conditions'")
    return _build(conditions, seeds if seeds is not None else spec.get("seeds", SEEDS), spec.get("base") or {}, quick)


def experiment_configs(name: str, quick: bool | None = None, seeds=None) -> list[RunConfig]:
    """The runs of a named experiment, or of a user grid file (``.yaml``/``.yml``/``.py``)."""
    quick = is_quick() if quick is None else quick
    if name in _CONDITIONS:
        return _build(_CONDITIONS[name], seeds or SEEDS, {}, quick)
    if name == "paper":
        return _dedup([c for n in _CONDITIONS for c in experiment_configs(n, quick, seeds)])
    path = Path(name)
    if path.suffix in {".yaml", ".yml", ".py"}:
        if not path.exists():
            raise ValueError(f"grid file {name!r} does not exist")
        return _from_file(path, quick, seeds)
    raise ValueError(f"unknown experiment {name!r}; allowed: {list(EXPERIMENTS)} or a .yaml/.py grid file")
