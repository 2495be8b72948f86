"""Wrong answers to assignment 3, each graded by tests/test_assignments.py below full marks.

Each entry replaces task cells of the solution (by cell id) and names the checks (by the start
of their names) that must fail. The cells are written as a student might write them.
"""

T = (
    "def t_interval(values, level=0.95):\n"
    "    v = np.asarray(values, dtype=float)\n"
    "    v = v[np.isfinite(v)]\n"
    "    if v.size < 2:\n"
    "        return (float(v.mean()) if v.size else np.nan), np.nan, np.nan\n"
    "    mean = float(v.mean())\n"
    "    half = {half}\n"
    "    return mean, mean - half, mean + half\n"
)
WELCH = (
    "def welch_interval(a, b, level=0.95):\n"
    "    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)\n"
    "    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size\n"
    "    df = {df}\n"
    "    diff = float({diff})\n"
    "    half = stats.t.ppf(0.5 + level / 2, df) * np.sqrt({var})\n"
    "    return diff, diff - half, diff + half\n"
)
WELCH_DF = "(va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))"
RUNS = (
    "def run_level_values(history, metric, window=10):\n"
    "    rows = []\n"
    '    for (run_id, condition, seed), run in history.groupby(["run_id", "condition", "seed"], sort=True):\n'
    '        last = np.sort(run["timesteps"].unique()){last}\n'
    '        value = run.loc[run["timesteps"].isin(last), metric].mean()\n'
    '        rows.append({{"run_id": run_id, "condition": condition, "seed": seed, "value": float(value)}})\n'
    '    return pd.DataFrame(rows, columns=["run_id", "condition", "seed", "value"])\n'
)
STUDY = (
    'METRIC = "energy_index"\n'
    "run_values = run_level_values(history, {metric}{window})\n"
    "summary = interval_table(run_values)\n"
    'by_condition = run_values.groupby("condition")["value"]\n'
    'gallop, trot = by_condition.get_group("gallop-v3-default"), by_condition.get_group("trot-v3-default")\n'
    "difference = {difference}\n"
)
OWN = "welch_interval(gallop, trot)"
INTERPRETATION = "d, lo, hi = difference\ninterpretation = {text}\n"
ISSUE_TEXT = (
    '"The gallop is 5 times better than the trot and this is proven beyond any doubt by 1 single seed only ok."'
)

WRONG = [
    {
        "name": "t_interval with the normal quantile 1.96 (z instead of t)",
        "cells": {"a3-07": T.format(half="1.96 * v.std(ddof=1) / np.sqrt(v.size)")},
        "fails": ["t_interval is mean", "the 95 % interval of 3 seeds covers"],
    },
    {
        "name": "t_interval with the population standard deviation (ddof=0)",
        "cells": {"a3-07": T.format(half="stats.t.ppf(0.5 + level / 2, v.size - 1) * v.std() / np.sqrt(v.size)")},
        "fails": ["t_interval is mean"],
    },
    {
        "name": "t_interval off by one: n degrees of freedom",
        "cells": {"a3-07": T.format(half="stats.t.ppf(0.5 + level / 2, v.size) * v.std(ddof=1) / np.sqrt(v.size)")},
        "fails": ["t_interval is mean"],
    },
    {
        "name": "t_interval keeps NaN and inf",
        "cells": {
            "a3-07": T.replace("    v = v[np.isfinite(v)]\n", "").format(
                half="stats.t.ppf(0.5 + level / 2, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size)"
            )
        },
        "fails": ["t_interval drops"],
    },
    {
        "name": "borrowed: t_interval of quadlab.analysis.energy_speed",
        "cells": {
            "a3-07": (
                "from quadlab.analysis.energy_speed import t_interval as library_t\n\n\n"
                "def t_interval(values, level=0.95):\n    return library_t(values, level)\n"
            )
        },
        "fails": ["t_interval is mean", "t_interval drops", "the 95 % interval", "t_interval follows"],
    },
    {
        "name": "borrowed: welch_interval from the imported welch_test",
        "cells": {
            "a3-11": (
                "def welch_interval(a, b, level=0.95):\n"
                "    r = welch_test(a, b, level)\n"
                "    return r.effect, r.ci_lo, r.ci_hi\n"
            )
        },
        "fails": ["welch_interval matches", "`difference`"],
    },
    {
        "name": "borrowed: welch_interval from scipy's ttest_ind",
        "cells": {
            "a3-11": (
                "def welch_interval(a, b, level=0.95):\n"
                "    ci = stats.ttest_ind(a, b, equal_var=False).confidence_interval(level)\n"
                "    return float(np.mean(a) - np.mean(b)), ci.low, ci.high\n"
            )
        },
        "fails": ["welch_interval matches", "`difference`"],
    },
    {
        "name": "welch_interval with the wrong sign (b - a)",
        "cells": {"a3-11": WELCH.format(df=WELCH_DF, diff="b.mean() - a.mean()", var="va + vb")},
        "fails": ["welch_interval matches", "`difference`"],
    },
    {
        "name": "welch_interval with the pooled degrees of freedom n_a + n_b - 2",
        "cells": {"a3-11": WELCH.format(df="a.size + b.size - 2", diff="a.mean() - b.mean()", var="va + vb")},
        "fails": ["welch_interval matches", "`difference`"],
    },
    {
        "name": "welch_interval forgets to divide the variances by n",
        "cells": {"a3-11": WELCH.format(df=WELCH_DF, diff="a.mean() - b.mean()", var="a.var(ddof=1) + b.var(ddof=1)")},
        "fails": ["welch_interval matches", "`difference`"],
    },
    {
        "name": "borrowed: run_level_values from final_values",
        "cells": {
            "a3-05": (
                "from quadlab.analysis.curves import final_values\n\n\n"
                "def run_level_values(history, metric, window=10):\n"
                "    finals = final_values(history, metric, window)\n"
                '    return finals.groupby(["run_id", "condition", "seed"], as_index=False)["value"].mean()\n'
            )
        },
        "fails": ["run_level_values"],
    },
    {
        "name": "run_level_values off by one: window + 1 evaluations",
        "cells": {"a3-05": RUNS.format(last="[-window - 1 :]")},
        "fails": ["run_level_values", "the study"],
    },
    {
        "name": "run_level_values over every evaluation (the window ignored)",
        "cells": {"a3-05": RUNS.format(last="")},
        "fails": ["run_level_values", "the study"],
    },
    {
        "name": "interval_table counts runs without a value in n_seeds",
        "cells": {
            "a3-14": (
                "def interval_table(run_values, level=0.95):\n"
                "    rows = {}\n"
                '    for condition, group in run_values.groupby("condition"):\n'
                '        mean, lo, hi = t_interval(group["value"], level)\n'
                '        rows[condition] = {"n_seeds": len(group), "mean": mean, "lo": lo, "hi": hi}\n'
                '    return pd.DataFrame.from_dict(rows, orient="index")\n'
            )
        },
        "fails": ["interval_table"],
    },
    {
        "name": "the study on the wrong metric (distance)",
        "cells": {"a3-16": STUDY.format(metric='"distance"', window="", difference=OWN)},
        "fails": ["the study", "`difference`"],
    },
    {
        "name": "the study with the last evaluation only",
        "cells": {"a3-16": STUDY.format(metric="METRIC", window=", window=1", difference=OWN)},
        "fails": ["the study", "`difference`"],
    },
    {
        "name": "`difference` with the wrong sign: the trot minus the gallop",
        "cells": {"a3-16": STUDY.format(metric="METRIC", window="", difference="welch_interval(trot, gallop)")},
        "fails": ["`difference`"],
    },
    {
        "name": "`difference` made up, the interpretation written from it",
        "cells": {"a3-16": STUDY.format(metric="METRIC", window="", difference="(999.0, 998.0, 1000.0)")},
        "fails": ["`difference`"],
    },
    {
        "name": "the issue's submission: made-up `difference` and a boastful interpretation",
        "cells": {
            "a3-16": STUDY.format(metric="METRIC", window="", difference="(999.0, 998.0, 1000.0)"),
            "a3-24": INTERPRETATION.format(text=ISSUE_TEXT),
        },
        "fails": ["`difference`", "`interpretation`"],
    },
    {
        "name": "interpretation: the issue's text, with numbers that are not the result",
        "cells": {"a3-24": INTERPRETATION.format(text=ISSUE_TEXT)},
        "fails": ["`interpretation`"],
    },
    {
        "name": "interpretation with made-up numbers",
        "cells": {
            "a3-24": INTERPRETATION.format(
                text='"Over three seeds the gallop spent an energy index about 2,000 lower than the trot, with a 95 % '
                'interval of [-5,000, 300], which contains zero, so more seeds are needed."'
            )
        },
        "fails": ["`interpretation`"],
    },
    {
        "name": "interpretation with the right numbers and a claim of proof",
        "cells": {
            "a3-24": INTERPRETATION.format(
                text='f"With three seeds per gait the gallop spent an energy index {abs(d):,.0f} lower than the trot, '
                '95 % interval [{lo:,.0f}, {hi:,.0f}], which proves that the gallop is the cheaper gait."'
            )
        },
        "fails": ["`interpretation`"],
    },
    {
        "name": "interpretation that reads an interval containing zero as excluding it",
        "cells": {
            "a3-24": INTERPRETATION.format(
                text='f"With three seeds per gait the gallop spent an energy index {abs(d):,.0f} lower than the trot, '
                'with a 95 % interval of [{lo:,.0f}, {hi:,.0f}], which excludes zero: the gallop is cheaper."'
            )
        },
        "fails": ["`interpretation`"],
    },
    {
        "name": "interpretation with the bounds' signs flipped",
        "cells": {
            "a3-24": INTERPRETATION.format(
                text='f"With three seeds per gait the gallop spent an energy index {abs(d):,.0f} lower than the trot, '
                'with a 95 % interval of [{-hi:,.0f}, {-lo:,.0f}]; more seeds would narrow it."'
            )
        },
        "fails": ["`interpretation`"],
    },
    {
        "name": "your own runs: one seed per condition",
        "cells": {
            "a3-21": (
                "BUDGET = 600_000\n"
                "my_configs = [\n"
                '    RunConfig(algo="ppo", gait=gait, target_speed=3.0, seed=0, total_steps=BUDGET)\n'
                '    for gait in ("gallop", "trot")\n'
                "]\n"
            )
        },
        "fails": ["your own PPO runs"],
    },
]
