"""The student edition: the book's sources with every exercise solution removed, and nothing else.

"Removed" covers what a solution quotes: the text of its block, the glue names only it uses,
the numbers only it writes, and the cells (tagged ``solution``) that compute those numbers.
The handed-out notebooks are checked here; the built student pages when they exist.
"""

import html
import importlib.util
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("student_edition", ROOT / "scripts" / "student_edition.py")
student = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(student)

CHAPTERS = sorted((ROOT / "book").glob("[0-9][0-9]_*.ipynb"))
STUDENT_HTML = ROOT / "_build" / "student" / "html"
FULL_HTML = ROOT / "_build" / "html"

# The test's own readers of the sources (not the script's), so that a mistake in one is not
# repeated in the other.
_GLUE_USE = re.compile(r"\{glue(?::\w*)?\}(?:`|\s+)([A-Za-z_][\w-]*)")
_NUMBER = re.compile(r"(?<![\w.,])\d{1,3}(?:,\d{3})+(?:\.\d+)?(?![\w,]*\d)|(?<![\w.,])\d+(?:\.\d+)?(?![\w.]*\d)")
_LEAK_SENTENCES = ("(hidden) cell", "solutions below", "solutions are computed")


def _solution_blocks(text: str) -> list[str]:
    """The ``{admonition} Solution`` blocks of a markdown text, each up to its own closing fence."""
    blocks, lines, i = [], text.split("\n"), 0
    while i < len(lines):
        opening = re.match(r"(`{3,}|:{3,})\{admonition\} Solution", lines[i])
        if not opening:
            i += 1
            continue
        end = next(j for j in range(i + 1, len(lines)) if lines[j].rstrip() == opening.group(1))
        blocks.append("\n".join(lines[i : end + 1]))
        i = end + 1
    return blocks


def _distinctive(number: str) -> bool:
    """Three digits or more (a leading "0." not counted): 0.089, 12.5, 400; not 0.5 or 12."""
    digits = re.sub(r"\D", "", number.removeprefix("0."))
    return len(digits) >= 3


def _quoted(nb: dict) -> dict:
    """What the solutions of a full-edition notebook quote, and what its other text says."""
    solutions, markdown_rest, code_rest, cells = [], [], [], []
    for cell in nb["cells"]:
        text = "".join(cell["source"])
        if cell["cell_type"] == "markdown":
            blocks = _solution_blocks(text)
            solutions += blocks
            for block in blocks:
                text = text.replace(block, "")
            markdown_rest.append(text)
        elif "solution" in cell["metadata"].get("tags", []):
            cells.append(cell)
        else:
            code_rest.append(text)
    rest = "\n".join(markdown_rest + code_rest)
    names = {n for block in solutions for n in _GLUE_USE.findall(block)} - set(
        _GLUE_USE.findall("\n".join(markdown_rest))
    )
    numbers = {n for block in solutions for n in _NUMBER.findall(block)} - set(_NUMBER.findall(rest))
    lines = {line.strip() for block in solutions for line in block.split("\n")[2:-1]}
    lines = {line for line in lines if len(line) >= 30 and line not in rest}
    return {"blocks": solutions, "names": names, "numbers": numbers, "lines": lines, "cells": cells}


def _leaks(quoted: dict, text: str) -> list[str]:
    """What of a notebook's solutions ``text`` (a stripped notebook's file, or any text) still holds."""
    try:
        cells = json.loads(text)["cells"]
    except (ValueError, TypeError, KeyError):
        cells = [{"source": [text]}]
    plain = "\n".join("".join(c["source"]) for c in cells)
    ids = {c.get("id") for c in cells}
    numbers = set(_NUMBER.findall(plain))
    found = [
        f"glue name {n}" for n in sorted(quoted["names"]) if re.search(rf"(?<![\w-]){re.escape(n)}(?![\w-])", plain)
    ]
    found += [f"number {n}" for n in sorted(quoted["numbers"] & numbers)]
    found += [f"solution line {line[:40]!r}" for line in sorted(quoted["lines"]) if line in plain]
    for cell in quoted["cells"]:
        if cell.get("id") in ids:
            found.append(f"solution cell {cell['id']}")
        first, _, body = "".join(cell["source"]).partition("\n")
        if body.strip() and body.strip() in plain:
            found.append(f"the code of solution cell {cell.get('id')} ({first.strip()!r})")
    found += [f"the sentence {s!r}" for s in _LEAK_SENTENCES if s in plain]
    if re.search(r"\{admonition\}\s*Solution", plain):
        found.append("a Solution block")
    return found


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


def _notebook(tmp_path, *cells) -> Path:
    path = tmp_path / "nb.ipynb"
    path.write_text(json.dumps({"cells": list(cells), "metadata": {}, "nbformat": 4, "nbformat_minor": 5}))
    return path


def _md(text):
    return {"cell_type": "markdown", "id": "md", "metadata": {}, "source": [text]}


def _code(cid, text, tags=()):
    return {"cell_type": "code", "id": cid, "metadata": {"tags": list(tags)}, "source": [text], "outputs": []}


QUESTION = (
    "Speed {glue:text}`speed:.1f`?\n\n```{admonition} Solution\n:class: dropdown\n\n{glue:text}`answer:.2f`.\n```\n"
)


def test_solution_cells_go_and_a_cell_that_would_leak_or_starve_the_text_stops_the_strip(tmp_path):
    path = _notebook(
        tmp_path,
        _code("public", 'glue("speed", 3.0, display=False)'),
        _code("secret", 'glue("answer", 0.37, display=False)', ["remove-cell", "solution"]),
        _md(QUESTION),
    )
    assert student.strip_notebook(path) == (1, 1)
    kept = json.loads(path.read_text())["cells"]
    assert [c["id"] for c in kept] == ["public", "md"]
    assert "answer" not in path.read_text() and "{glue:text}`speed:.1f`" in path.read_text()

    untagged = _notebook(tmp_path, _code("c1", 'glue("answer", 0.37)', ["remove-cell"]), _md(QUESTION))
    with pytest.raises(SystemExit, match=r"cell c1 glues answer, which only solutions quote; .*tagged 'solution'"):
        student.strip_notebook(untagged)
    overtagged = _notebook(tmp_path, _code("c2", 'glue("speed", 3.0)', ["solution"]), _md(QUESTION))
    with pytest.raises(SystemExit, match=r"cell c2 is tagged 'solution' but glues speed, which the text outside"):
        student.strip_notebook(overtagged)


def test_the_leak_finder_finds_each_kind_of_leak():
    nb = {"cells": [_code("secret", 'x = 1\nglue("answer", 0.372, display=False)', ["solution"]), _md(QUESTION)]}
    nb["cells"][1]["source"] = [
        QUESTION.replace("{glue:text}`answer:.2f`.", "It is 0.372 m, which the text never says.")
    ]
    quoted = _quoted(nb)
    assert quoted["numbers"] == {"0.372"} and quoted["cells"] and quoted["lines"]
    assert _leaks(quoted, json.dumps({"cells": [_md("Speed?")]})) == []
    assert _leaks(quoted, "0.3721 and 10.372 are other numbers") == []
    assert _leaks(quoted, "so 0.372.") == ["number 0.372"]
    assert _leaks(quoted, json.dumps({"cells": nb["cells"][:1]})) == [
        "number 0.372",
        "solution cell secret",
        "the code of solution cell secret ('x = 1')",
    ]
    assert _leaks({**quoted, "names": {"answer"}}, "glue('answer')")[0] == "glue name answer"
    assert _leaks(quoted, "The numbers in the solutions are computed by the (hidden) cell below.") == [
        "the sentence '(hidden) cell'",
        "the sentence 'solutions are computed'",
    ]


def test_the_handed_out_notebooks_hold_no_solution_nor_what_it_quotes(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(student, "OUT", tmp_path / "student")
    assert student.main(["--no-build"]) == 0
    assert re.fullmatch(r"removed \d+ solutions and \d+ solution cells from \d+ files\n", capsys.readouterr().out)
    handed_out = tmp_path / "student" / "notebooks"
    assert not (handed_out / "assignments" / "solutions").exists()
    totals = {"names": 0, "numbers": 0, "lines": 0, "cells": 0}
    for chapter in CHAPTERS:
        original = json.loads(chapter.read_text())
        quoted = _quoted(original)
        assert quoted["blocks"], f"{chapter.name} has exercises with solutions"
        if quoted["names"]:
            assert quoted["cells"], f"{chapter.name}: its solutions glue numbers, so some cell is tagged 'solution'"
        for key in totals:
            totals[key] += len(quoted[key])
        text = (handed_out / chapter.name).read_text()
        assert _leaks(quoted, text) == [], f"{chapter.name} (handed out) still holds what its solutions quote"
        copy = json.loads(text)
        assert "## Exercises" in text
        kept = [c for c in original["cells"] if "solution" not in c["metadata"].get("tags", [])]
        assert [c.get("id") for c in copy["cells"]] == [c.get("id") for c in kept], "only solution cells go"
        for before, after in zip(kept, copy["cells"]):
            if before["cell_type"] == "code":
                assert before["source"] == after["source"]
    # the test has something to find: glued names and numbers and solution cells exist
    assert all(n > 0 for n in totals.values()), totals
    config = (tmp_path / "student" / "src" / "_config.yml").read_text()
    assert "(student edition)" in config


# ---------------------------------------------------------------- the built student pages


def _text(page: str) -> str:
    page = re.sub(r"<(script|style)\b.*?</\1>", " ", page, flags=re.S)
    return html.unescape(re.sub(r"<[^>]+>", " ", page))


def _split_solutions(page: str) -> tuple[list[str], str]:
    """A built page's Solution admonitions (as text) and the rest of its text."""
    solutions, rest, pos = [], [], 0
    opening = re.compile(r'<div class="[^"]*\badmonition\b[^"]*">\s*<p class="admonition-title">\s*Solution\b')
    for m in opening.finditer(page):
        if m.start() < pos:
            continue  # nested in the previous solution
        depth, end = 0, len(page)
        for tag in re.finditer(r"<div\b|</div>", page[m.start() :]):
            depth += 1 if tag.group(0) == "<div" else -1
            if depth == 0:
                end = m.start() + tag.end()
                break
        rest.append(page[pos : m.start()])
        solutions.append(_text(page[m.start() : end]))
        pos = end
    rest.append(page[pos:])
    return solutions, _text("".join(rest))


def _prose(page: str) -> str:
    """A student page's text without code and cell outputs, which differ from build to build."""
    page = re.sub(r"<pre\b.*?</pre>", " ", page, flags=re.S)
    return _text(page)


def page_leaks(full_page: str, student_page: str) -> list[str]:
    """The distinctive numbers only the full page's solutions show that the student page shows."""
    solutions, rest = _split_solutions(full_page)
    found = [] if not _split_solutions(student_page)[0] else ["a Solution admonition"]
    secret = {n for s in solutions for n in _NUMBER.findall(s) if _distinctive(n)} - set(_NUMBER.findall(rest))
    shown = set(_NUMBER.findall(_prose(student_page)))
    return found + [f"number {n}" for n in sorted(secret & shown)]


def test_the_page_leak_finder_finds_a_solutions_number():
    solution = (
        '<div class="dropdown admonition"><p class="admonition-title">Solution</p><p>It is 0.372 kg, {}.</p></div>'
    )
    full = f"<p>Mass 52.3 kg.</p>{solution.format('<div>or 12.75</div>')}<p>Next 41.5.</p>"
    assert _split_solutions(full)[1].split() == ["Mass", "52.3", "kg.", "Next", "41.5."]
    assert page_leaks(full, "<p>Mass 52.3 kg.</p><p>Next 41.5.</p>") == []
    assert page_leaks(full, "<p>Mass 52.3 kg, 12.75 of it</p><pre>0.372</pre>") == ["number 12.75"]
    assert page_leaks(full, full) == ["a Solution admonition", "number 0.372", "number 12.75"]


def _built(folder: Path, pattern: str) -> Path | None:
    return next(iter(sorted(folder.glob(pattern))), None)


@pytest.mark.skipif(not STUDENT_HTML.is_dir(), reason="no student edition built (make book-student)")
def test_the_built_student_pages_and_their_downloads_hold_no_solution():
    for chapter in CHAPTERS:
        page = _built(STUDENT_HTML, f"**/{chapter.stem}.html")
        assert page is not None, f"{chapter.stem}.html is missing from {STUDENT_HTML}"
        if (full := _built(FULL_HTML, f"**/{chapter.stem}.html")) is not None:
            assert page_leaks(full.read_text(), page.read_text()) == [], f"{page} shows what only solutions show"
        else:
            assert not _split_solutions(page.read_text())[0], f"{page} shows a Solution admonition"
        # the notebook the page offers for download
        source = _built(STUDENT_HTML / "_sources", f"**/{chapter.name}")
        assert source is not None, f"the page offers no {chapter.name} ({STUDENT_HTML / '_sources'})"
        quoted = _quoted(json.loads(chapter.read_text()))
        assert _leaks(quoted, source.read_text()) == [], f"{source} still holds what its solutions quote"
