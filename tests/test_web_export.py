"""quadlab.web.export and ``quadlab export-web``: what the book's live players are given.

The export must describe the run exactly: its body compiles to the model the environment
steps, its actor (read back here with NumPy) acts as the loaded policy does, its starting
state is the environment's reset, and what it says Python recorded is Python's rollout from
that state. A folder that is not a run, and an actor with a layer the player does not know,
are refused in one line. (tests/test_web_player.py runs the exports in the player.)
"""

from __future__ import annotations

import base64
import json
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest
from helpers import assert_user_error, cli
from web_exports import export

from quadlab.runs.config import RunConfig, make_env
from quadlab.runs.results import load_policy
from quadlab.web.export import (
    EXPORT_FORMAT,
    INDEX_GLOBAL,
    POLICIES_GLOBAL,
    ExportRefused,
    _model_difference,
    export_policy,
    export_runs,
    mlp_layers,
    player_runs,
    write_export,
)

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "results"
PPO = RESULTS / RunConfig(algo="ppo", gait="gallop").run_id  # ppo-gallop-v3-default-s0-...
SAC_MAX = RESULTS / RunConfig(gait="gallop", springs="max").run_id  # a SAC run with other springs


@pytest.fixture(scope="module")
def exports():
    """The two exports most tests read (made once per session, tests/web_exports.py)."""
    if not (PPO / "manifest.json").is_file() or not (SAC_MAX / "manifest.json").is_file():
        pytest.skip("the shipped results are not in this checkout")
    return {"ppo": export(PPO.name), "sac": export(SAC_MAX.name)}


def _array(entry) -> np.ndarray:
    assert entry["dtype"] == "float32"
    return np.frombuffer(base64.b64decode(entry["base64"]), dtype="<f4").reshape(entry["shape"])


def _act(doc, obs: np.ndarray) -> np.ndarray:
    """The exported actor, read with NumPy in float32 (what the player computes)."""
    policy = doc["policy"]
    x = np.asarray(obs, dtype=np.float64)
    norm = policy["input"]["normalization"]
    if norm is not None:
        x = np.clip(
            (x - norm["mean"]) / np.sqrt(np.asarray(norm["var"]) + norm["epsilon"]), -norm["clip"], norm["clip"]
        )
    x = x.astype(np.float32)
    for layer in policy["layers"]:
        if layer["op"] == "linear":
            x = _array(layer["weight"]) @ x + _array(layer["bias"])
        elif layer["op"] == "relu":
            x = np.maximum(x, 0)
        else:
            assert layer["op"] == "tanh"
            x = np.tanh(x)
    low, high = np.float32(policy["output"]["low"]), np.float32(policy["output"]["high"])
    if policy["output"]["op"] == "unscale":
        return low + np.float32(0.5) * (x + np.float32(1)) * (high - low)
    assert policy["output"]["op"] == "clip"
    return np.clip(x, low, high)


@pytest.mark.parametrize("kind", ["ppo", "sac"])
def test_the_exported_actor_acts_as_the_loaded_policy(exports, kind):
    doc = exports[kind]
    folder = PPO if kind == "ppo" else SAC_MAX
    policy = load_policy(folder)
    env = make_env(RunConfig.from_dict(doc["config"]))
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=1)
    for _ in range(20):
        want = policy.predict(obs, deterministic=True)[0]
        np.testing.assert_allclose(_act(doc, obs), want, rtol=0, atol=2e-6)
        obs, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape))
    layers = [layer["op"] for layer in doc["policy"]["layers"]]
    if kind == "sac":  # ReLU layers, the mean head, then tanh; SB3 rescales to the bounds
        assert layers == ["linear", "relu", "linear", "relu", "linear", "tanh"]
        assert doc["policy"]["output"]["op"] == "unscale" and doc["policy"]["input"]["normalization"] is None
    else:  # tanh layers, the action head, then clipping; the observation normalised first
        assert layers == ["linear", "tanh", "linear", "tanh", "linear"]
        assert doc["policy"]["output"]["op"] == "clip" and len(doc["policy"]["input"]["normalization"]["mean"]) == 29


@pytest.mark.parametrize("kind", ["ppo", "sac"])
def test_the_exported_body_is_the_runs_body(exports, kind):
    doc = exports[kind]
    cfg = RunConfig.from_dict(doc["config"])
    env = make_env(cfg)
    again = mujoco.MjModel.from_xml_string(doc["model"]["xml"])
    assert _model_difference(env.model, again) is None
    if kind == "sac":  # the max-springs body: its damping, not the default's
        default = make_env(RunConfig(gait="gallop")).model
        assert _model_difference(default, again) is not None
        np.testing.assert_array_equal(again.dof_damping, env.model.dof_damping)
    assert doc["control"] == {"frame_skip": env.frame_skip, "dt": env.dt, "episode_steps": env.episode_steps}
    assert doc["task"] == {"target_speed": cfg.target_speed, "energy_weight": cfg.energy_weight}
    np.testing.assert_array_equal(np.array(doc["gait"]["now"]), env.gait.now)
    assert doc["gait"]["delayed"] is None and doc["gait"]["action_dim"] == 6


def test_the_gait_map_and_delay_of_a_delayed_gallop_are_exported(exports, monkeypatch, tmp_path):
    """No delayed-gallop run is shipped: a copy of the PPO run's export code path with the
    environment's map replaced shows what the entries hold for one."""
    from quadlab.sim.gaits import make_gait

    gait = make_gait("delayed-gallop", 7)
    import quadlab.web.export as export

    real = export.make_env

    def with_delay(cfg, **kwargs):
        env = real(cfg, **kwargs)
        env.gait = gait
        return env

    monkeypatch.setattr(export, "make_env", with_delay)
    doc = export_policy(PPO)
    assert doc["gait"]["delay"] == 7
    np.testing.assert_array_equal(np.array(doc["gait"]["delayed"]), gait.delayed)
    np.testing.assert_array_equal(np.array(doc["gait"]["now"]), gait.now)


def test_the_starting_states_are_the_resets_and_the_recorded_episodes_are_pythons(exports):
    doc = exports["ppo"]
    cfg = RunConfig.from_dict(doc["config"])
    env = make_env(cfg)
    assert [s["seed"] for s in doc["starts"]] == [1_000_000 + k for k in range(cfg.eval_episodes)]
    for start in doc["starts"]:
        env.reset(seed=start["seed"])
        assert start["qpos"] == env.data.qpos.tolist() and start["qvel"] == env.data.qvel.tolist()
    # Python's rollout from the first start, now: the distance the export says it recorded.
    from quadlab.measure.metrics import distance
    from quadlab.measure.rollout import run_episode

    rollout, _ = run_episode(load_policy(PPO), env, seed=doc["starts"][0]["seed"])
    recorded = doc["starts"][0]["recorded"]
    assert rollout.steps == recorded["steps"] == 1000
    assert distance(rollout) == pytest.approx(recorded["distance"], abs=1e-4)
    assert np.sum(rollout.ctrl**2) == pytest.approx(recorded["energy_index"], rel=2e-3)
    assert len(recorded["x_trace"]) == 1000 // recorded["trace_every"]
    assert recorded["x_trace"][-1] == pytest.approx(rollout.x_position[-1], abs=1e-4)


def test_the_observation_sources_read_the_environments_observation(exports):
    doc = exports["sac"]
    env = make_env(RunConfig.from_dict(doc["config"]))
    obs, _ = env.reset(seed=5)
    state = {"qpos": env.data.qpos, "qvel": env.data.qvel}
    picked = [state[kind][i] for kind, i in doc["observation"]["source"]]
    assert picked == obs.tolist() and len(doc["observation"]["layout"]) == 29
    assert [f["name"] for f in doc["feet"]] == ["LF", "RF", "LH", "RH"]
    assert [env.model.sensor_adr[env.model.sensor(f"{f['name'].lower()}_touch").id] for f in doc["feet"]] == [
        f["sensor_adr"] for f in doc["feet"]
    ]


def test_the_file_is_compact_float32(exports, tmp_path):
    """Weights are stored as float32 base64: the file is within 25 kB of their bytes (a
    PPO policy of 21k parameters under 200 kB; SAC's 256 x 256 actor, 75k, about 420 kB)."""
    for kind, doc in exports.items():
        path = write_export(doc, tmp_path / f"{kind}.json")
        weights = 4 * doc["policy"]["parameters"] * 4 / 3
        assert weights < path.stat().st_size < weights + 25_000, (kind, path.stat().st_size)
        if kind == "ppo":
            assert path.stat().st_size < 200_000
        assert json.loads(path.read_text()) == doc


def test_a_js_export_registers_itself_and_an_index_lists_the_runs(tmp_path):
    if not (PPO / "manifest.json").is_file():
        pytest.skip("the shipped results are not in this checkout")
    written = export_runs([PPO], tmp_path / "policies")
    assert [p.name for p in written] == [f"{PPO.name}.js", "index.js"]
    script = written[0].read_text()
    head = f'(globalThis.{POLICIES_GLOBAL} = globalThis.{POLICIES_GLOBAL} || {{}})["{PPO.name}"] = '
    assert script.startswith(head) and script.rstrip().endswith(";")
    doc = json.loads(script[len(head) :].rstrip().rstrip(";"))
    assert doc["format"] == EXPORT_FORMAT and doc["run_id"] == PPO.name
    index = written[1].read_text()
    assert index.startswith(f"(globalThis.{INDEX_GLOBAL} = ") and f'"file":"{PPO.name}.js"' in index


def test_the_player_set_covers_both_learners_the_three_maps_and_the_springs():
    runs = player_runs(RESULTS)
    if not runs:
        pytest.skip("the shipped results are not in this checkout")
    configs = [RunConfig.from_dict(json.loads((r / "manifest.json").read_text())["config"]) for r in runs]
    assert {c.algo for c in configs} == {"sac", "ppo"}
    assert {"gallop", "trot", "none"} <= {c.gait for c in configs}
    assert {"min", "default", "max"} <= {c.springs for c in configs}
    assert {3.0, 5.0} <= {c.target_speed for c in configs}


# -- refusals, in one line -------------------------------------------------------------------


def test_a_folder_that_is_not_a_run_is_refused_in_one_line(tmp_path, capsys):
    (tmp_path / "notes").mkdir()
    with pytest.raises(ExportRefused, match="no manifest.json; it is not a complete quadlab run"):
        export_policy(tmp_path / "notes")
    code, _, err = cli(capsys, "export-web", tmp_path / "notes", "-o", tmp_path / "out.json")
    assert_user_error(code, err, "export-web", "notes", "not a complete quadlab run")
    assert not (tmp_path / "out.json").exists()


def test_an_altered_run_is_refused_in_one_line(tmp_path, capsys):
    if not (PPO / "manifest.json").is_file():
        pytest.skip("the shipped results are not in this checkout")
    copy = tmp_path / PPO.name
    shutil.copytree(PPO, copy)
    (copy / "policy.pt").write_bytes(b"not the policy")
    code, _, err = cli(capsys, "export-web", copy, "-o", tmp_path / "out.js")
    assert_user_error(code, err, "export-web", "policy.pt", "altered")


def test_an_actor_with_a_layer_the_player_does_not_know_is_refused(monkeypatch, tmp_path, capsys):
    import torch

    with pytest.raises(ExportRefused, match=r"LayerNorm \(layer 1\); the player runs Linear, ReLU and Tanh"):
        mlp_layers([torch.nn.Linear(29, 8), torch.nn.LayerNorm(8), torch.nn.Linear(8, 6)], "a run")
    if not (PPO / "manifest.json").is_file():
        pytest.skip("the shipped results are not in this checkout")

    import quadlab.runs.results

    real = quadlab.runs.results.load_policy

    def with_an_unknown_layer(folder, algo=None):
        policy = real(folder, algo)
        net = policy.policy.mlp_extractor.policy_net
        policy.policy.mlp_extractor.policy_net = torch.nn.Sequential(net[0], torch.nn.SiLU(), *net[2:])
        return policy

    monkeypatch.setattr(quadlab.runs.results, "load_policy", with_an_unknown_layer)
    code, _, err = cli(capsys, "export-web", PPO, "-o", tmp_path / "out.json")
    assert_user_error(code, err, "export-web", PPO.name, "SiLU", "does not know")


@pytest.mark.parametrize(
    "argv, words",
    [
        (["-o", "x.json"], ["give a run folder"]),
        (["RUN", "-o", "x.txt"], ["unknown suffix '.txt'"]),
        (["RUN", "RUN", "-o", "x.json"], ["holds one run"]),
    ],
    ids=["no-run", "bad-suffix", "two-runs-one-file"],
)
def test_bad_arguments_are_refused_before_any_work(tmp_path, capsys, argv, words):
    argv = [str(PPO) if a == "RUN" else str(tmp_path / a) if a.startswith("x.") else a for a in argv]
    code, _, err = cli(capsys, "export-web", *argv)
    assert_user_error(code, err, "export-web", *words)
    assert not list(tmp_path.iterdir())


def test_write_export_refuses_other_suffixes(exports, tmp_path):
    with pytest.raises(ExportRefused, match=r"give a \.json file or a \.js file"):
        write_export(exports["ppo"], tmp_path / "policy.txt")


# -- the vendored physics (scripts/fetch_web_assets.py) ----------------------------------------


def test_mujoco_js_is_rewritten_as_a_classic_script_and_an_unexpected_shape_is_refused():
    import importlib.util

    spec = importlib.util.spec_from_file_location("fetch_web_assets", REPO / "scripts" / "fetch_web_assets.py")
    fwa = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fwa)
    module = b"var loadMujoco = (() => async function () { return import.meta.url; })();\nexport default loadMujoco;\n"
    script = fwa.classic_script(module).decode()
    assert "export default" not in script and "import.meta" not in script
    assert "globalThis.loadMujoco = loadMujoco;" in script and script.count("__quadlabScriptUrl") == 2
    pkg = next(p for p in fwa.PACKAGES if p["name"] == "mujoco-js")
    assert pkg["classic"] == "mujoco_wasm.js" and fwa.MUJOCO_PATH == f"offline/{pkg['target']}/{pkg['classic']}"
    assert not any(k.endswith("package.json") for k in pkg["keep"]), "its type: module would make Node read it as ESM"
    for bad in (module.replace(b"export default loadMujoco;", b""), module + b"import.meta.resolve('x');"):
        with pytest.raises(SystemExit, match="does not have the expected shape"):
            fwa.classic_script(bad)
