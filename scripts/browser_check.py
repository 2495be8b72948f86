#!/usr/bin/env python3
"""Open every built chapter of the book in headless Chromium and check that it works.

Usage: python scripts/browser_check.py [_build/html] [--page book/01_introduction.html ...]

The built HTML folder is served by Python's http.server on 127.0.0.1 (a free port, in a
background thread) and each chapter page is opened with Debian's Chromium through
selenium. A page fails when

- the browser console holds a SEVERE message,
- the page loads a script, stylesheet, image, video or frame from another site (the book
  must read offline: MathJax, RequireJS and the widget manager are served from
  ``_static/offline``, see scripts/fetch_web_assets.py),
- its math is not typeset by MathJax, or MathJax reports a TeX error in it,
- it holds widget views that the widget manager did not render,
- an <img> did not load (naturalWidth == 0),
- a <video> reports an error or does not reach readyState >= 1 (metadata loaded) in time,
- a cell shows an error output (a traceback) in the page,
- a same-site link or resource (href/src) does not answer with HTTP 200,
- it holds live players (``book/_static/player``) and, opened again from ``file://`` (as a
  reader opens a copy of the book on disk) with each play button pressed, a player does not
  start, its clock does not keep the wall clock's pace within 10 %, its robot does not advance
  at its policy's speed within 10 % (the speed Python recorded from the same start, after its
  first 2.5 s), it shows an error, the console holds a SEVERE message, or the page requests
  anything outside ``file://``.

One line per page is printed, and a full-page PNG screenshot of each page is written to
_build/screenshots/ (next to the html folder) for humans to look at. Exit status: 0 when
every page passes, 1 when a check failed, 2 when the check could not run at all.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import re
import shutil
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
PAGE_LOAD_TIMEOUT_S = 60
MEDIA_TIMEOUT_S = 20
WINDOW = (1280, 900)
MAX_SCREENSHOT_HEIGHT = 12000
#: A chapter page scrolls at most this far at the check's window width: short pages, one idea
#: per section (issue 29).
MAX_CHAPTER_HEIGHT = 16_000
#: The live players' check: simulated seconds before the speed is measured (Python's recorded
#: trace, which gives the policy's speed, starts there), the wall seconds it is measured over,
#: and the largest relative error allowed in the clock's pace and in the speed.
PLAYER_WARMUP_S = 2.5
PLAYER_WINDOW_S = 5.0
PLAYER_TOLERANCE = 0.10
PLAYER_START_TIMEOUT_S = 60
#: How long a page's players may take to appear once it has loaded (player.js reads a few kB).
PLAYER_LOAD_TIMEOUT_S = 15


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 - signature fixed by the base class
        pass


class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def handle_error(self, request, client_address):
        # The browser drops connections it no longer needs (a page left before every
        # byte of a resource was sent); that is not an error of the book.
        if isinstance(sys.exc_info()[1], (BrokenPipeError, ConnectionResetError)):
            return
        super().handle_error(request, client_address)


def serve(root: Path) -> tuple[http.server.ThreadingHTTPServer, str]:
    handler = functools.partial(_QuietHandler, directory=str(root))
    server = _Server(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, name="http", daemon=True).start()
    host, port = server.server_address[:2]
    return server, f"http://{host}:{port}/"


def toc_pages(repo: Path) -> list[str]:
    """Chapter pages named in _toc.yml, as paths relative to the html folder."""
    toc = repo / "_toc.yml"
    if not toc.exists():
        return []
    import yaml

    data = yaml.safe_load(toc.read_text())
    files: list[str] = []

    def walk(node):
        if isinstance(node, dict):
            for key in ("root", "file"):
                if isinstance(node.get(key), str):
                    files.append(node[key])
            for value in node.values():
                if isinstance(value, (list, dict)):
                    walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(data)
    return [re.sub(r"\.(ipynb|md|rst)$", "", f) + ".html" for f in files]


def make_driver(profile: Path, network_log: bool = False):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        "--mute-audio",
        f"--window-size={WINDOW[0]},{WINDOW[1]}",
        f"--user-data-dir={profile}",
    ):
        options.add_argument(arg)
    # network_log: Chromium's performance log too, whose Network events list every request
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", **({"performance": "ALL"} if network_log else {})})
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(PAGE_LOAD_TIMEOUT_S)
    driver.set_script_timeout(MEDIA_TIMEOUT_S + 10)
    return driver


_IMAGES_JS = """
const done = arguments[arguments.length - 1];
const imgs = Array.from(document.images);
imgs.forEach(i => { i.loading = 'eager'; });
const deadline = Date.now() + arguments[0] * 1000;
(function poll() {
  if (imgs.every(i => i.complete) || Date.now() > deadline) {
    done(imgs.map(i => ({src: i.currentSrc || i.src, w: i.naturalWidth, complete: i.complete})));
  } else { setTimeout(poll, 100); }
})();
"""

_VIDEOS_JS = """
const done = arguments[arguments.length - 1];
const vids = Array.from(document.querySelectorAll('video'));
vids.forEach(v => {
  if (v.readyState < 1 && !v.error) { v.preload = 'metadata'; v.load(); }
});
const deadline = Date.now() + arguments[0] * 1000;
(function poll() {
  const settled = vids.every(v => v.error || v.readyState >= 1);
  if (settled || Date.now() > deadline) {
    done(vids.map(v => {
      const source = v.querySelector('source');
      return {src: v.currentSrc || v.src || (source ? source.src : ''),
              readyState: v.readyState,
              error: v.error ? ('code ' + v.error.code + ' ' + (v.error.message || '')) : null};
    }));
  } else { setTimeout(poll, 100); }
})();
"""

_LINKS_JS = """
return Array.from(document.querySelectorAll('[href], [src]'))
  .map(e => e.href || e.src).filter(u => typeof u === 'string');
"""

# Resources the page loads (not hyperlinks, which may point anywhere).
_RESOURCES_JS = """
const urls = [];
document.querySelectorAll('script[src], img[src], video[src], source[src], iframe[src], embed[src]')
  .forEach(e => urls.push(e.src));
document.querySelectorAll('link[href]').forEach(e => {
  if (/stylesheet|preload|icon|modulepreload/.test(e.rel)) urls.push(e.href);
});
return urls.filter(u => typeof u === 'string' && !u.startsWith('data:'));
"""

# Wait for MathJax to finish typesetting, then count the math Sphinx wrote into the page
# (.math spans and divs), what MathJax rendered, and the TeX errors it shows.
_MATH_JS = """
const done = arguments[arguments.length - 1];
const report = () => done({
  math: document.querySelectorAll('.math').length,
  rendered: document.querySelectorAll('.math mjx-container, mjx-container.MathJax').length,
  errors: Array.from(document.querySelectorAll('mjx-merror')).map(e =>
    (e.getAttribute('data-mjx-error') || e.textContent || '').slice(0, 120)),
  mathjax: !!(window.MathJax && window.MathJax.startup),
});
const deadline = Date.now() + arguments[0] * 1000;
(function poll() {
  const mj = window.MathJax;
  if (mj && mj.startup && mj.startup.promise) {
    mj.startup.promise.then(report, report);
  } else if (Date.now() > deadline) { report(); } else { setTimeout(poll, 100); }
})();
"""

_WIDGETS_JS = """
return {views: document.querySelectorAll('script[type="application/vnd.jupyter.widget-view+json"]').length,
        rendered: document.querySelectorAll('.jupyter-widgets, .widget-container, .jupyter-widget').length};
"""

# Text of the page outside code, and the reading-time line (book/_ext/chapter_times.py).
_PROSE_JS = """
const main = document.querySelector('main') || document.body;
const copy = main.cloneNode(true);
copy.querySelectorAll('pre, code, .cell_input, .cell_output, script, style').forEach(e => e.remove());
const times = document.querySelector('p.chapter-times');
// Literal blocks outside code cells: prose that a broken fence turned into a code block.
const blocks = Array.from(main.querySelectorAll('pre'))
  .filter(p => !p.closest('.cell_input, .cell_output')).map(p => p.textContent);
return {text: copy.textContent, blocks: blocks, times: times ? times.textContent : null};
"""

# MyST that a reader must never see as text: a role or a directive fence the build printed.
RAW_MYST = re.compile(r"\{(?:glue|doc|ref|term|cite|numref|eq)(?::[a-z]+)?\}`|^\s*(?:`{3,}|:{3,})\{\w", re.M)
RAW_ROLE = re.compile(r"\{(?:glue|doc|ref|term|cite|numref)(?::[a-z]+)?\}`")
CHAPTER_PAGE = re.compile(r"^book/\d\d_")

_ERROR_OUTPUTS_JS = """
return Array.from(document.querySelectorAll('.cell_output .output.traceback, .cell_output .output.error'))
  .map(e => e.innerText.slice(0, 300));
"""


# The live players of a page (book/_static/player/player.js publishes each one's state on its
# root element) and the page's clock.
_PLAYERS_JS = """
return {
  roots: document.querySelectorAll('.quadlab-player').length,
  started: window.QuadlabPlayer ? QuadlabPlayer.players.length : null,
  players: Array.from(document.querySelectorAll('.quadlab-player')).map(r => Object.assign({}, r.dataset)),
  now: performance.now(),
};
"""
_RESOURCE_URLS_JS = "return performance.getEntriesByType('resource').map(e => e.name);"


def _requested(driver) -> set[str]:
    """The URLs the page requested (Chromium's performance log, as make_driver's network_log)."""
    import json

    urls = set()
    for entry in driver.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message["method"] == "Network.requestWillBeSent":
            urls.add(message["params"]["request"]["url"])
    return urls


def check_players(driver, html_dir: Path, page: str) -> tuple[list[str], str]:
    """Open ``page`` from ``file://``, press every play button, and measure each robot over
    :data:`PLAYER_WINDOW_S` of wall time once it has run :data:`PLAYER_WARMUP_S` simulated
    seconds. Returns the failures and a one-line summary."""
    from selenium.common.exceptions import WebDriverException
    from selenium.webdriver.common.by import By

    failures: list[str] = []
    driver.get_log("browser"), driver.get_log("performance")  # drop what came before
    driver.get((html_dir / page).as_uri())
    deadline = time.time() + PLAYER_LOAD_TIMEOUT_S
    state = driver.execute_script(_PLAYERS_JS)
    while time.time() < deadline and state["started"] != state["roots"]:
        time.sleep(0.2)
        state = driver.execute_script(_PLAYERS_JS)
    if state["started"] != state["roots"]:
        return [f"{state['roots']} live players, but the players did not start (is player.js loaded?)"], ""
    try:
        for button in driver.find_elements(By.CSS_SELECTOR, ".quadlab-player .qp-play"):
            driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", button)
            button.click()
    except WebDriverException as err:
        return [f"could not press a player's play button: {str(err).splitlines()[0]}"], ""

    def ready(s) -> bool:
        return all(p.get("state") == "error" or float(p.get("simTime", 0)) >= PLAYER_WARMUP_S for p in s["players"])

    deadline = time.time() + PLAYER_START_TIMEOUT_S
    state = driver.execute_script(_PLAYERS_JS)
    while time.time() < deadline and not ready(state):
        time.sleep(0.2)
        state = driver.execute_script(_PLAYERS_JS)
    first = state
    if ready(first):
        time.sleep(PLAYER_WINDOW_S)
    last = driver.execute_script(_PLAYERS_JS)
    driver.execute_script("QuadlabPlayer.players.forEach(p => p.pause());")
    wall = (last["now"] - first["now"]) / 1000
    summary = []
    for k, (a, b) in enumerate(zip(first["players"], last["players"])):
        name = f"player {k + 1} ({b.get('runId', '?')})"
        if b.get("error") or b.get("state") != "playing":
            failures.append(f"{name}: {b.get('error') or 'state ' + str(b.get('state'))} (it did not play)")
            continue
        if float(a.get("simTime", 0)) < PLAYER_WARMUP_S:
            failures.append(f"{name}: not {PLAYER_WARMUP_S} simulated seconds within {PLAYER_START_TIMEOUT_S} s")
            continue
        rate = float(b.get("rate", 1))
        pace = (float(b["simTime"]) - float(a["simTime"])) / wall / rate
        line = f"{name}: clock at {pace:.2f} x real time"
        if abs(pace - 1) > PLAYER_TOLERANCE:
            failures.append(f"{name}: its clock ran at {pace:.2f} x the wall clock's pace (within 10 % of 1 asked)")
        if "policySpeed" in b and "motorsOff" not in b:
            speed, expected = (float(b["distance"]) - float(a["distance"])) / wall, float(b["policySpeed"]) * rate
            line += f", {speed:.2f} m/s against the policy's {expected:.2f} m/s"
            if abs(speed / expected - 1) > PLAYER_TOLERANCE:
                failures.append(
                    f"{name}: advanced at {speed:.2f} m/s over {wall:.1f} s, the policy's speed is {expected:.2f} m/s "
                    f"({speed / expected - 1:+.0%}, within 10 % asked)"
                )
        if "firstFrameMs" in b:
            line += f", first frame {float(b['firstFrameMs']) / 1000:.1f} s after play"
        summary.append(line)
    for entry in driver.get_log("browser"):
        if entry.get("level") == "SEVERE":
            failures.append(f"console error (from file://): {short(entry.get('message', ''), 300)}")
    local = ("file:", "data:", "blob:")
    urls = _requested(driver) | set(driver.execute_script(_RESOURCE_URLS_JS))
    for url in sorted(u for u in urls if not u.startswith(local)):
        failures.append(f"a request left file://: {short(url)}")
    return failures, "; ".join(summary)


def short(url: str, limit: int = 90) -> str:
    if url.startswith("data:"):
        return url[:40] + "..."
    return url if len(url) <= limit else url[: limit - 3] + "..."


def check_link(url: str, cache: dict[str, str | None]) -> str | None:
    """None if the same-site URL answers 200, else a reason."""
    key = urllib.parse.urldefrag(url)[0]
    if key in cache:
        return cache[key]
    try:
        with urllib.request.urlopen(key, timeout=10) as response:
            reason = None if response.status == 200 else f"HTTP {response.status}"
    except urllib.error.HTTPError as err:
        reason = f"HTTP {err.code}"
    except (urllib.error.URLError, OSError) as err:
        reason = str(err)
    cache[key] = reason
    return reason


def full_page_screenshot(driver, path: Path) -> None:
    height = driver.execute_script(
        "return Math.max(document.body.scrollHeight, document.documentElement.scrollHeight);"
    )
    height = int(min(max(height, WINDOW[1]), MAX_SCREENSHOT_HEIGHT))
    try:
        driver.execute_cdp_cmd(
            "Emulation.setDeviceMetricsOverride",
            {"width": WINDOW[0], "height": height, "deviceScaleFactor": 1, "mobile": False},
        )
        driver.save_screenshot(str(path))
    finally:
        driver.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})


def check_page(driver, base: str, page: str, shots: Path, link_cache: dict) -> list[str]:
    from selenium.common.exceptions import TimeoutException, WebDriverException
    from selenium.webdriver.support.ui import WebDriverWait

    failures: list[str] = []
    url = urllib.parse.urljoin(base, page)
    driver.get_log("browser")  # drop anything left over from the previous page
    try:
        driver.get(url)
        WebDriverWait(driver, PAGE_LOAD_TIMEOUT_S).until(
            lambda d: d.execute_script("return document.readyState") == "complete"
        )
    except (TimeoutException, WebDriverException) as err:
        return [f"page did not load within {PAGE_LOAD_TIMEOUT_S} s: {str(err).splitlines()[0]}"]
    time.sleep(1.0)  # let deferred scripts run and report

    images = driver.execute_async_script(_IMAGES_JS, MEDIA_TIMEOUT_S)
    for img in images:
        if not img["w"]:
            failures.append(f"image did not load: {short(img['src'])}")
    videos = driver.execute_async_script(_VIDEOS_JS, MEDIA_TIMEOUT_S)
    for vid in videos:
        print(
            f"    video {short(vid['src'])}: readyState {vid['readyState']}"
            + (f", error {vid['error']}" if vid["error"] else "")
        )
        if vid["error"]:
            failures.append(f"video error ({vid['error']}): {short(vid['src'])}")
        elif vid["readyState"] < 1:
            failures.append(f"video did not load metadata within {MEDIA_TIMEOUT_S} s: {short(vid['src'])}")
    for text in driver.execute_script(_ERROR_OUTPUTS_JS):
        failures.append(f"error output in page: {text!r}")

    prose = driver.execute_script(_PROSE_JS)
    raw = sorted({m.group(0).strip() for m in RAW_MYST.finditer(prose["text"])})
    if raw:
        failures.append(f"raw MyST printed as text: {', '.join(raw[:5])}")
    roles = sorted({m.group(0) for block in prose["blocks"] for m in RAW_ROLE.finditer(block)})
    if roles:
        failures.append(f"a code block shows MyST roles (prose caught in a broken fence?): {', '.join(roles[:5])}")
    if CHAPTER_PAGE.match(page) and not (prose["times"] and "minutes to read" in prose["times"]):
        failures.append("no reading-time line under the chapter's title (book/_ext/chapter_times.py)")

    site = urllib.parse.urlsplit(base).netloc
    for resource in sorted(set(driver.execute_script(_RESOURCES_JS))):
        if urllib.parse.urlsplit(resource).netloc not in ("", site):
            failures.append(f"loads a resource from another site (not offline): {short(resource)}")
    math = driver.execute_async_script(_MATH_JS, MEDIA_TIMEOUT_S)
    if math["math"] and not math["mathjax"]:
        failures.append(f"{math['math']} math elements but MathJax did not start")
    elif math["rendered"] < math["math"]:
        failures.append(f"MathJax typeset {math['rendered']} of {math['math']} math elements")
    for error in math["errors"]:
        failures.append(f"MathJax error: {error!r}")
    widgets = driver.execute_script(_WIDGETS_JS)
    if widgets["views"]:
        time.sleep(0.5)
        widgets = driver.execute_script(_WIDGETS_JS)
        if not widgets["rendered"]:
            failures.append(f"{widgets['views']} widget views, none rendered by the widget manager")

    links = sorted(
        {
            urllib.parse.urldefrag(u)[0]
            for u in driver.execute_script(_LINKS_JS)
            if urllib.parse.urlsplit(u).netloc == site
        }
    )
    for link in links:
        reason = check_link(link, link_cache)
        if reason:
            failures.append(f"broken same-site link ({reason}): {short(link)}")

    time.sleep(0.2)
    errors = 0
    for entry in driver.get_log("browser"):
        if entry.get("level") == "SEVERE":
            errors += 1
            failures.append(f"console error: {short(entry.get('message', ''), 300)}")

    # Page height at the check's window width.
    height = driver.execute_script(
        "return Math.max(document.body.scrollHeight, document.documentElement.scrollHeight);"
    )
    if CHAPTER_PAGE.match(page) and height > MAX_CHAPTER_HEIGHT:
        failures.append(f"a chapter page {height} px tall at {WINDOW[0]} px (at most {MAX_CHAPTER_HEIGHT:,} px)")
    shot = shots / (page.replace("/", "__").removesuffix(".html") + ".png")
    try:
        full_page_screenshot(driver, shot)
    except WebDriverException as err:
        print(f"    (no screenshot: {str(err).splitlines()[0]})")
    status = "ok" if not failures else "FAIL"
    print(
        f"{status:4} {page}: {len(images)} images, {len(videos)} videos, "
        f"{math['rendered']}/{math['math']} math typeset, {widgets['views']} widget views, "
        f"{len(links)} same-site links, {errors} console errors, {height} px tall"
    )
    return failures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("html_dir", nargs="?", default="_build/html", type=Path)
    parser.add_argument(
        "--page",
        action="append",
        default=[],
        help="page to check, relative to html_dir (repeatable; default: all "
        "top-level book/*.html pages, which must include every toc entry)",
    )
    parser.add_argument(
        "--screenshots", type=Path, default=None, help="folder for PNG screenshots (default: <html_dir>/../screenshots)"
    )
    args = parser.parse_args(argv)

    html_dir: Path = args.html_dir.resolve()
    if not (html_dir / "index.html").exists():
        print(f"error: {html_dir} has no index.html; build the book first (make book)", file=sys.stderr)
        return 2
    for binary, package in ((CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")):
        if not Path(binary).exists():
            print(
                f"error: {binary} is missing; install the Debian packages with\n"
                f"  apt-get install -y chromium chromium-driver\n"
                f"(make browser-check does this), missing package: {package}",
                file=sys.stderr,
            )
            return 2
    try:
        import selenium  # noqa: F401
    except ImportError:
        print("error: selenium is not installed in this Python", file=sys.stderr)
        return 2

    failures: dict[str, list[str]] = {}
    pages = list(args.page)
    if not pages:
        pages = sorted(p.relative_to(html_dir).as_posix() for p in (html_dir / "book").glob("*.html"))
        repo = Path(__file__).resolve().parent.parent
        for expected in toc_pages(repo):
            if not (html_dir / expected).exists():
                failures.setdefault(expected, []).append("page listed in _toc.yml was not built")
    if not pages:
        print(f"error: no book/*.html pages under {html_dir}", file=sys.stderr)
        return 2

    shots = (args.screenshots or html_dir.parent / "screenshots").resolve()
    shots.mkdir(parents=True, exist_ok=True)
    server, base = serve(html_dir)
    profile = Path(tempfile.mkdtemp(prefix="quadlab-chromium-"))
    driver = None
    try:
        from selenium.common.exceptions import WebDriverException

        try:
            driver = make_driver(profile, network_log=True)
        except WebDriverException as err:
            print(f"error: could not start Chromium through chromedriver: {err}", file=sys.stderr)
            return 2
        print(
            f"serving {html_dir} at {base}; checking {len(pages)} pages "
            f"(Chromium {driver.capabilities.get('browserVersion', '?')})"
        )
        link_cache: dict[str, str | None] = {}
        for page in pages:
            page_failures = check_page(driver, base, page, shots, link_cache)
            if page_failures:
                failures.setdefault(page, []).extend(page_failures)
        driver.get_log("performance")  # the pages above, served by http: not the file:// check's
        for page in pages:
            if 'class="quadlab-player' not in (html_dir / page).read_text(errors="replace"):
                continue
            player_failures, summary = check_players(driver, html_dir, page)
            print(f"{'ok' if not player_failures else 'FAIL':4} {page} from file://, players pressed: {summary or '-'}")
            if player_failures:
                failures.setdefault(page, []).extend(player_failures)
    finally:
        if driver is not None:
            driver.quit()
        server.shutdown()
        server.server_close()
        shutil.rmtree(profile, ignore_errors=True)

    print(f"screenshots in {shots}")
    if failures:
        print(f"\nbrowser check FAILED on {len(failures)} page(s):")
        for page, items in failures.items():
            for item in items:
                print(f"  {page}: {item}")
        return 1
    print(f"browser check passed: {len(pages)} pages")
    return 0


if __name__ == "__main__":
    sys.exit(main())
