#!/usr/bin/env node
/* Run the book's player headless: exported policies for N control steps from a starting state
 * of their export, with the player's own stepping code (book/_static/player/sim.js) and the
 * vendored MuJoCo (book/_static/offline/mujoco/mujoco_wasm.js, or --mujoco PATH).
 *
 *   node scripts/player_rollout.js [--steps 1000] [--start 0] [--mujoco PATH] [--ulp-noise SEED]
 *                                  [--stiffness S] [--motors-off] POLICY.json|POLICY.js ...
 *   node scripts/player_rollout.js [--mujoco PATH] --jobs JOBS.json
 *
 * --stiffness S and --motors-off set the player's slider and check box before the first step.
 *
 * --ulp-noise SEED moves every action the actor computes by one float32 unit in the last place,
 * up or down at random (a generator seeded with SEED): the size of the difference between the
 * actor's float32 sums here and torch's. A policy whose distance after 1000 steps moves by more
 * than a millimetre under it amplifies rounding, and no replay can match its recording closer
 * than that spread. The stepping code is not touched: the harness wraps the actor.
 *
 * --jobs JOBS.json runs many rollouts in this one process (MuJoCo loads once): a list of
 * {"label", "file", "steps", "start", "ulp_noise", "stiffness", "motors_off", "positions"}
 * (all but file optional; positions: true adds the x position after every control step). A
 * job whose export the player refuses prints {"label", "file", "error"} and the others go on.
 *
 * Prints one JSON line per rollout: its label (jobs) or file, run_id, steps run, distance (m),
 * energy index, positive work (J), the x position every trace_every steps, the final qpos and
 * qvel, the recorded values the export carries, and the wall time of the stepping alone
 * (sim_s) against the simulated time (sim_time_s). Without --jobs, a refused export ends the
 * run with exit status 1 and one line on stderr.
 * tests/test_web_player.py compares the distance with Python's recorded rollout; python -m
 * quadlab.bench player times it.
 */
"use strict";

const fs = require("fs");
const path = require("path");

const REPO = path.resolve(__dirname, "..");

function parseArgs(argv) {
  const args = { steps: 1000, start: 0, mujoco: path.join(REPO, "book/_static/offline/mujoco/mujoco_wasm.js"), files: [] };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === "--steps") args.steps = Number(argv[++i]);
    else if (a === "--start") args.start = Number(argv[++i]);
    else if (a === "--mujoco") args.mujoco = argv[++i];
    else if (a === "--ulp-noise") args.ulpNoise = Number(argv[++i]);
    else if (a === "--stiffness") args.stiffness = Number(argv[++i]);
    else if (a === "--motors-off") args.motorsOff = true;
    else if (a === "--jobs") args.jobs = argv[++i];
    else args.files.push(a);
  }
  if (!Number.isInteger(args.steps) || args.steps < 1) throw new Error("--steps must be a positive integer");
  if (!args.files.length && !args.jobs) throw new Error("give at least one exported policy (.json or .js), or --jobs");
  if (args.files.length && args.jobs) throw new Error("give either policies or --jobs, not both");
  return args;
}

const docs = new Map(); // file -> its export, read once (a script registers only once)

function readExport(file) {
  if (docs.has(file)) return docs.get(file);
  let doc;
  if (file.endsWith(".json")) doc = JSON.parse(fs.readFileSync(file, "utf8"));
  else {
    const before = new Set(Object.keys(globalThis.QUADLAB_POLICIES || {}));
    require(path.resolve(file));
    const added = Object.keys(globalThis.QUADLAB_POLICIES || {}).filter((k) => !before.has(k));
    if (added.length !== 1) throw new Error(`${file} registered ${added.length} policies, expected 1`);
    doc = globalThis.QUADLAB_POLICIES[added[0]];
  }
  docs.set(file, doc);
  return doc;
}

/** Wrap `sim.actor` so that each action moves by one float32 ulp, up or down at random. */
function addUlpNoise(sim, seed) {
  let state = seed >>> 0 || 1;
  const bit = () => {
    state ^= state << 13;
    state >>>= 0;
    state ^= state >>> 17;
    state ^= state << 5;
    state >>>= 0;
    return state & 1;
  };
  const f = new Float32Array(1);
  const bits = new Int32Array(f.buffer);
  const actor = sim.actor;
  const act = actor.act.bind(actor);
  actor.act = (obs, action) => {
    act(obs, action);
    for (let i = 0; i < action.length; i++) {
      f[0] = action[i];
      if (f[0] === 0) continue;
      bits[0] += bit() ? 1 : -1; // the neighbouring float32 (same sign: |a| <= 1, never 0)
      action[i] = f[0];
    }
    return action;
  };
}

/** One rollout of `job` ({file, steps, start, ulpNoise, stiffness, motorsOff, positions}). */
function rollout(mujoco, Simulation, job, loadS) {
  const doc = readExport(job.file);
  const sim = new Simulation(mujoco, doc);
  try {
    sim.reset(job.start);
    if (job.ulpNoise !== undefined && job.ulpNoise !== null) addUlpNoise(sim, job.ulpNoise);
    if (job.stiffness !== undefined && job.stiffness !== null) sim.setStiffnessScale(job.stiffness);
    sim.motorsOff = Boolean(job.motorsOff);
    const every = (sim.recorded && sim.recorded.trace_every) || 50;
    const trace = [];
    const positions = job.positions ? [] : null;
    const t1 = process.hrtime.bigint();
    let n = 0;
    while (n < job.steps && sim.step()) {
      n++;
      if (n % every === 0) trace.push(sim.x);
      if (positions) positions.push(sim.x);
    }
    const simS = Number(process.hrtime.bigint() - t1) / 1e9;
    const row = {
      label: job.label === undefined ? null : job.label,
      file: job.file,
      run_id: doc.run_id,
      seed: sim.seed,
      ulp_noise: job.ulpNoise === undefined ? null : job.ulpNoise,
      steps: n,
      diverged: sim.diverged,
      x0: sim.x0,
      distance: sim.distance,
      energy_index: sim.energyIndex,
      positive_work: sim.positiveWork,
      positive_work_physics: sim.positiveWorkPhysics,
      x_trace: trace,
      qpos: Array.from(sim.v.qpos),
      qvel: Array.from(sim.v.qvel),
      recorded: sim.recorded,
      sim_s: simS,
      sim_time_s: n * sim.dt,
      mujoco_load_s: loadS,
    };
    if (positions) row.positions = positions;
    return row;
  } finally {
    sim.dispose();
  }
}

function readJobs(file) {
  const jobs = JSON.parse(fs.readFileSync(file, "utf8"));
  if (!Array.isArray(jobs)) throw new Error(`${file} must hold a list of jobs`);
  return jobs.map((j, i) => {
    if (!j || typeof j.file !== "string") throw new Error(`job ${i} of ${file} names no exported policy (file)`);
    const steps = j.steps === undefined ? 1000 : j.steps;
    if (!Number.isInteger(steps) || steps < 1) throw new Error(`job ${i}: steps must be a positive integer`);
    return {
      label: j.label === undefined ? String(i) : j.label,
      file: j.file,
      steps,
      start: j.start === undefined ? 0 : j.start,
      ulpNoise: j.ulp_noise,
      stiffness: j.stiffness,
      motorsOff: j.motors_off,
      positions: Boolean(j.positions),
    };
  });
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  const { Simulation, ExportError } = require(path.join(REPO, "book/_static/player/sim.js"));
  const jobs = args.jobs
    ? readJobs(args.jobs)
    : args.files.map((file) => ({
        file,
        steps: args.steps,
        start: args.start,
        ulpNoise: args.ulpNoise,
        stiffness: args.stiffness,
        motorsOff: args.motorsOff,
      }));
  const t0 = process.hrtime.bigint();
  const loadMujoco = require(path.resolve(args.mujoco));
  const mujoco = await loadMujoco();
  const loadS = Number(process.hrtime.bigint() - t0) / 1e9;
  for (const job of jobs) {
    let row;
    try {
      row = rollout(mujoco, Simulation, job, loadS);
    } catch (err) {
      if (!args.jobs || !(err instanceof ExportError)) throw err;
      row = { label: job.label, file: job.file, error: err.message };
    }
    console.log(JSON.stringify(row));
  }
}

main().catch((err) => {
  console.error(`player_rollout: ${err && err.message ? err.message : err}`);
  process.exit(1);
});
