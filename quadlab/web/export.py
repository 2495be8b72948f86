"""A run's policy as one document the book's players read: body, gait map, task, actor, starts.

:func:`export_policy` reads a finished run folder (verified first, as every reader of results
does) and returns a JSON-able dict; :func:`write_export` writes it as ``.json``, or as ``.js``, a
script that registers it in ``globalThis.QUADLAB_POLICIES`` (a page opened from ``file://``
may load a script but not fetch a file). ``quadlab export-web RUN_FOLDER -o FILE`` does both;
:func:`export_runs` writes several runs and the catalogue ``index.js`` a player's policy picker
reads (:func:`write_policies` writes documents already made); :func:`player_runs` finds the runs
the book's players use (:data:`PLAYER_CONDITIONS`). :func:`export_trained` exports a policy held
in memory (a model just trained, with its configuration), with no recorded episodes.

The document (``format`` :data:`EXPORT_FORMAT`, ``version`` :data:`EXPORT_VERSION`):

================  ==================================================================================
entry             content
================  ==================================================================================
``model``         the run's body compiled as MJCF (``xml``, through :class:`mujoco.MjSpec` with the
                  run's springs, stiffness and damping scales and masses; every number written at
                  full precision, checked by compiling it again), the leg joints, gears, total mass
``control``       ``frame_skip`` physics steps of ``timestep`` per control step (``dt``), episode steps
``gait``          the gait map: ``now`` and ``delayed`` (12 x action_dim, lists) and ``delay``
``task``          ``target_speed`` and ``energy_weight`` of the reward (paper Eq. 1)
``observation``   the 29 names of :data:`~quadlab.sim.env.OBSERVATION_LAYOUT` and where each is read
                  (``["qpos", i]`` or ``["qvel", i]``)
``feet``          per foot (LF, RF, LH, RH): its touch sensor's index in ``sensordata``, its geom
``limits``        the speeds beyond which the environment calls a state diverged
``reset``         ``qpos0``, ``qvel0`` and the noise scale of the environment's reset
``starts``        per recorded final evaluation episode: its seed, the state ``env.reset(seed)``
                  gives (``qpos``, ``qvel``) and what Python recorded from it (``recorded``:
                  steps, distance, energy index, positive work, the x position every 50 steps,
                  from ``rollouts.npz``; ``null`` in an export of a model held in memory)
``policy``        the deterministic actor: ``input`` (cast to float32, after PPO's observation
                  normalisation), ``layers`` (``linear`` with float32 ``weight`` (out x in) and
                  ``bias`` as base64 little-endian, ``relu``, ``tanh``) and ``output`` (SAC:
                  SB3's rescaling of the squashed action; PPO: clipping to the action bounds)
================  ==================================================================================

A folder that is not a finished run, or whose actor has a layer the player does not run
(anything but Linear, ReLU and Tanh after a flattening of the observation), is refused with a
one-line :class:`ExportRefused` (a ``ValueError``, so the CLI reports it as one line).
"""

from __future__ import annotations

import base64
import json
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from quadlab.runs.config import RunConfig, eval_seed, make_env
from quadlab.runs.errors import ResultMismatch
from quadlab.sim.constants import FEET, JOINT_NAMES, MAX_ANGULAR_SPEED, MAX_TORSO_SPEED
from quadlab.sim.env import OBSERVATION_LAYOUT
from quadlab.sim.model import model_spec

#: The document's ``format`` entry, and the version of its layout the player reads.
EXPORT_FORMAT = "quadlab-web-policy"
EXPORT_VERSION = 1
#: The global a ``.js`` export registers itself in (by run id), and the catalogue's.
POLICIES_GLOBAL = "QUADLAB_POLICIES"
INDEX_GLOBAL = "QUADLAB_POLICY_INDEX"
#: The recorded x position is kept every this many control steps (to say where a replay parts).
TRACE_EVERY = 50

#: The conditions the book's players offer, each the seed-0 run of that setting (others at
#: their defaults): the three maps, the two speeds and the three spring conditions, for both
#: learners, and the delayed gallop where one is shipped. :func:`player_runs` finds them.
PLAYER_CONDITIONS: tuple[dict[str, Any], ...] = tuple(
    {"algo": algo, **setting}
    for algo in ("ppo", "sac")
    for setting in (
        {"gait": "gallop"},
        {"gait": "trot"},
        {"gait": "none"},
        {"gait": "gallop", "target_speed": 5.0},
        {"gait": "trot", "target_speed": 5.0},
        {"gait": "gallop", "springs": "min"},
        {"gait": "gallop", "springs": "max"},
        {"gait": "delayed-gallop"},
    )
)

__all__ = [
    "EXPORT_FORMAT",
    "EXPORT_VERSION",
    "INDEX_GLOBAL",
    "PLAYER_CONDITIONS",
    "POLICIES_GLOBAL",
    "ExportRefused",
    "export_policy",
    "export_runs",
    "export_trained",
    "mlp_layers",
    "model_xml",
    "player_runs",
    "write_export",
    "write_policies",
]


class ExportRefused(ValueError):
    """A run folder, or a policy in it, that the player cannot be given (one line)."""


# -- the body ---------------------------------------------------------------------------------

#: Elements whose orientation MuJoCo's XML writer rounds to 6 digits (it writes the quaternion it
#: computed from ``axisangle``): they are rewritten from the compiled model at full precision.
_ORIENTED = {"body": "body_quat", "geom": "geom_quat", "site": "site_quat", "camera": "cam_quat"}


def _numbers(values: Iterable[float]) -> str:
    return " ".join(repr(float(v)) for v in values)


def model_xml(spec: mujoco.MjSpec, model: mujoco.MjModel) -> str:
    """``spec`` as MJCF that compiles to ``model`` exactly (every numeric array of the model
    equal, checked here by compiling it again); raises :class:`ExportRefused` if it does not.

    MuJoCo's XML writer rounds quaternions and directions to six digits (a body's 0.0 s-old
    orientation is then off by 4e-7, enough to part two rollouts within a few seconds), so the
    orientation of every named body, geom, site and camera, and the light directions, are
    written again from the compiled model at full precision."""
    root = ET.fromstring(spec.to_xml())
    kinds = {
        "body": mujoco.mjtObj.mjOBJ_BODY,
        "geom": mujoco.mjtObj.mjOBJ_GEOM,
        "site": mujoco.mjtObj.mjOBJ_SITE,
        "camera": mujoco.mjtObj.mjOBJ_CAMERA,
        "light": mujoco.mjtObj.mjOBJ_LIGHT,
    }
    for element in root.iter():
        name = element.get("name")
        if element.tag not in kinds or name is None:
            continue
        index = mujoco.mj_name2id(model, kinds[element.tag], name)
        if element.tag == "light":
            if element.get("dir") is not None:
                element.set("dir", _numbers(model.light_dir[index]))
        elif element.get("quat") is not None:
            element.set("quat", _numbers(getattr(model, _ORIENTED[element.tag])[index]))
    text = ET.tostring(root, encoding="unicode")
    again = mujoco.MjModel.from_xml_string(text)
    differs = _model_difference(model, again)
    if differs:
        raise ExportRefused(f"the body's XML does not compile to the same model ({differs})")
    return text


def _model_difference(a: mujoco.MjModel, b: mujoco.MjModel) -> str | None:
    """The first numeric array in which two models differ, or None."""
    for name in sorted(dir(a)):
        if name.startswith("_"):
            continue
        try:
            x, y = getattr(a, name), getattr(b, name)
        except Exception:  # noqa: BLE001 - attributes that need arguments or a context
            continue
        if not isinstance(x, np.ndarray) or x.dtype.kind not in "fiub":
            continue
        if x.shape != y.shape:
            return f"{name} has shape {x.shape} and {y.shape}"
        if not np.array_equal(x, y, equal_nan=x.dtype.kind == "f"):
            where = np.flatnonzero((x != y).ravel())[0]
            return f"{name}[{where}] is {x.ravel()[where]!r} and {y.ravel()[where]!r}"
    for name in ("timestep", "gravity", "integrator", "cone", "solver", "iterations", "tolerance"):
        if not np.array_equal(getattr(a.opt, name), getattr(b.opt, name)):
            return f"option {name} differs"
    return None


# -- the actor ----------------------------------------------------------------------------------


def _float32(array: Any) -> dict[str, Any]:
    values = np.ascontiguousarray(np.asarray(array, dtype="<f4"))
    return {
        "dtype": "float32",
        "shape": list(values.shape),
        "base64": base64.b64encode(values.tobytes()).decode("ascii"),
    }


def mlp_layers(modules: Sequence[Any], owner: str) -> list[dict[str, Any]]:
    """``modules`` (torch ``Linear``, ``ReLU`` and ``Tanh`` modules, in order) as the player's
    layers; any other module is refused with a one-line :class:`ExportRefused` naming it."""
    import torch

    layers: list[dict[str, Any]] = []
    for i, module in enumerate(modules):
        if type(module) is torch.nn.Linear:
            weight = module.weight.detach().cpu()
            if weight.dtype != torch.float32:
                raise ExportRefused(f"{owner}: layer {i} holds {weight.dtype} weights; the player runs float32")
            bias = module.bias.detach().cpu() if module.bias is not None else torch.zeros(weight.shape[0])
            layers.append(
                {
                    "op": "linear",
                    "in": int(weight.shape[1]),
                    "out": int(weight.shape[0]),
                    "weight": _float32(weight.numpy()),
                    "bias": _float32(bias.numpy()),
                }
            )
        elif type(module) is torch.nn.ReLU:
            layers.append({"op": "relu"})
        elif type(module) is torch.nn.Tanh:
            layers.append({"op": "tanh"})
        else:
            raise ExportRefused(
                f"{owner}: its actor has a layer the player does not know, {type(module).__name__} "
                f"(layer {i}); the player runs Linear, ReLU and Tanh layers only"
            )
    widths = [layer for layer in layers if layer["op"] == "linear"]
    for before, after in zip(widths, widths[1:]):
        if before["out"] != after["in"]:
            raise ExportRefused(f"{owner}: a layer of {before['out']} outputs feeds one of {after['in']} inputs")
    return layers


def _flattens(extractor: Any) -> bool:
    from stable_baselines3.common.torch_layers import FlattenExtractor

    return type(extractor) is FlattenExtractor


def _actor(policy: Any, cfg: RunConfig, owner: str) -> dict[str, Any]:
    """The deterministic actor of a loaded policy (:func:`quadlab.runs.results.load_policy`)."""
    if cfg.algo == "sac":
        if getattr(policy, "use_sde", False) or not _flattens(getattr(policy, "features_extractor", None)):
            raise ExportRefused(f"{owner}: its SAC actor is not a plain MLP on the flat observation")
        layers = mlp_layers([*policy.latent_pi, policy.mu], owner)
        # SB3's deterministic SAC action: tanh of the Gaussian's mean, then rescaled to the bounds.
        layers.append({"op": "tanh"})
        space, output, normalization = policy.action_space, "unscale", None
    else:
        from quadlab.runs.ppo import _plain_gaussian

        net = policy.policy
        if not _plain_gaussian(net) or not _flattens(net.pi_features_extractor):
            raise ExportRefused(f"{owner}: its PPO policy is not a plain Gaussian MLP on the flat observation")
        layers = mlp_layers([*net.mlp_extractor.policy_net, net.action_net], owner)
        space, output = net.action_space, "clip"
        normalization = {
            "mean": [float(v) for v in policy.mean],
            "var": [float(v) for v in policy.var],
            "epsilon": float(policy.epsilon),
            "clip": float(policy.clip_obs),
        }
    linear = [layer for layer in layers if layer["op"] == "linear"]
    if not linear or linear[0]["in"] != len(OBSERVATION_LAYOUT) or linear[-1]["out"] != space.shape[0]:
        raise ExportRefused(
            f"{owner}: its actor maps {linear[0]['in'] if linear else 0} inputs to "
            f"{linear[-1]['out'] if linear else 0} actions; the body has {len(OBSERVATION_LAYOUT)} and "
            f"{space.shape[0]}"
        )
    return {
        "kind": "mlp",
        "learner": cfg.algo,
        "input": {"dtype": "float32", "normalization": normalization},
        "layers": layers,
        "output": {"op": output, "low": [float(v) for v in space.low], "high": [float(v) for v in space.high]},
        "parameters": int(sum(layer["out"] * (layer["in"] + 1) for layer in linear)),
    }


# -- the run ------------------------------------------------------------------------------------


def _label(cfg: RunConfig) -> str:
    gait = {"none": "no map", "delayed-gallop": f"delayed gallop ({cfg.gait_delay or 15} steps)"}.get(
        cfg.gait, f"{cfg.gait} map"
    )
    parts = [cfg.algo.upper(), gait, f"{cfg.target_speed:g} m/s", f"{cfg.springs} springs"]
    if cfg.stiffness_scale != 1 or cfg.damping_scale != 1:
        parts.append(f"stiffness x{cfg.stiffness_scale:g}, damping x{cfg.damping_scale:g}")
    if cfg.body_masses:
        parts.append("masses " + ", ".join(f"{k} {v:g} kg" for k, v in cfg.body_masses))
    if cfg.energy_weight != RunConfig().energy_weight:
        parts.append(f"energy weight {cfg.energy_weight:g}")
    return ", ".join(parts)


def _recorded(folder: Path, cfg: RunConfig) -> list[dict[str, Any]]:
    """What Python recorded of the final evaluation episodes (``rollouts.npz``): the steps, the
    distance (from the float32 velocities, to about 1e-5 m), the x position every
    :data:`TRACE_EVERY` steps, and the energy index and positive work (from the int8 controls
    and float16 joint power it stores, to about 0.1 %)."""
    from quadlab.measure.metrics import energy_index, positive_work
    from quadlab.measure.rollout import load_rollouts

    try:
        rollouts = load_rollouts(folder / "rollouts.npz")
    except ValueError as err:
        raise ExportRefused(f"{folder.name}: {err}") from None
    if len(rollouts) != cfg.eval_episodes:
        raise ExportRefused(
            f"{folder.name}: rollouts.npz holds {len(rollouts)} episodes, its configuration evaluates "
            f"{cfg.eval_episodes}"
        )
    out = []
    for rollout in rollouts:
        x = rollout.x_position
        out.append(
            {
                "steps": int(rollout.steps),
                "unstable": bool(rollout.unstable),
                "distance": float(np.sum(rollout.velocity) * rollout.dt),
                "energy_index": energy_index(rollout),
                "positive_work": positive_work(rollout),
                "trace_every": TRACE_EVERY,
                "x_trace": [float(v) for v in x[TRACE_EVERY - 1 :: TRACE_EVERY]],
            }
        )
    return out


def export_policy(folder: str | Path) -> dict[str, Any]:
    """Everything a player needs to run the final policy of the run in ``folder`` (see the
    module's table). Raises :class:`ExportRefused` (one line) for a folder that is not a
    finished run, or a policy whose layers the player does not know."""
    from quadlab.runs.results import load_policy, verify_run

    folder = Path(folder)
    if not folder.is_dir():
        raise ExportRefused(f"{folder} is not a folder; give a run folder (results/<run_id>)")
    try:
        manifest = verify_run(folder)
        cfg = RunConfig.from_dict(manifest["config"])
        policy = load_policy(folder)
    except ResultMismatch as err:
        raise ExportRefused(str(err)) from None
    return _document(policy, cfg, folder.name, _recorded(folder, cfg))


def export_trained(policy: Any, cfg: RunConfig) -> dict[str, Any]:
    """The export of a policy held in memory, trained for ``cfg``: an SB3 ``SAC`` or ``PPO``
    model, SAC's actor or PPO's :class:`~quadlab.runs.ppo.NormalizedPolicy` (what
    :func:`~quadlab.runs.results.load_policy` returns). Its starting states are the
    environment's resets for the evaluation seeds, with nothing recorded from them."""
    if not isinstance(cfg, RunConfig):
        raise ExportRefused(f"the configuration must be a RunConfig, got {type(cfg).__name__}")
    if cfg.algo == "sac":
        policy = getattr(policy, "actor", policy)  # the model's actor
        if not hasattr(policy, "latent_pi"):
            raise ExportRefused(f"{type(policy).__name__} is not a SAC model or actor (its configuration says sac)")
    else:
        from quadlab.runs.ppo import NormalizedPolicy, current_policy

        if not isinstance(policy, NormalizedPolicy):
            if not hasattr(policy, "get_env"):
                raise ExportRefused(f"{type(policy).__name__} is not a PPO model (its configuration says ppo)")
            policy = current_policy(policy)
    return _document(policy, cfg, cfg.run_id, [None] * cfg.eval_episodes)


def _document(policy: Any, cfg: RunConfig, owner: str, recorded: Sequence[dict[str, Any] | None]) -> dict[str, Any]:
    actor = _actor(policy, cfg, owner)

    env = make_env(cfg)
    model = env.model
    spec = model_spec(
        springs=cfg.springs,
        stiffness_scale=cfg.stiffness_scale,
        damping_scale=cfg.damping_scale,
        body_masses=dict(cfg.body_masses) or None,
    )
    xml = model_xml(spec, model)

    source: list[tuple[str, int]] = []
    for name in OBSERVATION_LAYOUT:
        joint = model.joint(name.removesuffix("_vel"))
        source.append(("qvel", int(joint.dofadr[0])) if name.endswith("_vel") else ("qpos", int(joint.qposadr[0])))
    feet = []
    for foot in FEET:
        sensor = model.sensor(f"{foot.lower()}_touch")
        feet.append({"name": foot, "sensor_adr": int(sensor.adr[0]), "geom": f"{foot.lower()}_foot"})

    starts = []
    for k, episode in enumerate(recorded):
        seed = eval_seed(cfg.seed, k)
        obs, _ = env.reset(seed=seed)
        state = np.concatenate([env.data.qpos, env.data.qvel])
        picked = np.array([state[i if kind == "qpos" else model.nq + i] for kind, i in source])
        if not np.array_equal(picked, obs):  # the layout's sources read what the environment observes
            raise ExportRefused(f"{owner}: the observation layout does not read the environment's observation")
        starts.append(
            {
                "seed": seed,
                "qpos": [float(v) for v in env.data.qpos],
                "qvel": [float(v) for v in env.data.qvel],
                "recorded": episode,
            }
        )

    gait = env.gait
    return {
        "format": EXPORT_FORMAT,
        "version": EXPORT_VERSION,
        "run_id": cfg.run_id,
        "label": _label(cfg),
        "learner": cfg.algo,
        "condition": cfg.condition,
        "config": {
            key: cfg.to_dict()[key]
            for key in (
                "algo",
                "gait",
                "gait_delay",
                "target_speed",
                "springs",
                "stiffness_scale",
                "damping_scale",
                "body_masses",
                "energy_weight",
                "seed",
            )
        },
        "model": {
            "xml": xml,
            "timestep": float(model.opt.timestep),
            "nq": int(model.nq),
            "nv": int(model.nv),
            "nu": int(model.nu),
            "torso": "torso",
            "root_x": "rootx",
            "leg_joints": list(JOINT_NAMES),
            "gear": [float(v) for v in env.gear],
            "mass": float(env.mass),
            "gravity": float(-model.opt.gravity[2]),
        },
        "control": {"frame_skip": int(env.frame_skip), "dt": float(env.dt), "episode_steps": int(env.episode_steps)},
        "gait": {
            "name": gait.name,
            "action_dim": int(gait.action_dim),
            "now": np.asarray(gait.now).tolist(),
            "delayed": None if gait.delayed is None else np.asarray(gait.delayed).tolist(),
            "delay": int(gait.delay),
        },
        "task": {"target_speed": float(env.target_speed), "energy_weight": float(env.energy_weight)},
        "observation": {"layout": list(OBSERVATION_LAYOUT), "source": [list(pair) for pair in source]},
        "feet": feet,
        "limits": {"max_torso_speed": MAX_TORSO_SPEED, "max_angular_speed": MAX_ANGULAR_SPEED},
        "reset": {
            "noise_scale": float(env.reset_noise_scale),
            "qpos0": [float(v) for v in env.init_qpos],
            "qvel0": [float(v) for v in env.init_qvel],
        },
        "starts": starts,
        "policy": actor,
    }


# -- files --------------------------------------------------------------------------------------


def _script(global_name: str, key: str, value: Any) -> str:
    """A classic script that registers ``value`` under ``key`` in ``globalThis[global_name]``."""
    body = json.dumps(value, separators=(",", ":"), allow_nan=False)
    return f"(globalThis.{global_name} = globalThis.{global_name} || {{}})[{json.dumps(key)}] = {body};\n"


def write_export(document: Mapping[str, Any], path: str | Path) -> Path:
    """Write an export as ``.json`` (the document) or ``.js`` (a script registering it in
    ``globalThis.QUADLAB_POLICIES`` under its run id); any other suffix is refused."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".json":
        text = json.dumps(document, separators=(",", ":"), allow_nan=False) + "\n"
    elif suffix == ".js":
        text = _script(POLICIES_GLOBAL, str(document["run_id"]), document)
    else:
        raise ExportRefused(
            f"{path}: {f'unknown suffix {suffix!r}' if suffix else 'no suffix'}; "
            "give a .json file or a .js file (a script a page opened from file:// can load)"
        )
    if path.is_dir():
        raise ExportRefused(f"{path} is a folder; give a .json or .js file name")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path


def _entry(document: Mapping[str, Any], file: str, size: int) -> dict[str, Any]:
    config = document["config"]
    return {
        "id": document["run_id"],
        "file": file,
        "label": document["label"],
        "learner": document["learner"],
        "gait": config["gait"],
        "target_speed": config["target_speed"],
        "springs": config["springs"],
        "bytes": size,
    }


def write_policies(documents: Iterable[Mapping[str, Any]], out_dir: str | Path) -> list[Path]:
    """Write each export into ``out_dir/<run_id>.js`` and the catalogue ``out_dir/index.js``
    (id, file, label, learner, gait, speed, springs and size of each, in the order given), which
    a player's policy picker reads before any policy is loaded. Returns the files written."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ExportRefused(f"{out} is a file; give a folder for the exported policies")
    written, entries = [], []
    for document in documents:
        path = write_export(document, out / f"{document['run_id']}.js")
        written.append(path)
        entries.append(_entry(document, path.name, path.stat().st_size))
    index = out / "index.js"
    lines = [_script(INDEX_GLOBAL, entry["id"], entry) for entry in entries]
    out.mkdir(parents=True, exist_ok=True)
    index.write_text("".join(lines), encoding="utf-8")
    return [*written, index]


def export_runs(folders: Iterable[str | Path], out_dir: str | Path) -> list[Path]:
    """Export each run in ``folders`` (:func:`export_policy`) into ``out_dir`` with its
    catalogue (:func:`write_policies`). Returns the files written."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ExportRefused(f"{out} is a file; give a folder for the exported policies")
    return write_policies((export_policy(folder) for folder in folders), out)


def player_runs(results_dir: str | Path, conditions: Iterable[Mapping[str, Any]] = PLAYER_CONDITIONS) -> list[Path]:
    """The run folders in ``results_dir`` of the seed-0 runs of ``conditions`` (settings of a
    :class:`~quadlab.runs.config.RunConfig`, the rest at their defaults), in that order; the
    conditions with no finished run there are left out."""
    found = []
    for setting in conditions:
        folder = Path(results_dir) / RunConfig(**{"seed": 0, **setting}).run_id
        if (folder / "manifest.json").is_file():
            found.append(folder)
    return found
