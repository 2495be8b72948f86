"""An SB3 model's weights and optimiser states as plain tensors, instead of SB3's ``model.zip``
(whose ``data`` entry is cloudpickled and runs code when loaded).

:func:`save_model_state` writes what SB3's own save puts in its ``.pth`` entries (every
network's and optimiser's ``state_dict``, and variables such as SAC's ``log_ent_coef``) with
``torch.save``; :func:`load_model_state` reads it with ``torch.load(weights_only=True)`` into a
model built afresh from the run's configuration, so the settings come from the code and the
configuration, never from the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from quadlab.util.safe_files import UnsafeFile, load_tensor_dict, load_tensors, save_tensors


def save_model_state(model: Any, path: Path) -> None:
    from stable_baselines3.common.save_util import recursive_getattr

    _, variables = model._get_torch_save_params()
    save_tensors(
        {
            "parameters": model.get_parameters(),
            "variables": {name: recursive_getattr(model, name).detach().clone() for name in variables},
        },
        path,
    )


def load_model_state(model: Any, path: Path) -> None:
    """Put the weights and optimiser states of ``path`` into ``model`` (same architecture).

    Raises :class:`~quadlab.util.safe_files.UnsafeFile` (one line) for a file that is not
    plain tensors, or whose entries or shapes are not this model's."""
    import torch
    from stable_baselines3.common.save_util import recursive_getattr

    path = Path(path)
    data = load_tensors(path)
    modules, variables = model._get_torch_save_params()
    if not isinstance(data, dict) or set(data) != {"parameters", "variables"}:
        raise UnsafeFile(f"{path.name} does not hold 'parameters' and 'variables'")
    params, tensors = data["parameters"], data["variables"]
    if not isinstance(params, dict) or set(params) != set(modules):
        got = sorted(params) if isinstance(params, dict) else type(params).__name__
        raise UnsafeFile(f"{path.name} holds the states of {got}, this model has {sorted(modules)}")
    if not isinstance(tensors, dict) or set(tensors) != set(variables):
        raise UnsafeFile(f"{path.name} holds the variables {sorted(tensors)}, this model has {sorted(variables)}")
    try:
        model.set_parameters(params, exact_match=True, device="cpu")
        for name, value in tensors.items():
            target = recursive_getattr(model, name)
            if not torch.is_tensor(value) or value.shape != target.shape:
                raise ValueError(f"variable {name} does not have shape {tuple(target.shape)}")
            target.data.copy_(value)
    except (RuntimeError, ValueError, KeyError, TypeError, IndexError) as err:
        raise UnsafeFile(f"{path.name} does not fit this model ({' '.join(str(err).split())[:200]})") from None


def load_state_dict_into(module: Any, path: Path, owner: str) -> None:
    """Load a flat ``state_dict`` file into ``module`` (every name and shape must match).

    Raises :class:`~quadlab.runs.errors.ResultMismatch` naming ``owner`` (the run)."""
    from quadlab.runs.errors import ResultMismatch

    path = Path(path)
    try:
        state = load_tensor_dict(path)
        expected = module.state_dict()
        if set(state) != set(expected):
            raise UnsafeFile(f"{path.name} holds {sorted(state)}, the policy has {sorted(expected)}")
        for name, value in state.items():
            if value.shape != expected[name].shape or value.dtype != expected[name].dtype:
                raise UnsafeFile(
                    f"{path.name}: {name} is {value.dtype} {tuple(value.shape)}, the policy needs "
                    f"{expected[name].dtype} {tuple(expected[name].shape)}"
                )
        module.load_state_dict(state, strict=True)
    except UnsafeFile as err:
        raise ResultMismatch(f"{owner}: {err}") from None


_COUNTERS = ("num_timesteps", "_n_updates", "_episode_num", "_current_progress_remaining")


def counters(model: Any) -> dict[str, Any]:
    """The scalars SB3's own save kept that the next steps read (the episode statistics only
    feed its logger, kept so that a resumed model matches a saved one)."""
    return {
        **{name: getattr(model, name) for name in _COUNTERS},
        "ep_info_buffer": list(model.ep_info_buffer or []),
        "ep_success_buffer": [bool(s) for s in model.ep_success_buffer or []],
    }


def set_counters(model: Any, values: dict[str, Any]) -> None:
    """Put back what :func:`counters` took (each scalar with the type the model has)."""
    from collections import deque

    for name in _COUNTERS:
        setattr(model, name, type(getattr(model, name))(values[name]))
    model.ep_info_buffer = deque(values["ep_info_buffer"], maxlen=model._stats_window_size)
    model.ep_success_buffer = deque(values["ep_success_buffer"], maxlen=model._stats_window_size)
