"""Reading many runs: learning curves, statistics, the claims table, gaits, tables and plots.

============================  =================================================================
module                        what it holds
============================  =================================================================
:mod:`.curves`                per-run curves, bands, final values, convergence, late change
:mod:`.statistics`            bootstrap intervals over runs (and episodes in runs), coverage
:mod:`.claims`                the paper's claims: effect, interval and verdict per claim
:mod:`.gait_runs`             the gait of each run's final policy
:mod:`.tables`                compact tables for a book page
:mod:`.plots`                 the paper's figures and the claims figure
:mod:`.energy_speed`          cost against reached speed per gait: minimum, crossovers
:mod:`.shipped`               the shipped results as the chapters load them
============================  =================================================================

The functions of :mod:`.curves`, :mod:`.statistics`, :mod:`.claims` and :mod:`.gait_runs`
are also available here, as ``quadlab.analysis.claims_table`` and so on.
"""

from quadlab.analysis.claims import (
    CLEAN_SYMMETRIC_GAITS,
    CONFIRMED,
    CONTRADICTED,
    INTENDED_GAITS,
    MIN_SEEDS_FOR_VERDICT,
    NO_DATA,
    claims_table,
    verdict,
)
from quadlab.analysis.curves import (
    SMOOTH_EVALUATIONS,
    convergence,
    convergence_summary,
    final_values,
    late_change,
    learning_curves,
    per_run_curves,
    steps_to_fraction,
    time_to_reach,
)
from quadlab.analysis.gait_runs import gait_labels, gait_table, load_rollouts_by_run
from quadlab.analysis.statistics import (
    bootstrap_ci,
    bootstrap_coverage,
    bootstrap_diff,
    hierarchical_bootstrap,
    hierarchical_bootstrap_diff,
)

__all__ = [
    "CLEAN_SYMMETRIC_GAITS",
    "CONFIRMED",
    "CONTRADICTED",
    "INTENDED_GAITS",
    "MIN_SEEDS_FOR_VERDICT",
    "NO_DATA",
    "SMOOTH_EVALUATIONS",
    "bootstrap_ci",
    "bootstrap_coverage",
    "bootstrap_diff",
    "claims_table",
    "convergence",
    "convergence_summary",
    "final_values",
    "gait_labels",
    "gait_table",
    "hierarchical_bootstrap",
    "hierarchical_bootstrap_diff",
    "late_change",
    "learning_curves",
    "load_rollouts_by_run",
    "per_run_curves",
    "steps_to_fraction",
    "time_to_reach",
    "verdict",
]
