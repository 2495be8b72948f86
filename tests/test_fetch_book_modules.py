"""A chapter opened outside the repository gets the book's own modules beside it.

Every chapter imports ``book/chapters`` (what it says about its results) and chapter 1 also
``book/findings.py``. They belong to the book, not to the installed package, so the set-up
cell's Colab path runs ``quadlab fetch-results --book-modules .``, which copies them from a
clone or the repository's archive (:func:`quadlab.analysis.shipped.fetch_book_modules`).
"""

from __future__ import annotations

import io
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest
from helpers import assert_user_error, cli

from quadlab.analysis.shipped import fetch_book_modules

REPO = Path(__file__).resolve().parent.parent
BOOK = REPO / "book"


def _repository_archive(path: Path, kind: str, with_chapters: bool = True) -> Path:
    """An archive shaped like GitHub's: ``quadlab-main/...``, with modules and other files."""
    members = {
        "quadlab-main/book/findings.py": b"VERDICT = 'from the archive'\n",
        "quadlab-main/book/01_introduction.ipynb": b"{}",
        "quadlab-main/book/assignments/grade.py": b"raise SystemExit('not a book module')\n",
        "quadlab-main/book/chapters/deep/nested.py": b"raise SystemExit('not a book module')\n",
        "quadlab-main/quadlab/__init__.py": b"",
        "quadlab-main/results/run-a/manifest.json": b"{}",
    }
    if with_chapters:
        members["quadlab-main/book/chapters/__init__.py"] = b""
        members["quadlab-main/book/chapters/ch01.py"] = b"def numbers(results_dir=None):\n    return {'x': 1}\n"
    if kind == "zip":
        with zipfile.ZipFile(path, "w") as z:
            for name, data in members.items():
                z.writestr(name, data)
    else:
        with tarfile.open(path, "w:gz") as t:
            for name, data in members.items():
                info = tarfile.TarInfo(name)
                info.size = len(data)
                t.addfile(info, io.BytesIO(data))
    return path


def test_from_a_clone_it_copies_exactly_the_book_modules(tmp_path):
    written = fetch_book_modules(source=REPO, dest=tmp_path)
    expected = {p.name for p in (BOOK / "chapters").glob("*.py")}
    assert {p.name for p in (tmp_path / "chapters").iterdir()} == expected
    assert (tmp_path / "findings.py").read_bytes() == (BOOK / "findings.py").read_bytes()
    assert len(written) == len(expected) + 1
    assert not list(tmp_path.rglob(".*.partial")), "no half-written file is left"


@pytest.mark.parametrize("kind", ["zip", "tar.gz"])
def test_from_an_archive_only_the_modules_leave_it_and_they_import(tmp_path, kind):
    archive = _repository_archive(tmp_path / f"repo.{kind}", kind)
    dest = tmp_path / "notebook-folder"
    fetch_book_modules(source=archive, dest=dest)
    assert sorted(str(p.relative_to(dest)) for p in dest.rglob("*") if p.is_file()) == [
        "chapters/__init__.py",
        "chapters/ch01.py",
        "findings.py",
    ]
    # a kernel started in that folder imports them, as a chapter's glue cell does
    code = "from chapters import ch01; import findings; print(ch01.numbers()['x'], findings.VERDICT)"
    done = subprocess.run([sys.executable, "-c", code], cwd=dest, capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "1 from the archive"


def test_the_command_refuses_an_archive_without_the_book_in_one_line(tmp_path, capsys):
    archive = _repository_archive(tmp_path / "repo.zip", "zip", with_chapters=False)
    code, out, err = cli(
        capsys, "fetch-results", "--from", archive, "--to", tmp_path / "results", "--book-modules", tmp_path / "nb"
    )
    assert out.startswith("1 shipped runs copied into"), out
    assert_user_error(code, err, "fetch-results", "book/chapters")
    assert not (tmp_path / "nb").exists()


def _setup_source(url: str) -> str:
    sys.path.insert(0, str(REPO / "scripts"))
    try:
        from notebook_setup import setup_source
    finally:
        sys.path.remove(str(REPO / "scripts"))
    return setup_source(url)


def test_the_set_up_cell_fetches_them_on_the_install_path_only():
    source = _setup_source("https://github.com/OWNER/quadlab")
    # both install branches (results missing; results fetched before into the per-user folder)
    assert source.count('quadlab_command(["fetch-results", "--book-modules", "."])') == 2
    assert "if INSTALL and found == user_results_dir() and" in source


def test_with_the_repository_installed_the_cell_writes_nothing_beside_a_notebook(tmp_path):
    source = _setup_source("https://github.com/OWNER/quadlab").replace("INSTALL = False", "INSTALL = True")
    done = subprocess.run([sys.executable, "-c", source], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert list(tmp_path.iterdir()) == [], "the results of the editable install are found: nothing to fetch"
