"""Convert result folders of format 1 (SB3 pickles) to format 2 (data only), in place.

Format 1 kept the final policy as SB3's ``policy.save`` file (a pickle of the network's
constructor arguments beside its weights) and, for PPO, ``vecnormalize.pkl`` (SB3's pickled
``VecNormalize``): loading either runs whatever code the file holds. Format 2 keeps the
weights only (``policy.pt``: a ``state_dict``, read with ``torch.load(weights_only=True)``) and
the normalisation in ``normalization.npz``, which PPO folders already hold.

For each run folder (format 1) this script, without unpickling anything:

1. checks every file against the manifest's checksums (an altered folder is left alone);
2. reads the old ``policy.pt`` with ``torch.load(weights_only=True)`` in which each Python
   object the file names (spaces, layer classes, generators) stands for an inert placeholder,
   so nothing of it is built or run; a file that names any other object is refused;
3. checks that the recorded architecture (layer sizes, activation, settings) is the one the
   run's configuration builds now, and that the weights load into it, name by name;
4. PPO: reads ``vecnormalize.pkl`` with an unpickler that builds only numpy arrays and
   placeholders, and checks that its observation statistics are ``normalization.npz``'s, bit
   for bit (its reward statistics serve training only; they are not kept);
5. writes the weights to ``policy.new.pt``, then the format-2 manifest (new checksums; the old
   ones under ``migrated``), then renames ``policy.new.pt`` to ``policy.pt`` and removes
   ``vecnormalize.pkl``. Every write is to a temporary name, then renamed; a run stopped
   between two steps is finished by the next call, and a migrated run is left as it is;
6. loads the new folder with quadlab (``verify_run``, ``load_policy``) and compares the
   weights with the old ones, bit for bit; with ``--replay``, also re-runs the final
   evaluation episodes and reports how close they come to ``rollouts.npz`` and the
   manifest's ``final_evaluation`` (a report: see :func:`replay_check`).

Usage: python scripts/migrate_results.py [RESULTS_DIR | RUN_FOLDER ...] [--replay]
(default: the repository's results/). One line per run; exit status 1 if any run failed.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import pickle
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

# The shipped runs trained and evaluated with one thread (their manifests' torch_threads).
torch.set_num_threads(1)

from quadlab.runs.config import RunConfig  # noqa: E402
from quadlab.runs.errors import ResultMismatch  # noqa: E402
from quadlab.runs.learners import learner  # noqa: E402
from quadlab.runs.results import FORMAT, run_files, verify_run  # noqa: E402
from quadlab.util.io import atomic_write_json, sha256  # noqa: E402
from quadlab.util.safe_files import load_npz, save_tensors  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
NEW_POLICY = "policy.new.pt"
OLD_FILES = ("vecnormalize.pkl",)


class MigrationError(ValueError):
    """A run folder that this script will not convert (one-line reason)."""


# -- reading the old files without running them ------------------------------------------


class _Inert:
    """Stands for a Python object an old file names: built from nothing, does nothing."""

    qualname = "?"

    def __new__(cls, *args: Any, **kwargs: Any) -> _Inert:
        return object.__new__(cls)

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        pass

    def __setstate__(self, state: Any) -> None:
        self.__dict__["state"] = state


def _inert_class(name: str) -> type:
    return type(name.rsplit(".", 1)[-1], (_Inert,), {"qualname": name})


def _inert_function(*args: Any, **kwargs: Any) -> _Inert:
    return _Inert()


#: What an SB3 ``policy.save`` file of a SAC actor or a PPO ActorCriticPolicy names, besides
#: tensors: each is read as a placeholder. Anything else is refused.
POLICY_GLOBALS = {
    "builtins.getattr",
    "gymnasium.spaces.box.Box",
    "numpy._core.multiarray._reconstruct",
    "numpy.core.multiarray._reconstruct",
    "numpy.dtype",
    "numpy.ndarray",
    "numpy.random._pcg64.PCG64",
    "numpy.random._pickle.__bit_generator_ctor",
    "numpy.random._pickle.__generator_ctor",
    "numpy.random.bit_generator.SeedSequence",
    "numpy.random.bit_generator.__pyx_unpickle_SeedSequence",
    "stable_baselines3.common.policies.BasePolicy",
    "stable_baselines3.common.torch_layers.FlattenExtractor",
    "torch.nn.modules.activation.ReLU",
    "torch.nn.modules.activation.Tanh",
    "torch.nn.modules.flatten.Flatten",
    "torch.optim.adam.Adam",
}


def read_old_policy(path: Path) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """The weights and the recorded constructor arguments of an SB3 ``policy.save`` file,
    read with ``torch.load(weights_only=True)``; the objects it names are placeholders."""
    from torch.serialization import get_unsafe_globals_in_checkpoint

    try:
        names = get_unsafe_globals_in_checkpoint(str(path))
    except Exception as err:  # noqa: BLE001 - any damage to the file: one line
        raise MigrationError(
            f"{path.name} does not read as a torch file ({' '.join(str(err).split())[:120]})"
        ) from None
    foreign = sorted(set(names) - POLICY_GLOBALS)
    if foreign:
        raise MigrationError(f"{path.name} names objects an SB3 policy file does not: {foreign[:5]}; refused")
    # Functions (lower-case or private names) and classes alike become placeholders; the
    # placeholders' own class is allowed too, so that what a function returns can be filled in.
    stand_ins: list[Any] = [(_Inert, "migrate_results._Inert")]
    for n in names:
        last = n.rsplit(".", 1)[-1]
        stand_ins.append((_inert_function if last[:1].islower() or last.startswith("_") else _inert_class(n), n))
    try:
        with torch.serialization.safe_globals(stand_ins):
            saved = torch.load(path, map_location="cpu", weights_only=True)
    except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, TypeError) as err:
        raise MigrationError(f"{path.name} does not read ({' '.join(str(err).split())[:160]})") from None
    if not isinstance(saved, dict) or set(saved) != {"state_dict", "data"}:
        raise MigrationError(f"{path.name} is not an SB3 policy file (no state_dict and data)")
    state = saved["state_dict"]
    if not all(isinstance(k, str) and torch.is_tensor(v) for k, v in state.items()):
        raise MigrationError(f"{path.name}: its state_dict holds something other than tensors")
    return dict(state), saved["data"]


class _Record:
    """Stands for an object of ``vecnormalize.pkl`` (VecNormalize, RunningMeanStd, Box, ...):
    it keeps its state as plain attributes and runs nothing."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        pass

    def __setstate__(self, state: Any) -> None:
        if isinstance(state, dict):
            self.__dict__.update(state)


def _record(*args: Any, **kwargs: Any) -> _Record:
    return _Record()


#: Real numpy constructors (arrays and scalars: what np.save itself pickles).
_NUMPY = {
    ("numpy._core.multiarray", "_reconstruct"): np._core.multiarray._reconstruct,  # type: ignore[attr-defined]
    ("numpy.core.multiarray", "_reconstruct"): np._core.multiarray._reconstruct,  # type: ignore[attr-defined]
    ("numpy._core.multiarray", "scalar"): np._core.multiarray.scalar,  # type: ignore[attr-defined]
    ("numpy.core.multiarray", "scalar"): np._core.multiarray.scalar,  # type: ignore[attr-defined]
    ("numpy", "ndarray"): np.ndarray,
    ("numpy", "dtype"): np.dtype,
}
#: The rest of an SB3 ``VecNormalize.save`` pickle, read as records.
_RECORDS = {
    ("stable_baselines3.common.vec_env.vec_normalize", "VecNormalize"),
    ("stable_baselines3.common.running_mean_std", "RunningMeanStd"),
    ("gymnasium.spaces.box", "Box"),
    ("numpy.random._pcg64", "PCG64"),
    ("numpy.random.bit_generator", "SeedSequence"),
}
_RECORD_FUNCTIONS = {
    ("numpy.random._pickle", "__generator_ctor"),
    ("numpy.random._pickle", "__bit_generator_ctor"),
    ("numpy.random.bit_generator", "__pyx_unpickle_SeedSequence"),
}


class _VecNormalizeUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _NUMPY:
            return _NUMPY[(module, name)]
        if (module, name) in _RECORDS:
            return _Record
        if (module, name) in _RECORD_FUNCTIONS:
            return _record
        raise pickle.UnpicklingError(f"it names {module}.{name}, which a VecNormalize file does not")


def read_old_vecnormalize(path: Path) -> Any:
    """SB3's pickled ``VecNormalize`` as records (arrays real, everything else inert)."""
    try:
        rec = _VecNormalizeUnpickler(io.BytesIO(path.read_bytes())).load()
    except (pickle.UnpicklingError, EOFError, ValueError, TypeError, AttributeError, IndexError) as err:
        raise MigrationError(f"{path.name} does not read as a VecNormalize file ({err}); refused") from None
    if not isinstance(rec, _Record) or not isinstance(getattr(rec, "obs_rms", None), _Record):
        raise MigrationError(f"{path.name} holds no VecNormalize with observation statistics")
    return rec


# -- checks -------------------------------------------------------------------------------


def _qualname(value: Any) -> str | None:
    if isinstance(value, type) and issubclass(value, _Inert):
        return value.qualname
    if isinstance(value, type):
        return f"{value.__module__}.{value.__qualname__}"
    return None


def check_architecture(folder: Path, cfg: RunConfig, data: dict[str, Any], state: dict[str, torch.Tensor]):
    """The policy the configuration builds now, after checking that the old file recorded the
    same constructor arguments and that its weights fit it name by name, shape by shape."""
    policy = learner(cfg.algo).build_policy(cfg)
    built = policy._get_constructor_parameters()
    for key, value in built.items():
        if key not in data:
            raise MigrationError(f"{folder.name}: the old policy file records no {key!r}")
        old = data[key]
        if _qualname(value) is not None:  # a class: compare names (the file's is a placeholder)
            if _qualname(old) != _qualname(value):
                raise MigrationError(
                    f"{folder.name}: the old policy has {key} {_qualname(old)}, now {_qualname(value)}"
                )
        elif isinstance(value, bool | int | float | str | list | dict | tuple | type(None)):
            if old != value:
                raise MigrationError(
                    f"{folder.name}: the old policy has {key}={old!r}, the configuration builds {value!r}"
                )
        # spaces, schedules and extractors are instances: their shapes show in the weights below
    expected = policy.state_dict()
    if set(state) != set(expected):
        raise MigrationError(f"{folder.name}: the old weights are {sorted(state)}, the policy has {sorted(expected)}")
    for name, tensor in state.items():
        if tensor.shape != expected[name].shape or tensor.dtype != expected[name].dtype:
            raise MigrationError(f"{folder.name}: old weight {name} is {tensor.dtype} {tuple(tensor.shape)}")
    return policy


def check_vecnormalize(folder: Path) -> None:
    """``vecnormalize.pkl``'s observation statistics equal ``normalization.npz``'s, bit for bit."""
    rec = read_old_vecnormalize(folder / "vecnormalize.pkl")
    z = load_npz(folder / "normalization.npz")
    pairs = {
        "mean": rec.obs_rms.mean,
        "var": rec.obs_rms.var,
        "count": rec.obs_rms.count,
        "clip_obs": rec.clip_obs,
        "epsilon": rec.epsilon,
    }
    for key, old in pairs.items():
        a, b = np.asarray(old, dtype=np.float64), np.asarray(z[key], dtype=np.float64)
        if a.shape != b.shape or not np.array_equal(a, b):
            raise MigrationError(f"{folder.name}: vecnormalize.pkl's {key} is not normalization.npz's")
    if not getattr(rec, "norm_obs", True):
        raise MigrationError(f"{folder.name}: vecnormalize.pkl did not normalise observations")


def replay_check(folder: Path, manifest: dict[str, Any]) -> str:
    """Re-run the final evaluation episodes with the migrated policy and say how close they
    come to the stored rollouts and the manifest's final evaluation.

    A report, not a check: the episodes are chaotic, and a machine whose floating point
    differs from the training machine's in the last bit (another CPU's MuJoCo kernels) drifts
    from the recorded numbers with the old loader as with the new one. What the migration
    must keep, the weights and the architecture, is checked exactly before this."""
    import pandas as pd

    from quadlab.measure.metrics import rollout_metrics
    from quadlab.measure.rollout import load_rollouts
    from quadlab.runs.config import make_env
    from quadlab.runs.results import load_policy
    from quadlab.runs.training import evaluate_policy_rows

    cfg = RunConfig.from_dict(manifest["config"])
    _, replayed = evaluate_policy_rows(load_policy(folder), make_env(cfg), cfg, 0, 0.0, return_rollouts=True)
    stored = load_rollouts(folder / "rollouts.npz")
    if len(stored) != len(replayed) or any(a.steps != b.steps for a, b in zip(replayed, stored)):
        return "replay: episodes of other lengths than stored"
    drift = max(abs(rollout_metrics(a)["distance"] - rollout_metrics(b)["distance"]) for a, b in zip(replayed, stored))
    mean = pd.DataFrame([rollout_metrics(r) for r in replayed]).mean().to_dict()
    final = manifest["final_evaluation"]
    same = drift <= 1e-3 and all(
        np.isclose(mean[k], final[k], rtol=1e-6) for k in ("distance", "abs_work", "energy_per_metre", "return")
    )
    if same:
        return f"replay reproduces the recorded evaluation (distance {mean['distance']:.3f} m)"
    return f"replay drifts from the recorded episodes by up to {drift:.4f} m (this machine's floating point)"


# -- one run ------------------------------------------------------------------------------


def _finish(folder: Path, manifest: dict[str, Any]) -> list[str]:
    """The last steps of a run whose manifest is format 2 already: put the new policy in place
    (if a stop left it under its temporary name) and remove the old files. Idempotent."""
    done = []
    new = folder / NEW_POLICY
    if new.exists():
        if sha256(new) == manifest["files"].get("policy.pt"):
            os.replace(new, folder / "policy.pt")
            done.append("policy.pt put in place")
        else:
            new.unlink()
    for name in OLD_FILES:
        if (folder / name).exists():
            (folder / name).unlink()
            done.append(f"{name} removed")
    return done


def migrate_run(folder: Path, replay: bool = False) -> str:
    """Migrate one run folder (see the module docstring); returns its one-line report."""
    folder = Path(folder)
    path = folder / "manifest.json"
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise MigrationError(f"{folder.name}: manifest.json does not read ({err})") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("files"), dict):
        raise MigrationError(f"{folder.name}: manifest.json is not a quadlab manifest")
    if manifest.get("format") == FORMAT:
        steps = _finish(folder, manifest)
        verify_run(folder)
        line = f"{folder.name}: format {FORMAT} already" + (f" ({', '.join(steps)})" if steps else "")
        return line + (f"; {replay_check(folder, manifest)}" if replay else "")
    if manifest.get("format") != 1:
        raise MigrationError(f"{folder.name}: format {manifest.get('format')!r}; this script converts format 1")
    (folder / NEW_POLICY).unlink(missing_ok=True)  # from a stop before the manifest was written
    for name, digest in manifest["files"].items():
        if not (folder / name).is_file() or sha256(folder / name) != digest:
            raise MigrationError(f"{folder.name}: {name} does not match its checksum; the folder is left as it is")
    cfg = RunConfig.from_dict(manifest["config"])
    if cfg.run_id != folder.name:
        raise MigrationError(f"{folder.name}: its configuration gives run id {cfg.run_id}")
    state, data = read_old_policy(folder / "policy.pt")
    check_architecture(folder, cfg, data, state)
    if cfg.algo == "ppo":
        check_vecnormalize(folder)
    sizes = {"policy.pt": (folder / "policy.pt").stat().st_size}
    save_tensors({k: v.clone() for k, v in state.items()}, folder / NEW_POLICY)
    old_files = {name: manifest["files"][name] for name in ("policy.pt", *OLD_FILES) if name in manifest["files"]}
    files = {name: manifest["files"][name] for name in run_files(cfg.algo) if name != "policy.pt"}
    files["policy.pt"] = sha256(folder / NEW_POLICY)
    manifest = {
        **manifest,
        "format": FORMAT,
        "policy": learner(cfg.algo).policy_spec(cfg),
        "files": dict(sorted(files.items())),
        "migrated": {
            "from_format": 1,
            "by": "scripts/migrate_results.py",
            "old_sha256": old_files,
        },
    }
    atomic_write_json(path, manifest)
    _finish(folder, manifest)
    verify_run(folder)
    loaded = learner(cfg.algo).load_policy(folder, cfg)
    loaded_state = getattr(loaded, "policy", loaded).state_dict()
    if set(loaded_state) != set(state) or not all(torch.equal(loaded_state[k], state[k]) for k in state):
        raise MigrationError(f"{folder.name}: the migrated policy's weights are not the old ones")
    line = f"{folder.name}: migrated (policy.pt {sizes['policy.pt']} -> {(folder / 'policy.pt').stat().st_size} bytes"
    line += ", vecnormalize.pkl removed)" if old_files.keys() - {"policy.pt"} else ")"
    if replay:
        line += "; " + replay_check(folder, manifest)
    return line


def run_folders(paths: list[Path]) -> list[Path]:
    """Run folders: each path given that has a manifest, or the run folders inside it."""
    out: list[Path] = []
    for p in paths:
        if (p / "manifest.json").is_file():
            out.append(p)
        elif p.is_dir():
            out.extend(sorted(q for q in p.iterdir() if q.is_dir() and not q.name.startswith(".")))
        else:
            raise MigrationError(f"{p} is not a results folder or a run folder")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="*", type=Path, default=[ROOT / "results"])
    parser.add_argument(
        "--replay", action="store_true", help="also re-run the final evaluations and report how close they come"
    )
    args = parser.parse_args(argv)
    failed = 0
    try:
        folders = run_folders(args.paths)
    except MigrationError as err:
        print(f"migrate_results: error: {err}", file=sys.stderr)
        return 2
    for folder in folders:
        try:
            print(migrate_run(folder, replay=args.replay), flush=True)
        except (MigrationError, ResultMismatch) as err:
            failed += 1
            print(f"FAILED {' '.join(str(err).split())}", flush=True)
    print(f"{len(folders)} run folders, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
