#!/usr/bin/env python3
"""Run a chapter in real JupyterLab in headless Chromium, move a widget slider, check the output.

Usage: python scripts/lab_check.py [book/02_quadruped.ipynb]

What a student does in class, done by a browser: JupyterLab is started on 127.0.0.1 with a
random token (quick mode, this environment's kernel), the chapter is opened in Debian's
Chromium through selenium and run cell by cell (JupyterLab's own "run all cells" command),
then the first ipywidgets slider on the page is moved with the keyboard. The check fails
when the notebook does not finish, any cell ends with an error output, the page shows no
slider, or the widget's output does not change after the slider moved. One line per step is
printed; exit status 0 when all pass, 1 when a check failed, 2 when it could not run.
"""

from __future__ import annotations

import argparse
import hashlib
import os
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
START_TIMEOUT_S = 90
RUN_TIMEOUT_S = 600
WIDGET_TIMEOUT_S = 60

# JavaScript run in the page; window.jupyterapp exists because of expose_app_in_browser.
_STATE_JS = """
const nb = window.jupyterapp && window.jupyterapp.shell.currentWidget;
if (!nb || !nb.content || !nb.context || !nb.context.sessionContext.session) { return null; }
const kernel = nb.context.sessionContext.session.kernel;
const cells = [];
for (const cell of nb.content.widgets) {
  const m = cell.model;
  if (m.type !== 'code') { continue; }
  const outputs = m.outputs ? m.outputs.toJSON() : [];
  cells.push({count: m.executionCount, errors: outputs.filter(o => o.output_type === 'error')
              .map(o => o.ename + ': ' + o.evalue)});
}
return {status: kernel ? kernel.status : 'none', cells: cells,
        busy: document.querySelectorAll('.jp-InputArea-prompt').length > 0 &&
              Array.from(document.querySelectorAll('.jp-InputArea-prompt'))
                   .some(p => p.textContent.includes('*'))};
"""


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
            time.sleep(1)
    raise RuntimeError(f"JupyterLab did not answer at {url} within {START_TIMEOUT_S} s")


def _wait(probe: Callable[[], Any], timeout: float, what: str) -> Any:
    """Call ``probe`` once a second until it returns something truthy; return that."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = probe()
        if value:
            return value
        time.sleep(1)
    raise TimeoutError(f"{what} within {timeout:.0f} s")


def _state(driver) -> dict | None:
    """The open notebook's kernel status and its code cells' counts and errors (None while
    no notebook with a kernel session is open)."""
    return driver.execute_script(_STATE_JS)


def _finished(state: dict | None) -> dict | None:
    """``state`` once a run-all has ended: the kernel idle, no cell queued or running, and
    every code cell run or one stopped with an error (run-all stops there)."""
    if state is None or state["status"] != "idle" or state["busy"]:
        return None
    cells = state["cells"]
    done = all(c["count"] is not None for c in cells) or any(c["errors"] for c in cells)
    return state if done else None


# The rendered content of the first widget output area ("" while it is empty or absent).
_OUTPUT_JS = (
    "(() => { const o = document.querySelector('.widget-output, .jupyter-widgets-output-area');"
    " return o ? o.innerText + Array.from(o.querySelectorAll('img')).map(i => i.src).join('') : ''; })()"
)


def _widget_output_digest(driver) -> str:
    content = driver.execute_script(f"return {_OUTPUT_JS};")
    return hashlib.sha256(content.encode()).hexdigest() if content else ""


def check(notebook: Path) -> list[str]:
    """Run the check; return the failures (empty when everything passed)."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    port, token = _free_port(), secrets.token_hex(16)
    env = {**os.environ, "QUADLAB_QUICK": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    lab = Path(sys.executable).with_name("jupyter")
    with tempfile.TemporaryDirectory(prefix="lab-check-") as tmp:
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
                f"--ServerApp.runtime_dir={tmp}/runtime",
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
            print(f"JupyterLab answers on {base}")
            driver = make_driver(Path(tmp) / "profile")
            driver.get(f"{base}/lab/tree/{notebook.name}?token={token}")
            _wait(lambda: _state(driver), START_TIMEOUT_S, f"{notebook.name} did not open with a kernel")
            _wait(
                lambda: (_state(driver) or {}).get("status") == "idle",
                START_TIMEOUT_S,
                "the kernel did not become idle",
            )
            driver.execute_script("window.jupyterapp.commands.execute('notebook:run-all-cells');")
            start = time.time()
            state = _wait(lambda: _finished(_state(driver)), RUN_TIMEOUT_S, f"{notebook.name} did not finish running")
            before_state = state
            failures = [f"cell {i} ended with {e}" for i, c in enumerate(state["cells"]) for e in c["errors"]]
            print(f"ran {len(state['cells'])} code cells in {time.time() - start:.0f} s: {len(failures)} errors")
            handles = driver.find_elements(By.CSS_SELECTOR, ".widget-slider .noUi-handle, .widget-slider input")
            if not handles:
                return [*failures, "no ipywidgets slider on the page"]
            _wait(lambda: _widget_output_digest(driver), WIDGET_TIMEOUT_S, "the widget showed no output")
            before = _widget_output_digest(driver)
            handle = handles[0]
            driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", handle)
            handle.click()
            handle.send_keys(Keys.ARROW_RIGHT)
            handle.send_keys(Keys.ARROW_RIGHT)
            deadline = time.time() + WIDGET_TIMEOUT_S
            while time.time() < deadline and _widget_output_digest(driver) in (before, ""):
                time.sleep(1)
            changed = _widget_output_digest(driver) != before
            print(f"moved the first slider: its output {'changed' if changed else 'did NOT change'}")
            if not changed:
                failures.append("the widget's output did not change when the slider moved")
            state = _state(driver)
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
        failures = check(notebook)
    except (RuntimeError, TimeoutError) as err:
        print(f"FAIL: {err}")
        return 1
    for failure in failures:
        print(f"FAIL: {failure}")
    print("lab check: " + ("passed" if not failures else f"{len(failures)} failures"))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
