"""Chapter 4's facts about its own runs, which the page prints and words but does not check.

The chapter's sentences about the shipped runs are ``book/chapters/ch04.py``'s ``SENTENCES``
(``tests/test_chapter_sentences.py``). What the page trains itself differs from build to build,
so what it says about those runs is checked here, on small runs of the same kind: the target
entropy it prints, the claim that both SAC implementations start from the same network (the
text glues both returns at the end of the random steps), and the words of the live run's
heading.
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "book"))

from chapters import ch04  # noqa: E402

from quadlab.runs import sac_scratch  # noqa: E402
from quadlab.runs.config import RunConfig, default_config  # noqa: E402


def test_the_target_entropy_is_minus_the_action_dimension():
    from quadlab.runs.sac import make_sac

    for gait, dim in (("none", 12), ("gallop", 6)):
        model = make_sac(default_config(gait=gait))
        assert model.action_space.shape == (dim,)
        assert model.target_entropy == -dim
        assert model.log_ent_coef.exp().item() == pytest.approx(1.0)


def test_both_implementations_start_from_the_same_network():
    """Up to the end of the random steps, the evaluations of the from-scratch SAC and of the
    library's agree to every digit the library's history file keeps (the chapter's text)."""
    from quadlab.studies import live_training

    config = RunConfig(
        gait="gallop",
        target_speed=1.0,
        energy_weight=0.01,
        learning_rate=1e-3,
        batch_size=32,
        ent_coef="auto_0.05",
        buffer_size=10_000,
        eval_episodes=2,
        total_steps=300,
        eval_every=100,
        learning_starts=200,
        episode_steps=50,
        hidden=(16, 16),
        checkpoint_every=300,
        seed=0,
    )
    previous = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        scratch = sac_scratch.train(sac_scratch.Args.from_config(config), config)
    finally:
        torch.set_num_threads(previous)
    library = live_training.train_demo(config, live=False).history
    for step in (100, 200):
        ours = scratch.loc[scratch["timesteps"] == step, "return"].to_numpy()
        theirs = library.loc[library["timesteps"] == step, "return"].to_numpy()
        assert len(ours) == len(theirs) == 2
        np.testing.assert_allclose(ours, theirs, rtol=1e-7, atol=0)


def _demo(reached_at: float, total_steps: int = 2000):
    return SimpleNamespace(
        config=SimpleNamespace(total_steps=total_steps), first_reach=lambda metres: (math.nan, reached_at)
    )


def test_the_live_runs_heading_says_what_happened():
    assert ch04.live_outcome(_demo(412_000.0, 800_000)) == "it ran 100 m after 412,000 steps"
    assert ch04.live_outcome(_demo(math.nan)) == "it did not reach 100 m in its 2,000 steps"


def test_both_learned_needs_every_curve_to_end_above_its_start():
    rising, flat = pd.Series([-50.0, -40.0, -20.0, -10.0]), pd.Series([-50.0, -49.0, -49.5, -48.5])
    assert ch04.both_learned(rising, rising) == "yes"
    assert ch04.both_learned(rising, flat) == "no"


def test_the_live_curve_labels_the_distance_with_its_own_episode_length(monkeypatch):
    """The live figure's axis says how long an evaluation episode is: 50 s for the full-length
    run, 5 s for a quick run's 100 steps (it said "distance in 50 s" in both)."""
    import IPython.display

    from quadlab.studies import live_training

    class Handle:
        def update(self, fig):
            pass

    monkeypatch.setattr(IPython.display, "display", lambda *a, **k: Handle())
    monkeypatch.setenv("QUADLAB_QUICK", "1")
    quick = live_training.demo_config("gallop")
    assert quick.episode_steps == 100
    labels = {}
    for name, episode_s in (("quick", 5.0), ("full", 50.0), ("unknown", None)):
        curve = live_training.LiveCurve("test", figure=True, episode_s=episode_s)
        curve([{"timesteps": 256, "wall_time": 1.0, "distance": 0.5}])
        labels[name] = curve.ax.get_ylabel()
    assert labels == {
        "quick": "distance in 5 s (m)",
        "full": "distance in 50 s (m)",
        "unknown": "distance per evaluation (m)",
    }


def test_the_pointers_name_the_chapters_that_hold_what_they_promise():
    """Chapter 4 sends the reader to chapter 9 for the two learners side by side (it named
    chapters 5 to 7) and to chapter 5 for paper Fig. 2, which it no longer draws itself."""
    import json

    book = Path(__file__).resolve().parent.parent / "book"

    def markdown(name):
        cells = json.loads((book / f"{name}.ipynb").read_text())["cells"]
        return " ".join(" ".join("".join(c["source"]).split()) for c in cells if c["cell_type"] == "markdown")

    text = markdown("04_learning_with_sac")
    assert "{doc}`09_two_learners` sets the two learners' verdicts side by side" in text
    assert "`07_joint_springs` set the two learners" not in text
    assert "{doc}`05_gait_specification` draws paper Fig. 2, the learning curves of the gait-specification runs" in text
    assert re.search(r"#+ Paper Fig\. 2\b", markdown("05_gait_specification")), "chapter 5 has a paper Fig. 2 section"
    assert "figure_2(" in (book / "05_gait_specification.ipynb").read_text()
    assert "plots.figure_2(" not in (book / "04_learning_with_sac.ipynb").read_text()
    toc = (book.parent / "_toc.yml").read_text()
    assert toc.index("book/05_gait_specification") < toc.index("book/09_two_learners")
