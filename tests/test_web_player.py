"""The book's player (book/_static/player) is faithful: headless in Node.js, its own stepping
code (sim.js, run by scripts/player_rollout.js) with MuJoCo compiled to WebAssembly (the
vendored mujoco-js) covers the distance Python recorded from the same starting state.

Every policy the book's players offer is run for 1000 control steps (50 s) from its export's
first starting state. The player's float32 sums differ from torch's by about one unit in the
last place (1e-7), and some learned gaits amplify that much: ``--ulp-noise`` moves every action
by one such unit, and a policy whose distance then moves by more than a millimetre is one no
replay can match to a centimetre. The rest, at least six covering both learners, the three
gait maps and a spring variant, must match within 1 cm; the amplifying ones within their own
spread (and every one for the first 2.5 s to 0.1 mm, before rounding has grown). The check
fails for a perturbed weight and for a transposed gait map.

All the rollouts run in one Node.js process (the ``runs`` fixture; MuJoCo loads once), from
exports made once per session (tests/web_exports.py).

In a real browser (Chromium, from file://, no network): the player runs the same steps, and a
browser without WebAssembly gets a readable message instead of a blank canvas.
"""

from __future__ import annotations

import base64
import copy
import json
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import web_exports
from web_exports import export, player_set

from quadlab.runs.config import RunConfig, make_env
from quadlab.web.export import write_export, write_policies

REPO = Path(__file__).resolve().parent.parent
PLAYER = REPO / "book" / "_static" / "player"
ROLLOUT = REPO / "scripts" / "player_rollout.js"
NODE = shutil.which("node")
STEPS = 1000
#: The faithfulness check: the player's distance within 1 cm of Python's recorded rollout.
TOLERANCE_M = 0.01
#: A policy is reproducible to rounding when one-ulp noise moves its distance by less than this.
ROUNDING_M = 0.001
#: The policy the single-policy checks use (SAC's and PPO's gallop, at 3 m/s, default springs).
GALLOP = RunConfig(algo="ppo", gait="gallop").run_id

pytestmark = pytest.mark.skipif(
    NODE is None, reason="node (Node.js) is not installed: the player's stepping code cannot run headless"
)


@pytest.fixture(scope="module")
def mujoco_js() -> Path:
    """The vendored classic-script mujoco-js (tests/web_exports.py finds or unpacks it)."""
    return web_exports.mujoco_js()


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> dict[str, dict]:
    """Every policy the players offer, exported (once per session, tests/web_exports.py) and
    written as .json."""
    if not player_set():
        pytest.skip("the shipped results are not in this checkout")
    folder = tmp_path_factory.mktemp("exports")
    return {
        run_id: {"doc": export(run_id), "file": write_export(export(run_id), folder / f"{run_id}.json")}
        for run_id in player_set()
    }


def _perturbed(doc: dict) -> dict:
    """One weight of 3712 in the first layer moved by 0.1 (their mean magnitude is 0.12)."""
    out = copy.deepcopy(doc)
    weight = out["policy"]["layers"][0]["weight"]
    values = np.frombuffer(base64.b64decode(weight["base64"]), dtype="<f4").copy()
    values[0] += 0.1
    weight["base64"] = base64.b64encode(values.tobytes()).decode()
    return out


def _transposed(doc: dict) -> dict:
    """The gait map's 12 x 6 ``now`` matrix read as if written column by column."""
    out = copy.deepcopy(doc)
    now = np.array(doc["gait"]["now"])
    out["gait"]["now"] = now.T.reshape(now.shape).tolist()
    return out


#: Exports the player must refuse, and the words of its one-line message.
DAMAGES = {
    "unknown-layer": (lambda d: d["policy"]["layers"].insert(1, {"op": "layernorm"}), 'layer 1 is "layernorm"'),
    "map-shape": (lambda d: d["gait"].update(now=d["gait"]["now"][:6]), "gait map now must have 12 rows"),
    "version": (lambda d: d.update(version=99), "export version 99; this player reads version 1"),
    "weight-shape": (
        lambda d: d["policy"]["layers"][0]["weight"].update(shape=[29, 128]),
        "layer 0 weight has shape [29,128]",
    ),
}


def _damaged(doc: dict, name: str) -> dict:
    out = copy.deepcopy(doc)
    DAMAGES[name][0](out)
    return out


def rollouts(mujoco_js: Path, jobs: list[dict], tmp: Path) -> dict[str, dict]:
    """The player's rollouts of ``jobs`` (see scripts/player_rollout.js), all in one Node.js
    process, by label."""
    spec = tmp / "jobs.json"
    spec.write_text(json.dumps([{**job, "file": str(job["file"])} for job in jobs]))
    cmd = [NODE, str(ROLLOUT), "--mujoco", str(mujoco_js), "--jobs", str(spec)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    rows = [json.loads(line) for line in done.stdout.splitlines()]
    assert [r["label"] for r in rows] == [job["label"] for job in jobs], done.stderr
    return {r["label"]: r for r in rows}


@pytest.fixture(scope="module")
def runs(mujoco_js, exported, tmp_path_factory) -> dict[str, dict]:
    """Every rollout this file checks, in one Node.js process (MuJoCo loads once): each
    policy for 1000 steps plainly and under one-ulp noise of two seeds (``spread``: how far
    the noise moves its distance), and the variants the other tests compare (labels)."""
    tmp = tmp_path_factory.mktemp("rollouts")
    jobs = []
    for run_id, e in exported.items():
        jobs.append({"label": run_id, "file": e["file"], "steps": STEPS, "positions": run_id == GALLOP})
        jobs += [{"label": f"{run_id} noise {s}", "file": e["file"], "steps": STEPS, "ulp_noise": s} for s in (1, 2)]
    first = next(iter(exported))
    script = write_export(exported[first]["doc"], tmp / f"{first}.js")
    jobs += [
        {"label": "js", "file": script, "steps": 100},
        {"label": "json", "file": exported[first]["file"], "steps": 100},
    ]
    for name in DAMAGES:
        jobs.append({"label": name, "file": write_export(_damaged(exported[first]["doc"], name), tmp / f"{name}.json")})
    if GALLOP in exported:
        doc, file = exported[GALLOP]["doc"], exported[GALLOP]["file"]
        jobs += [
            {"label": "perturbed", "file": write_export(_perturbed(doc), tmp / "perturbed.json"), "steps": STEPS},
            {"label": "transposed", "file": write_export(_transposed(doc), tmp / "transposed.json"), "steps": STEPS},
            {"label": "passive, springs x2", "file": file, "steps": 100, "stiffness": 2, "motors_off": True},
            {"label": "passive", "file": file, "steps": 100, "motors_off": True},
        ]
    rows = rollouts(mujoco_js, jobs, tmp)
    for run_id in exported:
        rows[run_id]["spread"] = max(
            abs(rows[f"{run_id} noise {s}"]["distance"] - rows[run_id]["distance"]) for s in (1, 2)
        )
    return rows


def faithful(row: dict, spread: float) -> bool:
    """The check: the player's distance within 1 cm of Python's (plus the policy's own spread
    under one-ulp noise, when it amplifies rounding)."""
    rec = row["recorded"]
    return (
        row["steps"] == rec["steps"]
        and not row["diverged"]
        and abs(row["distance"] - rec["distance"]) <= TOLERANCE_M + (3 * spread if spread >= ROUNDING_M else 0.0)
    )


def test_the_player_covers_pythons_distance_for_every_shipped_policy(exported, runs):
    table, failed, strict = [], [], []
    for run_id in exported:
        row = runs[run_id]
        rec = row["recorded"]
        off = row["distance"] - rec["distance"]
        table.append(
            f"{run_id}: {row['distance']:.4f} m vs {rec['distance']:.4f} m ({off:+.2e}), spread {row['spread']:.1e}"
        )
        early = abs(row["x_trace"][0] - rec["x_trace"][0])  # after 50 steps (2.5 s)
        if not faithful(row, row["spread"]) or early > 1e-4:
            failed.append(table[-1] + f", at 2.5 s {early:.1e} m")
        if row["spread"] < ROUNDING_M:
            strict.append(RunConfig.from_dict(exported[run_id]["doc"]["config"]))
    assert not failed, "\n".join(["not faithful:", *failed, "all:", *table])
    # the strict check (1 cm, no allowance) holds for at least six, of every kind asked for
    assert len(strict) >= 6, table
    assert {c.algo for c in strict} == {"sac", "ppo"}, table
    assert {"gallop", "trot", "none"} <= {c.gait for c in strict}, table
    assert any(c.springs != "default" or c.stiffness_scale != 1 for c in strict), table
    if any(
        c.gait == "delayed-gallop" for c in map(RunConfig.from_dict, (e["doc"]["config"] for e in exported.values()))
    ):
        assert any(c.gait == "delayed-gallop" for c in strict), table


def test_the_check_fails_for_a_perturbed_weight_and_a_transposed_gait_map(exported, runs):
    if GALLOP not in exported:
        pytest.skip(f"{GALLOP} is not shipped")
    assert runs[GALLOP]["spread"] < ROUNDING_M and faithful(runs[GALLOP], 0.0)
    recorded = exported[GALLOP]["doc"]["starts"][0]["recorded"]["distance"]
    for name in ("perturbed", "transposed"):
        assert not faithful(runs[name], 0.0), (name, runs[name]["distance"], recorded)


def test_the_js_export_runs_as_the_json_export(runs):
    a, b = runs["js"], runs["json"]
    assert a["run_id"] == b["run_id"] and a["steps"] == b["steps"] == 100
    assert a["distance"] == b["distance"] and a["qpos"] == b["qpos"]


def test_the_stiffness_slider_and_motors_off_are_the_bodys_stiffness_scale(exported, runs):
    """The passive body (motors off) on springs twice as stiff: the player's slider at 2 gives
    what Python's environment built with stiffness_scale=2 gives, with zero controls."""
    if GALLOP not in exported:
        pytest.skip(f"{GALLOP} is not shipped")
    doc = exported[GALLOP]["doc"]
    row = runs["passive, springs x2"]
    env = make_env(RunConfig.from_dict({**doc["config"], "stiffness_scale": 2.0}))
    env.reset(seed=doc["starts"][0]["seed"])
    for _ in range(100):
        env.step(np.zeros(env.action_space.shape))
    np.testing.assert_allclose(row["qpos"], env.data.qpos, rtol=0, atol=1e-6)
    assert row["energy_index"] == 0 and row["steps"] == 100
    assert abs(runs["passive"]["qpos"][1] - row["qpos"][1]) > 1e-3, "the slider changes the body"


@pytest.mark.parametrize("name", list(DAMAGES))
def test_the_player_refuses_an_export_it_cannot_run_in_one_readable_line(runs, name):
    row = runs[name]
    assert "error" in row and "distance" not in row, row
    assert "\n" not in row["error"] and DAMAGES[name][1] in row["error"], row["error"]


def test_outside_a_job_list_a_refused_export_ends_the_script_with_one_line(mujoco_js, exported, tmp_path):
    path = write_export(_damaged(next(iter(exported.values()))["doc"], "version"), tmp_path / "bad.json")
    done = subprocess.run([NODE, str(ROLLOUT), "--mujoco", str(mujoco_js), str(path)], capture_output=True, text=True)
    assert done.returncode == 1 and not done.stdout
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0] == f"player_rollout: {DAMAGES['version'][1]}", done.stderr


# -- in a real browser -----------------------------------------------------------------------

CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")


@pytest.fixture(scope="module")
def page(mujoco_js, exported, tmp_path_factory) -> Path:
    """A page with one player, laid out as in the built book: _static/player (the player and
    the exported policies) beside _static/offline/mujoco."""
    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        pytest.skip("Chromium and chromedriver are not installed (make browser-deps installs them)")
    if GALLOP not in exported:
        pytest.skip(f"{GALLOP} is not shipped")
    static = tmp_path_factory.mktemp("static")
    (static / "player").mkdir()
    for name in ("player.js", "sim.js"):
        shutil.copy(PLAYER / name, static / "player" / name)
    write_policies([exported[GALLOP]["doc"]], static / "player" / "policies")
    (static / "offline" / "mujoco").mkdir(parents=True)
    shutil.copy(mujoco_js, static / "offline" / "mujoco" / "mujoco_wasm.js")
    html = static / "player" / "page.html"
    html.write_text(
        f'<!DOCTYPE html><html><head><meta charset="utf-8"><title>player</title></head><body>'
        f'<div class="quadlab-player" data-policies="{GALLOP}"><p class="quadlab-player-fallback">clip</p></div>'
        '<script src="player.js"></script></body></html>'
    )
    return html


@pytest.fixture(scope="module")
def browser(page):
    """One headless Chromium for the browser tests (its start is a few seconds)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1000,800"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    yield driver
    driver.quit()


def _requests(driver) -> set[str]:
    urls = set()
    for entry in driver.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message["method"] == "Network.requestWillBeSent":
            urls.add(message["params"]["request"]["url"])
    return urls


def _wait(driver, script: str, seconds: float) -> bool:
    deadline = time.time() + seconds
    while time.time() < deadline:
        if driver.execute_script(script):
            return True
        time.sleep(0.1)
    return False


def test_in_chromium_from_file_the_player_steps_as_in_node(browser, page, runs, exported):
    driver = browser
    driver.get_log("browser"), driver.get_log("performance")  # drop what came before
    driver.get(page.as_uri())
    assert _wait(driver, "return window.QuadlabPlayer && QuadlabPlayer.players.length > 0", 20)
    driver.execute_script("QuadlabPlayer.players[0].play()")
    _wait(driver, "const p = QuadlabPlayer.players[0]; return p.sim && p.sim.steps >= 40", 60)
    steps, distance, error, published = driver.execute_script(
        "const p = QuadlabPlayer.players[0]; p.pause(); while (p.sim.k) p.sim.substep(); p.publish();"
        "return [p.sim.steps, p.sim.distance, p.root.dataset.error || null, Object.assign({}, p.root.dataset)]"
    )
    severe = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    outside = sorted(u for u in _requests(driver) if not u.startswith("file://"))
    assert error is None and 40 <= steps <= STEPS and not severe and not outside, (error, steps, severe, outside)
    node = runs[GALLOP]  # the same policy from the same start in Node.js: x after every step
    assert distance == pytest.approx(node["positions"][steps - 1] - node["x0"], abs=1e-9)
    # the state the browser check and the benchmark read (data- attributes of the player)
    rec, dt = node["recorded"], exported[GALLOP]["doc"]["control"]["dt"]
    policy_speed = (rec["x_trace"][-1] - rec["x_trace"][0]) / ((len(rec["x_trace"]) - 1) * rec["trace_every"] * dt)
    assert published["state"] == "paused" and published["runId"] == GALLOP and int(published["steps"]) == steps
    assert float(published["distance"]) == pytest.approx(distance, abs=1e-4)
    assert float(published["simTime"]) == pytest.approx(steps * dt, abs=1e-3) and published["rate"] == "1"
    assert float(published["policySpeed"]) == pytest.approx(policy_speed, abs=1e-4)
    assert int(published["frames"]) > 0 and float(published["firstFrameMs"]) > 0 and "motorsOff" not in published


def test_without_webassembly_the_page_says_so_instead_of_a_blank_canvas(browser, page):
    driver = browser
    added = driver.execute_cdp_cmd(
        "Page.addScriptToEvaluateOnNewDocument", {"source": "delete globalThis.WebAssembly;"}
    )
    try:
        driver.get(page.as_uri())
        assert _wait(driver, "return window.QuadlabPlayer && QuadlabPlayer.players.length > 0", 20)
        driver.execute_script("QuadlabPlayer.players[0].play()")
        time.sleep(0.5)
        message, fallback_hidden, inked = driver.execute_script(
            "const p = QuadlabPlayer.players[0];"
            "const c = p.view, x = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;"
            "let red = 0; for (let i = 0; i < x.length; i += 4) if (x[i] > 150 && x[i + 1] < 80) red++;"
            "return [p.message.textContent, p.fallback[0].hidden, red]"
        )
    finally:
        driver.execute_cdp_cmd("Page.removeScriptToEvaluateOnNewDocument", {"identifier": added["identifier"]})
    assert "cannot run WebAssembly" in message and fallback_hidden is False
    assert inked > 100, "the message is written on the canvas too"
