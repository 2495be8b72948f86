"""Measuring what a policy does: episodes as arrays, the paper's metrics, gait analysis,
rendering.

============================  =================================================================
module                        what it holds
============================  =================================================================
:mod:`.rollout`               run a policy for an episode; :class:`~.rollout.Rollout` arrays
:mod:`.metrics`               distance, tracking, energy index, work, cost of transport
:mod:`.gait_analysis`         duty factors, phase lags, stride frequency, gait labels, diagrams
:mod:`.render`                frames and small videos
:mod:`.body`                  the standing hip height, the h of the Froude number
============================  =================================================================
"""

from quadlab.measure.metrics import evaluate, rollout_metrics
from quadlab.measure.rollout import Rollout, run_episode

__all__ = ["Rollout", "evaluate", "rollout_metrics", "run_episode"]
