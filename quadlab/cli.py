"""The ``quadlab`` command line: train, sweep, status, claims, evaluate, video, figures, fetch-results, export-web.

(The benchmarks are a separate command, ``python -m quadlab.bench``.)

A mistake in what the user gave (a value out of range, a file where a folder is needed, a
run folder that does not verify) is reported as one line, ``quadlab <command>: error: ...``,
with exit status 2; options and paths are checked before any work starts. So is a problem of
the machine rather than of the code (a full disk, a name too long for the file system).
Anything else is a bug and keeps its traceback. A reader that goes away (``quadlab status |
head``) ends the command quietly, with exit status 141 as for a shell tool killed by SIGPIPE.

A ``.py`` grid file given as the experiment is run as a Python script by every command that
takes one (see :mod:`quadlab.runs.experiments`): only its code can tell its runs.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from quadlab.runs.config import ALGOS
from quadlab.sim.gaits import GAITS
from quadlab.sim.model import SPRING_CONDITIONS
from quadlab.util.validate import integer

#: Video formats ``quadlab video`` writes: suffix -> the codec mediapy is given.
VIDEO_CODECS = {".mp4": "h264", ".webm": "vp9", ".gif": "gif"}
#: Longest file name (bytes) and path (characters) accepted; Linux's NAME_MAX and PATH_MAX - 1.
NAME_MAX, PATH_MAX = 255, 4095
#: Exit status when the reader of the output went away (128 + SIGPIPE, as a shell tool).
EXIT_BROKEN_PIPE = 141


def _path(value: str) -> Path:
    """A path argument: not empty (``Path("")`` is the working folder, which nobody means by
    it), no name in it longer than the file system allows, and not longer than a path may be."""
    if not value.strip():
        raise argparse.ArgumentTypeError("an empty path; give a name (. for the working folder)")
    if len(value) > PATH_MAX:
        raise argparse.ArgumentTypeError(f"a path of {len(value)} characters; at most {PATH_MAX} are allowed")
    long = next((part for part in Path(value).parts if len(part.encode()) > NAME_MAX), None)
    if long is not None:
        raise argparse.ArgumentTypeError(
            f"a name of {len(long.encode())} bytes in the path ({long[:40]}...); at most {NAME_MAX} are allowed"
        )
    return Path(value)


def _add_results(p: argparse.ArgumentParser) -> None:
    p.add_argument("--results", default="results", type=_path, help="results folder (default: results)")
    p.add_argument(
        "--cache", default=None, type=_path, help="checkpoint cache (default: $QUADLAB_CACHE or ~/.cache/quadlab)"
    )


def _add_quick(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="shrink budgets to seconds (also QUADLAB_QUICK=1)")


def _choice(kind: str, allowed):
    def parse(value: str) -> str:
        if value not in allowed:
            raise argparse.ArgumentTypeError(f"unknown {kind} {value!r}; allowed: {', '.join(allowed)}")
        return value

    return parse


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="quadlab",
        description="Gait mode specification and trot-gallop "
        "energetics of a planar quadruped with SAC (Chai & Hayashibe, EMBC 2021).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("train", help="train one run from flags")
    p.add_argument(
        "--algo",
        type=_choice("learner", ALGOS),
        default="sac",
        help="sac (the paper's learner, default) or ppo (many environments, minutes per run)",
    )
    p.add_argument("--gait", type=_choice("gait", GAITS), default="gallop")
    p.add_argument("--target-speed", type=float, default=3.0)
    p.add_argument("--springs", type=_choice("spring condition", sorted(SPRING_CONDITIONS)), default="default")
    p.add_argument("--stiffness-scale", type=float, default=1.0)
    p.add_argument("--damping-scale", type=float, default=1.0)
    p.add_argument("--gait-delay", type=int, default=None)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--steps", type=int, default=None, help="total environment steps (default 400000 for sac, 2000000 for ppo)"
    )
    p.add_argument("--eval-every", type=int, default=None)
    p.add_argument("--eval-episodes", type=int, default=None)
    p.add_argument(
        "--threads",
        type=int,
        default=1,
        help="torch threads (default 1: these small networks train fastest on one core, one run per core)",
    )
    p.add_argument(
        "--restart",
        action="store_true",
        help="discard the run's checkpoint, whatever it holds, and train from step 0 (default: resume it, "
        "or refuse one that is not a whole checkpoint of this run)",
    )
    _add_quick(p)
    _add_results(p)

    p = sub.add_parser("sweep", help="run every missing run of an experiment (resumable)")
    p.add_argument(
        "experiment", help="gait-spec, trot-gallop, springs, paper, or a .yaml/.py grid file (a .py file is run)"
    )
    _add_quick(p)
    p.add_argument(
        "--workers", type=int, default=None, help="parallel runs (default: one per core; more than the cores is slower)"
    )
    p.add_argument("--backend", type=_choice("backend", ("local", "ray")), default="local")
    p.add_argument("--address", default=None, help="Ray cluster address (with --backend ray)")
    p.add_argument("--no-progress", action="store_true")
    _add_results(p)

    p = sub.add_parser("status", help="table of done, partial and missing runs")
    p.add_argument("experiment", help="an experiment's name or a .yaml/.py grid file (a .py file is run)")
    _add_quick(p)
    _add_results(p)

    p = sub.add_parser("claims", help="the claims table of an experiment (book/analysis_plan.md)")
    p.add_argument(
        "experiment", help="paper, paper-ppo, gait-spec, trot-gallop, springs, or a grid file (a .py file is run)"
    )
    p.add_argument("--csv", action="store_true", help="every column as CSV with a header (default: aligned text)")
    p.add_argument("--results", default="results", type=_path, help="results folder (default: results)")
    p.add_argument(
        "--gait-rule",
        choices=("modal", "phase"),
        default="modal",
        help="gait rows by each run's modal label (default) or by measured phase (the plan's amendment, rules 2-3)",
    )
    p.add_argument(
        "--family",
        choices=("original", "amended"),
        default="original",
        help="the Holm family as first planned (default) or amended: duplicates and undecidable rows out (rule 1)",
    )
    p.add_argument(
        "--energy-rate",
        choices=("control", "physics", "control-replay"),
        default="control",
        help="work per metre and cost of transport from the history (default) or the physics-rate table (rule 4)",
    )
    p.add_argument(
        "--physics-energy",
        type=_path,
        default=None,
        help="the physics-rate table's folder for --energy-rate (default: book/data/physics_energy)",
    )
    _add_quick(p)

    p = sub.add_parser("evaluate", help="evaluate a finished run's policy")
    p.add_argument("run", type=_path, help="a run folder (results/<run_id>)")
    p.add_argument("--episodes", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)

    p = sub.add_parser("video", help="render a finished run's policy to a video")
    p.add_argument("run", type=_path)
    p.add_argument("-o", "--output", type=_path, required=True, help="output .mp4, .webm or .gif")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--size", type=int, nargs=2, default=(320, 240), metavar=("W", "H"))

    p = sub.add_parser("figures", help="draw an experiment's figures from its results")
    p.add_argument("experiment")
    p.add_argument("-o", "--output", type=_path, required=True, help="output folder")
    _add_quick(p)
    _add_results(p)

    p = sub.add_parser("fetch-results", help="put the shipped results where the chapters and the grader find them")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--from",
        dest="source",
        type=_path,
        help="a clone of the repository, its results folder, or an archive of either",
    )
    where.add_argument("--url", help="download the repository's archive (.zip or .tar.gz) from this address")
    p.add_argument(
        "--to", type=_path, default=None, help="where to put them (default: $QUADLAB_RESULTS, else a per-user folder)"
    )
    p.add_argument("--replace", action="store_true", help="fetch them again where runs are already")
    p.add_argument(
        "--book-modules",
        type=_path,
        default=None,
        metavar="DIR",
        help="also copy the book's own modules (book/chapters, book/findings.py) into DIR, beside a chapter "
        "opened outside the repository",
    )

    p = sub.add_parser("export-web", help="export finished runs' policies for the book's live players")
    p.add_argument("runs", nargs="*", type=_path, help="run folders (results/<run_id>)")
    p.add_argument(
        "-o",
        "--output",
        type=_path,
        required=True,
        help="a .json or .js file (one run; .js loads from file://), or a folder: <run_id>.js each and index.js",
    )
    p.add_argument("--player-set", action="store_true", help="also the runs the book's players use, from --results")
    p.add_argument("--results", default="results", type=_path, help="results folder (default: results)")
    return parser


def _configs(args):
    from quadlab.runs.experiments import experiment_configs

    return experiment_configs(args.experiment, quick=True if args.quick else None)


#: Finished runs the status's recent pace is measured over (the latest by finishing time).
RECENT_RUNS = 10


def _status_summary(table, workers: int | None = None) -> str:
    """One paragraph under the status table: counts, the sweep's throughput so far, and the
    wall time left if ``workers`` runs (default: one per core) keep that per-run rate. With a
    ``finished`` column (done runs' finishing times), the rate is that of the latest
    :data:`RECENT_RUNS` finished runs, so that a speed-up or a busier machine shows."""
    from quadlab.runs.sweep import default_workers

    counts = table["state"].value_counts()
    parts = [f"{int(counts.get(k, 0))} {k}" for k in ("done", "partial", "missing")]
    if counts.get("corrupt", 0):
        parts.append(f"{int(counts['corrupt'])} corrupt")
    lines = [f"{len(table)} runs: " + ", ".join(parts)]
    steps = float(table["steps"].sum())
    wall_h = float(table["wall_min"].sum()) / 60
    total = float(table["total_steps"].sum())
    lines.append(
        f"steps trained: {steps:,.0f} of {total:,.0f} ({100 * steps / total:.0f} %)"
        + (f" in {wall_h:.1f} run-hours, {steps / (wall_h * 3600):.0f} steps/s per run" if wall_h else "")
    )
    done = table[table["state"] == "done"]
    rate, which = (steps / (wall_h * 3600), "that rate") if wall_h else (0.0, "")
    if len(done):
        lines.append(f"finished runs: median {done['wall_min'].median():.0f} min each")
        if "finished" in table:
            dated = done.dropna(subset=["finished"]).sort_values("finished")
            recent = dated.tail(RECENT_RUNS)
            if len(recent) < len(done) and recent["wall_min"].sum() > 0:
                rate = float(recent["steps"].sum()) / (float(recent["wall_min"].sum()) * 60)
                which = "the recent rate"
                lines.append(
                    f"the latest {len(recent)} finished runs (to {recent['finished'].iloc[-1]}): median "
                    f"{recent['wall_min'].median():.0f} min each, {rate:.0f} steps/s per run"
                )
        if len(done) == len(table) and "started" in table:
            span = _wall_span(done)
            if span:
                lines.append(span)
    left = total - steps
    if rate and left > 0:
        workers = workers or default_workers()
        hours = left / (rate * workers) / 3600
        lines.append(
            f"left: {left:,.0f} steps, about {hours:.1f} h of wall time at {which} with {workers} runs at a time"
        )
    return "\n".join(lines)


def _wall_span(done) -> str:
    """The sweep's wall time, from the first run's start to the last run's finish, when every
    run has both times (pauses between sessions included: it is the calendar span)."""
    import pandas as pd

    from quadlab.runs.provenance import TIMESTAMP_FORMAT

    started = pd.to_datetime(done["started"], format=TIMESTAMP_FORMAT, errors="coerce")
    finished = pd.to_datetime(done["finished"], format=TIMESTAMP_FORMAT, errors="coerce")
    if started.isna().any() or finished.isna().any():
        return ""
    hours = (finished.max() - started.min()).total_seconds() / 3600
    return (
        f"all runs finished: first started {done['started'].iloc[int(started.argmin())]}, last finished "
        f"{done['finished'].iloc[int(finished.argmax())]} ({hours:.1f} h of calendar time)"
    )


def _nearest_existing(path: Path) -> Path:
    return next(p for p in (path, *path.parents) if p.exists())  # "." or "/" at the latest


def _check_folder(option: str, path: Path | None, must_exist: bool = False) -> None:
    """A folder the command reads or makes: not a file, nor inside one."""
    if path is None:
        return
    if must_exist and not path.exists():
        raise ValueError(f"{option}: results folder {path} does not exist")
    found = _nearest_existing(path)
    if not found.is_dir():
        raise ValueError(f"{option} {path}" + (": " if found != path else " ") + f"{found} is a file; give a folder")


def _check_args(args) -> None:
    """Refuse bad values and paths up front: a run must not train for hours only to fail
    writing its result, nor a video render before its name is found unusable."""
    _check_folder("--results", getattr(args, "results", None), must_exist=args.command in ("status", "figures"))
    if args.command == "claims":
        _check_folder("--results", args.results, must_exist=True)
        if args.physics_energy is not None and args.energy_rate == "control":
            raise ValueError("--physics-energy is read with --energy-rate physics or control-replay only")
    _check_folder("--cache", getattr(args, "cache", None))
    if args.command == "figures":
        _check_folder("-o", args.output)
    if getattr(args, "seed", None) is not None:
        from quadlab.runs.config import MAX_SEED

        integer("--seed", args.seed, minimum=0, maximum=MAX_SEED)
    if args.command == "sweep" and args.address is not None and args.backend != "ray":
        raise ValueError(f"--address {args.address} is only used with --backend ray")
    if args.command == "train":
        for option in ("--steps", "--eval-every", "--eval-episodes"):
            value = getattr(args, option[2:].replace("-", "_"))
            if value is not None:
                integer(option, value)
        integer("--threads", args.threads, minimum=1)
    if args.command == "evaluate":
        integer("--episodes", args.episodes)
    if args.command == "video":
        allowed = ", ".join(VIDEO_CODECS)
        if args.output.is_dir():
            raise ValueError(f"-o {args.output} is a folder; give a video file name ending in {allowed}")
        if not _nearest_existing(args.output.parent).is_dir():
            raise ValueError(f"-o {args.output}: {_nearest_existing(args.output.parent)} is a file, not a folder")
        suffix = args.output.suffix.lower()
        if suffix not in VIDEO_CODECS:
            raise ValueError(
                f"-o {args.output}: {f'unknown video format {suffix!r}' if suffix else 'no suffix'}; allowed: {allowed}"
            )
        integer("--steps", args.steps)
        for name, value in zip(("W", "H"), args.size):
            integer(f"--size {name}", value)
    if args.command == "export-web":
        if args.player_set:
            _check_folder("--results", args.results, must_exist=True)
        if not args.runs and not args.player_set:
            raise ValueError("give a run folder, or --player-set for the runs the book's players use")
        suffix = args.output.suffix.lower()
        if suffix in (".json", ".js"):
            if len(args.runs) != 1 or args.player_set:
                raise ValueError(f"-o {args.output}: a {suffix} file holds one run; give a folder for several")
        elif suffix:
            raise ValueError(f"-o {args.output}: unknown suffix {suffix!r}; give a .json or .js file, or a folder")
        else:
            _check_folder("-o", args.output)


#: OS errors that, about a path the user named, are the user's to fix (not a bug).
_PATH_ERRORS = (FileNotFoundError, FileExistsError, IsADirectoryError, NotADirectoryError, PermissionError)


def _names_user_path(err: OSError, args) -> bool:
    """Whether ``err`` is about a path given on the command line, one inside it, or a
    folder on the way to it (which the command may have had to make)."""
    given = [Path(v).absolute() for v in vars(args).values() if isinstance(v, Path)]
    if isinstance(getattr(args, "experiment", None), str):
        given.append(Path(args.experiment).absolute())  # a grid file
    hit = [Path(str(n)).absolute() for n in (err.filename, err.filename2) if n is not None]
    return any(h == g or g in h.parents or h in g.parents for h in hit for g in given)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)  # its own errors print the usage line and exit 2
    try:
        _check_args(args)
        code = _dispatch(args)
        sys.stdout.flush()  # here, not at exit: a reader gone is then the BrokenPipeError below
        return code
    except BrokenPipeError:
        _drop_stdout()
        return EXIT_BROKEN_PIPE
    except ValueError as err:  # bad input, a run folder that does not verify (ResultMismatch)
        message = str(err)
    except (OSError, RuntimeError) as err:
        from quadlab.runs.sweep import system_problem

        found = system_problem(err)
        if found is not None:  # the machine's problem (a full disk, a name too long), not a bug
            message = found
        elif isinstance(err, _PATH_ERRORS) and _names_user_path(err, args):
            message = f"{err.filename}: {err.strerror}"
        else:
            raise  # about none of the user's paths: a bug, keep its traceback
    print(f"quadlab {args.command}: error: {' '.join(message.split())}", file=sys.stderr)
    return 2


def _drop_stdout() -> None:
    """Point stdout at /dev/null, so that Python's flush at exit does not fail a second time."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no file descriptor (a test's stdout): nothing to do
        pass


def _dispatch(args) -> int:
    if args.command == "train":
        from quadlab.runs.config import RunConfig
        from quadlab.runs.training import train_run

        overrides = {
            k: v
            for k, v in {
                "total_steps": args.steps,
                "eval_every": args.eval_every,
                "eval_episodes": args.eval_episodes,
            }.items()
            if v is not None
        }
        cfg = RunConfig(
            algo=args.algo,
            gait=args.gait,
            target_speed=args.target_speed,
            springs=args.springs,
            stiffness_scale=args.stiffness_scale,
            damping_scale=args.damping_scale,
            gait_delay=args.gait_delay,
            seed=args.seed,
        )
        from quadlab.util.quick import is_quick

        if args.quick or is_quick():
            cfg = cfg.quick()
        if "total_steps" in overrides and "eval_every" not in overrides:
            # a short run still gets a learning curve: evaluate at least at its end
            overrides["eval_every"] = min(cfg.eval_every, overrides["total_steps"])
        if overrides:
            cfg = RunConfig.from_dict({**cfg.to_dict(), **overrides})
        import torch

        torch.set_num_threads(args.threads)  # before torch does any work
        manifest = train_run(cfg, args.results, args.cache, restart=args.restart)
        print(json.dumps({"run_id": manifest["run_id"], "final_evaluation": manifest["final_evaluation"]}, indent=2))
        return 0
    if args.command == "sweep":
        from quadlab.runs.provenance import timestamp
        from quadlab.runs.sweep import pending_runs, sweep, sweep_summary

        # Time-stamped lines, so the sweep's log also gives its wall time across restarts.
        configs = _configs(args)
        print(f"{timestamp()} {args.experiment}: {len(configs)} runs -> {args.results}", flush=True)
        corrupt: dict[str, str] = {}  # reported by the sweep, which trains the other runs
        already = len(configs) - len(pending_runs(configs, args.results, corrupt)) - len(corrupt)
        done = sweep(
            configs,
            args.results,
            args.cache,
            workers=args.workers,
            backend=args.backend,
            address=args.address,
            progress=not args.no_progress,
            on_done=lambda m: print(
                f"{timestamp()} done {m['run_id']} in {m['timings']['train_wall_s']:.0f} s", flush=True
            ),
        )
        left = len(pending_runs(configs, args.results))
        print(f"{timestamp()} {sweep_summary(len(configs), already, len(done), left)}", flush=True)
        return 0
    if args.command == "status":
        import pandas as pd

        from quadlab.runs.config import condition_labels
        from quadlab.runs.results import run_state

        # Not strict: a corrupt run shows as such, with its reason below the table.
        configs = _configs(args)
        table = pd.DataFrame([run_state(c, args.results, args.cache, strict=False) for c in configs])
        # A label per exact condition: a SAC and a PPO run of one condition are two rows apart.
        labels = condition_labels(configs)
        table["condition"] = [labels[c.condition_key] for c in configs]
        table["wall_min"] = (table.pop("wall_s").astype(float) / 60).round(1)
        problems = table.pop("problem").dropna()
        with pd.option_context("display.width", 160, "display.max_rows", 500):
            print(table.drop(columns=["run_id", "started", "finished"], errors="ignore").to_string(index=False))
        for problem in problems:
            print(f"corrupt: {problem}")
        print(_status_summary(table))
        return 0
    if args.command == "claims":
        from quadlab.analysis.claims import claims_table
        from quadlab.analysis.gait_runs import load_rollouts_by_run
        from quadlab.analysis.shipped import load_experiment
        from quadlab.analysis.tables import claims_text
        from quadlab.util.quick import is_quick

        found = load_experiment(args.experiment, args.results, quick=bool(args.quick or is_quick()))
        if found.history.empty:
            raise ValueError(f"{args.experiment}: none of its {found.n_total} runs is finished in {args.results}")
        # the plan's gait labels: contacts at the physics rate (replayed for older runs)
        rollouts = load_rollouts_by_run(found.finished, args.results, physics_contacts=True)
        energy = None
        if args.energy_rate != "control":
            from quadlab.analysis.claims import load_physics_energy

            try:
                energy = load_physics_energy(args.physics_energy, found.results_dir)
            except FileNotFoundError as err:  # no table written yet: say where, in one line
                raise ValueError(str(err)) from None
        table = claims_table(
            found.history,
            rollouts,
            gait_rule=args.gait_rule,
            family=args.family,
            energy_rate=args.energy_rate,
            physics_energy=energy,
        )
        print(table.to_csv(index=False, float_format="%.6g") if args.csv else claims_text(table), end="")
        return 0
    if args.command == "evaluate":
        import pandas as pd

        from quadlab.measure.metrics import evaluate
        from quadlab.runs.config import RunConfig, make_env
        from quadlab.runs.results import load_policy, read_manifest

        cfg = RunConfig.from_dict(read_manifest(args.run)["config"])
        frame = evaluate(load_policy(args.run), make_env(cfg), episodes=args.episodes, seed=args.seed)
        assert isinstance(frame, pd.DataFrame)  # without return_rollouts; narrows the type for mypy
        with pd.option_context("display.width", 200):
            print(frame.to_string(index=False))
        return 0
    if args.command == "video":
        from quadlab.measure.render import render_episode, write_video
        from quadlab.runs.config import RunConfig, make_env
        from quadlab.runs.results import load_policy, read_manifest

        cfg = RunConfig.from_dict(read_manifest(args.run)["config"])
        policy = load_policy(args.run)
        env = make_env(cfg, render_mode="rgb_array", width=args.size[0], height=args.size[1])
        frames, _ = render_episode(policy, env, seed=args.seed, steps=args.steps)
        path = write_video(frames, args.output, fps=1 / env.dt, codec=VIDEO_CODECS[args.output.suffix.lower()])
        print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB, {len(frames)} frames)")
        return 0
    if args.command == "figures":
        from quadlab.analysis.plots import experiment_figures

        # report: a figure's text summary (energy-speed: what could and could not be estimated)
        paths = experiment_figures(
            args.experiment, args.results, args.output, quick=True if args.quick else None, report=print
        )
        for p in paths:
            print(p)
        return 0
    if args.command == "fetch-results":
        from quadlab.analysis.shipped import fetch_results

        got = fetch_results(args.source, args.url, args.to, replace=args.replace)
        print(
            f"{got.n_runs} shipped runs copied into {got.folder}"
            if got.copied
            else f"{got.n_runs} shipped runs are already in {got.folder} (--replace fetches them again)"
        )
        if args.book_modules is not None:
            from quadlab.analysis.shipped import fetch_book_modules

            written = fetch_book_modules(args.source, args.url, args.book_modules)
            print(f"{len(written)} of the book's modules copied into {Path(args.book_modules).resolve()}")
        return 0
    if args.command == "export-web":
        from quadlab.web.export import export_policy, export_runs, player_runs, write_export

        runs = [*args.runs, *(player_runs(args.results) if args.player_set else [])]
        if args.output.suffix:
            written = [write_export(export_policy(runs[0]), args.output)]
        else:
            written = export_runs(runs, args.output)
        for path in written:
            print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB)")
        return 0
    raise AssertionError(args.command)


if __name__ == "__main__":
    sys.exit(main())
