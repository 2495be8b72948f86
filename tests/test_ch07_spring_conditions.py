"""Chapter 7's statements about the three spring conditions of the released models.

The chapter once asserted these in a visible cell; the reader now sees only the printout.
Its sentences about the runs and the driven swings are ``book/chapters/ch07.py``'s
``SENTENCES`` (``tests/test_chapter_sentences.py``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadlab.sim.model import SPRING_CONDITIONS, build_model


def test_the_three_conditions_share_their_stiffness():
    """Section "The paper's three conditions": the released models change the damping only."""
    stiffness = {s: build_model(springs=s).jnt_stiffness[3:] for s in ("min", "default", "max")}
    for springs, k in stiffness.items():
        np.testing.assert_array_equal(k, stiffness["default"], err_msg=springs)


def test_more_spring_effect_means_less_damping():
    """ "Maximum spring effect" means less damping, "minimum spring effect" more, at every joint kind."""
    damping = pd.DataFrame(SPRING_CONDITIONS)
    assert (damping["min"] > damping["default"]).all()
    assert (damping["max"] < damping["default"]).all()
