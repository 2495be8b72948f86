"""Soft Actor-Critic from scratch, in plain torch, in one file to read from top to bottom.

This is the algorithm of chapter 4 written out, not the library's learner: every run in the
book trains with Stable-Baselines3's SAC (:mod:`quadlab.runs.sac`), which is tested,
checkpointed and resumable. This file is for reading, and for changing to see what happens.
Its defaults are the paper's settings, those of :class:`~quadlab.runs.config.RunConfig`
(:meth:`Args.from_config` copies them from any run configuration).

**The algorithm in words.** The robot acts; every transition ``(s, a, r, s', terminated)``
goes into a *replay buffer*, and learning uses random batches from it, so the same
experience serves many updates and the data need not come from the current policy
(off-policy learning). The first ``learning_starts`` actions are uniformly random, to fill
the buffer. After that, each environment step is followed by ``gradient_steps`` updates of
four things:

1. **Two critics** ``Q1, Q2`` (networks of ``(s, a)``) are regressed onto one target,
   ``y = r + gamma * (1 - terminated) * (min_j Qbar_j(s', a') - alpha * log pi(a' | s'))``
   with ``a'`` drawn from the current policy at ``s'``. ``Qbar_j`` are the *target
   networks*, slowly trailing copies of the critics; the smaller of two estimates counters
   the critics' tendency to overestimate. An episode that ends because time is up is not
   ``terminated``: its value after the last step is still estimated, not set to zero.
2. **The actor** is a Gaussian over unbounded actions ``u = mu(s) + sigma(s) * eps``, squashed
   into ``[-1, 1]`` by ``a = tanh(u)``. It is trained to minimise
   ``alpha * log pi(a | s) - min_j Q_j(s, a)``, with the gradient flowing through the
   sampled action (the reparameterisation trick).
3. **The temperature** ``alpha``, the price of randomness, is tuned to keep the policy's
   entropy near a target (minus the number of action dimensions): it falls while the policy
   is more random than the target and rises while it is less. As in Stable-Baselines3 the
   optimiser works on ``log alpha``.
4. **The target networks** move a fraction ``tau`` of the way towards the critics.

Every ``eval_every`` steps (and once before learning) the deterministic policy
``tanh(mu(s))`` runs ``eval_episodes`` episodes on a separate environment, with the seeds
the library's runs use (:func:`~quadlab.runs.config.eval_seed`), and :func:`train`
returns one row per evaluation episode, in the columns of a run's history
(:data:`~quadlab.runs.config.HISTORY_COLUMNS`) plus the mean losses, temperature and
entropy since the previous evaluation. Everything random is drawn from generators seeded by
``seed``, so a run repeats exactly on the same machine and package versions (with the
same number of torch threads, ``threads``).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import torch
from torch import nn
from torch.nn import functional as F

from quadlab.measure.metrics import rollout_metrics
from quadlab.measure.rollout import run_episode
from quadlab.runs.config import HISTORY_COLUMNS, HISTORY_METRICS, RunConfig, eval_seed, make_env
from quadlab.util.validate import finite_number, integer

#: The extra history columns: means over the gradient steps since the previous evaluation.
LOSS_COLUMNS = ("critic_loss", "actor_loss", "alpha", "entropy")
LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0  # the actor's log standard deviation is clipped (as SB3)


@dataclass(frozen=True)
class Args:
    """The learner's settings; defaults are the paper's (:class:`~quadlab.runs.config.RunConfig`)."""

    seed: int = 0  #: seeds the networks, the sampling, the exploration and the environment
    total_steps: int = 400_000  #: environment steps of training
    learning_starts: int = 1000  #: uniformly random steps before the first update
    buffer_size: int = 1_000_000  #: transitions kept (the oldest are overwritten)
    batch_size: int = 256  #: transitions per gradient step
    gradient_steps: int = 1  #: gradient steps after each environment step
    learning_rate: float = 3e-4  #: Adam's step size for the actor, the critics and log alpha (0: a control)
    gamma: float = 0.99  #: discount factor
    tau: float = 0.005  #: how far the target networks move towards the critics per update
    hidden: tuple[int, ...] = (256, 256)  #: hidden layer widths of the actor and of each critic
    alpha: float = 1.0  #: initial temperature (Stable-Baselines3's "auto" starts at 1)
    autotune: bool = True  #: tune alpha towards the target entropy; False: keep it fixed
    eval_every: int = 1000  #: steps between evaluations
    eval_episodes: int = 3  #: deterministic episodes per evaluation
    threads: int = 1  #: torch threads while training (one per process, as the sweep runs)

    def __post_init__(self) -> None:
        for name in ("total_steps", "buffer_size", "batch_size", "gradient_steps", "eval_every", "eval_episodes"):
            integer(name, getattr(self, name))
        integer("threads", self.threads)
        integer("seed", self.seed, minimum=0)
        integer("learning_starts", self.learning_starts, minimum=0)
        finite_number("learning_rate", self.learning_rate, minimum=0)
        finite_number("gamma", self.gamma, above=0, maximum=1)
        finite_number("tau", self.tau, above=0, maximum=1)
        finite_number("alpha", self.alpha, above=0)
        if not isinstance(self.hidden, tuple) or not self.hidden:
            raise ValueError(f"hidden must be a non-empty tuple of positive integers, got {self.hidden!r}")
        for width in self.hidden:
            integer("hidden", width)
        if not isinstance(self.autotune, bool):
            raise ValueError(f"autotune must be True or False, got {self.autotune!r}")
        if self.buffer_size < self.batch_size:
            raise ValueError(f"buffer_size must be at least batch_size ({self.batch_size}), got {self.buffer_size}")
        if self.eval_every > self.total_steps:
            raise ValueError(f"eval_every must be at most total_steps ({self.total_steps}), got {self.eval_every}")

    @classmethod
    def from_config(cls, cfg: RunConfig, **overrides: Any) -> Args:
        """The settings of a library run (``cfg``'s SAC fields), then ``overrides``."""
        settings = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cls) if hasattr(cfg, f.name)}
        if isinstance(cfg.ent_coef, str):  # "auto" (tuned, from 1) or "auto_<start>" (tuned, from start)
            settings |= {"alpha": float(cfg.ent_coef.removeprefix("auto").removeprefix("_") or 1), "autotune": True}
        else:  # a fixed temperature
            settings |= {"alpha": float(cfg.ent_coef), "autotune": False}
        return cls(**(settings | overrides))


# -- the replay buffer ---------------------------------------------------------------------


class ReplayBuffer:
    """A ring of the last ``size`` transitions, sampled uniformly."""

    def __init__(self, size: int, obs_dim: int, act_dim: int, rng: np.random.Generator) -> None:
        self.obs = np.zeros((size, obs_dim), np.float32)
        self.next_obs = np.zeros((size, obs_dim), np.float32)
        self.actions = np.zeros((size, act_dim), np.float32)
        self.rewards = np.zeros(size, np.float32)
        self.terminated = np.zeros(size, np.float32)
        self.size, self.count, self.rng = size, 0, rng

    def add(self, obs, action, reward, next_obs, terminated) -> None:
        i = self.count % self.size
        self.obs[i], self.actions[i], self.rewards[i] = obs, action, reward
        self.next_obs[i], self.terminated[i] = next_obs, terminated
        self.count += 1

    def sample(self, n: int) -> tuple[torch.Tensor, ...]:
        i = self.rng.integers(0, min(self.count, self.size), size=n)
        arrays = (self.obs[i], self.actions[i], self.rewards[i], self.next_obs[i], self.terminated[i])
        return tuple(torch.as_tensor(a) for a in arrays)


# -- the networks --------------------------------------------------------------------------


def mlp(inputs: int, hidden: tuple[int, ...], outputs: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(inputs, width), nn.ReLU()]
        inputs = width
    return nn.Sequential(*layers, nn.Linear(inputs, outputs))


class Actor(nn.Module):
    """The squashed Gaussian policy: a mean and a log standard deviation per action dimension."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.trunk = mlp(obs_dim, hidden[:-1], hidden[-1])
        self.mean = nn.Linear(hidden[-1], act_dim)
        self.log_std = nn.Linear(hidden[-1], act_dim)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """A sampled action in [-1, 1] and its log-probability (the reparameterisation trick)."""
        features = F.relu(self.trunk(obs))
        mean, log_std = self.mean(features), self.log_std(features).clamp(LOG_STD_MIN, LOG_STD_MAX)
        eps = torch.randn_like(mean)
        u = mean + log_std.exp() * eps  # the unsquashed action, a Gaussian sample
        log_prob = (-0.5 * eps**2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)  # its Gaussian density
        # tanh changes the density by 1 / tanh'(u) = 1 / (1 - tanh(u)^2), per dimension;
        # log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)), which does not overflow.
        log_prob -= (2 * (math.log(2) - u - F.softplus(-2 * u))).sum(-1)
        return torch.tanh(u), log_prob

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic action ``tanh(mu(s))``, used for evaluation."""
        with torch.no_grad():
            features = F.relu(self.trunk(torch.as_tensor(obs, dtype=torch.float32)))
            return torch.tanh(self.mean(features)).numpy()


def q_network(obs_dim: int, act_dim: int, hidden: tuple[int, ...]) -> nn.Sequential:
    """A critic: the observation and the action in, one soft Q-value out."""
    return mlp(obs_dim + act_dim, hidden, 1)


# -- training ------------------------------------------------------------------------------


def evaluate(actor: Actor, env, args: Args, timesteps: int, wall_time: float) -> list[dict[str, Any]]:
    """History rows of ``eval_episodes`` deterministic episodes (the library's seeds)."""
    rows = []
    for k in range(args.eval_episodes):
        seed = eval_seed(args.seed, k)
        metrics = rollout_metrics(run_episode(actor.act, env, seed=seed)[0])
        rows.append({"timesteps": timesteps, "wall_time": wall_time, "episode": k, "eval_seed": seed}
                    | {name: metrics[name] for name in HISTORY_METRICS})  # fmt: skip
    return rows


def train(args: Args, config: RunConfig | None = None, env=None, eval_env=None, return_actor: bool = False):
    """Train SAC for ``args.total_steps`` steps and return its evaluation history (a DataFrame;
    with ``return_actor``, also the trained :class:`Actor`). The environments are made from
    ``config`` (default ``RunConfig()``: no gait map, target speed 3) unless they are given."""
    config = RunConfig() if config is None else config
    env = make_env(config) if env is None else env
    eval_env = make_env(config) if eval_env is None else eval_env
    threads = torch.get_num_threads()
    torch.set_num_threads(args.threads)
    try:
        with torch.random.fork_rng(devices=[]):  # seed torch here without changing its global state
            torch.manual_seed(args.seed)
            return _train(args, env, eval_env, return_actor)
    finally:
        torch.set_num_threads(threads)


def _train(args: Args, env, eval_env, return_actor: bool):
    rng = np.random.default_rng(args.seed)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    actor = Actor(obs_dim, act_dim, args.hidden)
    critics = nn.ModuleList([q_network(obs_dim, act_dim, args.hidden) for _ in range(2)])
    targets = copy.deepcopy(critics).requires_grad_(False)
    log_alpha = torch.tensor(math.log(args.alpha), requires_grad=args.autotune)
    target_entropy = -float(act_dim)
    actor_opt = torch.optim.Adam(actor.parameters(), lr=args.learning_rate)
    critic_opt = torch.optim.Adam(critics.parameters(), lr=args.learning_rate)
    alpha_opt = torch.optim.Adam([log_alpha], lr=args.learning_rate)
    buffer = ReplayBuffer(args.buffer_size, obs_dim, act_dim, rng)

    start = time.perf_counter()
    history = evaluate(actor, eval_env, args, 0, 0.0)
    losses: list[tuple[float, ...]] = []
    obs, _ = env.reset(seed=args.seed)
    for step in range(1, args.total_steps + 1):
        # 1. Act: at random while the buffer fills, then by sampling the policy.
        if step <= args.learning_starts:
            action = rng.uniform(-1.0, 1.0, act_dim)
        else:
            with torch.no_grad():
                action = actor(torch.as_tensor(obs, dtype=torch.float32))[0].numpy()
        next_obs, reward, terminated, truncated, _ = env.step(action)
        buffer.add(obs, action, reward, next_obs, terminated)  # a timeout is not an end
        obs = env.reset()[0] if terminated or truncated else next_obs

        # 2. Learn from random batches of the buffer.
        for _ in range(args.gradient_steps if step > args.learning_starts else 0):
            s, a, r, s2, done = buffer.sample(args.batch_size)
            alpha = log_alpha.exp().detach()
            with torch.no_grad():  # the soft Bellman target
                a2, logp2 = actor(s2)
                q_next = torch.min(*(q(torch.cat([s2, a2], -1)).squeeze(-1) for q in targets))
                y = r + args.gamma * (1 - done) * (q_next - alpha * logp2)
            q1, q2 = (q(torch.cat([s, a], -1)).squeeze(-1) for q in critics)
            critic_loss = 0.5 * (F.mse_loss(q1, y) + F.mse_loss(q2, y))
            critic_opt.zero_grad()
            critic_loss.backward()
            critic_opt.step()

            a_pi, logp = actor(s)
            q_pi = torch.min(*(q(torch.cat([s, a_pi], -1)).squeeze(-1) for q in critics))
            actor_loss = (alpha * logp - q_pi).mean()
            actor_opt.zero_grad()
            actor_loss.backward()
            actor_opt.step()  # (the critics' gradients from this loss are cleared before their next step)

            if args.autotune:  # lower alpha while the policy is more random than the target
                alpha_loss = -(log_alpha * (logp.detach() + target_entropy)).mean()
                alpha_opt.zero_grad()
                alpha_loss.backward()
                alpha_opt.step()

            with torch.no_grad():  # the target networks trail the critics
                for p, p_target in zip(critics.parameters(), targets.parameters(), strict=True):
                    p_target.lerp_(p, args.tau)
            losses.append((critic_loss.item(), actor_loss.item(), alpha.item(), -logp.mean().item()))

        # 3. Evaluate the deterministic policy on schedule.
        if step % args.eval_every == 0:
            rows = evaluate(actor, eval_env, args, step, time.perf_counter() - start)
            means = np.mean(losses, axis=0) if losses else [math.nan] * len(LOSS_COLUMNS)
            history += [row | dict(zip(LOSS_COLUMNS, map(float, means), strict=True)) for row in rows]
            losses = []
    frame = pd.DataFrame(history, columns=[*HISTORY_COLUMNS, *LOSS_COLUMNS])
    return (frame, actor) if return_actor else frame


__all__ = ["Args", "ReplayBuffer", "Actor", "LOSS_COLUMNS", "mlp", "q_network", "evaluate", "train"]
