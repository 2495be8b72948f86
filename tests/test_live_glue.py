"""quadlab.util.live_glue: the script that shows glued numbers in JupyterLab's rendered text.

The script runs in node against a stand-in for the page (spans as jupyterlab-myst renders
glue references), so the formatting the chapters rely on is tested without a browser; the
lab check (scripts/lab_check.py) tests it in JupyterLab itself.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from quadlab.util import live_glue

NODE = shutil.which("node")

_PAGE = """
const spans = %(spans)s.map(text => ({textContent: text, children: [], dataset: {}, title: ''}));
global.window = {};
global.document = {body: {}, querySelectorAll: () => spans};
global.MutationObserver = class { observe() {} disconnect() {} };
%(scripts)s
console.log(JSON.stringify(spans.map(s => s.textContent)));
"""


def _render(glued: dict, spans: list[str]) -> list[str]:
    scripts = "\n".join(live_glue._script({k: v}) for k, v in glued.items())
    page = _PAGE % {"spans": json.dumps(spans), "scripts": scripts}
    out = subprocess.run([NODE, "-e", page], capture_output=True, text=True, timeout=30, check=True)
    return json.loads(out.stdout)


@pytest.mark.skipif(NODE is None, reason="node is not installed")
def test_formats_the_chapters_use():
    glued = {"t": 0.123456, "share": 0.4567, "n": 12, "g": 0.000123456, "md": "a **bold** phrase", "nan": float("nan")}
    spans = ["t:.2f", "t:.0f", "share:.0%", "share:.1%", "n", "n:.0f", "g:.3g", "g:g", "md", "nan:.2f", "other:.2f"]
    assert _render(glued, spans) == [
        "0.12",
        "0",
        "46%",
        "45.7%",
        "12",
        "12",
        "0.000123",
        "0.000123456",
        "a **bold** phrase",
        "nan",
        "other:.2f",  # not glued: left as it is
    ]


@pytest.mark.skipif(NODE is None, reason="node is not installed")
def test_unknown_format_leaves_the_name():
    assert _render({"x": 1.5}, ["x:>10", "x:.2e"]) == ["x:>10", "x:.2e"]


def test_no_script_in_the_book_build(monkeypatch):
    shown = []
    monkeypatch.setattr("IPython.display.display", lambda *a, **k: shown.append(a))
    monkeypatch.setattr("myst_nb.glue", lambda *a, **k: None)
    monkeypatch.setenv("QUADLAB_BOOK_BUILD", "1")
    live_glue.glue("x", 1.0)
    assert shown == []
    monkeypatch.setenv("QUADLAB_BOOK_BUILD", "0")
    live_glue.glue("x", 1.0)
    assert len(shown) == 1


@pytest.mark.skipif(NODE is None, reason="node is not installed")
def test_one_script_fills_every_value_glued_at_once():
    glued = {"t": 0.123456, "n": 12, "md": "words"}
    page = _PAGE % {"spans": json.dumps(["t:.2f", "n", "md", "x"]), "scripts": live_glue._script(glued)}
    out = subprocess.run([NODE, "-e", page], capture_output=True, text=True, timeout=30, check=True)
    assert json.loads(out.stdout) == ["0.12", "12", "words", "x"]


def test_gluing_many_values_sends_one_script_first(monkeypatch):
    """JupyterLab renders a cell's first 50 outputs only: a chapter's glue cell glues ~80."""
    shown, glued = [], []
    monkeypatch.setattr("IPython.display.display", lambda *a, **k: shown.append(("script", a)))
    monkeypatch.setattr("myst_nb.glue", lambda name, value, display: glued.append(name))
    monkeypatch.setenv("QUADLAB_BOOK_BUILD", "0")
    live_glue.glue_all({f"n{i}": i for i in range(80)})
    assert len(shown) == 1 and glued == [f"n{i}" for i in range(80)]
    monkeypatch.setenv("QUADLAB_BOOK_BUILD", "1")
    shown.clear()
    live_glue.glue_all({"x": 1.0})
    assert shown == []
