"""The shipped full-length results, as the chapters read them.

:func:`results_root` finds the shipped ``results/`` folder from any working folder (a chapter
runs in ``book/``; a copied notebook anywhere); :func:`load_experiment` loads whatever is
finished of one experiment into an :class:`ExperimentResults`: histories, final rollouts,
timings and the state of every run. Any number of finished runs, zero included, is fine, so
a chapter can say how many of its runs exist while the sweep is still computing; but no
shipped results folder at all is an error, :class:`ShippedResultsMissing`, that names the
one step that gets them: ``quadlab fetch-results`` (:func:`fetch_results`).

Results are always the full-length runs (``quick=False``) unless a caller asks for the
quick-mode ones explicitly; quick-mode runs have other ids and only demonstrate the machinery.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tarfile
import tempfile
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING, Any, NamedTuple

import pandas as pd

from quadlab.runs.config import RunConfig

if TYPE_CHECKING:
    from quadlab.measure.rollout import Rollout


#: Environment variable that overrides where :func:`results_root` looks.
RESULTS_ENV = "QUADLAB_RESULTS"
#: The documented step that puts the shipped results where :func:`results_root` finds them.
FETCH_COMMAND = "quadlab fetch-results"
# The repository of an editable install (quadlab/analysis/shipped.py -> the repository);
# for an installed copy it is site-packages, which is no repository.
_PACKAGE_REPOSITORY = Path(__file__).resolve().parents[2]


class ShippedResultsMissing(FileNotFoundError):
    """No shipped results folder where :func:`results_root` looks; the message says where it
    looked and what to do (``quadlab fetch-results``, or set ``$QUADLAB_RESULTS``)."""


def user_results_dir() -> Path:
    """Where ``quadlab fetch-results`` puts the shipped results by default, outside a
    repository: ``$XDG_DATA_HOME/quadlab/results`` (``~/.local/share/quadlab/results``), on
    macOS ``~/Library/Application Support/quadlab/results``, on Windows under
    ``%LOCALAPPDATA%``."""
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Application Support"
    else:
        base = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return base / "quadlab" / "results"


def _is_repository(folder: Path) -> bool:
    return (folder / "pyproject.toml").is_file() and (folder / "quadlab" / "__init__.py").is_file()


def results_root(start: str | Path | None = None) -> Path:
    """The folder that holds the shipped run results; it exists (it may hold no finished run).

    In this order: ``$QUADLAB_RESULTS`` when it is set (it must exist); the ``results``
    folder of the repository found by walking up from ``start`` (default: the working folder,
    ``book/`` when a chapter runs); that of the repository this package is installed from in
    editable mode (``make env``); :func:`user_results_dir`, where ``quadlab fetch-results``
    puts them. A repository whose ``results`` folder is missing is passed over. Nothing found
    raises :class:`ShippedResultsMissing`, whose one line says where it looked and what to do.
    """
    override = os.environ.get(RESULTS_ENV, "").strip()
    if override:
        path = Path(override).expanduser().resolve()
        if not path.is_dir():
            raise ShippedResultsMissing(
                f"{RESULTS_ENV}={override}: no such folder; run `{FETCH_COMMAND}` to put the shipped results "
                f"there, or unset {RESULTS_ENV}"
            )
        return path
    here = Path(start if start is not None else Path.cwd()).resolve()
    looked = []
    repository = next((f for f in (here, *here.parents) if _is_repository(f)), None)
    for repo in dict.fromkeys(r for r in (repository, _PACKAGE_REPOSITORY) if r is not None and _is_repository(r)):
        looked.append(repo / "results")
        if (repo / "results").is_dir():
            return repo / "results"
    data = user_results_dir()
    if data.is_dir():
        return data
    looked.append(data)
    raise ShippedResultsMissing(
        f"no shipped results found: run `{FETCH_COMMAND}` (or set {RESULTS_ENV} to a folder of them); looked for "
        f"a repository at or above {here}, then in {', '.join(map(str, looked))}"
    )


def shipped_run(run: RunConfig | str, results_dir: str | Path | None = None) -> Path:
    """The folder of one shipped run (a :class:`~quadlab.runs.config.RunConfig` or a run id) in
    ``results_dir`` (default :func:`results_root`); a missing run raises
    :class:`ShippedResultsMissing` (the shipped results there are incomplete or out of date)."""
    run_id = run.run_id if isinstance(run, RunConfig) else str(run)
    root = Path(results_dir) if results_dir is not None else results_root()
    folder = root / run_id
    if not (folder / "manifest.json").is_file():
        raise ShippedResultsMissing(
            f"run {run_id} is not in the shipped results {root}: run `{FETCH_COMMAND} --replace` to fetch them again"
        )
    return folder


# ---------------------------------------------------------------- quadlab fetch-results


def _run_folders(folder: Path) -> list[Path]:
    """The run folders of a results folder: not hidden (a sweep's locks and half-written
    runs are), with a manifest."""
    return sorted(p for p in folder.iterdir() if not p.name.startswith(".") and (p / "manifest.json").is_file())


def _results_in(folder: Path) -> Path | None:
    """The results folder a clone (``<folder>/results``) or a results folder itself is."""
    for candidate in (folder / "results", folder):
        if candidate.is_dir() and _run_folders(candidate):
            return candidate
    return None


def _archive_members(names: list[str]) -> dict[str, PurePosixPath]:
    """Archive member -> its path inside the ``results`` folder of the archive (a repository's
    archive holds ``<name>-<ref>/results/...``; a results archive ``results/...``)."""
    out = {}
    for name in names:
        parts = PurePosixPath(name).parts
        if ".." in parts or name.startswith("/"):
            continue
        for depth in (0, 1):
            if len(parts) > depth + 1 and parts[depth] == "results":
                inside = PurePosixPath(*parts[depth + 1 :])
                if not inside.parts[0].startswith("."):
                    out[name] = inside
                break
    return out


# What to do when a source holds no shipped results.
_FETCH_HINT = (
    "give --from a clone of the repository (or its archive), or --url the address of its archive "
    "(https://github.com/OWNER/NAME/archive/refs/heads/main.zip)"
)


def _extract_results(archive: Path, into: Path, what: str) -> None:
    """Unpack the ``results`` folder of a ``.zip`` or ``.tar(.gz)`` archive into ``into``."""
    if zipfile.is_zipfile(archive):
        with zipfile.ZipFile(archive) as z:
            for name, inside in _archive_members(z.namelist()).items():
                if not name.endswith("/"):
                    (into / inside).parent.mkdir(parents=True, exist_ok=True)
                    (into / inside).write_bytes(z.read(name))
    elif tarfile.is_tarfile(archive):
        with tarfile.open(archive) as t:
            members = {m.name: m for m in t.getmembers() if m.isfile()}
            for name, inside in _archive_members(list(members)).items():
                source = t.extractfile(members[name])
                assert source is not None  # a regular file
                (into / inside).parent.mkdir(parents=True, exist_ok=True)
                (into / inside).write_bytes(source.read())
    else:
        raise ValueError(f"{what}: neither a folder nor a .zip or .tar.gz archive; {_FETCH_HINT}")


def _download(url: str, to: Path, what: str) -> Path:
    import urllib.error
    import urllib.request

    target = to / "download"
    try:
        with urllib.request.urlopen(url, timeout=60) as response, target.open("wb") as out:
            shutil.copyfileobj(response, out)
    except (urllib.error.URLError, OSError, ValueError) as err:
        raise ValueError(
            f"{what}: cannot download it ({getattr(err, 'reason', err)}); check the address and the network, or "
            "download the repository's archive yourself and give it to --from"
        ) from err
    return target


def install_origin() -> str | None:
    """Where pip installed this quadlab from, as a ``--from`` path or a ``--url``: the folder
    of a local install (or of a local clone, ``git+file://...``), or the GitHub archive of the
    exact commit of a ``git+https://github.com/...`` install (Colab's set-up cell); ``None``
    for an install from a wheel or an index."""
    from importlib import metadata

    # the first install pip recorded; a source tree's build metadata (quadlab.egg-info) has no record
    texts = (d.read_text("direct_url.json") for d in metadata.distributions(name="quadlab"))
    origin = json.loads(next((t for t in texts if t), "{}"))
    url = str(origin.get("url", ""))
    if ("dir_info" in origin or "vcs_info" in origin) and url.startswith("file://"):
        from urllib.parse import unquote, urlparse

        return unquote(urlparse(url).path)  # a local folder, or a local clone pip installed by git
    commit = origin.get("vcs_info", {}).get("commit_id")
    if commit and url.startswith("https://github.com/"):
        return f"{url.removesuffix('.git').rstrip('/')}/archive/{commit}.tar.gz"
    return None


class FetchedResults(NamedTuple):
    """What :func:`fetch_results` did: the ``folder`` the results are in, the ``n_runs`` it
    holds, and whether they were ``copied`` now (``False``: they were there already)."""

    folder: Path
    n_runs: int
    copied: bool


def fetch_results(
    source: str | Path | None = None, url: str | None = None, dest: str | Path | None = None, replace: bool = False
) -> FetchedResults:
    """Put the shipped results where :func:`results_root` finds them: ``quadlab fetch-results``.

    ``source`` is a repository clone, a results folder or an archive of either (a ``.zip`` or
    ``.tar.gz``, such as GitHub's archive of the repository); ``url`` is the address of such
    an archive, downloaded; with neither, the place pip installed this package from
    (:func:`install_origin`). ``dest`` defaults to ``$QUADLAB_RESULTS``, else
    :func:`user_results_dir`; one that holds runs already is left as it is unless
    ``replace``, and one that holds anything else than run folders is refused. The runs are
    copied into a scratch folder beside ``dest`` and moved in place at the end, so an
    interrupted fetch leaves no half-filled folder; a source without a run is an error.
    """
    target = Path(dest or os.environ.get(RESULTS_ENV, "").strip() or user_results_dir()).expanduser().resolve()
    if target.is_file():
        raise ValueError(f"--to {target} is a file; give a folder")
    if target.is_dir():
        # never delete (replace) a folder that is not a results folder: --to may name any folder
        other = next(
            (p for p in target.iterdir() if not p.name.startswith(".") and p not in _run_folders(target)), None
        )
        if other is not None:
            raise ValueError(f"--to {target} holds {other.name}, which is no run folder; give a new or empty folder")
        held = len(_run_folders(target))
        if held and not replace:
            return FetchedResults(target, held, copied=False)
    if source is None and url is None:
        origin = install_origin()
        if origin is None:
            raise ValueError(f"this quadlab was installed from neither a clone nor GitHub, so: {_FETCH_HINT}")
        source, url = (None, origin) if "://" in origin else (origin, None)
        what = f"the place this quadlab was installed from ({origin})"
    else:
        what = f"--url {url}" if url is not None else f"--from {source}"
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".{target.name}.fetch-", dir=target.parent) as scratch:
        staged = Path(scratch) / "results"
        if url is not None:
            _extract_results(_download(url, Path(scratch), what), staged, what)
        else:
            assert source is not None
            path = Path(source).expanduser().resolve()
            if not path.exists():
                raise ValueError(f"{what}: no such file or folder; {_FETCH_HINT}")
            if path.is_dir():
                found = _results_in(path)
                if found is None:
                    raise ValueError(
                        f"{what}: no run folder (one with a manifest.json) in it or in its results/ folder; "
                        + _FETCH_HINT
                    )
                staged.mkdir()
                for run in _run_folders(found):
                    shutil.copytree(run, staged / run.name)
            else:
                _extract_results(path, staged, what)
        n_runs = len(_run_folders(staged)) if staged.is_dir() else 0
        if n_runs == 0:
            raise ValueError(f"{what}: no run folder under results/ in it; {_FETCH_HINT}")
        if target.exists():
            shutil.rmtree(target)
        staged.rename(target)
    return FetchedResults(target, n_runs, copied=True)


#: The book's own modules that its chapters import: what each chapter says about its results
#: (``book/chapters``) and the "What holds up" box (``book/findings.py``).
BOOK_MODULES = ("chapters", "findings.py")


def _book_module_members(names: list[str]) -> dict[str, PurePosixPath]:
    """Archive member -> its path beside a notebook, for the book's modules (``.py`` files of
    ``book/chapters`` and ``book/findings.py``, at the top of the archive or one folder down)."""
    out = {}
    for name in names:
        parts = PurePosixPath(name).parts
        if ".." in parts or name.startswith("/") or not name.endswith(".py"):
            continue
        for depth in (0, 1):
            inside = parts[depth + 1 :]
            if len(parts) > depth + 1 and parts[depth] == "book" and inside and inside[0] in BOOK_MODULES:
                if (inside[0], len(inside)) in (("findings.py", 1), ("chapters", 2)):
                    out[name] = PurePosixPath(*inside)
                break
    return out


def fetch_book_modules(source: str | Path | None = None, url: str | None = None, dest: str | Path = ".") -> list[Path]:
    """Copy the book's own modules (:data:`BOOK_MODULES`) into ``dest``, so that a chapter
    opened outside the repository (Colab, a fresh JupyterHub) imports them from its folder:
    ``quadlab fetch-results --book-modules DIR``. ``source`` and ``url`` as for
    :func:`fetch_results` (default: where pip installed this package from). Each file is
    written under a temporary name and renamed, so an interrupted fetch leaves no half file.
    Returns the files written."""
    if source is None and url is None:
        origin = install_origin()
        if origin is None:
            raise ValueError(f"this quadlab was installed from neither a clone nor GitHub, so: {_FETCH_HINT}")
        source, url = (None, origin) if "://" in origin else (origin, None)
    what = f"--url {url}" if url is not None else f"--from {source}"
    files: dict[PurePosixPath, bytes] = {}
    with tempfile.TemporaryDirectory(prefix=".quadlab-book-") as scratch:
        path = _download(url, Path(scratch), what) if url is not None else Path(str(source)).expanduser().resolve()
        if path.is_dir():
            book = path / "book"
            found = [*sorted((book / "chapters").glob("*.py")), book / "findings.py"]
            files = {PurePosixPath(p.relative_to(book).as_posix()): p.read_bytes() for p in found if p.is_file()}
        elif zipfile.is_zipfile(path):
            with zipfile.ZipFile(path) as z:
                files = {inside: z.read(name) for name, inside in _book_module_members(z.namelist()).items()}
        elif path.is_file() and tarfile.is_tarfile(path):
            with tarfile.open(path) as t:
                members = {m.name: m for m in t.getmembers() if m.isfile()}
                for name, inside in _book_module_members(list(members)).items():
                    member = t.extractfile(members[name])
                    assert member is not None  # a regular file
                    files[inside] = member.read()
        else:
            raise ValueError(f"{what}: no such folder, or neither a .zip nor a .tar.gz archive; {_FETCH_HINT}")
    if not any(p.parts[0] == "chapters" for p in files):
        raise ValueError(f"{what}: it holds no book/chapters/*.py; give a clone of the repository or its archive")
    written = []
    for inside, data in sorted(files.items()):
        target = Path(dest).expanduser().resolve() / inside
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_name(f".{target.name}.partial")
        partial.write_bytes(data)
        partial.replace(target)
        written.append(target)
    return written


@dataclass(frozen=True)
class TrainingCost:
    """What training the finished runs of one experiment cost, from their manifests
    (:meth:`ExperimentResults.training_cost`): ``n_runs`` finished of ``n_total``,
    ``minutes_min``, ``minutes_median``, ``minutes_max`` per run, the median ``steps_per_s``,
    ``core_hours`` spent on the finished runs and ``grid_core_hours``, the whole grid at the
    median run's time."""

    experiment: str
    n_runs: int
    n_total: int
    minutes_min: float
    minutes_median: float
    minutes_max: float
    steps_per_s: float
    core_hours: float
    grid_core_hours: float

    def summary(self) -> str:
        """One line: runs, minutes per run, steps/s and core-hours (or that none is measured)."""
        if self.n_runs == 0:
            return f"no finished run with a measured training time (0 of {self.n_total} runs of {self.experiment})"
        return (
            f"{self.n_runs} of {self.n_total} runs finished; each took {self.minutes_min:.0f} to "
            f"{self.minutes_max:.0f} minutes (median {self.minutes_median:.0f}), median "
            f"{self.steps_per_s:.0f} steps/s, {self.core_hours:.0f} core-hours in all"
        )


@dataclass
class ExperimentResults:
    """The finished runs of one experiment, as :func:`load_experiment` found them.

    Attributes: ``name``, ``configs`` (every run of the experiment, finished or not),
    ``history`` (tidy evaluation history of the finished runs,
    :func:`quadlab.runs.results.load_history`), ``rollouts`` (run id -> final evaluation
    rollouts of the finished runs) and ``results_dir``.
    """

    name: str
    configs: list[RunConfig]
    history: pd.DataFrame
    rollouts: dict[str, list[Rollout]]
    results_dir: Path
    quick: bool = False

    @property
    def n_total(self) -> int:
        """Number of runs in the experiment."""
        return len(self.configs)

    @property
    def finished(self) -> list[RunConfig]:
        """The configurations of the finished runs, in the experiment's order."""
        return [c for c in self.configs if c.run_id in self.rollouts]

    @property
    def n_finished(self) -> int:
        return len(self.finished)

    def seeds_by_condition(self) -> pd.DataFrame:
        """One row per condition: ``condition``, ``finished`` and ``total`` runs (seeds).
        Conditions are exact (:func:`~quadlab.runs.config.condition_labels`): two that share a
        short label are two rows, their labels naming the settings that differ."""
        from quadlab.runs.config import condition_labels

        labels = condition_labels(self.configs)
        rows: dict[str, dict[str, Any]] = {}
        done = set(self.rollouts)
        for c in self.configs:
            label = labels[c.condition_key]
            row = rows.setdefault(c.condition_key, {"condition": label, "finished": 0, "total": 0})
            row["total"] += 1
            row["finished"] += int(c.run_id in done)
        return pd.DataFrame(list(rows.values()), columns=["condition", "finished", "total"])

    def first_run(self, condition: str) -> RunConfig | None:
        """The finished run of ``condition`` with the lowest seed, or ``None``."""
        runs = sorted((c for c in self.finished if c.condition == condition), key=lambda c: c.seed)
        return runs[0] if runs else None

    def first_rollouts(self, labels: Mapping[str, str]) -> dict[str, Rollout]:
        """For each condition in ``labels`` (condition -> label) with a finished run: the first
        final evaluation episode of its lowest-seed run, keyed ``"<label> (seed <s>)"``, in the
        order of ``labels`` (the input :func:`quadlab.analysis.plots.figure_3` takes)."""
        out: dict[str, Rollout] = {}
        for condition, label in labels.items():
            cfg = self.first_run(condition)
            if cfg is not None and self.rollouts[cfg.run_id]:
                out[f"{label} (seed {cfg.seed})"] = self.rollouts[cfg.run_id][0]
        return out

    def timings(self) -> pd.DataFrame:
        """Per finished run: ``condition, seed, train_minutes, steps_per_s, torch_threads``."""
        from quadlab.runs.results import read_manifest

        rows = []
        for c in self.finished:
            t = read_manifest(self.results_dir / c.run_id).get("timings", {})
            wall = t.get("train_wall_s")
            rows.append(
                {
                    "condition": c.condition,
                    "seed": c.seed,
                    "train_minutes": wall / 60 if wall else math.nan,
                    "steps_per_s": t.get("steps_per_s") or math.nan,
                    "torch_threads": t.get("torch_threads"),
                }
            )
        return pd.DataFrame(rows, columns=["condition", "seed", "train_minutes", "steps_per_s", "torch_threads"])

    def claims(self, experiment: str | None = None) -> pd.DataFrame:
        """The claims table of these runs
        (:func:`quadlab.analysis.claims.claims_table` of the history and the physics-rate
        rollouts: one Holm family), or only its rows of one ``experiment`` set ("gait-spec",
        "trot-gallop" or "springs"). The selected rows keep the ``p_holm`` of the whole
        family, so that a chapter shows the numbers of chapter 8 and ``quadlab claims``;
        correcting within one chapter's rows would be a smaller, laxer family than the plan's."""
        from quadlab.analysis.claims import claims_table

        table = claims_table(self.history, self.rollouts)
        if experiment is None:
            return table
        sets = list(dict.fromkeys(table["experiment"]))
        if experiment not in sets:
            raise ValueError(f"unknown experiment set {experiment!r} of the claims table; allowed: {sets}")
        return table[table["experiment"] == experiment].reset_index(drop=True)

    def training_cost(self) -> TrainingCost:
        """The measured cost of the finished runs (:class:`TrainingCost`). With none (a
        student's own results folder, say) every number is NaN, ``n_runs`` is 0 and the texts
        say so: a chapter prints no cost it did not measure, and does not fail either."""
        t = self.timings().dropna(subset=["train_minutes", "steps_per_s"])
        if t.empty:
            nan = math.nan
            return TrainingCost(self.name, 0, self.n_total, nan, nan, nan, nan, nan, nan)
        minutes = t["train_minutes"]
        return TrainingCost(
            experiment=self.name,
            n_runs=len(t),
            n_total=self.n_total,
            minutes_min=float(minutes.min()),
            minutes_median=float(minutes.median()),
            minutes_max=float(minutes.max()),
            steps_per_s=float(t["steps_per_s"].median()),
            core_hours=float(minutes.sum() / 60),
            grid_core_hours=float(self.n_total * minutes.median() / 60),
        )

    def status(self, cache_dir: str | Path | None = None) -> pd.DataFrame:
        """The state of every run (``done``, ``partial`` or ``missing``), as
        ``quadlab status`` prints it (:func:`quadlab.runs.results.run_state`)."""
        from quadlab.runs.results import run_state

        # strict=False: one corrupt run is a row of its own, not an error that hides the others
        rows = [
            run_state(c, self.results_dir, Path(cache_dir) if cache_dir else None, strict=False) for c in self.configs
        ]
        frame = pd.DataFrame(rows).drop(columns=["run_id"])
        if len(frame):  # one label per exact condition, so that no two rows look alike
            from quadlab.runs.config import condition_labels

            labels = condition_labels(self.configs)
            frame["condition"] = [labels[c.condition_key] for c in self.configs]
        return frame

    def status_grid(self, cache_dir: str | Path | None = None) -> pd.DataFrame:
        """:meth:`status` as one row per condition and one column per seed: "done",
        "partial (N steps)" or "missing"."""
        status = self.status(cache_dir)
        if status.empty:
            return pd.DataFrame()

        def cell(row) -> str:
            return f"partial ({int(row['steps']):,} steps)" if row["state"] == "partial" else str(row["state"])

        status["cell"] = [cell(r) for _, r in status.iterrows()]
        grid = status.pivot(index="condition", columns="seed", values="cell")
        grid = grid.loc[list(dict.fromkeys(status["condition"]))]
        grid.columns = [f"seed {s}" for s in grid.columns]
        return grid


def load_experiment(name: str, results_dir: str | Path | None = None, quick: bool = False) -> ExperimentResults:
    """Load whatever is finished of experiment ``name`` (see :mod:`quadlab.runs.experiments`).

    ``results_dir`` defaults to :func:`results_root` (which raises
    :class:`ShippedResultsMissing` when there are no shipped results at all; a given
    ``results_dir``, a student's own, need not exist). ``quick=False`` (the default) reads the
    full-length runs whatever the quick-mode switch says: quick-mode runs have other ids and
    are never mistaken for them. Any number of finished runs, zero included, is fine;
    a run folder that does not verify raises :class:`quadlab.runs.results.ResultMismatch`.
    The rollouts carry foot contacts at the physics rate (0.01 s): recorded with the run, or
    for runs recorded before those existed, from their checksummed replay
    (:mod:`quadlab.analysis.replay`); a run with neither keeps its control-rate contacts.
    """
    from quadlab.analysis import load_rollouts_by_run
    from quadlab.runs.experiments import experiment_configs
    from quadlab.runs.results import load_history

    root = Path(results_dir) if results_dir is not None else results_root()
    configs = experiment_configs(name, quick=quick)
    history = load_history(configs, root)
    rollouts = load_rollouts_by_run(configs, root, physics_contacts=True)
    return ExperimentResults(name, configs, history, rollouts, root, quick)


__all__ = [
    "RESULTS_ENV",
    "FETCH_COMMAND",
    "ShippedResultsMissing",
    "results_root",
    "shipped_run",
    "user_results_dir",
    "install_origin",
    "FetchedResults",
    "fetch_results",
    "BOOK_MODULES",
    "fetch_book_modules",
    "ExperimentResults",
    "TrainingCost",
    "load_experiment",
]
