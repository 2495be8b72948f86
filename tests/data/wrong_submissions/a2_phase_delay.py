"""Wrong answers to assignment 2, each graded by tests/test_assignments.py below full marks.

Each entry replaces task cells of the solution (by cell id) and names the checks (by the start
of their names) that must fail. The cells are written as a student might write them.
"""

COPY = "def delayed_copy(delay):\n    eye, zero = np.eye(6), np.zeros((6, 6))\n"
TROT = "def delayed_trot(delay):\n    eye, zero = np.eye(6), np.zeros((6, 6))\n"
RULE = "def right_follows_left(controls, delay, sign):\n    controls = np.asarray(controls, dtype=float)\n"
TASK5 = (
    "STEPS = 200 if quadlab.is_quick() else 1000\n"
    "delay = trot_delay(3.0)\n"
    "delayed_env = gym.make(ENV_ID, gait={gait}, target_speed=3.0, episode_steps=STEPS)\n"
    'delayed_rollout, _ = run_episode(sine_policy(delayed_env, **RHYTHMS["trot"]), delayed_env, seed={seed})\n'
)

WRONG = [
    {
        "name": "borrowed: delayed_copy returns the library's delayed-gallop",
        "cells": {"a2-07": 'def delayed_copy(delay):\n    return make_gait("delayed-gallop", delay=delay)\n'},
        "fails": ["delayed_copy(N) is a GaitMap", "delayed_copy(N): left legs"],
    },
    {
        "name": "borrowed: delayed_copy takes the gait of an environment made with gait='delayed-gallop'",
        "cells": {
            "a2-07": (
                "def delayed_copy(delay):\n"
                '    return gym.make(ENV_ID, gait="delayed-gallop", gait_delay=delay).unwrapped.gait\n'
            )
        },
        "fails": ["delayed_copy(N) is a GaitMap", "delayed_copy(N): left legs"],
    },
    {
        "name": "borrowed: delayed_trot negates the library's delayed-gallop",
        "cells": {
            "a2-09": (
                "def delayed_trot(delay):\n"
                '    g = make_gait("delayed-gallop", delay=delay)\n'
                '    return GaitMap("my-delayed-trot", g.now, delayed=-g.delayed, delay=delay)\n'
            )
        },
        "fails": ["delayed_trot(N): left legs", "delayed_trot(N): right legs", "delayed_trot(3) drives"],
    },
    {
        "name": "delayed_copy off by one: a delay one step too long",
        "cells": {
            "a2-07": COPY
            + '    return GaitMap("my-delayed-copy", np.vstack([eye, zero]), delayed=np.vstack([zero, eye]), '
            "delay=delay + 1)\n"
        },
        "fails": ["delayed_copy(N) is a GaitMap", "delayed_copy(N): left legs"],
    },
    {
        "name": "delayed_trot with the wrong sign (a delayed copy)",
        "cells": {
            "a2-09": TROT
            + '    return GaitMap("my-delayed-trot", np.vstack([eye, zero]), delayed=np.vstack([zero, eye]), '
            "delay=delay)\n"
        },
        "fails": ["delayed_trot(N): left legs", "delayed_trot(3) drives", "Task 5"],
    },
    {
        "name": "delayed_trot off by one: a delay one step too long",
        "cells": {
            "a2-09": TROT
            + '    return GaitMap("my-delayed-trot", np.vstack([eye, zero]), delayed=np.vstack([zero, -eye]), '
            "delay=delay + 1)\n"
        },
        "fails": ["delayed_trot(N): left legs"],
    },
    {
        "name": "right_follows_left does not look at the first `delay` steps",
        "cells": {
            "a2-11": RULE
            + "    later = sign * controls[: len(controls) - delay, :6]\n"
            + "    return bool(np.allclose(controls[delay:, 6:], later, atol=1e-9, rtol=0))\n"
        },
        "fails": ["right_follows_left rejects"],
    },
    {
        "name": "right_follows_left with a loose tolerance (0.1)",
        "cells": {
            "a2-11": RULE
            + "    expected = np.zeros_like(controls[:, 6:])\n"
            + "    expected[delay:] = sign * controls[: len(controls) - delay, :6]\n"
            + "    return bool(np.allclose(controls[:, 6:], expected, atol=0.1))\n"
        },
        "fails": ["right_follows_left rejects"],
    },
    {
        "name": "right_follows_left ignores the sign",
        "cells": {
            "a2-11": RULE
            + "    expected = np.zeros_like(controls[:, 6:])\n"
            + "    expected[delay:] = controls[: len(controls) - delay, :6]\n"
            + "    return bool(np.allclose(np.abs(controls[:, 6:]), np.abs(expected), atol=1e-9, rtol=0))\n"
        },
        "fails": ["right_follows_left rejects"],
    },
    {
        "name": "right_follows_left slices [:-delay], which is empty at delay 0",
        "cells": {
            "a2-11": RULE
            + "    right, left = controls[delay:, 6:], controls[:-delay, :6]\n"
            + "    if right.shape != left.shape:\n"
            + "        return False\n"
            + "    return bool(np.allclose(right, sign * left, atol=1e-9, rtol=0) and not controls[:delay, 6:].any())\n"
        },
        "fails": ["right_follows_left accepts"],
    },
    {
        "name": "trot_delay rounds down",
        "cells": {"a2-17": "def trot_delay(frequency_hz, dt=0.05):\n    return int(0.5 / (frequency_hz * dt))\n"},
        "fails": ["trot_delay is"],
    },
    {
        "name": "trot_delay: a whole period instead of half",
        "cells": {"a2-17": "def trot_delay(frequency_hz, dt=0.05):\n    return round(1 / (frequency_hz * dt))\n"},
        "fails": ["trot_delay is"],
    },
    {
        "name": "trot_delay: a made-up constant",
        "cells": {"a2-17": "def trot_delay(frequency_hz, dt=0.05):\n    return 3\n"},
        "fails": ["trot_delay is"],
    },
    {
        "name": "trot_delay returns a float (np.round)",
        "cells": {"a2-17": "def trot_delay(frequency_hz, dt=0.05):\n    return np.round(0.5 / (frequency_hz * dt))\n"},
        "fails": ["trot_delay is"],
    },
    {
        "name": "Task 5 recorded through the library's trot map, not the delayed trot",
        "cells": {"a2-21": TASK5.format(gait='"trot"', seed=0)},
        "fails": ["Task 5"],
    },
    {
        "name": "Task 5 with another seed",
        "cells": {"a2-21": TASK5.format(gait="delayed_trot(delay)", seed=1)},
        "fails": ["Task 5"],
    },
    {
        "name": "Task 5 with a delay of 5",
        "cells": {"a2-21": TASK5.format(gait="delayed_trot(5)", seed=0)},
        "fails": ["Task 5"],
    },
]
