"""What holds up of the paper's claims: the book's result, computed once from the claims tables.

The index and chapter 1 open with this box. For each claim of the paper it gives, for both
learners, the verdict of ``book/analysis_plan.md`` and one line of why (the deciding
measure's effect and Holm-adjusted p), with a link to the chapter that argues it. The verdicts
are the claims tables' own (:func:`quadlab.analysis.claims.claims_table` on the shipped runs,
as ``quadlab claims`` computes them), so the box cannot drift from the results.

    from findings import holds_up, holds_up_markdown
    rows = holds_up()            # one row per claim: claim, chapter, SAC, PPO
    print(holds_up_markdown())   # the box as MyST, as the pages show it
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pandas as pd

from quadlab.analysis.claims import claims_table
from quadlab.analysis.gait_runs import load_rollouts_by_run
from quadlab.analysis.shipped import load_experiment
from quadlab.analysis.tables import verdict_counts

#: The two learners' claims tables: label, experiment, seeds per condition in the plan.
LEARNERS = (("SAC", "paper", 3), ("PPO", "paper-ppo", 10))
#: Where each group of claims is argued.
CHAPTER_OF_EXPERIMENT = {
    "gait-spec": "05_gait_specification",
    "trot-gallop": "06_trot_vs_gallop",
    "springs": "07_joint_springs",
}
_METRIC_NAMES = {
    "distance": "distance",
    "energy_index": "energy index",
    "energy_per_metre": "work per metre",
    "index_per_metre": "index per metre",
    "cost_of_transport": "cost of transport",
    "gait label": "gait labels",
}
_RESOLVED = ("supported", "contradicted")


@cache
def learner_table(experiment: str, results_dir: str | None = None) -> pd.DataFrame:
    """The claims table of one experiment's finished runs (``quadlab claims EXPERIMENT``)."""
    found = load_experiment(experiment, results_dir)
    if found.history.empty:
        return pd.DataFrame(columns=["claim", "experiment", "metric", "verdict"])
    rollouts = load_rollouts_by_run(found.finished, found.results_dir, physics_contacts=True)
    return claims_table(found.history, rollouts)


def _number(x: float) -> str:
    return f"{x:.3g}" if pd.notna(x) else "n/a"


def _why(row: pd.Series) -> str:
    """One line on a claims row: its measure, effect (or hits) and Holm p."""
    measure = _METRIC_NAMES.get(str(row["metric"]), str(row["metric"]))
    if row["verdict"] == "by construction":
        return "the map copies the left legs' commands to the right legs"
    if row["test"] == "binomial":
        runs = f"{int(row['hits'])} of {int(row['n_a'])} runs" if pd.notna(row["hits"]) else "no runs"
        return f"{runs}, Holm p {_number(row['p_holm'])}"
    what = {"auc": f"mean {measure} over learning", "steps_to_fraction": "steps to 90 % of the final distance"}
    return f"{what.get(str(row['statistic']), measure)} {float(row['effect']):+.3g}, Holm p {_number(row['p_holm'])}"


def learner_cell(rows: pd.DataFrame) -> str:
    """A learner's verdict on one claim over its measures, and why, in one line."""
    if rows.empty:
        return "no data"
    verdicts = rows["verdict"].astype(str)
    if verdicts.nunique() == 1:
        # one verdict for every measure: the measure closest to deciding says why
        best = rows.sort_values("p_holm", na_position="last").iloc[0]
        return f"{verdicts.iloc[0]} ({_why(best)})"
    resolved = rows[verdicts.isin(_RESOLVED)]
    parts = [
        f"{r['verdict']} by {_METRIC_NAMES.get(str(r['metric']), r['metric'])} ({_why(r)})"
        for _, r in resolved.iterrows()
    ]
    others = len(rows) - len(resolved)
    return "; ".join(parts) + f"; not resolved by the other {others}"


@dataclass(frozen=True)
class Finding:
    """One claim of the paper: where it is argued and what each learner's runs say."""

    claim: str
    chapter: str
    verdicts: dict[str, str]  # learner -> its line


def holds_up(results_dir: str | None = None) -> list[Finding]:
    """One :class:`Finding` per claim, in the claims tables' order."""
    tables = {label: learner_table(experiment, results_dir) for label, experiment, _ in LEARNERS}
    order = pd.concat([t[["claim", "experiment"]] for t in tables.values()]).drop_duplicates("claim")
    findings = []
    for claim, experiment in order.itertuples(index=False):
        verdicts = {label: learner_cell(t[t["claim"] == claim]) for label, t in tables.items()}
        findings.append(Finding(str(claim), CHAPTER_OF_EXPERIMENT.get(str(experiment), "09_two_learners"), verdicts))
    return findings


def headline(results_dir: str | None = None) -> str:
    """The result in one sentence per learner: how many rows each verdict has."""
    lines = []
    for label, experiment, seeds in LEARNERS:
        table = learner_table(experiment, results_dir)
        counts = verdict_counts(table) if not table.empty else {}
        tested = sum(v for k, v in counts.items() if k != "by construction")
        lines.append(
            f"{label} at {seeds} seeds: {counts.get('supported', 0)} of {tested} rows supported, "
            f"{counts.get('contradicted', 0)} contradicted, {counts.get('not resolved', 0)} not resolved"
        )
    return "; ".join(lines) + "."


def holds_up_markdown(results_dir: str | None = None, link_prefix: str = "") -> str:
    """The box as MyST markdown: the headline, then one table row per claim."""
    head = "| the paper's claim | " + " | ".join(f"{label}, {seeds} seeds" for label, _, seeds in LEARNERS) + " |"
    lines = [head, "|" + "---|" * (1 + len(LEARNERS))]
    for f in holds_up(results_dir):
        link = f"[{f.claim}]({link_prefix}{f.chapter}.ipynb)"
        lines.append(f"| {link} | " + " | ".join(f.verdicts[label] for label, _, _ in LEARNERS) + " |")
    note = (
        "Each learner's rows are one Holm family ({doc}`the analysis plan <" + link_prefix + "analysis_plan>`); "
        '"not resolved" means the runs cannot decide at the family-wise 5 % level.'
    )
    return "\n".join([headline(results_dir), "", *lines, "", note])


def holds_up_html(results_dir: str | None = None) -> str:
    """The box as HTML, for a notebook cell: the same rows, links to the chapters' pages in
    the book build and to their notebooks in JupyterLab."""
    from html import escape

    from quadlab.util.live_glue import building_book

    ext = ".html" if building_book() else ".ipynb"
    head = "".join(f"<th>{label}, {seeds} seeds</th>" for label, _, seeds in LEARNERS)
    rows = "".join(
        f'<tr><td><a href="{f.chapter}{ext}">{escape(f.claim)}</a></td>'
        + "".join(f"<td>{escape(f.verdicts[label])}</td>" for label, _, _ in LEARNERS)
        + "</tr>"
        for f in holds_up(results_dir)
    )
    return (
        f'<div class="admonition tip"><p class="admonition-title">What holds up</p>'
        f"<p>{escape(headline(results_dir))}</p>"
        f"<table><thead><tr><th>the paper's claim</th>{head}</tr></thead><tbody>{rows}</tbody></table>"
        f'<p>Each learner\'s rows are one Holm family (<a href="analysis_plan{".html" if ext == ".html" else ".md"}">'
        'the analysis plan</a>); "not resolved" means the runs cannot decide at the family-wise 5 % level.</p></div>'
    )


if __name__ == "__main__":  # python book/findings.py: print the box
    print(holds_up_markdown(str(Path(__file__).resolve().parent.parent / "results")))
