"""``{what-holds-up}``: the book's result, claim by claim, for both learners (book/findings.py).

The box is computed from the shipped runs' claims tables when the page is built, so the
index never states a verdict by hand.
"""

from __future__ import annotations

import sys
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # book/, where findings.py lives
import findings  # noqa: E402


class WhatHoldsUp(SphinxDirective):
    """The "What holds up" box: a tip admonition holding findings.holds_up_markdown()."""

    def run(self):
        box = nodes.admonition(classes=["tip"])
        box += nodes.title(text="What holds up")
        lines = StringList(findings.holds_up_markdown().splitlines(), source=self.env.docname)
        self.state.nested_parse(lines, self.content_offset, box)
        return [box]


def setup(app):
    app.add_directive("what-holds-up", WhatHoldsUp)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
