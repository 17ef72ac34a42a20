// job_list.js: the job list (one row per job, updated in place), its paging and filter, and the
// cancel and retry actions.
import { request, getJSON, ApiError, fmtDuration, fmtNum, parseTime, el } from './api.js';
import { frameEntries, histories, jobs, progressOf, received, scheduleRender, stats, upsert } from './store.js';
import { $, askToken, toast } from './ui.js';

const rows = new Map();   // id -> {li, refs}
let filter = '';
let nextCursor = null;

export function setFilter(state) { filter = state; }
export function currentFilter() { return filter; }

// While the daemon cannot be reached (stats.offlineSince, feed.js) nothing is known of a running
// job: its elapsed time stops where the daemon was last heard of, and it has no ETA.
export function elapsedOf(j) {
  const now = (stats.offlineSince || Date.now()) / 1000;
  const st = parseTime(j.started_at), fin = parseTime(j.finished_at);
  if (j.state === 'queued') return null;
  if (!st) return null;
  return (fin || now) - st;
}

export function etaOf(j) {
  if (j.state !== 'running' || j.eta_s == null || j.eta_s < 0) return null;  // < 0: not known yet
  if (stats.offlineSince) return null;
  const since = (performance.now() - (received.get(j.id) || performance.now())) / 1000;
  return Math.max(0, j.eta_s - since);
}

function actionButtons(j, refs) {
  refs.cancel.hidden = !(j.state === 'queued' || j.state === 'running');
  refs.retry.hidden = !(j.state === 'failed' || j.state === 'cancelled');
}

function makeRow(id) {
  const refs = {};
  refs.link = el('a', { class: 'job-id', href: `#/job/${id}`, title: id, text: id.slice(0, 8) });
  refs.scene = el('span', { class: 'job-scene' });
  refs.state = el('span', { class: 'state' });
  refs.fill = el('div', { class: 'fill' });
  refs.pct = el('span', { class: 'pct' });
  refs.bar = el('div', { class: 'bar', role: 'progressbar', 'aria-valuemin': '0', 'aria-valuemax': '100', 'aria-label': `progress of job ${id}` }, refs.fill, refs.pct);
  refs.elapsed = el('span', { class: 'elapsed', title: 'elapsed' });
  refs.eta = el('span', { class: 'eta', title: 'estimated time left' });
  refs.k = el('span', { class: 'k', title: 'earth-pressure coefficient K so far' });
  refs.cancel = el('button', { type: 'button', class: 'cancel small', text: 'Cancel', onclick: () => cancelJob(id) });
  refs.retry = el('button', { type: 'button', class: 'retry small', text: 'Retry', onclick: () => retryJob(id) });
  refs.error = el('div', { class: 'job-error' });
  const li = el('li', { class: 'job', 'data-id': id },
    el('div', { class: 'job-line' }, refs.link, refs.scene, refs.state),
    refs.bar,
    el('div', { class: 'job-line meta' }, refs.elapsed, refs.eta, refs.k, el('span', { class: 'spacer' }), refs.cancel, refs.retry),
    refs.error);
  return { li, refs, last: {} };
}

function setText(node, cache, key, text) {
  if (cache[key] !== text) { cache[key] = text; node.textContent = text; }
}

// selected: the id of the job the page shows, or null
export function renderList(selected) {
  stats.listRenders++;
  const list = $('#job-list');
  const sorted = [...jobs.values()].filter((j) => !filter || j.state === filter)
    .sort((a, b) => (b.created_at || '').localeCompare(a.created_at || '') || b.id.localeCompare(a.id));
  let prev = null;
  for (const j of sorted) {
    let r = rows.get(j.id);
    if (!r) { r = makeRow(j.id); rows.set(j.id, r); }
    const { refs, last } = r;
    setText(refs.scene, last, 'scene', j.scene || '');
    if (last.state !== j.state) {
      refs.state.className = `state state-${j.state}`;
      r.li.dataset.state = j.state;
    }
    // a running job of a daemon that cannot be reached: its state is not known now
    setText(refs.state, last, 'state', j.state === 'running' && stats.offlineSince ? 'running?' : j.state);
    refs.state.title = j.state === 'running' && stats.offlineSince ? 'the daemon cannot be reached: last known running' : '';
    const pct = Math.round(progressOf(j) * 1000) / 10;
    if (last.pct !== pct) {
      last.pct = pct;
      refs.fill.style.width = `${pct}%`;
      refs.bar.setAttribute('aria-valuenow', String(pct));
      refs.pct.textContent = `${pct.toFixed(pct >= 100 ? 0 : 1)}%`;
    }
    setText(refs.elapsed, last, 'el', fmtDuration(elapsedOf(j)));
    const eta = etaOf(j);
    setText(refs.eta, last, 'eta', eta == null ? (j.state === 'queued' ? 'waiting' : '') : `ETA ${fmtDuration(eta)}`);
    const K = j.latest && j.latest.K;
    setText(refs.k, last, 'k', K != null ? `K ${fmtNum(K)}` : '');
    if (last.actions !== j.state) { last.actions = j.state; actionButtons(j, refs); }
    r.li.classList.toggle('selected', j.id === selected);
    setText(refs.error, last, 'error', j.error ? `Error: ${j.error}` : '');
    refs.error.hidden = !j.error;
    // keep DOM order without moving nodes that are already in place
    const want = prev ? prev.nextSibling : list.firstChild;
    if (want !== r.li) list.insertBefore(r.li, want);
    prev = r.li;
  }
  // rows filtered out or gone
  const keep = new Set(sorted.map((j) => j.id));
  for (const [id, r] of rows) if (!keep.has(id) && r.li.parentNode) r.li.remove();
  $('#jobs-empty').hidden = sorted.length > 0;
  $('#more').hidden = !nextCursor;
  // the count of the rows shown, and of all jobs when a filter hides some
  $('#job-count').textContent = filter ? `${sorted.length} of ${jobs.size}` : `${jobs.size}`;
}

export async function loadJobs(more = false) {
  try {
    const q = more && nextCursor ? `&cursor=${encodeURIComponent(nextCursor)}` : '';
    const r = await getJSON(`/jobs?limit=100${q}`);
    for (const j of r.jobs) upsert(j);
    if (!more || nextCursor) nextCursor = r.next_cursor;
    scheduleRender();
  } catch (e) {
    if (e instanceof ApiError && e.status === 401) askToken();
    else toast(`Cannot list jobs: ${e.message}`);
  }
}

export async function cancelJob(id) {
  try {
    const r = await request('DELETE', `/jobs/${id}`);
    upsert(r.data);
    if (r.status === 202) toast(`Job ${id.slice(0, 8)} is being cancelled`, 'info');
  } catch (e) { toast(`Cancel: ${e.message}`); }
  scheduleRender();
}

export async function retryJob(id) {
  try {
    const r = await request('POST', `/jobs/${id}/retry`);
    histories.delete(id);
    frameEntries.delete(id);
    upsert(r.data);
  } catch (e) { toast(`Retry: ${e.message}`); }
  scheduleRender();
}
