// Live plots (2D canvas): one gait cycle of clinical joint angles for the current gait, the
// personified curve, and the measured normal band (mean +- 1 SD, Schwartz et al. 2008)
// behind them, with the current phase of the left leg marked.

const TITLES = {
  pelvis_tilt: "pelvis tilt",
  hip_flexion: "hip flexion",
  knee_flexion: "knee flexion",
  ankle_dorsiflexion: "ankle dorsiflexion",
};

function interp(xs, ys, x) {
  if (x <= xs[0]) return ys[0];
  for (let i = 1; i < xs.length; i++) {
    if (x <= xs[i]) {
      const f = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
      return ys[i - 1] + f * (ys[i] - ys[i - 1]);
    }
  }
  return ys[ys.length - 1];
}

import { watchSize } from "./size.js";

export class CyclePlots {
  constructor(canvas) {
    this.canvas = canvas;
    this.size = watchSize(canvas);
    this.ctx = canvas.getContext("2d");
    this.data = null;
    this.ranges = {};
  }

  setData(data) {
    this.data = data;
    this.ranges = {};
    for (const name of data.angles) {
      let lo = Infinity;
      let hi = -Infinity;
      const grow = (v) => { lo = Math.min(lo, v); hi = Math.max(hi, v); };
      data.model_curves[name].forEach(grow);
      data.personified[name].forEach(grow);
      const band = data.measured.angles[name];
      if (band) band.mean.forEach((m, i) => { grow(m - band.sd[i]); grow(m + band.sd[i]); });
      const pad = Math.max(2, 0.08 * (hi - lo));
      this.ranges[name] = [lo - pad, hi + pad];
    }
    this.layerKey = null;
  }

  draw(phase) {
    // The curves and bands are drawn once into a layer (when the data or the size change);
    // each frame copies it and marks the current phase.
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.round(this.size.w * dpr);
    const h = Math.round(this.size.h * dpr);
    if (w === 0 || h === 0) return; // folded away
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; this.layerKey = null; }
    const key = `${w}x${h}`;
    if (this.layerKey !== key && this.data) {
      this.layer = this.layer || document.createElement("canvas");
      this.layer.width = w;
      this.layer.height = h;
      const lg = this.layer.getContext("2d");
      lg.setTransform(dpr, 0, 0, dpr, 0, 0);
      this.drawPanels(lg, null);
      this.layerKey = key;
    }
    const g = this.ctx;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.clearRect(0, 0, w, h);
    if (!this.data) return;
    g.drawImage(this.layer, 0, 0);
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    if (phase !== null && phase !== undefined) this.drawPanels(g, phase);
  }

  drawPanels(g, phase) {
    const W = this.size.w;
    const H = this.size.h;
    const names = this.data.angles;
    const n = names.length;
    const gap = 10;
    const pw = (W - gap * (n + 1)) / n;
    g.font = "11px system-ui, sans-serif";
    if (phase === null) {
      g.fillStyle = "#9aa3ad";
      g.fillText(this.legend(), gap, 12);
    }
    names.forEach((name, k) => {
      const x0 = gap + k * (pw + gap);
      const y0 = 32;
      const ph = H - y0 - 18;
      if (phase === null) this.panel(g, name, x0, y0, pw, ph);
      else this.marker(g, name, x0, y0, pw, ph, phase);
    });
  }

  marker(g, name, x0, y0, pw, ph, phase) {
    const d = this.data;
    const [lo, hi] = this.ranges[name];
    const X = (t) => x0 + t * pw;
    const Yv = (v) => y0 + ph - ((v - lo) / (hi - lo)) * ph;
    g.strokeStyle = "rgba(255,255,255,0.7)";
    g.lineWidth = 1;
    g.beginPath(); g.moveTo(X(phase), y0); g.lineTo(X(phase), y0 + ph); g.stroke();
    const v = interp(d.cycle, d.personified[name], phase);
    g.fillStyle = "#ffffff";
    g.beginPath(); g.arc(X(phase), Yv(v), 3.5, 0, 2 * Math.PI); g.fill();
  }

  panel(g, name, x0, y0, pw, ph) {
    const d = this.data;
    const [lo, hi] = this.ranges[name];
    const X = (t) => x0 + t * pw;
    const Yv = (v) => y0 + ph - ((v - lo) / (hi - lo)) * ph;
    g.fillStyle = "#d5dbe2";
    g.fillText(`${TITLES[name] || name} (deg)`, x0, y0 - 5);
    g.strokeStyle = "#3a414c";
    g.lineWidth = 1;
    g.strokeRect(x0, y0, pw, ph);
    if (lo < 0 && hi > 0) {
      g.beginPath(); g.moveTo(X(0), Yv(0)); g.lineTo(X(1), Yv(0)); g.stroke();
    }
    // Measured band: mean +- SD.
    const band = d.measured.angles[name];
    const mc = d.measured.cycle;
    if (band) {
      g.fillStyle = "rgba(160, 170, 185, 0.28)";
      g.beginPath();
      mc.forEach((t, i) => {
        const y = Yv(band.mean[i] + band.sd[i]);
        if (i === 0) g.moveTo(X(t), y); else g.lineTo(X(t), y);
      });
      for (let i = mc.length - 1; i >= 0; i--) g.lineTo(X(mc[i]), Yv(band.mean[i] - band.sd[i]));
      g.closePath();
      g.fill();
      g.strokeStyle = "rgba(190, 198, 210, 0.6)";
      g.setLineDash([]);
      this.curve(g, mc, band.mean, X, Yv);
    }
    g.strokeStyle = "rgba(255, 209, 102, 0.75)";
    g.setLineDash([4, 3]);
    this.curve(g, d.cycle, d.model_curves[name], X, Yv);
    g.setLineDash([]);
    g.strokeStyle = "#6cb4ff";
    g.lineWidth = 2;
    this.curve(g, d.cycle, d.personified[name], X, Yv);
    g.lineWidth = 1;
    g.fillStyle = "#9aa3ad";
    g.fillText(`${hi.toFixed(0)}`, x0 + 3, y0 + 11);
    g.fillText(`${lo.toFixed(0)}`, x0 + 3, y0 + ph - 3);
    // the cycle's axis: ticks at 0, 25, 50, 75 and 100 % (heel strike to heel strike)
    g.strokeStyle = "#3a414c";
    for (const t of [0.25, 0.5, 0.75]) {
      g.beginPath(); g.moveTo(X(t), y0 + ph); g.lineTo(X(t), y0 + ph - 4); g.stroke();
    }
    g.fillText("0", x0 - 2, y0 + ph + 13);
    g.fillText("50", X(0.5) - 6, y0 + ph + 13);
    g.fillText("100 % cycle", x0 + pw - 62, y0 + ph + 13);
  }

  curve(g, xs, ys, X, Yv) {
    g.beginPath();
    xs.forEach((t, i) => { if (i === 0) g.moveTo(X(t), Yv(ys[i])); else g.lineTo(X(t), Yv(ys[i])); });
    g.stroke();
  }

  legend() {
    if (!this.data) return "";
    return `left leg, VR ${this.data.vr.toFixed(2)} · grey band: measured normal ` +
      `(${this.data.measured.group}, mean ± SD, Schwartz 2008) · dashed: model · ` +
      "solid: personified · line: current phase";
  }
}
