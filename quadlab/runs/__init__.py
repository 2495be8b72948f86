"""Training runs as self-describing artifacts.

============================  =================================================================
module                        what it holds
============================  =================================================================
:mod:`.config`                :class:`~.config.RunConfig`: every setting of a run, its stable id
:mod:`.sac`                   the paper's learner (SB3's SAC) and its exact-resume state
:mod:`.ppo`                   the fast learner (SB3's PPO on many environments, normalised)
:mod:`.learners`              the one interface both learners offer
:mod:`.checkpoints`           checkpoints in the cache, outside git, refused unless whole
:mod:`.model_state`           an SB3 model's weights and optimisers as tensors (no pickles)
:mod:`.training`              :func:`~.training.train_run`: train, evaluate, resume, write
:mod:`.provenance`            git commit, package versions, time stamps
:mod:`.results`               write, verify and load result folders
:mod:`.experiments`           the paper's grids and users' grid files
:mod:`.sweep`                 many runs at once: a local process pool or Ray
============================  =================================================================
"""

from quadlab.runs.checkpoints import CheckpointRefused
from quadlab.runs.config import RunConfig, default_config
from quadlab.runs.experiments import experiment_configs
from quadlab.runs.results import ResultMismatch, load_history, load_policy, verify_run
from quadlab.runs.sweep import SweepError, sweep
from quadlab.runs.training import RunBusy, train_run

__all__ = [
    "CheckpointRefused",
    "ResultMismatch",
    "RunBusy",
    "RunConfig",
    "SweepError",
    "default_config",
    "experiment_configs",
    "load_history",
    "load_policy",
    "sweep",
    "train_run",
    "verify_run",
]
