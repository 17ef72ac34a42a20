// store.js: what the console knows of the jobs (records, live histories, frame entries), kept
// up to date by the feed and the API calls, and the throttled redraw that follows a change.
import { getJSON, overallProgress } from './api.js';

export const TERMINAL = new Set(['succeeded', 'failed', 'cancelled']);
const LIST_MIN_INTERVAL_MS = 200;   // the page is redrawn at most 5 times a second

export const jobs = new Map();          // id -> record (the API's job object, kept up to date)
export const received = new Map();      // id -> performance.now() of the last record/progress update
export const histories = new Map();     // id -> live series from progress events {n, u, K, C}
export const frameEntries = new Map();  // id -> Map(frame -> index entry from frame events)

export const stats = { transport: 'connecting', offlineSince: 0, events: 0, progressEvents: 0, polls: 0, listRenders: 0 };
window.demdConsole = { stats, jobs, histories };  // for the browser tests (upsert is added below)

// How far a record has come: its attempt, then its state within the attempt (a job goes queued
// -> running -> an end within one attempt; a retry or a restart starts the next attempt).
const STATE_RANK = { queued: 0, running: 1, succeeded: 2, failed: 2, cancelled: 2 };
function isOlder(rec, old) {
  if (!old || rec.state == null) return false;
  const ra = rec.attempts ?? old.attempts ?? 1, oa = old.attempts ?? 1;
  if (ra !== oa) return ra < oa;
  return (STATE_RANK[rec.state] ?? 0) < (STATE_RANK[old.state] ?? 0);
}

export function upsert(rec) {
  if (!rec || !rec.id) return null;
  const old = jobs.get(rec.id);
  // a copy older than what is known (a submit response that arrives after the job's `running`
  // event) never overwrites the newer state, nor its start time
  // (what the older copy knows that the record lacks, e.g. the job's parameters, is kept)
  if (isOlder(rec, old)) {
    for (const [k, v] of Object.entries(rec)) if (!(k in old)) old[k] = v;
    return old;
  }
  const merged = old ? { ...old, ...rec } : { ...rec };
  if (old && old.started_at && !rec.started_at && (rec.attempts ?? old.attempts) === old.attempts &&
      merged.state !== 'queued') merged.started_at = old.started_at;
  // `overall` comes only with progress events: a record without it has a newer `progress`
  if (!('overall' in rec) && 'progress' in rec) delete merged.overall;
  // A running job's bar never moves backwards (settling may restart, e.g. after trimming
  // grains above the wall height); a new attempt or another state starts afresh.
  const same = old && old.state === 'running' && merged.state === 'running' && old.attempts === merged.attempts;
  merged.maxProgress = Math.max(same ? old.maxProgress || 0 : 0, overallProgress(merged));
  jobs.set(rec.id, merged);
  received.set(rec.id, performance.now());
  return merged;
}

export function progressOf(j) {
  return j.state === 'running' ? Math.max(j.maxProgress || 0, overallProgress(j)) : overallProgress(j);
}

export function history(id) {
  let h = histories.get(id);
  if (!h) { h = { n: 0, u: new Float64Array(256), K: new Float64Array(256), C: new Float64Array(256) }; histories.set(id, h); }
  return h;
}

export function pushHistory(id, u, K, C) {
  const h = history(id);
  if (h.n && u <= h.u[h.n - 1]) return;        // only forward in u/h (replays, polls)
  if (h.n === h.u.length) {
    for (const k of ['u', 'K', 'C']) { const a = new Float64Array(h.n * 2); a.set(h[k]); h[k] = a; }
  }
  h.u[h.n] = u; h.K[h.n] = K; h.C[h.n] = C; h.n++;
}


// The page's redraw (app.js sets it), run at most every LIST_MIN_INTERVAL_MS after a change.
let renderer = () => {};
export function setRenderer(fn) { renderer = fn; }

let renderQueued = false, lastRender = 0;
export function scheduleRender() {
  if (renderQueued) return;
  renderQueued = true;
  const wait = Math.max(0, LIST_MIN_INTERVAL_MS - (performance.now() - lastRender));
  setTimeout(() => requestAnimationFrame(() => { renderQueued = false; lastRender = performance.now(); renderer(); }), wait);
}

const pendingFetch = new Set();
export const missing = new Set();       // ids the daemon answered 404 for
// Fetches one job's record; resolves to false when the daemon has no such job (404).
export async function fetchJob(id) {
  if (pendingFetch.has(id)) return true;
  pendingFetch.add(id);
  try {
    upsert(await getJSON(`/jobs/${id}`));
    missing.delete(id);
    scheduleRender();
    return true;
  } catch (e) {
    if (e.status === 404) { missing.add(id); return false; }
    return true;  // another failure (the daemon down): the job may well exist
  } finally { pendingFetch.delete(id); }
}
window.demdConsole.upsert = upsert;
window.demdConsole.scheduleRender = scheduleRender;

// ---- the scenes' defaults (GET /api/v1/scenes) and what a job changes of them ---------------
let catalog = null;
export function setCatalog(c) { catalog = c; diffCache.clear(); }
export function sceneOf(name) { return catalog && (catalog.scenes || []).find((s) => s.name === name) || null; }

// Members of a job that are not parameters of the run (who it is, not what it runs with).
const NOT_PARAMS = new Set(['/name', '/tags', '/version', '/scene']);
// The parameters the list names first, in this order, when a job changes them.
const FIRST = ['/params/d50', '/params/count', '/params/seed', '/params/wall_velocity', '/params/preset',
  '/numerics/preset', '/priority'];

// [pointer, value] of every leaf of a job (arrays as one value).
export function leaves(obj, prefix = '', out = []) {
  for (const [k, v] of Object.entries(obj || {})) {
    const p = `${prefix}/${k}`;
    if (v && typeof v === 'object' && !Array.isArray(v)) leaves(v, p, out);
    else out.push([p, v]);
  }
  return out;
}

export function valueAt(obj, pointer) {
  let v = obj;
  for (const part of pointer.split('/').slice(1)) v = v == null ? undefined : v[part];
  return v;
}

const same = (a, b) => (Array.isArray(a) || Array.isArray(b) ? JSON.stringify(a) === JSON.stringify(b) : a === b);

// The parameters of a job's normalised job that differ from its scene's defaults, as
// [{pointer, value, default}], the list's first ones first; null before the catalog is known.
const diffCache = new Map();   // id -> {job, diff}
export function paramDiff(j) {
  const job = j && j.job;
  const scene = job && sceneOf(job.scene);
  if (!scene) return null;
  const hit = diffCache.get(j.id);
  if (hit && hit.job === job) return hit.diff;
  const out = [];
  for (const [p, v] of leaves(job)) {
    if (NOT_PARAMS.has(p)) continue;
    const d = p === '/priority' ? 0 : valueAt(scene.defaults, p);
    if (!same(v, d)) out.push({ pointer: p, value: v, default: d });
  }
  // the first ones, then the scene's parameters, the numerics, the output
  const groups = ['/params/', '/numerics/', '/output/'];
  const rank = (p) => { const k = FIRST.indexOf(p); if (k >= 0) return k; const g = groups.findIndex((x) => p.startsWith(x)); return FIRST.length + (g < 0 ? groups.length : g); };
  out.sort((a, b) => rank(a.pointer) - rank(b.pointer));
  diffCache.set(j.id, { job, diff: out });
  return out;
}

// "d50 0.002" for a diff entry: the field's last name and its value.
export function fmtParam({ pointer, value }) {
  const v = Array.isArray(value) ? `[${value.join(', ')}]` : String(value);
  return `${pointer.split('/').pop()} ${v}`;
}
