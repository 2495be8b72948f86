"""scripts/fetch_web_assets.py: pinned, verified JavaScript for the offline book (no network here)."""

from __future__ import annotations

import importlib.util
import io
import tarfile
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("fetch_web_assets", REPO / "scripts" / "fetch_web_assets.py")
fwa = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fwa)


def make_tarball(files: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz") as tar:
        for name, data in files.items():
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
    return buffer.getvalue()


FILES = {
    "package/LICENSE": b"license",
    "package/es5/tex-mml-chtml.js": b"mathjax",
    "package/es5/tex-svg.js": b"not wanted",
    "package/es5/input/tex/extensions/ams.js": b"ams",
    "package/dist/font.woff2": b"font",
    "package/dist/sub/font.woff2": b"too deep for the pattern",
}
PKG = {
    "name": "@scope/demo",
    "version": "1.2.3",
    "license": "MIT",
    "target": "demo",
    "keep": ["package/LICENSE", "package/es5/tex-mml-chtml.js", "package/es5/input/", "package/dist/*.woff2"],
    "strip": "package/es5/",
}


def test_unpack_keeps_only_the_listed_files(tmp_path):
    data = make_tarball(FILES)
    assert fwa.unpack(PKG, data, tmp_path) == 4
    got = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file())
    assert got == ["demo/LICENSE", "demo/font.woff2", "demo/input/tex/extensions/ams.js", "demo/tex-mml-chtml.js"]


def test_unpack_refuses_paths_that_leave_the_folder(tmp_path):
    data = make_tarball({"package/es5/input/../../../evil.js": b"x"})
    with pytest.raises(SystemExit, match="refusing member"):
        fwa.unpack(PKG, data, tmp_path)


def test_tarball_is_checked_against_its_pin(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADLAB_CACHE", str(tmp_path))
    good = make_tarball(FILES)
    pkg = {**PKG, "integrity": fwa.integrity_of(good)}
    calls = []
    monkeypatch.setattr(fwa, "download", lambda url: calls.append(url) or good)
    assert fwa.tarball(pkg) == good
    assert calls == ["https://registry.npmjs.org/@scope/demo/-/demo-1.2.3.tgz"]
    assert fwa.tarball(pkg) == good and len(calls) == 1, "the second call is served from the cache"

    monkeypatch.setattr(fwa, "download", lambda url: b"tampered")
    bad = {**pkg, "version": "9.9.9"}
    with pytest.raises(SystemExit, match=r"has integrity sha512-.*, expected sha512-"):
        fwa.tarball(bad)
    assert not list(tmp_path.rglob("*9.9.9*")), "a tarball that fails its pin is not cached"


def test_the_book_configuration_points_at_the_unpacked_files():
    config = yaml.safe_load((REPO / "_config.yml").read_text())["sphinx"]["config"]
    assert config["mathjax_path"] == fwa.MATHJAX_PATH
    widgets = list(config["nb_ipywidgets_js"])
    assert widgets == [fwa.REQUIREJS_PATH, "widgets-offline.js", fwa.WIDGETS_PATH], (
        "RequireJS, then the bridge, then the manager"
    )
    assert "book/_static" in config["html_static_path"]
    assert (REPO / "book" / "_static" / "widgets-offline.js").is_file()
    assert fwa.VENDOR == REPO / "book" / "_static" / "offline"
    assert "book/_static/offline/" in (REPO / ".gitignore").read_text().split()
    for pkg in fwa.PACKAGES:
        assert pkg["integrity"].startswith("sha512-") and pkg["version"].count(".") == 2
