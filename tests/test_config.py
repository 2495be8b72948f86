"""RunConfig: canonical values (one run, one id), every field checked when it is made, and the
ids of the shipped runs kept."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from quadlab.runs.config import RunConfig
from quadlab.sim.constants import BODY_NAMES

REPO = Path(__file__).resolve().parent.parent
SHIPPED = sorted(p for p in (REPO / "results").iterdir() if (p / "manifest.json").is_file())
FLOAT_FIELDS = (
    "target_speed",
    "stiffness_scale",
    "damping_scale",
    "energy_weight",
    "learning_rate",
    "gamma",
    "tau",
    "ppo_gae_lambda",
    "ppo_clip_range",
    "ppo_ent_coef",
    "ppo_log_std_init",
)
INT_FIELDS = (
    "episode_steps",
    "seed",
    "total_steps",
    "eval_every",
    "eval_episodes",
    "checkpoint_every",
    "batch_size",
    "buffer_size",
    "learning_starts",
    "gradient_steps",
    "ppo_n_envs",
    "ppo_n_steps",
    "ppo_batch_size",
    "ppo_epochs",
)


# -- the shipped runs keep their ids ------------------------------------------------------


def test_the_shipped_runs_are_all_there():
    # The paper's 21 SAC runs (their manifests predate the algo field, which defaults to SAC).
    sac = [p for p in SHIPPED if json.loads((p / "manifest.json").read_text())["config"].get("algo", "sac") == "sac"]
    assert len(sac) == 21


@pytest.mark.parametrize("folder", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_run_ids_are_unchanged(folder):
    config = json.loads((folder / "manifest.json").read_text())["config"]
    cfg = RunConfig.from_dict(config)
    assert cfg.run_id == folder.name
    # Settings added since (the learner, PPO's) take their defaults; the rest round-trip exactly.
    assert {k: v for k, v in cfg.to_dict().items() if k in config} == config


# -- canonical values: one run, one id -----------------------------------------------------


@pytest.mark.parametrize(
    "as_given, canonical",
    [
        ({"target_speed": 5}, {"target_speed": 5.0}),
        ({"target_speed": np.float32(5)}, {"target_speed": 5.0}),
        ({"target_speed": np.int64(5)}, {"target_speed": 5.0}),
        ({"stiffness_scale": 2}, {"stiffness_scale": 2.0}),
        ({"energy_weight": -0.0}, {"energy_weight": 0.0}),
        ({"gamma": 1}, {"gamma": 1.0}),
        ({"learning_rate": np.float64(1e-3)}, {"learning_rate": 1e-3}),
        ({"body_masses": {"torso": 45}}, {"body_masses": {"torso": 45.0}}),
        ({"body_masses": {"torso": np.float32(45)}}, {"body_masses": {"torso": 45.0}}),
        ({"body_masses": {"rh_shin": 1, "torso": 45}}, {"body_masses": (("torso", 45.0), ("rh_shin", 1.0))}),
        ({"seed": np.int64(2)}, {"seed": 2}),
        ({"total_steps": np.int32(5000)}, {"total_steps": 5000}),
        ({"hidden": [np.int64(64), 64]}, {"hidden": (64, 64)}),
        ({"hidden": np.array([64, 64])}, {"hidden": (64, 64)}),
        ({"ent_coef": 1}, {"ent_coef": 1.0}),
        ({"ent_coef": "auto_1"}, {"ent_coef": "auto"}),
        ({"ent_coef": "auto_0.10"}, {"ent_coef": "auto_0.1"}),
        ({"gait": "delayed-gallop", "gait_delay": np.int64(3)}, {"gait": "delayed-gallop", "gait_delay": 3}),
    ],
)
def test_equal_settings_make_one_run_with_one_id(as_given, canonical):
    a, b = RunConfig(**as_given), RunConfig(**canonical)
    assert a == b and a.run_id == b.run_id and a.condition == b.condition


def test_values_are_stored_as_python_floats_and_ints():
    cfg = RunConfig(
        target_speed=np.int64(5),
        seed=np.int64(1),
        body_masses={"torso": np.float32(40)},
        hidden=[np.int32(8)],
        gait="delayed-gallop",
        gait_delay=np.int16(2),
    )
    for name in FLOAT_FIELDS:
        assert type(getattr(cfg, name)) is float, name
    for name in INT_FIELDS:
        assert type(getattr(cfg, name)) is int, name
    assert type(cfg.gait_delay) is int and all(type(h) is int for h in cfg.hidden)
    assert all(type(m) is float for _, m in cfg.body_masses)
    json.dumps(cfg.to_dict())  # numpy values would not serialise


def test_target_speed_5_is_the_shipped_speed_5_run():
    shipped = next(p for p in SHIPPED if p.name.startswith("gallop-v5-default-s0-"))
    assert RunConfig(gait="gallop", target_speed=5, seed=0).run_id == shipped.name


def test_to_dict_and_from_dict_round_trip_exactly():
    cfg = RunConfig(
        gait="delayed-gallop",
        gait_delay=4,
        target_speed=4,
        body_masses={"torso": 45, "lh_foot": 0.5},
        hidden=[64, 32],
        ent_coef="auto_0.5",
        stiffness_scale=0.7,
        seed=3,
    )
    d = cfg.to_dict()
    again = RunConfig.from_dict(json.loads(json.dumps(d)))
    assert again == cfg and again.to_dict() == d and again.run_id == cfg.run_id
    assert RunConfig.from_dict(RunConfig().to_dict()) == RunConfig()


def test_replace_and_quick_are_checked_and_canonical_too():
    cfg = dataclasses.replace(RunConfig(), target_speed=5)
    assert cfg.run_id == RunConfig(target_speed=5.0).run_id
    with pytest.raises(ValueError, match=r"^gamma "):
        dataclasses.replace(RunConfig(), gamma=2.0)
    assert RunConfig(total_steps=600, eval_every=200).quick() == RunConfig().quick()


# -- booleans are not numbers ----------------------------------------------------------------


@pytest.mark.parametrize("name", FLOAT_FIELDS + INT_FIELDS + ("ent_coef",))
def test_booleans_are_refused_where_a_number_is_expected(name):
    with pytest.raises(ValueError) as err:
        RunConfig(**{name: True})
    message = str(err.value)
    assert "\n" not in message and message.startswith(f"{name} must be ") and message.endswith(", got True")


def test_booleans_are_refused_in_masses_hidden_and_gait_delay():
    with pytest.raises(ValueError, match=r"^body_masses\['torso'\] must be a finite number > 0, got True$"):
        RunConfig(body_masses={"torso": True})
    with pytest.raises(ValueError, match=r"^hidden must be a non-empty list of positive integers, got \(True, 4\)$"):
        RunConfig(hidden=(True, 4))
    with pytest.raises(ValueError, match=r"^gait_delay must be an integer >= 0, got False$"):
        RunConfig(gait="delayed-gallop", gait_delay=False)


def test_stiffness_scale_true_is_not_the_default_run():
    with pytest.raises(ValueError, match=r"^stiffness_scale must be a finite number >= 0 and <= 10, got True$"):
        RunConfig(stiffness_scale=True)


# -- every field checked when the configuration is made ------------------------------------


@pytest.mark.parametrize(
    "settings, message",
    [
        ({"target_speed": -1.0}, "target_speed must be a finite number >= 0 and <= 30, got -1.0"),
        ({"target_speed": math.inf}, "target_speed must be a finite number >= 0 and <= 30, got inf"),
        ({"stiffness_scale": -0.5}, "stiffness_scale must be a finite number >= 0 and <= 10, got -0.5"),
        ({"stiffness_scale": 38}, "stiffness_scale must be a finite number >= 0 and <= 10, got 38"),
        ({"damping_scale": 1e6}, "damping_scale must be a finite number >= 0 and <= 1000, got 1000000.0"),
        ({"damping_scale": math.nan}, "damping_scale must be a finite number >= 0 and <= 1000, got nan"),
        ({"damping_scale": "soft"}, "damping_scale must be a finite number >= 0 and <= 1000, got 'soft'"),
        ({"energy_weight": -0.1}, "energy_weight must be a finite number >= 0 and <= 100, got -0.1"),
        ({"energy_weight": None}, "energy_weight must be a finite number >= 0 and <= 100, got None"),
        ({"learning_rate": 0.0}, "learning_rate must be a finite number > 0, got 0.0"),
        ({"learning_rate": math.inf}, "learning_rate must be a finite number > 0, got inf"),
        ({"gamma": 0.0}, "gamma must be a finite number > 0 and <= 1, got 0.0"),
        ({"gamma": 1.01}, "gamma must be a finite number > 0 and <= 1, got 1.01"),
        ({"tau": 0}, "tau must be a finite number > 0 and <= 1, got 0"),
        ({"tau": 1.5}, "tau must be a finite number > 0 and <= 1, got 1.5"),
        ({"hidden": ()}, "hidden must be a non-empty list of positive integers, got ()"),
        ({"hidden": (256, 0)}, "hidden must be a non-empty list of positive integers, got (256, 0)"),
        ({"hidden": (64.0, 64)}, "hidden must be a non-empty list of positive integers, got (64.0, 64)"),
        ({"hidden": 256}, "hidden must be a non-empty list of positive integers, got 256"),
        ({"hidden": "256"}, "hidden must be a non-empty list of positive integers, got '256'"),
        (
            {"ent_coef": "fixed"},
            "ent_coef must be 'auto', 'auto_<initial value > 0>' or a finite number > 0, got 'fixed'",
        ),
        (
            {"ent_coef": "auto_0"},
            "ent_coef must be 'auto', 'auto_<initial value > 0>' or a finite number > 0, got 'auto_0'",
        ),
        (
            {"ent_coef": "auto_x"},
            "ent_coef must be 'auto', 'auto_<initial value > 0>' or a finite number > 0, got 'auto_x'",
        ),
        ({"ent_coef": 0.0}, "ent_coef must be 'auto', 'auto_<initial value > 0>' or a finite number > 0, got 0.0"),
        ({"ent_coef": math.nan}, "ent_coef must be 'auto', 'auto_<initial value > 0>' or a finite number > 0, got nan"),
        ({"ent_coef": None}, "ent_coef must be 'auto', 'auto_<initial value > 0>' or a finite number > 0, got None"),
        ({"body_masses": {"tail": 1.0}}, f"body_masses: unknown body 'tail'; allowed: {list(BODY_NAMES)}"),
        ({"body_masses": {"torso": 0}}, "body_masses['torso'] must be a finite number > 0, got 0"),
        ({"body_masses": {"torso": -5.0}}, "body_masses['torso'] must be a finite number > 0, got -5.0"),
        ({"body_masses": {"torso": math.inf}}, "body_masses['torso'] must be a finite number > 0, got inf"),
        ({"body_masses": 45.0}, "body_masses must be a mapping of body name to mass in kg, got 45.0"),
        (
            {"body_masses": (("torso", 40.0), ("torso", 45.0))},
            "body_masses must be a mapping of body name to mass in kg, got (('torso', 40.0), ('torso', 45.0))",
        ),
        ({"gait_delay": 3}, "gait_delay is only used by gait 'delayed-gallop', got gait_delay=3 with gait 'none'"),
        (
            {"gait": "trot", "gait_delay": 0},
            "gait_delay is only used by gait 'delayed-gallop', got gait_delay=0 with gait 'trot'",
        ),
        ({"gait": "delayed-gallop", "gait_delay": -1}, "gait_delay must be an integer >= 0, got -1"),
        ({"gait": "delayed-gallop", "gait_delay": 1.5}, "gait_delay must be an integer >= 0, got 1.5"),
        ({"seed": -1}, "seed must be an integer >= 0 and <= 4294967295, got -1"),
        ({"seed": 1.0}, "seed must be an integer >= 0 and <= 4294967295, got 1.0"),
        ({"total_steps": 0}, "total_steps must be a positive integer, got 0"),
        ({"total_steps": 2e5}, "total_steps must be a positive integer, got 200000.0"),
        ({"episode_steps": "1000"}, "episode_steps must be a positive integer, got '1000'"),
        ({"eval_episodes": 0}, "eval_episodes must be a positive integer, got 0"),
        ({"gradient_steps": -1}, "gradient_steps must be a positive integer, got -1"),
        ({"learning_starts": -1}, "learning_starts must be an integer >= 0, got -1"),
        ({"checkpoint_every": 0}, "checkpoint_every must be a positive integer, got 0"),
        ({"eval_every": 0}, "eval_every must be a positive integer, got 0"),
        ({"total_steps": 500}, "eval_every must be at most total_steps (500), got 1000"),
        ({"batch_size": 0}, "batch_size must be a positive integer, got 0"),
        ({"buffer_size": 100}, "buffer_size must be at least batch_size (256), got 100"),
        (
            {"gait": "amble"},
            "unknown gait 'amble'; allowed: ['none', 'gallop', 'trot', 'gallop-12d', 'trot-12d', 'delayed-gallop']",
        ),
        (
            {"gait": None},
            "unknown gait None; allowed: ['none', 'gallop', 'trot', 'gallop-12d', 'trot-12d', 'delayed-gallop']",
        ),
        ({"springs": "soft"}, "unknown spring condition 'soft'; allowed: ['default', 'max', 'min']"),
        ({"springs": ["min"]}, "unknown spring condition ['min']; allowed: ['default', 'max', 'min']"),
    ],
)
def test_every_field_is_checked_with_a_one_line_message(settings, message):
    with pytest.raises(ValueError) as err:
        RunConfig(**settings)
    assert str(err.value) == message


def test_accepted_edge_values():
    assert (
        RunConfig(gamma=1.0, tau=1.0, energy_weight=0.0, stiffness_scale=0.0, damping_scale=0.0, target_speed=0.0).gamma
        == 1.0
    )
    assert RunConfig(gait="delayed-gallop", gait_delay=0).gait_delay == 0
    assert RunConfig(ent_coef="auto_0.05").ent_coef == "auto_0.05"
    assert RunConfig(ent_coef=0.2).ent_coef == 0.2
    assert RunConfig(buffer_size=256, batch_size=256).buffer_size == 256
    # checkpoints beyond the run's length just mean none is written before the end
    assert RunConfig(total_steps=3000, checkpoint_every=20_000).checkpoint_every == 20_000
    assert RunConfig(total_steps=1000, eval_every=1000).eval_every == 1000


def test_from_dict_refuses_what_is_not_a_mapping_of_known_settings():
    with pytest.raises(ValueError, match=r"^unknown run settings \['colour'\]; allowed: \["):
        RunConfig.from_dict({"colour": "red"})
    with pytest.raises(ValueError, match=r"^run settings must be a mapping, got \['gallop'\]$"):
        RunConfig.from_dict(["gallop"])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^body_masses must be a mapping of body name to mass in kg, got 3$"):
        RunConfig.from_dict({"body_masses": 3})
    with pytest.raises(ValueError, match=r"^hidden must be a non-empty list of positive integers, got 5$"):
        RunConfig.from_dict({"hidden": 5})


def test_every_field_has_a_check():
    # A new field outside these tables would be neither checked nor stored canonically.
    from quadlab.runs.config import FLOAT_RANGES, INT_MINIMA

    special = {"gait", "springs", "body_masses", "gait_delay", "hidden", "ent_coef", "algo", "ppo_hidden"}
    fields = {f.name for f in dataclasses.fields(RunConfig)}
    assert fields == set(FLOAT_RANGES) | set(INT_MINIMA) | special
    assert set(FLOAT_RANGES) == set(FLOAT_FIELDS) and set(INT_MINIMA) == set(INT_FIELDS)
