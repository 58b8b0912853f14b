// Keyframes on the timeline (docs/designer.md, "Keyframes"): the take on the timeline is
// edited here, as data. A "Key" button next to a control keys the control's current value at
// the head's time (a designer message, the take format of docs/takes.md); the keys are shown
// per parameter, one lane each, under the strip; a key is moved by dragging its diamond or
// by its time field, and deleted. Every edit is a new take, rendered again on the server
// (POST /api/timeline, freewalk's own render_take) and put back on the timeline; undo and
// redo go through the takes edited. Between keys a value follows the Walker's response (the
// walk motor's first-order filter, the personification's own), as any take renders.

const FRAME = 1 / 60; // s: keys sit on frame times, as the head does
const MAX_UNDO = 200; // key edits undo goes back through
const LANE_H = 14; // px per lane
const LANES_SHOWN = 4; // lanes visible at once (the rest scroll)
const MOTOR = ["vr", "speed", "lcr", "fc", "height", "response"];
const CHOICES = { model: (v) => v, constraint: (v) => parseInt(v, 10), supports: (v) => v };
const NAMES = { vr: "walking speed VR", speed: "speed m/s", lcr: "stride LcR", fc: "cadence fc",
  dc: "stride duration Dc", height: "body height", response: "smoothing", model: "gait data",
  constraint: "feet on the floor", supports: "supports", style: "style", path: "path",
  restart: "restart" };

// The parameters a key's message sets: "vr", "height", ..., "TRAJECTORY.KIND" (KIND alpha,
// beta, noise_amplitude, noise_smoothing), or the message's type for style, path, restart.
export function keyParams(msg) {
  if (msg.type !== "set") return [msg.type];
  const out = [];
  for (const [name, value] of Object.entries(msg.params)) {
    if (name !== "trajectories") { out.push(name); continue; }
    for (const [traj, entry] of Object.entries(value)) {
      for (const [kind, v] of Object.entries(entry)) {
        if (kind === "noise") for (const nk of Object.keys(v)) out.push(`${traj}.noise_${nk}`);
        else out.push(`${traj}.${kind}`);
      }
    }
  }
  return out;
}

export function paramLabel(param) {
  if (NAMES[param]) return NAMES[param];
  const [traj, kind] = param.split(".");
  return `${traj.replace(/_/g, " ")} ${(kind || "").replace("noise_", "noise ")}`;
}

function snap(t, duration) {
  return Math.min(duration, Math.max(0, Math.round(t / FRAME) * FRAME));
}

function sameParams(a, b) {
  return a.length === b.length && a.every((p, i) => p === b[i]);
}

// Put a key into a take's keys in time order: after the keys at or before its time (a key
// applied later in the same frame wins). A key of exactly the same parameters at the same
// time is replaced.
export function insertKey(take, t, message) {
  const params = keyParams(message);
  const same = take.keys.findIndex((k) => Math.abs(k.t - t) < FRAME / 2 &&
    sameParams(keyParams(k.message), params));
  if (same >= 0) { take.keys[same] = { t, message }; return same; }
  let i = 0;
  while (i < take.keys.length && take.keys[i].t <= t + 1e-9) i++;
  take.keys.splice(i, 0, { t, message });
  return i;
}

export class KeyEditor {
  constructor(timeline, app, $) {
    this.tl = timeline;
    this.app = app;
    this.$ = $;
    this.undoStack = [];
    this.redoStack = [];
    this.lanes = $("tl-lanes");
    this.head = document.createElement("div"); // the timeline's head, across the lanes
    this.head.id = "tl-lanes-head";
    this.drag = null;
    this.selectedKey = -1;
    this.addButtons();
    // (the lanes follow the strip's width: its time axis is theirs)
    new ResizeObserver(() => this.build()).observe($("tl-strip"));
  }

  // -- the Key buttons next to the controls ---------------------------------------------------
  addButtons() {
    for (const id of [...MOTOR, ...Object.keys(CHOICES)]) this.addButton($row(this.$(id)), id);
    const style = this.$("style-apply");
    const b = this.button("style");
    b.textContent = "Key";
    b.classList.add("key-style");
    style.after(b);
  }

  addPersonButtons(meta) {
    for (const name of meta.trajectories) {
      const sided = meta.sided.includes(name);
      for (const kind of ["alpha", "beta", "noise_amplitude", "noise_smoothing"]) {
        const id = `p-${name}-${kind}${sided ? "-0" : ""}`;
        this.addButton($row(this.$(id)), `${name}.${kind}`);
      }
    }
  }

  button(param) {
    const b = document.createElement("button");
    b.className = "key-btn";
    b.dataset.param = param;
    b.textContent = "◆";
    b.disabled = true;
    b.title = "key this value at the timeline's time (put a take on the timeline first)";
    b.setAttribute("aria-label", `key ${paramLabel(param)}`);
    b.addEventListener("click", () => this.keyControl(param));
    return b;
  }

  addButton(row, param) {
    if (!row) return;
    row.appendChild(this.button(param));
  }

  enable(on) {
    for (const b of document.querySelectorAll("button.key-btn")) {
      b.disabled = !on;
      b.title = on ? `key ${paramLabel(b.dataset.param)} at the head's time`
        : "key this value at the timeline's time (put a take on the timeline first)";
    }
  }

  // The message that sets a parameter to its control's current value.
  messageFor(param) {
    const $ = this.$;
    if (param === "style") {
      const msg = { type: "style", name: $("style-select").value };
      if ($("style-motor").checked) msg.motor = true;
      return msg;
    }
    if (CHOICES[param]) return { type: "set", params: { [param]: CHOICES[param]($(param).value) } };
    if (MOTOR.includes(param)) {
      const params = { [param]: parseFloat($(param).value) };
      if ((param === "lcr" || param === "fc") && $("lcr-fc-together").checked) {
        params.lcr = parseFloat($("lcr").value);
        params.fc = parseFloat($("fc").value);
      }
      return { type: "set", params };
    }
    const [traj, kind] = param.split(".");
    const sided = this.app.meta.sided.includes(traj);
    const base = `p-${traj}-${kind}`;
    const value = sided ? [0, 1].map((s) => parseFloat($(`${base}-${s}`).value))
      : parseFloat($(base).value);
    const entry = kind.startsWith("noise_")
      ? { noise: { [kind.slice("noise_".length)]: value } } : { [kind]: value };
    return { type: "set", params: { trajectories: { [traj]: entry } } };
  }

  keyControl(param) {
    const tl = this.tl;
    if (!tl.active) return;
    const t = snap(tl.t, tl.duration);
    const message = this.messageFor(param);
    this.edit((take) => { insertKey(take, t, message); });
    this.app.toast(`key at ${t.toFixed(2)} s: ${paramLabel(param)}`, false);
  }

  moveKey(index, t) {
    const tl = this.tl;
    const to = snap(t, tl.duration);
    this.edit((take) => {
      const [key] = take.keys.splice(index, 1);
      if (!key || Math.abs(key.t - to) < 1e-9) return false;
      let i = 0;
      while (i < take.keys.length && take.keys[i].t <= to + 1e-9) i++;
      take.keys.splice(i, 0, { t: to, message: key.message });
      return true;
    });
  }

  deleteKey(index) {
    this.edit((take) => take.keys.splice(index, 1).length > 0);
  }

  // -- edits, undo, redo ---------------------------------------------------------------------
  // ``change`` edits a copy of the take (returns false for no change); the copy becomes the
  // take on the timeline and is rendered.
  edit(change) {
    const tl = this.tl;
    const before = JSON.stringify(tl.take);
    const next = JSON.parse(before);
    if (change(next) === false) return;
    this.undoStack.push(before);
    if (this.undoStack.length > MAX_UNDO) this.undoStack.shift();
    this.redoStack = [];
    this.put(next);
  }

  undo() {
    if (!this.undoStack.length) return;
    this.redoStack.push(JSON.stringify(this.tl.take));
    this.put(JSON.parse(this.undoStack.pop()));
  }

  redo() {
    if (!this.redoStack.length) return;
    this.undoStack.push(JSON.stringify(this.tl.take));
    this.put(JSON.parse(this.redoStack.pop()));
  }

  put(take) {
    this.select(-1);
    this.tl.edited(take);
  }

  forget() {
    this.undoStack = [];
    this.redoStack = [];
  }

  // -- the lanes -----------------------------------------------------------------------------
  // One lane per parameter the take keys (in the order they are first keyed), a diamond per
  // key; rebuilt when the take or the view's width changes (never during a frame).
  build() {
    const tl = this.tl;
    const root = this.lanes;
    root.innerHTML = "";
    const take = tl.active ? tl.take : null;
    const lanes = new Map();
    if (take) {
      take.keys.forEach((k, i) => {
        for (const p of keyParams(k.message)) {
          if (!lanes.has(p)) lanes.set(p, []);
          lanes.get(p).push(i);
        }
      });
    }
    const strip = this.$("tl-strip");
    tl.size.w = strip.clientWidth; // (read here, out of any frame, in case it just changed)
    const left = strip.getBoundingClientRect().left - this.$("timeline").getBoundingClientRect().left;
    root.style.setProperty("--lane-left", `${Math.max(0, left)}px`);
    for (const [param, keys] of lanes) {
      const lane = document.createElement("div");
      lane.className = "tl-lane";
      lane.dataset.param = param;
      lane.innerHTML = `<span class="tl-lane-name" title="${param}">${paramLabel(param)}</span>` +
        "<div class=\"tl-lane-track\"></div>";
      const track = lane.lastChild;
      for (const i of keys) {
        const k = take.keys[i];
        const d = document.createElement("span");
        d.className = `kf kf-${k.message.type}${i === this.selectedKey ? " on" : ""}`;
        d.dataset.key = String(i);
        d.tabIndex = 0;
        d.setAttribute("role", "button");
        d.title = `${k.t.toFixed(2)} s: ${paramLabel(param)} (drag to move, click to edit)`;
        d.style.left = `${tl.xOf(k.t)}px`;
        d.addEventListener("pointerdown", (e) => this.pointerDown(e, d, i));
        d.addEventListener("pointermove", (e) => this.pointerMove(e, d));
        d.addEventListener("pointerup", (e) => this.pointerUp(e, d, i));
        d.addEventListener("keydown", (e) => {
          if (e.key === "Delete" || e.key === "Backspace") { e.preventDefault(); this.deleteKey(i); }
        });
        track.appendChild(d);
      }
      root.appendChild(lane);
    }
    if (lanes.size) root.appendChild(this.head);
    const shown = Math.min(LANES_SHOWN, lanes.size);
    root.style.height = `${shown * LANE_H + (shown ? 2 : 0)}px`;
    this.$("view").style.setProperty("--lanes-h", `${shown * LANE_H + (shown ? 4 : 0)}px`);
  }

  pointerDown(e, d, i) {
    e.preventDefault();
    e.stopPropagation();
    d.setPointerCapture(e.pointerId);
    this.drag = { i, x0: e.clientX, moved: false,
      track: d.parentElement.getBoundingClientRect() };
  }

  pointerMove(e, d) {
    const g = this.drag;
    if (!g) return;
    if (Math.abs(e.clientX - g.x0) > 3) g.moved = true;
    if (g.moved) d.style.left = `${e.clientX - g.track.left}px`;
  }

  pointerUp(e, d, i) {
    const g = this.drag;
    this.drag = null;
    if (d.hasPointerCapture(e.pointerId)) d.releasePointerCapture(e.pointerId);
    if (!g) return;
    if (g.moved) this.moveKey(i, this.tl.tOf(e.clientX - g.track.left));
    else this.select(i);
  }

  // The key editor (the box over the timeline): its settings in words, its time, Delete.
  select(i) {
    this.selectedKey = i;
    const tl = this.tl;
    for (const d of this.lanes.querySelectorAll(".kf")) d.classList.toggle("on", Number(d.dataset.key) === i);
    const box = this.$("tl-keyedit");
    const key = i >= 0 && tl.take ? tl.take.keys[i] : null;
    if (!key) { box.hidden = true; return; }
    box.hidden = false;
    this.$("tl-keyedit-what").textContent = tl.describe(key.message);
    const field = this.$("tl-keyedit-t");
    field.max = String(tl.duration);
    field.value = key.t.toFixed(3);
    field.onchange = () => {
      const t = parseFloat(field.value);
      if (Number.isFinite(t)) this.moveKey(i, t);
    };
    this.$("tl-keyedit-delete").onclick = () => this.deleteKey(i);
    this.$("tl-keyedit-close").onclick = () => this.select(-1);
  }
}

function $row(el) {
  return el ? el.closest(".row") : null;
}
