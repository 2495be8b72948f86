"""Build the student edition of the book: every chapter without its exercise solutions.

    python scripts/student_edition.py            # build into _build/student/html
    python scripts/student_edition.py --no-build # only write the stripped sources

The solutions are the chapters' ``{admonition} Solution`` blocks, the code cells tagged
``solution`` that compute the numbers those blocks quote, and the assignments' ``solutions/``
folder. The edition is built from a stripped copy of the book's sources in
``_build/student/src``, so that the HTML pages and the notebooks a reader downloads or opens
from them hold no solution either; the stripped notebooks are also left in
``_build/student/notebooks`` to hand out. The full edition (``make book``) keeps them.

Why not sphinx-exercise's ``hide_solutions``: it hides solutions from the HTML only, and it
would need every exercise rewritten as labelled directives; stripping the sources is a
dozen lines and also covers the notebooks themselves.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "_build" / "student"
# A solution block: a fence of three or more backticks or colons opening an admonition
# titled "Solution", up to the same fence on a line of its own. MyST needs a longer outer
# fence for any nested one, so the first matching closing fence is the block's own.
_SOLUTION = re.compile(r"^(?P<fence>`{3,}|:{3,})\{admonition\} Solution[^\n]*\n.*?^(?P=fence)[ \t]*$\n?", re.M | re.S)
_SKIPPED = {"_build", ".ipynb_checkpoints", "__pycache__", "solutions"}
#: The cell tag of a code cell that computes numbers only the solutions quote.
SOLUTION_TAG = "solution"
# A glue reference in markdown: the roles {glue}`name`, {glue:text}`name:.2f`, ... and the
# directives ```{glue:figure} name.
_GLUE_USE = re.compile(r"\{glue(?::\w*)?\}(?:`|[ \t]+)([A-Za-z_][\w-]*)")
_GLUE_DEF = re.compile(r"\bglue\(\s*[\"']([^\"']+)[\"']")


def strip_solutions(text: str) -> tuple[str, int]:
    """``text`` without its solution blocks, and how many there were."""
    return _SOLUTION.subn("", text)


def glue_uses(nb: dict) -> tuple[set[str], set[str]]:
    """The glue names a notebook's solution blocks quote, and those the rest of its text quotes."""
    in_solutions: set[str] = set()
    elsewhere: set[str] = set()
    for cell in nb["cells"]:
        if cell["cell_type"] == "markdown":
            text = "".join(cell["source"])
            for block in _SOLUTION.finditer(text):
                in_solutions.update(_GLUE_USE.findall(block.group(0)))
            elsewhere.update(_GLUE_USE.findall(strip_solutions(text)[0]))
    return in_solutions, elsewhere


def is_solution_cell(cell: dict) -> bool:
    return cell["cell_type"] == "code" and SOLUTION_TAG in cell.get("metadata", {}).get("tags", [])


def strip_notebook(path: Path) -> tuple[int, int]:
    """Remove a notebook's solution blocks and its solution cells in place; return how many of
    each. A cell left behind that still glues a number only the solutions quote is an error:
    the student could run it (or read it in the downloaded notebook) to get the answer."""
    nb = json.loads(path.read_text())
    in_solutions, public = glue_uses(nb)
    secret = in_solutions - public
    kept, blocks = [], 0
    for cell in nb["cells"]:
        glued = set(_GLUE_DEF.findall("".join(cell["source"]))) if cell["cell_type"] == "code" else set()
        if is_solution_cell(cell):
            if needed := sorted(glued & public):
                # without it the student edition's text would quote a number nobody glues
                raise SystemExit(
                    f"{path.name}: cell {cell.get('id', '?')} is tagged {SOLUTION_TAG!r} but glues "
                    f"{', '.join(needed)}, which the text outside the solutions quotes; move those to an untagged cell"
                )
            continue
        if cell["cell_type"] == "markdown":
            text, n = strip_solutions("".join(cell["source"]))
            if n:
                cell["source"] = text.splitlines(keepends=True)
                blocks += n
        elif leaked := sorted(secret & glued):
            raise SystemExit(
                f"{path.name}: cell {cell.get('id', '?')} glues {', '.join(leaked)}, which only solutions quote; "
                f"move those glue() calls to a cell tagged {SOLUTION_TAG!r}"
            )
        kept.append(cell)
    cells = len(nb["cells"]) - len(kept)
    nb["cells"] = kept
    path.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")
    return blocks, cells


def write_sources(dest: Path) -> dict[str, tuple[int, int]]:
    """Copy the book's sources to ``dest`` and strip them; return, per file, the solution
    blocks and the solution cells removed."""
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    shutil.copytree(ROOT / "book", dest / "book", ignore=lambda _, names: [n for n in names if n in _SKIPPED])
    shutil.copy2(ROOT / "_toc.yml", dest / "_toc.yml")
    config = (ROOT / "_config.yml").read_text()
    title = re.search(r'^title: "(.*)"$', config, re.M)
    if title is None:
        raise SystemExit("_config.yml has no quoted title line")
    config = config.replace(title.group(0), f'title: "{title.group(1)} (student edition)"')
    (dest / "_config.yml").write_text(config)
    removed = {}
    for path in sorted((dest / "book").rglob("*")):
        if path.suffix == ".ipynb":
            removed[str(path.relative_to(dest))] = strip_notebook(path)
        elif path.suffix == ".md":
            text, n = strip_solutions(path.read_text())
            path.write_text(text)
            removed[str(path.relative_to(dest))] = (n, 0)
    leftover = [p for p in (dest / "book").rglob("*.ipynb") if "{admonition} Solution" in p.read_text()]
    if leftover:
        raise SystemExit(f"solutions left in {', '.join(map(str, leftover))}: their fences did not match")
    return removed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-build", action="store_true", help="write the stripped sources only")
    args = parser.parse_args(argv)
    src = OUT / "src"
    removed = write_sources(src)
    notebooks = OUT / "notebooks"
    if notebooks.exists():
        shutil.rmtree(notebooks)
    notebooks.mkdir(parents=True)
    for path in (src / "book").rglob("*.ipynb"):
        target = notebooks / path.relative_to(src / "book")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target)
    blocks, cells = (sum(n[i] for n in removed.values()) for i in (0, 1))
    files = sum(1 for n in removed.values() if any(n))
    print(f"removed {blocks} solutions and {cells} solution cells from {files} files")
    if args.no_build:
        return 0
    jb = Path(sys.executable).with_name("jupyter-book")
    subprocess.run([str(jb), "build", str(src), "-W", "-n", "--keep-going", "--all"], check=True)
    html = OUT / "html"
    if html.exists():
        shutil.rmtree(html)
    (src / "_build" / "html").rename(html)
    print(f"student edition: {html / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
