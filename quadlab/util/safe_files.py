"""Files read back as data, never as code.

A pickle (``torch.load(weights_only=False)``, ``np.load(allow_pickle=True)``, SB3's ``.zip``
and ``VecNormalize.load``) runs whatever its author put in it, so no file the library reads is
one: tensors are written with ``torch.save`` and read with ``torch.load(weights_only=True)``
(PyTorch's restricted reader: tensors, dicts, lists, numbers and strings; it refuses any other
Python object without building it), arrays with ``np.load(allow_pickle=False)``, the rest is
JSON or CSV. The readers here turn every refusal into a one-line :class:`UnsafeFile`.
"""

from __future__ import annotations

import io
import json
import pickle
import re
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from quadlab.util.io import atomic_write_bytes


class UnsafeFile(ValueError):
    """A file that does not read as plain data (tensors, arrays, JSON): refused unread."""


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _torch_reason(err: BaseException) -> str:
    """The useful part of torch's long weights-only refusal (the object it would not build)."""
    text = str(err)
    found = re.search(r"GLOBAL ([\w.]+)", text)  # torch words it differently for zip files and bare pickles
    if found:
        return f"it names the Python object {found.group(1)}"
    found = re.search(r"Unsupported operand \d+", text)
    if found:
        return f"it holds a pickle instruction a tensor file does not ({found.group(0)})"
    if "central directory" in text or "zip archive" in text:
        return "it is not a complete torch file"
    return _one_line(text)[:160]


def save_tensors(obj: Any, path: str | Path) -> None:
    """Write tensors (nested in dicts, lists, numbers, strings) with ``torch.save``, atomically."""
    import torch

    buf = io.BytesIO()
    torch.save(obj, buf)
    atomic_write_bytes(Path(path), buf.getvalue())


def load_tensors(path: str | Path) -> Any:
    """Read a file written by :func:`save_tensors` with ``torch.load(weights_only=True)``.

    Raises :class:`UnsafeFile` (one line) for anything else: a pickle of other objects, a
    truncated or foreign file."""
    import torch

    path = Path(path)
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, KeyError, zipfile.BadZipFile) as err:
        raise UnsafeFile(
            f"{path.name} is not a plain tensor file ({_torch_reason(err)}); refused without loading it"
        ) from None


def load_tensor_dict(path: str | Path) -> dict[str, Any]:
    """:func:`load_tensors` of a file that must hold a flat ``{name: tensor}`` (a state dict)."""
    import torch

    data = load_tensors(path)
    if not isinstance(data, dict) or not all(isinstance(k, str) and torch.is_tensor(v) for k, v in data.items()):
        raise UnsafeFile(f"{Path(path).name} holds a {type(data).__name__}, not a flat mapping of names to tensors")
    return data


def load_npz(path: str | Path) -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` file, read with ``allow_pickle=False`` (object arrays refused).

    Raises :class:`UnsafeFile` (one line) for a file that is not such an archive."""
    path = Path(path)
    try:
        z = np.load(path, allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise ValueError("it holds one array, not an archive of named arrays")
        with z:
            arrays = {name: z[name] for name in z.files}
        if not all(isinstance(a, np.ndarray) for a in arrays.values()):  # members that are not .npy: raw bytes
            raise ValueError("it holds members that are not arrays")
        return arrays
    except ValueError as err:  # object arrays, pickled data, a single .npy
        raise UnsafeFile(f"{path.name} is not plain arrays ({_one_line(err)}); refused without loading it") from None
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as err:
        raise UnsafeFile(f"{path.name} does not read as an .npz archive ({_one_line(err)})") from None


def read_json(path: str | Path) -> Any:
    """A JSON file's content; :class:`UnsafeFile` (one line) if it does not read as JSON."""
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise UnsafeFile(f"{path.name} cannot be read ({err.strerror or type(err).__name__})") from None
    except ValueError as err:  # not JSON, or bytes that are not text
        raise UnsafeFile(f"{path.name} is not valid JSON ({_one_line(err)})") from None
