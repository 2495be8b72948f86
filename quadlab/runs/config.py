"""What defines a run: :class:`RunConfig`, its stable id, and the history's columns.

A run is described by one frozen :class:`RunConfig` (serialisable, with a stable id derived
from its content). Every field is checked when the configuration is made, so a bad value is
refused with its name and the allowed range before any training starts.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Any

from quadlab.sim.env import PlanarQuadrupedEnv
from quadlab.sim.gaits import GAITS
from quadlab.sim.model import SPRING_CONDITIONS
from quadlab.util.quick import is_quick
from quadlab.util.validate import finite_number, integer

#: Columns of a run's evaluation history (one row per evaluation episode).
HISTORY_METRICS = ("distance", "tracking_score", "energy_index", "positive_work", "abs_work",
                   "energy_per_metre", "cost_of_transport", "mean_speed", "return")
HISTORY_COLUMNS = ("timesteps", "wall_time", "episode", "eval_seed") + HISTORY_METRICS
#: Evaluation episodes use their own seeds, the same at every evaluation of a run.
EVAL_SEED_OFFSET = 1_000_000


@dataclass(frozen=True)
class RunConfig:
    """Everything that defines one training run. Defaults are the paper's settings.

    Task and body: ``gait``, ``target_speed``, ``springs``, ``stiffness_scale``,
    ``damping_scale``, ``body_masses`` (body name -> kg), ``gait_delay``, ``energy_weight``,
    ``episode_steps``. Budget: ``total_steps`` (400k), ``eval_every`` (1000, one "epoch"),
    ``eval_episodes`` (3), ``checkpoint_every`` (20k). SAC: two hidden layers of 256 for the
    policy and both critics, ``learning_rate`` 3e-4, ``gamma`` 0.99, ``tau`` 0.005,
    ``batch_size`` 256, ``buffer_size`` 1e6, one gradient step per environment step,
    automatic entropy tuning, ``learning_starts`` 1000 uniformly random steps.
    """

    gait: str = "none"
    target_speed: float = 3.0
    springs: str = "default"
    stiffness_scale: float = 1.0
    damping_scale: float = 1.0
    body_masses: tuple[tuple[str, float], ...] = ()
    gait_delay: int | None = None
    energy_weight: float = 0.1
    episode_steps: int = 1000
    seed: int = 0
    total_steps: int = 400_000
    eval_every: int = 1000
    eval_episodes: int = 3
    checkpoint_every: int = 20_000
    learning_rate: float = 3e-4
    gamma: float = 0.99
    tau: float = 0.005
    batch_size: int = 256
    buffer_size: int = 1_000_000
    learning_starts: int = 1000
    gradient_steps: int = 1
    hidden: tuple[int, ...] = (256, 256)
    ent_coef: str | float = "auto"

    def __post_init__(self) -> None:
        if isinstance(self.body_masses, dict):
            object.__setattr__(self, "body_masses", tuple(sorted(self.body_masses.items())))
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if self.gait not in GAITS:
            raise ValueError(f"unknown gait {self.gait!r}; allowed: {list(GAITS)}")
        if self.springs not in SPRING_CONDITIONS:
            raise ValueError(f"unknown spring condition {self.springs!r}; allowed: {sorted(SPRING_CONDITIONS)}")
        # Checked, not converted: the run id hashes the values as given.
        finite_number("target_speed", self.target_speed, minimum=0)
        for name in ("total_steps", "eval_every", "eval_episodes", "checkpoint_every", "batch_size",
                     "buffer_size", "episode_steps", "gradient_steps"):
            integer(name, getattr(self, name))
        integer("seed", self.seed, minimum=0)
        integer("learning_starts", self.learning_starts, minimum=0)

    # -- identity ---------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["body_masses"] = dict(self.body_masses)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunConfig:
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown run settings {sorted(unknown)}; allowed: {sorted(known)}")
        d = dict(d)
        if "body_masses" in d:
            d["body_masses"] = tuple(sorted(dict(d["body_masses"]).items()))
        if "hidden" in d:
            d["hidden"] = tuple(d["hidden"])
        return cls(**d)

    @property
    def condition(self) -> str:
        """The experimental condition without the seed, e.g. ``gallop-v3-default``."""
        speed = f"{self.target_speed:g}"
        extra = ""
        if self.stiffness_scale != 1 or self.damping_scale != 1:
            extra += f"-k{self.stiffness_scale:g}-c{self.damping_scale:g}"
        if self.body_masses:
            extra += "-m" + "_".join(f"{k}{v:g}" for k, v in self.body_masses)
        if self.gait_delay is not None:
            extra += f"-d{self.gait_delay}"
        return f"{self.gait}-v{speed}-{self.springs}{extra}"

    @property
    def run_id(self) -> str:
        """Readable and stable: condition, seed, and a hash of every setting that differs
        from its default (so adding a new setting later keeps the ids of existing runs)."""
        base = _DEFAULTS.to_dict()
        changed = {k: v for k, v in self.to_dict().items() if v != base[k]}
        digest = hashlib.sha256(json.dumps(changed, sort_keys=True).encode()).hexdigest()[:8]
        return f"{self.condition}-s{self.seed}-{digest}"

    def env_kwargs(self) -> dict[str, Any]:
        return {
            "gait": self.gait, "target_speed": self.target_speed, "springs": self.springs,
            "stiffness_scale": self.stiffness_scale, "damping_scale": self.damping_scale,
            "body_masses": dict(self.body_masses) or None, "gait_delay": self.gait_delay,
            "energy_weight": self.energy_weight, "episode_steps": self.episode_steps,
        }

    def quick(self) -> RunConfig:
        """The same run with budgets shrunk to seconds (for tests, CI and notebooks)."""
        return dataclasses.replace(
            self, total_steps=600, eval_every=200, eval_episodes=1, episode_steps=100,
            checkpoint_every=200, batch_size=32, buffer_size=10_000, learning_starts=100,
            hidden=(32, 32),
        )


_DEFAULTS = RunConfig()


def default_config(**overrides: Any) -> RunConfig:
    """A run configuration with the paper's settings, in quick mode when it is on."""
    cfg = RunConfig(**overrides)
    return cfg.quick() if is_quick() else cfg



def make_env(cfg: RunConfig, **kwargs: Any) -> PlanarQuadrupedEnv:
    return PlanarQuadrupedEnv(**cfg.env_kwargs(), **kwargs)


