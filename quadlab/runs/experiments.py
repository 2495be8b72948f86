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

YAML files are read strictly (:func:`read_grid_yaml`): a key given twice is refused (YAML
would keep the last one silently), and numbers are read as YAML 1.2 writes them. A plain value
that YAML 1.1 (PyYAML's default) would read as another number than YAML 1.2, or as a number
where YAML 1.2 reads text, is refused with the file, the key and the value: ``007`` and
``010`` (octal in YAML 1.1: 7 and 8), ``3:00`` (base 60: 180), ``1_000``. Quote a value to mean
the text; ``1e-3`` is a number, as in YAML 1.2.

A Python grid file is **run**, as ``python`` would run it, in the process of every command that
reads it (``sweep``, ``status``, ``claims``, ``figures``, and :func:`experiment_configs`): that
is the only way to learn its ``CONFIGS``. So run only files you trust, as with any script. A
file that exits (``sys.exit``) or raises is refused in one line naming the file and the error.

In quick mode (``QUADLAB_QUICK=1`` or ``quick=True``) every run's budget shrinks to seconds.
"""

from __future__ import annotations

import dataclasses
import itertools
import re
import runpy
import traceback
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from quadlab.runs.config import MAX_SEED, RunConfig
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
            chosen = tuple(integer("seeds", s, minimum=0) for s in seeds)
        except ValueError:
            pass  # reported below with the whole value
        else:
            large = [s for s in chosen if s > MAX_SEED]
            if large:  # SB3 would fail on it only when the run starts, without naming the option
                raise ValueError(f"{where}seeds: {large[0]} is too large; a seed must be <= {MAX_SEED} (below 2**32)")
            return chosen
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
    try:
        # The file is run as a script (see the module's docstring): it is the file's own code.
        namespace = runpy.run_path(str(path))
    except SystemExit as stop:
        raise ValueError(
            f"{where}the grid file exited (SystemExit: {stop.code!r}) instead of defining CONFIGS"
        ) from None
    except Exception as err:
        raise ValueError(f"{where}running the grid file failed{_line_in(err, path)}: {_one_line(err)}") from None
    items = namespace.get("CONFIGS")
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


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def _line_in(err: BaseException, path: Path) -> str:
    """The last line of ``path`` the error passed through, as " at line N" ("" if none)."""
    here = str(path)
    lines = [frame.lineno for frame in traceback.extract_tb(err.__traceback__) if frame.filename == here]
    if isinstance(err, SyntaxError) and err.lineno is not None:
        lines.append(err.lineno)
    return f" at line {lines[-1]}" if lines else ""


# --------------------------------------------------------------------------- strict YAML

# YAML 1.2's core schema, the only implicit types a grid file has (PyYAML reads YAML 1.1).
_CORE_NULL = re.compile(r"(?:~|null|Null|NULL|)\Z")
_CORE_BOOL = re.compile(r"(?:true|True|TRUE|false|False|FALSE)\Z")
_CORE_INT = re.compile(r"(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)\Z")
_CORE_FLOAT = re.compile(
    r"(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))\Z"
)
_LEADING_ZERO = re.compile(r"[-+]?0[0-9]+\Z")
_INT, _FLOAT, _STR = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float", "tag:yaml.org,2002:str"


class _Refused(Exception):
    """A grid file's YAML that is valid but means something else than it seems."""


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's core schema instead of YAML 1.1's implicit types
    (no octal ``010``, base-60 ``3:00``, ``1_000``, ``yes``/``no`` booleans, dates, merge keys)."""


_StrictLoader.yaml_implicit_resolvers = {}
for _tag, _regexp, _first in (
    ("tag:yaml.org,2002:null", _CORE_NULL, ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:bool", _CORE_BOOL, list("tTfF")),
    (_INT, _CORE_INT, list("-+0123456789")),
    (_FLOAT, _CORE_FLOAT, list("-+0123456789.")),
):
    _StrictLoader.add_implicit_resolver(_tag, _regexp, _first)


def _core_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    value = loader.construct_scalar(node)
    try:
        return int(value, 0) if value.lstrip("+-")[:2] in ("0o", "0x") else int(value)
    except ValueError:
        raise _Refused(f"{value!r} (line {node.start_mark.line + 1}) is not an integer") from None


def _core_float(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> float:
    value = loader.construct_scalar(node)
    special = {".inf": float("inf"), "+.inf": float("inf"), "-.inf": float("-inf"), ".nan": float("nan")}
    if value.lower() in special:
        return special[value.lower()]
    if not _CORE_FLOAT.match(value):  # text tagged !!float
        raise _Refused(f"{value!r} (line {node.start_mark.line + 1}) is not a number")
    return float(value)


def _core_bool(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> bool:
    return loader.construct_scalar(node).lower() == "true"


_StrictLoader.add_constructor(_INT, _core_int)
_StrictLoader.add_constructor(_FLOAT, _core_float)
_StrictLoader.add_constructor("tag:yaml.org,2002:bool", _core_bool)
# What YAML 1.1 (PyYAML's default) makes of a plain value, to find values the two read apart.
_YAML11 = yaml.SafeLoader("")


def _yaml11(value: str) -> Any:
    return yaml.safe_load(value)


def _check_scalar(node: yaml.ScalarNode, at: str) -> None:
    value, tag = node.value, node.tag
    where = f"{at} = {value} (line {node.start_mark.line + 1})" if at else f"{value} (line {node.start_mark.line + 1})"
    if (tag == _INT and not _CORE_INT.match(value)) or (tag == _FLOAT and not _CORE_FLOAT.match(value)):
        raise _Refused(f"{where} is tagged {tag.rsplit(':', 1)[-1]} but is not one")  # an explicit !!int or !!float
    if node.style is not None:  # quoted or block text: a string, as written
        return
    old = _YAML11.resolve(yaml.ScalarNode, value, (True, False))
    if tag == _INT and _LEADING_ZERO.match(value):
        raise _Refused(
            f"{where} has a leading zero, which YAML 1.1 reads as octal ({_yaml11(value)!r}) and YAML 1.2 as "
            f"decimal ({int(value)}); write the number without it, or quote it for text"
        )
    if old in (_INT, _FLOAT) and tag == _STR:
        kind = "a base-60 number" if ":" in value else "a number with underscores" if "_" in value else "a number"
        raise _Refused(
            f"{where} is {kind} in YAML 1.1 ({_yaml11(value)!r}) but text in YAML 1.2; write a plain "
            "decimal number, or quote it for text"
        )


def _check_node(node: yaml.Node, at: str, seen: set[int]) -> None:
    """Refuse duplicate keys and ambiguous plain values anywhere below ``node``."""
    if id(node) in seen:  # an alias of a node already checked (also ends recursive aliases)
        return
    seen.add(id(node))
    if isinstance(node, yaml.ScalarNode):
        _check_scalar(node, at)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _check_node(item, f"{at}[{i}]", seen)
    elif isinstance(node, yaml.MappingNode):
        first: dict[tuple[str, str], int] = {}
        for key_node, value_node in node.value:
            name = key_node.value if isinstance(key_node, yaml.ScalarNode) else "(a key that is not text)"
            inner = f"{at}.{name}" if at else str(name)
            _check_node(key_node, f"{inner} (a key)", seen)
            if isinstance(key_node, yaml.ScalarNode):
                ident = (key_node.tag, key_node.value)
                if ident in first:
                    raise _Refused(
                        f"the key {name!r}{f' of {at}' if at else ''} is given twice (lines {first[ident]} and "
                        f"{key_node.start_mark.line + 1}); YAML would keep the last one silently: keep one"
                    )
                first[ident] = key_node.start_mark.line + 1
            _check_node(value_node, inner, seen)


def read_grid_yaml(text: str) -> Any:
    """Parse a grid file's YAML strictly (see the module's docstring); raises
    ``yaml.YAMLError`` for YAML that does not parse and ``ValueError`` (one line, naming the
    key and the value) for a duplicate key or an ambiguous value."""
    loader = _StrictLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_node(node, "", set())
        return loader.construct_document(node)
    except _Refused as err:
        raise ValueError(str(err)) from None
    finally:
        loader.dispose()


def _read_yaml(path: Path) -> Any:
    try:
        return read_grid_yaml(path.read_text())
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot be read ({err})") from None
    except RecursionError:
        raise ValueError(f"{path}: not a grid file (nested too deeply to read)") from None
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None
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
    if not isinstance(name, str):
        raise ValueError(f"experiment must be a name or a grid file's path (a string), got {name!r}")
    path = Path(name)
    if path.suffix in {".yaml", ".yml", ".py"}:
        try:
            exists, is_file = path.exists(), path.is_file()
        except OSError as err:  # a name too long for the file system, say
            shown = name if len(name) <= 80 else f"{name[:60]}... ({len(name)} characters)"
            raise ValueError(f"grid file {shown!r} cannot be looked up ({err.strerror})") from None
        if not exists:
            raise ValueError(f"grid file {name!r} does not exist")
        if not is_file:
            raise ValueError(f"grid file {name!r} is not a file")
        return _from_file(path, quick, seeds)
    raise ValueError(f"unknown experiment {name!r}; allowed: {list(EXPERIMENTS)} or a .yaml/.py grid file")
