"""book/assignments: the assignment notebooks grade themselves.

The solutions pass every check of book/assignments/grade.py; the untouched templates fail
their checks one by one, with a one-line reason each, and never crash the grader. Each
notebook is executed once (quick mode, as the grader always runs them): about a minute for
all six on an idle two-core machine.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GRADER = ROOT / "book" / "assignments" / "grade.py"


def _load_grader():
    spec = importlib.util.spec_from_file_location("quadlab_assignment_grader", GRADER)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


grade = _load_grader()


def test_every_assignment_has_a_template_a_solution_and_checks():
    for name in grade.ASSIGNMENTS:
        template, solution = grade.HERE / f"{name}.ipynb", grade.SOLUTIONS / f"{name}.ipynb"
        assert template.is_file() and solution.is_file(), name
        assert len(grade.CHECKS[name]) >= 5, f"{name} has only {len(grade.CHECKS[name])} checks"
        for path, edition in ((template, "template"), (solution, "solution")):
            meta = json.loads(path.read_text())["metadata"]["quadlab"]
            assert meta == {"assignment": name, "edition": edition}, path


def test_templates_hold_no_solutions():
    """A template can be handed out as it is: no worked answers, and a task left in each."""
    for name in grade.ASSIGNMENTS:
        cells = json.loads((grade.HERE / f"{name}.ipynb").read_text())["cells"]
        text = "".join("".join(c["source"]) for c in cells)
        assert "{admonition} Solution" not in text, name
        assert "NotImplementedError" in text, name


def test_checks_never_raise_on_an_empty_notebook():
    """Run in a namespace with nothing defined, every check fails with a reason of one line."""
    for name in grade.ASSIGNMENTS:
        results = grade.run_checks(name, {})
        assert len(results) == len(grade.CHECKS[name])
        for r in results:
            assert not r["passed"] and r["reason"] and "\n" not in r["reason"], (name, r)
            assert "is not defined" in r["reason"], (name, r)


def test_solutions_pass_every_check(capsys):
    status = grade.main(["--solutions"])
    out = capsys.readouterr().out
    assert status == 0, out
    for name in grade.ASSIGNMENTS:
        n = len(grade.CHECKS[name])
        assert f"{name}: {n}/{n} checks pass" in out, out
    assert "FAIL" not in out and "cells that raised" not in out, out


@pytest.mark.parametrize("name", grade.ASSIGNMENTS)
def test_templates_fail_without_crashing(name):
    report = grade.grade_notebook(grade.HERE / f"{name}.ipynb")
    assert report.assignment == name
    assert not report.problem, report.problem  # the notebook ran to its end and the checks ran
    assert len(report.checks) == len(grade.CHECKS[name])
    assert report.n_passed < len(report.checks), "\n".join(report.lines())
    for c in report.checks:
        if not c.passed:
            assert c.reason and "\n" not in c.reason and "Traceback" not in c.reason, c
    assert not report.passed


def test_command_line_fails_on_a_notebook_that_is_no_assignment(tmp_path, capsys):
    notebook = tmp_path / "notes.ipynb"
    notebook.write_text(json.dumps({"cells": [], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}))
    assert grade.main([str(notebook)]) == 1
    assert "not an assignment notebook" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        grade.main([str(tmp_path / "missing.ipynb")])
