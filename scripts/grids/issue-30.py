"""Issue 30's two PPO studies as one sweep: ``top-speed`` and ``phase-trot``.

One grid so that the sweep's seed-major order fills both studies evenly: a session that ends
part way leaves every condition of both with its first seeds. Runs that other grids already
hold (energy-speed's target-6 runs at weight 0.1, paper-ppo's speed-3 trot and gallop) have
the same ids and are found finished. ``scripts/paper_sweep.sh scripts/grids/issue-30.py``.
"""

from pathlib import Path

from quadlab.runs.experiments import experiment_configs

HERE = Path(__file__).resolve().parent
# Full-length settings here; the loader shrinks them in quick mode.
CONFIGS = experiment_configs(str(HERE / "top-speed.yaml"), quick=False) + experiment_configs(
    str(HERE / "phase-trot.yaml"), quick=False
)
