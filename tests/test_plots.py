"""quadlab.analysis.plots: figures from synthetic data, and the figure files of a real quick sweep."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.text import Text
from test_analysis import BOUND, ROTARY, STEPS, TROT, fake_rollout, make_history, paper_history, rising

from quadlab import analysis, cli
from quadlab.analysis import plots
from quadlab.runs.experiments import experiment_configs

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def legend_texts(ax) -> list[str]:
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend else []


def test_learning_curves_one_row_per_metric_line_and_band_per_condition():
    h = make_history({"gallop-v3-default": rising(100, 2000), "trot-v3-default": rising(90, 4000)})
    fig = plots.plot_learning_curves(
        h,
        ["gallop-v3-default", "trot-v3-default"],
        metrics=("distance", "energy_index", "cost_of_transport"),
        labels=["gallop", "trot"],
        colors=["red", "blue"],
        title="t",
    )
    assert isinstance(fig, Figure)
    axes = fig.get_axes()
    assert len(axes) == 3
    for ax in axes:
        assert len(ax.get_lines()) == 2 and len(ax.collections) == 2  # mean lines, std bands
    assert legend_texts(axes[0]) == ["gallop (n = 3 seeds)", "trot (n = 3 seeds)"]
    assert axes[0].get_ylabel() == "distance, Eq. 2 (m)"
    assert axes[1].get_ylabel() == "energy index, Eq. 3"
    assert "cost of transport" in axes[2].get_ylabel()
    assert "thousands" in axes[-1].get_xlabel()
    line = axes[0].get_lines()[0]
    assert line.get_xdata().max() == pytest.approx(STEPS[-1] / 1000)
    assert to_hex(line.get_color()) == to_hex("red")


def test_learning_curves_skip_missing_conditions_and_say_when_nothing_is_there():
    h = make_history({"trot-v3-default": rising(90, 4000)}, seeds=(0,))
    fig = plots.plot_learning_curves(h, ["trot-v3-default", "gallop-v3-default"])
    ax = fig.get_axes()[0]
    assert len(ax.get_lines()) == 1 and legend_texts(ax) == ["trot-v3-default (n = 1 seed)"]
    empty = plots.plot_learning_curves(h.iloc[0:0], ["trot-v3-default"])
    assert all(len(a.get_lines()) == 0 and a.texts[0].get_text() == "no finished runs" for a in empty.get_axes())
    with pytest.raises(ValueError, match="labels"):
        plots.plot_learning_curves(h, ["trot-v3-default"], labels=["a", "b"])


@pytest.mark.parametrize(
    "draw, n_lines, colours",
    [
        (plots.figure_2, 3, ["tab:blue", "tab:orange", "tab:green"]),
        (plots.figure_4, 4, ["tab:blue", "tab:orange", "tab:green", "tab:red"]),
        (plots.figure_5, 3, ["tab:blue", "tab:orange", "tab:green"]),
    ],
)
def test_paper_figures_have_the_papers_layout_and_colours(draw, n_lines, colours):
    h = paper_history(+1)
    fig = draw(h)
    axes = fig.get_axes()
    assert len(axes) == 2
    assert [to_hex(line.get_color()) for line in axes[0].get_lines()] == [to_hex(c) for c in colours]
    assert len(axes[1].get_lines()) == n_lines
    assert all(t.endswith("(n = 3 seeds)") for t in legend_texts(axes[0]))
    assert len(draw(h, metrics=("energy_per_metre",)).get_axes()) == 1


def test_figure_2_labels_and_order():
    fig = plots.figure_2(paper_history(+1))
    assert [t.split(" (")[0] for t in legend_texts(fig.get_axes()[0])] == ["no specification", "trot", "gallop"]


def test_figure_3_one_gait_diagram_per_condition_over_the_last_seconds():
    rollouts = {"gallop": fake_rollout(BOUND), "trot": fake_rollout(TROT), "none": fake_rollout(ROTARY)}
    fig = plots.figure_3(rollouts, seconds=2.0)
    axes = fig.get_axes()
    assert len(axes) == 3
    titles = [ax.get_title() for ax in axes]
    assert titles[0].startswith("gallop: bound") and titles[1].startswith("trot: trot-like")
    assert titles[2].startswith("none: gallop")
    assert "duty LF 0.50" in titles[0] and "lags" in titles[0]
    t_end = len(BOUND) * 0.05
    assert axes[0].get_xlim() == pytest.approx((t_end - 2.0, t_end))
    assert len(axes[0].collections) == 4  # one row of stance bars per foot
    empty = plots.figure_3({})  # no finished run: a figure that says so, like the learning curves
    assert [t.get_text() for t in empty.axes[0].texts] == ["no finished runs"]
    with pytest.raises(ValueError, match="seconds"):
        plots.figure_3({}, seconds=0)


def test_plot_claims_one_panel_per_kind_of_effect():
    h = paper_history(+1)
    run_ids = h.drop_duplicates("run_id").set_index("run_id")["condition"]
    pattern = {"gallop-v3-default": BOUND, "trot-v3-default": TROT, "none-v3-default": ROTARY}
    rollouts = {r: [fake_rollout(pattern[c])] for r, c in run_ids.items() if c in pattern}
    claims = analysis.claims_table(h[h["condition"] != "gallop-v3-min"], rollouts)
    fig = plots.plot_claims(claims)
    axes = fig.get_axes()
    kinds = claims[["statistic", "metric"]].drop_duplicates()
    assert len(axes) == len(kinds) == 8
    assert sum(len(ax.get_yticklabels()) for ax in axes) == len(claims)
    n_bars = sum(len(ax.containers) for ax in axes)
    assert n_bars == claims["effect"].notna().sum() < len(claims)  # the min-spring rows say "no data"
    assert any(t.get_text().strip() == "no data" for ax in axes for t in ax.texts)
    gait_panel = next(ax for ax in axes if "fraction" in ax.get_title(loc="left"))
    assert gait_panel.get_lines()[0].get_xdata()[0] == 0.5  # the null line of the gait rows
    with pytest.raises(ValueError):
        plots.plot_claims(claims.iloc[0:0])


def test_save_figure_is_atomic_and_writes_png(tmp_path):
    fig = plots.figure_2(paper_history(+1))
    path = plots.save_figure(fig, tmp_path / "sub" / "f.png")
    assert path.read_bytes()[:8] == PNG_MAGIC
    assert [p.name for p in path.parent.iterdir()] == ["f.png"]  # no temporary left behind


def caption_record(duty: float = 0.5, **lags: object) -> dict[str, object]:
    record: dict[str, object] = {f"duty_{f}": duty for f in ("LF", "RF", "LH", "RH")}
    record.update({"lag_fore_lr": 0.0, "lag_hind_lr": 0.0, "lag_fore_hind": 0.0, "lag_diagonal": 0.0})
    record.update(lags)
    return record


@pytest.mark.parametrize(
    "lag, shown",
    [
        (0.998, "0.00"),  # in phase, the second foot landing just before the first: not 1.00
        (1.0, "0.00"),
        (0.0, "0.00"),
        (0.004, "0.00"),
        (-0.001, "0.00"),  # not "-0.00"
        (0.994, "0.99"),
        (0.5, "0.50"),
        (0.251, "0.25"),
        (1.25, "0.25"),
        (np.float32(0.999), "0.00"),
        (math.nan, "–"),
        (math.inf, "–"),
        (None, "–"),
    ],
)
def test_gait_caption_shows_lags_wrapped_into_one_stride_after_rounding(lag, shown):
    duty_line, lag_line = plots._gait_caption(caption_record(lag_fore_lr=lag)).split("\n")
    assert lag_line.startswith(f"lags: fore L→R {shown},")
    assert "hind L→R 0.00" in lag_line and "LF→RH 0.00" in lag_line
    assert duty_line == "duty LF 0.50 RF 0.50 LH 0.50 RH 0.50"


def test_gait_caption_does_not_wrap_duty_factors():
    duty_line, _ = plots._gait_caption(caption_record(duty=1.0)).split("\n")
    assert duty_line == "duty LF 1.00 RF 1.00 LH 1.00 RH 1.00"  # a foot that never lifts
    assert plots._gait_caption(caption_record(duty=0.998)).startswith("duty LF 1.00")


def test_figure_3_titles_are_readable_and_show_no_lag_of_one():
    fig = plots.figure_3({"gallop": fake_rollout(BOUND), "trot": fake_rollout(TROT)}, seconds=2.0)
    sizes = []
    for ax in fig.get_axes():
        title = ax.get_title()
        lags = title.splitlines()[-1]
        assert lags.startswith("lags: ") and "1.00" not in lags
        texts = [t for t in ax.get_children() if isinstance(t, Text) and t.get_text() == title]
        sizes += [t.get_fontsize() for t in (*texts, *ax.get_yticklabels())]
    assert len(sizes) == 2 * (1 + 4)
    # matplotlib's "medium" (rc font.size, 10 pt by default) or larger: nothing "small"
    assert min(sizes) >= matplotlib.rcParams["font.size"]


BOOK = Path(__file__).resolve().parent.parent / "book"


def test_book_matplotlibrc_is_valid_and_read_by_chapters():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an unknown key is only a warning in matplotlib
        rc = matplotlib.rc_params_from_file(BOOK / "matplotlibrc", fail_on_error=True, use_default_template=False)
    assert rc["figure.dpi"] >= 150 and rc["savefig.dpi"] >= 150
    assert rc["savefig.dpi"] == plots.DPI
    assert rc["font.size"] >= 10 and min(rc[k] for k in ("xtick.labelsize", "ytick.labelsize", "legend.fontsize")) >= 9
    assert "backend" not in rc  # notebooks need the inline backend
    # The chapters run with book/ as working directory, where matplotlib finds the file.
    env = {k: v for k, v in os.environ.items() if k not in ("MATPLOTLIBRC", "MPLBACKEND")}
    done = subprocess.run(
        [sys.executable, "-c", "import matplotlib as m; print(m.matplotlib_fname()); print(m.rcParams['figure.dpi'])"],
        cwd=BOOK,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    fname, dpi = done.stdout.split()
    assert (BOOK / fname).resolve() == (BOOK / "matplotlibrc").resolve()  # a relative name is relative to book/
    assert float(dpi) == rc["figure.dpi"]


# --------------------------------------------------------------------------- a real quick sweep


@pytest.fixture(scope="session")
def quick_results(tmp_path_factory) -> Path:
    """Seed 0 of none, gallop and trot at speed 3, trained in quick mode (a few seconds each)."""
    from quadlab.runs.sweep import sweep

    root = tmp_path_factory.mktemp("quick-sweep")
    configs = experiment_configs("gait-spec", quick=True, seeds=[0])
    assert len(configs) == 3
    sweep(configs, root / "results", root / "cache", workers=1, progress=False)
    return root / "results"


@pytest.mark.slow
def test_experiment_figures_writes_the_gait_spec_pngs(quick_results, tmp_path):
    paths = plots.experiment_figures("gait-spec", quick_results, tmp_path / "figs", quick=True)
    assert [p.name for p in paths] == ["figure_2.png", "figure_3.png"]
    assert all(p.read_bytes()[:8] == PNG_MAGIC for p in paths)
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["figure_2.png", "figure_3.png"]


@pytest.mark.slow
def test_experiment_figures_paper_draws_what_partial_results_allow(quick_results, tmp_path):
    # gallop and trot at v3 (default springs) belong to trot-gallop and springs too
    paths = plots.experiment_figures("paper", quick_results, tmp_path, quick=True)
    assert [p.name for p in paths] == ["figure_2.png", "figure_3.png", "figure_4.png", "figure_5.png", "claims.png"]


@pytest.mark.slow
def test_experiment_figures_without_finished_runs_raises(quick_results, tmp_path):
    with pytest.raises(ValueError, match="none of its"):
        plots.experiment_figures("gait-spec", tmp_path / "empty", tmp_path / "figs", quick=True)
    with pytest.raises(ValueError, match="none of its"):  # the full-budget runs are not there
        plots.experiment_figures("gait-spec", quick_results, tmp_path / "figs", quick=False)


@pytest.mark.slow
def test_cli_figures_command(quick_results, tmp_path, capsys):
    out = tmp_path / "cli"
    assert cli.main(["figures", "gait-spec", "--quick", "--results", str(quick_results), "-o", str(out)]) == 0
    printed = capsys.readouterr().out.split()
    assert [Path(p).name for p in printed] == ["figure_2.png", "figure_3.png"]
    assert cli.main(["figures", "gait-spec", "--quick", "--results", str(tmp_path / "none"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "results folder" in err and "does not exist" in err
    (tmp_path / "empty").mkdir()
    assert cli.main(["figures", "gait-spec", "--quick", "--results", str(tmp_path / "empty"), "-o", str(out)]) == 2
    assert "none of its" in capsys.readouterr().err


@pytest.mark.slow
def test_cli_figures_entry_point(quick_results, tmp_path):
    script = Path(sys.executable).with_name("quadlab")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "quadlab.cli"]
    done = subprocess.run(
        [*cmd, "figures", "trot-gallop", "--quick", "--results", str(quick_results), "-o", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "figure_4.png").read_bytes()[:8] == PNG_MAGIC


@pytest.mark.slow
def test_analysis_on_real_quick_results(quick_results):
    from quadlab.runs.results import load_history

    configs = experiment_configs("gait-spec", quick=True, seeds=[0])
    h = load_history(configs, quick_results)
    assert set(h["condition"]) == {"none-v3-default", "gallop-v3-default", "trot-v3-default"}
    rollouts = analysis.load_rollouts_by_run(configs, quick_results)
    assert set(rollouts) == {c.run_id for c in configs}
    table = analysis.gait_table(rollouts, configs)
    assert len(table) == 3 and table["n_episodes"].eq(configs[0].eval_episodes).all()
    claims = analysis.claims_table(h, rollouts)
    # one seed per condition: no test, so nothing is resolved (the gallop map's gait is by construction)
    assert set(claims["verdict"]) <= {"no data", "not resolved", "by construction"}
    assert claims["p_holm"].isna().all()
    conv = analysis.convergence(h)
    assert len(conv) == 3 and np.isfinite(conv["auc"]).all()
