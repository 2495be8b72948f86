#!/usr/bin/env python3
"""Run a chapter in real JupyterLab in headless Chromium: rendered MyST, every cell, a slider.

Usage: python scripts/lab_check.py [book/02_quadruped.ipynb] [--without-myst]

What a student does in class, done by a browser. JupyterLab is started on 127.0.0.1 with a
random token, quick mode and this environment's kernel, and the chapter is opened in Debian's
Chromium through selenium. The check fails when

- a markdown cell shows raw MyST (a ``{term}`` or ``{cite}`` role, an ``:class:`` option or
  a directive fence printed as text), or the notebook holds an admonition or a role that
  did not render (``jupyterlab-myst`` renders them, as the built book does);
- the notebook does not finish running, or JupyterLab ran fewer code cells than the file has;
- once it ran, a ``{glue:text}`` reference still shows its name instead of its value
  (``quadlab.util.live_glue`` fills them in JupyterLab);
- any cell ends with an error output;
- the page shows no slider, or the widget's output does not change after the slider moved.

The check is hermetic: JupyterLab's config, data, runtime, settings and workspace folders are
fresh temporary ones, so nothing in ``~/.jupyter`` or ``~/.local/share/jupyter`` decides the
result. (Before, a restored workspace decided which widget had focus, and the check asked the
focused widget for the notebook: on a new machine nothing had focus and it waited in vain.)
Each step waits on JupyterLab's own promises (``app.restored``, the document's
``context.ready``, the kernel's ``info``), and run-all names the notebook widget, so no step
depends on focus or timing. ``--without-myst`` disables the MyST renderer, to show that the
check catches raw MyST (``make lab-check`` runs it on ``tests/data/lab_broken.ipynb``).

One line per step is printed; exit status 0 when all pass, 1 when a check failed, 2 when it
could not run.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import secrets
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from browser_check import CHROMEDRIVER, CHROMIUM, make_driver  # noqa: E402  (one browser set-up)

ROOT = Path(__file__).resolve().parent.parent
START_TIMEOUT_S = 120
RUN_TIMEOUT_S = 600
WIDGET_TIMEOUT_S = 60
MYST_EXTENSION = "jupyterlab-myst"

# JupyterLab settings for the check: every cell rendered (windowing would leave cells out of
# the page, where neither the MyST probe nor the slider search could see them) and no news
# fetched (the machine may have no network).
_SETTINGS = {
    "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {"fetchNews": "false"},
}

# Open the notebook and wait until its model, its session and its kernel are ready; returns
# the widget's id (window.jupyterapp exists because of expose_app_in_browser).
_OPEN_JS = """
const [path, done] = [arguments[0], arguments[arguments.length - 1]];
(async () => {
  const app = window.jupyterapp;
  await app.restored;
  const widget = await app.commands.execute('docmanager:open', {path: path, factory: 'Notebook'});
  await widget.context.ready;
  await widget.sessionContext.ready;
  const kernel = widget.sessionContext.session && widget.sessionContext.session.kernel;
  if (!kernel) { throw new Error('no kernel was started for ' + path); }
  await kernel.info;
  app.shell.activateById(widget.id);
  window.__labCheckWidget = widget;
  return widget.id;
})().then(id => done({id: id}), err => done({error: String(err)}));
"""

# Note when the kernel has been busy and is idle again (after the slider moved).
_WATCH_KERNEL_JS = """
window.__labCheckIdleAgain = false;
let busy = false;
window.__labCheckWidget.sessionContext.session.kernel.statusChanged.connect((_, status) => {
  if (status === 'busy') { busy = true; }
  if (status === 'idle' && busy) { window.__labCheckIdleAgain = true; }
});
"""

_RUN_ALL_JS = "window.jupyterapp.commands.execute('notebook:run-all-cells', {widgetId: arguments[0]});"

# The notebook's kernel status and its code cells' counts and errors.
_STATE_JS = """
const nb = window.__labCheckWidget;
const kernel = nb.sessionContext.session && nb.sessionContext.session.kernel;
const cells = [];
for (const cell of nb.content.widgets) {
  const m = cell.model;
  if (m.type !== 'code') { continue; }
  const outputs = m.outputs ? m.outputs.toJSON() : [];
  cells.push({count: m.executionCount, errors: outputs.filter(o => o.output_type === 'error')
              .map(o => o.ename + ': ' + o.evalue)});
}
const prompts = Array.from(nb.node.querySelectorAll('.jp-InputArea-prompt'));
return {status: kernel ? kernel.status : 'none', cells: cells,
        busy: prompts.some(p => p.textContent.includes('*'))};
"""

# What the rendered markdown cells show: their text, and how many admonitions and roles
# rendered (jupyterlab-myst draws an admonition as <aside class="myst-admonition ...">, a {term}
# as a hover link, a {cite} as a titled citation span).
_MARKDOWN_JS = """
const nb = window.__labCheckWidget;
const cells = nb.content.widgets.filter(c => c.model.type === 'markdown');
const rendered = cells.map(c => c.node.querySelector('.jp-RenderedMarkdown, .jp-RenderedMySTMarkdown, .myst'))
                      .filter(n => n);
return {
  n_cells: cells.length,
  n_rendered: rendered.length,
  text: rendered.map(n => n.innerText).join('\\n'),
  content: rendered.map(n => n.textContent).join('\\n'),  // closed dropdowns included
  admonitions: rendered.reduce((k, n) => k + n.querySelectorAll('aside.myst-admonition, aside.admonition').length, 0),
  roles: rendered.reduce((k, n) => k + n.querySelectorAll('a.hover-link, cite, [title^="Citation"]').length, 0),
};
"""

# The rendered content of the first widget output area ("" while it is empty or absent).
_OUTPUT_JS = (
    "(() => { const o = document.querySelector('.widget-output, .jupyter-widgets-output-area');"
    " return o ? o.innerText + Array.from(o.querySelectorAll('img')).map(i => i.src).join('') : ''; })()"
)

# Raw MyST that a reader must never see as text in a rendered markdown cell.
RAW_MYST = ("{term}`", "{cite}`", "{doc}`", "{ref}`", "{glue", ":class:", "```{", ":::{")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for_server(url: str, proc: subprocess.Popen) -> None:
    deadline = time.time() + START_TIMEOUT_S
    while time.time() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"JupyterLab exited with code {proc.returncode} before it answered")
        try:
            with urllib.request.urlopen(url, timeout=5) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.5)
    raise RuntimeError(f"JupyterLab did not answer at {url} within {START_TIMEOUT_S} s")


def _wait(probe: Callable[[], Any], timeout: float, what: str) -> Any:
    """Call ``probe`` twice a second until it returns something truthy; return that."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = probe()
        if value:
            return value
        time.sleep(0.5)
    raise TimeoutError(f"{what} within {timeout:.0f} s")


def _finished(state: dict) -> dict | None:
    """``state`` once a run-all has ended: the kernel idle, no cell queued or running, and
    every code cell run or one stopped with an error (run-all stops there)."""
    if state["status"] != "idle" or state["busy"]:
        return None
    cells = state["cells"]
    done = all(c["count"] is not None for c in cells) or any(c["errors"] for c in cells)
    return state if done else None


def _widget_output_digest(driver) -> str:
    content = driver.execute_script(f"return {_OUTPUT_JS};")
    return hashlib.sha256(content.encode()).hexdigest() if content else ""


def myst_source_features(notebook: Path) -> tuple[int, int, int, set[str]]:
    """How many code cells, admonitions and {term}/{cite} roles the notebook's file holds,
    and the names its {glue} references quote."""
    cells = json.loads(notebook.read_text())["cells"]
    markdown = "".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
    n_code = sum(c["cell_type"] == "code" for c in cells)
    glued = set(re.findall(r"\{glue(?::\w+)?\}`([^`:]+)", markdown))
    return n_code, markdown.count("{admonition}"), markdown.count("{term}`") + markdown.count("{cite}`"), glued


def unfilled_glue(text: str, glued: set[str]) -> list[str]:
    """The glue names that still show as names (not values) in the rendered text."""
    return sorted(name for name in glued if re.search(rf"\b{re.escape(name)}\b", text))


def markdown_failures(rendered: dict, admonitions: int, roles: int) -> list[str]:
    """What is wrong with the rendered markdown: raw MyST in view, or MyST that did not render."""
    failures = []
    if rendered["n_rendered"] < rendered["n_cells"]:
        failures.append(f"only {rendered['n_rendered']} of {rendered['n_cells']} markdown cells rendered")
    raw = sorted({token for token in RAW_MYST if token in rendered["text"]})
    if raw:
        failures.append(f"raw MyST shows as text in the rendered markdown: {', '.join(raw)}")
    if admonitions and not rendered["admonitions"]:
        failures.append(f"the notebook has {admonitions} admonitions, but none rendered as one")
    if roles and not rendered["roles"]:
        failures.append(f"the notebook has {roles} {{term}}/{{cite}} roles, but none rendered as a link or citation")
    return failures


def _hermetic_env(tmp: Path, without_myst: bool) -> dict[str, str]:
    """Fresh Jupyter folders under ``tmp``, and the environment that points JupyterLab there."""
    dirs = {name: tmp / name for name in ("config", "data", "runtime", "settings", "workspaces", "ipython")}
    for folder in dirs.values():
        folder.mkdir()
    for name, settings in _SETTINGS.items():
        plugin, file = name.rsplit("/", 1)
        (dirs["settings"] / plugin).mkdir(parents=True, exist_ok=True)
        (dirs["settings"] / plugin / file).write_text(json.dumps(settings))
    if without_myst:
        (dirs["config"] / "labconfig").mkdir()
        page_config = {"disabledExtensions": {MYST_EXTENSION: True}}
        (dirs["config"] / "labconfig" / "page_config.json").write_text(json.dumps(page_config))
    return {
        **os.environ,
        "QUADLAB_QUICK": "1",
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
        "JUPYTER_CONFIG_DIR": str(dirs["config"]),
        "JUPYTER_DATA_DIR": str(dirs["data"]),
        "JUPYTER_RUNTIME_DIR": str(dirs["runtime"]),
        "JUPYTERLAB_SETTINGS_DIR": str(dirs["settings"]),
        "JUPYTERLAB_WORKSPACES_DIR": str(dirs["workspaces"]),
        "IPYTHONDIR": str(dirs["ipython"]),
    }


def check(notebook: Path, without_myst: bool = False) -> list[str]:
    """Run the check; return the failures (empty when everything passed)."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    port, token = _free_port(), secrets.token_hex(16)
    lab = Path(sys.executable).with_name("jupyter")
    n_code, admonitions, roles, glued = myst_source_features(notebook)
    with tempfile.TemporaryDirectory(prefix="lab-check-") as tmp:
        env = _hermetic_env(Path(tmp), without_myst)
        proc = subprocess.Popen(
            [
                str(lab),
                "lab",
                "--no-browser",
                "--ip=127.0.0.1",
                f"--port={port}",
                f"--IdentityProvider.token={token}",
                f"--ServerApp.root_dir={notebook.parent}",
                "--LabApp.expose_app_in_browser=True",
                *(["--allow-root"] if os.geteuid() == 0 else []),  # CI containers run as root
            ],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=open(Path(tmp) / "lab.log", "w"),  # noqa: SIM115  (closed with the folder)
            cwd=notebook.parent,
        )
        driver = None
        try:
            base = f"http://127.0.0.1:{port}"
            _wait_for_server(f"{base}/api/status?token={token}", proc)
            print(f"JupyterLab answers on {base}" + (" (MyST renderer disabled)" if without_myst else ""))
            driver = make_driver(Path(tmp) / "profile")
            driver.set_script_timeout(START_TIMEOUT_S)
            driver.get(f"{base}/lab?reset&token={token}")
            _wait(lambda: driver.execute_script("return !!window.jupyterapp;"), START_TIMEOUT_S, "JupyterLab's page")
            opened = driver.execute_async_script(_OPEN_JS, notebook.name)
            if "error" in opened:
                raise RuntimeError(f"{notebook.name} did not open: {opened['error']}")
            widget_id = opened["id"]
            print(f"{notebook.name} is open, its kernel ready")

            rendered = _wait(
                lambda: (lambda r: r if r["n_rendered"] >= r["n_cells"] else None)(driver.execute_script(_MARKDOWN_JS)),
                WIDGET_TIMEOUT_S,
                "the markdown cells did not render",
            )
            failures = markdown_failures(rendered, admonitions, roles)
            print(
                f"markdown: {rendered['n_cells']} cells, {rendered['admonitions']} admonitions and "
                f"{rendered['roles']} roles rendered, {'no raw MyST' if not failures else 'FAILED'}"
            )

            driver.execute_script(_RUN_ALL_JS, widget_id)
            start = time.time()
            state = _wait(
                lambda: _finished(driver.execute_script(_STATE_JS)),
                RUN_TIMEOUT_S,
                f"{notebook.name} did not finish running",
            )
            before_state = state
            errors = [f"cell {i} ended with {e}" for i, c in enumerate(state["cells"]) for e in c["errors"]]
            ran = sum(c["count"] is not None for c in state["cells"])
            print(f"ran {ran} of {n_code} code cells in {time.time() - start:.0f} s: {len(errors)} errors")
            failures += errors
            if len(state["cells"]) != n_code:
                failures.append(f"JupyterLab shows {len(state['cells'])} code cells, the file has {n_code}")
            elif not errors and ran != n_code:
                failures.append(f"only {ran} of {n_code} code cells ran")

            if glued and not errors:
                text = driver.execute_script(_MARKDOWN_JS)["content"]
                unfilled = unfilled_glue(text, glued)
                print(f"glued numbers: {len(glued) - len(unfilled)} of {len(glued)} shown as values")
                if unfilled:
                    failures.append(f"{len(unfilled)} glued numbers show their names, e.g. {', '.join(unfilled[:3])}")

            handles = driver.find_elements(By.CSS_SELECTOR, ".widget-slider .noUi-handle, .widget-slider input")
            if not handles:
                return [*failures, "no ipywidgets slider on the page"]
            _wait(lambda: _widget_output_digest(driver), WIDGET_TIMEOUT_S, "the widget showed no output")
            before = _widget_output_digest(driver)
            handle = handles[0]
            driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", handle)
            driver.execute_script(_WATCH_KERNEL_JS)
            handle.click()
            handle.send_keys(Keys.ARROW_RIGHT)
            handle.send_keys(Keys.ARROW_RIGHT)
            # The slider's callback runs in the kernel, whose outputs arrive before it reports
            # idle again: once it has, the output has changed or never will.
            _wait(
                lambda: (
                    driver.execute_script("return window.__labCheckIdleAgain;")
                    or _widget_output_digest(driver) not in (before, "")
                ),
                WIDGET_TIMEOUT_S,
                "the kernel did not answer the slider",
            )
            time.sleep(1.0)  # let the page draw what arrived
            changed = _widget_output_digest(driver) != before
            print(f"moved the first slider: its output {'changed' if changed else 'did NOT change'}")
            if not changed:
                failures.append("the widget's output did not change when the slider moved")
            state = driver.execute_script(_STATE_JS)
            before_errors = {(i, e) for i, c in enumerate(before_state["cells"]) for e in c["errors"]}
            failures += [
                f"after the slider, cell {i} shows {e}"
                for i, c in enumerate(state["cells"])
                for e in c["errors"]
                if (i, e) not in before_errors
            ]
            return failures
        finally:
            if driver is not None:
                driver.quit()
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("notebook", nargs="?", default=str(ROOT / "book" / "02_quadruped.ipynb"))
    parser.add_argument("--without-myst", action="store_true", help=f"disable {MYST_EXTENSION} (to test the check)")
    args = parser.parse_args(argv)
    notebook = Path(args.notebook).resolve()
    if not notebook.is_file():
        print(f"error: notebook {args.notebook} does not exist", file=sys.stderr)
        return 2
    for tool in (CHROMIUM, CHROMEDRIVER):
        if not Path(tool).exists():
            print(f"error: {tool} is missing (make browser-check installs Debian's chromium)", file=sys.stderr)
            return 2
    try:
        failures = check(notebook, without_myst=args.without_myst)
    except (RuntimeError, TimeoutError) as err:
        print(f"FAIL: {err}")
        return 1
    for failure in failures:
        print(f"FAIL: {failure}")
    print("lab check: " + ("passed" if not failures else f"{len(failures)} failures"))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
