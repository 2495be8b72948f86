"""Every notebook starts with the set-up cell, which works without quadlab installed, and
publishing sets one address in every place that needs it."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("notebook_setup", ROOT / "scripts" / "notebook_setup.py")
setup = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(setup)


def test_every_chapter_starts_with_the_set_up_cell():
    expected = setup.setup_source(setup.configured_url())
    chapters = sorted((ROOT / "book").glob("[0-9][0-9]_*.ipynb"))
    assert len(chapters) == 8
    for path in setup.notebooks():
        nb = json.loads(path.read_text())
        first = next(c for c in nb["cells"] if c["cell_type"] == "code")
        assert "".join(first["source"]) == expected, f"{path.name}: run scripts/notebook_setup.py"
        assert first["metadata"].get("tags") == ["remove-cell"]


def _run_without_quadlab(tmp_path, source):
    # -S: no site-packages, so neither quadlab nor anything installed is importable.
    return subprocess.run([sys.executable, "-S", "-c", source], cwd=tmp_path, capture_output=True, text=True)


def test_without_quadlab_the_cell_says_how_to_install_it(tmp_path):
    result = _run_without_quadlab(tmp_path, setup.setup_source(""))
    assert result.returncode == 1
    assert "quadlab is not installed" in result.stderr and "make env" in result.stderr
    assert "Traceback" not in result.stderr


def test_installing_needs_an_address(tmp_path):
    source = setup.setup_source("").replace("INSTALL = False", "INSTALL = True")
    result = _run_without_quadlab(tmp_path, source)
    assert result.returncode == 1 and "REPOSITORY" in result.stderr


def test_in_the_repository_the_cell_does_nothing(tmp_path):
    source = setup.setup_source("https://github.com/example/quadlab").replace("INSTALL = False", "INSTALL = True")
    result = subprocess.run([sys.executable, "-c", source + "\nprint('ok')"], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr


def test_publishing_sets_the_address_and_the_launch_providers():
    config = (ROOT / "_config.yml").read_text()
    assert setup.configured_url(config) == ""
    published = setup.with_url(config, "https://github.com/example/quadlab")
    assert setup.configured_url(published) == "https://github.com/example/quadlab"
    assert 'binderhub_url: "https://mybinder.org"' in published
    assert 'colab_url: "https://colab.research.google.com"' in published
    assert setup.with_url(published, "") == config


@pytest.mark.parametrize("url", ["github.com/a/b", "https://gitlab.com/a/b", "https://github.com/a", "x"])
def test_a_bad_address_is_refused(url):
    with pytest.raises(SystemExit, match="expected a GitHub address"):
        setup.with_url((ROOT / "_config.yml").read_text(), url)
