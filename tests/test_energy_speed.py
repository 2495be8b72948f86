"""quadlab.analysis.energy_speed: the energy-speed curves, on SYNTHETIC histories.

Every history here is made up in this file: each run's cost of transport and index per
metre follow a known quadratic in its reached speed, plus noise per run, so the estimates
can be checked against the truth. The command-line test builds a tiny fake results folder
(copies of one real PPO run folder with a synthetic history.csv and a re-made manifest).
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from quadlab import cli
from quadlab.analysis import energy_speed as es
from quadlab.runs.config import HISTORY_COLUMNS
from quadlab.runs.experiments import experiment_configs
from quadlab.sim.constants import G
from quadlab.sim.model import build_model, total_mass
from quadlab.util.io import sha256

ROOT = Path(__file__).resolve().parent.parent
MASS = total_mass(build_model())
EPISODE_S = 50.0  # a 1000-step episode at 0.05 s
EVALUATIONS = 12  # per run; the final window is the last 10
EPISODES = 3

# Known curves (cost of transport against speed in m/s). Trot: vertex 3.5, CoT 0.8 there.
# Gallop: trot minus 0.05 (v - 4), so the two cross at exactly v = 4.0 and nowhere else.
TROT = (0.06, -0.42, 0.06 * 3.5**2 + 0.8)
GALLOP = (TROT[0], TROT[1] - 0.05, TROT[2] + 0.20)
FALLING = (0.0, -0.1, 1.5)  # monotone: cheapest at the fastest speed tried
TRUE_MIN = {"trot": 3.5, "gallop": (0.47) / (2 * 0.06)}  # -b / (2a): 3.5 and 3.9167
CROSSOVER = 4.0


def index_of(cost: tuple[float, float, float]) -> tuple[float, float, float]:
    """The index per metre of a synthetic run: 40 times its cost of transport (same shape)."""
    return tuple(40 * k for k in cost)  # type: ignore[return-value]


def synthetic_history(
    curves: dict[str, tuple[float, float, float]],
    speeds: dict[str, list[float]] | list[float] = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0),  # type: ignore[assignment]
    seeds: dict[tuple[str, float], int] | int = 5,
    noise: float = 0.03,
    seed: int = 1,
) -> pd.DataFrame:
    """A load_history-shaped table: per run, 12 evaluations of 3 episodes. A run reaches
    0.9 x its target speed plus noise; its costs are the known curve at that speed times
    (1 + noise) per run, with a little extra noise per episode. The first two evaluations
    are nonsense (a cost 100 times too high) and must be left out by the final window."""
    rng = np.random.default_rng(seed)
    rows = []
    for gait, coef in curves.items():
        for target in speeds[gait] if isinstance(speeds, dict) else speeds:
            n = seeds.get((gait, target), 5) if isinstance(seeds, dict) else seeds
            for s in range(n):
                reached = 0.9 * target + rng.normal(0, 0.05)
                factor = 1 + rng.normal(0, noise)
                cot = np.polyval(coef, reached) * factor
                ipm = np.polyval(index_of(coef), reached) * factor
                run_id = f"ppo-{gait}-v{target:g}-default-s{s}-synthetic"
                for k in range(EVALUATIONS):
                    junk = 100.0 if k < EVALUATIONS - es.FINAL_EVALUATIONS else 1.0
                    for e in range(EPISODES):
                        d = reached * EPISODE_S * (1 + rng.normal(0, 0.002))
                        wobble = 1 + rng.normal(0, 0.002)
                        rows.append(
                            {
                                "run_id": run_id,
                                "condition": f"{gait}-v{target:g}-default",
                                "gait": gait,
                                "target_speed": target,
                                "springs": "default",
                                "seed": s,
                                "timesteps": (k + 1) * 20_000,
                                "episode": e,
                                "distance": d,
                                "positive_work": junk * cot * wobble * MASS * G * d,
                                "energy_index": junk * ipm * wobble * d,
                                "mean_speed": d / EPISODE_S,
                            }
                        )
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def two_gaits() -> es.EnergySpeed:
    h = synthetic_history({"gallop": GALLOP, "trot": TROT})
    return es.analyse_energy_speed(h, hip_height=0.5)


def row(est: pd.DataFrame, measure: str, estimate: str, gaits: str) -> pd.Series:
    hits = est[(est["measure"] == measure) & (est["estimate"] == estimate) & (est["gaits"] == gaits)]
    assert len(hits) == 1, hits
    return hits.iloc[0]


# --------------------------------------------------------------------------- per run


def test_per_metre_measures_are_ratios_of_sums_so_a_stalled_episode_does_not_dominate():
    h = synthetic_history({"trot": TROT}, speeds=[3.0], seeds=1, noise=0.0)
    last = h.index[(h["timesteps"] == h["timesteps"].max()) & (h["episode"] == 0)][0]
    h.loc[last, ["distance", "mean_speed"]] = [0.01, 0.01 / EPISODE_S]  # it stood still
    h.loc[last, ["positive_work", "energy_index"]] = [600.0, 900.0]  # and still paid a little
    runs = es.run_table(h, hip_height=0.5)
    assert len(runs) == 1
    r = runs.iloc[0]
    final = h[h["timesteps"] > h["timesteps"].max() - es.FINAL_EVALUATIONS * 20_000]
    assert r["n_episodes"] == len(final) == es.FINAL_EVALUATIONS * EPISODES
    assert r["cost_of_transport"] == pytest.approx(final["positive_work"].sum() / (MASS * G * final["distance"].sum()))
    assert r["index_per_metre"] == pytest.approx(final["energy_index"].sum() / final["distance"].sum())
    true = np.polyval(TROT, 2.7)
    assert r["cost_of_transport"] == pytest.approx(true, rel=0.05)  # the junk evaluations are left out
    # one episode of 0.01 m makes a per-episode ratio of 600 / (m g 0.01) = 118: the mean of
    # the ratios is several times the truth, the ratio of sums is not
    assert r["cost_of_transport_episode_mean"] > 3 * r["cost_of_transport"]
    assert r["index_per_metre_episode_mean"] > 3 * r["index_per_metre"]
    assert r["reached_speed"] == pytest.approx(final["mean_speed"].mean())
    assert r["froude"] == pytest.approx(r["reached_speed"] ** 2 / (G * 0.5))
    assert r["mass"] == pytest.approx(MASS) and r["note"] == ""


def test_a_run_that_never_moved_forward_has_no_cost_and_says_so():
    h = synthetic_history({"trot": TROT}, speeds=[3.0], seeds=2, noise=0.0)
    backwards = h["seed"] == 1
    h.loc[backwards, "distance"] = -1.0
    runs = es.run_table(h, hip_height=0.5)
    bad = runs[runs["seed"] == 1].iloc[0]
    assert math.isnan(bad["cost_of_transport"]) and math.isnan(bad["index_per_metre"])
    assert "no forward distance" in bad["note"]
    assert np.isfinite(runs[runs["seed"] == 0]["cost_of_transport"]).all()


def test_mass_from_configs_and_a_heavier_body():
    configs = [c for c in experiment_configs("energy-speed", quick=False) if c.seed == 0][:2]
    masses = es.run_masses(configs)
    assert set(masses) == {c.run_id for c in configs}
    assert all(m == pytest.approx(MASS) for m in masses.values())
    assert MASS == pytest.approx(52.04)
    heavy = configs[0].__class__.from_dict({**configs[0].to_dict(), "body_masses": {"torso": 40.0}})
    assert es.run_masses([heavy])[heavy.run_id] == pytest.approx(MASS + 40.0 - 34.04)


def test_the_hip_height_is_the_one_of_the_library():
    from quadlab.measure.body import standing_hip_height
    from quadlab.studies import energetics
    from quadlab.studies.passive import drop_test

    h = standing_hip_height()
    assert energetics.standing_hip_height is standing_hip_height  # one function, two names
    assert 0.47 < h < 0.48
    model = build_model()
    import mujoco

    data = mujoco.MjData(model)
    data.qpos[:] = drop_test(duration=6.0, model=model).final_qpos
    mujoco.mj_forward(model, data)
    assert h == np.mean([data.joint(j).xanchor[2] for j in ("lh_thigh", "lf_thigh", "rh_thigh", "rf_thigh")])
    runs = es.run_table(synthetic_history({"trot": TROT}, speeds=[3.0], seeds=1))
    assert runs["froude"].iloc[0] == pytest.approx(runs["reached_speed"].iloc[0] ** 2 / (G * h))


# --------------------------------------------------------------------------- per cell


def test_t_interval_is_students():
    mean, lo, hi = es.t_interval([1.0, 2.0, 3.0])
    half = 4.302652729911275 / math.sqrt(3)  # t(0.975, 2 df) x s (= 1) / sqrt(3)
    assert (mean, lo, hi) == pytest.approx((2.0, 2.0 - half, 2.0 + half))
    one = es.t_interval([5.0, math.nan])
    assert one[0] == 5.0 and math.isnan(one[1]) and math.isnan(one[2])
    assert all(math.isnan(x) for x in es.t_interval([]))


def test_cells_have_means_intervals_and_notes_for_a_partial_grid():
    h = synthetic_history({"trot": TROT}, speeds=[2.0, 4.0], seeds={("trot", 2.0): 4, ("trot", 4.0): 1})
    runs = es.run_table(h, hip_height=0.5)
    cells = es.cell_table(runs, grid=[("trot", 2.0), ("trot", 4.0), ("trot", 6.0), ("gallop", 2.0)])
    assert list(zip(cells["gait"], cells["target_speed"], cells["n_runs"])) == [
        ("gallop", 2.0, 0),
        ("trot", 2.0, 4),
        ("trot", 4.0, 1),
        ("trot", 6.0, 0),
    ]
    by = cells.set_index(["gait", "target_speed"])
    four = runs[runs["target_speed"] == 2.0]["cost_of_transport"]
    assert by.loc[("trot", 2.0), "cost_of_transport"] == pytest.approx(four.mean())
    assert by.loc[("trot", 2.0), "cost_of_transport_lo"] < four.mean() < by.loc[("trot", 2.0), "cost_of_transport_hi"]
    assert by.loc[("trot", 4.0), "note"] == "1 run: no interval"
    assert math.isnan(by.loc[("trot", 4.0), "cost_of_transport_lo"])
    assert by.loc[("trot", 6.0), "note"] == by.loc[("gallop", 2.0), "note"] == "no finished run"


# --------------------------------------------------------------------------- curves


def test_fitted_minimum_and_crossover_recover_the_known_values(two_gaits):
    est = two_gaits.estimates
    for measure in es.MEASURES:
        for gait in ("trot", "gallop"):
            m = row(est, measure, "speed of minimum", gait)
            assert m["where"] == es.INSIDE
            assert m["speed_lo"] < TRUE_MIN[gait] < m["speed_hi"], (measure, gait, m)
            assert abs(m["speed"] - TRUE_MIN[gait]) < 0.3
            assert m["speed_hi"] - m["speed_lo"] < 1.5  # an interval, not the whole range
            assert m["fraction_without"] < 0.05 and m["n_boot"] == es.N_BOOT == 2000
            assert m["n_runs"] == 30 and m["n_speeds"] == 6
            assert m["froude"] == pytest.approx(m["speed"] ** 2 / (G * 0.5))
        x = row(est, measure, "crossover", "gallop = trot")
        assert x["speed_lo"] < CROSSOVER < x["speed_hi"], (measure, x)
        assert abs(x["speed"] - CROSSOVER) < 0.4
        assert x["fraction_without"] < 0.1
    coef = row(est, "cost_of_transport", "speed of minimum", "trot")[["a", "b", "c"]].to_numpy(dtype=float)
    assert coef == pytest.approx(TROT, rel=0.25, abs=0.05)


def test_a_monotone_curve_is_cheapest_at_the_edge():
    res = es.analyse_energy_speed(synthetic_history({"none": FALLING}), hip_height=0.5)
    m = row(res.estimates, "cost_of_transport", "speed of minimum", "none")
    assert m["where"] == es.UPPER_EDGE
    assert m["speed"] == pytest.approx(m["range_hi"]) == pytest.approx(res.runs["reached_speed"].max())
    assert m["fraction_without"] > 0.9  # almost no replicate has a minimum inside the range
    assert es.curve_minimum((0.0, 0.2, 1.0), 1.0, 5.0) == (1.0, es.LOWER_EDGE)  # rising
    assert es.curve_minimum((-0.1, 0.5, 1.0), 1.0, 5.0) == (5.0, es.UPPER_EDGE)  # opens downward: 1.4 vs 1.0
    assert es.curve_minimum((0.1, -0.2, 1.0), 2.0, 5.0) == (2.0, es.LOWER_EDGE)  # vertex 1, below
    assert es.curve_minimum((0.1, -0.6, 1.0), 1.0, 5.0) == (pytest.approx(3.0), es.INSIDE)


def test_crossings_of_two_quadratics():
    assert es.curve_crossings(TROT, GALLOP, 0.5, 6.0) == pytest.approx([4.0])
    assert es.curve_crossings((1.0, 0.0, 0.0), (0.0, 0.0, 4.0), 0.0, 5.0) == pytest.approx([2.0])
    assert es.curve_crossings((1.0, -5.0, 6.0), (0.0, 0.0, 0.0), 0.0, 5.0) == pytest.approx([2.0, 3.0])
    assert es.curve_crossings((1.0, -5.0, 6.0), (0.0, 0.0, 0.0), 2.5, 5.0) == pytest.approx([3.0])
    assert es.curve_crossings(TROT, TROT, 0.5, 6.0).size == 0  # the same curve
    assert es.curve_crossings((0.0, 0.0, 1.0), (0.0, 0.0, 2.0), 0.5, 6.0).size == 0  # parallel


def test_bootstrap_is_seeded_per_gait():
    both = synthetic_history({"gallop": GALLOP, "trot": TROT})
    trot_only = both[both["gait"] == "trot"]
    a = es.estimates_table(es.run_table(both, hip_height=0.5), hip_height=0.5, n_boot=300)
    b = es.estimates_table(es.run_table(trot_only, hip_height=0.5), hip_height=0.5, n_boot=300)
    c = es.estimates_table(es.run_table(trot_only, hip_height=0.5), hip_height=0.5, n_boot=300, seed=7)
    cols = ["speed", "speed_lo", "speed_hi", "fraction_without"]
    ta, tb, tc = (row(t, "cost_of_transport", "speed of minimum", "trot")[cols] for t in (a, b, c))
    assert ta.tolist() == tb.tolist()  # gallop's runs do not change trot's numbers
    assert ta["speed"] == tc["speed"] and ta["speed_lo"] != tc["speed_lo"]  # another seed, other replicates


def test_a_partial_grid_gives_nan_where_it_cannot_estimate_and_says_why():
    h = synthetic_history(
        {"gallop": GALLOP, "trot": TROT},
        speeds={"gallop": [2.0, 4.0], "trot": [1.0, 3.0, 5.0, 6.0]},
        seeds={("trot", 1.0): 1, ("trot", 3.0): 2, ("trot", 5.0): 1, ("trot", 6.0): 3},
    )
    configs = experiment_configs("energy-speed", quick=False)
    res = es.analyse_energy_speed(h, hip_height=0.5)
    est = res.estimates
    assert set(est["gaits"]) >= {"none", "gallop", "trot", "gallop = trot", "none = trot"}
    g = row(est, "cost_of_transport", "speed of minimum", "gallop")
    assert math.isnan(g["speed"]) and g["where"] == es.NOT_ESTIMATED
    assert g["note"] == "runs at 2 target speeds; a quadratic needs 3"
    n = row(est, "index_per_metre", "speed of minimum", "none")
    assert n["n_runs"] == 0 and n["note"] == "no finished run with a cost"
    x = row(est, "cost_of_transport", "crossover", "gallop = trot")
    assert x["where"] == es.NOT_ESTIMATED and x["note"] == "no curve for gallop (see its minimum)"
    assert (
        row(est, "cost_of_transport", "crossover", "none = gallop")["note"]
        == "no curve for none or gallop (see its minimum)"
    )
    t = row(est, "cost_of_transport", "speed of minimum", "trot")
    assert np.isfinite(t["speed"]) and "2 cell(s) with 1 run" in t["note"] and "too narrow" in t["note"]
    summary = "\n".join(res.summary())
    assert "no finished run" in summary and "a quadratic needs 3" in summary
    # the experiment's own grid lists its 18 cells, 12 of them empty here
    full = es.analyse_energy_speed(h.iloc[0:0], configs, 0.5)
    assert len(full.cells) == 18 and (full.cells["n_runs"] == 0).all() and full.runs.empty
    assert (full.estimates["where"] == es.NOT_ESTIMATED).all()
    assert "0 of 90 runs finished" in full.summary()[0]
    for result in (res, full):
        fig = es.plot_energy_speed(result)
        assert isinstance(fig, Figure)
        fig.canvas.draw()  # every artist renders, NaN and empty cells included


def test_one_run_per_cell_still_fits_without_a_spread():
    h = synthetic_history({"trot": TROT}, speeds=[1.0, 3.0, 5.0], seeds=1)
    m = row(es.analyse_energy_speed(h, hip_height=0.5).estimates, "cost_of_transport", "speed of minimum", "trot")
    assert np.isfinite(m["speed"])
    assert m["speed_lo"] == pytest.approx(m["speed"]) and m["speed_hi"] == pytest.approx(m["speed"])  # no spread
    assert "3 cell(s) with 1 run" in m["note"]


# --------------------------------------------------------------------------- figure


def test_the_figure_has_two_measures_a_froude_axis_and_a_legend(two_gaits):
    fig = es.plot_energy_speed(two_gaits)
    main = [ax for ax in fig.get_axes() if ax.get_ylabel()]
    assert [ax.get_ylabel() for ax in main] == list(es.MEASURES.values())
    assert "(m/s)" in main[-1].get_xlabel() and "reached speed" in main[-1].get_xlabel()
    froude_axes = [child for ax in main for child in ax.child_axes if "Froude" in child.get_xlabel()]
    assert len(froude_axes) == 1 and "h = 0.500 m" in froude_axes[0].get_xlabel()
    texts = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert texts[:3] == ["no specification: no finished run", "gallop (30 runs, 6 speeds)", "trot (30 runs, 6 speeds)"]
    assert any("bootstrap" in t for t in texts) and any(t.endswith("± 95 % t") for t in texts)
    for ax in main:  # per gait: run dots, fitted curve, and the minimum marked with its interval
        assert len(ax.containers) == 4  # cell means and minimum, for each of the two gaits
        fitted = [line for line in ax.get_lines() if len(line.get_xdata()) == 100]
        assert len(fitted) == 2


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda h: es.run_table(h, hip_height=-1), ["hip_height", "> 0", "-1"]),
        (lambda h: es.run_table(h, mass=0.0), ["mass", "> 0", "0.0"]),
        (lambda h: es.run_table(h, mass={"other": 50.0}), ["mass", "no entry", "synthetic"]),
        (lambda h: es.run_table(h.drop(columns="positive_work")), ["positive_work"]),
        (lambda h: es.run_table(h, window=0), ["window", "positive integer", "0"]),
        (lambda h: es.run_table([1, 2]), ["DataFrame", "list"]),
        (lambda h: es.estimates_table(es.run_table(h, hip_height=0.5), 0.5, n_boot=0), ["n_boot", "0"]),
        (lambda h: es.estimates_table(es.run_table(h, hip_height=0.5), 0.5, level=1.5), ["level", "< 1", "1.5"]),
        (lambda h: es.estimates_table(h, 0.5), ["reached_speed", "run_table"]),
        (lambda h: es.cell_table(h), ["reached_speed", "run_table"]),
        (lambda h: es.fit_quadratic([1.0, 2.0, 2.0], [1.0, 2.0, 3.0]), ["3 or more distinct speeds", "got 2"]),
        (lambda h: es.fit_quadratic([1.0, 2.0], [1.0]), ["one length"]),
        (lambda h: es.curve_minimum((1.0, 2.0), 0.0, 1.0), ["3 coefficients", "(2,)"]),
        (lambda h: es.curve_minimum(TROT, 3.0, 1.0), ["hi", ">= 3", "1.0"]),
        (lambda h: es.t_interval([1.0, 2.0], level=0), ["level", "> 0"]),
    ],
)
def test_bad_input_is_one_line_naming_the_value(call, words):
    h = synthetic_history({"trot": TROT}, speeds=[3.0], seeds=1)
    with pytest.raises(ValueError) as err:
        call(h)
    message = str(err.value)
    assert "\n" not in message
    for word in words:
        assert word in message, (word, message)


# --------------------------------------------------------------------------- command line


def _template(gait: str) -> Path:
    """A real PPO run folder of the repository whose policy has the action size of ``gait``
    (6 for gallop and trot, 12 without specification): the fake runs copy its files."""
    wanted = ("gallop", "trot") if gait in ("gallop", "trot") else ("none",)
    for folder in sorted((ROOT / "results").glob("ppo-*")):
        manifest = folder / "manifest.json"
        if folder.is_dir() and manifest.is_file():
            config = json.loads(manifest.read_text())["config"]
            if config["gait"] in wanted and config.get("algo") == "ppo":
                return folder
    raise AssertionError(f"no PPO run folder with gait in {wanted} under results/ to copy")


def fake_results(root: Path, history: pd.DataFrame) -> Path:
    """A results folder with one verified run folder per run of the synthetic ``history``,
    named after the energy-speed configuration of its gait, target speed and seed: the
    template's policy files, the synthetic history and a manifest re-made to match."""
    configs = {(c.gait, c.target_speed, c.seed): c for c in experiment_configs("energy-speed", quick=False)}
    for (gait, target, seed), run in history.groupby(["gait", "target_speed", "seed"]):
        cfg = configs[(gait, float(target), int(seed))]
        folder = root / cfg.run_id
        template = _template(gait)
        shutil.copytree(template, folder)
        frame = run.assign(wall_time=1.0, eval_seed=1_000_000 + run["episode"], tracking_score=0.0)
        frame = frame.assign(abs_work=frame["positive_work"], energy_per_metre=math.nan, cost_of_transport=math.nan)
        frame = frame.assign(**{"return": 0.0})
        frame[list(HISTORY_COLUMNS)].to_csv(folder / "history.csv", index=False)
        manifest = json.loads((template / "manifest.json").read_text())
        manifest.update(run_id=cfg.run_id, condition=cfg.condition, seed=cfg.seed, config=cfg.to_dict())
        manifest["files"]["history.csv"] = sha256(folder / "history.csv")
        (folder / "manifest.json").write_text(json.dumps(manifest))
    return root


def test_cli_figures_energy_speed_writes_the_png_and_the_tables(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("QUADLAB_QUICK", "0")  # the fake runs are full-length ids
    history = synthetic_history(
        {"trot": TROT, "gallop": GALLOP}, speeds={"trot": [1.0, 3.0, 5.0], "gallop": [2.0, 4.0]}, seeds=2
    )
    results = fake_results(tmp_path / "results", history)
    out = tmp_path / "figs"
    assert cli.main(["figures", "energy-speed", "--results", str(results), "-o", str(out)]) == 0
    printed = capsys.readouterr().out.splitlines()
    names = ["energy_speed.png", "energy_speed_runs.csv", "energy_speed_cells.csv", "energy_speed_estimates.csv"]
    assert [Path(p).name for p in printed[-4:]] == names
    assert sorted(p.name for p in out.iterdir()) == sorted(names)
    assert (out / "energy_speed.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert printed[0].startswith("energy-speed: 10 of 90 runs finished; hip height h = 0.473 m")
    assert any("gallop: NaN (not estimated); runs at 2 target speeds" in line for line in printed)
    runs = pd.read_csv(out / "energy_speed_runs.csv")
    assert len(runs) == 10 and set(runs["gait"]) == {"trot", "gallop"}
    assert (runs["n_episodes"] == es.FINAL_EVALUATIONS * EPISODES).all()
    cells = pd.read_csv(out / "energy_speed_cells.csv")
    assert len(cells) == 18 and int(cells["n_runs"].sum()) == 10
    est = pd.read_csv(out / "energy_speed_estimates.csv")
    trot = row(est, "cost_of_transport", "speed of minimum", "trot")
    assert trot["speed_lo"] <= trot["speed"] <= trot["speed_hi"] and trot["where"] == es.INSIDE
    assert math.isnan(row(est, "cost_of_transport", "speed of minimum", "gallop")["speed"])


# --------------------------------------------------------------------------- in words


def test_stalled_runs_are_below_half_their_cell_median_and_can_be_left_out_for_reading(two_gaits):
    runs = two_gaits.runs.copy()
    assert es.stalled_runs(runs).empty and "cell_median" in es.stalled_runs(runs.iloc[:0]).columns
    cell = runs.index[(runs["gait"] == "gallop") & (runs["target_speed"] == 4.0)]
    runs.loc[cell[0], "reached_speed"] = 0.1
    stalled = es.stalled_runs(runs)
    assert list(stalled.index) == [cell[0]]
    assert stalled["cell_median"].iloc[0] == pytest.approx(runs.loc[cell, "reached_speed"].median())
    kept = es.estimates_table(runs.drop(stalled.index), hip_height=0.5, n_boot=50)
    assert kept["n_runs"].max() < es.estimates_table(runs, hip_height=0.5, n_boot=50)["n_runs"].max()
    with pytest.raises(ValueError, match="share must be"):
        es.stalled_runs(runs, share=1.5)
