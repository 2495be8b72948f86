"""The learners a run can use, behind one small interface.

Each learner module (:mod:`quadlab.runs.sac`, :mod:`quadlab.runs.ppo`) provides:

========================  ===================================================================
``POLICY_FILES``          the files of the final policy in a result folder
``CHECKPOINT_FILES``      the learner's files in a checkpoint folder
``make_model(cfg)``       a new SB3 model with the run's settings, on its training environment(s)
``current_policy(m)``     what to evaluate during training (has ``predict``)
``build_policy(cfg)``     a new policy network of the run's architecture (weights to be loaded)
``policy_spec(cfg)``      how the policy file is read back (the manifest's ``policy`` entry)
``save_policy(m, d)``     write the final policy into a result folder being assembled
``load_policy(d, cfg)``   read it back (with PPO's observation normalisation)
``save_state(m, d)``      everything an exact resume needs: weights and optimisers (``model.pt``),
                          SAC's replay buffer, PPO's normalisation, environments and generators
``load_model(d, cfg)``    a model resumed from a checkpoint folder
========================  ===================================================================

No file is a pickle: weights are tensors read with ``torch.load(weights_only=True)``, the rest
arrays (``allow_pickle=False``) and JSON (:mod:`quadlab.util.safe_files`).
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
