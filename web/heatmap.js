// heatmap.js: a grid field (values at window centres, row-major, ny rows of nx) as a heat map
// with its colour scale. Cells without grains (count 0) are left grey.
import { makePalette, rangeOf } from './colors.js';
import { fmtNum } from './api.js';
import { niceTicks } from './chart.js';

export class HeatMap {
  constructor(canvas, { palette = 'viridis', symmetric = false, label = '' } = {}) {
    this.canvas = canvas;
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
    [this.lo, this.hi] = rangeOf(g.values, this.symmetric, skip);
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
    const barW = 14, right = 64, pad = 8;
    const aw = W - right - pad * 2, ah = H - pad * 2;
    // cells are sx by sy metres: keep that aspect
    const worldW = g.nx * g.sx, worldH = g.ny * g.sy;
    const s = Math.min(aw / worldW, ah / worldH);
    const dw = worldW * s, dh = worldH * s;
    const x0 = pad + (aw - dw) / 2, y0 = pad + (ah - dh) / 2;
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(this.image, x0, y0, dw, dh);
    ctx.strokeStyle = '#8a939e';
    ctx.strokeRect(x0 + 0.5, y0 + 0.5, dw - 1, dh - 1);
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
    for (const t of niceTicks(this.lo, this.hi, Math.max(2, Math.floor(bh / 30)))) {
      const py = by + (1 - (t - this.lo) / (this.hi - this.lo)) * bh;
      if (py < by - 1 || py > by + bh + 1) continue;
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
}
