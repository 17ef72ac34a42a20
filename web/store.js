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
  if (isOlder(rec, old)) return old;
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
