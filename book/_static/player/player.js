/* quadlab player: a learned gait running live in the page, offline, from file:// too.
 *
 * Markup (any number per page; each runs on its own):
 *
 *   <div class="quadlab-player"
 *        data-policies="ppo-gallop-v3-default-s0-13481533 ppo-trot-v3-default-s0-b615783e"
 *        data-policy="ppo-gallop-v3-default-s0-13481533">
 *     <video class="quadlab-player-fallback" src="..." controls></video>   (shown without scripts)
 *   </div>
 *   <script src="_static/player/player.js"></script>
 *
 * Optional attributes: data-policies (run ids from the catalogue, in order; default all),
 * data-policy (the one shown first), data-stiffness (the slider's start, 1), data-motors="off"
 * (the passive body), data-slow (start in 5x slow motion), data-src (the folder of exported
 * policies and their index.js; default policies/ beside this script), data-mujoco (the
 * classic-script build of mujoco-js; default ../offline/mujoco/mujoco_wasm.js beside it).
 *
 * Each player publishes its state on its root element, for scripts that check or time it
 * (scripts/browser_check.py, python -m quadlab.bench player): data-state (idle, loading,
 * playing, paused, error), data-run-id, data-steps (control steps since the start),
 * data-sim-time and data-distance (s and m since the start), data-policy-speed (the speed
 * Python recorded from this start after its first 2.5 s, m/s; absent when nothing was
 * recorded), data-target-speed, data-frames (frames drawn while playing), data-first-frame-ms
 * (from pressing play to the first frame drawn), data-rate (1, or 0.2 in slow motion),
 * data-motors-off (present while the motors are off), data-frame-work-ms (the mean time a
 * frame's stepping and drawing took in the script) and data-error (the message, if any).
 *
 * The page loads only this file and the catalogue (policies/index.js, a few kB). Pressing
 * play loads the stepping code (sim.js), MuJoCo (11 MB, once per page, shared by all players)
 * and the chosen policy (130-420 kB). All are classic scripts: a page opened from file://
 * may load scripts, not fetch files or ES modules.
 *
 * The simulation runs in real time (or 5x slower) with a fixed-step accumulator on
 * requestAnimationFrame: each frame runs as many 0.01 s physics steps as the wall clock has
 * moved on, so the robot's motion does not depend on the frame rate. The robot is drawn
 * side-on from the model's geoms (capsules, boxes, spheres) with the ground and metre marks;
 * a foot in contact with the ground is drawn green; under it a gait diagram scrolls (a bar per
 * foot while it is in stance).
 */
(function () {
  "use strict";

  // Loaded again (a second snippet on the page, or a second notebook output): start the new
  // players with the code already loaded.
  if (globalThis.QuadlabPlayer) {
    globalThis.QuadlabPlayer.init();
    return;
  }

  const SCRIPT = document.currentScript;
  const HERE = SCRIPT && SCRIPT.src ? new URL(".", SCRIPT.src).href : "";
  const PHYSICS_WINDOW_S = 4; // the gait diagram's width in simulated seconds
  const SPEED_WINDOW = 20; // control steps (1 s) over which the shown speed is averaged
  const PUSH_N = 300; // the push: 300 N on the torso for 0.2 s (60 N s, about 1.2 m/s on 52 kg)
  const PUSH_S = 0.2;
  const MAX_FRAME_S = 0.1; // a frame longer than this (a hidden tab) does not make up the time
  const STANCE = "#1a9641";
  const FEET_COLOURS = { LF: "#d9822b", LH: "#d9822b", RF: "#3373c4", RH: "#3373c4" };

  // -- loading (scripts only: they load from file://) --------------------------------------

  const loaded = new Map();

  function loadScript(url) {
    if (!loaded.has(url)) {
      loaded.set(
        url,
        new Promise((resolve, reject) => {
          const s = document.createElement("script");
          s.src = url;
          s.async = true;
          s.onload = () => resolve();
          s.onerror = () => {
            loaded.delete(url);
            reject(new Error(`could not load ${decodeURI(url)}`));
          };
          document.head.appendChild(s);
        }),
      );
    }
    return loaded.get(url);
  }

  function webAssemblyMissing() {
    return typeof WebAssembly !== "object" || typeof WebAssembly.instantiate !== "function";
  }

  const mujocoModules = new Map();

  /** The mujoco-js module, loaded once per page (every player shares it). */
  function loadMujoco(url) {
    if (!mujocoModules.has(url)) {
      const ready = loadScript(url)
        .catch(() => {
          throw new Error(
            `the physics engine was not found at ${decodeURI(url)} (build the book with make book, or run python scripts/fetch_web_assets.py)`,
          );
        })
        .then(() => {
          if (typeof globalThis.loadMujoco !== "function") throw new Error("mujoco_wasm.js did not define loadMujoco");
          return globalThis.loadMujoco();
        });
      ready.catch(() => mujocoModules.delete(url));
      mujocoModules.set(url, ready);
    }
    return mujocoModules.get(url);
  }

  async function loadPolicy(folder, entry) {
    const store = () => globalThis.QUADLAB_POLICIES || {};
    if (!store()[entry.id]) {
      try {
        await loadScript(folder + entry.file);
      } catch (err) {
        throw new Error(`the policy ${entry.id} was not found at ${decodeURI(folder + entry.file)}`);
      }
    }
    const doc = store()[entry.id];
    if (!doc) throw new Error(`${entry.file} did not register policy ${entry.id}`);
    return doc;
  }

  // -- the page's styles (one small sheet, added once) --------------------------------------

  const CSS = `
.quadlab-player{font:14px/1.4 system-ui,-apple-system,"Segoe UI",sans-serif;border:1px solid #d0d4d9;border-radius:6px;padding:8px;margin:1em 0;background:#fbfbfc;color:#1f2328;min-width:0}
.quadlab-player .qp-view{display:block;width:100%;height:240px;border-radius:4px;background:#eef3f8}
.quadlab-player .qp-gait{display:block;width:100%;height:64px;margin-top:4px;border-radius:4px;background:#fff}
.quadlab-player .qp-readout{display:flex;flex-wrap:wrap;gap:2px 16px;margin:6px 2px;font-variant-numeric:tabular-nums}
.quadlab-player .qp-readout b{font-weight:600}
.quadlab-player .qp-controls{display:flex;flex-wrap:wrap;align-items:center;gap:6px 10px}
.quadlab-player .qp-controls label{display:inline-flex;align-items:center;gap:4px;white-space:nowrap}
.quadlab-player button,.quadlab-player select,.quadlab-player input{font:inherit}
.quadlab-player button{padding:2px 10px;border:1px solid #aab2bd;border-radius:4px;background:#fff;cursor:pointer}
.quadlab-player button:hover{background:#f0f3f6}
.quadlab-player button.qp-play{min-width:5.5em;font-weight:600}
.quadlab-player label.qp-policy-label{flex:1 1 16em;min-width:0}
.quadlab-player select.qp-policy{flex:1 1 auto;min-width:0;max-width:100%}
.quadlab-player input.qp-seed{width:7.5em}
.quadlab-player input.qp-stiffness{width:8em}
.quadlab-player .qp-message{margin:4px 2px 0;min-height:1.4em;color:#57606a}
.quadlab-player .qp-message.qp-error{color:#b3261e;font-weight:600}
.quadlab-players{display:grid;grid-template-columns:repeat(auto-fit,minmax(320px,1fr));gap:12px}
.quadlab-players>.quadlab-player{margin:0}
`;

  function addStyles() {
    if (document.getElementById("quadlab-player-style")) return;
    const style = document.createElement("style");
    style.id = "quadlab-player-style";
    style.textContent = CSS;
    document.head.appendChild(style);
  }

  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") node.className = v;
      else if (k === "text") node.textContent = v;
      else node.setAttribute(k, v);
    }
    for (const c of children) node.append(c);
    return node;
  }

  function fmt(value, digits) {
    return Number.isFinite(value) ? value.toFixed(digits) : "–";
  }

  // -- one player ---------------------------------------------------------------------------

  class Player {
    constructor(root, catalogue) {
      this.root = root;
      const data = root.dataset;
      this.folder = new URL(data.src || "policies/", HERE || document.baseURI).href.replace(/\/?$/, "/");
      this.mujocoUrl = new URL(data.mujoco || "../offline/mujoco/mujoco_wasm.js", HERE || document.baseURI).href;
      this.simUrl = new URL("sim.js", HERE || document.baseURI).href;
      const wanted = (data.policies || "").split(/\s+/).filter(Boolean);
      this.entries = wanted.length ? wanted.map((id) => catalogue[id]).filter(Boolean) : Object.values(catalogue);
      this.missing = wanted.filter((id) => !catalogue[id]);
      this.entry = catalogue[data.policy] || this.entries[0] || null;
      this.rate = data.slow !== undefined ? 0.2 : 1;
      this.stiffness = Number(data.stiffness || 1);
      this.motorsOff = data.motors === "off";
      this.sim = null;
      this.playing = false;
      this.acc = 0;
      this.last = null;
      this.frames = 0;
      this.workMs = 0; // time spent in frames (stepping, drawing), for data-frame-work-ms
      this.build();
      this.drawIdle();
      if (!this.entry) this.error("No exported policy is listed for this player (see quadlab export-web).");
      else if (this.missing.length) this.error(`Not in the catalogue: ${this.missing.join(", ")}.`);
      else this.say("Press play: MuJoCo runs this policy here, in your browser.");
    }

    build() {
      const root = this.root;
      this.fallback = Array.from(root.querySelectorAll(".quadlab-player-fallback"));
      this.fallback.forEach((f) => (f.hidden = true));
      this.view = el("canvas", { class: "qp-view", role: "img", "aria-label": "the robot, side view" });
      this.gaitCanvas = el("canvas", { class: "qp-gait", role: "img", "aria-label": "gait diagram: a bar per foot while it is on the ground" });
      this.readout = {
        time: el("span"),
        speed: el("span"),
        distance: el("span"),
        energy: el("span"),
        cot: el("span"),
      };
      const r = this.readout;
      const readout = el("div", { class: "qp-readout", "aria-live": "off" }, r.time, r.speed, r.distance, r.energy, r.cot);
      this.playButton = el("button", { class: "qp-play", type: "button", "aria-pressed": "false", text: "▶ Play" });
      this.rateSelect = el("select", { class: "qp-rate", "aria-label": "playback speed" });
      this.rateSelect.append(el("option", { value: "1", text: "real time" }), el("option", { value: "0.2", text: "5× slow motion" }));
      this.rateSelect.value = String(this.rate);
      this.resetButton = el("button", { type: "button", text: "Reset" });
      this.seedInput = el("input", { class: "qp-seed", type: "number", min: "0", step: "1", "aria-label": "seed of the starting state" });
      this.pushBack = el("button", { type: "button", title: "a 0.2 s shove backwards on the torso", text: "◀ Push" });
      this.pushFwd = el("button", { type: "button", title: "a 0.2 s shove forwards on the torso", text: "Push ▶" });
      this.policySelect = el("select", { class: "qp-policy", "aria-label": "policy" });
      for (const e of this.entries) this.policySelect.append(el("option", { value: e.id, text: e.label }));
      if (this.entry) this.policySelect.value = this.entry.id;
      this.stiffnessInput = el("input", { class: "qp-stiffness", type: "range", min: "0", max: "3", step: "0.05", value: String(this.stiffness), "aria-label": "joint stiffness scale" });
      this.stiffnessText = el("span", { text: `×${this.stiffness.toFixed(2)}` });
      this.motorsBox = el("input", { type: "checkbox" });
      this.motorsBox.checked = this.motorsOff;
      const controls = el(
        "div",
        { class: "qp-controls" },
        this.playButton,
        this.rateSelect,
        this.resetButton,
        el("label", {}, "seed", this.seedInput),
        this.pushBack,
        this.pushFwd,
        el("label", { class: "qp-policy-label" }, "policy", this.policySelect),
        el("label", { title: "scales every leg joint's spring: a body the policy was not trained on" }, "stiffness", this.stiffnessInput, this.stiffnessText),
        el("label", {}, this.motorsBox, "motors off"),
      );
      this.message = el("div", { class: "qp-message", role: "status", "aria-live": "polite" });
      root.append(this.view, this.gaitCanvas, readout, controls, this.message);
      this.showReadouts();

      this.playButton.addEventListener("click", () => (this.playing ? this.pause() : this.play()));
      this.rateSelect.addEventListener("change", () => {
        this.rate = Number(this.rateSelect.value);
        this.publish();
      });
      this.resetButton.addEventListener("click", () => this.reset());
      this.pushBack.addEventListener("click", () => this.push(-PUSH_N));
      this.pushFwd.addEventListener("click", () => this.push(PUSH_N));
      this.policySelect.addEventListener("change", () => this.pick(this.policySelect.value));
      this.stiffnessInput.addEventListener("input", () => {
        this.stiffness = Number(this.stiffnessInput.value);
        this.stiffnessText.textContent = `×${this.stiffness.toFixed(2)}`;
        if (this.sim) {
          this.sim.setStiffnessScale(this.stiffness);
          if (this.stiffness !== 1) this.intervened = true;
          this.say(this.describe());
        }
      });
      this.motorsBox.addEventListener("change", () => {
        this.motorsOff = this.motorsBox.checked;
        this.publish();
        if (this.sim) {
          this.sim.motorsOff = this.motorsOff;
          if (this.motorsOff) this.intervened = true;
          this.say(this.describe());
        }
      });
      const controlsNeedingSim = [this.pushBack, this.pushFwd];
      controlsNeedingSim.forEach((b) => (b.disabled = true));
      this.controlsNeedingSim = controlsNeedingSim;
    }

    say(text) {
      this.message.textContent = text;
      this.message.classList.remove("qp-error");
    }

    error(text) {
      this.message.textContent = text;
      this.message.classList.add("qp-error");
      this.root.dataset.error = text;
      this.root.dataset.state = "error";
    }

    /** The player's state on its root element (data- attributes; see the file's header). */
    publish() {
      const d = this.root.dataset;
      const sim = this.sim;
      if (d.state !== "error") d.state = this.playing ? "playing" : this.loading ? "loading" : sim ? "paused" : "idle";
      d.frames = String(this.frames);
      if (this.frames) d.frameWorkMs = (this.workMs / this.frames).toFixed(3);
      d.rate = String(this.rate);
      if (this.motorsOff) d.motorsOff = "1";
      else delete d.motorsOff;
      if (!sim) return;
      d.runId = sim.doc.run_id;
      d.steps = String(sim.steps);
      d.simTime = sim.time.toFixed(3);
      d.distance = sim.distance.toFixed(4);
      d.targetSpeed = String(sim.targetSpeed);
      const rec = sim.recorded;
      const trace = rec && rec.x_trace;
      if (trace && trace.length > 1) {
        d.policySpeed = ((trace[trace.length - 1] - trace[0]) / ((trace.length - 1) * rec.trace_every * sim.dt)).toFixed(4);
      } else delete d.policySpeed;
    }

    /** Fails with a readable message, on the canvas too, and shows the fallback (the clip). */
    broken(text) {
      this.pause();
      this.error(text);
      this.fallback.forEach((f) => (f.hidden = false));
      this.drawIdle(text);
    }

    async ensureSim() {
      if (this.sim) return this.sim;
      if (webAssemblyMissing()) {
        throw new Error("This browser cannot run WebAssembly (it is turned off or not supported), so the live robot cannot run here.");
      }
      const started = performance.now();
      this.say("Loading MuJoCo (11 MB, once per page)…");
      this.playButton.disabled = true;
      this.loading = true;
      this.publish();
      try {
        const [mujoco] = await Promise.all([loadMujoco(this.mujocoUrl), loadScript(this.simUrl)]);
        this.mujoco = mujoco;
        this.say("Loading the policy…");
        await this.makeSim(this.entry);
      } finally {
        this.playButton.disabled = false;
        this.loading = false;
      }
      this.loadMs = performance.now() - started;
      return this.sim;
    }

    async makeSim(entry) {
      const doc = await loadPolicy(this.folder, entry);
      const sim = new globalThis.QuadlabSim.Simulation(this.mujoco, doc);
      if (this.sim) this.sim.dispose();
      this.sim = sim;
      this.order = null; // the drawing order of the new model's geoms
      this.entry = entry;
      sim.motorsOff = this.motorsOff;
      sim.setStiffnessScale(this.stiffness);
      if (this.seedInput.value === "") this.seedInput.value = String(doc.starts[0].seed);
      this.reset();
      this.controlsNeedingSim.forEach((b) => (b.disabled = false));
    }

    async play() {
      if (this.playing) return;
      this.pressedAt = performance.now();
      try {
        await this.ensureSim();
      } catch (err) {
        this.broken(err && err.message ? err.message : String(err));
        return;
      }
      if (this.sim.diverged) this.reset();
      this.playing = true;
      this.playButton.textContent = "❚❚ Pause";
      this.playButton.setAttribute("aria-pressed", "true");
      this.say(this.describe());
      this.last = null;
      this.acc = 0;
      if (this.root.dataset.state === "error") delete this.root.dataset.error;
      this.root.dataset.state = "playing";
      this.publish();
      requestAnimationFrame((t) => this.frame(t));
    }

    pause() {
      this.playing = false;
      this.playButton.textContent = "▶ Play";
      this.playButton.setAttribute("aria-pressed", "false");
      this.publish();
    }

    describe() {
      const doc = this.sim.doc;
      const parts = [`${doc.label}.`];
      if (this.motorsOff) parts.push("Motors off: the passive body on its springs.");
      if (this.stiffness !== 1) parts.push(`Joint springs ×${this.stiffness.toFixed(2)} of the body it was trained on.`);
      return parts.join(" ");
    }

    reset() {
      if (!this.sim) return;
      const seed = Math.max(0, Math.floor(Number(this.seedInput.value) || 0));
      this.seedInput.value = String(seed);
      this.sim.reset({ seed });
      this.intervened = this.motorsOff || this.stiffness !== 1;
      this.compared = false;
      this.contactLog = new Uint8Array(Math.round(PHYSICS_WINDOW_S / this.sim.timestep) * this.sim.feet.length);
      this.contactHead = 0;
      this.contactCount = 0;
      this.xLog = [this.sim.x];
      this.logContacts();
      this.draw();
      this.showReadouts();
      this.publish();
      if (this.playing) this.say(this.describe());
    }

    async pick(id) {
      const entry = this.entries.find((e) => e.id === id);
      if (!entry || !this.sim) {
        this.entry = entry || this.entry;
        return;
      }
      const wasPlaying = this.playing;
      this.pause();
      this.say("Loading the policy…");
      try {
        await this.makeSim(entry);
      } catch (err) {
        this.broken(err && err.message ? err.message : String(err));
        return;
      }
      if (wasPlaying) this.play();
      else this.say(this.describe());
    }

    push(force) {
      if (!this.sim) return;
      this.sim.push(force, PUSH_S);
      this.pushShown = { until: performance.now() + 700, dir: Math.sign(force) }; // the arrow, in wall time
      this.intervened = true;
      if (!this.playing) this.draw();
    }

    logContacts() {
      const nf = this.sim.feet.length;
      const rows = this.contactLog.length / nf;
      for (let f = 0; f < nf; f++) this.contactLog[this.contactHead * nf + f] = this.sim.contacts[f] ? 1 : 0;
      this.contactHead = (this.contactHead + 1) % rows;
      this.contactCount = Math.min(this.contactCount + 1, rows);
    }

    frame(now) {
      if (!this.playing) return;
      const began = performance.now();
      const sim = this.sim;
      if (this.last !== null) this.acc += Math.min((now - this.last) / 1000, MAX_FRAME_S) * this.rate;
      this.last = now;
      const h = sim.timestep;
      while (this.acc >= h) {
        this.acc -= h;
        if (!sim.substep()) {
          this.pause();
          this.error("The simulation diverged (a speed no body reaches). Press Reset.");
          break;
        }
        this.logContacts();
        if (sim.k === 0) {
          this.xLog.push(sim.x);
          if (this.xLog.length > SPEED_WINDOW + 1) this.xLog.shift();
          this.checkAgainstPython();
        }
      }
      this.draw();
      if (this.frames++ % 6 === 0) this.showReadouts();
      if (this.pressedAt !== undefined) {
        this.root.dataset.firstFrameMs = String(Math.round(performance.now() - this.pressedAt));
        this.pressedAt = undefined;
      }
      this.workMs += performance.now() - began;
      this.publish();
      if (this.playing) requestAnimationFrame((t) => this.frame(t));
    }

    /** After the recorded episode's length, from its start and untouched: say how it compares. */
    checkAgainstPython() {
      const sim = this.sim;
      const rec = sim.recorded;
      if (!rec || this.compared || sim.steps !== rec.steps) return;
      this.compared = true;
      if (this.intervened) return;
      this.say(
        `After ${fmt(sim.time, 0)} s: ${fmt(sim.distance, 2)} m here; from the same start Python's MuJoCo recorded ${fmt(rec.distance, 2)} m.`,
      );
    }

    speedNow() {
      const log = this.xLog;
      if (!log || log.length < 2) return NaN;
      return (log[log.length - 1] - log[0]) / ((log.length - 1) * this.sim.dt);
    }

    showReadouts() {
      const r = this.readout;
      const sim = this.sim;
      const target = sim ? sim.targetSpeed : NaN;
      r.time.innerHTML = `<b>time</b> ${fmt(sim ? sim.time : 0, 1)} s`;
      r.speed.innerHTML = `<b>speed</b> ${fmt(sim ? this.speedNow() : NaN, 2)} m/s` + (sim ? ` (target ${fmt(target, 0)})` : "");
      r.distance.innerHTML = `<b>distance</b> ${fmt(sim ? sim.distance : 0, 2)} m`;
      r.energy.innerHTML = `<b>energy index</b> ${fmt(sim ? sim.energyIndex : 0, 0)}`;
      r.cot.innerHTML = `<b>cost of transport</b> ${fmt(sim ? sim.costOfTransport : NaN, 2)}`;
      r.energy.title = "the sum of the squared motor controls so far (paper Eq. 3)";
      r.cot.title = "positive joint work (summed over the 0.01 s physics steps) over weight times distance";
    }

    // -- drawing ------------------------------------------------------------------------

    fit(canvas) {
      const ratio = window.devicePixelRatio || 1;
      const w = Math.max(1, Math.round(canvas.clientWidth * ratio));
      const h = Math.max(1, Math.round(canvas.clientHeight * ratio));
      if (canvas.width !== w || canvas.height !== h) {
        canvas.width = w;
        canvas.height = h;
      }
      const ctx = canvas.getContext("2d");
      ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
      return { ctx, w: w / ratio, h: h / ratio };
    }

    drawIdle(text) {
      const { ctx, w, h } = this.fit(this.view);
      ctx.clearRect(0, 0, w, h);
      const ground = h * 0.82;
      ctx.fillStyle = "#dde3ea";
      ctx.fillRect(0, ground, w, h - ground);
      ctx.strokeStyle = "#8a949e";
      ctx.beginPath();
      ctx.moveTo(0, ground);
      ctx.lineTo(w, ground);
      ctx.stroke();
      ctx.fillStyle = text ? "#b3261e" : "#3d4650";
      ctx.font = "15px system-ui, sans-serif";
      ctx.textAlign = "center";
      const lines = wrap(ctx, text || "▶  Press play to run the policy live", w - 40);
      lines.forEach((line, i) => ctx.fillText(line, w / 2, h * 0.4 + (i - (lines.length - 1) / 2) * 20));
      this.drawGait();
    }

    draw() {
      const sim = this.sim;
      const { ctx, w, h } = this.fit(this.view);
      const v = sim.v;
      const m = sim.model;
      const ppm = Math.min(w / 4, h / 1.45); // pixels per metre: 4 m across, 1.45 m tall at least
      const camX = v.qpos[0];
      const ground = h - 0.2 * ppm;
      const X = (x) => w / 2 + (x - camX) * ppm;
      const Z = (z) => ground - z * ppm;
      ctx.clearRect(0, 0, w, h);
      // ground and metre marks
      ctx.fillStyle = "#dde3ea";
      ctx.fillRect(0, ground, w, h - ground);
      ctx.strokeStyle = "#8a949e";
      ctx.lineWidth = 1;
      ctx.beginPath();
      ctx.moveTo(0, ground);
      ctx.lineTo(w, ground);
      ctx.stroke();
      ctx.fillStyle = "#4b5560";
      ctx.font = "12px system-ui, sans-serif";
      ctx.textAlign = "center";
      const first = Math.floor(camX - w / 2 / ppm);
      const last = Math.ceil(camX + w / 2 / ppm);
      for (let x = first; x <= last; x++) {
        const px = X(x);
        ctx.beginPath();
        ctx.moveTo(px, ground);
        ctx.lineTo(px, ground + 8);
        ctx.stroke();
        ctx.fillText(`${x} m`, px, ground + 21);
      }
      // the robot: the far (left) legs, the torso, the near (right) legs
      const rgba = m.geom_rgba;
      const matRgba = m.mat_rgba;
      const matId = m.geom_matid;
      const types = m.geom_type;
      const size = m.geom_size;
      const pos = v.geom_xpos;
      const mat = v.geom_xmat;
      if (!this.order) {
        this.order = Array.from({ length: m.ngeom }, (_, i) => i)
          .filter((i) => types[i] !== 0)
          .sort((a, b) => pos[3 * b + 1] - pos[3 * a + 1]);
        this.footOf = new Map(sim.feet.map((f, k) => [f.geom, k]));
      }
      for (const i of this.order) {
        const c = matId[i] >= 0 ? matRgba.subarray(4 * matId[i], 4 * matId[i] + 4) : rgba.subarray(4 * i, 4 * i + 4);
        if (c[3] === 0) continue;
        const far = pos[3 * i + 1] > 0.05;
        const foot = this.footOf.get(i);
        const colour = foot !== undefined && sim.contacts[foot] ? STANCE : `rgba(${255 * c[0] | 0},${255 * c[1] | 0},${255 * c[2] | 0},${far ? 0.55 : c[3]})`;
        const px = X(pos[3 * i]);
        const pz = Z(pos[3 * i + 2]);
        const R = 9 * i;
        ctx.fillStyle = ctx.strokeStyle = colour;
        if (types[i] === 3 || types[i] === 5) {
          // capsule (or cylinder): a thick segment along its local z axis
          const half = size[3 * i + 1] * ppm;
          const ax = mat[R + 2];
          const az = mat[R + 8];
          ctx.lineCap = types[i] === 3 ? "round" : "butt";
          ctx.lineWidth = 2 * size[3 * i] * ppm;
          ctx.beginPath();
          ctx.moveTo(px - ax * half, pz + az * half);
          ctx.lineTo(px + ax * half, pz - az * half);
          ctx.stroke();
        } else if (types[i] === 2 || types[i] === 4) {
          ctx.beginPath();
          ctx.arc(px, pz, size[3 * i + (types[i] === 4 ? 2 : 0)] * ppm, 0, 2 * Math.PI);
          ctx.fill();
        } else if (types[i] === 6) {
          // box: its local x and z axes in the plane of the body
          const sx = size[3 * i] * ppm;
          const sz = size[3 * i + 2] * ppm;
          const ux = [mat[R], -mat[R + 6]];
          const uz = [mat[R + 2], -mat[R + 8]];
          ctx.beginPath();
          [[1, 1], [1, -1], [-1, -1], [-1, 1]].forEach(([a, b], k) => {
            const qx = px + a * sx * ux[0] + b * sz * uz[0];
            const qz = pz + a * sx * ux[1] + b * sz * uz[1];
            if (k === 0) ctx.moveTo(qx, qz);
            else ctx.lineTo(qx, qz);
          });
          ctx.closePath();
          ctx.fill();
        }
      }
      // a push: an arrow at the torso, for a moment of wall time (the push itself is 0.2 s)
      if (this.pushShown && performance.now() < this.pushShown.until) {
        const xpos = sim.data.xpos; // the torso's world position
        const tx = X(xpos[3 * sim.torso]);
        const tz = Z(xpos[3 * sim.torso + 2]);
        const dir = this.pushShown.dir;
        ctx.strokeStyle = ctx.fillStyle = "#b3261e";
        ctx.lineWidth = 3;
        ctx.beginPath();
        ctx.moveTo(tx - dir * 60, tz);
        ctx.lineTo(tx - dir * 12, tz);
        ctx.stroke();
        ctx.beginPath();
        ctx.moveTo(tx - dir * 4, tz);
        ctx.lineTo(tx - dir * 16, tz - 7);
        ctx.lineTo(tx - dir * 16, tz + 7);
        ctx.fill();
      }
      // badges
      ctx.textAlign = "left";
      ctx.font = "13px system-ui, sans-serif";
      ctx.fillStyle = "#3d4650";
      const badges = [`t = ${fmt(sim.time, 1)} s`];
      if (this.rate !== 1) badges.push("5× slow motion");
      if (this.motorsOff) badges.push("motors off");
      if (this.stiffness !== 1) badges.push(`springs ×${this.stiffness.toFixed(2)}`);
      ctx.fillText(badges.join("   ·   "), 10, 20);
      ctx.textAlign = "right";
      ctx.fillStyle = STANCE;
      ctx.fillText("green foot: on the ground", w - 10, 20);
      this.drawGait();
    }

    drawGait() {
      const { ctx, w, h } = this.fit(this.gaitCanvas);
      ctx.clearRect(0, 0, w, h);
      const names = this.sim ? this.sim.feet.map((f) => f.name) : ["LF", "RF", "LH", "RH"];
      const left = 30;
      const rowH = (h - 14) / names.length;
      ctx.font = "11px system-ui, sans-serif";
      ctx.textAlign = "left";
      names.forEach((name, f) => {
        ctx.fillStyle = "#57606a";
        ctx.fillText(name, 4, 4 + rowH * (f + 0.5) + 4);
        ctx.fillStyle = "#f0f2f5";
        ctx.fillRect(left, 4 + rowH * f + 1, w - left - 4, rowH - 2);
      });
      ctx.fillStyle = "#57606a";
      ctx.textAlign = "right";
      ctx.fillText(`last ${PHYSICS_WINDOW_S} s · bars: foot on the ground`, w - 4, h - 2);
      if (!this.sim || !this.contactLog) return;
      const nf = names.length;
      const rows = this.contactLog.length / nf;
      const count = this.contactCount;
      const span = w - left - 4;
      const dx = span / rows;
      for (let f = 0; f < nf; f++) {
        ctx.fillStyle = FEET_COLOURS[names[f]] || "#555";
        let runStart = -1;
        for (let j = 0; j <= count; j++) {
          // j-th oldest sample of the window (j = count: past the end, closes a bar)
          const on = j < count && this.contactLog[((this.contactHead - count + j + rows) % rows) * nf + f] === 1;
          if (on && runStart < 0) runStart = j;
          if (!on && runStart >= 0) {
            const x0 = left + span - (count - runStart) * dx;
            ctx.fillRect(x0, 4 + rowH * f + 2, (j - runStart) * dx, rowH - 4);
            runStart = -1;
          }
        }
      }
    }
  }

  function wrap(ctx, text, width) {
    const words = text.split(" ");
    const lines = [];
    let line = "";
    for (const word of words) {
      const next = line ? `${line} ${word}` : word;
      if (ctx.measureText(next).width > width && line) {
        lines.push(line);
        line = word;
      } else line = next;
    }
    if (line) lines.push(line);
    return lines;
  }

  // -- start every player on the page -------------------------------------------------------

  const players = [];

  function folderOf(root) {
    return new URL(root.dataset.src || "policies/", HERE || document.baseURI).href.replace(/\/?$/, "/");
  }

  /** Start every player of the page not yet started (called again when more are added). */
  async function init() {
    addStyles();
    const roots = Array.from(document.querySelectorAll(".quadlab-player")).filter((r) => !r.dataset.quadlabStarted);
    if (!roots.length) return players;
    roots.forEach((r) => (r.dataset.quadlabStarted = "1"));
    // The catalogue of each folder, unless the page registered every policy its players name
    // (a notebook's quadlab.play does, inline).
    const known = () => globalThis.QUADLAB_POLICY_INDEX || {};
    const complete = (r) => {
      const ids = (r.dataset.policies || "").split(/\s+/).filter(Boolean);
      return ids.length > 0 && ids.every((id) => known()[id]);
    };
    const folders = new Set(roots.filter((r) => !complete(r)).map(folderOf));
    const missing = [];
    for (const folder of folders) {
      try {
        await loadScript(folder + "index.js");
      } catch (err) {
        missing.push(folder);
      }
    }
    const catalogue = known();
    for (const root of roots) {
      const player = new Player(root, catalogue);
      root.quadlabPlayer = player;
      players.push(player);
      if (webAssemblyMissing()) {
        player.broken("This browser cannot run WebAssembly (it is turned off or not supported), so the live robot cannot run here.");
      } else if (missing.includes(folderOf(root)) && !player.entries.length) {
        player.broken(`No exported policies were found (${decodeURI(folderOf(root))}index.js); export them with quadlab export-web.`);
      }
      player.publish();
    }
    return players;
  }

  globalThis.QuadlabPlayer = { init, players, Player };
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init);
  else init();
})();
