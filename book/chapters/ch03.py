"""Chapter 3, the reward and the metrics: three policies that need no learning, measured.

The chapter (``book/03_reward_and_metrics.ipynb``) checks the paper's reward (Eq. 1) on a
rollout, then measures the passive body, random actions and two hand-made sine rhythms
(:data:`quadlab.studies.controllers.RHYTHMS`) by every metric of
:mod:`quadlab.measure.metrics` (section "Three policies that need no learning"). It shows where
the distance and the tracking score part ("Distance against tracking"), how a fixed-length
energy total favours a slower rhythm ("The energy index and physical energy") and what the
gait diagrams say ("Gait diagrams"). Rollouts are deterministic (seed 0); their length is the
chapter's: 300 steps in quick mode, the paper's 1000 otherwise, so the numbers here are the
numbers of the tables the chapter prints in the same mode.

    from chapters import ch03
    ch03.numbers()["ch03_gallop_speed"]   # the gallop rhythm's mean speed (m/s)
"""

from __future__ import annotations

import dataclasses
from functools import cache
from typing import Any

import numpy as np

from chapters.common import Sentence

TARGET = 3.0
#: The slower target against which the rhythms are rescored ("Distance against tracking").
SLOW_TARGET = 1.0
#: The gentle gallop rhythm's amplitude (the full rhythms play 1).
GENTLE_AMPLITUDE = 0.7
#: The passive body's check runs this many steps in every build mode.
PASSIVE_STEPS = 100
#: Exercise 4: the gallop rhythm at other frequencies, 300 steps each.
EXERCISE_HZ, EXERCISE_STEPS = (2, 3, 4, 5, 6), 300
#: The names only the exercises' solutions quote: the chapter glues them in its cell tagged
#: ``solution``, which the student edition drops with the solutions.
SOLUTION_NAMES = ("ch03_ex_speeds", "ch03_ex_random_index")


def episode_steps() -> int:
    """The chapter's rollout length: 300 steps in quick mode, the paper's 1000 otherwise."""
    import quadlab

    return 300 if quadlab.is_quick() else 1000


def _env(gait: str, steps: int):
    import gymnasium as gym

    from quadlab import ENV_ID

    return gym.make(ENV_ID, gait=gait, target_speed=TARGET, episode_steps=steps)


@cache
def _rollouts(steps: int) -> dict[str, Any]:
    """The chapter's rollouts, seed 0: the four policies, and the gentle gallop rhythm."""
    from quadlab.measure.rollout import random_policy, run_episode, zero_policy
    from quadlab.studies.controllers import RHYTHMS, sine_policy

    none_env, gallop_env, trot_env = (_env(gait, steps) for gait in ("none", "gallop", "trot"))
    policies = {
        "passive body": (zero_policy(none_env), none_env),
        "random actions": (random_policy(none_env, seed=0), none_env),
        "sine, gallop mapping": (sine_policy(gallop_env, **RHYTHMS["gallop"]), gallop_env),
        "sine, trot mapping": (sine_policy(trot_env, **RHYTHMS["trot"]), trot_env),
        "gentle sine, gallop mapping": (
            sine_policy(gallop_env, **{**RHYTHMS["gallop"], "amplitude": GENTLE_AMPLITUDE}),
            gallop_env,
        ),
    }
    rollouts = {name: run_episode(policy, env, seed=0)[0] for name, (policy, env) in policies.items()}
    rollouts["physics_dt"] = trot_env.unwrapped.model.opt.timestep
    return rollouts


@cache
def _passive_check() -> dict[str, float]:
    from quadlab.measure.metrics import rollout_metrics
    from quadlab.measure.rollout import run_episode, zero_policy

    env = _env("none", PASSIVE_STEPS)
    return rollout_metrics(run_episode(zero_policy(env), env, seed=0)[0])


@cache
def _exercise_speeds() -> tuple[float, ...]:
    from quadlab.measure.metrics import rollout_metrics
    from quadlab.measure.rollout import run_episode
    from quadlab.studies.controllers import RHYTHMS, sine_policy

    env = _env("gallop", EXERCISE_STEPS)
    speeds = []
    for f in EXERCISE_HZ:
        rhythm = sine_policy(env, **{**RHYTHMS["gallop"], "frequency_hz": f})
        speeds.append(rollout_metrics(run_episode(rhythm, env, seed=0)[0])["mean_speed"])
    return tuple(speeds)


@cache
def _numbers(steps: int) -> dict[str, Any]:
    import pandas as pd

    from quadlab.measure.metrics import episode_record, tracking_score
    from quadlab.sim.model import build_model, joint_table
    from quadlab.studies.controllers import RHYTHMS

    f_n = pd.DataFrame(joint_table(build_model()))["natural_frequency_hz"]
    runs = dict(_rollouts(steps))
    physics_dt = runs.pop("physics_dt")
    rec = pd.DataFrame.from_dict({name: episode_record(r) for name, r in runs.items()}, orient="index")
    names = ("sine, gallop mapping", "sine, trot mapping", "gentle sine, gallop mapping", "random actions")
    gallop, trot, gentle, random = (rec.loc[name] for name in names)
    last = runs["sine, gallop mapping"].velocity[-int(round(3.0 / runs["sine, gallop mapping"].dt)) :]  # last 3 s
    four = [name for name in runs if name != "gentle sine, gallop mapping"]
    rhythms = ["sine, gallop mapping", "sine, trot mapping", "gentle sine, gallop mapping"]
    slow = pd.Series(
        {name: tracking_score(dataclasses.replace(runs[name], target_speed=SLOW_TARGET)) for name in rhythms}
    )
    by_distance = rec.loc[rhythms, "distance"].rank(ascending=False)
    by_tracking = slow.rank(ascending=False)

    def ratio(column: str) -> float:
        return float(gentle[column] / gallop[column])

    trot_period_steps = 1 / (trot["stride_frequency"] * physics_dt)
    speeds = _exercise_speeds()
    passive = _passive_check()
    return {
        "ch03_steps": steps,
        "ch03_fn_min": float(f_n.min()),
        "ch03_fn_max": float(f_n.max()),
        # three policies that need no learning
        "ch03_passive_energy_index": float(passive["energy_index"]),
        "ch03_passive_distance": float(passive["distance"]),
        "ch03_passive_return_per_step": float(passive["return"] / passive["steps"]),
        "ch03_random_distance": float(random["distance"]),
        "ch03_random_cot": float(random["cost_of_transport"]),
        "ch03_gallop_speed": float(gallop["mean_speed"]),
        "ch03_trot_speed": float(trot["mean_speed"]),
        "ch03_gallop_wobble": float(last.max() - last.min()),
        "ch03_gallop_strides": float(gallop["stride_frequency"]),
        # distance against tracking
        "ch03_steps_above_target": int(sum(int(np.sum(runs[name].velocity > TARGET)) for name in four)),
        "ch03_gentle_speed": float(gentle["mean_speed"]),
        "ch03_slow_target_ranks_reverse": bool((by_distance == len(rhythms) + 1 - by_tracking).all()),
        # the energy index and physical energy
        "ch03_rhythm_index_per_step": [float(rec.loc[n, "energy_index"] / rec.loc[n, "steps"]) for n in rhythms[:2]],
        "ch03_rhythm_torque_squared": [float(rec.loc[n, "torque_squared"]) for n in rhythms[:2]],
        "ch03_trot_work_ratio": float(trot["positive_work"] / gallop["positive_work"]),
        "ch03_trot_distance_ratio": float(trot["distance"] / gallop["distance"]),
        "ch03_gentle_index_ratio": ratio("energy_index"),
        "ch03_gentle_work_ratio": ratio("positive_work"),
        "ch03_gentle_distance_ratio": ratio("distance"),
        "ch03_gentle_index_per_metre_ratio": ratio("energy_index") / ratio("distance"),
        "ch03_gentle_work_per_metre_ratio": ratio("energy_per_metre"),
        "ch03_gentle_cot_ratio": ratio("cost_of_transport"),
        # gait diagrams
        "ch03_gallop_label": str(gallop["label"]),
        "ch03_trot_label": str(trot["label"]),
        "ch03_stride_gallop": float(gallop["stride_frequency"]),
        "ch03_stride_trot": float(trot["stride_frequency"]),
        "ch03_contact_rate": str(trot["contact_rate"]),
        "ch03_physics_dt": float(physics_dt),
        "ch03_trot_period_steps_exact": float(trot_period_steps),
        "ch03_trot_period_steps": int(round(trot_period_steps)),
        "ch03_trot_rhythm_steps": 1 / (RHYTHMS["trot"]["frequency_hz"] * physics_dt),
        # exercises
        "ch03_ex_speeds": ", ".join(f"{s:.2f}" for s in speeds[:-1]) + f" and {speeds[-1]:.2f}",
        "ch03_ex_fastest_hz": EXERCISE_HZ[int(np.argmax(speeds))],
        "ch03_ex_random_index": float(random["energy_index"]),
        "ch03_ex_random_index_per_step": float(random["energy_index"] / random["steps"]),
    }


def numbers(results_dir: str | None = None) -> dict[str, Any]:
    """Every number chapter 3 glues, by name, for this build's rollout length
    (:func:`episode_steps`; rollouts only: ``results_dir`` is not read)."""
    return dict(_numbers(episode_steps()))


SENTENCES = (
    Sentence(
        "it must stand still, spend nothing, and so collect almost exactly $-3$ per step",
        lambda n: (
            n["ch03_passive_energy_index"] == 0
            and abs(n["ch03_passive_distance"]) < 0.05
            and abs(n["ch03_passive_return_per_step"] + TARGET) < 0.01
        ),
    ),
    Sentence(
        "random actions make it shuffle slowly backwards",
        lambda n: -0.5 < n["ch03_random_distance"] / (n["ch03_steps"] * 0.05) < 0,  # m/s
    ),
    Sentence(
        "The two rhythms do run",
        lambda n: n["ch03_gallop_speed"] > 0.5 and n["ch03_trot_speed"] > 0.5,
    ),
    Sentence(
        "but neither comes close to the target of 3 m/s",
        lambda n: max(n["ch03_gallop_speed"], n["ch03_trot_speed"]) < 0.8 * TARGET,
    ),
    Sentence(
        "None of our policies ever reaches 3 m/s",
        lambda n: n["ch03_steps_above_target"] == 0,
    ),
    Sentence(
        "With a 1 m/s target the rankings reverse",
        lambda n: n["ch03_slow_target_ranks_reverse"] and n["ch03_gentle_speed"] < SLOW_TARGET,
    ),
    Sentence(
        "its cost of transport is undefined (NaN), since it made no forward progress at all (it went backwards)",
        lambda n: n["ch03_random_distance"] < 0 and np.isnan(n["ch03_random_cot"]),
    ),
    Sentence(
        "The two rhythms have *exactly* the same energy index, and the same torque-squared total",
        lambda n: np.isclose(*n["ch03_rhythm_index_per_step"]) and np.isclose(*n["ch03_rhythm_torque_squared"]),
    ),
    Sentence(
        "so either sums to $12 \\cdot \\tfrac12 = 6$ per step",
        lambda n: all(abs(i - 6) < 0.05 for i in n["ch03_rhythm_index_per_step"]),
    ),
    Sentence(
        "the trotting rhythm does less work, and covers less ground with it",
        lambda n: n["ch03_trot_work_ratio"] < 1 and n["ch03_trot_distance_ratio"] < 1,
    ),
    Sentence(
        "by the paper's measure it is the cheaper gait. But it covers only",
        lambda n: (
            n["ch03_gentle_index_ratio"] < 1 and n["ch03_gentle_work_ratio"] < 1 and n["ch03_gentle_distance_ratio"] < 1
        ),
    ),
    Sentence(
        "so per metre it costs {glue:text}`ch03_gentle_index_per_metre_ratio:.2f` times as much in energy index",
        lambda n: n["ch03_gentle_index_per_metre_ratio"] > 1,
    ),
    Sentence(
        'That is a {term}`bound`, which is what the paper\'s "gallop" produces in this planar body, and the gait '
        "analysis labels it so",
        lambda n: n["ch03_gallop_label"] == "bound",
    ),
    Sentence(
        '`quadlab` calls that "trot-like"',
        lambda n: n["ch03_trot_label"] == "trot-like",
    ),
    Sentence(
        "each stride lasts a whole number of physics steps",
        lambda n: (
            n["ch03_contact_rate"] == "physics"
            and abs(n["ch03_trot_period_steps_exact"] - n["ch03_trot_period_steps"]) < 1e-6
        ),
    ),
    Sentence(
        "The table's value, {glue:text}`ch03_ex_random_index:.0f`, is close to that",
        lambda n: abs(n["ch03_ex_random_index_per_step"] - 4) < 0.2,
    ),
    Sentence(
        "both of our full rhythms clear that",
        lambda n: min(n["ch03_gallop_speed"], n["ch03_trot_speed"]) > 0.6,
    ),
    Sentence(
        "The rhythm only works well at 4 to 5 Hz",
        lambda n: n["ch03_ex_fastest_hz"] in (4, 5),
    ),
)
