"""Small helpers shared by the test modules (imported as ``from helpers import ...``)."""

from __future__ import annotations

import sys
from pathlib import Path


def sweep_command(grid: Path, results: Path, cache: Path, *options: str) -> list[str]:
    """The ``quadlab sweep`` command line of a test: a grid file into its own folders."""
    return [
        sys.executable,
        "-m",
        "quadlab.cli",
        "sweep",
        str(grid),
        "--results",
        str(results),
        "--cache",
        str(cache),
        *options,
    ]


def kill_when(cmd: list[str], ready, env: dict[str, str], cwd: Path, timeout: float = 240.0) -> bool:
    """Start ``cmd`` in a process group of its own, SIGKILL the whole group as soon as
    ``ready()`` is true (or after ``timeout`` seconds), and say whether it became true."""
    import os
    import signal
    import subprocess
    import time

    proc = subprocess.Popen(
        cmd, cwd=cwd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env
    )
    deadline = time.time() + timeout
    try:
        while time.time() < deadline:
            if ready():
                return True
            time.sleep(0.1)
        return False
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def cli(capsys, *argv):
    """Run the ``quadlab`` command in-process: its exit code, standard output and error."""
    from quadlab.cli import main

    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_user_error(code, err, command, *words):
    """Exit 2 and exactly one line, ``quadlab <command>: error: ...``, naming ``words``."""
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith(f"quadlab {command}: error: "), err
    for word in words:
        assert str(word) in lines[0], (word, lines[0])
    return lines[0]
