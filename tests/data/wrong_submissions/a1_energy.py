"""Wrong answers to assignment 1, each graded by tests/test_assignments.py below full marks.

Each entry replaces task cells of the solution (by cell id) and names the checks (by the start
of their names) that must fail. The cells are written as a student might write them.
"""

ROLLOUT_METRICS_ONE_LINERS = {
    "a1-06": 'def energy_index(rollout):\n    return rollout_metrics(rollout)["energy_index"]\n',
    "a1-09": 'def positive_work(rollout):\n    return rollout_metrics(rollout)["positive_work"]\n',
    "a1-11": (
        "def distance(rollout):\n"
        '    return rollout_metrics(rollout)["distance"]\n\n\n'
        "def cost_of_transport(rollout):\n"
        '    return rollout_metrics(rollout)["cost_of_transport"]\n'
    ),
}

ENERGY_DT = "def energy_index(rollout):\n    return float(np.sum(rollout.ctrl**2) * rollout.dt)\n"
ABS_WORK = "def positive_work(rollout):\n    return float(np.sum(np.abs(rollout.joint_power)) * rollout.dt)\n"
NO_DT_WORK = "def positive_work(rollout):\n    return float(np.sum(np.maximum(rollout.joint_power, 0.0)))\n"

WRONG = [
    {
        "name": "borrowed: every function a one-line call of the imported rollout_metrics",
        "cells": ROLLOUT_METRICS_ONE_LINERS,
        "fails": [
            "energy_index is right",
            "energy_index is Eq. 3",
            "positive_work is right",
            "positive_work counts",
            "cost_of_transport is right",
            "cost_of_transport is W+",
            "cost_of_transport is NaN",
            "the notebook's `comparison`",
        ],
    },
    {
        "name": "borrowed: the metrics module's functions, under an alias and through the module",
        "cells": {
            "a1-06": (
                "from quadlab.measure import metrics\n\n\n"
                "def energy_index(rollout):\n    return metrics.energy_index(rollout)\n"
            ),
            "a1-09": (
                "from quadlab.measure.metrics import positive_work as library_work\n\n\n"
                "def positive_work(rollout):\n    return library_work(rollout)\n"
            ),
            "a1-11": (
                "def distance(rollout):\n    return metrics.distance(rollout)\n\n\n"
                "def cost_of_transport(rollout):\n"
                "    return metrics.cost_of_transport(positive_work(rollout), rollout.mass, distance(rollout))\n"
            ),
        },
        "fails": ["energy_index is right", "positive_work is right", "cost_of_transport is right"],
    },
    {
        "name": "energy index times dt (Eq. 3 has none)",
        "cells": {"a1-06": ENERGY_DT},
        "fails": ["energy_index is right", "energy_index is Eq. 3"],
    },
    {
        "name": "energy index: the mean instead of the sum",
        "cells": {"a1-06": "def energy_index(rollout):\n    return float(np.mean(rollout.ctrl**2))\n"},
        "fails": ["energy_index is right", "energy_index is Eq. 3"],
    },
    {
        "name": "positive work counts braking too (absolute power)",
        "cells": {"a1-09": ABS_WORK},
        "fails": ["positive_work is right", "positive_work counts"],
    },
    {
        "name": "positive work with the wrong sign: the braking part",
        "cells": {
            "a1-09": (
                "def positive_work(rollout):\n"
                "    return float(np.sum(np.maximum(-rollout.joint_power, 0.0)) * rollout.dt)\n"
            )
        },
        "fails": ["positive_work is right", "positive_work counts"],
    },
    {
        "name": "positive work in watt-steps (no dt)",
        "cells": {"a1-09": NO_DT_WORK},
        "fails": ["positive_work is right", "positive_work counts"],
    },
    {
        "name": "cost of transport with a made-up g = 9.8",
        "cells": {
            "a1-11": (
                "def distance(rollout):\n    return float(np.sum(rollout.velocity) * rollout.dt)\n\n\n"
                "def cost_of_transport(rollout):\n"
                "    d = distance(rollout)\n"
                '    return positive_work(rollout) / (rollout.mass * 9.8 * d) if d > 0 else float("nan")\n'
            )
        },
        "fails": ["cost_of_transport is right", "cost_of_transport is W+"],
    },
    {
        "name": "cost of transport: distance off by one step (last position minus first)",
        "cells": {
            "a1-11": (
                "def distance(rollout):\n    return float(rollout.x_position[-1] - rollout.x_position[0])\n\n\n"
                "def cost_of_transport(rollout):\n"
                "    d = distance(rollout)\n"
                '    return positive_work(rollout) / (rollout.mass * G * d) if d > 0 else float("nan")\n'
            )
        },
        "fails": ["cost_of_transport is right", "cost_of_transport is W+"],
    },
    {
        "name": "cost of transport: a number, not NaN, for a body that went backwards",
        "cells": {
            "a1-11": (
                "def distance(rollout):\n    return float(np.sum(rollout.velocity) * rollout.dt)\n\n\n"
                "def cost_of_transport(rollout):\n"
                "    return positive_work(rollout) / (rollout.mass * G * abs(distance(rollout)) + 1e-12)\n"
            )
        },
        "fails": ["cost_of_transport is NaN"],
    },
    {
        "name": "made-up comparison: the printed numbers typed in",
        "cells": {
            "a1-13": (
                'names = ["energy_index", "positive_work", "cost_of_transport"]\n'
                'comparison = pd.DataFrame({"mine": [3566.0, 4000.0, 0.05], "library": [3566.0, 4000.0, 0.05]}, '
                "index=names)\n"
            )
        },
        "fails": ["the notebook's `comparison`"],
    },
    {
        "name": "all four tasks wrong, the comparison's 'mine' column copied from the library",
        "cells": {
            "a1-06": ENERGY_DT,
            "a1-09": ABS_WORK,
            "a1-11": (
                "def distance(rollout):\n    return float(rollout.x_position[-1] - rollout.x_position[0])\n\n\n"
                "def cost_of_transport(rollout):\n"
                "    return positive_work(rollout) / (rollout.mass * 9.8 * distance(rollout))\n"
            ),
            "a1-13": (
                "library = rollout_metrics(rollout)\n"
                'names = ["energy_index", "positive_work", "cost_of_transport"]\n'
                'comparison = pd.DataFrame({"mine": {n: library[n] for n in names}, '
                '"library": {n: library[n] for n in names}})\n'
            ),
        },
        "fails": ["energy_index is right", "positive_work is right", "the notebook's `comparison`"],
    },
]
