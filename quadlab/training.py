"""Train one SAC run, top to bottom: configuration, model, evaluation, checkpoints, results.

A run is described by one :class:`RunConfig` (serialisable, with a stable id derived from
its content). :func:`train_run` trains it with Stable-Baselines3's SAC, evaluates the
deterministic policy every ``eval_every`` steps on a separate environment, checkpoints the
model and replay buffer every ``checkpoint_every`` steps into a cache folder outside git,
resumes from the latest checkpoint after a crash, and finally writes the run's result folder
(see :mod:`quadlab.results`) under a temporary name that is renamed when complete.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from quadlab.env import PlanarQuadrupedEnv
from quadlab.gaits import GAITS
from quadlab.io import atomic_write_json
from quadlab.model import SPRING_CONDITIONS
from quadlab.quick import is_quick
from quadlab.validate import finite_number, integer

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
    def from_dict(cls, d: dict[str, Any]) -> "RunConfig":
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

    def quick(self) -> "RunConfig":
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


# -- the model ----------------------------------------------------------------------------


def make_env(cfg: RunConfig, **kwargs: Any) -> PlanarQuadrupedEnv:
    return PlanarQuadrupedEnv(**cfg.env_kwargs(), **kwargs)


def make_sac(cfg: RunConfig, env: PlanarQuadrupedEnv | None = None):
    """A Stable-Baselines3 SAC model with the run's settings."""
    from stable_baselines3 import SAC

    env = env if env is not None else make_env(cfg)
    return SAC(
        "MlpPolicy", env,
        learning_rate=cfg.learning_rate, buffer_size=cfg.buffer_size,
        learning_starts=cfg.learning_starts, batch_size=cfg.batch_size, tau=cfg.tau,
        gamma=cfg.gamma, train_freq=1, gradient_steps=cfg.gradient_steps, ent_coef=cfg.ent_coef,
        target_update_interval=1, target_entropy="auto",
        policy_kwargs={"net_arch": {"pi": list(cfg.hidden), "qf": list(cfg.hidden)}},
        seed=cfg.seed, device="cpu", verbose=0,
    )


def evaluate_policy_rows(model, env: PlanarQuadrupedEnv, cfg: RunConfig, timesteps: int,
                         wall_time: float, return_rollouts: bool = False):
    """Deterministic evaluation episodes: history rows (and the rollouts if asked)."""
    from quadlab.metrics import rollout_metrics
    from quadlab.rollout import run_episode

    rows, rollouts = [], []
    for k in range(cfg.eval_episodes):
        seed = EVAL_SEED_OFFSET + 1000 * cfg.seed + k
        r, _ = run_episode(model, env, seed=seed)
        m = rollout_metrics(r)
        rows.append({"timesteps": timesteps, "wall_time": wall_time, "episode": k, "eval_seed": seed,
                     **{name: m[name] for name in HISTORY_METRICS}})
        rollouts.append(r)
    return (rows, rollouts) if return_rollouts else rows


# -- checkpoints --------------------------------------------------------------------------


def timestamp() -> str:
    """Local time with its UTC offset, as every manifest, checkpoint and sweep log records it."""
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")


def default_cache_dir() -> Path:
    return Path(os.environ.get("QUADLAB_CACHE", Path.home() / ".cache" / "quadlab"))


class Checkpoints:
    """Model + replay buffer + history so far, saved every so often for one run.

    Each checkpoint is written into its own folder ``step-N``; the file ``latest.json`` (written
    atomically) names the complete one, so a kill while saving leaves the previous checkpoint
    in force. A checkpoint also holds the training environment's state and the random
    generators' states (``resume.json``, ``resume.npz``), taken between two environment
    steps, so that a resumed run continues exactly as the uninterrupted run would have.
    Older checkpoints without them resume from a fresh episode instead.
    """

    def __init__(self, root: Path) -> None:
        self.root = Path(root)

    def latest(self) -> Path | None:
        pointer = self.root / "latest.json"
        if not pointer.exists():
            return None
        folder = self.root / json.loads(pointer.read_text())["folder"]
        return folder if folder.exists() else None

    def save(self, model, history: list[dict], wall_time: float, segments: list[dict] | None = None) -> Path:
        """Write a checkpoint; ``segments`` is the run's training provenance so far (see
        :func:`train_run`), carried over to the manifest of the finished run."""
        steps = int(model.num_timesteps)
        folder = self.root / f"step-{steps}"
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        model.save(folder / "model.zip")
        _save_replay_buffer(model.replay_buffer, folder / "replay.npz")
        _save_resume_state(model, folder)
        pd.DataFrame(history, columns=HISTORY_COLUMNS).to_csv(folder / "history.csv", index=False,
                                                              float_format="%.8g")
        atomic_write_json(folder / "state.json", {"timesteps": steps, "wall_time": wall_time,
                                                  "segments": segments or []})
        previous = self.latest()
        atomic_write_json(self.root / "latest.json", {"folder": folder.name, "timesteps": steps})
        if previous is not None and previous != folder:
            shutil.rmtree(previous, ignore_errors=True)
        return folder

    def load(self, folder: Path, env: PlanarQuadrupedEnv):
        from stable_baselines3 import SAC

        exact = (folder / "resume.json").exists()
        # With the saved state, keep the observation the model was about to act on instead
        # of starting a new episode (SB3 would otherwise reset the environment).
        model = SAC.load(folder / "model.zip", env=env, device="cpu", force_reset=not exact)
        _load_replay_buffer(model.replay_buffer, folder / "replay.npz")
        if exact:
            _load_resume_state(model, folder)
        history = pd.read_csv(folder / "history.csv").to_dict("records")
        state = json.loads((folder / "state.json").read_text())
        # Checkpoints from before segments were recorded: the first segment is unknown.
        segments = state.get("segments") or [{"started": None, "from_steps": 0, "commit": None}]
        return model, history, float(state["wall_time"]), segments

    def write_progress(self, steps: int, wall_time: float) -> None:
        """A small note of how far a running run is (read by ``quadlab status``)."""
        atomic_write_json(self.root / "progress.json", {"timesteps": steps, "wall_time": wall_time,
                                                        "updated": timestamp()})

    def progress(self) -> dict[str, Any] | None:
        path = self.root / "progress.json"
        return json.loads(path.read_text()) if path.exists() else None

    def clear(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)


_BUFFER_FIELDS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def _save_replay_buffer(buffer, path: Path) -> None:
    # Only the filled part: SB3's own pickle would write the whole preallocated 1e6 rows.
    n = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {name: getattr(buffer, name)[:n] for name in _BUFFER_FIELDS}
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, pos=buffer.pos, full=buffer.full, **arrays)
    tmp.replace(path)


def _load_replay_buffer(buffer, path: Path) -> None:
    with np.load(path) as z:
        for name in _BUFFER_FIELDS:
            data = z[name]
            getattr(buffer, name)[: len(data)] = data
        buffer.pos = int(z["pos"])
        buffer.full = bool(z["full"])


def _save_resume_state(model, folder: Path) -> None:
    import torch

    env_state = model.get_env().envs[0].unwrapped.get_state()
    kind, keys, pos, has_gauss, cached = np.random.get_state()
    arrays = {"physics": env_state.pop("physics"), "warnings": env_state.pop("warnings"),
              "delay_line": env_state.pop("delay_line"), "numpy_keys": keys,
              "torch_rng": torch.get_rng_state().numpy()}
    tmp = folder / "resume.tmp.npz"
    np.savez(tmp, **arrays)
    tmp.replace(folder / "resume.npz")
    atomic_write_json(folder / "resume.json", {
        "env": env_state,
        "numpy_global": {"kind": kind, "pos": int(pos), "has_gauss": int(has_gauss), "cached_gaussian": float(cached)},
        "action_space_rng": model.action_space.np_random.bit_generator.state,
    })


def _load_resume_state(model, folder: Path) -> None:
    import torch

    state = json.loads((folder / "resume.json").read_text())
    with np.load(folder / "resume.npz") as z:
        arrays = {name: z[name] for name in z.files}
    env = model.get_env()
    env.reset()  # the Monitor and VecEnv bookkeeping of a started episode; its state is replaced next
    env.envs[0].unwrapped.set_state({**state["env"], "physics": arrays["physics"], "warnings": arrays["warnings"],
                                     "delay_line": arrays["delay_line"]})
    g = state["numpy_global"]
    # SAC.load re-seeded the global generators; put back where training had got to.
    np.random.set_state((g["kind"], arrays["numpy_keys"], g["pos"], g["has_gauss"], g["cached_gaussian"]))
    torch.set_rng_state(torch.from_numpy(arrays["torch_rng"]))
    model.action_space.np_random.bit_generator.state = state["action_space_rng"]


# -- training -----------------------------------------------------------------------------


def _callback(cfg: RunConfig, eval_env, history: list, checkpoints: Checkpoints, clock: dict,
              progress: bool, position: int, segments: list[dict], resumed_at: int | None = None):
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    class EvaluateAndCheckpoint(BaseCallback):
        """Evaluate every ``eval_every`` steps and checkpoint every ``checkpoint_every``."""

        def _on_training_start(self) -> None:
            self.bar = tqdm(total=cfg.total_steps, initial=int(self.model.num_timesteps),
                            desc=cfg.run_id[:40], position=position, leave=False,
                            disable=not progress, mininterval=2.0, unit="step")

        def _on_step(self) -> bool:
            steps = int(self.model.num_timesteps)
            self.bar.update(1)
            if steps % cfg.eval_every == 0:
                rows = evaluate_policy_rows(self.model, eval_env, cfg, steps, clock["elapsed"]())
                history.extend(rows)
                checkpoints.write_progress(steps, clock["elapsed"]())
                self.bar.set_postfix(distance=f"{np.mean([r['distance'] for r in rows]):.1f}")
            return True

        def _on_rollout_start(self) -> None:
            # Between two environment steps (train_freq=1: before each one) the model, its
            # replay buffer, the environment and the random generators agree; in _on_step
            # the step's transition and gradient update are still to come.
            steps = int(self.model.num_timesteps)
            if steps % cfg.checkpoint_every == 0 and 0 < steps < cfg.total_steps and steps != resumed_at:
                checkpoints.save(self.model, history, clock["elapsed"](), segments)

        def _on_training_end(self) -> None:
            self.bar.close()

    return EvaluateAndCheckpoint()


def train_run(cfg: RunConfig, results_dir: str | Path, cache_dir: str | Path | None = None,
              progress: bool = True, position: int = 0) -> dict[str, Any]:
    """Train ``cfg`` (or resume it) and write its result folder ``results_dir/<run_id>``.

    Returns the run's manifest. A run whose folder is already complete and verified is not
    trained again.
    """
    import torch

    from quadlab import results

    results_dir = Path(results_dir)
    final = results_dir / cfg.run_id
    if final.exists():
        return results.verify_run(final)

    checkpoints = Checkpoints(Path(cache_dir or default_cache_dir()) / "checkpoints" / cfg.run_id)
    env, eval_env = make_env(cfg), make_env(cfg)
    latest = checkpoints.latest()
    if latest is not None:
        model, history, wall_before, segments = checkpoints.load(latest, env)
    else:
        model, history, wall_before, segments = make_sac(cfg, env), [], 0.0, []
    start = time.perf_counter()
    clock = {"elapsed": lambda: wall_before + time.perf_counter() - start}
    commit = results.git_commit()  # the code that trains, not whatever is checked out at the end
    # One segment per process that trained the run: when it started, from which step, and
    # with which code, so a run resumed across sessions records every commit it ran under.
    resumed_at = int(model.num_timesteps) if latest is not None else None
    segments = [*segments, {"started": timestamp(),
                            "from_steps": int(model.num_timesteps), "commit": commit}]

    remaining = cfg.total_steps - int(model.num_timesteps)
    if remaining > 0:
        model.learn(total_timesteps=remaining, reset_num_timesteps=latest is None,
                    callback=_callback(cfg, eval_env, history, checkpoints, clock, progress, position,
                                       segments, resumed_at))
    train_wall = clock["elapsed"]()

    _, rollouts = evaluate_policy_rows(model, eval_env, cfg, cfg.total_steps, train_wall, return_rollouts=True)
    manifest = results.write_run(
        final, cfg, model, history, rollouts, commit=commit,
        timings={"started": segments[0]["started"] or segments[-1]["started"],
                 "finished": timestamp(),
                 "train_wall_s": train_wall, "steps_per_s": cfg.total_steps / train_wall if train_wall else None,
                 "torch_threads": torch.get_num_threads(),
                 "resumed_from_steps": [seg["from_steps"] for seg in segments[1:]], "segments": segments},
    )
    checkpoints.clear()
    return manifest
