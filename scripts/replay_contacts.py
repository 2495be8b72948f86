"""Write physics-rate foot contacts (``physics_contacts.npz`` and its sidecar JSON) into every
run folder whose rollouts were recorded without them, by replaying its final evaluation
episodes exactly (see quadlab/analysis/replay.py). Runs that already have them, in their
rollouts or in a derived file that verifies, are skipped.

Usage: python scripts/replay_contacts.py [RESULTS_DIR]   (default: the shipped results/)

One line per run folder; exit status 1 if any replay did not reproduce its stored rollouts.
Each replay is three 1,000-step episodes of a small MLP (about 2 s on one core).
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch

# The shipped runs trained and evaluated with one thread (their manifests' torch_threads):
# replay with the same, before torch does any work.
torch.set_num_threads(1)

from quadlab.analysis.replay import replay_missing  # noqa: E402
from quadlab.analysis.shipped import results_root  # noqa: E402

if len(sys.argv) > 2:
    sys.exit(f"usage: {Path(sys.argv[0]).name} [RESULTS_DIR]")
results = Path(sys.argv[1]) if len(sys.argv) == 2 else results_root()
try:
    rows = replay_missing(results, progress=True)
except ValueError as err:
    sys.exit(str(err))
done = sum(r["state"] == "replayed" for r in rows)
failed = [r for r in rows if r["state"] == "failed"]
print(f"{len(rows)} run folders: {done} replayed now, {len(failed)} failed")
sys.exit(1 if failed else 0)
