"""The fast learner: Stable-Baselines3's PPO over many environments in one process.

On-policy learning over many copies of the environment is how locomotion is trained fast
(legged_gym, MuJoCo Playground, Brax): each update uses ``ppo_n_envs x ppo_n_steps`` fresh
transitions, and no replay buffer has to be kept. Two things SAC does not need make PPO work
here: the observations are normalised by running statistics (``VecNormalize``), and so are
the rewards (scaled by the running spread of the discounted return).

**The settings** (the ``ppo_*`` fields of :class:`~quadlab.runs.config.RunConfig`, and its
``learning_rate`` 3e-4 and ``gamma`` 0.99): 16 environments x 256 steps per rollout,
minibatches of 512, 10 epochs, GAE lambda 0.95, clip 0.2, no entropy bonus, initial log-std
-1, 128 x 128 networks, 2M steps. They were chosen by measurement on the 2-core machine
(experiment ``ppo-tune``, seed 0, and ``scripts/grids/ppo-variants.yaml``; table:
``python scripts/learner_table.py``), one setting for every condition:

- with it, the final distance (last 10 evaluations) is within 5 % of SAC's shipped finals or
  better at speed 3 for all three maps (gallop 144.6 m vs 142.8, trot 146.7 vs 151.6, none
  138.7 vs 144.8) and for the trot at speed 5 (195.5 vs 186.3); the gallop at speed 5 falls
  short (154.6 vs 191.0 m). The return is better than SAC's for the trot (-596 vs -732 at
  speed 3, -1800 vs -2000 at 5) and worse for the gallop and no map (-692 vs -543, -883 vs
  -537, -2624 vs -1861 at speed 5): PPO settles on gaits that spend more on the motors;
- a learning rate of 1e-3 learnt the energy faster but was unstable (the gallop fell from
  147 to 108 m late in training; final -1202), so 3e-4 stays;
- twice the budget (4M steps) did not close the gap in return (gallop -782, no map -820;
  the first 2M steps are bit-identical to the 2M run), so 2M stays: it is the run that
  finishes in 8-9 minutes alone on a core of the 2-core machine (README, Benchmarks).

The observation statistics are part of the policy: a PPO result folder holds them beside the
network (``normalization.npz``: ``mean``, ``var``, ``count``, ``clip_obs``, ``epsilon``), and
:class:`NormalizedPolicy` applies them wherever the policy is evaluated, rendered or loaded.
Nothing is stored as a pickle (see :mod:`quadlab.util.safe_files`): ``policy.pt`` is the
``ActorCriticPolicy``'s ``state_dict`` (tensors only, read with ``torch.load(weights_only=True)``),
and a checkpoint holds the weights, the optimiser and the ``VecNormalize`` statistics as
tensors, arrays and JSON. In plain SB3, the policy is built with the run's architecture (its
manifest's ``policy`` entry: ``config.ppo_hidden`` and ``config.ppo_log_std_init``) and given
the weights; the observation is normalised as ``VecNormalize`` does::

    import numpy as np, torch
    from stable_baselines3.common.policies import ActorCriticPolicy
    from quadlab.runs.config import RunConfig, make_env

    cfg = RunConfig.from_dict(manifest["config"])
    env = make_env(cfg)
    policy = ActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                               net_arch={"pi": list(cfg.ppo_hidden), "vf": list(cfg.ppo_hidden)},
                               log_std_init=cfg.ppo_log_std_init)
    policy.load_state_dict(torch.load("policy.pt", weights_only=True))
    z = np.load("normalization.npz")
    obs_n = np.clip((obs - z["mean"]) / np.sqrt(z["var"] + z["epsilon"]), -z["clip_obs"], z["clip_obs"])
    action, _ = policy.predict(obs_n.astype(np.float32), deterministic=True)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from quadlab.runs.config import RunConfig, make_env
from quadlab.runs.errors import ResultMismatch, check_made_by, config_of_folder
from quadlab.runs.model_state import counters, load_model_state, save_model_state, set_counters
from quadlab.util.io import atomic_write_json
from quadlab.util.safe_files import UnsafeFile, load_npz, read_json

#: Files of a PPO run's final policy inside its result folder.
POLICY_FILES = ("policy.pt", "normalization.npz")
#: Files of a PPO checkpoint besides its history and its ``state.json``.
CHECKPOINT_FILES = ("model.pt", "resume.json", "resume.npz")


def _plain_gaussian(policy: Any) -> bool:
    """Whether ``policy``'s deterministic action is its Gaussian's mean, unsquashed (what
    :meth:`NormalizedPolicy._mean_action` computes)."""
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy

    return (
        isinstance(policy, ActorCriticPolicy)
        and isinstance(policy.action_dist, DiagGaussianDistribution)
        and not policy.squash_output
    )


class NormalizedPolicy:
    """A policy network with the observation normalisation it was trained with.

    ``predict(obs, deterministic=True)`` normalises ``obs`` (clip((obs - mean) / sqrt(var +
    epsilon), -clip_obs, clip_obs)), then asks the network, as SB3's ``VecNormalize`` does.
    """

    def __init__(self, policy: Any, mean: np.ndarray, var: np.ndarray, clip_obs: float, epsilon: float) -> None:
        self.policy = policy
        self.mean = np.asarray(mean, dtype=np.float64)
        self.var = np.asarray(var, dtype=np.float64)
        self.clip_obs = float(clip_obs)
        self.epsilon = float(epsilon)
        self._scale = np.sqrt(self.var + self.epsilon)
        # Decided once, not at every step: the actor as a list of torch calls, or None.
        self._actor = _actor_layers(policy) if _plain_gaussian(policy) else None

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        z = (np.asarray(obs, dtype=np.float64) - self.mean) / self._scale
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        z = self.normalize(obs)
        if deterministic and self._actor is not None:
            return self._mean_action(z, self._actor), None
        action, _ = self.policy.predict(z, deterministic=deterministic)
        return action, None

    def _mean_action(self, z: np.ndarray, actor: list[Any]) -> np.ndarray:
        """The deterministic action, computed as SB3's ``predict`` computes it, without its
        per-call overhead (switching every module to eval mode, building the distribution,
        going through each module's ``__call__``): an evaluation episode took 0.42 s, most of
        it there. The same kernels (``linear``, ``tanh``) on the same shapes, so the same
        bits; ``tests/test_ppo.py`` compares the two."""
        import torch

        p = self.policy
        with torch.inference_mode():
            x = torch.as_tensor(z).reshape((-1, *p.observation_space.shape)).flatten(1).float()
            for layer in actor:
                x = layer(x)
        action = np.clip(x.numpy().reshape((-1, *p.action_space.shape)), p.action_space.low, p.action_space.high)
        return action.squeeze(axis=0) if z.ndim == 1 else action


def _actor_layers(policy: Any) -> list[Any] | None:
    """The deterministic actor of an SB3 ``MlpPolicy`` (flatten, linear/tanh/ReLU layers,
    then the action mean's linear layer) as plain torch calls, or None if it is anything
    else (then ``predict`` goes through SB3). The calls hold the live parameters, so they
    follow training."""
    import functools

    import torch
    from stable_baselines3.common.torch_layers import FlattenExtractor

    if not isinstance(policy.pi_features_extractor, FlattenExtractor):
        return None
    if len(policy.observation_space.shape) != 1:
        return None
    modules = [*policy.mlp_extractor.policy_net, policy.action_net]
    layers: list[Any] = []
    for m in modules:
        if isinstance(m, torch.nn.Linear):
            layers.append(functools.partial(torch.nn.functional.linear, weight=m.weight, bias=m.bias))
        elif isinstance(m, torch.nn.Tanh):
            layers.append(torch.tanh)
        elif isinstance(m, torch.nn.ReLU):
            layers.append(torch.relu)
        else:
            return None
    return layers


def training_env(cfg: RunConfig) -> gym.Env:
    """One of PPO's training copies of the run's environment: it returns a lean ``info``.

    The environment's ``info`` carries seven arrays of measurements that the learner never
    reads, and SB3's ``DummyVecEnv`` deep-copies every info dict at every step: building and
    copying them took 13 % of a PPO run's wall time (3.29k steps/s with them, 3.77k without,
    same weights; measured with ``cProfile`` on the 2-core machine). So the copies skip the
    measurements (``measurements``) and the physics-rate contacts (``substep_contacts``,
    another 7 %); evaluations and rollouts use the full environment.
    """
    env = make_env(cfg)
    env.measurements = False  # info is {"unstable": ...}: all PPO reads (through the Monitor)
    env.substep_contacts = False
    return env


def _lean_dummy_vec_env():
    from stable_baselines3.common.vec_env import DummyVecEnv

    class LeanDummyVecEnv(DummyVecEnv):
        """``DummyVecEnv`` returning a shallow copy of its info list instead of a deep copy.

        Safe because every environment returns a fresh info dict at every step (SB3 adds
        its own keys to that fresh dict), so nothing a caller keeps is overwritten later;
        the deep copy was 5 % of a PPO run's wall time.
        """

        def step_wait(self):
            # The same loop as DummyVecEnv.step_wait (stable-baselines3 2.x), minus deepcopy.
            for i, env in enumerate(self.envs):
                obs, self.buf_rews[i], terminated, truncated, self.buf_infos[i] = env.step(self.actions[i])
                self.buf_dones[i] = terminated or truncated
                self.buf_infos[i]["TimeLimit.truncated"] = truncated and not terminated
                if self.buf_dones[i]:
                    self.buf_infos[i]["terminal_observation"] = obs
                    obs, self.reset_infos[i] = env.reset()
                self._save_obs(i, obs)
            return self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones), list(self.buf_infos)

    return LeanDummyVecEnv


def make_vec_env(cfg: RunConfig):
    """``ppo_n_envs`` copies of the run's environment in one process, normalised."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import VecNormalize

    venv = _lean_dummy_vec_env()([lambda: Monitor(training_env(cfg)) for _ in range(cfg.ppo_n_envs)])
    return VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=10.0, gamma=cfg.gamma)


def make_ppo(cfg: RunConfig, venv: Any = None):
    """An SB3 PPO model with the run's settings, on ``ppo_n_envs`` normalised environments."""
    from stable_baselines3 import PPO

    venv = venv if venv is not None else make_vec_env(cfg)
    return PPO(
        "MlpPolicy",
        venv,
        learning_rate=cfg.learning_rate,
        n_steps=cfg.ppo_n_steps,
        batch_size=cfg.ppo_batch_size,
        n_epochs=cfg.ppo_epochs,
        gamma=cfg.gamma,
        gae_lambda=cfg.ppo_gae_lambda,
        clip_range=cfg.ppo_clip_range,
        ent_coef=cfg.ppo_ent_coef,
        vf_coef=0.5,
        max_grad_norm=0.5,
        policy_kwargs={
            "net_arch": {"pi": list(cfg.ppo_hidden), "vf": list(cfg.ppo_hidden)},
            "log_std_init": cfg.ppo_log_std_init,
        },
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )


def current_policy(model: Any) -> NormalizedPolicy:
    """The model's policy with the current normalisation (a view: it follows training)."""
    venv = model.get_env()
    return NormalizedPolicy(model.policy, venv.obs_rms.mean, venv.obs_rms.var, venv.clip_obs, venv.epsilon)


# -- result folders -----------------------------------------------------------------------


def _net_arch(cfg: RunConfig) -> dict[str, list[int]]:
    return {"pi": list(cfg.ppo_hidden), "vf": list(cfg.ppo_hidden)}


def build_policy(cfg: RunConfig):
    """A new SB3 ``ActorCriticPolicy`` of the run's architecture (the weights to be loaded
    into it), built without drawing from torch's global generator."""
    import torch
    from stable_baselines3.common.policies import ActorCriticPolicy

    env = make_env(cfg)
    with torch.random.fork_rng(devices=[]):
        policy = ActorCriticPolicy(
            env.observation_space,
            env.action_space,
            lambda _: cfg.learning_rate,
            net_arch=_net_arch(cfg),
            log_std_init=cfg.ppo_log_std_init,
        )
    env.close()
    return policy


def policy_spec(cfg: RunConfig) -> dict[str, Any]:
    """How ``policy.pt`` and ``normalization.npz`` are read back, as the manifest records it."""
    return {
        "file": "policy.pt",
        "holds": "state_dict of stable_baselines3.common.policies.ActorCriticPolicy",
        "read_with": "torch.load(path, weights_only=True)",
        "net_arch": _net_arch(cfg),
        "log_std_init": cfg.ppo_log_std_init,
        "normalization": "normalization.npz: clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)",
    }


def save_policy(model: Any, folder: Path) -> None:
    """Write the final policy (``POLICY_FILES``) into a result folder being assembled."""
    from quadlab.util.safe_files import save_tensors

    folder = Path(folder)
    venv = model.get_env()
    save_tensors({k: v.detach().clone() for k, v in model.policy.state_dict().items()}, folder / "policy.pt")
    rms = venv.obs_rms
    np.savez(
        folder / "normalization.npz",
        mean=rms.mean,
        var=rms.var,
        count=np.float64(rms.count),
        clip_obs=np.float64(venv.clip_obs),
        epsilon=np.float64(venv.epsilon),
    )


def load_normalization(path: Path, obs_dim: int) -> dict[str, Any]:
    """``normalization.npz``'s statistics, checked: finite, the observation's size, a positive
    spread. Raises :class:`~quadlab.util.safe_files.UnsafeFile` (one line)."""
    z = load_npz(path)
    missing = sorted({"mean", "var", "clip_obs", "epsilon"} - set(z))
    if missing:
        raise UnsafeFile(f"{path.name} has no {', '.join(missing)}")
    mean, var = np.asarray(z["mean"], dtype=np.float64), np.asarray(z["var"], dtype=np.float64)
    clip_obs, epsilon = (np.asarray(z[k], dtype=np.float64) for k in ("clip_obs", "epsilon"))
    if mean.shape != (obs_dim,) or var.shape != (obs_dim,) or clip_obs.shape != () or epsilon.shape != ():
        raise UnsafeFile(f"{path.name}: mean and var must have shape ({obs_dim},), clip_obs and epsilon be scalars")
    if not (np.isfinite(mean).all() and np.isfinite(var).all() and (var >= 0).all()):
        raise UnsafeFile(f"{path.name}: mean and var must be finite and var >= 0")
    if not (np.isfinite(clip_obs) and clip_obs > 0 and np.isfinite(epsilon) and epsilon > 0):
        raise UnsafeFile(f"{path.name}: clip_obs and epsilon must be finite and > 0")
    return {"mean": mean, "var": var, "clip_obs": float(clip_obs), "epsilon": float(epsilon)}


def load_policy(folder: Path, cfg: RunConfig | None = None) -> NormalizedPolicy:
    """The final policy of a PPO result folder, with its observation normalisation."""
    from quadlab.runs.model_state import load_state_dict_into

    folder = Path(folder)
    check_made_by(folder, "ppo")
    cfg = cfg if cfg is not None else config_of_folder(folder)
    policy = build_policy(cfg)
    load_state_dict_into(policy, folder / "policy.pt", folder.name)
    try:
        norm = load_normalization(folder / "normalization.npz", policy.observation_space.shape[0])
    except UnsafeFile as err:
        raise ResultMismatch(f"{folder.name}: {err}") from None
    return NormalizedPolicy(policy, norm["mean"], norm["var"], norm["clip_obs"], norm["epsilon"])


# -- exact checkpoints --------------------------------------------------------------------

#: The ``VecNormalize`` statistics a checkpoint keeps (its settings come from the configuration).
_RMS = ("obs_rms", "ret_rms")


def save_state(model: Any, folder: Path) -> None:
    """Everything a resumed run needs to go on exactly: the weights and the optimiser
    (``model.pt``), the normalisation statistics and discounted returns, every environment's
    state, the last observations and episode starts, and the random generators. Taken at the
    start of a rollout, when the rollout buffer is empty."""
    import torch

    folder = Path(folder)
    save_model_state(model, folder / "model.pt")
    venv = model.get_env()
    envs = [e.unwrapped.get_state() for e in venv.venv.envs]
    kind, keys, pos, has_gauss, cached = np.random.get_state()
    arrays: dict[str, Any] = {
        "returns": venv.returns,
        "last_obs": model._last_obs,
        "last_episode_starts": model._last_episode_starts,
        "numpy_keys": keys,
        "torch_rng": torch.get_rng_state().numpy(),
    }
    for name in _RMS:
        rms = getattr(venv, name)
        arrays.update({f"{name}_mean": rms.mean, f"{name}_var": rms.var, f"{name}_count": np.float64(rms.count)})
    for i, state in enumerate(envs):
        for name in ("physics", "warnings", "delay_line"):
            arrays[f"env{i}_{name}"] = state.pop(name)
    tmp = folder / "resume.tmp.npz"
    np.savez(tmp, **arrays)
    tmp.replace(folder / "resume.npz")
    atomic_write_json(
        folder / "resume.json",
        {
            "envs": envs,
            "monitor": [_monitor_state(e) for e in venv.venv.envs],
            "numpy_global": {
                "kind": kind,
                "pos": int(pos),
                "has_gauss": int(has_gauss),
                "cached_gaussian": float(cached),
            },
            "counters": counters(model),
        },
    )


def load_model(folder: Path, cfg: RunConfig):
    """A PPO model resumed from a checkpoint folder written with :func:`save_state`."""
    import torch

    folder = Path(folder)
    venv = make_vec_env(cfg)
    model = make_ppo(cfg, venv)
    load_model_state(model, folder / "model.pt")
    state = read_json(folder / "resume.json")
    arrays = load_npz(folder / "resume.npz")
    for name in _RMS:
        rms = getattr(venv, name)
        mean, var = arrays[f"{name}_mean"], arrays[f"{name}_var"]
        if mean.shape != rms.mean.shape or var.shape != rms.var.shape:
            raise ValueError(f"resume.npz: {name} has shape {mean.shape}, this run needs {rms.mean.shape}")
        rms.mean, rms.var, rms.count = mean, var, float(arrays[f"{name}_count"])
    if len(state["envs"]) != len(venv.venv.envs) or len(state["monitor"]) != len(venv.venv.envs):
        raise ValueError(f"resume.json holds {len(state['envs'])} environments, this run has {len(venv.venv.envs)}")
    venv.returns = arrays["returns"]
    for i, (env, env_state, monitor) in enumerate(zip(venv.venv.envs, state["envs"], state["monitor"])):
        env.unwrapped.set_state(
            {**env_state, **{k: arrays[f"env{i}_{k}"] for k in ("physics", "warnings", "delay_line")}}
        )
        _set_monitor_state(env, monitor)
    model._last_obs = arrays["last_obs"]
    model._last_episode_starts = arrays["last_episode_starts"]
    set_counters(model, state["counters"])
    g = state["numpy_global"]
    # Building the model re-seeded the global generators; put back where training had got to.
    np.random.set_state((g["kind"], arrays["numpy_keys"], g["pos"], g["has_gauss"], g["cached_gaussian"]))
    torch.set_rng_state(torch.from_numpy(arrays["torch_rng"]))
    return model


def _monitor_state(env: Any) -> dict[str, Any]:
    # The Monitor's running episode (its reward sum feeds SB3's episode statistics only).
    return {"rewards": [float(r) for r in env.rewards], "needs_reset": bool(env.needs_reset)}


def _set_monitor_state(env: Any, state: dict[str, Any]) -> None:
    env.rewards = list(state["rewards"])
    env.needs_reset = bool(state["needs_reset"])


def make_model(cfg: RunConfig):
    return make_ppo(cfg)
