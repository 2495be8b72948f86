"""How fast the book's live player runs: ``python -m quadlab.bench player`` (quadlab/bench.py).

Four measurements, each against the target issue 31 set:

- **Node.js**: the player's stepping code (``book/_static/player/sim.js``, run headless by
  ``scripts/player_rollout.js``) for 1000 control steps (50 simulated seconds) of every exported
  policy; simulated time over the wall time of the stepping, the best of ``rounds``. Target: at
  least 10x real time.
- **Chromium**: the same steps, in headless Chromium on a page opened from ``file://``, timed
  in the page. Target: at least 10x real time.
- **Two players drawing**: a page with two players (trot map beside gallop map) playing in real
  time; frames drawn per second of wall time, each player's, over ``seconds``. Target: 60 frames
  per second (headless Chromium draws at most 60 a second, as a 60 Hz screen; at least 57
  measured counts as holding it). Each player's mean time per frame in its script (stepping and
  drawing, ``frame_work_ms``) says how much of the 16.7 ms a frame has it uses, whatever the
  machine's load.
- **First frame**: from pressing play on a freshly opened page (MuJoCo not yet loaded: its
  11 MB script is read and compiled then) to the first frame drawn. Target: at most 3 s.

The pages are laid out in a temporary folder as in the built book (``_static/player`` beside
``_static/offline/mujoco``), from the book's exported policies (``make player-policies``), or,
where those are missing, from the shipped results exported here.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

from quadlab.web.play import STATIC

REPO = STATIC.parents[1]
ROLLOUT = REPO / "scripts" / "player_rollout.js"
MUJOCO = STATIC / "offline" / "mujoco" / "mujoco_wasm.js"
CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")
#: The targets (issue 31, "Fast enough").
TARGET_REAL_TIME = 10.0
TARGET_FPS = 60.0
TARGET_FIRST_FRAME_S = 3.0
#: The two players of the drawing and first-frame pages: SAC's trot map beside its gallop map.
PAIR = ("trot-v3-default-s0-5cdf492e", "gallop-v3-default-s0-3706c11a")

__all__ = ["bench_chromium", "bench_drawing", "bench_node", "bench_player"]


def _layout(into: Path) -> tuple[Path, list[dict[str, Any]]]:
    """``into/_static`` as in the built book; returns it and the catalogue's entries."""
    static = into / "_static"
    (static / "player").mkdir(parents=True)
    for name in ("player.js", "sim.js"):
        shutil.copy(STATIC / "player" / name, static / "player" / name)
    policies = STATIC / "player" / "policies"
    if (policies / "index.js").is_file():
        shutil.copytree(policies, static / "player" / "policies")
    else:
        from quadlab.analysis.shipped import results_root
        from quadlab.web.export import export_runs, player_runs

        export_runs(player_runs(results_root()), static / "player" / "policies")
    if not MUJOCO.is_file():
        raise SystemExit(f"{MUJOCO} is missing: run python scripts/fetch_web_assets.py (make web-assets)")
    (static / "offline" / "mujoco").mkdir(parents=True)
    shutil.copy(MUJOCO, static / "offline" / "mujoco" / "mujoco_wasm.js")
    entries = []
    key = '"] = '  # each line: (globalThis.QUADLAB_POLICY_INDEX = ... || {})["<id>"] = {...};
    for line in (static / "player" / "policies" / "index.js").read_text().splitlines():
        entries.append(json.loads(line[line.index(key) + len(key) :].rstrip().rstrip(";")))
    return static, entries


def bench_node(static: Path, entries: list[dict[str, Any]], rounds: int = 2) -> dict[str, dict[str, float]]:
    """Simulated over wall seconds of 1000 control steps of each policy in Node.js (best round)."""
    node = shutil.which("node")
    if node is None:
        raise SystemExit("node (Node.js) is not installed")
    folder = static / "player" / "policies"
    jobs = [{"label": e["id"], "file": str(folder / e["file"]), "steps": 1000} for _ in range(rounds) for e in entries]
    spec = static.parent / "jobs.json"
    spec.write_text(json.dumps(jobs))
    done = subprocess.run(
        [node, str(ROLLOUT), "--mujoco", str(static / "offline/mujoco/mujoco_wasm.js"), "--jobs", str(spec)],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise SystemExit(f"player_rollout.js failed: {done.stderr.strip()}")
    out: dict[str, dict[str, float]] = {}
    for row in map(json.loads, done.stdout.splitlines()):
        best = out.setdefault(row["label"], {"sim_s": float("inf"), "sim_time_s": row["sim_time_s"]})
        best["sim_s"] = min(best["sim_s"], row["sim_s"])
    for row in out.values():
        row["x_real_time"] = row["sim_time_s"] / row["sim_s"]
    return out


def _driver(width: int = 1280, height: int = 900):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        raise SystemExit("Chromium and chromedriver are not installed (make browser-deps installs them)")
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", f"--window-size={width},{height}"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.set_script_timeout(600)
    return driver


_STEP_JS = """
const [ids, rounds, done] = [arguments[0], arguments[1], arguments[arguments.length - 1]];
(async () => {
  const mujoco = await globalThis.loadMujoco();
  const out = {};
  for (let r = 0; r < rounds; r++) {
    for (const id of ids) {
      const sim = new QuadlabSim.Simulation(mujoco, QUADLAB_POLICIES[id]);
      sim.reset(0);
      const t = performance.now();
      const n = sim.run(1000);
      const s = (performance.now() - t) / 1000;
      sim.dispose();
      const best = out[id] || (out[id] = {sim_s: Infinity, sim_time_s: n * sim.dt});
      best.sim_s = Math.min(best.sim_s, s);
    }
  }
  return out;
})().then(done, (e) => done({error: String(e && e.message || e)}));
"""


def bench_chromium(static: Path, entries: list[dict[str, Any]], rounds: int = 2) -> dict[str, dict[str, float]]:
    """The same steps in headless Chromium, from file:// (best round of each policy)."""
    scripts = ["../offline/mujoco/mujoco_wasm.js", "sim.js", *(f"policies/{e['file']}" for e in entries)]
    page = static / "player" / "bench-steps.html"
    page.write_text(
        '<!DOCTYPE html><html><head><meta charset="utf-8"><title>steps</title>'
        + "".join(f'<script src="{s}"></script>' for s in scripts)
        + "</head><body></body></html>"
    )
    driver = _driver()
    try:
        driver.get(page.as_uri())
        out = driver.execute_async_script(_STEP_JS, [e["id"] for e in entries], rounds)
    finally:
        driver.quit()
    if "error" in out:
        raise SystemExit(f"the player's steps failed in Chromium: {out['error']}")
    for row in out.values():
        row["x_real_time"] = row["sim_time_s"] / row["sim_s"]
    return out


_STATE_JS = """
return {now: performance.now(), players: Array.from(document.querySelectorAll('.quadlab-player'))
  .map(r => Object.assign({}, r.dataset))};
"""


def bench_drawing(static: Path, seconds: float = 10.0) -> dict[str, Any]:
    """Two players on a freshly opened page: the first frame after play, then frames per second."""
    from selenium.webdriver.common.by import By

    players = "".join(f'<div class="quadlab-player" data-policy="{run_id}"></div>' for run_id in PAIR)
    page = static / "player" / "bench-pair.html"
    page.write_text(
        '<!DOCTYPE html><html><head><meta charset="utf-8"><title>pair</title></head><body style="width:1100px">'
        f'<div class="quadlab-players">{players}</div><script src="player.js"></script></body></html>'
    )
    driver = _driver()
    try:
        driver.get(page.as_uri())
        deadline = time.time() + 30
        while time.time() < deadline and not driver.execute_script(
            "return window.QuadlabPlayer && QuadlabPlayer.players.length === 2"
        ):
            time.sleep(0.1)
        for button in driver.find_elements(By.CSS_SELECTOR, ".quadlab-player .qp-play"):
            button.click()
        deadline = time.time() + 120
        state = driver.execute_script(_STATE_JS)
        while time.time() < deadline and not all("firstFrameMs" in p for p in state["players"]):
            time.sleep(0.1)
            state = driver.execute_script(_STATE_JS)
        time.sleep(1.0)  # let the second player's first frames pass
        first = driver.execute_script(_STATE_JS)
        time.sleep(seconds)
        last = driver.execute_script(_STATE_JS)
        errors = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    finally:
        driver.quit()
    wall = (last["now"] - first["now"]) / 1000
    rows = []
    for a, b in zip(first["players"], last["players"]):
        rows.append(
            {
                "run_id": b.get("runId"),
                "state": b.get("state"),
                "error": b.get("error"),
                "first_frame_s": float(b.get("firstFrameMs", "nan")) / 1000,
                "fps": (int(b["frames"]) - int(a["frames"])) / wall,
                "frame_work_ms": float(b.get("frameWorkMs", "nan")),
                "clock_x_real_time": (float(b.get("simTime", 0)) - float(a.get("simTime", 0))) / wall,
            }
        )
    return {"seconds": wall, "players": rows, "console_errors": errors}


def bench_player(rounds: int = 2, seconds: float = 10.0) -> dict[str, Any]:
    """All four measurements (see the module's docstring), with the targets and whether each is met."""
    with tempfile.TemporaryDirectory(prefix="quadlab-bench-player-") as tmp:
        static, entries = _layout(Path(tmp))
        node = bench_node(static, entries, rounds)
        chromium = bench_chromium(static, entries, rounds)
        drawing = bench_drawing(static, seconds)
    first = drawing["players"][0]["first_frame_s"]  # the player pressed first loads MuJoCo
    met = {
        "node_x_real_time": min(r["x_real_time"] for r in node.values()) >= TARGET_REAL_TIME,
        "chromium_x_real_time": min(r["x_real_time"] for r in chromium.values()) >= TARGET_REAL_TIME,
        "fps_two_players": min(p["fps"] for p in drawing["players"]) >= TARGET_FPS * 0.95,
        "first_frame_s": first <= TARGET_FIRST_FRAME_S,
    }
    return {
        "node": node,
        "chromium": chromium,
        "drawing": drawing,
        "first_frame_s": first,
        "targets": {
            "x_real_time": TARGET_REAL_TIME,
            "fps": TARGET_FPS,
            "first_frame_s": TARGET_FIRST_FRAME_S,
        },
        "met": met,
    }
