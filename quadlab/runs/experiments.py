"""The paper's experiments as named grids, and users' own grids from YAML or Python files.

=============  ================================================  ==========
name           conditions (each with seeds 0, 1, 2)              paper
=============  ================================================  ==========
gait-spec      none, gallop, trot at target speed 3              Fig. 2, 3
trot-gallop    gallop and trot at target speeds 3 and 5          Fig. 4
springs        gallop at speed 3, spring conditions min/default  Fig. 5
               /max
paper          the union: 7 conditions x 3 seeds = 21 runs
paper-ppo      the same 7 conditions with PPO, seeds 0-9 = 70
               runs
ppo-tune       PPO, seed 0: gallop, trot, none at speed 3;       (tuning)
               gallop and trot at speed 5 (subset of paper-ppo)
energy-speed   PPO: none, gallop, trot at target speeds 1-6,     (pointed
               seeds 0-4 = 90 runs (25 shared with paper-ppo)    to)
=============  ================================================  ==========

A user grid is a YAML file such as::

    seeds: [0, 1, 2]
    base: {total_steps: 200000}          # settings shared by every run
    grid: {gait: [gallop, trot], target_speed: [3.0, 4.0]}   # every combination
    conditions: [{gait: none, target_speed: 4.0}]            # and/or an explicit list

or a Python file defining ``CONFIGS``, a list of :class:`~quadlab.runs.config.RunConfig` or dicts.
Every key of ``base``, ``grid`` and ``conditions`` is a field of ``RunConfig`` except ``seed``
(the seeds come from ``seeds``), every value in ``grid`` is a list, and a file that breaks a
rule is refused with one line naming the file and the key.
In quick mode (``QUADLAB_QUICK=1`` or ``quick=True``) every run's budget shrinks to seconds.
"""

from __future__ import annotations

import dataclasses
import itertools
import runpy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from quadlab.runs.config import RunConfig
from quadlab.util.quick import is_quick
from quadlab.util.validate import integer

SEEDS = (0, 1, 2)
_CONDITIONS: dict[str, list[dict[str, Any]]] = {
    "gait-spec": [{"gait": g, "target_speed": 3.0} for g in ("none", "gallop", "trot")],
    "trot-gallop": [{"gait": g, "target_speed": v} for g in ("gallop", "trot") for v in (3.0, 5.0)],
    "springs": [{"gait": "gallop", "target_speed": 3.0, "springs": s} for s in ("min", "default", "max")],
}
#: PPO's grids: the paper's conditions with the fast learner, at ten seeds (valid statistics
#: need more than three), and the five conditions its settings were tuned on (seed 0 only).
PPO_SEEDS = tuple(range(10))
_PPO_TUNE = [{"gait": g, "target_speed": 3.0} for g in ("gallop", "trot", "none")] + [
    {"gait": g, "target_speed": 5.0} for g in ("gallop", "trot")
]
#: The energy-speed curves the paper points to (its Discussion) but does not measure.
ENERGY_SPEED_SEEDS = tuple(range(5))
ENERGY_SPEEDS = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
_ENERGY_SPEED = [{"gait": g, "target_speed": v} for g in ("none", "gallop", "trot") for v in ENERGY_SPEEDS]
EXPERIMENTS: tuple[str, ...] = (*_CONDITIONS, "paper", "paper-ppo", "ppo-tune", "energy-speed")
_FILE_KEYS = ("name", "seeds", "base", "grid", "conditions")
#: What a grid file may set per run: every field but the seed, which comes from ``seeds``.
_SETTINGS = sorted(f.name for f in dataclasses.fields(RunConfig) if f.name != "seed")


def _dedup(configs: list[RunConfig]) -> list[RunConfig]:
    seen, out = set(), []
    for cfg in configs:
        if cfg.run_id not in seen:
            seen.add(cfg.run_id)
            out.append(cfg)
    return out


def _dedup_dicts(conditions: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Conditions in order of first appearance, each once (the paper's grids share two)."""
    out: list[dict[str, Any]] = []
    for cond in conditions:
        if cond not in out:
            out.append(cond)
    return out


def _seeds(seeds: Any, where: str = "") -> tuple[int, ...]:
    """``seeds`` as ints: a non-empty list of integers >= 0 (a string such as "01" is not one)."""
    if isinstance(seeds, (list, tuple, range)) and len(seeds) > 0:
        try:
            return tuple(integer("seeds", s, minimum=0) for s in seeds)
        except ValueError:
            pass  # reported below with the whole value
    raise ValueError(f"{where}seeds must be a non-empty list of integers >= 0, got {seeds!r}")


def _settings(settings: Any, key: str, where: str) -> dict[str, Any]:
    """``settings`` (the mapping at ``key`` of a grid file) with only known setting names."""
    if not isinstance(settings, Mapping):
        raise ValueError(f"{where}{key} must be a mapping of run settings, got {settings!r}")
    for name in settings:
        if name == "seed":  # _build would silently replace it
            raise ValueError(f"{where}{key}: the seed comes from 'seeds', not from a setting 'seed'")
        if name not in _SETTINGS:
            raise ValueError(f"{where}{key}: unknown run setting {name!r}; allowed: {_SETTINGS}")
    return dict(settings)


def _build(
    conditions: list[dict[str, Any]], seeds: tuple[int, ...], base: dict[str, Any], quick: bool, where: str = ""
) -> list[RunConfig]:
    configs = []
    for cond in conditions:
        settings = {**base, **cond}
        for seed in seeds:
            try:
                cfg = RunConfig.from_dict({**settings, "seed": seed})
            except ValueError as err:
                if not where:
                    raise
                raise ValueError(f"{where}{err} (in the run {settings})") from None
            configs.append(cfg.quick() if quick else cfg)
    return _dedup(configs)


def _from_python(path: Path, quick: bool) -> list[RunConfig]:
    where = f"{path}: "
    items = runpy.run_path(str(path)).get("CONFIGS")
    if not isinstance(items, (list, tuple)) or not items:
        raise ValueError(f"{where}must define CONFIGS, a non-empty list of RunConfig or dicts")
    configs = []
    for i, item in enumerate(items):
        if isinstance(item, RunConfig):
            configs.append(item)
        elif isinstance(item, Mapping):
            try:
                configs.append(RunConfig.from_dict(item))
            except ValueError as err:
                raise ValueError(f"{where}CONFIGS[{i}]: {err}") from None
        else:
            raise ValueError(f"{where}CONFIGS[{i}] must be a RunConfig or a dict of run settings, got {item!r}")
    return _dedup([c.quick() if quick else c for c in configs])


def _read_yaml(path: Path) -> Any:
    try:
        return yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot be read ({err})") from None
    except yaml.YAMLError as err:
        # PyYAML's own message spans several lines; keep the problem and where it is.
        mark = getattr(err, "problem_mark", None)
        problem = getattr(err, "problem", None) or " ".join(str(err).split())
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ValueError(f"{path}: not valid YAML ({problem}{at})") from None


def _from_file(path: Path, quick: bool, seeds: Any) -> list[RunConfig]:
    where = f"{path}: "
    if path.suffix == ".py":
        if seeds is not None:
            raise ValueError(f"{where}seeds cannot be given for a Python grid file (its CONFIGS set them)")
        return _from_python(path, quick)
    spec = _read_yaml(path)
    spec = {} if spec is None else spec
    if not isinstance(spec, dict):
        raise ValueError(f"{where}expected a mapping with 'grid' and/or 'conditions', got {type(spec).__name__}")
    unknown = set(spec) - set(_FILE_KEYS)
    if unknown:
        raise ValueError(f"{where}unknown keys {sorted(unknown, key=str)}; allowed: {', '.join(_FILE_KEYS)}")
    if spec.get("name") is not None and not isinstance(spec["name"], str):
        raise ValueError(f"{where}name must be a string, got {spec['name']!r}")
    # A key written with no value (``grid:``) counts as absent.
    base = _settings(spec["base"], "base", where) if spec.get("base") is not None else {}
    conditions = spec.get("conditions")
    conditions = [] if conditions is None else conditions
    if not isinstance(conditions, list):
        raise ValueError(f"{where}conditions must be a list of mappings of run settings, got {conditions!r}")
    conditions = [_settings(c, f"conditions[{i}]", where) for i, c in enumerate(conditions)]
    grid = spec.get("grid")
    grid = {} if grid is None else grid
    if not isinstance(grid, dict):
        raise ValueError(f"{where}grid must be a mapping of setting to a list of values, got {grid!r}")
    _settings(grid, "grid", where)
    for name, values in grid.items():
        # a scalar would be iterated: "gallop" as the gaits g, a, l, ...
        if not isinstance(values, list) or not values:
            raise ValueError(f"{where}grid: {name} must be a non-empty list of values, got {values!r}")
    if grid:
        conditions += [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())]
    if not conditions:
        raise ValueError(f"{where}no runs defined; give 'grid' and/or 'conditions'")
    if seeds is not None:
        seeds = _seeds(seeds)
    else:
        seeds = _seeds(spec["seeds"], where) if spec.get("seeds") is not None else SEEDS
    return _build(conditions, seeds, base, quick, where)


def experiment_configs(name: str, quick: bool | None = None, seeds: Any = None) -> list[RunConfig]:
    """The runs of a named experiment, or of a user grid file (``.yaml``/``.yml``/``.py``).

    ``seeds`` (a list of integers >= 0) replaces the experiment's or the YAML file's seeds.
    """
    quick = is_quick() if quick is None else quick
    if name in _CONDITIONS:
        return _build(_CONDITIONS[name], SEEDS if seeds is None else _seeds(seeds), {}, quick)
    if name == "paper":
        return _dedup([c for n in _CONDITIONS for c in experiment_configs(n, quick, seeds)])
    if name == "paper-ppo":
        conditions = _dedup_dicts([c for n in _CONDITIONS for c in _CONDITIONS[n]])
        return _build(conditions, PPO_SEEDS if seeds is None else _seeds(seeds), {"algo": "ppo"}, quick)
    if name == "ppo-tune":
        return _build(_PPO_TUNE, (0,) if seeds is None else _seeds(seeds), {"algo": "ppo"}, quick)
    if name == "energy-speed":
        chosen = ENERGY_SPEED_SEEDS if seeds is None else _seeds(seeds)
        return _build(_ENERGY_SPEED, chosen, {"algo": "ppo"}, quick)
    path = Path(name)
    if path.suffix in {".yaml", ".yml", ".py"}:
        if not path.exists():
            raise ValueError(f"grid file {name!r} does not exist")
        if not path.is_file():
            raise ValueError(f"grid file {name!r} is not a file")
        return _from_file(path, quick, seeds)
    raise ValueError(f"unknown experiment {name!r}; allowed: {list(EXPERIMENTS)} or a .yaml/.py grid file")
