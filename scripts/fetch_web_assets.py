"""Fetch the JavaScript the built book needs, so that it reads offline (math, widgets, physics).

Sphinx and myst-nb load MathJax 3, RequireJS and the Jupyter widgets' HTML manager from
public CDNs by default; on a laptop without a network the book then shows raw TeX and
empty widgets. The book's live players (``book/_static/player``) run MuJoCo itself, compiled
to WebAssembly (the npm package ``mujoco-js``). This script downloads pinned releases of the
four packages from the npm registry (no Node.js needed), checks each tarball against the
registry's sha512 integrity, and unpacks the files the book uses into
``book/_static/offline/`` (ignored by git; ``_config.yml`` points the build at them).
Tarballs are cached in ``$QUADLAB_CACHE/web`` (default ``~/.cache/quadlab/web``), so a fresh
clone fetches nothing twice.

``mujoco-js`` ships one ES module (the wasm inlined). Chromium refuses ES modules on a page
opened from ``file://``, so it is unpacked as a classic script (:func:`classic_script`):
``export default loadMujoco`` becomes the global ``loadMujoco`` and ``import.meta.url`` the
script's own address; nothing else changes.

    python scripts/fetch_web_assets.py          # make does this before building the book
    python scripts/fetch_web_assets.py --check  # exit 1 if the unpacked files are missing
"""

from __future__ import annotations

import argparse
import base64
import hashlib
import io
import json
import os
import shutil
import sys
import tarfile
import tempfile
import time
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
VENDOR = REPO / "book" / "_static" / "offline"
STAMP = VENDOR / "assets.json"

#: The pinned packages: name, version, the registry's sha512 integrity of the tarball, and
#: which of its files go where under VENDOR (a member prefix -> a target folder).
PACKAGES: list[dict] = [
    {
        "name": "mathjax",
        "version": "3.2.2",
        "license": "Apache-2.0",
        "integrity": "sha512-Bt+SSVU8eBG27zChVewOicYs7Xsdt40qm4+UpHyX7k0/O9NliPc+x77k1/FEsPsjKPZGJvtRZM1vO+geW0OhGw==",
        "target": "mathjax",
        # The combined component Sphinx loads, plus what it loads on demand: TeX
        # extensions, CHTML fonts, the menu and the accessibility tools.
        "keep": [
            "package/LICENSE",
            "package/es5/tex-mml-chtml.js",
            "package/es5/input/",
            "package/es5/output/chtml/",
            "package/es5/ui/",
            "package/es5/a11y/",
            "package/es5/sre/",
            "package/es5/adaptors/",
        ],
        "strip": "package/es5/",
    },
    {
        "name": "requirejs",
        "version": "2.3.7",
        "license": "MIT",
        "integrity": "sha512-DouTG8T1WanGok6Qjg2SXuCMzszOo0eHeH9hDZ5Y4x8Je+9JB38HdTLT4/VA8OaUhBa0JPVHJ0pyBkM1z+pDsw==",
        "target": "requirejs",
        "keep": ["package/require.js", "package/package.json"],
        "strip": "package/",
    },
    {
        # The release that goes with the pinned ipywidgets 8.1.9 (myst-nb's default is 1.0.6).
        "name": "@jupyter-widgets/html-manager",
        "version": "1.0.15",
        "license": "BSD-3-Clause",
        "integrity": "sha512-5thBIV6ymNgmPVOHvzx+gGy8ZSKmSazhtGw4/c4xJDVzRhG9PTeQsRjF3FUTopvFi//SABeNz1yp47bCrJ3CQA==",
        "target": "html-manager",
        # The AMD bundle (the widget models and views built in) and the icon fonts it
        # references next to itself.
        "keep": [
            "package/dist/embed-amd.js",
            "package/dist/*.woff2",
            "package/dist/*.woff",
            "package/dist/*.ttf",
            "package/dist/*.eot",
            "package/dist/*.svg",
            "package/package.json",
        ],
        "strip": "package/dist/",
    },
    {
        # MuJoCo 3.3.8 compiled to WebAssembly (one file, the wasm inlined): the book's players.
        "name": "mujoco-js",
        "version": "0.0.7",
        "license": "Apache-2.0",
        "integrity": "sha512-MXCudYo+QCncFEQVxDy9GjELOGRNKsSucKpHgz9hNeRSWXP01xhtZr5GNvY30Rvs/mtfV/jPb3uIsiYXPJ2V2g==",
        "target": "mujoco",
        # Not its package.json: its "type": "module" would make Node.js read the classic script
        # as a module again.
        "keep": ["package/dist/mujoco_wasm.js", "package/README.md"],
        "strip": "package/dist/",
        # the ES module, rewritten as a classic script (see classic_script)
        "classic": "mujoco_wasm.js",
    },
]

#: Paths the book's configuration uses, relative to ``_static``.
MATHJAX_PATH = "offline/mathjax/tex-mml-chtml.js"
REQUIREJS_PATH = "offline/requirejs/require.js"
WIDGETS_PATH = "offline/html-manager/embed-amd.js"
#: The physics of the players (book/_static/player), as a classic script defining ``loadMujoco``.
MUJOCO_PATH = "offline/mujoco/mujoco_wasm.js"

#: What the classic script puts where the module read ``import.meta.url``: its own address,
#: taken while it runs (``document.currentScript`` is gone once the page calls ``loadMujoco``),
#: or under Node.js its file's URL.
_SCRIPT_URL = (
    '(typeof document !== "undefined" && document.currentScript ? document.currentScript.src'
    ' : typeof __filename !== "undefined" ? require("url").pathToFileURL(__filename).href : "")'
)


def classic_script(module: bytes) -> bytes:
    """``mujoco-js``'s ES module as a classic script, for pages opened from ``file://``.

    The module's one ``export default loadMujoco;`` becomes ``globalThis.loadMujoco`` (and
    ``module.exports`` under Node.js's ``require``); its ``import.meta.url`` reads the script's
    own address, taken when the script runs. The whole is wrapped in a strict-mode function,
    as a module's code is strict. Refuses (SystemExit) a file that does not have exactly that
    shape, so that a new release cannot be rewritten wrongly unnoticed."""
    text = module.decode("utf-8")
    export = "export default loadMujoco;"
    if (
        text.count(export) != 1
        or text.count("import.meta.url") < 1
        or "import.meta" in text.replace("import.meta.url", "")
    ):
        raise SystemExit(
            "fetch_web_assets: mujoco-js does not have the expected shape (one `export default loadMujoco;`, "
            "import.meta only as import.meta.url); update classic_script for this release"
        )
    body = text.replace("import.meta.url", "__quadlabScriptUrl").replace(
        export,
        "globalThis.loadMujoco = loadMujoco;\n"
        'if (typeof module !== "undefined" && module.exports) module.exports = loadMujoco;',
    )
    head = (
        "// mujoco-js (Apache-2.0, Google DeepMind), rewritten as a classic script by\n"
        "// scripts/fetch_web_assets.py: its default export became the global loadMujoco and its\n"
        "// module URL the script's own address (browsers refuse ES modules from file://).\n"
        '(function () {\n"use strict";\n'
        f"var __quadlabScriptUrl = {_SCRIPT_URL};\n"
    )
    return (head + body + "\n})();\n").encode("utf-8")


def tarball_url(name: str, version: str) -> str:
    base = name.split("/")[-1]
    return f"https://registry.npmjs.org/{name}/-/{base}-{version}.tgz"


def cache_dir() -> Path:
    root = os.environ.get("QUADLAB_CACHE") or str(Path.home() / ".cache" / "quadlab")
    return Path(root).expanduser() / "web"


def integrity_of(data: bytes) -> str:
    return "sha512-" + base64.b64encode(hashlib.sha512(data).digest()).decode("ascii")


def download(url: str, tries: int = 4) -> bytes:
    for attempt in range(1, tries + 1):
        try:
            with urllib.request.urlopen(url, timeout=60) as response:
                return response.read()
        except OSError as err:
            if attempt == tries:
                raise SystemExit(f"fetch_web_assets: could not download {url}: {err}") from None
            time.sleep(2 * attempt)
    raise AssertionError("unreachable")


def tarball(pkg: dict) -> bytes:
    """The package's tarball, from the cache or the registry, checked against its pin."""
    cached = cache_dir() / f"{pkg['name'].replace('/', '__')}-{pkg['version']}.tgz"
    if cached.is_file():
        data = cached.read_bytes()
        if integrity_of(data) == pkg["integrity"]:
            return data
    url = tarball_url(pkg["name"], pkg["version"])
    data = download(url)
    got = integrity_of(data)
    if got != pkg["integrity"]:
        raise SystemExit(f"fetch_web_assets: {url} has integrity {got}, expected {pkg['integrity']}")
    cached.parent.mkdir(parents=True, exist_ok=True)
    tmp = cached.with_suffix(".tgz.tmp")
    tmp.write_bytes(data)
    tmp.replace(cached)
    return data


def _kept(member: str, patterns: list[str]) -> bool:
    for pattern in patterns:
        if "*" in pattern:
            folder, _, suffix = pattern.partition("*")
            if member.startswith(folder) and "/" not in member[len(folder) :] and member.endswith(suffix):
                return True
        elif (pattern.endswith("/") and member.startswith(pattern)) or member == pattern:
            return True
    return False


def unpack(pkg: dict, data: bytes, into: Path) -> int:
    """Unpack the kept files of ``pkg`` under ``into/<target>``; return how many."""
    count = 0
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        for member in tar.getmembers():
            if not member.isfile() or not _kept(member.name, pkg["keep"]):
                continue
            rel = member.name[len(pkg["strip"]) :] if member.name.startswith(pkg["strip"]) else Path(member.name).name
            if ".." in Path(rel).parts:
                raise SystemExit(f"fetch_web_assets: refusing member {member.name!r} of {pkg['name']}")
            out = into / pkg["target"] / rel
            out.parent.mkdir(parents=True, exist_ok=True)
            content = tar.extractfile(member).read()
            out.write_bytes(classic_script(content) if rel == pkg.get("classic") else content)
            count += 1
    return count


def wanted() -> dict:
    return {p["name"]: p["version"] for p in PACKAGES}


def is_current() -> bool:
    try:
        return json.loads(STAMP.read_text()).get("packages") == wanted()
    except (OSError, ValueError):
        return False


def fetch() -> None:
    if is_current():
        print(f"fetch_web_assets: {VENDOR.relative_to(REPO)} is up to date")
        return
    VENDOR.parent.mkdir(parents=True, exist_ok=True)
    # Build beside the target and swap it in whole: a failed fetch leaves no half folder.
    staging = Path(tempfile.mkdtemp(prefix=".offline-", dir=VENDOR.parent))
    try:
        for pkg in PACKAGES:
            n = unpack(pkg, tarball(pkg), staging)
            print(f"fetch_web_assets: {pkg['name']}@{pkg['version']} ({pkg['license']}): {n} files")
        (staging / "assets.json").write_text(
            json.dumps({"packages": wanted(), "source": "registry.npmjs.org"}, indent=2) + "\n"
        )
        if VENDOR.exists():
            shutil.rmtree(VENDOR)
        staging.rename(VENDOR)
    finally:
        if staging.exists():
            shutil.rmtree(staging)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check that the files are in place")
    args = parser.parse_args(argv)
    if args.check:
        ok = is_current() and all(
            (VENDOR.parent / p).is_file() for p in (MATHJAX_PATH, REQUIREJS_PATH, WIDGETS_PATH, MUJOCO_PATH)
        )
        print(f"fetch_web_assets: {'in place' if ok else 'missing or outdated'}: {VENDOR.relative_to(REPO)}")
        return 0 if ok else 1
    fetch()
    return 0


if __name__ == "__main__":
    sys.exit(main())
