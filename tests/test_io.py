"""Crash-safe writes: the file appears complete or not at all, with an ordinary file mode."""

import os
import stat

import pytest

from quadlab.util.io import atomic_write_json, atomic_write_text


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_atomic_writes_get_the_mode_of_an_ordinary_write(tmp_path, umask):
    old = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "a.txt", "hello")
        with open(tmp_path / "b.txt", "w") as f:
            f.write("hello")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "a.txt").stat().st_mode)
    assert mode == stat.S_IMODE((tmp_path / "b.txt").stat().st_mode) == 0o666 & ~umask


def test_an_atomic_write_leaves_no_temporary_file(tmp_path):
    atomic_write_json(tmp_path / "m.json", {"a": 1})
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]
    assert (tmp_path / "m.json").read_text() == '{\n  "a": 1\n}\n'
