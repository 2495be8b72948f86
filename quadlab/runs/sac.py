"""The paper's learner: Stable-Baselines3's SAC with the run's settings, and the parts of
its state (weights, optimisers, replay buffer, random generators, environment) an exact
checkpoint needs.

Nothing is stored as a pickle (see :mod:`quadlab.util.safe_files`): a result folder's
``policy.pt`` is the deterministic actor's ``state_dict`` (tensors only, read with
``torch.load(weights_only=True)``), and a checkpoint holds every network's and optimiser's
state the same way (``model.pt``) beside arrays (``replay.npz``, ``resume.npz``) and JSON.
In plain SB3, the actor is built with the run's architecture (its manifest's ``policy``
entry: ``config.hidden``, 256 x 256 for the shipped runs) and given the weights::

    import torch
    from stable_baselines3.sac.policies import SACPolicy
    from quadlab.runs.config import RunConfig, make_env

    cfg = RunConfig.from_dict(manifest["config"])
    env = make_env(cfg)
    actor = SACPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                      net_arch={"pi": list(cfg.hidden), "qf": list(cfg.hidden)}).actor
    actor.load_state_dict(torch.load("policy.pt", weights_only=True))
    action, _ = actor.predict(obs, deterministic=True)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from quadlab.runs.config import RunConfig, make_env
from quadlab.runs.errors import check_made_by, config_of_folder
from quadlab.runs.model_state import counters, load_model_state, save_model_state, set_counters
from quadlab.sim.env import PlanarQuadrupedEnv
from quadlab.util.io import atomic_write_json
from quadlab.util.safe_files import load_npz, read_json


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
        policy_kwargs={"net_arch": _net_arch(cfg)},
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )


def _net_arch(cfg: RunConfig) -> dict[str, list[int]]:
    return {"pi": list(cfg.hidden), "qf": list(cfg.hidden)}


_BUFFER_FIELDS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
#: The model's observation bookkeeping between two steps (SB3's own save pickled it).
_LAST = ("last_obs", "last_original_obs", "last_episode_starts")


def save_replay_buffer(buffer, path: Path) -> None:
    # Only the filled part: SB3's own pickle would write the whole preallocated 1e6 rows.
    n = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {name: getattr(buffer, name)[:n] for name in _BUFFER_FIELDS}
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, pos=buffer.pos, full=buffer.full, **arrays)
    tmp.replace(path)


def load_replay_buffer(buffer, path: Path) -> None:
    z = load_npz(path)
    pos, full = int(z["pos"]), bool(z["full"])
    n = buffer.buffer_size if full else pos
    for name in _BUFFER_FIELDS:
        data, target = z[name], getattr(buffer, name)
        if data.shape != (n, *target.shape[1:]):
            raise ValueError(f"{path.name}: {name} has shape {data.shape}, the buffer needs {(n, *target.shape[1:])}")
        target[:n] = data
    buffer.pos, buffer.full = pos, full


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
    # The observation SB3 is about to act on, and its bookkeeping (what its own save pickled).
    for name in _LAST:
        if getattr(model, f"_{name}") is not None:
            arrays[name] = getattr(model, f"_{name}")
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
            "counters": counters(model),
        },
    )


def load_resume_state(model, folder: Path) -> None:
    import torch

    state = read_json(folder / "resume.json")
    arrays = load_npz(folder / "resume.npz")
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
    if "last_obs" not in arrays:
        raise ValueError("resume.npz has no last_obs: the observation to act on next")
    for name in _LAST:
        setattr(model, f"_{name}", arrays.get(name))
    set_counters(model, state["counters"])
    g = state["numpy_global"]
    # Building the model re-seeded the global generators; put back where training had got to.
    np.random.set_state((g["kind"], arrays["numpy_keys"], g["pos"], g["has_gauss"], g["cached_gaussian"]))
    torch.set_rng_state(torch.from_numpy(arrays["torch_rng"]))
    model.action_space.np_random.bit_generator.state = state["action_space_rng"]


# -- the learner interface (see quadlab.runs.learners) ------------------------------------

#: Files of a SAC run's final policy inside its result folder.
POLICY_FILES = ("policy.pt",)
#: Files of a SAC checkpoint besides its history and its ``state.json``.
CHECKPOINT_FILES = ("model.pt", "replay.npz", "resume.json", "resume.npz")


def make_model(cfg: RunConfig):
    return make_sac(cfg)


def current_policy(model):
    """The policy to evaluate during training: the model itself (it has ``predict``)."""
    return model


def build_policy(cfg: RunConfig):
    """A new SB3 SAC ``Actor`` of the run's architecture (the weights to be loaded into it),
    built without drawing from torch's global generator."""
    import torch
    from stable_baselines3.sac.policies import SACPolicy

    env = make_env(cfg)
    action_space = env.action_space
    assert isinstance(action_space, gym.spaces.Box)  # SAC's actions are continuous
    with torch.random.fork_rng(devices=[]):
        policy = SACPolicy(env.observation_space, action_space, lambda _: cfg.learning_rate, net_arch=_net_arch(cfg))
    env.close()
    return policy.actor


def policy_spec(cfg: RunConfig) -> dict[str, Any]:
    """How ``policy.pt`` is read back, as the manifest records it (for plain SB3 users)."""
    return {
        "file": "policy.pt",
        "holds": "state_dict of the actor of stable_baselines3.sac.policies.SACPolicy",
        "read_with": "torch.load(path, weights_only=True)",
        "net_arch": _net_arch(cfg),
    }


def save_policy(model, folder: Path) -> None:
    """The final deterministic policy: the weights of SB3's SAC ``Actor``, tensors only."""
    from quadlab.util.safe_files import save_tensors

    save_tensors({k: v.detach().clone() for k, v in model.actor.state_dict().items()}, Path(folder) / "policy.pt")


def load_policy(folder: Path, cfg: RunConfig | None = None):
    """The final policy of a SAC result folder: an SB3 SAC ``Actor`` (it has ``predict``)."""
    from quadlab.runs.model_state import load_state_dict_into

    folder = Path(folder)
    check_made_by(folder, "sac")
    cfg = cfg if cfg is not None else config_of_folder(folder)
    actor = build_policy(cfg)
    load_state_dict_into(actor, folder / "policy.pt", folder.name)
    return actor


def save_state(model, folder: Path) -> None:
    """Weights and optimisers, the replay buffer and the exact-resume state."""
    folder = Path(folder)
    save_model_state(model, folder / "model.pt")
    save_replay_buffer(model.replay_buffer, folder / "replay.npz")
    save_resume_state(model, folder)


def load_model(folder: Path, cfg: RunConfig):
    """A SAC model resumed from a checkpoint folder written with :func:`save_state`."""
    folder = Path(folder)
    model = make_sac(cfg)
    load_model_state(model, folder / "model.pt")
    load_replay_buffer(model.replay_buffer, folder / "replay.npz")
    load_resume_state(model, folder)
    return model
