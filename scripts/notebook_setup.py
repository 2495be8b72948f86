"""Keep the set-up cell at the top of every chapter and assignment, and the repository address.

    python scripts/notebook_setup.py                 # (re)write the set-up cell everywhere
    python scripts/notebook_setup.py --url URL       # publish: set the repository's address

The set-up cell makes a notebook start anywhere: in the repository (quadlab is installed by
``make env``: the cell does nothing), and in a fresh JupyterHub or Colab environment where
quadlab is missing (it says how to install it, and installs it from the repository when the
reader sets ``INSTALL = True``). Where the shipped results are not found it runs
``quadlab fetch-results`` after such an install, and otherwise prints the one line that says
how to get them. It also selects MuJoCo's headless EGL renderer before anything imports
mujoco. ``--url`` writes the address into ``_config.yml`` (the launch buttons) and into every
set-up cell, so publishing the book is one command.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIRST_LINE = "# Set-up: quadlab must be importable (in the repository, `make env` installed it)."
TEMPLATE = """{first}
# Elsewhere (Colab, a fresh JupyterHub), set INSTALL = True to install it and the shipped runs from the repository.
INSTALL = False
REPOSITORY = "{url}"
import importlib, importlib.util, os, subprocess, sys

if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must be set before mujoco loads
if importlib.util.find_spec("quadlab") is None:
    if not (INSTALL and REPOSITORY):
        raise SystemExit(
            "quadlab is not installed. In the repository run `make env` (or `make lab`); "
            "elsewhere set INSTALL = True in this cell (and REPOSITORY, if it is empty) and run it again."
        )
    package = f"quadlab[notebooks] @ git+{{REPOSITORY}}"
    subprocess.check_call([sys.executable, "-m", "pip", "install", "--quiet", package])
    importlib.invalidate_caches()
from quadlab.analysis.shipped import ShippedResultsMissing, results_root, user_results_dir

try:
    found = results_root()
except ShippedResultsMissing as missing:
    found = None
    if INSTALL:  # `quadlab fetch-results`: the shipped runs of the commit just installed, and the book's modules
        from quadlab.cli import main as quadlab_command

        quadlab_command(["fetch-results", "--book-modules", "."])
    else:
        print(missing)  # the chapters that read the shipped runs stop with this message
if INSTALL and found == user_results_dir() and importlib.util.find_spec("chapters") is None:
    from quadlab.cli import main as quadlab_command  # outside a repository: the book's modules, beside this notebook

    quadlab_command(["fetch-results", "--book-modules", "."])"""


def notebooks() -> list[Path]:
    """The chapters and the assignment templates and solutions."""
    book = ROOT / "book"
    return sorted(book.glob("[0-9][0-9]_*.ipynb")) + sorted((book / "assignments").rglob("*.ipynb"))


def configured_url(config: str | None = None) -> str:
    config = (ROOT / "_config.yml").read_text() if config is None else config
    match = re.search(r"^repository:\n  url: \"(.*)\"", config, re.M)
    return match.group(1) if match else ""


def setup_source(url: str) -> str:
    return TEMPLATE.format(first=FIRST_LINE, url=url)


def write_cell(path: Path, url: str) -> bool:
    """Put the set-up cell first among the code cells of ``path``; return True if it changed."""
    nb = json.loads(path.read_text())
    cell = {
        "cell_type": "code",
        "execution_count": None,
        "id": "set-up",
        "metadata": {"tags": ["remove-cell"]},
        "outputs": [],
        "source": setup_source(url).splitlines(keepends=True),
    }
    cells = nb["cells"]
    existing = [
        i for i, c in enumerate(cells) if c["cell_type"] == "code" and "".join(c["source"]).startswith(FIRST_LINE)
    ]
    for i in reversed(existing):
        del cells[i]
    first_code = next((i for i, c in enumerate(cells) if c["cell_type"] == "code"), len(cells))
    cells.insert(first_code, cell)
    text = json.dumps(nb, indent=1, ensure_ascii=False) + "\n"
    changed = text != path.read_text()
    if changed:
        path.write_text(text)
    return changed


#: The launch providers the buttons offer once the repository's address is set.
LAUNCH_PROVIDERS = {"binderhub_url": "https://mybinder.org", "colab_url": "https://colab.research.google.com"}


def with_url(config: str, url: str) -> str:
    """``_config.yml``'s text with the repository address and the launch providers set (or
    cleared, for an empty ``url``: the theme warns about buttons without a repository)."""
    if url and not re.match(r"^https://github\.com/[\w.-]+/[\w.-]+$", url):
        raise SystemExit(
            f"--url {url!r}: expected a GitHub address such as https://github.com/OWNER/NAME "
            "(Binder and Colab launch from GitHub)"
        )
    new, n = re.subn(r'^(repository:\n  url: )"[^"\n]*"', lambda m: f'{m.group(1)}"{url}"', config, count=1, flags=re.M)
    if n != 1:
        raise SystemExit('_config.yml has no `repository:` block starting with a quoted `url: ""` line')
    for key, provider in LAUNCH_PROVIDERS.items():
        value = provider if url else ""
        new, n = re.subn(
            rf'^(  {key}: )"[^"\n]*"', lambda m, value=value: f'{m.group(1)}"{value}"', new, count=1, flags=re.M
        )
        if n != 1:
            raise SystemExit(f"_config.yml has no quoted `{key}:` line under launch_buttons")
    return new


def set_url(url: str, config_path: Path = ROOT / "_config.yml") -> None:
    config_path.write_text(with_url(config_path.read_text(), url))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", help="the published repository, e.g. https://github.com/OWNER/quadlab")
    args = parser.parse_args(argv)
    if args.url is not None:
        set_url(args.url)
    url = configured_url()
    changed = [p.relative_to(ROOT) for p in notebooks() if write_cell(p, url)]
    print(f"set-up cell written in {len(changed)} notebooks" + (f" (repository {url})" if url else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
