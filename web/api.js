// api.js: thin wrappers over demd's /api/v1 (see server/http_api.cc).
export const API = '/api/v1';

// A bearer token, only needed when demd runs with --token-file (kept in sessionStorage).
export function token() {
  try { return sessionStorage.getItem('demd-token') || ''; } catch { return ''; }
}
export function setToken(t) {
  try { t ? sessionStorage.setItem('demd-token', t) : sessionStorage.removeItem('demd-token'); } catch { /* private mode */ }
}
export function authHeaders(extra = {}) {
  const t = token();
  return t ? { ...extra, Authorization: `Bearer ${t}` } : extra;
}

// An error carrying the problem+json body, when the server sent one.
export class ApiError extends Error {
  constructor(status, problem, fallback) {
    super((problem && (problem.detail || problem.title)) || fallback || `HTTP ${status}`);
    this.status = status;
    this.problem = problem || null;
  }
}

export async function request(method, path, body, headers = {}) {
  const init = { method, headers: authHeaders(headers) };
  if (body !== undefined) {
    init.body = JSON.stringify(body);
    init.headers['Content-Type'] = 'application/json';
  }
  let res;
  try {
    res = await fetch(API + path, init);
  } catch (e) {
    throw new ApiError(0, null, `cannot reach demd (${e.message})`);
  }
  const text = await res.text();
  let data = null;
  if (text) {
    try { data = JSON.parse(text); } catch { data = null; }
  }
  if (!res.ok) throw new ApiError(res.status, data, text.slice(0, 200));
  return { status: res.status, data, headers: res.headers };
}

export const getJSON = (path) => request('GET', path).then((r) => r.data);

export function newIdempotencyKey() {
  if (globalThis.crypto && crypto.randomUUID) return crypto.randomUUID();
  return `k-${Date.now().toString(36)}-${Math.random().toString(36).slice(2)}`;
}

// ---- formatting ---------------------------------------------------------------------------

export function fmtDuration(s) {
  if (s == null || !isFinite(s) || s < 0) return '–';
  s = Math.round(s);
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = s % 60;
  const pad = (n) => String(n).padStart(2, '0');
  return h > 0 ? `${h}:${pad(m)}:${pad(sec)}` : `${m}:${pad(sec)}`;
}

export function fmtNum(v, digits = 3) {
  if (v == null || typeof v !== 'number' || !isFinite(v)) return '–';
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toString();
}

// An ISO 8601 UTC time as the reader's local date and time ("25 Dec 2026, 14:03:07"); '–'
// when there is none (the UTC form goes in a title beside it).
export function fmtTime(iso) {
  const t = iso ? Date.parse(iso) : NaN;
  if (!isFinite(t)) return '–';
  return new Date(t).toLocaleString(undefined, { day: 'numeric', month: 'short', year: 'numeric', hour: '2-digit', minute: '2-digit', second: '2-digit' });
}

export function parseTime(iso) {
  if (!iso) return 0;
  const t = Date.parse(iso);
  return isFinite(t) ? t / 1000 : 0;
}

// The overall fraction done, from a job record or a progress event: settling is the first 20%
// of an earth-pressure job (the same weighting as the runner's ETA).
export function overallProgress(job) {
  if (!job) return 0;
  if (job.state === 'succeeded') return 1;
  if (typeof job.overall === 'number') return clamp01(job.overall);
  const p = clamp01(job.progress || 0);
  if (job.scene === 'earth_pressure' || job.phase === 'settle' || job.phase === 'push') {
    if (job.phase === 'settle') return 0.2 * p;
    if (job.phase === 'push') return 0.2 + 0.8 * p;
  }
  return p;
}

function clamp01(x) { return x < 0 ? 0 : x > 1 ? 1 : x; }

export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v == null || v === false) continue;
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (k === 'dataset') Object.assign(e.dataset, v);
    else e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children) if (c != null) e.append(c);
  return e;
}
