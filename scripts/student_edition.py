"""Build the student edition of the book: every chapter without its exercise solutions.

    python scripts/student_edition.py            # build into _build/student/html
    python scripts/student_edition.py --no-build # only write the stripped sources

The solutions are the chapters' ``{admonition} Solution`` blocks (and the assignments'
``solutions/`` folder). The edition is built from a stripped copy of the book's sources in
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


def strip_solutions(text: str) -> tuple[str, int]:
    """``text`` without its solution blocks, and how many there were."""
    return _SOLUTION.subn("", text)


def strip_notebook(path: Path) -> int:
    """Remove the solution blocks from a notebook's markdown cells in place; return the count."""
    nb = json.loads(path.read_text())
    removed = 0
    for cell in nb["cells"]:
        if cell["cell_type"] != "markdown":
            continue
        text, n = strip_solutions("".join(cell["source"]))
        if n:
            cell["source"] = text.splitlines(keepends=True)
            removed += n
    path.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")
    return removed


def write_sources(dest: Path) -> dict[str, int]:
    """Copy the book's sources to ``dest`` and strip them; return solutions removed per file."""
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
            removed[str(path.relative_to(dest))] = n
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
    print(f"removed {sum(removed.values())} solutions from {sum(1 for n in removed.values() if n)} files")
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
