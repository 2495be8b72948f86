#!/usr/bin/env bash
# Run (or resume) an experiment's full-length runs in the background, one per core
# (default: the paper's 21 SAC runs; also paper-ppo, ppo-tune, or a grid file).
# Resumable: finished runs are skipped after verification, interrupted ones continue from
# their last checkpoint in ~/.cache/quadlab. Log: ~/.cache/quadlab/<experiment>-sweep.log
#   scripts/paper_sweep.sh [EXPERIMENT]     # start in the background
#   .venv/bin/quadlab status EXPERIMENT     # see progress
set -euo pipefail
cd "$(dirname "$0")/.."
experiment="${1:-paper}"
log="${QUADLAB_CACHE:-$HOME/.cache/quadlab}/$(basename "$experiment")-sweep.log"
mkdir -p "$(dirname "$log")"
unset QUADLAB_QUICK
nohup .venv/bin/quadlab sweep "$experiment" --results results --no-progress >>"$log" 2>&1 &
echo "sweep started (pid $!), log: $log"
