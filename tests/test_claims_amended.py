"""The claims table under the analysis plan's amendment of 2026-12-19, rules 1 and 4, both
options off by default: the amended Holm family (duplicate cost-of-transport rows and rows
that cannot decide at their number of runs left out), the energy rows at the physics rate from
a table of replayed final evaluations, that table's files and their check against the runs,
and the ``quadlab claims`` options.

The histories are synthetic (tests/test_claims_statistics.py) except where a test names the
shipped runs.
"""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from test_claims_statistics import BOUND, ROTARY, TROT, rollouts_for, seeds, synthetic_history

from quadlab.analysis import claims as C
from quadlab.analysis import statistics as S
from quadlab.cli import main
from quadlab.runs.errors import ResultMismatch
from quadlab.sim.constants import G

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "results"


def step_down_holm(p: list[float]) -> list[float]:
    """Holm's adjustment written out from its definition, for the comparison."""
    order = sorted(range(len(p)), key=lambda i: p[i])
    out, running = [0.0] * len(p), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[i]))
        out[i] = running
    return out


# --------------------------------------------------------------------------- the smallest attainable p


def two_sided_binomial_p(k: int, n: int, p0: float) -> float:
    """The exact two-sided p by its definition: the probability of every count no more likely than k."""
    pmf = [math.comb(n, j) * p0**j * (1 - p0) ** (n - j) for j in range(n + 1)]
    return min(1.0, sum(q for q in pmf if q <= pmf[k] * (1 + 1e-7)))


@pytest.mark.parametrize("n", [1, 2, 3, 5, 6, 10, 12])
def test_the_smallest_attainable_binomial_p_is_the_smallest_over_every_count(n):
    floor = C.smallest_attainable_p("binomial", n)
    assert floor == pytest.approx(min(two_sided_binomial_p(k, n, 0.5) for k in range(n + 1)), rel=1e-12)
    assert floor == pytest.approx(min(1.0, 2 * 0.5**n), rel=1e-12)  # against one half: all or none
    assert floor == pytest.approx(min(S.binomial_test(k, n).p for k in range(n + 1)), rel=1e-12)
    other = C.smallest_attainable_p("binomial", n, null=0.3)
    assert other == pytest.approx(min(two_sided_binomial_p(k, n, 0.3) for k in range(n + 1)), rel=1e-9)


def test_the_smallest_attainable_p_at_the_plans_numbers_of_runs():
    assert C.smallest_attainable_p("binomial", 3) == pytest.approx(0.25)  # the plan's example
    assert C.smallest_attainable_p("binomial", 5) > C.ALPHA > C.smallest_attainable_p("binomial", 6)
    assert C.smallest_attainable_p("welch", 3, 3) == 0.0  # a continuous test
    assert C.smallest_attainable_p("welch", 2, 2) == 0.0
    # Welch's p does go as low as one likes with 2 runs a group: the floor 0 is attained in the limit
    assert stats.ttest_ind([0.0, 1e-6], [1.0, 1.0 + 1e-6], equal_var=False).pvalue < 1e-9
    assert math.isnan(C.smallest_attainable_p("welch", 1, 3))
    assert math.isnan(C.smallest_attainable_p("binomial", 0))
    with pytest.raises(ValueError, match="test"):
        C.smallest_attainable_p("permutation", 3, 3)
    assert C.cannot_decide(3) == "cannot decide at 3 runs" and C.cannot_decide(1) == "cannot decide at 1 run"


# --------------------------------------------------------------------------- the amended family


@pytest.fixture(scope="module")
def three_runs():
    """Three seeds of each of five conditions, energy rows that differ, gait rows of 3 runs."""
    h = synthetic_history(
        {
            "none-v3-default": seeds([100, 104, 96]),
            "gallop-v3-default": seeds([100, 101, 102], work=(500, 510, 505), index=(2900, 3100, 3000)),
            "trot-v3-default": seeds([110, 111, 112], work=(640, 650, 660), index=(3050, 2950, 3000)),
            "gallop-v5-default": seeds([150, 151, 152], work=(700, 720, 710)),
            "trot-v5-default": seeds([170, 171, 172], work=(800, 790, 810)),
        }
    )
    rollouts = rollouts_for(h, {"gallop-v3-default": BOUND, "trot-v3-default": TROT, "none-v3-default": ROTARY})
    return h, rollouts


def test_the_default_family_is_the_original_one(three_runs):
    h, rollouts = three_runs
    default = C.claims_table(h, rollouts)
    pd.testing.assert_frame_equal(default, C.claims_table(h, rollouts, family="original"))
    assert list(default.columns) == list(C.CLAIMS_COLUMNS)  # no in_family column
    with pytest.raises(ValueError, match="family"):
        C.claims_table(h, rollouts, family="trimmed")


def test_cost_of_transport_rows_repeat_the_work_per_metre_test_and_leave_the_family(three_runs):
    h, rollouts = three_runs
    original = C.claims_table(h, rollouts)
    amended = C.claims_table(h, rollouts, family="amended")
    assert list(amended.columns) == [*C.CLAIMS_COLUMNS, "in_family"]
    cot = amended[amended["metric"] == "cost_of_transport"]
    tested = cot[np.isfinite(cot["p"].to_numpy(dtype=float))]
    assert len(tested) == 2  # speed 3 and speed 5 (no spring runs)
    for _, row in tested.iterrows():
        partner = amended[
            (amended["metric"] == "energy_per_metre")
            & (amended["claim"] == row["claim"])
            & (amended["comparison"] == row["comparison"])
        ].iloc[0]
        assert row["p"] == pytest.approx(partner["p"], rel=1e-9)
        assert row["effect"] == pytest.approx(partner["effect"] / (C.model_mass() * G), rel=1e-9)
        assert row["verdict"] == C.SAME_TEST and not row["in_family"] and math.isnan(row["p_holm"])
        assert partner["in_family"] and math.isfinite(partner["p_holm"])
    # everything else is as before, the p values included
    pd.testing.assert_series_equal(original["p"], amended["p"])
    pd.testing.assert_series_equal(original["effect"], amended["effect"])


def test_the_holm_adjustment_of_the_other_rows_follows_the_smaller_family(three_runs):
    """Original family: every row with a test (the gait rows of 3 runs and the two duplicates
    included). Amended: those four rows out; the others' Holm p is Holm's adjustment over the
    smaller family, so it is smaller, and the rows not in the family have none."""
    h, rollouts = three_runs
    original = C.claims_table(h, rollouts)
    amended = C.claims_table(h, rollouts, family="amended")
    p = amended["p"].to_numpy(dtype=float)
    orig_family = np.isfinite(original["p_holm"].to_numpy(dtype=float))
    family = amended["in_family"].to_numpy(dtype=bool)
    assert family.sum() == orig_family.sum() - 4
    assert (orig_family & ~family).sum() == 4 and not (family & ~orig_family).any()
    np.testing.assert_allclose(amended.loc[family, "p_holm"], step_down_holm(list(p[family])), rtol=1e-12)
    np.testing.assert_allclose(original.loc[orig_family, "p_holm"], step_down_holm(list(p[orig_family])), rtol=1e-12)
    now, before = amended.loc[family, "p_holm"].to_numpy(), original.loc[family, "p_holm"].to_numpy()
    assert (now <= before).all() and (now < before).any()
    assert amended.loc[~family, "p_holm"].isna().all()


def test_a_gait_row_of_three_runs_cannot_decide_and_one_of_ten_can(three_runs):
    h, rollouts = three_runs
    original = C.claims_table(h, rollouts).set_index("claim")
    amended = C.claims_table(h, rollouts, family="amended").set_index("claim")
    trot = "trot specification gives a trot-like gait"
    assert original.loc[trot, "hits"] == 3 and original.loc[trot, "p"] == pytest.approx(0.25)
    assert original.loc[trot, "verdict"] == C.NOT_RESOLVED  # 3 of 3: p = 0.25, in the family
    assert amended.loc[trot, "verdict"] == "cannot decide at 3 runs"
    assert amended.loc[trot, "p"] == pytest.approx(0.25) and math.isnan(amended.loc[trot, "p_holm"])
    assert not amended.loc[trot, "in_family"]
    gallop = "gallop specification moves left and right in phase"
    assert amended.loc[gallop, "verdict"] == C.BY_CONSTRUCTION and not amended.loc[gallop, "in_family"]
    # with ten runs a gait row can decide, and stays in the family
    h10 = synthetic_history({"none-v3-default": seeds([100] * 10), "trot-v3-default": seeds([100] * 10)})
    ten = C.claims_table(h10, rollouts_for(h10, {"trot-v3-default": TROT}), family="amended").set_index("claim")
    assert ten.loc[trot, "in_family"] and ten.loc[trot, "verdict"] == C.SUPPORTED


@pytest.mark.parametrize(("n", "decides"), [(5, False), (6, True)])
def test_the_rule_is_the_smallest_p_against_the_level(n, decides):
    h = synthetic_history({"trot-v3-default": seeds([100] * n)})
    table = C.claims_table(h, rollouts_for(h, {"trot-v3-default": TROT}), family="amended")
    trot = table[table["claim"] == "trot specification gives a trot-like gait"].iloc[0]
    assert bool(trot["in_family"]) == decides
    assert (trot["verdict"] == f"cannot decide at {n} runs") != decides


def test_the_phase_rule_counts_moving_runs_for_the_amended_family():
    """Under the phase rule the runs a gait row counts are its moving runs: a stalled run
    takes a 6-run row below what can decide."""
    from test_gait_phase import TROT as PHASE_TROT
    from test_gait_phase import episodes

    h = synthetic_history({"trot-v3-default": seeds([100, 100, 100, 100, 100, 5])})
    rollouts = {r: episodes(PHASE_TROT) for r in h["run_id"].unique()}
    table = C.claims_table(h, rollouts, gait_rule="phase", family="amended")
    trot = table[table["claim"] == "trot specification gives a trot-like gait"].iloc[0]
    assert (trot["n_a"], trot["excluded"]) == (5, 1)
    assert trot["verdict"] == "cannot decide at 5 runs"


def shipped_history(experiment: str) -> pd.DataFrame:
    from quadlab.runs.experiments import experiment_configs
    from quadlab.runs.results import load_history

    return load_history(experiment_configs(experiment, quick=False), SHIPPED)


@pytest.mark.parametrize("experiment", ["paper", "paper-ppo"])
def test_on_the_shipped_runs_the_duplicates_have_their_work_per_metre_rows_p(experiment):
    history = shipped_history(experiment)
    table = C.claims_table(history, family="amended")
    cot = table[table["metric"] == "cost_of_transport"]
    assert len(cot) == 3  # speed 3, speed 5, springs
    for _, row in cot.iterrows():
        partner = table[
            (table["metric"] == "energy_per_metre")
            & (table["claim"] == row["claim"])
            & (table["comparison"] == row["comparison"])
        ].iloc[0]
        assert math.isfinite(row["p"]) and row["p"] == pytest.approx(partner["p"], rel=1e-9, abs=0)
        assert row["verdict"] == C.SAME_TEST and not row["in_family"]
    # and the original family held them, so its adjusted p is another one
    original = C.claims_table(history)
    assert np.isfinite(original.loc[cot.index, "p_holm"].to_numpy(dtype=float)).all()


# --------------------------------------------------------------------------- energy at the physics rate


def physics_table_for(history: pd.DataFrame, scale: dict[str, float]) -> pd.DataFrame:
    """A physics_energy_table of a synthetic history's runs: one evaluation's numbers, the
    physics-rate work ``scale[condition]`` times the control rate's."""
    mass = C.model_mass()
    rows = []
    for (run_id, condition), g in history.groupby(["run_id", "condition"], sort=True):
        d, pw = float(g["distance"].iloc[0]), float(g["positive_work"].iloc[0])
        ppw = pw * scale.get(condition, 1.0)
        rows.append(
            {
                "run_id": run_id,
                "condition": condition,
                "learner": "sac",
                "seed": int(g["seed"].iloc[0]),
                "episodes": 3,
                "episodes_matched": 3,
                "steps": 3000,
                "mass": mass,
                "distance": d,
                "distance_stored": d,
                "positive_work": pw,
                "positive_work_physics": ppw,
                "positive_work_stored": pw,
                "energy_per_metre": pw / d,
                "energy_per_metre_physics": ppw / d,
                "cost_of_transport": pw / (mass * G * d),
                "cost_of_transport_physics": ppw / (mass * G * d),
                "energy_per_metre_episode_mean": pw / d,
                "energy_per_metre_physics_episode_mean": ppw / d,
                "cost_of_transport_episode_mean": pw / (mass * G * d),
                "cost_of_transport_physics_episode_mean": ppw / (mass * G * d),
            }
        )
    return pd.DataFrame(rows, columns=list(C.PHYSICS_TABLE_COLUMNS))


def test_the_physics_rate_judges_the_power_rows_from_the_table(three_runs):
    """The gallop's work is 2 % above the control rate's at the physics rate, the trot's
    30 %: the power rows are Welch tests on the table's physics-rate values; the energy
    index, distance and convergence rows are the default table's."""
    h, _ = three_runs
    table = physics_table_for(h, {"gallop-v3-default": 1.02, "trot-v3-default": 1.3})
    default = C.claims_table(h)
    physics = C.claims_table(h, energy_rate="physics", physics_energy=table)
    power = physics["metric"].isin(C.POWER_METRICS).to_numpy()
    pd.testing.assert_frame_equal(
        physics.loc[~power, ["metric", "comparison", "effect", "p", "statistic"]],
        default.loc[~power, ["metric", "comparison", "effect", "p", "statistic"]],
    )
    row = physics[(physics["metric"] == "energy_per_metre") & (physics["comparison"] == "gallop v3 - trot v3")].iloc[0]
    by = table.set_index("condition")
    w = S.welch_test(
        by.loc["gallop-v3-default", "energy_per_metre_physics"], by.loc["trot-v3-default", "energy_per_metre_physics"]
    )
    assert (row["effect"], row["p"], row["ci_lo"], row["ci_hi"]) == pytest.approx((w.effect, w.p, w.ci_lo, w.ci_hi))
    assert row["statistic"] == "final evaluation, physics rate"
    assert row["effect_episode_mean"] == pytest.approx(w.effect)
    before = default[(default["metric"] == "energy_per_metre") & (default["comparison"] == "gallop v3 - trot v3")]
    assert row["effect"] < before["effect"].iloc[0]  # the trot's extra physics-rate work widens the gap
    # the control rate of the same episodes gives the history's numbers back (one evaluation each)
    replay = C.claims_table(h, energy_rate="control-replay", physics_energy=table)
    pd.testing.assert_series_equal(replay["effect"], default["effect"])
    assert (
        replay.loc[replay["metric"] == "cost_of_transport", "statistic"]
        .eq("final evaluation, control rate (replayed)")
        .all()
    )


def test_the_physics_rate_needs_a_table_of_every_run(three_runs):
    h, _ = three_runs
    table = physics_table_for(h, {})
    with pytest.raises(ValueError, match="needs physics_energy"):
        C.claims_table(h, energy_rate="physics")
    with pytest.raises(ValueError, match="applies to"):
        C.claims_table(h, physics_energy=table)
    with pytest.raises(ValueError, match="energy_rate"):
        C.claims_table(h, energy_rate="substeps", physics_energy=table)
    with pytest.raises(ValueError, match="lacks 1 run"):
        C.claims_table(h, energy_rate="physics", physics_energy=table.iloc[1:])
    with pytest.raises(ValueError, match="lacks columns"):
        C.claims_table(h, energy_rate="physics", physics_energy=table.drop(columns="energy_per_metre_physics"))
    with pytest.raises(ValueError, match="twice"):
        C.claims_table(h, energy_rate="physics", physics_energy=pd.concat([table, table.iloc[:1]]))
    # runs the history does not hold are passed over
    extra = pd.concat([table, table.iloc[:1].assign(run_id="elsewhere")], ignore_index=True)
    pd.testing.assert_frame_equal(
        C.claims_table(h, energy_rate="physics", physics_energy=extra),
        C.claims_table(h, energy_rate="physics", physics_energy=table),
    )


# --------------------------------------------------------------------------- the table's files


@pytest.fixture
def written(tmp_path, three_runs):
    """A results folder of manifests for the synthetic runs and their table written beside it."""
    h, _ = three_runs
    results = tmp_path / "results"
    for run_id in h["run_id"].unique():
        (results / run_id).mkdir(parents=True)
        (results / run_id / "manifest.json").write_text(json.dumps({"run_id": run_id}))
    table = physics_table_for(h, {"trot-v3-default": 1.04})
    meta = C.write_physics_energy(table, results, tmp_path / "energy", wall_s=12.34)
    return results, tmp_path / "energy", table, meta


def test_the_table_reads_back_as_written_with_its_metadata(written):
    results, folder, table, meta = written
    back = C.load_physics_energy(folder, results)
    pd.testing.assert_frame_equal(back, table, check_exact=True)  # every float to the last bit
    side = json.loads((folder / C.PHYSICS_ENERGY_META).read_text())
    assert side == json.loads(json.dumps(meta))
    assert side["format"] == C.PHYSICS_ENERGY_FORMAT and side["wall_s"] == 12.3
    assert side["protocol"] == C.PHYSICS_ENERGY_PROTOCOL and side["quadlab_version"]
    assert sorted(side["runs"]) == sorted(table["run_id"]) and side["created"]
    assert sorted(p.name for p in folder.iterdir()) == [C.PHYSICS_ENERGY_CSV, C.PHYSICS_ENERGY_META]


def test_a_retrained_or_missing_run_fails_the_load_loudly(written):
    results, folder, table, _ = written
    first = sorted(table["run_id"])[0]
    (results / first / "manifest.json").write_text(json.dumps({"run_id": first, "seed": 99}))
    with pytest.raises(ResultMismatch, match=f"{first} \\(manifest.json is not the one"):
        C.load_physics_energy(folder, results)
    shutil.rmtree(results / first)
    with pytest.raises(ResultMismatch, match=f"{first} \\(not in"):
        C.load_physics_energy(folder, results)


def test_an_altered_table_or_metadata_fails_the_load(written):
    results, folder, _, _ = written
    csv_path, meta_path = folder / C.PHYSICS_ENERGY_CSV, folder / C.PHYSICS_ENERGY_META
    text = csv_path.read_text()
    csv_path.write_text(text.replace(",3,3,3000,", ",3,2,3000,", 1))
    with pytest.raises(ResultMismatch, match="altered"):
        C.load_physics_energy(folder, results)
    csv_path.write_text(text)
    meta = json.loads(meta_path.read_text())
    meta_path.write_text(json.dumps({**meta, "format": 99}))
    with pytest.raises(ResultMismatch, match="format 99"):
        C.load_physics_energy(folder, results)
    meta_path.write_text(json.dumps({**meta, "runs": dict(list(meta["runs"].items())[1:])}))
    with pytest.raises(ResultMismatch, match="other runs"):
        C.load_physics_energy(folder, results)
    meta_path.unlink()
    with pytest.raises(FileNotFoundError, match="physics_energy_table.py"):
        C.load_physics_energy(folder, results)


def test_only_a_physics_energy_table_is_written(tmp_path, written):
    results, _, table, _ = written
    with pytest.raises(ValueError, match="physics_energy_table"):
        C.write_physics_energy(table.drop(columns="mass"), results, tmp_path / "x")
    with pytest.raises(ValueError, match="no manifest"):
        C.write_physics_energy(table.assign(run_id="nowhere"), results, tmp_path / "x")
    assert not (tmp_path / "x").exists()


# --------------------------------------------------------------------------- the shipped table


def test_the_shipped_table_matches_the_runs_and_their_recorded_evaluations():
    """The shipped table reads back against the shipped runs and holds every run of both
    claims tables. Its replays are the runs' final evaluations: for most runs the replay's
    work per metre (mean over episodes) is the manifest's recorded final evaluation's to
    1e-4, for every run to 2 % (a replay that drifts in the last bits of the physics on
    another machine goes its own way after a while), and where every episode replayed bit
    for bit its control-rate work is the stored one's to the float16 precision of the stored
    power. The physics-rate work is never below the control rate's of the same episodes, and
    the cost of transport is the work per metre over the weight."""
    table = C.load_physics_energy(results_dir=ROOT / "results")
    for experiment in ("paper", "paper-ppo"):
        assert set(shipped_history(experiment)["run_id"]) <= set(table["run_id"]), experiment
    recorded = pd.DataFrame(
        [json.loads((SHIPPED / r / "manifest.json").read_text())["final_evaluation"] for r in table["run_id"]]
    )
    deviation = np.abs(table["energy_per_metre_episode_mean"] / recorded["energy_per_metre"] - 1)
    assert deviation.median() < 1e-4 and deviation.max() < 0.02
    np.testing.assert_allclose(table["distance_stored"], recorded["distance"], rtol=1e-6)
    exact = table[table["episodes_matched"] == table["episodes"]]
    np.testing.assert_allclose(exact["positive_work"], exact["positive_work_stored"], rtol=1e-3)
    np.testing.assert_allclose(exact["distance"], exact["distance_stored"], rtol=1e-7)
    assert (table["positive_work_physics"] >= table["positive_work"]).all()
    assert (table["episodes_matched"] <= table["episodes"]).all()
    np.testing.assert_allclose(
        table["cost_of_transport_physics"], table["energy_per_metre_physics"] / (table["mass"] * G), rtol=1e-12
    )


@pytest.mark.parametrize("experiment", ["paper", "paper-ppo"])
def test_at_the_physics_rate_the_duplicates_are_still_duplicates(experiment):
    """Judged from the shipped table, each cost-of-transport row still has its work-per-metre
    row's p (the table keeps every float exactly), so the amended family leaves it out."""
    import warnings

    history = shipped_history(experiment)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a row that is no longer a duplicate warns
        table = C.claims_table(
            history,
            family="amended",
            energy_rate="physics",
            physics_energy=C.load_physics_energy(results_dir=ROOT / "results"),
        )
    cot = table[table["metric"] == "cost_of_transport"]
    assert len(cot) == 3 and cot["verdict"].eq(C.SAME_TEST).all()
    assert cot["statistic"].eq("final evaluation, physics rate").all()


# --------------------------------------------------------------------------- quadlab claims


@pytest.fixture
def two_runs(tmp_path, monkeypatch):
    """Copies of two shipped gait-spec runs (seed 0 of gallop and none)."""
    monkeypatch.setenv("QUADLAB_QUICK", "0")
    folder = tmp_path / "results"
    for pattern in ("gallop-v3-default-s0-*", "none-v3-default-s0-*"):
        (run,) = SHIPPED.glob(pattern)
        shutil.copytree(run, folder / run.name)
    return folder


def test_claims_command_takes_the_amended_rules(two_runs, capsys):
    assert main(["claims", "gait-spec", "--results", str(two_runs), "--csv", "--family", "amended"]) == 0
    out, err = capsys.readouterr()
    table = list(csv.DictReader(io.StringIO(out)))
    assert tuple(table[0]) == (*C.CLAIMS_COLUMNS, "in_family") and err == ""
    assert main(["claims", "gait-spec", "--results", str(two_runs), "--csv", "--gait-rule", "phase"]) == 0
    table = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert tuple(table[0]) == C.PHASE_CLAIMS_COLUMNS
    assert any(r["metric"] == "gait by phase" for r in table)


def test_claims_command_reads_the_physics_rate_table(two_runs, tmp_path, capsys):
    runs = sorted(p.name for p in two_runs.iterdir())
    shipped = C.load_physics_energy(results_dir=ROOT / "results")
    C.write_physics_energy(shipped[shipped["run_id"].isin(runs)].reset_index(drop=True), two_runs, tmp_path / "pe")
    argv = ["claims", "gait-spec", "--results", str(two_runs), "--csv", "--energy-rate", "physics"]
    assert main([*argv, "--physics-energy", str(tmp_path / "pe")]) == 0
    table = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert {r["statistic"] for r in table if r["metric"] == "energy_per_metre"} == {"final evaluation, physics rate"}
    # a table that does not match the runs, or none at all: one line, exit status 2
    meta_path = tmp_path / "pe" / C.PHYSICS_ENERGY_META
    meta = json.loads(meta_path.read_text())
    meta_path.write_text(json.dumps({**meta, "runs": {**meta["runs"], runs[0]: "0" * 64}}))
    assert main([*argv, "--physics-energy", str(tmp_path / "pe")]) == 2
    assert "does not match the runs" in capsys.readouterr().err
    assert main([*argv, "--physics-energy", str(tmp_path / "nowhere")]) == 2
    assert "physics_energy_table.py" in capsys.readouterr().err
    assert main(["claims", "gait-spec", "--results", str(two_runs), "--physics-energy", str(tmp_path)]) == 2
    assert "--energy-rate" in capsys.readouterr().err
