"""Chapter 1's first look at the robot: the facts its printed lines show a student.

The chapter prints them; these tests check them (the model's own numbers, 52.04 kg and twelve
motors, are checked in ``tests/test_model.py``). The chapter's sentences about its numbers are
``book/chapters/ch01.py``'s ``SENTENCES``, checked in ``tests/test_chapter_sentences.py``.
"""

from __future__ import annotations

import mujoco
import pytest


def test_the_hip_height_is_the_mean_of_the_hind_and_fore_hips():
    """The chapter prints ``h`` beside the mean of the hind and fore hips after the same
    settling: left and right hips coincide in the planar model, so the two agree."""
    from quadlab.measure.body import SETTLE_SECONDS, standing_hip_height
    from quadlab.sim.model import build_model

    model = build_model()
    data = mujoco.MjData(model)
    for _ in range(int(round(SETTLE_SECONDS / model.opt.timestep))):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    hips = {name: data.joint(f"{name}_thigh").xanchor[2] for name in ("lh", "rh", "lf", "rf")}
    assert hips["lh"] == pytest.approx(hips["rh"], abs=1e-12) and hips["lf"] == pytest.approx(hips["rf"], abs=1e-12)
    assert standing_hip_height() == pytest.approx(0.5 * (hips["lh"] + hips["lf"]), abs=1e-9)


def test_the_chapters_said_to_share_the_hip_height_do():
    """Chapter 1 says chapter 6 and the energy-speed study of chapter 10 use
    ``standing_hip_height`` (it said "chapter 6 and the energy-speed curves", when that study
    had moved to chapter 10)."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    cells = json.loads((root / "book" / "01_introduction.ipynb").read_text())["cells"]
    text = " ".join(" ".join("".join(c["source"]).split()) for c in cells if c["cell_type"] == "markdown")
    assert "chapter 6 and the energy-speed study of {doc}`10_energy_and_speed` use the same function" in text
    toc = [
        line.split("book/")[1].strip()
        for line in (root / "_toc.yml").read_text().splitlines()
        if "- file: book/" in line
    ]
    assert toc.index("06_trot_vs_gallop") + 1 == 6 and toc.index("10_energy_and_speed") + 1 == 10
    # chapter 6 computes its Froude numbers with it, chapter 10 through the energy-speed study
    assert "standing_hip_height" in (root / "book" / "chapters" / "ch06.py").read_text()
    assert "standing_hip_height" in (root / "quadlab" / "analysis" / "energy_speed.py").read_text()
