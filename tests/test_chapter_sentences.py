"""Every sentence a chapter says about the shipped results holds for them (issue 29, item 1).

Each ``book/chapters/chNN.py`` lists its chapter's sentences about results with a test of
each (``SENTENCES``) and computes the numbers the chapter glues (``numbers()``). Here every
sentence must appear in its chapter word for word and hold for the shipped runs; a failure
names the sentence. The chapters themselves never check, so a student's own runs never
fail a chapter.
"""

from __future__ import annotations

import importlib
import json
import re
import sys
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BOOK = ROOT / "book"
sys.path.insert(0, str(BOOK))
RESULTS = str(ROOT / "results")

MODULES = sorted(p.stem for p in (BOOK / "chapters").glob("ch[0-9][0-9].py"))


def _chapter_file(module: str) -> Path:
    (path,) = BOOK.glob(f"{module[2:]}_*.ipynb")
    return path


def _squash(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


@cache
def _markdown(module: str) -> str:
    cells = json.loads(_chapter_file(module).read_text())["cells"]
    return _squash(" ".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown"))


@cache
def _numbers(module: str):
    return importlib.import_module(f"chapters.{module}").numbers(RESULTS)


def _cases():
    for module in MODULES:
        for sentence in importlib.import_module(f"chapters.{module}").SENTENCES:
            yield pytest.param(module, sentence, id=f"{module}: {sentence.text[:60]}")


def test_every_chapter_with_results_has_a_module():
    assert MODULES, "no book/chapters/chNN.py"
    for module in MODULES:
        assert _chapter_file(module).exists()


@pytest.mark.parametrize(("module", "sentence"), list(_cases()))
def test_sentence_is_in_the_chapter_and_holds_for_the_shipped_runs(module, sentence):
    assert _squash(sentence.text) in _markdown(module), f"{module}: the chapter no longer says {sentence.text!r}"
    assert sentence.holds(_numbers(module)), f"{module}: the shipped runs do not bear out {sentence.text!r}"


@pytest.mark.parametrize("module", MODULES)
def test_every_glue_reference_of_the_text_is_a_number_of_the_module_or_glued_in_view(module):
    cells = json.loads(_chapter_file(module).read_text())["cells"]
    code = " ".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    referenced = set(re.findall(r"\{glue(?::\w+)?\}`([A-Za-z0-9_]+)", _markdown(module)))
    glued_in_cells = set(re.findall(r"glue\(\s*['\"]([A-Za-z0-9_]+)['\"]", code))
    missing = referenced - set(_numbers(module)) - glued_in_cells
    assert not missing, f"{module}: the text quotes {sorted(missing)}, which nothing glues"
