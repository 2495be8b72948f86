"""The paper's figures, redrawn from a results folder, and a picture of the claims table.

==============================  ==================================================================
function                        figure
==============================  ==================================================================
:func:`plot_learning_curves`    any conditions: one row per metric, mean line and std band
:func:`figure_2`                no specification / trot / gallop at speed 3 (paper Fig. 2)
:func:`figure_3`                gait diagrams of the final policies (paper Fig. 3)
:func:`figure_4`                trot and gallop at speeds 3 and 5 (paper Fig. 4)
:func:`figure_5`                min / default / max spring effect, gallop at speed 3 (paper Fig. 5)
:func:`plot_claims`             each claim's effect with its 95 % CI
(energy-speed)                  :func:`quadlab.analysis.energy_speed.plot_energy_speed`
:func:`experiment_figures`      all figures of an experiment, written as PNG files
==============================  ==================================================================

Every function returns a :class:`matplotlib.figure.Figure` made without pyplot, so nothing
opens a window, notebooks show each figure once, and no figure stays alive in pyplot's
registry after it is dropped. Text is never set below matplotlib's "medium" size (the rc
``font.size``; 11 pt in the book's chapters, ``book/matplotlibrc``), and files are written at
:data:`DPI` dots per inch, so that labels stay readable when a page scales a figure down.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from quadlab import analysis
from quadlab.util.validate import finite_number

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from quadlab.measure.rollout import Rollout

#: Axis labels: the quantity, which definition, and the unit.
METRIC_LABELS: dict[str, str] = {
    "distance": "distance, Eq. 2 (m)",
    "energy_index": "energy index, Eq. 3",
    "tracking_score": "tracking score (m/s · step)",
    "return": "return, Eq. 1",
    "positive_work": "positive joint work (J)",
    "abs_work": "absolute joint work (J)",
    "energy_per_metre": "positive work per metre (J/m)",
    "index_per_metre": "energy index per metre (1/m)",
    "cost_of_transport": "cost of transport, W⁺/(m g d)",
    "mean_speed": "mean speed (m/s)",
}
#: matplotlib's default cycle, the colours of the paper's figures, in caption order.
PAPER_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
#: Colours of the claims plot by verdict; "not resolved" (and "no data") is grey.
VERDICT_COLOURS: dict[str, str] = {"supported": "tab:green", "contradicted": "tab:red", "by construction": "tab:blue"}
UNRESOLVED_COLOUR = "0.45"
#: Panel titles of the claims plot, by the claims table's ``statistic``.
STATISTIC_TITLES: dict[str, str] = {
    "auc": "area under the learning curve / training length",
    "steps_to_fraction": "training steps to 90 % of the final value",
    "fraction of runs": "fraction of runs with the intended modal gait (null 0.5)",
    "final": "final value (last 10 evaluations; per metre: ratio of sums)",
}

FIGURE_2 = {"none-v3-default": "no specification", "trot-v3-default": "trot", "gallop-v3-default": "gallop"}
FIGURE_4 = {
    "trot-v3-default": "trot, v = 3",
    "trot-v5-default": "trot, v = 5",
    "gallop-v3-default": "gallop, v = 3",
    "gallop-v5-default": "gallop, v = 5",
}
FIGURE_5 = {
    "gallop-v3-min": "minimum spring effect",
    "gallop-v3-default": "default spring effect",
    "gallop-v3-max": "maximum spring effect",
}
DEFAULT_METRICS = ("distance", "energy_index")
#: Dots per inch of the figure files (:func:`save_figure`), as of the book's inline figures.
DPI = 150
#: Decimals of the numbers in the gait-diagram titles (:func:`figure_3`).
CAPTION_DECIMALS = 2


def metric_label(metric: str) -> str:
    """The y-axis label of a metric (its name if it has no entry in :data:`METRIC_LABELS`)."""
    return METRIC_LABELS.get(metric, metric.replace("_", " "))


# --------------------------------------------------------------------------- learning curves


def plot_learning_curves(
    history: pd.DataFrame,
    conditions: Sequence[str],
    metrics: Sequence[str] = DEFAULT_METRICS,
    labels: Sequence[str] | Mapping[str, str] | None = None,
    colors: Sequence[str] | Mapping[str, str] | None = None,
    title: str | None = None,
) -> Figure:
    """Learning curves of ``conditions``: one row of axes per metric (performance on top,
    energy below, as in the paper), the mean over seeds as a line and mean +- std as a band.

    ``labels`` and ``colors`` are lists in the order of ``conditions`` or dicts by condition
    (default: the condition names and matplotlib's colour cycle, which the paper used). The
    legend gives each condition's number of seeds. Conditions without runs are left out; if
    none has runs, the axes say so.
    """
    if isinstance(metrics, str):
        metrics = (metrics,)
    if not metrics:
        raise ValueError("metrics must name at least one metric")
    labels_by = _by_condition(conditions, labels, list(conditions))
    colors_by = _by_condition(conditions, colors, [f"C{i % 10}" for i in range(len(conditions))])
    fig = Figure(figsize=(6.4, 2.6 * len(metrics) + 0.4), layout="constrained")
    axes = fig.subplots(len(metrics), 1, sharex=True, squeeze=False)[:, 0]
    drawn = False
    for ax, metric in zip(axes, metrics):
        curves = analysis.learning_curves(history, metric)
        for cond in conditions:
            c = curves[curves["condition"] == cond]
            if c.empty:
                continue
            drawn = True
            x = c["timesteps"].to_numpy(dtype=float) / 1000
            n = int(history.loc[history["condition"] == cond, "run_id"].nunique())
            ax.plot(
                x,
                c["mean"],
                color=colors_by[cond],
                lw=1.5,
                label=f"{labels_by[cond]} (n = {n} seed{'s' if n != 1 else ''})",
            )
            ax.fill_between(
                x, c["lo"].to_numpy(dtype=float), c["hi"].to_numpy(dtype=float), color=colors_by[cond], alpha=0.2, lw=0
            )
        ax.set_ylabel(metric_label(metric))
        ax.grid(alpha=0.3)
    if drawn:
        axes[0].legend(loc="best")
    else:
        for ax in axes:
            ax.text(
                0.5, 0.5, "no finished runs", transform=ax.transAxes, ha="center", va="center", color=UNRESOLVED_COLOUR
            )
    axes[-1].set_xlabel("training steps (thousands)")
    if title:
        fig.suptitle(title)
    return fig


def _by_condition(
    conditions: Sequence[str], given: Sequence[str] | Mapping[str, str] | None, default: list[str]
) -> dict[str, str]:
    if given is None:
        return dict(zip(conditions, default))
    if isinstance(given, Mapping):
        return {c: given.get(c, d) for c, d in zip(conditions, default)}
    if len(given) != len(conditions):
        raise ValueError(f"got {len(given)} labels/colours for {len(conditions)} conditions")
    return dict(zip(conditions, given))


def figure_2(history: pd.DataFrame, metrics: Sequence[str] = DEFAULT_METRICS) -> Figure:
    """Paper Fig. 2: no specification (blue), trot (orange) and gallop (green) at speed 3."""
    return plot_learning_curves(
        history,
        list(FIGURE_2),
        metrics,
        labels=FIGURE_2,
        colors=PAPER_COLOURS[:3],
        title="Gait mode specification (v = 3)",
    )


def figure_4(history: pd.DataFrame, metrics: Sequence[str] = DEFAULT_METRICS) -> Figure:
    """Paper Fig. 4: trot v3 (blue), trot v5 (orange), gallop v3 (green), gallop v5 (red)."""
    return plot_learning_curves(
        history, list(FIGURE_4), metrics, labels=FIGURE_4, colors=PAPER_COLOURS, title="Trot and gallop at two speeds"
    )


def figure_5(history: pd.DataFrame, metrics: Sequence[str] = DEFAULT_METRICS) -> Figure:
    """Paper Fig. 5: minimum (blue), default (orange), maximum (green) spring effect; gallop, v3."""
    return plot_learning_curves(
        history,
        list(FIGURE_5),
        metrics,
        labels=FIGURE_5,
        colors=PAPER_COLOURS[:3],
        title="Joint-spring effect (gallop, v = 3)",
    )


# --------------------------------------------------------------------------- gait diagrams


def _caption_number(x: object, wrap: bool = False) -> str:
    """``x`` with :data:`CAPTION_DECIMALS` decimals, "–" when it is missing or not finite.

    With ``wrap`` the number is a phase, a fraction of a stride: it is rounded to the shown
    decimals first and then wrapped into [0, 1), so that a lag of 0.998 (a foot landing just
    before the other, in phase) reads 0.00 and not 1.00.
    """
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)) or not math.isfinite(x):
        return "–"
    value = round(float(x), CAPTION_DECIMALS)
    if wrap:
        value = value % 1.0 + 0.0  # (+ 0.0 turns a -0.0 into 0.0)
    return f"{value:.{CAPTION_DECIMALS}f}"


def _gait_caption(record: Mapping[str, object]) -> str:
    """Two lines for a gait diagram's title: the duty factors, and the lags (fractions of a
    stride in [0, 1), see :mod:`quadlab.measure.gait_analysis`)."""
    duty = " ".join(f"{f} {_caption_number(record[f'duty_{f}'])}" for f in ("LF", "RF", "LH", "RH"))
    lag = {
        k: _caption_number(record[k], wrap=True)
        for k in ("lag_fore_lr", "lag_hind_lr", "lag_fore_hind", "lag_diagonal")
    }
    return (
        f"duty {duty}\n"
        f"lags: fore L→R {lag['lag_fore_lr']}, hind L→R {lag['lag_hind_lr']}, "
        f"hind→fore {lag['lag_fore_hind']}, LF→RH {lag['lag_diagonal']}"
    )


def figure_3(
    rollouts_by_condition: Mapping[str, Rollout], seconds: float = 3.0, labels: Mapping[str, str] | None = None
) -> Figure:
    """Paper Fig. 3: one gait diagram per condition over the last ``seconds`` of an episode
    (with none, a figure that says "no finished runs", as the learning curves do).

    Each title gives the gait label of the whole episode (:func:`quadlab.measure.metrics.episode_record`),
    its duty factors and its lags (fractions of a stride in [0, 1), two decimals; see
    :mod:`quadlab.measure.gait_analysis`).
    """
    from quadlab.measure.gait_analysis import plot_gait_diagram
    from quadlab.measure.metrics import episode_record

    seconds = finite_number("seconds", seconds, above=0)
    if not rollouts_by_condition:  # no finished run yet: say so where the diagrams would be
        fig = Figure(figsize=(8, 1.6), layout="constrained")
        ax = fig.subplots()
        ax.set_axis_off()
        ax.text(0.5, 0.5, "no finished runs", transform=ax.transAxes, ha="center", va="center", color=UNRESOLVED_COLOUR)
        fig.suptitle("Gait diagrams of the final policies", fontsize="large")
        return fig
    n = len(rollouts_by_condition)
    fig = Figure(figsize=(8, 2.2 * n + 0.4), layout="constrained")
    axes = fig.subplots(n, 1, squeeze=False)[:, 0]
    for ax, (cond, r) in zip(axes, rollouts_by_condition.items()):
        record = episode_record(r)
        t_end = r.steps * r.dt
        plot_gait_diagram(r.foot_contact, r.dt, ax=ax, t_start=max(0.0, t_end - seconds), t_end=t_end)
        name = (labels or {}).get(cond, cond)
        ax.set_title(f"{name}: {record['label']}; {_gait_caption(record)}", fontsize="medium")
    fig.suptitle("Gait diagrams of the final policies (stance bars; left orange, right blue)", fontsize="large")
    return fig


# --------------------------------------------------------------------------- claims


def plot_claims(claims: pd.DataFrame) -> Figure:
    """Each claim's effect with its 95 % CI as an error bar, one panel per kind of effect
    (statistic and metric have their own scale), the null value (0, or 0.5 for the gait
    fractions) as a vertical line, and colours by verdict: green supported, red contradicted,
    blue by construction, grey not resolved. The intervals are the table's: Welch t intervals
    of differences, Clopper-Pearson intervals of the gait fractions; the verdicts rest on the
    Holm-adjusted p, not on whether an interval crosses the line. Rows without data are named
    with "no data". The arrow after each comparison shows the side the paper expects."""
    if claims.empty:
        raise ValueError("the claims table is empty")
    keys = list(dict.fromkeys(zip(claims["statistic"], claims["metric"])))
    sizes = [int(((claims["statistic"] == s) & (claims["metric"] == m)).sum()) for s, m in keys]
    fig = Figure(figsize=(8, 0.32 * sum(sizes) + 0.75 * len(keys) + 0.5), layout="constrained")
    axes = fig.subplots(len(keys), 1, squeeze=False, gridspec_kw={"height_ratios": [s + 1.2 for s in sizes]})[:, 0]
    for ax, (stat, metric) in zip(axes, keys):
        rows = claims[(claims["statistic"] == stat) & (claims["metric"] == metric)].reset_index(drop=True)
        _claims_panel(ax, rows)
        ax.set_title(f"{STATISTIC_TITLES.get(stat, stat)}: {metric_label(metric)}", fontsize="medium", loc="left")
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=c, marker="o", ls="", label=v)
        for v, c in (*VERDICT_COLOURS.items(), ("not resolved", UNRESOLVED_COLOUR))
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=4, frameon=False)
    fig.suptitle("Claims of the paper: effect and 95 % CI (arrow: expected side)", fontsize="large")
    return fig


def _claims_panel(ax: Axes, rows: pd.DataFrame) -> None:
    y = np.arange(len(rows))
    null = float(rows["null"].iloc[0]) if "null" in rows else 0.0
    ax.axvline(null, color="k", lw=0.8)
    names = []
    for i, row in rows.iterrows():
        arrow = "→" if row["expected_sign"] > 0 else "←"
        names.append(f"{row['comparison']} {arrow}")
        if not np.isfinite(row["effect"]):
            ax.text(null, i, "  no data", va="center", color=UNRESOLVED_COLOUR)
            continue
        colour = VERDICT_COLOURS.get(row["verdict"], UNRESOLVED_COLOUR)
        lo, hi = row["ci_lo"], row["ci_hi"]
        err = [[max(row["effect"] - lo, 0)], [max(hi - row["effect"], 0)]] if np.isfinite(lo) else None
        ax.errorbar(row["effect"], i, xerr=err, fmt="o", color=colour, capsize=3, ms=4)
    ax.set_yticks(y, labels=names)
    ax.set_ylim(len(rows) - 0.5, -0.5)
    ax.grid(axis="x", alpha=0.3)


# --------------------------------------------------------------------------- files


def save_figure(fig: Figure, path: str | Path, dpi: int = DPI) -> Path:
    """Write ``fig`` as PNG to ``path`` atomically (a temporary name in the same folder,
    then :func:`os.replace`), so a reader never sees half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}.png")
    try:
        fig.savefig(tmp, dpi=dpi, format="png")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


_EXPERIMENT_FIGURES: dict[str, tuple[str, ...]] = {
    "gait-spec": ("figure_2", "figure_3"),
    "trot-gallop": ("figure_4",),
    "springs": ("figure_5",),
    "paper": ("figure_2", "figure_3", "figure_4", "figure_5", "claims"),
    "energy-speed": ("energy_speed",),
}
_CURVE_FIGURES = {"figure_2": (figure_2, FIGURE_2), "figure_4": (figure_4, FIGURE_4), "figure_5": (figure_5, FIGURE_5)}


def _first_rollouts(configs, history: pd.DataFrame, conditions: Sequence[str], results_dir: Path) -> dict[str, Rollout]:
    """The first final episode of the lowest-seed finished run of each condition."""
    from quadlab.runs.results import load_final_rollouts

    out = {}
    done = set(history["run_id"])
    for cond in conditions:
        runs = sorted((c for c in configs if c.condition == cond and c.run_id in done), key=lambda c: c.seed)
        if runs:
            rollouts = load_final_rollouts(runs[0], results_dir)
            if rollouts:
                out[f"{FIGURE_2.get(cond, cond)} (seed {runs[0].seed})"] = rollouts[0]
    return out


def experiment_figures(
    experiment: str,
    results_dir: str | Path,
    out_dir: str | Path,
    quick: bool | None = None,
    report: Callable[[str], object] | None = None,
) -> list[Path]:
    """Draw the figures of an experiment from its finished runs and write them as PNG files.

    "gait-spec": ``figure_2.png`` and ``figure_3.png``; "trot-gallop": ``figure_4.png``;
    "springs": ``figure_5.png``; "paper": all four plus ``claims.png``; "energy-speed":
    ``energy_speed.png`` (:func:`quadlab.analysis.energy_speed.plot_energy_speed`) with its
    tables beside it as ``energy_speed_runs.csv``, ``energy_speed_cells.csv`` and
    ``energy_speed_estimates.csv``; a user grid file: ``learning_curves.png`` with all its
    conditions. ``quick`` picks the quick-mode runs (default: quick mode's setting).
    Unfinished runs are skipped, and so is a figure none of whose conditions has a finished
    run; raises ValueError if the experiment has no finished run at all. ``report`` is given
    each line of a text summary where a figure has one (energy-speed: what was estimated and
    what could not be). Returns the paths written.
    """
    from quadlab.runs.experiments import experiment_configs
    from quadlab.runs.results import load_history

    results_dir, out_dir = Path(results_dir), Path(out_dir)
    configs = experiment_configs(experiment, quick=quick)
    history = load_history(configs, results_dir)
    if history.empty:
        raise ValueError(f"{experiment}: none of its {len(configs)} runs is finished in {results_dir}")
    present = set(history["condition"])
    paths: list[Path] = []

    def write(fig: Figure, name: str) -> None:
        paths.append(save_figure(fig, out_dir / f"{name}.png"))

    names = _EXPERIMENT_FIGURES.get(experiment)
    if names is None:  # a user grid: every condition in one figure
        from quadlab.runs.config import condition_labels

        # one curve per exact condition: conditions that share a short label get longer ones
        labels = condition_labels(configs)
        history = history.assign(condition=history["condition_key"].map(labels))
        order = list(dict.fromkeys(labels[c.condition_key] for c in configs))
        write(plot_learning_curves(history, order, title=str(experiment)), "learning_curves")
        return paths
    for name in names:
        if name in _CURVE_FIGURES:
            draw, conditions = _CURVE_FIGURES[name]
            if present & set(conditions):
                write(draw(history), name)
        elif name == "figure_3":
            rollouts = _first_rollouts(configs, history, list(FIGURE_2), results_dir)
            if rollouts:
                write(figure_3(rollouts), name)
        elif name == "energy_speed":
            from quadlab.analysis import energy_speed

            result = energy_speed.analyse_energy_speed(history, configs)
            write(energy_speed.plot_energy_speed(result), name)
            paths.extend(energy_speed.write_tables(result, out_dir, name))
            if report is not None:
                for line in result.summary():
                    report(line)
        elif name == "claims":
            by_run = analysis.load_rollouts_by_run(configs, results_dir)
            write(plot_claims(analysis.claims_table(history, by_run)), name)
    return paths
