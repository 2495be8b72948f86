"""quadlab.play (quadlab/web/play.py): the book's player in a notebook output, and the players the
book's pages name.

The output names the policy and carries it inline, loads the player through the notebook
server's ``files/`` route (a Chromium page laid out as JupyterLab's, with its
``jupyter-config-data``, runs it), and anything that is not a run is refused in one line. A model
held in memory exports as the same document as its saved run, but for what was recorded.
"""

from __future__ import annotations

import json
import re
import shutil
import time
from pathlib import Path

import pytest
import web_exports
from web_exports import export, player_set

import quadlab
from quadlab.runs.config import RunConfig
from quadlab.runs.results import load_policy
from quadlab.web.export import POLICIES_GLOBAL, export_trained
from quadlab.web.play import ASSETS, LOCAL_FOLDER, play

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "results"
BOOK = REPO / "book"
PPO = RunConfig(algo="ppo", gait="gallop").run_id
SAC = RunConfig(gait="trot").run_id


@pytest.fixture(autouse=True)
def _outside_a_kernel(monkeypatch):
    """As outside a notebook server (jupyter_server sets this in a kernel's environment)."""
    monkeypatch.delenv("JPY_SESSION_NAME", raising=False)


@pytest.fixture
def static(tmp_path) -> Path:
    """A folder laid out as the book's _static, with small stand-ins for the player's files."""
    folder = tmp_path / "static"
    for name in ASSETS:
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(f"// {name}\n")
    return folder


def _shipped(*run_ids: str) -> None:
    if not all((RESULTS / r / "manifest.json").is_file() for r in run_ids):
        pytest.skip("the shipped results are not in this checkout")


def test_quadlab_play_is_imported_lazily_and_is_the_library_function():
    assert quadlab.play is play
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = quadlab.nope


def test_the_output_names_the_policy_carries_it_and_loads_the_player(static, monkeypatch):
    _shipped(PPO, SAC)
    monkeypatch.chdir(static.parent)
    player = quadlab.play(RESULTS / PPO, SAC, static=static)  # a run folder and a run id
    page = player._repr_html_()
    assert player.run_ids == [PPO, SAC]
    for run_id in (PPO, SAC):
        label = export(run_id)["label"]
        assert f'data-policy="{run_id}"' in page and label in page
    # both policies inline (the same documents the book exports), two players side by side
    body = re.search(r"var policies = (\{.*?\}), entries = ", page, re.S).group(1)
    assert json.loads(body) == {PPO: export(PPO), SAC: export(SAC)}
    assert f"globalThis.{POLICIES_GLOBAL}" in page and 'class="quadlab-players"' in page
    # the player's files through the server's files/ route, from the static folder as served
    assert 's.src = base + "player/player.js"' in page and '+ "files/" + rel + "/"' in page
    assert json.dumps(static.resolve().as_posix()) in page
    # one inline script, whole: no "</" inside it (the body's XML has </mujoco>), so no early end
    script = page.split("<script>", 1)[1].rsplit("</script>", 1)[0]
    assert "</" not in script and "<\\/mujoco>" in script


def test_the_manifest_train_run_returns_plays_its_run(static, monkeypatch):
    _shipped(PPO)
    monkeypatch.chdir(static.parent)
    manifest = json.loads((RESULTS / PPO / "manifest.json").read_text())
    assert play(manifest, results=RESULTS, static=static).run_ids == [PPO]
    assert play(RunConfig(algo="ppo", gait="gallop"), results=RESULTS, static=static).run_ids == [PPO]


@pytest.mark.parametrize(
    "what, words",
    [
        ("a folder", "has no manifest.json; it is not a complete quadlab run"),
        ("a run id", "run no-such-run is not in the shipped results"),
        ("a number", "int is not a run (give a run folder, a run id"),
        ("a dict", "a dict that is not a run's manifest"),
        ("nothing", "give a run folder"),
    ],
)
def test_anything_but_a_run_is_refused_in_one_line(tmp_path, static, what, words):
    (tmp_path / "notes").mkdir()
    args = {
        "a folder": (tmp_path / "notes",),
        "a run id": ("no-such-run",),
        "a number": (42,),
        "a dict": ({"steps": 3},),
        "nothing": (),
    }[what]
    with pytest.raises(ValueError) as refused:
        play(*args, results=RESULTS, static=static)
    message = str(refused.value)
    assert message.startswith("quadlab.play: ") and "\n" not in message and words in message, message


def test_missing_player_files_are_refused_in_one_line_saying_what_to_run(static):
    _shipped(PPO)
    (static / "offline/mujoco/mujoco_wasm.js").unlink()
    with pytest.raises(ValueError, match=r"missing offline/mujoco/mujoco_wasm\.js\); run python scripts/fetch_web"):
        play(RESULTS / PPO, static=static)


def test_files_outside_the_working_folder_are_linked_into_it_once(static, tmp_path, monkeypatch):
    _shipped(PPO)
    work = tmp_path / "notebooks"
    work.mkdir()
    monkeypatch.chdir(work)
    page = play(RESULTS / PPO, static=static).html
    local = work / LOCAL_FOLDER
    for name in ASSETS:
        assert (local / name).read_text() == (static / name).read_text()
    assert json.dumps(local.as_posix()) in page
    before = (local / ASSETS[0]).stat().st_ino
    play(RESULTS / PPO, static=static)
    assert (local / ASSETS[0]).stat().st_ino == before, "an up-to-date file is left alone"


def test_the_folder_is_named_as_the_server_names_the_notebooks_folder(static, tmp_path, monkeypatch):
    """jupyter_server tells the kernel its notebook's path ($JPY_SESSION_NAME), under the root as
    the server names it; through a symbolic link that differs from the resolved working folder."""
    _shipped(PPO)
    link = tmp_path / "link"
    link.symlink_to(static.parent, target_is_directory=True)
    monkeypatch.chdir(static.parent)
    monkeypatch.setenv("JPY_SESSION_NAME", str(link / "class.ipynb"))
    page = play(RESULTS / PPO, static=static).html
    assert json.dumps((link / "static").as_posix()) in page


def test_a_model_held_in_memory_exports_as_its_saved_run_without_recordings():
    _shipped(PPO, SAC)
    for run_id in (PPO, SAC):
        saved = export(run_id)
        cfg = RunConfig.from_dict(saved["config"])
        held = export_trained(load_policy(RESULTS / run_id), cfg)
        assert [s["recorded"] for s in held["starts"]] == [None] * cfg.eval_episodes
        strip = [{**s, "recorded": None} for s in saved["starts"]]
        assert {**held, "starts": strip} == {**saved, "starts": strip}
    with pytest.raises(ValueError, match=r"quadlab\.play: object is not a SAC model or actor"):
        play(object(), config=RunConfig.from_dict(export(SAC)["config"]))


def test_every_player_a_book_page_names_is_exported_for_it():
    """A page's data-policy / data-policies name run ids of the player set (make player-policies
    exports exactly those): a renamed or missing run would leave an empty player."""
    if not player_set():
        pytest.skip("the shipped results are not in this checkout")
    named: dict[str, set[str]] = {}
    for path in sorted([*BOOK.glob("*.md"), *BOOK.glob("*.ipynb")]):
        text = path.read_text()
        if path.suffix == ".ipynb":
            text = "".join("".join(c["source"]) for c in json.loads(text)["cells"] if c["cell_type"] == "markdown")
        for attribute in re.findall(r'data-polic(?:y|ies)="([^"]*)"', text):
            for run_id in attribute.split():
                named.setdefault(run_id, set()).add(path.name)
    assert named, "book/play.md names its players' policies"
    missing = {run_id: sorted(pages) for run_id, pages in named.items() if run_id not in player_set()}
    assert not missing, f"pages name policies the player set does not export: {missing}"


# -- in a real browser: the output as JupyterLab shows it ----------------------------------------

CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")


def test_in_chromium_the_output_loads_the_player_through_the_files_route_and_plays(tmp_path, monkeypatch):
    """A page laid out as JupyterLab's: its jupyter-config-data names the server's root and base
    URL, and <base>files/<path> serves the file at that path under the root (a symbolic link
    does it here, from file://). The output must find the player there and run the policy."""
    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        pytest.skip("Chromium and chromedriver are not installed (make browser-deps installs them)")
    _shipped(PPO)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    root = tmp_path / "root"
    static = root / "book" / "_static"
    for name in ("player/player.js", "player/sim.js"):
        (static / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(BOOK / "_static" / name, static / name)
    (static / "offline/mujoco").mkdir(parents=True)
    shutil.copy(web_exports.mujoco_js(), static / "offline/mujoco/mujoco_wasm.js")
    monkeypatch.chdir(root / "book")
    output = play(RESULTS / PPO, static=static).html
    server = tmp_path / "server"
    server.mkdir()
    (server / "files").symlink_to(root.resolve(), target_is_directory=True)
    config = {"baseUrl": server.resolve().as_uri() + "/", "serverRoot": root.resolve().as_posix()}
    page = server / "lab.html"
    page.write_text(
        '<!DOCTYPE html><html><head><meta charset="utf-8"><title>lab</title>'
        f'<script id="jupyter-config-data" type="application/json">{json.dumps(config)}</script></head>'
        f"<body>{output}</body></html>"
    )
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1000,800"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    try:
        driver.get(page.as_uri())
        deadline = time.time() + 30
        while time.time() < deadline and not driver.execute_script(
            "return window.QuadlabPlayer && QuadlabPlayer.players.length === 1"
        ):
            time.sleep(0.1)
        driver.execute_script("QuadlabPlayer.players[0].play()")
        deadline = time.time() + 60
        steps = "return Number(document.querySelector('.quadlab-player').dataset.steps || 0)"
        while time.time() < deadline and driver.execute_script(steps) < 20:
            time.sleep(0.2)
        state = driver.execute_script("return Object.assign({}, document.querySelector('.quadlab-player').dataset)")
        loaded = driver.execute_script("return Array.from(document.scripts).map(s => s.src).filter(Boolean)")
        severe = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    finally:
        driver.quit()
    assert state.get("state") == "playing" and int(state["steps"]) >= 20 and state["runId"] == PPO, state
    assert not severe, severe
    files = (server / "files").as_uri()
    assert {f"{files}/book/_static/player/{n}" for n in ("player.js", "sim.js")} <= set(loaded), loaded
    assert not any("/policies/" in src for src in loaded), "the policy is inline, no catalogue is fetched"
