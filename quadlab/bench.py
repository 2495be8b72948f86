"""Benchmarks the repository keeps: ``python -m quadlab.bench env``, ``train``, ``learn``, ``live`` and ``player``.

``env``: raw ``mujoco.mj_step`` of the same model (``frame_skip`` physics steps per control
step) against our environment's step with a gait wrapper, measured in interleaved rounds so
that load from other processes hits both alike; the best round of each is reported
(the least disturbed one). Target: our step costs at most 1.3x the raw physics.

``train``: SAC environment steps per second for (a) one SB3 process with torch's default
threads and (b) the sweep runner's pool, one single-threaded process per core, run at the
same time; target on 2 cores: (b) at least 1.6x (a).

``learn``: SAC and PPO side by side, one single-threaded process each, for the same wall
budget, each evaluated on the training schedule (3 deterministic 50 s episodes every
``eval_every`` steps, evaluation time counted in the wall time as in a run's history). It
prints each learner's environment steps per second of training, their ratio, and the wall
time at which each first runs 100 m (mean of the evaluation's episodes); SAC's from the
shipped histories when it does not get there within the budget.

``live``: chapter 4's live run (:func:`quadlab.studies.live_training.demo_config`, full mode)
trained for each of ``--seeds`` seeds, one single-threaded process per core. It prints the
steps at which each seed's evaluation first ran 100 m within the budget of
:data:`~quadlab.studies.live_training.DEMO_STEPS` steps. Target: at least 9 of 10 seeds get
there, and the chapter's own seed does.

``player``: the book's live player (:mod:`quadlab.web.player_bench`): its simulation's speed
against real time in Node.js and in headless Chromium, per exported policy (target: at least
10x), the frames per second two players draw side by side (target: 60), and the time from
pressing play on a fresh page to the first frame (target: at most 3 s).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np


def bench_env(steps: int = 2000, rounds: int = 7, gait: str = "trot") -> dict[str, float]:
    import gymnasium as gym
    import mujoco

    import quadlab.sim.env  # noqa: F401  (registers the environment)

    env = gym.make("quadlab/PlanarQuadruped-v0", gait=gait, episode_steps=10**9)
    env.reset(seed=0)
    base = env.unwrapped
    model = base.model
    data = mujoco.MjData(model)
    data.qpos[:] = base.data.qpos
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, base.action_space.shape[0])).astype(np.float32)
    ctrls = np.stack([base.gait.now @ a for a in actions.astype(np.float64)])
    frame_skip = base.frame_skip

    def raw() -> float:
        mujoco.mj_resetData(model, data)
        t = time.perf_counter()
        for u in ctrls:
            data.ctrl[:] = u
            mujoco.mj_step(model, data, nstep=frame_skip)
        return time.perf_counter() - t

    def wrapped() -> float:
        env.reset(seed=0)
        t = time.perf_counter()
        for a in actions:
            env.step(a)
        return time.perf_counter() - t

    raw_times, env_times = [], []
    for _ in range(rounds):
        raw_times.append(raw())
        env_times.append(wrapped())
    raw_best, env_best = min(raw_times), min(env_times)
    return {
        "gait": gait,
        "control_steps_per_round": steps,
        "raw_steps_per_s": steps / raw_best,
        "env_steps_per_s": steps / env_best,
        "ratio_env_over_raw": env_best / raw_best,
        "target_ratio": 1.3,
    }


def _train_worker(args: tuple[int, int | None, int]) -> dict[str, float]:
    steps, threads, seed = args
    import torch

    if threads is not None:
        torch.set_num_threads(threads)
    from quadlab.runs.config import RunConfig
    from quadlab.runs.sac import make_sac

    cfg = RunConfig(gait="gallop", seed=seed, total_steps=steps, learning_starts=200, eval_every=min(1000, steps))
    model = make_sac(cfg)
    t = time.perf_counter()
    model.learn(total_timesteps=steps, progress_bar=False)
    elapsed = time.perf_counter() - t
    return {"steps": steps, "seconds": elapsed, "threads": torch.get_num_threads()}


def bench_train(steps: int = 3000, workers: int | None = None) -> dict[str, float]:
    """Environment steps per second of SAC training: one default-threaded process versus
    the runner's pool (one single-threaded process per core, all at once)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    from quadlab.runs.sweep import default_workers

    workers = workers or default_workers()
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=ctx) as pool:
        single = pool.submit(_train_worker, (steps, None, 0)).result()
    t = time.perf_counter()
    with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        results = list(pool.map(_train_worker, [(steps, 1, i) for i in range(workers)]))
    wall = time.perf_counter() - t
    single_rate = single["steps"] / single["seconds"]
    # Throughput of the pool: all steps over the slowest worker's learning time (start-up
    # of the processes is not training and is excluded, as for the single process).
    pool_rate = sum(r["steps"] for r in results) / max(r["seconds"] for r in results)
    return {
        "steps_per_process": steps,
        "single_process_threads": single["threads"],
        "single_steps_per_s": single_rate,
        "pool_workers": workers,
        "pool_steps_per_s": pool_rate,
        "pool_wall_s_including_startup": wall,
        "ratio_pool_over_single": pool_rate / single_rate,
        "target_ratio": 1.6,
    }


def _learn_worker(args: tuple[str, str, float, float, int]) -> dict:
    """Train one learner for ``seconds`` of wall time, evaluating on its schedule."""
    algo, gait, target_speed, seconds, seed = args
    import torch

    torch.set_num_threads(1)
    from quadlab.runs.config import RunConfig, make_env
    from quadlab.runs.learners import learner
    from quadlab.runs.training import evaluate_policy_rows

    cfg = RunConfig(algo=algo, gait=gait, target_speed=target_speed, seed=seed)
    impl = learner(algo)
    model, eval_env = impl.make_model(cfg), make_env(cfg)
    start = time.perf_counter()
    train_s, rows = 0.0, []
    while time.perf_counter() - start < seconds:
        t = time.perf_counter()
        model.learn(cfg.eval_every, reset_num_timesteps=False, progress_bar=False)
        train_s += time.perf_counter() - t
        rows += evaluate_policy_rows(
            impl.current_policy(model), eval_env, cfg, int(model.num_timesteps), time.perf_counter() - start
        )
    return {
        "algo": algo,
        "steps": int(model.num_timesteps),
        "train_s": train_s,
        "wall_s": time.perf_counter() - start,
        "rows": rows,
    }


def _first_reach(rows: list[dict], metres: float) -> tuple[float, float]:
    """``(wall seconds, steps)`` of the first evaluation that ran ``metres`` (NaNs if none)."""
    import pandas as pd

    from quadlab.analysis.curves import time_to_reach

    reach = time_to_reach(pd.DataFrame(rows).assign(run_id="bench"), metres).iloc[0]
    return float(reach["wall_time"]), float(reach["timesteps"])


def bench_learn(
    seconds: float = 300.0, gait: str = "gallop", target_speed: float = 3.0, seed: int = 0, metres: float = 100.0
) -> dict:
    """SAC and PPO side by side for ``seconds`` each (one process each, at the same time)."""
    import math
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        jobs = {algo: pool.submit(_learn_worker, (algo, gait, target_speed, seconds, seed)) for algo in ("sac", "ppo")}
        runs = {algo: job.result() for algo, job in jobs.items()}
    out: dict = {"gait": gait, "target_speed": target_speed, "seed": seed, "budget_s": seconds, "metres": metres}
    for algo, run in runs.items():
        reach_s, reach_steps = _first_reach(run["rows"], metres)
        out[algo] = {
            "steps": run["steps"],
            "train_steps_per_s": run["steps"] / run["train_s"],
            "wall_s": run["wall_s"],
            "reach_s": reach_s,
            "reach_steps": reach_steps,
            "final_distance": float(sum(r["distance"] for r in run["rows"][-3:]) / min(3, len(run["rows"]))),
        }
    out["ratio_ppo_over_sac_steps_per_s"] = out["ppo"]["train_steps_per_s"] / out["sac"]["train_steps_per_s"]
    if math.isnan(out["sac"]["reach_s"]):
        out["sac"]["reach_s_shipped"] = _shipped_reach(gait, target_speed, metres)
    return out


def _shipped_reach(gait: str, target_speed: float, metres: float) -> list[float]:
    """Wall seconds at which each shipped SAC run of the condition first ran ``metres``."""
    from quadlab.analysis.curves import time_to_reach
    from quadlab.analysis.shipped import load_experiment
    from quadlab.runs.config import RunConfig

    condition = RunConfig(gait=gait, target_speed=target_speed).condition
    history = load_experiment("paper").history
    reach = time_to_reach(history[history["condition"] == condition], metres)
    return [round(x, 1) for x in reach["wall_time"]]


def _live_worker(seed: int) -> dict:
    import torch

    torch.set_num_threads(1)  # one process per core, set before torch does any work
    from quadlab.studies.live_training import demo_config, train_demo

    start = time.perf_counter()
    demo = train_demo(demo_config("gallop", seed=seed), live=False)
    reach_s, reach_steps = demo.first_reach(100.0)
    final = float(demo.history.groupby("timesteps")["distance"].mean().iloc[-1])
    return {
        "seed": seed,
        "reach_steps": reach_steps,
        "reach_s": reach_s,
        "final_distance": final,
        "wall_s": time.perf_counter() - start,
    }


def bench_live(seeds: int = 10, workers: int = 2, only: list[int] | None = None) -> dict:
    """Chapter 4's live run for seeds 0 .. ``seeds`` - 1 (or the seeds in ``only``): when each
    first runs 100 m."""
    import math
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    from quadlab.studies.live_training import DEMO_SEED, DEMO_STEPS

    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        runs = list(pool.map(_live_worker, only if only else range(seeds)))
    reached = [r for r in runs if not math.isnan(r["reach_steps"])]
    demo = next((r for r in runs if r["seed"] == DEMO_SEED), None)
    return {
        "budget_steps": DEMO_STEPS,
        "demo_seed": DEMO_SEED,
        "runs": runs,
        "reached": len(reached),
        "seeds": len(runs),
        "demo_seed_reached": bool(demo is not None and not math.isnan(demo["reach_steps"])),
        "target": "at least 9 of 10 seeds, the chapter's seed among them",
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m quadlab.bench", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="what", required=True)
    p_env = sub.add_parser("env", help="environment step versus raw MuJoCo stepping")
    p_env.add_argument("--steps", type=int, default=2000)
    p_env.add_argument("--rounds", type=int, default=7)
    p_env.add_argument("--gait", default="trot")
    p_train = sub.add_parser("train", help="SAC steps/s: one process versus the pool")
    p_train.add_argument("--steps", type=int, default=3000)
    p_train.add_argument("--workers", type=int, default=None)
    p_learn = sub.add_parser("learn", help="SAC and PPO side by side for a wall budget: steps/s, time to 100 m")
    p_learn.add_argument("--seconds", type=float, default=300.0)
    p_learn.add_argument("--gait", default="gallop")
    p_learn.add_argument("--target-speed", type=float, default=3.0)
    p_learn.add_argument("--seed", type=int, default=0)
    p_live = sub.add_parser("live", help="chapter 4's live run over several seeds: does each run 100 m in budget?")
    p_live.add_argument("--seeds", type=int, default=10)
    p_live.add_argument("--workers", type=int, default=2)
    p_live.add_argument("--only", type=int, nargs="+", default=None, help="these seeds instead of 0 .. seeds - 1")
    p_player = sub.add_parser("player", help="the live player: sim speed in Node.js and Chromium, fps, first frame")
    p_player.add_argument("--rounds", type=int, default=2, help="rounds of the stepping (the best is kept)")
    p_player.add_argument("--seconds", type=float, default=10.0, help="wall seconds over which the frames are counted")
    args = parser.parse_args(argv)
    if args.what == "player":
        from quadlab.web.player_bench import bench_player

        result = bench_player(args.rounds, args.seconds)
        for where in ("node", "chromium"):
            for run_id, r in result[where].items():
                print(f"{where:8} {run_id:36} {r['x_real_time']:6.1f} x real time ({r['sim_s']:.2f} s for 50 s)")
        for p in result["drawing"]["players"]:
            print(
                f"drawing  {p['run_id']:36} {p['fps']:6.1f} frames/s ({p['frame_work_ms']:.2f} ms of work each), "
                f"clock {p['clock_x_real_time']:.2f} x real time, first frame {p['first_frame_s']:.2f} s after play"
            )
        print(json.dumps(result, indent=2))
        for name, ok in result["met"].items():
            print(f"{name}: {'target met' if ok else 'TARGET MISSED'}")
        return 0 if all(result["met"].values()) else 1
    if args.what == "live":
        result = bench_live(args.seeds, args.workers, args.only)
        for r in result["runs"]:
            reach = f"{r['reach_steps']:,.0f} steps" if r["reach_steps"] == r["reach_steps"] else "not within budget"
            print(f"seed {r['seed']}: first 100 m at {reach}; last evaluation {r['final_distance']:.1f} m")
        print(json.dumps(result, indent=2))
        ok = result["reached"] >= 0.9 * result["seeds"] and result["demo_seed_reached"]
        print(f"{result['reached']} of {result['seeds']} seeds ran 100 m within {result['budget_steps']:,} steps")
        print("target met" if ok else "TARGET MISSED")
        return 0 if ok else 1
    if args.what == "learn":
        result = bench_learn(args.seconds, args.gait, args.target_speed, args.seed)
        for algo in ("sac", "ppo"):
            r = result[algo]
            reach = (
                f"{r['reach_s'] / 60:.1f} min ({r['reach_steps']:,.0f} steps)"
                if r["reach_s"] == r["reach_s"]
                else f"not within {args.seconds:.0f} s"
            )
            print(
                f"{algo}: {r['train_steps_per_s']:7.0f} steps/s of training, {r['steps']:,} steps, "
                f"last distance {r['final_distance']:.1f} m, first 100 m: {reach}"
            )
        if "reach_s_shipped" in result["sac"]:
            print(
                "sac, shipped runs of this condition, first 100 m at (min):",
                [round(s / 60, 1) for s in result["sac"]["reach_s_shipped"]],
            )
        print(f"ratio PPO / SAC steps/s: {result['ratio_ppo_over_sac_steps_per_s']:.1f}")
        print(json.dumps(result, indent=2))
        return 0
    if args.what == "env":
        result = bench_env(args.steps, args.rounds, args.gait)
        ok = result["ratio_env_over_raw"] <= result["target_ratio"]
        print(f"raw mujoco:  {result['raw_steps_per_s']:9.0f} control steps/s")
        print(f"quadlab env: {result['env_steps_per_s']:9.0f} control steps/s ({args.gait})")
    else:
        result = bench_train(args.steps, args.workers)
        ok = result["ratio_pool_over_single"] >= result["target_ratio"]
        print(f"one process ({result['single_process_threads']} threads): {result['single_steps_per_s']:7.1f} steps/s")
        print(f"pool of {result['pool_workers']} x 1 thread:        {result['pool_steps_per_s']:7.1f} steps/s")
    print(json.dumps(result, indent=2))
    print("target met" if ok else "TARGET MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
