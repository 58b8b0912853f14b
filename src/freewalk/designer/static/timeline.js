// The timeline under the 3D view (docs/designer.md, "Timeline"): the recording of the live
// session, or a loaded take, with play/pause, a scrub head, trim in/out handles and the take's
// keys as marks. A take is rendered on the server (POST /api/timeline, freewalk's own
// render_take) and sent whole: scrubbing shows a frame the page already holds (no round trip),
// playing runs the page's clock over the frames in real time, and every frame is the pose the
// library computes for that take at that time.

const PAD = 10; // px left and right of the strip's time axis
const MARK_BAND = 15; // px at the top of the strip where the key marks sit
const HANDLE_GRAB = 7; // px from a trim handle that grabs it
const MARK_GRAB = 5; // px from a key mark that selects it
const RECORDING_POLL_MS = 1000; // at most this often the live recording's marks are fetched
const MAX_KEY_LINES = 6; // keys listed at once when a click hits several
const LIVE_STEP = 0.5; // s: the live strip's length grows by this

function fmt(v) {
  if (Array.isArray(v)) return `[${v.map(fmt).join(", ")}]`;
  if (typeof v === "number") return String(Math.round(v * 1000) / 1000);
  if (v && typeof v === "object") return JSON.stringify(v);
  return String(v);
}

// A key's message in words (the take format of docs/takes.md).
export function describeKey(msg) {
  switch (msg.type) {
    case "set": {
      const parts = [];
      for (const [name, value] of Object.entries(msg.params)) {
        if (name !== "trajectories") { parts.push(`${name} = ${fmt(value)}`); continue; }
        for (const [traj, entry] of Object.entries(value)) {
          for (const [kind, v] of Object.entries(entry)) {
            if (kind === "noise") {
              for (const [nk, nv] of Object.entries(v)) parts.push(`${traj.replace(/_/g, " ")} noise ${nk} = ${fmt(nv)}`);
            } else {
              parts.push(`${traj.replace(/_/g, " ")} ${kind} = ${fmt(v)}`);
            }
          }
        }
      }
      return `set ${parts.join(", ")}`;
    }
    case "style": {
      const name = msg.name !== undefined ? msg.name : `"${(msg.style && msg.style.name) || "designed"}" (a style object)`;
      return `style ${name}${msg.motor ? ", with its speed" : ""}`;
    }
    case "path":
      if (msg.preset) return `path ${msg.preset}`;
      return `path: a spline through ${msg.points.length} points${msg.closed ? " (closed)" : ""}`;
    case "restart":
      return "restart: back to the start of the path";
    default:
      return msg.type;
  }
}

import { watchSize } from "./size.js";
import { KeyEditor } from "./keys.js";

export class Timeline {
  constructor(app, $) {
    this.app = app;
    this.$ = $;
    this.canvas = $("tl-strip");
    this.head = $("tl-head");
    this.size = watchSize(this.canvas);
    this.ctx = this.canvas.getContext("2d");
    this.active = false; // a take on the timeline (else: live)
    this.clip = null;
    this.take = null; // the take shown: the recording (live) or the rendered one
    this.duration = 0;
    this.t = 0;
    this.tIn = 0;
    this.tOut = 0;
    this.playing = false;
    this.index = -1;
    this.epoch = 0; // +1 at every jump (the foot prints start again)
    this.rendering = null; // {done, frames} while a take renders
    this.drag = null;
    this.selected = [];
    this.pausedLive = false;
    this.recordingAt = 0;
    this.recordingRev = null; // the settings revision whose recording is shown
    this.stale = false; // the take was edited and its frames are being rendered again
    this.generation = 0; // +1 when the take on the timeline is left (Live, another take)
    this.again = false; // edited again while rendering: render the latest when done
    this.edits = 0; // +1 at every key edit (the strip's marks are drawn again)
    this.bind();
    this.keys = new KeyEditor(this, app, $);
  }

  describe(msg) { return describeKey(msg); }

  // -- controls ---------------------------------------------------------------------------
  bind() {
    const $ = this.$;
    $("tl-play").addEventListener("click", () => this.togglePlay());
    $("tl-review").addEventListener("click", () => this.review());
    $("tl-live").addEventListener("click", () => this.goLive());
    $("take-file").addEventListener("change", () => this.loadFile());
    $("tl-new").addEventListener("click", () => this.newTake());
    const c = this.canvas;
    c.addEventListener("pointerdown", (e) => this.pointerDown(e));
    c.addEventListener("pointermove", (e) => this.pointerMove(e));
    c.addEventListener("pointerup", (e) => {
      this.drag = null;
      if (c.hasPointerCapture(e.pointerId)) c.releasePointerCapture(e.pointerId);
    });
    c.addEventListener("keydown", (e) => this.key(e));
    document.addEventListener("pointerdown", (e) => {
      if (e.target !== c && !$("tl-key").contains(e.target)) this.showKeys([]);
    });
  }

  key(e) {
    if (!this.active) return;
    const step = 1 / this.clip.fps;
    if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
      e.preventDefault();
      this.seek(this.t + (e.key === "ArrowRight" ? step : -step) * (e.shiftKey ? 10 : 1));
    } else if (e.key === " ") {
      e.preventDefault();
      this.togglePlay();
    } else if (e.key === "i") {
      this.setTrim(this.t, this.tOut);
    } else if (e.key === "o") {
      this.setTrim(this.tIn, this.t);
    }
  }

  xOf(t) {
    const w = this.size.w;
    return PAD + (w - 2 * PAD) * (this.duration > 0 ? t / this.duration : 0);
  }

  tOf(x) {
    const w = this.size.w;
    const f = (x - PAD) / Math.max(1, w - 2 * PAD);
    return Math.min(this.duration, Math.max(0, f * this.duration));
  }

  clientX(t) {
    // The pixel (client coordinates) of time t on the strip: tests click and drag with it.
    return this.canvas.getBoundingClientRect().left + this.canvas.clientLeft + this.xOf(t);
  }

  pointerDown(e) {
    const x = e.offsetX;
    const y = e.offsetY;
    if (!this.active) {
      // live: a click on the strip reviews the recording at that time
      if (!this.rendering) this.review(this.tOf(x));
      return;
    }
    this.canvas.setPointerCapture(e.pointerId);
    if (Math.abs(x - this.xOf(this.tIn)) <= HANDLE_GRAB) { this.drag = "in"; return; }
    if (Math.abs(x - this.xOf(this.tOut)) <= HANDLE_GRAB) { this.drag = "out"; return; }
    if (y <= MARK_BAND) {
      const hit = this.take.keys.filter((k) => Math.abs(this.xOf(k.t) - x) <= MARK_GRAB);
      if (hit.length) { this.showKeys(hit); return; }
    }
    this.drag = "head";
    this.seek(this.tOf(x));
  }

  pointerMove(e) {
    if (!this.drag || !this.active) return;
    const t = this.tOf(e.offsetX);
    if (this.drag === "head") this.seek(t);
    else if (this.drag === "in") this.setTrim(Math.min(t, this.tOut - 1 / this.clip.fps), this.tOut);
    else this.setTrim(this.tIn, Math.max(t, this.tIn + 1 / this.clip.fps));
  }

  showKeys(keys) {
    this.selected = keys;
    const box = this.$("tl-key");
    if (!keys.length) { box.hidden = true; return; }
    const lines = keys.slice(0, MAX_KEY_LINES).map((k) =>
      `<div><b>${k.t.toFixed(2)} s</b> ${escapeHtml(describeKey(k.message))}</div>`);
    if (keys.length > MAX_KEY_LINES) lines.push(`<div>(${keys.length - MAX_KEY_LINES} more)</div>`);
    box.innerHTML = lines.join("");
    box.hidden = false;
    const x = this.xOf(keys[0].t);
    const track = this.canvas.parentElement;
    const left = Math.max(0, Math.min(x - 20, this.size.w - box.offsetWidth));
    box.style.left = `${track.offsetLeft + left}px`;
  }

  // -- time -------------------------------------------------------------------------------
  snap(t) {
    const fps = this.clip.fps;
    return Math.min(this.duration, Math.max(0, Math.round(t * fps) / fps));
  }

  seek(t) {
    const next = this.snap(t);
    if (Math.abs(next - this.t) > 1.5 / this.clip.fps) this.epoch += 1; // a jump
    this.t = next;
    this.$("tl-time").textContent = this.t.toFixed(2);
  }

  setTrim(a, b) {
    const tIn = this.snap(Math.max(0, a));
    const tOut = this.snap(Math.min(this.duration, b));
    if (tOut - tIn < 0.5 / this.clip.fps) return; // (out must stay after in)
    this.tIn = tIn;
    this.tOut = tOut;
    this.seek(Math.min(Math.max(this.t, this.tIn), this.tOut));
    this.updateLinks();
  }

  togglePlay() {
    if (this.rendering) return;
    if (!this.active) { this.review(undefined, true); return; }
    this.playing = !this.playing;
    if (this.playing && this.t >= this.tOut - 0.5 / this.clip.fps) this.seek(this.tIn);
    this.lastTick = performance.now();
    this.$("tl-play").textContent = this.playing ? "❚❚" : "▶";
  }

  // Called once per display frame: plays in real time (times the play speed), looping over
  // the trimmed range.
  tick(now) {
    if (!this.active || !this.playing) return;
    const dt = Math.min(0.25, (now - this.lastTick) / 1000);
    this.lastTick = now;
    let t = this.t + dt * parseFloat(this.$("tl-speed").value);
    if (t > this.tOut + 0.5 / this.clip.fps) { t = this.tIn; this.epoch += 1; }
    this.t = Math.min(t, this.tOut);
    this.$("tl-time").textContent = this.t.toFixed(2);
  }

  // The frame at the head's time, in the form of a live ``frame`` message (what the page
  // draws); null while live.
  frame() {
    if (!this.active) return null;
    const c = this.clip;
    const idx = Math.min(c.frames - 1, Math.max(0, Math.round(this.t * c.fps) - 1));
    if (idx === this.index && this.shown && this.shown.path_rev === this.rev()) return this.shown;
    this.index = idx;
    const nj = c.joint_names.length;
    const ns = c.site_names.length;
    const jointList = [];
    const joints = {};
    for (let j = 0; j < nj; j++) {
      const o = (idx * nj + j) * 3;
      const p = [c.joints[o], c.joints[o + 1], c.joints[o + 2]];
      jointList.push(p);
      joints[c.joint_names[j]] = p;
    }
    const sites = {};
    for (let s = 0; s < ns; s++) {
      const o = (idx * ns + s) * 3;
      sites[c.site_names[s]] = [c.sites[o], c.sites[o + 1], c.sites[o + 2]];
    }
    const gait = {};
    for (const [k, v] of Object.entries(c.gait)) gait[k] = v[idx];
    this.shown = {
      type: "frame", seq: -1 - idx - 1e6 * this.epoch, t: c.t[idx], index: idx,
      joints, jointList, sites, gait, path_rev: this.rev(),
      support: { left: c.support[2 * idx] === 1, right: c.support[2 * idx + 1] === 1 },
      phase: { left: c.phase[2 * idx], right: c.phase[2 * idx + 1] },
    };
    return this.shown;
  }

  rev() { return `take-${this.clip.key}-${this.epoch}`; }

  // -- takes in -----------------------------------------------------------------------------
  // The live recording so far (GET /api/take), rendered onto the timeline; the live walk is
  // paused meanwhile (its clock stops, so the recording does not grow) and resumes on Live.
  async review(at, play = false) {
    const st = this.app.state;
    if (st && !st.paused) { this.app.send({ type: "pause" }); this.pausedLive = true; }
    const r = await fetch("/api/take");
    await this.render(await r.text(), at);
    if (play && this.active) this.togglePlay();
  }

  async loadFile() {
    const input = this.$("take-file");
    const file = input.files[0];
    input.value = "";
    if (!file) return;
    await this.render(await file.text());
  }

  // POST a take's JSON to /api/timeline and read the answer's lines: progress, then the clip.
  async render(text, at, edited = false) {
    const generation = this.generation;
    this.rendering = { done: 0, frames: 1 };
    this.$("tl-mode").textContent = "rendering";
    let clip = null;
    let failed = null;
    try {
      const r = await fetch("/api/timeline", { method: "POST", body: text,
        headers: { "Content-Type": "application/json" } });
      if (!r.ok) {
        const body = await r.json().catch(() => ({}));
        throw new Error(body.message || `the take was refused (${r.status})`);
      }
      const reader = r.body.getReader();
      const decoder = new TextDecoder();
      let buf = "";
      for (;;) {
        const { value, done } = await reader.read();
        if (value) buf += decoder.decode(value, { stream: true });
        let nl;
        while ((nl = buf.indexOf("\n")) >= 0) {
          const msg = JSON.parse(buf.slice(0, nl));
          buf = buf.slice(nl + 1);
          if (msg.type === "progress") this.rendering = msg;
          else if (msg.type === "error") throw new Error(msg.message);
          else if (msg.type === "clip") clip = msg;
        }
        if (done) break;
      }
      if (!clip) throw new Error("the render ended without a clip");
    } catch (err) {
      failed = String(err.message || err);
    } finally {
      this.rendering = null;
    }
    // (an edit whose take was left meanwhile, for Live or another take, is dropped; edited
    // again meanwhile: the latest take is rendered, this one is not shown)
    if (edited && generation !== this.generation) { this.again = false; return; }
    if (edited && this.again) { this.rerender(); return; }
    if (failed === null) { this.show(clip, at, edited); return; }
    this.app.errors.push(failed);
    this.app.toast(failed);
    if (!this.active) this.$("tl-mode").textContent = "live, recording";
    else if (edited) this.refused();
  }

  // A key edit (keys.js): the edited take is shown at once (its marks and lanes), its frames
  // follow when the server has rendered it (the previous frames are scrubbed meanwhile).
  edited(take) {
    this.take = take;
    this.stale = true;
    this.edits += 1;
    this.keys.build();
    this.updateLinks();
    this.rerender();
  }

  rerender() {
    if (this.rendering) { this.again = true; return; }
    this.again = false;
    this.render(JSON.stringify(this.take), this.t, true);
  }

  // The server refused an edited take: back to the last take rendered.
  refused() {
    this.take = this.clip.take;
    this.stale = false;
    this.edits += 1;
    this.keys.build();
    this.updateLinks();
    this.$("tl-mode").textContent = `take, ${this.clip.frames} frames at ${this.clip.fps} fps`;
  }

  // An empty take of the given length from the session's start settings, to key values on.
  async newTake() {
    const seconds = parseFloat(this.$("tl-new-s").value);
    if (!(seconds > 0 && seconds <= 300)) {
      this.app.toast(`a new take lasts 0 to 300 s (${this.$("tl-new-s").value} is out of range)`);
      return;
    }
    const st = this.app.state;
    if (st && !st.paused) { this.app.send({ type: "pause" }); this.pausedLive = true; }
    const r = await fetch("/api/take");
    const recording = await r.json();
    const take = { schema: recording.schema, duration: seconds, start: recording.start, keys: [] };
    await this.render(JSON.stringify(take), 0);
  }

  show(clip, at, edited = false) {
    clip.joints = Float64Array.from(clip.joints);
    clip.sites = Float64Array.from(clip.sites);
    const trim = [this.tIn, this.tOut];
    this.clip = clip;
    this.take = clip.take;
    this.stale = false;
    this.edits += 1;
    this.duration = clip.duration;
    this.active = true;
    this.index = -1;
    this.epoch += 1;
    this.$("tl-mode").textContent = `take, ${clip.frames} frames at ${clip.fps} fps`;
    this.$("tl-duration").textContent = this.duration.toFixed(2);
    this.$("tl-live").disabled = false;
    this.keys.enable(true);
    if (edited) {
      // the same take, keys edited: the head, the trim and play stay
      this.setTrim(trim[0], trim[1]);
      this.seek(this.t);
      this.keys.build();
      return;
    }
    this.playing = false;
    this.generation += 1;
    this.$("tl-play").textContent = "▶";
    this.keys.forget();
    this.setTrim(0, this.duration);
    this.seek(at === undefined ? 0 : at);
    this.keys.build();
    this.showKeys([]);
    // the path drawn is the take's own: the ground track of its hips
    const nj = clip.joint_names.length;
    const track = [];
    for (let i = 0; i < clip.frames; i += 6) track.push([clip.joints[i * nj * 3], clip.joints[i * nj * 3 + 1], 0]);
    this.app.view.setPath({ polyline: track }, []);
    this.app.view.setFollow(true, this.frame().jointList[0]);
    this.app.toast(`take of ${this.duration.toFixed(2)} s on the timeline (${this.take.keys.length} keys)`, false);
  }

  goLive() {
    if (!this.active) return;
    this.active = false;
    this.playing = false;
    this.clip = null;
    this.shown = null;
    this.take = null;
    this.recordingRev = null; // (fetch the recording's marks again)
    this.$("tl-play").textContent = "▶";
    this.$("tl-mode").textContent = "live, recording";
    this.$("tl-live").disabled = true;
    this.showKeys([]);
    this.stale = false;
    this.generation += 1;
    this.keys.forget();
    this.keys.enable(false);
    this.keys.select(-1);
    this.keys.build();
    this.updateLinks();
    if (this.app.path) this.app.applyPath(this.app.path);
    if (this.pausedLive) { this.app.send({ type: "resume" }); this.pausedLive = false; }
  }

  // Live: the recording's duration is the walker's time, its marks the recorded changes.
  live(frame, now) {
    if (this.active) return;
    // (the strip's scale grows by whole steps, so its still part is redrawn twice a second)
    this.duration = Math.max(LIVE_STEP, Math.ceil(frame.t / LIVE_STEP) * LIVE_STEP);
    this.t = frame.t;
    this.$("tl-time").textContent = frame.t.toFixed(2);
    this.$("tl-duration").textContent = frame.t.toFixed(2);
    // the recording grows only by accepted changes: fetched again after one (state rev)
    const rev = this.app.state ? this.app.state.rev : null;
    if (rev !== this.recordingRev && now - this.recordingAt > RECORDING_POLL_MS && !this.polling) {
      this.recordingAt = now;
      this.polling = true;
      fetch("/api/take").then((r) => r.json()).then((take) => {
        if (!this.active) { this.take = take; this.recordingRev = rev; }
      }).catch(() => {}).finally(() => { this.polling = false; });
    }
  }

  updateLinks() {
    const ok = this.active && !this.stale;
    const q = ok ? `key=${this.clip.key}&in=${this.tIn.toFixed(6)}&out=${this.tOut.toFixed(6)}` : "";
    const links = [["tl-save", `/api/timeline/take?${q}`]];
    for (const f of ["bvh", "glb", "csv"]) links.push([`tl-${f}`, `/api/timeline/export?${q}&format=${f}`]);
    for (const [id, href] of links) {
      const a = this.$(id);
      a.classList.toggle("disabled", !ok);
      a.setAttribute("aria-disabled", String(!ok));
      if (ok) a.href = href; else a.removeAttribute("href");
    }
    this.$("tl-range").textContent = ok
      ? `${this.tIn.toFixed(2)}-${this.tOut.toFixed(2)} s (${(this.tOut - this.tIn).toFixed(2)} s)` : "-";
  }

  // -- drawing ----------------------------------------------------------------------------
  // The strip: its still part (track, ticks, render progress, trim, marks) is drawn only when
  // it changes; the head is an element moved over it (no drawing while it plays).
  draw() {
    const { w, h } = this.size;
    const k = window.devicePixelRatio || 1;
    const keys = this.take ? this.take.keys.length : 0;
    const progress = this.rendering ? this.rendering.done : -1;
    const still = [w, h, k, this.duration, this.active, this.tIn, this.tOut, keys,
      this.selected.length, progress, this.clip && this.clip.key, this.edits].join("|");
    if (still !== this.stillDrawn) {
      this.stillDrawn = still;
      this.drawStill(w, h, k);
    }
    const xh = Math.round(2 * this.xOf(this.t)) / 2;
    if (xh !== this.headDrawn) {
      this.headDrawn = xh;
      this.head.style.transform = `translateX(${xh}px)`;
      this.keys.head.style.transform = `translateX(${xh}px)`;
    }
    const live = !this.active;
    if (live !== this.headLive) {
      this.headLive = live;
      this.head.classList.toggle("live", live);
    }
  }

  drawStill(w, h, k) {
    const c = this.canvas;
    if (c.width !== Math.round(w * k) || c.height !== Math.round(h * k)) {
      c.width = Math.round(w * k);
      c.height = Math.round(h * k);
    }
    const g = this.ctx;
    g.setTransform(k, 0, 0, k, 0, 0);
    g.clearRect(0, 0, w, h);
    const x0 = this.xOf(0);
    const x1 = this.xOf(this.duration);
    g.fillStyle = "#30363f";
    g.fillRect(x0, MARK_BAND + 2, x1 - x0, h - MARK_BAND - 14);
    this.drawTicks(g, h);
    if (this.rendering) {
      const f = this.rendering.done / Math.max(1, this.rendering.frames);
      g.fillStyle = "rgba(108, 180, 255, 0.35)";
      g.fillRect(x0, MARK_BAND + 2, (x1 - x0) * f, h - MARK_BAND - 14);
    }
    if (this.active) this.drawTrim(g, h);
    this.drawMarks(g);
  }

  drawTicks(g, h) {
    if (this.duration <= 0) return;
    const w = this.size.w - 2 * PAD;
    const steps = [0.1, 0.25, 0.5, 1, 2, 5, 10, 15, 30, 60, 120, 300, 600, 1800];
    const every = steps.find((s) => (w * s) / this.duration >= 48) || 3600;
    g.fillStyle = "#9aa3ad";
    g.strokeStyle = "#4a5361";
    g.lineWidth = 1;
    g.font = "10px system-ui, sans-serif";
    g.textAlign = "center";
    for (let t = 0; t <= this.duration + 1e-9; t += every) {
      const x = this.xOf(t);
      g.beginPath(); g.moveTo(x, h - 14); g.lineTo(x, h - 10); g.stroke();
      g.fillText(`${Math.round(t * 100) / 100}`, x, h - 1);
    }
  }

  drawTrim(g, h) {
    const a = this.xOf(this.tIn);
    const b = this.xOf(this.tOut);
    g.fillStyle = "rgba(0, 0, 0, 0.45)";
    g.fillRect(this.xOf(0), MARK_BAND + 2, a - this.xOf(0), h - MARK_BAND - 14);
    g.fillRect(b, MARK_BAND + 2, this.xOf(this.duration) - b, h - MARK_BAND - 14);
    g.fillStyle = "#6cb4ff";
    for (const [x, dir] of [[a, 1], [b, -1]]) {
      g.fillRect(x - 1.5, MARK_BAND, 3, h - MARK_BAND - 10);
      g.fillRect(dir > 0 ? x : x - 6, MARK_BAND, 6, 3);
      g.fillRect(dir > 0 ? x : x - 6, h - 13, 6, 3);
    }
  }

  drawMarks(g) {
    if (!this.take) return;
    for (const key of this.take.keys) {
      const x = this.xOf(key.t);
      const on = this.selected.includes(key);
      g.fillStyle = on ? "#ffffff" : markColour(key.message.type);
      g.beginPath();
      g.moveTo(x, 2); g.lineTo(x + 6, 8); g.lineTo(x, 14); g.lineTo(x - 6, 8);
      g.closePath(); g.fill();
    }
  }
}

function markColour(type) {
  return { set: "#f0a843", style: "#c58af9", path: "#ffd166", restart: "#52c27a" }[type] || "#9aa3ad";
}

function escapeHtml(s) {
  return s.replace(/[&<>"]/g, (ch) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[ch]));
}
