"""Crash-safe file writing: write to a temporary name in the same folder, then rename.

A rename within one file system is atomic, so a reader (or a resumed sweep) sees either the
old file or the complete new one, never half of it. Where two processes may write the same
thing, :func:`exclusive_lock` lets one of them at a time; :func:`writable_folder` checks a
folder before a long job relies on it.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import socket
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp makes the file private (0600); give it the mode an ordinary write would.
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)  # the only way to read it is to set it; put it straight back
    os.umask(mask)
    return mask


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def writable_folder(path: str | Path, what: str) -> Path:
    """Create folder ``path`` if needed and prove that files can be made in it (a probe file,
    written and removed), so that a long job finds out before it starts, not when it saves.

    Raises a one-line ``ValueError`` naming ``what`` and the folder.
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-probe-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        reason = "it is a file" if os.path.isfile(path) else (err.strerror or type(err).__name__)
        raise ValueError(f"{what} folder {path} is not writable ({reason})") from None
    return path


class LockHeld(RuntimeError):
    """Another process holds the lock asked for."""


@contextmanager
def exclusive_lock(path: str | Path) -> Iterator[Path]:
    """Hold an exclusive lock on the file ``path`` (made if missing), or raise
    :class:`LockHeld` at once if another process holds it.

    The lock is the kernel's ``flock`` on the file, so it ends with its process however that
    ends: a killed holder leaves at most a file, which the next caller takes over. The file is
    removed on release, so a folder holds lock files only while they are held (or their holder
    was killed). Holders write ``pid <pid> on <host>`` into it for the message of the one refused.
    POSIX only (``fcntl``).
    """
    import fcntl

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(fd)
            if err.errno not in (errno.EAGAIN, errno.EACCES):
                raise
            try:
                holder = path.read_text().strip() or "a process that did not say"
            except OSError:
                holder = "a process that did not say"
            raise LockHeld(f"{path} is held by {holder}") from None
        # A holder that was releasing may have removed the file after we opened it: then this
        # lock is on a file nobody else can find, and we start again.
        try:
            if os.path.samestat(os.fstat(fd), os.stat(path)):
                break
        except FileNotFoundError:
            pass
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode())
        yield path
    finally:
        # Removed while still held, so that a process that opened it meanwhile starts again.
        with suppress(OSError):
            path.unlink()
        os.close(fd)
