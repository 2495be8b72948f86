"""Print SAC (the shipped paper runs) beside PPO (an experiment's runs) per condition: the
tuning table of the fast learner. Usage: python scripts/learner_table.py [PPO_EXPERIMENT]"""

from __future__ import annotations

import sys

import pandas as pd

from quadlab.analysis.shipped import load_experiment
from quadlab.analysis.tables import learner_table

ppo_experiment = sys.argv[1] if len(sys.argv) > 1 else "ppo-tune"
ppo = load_experiment(ppo_experiment)
conditions = sorted(ppo.history["condition"].unique())
table = learner_table({"sac": load_experiment("paper").history, "ppo": ppo.history}, conditions)
with pd.option_context("display.width", 200, "display.max_columns", 20):
    print(table.sort_values(["condition", "learner"], ascending=[True, False]).round(1).to_string(index=False))
