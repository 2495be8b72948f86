"""The book's live player in a notebook: ``quadlab.play(run)`` in JupyterLab, no server but the kernel's.

:func:`play` exports the policy (:mod:`quadlab.web.export`) and returns a :class:`Player`, whose
HTML a notebook shows as the cell's output: the same player as the book's pages
(``book/_static/player``), with the same controls.

How the page gets what it runs, without any server but the notebook's own:

- the policy (130 to 420 kB) is inlined in the output, registered as the player's catalogue
  expects, so nothing is written for it;
- ``player.js``, ``sim.js`` and MuJoCo as WebAssembly (``mujoco_wasm.js``, 11 MB) are not
  inlined (eleven megabytes in every output, and in the saved notebook, would be heavy): the
  output loads them through the notebook server's ``files/`` route, which serves any file under
  the server's root to the logged-in browser. The output's script reads the server's root and
  base URL from the page (JupyterLab's ``jupyter-config-data``) and turns the files' paths into
  ``<base>files/<path under the root>``. The files are the book's own (``book/_static``), when
  they lie under the kernel's working folder (the notebook's folder, which is under the root);
  otherwise they are linked (or copied) once into ``quadlab-player/`` there.

The output's scripts run only while the notebook is trusted, as for any output just made by
running its cell; a saved notebook opened again shows the fallback text instead (run the cell
again). Outside a notebook server (a page the book built from a notebook), the output loads the
player from the book's ``../_static/``.
"""

from __future__ import annotations

import html
import json
import os
import shutil
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from quadlab.runs.config import RunConfig
from quadlab.web.export import INDEX_GLOBAL, POLICIES_GLOBAL, ExportRefused, _entry, export_policy, export_trained

#: The book's static files in a source checkout (the player and the vendored MuJoCo).
STATIC = Path(__file__).resolve().parents[2] / "book" / "_static"
#: The files the player loads, relative to the static folder (the layout the player expects).
ASSETS = ("player/player.js", "player/sim.js", "offline/mujoco/mujoco_wasm.js")
#: Where the files are linked when the book's folder is not under the kernel's working folder.
LOCAL_FOLDER = "quadlab-player"

__all__ = ["ASSETS", "LOCAL_FOLDER", "STATIC", "Player", "play"]


class Player:
    """What :func:`play` returns: a notebook shows it as the player (its ``_repr_html_``)."""

    def __init__(self, documents: list[dict[str, Any]], static: Path) -> None:
        self.documents = documents
        self.static = static
        self.html = _html(documents, static)

    @property
    def run_ids(self) -> list[str]:
        return [doc["run_id"] for doc in self.documents]

    def _repr_html_(self) -> str:
        return self.html

    def __repr__(self) -> str:
        return f"<quadlab player: {', '.join(self.run_ids)} (shown in a notebook)>"


def play(
    *runs: Any,
    config: RunConfig | None = None,
    results: str | Path | None = None,
    static: str | Path | None = None,
) -> Player:
    """Show the policies of ``runs`` live in a notebook, side by side (the last line of a cell,
    or ``display(quadlab.play(...))``).

    Each of ``runs`` is a finished run: its folder (``results/<run_id>``), its run id or
    :class:`~quadlab.runs.config.RunConfig` (looked up in ``results``, default the shipped
    results), or the manifest :func:`~quadlab.runs.training.train_run` returned (also looked up
    in ``results``: pass the folder you trained into). A model held in memory (an SB3 ``SAC``
    or ``PPO`` just trained, not saved as a run) needs ``config=``, the configuration it was
    trained for; it starts from the environment's resets, with nothing recorded to compare.

    ``static`` is the folder laid out as the book's ``_static`` (``player/``, ``offline/mujoco``);
    default the book's own. Raises ``ValueError`` (one line) for anything that is not a
    finished run or a model the player can run, and when the player's files are missing."""
    if not runs:
        raise ValueError("quadlab.play: give a run folder (results/<run_id>), a run id, or a trained model")
    documents = [_export(run, config, results) for run in runs]
    folder = Path(static) if static is not None else STATIC
    missing = [name for name in ASSETS if not (folder / name).is_file()]
    if missing:
        hint = "run python scripts/fetch_web_assets.py (make web-assets)" if any("mujoco" in m for m in missing) else ""
        raise ValueError(
            f"quadlab.play: the player's files are not in {folder} (missing {', '.join(missing)})"
            + (f"; {hint}" if hint else "; play needs a source checkout of quadlab (its book/_static)")
        )
    return Player(documents, _served(folder))


def _export(run: Any, config: RunConfig | None, results: str | Path | None) -> dict[str, Any]:
    from quadlab.analysis.shipped import shipped_run

    try:
        if isinstance(run, (str, os.PathLike)):
            path = Path(run)
            if path.is_dir() or os.sep in str(run) or "/" in str(run):
                return export_policy(path)
            return export_policy(shipped_run(str(run), results))  # a run id
        if isinstance(run, RunConfig):
            return export_policy(shipped_run(run, results))
        if isinstance(run, Mapping):
            if "run_id" not in run or "config" not in run:
                raise ExportRefused("a dict that is not a run's manifest (it has no run_id and config)")
            return export_policy(shipped_run(str(run["run_id"]), results))
        if config is not None:
            return export_trained(run, config)
    except FileNotFoundError as err:
        raise ValueError(f"quadlab.play: {err}") from None
    except ExportRefused as err:
        raise ValueError(f"quadlab.play: {err}") from None
    raise ValueError(
        f"quadlab.play: {type(run).__name__} is not a run (give a run folder, a run id, a RunConfig, the manifest "
        "train_run returned, or a trained model with config=its RunConfig)"
    )


def _served(static: Path) -> Path:
    """The static folder as the notebook server can serve it: ``static`` itself when it is under
    the kernel's working folder, else ``quadlab-player/`` there with the files linked in."""
    cwd = Path.cwd().resolve()
    if static.resolve().is_relative_to(cwd):
        return static.resolve()
    local = cwd / LOCAL_FOLDER
    for name in ASSETS:
        source, target = static / name, local / name
        if target.is_file() and target.stat().st_size == source.stat().st_size:
            if target.stat().st_mtime >= source.stat().st_mtime:
                continue
        target.parent.mkdir(parents=True, exist_ok=True)
        target.unlink(missing_ok=True)
        try:
            os.link(source, target)
        except OSError:  # another file system, or links not allowed
            shutil.copy2(source, target)
    return local


def _server_path(folder: Path) -> str:
    """``folder`` as the notebook server sees it: under the notebook's folder as the server named
    it (``$JPY_SESSION_NAME``, set by jupyter_server for the kernel), which may differ from the
    kernel's resolved working folder by symbolic links."""
    session = os.environ.get("JPY_SESSION_NAME", "")
    cwd = Path.cwd().resolve()
    if session and os.path.isabs(session):
        seen = Path(session).parent
        try:
            if seen.resolve() == cwd and folder.is_relative_to(cwd):
                return (seen / folder.relative_to(cwd)).as_posix()
        except OSError:
            pass
    return folder.as_posix()


def _script_json(value: Any) -> str:
    """JSON that may stand inside a ``<script>`` element (no ``</`` in it)."""
    return json.dumps(value, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


#: The output's script: registers the policies, finds the player's files through the notebook
#: server (or the book's _static), and starts the players of this output.
_LOADER = """
(function () {
  var out = document.getElementById(%(id)s);
  if (!out) return;
  var policies = %(policies)s, entries = %(entries)s;
  var P = (globalThis.%(pglobal)s = globalThis.%(pglobal)s || {});
  var I = (globalThis.%(iglobal)s = globalThis.%(iglobal)s || {});
  Object.keys(policies).forEach(function (k) { P[k] = policies[k]; });
  Object.keys(entries).forEach(function (k) { I[k] = entries[k]; });
  function fail(text) {
    out.querySelectorAll(".quadlab-player-fallback").forEach(function (f) { f.textContent = text; f.hidden = false; });
  }
  var base, config = document.getElementById("jupyter-config-data");
  if (config) {
    var c = {};
    try { c = JSON.parse(config.textContent); } catch (e) {}
    var root = String(c.serverRoot || "").replace(/\\/+$/, ""), folder = %(folder)s;
    if (!root || folder.indexOf(root + "/") !== 0) {
      fail("quadlab.play: the player's files (" + folder + ") are not under this notebook server's root (" +
        (root || "unknown") + "), so the page cannot load them; start JupyterLab in a folder above both.");
      return;
    }
    var rel = folder.slice(root.length + 1).split("/").map(encodeURIComponent).join("/");
    base = (c.baseUrl || "/").replace(/\\/?$/, "/") + "files/" + rel + "/";
  } else {
    base = new URL("../_static/", document.baseURI).href; // a page of the built book
  }
  if (globalThis.QuadlabPlayer) { globalThis.QuadlabPlayer.init(); return; }
  var s = document.createElement("script");
  s.src = base + "player/player.js";
  s.onerror = function () { fail("quadlab.play: could not load the player from " + s.src); };
  document.head.appendChild(s);
})();
"""


def _html(documents: list[dict[str, Any]], static: Path) -> str:
    output_id = f"quadlab-play-{uuid.uuid4().hex[:12]}"
    policies = {doc["run_id"]: doc for doc in documents}
    entries = {}
    for doc in documents:
        entry = _entry(doc, f"{doc['run_id']}.js", 0)
        entry["bytes"] = len(_script_json(doc))
        entries[doc["run_id"]] = entry
    players = []
    for doc in documents:
        label = html.escape(doc["label"])
        players.append(
            f'<div class="quadlab-player" data-policy="{html.escape(doc["run_id"])}" '
            f'data-policies="{html.escape(doc["run_id"])}" aria-label="live player: {label}">'
            f'<p class="quadlab-player-fallback">{label}: run this cell to start the live player '
            "(a notebook shows it while it is trusted, as right after the cell ran).</p></div>"
        )
    script = _LOADER % {
        "id": json.dumps(output_id),
        "policies": _script_json(policies),
        "entries": _script_json(entries),
        "pglobal": POLICIES_GLOBAL,
        "iglobal": INDEX_GLOBAL,
        "folder": json.dumps(_server_path(static)),
    }
    grid = "".join(players)
    if len(players) > 1:
        grid = f'<div class="quadlab-players">{grid}</div>'
    return f'<div id="{output_id}" class="quadlab-play">{grid}<script>{script}</script></div>'
