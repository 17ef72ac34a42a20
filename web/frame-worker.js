// frame-worker.js: fetches and parses a frame's JSON files off the main thread (a 62,600-grain
// particles.json is ~10 MB) and hands back typed arrays (transferred, not copied).
'use strict';

const F32 = (a) => Float32Array.from(a || []);
const I32 = (a) => Int32Array.from(a || []);

function convert(kind, j) {
  if (kind === 'particles') {
    const out = {
      n: (j.x || []).length,
      id: I32(j.id), x: F32(j.x), y: F32(j.y), r: F32(j.r), vx: F32(j.vx), vy: F32(j.vy),
      omega: F32(j.omega_deg), dx: F32(j.dx), dy: F32(j.dy),
    };
    if (Array.isArray(j.vortices)) out.vortices = j.vortices;
    const t = [out.id, out.x, out.y, out.r, out.vx, out.vy, out.omega, out.dx, out.dy].map((a) => a.buffer);
    return [out, t];
  }
  if (kind === 'contacts') {
    const out = { m: (j.i || []).length, i: I32(j.i), j: I32(j.j), fn: F32(j.fn), mean: Number(j.mean_fn) || 0 };
    return [out, [out.i.buffer, out.j.buffer, out.fn.buffer]];
  }
  if (kind === 'vortices') {
    // [{x, y, diameter, sense: "clockwise"|"anticlockwise", circulation}]
    const list = Array.isArray(j) ? j : Array.isArray(j.vortices) ? j.vortices : [];
    return [list, []];
  }
  // grids: rotation, void_ratio
  const v = Float32Array.from(j.values || [], (x) => (x == null ? NaN : x));
  const counts = Array.isArray(j.counts) ? Int32Array.from(j.counts) : null;
  const out = {
    nx: j.nx | 0, ny: j.ny | 0,
    ox: (j.origin || [0, 0])[0], oy: (j.origin || [0, 0])[1],
    sx: (j.spacing || [1, 1])[0], sy: (j.spacing || [1, 1])[1],
    values: v, counts, units: j.units || '',
  };
  return [out, counts ? [v.buffer, counts.buffer] : [v.buffer]];
}

self.onmessage = async (e) => {
  const { req, url, kind, headers } = e.data;
  try {
    const res = await fetch(url, { headers: headers || {} });
    const frame = res.headers.get('X-Demd-Frame');
    if (!res.ok) {
      let detail = `HTTP ${res.status}`;
      try { const p = await res.json(); detail = p.detail || p.title || detail; } catch { /* not JSON */ }
      self.postMessage({ req, ok: false, status: res.status, error: detail });
      return;
    }
    const j = await res.json();
    const [data, transfer] = convert(kind, j);
    self.postMessage({ req, ok: true, data, frame: frame == null ? null : Number(frame) }, transfer);
  } catch (err) {
    self.postMessage({ req, ok: false, status: 0, error: String(err && err.message || err) });
  }
};
