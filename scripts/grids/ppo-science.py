"""Issue 17's two PPO grids as one sweep: ``paper-ppo`` (70 runs) and ``energy-speed`` (90 runs,
25 of them the same runs as in paper-ppo), 135 distinct runs.

One grid so that the sweep's seed-major order fills both experiments evenly: a session that
ends part way leaves every condition of both with its first seeds rather than one finished
experiment and one untouched. ``scripts/paper_sweep.sh scripts/grids/ppo-science.py``.
"""

from quadlab.runs.experiments import experiment_configs

# Full-length settings here; the loader shrinks them in quick mode.
CONFIGS = experiment_configs("paper-ppo", quick=False) + experiment_configs("energy-speed", quick=False)
