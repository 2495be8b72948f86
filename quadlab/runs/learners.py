"""The learners a run can use, behind one small interface.

Each learner module (:mod:`quadlab.runs.sac`, :mod:`quadlab.runs.ppo`) provides:

======================  =====================================================================
``POLICY_FILES``        the files of the final policy in a result folder
``make_model(cfg)``     a new SB3 model with the run's settings, on its training environment(s)
``current_policy(m)``   what to evaluate during training (has ``predict``)
``save_policy(m, d)``   write the final policy into a result folder being assembled
``load_policy(d)``      read it back (with PPO's observation normalisation)
``save_state(m, d)``    what an exact resume needs besides ``model.zip`` (SAC: the replay
                        buffer; PPO: the normalisation and every environment's state)
``load_model(d, cfg)``  a model resumed from a checkpoint folder
======================  =====================================================================
"""

from __future__ import annotations

from types import ModuleType

from quadlab.runs import ppo, sac
from quadlab.runs.config import ALGOS

_LEARNERS: dict[str, ModuleType] = {"sac": sac, "ppo": ppo}
assert tuple(_LEARNERS) == ALGOS


def learner(algo: str) -> ModuleType:
    """The module that implements ``algo`` (one of :data:`quadlab.runs.config.ALGOS`)."""
    if algo not in _LEARNERS:
        raise ValueError(f"unknown algo {algo!r}; allowed: {list(_LEARNERS)}")
    return _LEARNERS[algo]
