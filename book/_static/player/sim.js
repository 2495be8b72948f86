/* quadlab player: the stepping code (physics, gait map, policy, measurements).
 *
 * One classic script, no build step, no dependencies: in a page it defines the global
 * QuadlabSim; under Node.js `require()` returns the same object. The page's player
 * (player.js) and the faithfulness check (scripts/player_rollout.js, run by
 * tests/test_web_player.py) both step the robot with this file, so what the test checks is
 * what the reader sees.
 *
 * It reads a policy exported by `quadlab export-web` (quadlab/web/export.py: the format and
 * its entries are described there) and MuJoCo compiled to WebAssembly (the npm package
 * mujoco-js, unpacked by scripts/fetch_web_assets.py), and does what the Python environment
 * quadlab.sim.env.PlanarQuadrupedEnv does in a control step:
 *
 *   action = actor(observation)          float32, as Stable-Baselines3 computes it
 *   u      = clip(now a(t) + delayed a(t - delay), -1, 1)      the gait map, float64
 *   frame_skip x mj_step                 reading the foot contacts after every physics step
 *   speed  = (x after - x before) / dt   energy index += u . u
 *   positive work += sum_i max(gear_i u_i dq_i, 0), per control step (as the recorded rollouts)
 *   and per physics step (the cost of transport shown, as the book's analysis plan, rule 4)
 */
(function (root, factory) {
  if (typeof module === "object" && module.exports) module.exports = factory();
  else root.QuadlabSim = factory();
})(typeof globalThis !== "undefined" ? globalThis : this, function () {
  "use strict";

  const FORMAT = "quadlab-web-policy";
  const VERSION = 1;
  const fround = Math.fround;

  /** A readable, one-line error for an export the player cannot run. */
  class ExportError extends Error {}

  function fail(message) {
    throw new ExportError(message);
  }

  function base64Bytes(text) {
    if (typeof atob === "function") {
      const raw = atob(text);
      const bytes = new Uint8Array(raw.length);
      for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
      return bytes;
    }
    return new Uint8Array(Buffer.from(text, "base64")); // Node.js before atob
  }

  /** A float32 array of the export ({dtype, shape, base64}, little-endian) as a Float32Array. */
  function float32(entry, name, shape) {
    if (!entry || entry.dtype !== "float32" || typeof entry.base64 !== "string") {
      fail(`${name} is not a float32 array`);
    }
    const got = entry.shape || [];
    if (shape && (got.length !== shape.length || got.some((n, i) => n !== shape[i]))) {
      fail(`${name} has shape [${got}], expected [${shape}]`);
    }
    const bytes = base64Bytes(entry.base64);
    const count = got.reduce((a, b) => a * b, 1);
    if (bytes.length !== 4 * count) fail(`${name} holds ${bytes.length} bytes, its shape needs ${4 * count}`);
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    const out = new Float32Array(count);
    for (let i = 0; i < count; i++) out[i] = view.getFloat32(4 * i, true);
    return out;
  }

  function matrix(rows, name, nRows, nCols) {
    if (!Array.isArray(rows) || rows.length !== nRows) fail(`${name} must have ${nRows} rows`);
    const out = new Float64Array(nRows * nCols);
    rows.forEach((row, i) => {
      if (!Array.isArray(row) || row.length !== nCols) fail(`${name} row ${i} must have ${nCols} entries`);
      row.forEach((v, j) => {
        if (typeof v !== "number" || !Number.isFinite(v)) fail(`${name}[${i}][${j}] is not a finite number`);
        out[i * nCols + j] = v;
      });
    });
    return out;
  }

  /** The deterministic actor: float32 layers, as torch evaluates them (each output rounded to
   *  float32; sums in float64, which differs from torch's float32 sums by about one unit in
   *  the last place). */
  class Actor {
    constructor(spec, obsDim, actionDim) {
      if (!spec || spec.kind !== "mlp") fail("the policy is not an MLP");
      this.layers = [];
      let width = obsDim;
      (spec.layers || []).forEach((layer, i) => {
        if (layer.op === "linear") {
          if (layer.in !== width) fail(`layer ${i} takes ${layer.in} inputs, the one before gives ${width}`);
          this.layers.push({
            op: "linear",
            in: layer.in,
            out: layer.out,
            weight: float32(layer.weight, `layer ${i} weight`, [layer.out, layer.in]),
            bias: float32(layer.bias, `layer ${i} bias`, [layer.out]),
          });
          width = layer.out;
        } else if (layer.op === "relu" || layer.op === "tanh") {
          this.layers.push({ op: layer.op });
        } else {
          fail(`layer ${i} is ${JSON.stringify(layer.op)}; the player runs linear, relu and tanh layers`);
        }
      });
      if (width !== actionDim) fail(`the actor gives ${width} actions, the gait map takes ${actionDim}`);
      const out = spec.output || {};
      if (out.op !== "unscale" && out.op !== "clip") fail(`unknown output ${JSON.stringify(out.op)}`);
      this.output = out.op;
      this.low = Float64Array.from(out.low);
      this.high = Float64Array.from(out.high);
      const norm = spec.input && spec.input.normalization;
      this.norm = norm
        ? {
            mean: Float64Array.from(norm.mean),
            scale: Float64Array.from(norm.var, (v) => Math.sqrt(v + norm.epsilon)),
            clip: norm.clip,
          }
        : null;
      if (this.norm && this.norm.mean.length !== obsDim) fail("the normalisation does not fit the observation");
      const widest = Math.max(obsDim, ...this.layers.map((l) => l.out || 0));
      this.a = new Float64Array(widest);
      this.b = new Float64Array(widest);
      this.obsDim = obsDim;
      this.actionDim = actionDim;
    }

    /** The action for observation `obs` (Float64Array) into `action` (Float64Array). */
    act(obs, action) {
      let x = this.a;
      let y = this.b;
      const n = this.obsDim;
      const norm = this.norm;
      for (let i = 0; i < n; i++) {
        let v = obs[i];
        if (norm) {
          v = (v - norm.mean[i]) / norm.scale[i];
          v = v < -norm.clip ? -norm.clip : v > norm.clip ? norm.clip : v;
        }
        x[i] = fround(v);
      }
      let width = n;
      for (const layer of this.layers) {
        if (layer.op === "linear") {
          const w = layer.weight;
          const bias = layer.bias;
          const m = layer.in;
          for (let j = 0; j < layer.out; j++) {
            let s = 0;
            const row = j * m;
            for (let i = 0; i < m; i++) s += w[row + i] * x[i];
            y[j] = fround(s + bias[j]);
          }
          width = layer.out;
          const t = x;
          x = y;
          y = t;
        } else if (layer.op === "relu") {
          for (let i = 0; i < width; i++) if (x[i] < 0) x[i] = 0;
        } else {
          for (let i = 0; i < width; i++) x[i] = fround(Math.tanh(x[i]));
        }
      }
      for (let i = 0; i < this.actionDim; i++) {
        const lo = this.low[i];
        const hi = this.high[i];
        let v = x[i];
        if (this.output === "unscale") {
          // SB3: low + 0.5 (a + 1) (high - low), in float32
          v = fround(lo + fround(fround(0.5 * fround(v + 1)) * fround(hi - lo)));
        } else {
          v = v < lo ? lo : v > hi ? hi : v;
        }
        action[i] = v;
      }
      return action;
    }
  }

  /** The gait map with its delay line: u = clip(now a(t) + delayed a(t - delay), -1, 1). */
  class GaitMap {
    constructor(spec, nu) {
      const a = spec.action_dim;
      if (!Number.isInteger(a) || a < 1) fail("the gait map has no action size");
      this.nu = nu;
      this.actionDim = a;
      this.now = matrix(spec.now, "gait map now", nu, a);
      this.delayed = spec.delayed ? matrix(spec.delayed, "gait map delayed", nu, a) : null;
      this.delay = spec.delay | 0;
      this.history = [];
      this.reset();
    }

    reset() {
      const n = Math.max(this.delay, 1);
      this.history = Array.from({ length: n }, () => new Float64Array(this.actionDim));
    }

    map(action, u) {
      const a = this.actionDim;
      const old = this.delayed ? (this.delay === 0 ? action : this.history[0]) : null;
      for (let r = 0; r < this.nu; r++) {
        let s = 0;
        for (let c = 0; c < a; c++) s += this.now[r * a + c] * action[c];
        if (old) {
          let d = 0;
          for (let c = 0; c < a; c++) d += this.delayed[r * a + c] * old[c];
          s += d;
        }
        u[r] = s < -1 ? -1 : s > 1 ? 1 : s;
      }
      if (this.delayed && this.delay > 0) {
        this.history.shift();
        this.history.push(Float64Array.from(action));
      }
      return u;
    }
  }

  /** A small seeded generator (mulberry32) for starting states of seeds that were not exported. */
  function generator(seed) {
    let s = seed >>> 0;
    const uniform = () => {
      s = (s + 0x6d2b79f5) >>> 0;
      let t = s;
      t = Math.imul(t ^ (t >>> 15), t | 1);
      t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
      return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
    };
    const normal = () => {
      const u = 1 - uniform();
      return Math.sqrt(-2 * Math.log(u)) * Math.cos(2 * Math.PI * uniform());
    };
    return { uniform, normal };
  }

  function checkExport(doc) {
    if (!doc || doc.format !== FORMAT) fail("not a quadlab policy export (its format is not " + FORMAT + ")");
    if (doc.version !== VERSION) fail(`export version ${doc.version}; this player reads version ${VERSION}`);
  }

  let modelCount = 0;

  /** One robot: a MuJoCo model and data of the exported body, the actor and the gait map. */
  class Simulation {
    /** @param mujoco the loaded mujoco-js module; @param doc an export (parsed JSON). */
    constructor(mujoco, doc) {
      checkExport(doc);
      this.mujoco = mujoco;
      this.doc = doc;
      const path = `/quadlab-model-${++modelCount}.xml`;
      mujoco.FS.writeFile(path, doc.model.xml);
      try {
        this.model = mujoco.MjModel.loadFromXML(path);
      } catch (err) {
        fail(`MuJoCo did not load the exported body (${err && err.message ? err.message : err})`);
      } finally {
        mujoco.FS.unlink(path);
      }
      this.data = new mujoco.MjData(this.model);
      const m = this.model;
      if (m.nq !== doc.model.nq || m.nv !== doc.model.nv || m.nu !== doc.model.nu) {
        fail(`the body has nq ${m.nq}, nv ${m.nv}, nu ${m.nu}; the export says ${doc.model.nq}, ${doc.model.nv}, ${doc.model.nu}`);
      }
      this.frameSkip = doc.control.frame_skip;
      this.dt = doc.control.dt;
      this.timestep = m.opt.timestep;
      this.targetSpeed = doc.task.target_speed;
      this.energyWeight = doc.task.energy_weight;
      this.mass = doc.model.mass;
      this.gravity = doc.model.gravity;
      this.gear = Float64Array.from(doc.model.gear);
      this.source = doc.observation.source.map(([kind, i]) => (kind === "qpos" ? i : m.nq + i));
      if (this.source.length !== doc.observation.layout.length) fail("the observation layout and its sources differ in length");
      this.gait = new GaitMap(doc.gait, m.nu);
      this.actor = new Actor(doc.policy, this.source.length, this.gait.actionDim);
      const id = (type, name) => {
        const i = mujoco.mj_name2id(m, mujoco.mjtObj[type].value, name);
        if (i < 0) fail(`the body has no ${type.slice(6).toLowerCase()} ${name}`);
        return i;
      };
      this.torso = id("mjOBJ_BODY", doc.model.torso);
      this.feet = doc.feet.map((f) => ({ name: f.name, sensor: f.sensor_adr, geom: id("mjOBJ_GEOM", f.geom) }));
      this.legJoints = doc.model.leg_joints.map((name) => id("mjOBJ_JOINT", name));
      this.refreshViews();
      this.baseStiffness = this.legJoints.map((j) => this.views.stiffness[j]);
      this.stiffnessScale = 1;
      this.obs = new Float64Array(this.source.length);
      this.action = new Float64Array(this.gait.actionDim);
      this.u = new Float64Array(m.nu);
      this.state = new Float64Array(m.nq + m.nv);
      this.qBefore = new Float64Array(m.nq);
      this.qSub = new Float64Array(m.nu);
      this.substepContacts = new Uint8Array(this.frameSkip * this.feet.length);
      this.contacts = this.feet.map(() => false);
      this.k = 0; // physics steps done of the control step under way
      this.motorsOff = false;
      this.pushSteps = 0;
      this.pushForce = 0;
      this.reset(0);
    }

    /** Views into MuJoCo's memory; made again when the memory grew (old views are then empty). */
    refreshViews() {
      const m = this.model;
      const d = this.data;
      this.views = {
        qpos: d.qpos,
        qvel: d.qvel,
        ctrl: d.ctrl,
        sensordata: d.sensordata,
        xfrc: d.xfrc_applied,
        stiffness: m.jnt_stiffness,
        geom_xpos: d.geom_xpos,
        geom_xmat: d.geom_xmat,
      };
    }

    get v() {
      if (this.views.qpos.length === 0) this.refreshViews();
      return this.views;
    }

    /** Start again: `start` an index into the export's recorded starting states, or
     *  {seed} (a recorded episode's seed gives its exact state; any other seed draws the
     *  environment's reset noise with this file's own generator). */
    reset(start) {
      const mj = this.mujoco;
      const doc = this.doc;
      let qpos;
      let qvel;
      let recorded = null;
      let seed;
      if (typeof start === "number") {
        const s = doc.starts[start];
        if (!s) fail(`the export has no starting state ${start}`);
        ({ qpos, qvel, seed, recorded } = s);
      } else {
        seed = start.seed >>> 0;
        const s = doc.starts.find((x) => x.seed === seed);
        if (s) ({ qpos, qvel, recorded } = s);
        else {
          const g = generator(seed);
          const k = doc.reset.noise_scale;
          qpos = doc.reset.qpos0.map((q) => q + (2 * g.uniform() - 1) * k);
          qvel = doc.reset.qvel0.map((q) => q + k * g.normal());
        }
      }
      mj.mj_resetData(this.model, this.data);
      const v = this.v;
      v.qpos.set(qpos);
      v.qvel.set(qvel);
      v.xfrc.fill(0);
      this.setStiffnessScale(this.stiffnessScale);
      mj.mj_forward(this.model, this.data);
      this.gait.reset();
      this.seed = seed;
      this.recorded = recorded;
      this.steps = 0;
      this.x0 = v.qpos[0];
      this.x = v.qpos[0];
      this.speed = 0;
      this.energyIndex = 0;
      this.positiveWork = 0;
      this.positiveWorkPhysics = 0;
      this.diverged = false;
      this.pushSteps = 0;
      this.k = 0;
      this.feet.forEach((f, i) => {
        this.contacts[i] = v.sensordata[f.sensor] > 0;
      });
    }

    observe() {
      const v = this.v;
      const nq = this.model.nq;
      for (let k = 0; k < this.source.length; k++) {
        const i = this.source[k];
        this.obs[k] = i < nq ? v.qpos[i] : v.qvel[i - nq];
      }
      return this.obs;
    }

    /** Scale every leg joint's spring (1: the body the policy was trained on). */
    setStiffnessScale(scale) {
      this.stiffnessScale = scale;
      const stiffness = this.v.stiffness;
      this.legJoints.forEach((j, k) => {
        stiffness[j] = this.baseStiffness[k] * scale;
      });
    }

    /** A horizontal force (N) on the torso for `seconds`. */
    push(force, seconds) {
      this.pushForce = force;
      this.pushSteps = Math.max(1, Math.round(seconds / this.timestep));
    }

    /** The start of a control step: the policy acts (unless the motors are off), the gait map
     *  gives the 12 controls, and the state before the step is kept for the measurements. */
    beginControl() {
      const v = this.v;
      if (this.motorsOff) this.u.fill(0);
      else this.gait.map(this.actor.act(this.observe(), this.action), this.u);
      v.ctrl.set(this.u);
      this.xBefore = v.qpos[0];
      this.qBefore.set(v.qpos);
      this.tBefore = this.data.time;
    }

    /** One physics step (the player draws after each, so that motion is smooth at 60 frames
     *  per second); the policy acts before the first of each control step, and the control
     *  step is measured after the last. Returns false once the simulation has diverged. */
    substep() {
      if (this.diverged) return false;
      if (this.k === 0) this.beginControl();
      const v = this.v;
      v.xfrc[6 * this.torso] = this.pushSteps > 0 ? this.pushForce : 0;
      if (this.pushSteps > 0) this.pushSteps--;
      const nu = this.u.length;
      for (let i = 0; i < nu; i++) this.qSub[i] = v.qpos[3 + i];
      this.mujoco.mj_step(this.model, this.data);
      const after = this.v.qpos;
      // positive work over the physics step, per joint (the book's energy at the physics rate)
      for (let i = 0; i < nu; i++) {
        const work = this.gear[i] * this.u[i] * (after[3 + i] - this.qSub[i]);
        if (work > 0) this.positiveWorkPhysics += work;
      }
      const sensors = this.v.sensordata;
      const nf = this.feet.length;
      const row = this.k * nf;
      for (let f = 0; f < nf; f++) {
        const on = sensors[this.feet[f].sensor] > 0;
        this.substepContacts[row + f] = on ? 1 : 0;
        this.contacts[f] = on;
      }
      this.k++;
      if (this.k < this.frameSkip) return true;
      this.k = 0;
      return this.endControl();
    }

    /** The end of a control step: divergence, speed, energy index and positive work. */
    endControl() {
      const m = this.model;
      const w = this.v;
      this.steps++;
      // As the environment: MuJoCo resets a diverged state itself (its clock then falls back),
      // and a finite but impossible speed is divergence too.
      let unstable = this.data.time < this.tBefore + this.dt - 0.5 * this.timestep;
      const lim = this.doc.limits;
      for (let i = 0; i < m.nv && !unstable; i++) {
        const bound = i < 2 ? lim.max_torso_speed : lim.max_angular_speed;
        if (!(Math.abs(w.qvel[i]) <= bound)) unstable = true;
      }
      if (unstable) {
        this.diverged = true;
        this.speed = 0;
        return false;
      }
      this.x = w.qpos[0];
      this.speed = (this.x - this.xBefore) / this.dt;
      let e = 0;
      for (let i = 0; i < this.u.length; i++) e += this.u[i] * this.u[i];
      this.energyIndex += e;
      // positive work over the control step, per joint: torque x angle change (the recorded
      // rollouts' positive_work, which the faithfulness check compares)
      for (let i = 0; i < this.u.length; i++) {
        const work = this.gear[i] * this.u[i] * (w.qpos[3 + i] - this.qBefore[3 + i]);
        if (work > 0) this.positiveWork += work;
      }
      return true;
    }

    /** One whole control step (the rest of one, if it is under way); false once diverged. */
    step() {
      let ok = this.substep();
      while (ok && this.k !== 0) ok = this.substep();
      return ok;
    }

    /** Control steps in a row (headless); returns how many ran. */
    run(steps) {
      let n = 0;
      while (n < steps && this.step()) n++;
      return n;
    }

    get distance() {
      return this.x - this.x0;
    }

    get time() {
      return this.steps * this.dt;
    }

    /** Positive joint work (summed over the physics steps) over the body's weight times the
     *  distance, as the book measures it (NaN before the body has moved forward). */
    get costOfTransport() {
      const d = this.distance;
      return d > 0.01 ? this.positiveWorkPhysics / (this.mass * this.gravity * d) : NaN;
    }

    /** Foot contacts after physics step k of the last control step (k < frame_skip). */
    stance(k, foot) {
      return this.substepContacts[k * this.feet.length + foot] === 1;
    }

    dispose() {
      if (this.data) this.data.delete();
      if (this.model) this.model.delete();
      this.data = this.model = null;
    }
  }

  return { FORMAT, VERSION, ExportError, Actor, GaitMap, Simulation, checkExport, float32 };
});
