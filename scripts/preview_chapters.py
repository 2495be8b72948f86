#!/usr/bin/env python3
"""Build a few chapters alone and report each page's height and checks (an author's tool).

Usage: python scripts/preview_chapters.py 06_trot_vs_gallop [09_two_learners ...] [--full]

The whole book takes minutes to build; while a chapter is being written only it matters.
This builds the index and the named chapters with a table of contents of their own into
_build/preview/<names>/ (quick mode unless --full) and opens them with the browser check,
which prints each page's height at 1280 px. Links to chapters left out are reported by
Sphinx as warnings, so the build here does not use -W: ``make book`` is the real build.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("chapters", nargs="+", help="chapter file names without .ipynb, e.g. 06_trot_vs_gallop")
    parser.add_argument("--full", action="store_true", help="full-length budgets (QUADLAB_QUICK=0)")
    args = parser.parse_args(argv)
    for name in args.chapters:
        if not (REPO / "book" / f"{name}.ipynb").exists() and not (REPO / "book" / f"{name}.md").exists():
            print(f"error: no chapter book/{name}.ipynb (or .md)", file=sys.stderr)
            return 2
    out = REPO / "_build" / "preview" / "+".join(args.chapters)
    out.mkdir(parents=True, exist_ok=True)
    toc = out / "_toc.yml"
    entries = "".join(f"      - file: book/{name}\n" for name in args.chapters)
    head = "format: jb-book\nroot: book/index\nparts:\n  - caption: Chapters\n    numbered: 1\n    chapters:\n"
    toc.write_text(head + entries)
    env = dict(os.environ, QUADLAB_BOOK_BUILD="1", QUADLAB_QUICK="0" if args.full else "1")
    env.pop("MPLBACKEND", None)
    env.setdefault("MUJOCO_GL", "egl")
    jb = Path(sys.executable).parent / "jupyter-book"
    build = [str(jb), "build", str(REPO), "--toc", str(toc), "--path-output", str(out), "-n", "--keep-going", "--all"]
    if subprocess.run(build, env=env, cwd=REPO).returncode != 0:
        return 1
    pages = [f"book/{name}.html" for name in args.chapters]
    check = [sys.executable, str(REPO / "scripts" / "browser_check.py"), str(out / "_build" / "html")]
    for page in pages:
        check += ["--page", page]
    return subprocess.run(check, cwd=REPO).returncode


if __name__ == "__main__":
    sys.exit(main())
