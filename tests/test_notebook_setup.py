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
    assert len(chapters) == 10, "the ten chapters of _toc.yml"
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


def _launch_buttons(config_text: str) -> list[str]:
    """The launch buttons the book's theme puts on chapter 1 under this ``_config.yml``: the
    configuration goes through jupyter-book's own translation into Sphinx's, then through the
    theme's own button code, for a notebook page."""
    from types import SimpleNamespace

    import yaml
    from jupyter_book.config import get_final_config
    from sphinx_book_theme import header_buttons
    from sphinx_book_theme.header_buttons import launch

    cli = {"latex_individualpages": False}
    sphinx, _ = get_final_config(user_yaml=yaml.safe_load(config_text), cli_config=cli, sourcedir=ROOT, validate=True)
    theme = sphinx["html_theme_options"]
    page = "book/01_introduction"

    class Config(SimpleNamespace):  # Sphinx's config is read both ways
        def __getitem__(self, key):
            return getattr(self, key)

    app = SimpleNamespace(
        config=Config(html_theme_options=theme, html_context={}),
        builder=SimpleNamespace(),
        env=SimpleNamespace(doc2path=lambda name: str(ROOT / f"{name}.ipynb"), metadata={page: {"kernelspec": {}}}),
        outdir=str(ROOT / "_build" / "html"),
    )
    header_buttons.update_context_with_repository_info(app)  # as the theme does at start-up
    context = {
        **app.config.html_context,
        "header_buttons": [],
        "pagename": page,
        "sourcename": f"{page}.ipynb",
        "theme_repository_url": theme.get("repository_url", ""),
        "theme_repository_branch": theme.get("repository_branch", ""),
    }
    launch.add_launch_buttons(app, page, "page.html", context, None)
    return [b["text"] for group in context["header_buttons"] for b in group.get("buttons", [])]


def test_launch_buttons_appear_once_the_address_is_set():
    config = (ROOT / "_config.yml").read_text()
    assert _launch_buttons(config) == []  # no address: no buttons (the theme has nowhere to launch)
    published = setup.with_url(config, "https://github.com/example/quadlab")
    assert {"Binder", "Colab"} <= set(_launch_buttons(published))
