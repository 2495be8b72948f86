"""A chapter's visible code teaches; checking and plumbing live elsewhere (issue 29, item 1).

A reader sees the code of every cell not tagged ``remove-cell`` or ``remove-input`` (a
``hide-input`` cell is one click away, so it counts as seen). Such a cell holds no test code
(``assert``, nbval's markers, prose guards) and no glue plumbing, and stays short. Cells
removed from the page are short too: the analysis behind the text lives in
``book/chapters/chNN.py``, not in hidden cells.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

BOOK = Path(__file__).resolve().parent.parent / "book"
CHAPTERS = sorted(BOOK.glob("[0-9][0-9]_*.ipynb"))
REMOVED = {"remove-cell", "remove-input"}
MAX_VISIBLE_LINES = 20
MAX_REMOVED_LINES = 15
MAX_IMPORT_LINES = 6
NOT_IN_VIEW = {
    "an assert": re.compile(r"^\s*assert\b", re.M),
    "an nbval marker": re.compile(r"NBVAL"),
    "a prose guard": re.compile(r"check_prose"),
    "glue plumbing": re.compile(r"\bglue(_numbers)?\("),
}


def _code_cells(path: Path):
    """The code cells but the set-up cell (the same in every chapter; tests/test_notebook_setup.py)."""
    for i, cell in enumerate(json.loads(path.read_text())["cells"]):
        if cell["cell_type"] == "code" and cell.get("id") != "set-up":
            yield i, "".join(cell["source"]), set(cell.get("metadata", {}).get("tags", []))


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_visible_cells_hold_only_code_that_teaches(path):
    problems = []
    for i, source, tags in _code_cells(path):
        if tags & REMOVED:
            continue
        for what, pattern in NOT_IN_VIEW.items():
            if pattern.search(source):
                problems.append(f"cell {i} shows {what}")
        lines = [line for line in source.splitlines() if line.strip()]
        if len(lines) > MAX_VISIBLE_LINES:
            problems.append(f"cell {i} shows {len(lines)} lines (at most {MAX_VISIBLE_LINES})")
        imports = [line for line in lines if re.match(r"\s*(import|from)\s", line)]
        if len(imports) > MAX_IMPORT_LINES:
            problems.append(f"cell {i} shows {len(imports)} import lines (at most {MAX_IMPORT_LINES})")
    assert not problems, f"{path.name}: " + "; ".join(problems)


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_removed_cells_are_short_and_never_guard_prose(path):
    problems = []
    for i, source, tags in _code_cells(path):
        if not tags & REMOVED:
            continue
        lines = [line for line in source.splitlines() if line.strip() and not line.lstrip().startswith("#")]
        if len(lines) > MAX_REMOVED_LINES:
            problems.append(f"removed cell {i} has {len(lines)} lines (at most {MAX_REMOVED_LINES})")
        if "check_prose" in source or re.search(r"^\s*assert\b", source, re.M):
            problems.append(f"removed cell {i} checks the text (that is pytest's job)")
    assert not problems, f"{path.name}: " + "; ".join(problems)
