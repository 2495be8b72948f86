#!/usr/bin/env bash
# Rehearse the book with a complete result grid before the full-length runs exist: train
# all 21 runs of the paper in quick mode (seconds each) into a scratch folder, then build
# the book from a clean clone with every chapter reading those quick runs as if they were
# the shipped ones. The numbers mean nothing; the point is to read the pages (prose, glued
# counts, figures with three seeds per condition) as they will look once the grid is done.
#   scripts/rehearse_full_grid.sh [scratch]   # default: a new folder under /tmp
# The built pages are in <scratch>/clone/_build/html. Nothing in the repository changes.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
scratch="${1:-$(mktemp -d /tmp/quadlab-rehearsal-XXXX)}"
mkdir -p "$scratch"
export QUADLAB_QUICK=1 MUJOCO_GL="${MUJOCO_GL:-egl}"

"$repo/.venv/bin/quadlab" sweep paper --quick --results "$scratch/results" \
  --cache "$scratch/cache" --no-progress

# Chapters call quadlab.analysis.shipped.load_experiment(name); an IPython startup file in a private
# IPYTHONDIR makes every kernel of this build read the quick runs instead.
startup="$scratch/ipython/profile_default/startup"
mkdir -p "$startup"
cat > "$startup/00-quick-results.py" <<'EOF'
import functools
import quadlab.analysis.shipped as _shipped
_load = _shipped.load_experiment
@functools.wraps(_load)
def _load_quick(name, results_dir=None, quick=False):
    return _load(name, results_dir, quick=True)
_shipped.load_experiment = _load_quick
EOF

rm -rf "$scratch/clone"
git clone -q "$repo" "$scratch/clone"
ln -s "$repo/.venv" "$scratch/clone/.venv"
cd "$scratch/clone"
.venv/bin/python scripts/fetch_web_assets.py  # from ~/.cache/quadlab/web when fetched before
QUADLAB_RESULTS="$scratch/results" IPYTHONDIR="$scratch/ipython" \
  .venv/bin/jupyter-book build . -W -n --keep-going --all
echo "rehearsal pages: $scratch/clone/_build/html/index.html"
