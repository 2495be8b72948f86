"""Checks on the text of the chapters, as a learner reads it.

Two kinds. The first reads the notebook sources only: MyST fences that render as written
(an admonition title with backticks turned the rest of a chapter 4 section into a code
block), chapters numbered in the sidebar, the paper's figures named "paper Fig. N" beside
the book's own numbered figures. The second checks sentences whose truth depends on the
shipped runs against the numbers they describe, computed from ``results/`` with the library
(no book build). Each test names the sentence it guards, so when new results change a
number, the failure says which sentence to rewrite.
"""

from __future__ import annotations

import functools
import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
BOOK = ROOT / "book"
CHAPTERS = sorted(BOOK.glob("[0-9][0-9]_*.ipynb"))
#: Pages built from Markdown files (the book's own, not the handed-out assignments).
MD_PAGES = sorted([*BOOK.glob("*.md"), *(BOOK / "api").glob("*.md")])
MD_PAGES = [p for p in MD_PAGES if p.name != "README.md"]


def _cells(path: Path) -> list[dict]:
    return json.loads(path.read_text())["cells"]


def _source(cell: dict) -> str:
    return "".join(cell["source"])


def _markdown(path: Path) -> list[str]:
    if path.suffix == ".md":
        return [path.read_text()]
    return [_source(c) for c in _cells(path) if c["cell_type"] == "markdown"]


def _figure_texts(path: Path) -> list[str]:
    """Figure captions and image alt texts of a notebook's cells (myst-nb metadata)."""
    texts = []
    for cell in _cells(path):
        meta = cell.get("metadata", {}).get("mystnb", {})
        texts += [meta.get("figure", {}).get("caption", ""), meta.get("image", {}).get("alt", "")]
    return [t for t in texts if t]


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text)


def _prose(chapter: str) -> str:
    """All the text a reader sees of one chapter (markdown cells and figure captions), with
    line breaks and runs of spaces made single spaces."""
    path = BOOK / f"{chapter}.ipynb"
    return _flat("\n\n".join(_markdown(path) + _figure_texts(path)))


def _says(chapter: str, phrase: str) -> None:
    """Fail unless the chapter says ``phrase`` (the sentence a number-checking test is about)."""
    assert _flat(phrase) in _prose(chapter), (
        f"{chapter} no longer says {phrase!r}; the test below checks that sentence against the shipped "
        f"numbers, so update the test with the text"
    )


# ------------------------------------------------------------------ MyST that renders as written

FENCE = re.compile(r"^ {0,3}(?P<fence>`{3,}|~{3,}|:{3,})(?P<info>.*)$")
#: Directives whose content is literal text, not Markdown.
LITERAL_DIRECTIVES = ("code", "code-block", "code-cell", "math", "raw", "eval-rst", "literalinclude")


def fence_problems(source: str, offset: int = 0) -> list[str]:
    """What is wrong with the fences of one Markdown source, as markdown-it (MyST's parser)
    reads them. A fence's content runs to the first closing fence: the same character, at
    least as long, nothing after it. A directive's content is Markdown and is checked in turn.
    Problems: a backtick fence whose info string holds a backtick (CommonMark does not read it
    as a fence at all, so its content and everything to the next bare fence is mangled), a fence
    closed by a longer one, a bare colon fence that closes nothing, a fence never closed."""
    problems = []
    lines = source.splitlines()
    n = 0
    while n < len(lines):
        m = FENCE.match(lines[n])
        if not m:
            n += 1
            continue
        fence, info = m["fence"], m["info"].strip()
        where = f"line {offset + n + 1}"
        if fence[0] == "`" and "`" in info:
            problems.append(f"{where}: {lines[n].strip()!r} is not a fence (a backtick in the info string)")
            n += 1
            continue
        if fence[0] == ":" and not info:
            problems.append(f"{where}: a bare {fence} closes nothing")
            n += 1
            continue
        close = None
        for k in range(n + 1, len(lines)):
            c = FENCE.match(lines[k])
            if c and c["fence"][0] == fence[0] and len(c["fence"]) >= len(fence) and not c["info"].strip():
                close = k
                break
        if close is None:
            problems.append(f"{where}: {fence}{info} is never closed (it swallows the rest of the cell)")
            break
        closing = FENCE.match(lines[close])["fence"]
        if len(closing) != len(fence):
            problems.append(f"line {offset + close + 1}: {fence} opened at {where} is closed by {closing}")
        directive = re.match(r"\{([\w:-]+)\}", info)
        if directive and directive.group(1) not in LITERAL_DIRECTIVES:
            body = lines[n + 1 : close]
            while body and body[0].startswith(":") and not FENCE.match(body[0]):  # directive options
                body = body[1:]
            problems += fence_problems("\n".join(body), offset + close - len(body))
        n = close + 1
    return problems


def _pages() -> list[Path]:
    return [*CHAPTERS, *MD_PAGES]


@pytest.mark.parametrize("path", _pages(), ids=lambda p: p.name)
def test_every_fence_is_closed_by_a_fence_of_the_same_length(path):
    bad = {}
    for i, source in enumerate(_markdown(path)):
        problems = fence_problems(source)
        if problems:
            bad[f"markdown cell {i}" if path.suffix == ".ipynb" else path.name] = problems
    assert not bad, f"{path.name}: fences that do not render as written: {bad}"


def test_the_fence_check_catches_a_backtick_in_an_admonition_title():
    broken = "```{admonition} Algorithm 2: as `quadlab.runs.ppo` sets it up\n:class: note\n\n1. step\n```\n\ntext\n"
    assert any("not a fence" in p for p in fence_problems(broken))
    assert any("never closed" in p for p in fence_problems(broken))
    nested = "````{admonition} Solution\n:class: dropdown\n\n```python\nx = 1\n```\n````\n"
    assert fence_problems(nested) == []
    assert any("closed by" in p for p in fence_problems("```{note}\ntext\n````\n"))


ADMONITION = re.compile(r"^ {0,3}(`{3,}|~{3,}|:{3,})\{admonition\}(?P<title>.*)$")


@pytest.mark.parametrize("path", _pages(), ids=lambda p: p.name)
def test_admonition_titles_are_plain_text(path):
    """An admonition's title is its fence's info string: a backtick there ends the fence
    (CommonMark), and an empty title is an error in MyST. Write code names in the body."""
    bad = []
    for source in _markdown(path):
        for line in source.splitlines():
            m = ADMONITION.match(line)
            if m and ("`" in m["title"] or not m["title"].strip()):
                bad.append(line)
    assert not bad, f"{path.name}: admonition titles MyST cannot take as plain text: {bad}"


# ------------------------------------------------------------------ numbering and figure names


def test_the_sidebar_numbers_the_chapters_in_order():
    """The prose says "chapter 5": the sidebar must show that number, so the chapters are one
    numbered part of _toc.yml, in the order of their file names, and nothing else is numbered."""
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    parts = toc.get("parts", [])
    numbered = [p for p in parts if p.get("numbered")]
    assert len(numbered) == 1, "exactly one part of _toc.yml, the chapters, should be numbered"
    files = [c["file"] for c in numbered[0]["chapters"]]
    assert files == [f"book/{p.stem}" for p in CHAPTERS], (
        f"the numbered part should hold the chapters in order: {files}"
    )
    for position, path in enumerate(CHAPTERS, 1):
        assert int(path.name[:2]) == position, f"{path.name} would show as chapter {position}"
    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    assert config["sphinx"]["config"].get("numfig"), "numfig numbers the figures per chapter (Fig. 5.3)"


def test_chapter_numbers_in_the_prose_exist():
    pattern = re.compile(r"\b[Cc]hapters? (\d+)(?: (?:to|and) (\d+))?")
    bad = []
    for path in _pages():
        for text in _markdown(path):
            for m in pattern.finditer(text):
                for number in filter(None, m.groups()):
                    if not 1 <= int(number) <= len(CHAPTERS):
                        bad.append(f"{path.name}: {m.group(0)!r}")
    assert not bad, f"chapter numbers that the sidebar does not have: {bad}"


PAPER_FIGURE = re.compile(r"(?P<before>\S+\s+)?\bFig(?:ure)?s?\.?\s*\d", re.IGNORECASE)


def test_the_papers_figures_are_called_paper_fig():
    """The book numbers its own figures (Fig. 5.3), so "Fig. 3" alone would read as one of
    them: a figure of the paper is "paper Fig. 3" everywhere, in the prose and in captions."""
    bad = []
    for path in _pages():
        texts = _markdown(path) + (_figure_texts(path) if path.suffix == ".ipynb" else [])
        for text in texts:
            for m in PAPER_FIGURE.finditer(text):
                if (m["before"] or "").strip().lower() != "paper":
                    start = max(m.start() - 30, 0)
                    bad.append(f"{path.name}: ...{_flat(text[start : m.end() + 10])}...")
    assert not bad, f"the paper's figures without 'paper': {bad}"


# ------------------------------------------------------------------ the shipped numbers


@functools.cache
def _experiment(name: str):
    from quadlab.analysis.shipped import ShippedResultsMissing, load_experiment

    try:
        return load_experiment(name)
    except ShippedResultsMissing as missing:  # a copy of the book without its results
        pytest.skip(str(missing))


@functools.cache
def _claims(learner: str) -> pd.DataFrame:
    experiment = _experiment("paper" if learner == "SAC" else "paper-ppo")
    if experiment.n_finished < experiment.n_total:
        pytest.skip(f"the sentences describe the complete {learner} grid")
    return experiment.claims()


def _row(claims: pd.DataFrame, claim: str, metric: str) -> pd.Series:
    rows = claims[(claims["claim"] == claim) & (claims["metric"] == metric)]
    assert len(rows) == 1, f"no single claims row {claim!r} ({metric})"
    return rows.iloc[0]


@functools.cache
def _energy_speed():
    from quadlab.analysis import energy_speed
    from quadlab.runs.experiments import experiment_configs

    history = _experiment("energy-speed").history
    result = energy_speed.analyse_energy_speed(history, experiment_configs("energy-speed", quick=False))
    if len(result.runs) < result.n_total:
        pytest.skip("the sentences describe the complete energy-speed grid")
    return result


def _estimate(result, measure: str, kind: str, gaits: str) -> pd.DataFrame:
    est = result.estimates
    return est[(est["measure"] == measure) & (est["estimate"] == kind) & (est["gaits"] == gaits)]


def test_ch08_claims_caption_does_not_read_an_uncorrected_interval_as_a_verdict():
    """Chapter 8's claims figure: "Look for the rows whose interval excludes zero; all others
    are not resolved" was false, since the intervals are not Holm-corrected. Rows of both
    kinds exist in the shipped SAC table, so every caption that points at intervals that
    exclude the null must say that they are not corrected."""
    sac = _claims("SAC")
    tested = sac[sac["verdict"].isin(["supported", "contradicted", "not resolved"])]
    outside = (tested["ci_lo"] > tested["null"]) | (tested["ci_hi"] < tested["null"])
    assert (outside & (tested["verdict"] == "not resolved")).any(), (
        "no row excludes the null and stays not resolved: the caption's warning could go"
    )
    resolved = tested["verdict"] != "not resolved"
    assert outside[resolved].all(), "a resolved row whose interval holds the null: the caption would mislead"
    for path in CHAPTERS:
        for caption in _figure_texts(path):
            if re.search(r"interval\S* exclud", caption):
                assert "not corrected" in caption, f"{path.name}: caption reads intervals as verdicts: {caption!r}"


def test_ch03_trot_rhythm_strides_in_whole_physics_steps():
    """Chapter 3 said the 3 Hz trot rhythm strides 3.03 times a second "because the stride is
    measured in whole control steps (seven steps of 0.05 s)", which gives 2.86. The stride is
    the median of strides that each last a whole number of physics steps (0.01 s)."""
    import gymnasium as gym

    from quadlab import ENV_ID
    from quadlab.measure.metrics import episode_record
    from quadlab.measure.rollout import run_episode
    from quadlab.studies.controllers import RHYTHMS, sine_policy

    _says("03_reward_and_metrics", "each stride lasts a whole number of physics steps of")
    env = gym.make(ENV_ID, gait="trot", target_speed=3.0, episode_steps=300)
    record = episode_record(run_episode(sine_policy(env, **RHYTHMS["trot"]), env, seed=0)[0])
    physics_dt, control_dt = env.unwrapped.model.opt.timestep, env.unwrapped.dt
    assert record["contact_rate"] == "physics"
    in_physics_steps = 1 / (record["stride_frequency"] * physics_dt)
    in_control_steps = 1 / (record["stride_frequency"] * control_dt)
    assert in_physics_steps == pytest.approx(round(in_physics_steps), abs=1e-9)
    assert abs(in_control_steps - round(in_control_steps)) > 0.1, "the stride is no whole number of control steps"
    assert "seven steps of 0.05 s" not in _prose("03_reward_and_metrics")


def test_ch02_a_slow_swing_costs_k_only_in_the_limit():
    """Chapter 2 said "a slow swing costs about k per rad²" and then quoted 304 J/rad² at
    1.5 Hz for a joint with k = 240. The swing costs k only in the limit of a very slow swing,
    and more at every higher frequency."""
    from quadlab.sim.model import build_model, joint_table
    from quadlab.studies.resonance import linear_swing_cost

    _says("02_quadruped", "A very slow swing costs $k$ per rad² (the limit as the frequency falls to zero)")
    _says("02_quadruped", "A faster swing costs more than $k$")
    assert "a slow swing costs about $k$" not in _prose("02_quadruped")
    joints = pd.DataFrame(joint_table(build_model())).set_index("joint").iloc[:6]
    frequencies = np.linspace(0.05, 10.0, 400)
    for name, j in joints.iterrows():
        cost = linear_swing_cost(j.stiffness, j.damping, j.inertia, frequencies)
        assert cost[0] == pytest.approx(j.stiffness, rel=0.02), f"{name}: a very slow swing should cost k"
        assert (np.diff(cost) > 0).all(), f"{name}: the cost should rise with the frequency"
    thigh = joints.loc["lh_thigh"]
    at_1_5 = linear_swing_cost(thigh.stiffness, thigh.damping, thigh.inertia, 1.5)
    at_fn = linear_swing_cost(thigh.stiffness, thigh.damping, thigh.inertia, thigh.natural_frequency_hz)
    assert at_1_5 > 1.1 * thigh.stiffness, "at 1.5 Hz the damper already adds to k"
    assert at_fn > at_1_5, "the damper outweighs what the spring saves"


def test_ch01_and_ch06_agree_about_the_running_trot():
    """Chapter 1's exercise 3 said speed 3 "supports the authors' own suspicion" of a
    running trot, where chapter 6 found "the guess does not fit" (chapter 10 now, with the
    energy-speed runs). The Froude number makes speed 3 a fast trot; the energy-speed runs show
    it is not past the trot's cheapest speed."""
    from quadlab.measure.body import standing_hip_height
    from quadlab.sim.constants import G

    _says("10_energy_and_speed", "For this learner the guess does not fit.")
    _says("01_introduction", "so for those runs the guess does not fit")
    for path in CHAPTERS:
        text = _flat("\n".join(_markdown(path)))
        assert not re.search(r"supports the authors'[^.]*(running trot|suspicion)", text), path.name
        assert "which fits the authors' suggestion" not in text, path.name
    assert 3.0 < math.sqrt(2.5 * G * standing_hip_height()), "speed 3 should lie below a Froude number of 2.5"
    result = _energy_speed()
    trot_min = _estimate(result, "index_per_metre", "speed of minimum", "trot").iloc[0]
    cells = result.cells.set_index(["gait", "target_speed"])
    at_3 = cells.loc[("trot", 3.0)]
    assert trot_min["speed_lo"] <= at_3["reached_speed"] <= trot_min["speed_hi"], (
        "the trot runs at target 3 are no longer at their cheapest speed: chapters 1 and 6 say the guess does not fit"
    )


def test_ch05_convergence_table_uses_the_t_interval_over_runs():
    """Chapter 5's convergence table used the percentile bootstrap that chapter 6 shows
    under-covering with three seeds; it now uses Student's t over the runs, as the plan."""
    from quadlab.analysis import convergence, tables
    from quadlab.analysis.energy_speed import t_interval

    _says("05_gait_specification", "a 95 % t interval over seeds (Student's t on the runs' values")
    assert "bootstrap interval over seeds" not in _prose("05_gait_specification")
    cell = next(_source(c) for c in _cells(BOOK / "05_gait_specification.ipynb") if "convergence_table(" in _source(c))
    assert 'interval="bootstrap"' not in cell
    history = _experiment("gait-spec").history
    table = tables.convergence_table(history, "distance")
    per_run = convergence(history, "distance")
    for condition, runs in per_run.groupby("condition"):
        mean, lo, hi = t_interval(runs["auc"])
        assert table.loc[condition, "AUC (distance)"] == f"{mean:,.1f} [{lo:,.1f}, {hi:,.1f}]", condition
