"""Checks on the book's source files and on the single source of versions.

These guard against the usual ways executable books rot: notebooks committed with stale
outputs, chapters that silently drop out of the table of contents, citations to missing
bibliography entries, and version pins copied into several files that drift apart.
"""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from importlib import metadata
from pathlib import Path

import nbformat
import pytest
import yaml
from packaging.version import Version

ROOT = Path(__file__).resolve().parent.parent
BOOK = ROOT / "book"
TOC = ROOT / "_toc.yml"
BIB = BOOK / "references.bib"
REQUIREMENTS = ROOT / "requirements.txt"
SOURCE_SUFFIXES = (".ipynb", ".md")
#: Files under book/ that are not pages of the book.
NOT_CHAPTERS = {"README.md"}

#: A {cite} role (any variant, e.g. {cite:t}); one written inside inline code (`{cite}`) is not a citation.
CITE_ROLE = re.compile(r"(?<!`)\{cite(?::[a-z]+)?\}`([^`]*)`")
PIN = re.compile(
    r"^(?P<name>[A-Za-z0-9][A-Za-z0-9._-]*)(\[[A-Za-z0-9._,-]+\])?==(?P<version>[A-Za-z0-9.+!_-]+)"
    r"(\s*;\s*[^#]+)?(\s+#.*)?$"
)


def _notebooks() -> list[Path]:
    return sorted(p for p in BOOK.rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts)


def _book_sources() -> list[Path]:
    return sorted(
        p
        for p in BOOK.rglob("*")
        if p.suffix in SOURCE_SUFFIXES
        and ".ipynb_checkpoints" not in p.parts
        and "_build" not in p.parts
        and "assignments" not in p.parts  # handed out and graded (make grade), not built as pages
    )


def _toc_entries() -> list[str]:
    data = yaml.safe_load(TOC.read_text())
    assert data.get("format") == "jb-book", "_toc.yml must use format: jb-book"
    entries: list[str] = []

    def walk(node):
        if isinstance(node, dict):
            for key in ("root", "file"):
                if key in node:
                    entries.append(str(node[key]))
            for value in node.values():
                if isinstance(value, (dict, list)):
                    walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(data)
    return entries


def _stem(entry: str) -> str:
    return re.sub(r"\.(ipynb|md|rst)$", "", entry)


def _requirement_lines() -> list[str]:
    lines = []
    for raw in REQUIREMENTS.read_text().splitlines():
        line = raw.strip()
        if line and not line.startswith("#"):
            lines.append(line)
    return lines


def _normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


# ------------------------------------------------------------------ notebooks


def test_there_are_notebooks():
    assert _notebooks(), "no notebooks under book/"


#: First line of a cell whose outputs nbval compares (pytest --nbval-lax).
CHECK_MARKER = "# NBVAL_CHECK_OUTPUT"
#: Most characters of stored reference output one checked cell may hold.
MAX_REFERENCE_CHARS = 2000


def _is_checked(cell) -> bool:
    return cell.cell_type == "code" and cell.source.lstrip().startswith(CHECK_MARKER)


def _reference_problems(cell) -> list[str]:
    """What is wrong with a checked cell's stored outputs (empty list: nothing)."""
    problems, size = [], 0
    for out in cell.get("outputs", []):
        kind = out.get("output_type")
        if kind == "stream":
            size += len(out.get("text", ""))
        elif kind == "execute_result" and set(out.get("data", {})) == {"text/plain"}:
            size += len(out["data"]["text/plain"])
        else:
            problems.append(f"a {kind} output with {sorted(out.get('data', {}))} (only text is allowed)")
    if size > MAX_REFERENCE_CHARS:
        problems.append(f"{size} characters of output (at most {MAX_REFERENCE_CHARS})")
    return problems


@pytest.mark.parametrize("path", _notebooks(), ids=lambda p: p.name)
def test_notebook_committed_without_outputs(path):
    """Notebooks are committed without outputs, except the small plain-text reference
    outputs of '# NBVAL_CHECK_OUTPUT' cells, which nbval compares against
    (scripts/refresh_notebook_outputs.py stores exactly those)."""
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    dirty = [
        i
        for i, cell in enumerate(nb.cells)
        if cell.cell_type == "code"
        and not _is_checked(cell)
        and (cell.get("outputs") or cell.get("execution_count") is not None)
    ]
    assert not dirty, (
        f"{path.name}: code cells {dirty} have outputs or execution counts; clear them "
        f"(python scripts/refresh_notebook_outputs.py {path.relative_to(ROOT)} keeps only the "
        f"reference outputs of NBVAL_CHECK_OUTPUT cells)"
    )
    bad = {i: _reference_problems(cell) for i, cell in enumerate(nb.cells) if _is_checked(cell)}
    bad = {i: p for i, p in bad.items() if p}
    assert not bad, f"{path.name}: checked cells with outputs nbval should not compare: {bad}"
    unrun = [
        i
        for i, cell in enumerate(nb.cells)
        if _is_checked(cell) and cell.get("outputs") and cell.get("execution_count") is None
    ]
    assert not unrun, (
        f"{path.name}: checked cells {unrun} store outputs without an execution count; nbval "
        f"rejects that ('Unrun reference cell has outputs')"
    )


@pytest.mark.parametrize("path", _notebooks(), ids=lambda p: p.name)
def test_notebook_cell_ids_are_unique(path):
    """nbformat renames a repeated cell id with a warning on every read (and the book build
    treats warnings as errors), so the ids are checked in the raw file."""
    ids = [cell.get("id") for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]]
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    assert not repeated, f"{path.name}: cell ids used more than once: {repeated}"


@pytest.mark.parametrize("path", _notebooks(), ids=lambda p: p.name)
def test_notebook_kernel_and_title(path):
    nb = nbformat.read(path, as_version=4)
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3", (
        f"{path.name}: kernelspec must be python3 (the kernel jupyter-book and nbval start)"
    )
    first = nb.cells[0] if nb.cells else None
    assert first is not None and first.cell_type == "markdown" and first.source.startswith("# "), (
        f"{path.name}: the first cell must be a markdown cell starting with the '# ' page title"
    )


@pytest.mark.parametrize("path", _notebooks(), ids=lambda p: p.name)
def test_checked_cells_assert_their_result(path):
    """nbval compares a '# NBVAL_CHECK_OUTPUT' cell only against the outputs stored in the
    notebook, and skips the comparison for a cell that was never run (execution_count None).
    A reference exists only after scripts/refresh_notebook_outputs.py has stored it, and the
    book build compares nothing, so such a cell must also assert the value it prints."""
    nb = nbformat.read(path, as_version=4)
    unchecked = [
        i
        for i, cell in enumerate(nb.cells)
        if cell.cell_type == "code"
        and cell.source.lstrip().startswith("# NBVAL_CHECK_OUTPUT")
        and not re.search(r"^\s*assert\b", cell.source, re.MULTILINE)
    ]
    assert not unchecked, (
        f"{path.name}: cells {unchecked} are marked NBVAL_CHECK_OUTPUT but contain no assert; "
        f"without a stored reference nbval has nothing to compare, so assert the result"
    )


# ------------------------------------------------------------------ table of contents


def test_toc_entries_exist():
    missing = []
    for entry in _toc_entries():
        stem = ROOT / _stem(entry)
        if not any(stem.with_suffix(s).exists() for s in SOURCE_SUFFIXES + (".rst",)):
            missing.append(entry)
    assert not missing, f"_toc.yml lists files that do not exist: {missing}"


def test_toc_has_no_duplicates():
    entries = [_stem(e) for e in _toc_entries()]
    assert len(entries) == len(set(entries)), f"_toc.yml lists a file twice: {entries}"


def test_every_chapter_is_in_toc():
    listed = {_stem(e) for e in _toc_entries()}
    unlisted = [
        p.relative_to(ROOT).as_posix()
        for p in _book_sources()
        if p.name not in NOT_CHAPTERS and p.relative_to(ROOT).with_suffix("").as_posix() not in listed
    ]
    assert not unlisted, (
        f"chapters under book/ missing from _toc.yml (only_build_toc_files would silently skip them): {unlisted}"
    )


def test_no_chapter_exists_twice():
    stems: dict[str, list[str]] = {}
    for p in _book_sources():
        stems.setdefault(p.with_suffix("").as_posix(), []).append(p.name)
    twins = {k: v for k, v in stems.items() if len(v) > 1}
    assert not twins, f"the same page exists as both .md and .ipynb (keep one): {twins}"


#: The subpackages the API reference documents, one page each (book/api/<name>.md).
API_PACKAGES = ("sim", "measure", "runs", "analysis", "studies", "util")
AUTOMODULE = re.compile(r"^\.\. automodule:: (\S+)", re.M)


def test_api_reference_documents_every_module_and_is_in_toc():
    """Each subpackage has its page, listed in _toc.yml after the glossary and before the
    bibliography, and the page has an automodule for the package and for each of its modules
    (a new module must be added to its page, or it would be missing from the reference)."""
    order = [_stem(e) for e in _toc_entries()]
    api_pages = [e for e in order if e.startswith("book/api/")]
    assert sorted(api_pages) == sorted(f"book/api/{name}" for name in API_PACKAGES), api_pages
    tail = ["book/teaching", "book/lectures", "book/glossary", "book/api", *api_pages, "book/bibliography"]
    assert order[-len(tail) :] == tail, f"_toc.yml should end with {tail}, got {order[-len(tail) :]}"
    problems = []
    for name in API_PACKAGES:
        page = BOOK / "api" / f"{name}.md"
        documented = set(AUTOMODULE.findall(page.read_text())) if page.exists() else set()
        modules = {f"quadlab.{name}"} | {
            f"quadlab.{name}.{m.stem}" for m in (ROOT / "quadlab" / name).glob("*.py") if not m.name.startswith("_")
        }
        if modules - documented:
            problems.append(f"{page.relative_to(ROOT)} lacks an automodule for {sorted(modules - documented)}")
        if documented - modules:
            problems.append(
                f"{page.relative_to(ROOT)} documents modules that do not exist: {sorted(documented - modules)}"
            )
    assert not problems, problems


# ------------------------------------------------------------------ bibliography


def _bib_keys() -> set[str]:
    from pybtex.database import parse_file

    return set(parse_file(str(BIB)).entries.keys())  # raises on syntax errors / duplicates


def _cited_keys() -> dict[str, set[str]]:
    cited: dict[str, set[str]] = {}
    for path in _book_sources():
        if path.suffix == ".ipynb":
            nb = nbformat.read(path, as_version=4)
            text = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
        else:
            text = path.read_text()
        for match in CITE_ROLE.finditer(text):
            for key in match.group(1).split(","):
                if key.strip():
                    cited.setdefault(key.strip(), set()).add(path.name)
    return cited


def test_bibliography_parses():
    assert "chai2021gait" in _bib_keys(), "the reproduced paper must be in references.bib"


def test_every_citation_is_in_bibliography():
    keys = _bib_keys()
    missing = {k: sorted(v) for k, v in _cited_keys().items() if k not in keys}
    assert not missing, f"cited keys missing from book/references.bib: {missing}"


def test_the_paper_is_cited():
    assert "chai2021gait" in _cited_keys()


# ------------------------------------------------------------------ versions


def test_requirements_are_exact_pins():
    bad = [line for line in _requirement_lines() if not PIN.match(line)]
    assert not bad, f"requirements.txt must hold only exact 'name==version' pins: {bad}"


def test_requirements_have_no_duplicates():
    names = [_normalise(PIN.match(line).group("name")) for line in _requirement_lines() if PIN.match(line)]
    dupes = sorted({n for n in names if names.count(n) > 1})
    assert not dupes, f"requirements.txt pins these twice: {dupes}"


def test_installed_versions_match_requirements():
    """The environment running the tests is the one requirements.txt describes (a local
    build label such as torch's ``+cpu`` is accepted when the pin names none, as pip does)."""
    wrong = []
    for line in _requirement_lines():
        match = PIN.match(line)
        if not match or (";" in line):
            continue  # markers: may not apply to this platform
        name, version = match.group("name"), match.group("version")
        try:
            installed = metadata.version(name)
        except metadata.PackageNotFoundError:
            wrong.append(f"{name} not installed")
            continue
        if Version(installed).public != Version(version).public or (
            Version(version).local and Version(installed).local != Version(version).local
        ):
            wrong.append(f"{name}: pinned {version}, installed {installed}")
    assert not wrong, f"environment differs from requirements.txt (rerun make env): {wrong}"


def test_pyproject_has_no_pins():
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    specs = list(project.get("dependencies", []))
    for extra in project.get("optional-dependencies", {}).values():
        specs.extend(extra)
    pinned = [s for s in specs if "==" in s]
    assert not pinned, f"pyproject.toml must give ranges only; exact pins live in requirements.txt: {pinned}"


def test_environment_yml_installs_from_requirements():
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    assert env["name"] == "quadlab"
    assert "conda-forge" in env["channels"]
    deps = env["dependencies"]
    assert "python=3.11" in deps and "pip" in deps
    pip_sections = [d["pip"] for d in deps if isinstance(d, dict) and "pip" in d]
    assert len(pip_sections) == 1, "environment.yml needs exactly one pip: section"
    pip = [s.strip() for s in pip_sections[0]]
    assert "-r requirements.txt" in pip and "-e ." in pip, pip
    extra = [s for s in pip if s not in ("-r requirements.txt", "-e .")]
    conda_pkgs = [d for d in deps if isinstance(d, str) and d not in ("python=3.11", "pip")]
    assert not extra and not conda_pkgs, (
        f"environment.yml must not name packages of its own (versions come only from "
        f"requirements.txt): {extra + conda_pkgs}"
    )


def _grader():
    spec = importlib.util.spec_from_file_location("grade", BOOK / "assignments" / "grade.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("grade", module)  # its dataclasses look their module up there
    spec.loader.exec_module(sys.modules["grade"])
    return sys.modules["grade"]


def test_teaching_page_counts_the_grader_s_checks():
    """The teaching page's assignment table and its example score name each assignment's
    real number of checks (they were stale once: "3/7 checks pass" matched no assignment)."""
    text = (BOOK / "teaching.md").read_text()
    checks = {name: len(found) for name, found in _grader().CHECKS.items()}
    table = dict(re.findall(r"^\| A\d `(a\d_\w+)` \| (\d+) \|", text, re.M))
    assert {name: int(n) for name, n in table.items()} == checks
    for name, passed, total in re.findall(r"`(a\d_\w+): (\d+)/(\d+) checks pass`", text):
        assert int(total) == checks[name] and int(passed) < int(total), f"example score {name}: {passed}/{total}"


def test_teaching_page_times_come_from_the_build():
    """No execution time is typed into the teaching page: the times are the {chapter-times}
    table that the build measures (book/_ext/chapter_times.py)."""
    text = (BOOK / "teaching.md").read_text()
    assert "```{chapter-times}" in text
    typed = re.findall(r"about \d+ (?:minutes|min)\b", text)
    assert not typed, f"times typed by hand: {typed}"
