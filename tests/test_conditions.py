"""A condition is every setting of a run but its seed, exactly; analysis never pools runs
that differ in anything else, and says which setting when asked to (issue 28, section 2).

Settings that do not change the run (the other learner's, a default spelled out) do not change
its id either, and every shipped run keeps its id: ``tests/data/shipped_run_ids.txt`` lists
them all.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from quadlab.analysis import claims_table, convergence_summary, energy_during_learning, learning_curves
from quadlab.analysis.energy_speed import run_table
from quadlab.analysis.tables import final_table, lagging_runs, learner_table
from quadlab.cli import main
from quadlab.runs.config import LEARNER_SETTINGS, RunConfig, condition_differences, condition_labels
from quadlab.runs.experiments import experiment_configs
from quadlab.runs.results import load_history

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "results"
IDS_FILE = Path(__file__).parent / "data" / "shipped_run_ids.txt"


@pytest.fixture(autouse=True)
def full_mode(monkeypatch):
    monkeypatch.setenv("QUADLAB_QUICK", "0")


def _listed_ids() -> list[str]:
    return [line.strip() for line in IDS_FILE.read_text().splitlines() if line.strip() and not line.startswith("#")]


# -- every shipped run keeps its id ---------------------------------------------------------


def test_every_listed_run_is_still_shipped_and_every_shipped_run_recomputes_its_id():
    # The list is the 160 runs that existed when ids were last redefined (issue 28); runs
    # finished since (a sweep commits each one as it ends) need not be listed, but theirs
    # must recompute from their manifests as well.
    ids = _listed_ids()
    assert len(ids) == len(set(ids)) == 160
    assert all(re.fullmatch(r".+-s[0-9]+-[0-9a-f]{8}", run_id) for run_id in ids)
    shipped = sorted(p.name for p in SHIPPED.iterdir() if not p.name.startswith("."))
    assert set(ids) <= set(shipped), sorted(set(ids) - set(shipped))
    for run_id in shipped:
        config = json.loads((SHIPPED / run_id / "manifest.json").read_text())["config"]
        assert RunConfig.from_dict(config).run_id == run_id


def test_the_shipped_experiments_group_exactly_as_their_labels_did():
    # One short label per exact condition in every shipped experiment: grouping by the key is
    # grouping by the label there, so no table, figure or verdict of the book changes.
    for name in ("paper", "paper-ppo", "energy-speed", "ppo-tune", "scripts/grids/ppo-variants.yaml"):
        configs = experiment_configs(name, quick=False)
        by_label: dict[str, set[str]] = {}
        for c in configs:
            by_label.setdefault(c.condition, set()).add(c.condition_key)
        if name != "scripts/grids/ppo-variants.yaml":  # its variants share labels, told apart below
            assert all(len(keys) == 1 for keys in by_label.values()), name
        labels = condition_labels(configs)
        assert len(set(labels.values())) == len({c.condition_key for c in configs}), name
    variants = condition_labels(experiment_configs("scripts/grids/ppo-variants.yaml", quick=False))
    assert sorted(variants.values()) == [
        "gallop-v3-default [total_steps=2000000, learning_rate=0.001]",
        "gallop-v3-default [total_steps=4000000, learning_rate=0.0003]",
        "none-v3-default [total_steps=2000000, learning_rate=0.001]",
        "none-v3-default [total_steps=4000000, learning_rate=0.0003]",
    ]


# -- a condition is every setting but the seed ------------------------------------------------

# A valid value other than the default for every setting (gait_delay needs its gait).
OTHER_VALUES = {
    "gait": "trot",
    "target_speed": 4.0,
    "springs": "min",
    "stiffness_scale": 0.5,
    "damping_scale": 0.5,
    "body_masses": {"torso": 40.0},
    "energy_weight": 1.0,
    "episode_steps": 500,
    "algo": "ppo",
    "total_steps": 5000,
    "eval_every": 500,
    "eval_episodes": 2,
    "checkpoint_every": 5000,
    "learning_rate": 1e-3,
    "gamma": 0.98,
    "tau": 0.01,
    "batch_size": 128,
    "buffer_size": 5000,
    "learning_starts": 10,
    "gradient_steps": 2,
    "hidden": (64, 64),
    "ent_coef": 0.1,
    "ppo_n_envs": 8,
    "ppo_n_steps": 128,
    "ppo_batch_size": 256,
    "ppo_epochs": 5,
    "ppo_gae_lambda": 0.9,
    "ppo_clip_range": 0.1,
    "ppo_ent_coef": 0.01,
    "ppo_log_std_init": -0.5,
    "ppo_hidden": (64, 64),
}


def test_every_setting_is_classified_here():
    fields = {f.name for f in dataclasses.fields(RunConfig)}
    assert fields == set(OTHER_VALUES) | {"seed", "gait_delay"}


@pytest.mark.parametrize("algo", ["sac", "ppo"])
@pytest.mark.parametrize("name", sorted(OTHER_VALUES))
def test_each_setting_of_the_learner_changes_the_condition_and_the_others_do_not(algo, name):
    base = RunConfig(algo=algo, total_steps=10_000, eval_every=1000)
    other = dataclasses.replace(base, **{name: OTHER_VALUES[name]})
    unused = name in next(names for learner, names in LEARNER_SETTINGS.items() if learner != algo)
    if name == "algo" and algo == "ppo":
        other = dataclasses.replace(base, algo="sac")
    assert (other.condition_key == base.condition_key) == unused
    assert (other.run_id == base.run_id) == unused
    if not unused:
        assert [d[0] for d in condition_differences(base.condition_key, other.condition_key)] == [name]


def test_the_seed_alone_does_not_change_the_condition():
    a, b = RunConfig(gait="gallop", seed=0), RunConfig(gait="gallop", seed=7)
    assert a.condition_key == b.condition_key and a.condition == b.condition and a.run_id != b.run_id
    d = RunConfig(gait="delayed-gallop", gait_delay=3)
    assert d.condition_key != RunConfig(gait="delayed-gallop").condition_key


@pytest.mark.parametrize(
    "a, b",
    [
        # delayed-gallop with no delay and with its default 15 trained bit-identically
        ({"gait": "delayed-gallop"}, {"gait": "delayed-gallop", "gait_delay": 15}),
        # a SAC run does not read PPO's settings, nor a PPO run SAC's
        ({"algo": "sac"}, {"algo": "sac", "ppo_n_envs": 8}),
        ({"algo": "ppo"}, {"algo": "ppo", "batch_size": 64}),
        ({"algo": "ppo"}, {"algo": "ppo", "tau": 0.5}),
        ({"algo": "ppo"}, {"algo": "ppo", "hidden": [8], "ent_coef": "auto_0.5"}),
    ],
)
def test_settings_that_do_not_change_the_run_give_one_run_id(a, b, tmp_path):
    assert RunConfig(**a).run_id == RunConfig(**b).run_id
    assert RunConfig(**a) == RunConfig(**b)
    grid = tmp_path / "grid.yaml"
    grid.write_text(f"seeds: [0]\nconditions: [{json.dumps(a)}, {json.dumps(b)}]\n")
    assert len(experiment_configs(str(grid), quick=False)) == 1  # n = 1, not 2


def test_a_ppo_run_keeps_its_settings_when_it_is_one():
    cfg = RunConfig(algo="ppo", ppo_n_envs=8, ppo_batch_size=256)
    assert (cfg.ppo_n_envs, cfg.ppo_batch_size) == (8, 256)
    sac = dataclasses.replace(cfg, algo="sac")
    assert (sac.ppo_n_envs, sac.ppo_batch_size) == (16, 512)  # stored at the defaults: unused


# -- labels ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "a, b",
    [
        ({"target_speed": 3.1}, {"target_speed": np.float32(3.1)}),
        ({"target_speed": 3}, {"target_speed": 3.0000001}),
        ({"energy_weight": 0.1}, {"energy_weight": 1.0}),
        ({"stiffness_scale": 0.7}, {"stiffness_scale": 0.7000001}),
        ({"body_masses": {"torso": 45}}, {"body_masses": {"torso": 45.000001}}),
    ],
)
def test_labels_tell_apart_numbers_that_differ(a, b):
    x, y = RunConfig(**a), RunConfig(**b)
    assert x.condition != y.condition and x.condition_key != y.condition_key


def test_labels_of_the_paper_are_unchanged_and_energy_weights_show():
    assert RunConfig(gait="gallop").condition == "gallop-v3-default"
    assert RunConfig(gait="trot", target_speed=5, springs="max").condition == "trot-v5-max"
    assert RunConfig(target_speed=np.float32(3.1)).condition == "none-v3.0999999046325684-default"
    assert RunConfig(energy_weight=1.0).condition == "none-v3-default-e1"
    assert RunConfig(energy_weight=0).condition == "none-v3-default-e0"
    assert RunConfig(algo="ppo", gait="gallop").condition == "gallop-v3-default"  # its id says ppo


def test_condition_labels_tell_apart_conditions_that_share_a_short_label():
    configs = [RunConfig(gait="gallop", algo=a, seed=s) for a in ("sac", "ppo") for s in (0, 1)]
    labels = condition_labels(configs)
    assert len(labels) == 2
    sac, ppo = (labels[configs[i].condition_key] for i in (0, 2))
    assert sac.startswith("gallop-v3-default [algo=sac") and ppo.startswith("gallop-v3-default [algo=ppo")
    assert "total_steps=2000000" in ppo and "total_steps=400000" in sac


def test_status_rows_of_a_sac_and_ppo_grid_can_be_told_apart(tmp_path, capsys):
    grid = tmp_path / "grid.yaml"
    grid.write_text("seeds: [0, 1]\ngrid: {gait: [gallop], algo: [sac, ppo]}\n")
    (tmp_path / "results").mkdir()
    assert main(["status", str(grid), "--results", str(tmp_path / "results"), "--cache", str(tmp_path / "c")]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if "missing" in line and "gallop" in line]
    assert len(rows) == 4 and len(set(rows)) == 4
    assert sum("algo=ppo" in r for r in rows) == 2 and sum("algo=sac" in r for r in rows) == 2


# -- analysis refuses to pool runs that differ --------------------------------------------------


@pytest.fixture(scope="module")
def mixed_history() -> pd.DataFrame:
    """The shipped SAC and PPO runs of gallop-v3-default and trot-v3-default, seeds 0 and 1: one
    label per condition, two learners."""
    configs = [RunConfig(gait=g, algo=a, seed=s) for g in ("gallop", "trot") for a in ("sac", "ppo") for s in (0, 1)]
    history = load_history(configs, SHIPPED)
    assert history["run_id"].nunique() == 8 and set(history["condition"]) == {"gallop-v3-default", "trot-v3-default"}
    return history


POOLING = {
    "claims_table": lambda h: claims_table(h),
    "final_table": lambda h: final_table(h),
    "lagging_runs": lambda h: lagging_runs(h),
    "learning_curves": lambda h: learning_curves(h, "distance"),
    "convergence_summary": lambda h: convergence_summary(h, n_boot=10),
    "energy_during_learning": lambda h: energy_during_learning(h, 0.1),
    "learner_table": lambda h: learner_table({"both": h}),
    "energy_speed.run_table": lambda h: run_table(h, hip_height=0.5),
}


@pytest.mark.parametrize("name", POOLING)
def test_analysis_refuses_to_pool_runs_of_two_learners_and_names_the_setting(mixed_history, name):
    with pytest.raises(ValueError) as info:
        POOLING[name](mixed_history)
    message = str(info.value)
    assert "\n" not in message
    assert "differ in algo" in message and "'sac'" in message and "'ppo'" in message, message


@pytest.mark.parametrize("name", POOLING)
def test_one_learners_runs_are_analysed_as_before(mixed_history, name):
    sac = mixed_history[~mixed_history["run_id"].str.startswith("ppo-")]
    POOLING[name](sac)  # no error: the runs of each condition differ in the seed alone


def test_energy_speed_refuses_to_pool_two_energy_weights_along_a_gaits_curve(mixed_history):
    ppo = mixed_history[mixed_history["run_id"].str.startswith("ppo-gallop")].copy()
    other = RunConfig(algo="ppo", gait="gallop", energy_weight=1.0).condition_key
    ppo.loc[ppo["seed"] == 1, "condition_key"] = other
    with pytest.raises(ValueError, match=r"gait 'gallop' would pool runs whose settings differ in energy_weight \("):
        run_table(ppo, hip_height=0.5)
    ppo.loc[ppo["seed"] == 1, "condition_key"] = RunConfig(algo="ppo", gait="gallop", target_speed=5).condition_key
    run_table(ppo, hip_height=0.5)  # the target speed is the curve's axis: pooled on purpose


def test_claims_of_a_grid_with_both_learners_is_refused_in_one_line(tmp_path, capsys):
    grid = tmp_path / "both.yaml"
    grid.write_text("seeds: [0, 1]\nconditions: [{gait: gallop}, {gait: gallop, algo: ppo}]\n")
    code = main(["claims", str(grid), "--results", str(SHIPPED)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("quadlab claims: error: condition 'gallop-v3-default'")
    assert "differ in algo, checkpoint_every, eval_every, total_steps" in err[0]
