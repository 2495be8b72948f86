"""What defines a run: :class:`~quadlab.runs.config.RunConfig`, its stable id, and the history's columns.

A run is described by one frozen :class:`RunConfig` (serialisable, with a stable id derived
from its content). Every field is checked when the configuration is made, so a bad value is
refused with its name and the allowed range before any training starts, and every value is
stored in one canonical form (floats as ``float``, integers as ``int``, masses sorted by
body), so equal settings written differently (``5`` and ``5.0``) are one run with one id.
Settings that do not change the run are stored at their defaults, so they do not change its
id either: the other learner's settings (:data:`LEARNER_SETTINGS`), and a default spelled out
(``gait_delay=15`` for ``delayed-gallop``).

A *condition* is every setting of a run but its seed, exactly: :attr:`RunConfig.condition_key`.
Analysis groups runs by it and refuses to pool runs whose keys differ. The label
:attr:`RunConfig.condition` (``gallop-v3-default``) is for people: short, and without the
learner and its settings; :func:`condition_labels` makes labels that tell apart every
condition of a list.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadlab.sim.constants import BODY_NAMES, MAX_ENERGY_WEIGHT, MAX_TARGET_SPEED
from quadlab.sim.env import PlanarQuadrupedEnv
from quadlab.sim.gaits import DEFAULT_GAIT_DELAY, GAITS, MAX_GAIT_DELAY
from quadlab.sim.model import MAX_DAMPING_SCALE, MAX_STIFFNESS_SCALE, SPRING_CONDITIONS
from quadlab.util.quick import is_quick
from quadlab.util.validate import decimal_text, finite_number, integer

#: The metric columns of a run's evaluation history (one row per evaluation episode).
HISTORY_METRICS = (
    "distance",
    "tracking_score",
    "energy_index",
    "positive_work",
    "abs_work",
    "energy_per_metre",
    "cost_of_transport",
    "mean_speed",
    "return",
)
#: Every column of the history: training steps, wall time (s), episode, its seed, the metrics.
HISTORY_COLUMNS = ("timesteps", "wall_time", "episode", "eval_seed") + HISTORY_METRICS
#: Evaluation episodes use their own seeds, the same at every evaluation of a run.
EVAL_SEED_OFFSET = 1_000_000


def eval_seed(run_seed: int, episode: int) -> int:
    """The seed of evaluation episode ``episode`` of a run with seed ``run_seed``."""
    return EVAL_SEED_OFFSET + 1000 * int(run_seed) + int(episode)


#: The learners: SAC (the paper's, :mod:`quadlab.runs.sac`) and PPO (the fast one,
#: :mod:`quadlab.runs.ppo`).
ALGOS: tuple[str, ...] = ("sac", "ppo")
#: Budgets that depend on the learner, used where a field is left at None. PPO makes about
#: 50x more environment steps per second than SAC here, so it gets more steps and sparser
#: evaluations and checkpoints (an evaluation costs 3 x 1000 steps whatever the learner).
BUDGET_DEFAULTS: dict[str, dict[str, int]] = {
    "sac": {"total_steps": 400_000, "eval_every": 1000, "checkpoint_every": 20_000},
    "ppo": {"total_steps": 2_000_000, "eval_every": 20_000, "checkpoint_every": 200_000},
}
#: The float fields and their allowed ranges (the bounds of :func:`~quadlab.util.validate.finite_number`).
FLOAT_RANGES: dict[str, dict[str, float]] = {
    # the scales' upper bounds: where the integrator stays stable (measured, see quadlab.sim.model)
    "target_speed": {"minimum": 0, "maximum": MAX_TARGET_SPEED},
    "stiffness_scale": {"minimum": 0, "maximum": MAX_STIFFNESS_SCALE},
    "damping_scale": {"minimum": 0, "maximum": MAX_DAMPING_SCALE},
    "energy_weight": {"minimum": 0, "maximum": MAX_ENERGY_WEIGHT},
    "learning_rate": {"above": 0},
    "gamma": {"above": 0, "maximum": 1},
    "tau": {"above": 0, "maximum": 1},
    "ppo_gae_lambda": {"minimum": 0, "maximum": 1},
    "ppo_clip_range": {"above": 0},
    "ppo_ent_coef": {"minimum": 0},
    "ppo_log_std_init": {"minimum": -20, "maximum": 2},
}
#: The integer fields and their smallest allowed value.
INT_MINIMA: dict[str, int] = {
    "episode_steps": 1,
    "seed": 0,
    "total_steps": 1,
    "eval_every": 1,
    "eval_episodes": 1,
    "checkpoint_every": 1,
    "batch_size": 1,
    "buffer_size": 1,
    "learning_starts": 0,
    "gradient_steps": 1,
    "ppo_n_envs": 1,
    "ppo_n_steps": 2,
    "ppo_batch_size": 2,
    "ppo_epochs": 1,
}
#: Largest seed: NumPy's global seeding, which Stable-Baselines3 uses, takes seeds below 2**32.
MAX_SEED = 2**32 - 1
#: The integer fields with a largest allowed value.
INT_MAXIMA: dict[str, int] = {"seed": MAX_SEED}
#: The settings only one learner reads. The other learner's are stored at their defaults: they
#: do not change the run, so they must not change its id (a SAC run with ``ppo_n_envs=8`` is
#: the SAC run with the default 16).
LEARNER_SETTINGS: dict[str, tuple[str, ...]] = {
    "sac": ("batch_size", "buffer_size", "learning_starts", "gradient_steps", "tau", "hidden", "ent_coef"),
    "ppo": (
        "ppo_n_envs",
        "ppo_n_steps",
        "ppo_batch_size",
        "ppo_epochs",
        "ppo_gae_lambda",
        "ppo_clip_range",
        "ppo_ent_coef",
        "ppo_log_std_init",
        "ppo_hidden",
    ),
}
#: Longest run id: it names a folder, a lock file ``.<id>.lock`` and a temporary folder
#: ``.<id>.tmp-<pid>``, and a file name may have at most 255 bytes.
MAX_RUN_ID = 200
_ENT_COEF_ALLOWED = "'auto', 'auto_<initial value > 0>' or a finite number > 0"


@dataclass(frozen=True)
class RunConfig:
    """Everything that defines one training run. Defaults are the paper's settings."""

    # -- task and body --
    gait: str = "none"
    """Gait map, one of :data:`quadlab.sim.gaits.GAITS`."""
    target_speed: float = 3.0
    """Speed the reward asks for, m/s (finite, >= 0 and <= 30)."""
    springs: str = "default"
    """Joint-spring condition: ``"min"``, ``"default"`` or ``"max"``."""
    stiffness_scale: float = 1.0
    """Factor on every leg joint's stiffness (finite, >= 0)."""
    damping_scale: float = 1.0
    """Factor on every leg joint's damping (finite, >= 0)."""
    body_masses: tuple[tuple[str, float], ...] = ()
    """New masses in kg (> 0) by body name; a dict is accepted and stored as sorted pairs."""
    gait_delay: int | None = None
    """Delay in control steps (>= 0) of gait ``"delayed-gallop"`` only; None: its default (15,
    which is stored as None)."""
    energy_weight: float = 0.1
    """Weight of the energy penalty in the reward (finite, >= 0 and <= 100)."""
    episode_steps: int = 1000
    """Control steps per episode."""
    seed: int = 0
    """Seed of the learner and the training environment (>= 0 and < 2**32)."""
    # -- learner and budget --
    algo: str = "sac"
    """The learner, one of :data:`ALGOS`: ``"sac"`` (the paper's) or ``"ppo"`` (fast)."""
    total_steps: int = None  # type: ignore[assignment]  # None: the learner's default
    """Environment steps of training (None: 400k for SAC, 2M for PPO, see :data:`BUDGET_DEFAULTS`)."""
    eval_every: int = None  # type: ignore[assignment]
    """Steps between evaluations (one "epoch"; at most ``total_steps``; None: 1000 for SAC,
    20k for PPO, which evaluates at the first rollout boundary at or after each multiple)."""
    eval_episodes: int = 3
    """Deterministic episodes per evaluation."""
    checkpoint_every: int = None  # type: ignore[assignment]
    """Steps between checkpoints (beyond ``total_steps``: none before the end; None: 20k for
    SAC, 200k for PPO)."""
    # -- SAC --
    learning_rate: float = 3e-4
    """Adam step size of the actor, the critics and the entropy coefficient (> 0)."""
    gamma: float = 0.99
    """Discount factor, in (0, 1]."""
    tau: float = 0.005
    """Polyak factor of the target critics, in (0, 1]."""
    batch_size: int = 256
    """Transitions per gradient step."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity (at least ``batch_size``)."""
    learning_starts: int = 1000
    """Uniformly random steps that fill the buffer before learning (>= 0)."""
    gradient_steps: int = 1
    """Gradient steps per environment step."""
    hidden: tuple[int, ...] = (256, 256)
    """Hidden layer widths of the policy and of both critics."""
    ent_coef: str | float = "auto"
    """Entropy coefficient: ``"auto"`` (tuned, starting at 1), ``"auto_0.1"`` (tuned, starting
    at 0.1) or a fixed number > 0, as Stable-Baselines3 accepts."""
    # -- PPO (used when algo == "ppo"; learning_rate and gamma are shared with SAC; with SAC
    # these are stored at their defaults, as SAC's own are with PPO) --
    ppo_n_envs: int = 16
    """Environments stepped together in one process (one ``DummyVecEnv``)."""
    ppo_n_steps: int = 256
    """Steps per environment per rollout (a rollout is ``ppo_n_envs x ppo_n_steps`` steps)."""
    ppo_batch_size: int = 512
    """Transitions per minibatch."""
    ppo_epochs: int = 10
    """Passes over each rollout."""
    ppo_gae_lambda: float = 0.95
    """GAE's lambda, in [0, 1]."""
    ppo_clip_range: float = 0.2
    """Clip range of the probability ratio (> 0)."""
    ppo_ent_coef: float = 0.0
    """Entropy bonus (>= 0)."""
    ppo_log_std_init: float = -1.0
    """Initial log standard deviation of the Gaussian policy (an exploration scale of 0.37)."""
    ppo_hidden: tuple[int, ...] = (128, 128)
    """Hidden layer widths of the policy and of the value network."""

    def __post_init__(self) -> None:
        # A frozen dataclass: the canonical values are written with object.__setattr__.
        if not isinstance(self.gait, str) or self.gait not in GAITS:
            raise ValueError(f"unknown gait {self.gait!r}; allowed: {list(GAITS)}")
        if not isinstance(self.springs, str) or self.springs not in SPRING_CONDITIONS:
            raise ValueError(f"unknown spring condition {self.springs!r}; allowed: {sorted(SPRING_CONDITIONS)}")
        if not isinstance(self.algo, str) or self.algo not in ALGOS:
            raise ValueError(f"unknown algo {self.algo!r}; allowed: {list(ALGOS)}")
        clean: dict[str, Any] = {"gait": str(self.gait), "springs": str(self.springs), "algo": str(self.algo)}
        for name, default in BUDGET_DEFAULTS[self.algo].items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, default)
        for name, bounds in FLOAT_RANGES.items():
            clean[name] = finite_number(name, getattr(self, name), **bounds) + 0.0  # + 0.0: -0.0 is 0.0
        for name, minimum in INT_MINIMA.items():
            clean[name] = integer(name, getattr(self, name), minimum=minimum, maximum=INT_MAXIMA.get(name))
        clean["body_masses"] = _body_masses(self.body_masses)
        clean["hidden"] = _hidden(self.hidden)
        clean["ppo_hidden"] = _hidden(self.ppo_hidden, "ppo_hidden")
        clean["ent_coef"] = _ent_coef(self.ent_coef)
        if self.gait_delay is not None:
            if self.gait != "delayed-gallop":
                raise ValueError(
                    f"gait_delay is only used by gait 'delayed-gallop', "
                    f"got gait_delay={self.gait_delay!r} with gait {self.gait!r}"
                )
            clean["gait_delay"] = integer("gait_delay", self.gait_delay, minimum=0)
            if clean["gait_delay"] > MAX_GAIT_DELAY:
                raise ValueError(f"gait_delay must be an integer >= 0 and <= {MAX_GAIT_DELAY}, got {self.gait_delay!r}")
            if clean["gait_delay"] == DEFAULT_GAIT_DELAY:  # the default spelled out: the same run
                clean["gait_delay"] = None
        # The other learner's settings do not change the run: checked above, stored at defaults.
        for learner_name, names in LEARNER_SETTINGS.items():
            if learner_name != clean["algo"]:
                clean.update({name: _FIELD_DEFAULTS[name] for name in names})
        # Settings that only make sense together: an evaluation before the end (else the run
        # has no learning curve), and a buffer that holds a batch.
        if clean["eval_every"] > clean["total_steps"]:
            raise ValueError(
                f"eval_every must be at most total_steps ({clean['total_steps']}), got {clean['eval_every']}"
            )
        rollout = clean["ppo_n_envs"] * clean["ppo_n_steps"]
        if clean["ppo_batch_size"] > rollout:
            raise ValueError(
                f"ppo_batch_size must be at most ppo_n_envs x ppo_n_steps ({rollout}), got {clean['ppo_batch_size']}"
            )
        if clean["buffer_size"] < clean["batch_size"]:
            raise ValueError(
                f"buffer_size must be at least batch_size ({clean['batch_size']}), got {clean['buffer_size']}"
            )
        for name, value in clean.items():
            object.__setattr__(self, name, value)

    # -- identity ---------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["body_masses"] = dict(self.body_masses)
        d["hidden"] = list(self.hidden)
        d["ppo_hidden"] = list(self.ppo_hidden)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> RunConfig:
        """The inverse of :meth:`to_dict` (also for a manifest's JSON or a grid file's mapping)."""
        if not isinstance(d, Mapping):
            raise ValueError(f"run settings must be a mapping, got {d!r}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown run settings {sorted(unknown, key=str)}; allowed: {sorted(known)}")
        return cls(**d)

    @property
    def condition(self) -> str:
        """A short label of the condition for people, e.g. ``gallop-v3-default``: the gait, the
        target speed, the springs, and where set, the scales, masses, delay and energy weight
        (numbers written exactly: 3.1 and float32(3.1) get two labels). It leaves out the
        learner and its settings; group runs by :attr:`condition_key`."""
        extra = ""
        if self.stiffness_scale != 1 or self.damping_scale != 1:
            extra += f"-k{_number(self.stiffness_scale)}-c{_number(self.damping_scale)}"
        if self.body_masses:
            extra += "-m" + "_".join(f"{k}{_number(v)}" for k, v in self.body_masses)
        if self.gait_delay is not None:
            extra += f"-d{self.gait_delay}"
        if self.energy_weight != _FIELD_DEFAULTS["energy_weight"]:
            extra += f"-e{_number(self.energy_weight)}"
        return f"{self.gait}-v{_number(self.target_speed)}-{self.springs}{extra}"

    @property
    def condition_key(self) -> str:
        """The condition exactly: every setting but the seed that differs from its default, as
        canonical JSON. Two runs have one key if and only if they differ in the seed alone."""
        changed = {k: v for k, v in _changed_settings(self).items() if k != "seed"}
        return json.dumps(changed, sort_keys=True, separators=(",", ":"))

    @property
    def run_id(self) -> str:
        """Readable and stable: condition, seed, and a hash of every setting that differs
        from its default (so adding a new setting later keeps the ids of existing runs).
        At most :data:`MAX_RUN_ID` characters: a longer label is cut (the hash tells apart)."""
        digest = hashlib.sha256(json.dumps(_changed_settings(self), sort_keys=True).encode()).hexdigest()[:8]
        learner = "" if self.algo == "sac" else f"{self.algo}-"  # SAC's ids are the shipped ones
        head, tail = f"{learner}{self.condition}", f"-s{self.seed}-{digest}"
        return f"{head[: MAX_RUN_ID - len(tail)]}{tail}"

    def env_kwargs(self) -> dict[str, Any]:
        return {
            "gait": self.gait,
            "target_speed": self.target_speed,
            "springs": self.springs,
            "stiffness_scale": self.stiffness_scale,
            "damping_scale": self.damping_scale,
            "body_masses": dict(self.body_masses) or None,
            "gait_delay": self.gait_delay,
            "energy_weight": self.energy_weight,
            "episode_steps": self.episode_steps,
        }

    def quick(self) -> RunConfig:
        """The same run with budgets shrunk to seconds (for tests, CI and notebooks)."""
        if self.algo == "ppo":  # four rollouts of 4 x 64 steps
            return dataclasses.replace(
                self,
                total_steps=1024,
                eval_every=256,
                eval_episodes=1,
                episode_steps=100,
                checkpoint_every=512,
                ppo_n_envs=4,
                ppo_n_steps=64,
                ppo_batch_size=64,
                ppo_hidden=(32, 32),
            )
        return dataclasses.replace(
            self,
            total_steps=600,
            eval_every=200,
            eval_episodes=1,
            episode_steps=100,
            checkpoint_every=200,
            batch_size=32,
            buffer_size=10_000,
            learning_starts=100,
            hidden=(32, 32),
        )


def _body_masses(value: Any) -> tuple[tuple[str, float], ...]:
    """A mapping (or the stored pairs) of body name to mass, as pairs sorted by name."""
    allowed = "a mapping of body name to mass in kg"
    if isinstance(value, Mapping):
        pairs = list(value.items())
    elif isinstance(value, (list, tuple)) and all(isinstance(p, (list, tuple)) and len(p) == 2 for p in value):
        pairs = [(p[0], p[1]) for p in value]
    else:
        raise ValueError(f"body_masses must be {allowed}, got {value!r}")
    for name, _ in pairs:
        if name not in BODY_NAMES:
            raise ValueError(f"body_masses: unknown body {name!r}; allowed: {list(BODY_NAMES)}")
    if len({name for name, _ in pairs}) < len(pairs):  # pairs naming a body twice: which mass?
        raise ValueError(f"body_masses must be {allowed}, got {value!r}")
    return tuple(sorted((str(name), finite_number(f"body_masses[{name!r}]", mass, above=0)) for name, mass in pairs))


def _hidden(value: Any, name: str = "hidden") -> tuple[int, ...]:
    """Layer widths as a tuple of ints (a list, a tuple or a 1-D array of positive integers)."""
    items = value.tolist() if isinstance(value, np.ndarray) else value
    if isinstance(items, (list, tuple)) and items:
        try:
            return tuple(integer(name, width) for width in items)
        except ValueError:
            pass  # reported below with the whole value
    raise ValueError(f"{name} must be a non-empty list of positive integers, got {value!r}")


def _ent_coef(value: Any) -> str | float:
    """SB3's entropy coefficient in one spelling: ``"auto"``, ``"auto_<float>"`` or a float."""
    if isinstance(value, str):
        if value == "auto":
            return value
        if value.startswith("auto_"):
            # decimal_text, not float(): float("1_0") is 10
            start = decimal_text(value[len("auto_") :])
            if start is not None and math.isfinite(start) and start > 0:
                # "auto_1" is SB3's "auto"; one spelling per starting value keeps one id per run
                return "auto" if start == 1 else f"auto_{start!r}"
    elif isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)):
        if math.isfinite(value) and value > 0:
            return float(value)
    raise ValueError(f"ent_coef must be {_ENT_COEF_ALLOWED}, got {value!r}")


def _number(x: float) -> str:
    """``x`` short where that is exact (``3``, ``0.1``), else in full (``3.0999999046325684``)."""
    short = f"{x:g}"
    return short if float(short) == x else repr(x)


def _changed_settings(cfg: RunConfig) -> dict[str, Any]:
    base = _DEFAULTS.to_dict()
    return {k: v for k, v in cfg.to_dict().items() if v != base[k]}


def condition_differences(key_a: str, key_b: str) -> list[tuple[str, Any, Any]]:
    """The settings in which two :attr:`~RunConfig.condition_key` values differ, as
    ``(name, value in a, value in b)``, sorted by name."""
    base = {k: v for k, v in _DEFAULTS.to_dict().items() if k != "seed"}
    a, b = {**base, **json.loads(key_a)}, {**base, **json.loads(key_b)}
    return [(k, a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]


def condition_labels(configs: Iterable[RunConfig]) -> dict[str, str]:
    """A label for each condition of ``configs`` (condition key -> label), one per condition:
    :attr:`RunConfig.condition`, and where conditions share it, the settings that tell them
    apart in brackets, e.g. ``gallop-v3-default [algo=ppo, total_steps=2000000]``."""
    groups: dict[str, dict[str, dict[str, Any]]] = {}
    for cfg in configs:
        groups.setdefault(cfg.condition, {})[cfg.condition_key] = cfg.to_dict()
    labels = {}
    for label, conditions in groups.items():
        settings = list(conditions.values())
        differ = [n for n in settings[0] if n != "seed" and len({_setting_text(d[n]) for d in settings}) > 1]
        for key, d in conditions.items():
            labels[key] = (
                label
                if len(conditions) == 1
                else f"{label} [{', '.join(f'{n}={_setting_text(d[n])}' for n in differ)}]"
            )
    return labels


def _setting_text(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value, sort_keys=True)


_FIELD_DEFAULTS: dict[str, Any] = {f.name: f.default for f in dataclasses.fields(RunConfig)}
_DEFAULTS = RunConfig()


def default_config(**overrides: Any) -> RunConfig:
    """A run configuration with the paper's settings, in quick mode when it is on."""
    cfg = RunConfig(**overrides)
    return cfg.quick() if is_quick() else cfg


def make_env(cfg: RunConfig, **kwargs: Any) -> PlanarQuadrupedEnv:
    return PlanarQuadrupedEnv(**cfg.env_kwargs(), **kwargs)
