"""Chapter 8's machinery does what its text says (the checks its cells asserted until issue 29).

The chapter's cells show the delay line, the 12-D maps and SAC's entropy targets without
checking them; these tests run the same calls, with the chapter's own arguments where it has
any, and name the sentence each one guards.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np

from quadlab.runs.config import RunConfig
from quadlab.sim.gaits import make_gait
from quadlab.studies.delays import hidden_state_divergence

ROOT = Path(__file__).resolve().parent.parent
CHAPTER = ROOT / "book" / "08_beyond_the_paper.ipynb"
sys.path.insert(0, str(ROOT / "book"))


def _cells(kind: str) -> list[str]:
    return ["".join(c["source"]) for c in json.loads(CHAPTER.read_text())["cells"] if c["cell_type"] == kind]


def _text() -> str:
    return re.sub(r"\s+", " ", " ".join(_cells("markdown")))


def test_the_delay_line_is_what_the_copy_leaves_out():
    """ "with the plain gallop the difference stays exactly zero (printed above)" and "the
    futures differ at once", for the chapter's own call."""
    call = next(m for cell in _cells("code") for m in re.findall(r"hidden_state_divergence\((gait, [^)]*)\)", cell))
    kwargs = dict(re.findall(r"(\w+)=(\d+)", call))
    settings = {k: int(v) for k, v in kwargs.items()}
    runs = {gait: hidden_state_divergence(gait, **settings) for gait in ("gallop", "delayed-gallop")}
    assert (runs["gallop"]["max_abs_obs_difference"] == 0).all(), "the plain gallop's observation is its whole state"
    assert (runs["delayed-gallop"]["max_abs_obs_difference"] > 0).all(), "the delayed gallop's futures differ at once"
    assert "the difference stays exactly zero" in " ".join(
        c.get("metadata", {}).get("mystnb", {}).get("figure", {}).get("caption", "")
        for c in json.loads(CHAPTER.read_text())["cells"]
    )


def test_the_right_half_of_a_12d_action_has_no_effect():
    """ "The right half of a 12-D action has no effect at all", and the 12-D map sends what
    the 6-D one does."""
    assert "The right half of a 12-D action has no effect at all" in _text()
    rng = np.random.default_rng(1)
    for name in ("gallop-12d", "trot-12d"):
        twelve, six = make_gait(name), make_gait(name[:-4])
        assert (twelve.action_dim, six.action_dim) == (12, 6)
        for _ in range(20):
            action = rng.uniform(-1, 1, 12)
            scrambled = np.concatenate([action[:6], rng.uniform(-1, 1, 6)])
            assert np.array_equal(twelve.mapper()(action), twelve.mapper()(scrambled))
            assert np.array_equal(twelve.mapper()(action), six.mapper()(action[:6]))


def test_sac_entropy_targets_of_exercise_1():
    """Exercise 1's solution: "$-12$ and $-6$", minus the size of the action space."""
    from quadlab.runs.sac import make_sac

    assert "$-12$ and $-6$" in _text()
    targets = {gait: make_sac(RunConfig(gait=gait).quick()).target_entropy for gait in ("none", "delayed-gallop")}
    assert targets == {"none": -12.0, "delayed-gallop": -6.0}


def test_exercise_4_grid_is_the_one_its_solution_counts():
    """Exercise 4's solution shows a grid file and says it "is 20 runs of 400,000 steps"; the
    cost it quotes is glued from the same grid (``ch08.EXERCISE_GRID``)."""
    import tempfile

    from chapters import ch08

    from quadlab.runs.experiments import experiment_configs

    text = _text()
    assert "is 20 runs of 400,000 steps" in text
    assert " ".join(ch08.EXERCISE_GRID.split()) in text, "the solution's grid is not the one the cost is computed for"
    with tempfile.TemporaryDirectory() as folder:
        grid = Path(folder) / "grid.yaml"
        grid.write_text(ch08.EXERCISE_GRID)
        configs = experiment_configs(str(grid), quick=False)
    assert len(configs) == 20 and {c.total_steps for c in configs} == {400_000}
