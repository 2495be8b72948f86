"""book/assignments: the assignment notebooks grade themselves, and cannot be gamed.

The solutions pass every check of book/assignments/grade.py; every wrong submission of
tests/data/wrong_submissions/ (borrowed library calls, made-up numbers, off-by-one delays,
wrong signs, z instead of t, ...) scores below full marks, failing the checks it names; the
untouched templates fail their checks one by one, with a one-line reason each, and never
crash the grader.

The solutions are executed once, in this process (about 25 s on an idle two-core machine,
most of it A3's six tiny PPO runs); a wrong submission is that namespace with its cells
replaced and the cheap cells run again (about a second), graded by ``run_checks`` as the
kernel does after a notebook has run. The templates are graded the command's way, a kernel
each (5-12 s).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import os
import sys
import time
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GRADER = ROOT / "book" / "assignments" / "grade.py"
WRONG = ROOT / "tests" / "data" / "wrong_submissions"
#: Cells a wrong submission does not run again: slow or not graded (A3's training, figures,
#: extra episodes); their variables come from the solution's run.
REUSED = {"a1-15", "a2-19", "a2-23", "a3-17", "a3-19", "a3-22"}


def _load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


grade = _load("quadlab_assignment_grader", GRADER)
WRONG_SUBMISSIONS = [
    (name, wrong) for name in grade.ASSIGNMENTS for wrong in _load(f"wrong_{name}", WRONG / f"{name}.py").WRONG
]


def _code_cells(name: str) -> list[tuple[str, str]]:
    cells = json.loads((grade.SOLUTIONS / f"{name}.ipynb").read_text())["cells"]
    return [(c["id"], "".join(c["source"])) for c in cells if c["cell_type"] == "code"]


def _execute(cells: list[tuple[str, str]], namespace: dict) -> list[str]:
    """Run cells in ``namespace`` as the kernel would (in the notebook's folder, errors allowed)."""
    import matplotlib.pyplot as plt

    errors, cwd = [], os.getcwd()
    os.chdir(grade.SOLUTIONS)
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")  # e.g. plt.show() under Agg
            for cell_id, source in cells:
                try:
                    exec(compile(source, f"<cell {cell_id}>", "exec"), namespace)
                except Exception as err:
                    errors.append(f"{cell_id}: {type(err).__name__}: {err}")
    finally:
        os.chdir(cwd)
        plt.close("all")
    return errors


@pytest.fixture(scope="module")
def solved():
    """``solved(name)``: the solution's namespace after running it top to bottom, once per module."""
    cache: dict[str, dict] = {}

    def namespace(name: str) -> dict:
        if name not in cache:
            ns: dict = {"__name__": "__main__"}
            errors = _execute(_code_cells(name), ns)
            assert not errors, (name, errors)
            cache[name] = ns
        return cache[name]

    return namespace


def _score(results: list[dict]) -> str:
    return f"{sum(r['passed'] for r in results)}/{len(results)}"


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


@pytest.mark.slow
@pytest.mark.parametrize("name", grade.ASSIGNMENTS)
def test_solutions_pass_every_check(solved, name):
    results = grade.run_checks(name, solved(name))
    failed = [f"{r['name']}: {r['reason']}" for r in results if not r["passed"]]
    assert not failed, (name, failed)
    assert len(results) == len(grade.CHECKS[name])


@pytest.mark.slow
@pytest.mark.parametrize("name, wrong", WRONG_SUBMISSIONS, ids=[f"{n}: {w['name']}" for n, w in WRONG_SUBMISSIONS])
def test_wrong_submissions_score_below_full_marks(solved, name, wrong):
    known = {cell_id for cell_id, _ in _code_cells(name)}
    assert set(wrong["cells"]) <= known - REUSED, f"not a cell a wrong submission can replace: {wrong['cells']}"
    namespace = dict(solved(name))  # the reused cells' variables; every other cell runs again
    cells = [(cell_id, wrong["cells"].get(cell_id, source)) for cell_id, source in _code_cells(name)]
    _execute([c for c in cells if c[0] not in REUSED], namespace)
    start = time.perf_counter()
    results = grade.run_checks(name, namespace)
    seconds = time.perf_counter() - start
    print(f"{name}: {_score(results)} in {seconds:.1f} s: {wrong['name']}")
    failed = {r["name"]: r["reason"] for r in results if not r["passed"]}
    assert failed, f"{wrong['name']} scores full marks"
    for prefix in wrong["fails"]:
        matching = [check for check, _ in grade.CHECKS[name] if check.startswith(prefix)]
        assert len(matching) == 1, f"{prefix!r} names {len(matching)} checks of {name}"
        assert matching[0] in failed, f"{wrong['name']}: the check {matching[0]!r} passes"
    for reason in failed.values():
        assert reason and "\n" not in reason and "Traceback" not in reason, reason


def test_library_shortcuts_raise_while_hidden_and_come_back_after():
    import numpy as np

    import quadlab.measure as measure
    from quadlab.measure import metrics

    library = metrics.rollout_metrics
    namespace = {"rollout_metrics": library, "rm": library, "other": len}
    rollout = grade._synthetic_rollout(ctrl=np.full((50, 12), 0.5))
    with grade.library_hidden("a1_energy", namespace):
        for call in (namespace["rm"], metrics.energy_index, measure.rollout_metrics, metrics.evaluate):
            with pytest.raises(grade.LibraryHidden, match="not available while your function is graded"):
                call(rollout)
        assert namespace["other"] is len
    assert metrics.rollout_metrics is library and namespace["rm"] is library and measure.rollout_metrics is library
    assert metrics.energy_index(rollout) == 50 * 12 * 0.25
    with pytest.raises(ValueError), grade.library_hidden("a3_seeds"):
        raise ValueError("a check that fails still puts the library back")
    from scipy import stats

    from quadlab.analysis import statistics

    assert stats.ttest_ind.__name__ == "ttest_ind" and statistics.welch_test([1, 2, 3], [2, 3, 5]).n_a == 3


def test_a_function_that_calls_a_hidden_shortcut_fails_with_one_line():
    from quadlab.measure.metrics import rollout_metrics

    namespace = {"rollout_metrics": rollout_metrics}
    exec('def energy_index(r):\n    return rollout_metrics(r)["energy_index"]\n', namespace)
    results = {r["name"]: r["reason"] for r in grade.run_checks("a1_energy", namespace)}
    reason = results["energy_index is right on episodes the notebook never saw"]
    assert reason.startswith("`energy_index`: the library's quadlab.measure.metrics.rollout_metrics is not available")
    assert namespace["rollout_metrics"] is rollout_metrics


def test_grader_references_agree_with_the_library():
    """The grader computes its answers itself; they must still be the library's."""
    import numpy as np
    import pandas as pd

    from quadlab.analysis.claims import run_finals
    from quadlab.analysis.energy_speed import t_interval
    from quadlab.analysis.statistics import welch_test
    from quadlab.measure.metrics import rollout_metrics

    rng = np.random.default_rng(5)
    rollouts = [
        *grade._fresh_rollouts(),
        grade._synthetic_rollout(ctrl=rng.uniform(-1, 1, (50, 12)), power=rng.normal(0, 50, (50, 12))),
        grade._synthetic_rollout(speed=-1.0, power=np.ones((50, 12))),
    ]
    for r in rollouts:
        library, mine = rollout_metrics(r), grade._reference(r)
        for key, value in mine.items():
            assert grade._same(value, library[key], rtol=1e-12), (key, value, library[key])
    a, b = rng.normal(5, 1, 3), rng.normal(3, 3, 5)
    w = welch_test(a, b, 0.9)
    assert np.allclose(grade._welch_reference(a, b, 0.9), (w.effect, w.ci_lo, w.ci_hi), rtol=1e-12)
    assert np.allclose(grade._t_reference(a, 0.9), t_interval(a, 0.9), rtol=1e-12)
    history = grade._synthetic_history()
    ref = grade._run_level_reference(history, "energy_index", 4)
    library = run_finals(history, "energy_index", 4).set_index("run_id")["value"]
    pd.testing.assert_series_equal(ref.sort_index(), library.sort_index(), check_names=False, rtol=1e-12)


def test_interpretation_numbers_are_read_as_a_reader_writes_them():
    assert grade._quoted("[-4,973, 292] and 1.5e3, 2-3, 95 %") == [
        (-4973.0, 0),
        (292.0, 0),
        (1500.0, -2),
        (2.0, 0),
        (3.0, 0),
        (95.0, 0),
    ]
    assert grade._reads_as(-4973.0, 0, -4973.4) and grade._reads_as(-4970.0, 0, -4973.4)
    assert grade._reads_as(0.3, 1, 0.27) and not grade._reads_as(-4900.0, 0, -4973.4)
    assert not grade._reads_as(4973.0, 0, -4973.4)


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
