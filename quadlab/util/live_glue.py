"""The chapters' ``glue``: myst-nb's, plus the glued value shown in JupyterLab's text.

A chapter's prose quotes its numbers with ``{glue:text}`name:.2f```. The built book fills them
in; JupyterLab (with ``jupyterlab-myst``) shows only the name, because it has no glue. This
:func:`glue` stores the value for the book exactly as ``myst_nb.glue`` does and, outside
the book build, also sends the page a few lines of JavaScript that write the formatted value
into every rendered reference to ``name`` (now and whenever a markdown cell renders again).
A reader in JupyterLab sees the number as soon as the cell that computes it has run.

The formats the script understands are the ones the chapters use: ``.Nf``, ``.N%``, ``.Ng``,
``g`` and none (a value's own text); any other format leaves the name in place.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from typing import Any

#: Set to 1 by ``make book`` (and the quick and student builds) while the book is built.
BOOK_BUILD_ENV = "QUADLAB_BOOK_BUILD"


def building_book() -> bool:
    """True while the book itself is being built (``QUADLAB_BOOK_BUILD=1``): the page then
    needs no script that writes glued values into JupyterLab's rendering."""
    return os.environ.get(BOOK_BUILD_ENV, "").strip() == "1"


# Fills a glue reference ``<span>name[:format]</span>`` (jupyterlab-myst's rendering of an
# unknown role) with the value; a MutationObserver keeps doing it for re-rendered cells.
_SCRIPT = """
(() => {
  const store = (window.quadlabGlue = window.quadlabGlue || {values: {}, observer: null});
  Object.assign(store.values, %(values)s);
  const format = (value, spec) => {
    if (typeof value !== 'number' || !spec) { return String(value); }
    const m = /^\\.(\\d+)([fg%%])$/.exec(spec) || (spec === 'g' ? [null, '6', 'g'] : null);
    if (!m) { return null; }
    const digits = Number(m[1]);
    if (m[2] === 'f') { return value.toFixed(digits); }
    if (m[2] === '%%') { return (100 * value).toFixed(digits) + '%%'; }
    return String(Number(value.toPrecision(Math.max(digits, 1))));
  };
  const fill = () => {
    for (const span of document.querySelectorAll('.jp-MarkdownCell .myst span:not([class])')) {
      if (span.children.length) { continue; }
      const text = span.dataset.glueRef || span.textContent;
      const cut = text.indexOf(':');
      const name = cut < 0 ? text : text.slice(0, cut);
      if (!(name in store.values)) { continue; }
      const shown = format(store.values[name], cut < 0 ? '' : text.slice(cut + 1));
      if (shown !== null) { span.dataset.glueRef = text; span.textContent = shown; span.title = name; }
    }
  };
  fill();
  if (!store.observer) {
    store.observer = new MutationObserver(() => { store.observer.disconnect(); fill(); observe(); });
    const observe = () => store.observer.observe(document.body, {childList: true, subtree: true});
    observe();
  }
})();
"""


def _json_value(value: Any) -> str:
    """The value as JavaScript sees it: a finite number stays a number, anything else its text."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return json.dumps(str(value))
    return json.dumps(float(value))


def _script(values: Mapping[str, Any]) -> str:
    """The page script that stores ``values`` (name -> value) and fills their references."""
    pairs = ", ".join(f"{json.dumps(str(name))}: {_json_value(value)}" for name, value in values.items())
    return _SCRIPT % {"values": "{" + pairs + "}"}


def glue_all(values: Mapping[str, Any]) -> None:
    """Glue every value of ``values`` under its name, as :func:`glue` does, with one page
    script for all of them. JupyterLab shows only a cell's first 50 outputs (its
    ``maxNumberOutputs``), so a chapter that glues its numbers in one cell must send the
    script first, and once."""
    from IPython.display import Javascript
    from IPython.display import display as show
    from myst_nb import glue as myst_glue

    if not building_book():
        show(Javascript(_script(values)))
    for name, value in values.items():
        myst_glue(name, value, display=False)


def glue(name: str, value: Any, display: bool = False) -> None:
    """Glue ``value`` under ``name`` for the book (``myst_nb.glue``), and show it in
    JupyterLab's rendered text too (not in the book build, whose pages need no script).
    Unlike myst-nb's, ``display`` defaults to False: the chapters quote values in their text."""
    from IPython.display import Javascript
    from IPython.display import display as show
    from myst_nb import glue as myst_glue

    myst_glue(name, value, display=display)
    if not building_book():
        show(Javascript(_script({name: value})))
