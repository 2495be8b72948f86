"""The student edition: the book's sources with every exercise solution removed, and nothing else."""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("student_edition", ROOT / "scripts" / "student_edition.py")
student = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(student)


def test_a_solution_block_goes_and_the_text_around_it_stays():
    text = (
        "**1. A question.** Why?\n\n"
        "```{admonition} Solution\n:class: dropdown\n\nBecause.\n```\n\n"
        "**2. Another.**\n\n"
        "````{admonition} Solution\n:class: dropdown\n\n```python\nprint(1)\n```\n````\n"
        "```{admonition} Note\nKeep me.\n```\n"
    )
    stripped, n = student.strip_solutions(text)
    assert n == 2
    assert "Because" not in stripped and "print(1)" not in stripped
    assert "**1. A question.** Why?" in stripped and "**2. Another.**" in stripped
    assert "```{admonition} Note\nKeep me.\n```" in stripped


def test_the_stripped_book_has_no_solutions_and_every_exercise(tmp_path):
    removed = student.write_sources(tmp_path / "src")
    for chapter in sorted((ROOT / "book").glob("*.ipynb")):
        original = json.loads(chapter.read_text())
        copy = json.loads((tmp_path / "src" / "book" / chapter.name).read_text())
        solutions = sum("".join(c["source"]).count("{admonition} Solution") for c in original["cells"])
        assert solutions > 0, f"{chapter.name} has exercises with solutions"
        assert removed[f"book/{chapter.name}"] == solutions
        assert len(copy["cells"]) == len(original["cells"])
        text = "\n".join("".join(c["source"]) for c in copy["cells"])
        assert "Solution" not in text.replace("solution", "")
        assert "## Exercises" in text
        for before, after in zip(original["cells"], copy["cells"]):
            if before["cell_type"] == "code":
                assert before["source"] == after["source"]
    config = (tmp_path / "src" / "_config.yml").read_text()
    assert "(student edition)" in config
    assert not (tmp_path / "src" / "book" / "assignments" / "solutions").exists()
