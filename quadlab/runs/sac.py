"""The paper's learner: Stable-Baselines3's SAC with the run's settings, and the parts of
its state (replay buffer, random generators, environment) an exact checkpoint needs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from quadlab.runs.config import RunConfig, make_env
from quadlab.runs.errors import check_made_by
from quadlab.sim.env import PlanarQuadrupedEnv
from quadlab.util.io import atomic_write_json


def make_sac(cfg: RunConfig, env: PlanarQuadrupedEnv | None = None):
    """A Stable-Baselines3 SAC model with the run's settings."""
    from stable_baselines3 import SAC

    env = env if env is not None else make_env(cfg)
    return SAC(
        "MlpPolicy",
        env,
        learning_rate=cfg.learning_rate,
        buffer_size=cfg.buffer_size,
        learning_starts=cfg.learning_starts,
        batch_size=cfg.batch_size,
        tau=cfg.tau,
        gamma=cfg.gamma,
        train_freq=1,
        gradient_steps=cfg.gradient_steps,
        ent_coef=cfg.ent_coef,
        target_update_interval=1,
        target_entropy="auto",
        policy_kwargs={"net_arch": {"pi": list(cfg.hidden), "qf": list(cfg.hidden)}},
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )


_BUFFER_FIELDS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def save_replay_buffer(buffer, path: Path) -> None:
    # Only the filled part: SB3's own pickle would write the whole preallocated 1e6 rows.
    n = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {name: getattr(buffer, name)[:n] for name in _BUFFER_FIELDS}
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, pos=buffer.pos, full=buffer.full, **arrays)
    tmp.replace(path)


def load_replay_buffer(buffer, path: Path) -> None:
    with np.load(path) as z:
        for name in _BUFFER_FIELDS:
            data = z[name]
            getattr(buffer, name)[: len(data)] = data
        buffer.pos = int(z["pos"])
        buffer.full = bool(z["full"])


def save_resume_state(model, folder: Path) -> None:
    import torch

    env_state = model.get_env().envs[0].unwrapped.get_state()
    kind, keys, pos, has_gauss, cached = np.random.get_state()
    arrays = {
        "physics": env_state.pop("physics"),
        "warnings": env_state.pop("warnings"),
        "delay_line": env_state.pop("delay_line"),
        "numpy_keys": keys,
        "torch_rng": torch.get_rng_state().numpy(),
    }
    tmp = folder / "resume.tmp.npz"
    np.savez(tmp, **arrays)
    tmp.replace(folder / "resume.npz")
    atomic_write_json(
        folder / "resume.json",
        {
            "env": env_state,
            "numpy_global": {
                "kind": kind,
                "pos": int(pos),
                "has_gauss": int(has_gauss),
                "cached_gaussian": float(cached),
            },
            "action_space_rng": model.action_space.np_random.bit_generator.state,
        },
    )


def load_resume_state(model, folder: Path) -> None:
    import torch

    state = json.loads((folder / "resume.json").read_text())
    with np.load(folder / "resume.npz") as z:
        arrays = {name: z[name] for name in z.files}
    env = model.get_env()
    env.reset()  # the Monitor and VecEnv bookkeeping of a started episode; its state is replaced next
    env.envs[0].unwrapped.set_state(
        {
            **state["env"],
            "physics": arrays["physics"],
            "warnings": arrays["warnings"],
            "delay_line": arrays["delay_line"],
        }
    )
    g = state["numpy_global"]
    # SAC.load re-seeded the global generators; put back where training had got to.
    np.random.set_state((g["kind"], arrays["numpy_keys"], g["pos"], g["has_gauss"], g["cached_gaussian"]))
    torch.set_rng_state(torch.from_numpy(arrays["torch_rng"]))
    model.action_space.np_random.bit_generator.state = state["action_space_rng"]


# -- the learner interface (see quadlab.runs.learners) ------------------------------------

#: Files of a SAC run's final policy inside its result folder.
POLICY_FILES = ("policy.pt",)


def make_model(cfg: RunConfig):
    return make_sac(cfg)


def current_policy(model):
    """The policy to evaluate during training: the model itself (it has ``predict``)."""
    return model


def save_policy(model, folder: Path) -> None:
    """The final deterministic policy: SB3's SAC ``Actor`` (``Actor.load`` reads it)."""
    model.actor.save(str(Path(folder) / "policy.pt"))


def load_policy(folder: Path):
    from stable_baselines3.sac.policies import Actor

    check_made_by(folder, "sac")
    return Actor.load(str(Path(folder) / "policy.pt"), device="cpu")


def save_state(model, folder: Path) -> None:
    """The replay buffer and the exact-resume state, beside ``model.zip``."""
    save_replay_buffer(model.replay_buffer, Path(folder) / "replay.npz")
    save_resume_state(model, Path(folder))


def load_model(folder: Path, cfg: RunConfig):
    """A SAC model resumed from a checkpoint folder."""
    from stable_baselines3 import SAC

    folder = Path(folder)
    exact = (folder / "resume.json").exists()
    # With the saved state, keep the observation the model was about to act on instead
    # of starting a new episode (SB3 would otherwise reset the environment).
    model = SAC.load(folder / "model.zip", env=make_env(cfg), device="cpu", force_reset=not exact)
    load_replay_buffer(model.replay_buffer, folder / "replay.npz")
    if exact:
        load_resume_state(model, folder)
    return model
