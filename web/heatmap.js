// heatmap.js: a grid field (values at window centres, row-major, ny rows of nx) as a heat map
// with its colour scale (limits written at its ends), x and y axes in metres and the cell under
// the pointer read out below the canvas. Cells without grains (count 0) are left grey.
import { makePalette, rangeOf, percentileRange } from './colors.js';
import { fmtNum } from './api.js';
import { niceTicks } from './chart.js';

export class HeatMap {
  // robust: the quantile q of the scale's limits ([q, 1-q] of the cells' values), 0 for min/max
  constructor(canvas, { palette = 'viridis', symmetric = false, label = '', robust = 0, quantity = 'value' } = {}) {
    this.canvas = canvas;
    this.robust = robust;
    this.quantity = quantity;
    this.layout = null;    // where the last draw put the grid: {x0, y0, s} (CSS px, px per m)
    this.hoverEl = document.createElement('div');
    this.hoverEl.className = 'info heat-hover';
    canvas.after(this.hoverEl);
    canvas.addEventListener('pointermove', (e) => this.hover(e));
    canvas.addEventListener('pointerleave', () => { this.hoverEl.textContent = ''; });
    this.ctx = canvas.getContext('2d');
    this.pal = makePalette(palette, 256);
    this.symmetric = symmetric;
    this.label = label;
    this.grid = null;
    this.image = null;     // offscreen canvas of nx x ny pixels
    this.message = 'no frame yet';
    this.pending = false;
    this.ro = new ResizeObserver(() => this.request());
    this.ro.observe(canvas);
  }

  // grid: {nx, ny, ox, oy, sx, sy, values: Float32Array, counts: Int32Array|null, units}
  setGrid(grid, message) {
    this.grid = grid || null;
    if (message) this.message = message;
    if (this.grid) this._render();
    this.request();
  }

  _render() {
    const g = this.grid;
    const skip = (k) => g.counts && g.counts[k] === 0;
    [this.lo, this.hi] = this.robust > 0 && !this.symmetric
      ? percentileRange(g.values, this.robust, skip) : rangeOf(g.values, this.symmetric, skip);
    if (!this.image || this.image.width !== g.nx || this.image.height !== g.ny) {
      this.image = document.createElement('canvas');
      this.image.width = g.nx;
      this.image.height = g.ny;
    }
    const ictx = this.image.getContext('2d');
    const img = ictx.createImageData(g.nx, g.ny);
    const d = img.data, rgb = this.pal.rgb, N = this.pal.n;
    for (let j = 0; j < g.ny; j++) {
      for (let i = 0; i < g.nx; i++) {
        const q = j * g.nx + i;
        const o = ((g.ny - 1 - j) * g.nx + i) * 4;   // image rows top-down, grid rows bottom-up
        const v = g.values[q];
        if (skip(q) || !isFinite(v)) { d[o] = d[o + 1] = d[o + 2] = 215; d[o + 3] = 255; continue; }
        const k = Math.max(0, Math.min(N - 1, Math.round(((v - this.lo) / (this.hi - this.lo)) * (N - 1))));
        d[o] = rgb[k * 3]; d[o + 1] = rgb[k * 3 + 1]; d[o + 2] = rgb[k * 3 + 2]; d[o + 3] = 255;
      }
    }
    ictx.putImageData(img, 0, 0);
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
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, W, H);
    ctx.font = '11px system-ui, sans-serif';
    if (!this.grid) {
      ctx.fillStyle = '#8a939e';
      ctx.textAlign = 'center';
      ctx.fillText(this.message, W / 2, H / 2);
      return;
    }
    const g = this.grid;
    const barW = 14, right = 64, pad = 8, left = 40, bottom = 18;
    const aw = W - right - pad - left, ah = H - pad - bottom;
    // cells are sx by sy metres: keep that aspect
    const worldW = g.nx * g.sx, worldH = g.ny * g.sy;
    const s = Math.min(aw / worldW, ah / worldH);
    const dw = worldW * s, dh = worldH * s;
    const x0 = left + (aw - dw) / 2, y0 = pad + (ah - dh) / 2;
    this.layout = { x0, y0, s };
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(this.image, x0, y0, dw, dh);
    ctx.strokeStyle = '#8a939e';
    ctx.strokeRect(x0 + 0.5, y0 + 0.5, dw - 1, dh - 1);
    this._axes(ctx, g, x0, y0, dw, dh, s);
    // colour bar
    const bx = W - right + 6, by = pad + 4, bh = H - 2 * pad - 8;
    const rgb = this.pal.rgb, N = this.pal.n;
    for (let k = 0; k < bh; k++) {
      const q = Math.round((1 - k / Math.max(1, bh - 1)) * (N - 1));
      ctx.fillStyle = `rgb(${rgb[q * 3]},${rgb[q * 3 + 1]},${rgb[q * 3 + 2]})`;
      ctx.fillRect(bx, by + k, barW, 1.5);
    }
    ctx.strokeRect(bx + 0.5, by + 0.5, barW, bh);
    ctx.fillStyle = '#2c333b';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    // the limits at the bar's ends (the scale saturates beyond them), round ticks between
    this.limitText = [fmtNum(this.lo), fmtNum(this.hi)];
    ctx.font = 'bold 11px system-ui, sans-serif';
    ctx.fillText(this.limitText[1], bx + barW + 5, by + 4);
    ctx.fillText(this.limitText[0], bx + barW + 5, by + bh - 4);
    ctx.font = '11px system-ui, sans-serif';
    for (const t of niceTicks(this.lo, this.hi, Math.max(2, Math.floor(bh / 30)))) {
      const py = by + (1 - (t - this.lo) / (this.hi - this.lo)) * bh;
      if (py < by + 14 || py > by + bh - 14) continue;
      ctx.fillRect(bx + barW, py, 3, 1);
      ctx.fillText(fmtNum(t), bx + barW + 5, py);
    }
    if (this.label) {
      ctx.save();
      ctx.translate(W - 4, H / 2);
      ctx.rotate(-Math.PI / 2);
      ctx.textAlign = 'center';
      ctx.textBaseline = 'bottom';
      ctx.fillText(this.label, 0, 0);
      ctx.restore();
    }
  }

  // x (m) below the map and y (m) at its left, from the grid's extent (cell edges)
  _axes(ctx, g, x0, y0, dw, dh, s) {
    const ex0 = g.ox - g.sx / 2, ey0 = g.oy - g.sy / 2;
    ctx.fillStyle = '#2c333b';
    ctx.textBaseline = 'top';
    ctx.textAlign = 'center';
    for (const t of niceTicks(ex0, ex0 + g.nx * g.sx, Math.max(2, Math.floor(dw / 60)))) {
      const px = x0 + (t - ex0) * s;
      if (px < x0 - 1 || px > x0 + dw + 1) continue;
      ctx.fillRect(px, y0 + dh, 1, 3);
      ctx.fillText(fmtNum(t), px, y0 + dh + 4);
    }
    ctx.textBaseline = 'middle';
    ctx.textAlign = 'right';
    for (const t of niceTicks(ey0, ey0 + g.ny * g.sy, Math.max(2, Math.floor(dh / 30)))) {
      const py = y0 + dh - (t - ey0) * s;
      if (py < y0 - 1 || py > y0 + dh + 1) continue;
      ctx.fillRect(x0 - 3, py, 3, 1);
      ctx.fillText(fmtNum(t), x0 - 5, py);
    }
    ctx.textAlign = 'left';
    ctx.fillText('m', 2, y0 + dh + 10);
  }

  // The cell under a pointer event, read out as its centre (m) and value.
  hover(e) {
    const g = this.grid, L = this.layout;
    if (!g || !L) return;
    const r = this.canvas.getBoundingClientRect();
    const i = Math.floor((e.clientX - r.left - L.x0) / (L.s * g.sx));
    const j = g.ny - 1 - Math.floor((e.clientY - r.top - L.y0) / (L.s * g.sy));
    if (i < 0 || j < 0 || i >= g.nx || j >= g.ny) { this.hoverEl.textContent = ''; return; }
    const q = j * g.nx + i, v = g.values[q];
    const empty = (g.counts && g.counts[q] === 0) || !isFinite(v);
    this.hoverEl.textContent = `x ${fmtNum(g.ox + i * g.sx)} m, y ${fmtNum(g.oy + j * g.sy)} m · ${this.quantity} ${empty ? 'no grains' : fmtNum(v)}`;
  }
}
