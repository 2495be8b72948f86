"""Reading many runs: learning curves, statistics, the claims table, gaits, tables and plots.

============================  =================================================================
module                        what it holds
============================  =================================================================
:mod:`.curves`                per-run curves, final values, convergence, late change, energy
:mod:`.statistics`            Welch, permutation, Holm, Clopper-Pearson; bootstrap; coverage
:mod:`.claims`                the paper's claims: effect, interval, tests and verdict per claim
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
    BY_CONSTRUCTION,
    CLAIMS_COLUMNS,
    CLEAN_SYMMETRIC_GAITS,
    CONTRADICTED,
    INTENDED_GAITS,
    NO_DATA,
    NOT_RESOLVED,
    SUPPORTED,
    VERDICTS,
    claims_table,
    run_finals,
    verdict,
)
from quadlab.analysis.curves import (
    SMOOTH_EVALUATIONS,
    convergence,
    convergence_summary,
    energy_during_learning,
    final_values,
    late_change,
    learning_curves,
    per_run_curves,
    steps_to_fraction,
    time_to_reach,
)
from quadlab.analysis.gait_runs import gait_labels, gait_table, load_rollouts_by_run
from quadlab.analysis.statistics import (
    binomial_test,
    bootstrap_ci,
    bootstrap_coverage,
    bootstrap_diff,
    clopper_pearson,
    hierarchical_bootstrap,
    hierarchical_bootstrap_diff,
    holm,
    permutation_p,
    welch_coverage,
    welch_test,
)

__all__ = [
    "BY_CONSTRUCTION",
    "CLAIMS_COLUMNS",
    "CLEAN_SYMMETRIC_GAITS",
    "CONTRADICTED",
    "INTENDED_GAITS",
    "NOT_RESOLVED",
    "NO_DATA",
    "SMOOTH_EVALUATIONS",
    "SUPPORTED",
    "VERDICTS",
    "binomial_test",
    "bootstrap_ci",
    "bootstrap_coverage",
    "bootstrap_diff",
    "claims_table",
    "clopper_pearson",
    "convergence",
    "convergence_summary",
    "energy_during_learning",
    "final_values",
    "gait_labels",
    "gait_table",
    "hierarchical_bootstrap",
    "hierarchical_bootstrap_diff",
    "holm",
    "late_change",
    "learning_curves",
    "load_rollouts_by_run",
    "per_run_curves",
    "permutation_p",
    "run_finals",
    "steps_to_fraction",
    "time_to_reach",
    "verdict",
    "welch_coverage",
    "welch_test",
]
