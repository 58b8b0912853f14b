// freewalk designer page: connects to /ws, renders the latest streamed frame at the display
// rate, turns every control into a protocol message (docs/designer.md).
import { WalkerView } from "./scene.js";
import { CyclePlots } from "./plots.js";
import { Timeline } from "./timeline.js";

const $ = (id) => document.getElementById(id);

const GROUPS = [
  ["Body translations", ["vertical", "lateral", "forward"]],
  ["Pelvis and thorax", ["pelvis_tilt", "pelvis_list", "pelvis_torsion", "thorax_torsion"]],
  ["Legs", ["hip_flexion", "knee_flexion", "ankle_flexion", "toe_flexion"]],
  ["Arms", ["shoulder_flexion", "elbow_flexion"]],
];

const app = {
  ready: false,
  ws: null,
  state: null,
  meta: null,
  frame: null,
  framesReceived: 0,
  rendered: 0,
  errors: [],
  messages: [],
  editPoints: [],
  editing: false,
  lastInput: {},
  pendingSet: {},
  pendingTimer: null,
  nextId: 1,
  acks: {},
  latency: null,
  latencies: [],
  cycleVr: null,
  cycleRev: null,
  cycleLoading: false,
  fps: 0,
  frameRate: 0,
};
window.freewalk = app;

// -- connection -----------------------------------------------------------------------------
function connect() {
  const proto = location.protocol === "https:" ? "wss:" : "ws:";
  const ws = new WebSocket(`${proto}//${location.host}/ws`);
  app.ws = ws;
  ws.onopen = () => { $("connection").textContent = "connected"; $("connection").className = "good"; };
  ws.onclose = () => {
    $("connection").textContent = "disconnected - retrying";
    $("connection").className = "bad";
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => onMessage(JSON.parse(ev.data));
}

function send(obj) {
  if (!app.ws || app.ws.readyState !== WebSocket.OPEN) return null;
  const id = app.nextId++;
  app.acks[id] = { sent: performance.now(), rev: null };
  app.ws.send(JSON.stringify({ ...obj, id }));
  return id;
}
app.send = send;

// Slider changes are merged and sent at most once per display frame.
function queueSet(params) {
  Object.assign(app.pendingSet, params);
  if (app.pendingTimer !== null) return;
  const since = performance.now() - (app.lastSetSent || 0);
  app.pendingTimer = setTimeout(flushSet, Math.max(0, 16 - since));
}

function flushSet() {
  app.pendingTimer = null;
  const params = app.pendingSet;
  app.pendingSet = {};
  if (Object.keys(params).length === 0) return;
  app.lastSetSent = performance.now();
  send({ type: "set", params });
}

function toast(text, isError = true) {
  const t = $("toast");
  t.textContent = text;
  t.className = isError ? "show error" : "show";
  clearTimeout(toast.timer);
  toast.timer = setTimeout(() => { t.className = ""; }, 4000);
}
app.toast = toast;

function onMessage(msg) {
  switch (msg.type) {
    case "frame":
      app.frame = msg;
      app.framesReceived += 1;
      app.frameTimes.push(performance.now());
      checkLatency(msg);
      break;
    case "hello":
      if (!app.view) init(msg);
      applyState(msg);
      applyPath(msg.path);
      break;
    case "path":
      applyPath(msg);
      break;
    case "state":
      applyState(msg);
      break;
    case "ack":
      if (app.acks[msg.id]) app.acks[msg.id].rev = msg.rev;
      break;
    case "error":
      app.errors.push(msg.message);
      if (msg.id !== undefined) delete app.acks[msg.id];
      toast(msg.message);
      break;
    case "export":
      downloadUrl(msg.url);
      break;
    default:
      app.messages.push(msg);
  }
}
app.frameTimes = [];

function checkLatency(frame) {
  for (const [id, a] of Object.entries(app.acks)) {
    if (a.rev !== null && frame.rev >= a.rev) {
      app.latency = performance.now() - a.sent;
      app.latencies.push(app.latency);
      if (app.latencies.length > 100) app.latencies.shift();
      delete app.acks[id];
    } else if (performance.now() - a.sent > 5000) {
      delete app.acks[id];
    }
  }
}

// -- the controls ---------------------------------------------------------------------------
function recentlyTouched(id) {
  return performance.now() - (app.lastInput[id] || 0) < 600;
}

function setControl(id, value, digits = 2) {
  const el = $(id);
  if (!el || value === null || value === undefined || recentlyTouched(id)) return;
  if (el.type === "checkbox") el.checked = Boolean(value);
  else el.value = value;
  const out = $(`${id}-out`) || $(`${id}-val`);
  if (out && typeof value === "number") out.textContent = value.toFixed(digits);
}

function slider(id, digits, toParams) {
  const el = $(id);
  el.addEventListener("input", () => {
    app.lastInput[id] = performance.now();
    const v = parseFloat(el.value);
    const out = $(`${id}-out`) || $(`${id}-val`);
    if (out) out.textContent = v.toFixed(digits);
    queueSet(toParams(v));
  });
}

function bindControls() {
  slider("vr", 2, (v) => ({ vr: v }));
  slider("speed", 2, (v) => ({ speed: v }));
  slider("lcr", 2, (v) => ($("lcr-fc-together").checked
    ? { lcr: v, fc: parseFloat($("fc").value) } : { lcr: v }));
  slider("fc", 3, (v) => ($("lcr-fc-together").checked
    ? { fc: v, lcr: parseFloat($("lcr").value) } : { fc: v }));
  slider("height", 2, (v) => ({ height: v }));
  slider("response", 2, (v) => ({ response: v }));
  slider("time-scale", 2, (v) => ({ time_scale: v }));
  $("model").addEventListener("change", () => queueSet({ model: $("model").value }));
  $("constraint").addEventListener("change",
    () => queueSet({ constraint: parseInt($("constraint").value, 10) }));
  $("supports").addEventListener("change", () => queueSet({ supports: $("supports").value }));
  $("loop").addEventListener("change", () => queueSet({ loop: $("loop").checked }));
  $("public").addEventListener("change", () => queueSet({ public_path: $("public").checked }));
  $("follow").addEventListener("change", () => {
    const hips = app.frame ? app.frame.joints.Hips : null;
    app.view.setFollow($("follow").checked, hips);
  });

  $("pause").addEventListener("click", () => send({ type: app.state.paused ? "resume" : "pause" }));
  // (with a take on the timeline, undo and redo step through its key edits)
  const undo = (redo) => {
    if (app.timeline.active) app.timeline.keys[redo ? "redo" : "undo"]();
    else send({ type: redo ? "redo" : "undo" });
  };
  $("undo").addEventListener("click", () => undo(false));
  $("redo").addEventListener("click", () => undo(true));
  document.addEventListener("keydown", (e) => {
    // Ctrl+Z / Ctrl+Shift+Z (Cmd on a Mac), except where a text field has its own undo
    const typing = e.target instanceof HTMLInputElement && e.target.type !== "range" &&
      e.target.type !== "checkbox";
    if (!(e.ctrlKey || e.metaKey) || e.key.toLowerCase() !== "z" || typing) return;
    e.preventDefault();
    undo(e.shiftKey);
  });
  $("restart").addEventListener("click", () => send({ type: "restart" }));
  $("freeze").addEventListener("click", () => {
    const g = app.frame ? app.frame.gait : null;
    if (g && g.target.fc > 0) {
      app.frozenFc = g.target.fc;
      send({ type: "set", params: { fc: 0 } });
    } else {
      send({ type: "set", params: { fc: app.frozenFc || 0.75 } });
    }
  });

  $("path-edit").addEventListener("click", () => setEditing(!app.editing));
  $("path-clear").addEventListener("click", () => {
    app.editPoints = [];
    send({ type: "path", preset: "line" });
    app.view.setControlPoints([]);
  });
  $("path-line").addEventListener("click", () => {
    app.editPoints = [];
    send({ type: "path", preset: "line" });
  });
  $("path-circle").addEventListener("click", () => {
    app.editPoints = [];
    send({ type: "path", preset: `circle:${parseFloat($("circle-r").value) || 3}` });
  });
  bindFloorClicks();

  $("style-select").addEventListener("change", () => { app.lastInput["style-select"] = performance.now(); });
  $("style-apply").addEventListener("click",
    () => send({ type: "style", name: $("style-select").value, motor: $("style-motor").checked }));
  $("style-save").addEventListener("click", saveStyle);
  $("style-file").addEventListener("change", loadStyle);
  $("export-seconds").addEventListener("input", updateExportLinks);
  $("plots-toggle").addEventListener("click", () => {
    const hidden = $("view").classList.toggle("no-plots");
    $("plots-toggle").textContent = hidden ? "show plots" : "hide plots";
  });
  for (const [id, by] of [["plots-taller", 40], ["plots-shorter", -40]]) {
    $(id).addEventListener("click", () => {
      const v = $("view");
      const now = parseFloat(getComputedStyle(v).getPropertyValue("--plots-h")) || 170;
      v.style.setProperty("--plots-h", `${Math.min(400, Math.max(90, now + by))}px`);
    });
  }
  updateExportLinks();
}

function setEditing(on) {
  app.editing = on;
  $("path-edit").setAttribute("aria-pressed", String(on));
  $("edit-hint").hidden = !on;
  if (on && app.state && app.state.path.kind !== "spline") app.editPoints = [];
}

function bindFloorClicks() {
  const canvas = $("scene");
  let down = null;
  canvas.addEventListener("pointerdown", (e) => { down = { x: e.clientX, y: e.clientY }; });
  canvas.addEventListener("pointerup", (e) => {
    if (!down || !app.editing) return;
    const moved = Math.hypot(e.clientX - down.x, e.clientY - down.y);
    down = null;
    if (moved > 5) return; // a drag orbits the camera
    const p = app.view.floorPoint(e.clientX, e.clientY);
    if (!p) return;
    app.editPoints.push([Math.round(p.x * 1000) / 1000, Math.round(p.y * 1000) / 1000]);
    app.view.setControlPoints(app.editPoints);
    if (app.editPoints.length >= 2) send({ type: "path", points: app.editPoints });
    $("path-points").textContent = app.editPoints.length;
  });
}

const EXPORT_SECONDS = [0.1, 120]; // the server's limits (GET /api/export)

function updateExportLinks() {
  const el = $("export-seconds");
  const s = Number(el.value);
  const ok = el.value.trim() !== "" && Number.isFinite(s) && s >= EXPORT_SECONDS[0] &&
    s <= EXPORT_SECONDS[1];
  $("export-limit").textContent = ok ? "" :
    `an export lasts ${EXPORT_SECONDS[0]} to ${EXPORT_SECONDS[1]} s (${el.value || "empty"} is out of range)`;
  for (const fmt of ["bvh", "glb", "csv"]) {
    const a = $(`export-${fmt}`);
    a.classList.toggle("disabled", !ok);
    a.setAttribute("aria-disabled", String(!ok));
    if (ok) a.href = `/api/export?format=${fmt}&seconds=${s}`;
    else a.removeAttribute("href");
  }
}

function downloadUrl(url, name) {
  const a = document.createElement("a");
  a.href = url;
  a.download = name || "";
  document.body.appendChild(a);
  a.click();
  a.remove();
}

async function saveStyle() {
  const r = await fetch("/api/style");
  const style = await r.json();
  const blob = new Blob([JSON.stringify(style, null, 2)], { type: "application/json" });
  const url = URL.createObjectURL(blob);
  downloadUrl(url, `${style.name || "style"}.json`);
  setTimeout(() => URL.revokeObjectURL(url), 2000);
}

async function loadStyle() {
  const file = $("style-file").files[0];
  if (!file) return;
  const text = await file.text();
  const r = await fetch(`/api/style?motor=${$("style-motor").checked}`, { method: "POST", body: text,
    headers: { "Content-Type": "application/json" } });
  const body = await r.json();
  if (!r.ok) toast(body.message || "the style was refused");
  else toast(`style "${body.name}" loaded`, false);
  app.loadedStyle = r.ok ? body : null;
  $("style-file").value = "";
}

// -- personification controls (4.2), built from the state's metadata ------------------------
function buildPersonification(meta) {
  const root = $("person");
  root.innerHTML = "";
  const r = meta.ranges;
  for (const [title, names] of GROUPS) {
    const det = document.createElement("details");
    det.innerHTML = `<summary>${title}</summary>`;
    for (const name of names) {
      const sided = meta.sided.includes(name);
      const tr = meta.translations.includes(name);
      const unit = tr ? "Tj" : "deg";
      const rows = [
        ["alpha", "alpha", r.alpha, 0.01],
        ["beta", `beta ${unit}`, tr ? r.beta_tj : r.beta_deg, tr ? 0.002 : 0.5],
        ["noise_amplitude", `noise ${unit}`, tr ? r.noise_tj : r.noise_deg, tr ? 0.001 : 0.1],
        ["noise_smoothing", "smooth s", r.smoothing, 0.05],
      ];
      const box = document.createElement("div");
      box.className = "traj";
      box.innerHTML = `<div class="traj-name"><span>${name.replace(/_/g, " ")}</span>` +
        (sided ? `<label class="check small"><input type="checkbox" id="link-${name}" checked>` +
          " both sides</label>" : "") + "</div>";
      for (const [kind, label, [lo, hi], step] of rows) {
        for (const s of sided ? [0, 1] : [null]) {
          const id = `p-${name}-${kind}${s === null ? "" : `-${s}`}`;
          const row = document.createElement("div");
          row.className = "row";
          const sideLabel = s === null ? "" : s === 0 ? " L" : " R";
          row.innerHTML = `<label for="${id}">${label}${sideLabel}</label>` +
            `<input type="range" id="${id}" min="${lo}" max="${hi}" step="${step}">` +
            `<output id="${id}-out"></output>`;
          box.appendChild(row);
        }
      }
      det.appendChild(box);
    }
    root.appendChild(det);
  }
  for (const name of meta.trajectories) {
    const sided = meta.sided.includes(name);
    for (const kind of ["alpha", "beta", "noise_amplitude", "noise_smoothing"]) {
      for (const s of sided ? [0, 1] : [null]) {
        const id = `p-${name}-${kind}${s === null ? "" : `-${s}`}`;
        $(id).addEventListener("input", () => onPersonInput(name, kind, s, sided));
      }
    }
  }
}

function onPersonInput(name, kind, s, sided) {
  const base = `p-${name}-${kind}`;
  let value;
  if (sided) {
    const link = $(`link-${name}`).checked;
    const mine = parseFloat($(`${base}-${s}`).value);
    if (link) {
      const other = `${base}-${1 - s}`;
      $(other).value = mine;
      app.lastInput[other] = performance.now();
    }
    value = [parseFloat($(`${base}-0`).value), parseFloat($(`${base}-1`).value)];
    app.lastInput[`${base}-${s}`] = performance.now();
    value.forEach((v, i) => { $(`${base}-${i}-out`).textContent = v.toFixed(2); });
  } else {
    value = parseFloat($(base).value);
    app.lastInput[base] = performance.now();
    $(`${base}-out`).textContent = value.toFixed(app.meta.translations.includes(name) ? 3 : 2);
  }
  let entry;
  if (kind === "alpha" || kind === "beta") entry = { [kind]: value };
  else entry = { noise: { [kind === "noise_amplitude" ? "amplitude" : "smoothing"]: value } };
  const prev = (app.pendingSet.trajectories || {})[name] || {};
  const merged = { ...prev, ...entry };
  if (prev.noise && entry.noise) merged.noise = { ...prev.noise, ...entry.noise };
  queueSet({ trajectories: { ...(app.pendingSet.trajectories || {}), [name]: merged } });
}

function applyPersonification(person) {
  const translations = app.meta ? app.meta.translations : [];
  for (const [name, entry] of Object.entries(person)) {
    for (const [kind, value] of Object.entries(entry)) {
      const inTj = translations.includes(name) && (kind === "beta" || kind === "noise_amplitude");
      const digits = inTj ? 3 : kind === "beta" || kind === "noise_amplitude" ? 1 : 2;
      if (Array.isArray(value)) value.forEach((v, s) => setControl(`p-${name}-${kind}-${s}`, v, digits));
      else setControl(`p-${name}-${kind}`, value, digits);
    }
  }
}

// -- state and frames -----------------------------------------------------------------------
app.applyPath = applyPath;
function applyPath(path) {
  // A new path (hello, or a path message after a change): draw it with its control points.
  app.path = path;
  if (path.kind === "spline") app.editPoints = path.points.map((p) => [p[0], p[1]]);
  else app.editPoints = [];
  app.view.setPath(path, app.editPoints);
  $("path-points").textContent = app.editPoints.length;
  $("path-length").textContent = path.length === null ? "∞" : path.length.toFixed(2);
}

function applyState(st) {
  app.state = st;
  $("pause").textContent = st.paused ? "Resume" : "Pause";
  $("pause").classList.toggle("on", st.paused);
  setControl("height", st.height);
  setControl("response", st.response);
  setControl("time-scale", st.time_scale);
  setControl("loop", st.loop);
  setControl("public", st.path.public);
  if (!recentlyTouched("model")) $("model").value = st.model;
  const cons = $("constraint");
  cons.disabled = !st.constraint_supported;
  cons.title = st.constraint_supported
    ? "support constraint (4.3, 5.2): 0 none ... 5"
    : "Support constraints (paper 4.3, 5.2) are not available in this version of the walker";
  if (st.constraint_supported && st.constraint !== null) cons.value = String(st.constraint);
  if (st.supports && !recentlyTouched("supports")) $("supports").value = st.supports;
  if (app.meta && app.meta.styles.includes(st.style.name) && !recentlyTouched("style-select")) {
    $("style-select").value = st.style.name;
  }
  $("style-name").textContent = st.style.name + (st.style.description
    ? ` - ${st.style.description}` : "");
  applyPersonification(st.personification);
  maybeRefreshCycle(st.gait, st.rev);
}

function showGait(g) {
  const roles = g.roles;
  for (const q of ["vr", "lcr", "fc"]) {
    const el = $(`role-${q}`);
    el.textContent = roles[q];
    el.className = `role ${roles[q]}`;
  }
  setControl("vr", g.target.vr);
  if (g.lcr_max) $("lcr").max = g.lcr_max.toFixed(3); // the model's longest free cycle
  setControl("lcr", g.target.lcr);
  setControl("fc", g.target.fc, 3);
  if (!recentlyTouched("speed")) setControl("speed", g.target.vr * g.leg_length_m);
  $("dc-out").textContent = g.target.fc > 0 ? (1 / g.target.fc).toFixed(3) : "∞ (frozen)";
  $("freeze").classList.toggle("on", g.target.fc === 0);
  showReadouts(g);
}

function showReadouts(g) {
  // the HUD: the gait of the frame shown (live, or a take's on the timeline)
  $("stride").textContent = g.stride_m.toFixed(3);
  $("cadence").textContent = g.cadence_steps_min.toFixed(1);
  $("hud-speed").textContent = g.speed_m_s.toFixed(3);
  $("vr-now").textContent = g.vr.toFixed(3);
  $("lcr-now").textContent = g.lcr.toFixed(3);
  $("dc-now").textContent = g.fc > 0 ? (1 / g.fc).toFixed(3) : "∞";
  $("stance-now").textContent = (100 * g.stance_fraction).toFixed(1);
  $("driven-now").textContent = g.driven || "take";
}

function maybeRefreshCycle(g, rev) {
  const vr = g.vr_shape;
  const moved = app.cycleVr === null || Math.abs(vr - app.cycleVr) > 0.01;
  const personChanged = rev !== app.cycleRev && (app.cycleRev === null ||
    performance.now() - (app.cycleAt || 0) > 250);
  if (app.cycleLoading || (!moved && !personChanged)) return;
  if (performance.now() - (app.cycleAt || 0) < 120) return;
  app.cycleLoading = true;
  app.cycleAt = performance.now();
  fetch("/api/cycle").then((r) => r.json()).then((d) => {
    app.plots.setData(d);
    app.cycleVr = d.vr;
    app.cycleRev = d.rev;
  }).catch(() => {}).finally(() => { app.cycleLoading = false; });
}

let lastDrawnSeq = -1;
const WORK_SAMPLES = 600; // display frames kept for the page's CPU time per frame

function renderLoop() {
  requestAnimationFrame(renderLoop);
  const now = performance.now();
  app.rafTimes.push(now);
  while (app.rafTimes.length && now - app.rafTimes[0] > 1000) app.rafTimes.shift();
  while (app.frameTimes.length && now - app.frameTimes[0] > 1000) app.frameTimes.shift();
  app.fps = app.rafTimes.length;
  app.frameRate = app.frameTimes.length;
  const tl = app.timeline;
  if (app.frame) tl.live(app.frame, now);
  tl.tick(now);
  const f = tl.active ? tl.frame() : app.frame;
  let timelineMs = performance.now() - now;
  if (f && f.seq !== lastDrawnSeq) {
    lastDrawnSeq = f.seq;
    app.shown = f;
    if (!f.jointList) f.jointList = app.meta.joints.map((n) => f.joints[n]);
    app.view.setFrame(f, app.state ? app.state.height / 1.75 : 1);
    if (tl.active) showReadouts(f.gait);
    else showGait(f.gait);
    const sup = [];
    if (f.support.left) sup.push("left");
    if (f.support.right) sup.push("right");
    $("support-now").textContent = `${sup.join(" + ") || "none"}${f.double_support
      ? " (double)" : ""}  t%l ${(100 * f.phase.left).toFixed(0)}`;
    $("time-now").textContent = f.t.toFixed(2);
    if (!tl.active) maybeRefreshCycle(f.gait, f.rev);
  }
  const drawAt = performance.now();
  tl.draw();
  timelineMs += performance.now() - drawAt;
  app.plots.draw(f ? f.phase.left : null);
  app.view.render();
  app.rendered += 1;
  // the page's own CPU time for this display frame (its JavaScript, WebGL calls included)
  app.work.push(performance.now() - now);
  app.timelineWork.push(timelineMs);
  if (app.work.length > WORK_SAMPLES) { app.work.shift(); app.timelineWork.shift(); }
  if (now - (app.adaptAt || 0) > 1000 && app.rafTimes.length > 5) {
    app.adaptAt = now;
    app.view.adapt(app.fps);
  }
  if (now - (app.hudAt || 0) > 250) {
    app.hudAt = now;
    $("fps").textContent = app.fps;
    $("wsfps").textContent = app.frameRate;
    $("latency").textContent = app.latency === null ? "-" : app.latency.toFixed(1);
  }
}
app.work = [];
app.timelineWork = []; // the part of it the timeline takes (its frame and its strip)
app.rafTimes = [];

function init(hello) {
  app.meta = hello.meta;
  app.view = new WalkerView($("scene"), hello.meta);
  app.plots = new CyclePlots($("plots"));
  app.timeline = new Timeline(app, $);
  const sel = $("style-select");
  sel.innerHTML = hello.meta.styles.map((s) => `<option>${s}</option>`).join("");
  $("model").innerHTML = hello.meta.models.map((s) => `<option>${s}</option>`).join("");
  buildPersonification(hello.meta);
  app.timeline.keys.addPersonButtons(hello.meta);
  bindControls();
  window.addEventListener("resize", () => app.view.resize());
  requestAnimationFrame(renderLoop);
  app.ready = true;
}

connect();
