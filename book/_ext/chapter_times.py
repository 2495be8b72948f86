"""Reading and running times of the chapters, measured in the build that shows them.

Every chapter page gets one line under its title: how long its prose takes to read, and how
long its code took to run in this build. The ``{chapter-times}`` directive (used by the
teaching page) draws the same numbers as a table, with the book's total. Nothing here is
typed by hand, so the numbers cannot go stale:

- reading time: the words of the page's prose (code cells, their outputs, math and literal
  blocks left out) at :data:`WORDS_PER_MINUTE`, rounded up to a whole minute;
- running time: myst-nb's own record of executing the page in this build (the numbers of
  its ``{nb-exec-table}``), in quick mode for ``make test``'s build and full mode for
  ``make book``'s.
"""

from __future__ import annotations

import math
import os
import re

from docutils import nodes
from myst_nb.sphinx_ import NbMetadataCollector
from sphinx.addnodes import pending_xref
from sphinx.transforms.post_transforms import SphinxPostTransform
from sphinx.util.docutils import SphinxDirective

#: A careful reading pace for technical prose; a reader who runs the code as well needs more.
WORDS_PER_MINUTE = 200
#: Which pages are chapters (their docnames).
CHAPTER = re.compile(r"^book/\d\d_")


def reading_minutes(words: int) -> int:
    """Whole minutes to read ``words`` words at :data:`WORDS_PER_MINUTE` (at least 1)."""
    return max(1, math.ceil(words / WORDS_PER_MINUTE))


def _in_code(node: nodes.Node) -> bool:
    parent = node.parent
    while parent is not None:
        if isinstance(parent, (nodes.literal_block, nodes.math_block, nodes.raw)):
            return True
        if isinstance(parent, nodes.container) and "cell" in parent.get("classes", []):
            return True
        parent = parent.parent
    return False


def prose_words(doctree: nodes.Node) -> int:
    """Words a reader reads on the page: text outside code cells, outputs and math."""
    return sum(len(t.astext().split()) for t in doctree.findall(nodes.Text) if not _in_code(t))


def _count_words(app, doctree) -> None:
    docname = app.env.docname
    if CHAPTER.match(docname):
        if not hasattr(app.env, "quadlab_words"):
            app.env.quadlab_words = {}
        app.env.quadlab_words[docname] = prose_words(doctree)


def _mode() -> str:
    return "quick mode" if os.environ.get("QUADLAB_QUICK", "") not in ("", "0") else "full mode"


def _runtime(env, docname: str) -> float | None:
    data = NbMetadataCollector.get_doc_data(env).get(docname, {}).get("exec_data") or {}
    return data.get("runtime")


class ChapterTimesNode(nodes.General, nodes.Element):
    """Placeholder for the table; filled in once every page has been read and run."""


class ChapterTimes(SphinxDirective):
    """``{chapter-times}``: a table of every chapter's reading and running time.

    ``:weeks: 1 1 2 ...`` gives each chapter, in order, the week it is read in: the table then
    has a week column and each week's totals."""

    option_spec = {"weeks": lambda text: [int(w) for w in text.split()]}

    def run(self):
        return [ChapterTimesNode(weeks=self.options.get("weeks", []))]


def _doc_link(parent: str, docname: str, text: str) -> nodes.paragraph:
    ref = pending_xref(refdoc=parent, reftarget="/" + docname, reftype="doc", refdomain="std", refexplicit=True)
    ref += nodes.inline(text=text)
    return nodes.paragraph("", "", ref)


def _row(*cells: nodes.Node | str) -> nodes.row:
    return nodes.row("", *(nodes.entry("", c if isinstance(c, nodes.Node) else nodes.paragraph(text=c)) for c in cells))


def _seconds(seconds: float | None) -> str:
    return "-" if seconds is None else f"{seconds:.0f}"


def _table(env, parent: str, weeks: list[int]) -> nodes.table:
    words = getattr(env, "quadlab_words", {})
    chapters = sorted(words)
    if weeks and len(weeks) != len(chapters):
        raise ValueError(f"chapter-times: :weeks: gives {len(weeks)} weeks for {len(chapters)} chapters")
    header = (["week"] if weeks else []) + ["chapter", "reading (min)", f"running in this build ({_mode()}, s)"]
    table = nodes.table(classes=["colwidths-auto"])
    group = nodes.tgroup(cols=len(header))
    table += group
    group.extend(nodes.colspec(colwidth=1) for _ in header)
    head = nodes.thead()
    group += head
    head += _row(*header)
    body = nodes.tbody()
    group += body
    totals: dict[int, list[float]] = {}
    for k, docname in enumerate(chapters):
        minutes, seconds = reading_minutes(words[docname]), _runtime(env, docname)
        week = weeks[k] if weeks else 0
        total = totals.setdefault(week, [0, 0.0])
        total[0] += minutes
        total[1] += seconds or 0.0
        title = env.titles[docname].astext() if docname in env.titles else docname
        link = _doc_link(parent, docname, title)
        body += _row(*([str(week)] if weeks else []), link, str(minutes), _seconds(seconds))
        last_of_week = weeks and (k + 1 == len(chapters) or weeks[k + 1] != week)
        if last_of_week:
            body += _row(str(week), f"week {week}", f"{total[0]:.0f}", f"{total[1]:.0f}")
    read, run = sum(t[0] for t in totals.values()), sum(t[1] for t in totals.values())
    body += _row(*([""] if weeks else []), "all chapters", f"{read:.0f}", f"{run:.0f} ({run / 60:.1f} min)")
    return table


class ChapterTimesTransform(SphinxPostTransform):
    """Fill the table, and put the reading and running line under each chapter's title."""

    default_priority = 8  # before the references (the table's links) are resolved

    def run(self, **kwargs) -> None:
        env, docname = self.env, self.env.docname
        for node in list(self.document.findall(ChapterTimesNode)):
            node.replace_self(_table(env, docname, node["weeks"]))
        words = getattr(env, "quadlab_words", {}).get(docname)
        section = next(iter(self.document.findall(nodes.section)), None)
        if words is None or section is None or not isinstance(section[0], nodes.title):
            return
        seconds = _runtime(env, docname)
        ran = "" if seconds is None else f"; its code ran in {seconds:.0f} s in this build ({_mode()})"
        line = nodes.paragraph(text=f"About {reading_minutes(words)} minutes to read{ran}.", classes=["chapter-times"])
        section.insert(1, line)


def setup(app):
    app.add_node(ChapterTimesNode)
    app.add_directive("chapter-times", ChapterTimes)
    app.connect("doctree-read", _count_words)
    app.add_post_transform(ChapterTimesTransform)
    return {"parallel_read_safe": False, "parallel_write_safe": True}
