"""Grid files: what a good one makes, and a one-line error naming the file and the key for
every kind of bad one."""

from __future__ import annotations

import pytest

from quadlab.runs.config import RunConfig
from quadlab.runs.experiments import experiment_configs


def _write(tmp_path, text, name="grid.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _error(path, **kw) -> str:
    with pytest.raises(ValueError) as err:
        experiment_configs(str(path), quick=False, **kw)
    message = str(err.value)
    assert "\n" not in message, "one line"
    assert message.startswith(f"{path}: ") or message.startswith(f"grid file {str(path)!r} "), message
    return message


def test_a_good_grid_file(tmp_path):
    path = _write(
        tmp_path,
        "name: mine\nseeds: [0, 3]\nbase: {target_speed: 4}\n"
        "grid: {gait: [gallop, trot], body_masses: [{}, {torso: 45}]}\n"
        "conditions: [{gait: none}]\n",
    )
    configs = experiment_configs(str(path), quick=False)
    assert len(configs) == 10 and {c.seed for c in configs} == {0, 3}
    assert RunConfig(gait="trot", target_speed=4.0, body_masses={"torso": 45.0}, seed=3) in configs
    assert len(experiment_configs(str(path), quick=False, seeds=[5])) == 5


def test_equal_conditions_written_differently_are_one_run(tmp_path):
    path = _write(tmp_path, "seeds: [0]\nconditions: [{target_speed: 5}, {target_speed: 5.0}]\n")
    assert [c.target_speed for c in experiment_configs(str(path), quick=False)] == [5.0]


@pytest.mark.parametrize("seeds", ['"01"', "3", "[0, -1]", "[0, 1.5]", "[true]", "[]", '["0"]', "{a: 1}"])
def test_seeds_must_be_a_list_of_non_negative_integers(tmp_path, seeds):
    path = _write(tmp_path, f"seeds: {seeds}\ngrid: {{gait: [gallop]}}\n")
    assert "seeds must be a non-empty list of integers >= 0, got " in _error(path)


def test_seeds_01_is_not_seeds_0_and_1(tmp_path):
    path = _write(tmp_path, 'seeds: "01"\ngrid: {gait: [gallop]}\n')
    assert _error(path) == f"{path}: seeds must be a non-empty list of integers >= 0, got '01'"


def test_seeds_given_to_the_function_are_checked_too(tmp_path):
    path = _write(tmp_path, "grid: {gait: [gallop]}\n")
    with pytest.raises(ValueError, match=r"^seeds must be a non-empty list of integers >= 0, got '01'$"):
        experiment_configs(str(path), quick=False, seeds="01")
    with pytest.raises(ValueError, match=r"^seeds must be a non-empty list of integers >= 0, got \[-1\]$"):
        experiment_configs("gait-spec", quick=False, seeds=[-1])
    assert {c.seed for c in experiment_configs("gait-spec", quick=False, seeds=(4,))} == {4}


def test_a_grid_value_must_be_a_list(tmp_path):
    path = _write(tmp_path, "grid: {gait: gallop}\n")
    assert _error(path) == f"{path}: grid: gait must be a non-empty list of values, got 'gallop'"
    path = _write(tmp_path, "grid: {target_speed: []}\n")
    assert _error(path) == f"{path}: grid: target_speed must be a non-empty list of values, got []"


def test_grid_must_be_a_mapping(tmp_path):
    path = _write(tmp_path, "grid: [gallop, trot]\n")
    assert _error(path) == f"{path}: grid must be a mapping of setting to a list of values, got ['gallop', 'trot']"


def test_malformed_yaml(tmp_path):
    path = _write(tmp_path, "grid: {gait: [gallop\nseeds: [0]\n")
    assert "not valid YAML (" in _error(path)


def test_a_directory_named_like_a_grid_file(tmp_path):
    path = tmp_path / "x.yaml"
    path.mkdir()
    assert _error(path) == f"grid file {str(path)!r} is not a file"


def test_a_missing_grid_file(tmp_path):
    assert _error(tmp_path / "nothing.yaml") == f"grid file {str(tmp_path / 'nothing.yaml')!r} does not exist"


def test_the_file_must_be_a_mapping(tmp_path):
    path = _write(tmp_path, "- gallop\n- trot\n")
    assert _error(path) == f"{path}: expected a mapping with 'grid' and/or 'conditions', got list"


def test_base_must_be_a_mapping(tmp_path):
    path = _write(tmp_path, "base: [gallop]\ngrid: {gait: [gallop]}\n")
    assert _error(path) == f"{path}: base must be a mapping of run settings, got ['gallop']"


@pytest.mark.parametrize(
    "conditions, message",
    [
        ("{gait: gallop}", "conditions must be a list of mappings of run settings, got {'gait': 'gallop'}"),
        ("gallop", "conditions must be a list of mappings of run settings, got 'gallop'"),
        ("[{gait: gallop}, trot]", "conditions[1] must be a mapping of run settings, got 'trot'"),
    ],
)
def test_conditions_must_be_a_list_of_mappings(tmp_path, conditions, message):
    path = _write(tmp_path, f"conditions: {conditions}\n")
    assert _error(path) == f"{path}: {message}"


@pytest.mark.parametrize(
    "text, key",
    [
        ("base: {colour: red}\ngrid: {gait: [gallop]}\n", "base"),
        ("grid: {gait: [gallop], colour: [red]}\n", "grid"),
        ("conditions: [{gait: gallop}, {gait: trot, colour: red}]\n", "conditions[1]"),
    ],
)
def test_unknown_settings_are_named_with_their_key(tmp_path, text, key):
    path = _write(tmp_path, text)
    message = _error(path)
    assert message.startswith(f"{path}: {key}: unknown run setting 'colour'; allowed: ['algo', 'batch_size', "), message


@pytest.mark.parametrize(
    "text, key",
    [
        ("base: {seed: 4}\ngrid: {gait: [gallop]}\n", "base"),
        ("grid: {seed: [4, 5]}\n", "grid"),
        ("conditions: [{seed: 4}]\n", "conditions[0]"),
    ],
)
def test_a_seed_inside_the_settings_is_refused_not_overridden(tmp_path, text, key):
    path = _write(tmp_path, text)
    assert _error(path) == f"{path}: {key}: the seed comes from 'seeds', not from a setting 'seed'"


def test_unknown_top_level_keys(tmp_path):
    path = _write(tmp_path, "grids: {gait: [gallop]}\n")
    assert _error(path).startswith(f"{path}: unknown keys ['grids']; allowed: ")


def test_a_bad_value_names_the_file_and_the_run(tmp_path):
    path = _write(tmp_path, "grid: {gait: [canter]}\n")
    assert "unknown gait 'canter'" in _error(path)
    path = _write(tmp_path, "conditions: [{gait: gallop, gamma: 2}]\n")
    message = _error(path)
    assert "gamma must be a finite number > 0 and <= 1, got 2" in message
    assert "{'gait': 'gallop', 'gamma': 2}" in message


def test_name_must_be_text(tmp_path):
    path = _write(tmp_path, "name: [a]\ngrid: {gait: [gallop]}\n")
    assert _error(path) == f"{path}: name must be a string, got ['a']"


# -- Python grid files ---------------------------------------------------------------------


def test_a_good_python_grid_file(tmp_path):
    path = _write(
        tmp_path,
        "from quadlab import RunConfig\n"
        "CONFIGS = [RunConfig(gait='trot', seed=1), {'gait': 'gallop', 'target_speed': 5}]\n",
        name="grid.py",
    )
    configs = experiment_configs(str(path), quick=False)
    assert configs == [RunConfig(gait="trot", seed=1), RunConfig(gait="gallop", target_speed=5.0)]


@pytest.mark.parametrize(
    "body, message",
    [
        ("", "must define CONFIGS, a non-empty list of RunConfig or dicts"),
        ("CONFIGS = []", "must define CONFIGS, a non-empty list of RunConfig or dicts"),
        ("CONFIGS = {'gait': 'trot'}", "must define CONFIGS, a non-empty list of RunConfig or dicts"),
        (
            "CONFIGS = [{'gait': 'trot'}, 'gallop']",
            "CONFIGS[1] must be a RunConfig or a dict of run settings, got 'gallop'",
        ),
        ("CONFIGS = [{'gait': 'trot', 'colour': 'red'}]", "CONFIGS[0]: unknown run settings ['colour']; allowed: ["),
        ("CONFIGS = [{'gait': 'canter'}]", "CONFIGS[0]: unknown gait 'canter'; allowed: ["),
    ],
)
def test_a_wrong_python_grid_file(tmp_path, body, message):
    path = _write(tmp_path, body + "\n", name="grid.py")
    assert _error(path).startswith(f"{path}: {message}")


def test_seeds_cannot_be_given_for_a_python_grid_file(tmp_path):
    path = _write(tmp_path, "CONFIGS = [{'gait': 'trot'}]\n", name="grid.py")
    assert _error(path, seeds=[1]) == f"{path}: seeds cannot be given for a Python grid file (its CONFIGS set them)"


def test_the_ppo_science_grids():
    paper_ppo = experiment_configs("paper-ppo", quick=False)
    energy = experiment_configs("energy-speed", quick=False)
    assert len(paper_ppo) == 70 and len(energy) == 90
    assert {c.algo for c in paper_ppo + energy} == {"ppo"}
    assert sorted({c.target_speed for c in energy}) == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert {c.gait for c in energy} == {"none", "gallop", "trot"}
    assert sorted({c.seed for c in energy}) == [0, 1, 2, 3, 4]
    # Where a condition matches, the two experiments share the run (same id, trained once).
    shared = {c.run_id for c in paper_ppo} & {c.run_id for c in energy}
    assert len(shared) == 25
    both = experiment_configs("scripts/grids/ppo-science.py", quick=False)
    assert {c.run_id for c in both} == {c.run_id for c in paper_ppo} | {c.run_id for c in energy}
    assert len(both) == 135
