"""Chapter 5's statements about the gait maps that are not about the shipped runs.

The chapter once asserted these in its visible cells; the reader now sees only the printout,
and these tests keep what the asserts checked. The chapter's sentences about the runs are
``book/chapters/ch05.py``'s ``SENTENCES`` (``tests/test_chapter_sentences.py``).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from quadlab import make_gait
from quadlab.runs.config import default_config
from quadlab.runs.sac import make_sac

CHAPTER = Path(__file__).resolve().parent.parent / "book" / "05_gait_specification.ipynb"


@pytest.mark.parametrize(("name", "dimension"), [("gallop", 6), ("trot", 6), ("gallop-12d", 12), ("trot-12d", 12)])
def test_sac_aims_at_minus_the_action_dimension(name, dimension):
    """Section "Six outputs or twelve?": the released code's twelve-output maps ask SAC for an
    entropy of -12, the paper's six-output maps for -6."""
    assert make_gait(name).action_dim == dimension
    assert make_sac(default_config(gait=name)).target_entropy == -dimension


def test_mixed_frequency_is_not_defined_as_a_hind_pair_stepping_twice():
    """The chapter defined the label as "a hind pair stepping twice per fore stride", while the
    PPO trot-map runs that carry it step at hind-over-fore ratios from 0.5 to 2.0. Its sentence
    that defines the label by the classifier's rule is one of ``chapters.ch05.SENTENCES``."""
    cells = json.loads(CHAPTER.read_text())["cells"]
    text = re.sub(r"\s+", " ", " ".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown"))
    assert "mixed-frequency gait>`, a hind pair stepping twice per fore stride)" not in text
    assert "mixed-frequency gait>`: the fore and hind pairs step at different stride frequencies" in text
