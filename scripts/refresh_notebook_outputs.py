#!/usr/bin/env python3
"""Store the reference outputs that nbval compares, and nothing else.

Usage: python scripts/refresh_notebook_outputs.py book/02_quadruped.ipynb [more notebooks ...]

The chapters are committed without outputs, except for the cells whose first line is
``# NBVAL_CHECK_OUTPUT``: ``pytest --nbval-lax`` compares those cells' outputs with the
outputs stored in the notebook, so they need a stored reference. This script, for each
notebook given:

1. executes it with nbclient (kernel ``python3``, quick mode ``QUADLAB_QUICK=1``, headless
   MuJoCo ``MUJOCO_GL=egl``, working directory ``book/``, the folder of the notebook, as
   in the book build);
2. clears every output and execution count, except in ``# NBVAL_CHECK_OUTPUT`` cells, where
   it keeps the plain-text outputs (``stream`` outputs, and the ``text/plain`` part of
   ``execute_result`` outputs) and the execution count (nbval skips cells whose
   execution count is empty); images, HTML and other rich outputs are dropped there too,
   with a warning, because nbval would then compare a different set of outputs;
3. writes the notebook back, leaving its cell sources and metadata as they were.

A cell that raises stops the script with an error and leaves the notebook unchanged.
``tests/test_book_files.py`` checks that committed notebooks hold no other outputs.
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

MARKER = "# NBVAL_CHECK_OUTPUT"
#: Stored reference outputs larger than this (characters, all outputs of one cell) are an
#: error: a checked cell should print a few deterministic lines, not a table dump.
MAX_REFERENCE_CHARS = 2000


def is_checked(cell) -> bool:
    """True for a code cell whose first line is the nbval marker."""
    return cell.cell_type == "code" and cell.source.lstrip().startswith(MARKER)


def text_outputs(outputs: list, where: str) -> list:
    """The plain-text part of a checked cell's outputs (see the module docstring)."""
    kept = []
    for out in outputs:
        kind = out.get("output_type")
        if kind == "stream":
            kept.append(nbformat.v4.new_output("stream", name=out["name"], text=out["text"]))
        elif kind == "execute_result" and "text/plain" in out.get("data", {}):
            dropped = sorted(set(out["data"]) - {"text/plain"})
            if dropped:
                print(f"warning: {where}: dropping {dropped} from a checked cell's result", file=sys.stderr)
            kept.append(
                nbformat.v4.new_output(
                    "execute_result",
                    data={"text/plain": out["data"]["text/plain"]},
                    execution_count=out.get("execution_count"),
                )
            )
        else:
            print(
                f"warning: {where}: dropping a {kind} output ({sorted(out.get('data', {}))}) from a "
                f"checked cell; nbval will compare it against nothing, keep checked cells to print()",
                file=sys.stderr,
            )
    size = sum(len(o.get("text", "")) + len(o.get("data", {}).get("text/plain", "")) for o in kept)
    if size > MAX_REFERENCE_CHARS:
        raise SystemExit(
            f"error: {where}: the checked cell prints {size} characters (limit {MAX_REFERENCE_CHARS}); print less"
        )
    return kept


def refresh(path: Path, timeout: int = 900) -> tuple[int, float]:
    """Execute ``path`` and rewrite it with only the checked cells' text outputs.
    Returns (number of checked cells, seconds)."""
    original = nbformat.read(path, as_version=4)
    executed = copy.deepcopy(original)
    start = time.perf_counter()
    client = NotebookClient(
        executed,
        timeout=timeout,
        kernel_name="python3",
        allow_errors=False,
        record_timing=False,  # widget state lands in the executed copy, which is not saved
        resources={"metadata": {"path": str(path.parent.resolve())}},
    )
    client.execute()
    seconds = time.perf_counter() - start

    checked = 0
    for index, (cell, done) in enumerate(zip(original.cells, executed.cells)):
        if cell.cell_type != "code":
            continue
        if is_checked(cell):
            checked += 1
            cell.outputs = text_outputs(done.get("outputs", []), f"{path.name} cell {index}")
            cell.execution_count = done.get("execution_count")
        else:
            cell.outputs = []
            cell.execution_count = None
    nbformat.validate(original)
    nbformat.write(original, path)
    return checked, seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("notebooks", nargs="+", type=Path)
    parser.add_argument("--timeout", type=int, default=900, help="seconds per cell (default 900)")
    args = parser.parse_args(argv)
    os.environ["QUADLAB_QUICK"] = "1"
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.pop("MPLBACKEND", None)  # the kernel must keep its inline backend
    for path in args.notebooks:
        if path.suffix != ".ipynb" or not path.is_file():
            parser.error(f"not a notebook: {path}")
    for path in args.notebooks:
        checked, seconds = refresh(path, timeout=args.timeout)
        print(f"{path}: executed in {seconds:.1f} s, stored the outputs of {checked} checked cell(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
