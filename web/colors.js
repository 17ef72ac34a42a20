// colors.js: the paper's rotation classes and the continuous palettes of the maps.

// Grain rotation classes of the paper (omega in degrees, positive = clockwise).
export const ROTATION_CLASSES = [
  { label: 'ω > 30°', color: '#d62728' },
  { label: '5° < ω ≤ 30°', color: '#4d4d4d' },
  { label: '−5° ≤ ω ≤ 5°', color: '#9a9a9a' },
  { label: '−30° ≤ ω < −5°', color: '#d4d4d4' },
  { label: 'ω < −30°', color: '#1f4fd8' },
];

// Vortex outlines: magenta (clockwise) and violet (anticlockwise). Neither is near the rotation
// classes (red, greys, blue), the force network (red, green), the fluctuation arrows (navy) or
// the maps' viridis ends (dark purple, yellow); each is stroked over a white halo.
export const VORTEX_COLORS = { clockwise: '#e0119d', anticlockwise: '#8e44ff' };

export function rotationClass(w) {
  if (w > 30) return 0;
  if (w > 5) return 1;
  if (w >= -5) return 2;
  if (w >= -30) return 3;
  return 4;
}

const VIRIDIS = [
  [68, 1, 84], [72, 40, 120], [62, 74, 137], [49, 104, 142], [38, 130, 142],
  [31, 158, 137], [53, 183, 121], [109, 205, 89], [180, 222, 44], [253, 231, 37],
];
const RDBU = [
  [5, 48, 97], [33, 102, 172], [67, 147, 195], [146, 197, 222], [209, 229, 240], [247, 247, 247],
  [253, 219, 199], [244, 165, 130], [214, 96, 77], [178, 24, 43], [103, 0, 31],
];

function sample(stops, t, out, o) {
  if (!(t >= 0)) t = 0; else if (t > 1) t = 1;
  const f = t * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(f));
  const u = f - i, a = stops[i], b = stops[i + 1];
  out[o] = a[0] + (b[0] - a[0]) * u;
  out[o + 1] = a[1] + (b[1] - a[1]) * u;
  out[o + 2] = a[2] + (b[2] - a[2]) * u;
}

// A palette as a lookup table of `n` RGB entries and their CSS strings.
export function makePalette(name, n = 256) {
  const stops = name === 'diverging' ? RDBU : VIRIDIS;
  const rgb = new Uint8ClampedArray(n * 3);
  const css = new Array(n);
  const tmp = [0, 0, 0];
  for (let k = 0; k < n; k++) {
    sample(stops, n === 1 ? 0.5 : k / (n - 1), tmp, 0);
    rgb[k * 3] = tmp[0]; rgb[k * 3 + 1] = tmp[1]; rgb[k * 3 + 2] = tmp[2];
    css[k] = `rgb(${Math.round(tmp[0])},${Math.round(tmp[1])},${Math.round(tmp[2])})`;
  }
  return { rgb, css, n };
}

// Full range (min, max) of the finite values (ignores the `skip` predicate's entries).
export function rangeOf(values, symmetric = false, skip = null) {
  let lo = Infinity, hi = -Infinity;
  for (let k = 0; k < values.length; k++) {
    const v = values[k];
    if (!isFinite(v) || (skip && skip(k))) continue;
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  if (!(hi >= lo)) return [0, 1];
  if (symmetric) { const m = Math.max(Math.abs(lo), Math.abs(hi)) || 1; return [-m, m]; }
  if (hi === lo) return [lo - 0.5, hi + 0.5];
  return [lo, hi];
}

// Robust range: the q-th and (1-q)-th quantiles (linear between order statistics) of the finite
// values not skipped, so that a few extreme cells (the free surface's half-empty windows in the
// void-ratio map) do not stretch the scale. Falls back as rangeOf when the values are too few.
export function percentileRange(values, q = 0.02, skip = null) {
  const v = [];
  for (let k = 0; k < values.length; k++) if (isFinite(values[k]) && !(skip && skip(k))) v.push(values[k]);
  if (v.length < 2) return rangeOf(v);
  v.sort((a, b) => a - b);
  const at = (p) => { const f = p * (v.length - 1), i = Math.floor(f), u = f - i; return i + 1 < v.length ? v[i] + (v[i + 1] - v[i]) * u : v[i]; };
  const lo = at(q), hi = at(1 - q);
  return hi > lo ? [lo, hi] : rangeOf(v);
}
