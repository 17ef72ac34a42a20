// grains.js: the grain view. Draws up to ~10^5 discs on a Canvas 2D with one path per colour
// class (grains are sorted into classes once per frame/colour mode, never per draw), the contact
// force network (line width by force; red above the mean, green below), the displacement
// fluctuation arrows (dx,dy minus their mean) and vortices when the frame lists them.
// Zoom with the wheel, pan by dragging, double-click to fit. Redraws at most once per
// animation frame and only when something changed; a draw allocates nothing.
import { ROTATION_CLASSES, VORTEX_COLORS, rotationClass, makePalette, percentileRange } from './colors.js';
import { fmtNum } from './api.js';

const BINS = 12;          // colour bins of the continuous modes
const FORCE_BINS = 6;     // line-width bins of the force network
const MAX_ARROWS = 8000;  // arrows drawn at most (evenly thinned when zoomed out)
const RASTER_BELOW_PX = 4; // mean grain radius (device px) below which discs are rasterised
const TAU = Math.PI * 2;

export class GrainView {
  constructor(canvas, legend) {
    this.canvas = canvas;
    this.legend = legend;
    this.ctx = canvas.getContext('2d', { alpha: false });
    this.p = null;          // particles: {n, x, y, r, vx, vy, omega, dx, dy}
    this.c = null;          // contacts: {m, i, j, fn, mean}
    this.grid = null;       // void-ratio grid for the void-ratio colouring
    this.entry = null;      // the frame's index entry (body, vortices, ...)
    this.mode = 'rotation';
    this.overlays = { forces: false, arrows: false, vortices: false };
    this.scale = 1; this.tx = 0; this.ty = 0; this.fitted = false;
    this.order = new Int32Array(0); this.cls = new Uint8Array(0);
    this.offsets = new Int32Array(BINS + 2); this.colors = [];
    this.corder = new Int32Array(0); this.coffsets = new Int32Array(2 * FORCE_BINS + 1);
    this.ux = new Float32Array(0); this.uy = new Float32Array(0); this.arrowScale = 1;
    this.meanR = 0; this.bounds = [0, 0, 1, 1];
    this.pending = false; this.lastDrawMs = 0; this.draws = 0;
    this.viridis = makePalette('viridis', BINS);
    this._bindInput();
    this.ro = new ResizeObserver(() => this.request());
    this.ro.observe(canvas);
  }

  // ---- data -------------------------------------------------------------------------------

  setData({ particles, contacts, grid, entry, vortices }) {
    const first = !this.p;
    this.vortexList = Array.isArray(vortices) ? vortices : null;
    this.p = particles || null;
    this.c = contacts || null;
    this.grid = grid || null;
    this.entry = entry || null;
    const n = this.p ? this.p.n : 0;
    if (this.order.length !== n) { this.order = new Int32Array(n); this.cls = new Uint8Array(n); }
    if (this.p) this._prepareParticles();
    this._classify();
    this._prepareContacts();
    if (first || !this.fitted) this.fit(); else this.request();
  }

  setMode(mode) { this.mode = mode; this._classify(); this.request(); }
  setOverlay(name, on) { this.overlays[name] = on; this.request(); }

  _prepareParticles() {
    const { n, x, y, r, dx, dy } = this.p;
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity, rs = 0, mx = 0, my = 0;
    for (let k = 0; k < n; k++) {
      if (x[k] - r[k] < x0) x0 = x[k] - r[k]; if (x[k] + r[k] > x1) x1 = x[k] + r[k];
      if (y[k] - r[k] < y0) y0 = y[k] - r[k]; if (y[k] + r[k] > y1) y1 = y[k] + r[k];
      rs += r[k]; mx += dx[k]; my += dy[k];
    }
    if (n === 0) { x0 = y0 = 0; x1 = y1 = 1; }
    this.bounds = [x0, y0, x1, y1];
    this.meanR = n ? rs / n : 0;
    mx = n ? mx / n : 0; my = n ? my / n : 0;
    if (this.ux.length !== n) { this.ux = new Float32Array(n); this.uy = new Float32Array(n); }
    let ss = 0;
    for (let k = 0; k < n; k++) {
      const a = dx[k] - mx, b = dy[k] - my;
      this.ux[k] = a; this.uy[k] = b; ss += a * a + b * b;
    }
    const rms = n ? Math.sqrt(ss / n) : 0;
    // the r.m.s. fluctuation is drawn one mean diameter long
    this.arrowScale = rms > 0 ? (2 * this.meanR) / rms : 0;
    this.fluctRms = rms;
  }

  // Sorts the grains into colour classes (counting sort into this.order).
  _classify() {
    const n = this.p ? this.p.n : 0;
    const cls = this.cls;
    let K, colors;
    let lo = 0, hi = 1, label = '';
    if (this.mode === 'rotation' || !this.p) {
      K = ROTATION_CLASSES.length;
      colors = ROTATION_CLASSES.map((c) => c.color);
      const w = this.p ? this.p.omega : null;
      for (let k = 0; k < n; k++) cls[k] = rotationClass(w[k]);
    } else if (this.mode === 'speed') {
      K = BINS; colors = this.viridis.css;
      const { vx, vy } = this.p;
      const sp = new Float32Array(n);
      for (let k = 0; k < n; k++) sp[k] = Math.hypot(vx[k], vy[k]);
      hi = percentile(sp, 0.99) || 1; lo = 0; label = 'speed (m/s)';
      for (let k = 0; k < n; k++) cls[k] = Math.min(K - 1, Math.floor((sp[k] / hi) * K));
    } else { // void ratio at the grain's position (nearest window centre)
      K = BINS + 1; colors = [...this.viridis.css, '#c8c8c8'];
      const g = this.grid;
      label = 'void ratio e (–)';
      if (!g) {
        for (let k = 0; k < n; k++) cls[k] = BINS;
      } else {
        [lo, hi] = percentileRange(g.values, 0.02, (k) => g.counts && g.counts[k] === 0);   // as the void map
        const { x, y } = this.p;
        for (let k = 0; k < n; k++) {
          const i = Math.round((x[k] - g.ox) / g.sx), j = Math.round((y[k] - g.oy) / g.sy);
          if (i < 0 || j < 0 || i >= g.nx || j >= g.ny) { cls[k] = BINS; continue; }
          const q = j * g.nx + i;
          if (g.counts && g.counts[q] === 0) { cls[k] = BINS; continue; }
          const t = (g.values[q] - lo) / (hi - lo);
          cls[k] = Math.max(0, Math.min(BINS - 1, Math.floor(t * BINS)));
        }
      }
    }
    const off = this.offsets;
    off.fill(0);
    for (let k = 0; k < n; k++) off[cls[k] + 1]++;
    for (let c = 0; c < K; c++) off[c + 1] += off[c];
    const fillPos = off.slice(0, K);
    for (let k = 0; k < n; k++) this.order[fillPos[cls[k]]++] = k;
    this.K = K;
    this.colors = colors;
    this._legend(lo, hi, label);
  }

  _prepareContacts() {
    const c = this.c;
    const m = c ? c.m : 0;
    if (this.corder.length !== m) this.corder = new Int32Array(m);
    this.coffsets.fill(0);
    if (!m) return;
    let maxF = 0;
    for (let k = 0; k < m; k++) if (c.fn[k] > maxF) maxF = c.fn[k];
    this.maxFn = maxF;
    const bin = new Uint8Array(m);
    for (let k = 0; k < m; k++) {
      const b = Math.min(FORCE_BINS - 1, Math.floor((c.fn[k] / (maxF || 1)) * FORCE_BINS));
      bin[k] = (c.fn[k] > c.mean ? FORCE_BINS : 0) + b;
    }
    const off = this.coffsets;
    for (let k = 0; k < m; k++) off[bin[k] + 1]++;
    for (let b = 0; b < 2 * FORCE_BINS; b++) off[b + 1] += off[b];
    const pos = off.slice(0, 2 * FORCE_BINS);
    for (let k = 0; k < m; k++) this.corder[pos[bin[k]]++] = k;
  }

  _legend(lo, hi, label) {
    const L = this.legend;
    if (!L) return;
    L.replaceChildren();
    const sw = (color, text) => {
      const s = document.createElement('span');
      s.className = 'sw';
      const b = document.createElement('i');
      b.style.background = color;
      s.append(b, text);
      L.append(s);
    };
    if (this.mode === 'rotation' || !this.p) {
      for (const c of ROTATION_CLASSES) sw(c.color, c.label);
    } else {
      const t = document.createElement('span');
      t.className = 'legend-title';
      t.textContent = label;
      L.append(t);
      for (let b = 0; b < BINS; b += 3) sw(this.viridis.css[b], `${fmtNum(lo + ((hi - lo) * b) / BINS)}`);
      sw(this.viridis.css[BINS - 1], `≥ ${fmtNum(lo + ((hi - lo) * (BINS - 1)) / BINS)}`);
      if (this.mode === 'void') sw('#c8c8c8', 'no data');
    }
    if (this.overlays.vortices && this.vortices().length) {
      sw(VORTEX_COLORS.clockwise, 'vortex, clockwise');
      sw(VORTEX_COLORS.anticlockwise, 'vortex, anticlockwise');
    }
    if (this.overlays.forces) {
      sw('#d62728', 'force > mean');
      sw('#2ca02c', 'force ≤ mean');
    }
  }

  // ---- view -------------------------------------------------------------------------------

  fit() {
    const W = this.canvas.clientWidth || 600, H = this.canvas.clientHeight || 300;
    const [x0, y0, x1, y1] = this.bounds;
    const s = 0.96 * Math.min(W / (x1 - x0 || 1), H / (y1 - y0 || 1));
    this.scale = s;
    this.tx = W / 2 - s * (x0 + x1) / 2;
    this.ty = H / 2 + s * (y0 + y1) / 2;
    this.fitted = this.p != null && W > 0;
    this.request();
  }

  zoomAt(mx, my, f) {
    const s = Math.max(1e-3, Math.min(1e9, this.scale * f));
    f = s / this.scale;
    this.tx = mx - (mx - this.tx) * f;
    this.ty = my - (my - this.ty) * f;
    this.scale = s;
    this.request();
  }

  _bindInput() {
    const c = this.canvas;
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      const r = c.getBoundingClientRect();
      const d = e.deltaMode === 1 ? e.deltaY * 16 : e.deltaY;
      this.zoomAt(e.clientX - r.left, e.clientY - r.top, Math.exp(-d * 0.0015));
    }, { passive: false });
    let drag = null;
    c.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY };
      c.setPointerCapture(e.pointerId);
      c.classList.add('dragging');
    });
    c.addEventListener('pointermove', (e) => {
      if (!drag) return;
      this.tx += e.clientX - drag.x;
      this.ty += e.clientY - drag.y;
      drag.x = e.clientX; drag.y = e.clientY;
      this.request();
    });
    const end = () => { drag = null; c.classList.remove('dragging'); };
    c.addEventListener('pointerup', end);
    c.addEventListener('pointercancel', end);
    c.addEventListener('dblclick', () => this.fit());
    c.addEventListener('keydown', (e) => {
      const W = c.clientWidth, H = c.clientHeight;
      if (e.key === '+' || e.key === '=') this.zoomAt(W / 2, H / 2, 1.25);
      else if (e.key === '-') this.zoomAt(W / 2, H / 2, 0.8);
      else if (e.key === '0') this.fit();
      else if (e.key.startsWith('Arrow')) {
        const d = 40;
        if (e.key === 'ArrowLeft') this.tx += d; if (e.key === 'ArrowRight') this.tx -= d;
        if (e.key === 'ArrowUp') this.ty += d; if (e.key === 'ArrowDown') this.ty -= d;
        this.request();
      } else return;
      e.preventDefault();
    });
  }

  request() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.draw(); });
  }

  // ---- drawing ----------------------------------------------------------------------------

  draw() {
    const t0 = performance.now();
    const c = this.canvas, ctx = this.ctx;
    const dpr = window.devicePixelRatio || 1;
    const W = c.clientWidth, H = c.clientHeight;
    const w = Math.max(1, Math.round(W * dpr)), h = Math.max(1, Math.round(H * dpr));
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
    if (!this.fitted && this.p && W > 0) this.fit();
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, w, h);
    if (!this.p) {
      ctx.fillStyle = '#8a939e';
      ctx.font = `${13 * dpr}px system-ui, sans-serif`;
      ctx.textAlign = 'center';
      ctx.fillText(this.message || 'no frame yet', w / 2, h / 2);
      return;
    }
    const s = this.scale, tx = this.tx, ty = this.ty;
    // visible world rectangle (with a margin of the largest grain)
    const vx0 = -tx / s, vx1 = (W - tx) / s, vy1 = ty / s, vy0 = (ty - H) / s;
    const dimmed = this.overlays.forces;
    // Many small discs (zoomed out): rasterise them straight into a reused pixel buffer, an
    // order of magnitude faster than path filling without a GPU. Otherwise: one path per class.
    if (this.p.n > 4000 && this.meanR * s * dpr < RASTER_BELOW_PX) this._drawRaster(ctx, w, h, s * dpr, tx * dpr, ty * dpr, dimmed);
    else this._drawPaths(ctx, dpr, s, tx, ty, vx0, vx1, vy0, vy1, dimmed);
    ctx.setTransform(dpr * s, 0, 0, -dpr * s, dpr * tx, dpr * ty);
    this._drawBody(ctx, s);
    if (this.overlays.forces && this.c && this.c.m) this._drawForces(ctx, s, vx0, vx1, vy0, vy1);
    if (this.overlays.arrows && this.arrowScale > 0) this._drawArrows(ctx, s, vx0, vx1, vy0, vy1);
    if (this.overlays.vortices) this._drawVortices(ctx, s);
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    this._drawScaleBar(ctx, dpr, W, H);
    this.draws++;
    this.lastDrawMs = performance.now() - t0;
  }

  _drawRaster(ctx, w, h, S, TX, TY, dimmed) {
    if (!this.img || this.img.width !== w || this.img.height !== h) {
      this.img = ctx.createImageData(w, h);
      this.px = new Uint32Array(this.img.data.buffer);
    }
    const px = this.px;
    px.fill(0xffffffff);
    const { x, y, r } = this.p;
    const order = this.order, off = this.offsets;
    if (this.packedFor !== this.colors || this.packedDim !== dimmed) {
      this.packed = this.colors.map((c) => packColor(c, dimmed ? 0.35 : 1));
      this.packedFor = this.colors; this.packedDim = dimmed;
    }
    for (let k = 0; k < this.K; k++) {
      const col = this.packed[k];
      for (let q = off[k]; q < off[k + 1]; q++) {
        const i = order[q];
        const cx = TX + x[i] * S, cy = TY - y[i] * S, rr = r[i] * S;
        if (cx + rr < 0 || cx - rr >= w || cy + rr < 0 || cy - rr >= h) continue;
        if (rr < 0.75) {   // at most a pixel: one pixel, so that no grain disappears
          const X = cx | 0, Y = cy | 0;
          if (X >= 0 && X < w && Y >= 0 && Y < h) px[Y * w + X] = col;
          continue;
        }
        const r2 = rr * rr;
        let j0 = Math.ceil(cy - rr - 0.5), j1 = Math.floor(cy + rr - 0.5);
        if (j0 < 0) j0 = 0; if (j1 > h - 1) j1 = h - 1;
        for (let j = j0; j <= j1; j++) {
          const dy = j + 0.5 - cy;
          const half = Math.sqrt(r2 - dy * dy);
          let i0 = Math.ceil(cx - half - 0.5), i1 = Math.floor(cx + half - 0.5);
          if (i0 < 0) i0 = 0; if (i1 > w - 1) i1 = w - 1;
          const row = j * w;
          for (let a = i0; a <= i1; a++) px[row + a] = col;
        }
      }
    }
    ctx.putImageData(this.img, 0, 0);
  }

  _drawPaths(ctx, dpr, s, tx, ty, vx0, vx1, vy0, vy1, dimmed) {
    ctx.setTransform(dpr * s, 0, 0, -dpr * s, dpr * tx, dpr * ty);
    const { x, y, r } = this.p;
    const order = this.order, off = this.offsets;
    const tiny = 1.2 / (s * dpr);   // below this radius a square is indistinguishable from a disc
    ctx.globalAlpha = dimmed ? 0.35 : 1;
    for (let k = 0; k < this.K; k++) {
      const a = off[k], b = off[k + 1];
      if (a === b) continue;
      ctx.beginPath();
      for (let q = a; q < b; q++) {
        const i = order[q];
        const xi = x[i], yi = y[i], ri = r[i];
        if (xi + ri < vx0 || xi - ri > vx1 || yi + ri < vy0 || yi - ri > vy1) continue;
        if (ri < tiny) ctx.rect(xi - ri, yi - ri, 2 * ri, 2 * ri);
        else { ctx.moveTo(xi + ri, yi); ctx.arc(xi, yi, ri, 0, TAU); }
      }
      ctx.fillStyle = this.colors[k];
      ctx.fill();
    }
    ctx.globalAlpha = 1;
  }

  _drawBody(ctx, s) {
    const b = this.entry && this.entry.body;
    if (!b || b.length !== 4) return;
    ctx.strokeStyle = '#222';
    ctx.lineWidth = 3 / s;
    ctx.beginPath();          // the wall: the body's left edge, drawn up to the body's top
    ctx.moveTo(b[0], b[1]);
    ctx.lineTo(b[0], b[3]);
    ctx.stroke();
  }

  _drawForces(ctx, s, vx0, vx1, vy0, vy1) {
    const { i: I, j: J } = this.c;
    const { x, y } = this.p;
    const off = this.coffsets, order = this.corder;
    ctx.lineCap = 'butt';
    for (let b = 0; b < 2 * FORCE_BINS; b++) {
      const a0 = off[b], a1 = off[b + 1];
      if (a0 === a1) continue;
      const wb = b % FORCE_BINS;
      ctx.beginPath();
      for (let q = a0; q < a1; q++) {
        const k = order[q];
        const p = I[k], o = J[k];
        const xa = x[p], ya = y[p], xb = x[o], yb = y[o];
        if ((xa < vx0 && xb < vx0) || (xa > vx1 && xb > vx1) || (ya < vy0 && yb < vy0) || (ya > vy1 && yb > vy1)) continue;
        ctx.moveTo(xa, ya);
        ctx.lineTo(xb, yb);
      }
      ctx.strokeStyle = b >= FORCE_BINS ? '#d62728' : '#2ca02c';
      ctx.lineWidth = (0.4 + (3.6 * (wb + 0.5)) / FORCE_BINS) / s;
      ctx.stroke();
    }
  }

  _drawArrows(ctx, s, vx0, vx1, vy0, vy1) {
    const { n, x, y } = this.p;
    const ux = this.ux, uy = this.uy, f = this.arrowScale;
    // thin out evenly when many grains are on screen
    const [bx0, by0, bx1, by1] = this.bounds;
    const vis = Math.max(0, Math.min(vx1, bx1) - Math.max(vx0, bx0)) * Math.max(0, Math.min(vy1, by1) - Math.max(vy0, by0));
    const frac = vis / Math.max(1e-30, (bx1 - bx0) * (by1 - by0));
    const stride = Math.max(1, Math.ceil((n * frac) / MAX_ARROWS));
    const c = Math.cos(0.45), sn = Math.sin(0.45);
    ctx.beginPath();
    for (let k = 0; k < n; k += stride) {
      const xi = x[k], yi = y[k];
      if (xi < vx0 || xi > vx1 || yi < vy0 || yi > vy1) continue;
      const ax = ux[k] * f, ay = uy[k] * f;
      const ex = xi + ax, ey = yi + ay;
      ctx.moveTo(xi, yi);
      ctx.lineTo(ex, ey);
      const hx = -ax * 0.35, hy = -ay * 0.35;
      ctx.moveTo(ex + hx * c - hy * sn, ey + hx * sn + hy * c);
      ctx.lineTo(ex, ey);
      ctx.lineTo(ex + hx * c + hy * sn, ey - hx * sn + hy * c);
    }
    ctx.strokeStyle = '#0b3d91';
    ctx.lineWidth = 1 / s;
    ctx.stroke();
  }

  vortices() {
    const e = this.entry, p = this.p;
    const v = this.vortexList || (e && Array.isArray(e.vortices) && e.vortices) || (p && p.vortices) || null;
    return Array.isArray(v) ? v : [];
  }

  _drawVortices(ctx, s) {
    const list = this.vortices();
    if (!list.length) return;
    for (const v of list) {
      const vx = v.x ?? (v.center && v.center[0]), vy = v.y ?? (v.center && v.center[1]);
      if (!isFinite(vx) || !isFinite(vy)) continue;
      const rad = v.radius || v.r || (v.diameter ? v.diameter / 2 : 4 * this.meanR);
      // clockwise (the paper's positive rotation) magenta, anticlockwise violet (colors.js)
      const cw = typeof v.sense === 'string' ? v.sense === 'clockwise' || v.sense === 'cw' : (v.sense ?? v.sign ?? v.circulation ?? 0) < 0;
      ctx.beginPath();
      ctx.moveTo(vx + rad, vy);
      ctx.arc(vx, vy, rad, 0, TAU);
      ctx.moveTo(vx - rad * 0.3, vy); ctx.lineTo(vx + rad * 0.3, vy);
      ctx.moveTo(vx, vy - rad * 0.3); ctx.lineTo(vx, vy + rad * 0.3);
      ctx.strokeStyle = '#ffffff';
      ctx.lineWidth = 4.5 / s;
      ctx.stroke();
      ctx.strokeStyle = cw ? VORTEX_COLORS.clockwise : VORTEX_COLORS.anticlockwise;
      ctx.lineWidth = 2.5 / s;
      ctx.stroke();
    }
  }

  _drawScaleBar(ctx, dpr, W, H) {
    // a scale bar of a round length, about 80 px long
    const target = 80 / this.scale;
    const p = Math.pow(10, Math.floor(Math.log10(target)));
    const len = [1, 2, 5, 10].map((m) => m * p).reduce((a, b) => (Math.abs(b - target) < Math.abs(a - target) ? b : a));
    const px = len * this.scale;
    const x0 = 12, y0 = H - 14;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = 'rgba(255,255,255,0.8)';
    ctx.fillRect(x0 - 4, y0 - 18, px + 8, 24);
    ctx.strokeStyle = '#222';
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x0, y0); ctx.lineTo(x0 + px, y0);
    ctx.moveTo(x0, y0 - 4); ctx.lineTo(x0, y0 + 4);
    ctx.moveTo(x0 + px, y0 - 4); ctx.lineTo(x0 + px, y0 + 4);
    ctx.stroke();
    ctx.fillStyle = '#222';
    ctx.font = '11px system-ui, sans-serif';
    ctx.textAlign = 'center';
    ctx.fillText(len >= 1 ? `${fmtNum(len)} m` : `${fmtNum(len * 1000)} mm`, x0 + px / 2, y0 - 6);
  }

  // The grain nearest to a canvas point (CSS pixels), or -1.
  pick(mx, my) {
    if (!this.p) return -1;
    const wx = (mx - this.tx) / this.scale, wy = (this.ty - my) / this.scale;
    const { n, x, y, r } = this.p;
    for (let k = 0; k < n; k++) {
      const dx = x[k] - wx, dy = y[k] - wy;
      if (dx * dx + dy * dy <= r[k] * r[k]) return k;
    }
    return -1;
  }
}

// '#rrggbb' or 'rgb(r,g,b)' as a little-endian RGBA word, blended with white at `alpha`.
function packColor(css, alpha) {
  let r = 0, g = 0, b = 0;
  const m = /^#([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i.exec(css);
  if (m) { r = parseInt(m[1], 16); g = parseInt(m[2], 16); b = parseInt(m[3], 16); }
  else { const n = css.match(/[\d.]+/g) || [0, 0, 0]; [r, g, b] = n.map(Number); }
  const mix = (c) => Math.round(255 - (255 - c) * alpha);
  return ((255 << 24) | (mix(b) << 16) | (mix(g) << 8) | mix(r)) >>> 0;
}

function percentile(a, q) {
  if (!a.length) return 0;
  const step = Math.max(1, Math.floor(a.length / 4000));
  const s = [];
  for (let k = 0; k < a.length; k += step) s.push(a[k]);
  s.sort((u, v) => u - v);
  return s[Math.min(s.length - 1, Math.floor(q * s.length))];
}
