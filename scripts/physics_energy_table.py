"""Compute every run's energy at the physics rate (the analysis plan's amendment of
2026-12-19, rule 4) and write it, with its metadata, to book/data/physics_energy/.

Each run's final evaluation episodes are replayed with its final policy, and their positive
work, work per metre and cost of transport are summed over the physics steps (0.01 s) and, for
the same episodes, over the control steps (0.05 s); one row per run
(quadlab.analysis.claims.physics_energy_table). The metadata file records the quadlab version,
the date, the protocol and each run's manifest checksum; ``load_physics_energy`` checks them
against the runs when it reads the table back, and ``quadlab claims --energy-rate physics``
judges the energy rows with it.

Usage: python scripts/physics_energy_table.py [--results DIR] [--out DIR] [RUN_ID ...]
       (default: every run of the shipped results/, written to book/data/physics_energy/)

The table is not written under results/: every folder there is a run. Three 1,000-step
episodes a run, a few seconds each (the 164 shipped runs take 8-13 minutes).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import torch

# The shipped runs trained and evaluated with one thread (their manifests' torch_threads).
torch.set_num_threads(1)

from quadlab.analysis.claims import (  # noqa: E402
    PHYSICS_ENERGY_CSV,
    PHYSICS_ENERGY_DIR,
    load_physics_energy,
    physics_energy_table,
    write_physics_energy,
)
from quadlab.analysis.shipped import results_root  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="*", help="run ids (default: every run folder of --results)")
    parser.add_argument("--results", type=Path, default=None, help="results folder (default: the shipped results)")
    parser.add_argument(
        "--out", type=Path, default=PHYSICS_ENERGY_DIR, help=f"where to write (default: {PHYSICS_ENERGY_DIR})"
    )
    args = parser.parse_args(argv)
    results = args.results if args.results is not None else results_root()
    start = time.monotonic()

    def progress(i: int, n: int, run_id: str) -> None:
        print(f"[{i}/{n}] {run_id} ({time.monotonic() - start:.0f} s)", flush=True)

    try:
        table = physics_energy_table(results, args.runs or None, progress=progress)
    except ValueError as err:
        print(err, file=sys.stderr)
        return 1
    wall = time.monotonic() - start
    write_physics_energy(table, results, args.out, wall_s=wall)
    load_physics_energy(args.out, results)  # what was written reads back and matches the runs
    ratio = table["positive_work_physics"] / table["positive_work"]
    print(
        f"wrote {args.out / PHYSICS_ENERGY_CSV}: {len(table)} runs in {wall:.0f} s; "
        f"{int((table['episodes_matched'] == table['episodes']).sum())} replayed bit for bit; "
        f"physics-rate positive work {100 * (ratio.min() - 1):.2f} to {100 * (ratio.max() - 1):.2f} % "
        "above the control rate's"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
