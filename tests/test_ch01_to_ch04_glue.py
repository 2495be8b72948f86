"""How chapters 1-4 glue their numbers: values myst-nb can format, answers only with the solutions.

Each of these chapters glues its numbers (``book/chapters/chNN.py``'s ``numbers()``) from one
removed cell near the top, except the names in the module's ``SOLUTION_NAMES``, which the
chapter's one cell tagged ``solution`` glues. The student edition (``scripts/student_edition.py``)
drops that cell with the solutions, so it glues no answer. The list must be exactly the glue
names that only the solutions quote.
"""

from __future__ import annotations

import importlib
import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "book"))

CHAPTERS = {
    "ch01": "01_introduction",
    "ch02": "02_quadruped",
    "ch03": "03_reward_and_metrics",
    "ch04": "04_learning_with_sac",
}
SOLUTION = re.compile(r"^(`{3,}|:{3,})\{admonition\} Solution.*?^\1[ \t]*$", re.M | re.S)
GLUE_USE = re.compile(r"\{glue(?::\w*)?\}`([A-Za-z_]\w*)")


@pytest.mark.parametrize("module", list(CHAPTERS))
def test_solution_names_are_the_names_only_the_solutions_quote(module):
    chapter = importlib.import_module(f"chapters.{module}")
    cells = json.loads((ROOT / "book" / f"{CHAPTERS[module]}.ipynb").read_text())["cells"]
    markdown = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
    in_solutions = {n for block in SOLUTION.finditer(markdown) for n in GLUE_USE.findall(block.group(0))}
    elsewhere = set(GLUE_USE.findall(SOLUTION.sub("", markdown)))
    assert set(chapter.SOLUTION_NAMES) == in_solutions - elsewhere
    assert set(chapter.SOLUTION_NAMES) <= set(chapter.numbers())
    tagged = ["".join(c["source"]) for c in cells if "solution" in c["metadata"].get("tags", [])]
    assert len(tagged) == 1 and "SOLUTION_NAMES" in tagged[0], "one cell tagged 'solution' glues SOLUTION_NAMES"
    first = next(
        c for c in cells if "remove-cell" in c["metadata"].get("tags", []) and "glue_numbers" in "".join(c["source"])
    )
    assert "SOLUTION_NAMES" in "".join(first["source"]), "the first glue cell leaves SOLUTION_NAMES out"


@pytest.mark.parametrize("module", list(CHAPTERS))
def test_every_number_is_a_plain_python_value(module):
    """myst-nb formats a glued value from its text: a numpy scalar's reads "np.float64(0.47)",
    which ``{glue:text}`name:.2f``` cannot format."""
    numbers = importlib.import_module(f"chapters.{module}").numbers()
    odd = {k: type(v).__name__ for k, v in numbers.items() if type(v) not in (int, float, str, bool, list)}
    odd |= {
        k: "list of " + type(v[0]).__name__
        for k, v in numbers.items()
        if type(v) is list and v and type(v[0]) not in (int, float, str)
    }
    assert not odd, f"{module}: {odd}"
