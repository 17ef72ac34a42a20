// chart.js: a small line chart on a Canvas 2D (x against y, axes with ticks; one line, or
// several with setSeries; named points, levels and a vertical cursor over them), redrawn at
// most once per animation frame and on resize.
import { fmtNum } from './api.js';

export function niceTicks(lo, hi, n = 5) {
  if (!(hi > lo)) { hi = lo + 1; }
  const span = hi - lo;
  const step0 = span / n;
  const mag = Math.pow(10, Math.floor(Math.log10(step0)));
  const err = step0 / mag;
  const step = (err >= 7.5 ? 10 : err >= 3.5 ? 5 : err >= 1.5 ? 2 : 1) * mag;
  const ticks = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return ticks;
}

export class LineChart {
  constructor(canvas, { xLabel = '', yLabel = '', color = '#1f5fbf', background = '#ffffff' } = {}) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.xLabel = xLabel;
    this.yLabel = yLabel;
    this.color = color;
    this.background = background;
    this.xs = [];
    this.ys = [];
    this.n = 0;
    this.message = 'no data yet';
    this.marks = [];       // [{x, y, label}]: a point marked and named (K_max)
    this.levels = [];      // [{y, label}]: a dashed horizontal line named at its right (residual K)
    this.cursor = null;    // x of a vertical line (the shown frame), or null
    this.drawn = null;     // where the last draw put the marks: {marks: [[px, py]], levels: [py], cursor: px}
    this.pending = false;
    this.ro = new ResizeObserver(() => this.request());
    this.ro.observe(canvas);
  }

  // xs, ys: arrays (or typed arrays) of equal length; n: how many points to use.
  setData(xs, ys, n = Math.min(xs.length, ys.length), labels = {}) {
    this.xs = xs;
    this.ys = ys;
    this.n = n;
    this.series = null;
    this.setLabels(labels);
  }

  // Several lines on the same axes: [{xs, ys, n?, color?, width?}], drawn in order.
  // list: lines {xs, ys, color, width} and bands {xs, lo, hi, color, fit?}, drawn bands first; a
  // band with fit: false is left out of the axes' range (drawn where it falls inside it)
  setSeries(list, labels = {}) {
    this.series = list.map((s) => ({ ...s, n: s.n ?? Math.min(s.xs.length, (s.ys || s.lo).length) }));
    this.setLabels(labels);
  }

  // Marks over the lines, outside the axes' range computation; redraws only when they change.
  setMarks({ marks = this.marks, levels = this.levels } = {}) {
    const key = JSON.stringify([marks, levels]);
    if (key === this._marksKey) return;
    this._marksKey = key;
    this.marks = marks;
    this.levels = levels;
    this.request();
  }

  setCursor(x) {
    const v = isFinite(x) ? x : null;
    if (v === this.cursor) return;
    this.cursor = v;
    this.request();
  }

  setLabels(labels) {
    if (labels.xLabel != null) this.xLabel = labels.xLabel;
    if (labels.yLabel != null) this.yLabel = labels.yLabel;
    if (labels.message != null) this.message = labels.message;
    this.request();
  }

  request() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.draw(); });
  }

  draw() {
    const c = this.canvas, ctx = this.ctx;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(c.clientWidth * dpr)), h = Math.max(1, Math.round(c.clientHeight * dpr));
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const W = w / dpr, H = h / dpr;
    ctx.fillStyle = this.background;
    ctx.fillRect(0, 0, W, H);
    const L = 56, R = 12, T = 10, B = 38;
    const pw = W - L - R, ph = H - T - B;
    if (pw < 20 || ph < 20) return;
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    const lines = this.series || [{ xs: this.xs, ys: this.ys, n: this.n, color: this.color }];
    for (const { xs, ys, n, lo, hi, fit } of lines) {
      if (lo && fit === false) continue;
      for (let i = 0; i < n; i++) {
        const x = xs[i];
        // a band ({xs, lo, hi}) spans its limits; a line its values
        for (const y of lo ? [lo[i], hi[i]] : [ys[i]]) {
          if (!isFinite(x) || !isFinite(y)) continue;
          if (x < x0) x0 = x; if (x > x1) x1 = x;
          if (y < y0) y0 = y; if (y > y1) y1 = y;
        }
      }
    }
    const empty = !(x1 >= x0);
    if (empty) { x0 = 0; x1 = 1; y0 = 0; y1 = 1; }
    if (x1 === x0) { x1 = x0 + (Math.abs(x0) || 1) * 0.1; }
    if (y1 === y0) { const d = (Math.abs(y0) || 1) * 0.1; y0 -= d; y1 += d; }
    const padY = (y1 - y0) * 0.05; y0 -= padY; y1 += padY;
    if (y0 < 0 && y0 > -padY * 1.5 && (y1 - y0) > 0) y0 = Math.min(0, y0 + padY);
    this.frame = { x0, x1, L, pw };   // for hover readouts
    const X = (x) => L + ((x - x0) / (x1 - x0)) * pw;
    const Y = (y) => T + ph - ((y - y0) / (y1 - y0)) * ph;

    ctx.font = '11px system-ui, sans-serif';
    ctx.strokeStyle = '#e3e6ea';
    ctx.fillStyle = '#5b6470';
    ctx.lineWidth = 1;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    ctx.beginPath();
    for (const t of niceTicks(x0, x1, Math.max(2, Math.floor(pw / 70)))) {
      const px = Math.round(X(t)) + 0.5;
      ctx.moveTo(px, T); ctx.lineTo(px, T + ph);
      ctx.fillText(fmtNum(t), px, T + ph + 4);
    }
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (const t of niceTicks(y0, y1, Math.max(2, Math.floor(ph / 40)))) {
      const py = Math.round(Y(t)) + 0.5;
      ctx.moveTo(L, py); ctx.lineTo(L + pw, py);
      ctx.fillText(fmtNum(t), L - 4, py);
    }
    ctx.stroke();
    ctx.strokeStyle = '#8a939e';
    ctx.strokeRect(L + 0.5, T + 0.5, pw - 1, ph - 1);
    ctx.fillStyle = '#2c333b';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'bottom';
    ctx.fillText(this.xLabel, L + pw / 2, H - 2);
    ctx.save();
    ctx.translate(12, T + ph / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textBaseline = 'middle';
    ctx.fillText(this.yLabel, 0, 0);
    ctx.restore();

    if (empty) {
      ctx.fillStyle = '#8a939e';
      ctx.textBaseline = 'middle';
      ctx.fillText(this.message, L + pw / 2, T + ph / 2);
      return;
    }
    ctx.save();
    ctx.beginPath();
    ctx.rect(L, T, pw, ph);
    ctx.clip();
    this.lastBands = 0;
    for (const line of lines) if (line.lo) this.drawBand(ctx, line, X, Y);  // bands under the lines
    for (const line of lines) if (!line.lo) this.drawLine(ctx, line, X, Y, pw);
    this.drawMarks(ctx, X, Y, L, T, pw, ph);
    ctx.restore();
  }

  drawMarks(ctx, X, Y, L, T, pw, ph) {
    const d = { marks: [], levels: [], cursor: null };
    ctx.font = '11px system-ui, sans-serif';
    ctx.lineWidth = 1.2;
    if (this.cursor != null) {
      const px = Math.round(X(this.cursor)) + 0.5;
      ctx.strokeStyle = '#5b6470';
      ctx.setLineDash([2, 3]);
      ctx.beginPath(); ctx.moveTo(px, T); ctx.lineTo(px, T + ph); ctx.stroke();
      ctx.setLineDash([]);
      d.cursor = px;
    }
    ctx.fillStyle = '#2c333b';
    ctx.textBaseline = 'bottom';
    for (const { y, label } of this.levels) {
      if (!isFinite(y)) continue;
      const py = Math.round(Y(y)) + 0.5;
      ctx.strokeStyle = '#2c333b';
      ctx.setLineDash([6, 4]);
      ctx.beginPath(); ctx.moveTo(L, py); ctx.lineTo(L + pw, py); ctx.stroke();
      ctx.setLineDash([]);
      ctx.textAlign = 'right';
      ctx.fillText(label, L + pw - 4, py - 2);
      d.levels.push(py);
    }
    for (const { x, y, label } of this.marks) {
      if (!isFinite(x) || !isFinite(y)) continue;
      const px = X(x), py = Y(y);
      ctx.strokeStyle = '#2c333b';
      ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(px, py, 5, 0, 2 * Math.PI); ctx.stroke();
      ctx.lineWidth = 1.2;
      // beside the circle, below its centre (a maximum sits at the top of the plot)
      ctx.textAlign = px > L + pw * 0.7 ? 'right' : 'left';
      ctx.textBaseline = 'top';
      ctx.fillText(label, px + (ctx.textAlign === 'right' ? -8 : 8), py + 1);
      d.marks.push([px, py]);
    }
    this.drawn = d;
  }

  // The x of a canvas position, and each line's point nearest to it: [{name, x, y, color}].
  valuesAt(px) {
    const f = this.frame;
    if (!f) return null;
    const x = f.x0 + ((px - f.L) / f.pw) * (f.x1 - f.x0);
    const lines = (this.series || [{ xs: this.xs, ys: this.ys, n: this.n, color: this.color }]).filter((l) => !l.lo);
    const out = [];
    for (const l of lines) {
      if (!l.n) continue;
      // xs ascend (u/h, time): the nearest point by bisection
      let a = 0, b = l.n - 1;
      while (b - a > 1) { const m = (a + b) >> 1; if (l.xs[m] < x) a = m; else b = m; }
      const k = Math.abs(l.xs[a] - x) <= Math.abs(l.xs[b] - x) ? a : b;
      out.push({ name: l.name || '', x: l.xs[k], y: l.ys[k], color: l.color || this.color });
    }
    return { x, points: out };
  }

  // Shows under the chart, while the pointer is over it, each line's value nearest the
  // pointer's x: "u/h 0.031 · A 3.21 · B 2.87".
  enableHover(readout, { xName = 'x', digits = 4 } = {}) {
    const show = (e) => {
      const r = this.canvas.getBoundingClientRect();
      const v = this.valuesAt(e.clientX - r.left);
      if (!v || !v.points.length || e.clientX - r.left < this.frame.L) { readout.textContent = ''; return; }
      readout.replaceChildren(`${xName} ${fmtNum(v.points[0].x, digits)}`,
        ...v.points.map((p) => { const sp = document.createElement('span'); sp.style.color = p.color; sp.textContent = ` · ${p.name} ${fmtNum(p.y, digits)}`; return sp; }));
    };
    this.canvas.addEventListener('pointermove', show);
    this.canvas.addEventListener('pointerleave', () => { readout.textContent = ''; });
  }

  // The lines as CSV: one row per point, "series,x,y" under the given column names.
  toCSV(xName, yName) {
    const lines = (this.series || [{ xs: this.xs, ys: this.ys, n: this.n, name: yName }]).filter((l) => !l.lo);
    const q = (t) => (/[",\n]/.test(t) ? `"${t.replace(/"/g, '""')}"` : t);
    const rows = [`series,${q(xName)},${q(yName)}`];
    for (const l of lines) for (let i = 0; i < l.n; i++) rows.push(`${q(l.name || '')},${l.xs[i]},${l.ys[i]}`);
    return rows.join('\n') + '\n';
  }

  // A band between lo[i] and hi[i] at xs[i] (an interval about a curve), filled translucent;
  // points where either limit is not finite break it.
  drawBand(ctx, { xs, lo, hi, n, color }, X, Y) {
    ctx.fillStyle = color || this.color;
    ctx.globalAlpha = 0.2;
    let i = 0;
    while (i < n) {
      while (i < n && !(isFinite(lo[i]) && isFinite(hi[i]) && isFinite(xs[i]))) i++;
      const from = i;
      while (i < n && isFinite(lo[i]) && isFinite(hi[i]) && isFinite(xs[i])) i++;
      if (i - from < 2) continue;
      ctx.beginPath();
      ctx.moveTo(X(xs[from]), Y(hi[from]));
      for (let k = from + 1; k < i; k++) ctx.lineTo(X(xs[k]), Y(hi[k]));
      for (let k = i - 1; k >= from; k--) ctx.lineTo(X(xs[k]), Y(lo[k]));
      ctx.closePath();
      ctx.fill();
      this.lastBands++;
    }
    ctx.globalAlpha = 1;
  }

  drawLine(ctx, { xs, ys, n, color, width }, X, Y, pw) {
    ctx.strokeStyle = color || this.color;
    ctx.lineWidth = width || 1.6;
    ctx.lineJoin = 'round';
    ctx.beginPath();
    let pen = false;
    // Many points: one vertex per pixel column (min and max) keeps the path short.
    const decimate = n > pw * 4;
    let col = -1, cmin = 0, cmax = 0;
    for (let i = 0; i < n; i++) {
      const x = xs[i], y = ys[i];
      if (!isFinite(x) || !isFinite(y)) { pen = false; continue; }
      const px = X(x), py = Y(y);
      if (decimate) {
        const cc = Math.floor(px);
        if (cc === col) { if (py < cmin) cmin = py; if (py > cmax) cmax = py; continue; }
        if (col >= 0 && pen) { ctx.lineTo(col, cmin); ctx.lineTo(col, cmax); }
        col = cc; cmin = cmax = py;
      }
      if (pen) ctx.lineTo(px, py); else { ctx.moveTo(px, py); pen = true; }
    }
    if (decimate && col >= 0 && pen) { ctx.lineTo(col, cmin); ctx.lineTo(col, cmax); }
    ctx.stroke();
  }
}
