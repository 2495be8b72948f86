#!/usr/bin/env bash
# Commit every finished run folder under results/ that git does not track yet, then wait
# and look again (run it beside scripts/paper_sweep.sh). A run folder appears only when it
# is complete (it is assembled under a temporary name and renamed), and each one is
# verified against its manifest before it is committed.
#   nohup scripts/commit_finished_runs.sh >/dev/null 2>&1 &
set -uo pipefail
cd "$(dirname "$0")/.."
interval="${1:-60}"
while true; do
  for dir in results/*/; do
    dir="${dir%/}"
    name="$(basename "$dir")"
    [[ "$name" == .* || ! -f "$dir/manifest.json" ]] && continue
    git ls-files --error-unmatch "$dir/manifest.json" >/dev/null 2>&1 && continue
    if .venv/bin/python -c "import sys; from quadlab.runs.results import verify_run; verify_run(sys.argv[1])" "$dir"; then
      for try in 1 2 3 4 5; do
        git add "$dir" && git commit -q -m "Results: finished run $name" -- "$dir" && break
        sleep 5  # another git command held the index lock
      done
    fi
  done
  sleep "$interval"
done
