// job_list.js: the job list (one row per job, updated in place), its paging and filter, and the
// cancel and retry actions.
import { request, getJSON, ApiError, fmtDuration, fmtNum, parseTime, el } from './api.js';
import { fmtParam, frameEntries, histories, jobs, paramDiff, progressOf, received, scheduleRender, stats, upsert, valueAt } from './store.js';
import { $, askToken, toast } from './ui.js';

const rows = new Map();   // id -> {li, refs}
// the list's filter: a state, a search over names, tags and ids, and the sort (newest first,
// by name, or by a parameter's pointer, e.g. /params/d50)
const filter = { state: '', q: '', sort: '' };
let nextCursor = null;
export const selection = new Set();   // ids ticked for comparison (compare.js)
let onSelect = () => {};
export function setSelectionHook(fn) { onSelect = fn; }

export function setFilter(f) { Object.assign(filter, f); }
export function currentFilter() { return { ...filter }; }

// Whether a job matches the search text: its id, name or one of its tags contains it (without
// case), as GET /api/v1/jobs?q= does.
export function matchesSearch(j, q) {
  if (!q) return true;
  const t = q.toLowerCase();
  if (j.id.toLowerCase().includes(t)) return true;
  if ((j.name || '').toLowerCase().includes(t)) return true;
  return (j.tags || []).some((g) => g.toLowerCase().includes(t));
}

function compareBy(sort) {
  const newest = (a, b) => (b.created_at || '').localeCompare(a.created_at || '') || b.id.localeCompare(a.id);
  if (!sort) return newest;
  if (sort === 'name') return (a, b) => (a.name || '\uffff').localeCompare(b.name || '\uffff') || newest(a, b);
  // a parameter: jobs ascending in its value (numbers as numbers), those without it last
  return (a, b) => {
    const va = a.job ? valueAt(a.job, sort) : undefined, vb = b.job ? valueAt(b.job, sort) : undefined;
    if (va === vb) return newest(a, b);
    if (va === undefined) return 1;
    if (vb === undefined) return -1;
    if (typeof va === 'number' && typeof vb === 'number') return va - vb;
    return String(va).localeCompare(String(vb));
  };
}

// While the daemon cannot be reached (stats.offlineSince, feed.js) nothing is known of a running
// job: its elapsed time stops where the daemon was last heard of, and it has no ETA. A job
// resumed after a daemon restart counts the time of the attempts it continues
// (elapsed_before_s) as well.
export function elapsedOf(j) {
  const now = (stats.offlineSince || Date.now()) / 1000;
  const st = parseTime(j.started_at), fin = parseTime(j.finished_at);
  if (j.state === 'queued') return null;
  if (!st) return null;
  return (j.elapsed_before_s || 0) + (fin || now) - st;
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
  refs.pick = el('input', { type: 'checkbox', class: 'pick', 'aria-label': `compare job ${id}`, title: 'select to compare',
    onchange: (e) => { if (e.target.checked) selection.add(id); else selection.delete(id); onSelect(); } });
  refs.link = el('a', { class: 'job-id', href: `#/job/${id}`, title: id, text: id.slice(0, 8) });
  refs.name = el('div', { class: 'job-name' });
  refs.tags = el('span', { class: 'job-tags' });
  refs.params = el('div', { class: 'job-params', title: 'parameters that differ from the scene\'s defaults' });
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
    el('div', { class: 'job-line' }, refs.pick, refs.link, refs.scene, refs.state),
    refs.name, refs.tags, refs.params,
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
  const filtered = !!(filter.state || filter.q);
  const sorted = [...jobs.values()].filter((j) => (!filter.state || j.state === filter.state) && matchesSearch(j, filter.q))
    .sort(compareBy(filter.sort));
  let prev = null;
  for (const j of sorted) {
    let r = rows.get(j.id);
    if (!r) { r = makeRow(j.id); rows.set(j.id, r); }
    const { refs, last } = r;
    setText(refs.scene, last, 'scene', j.scene || '');
    setText(refs.name, last, 'name', j.name || '');
    refs.name.hidden = !j.name;
    const tags = (j.tags || []).join(' ');
    if (last.tags !== tags) {
      last.tags = tags;
      refs.tags.replaceChildren(...(j.tags || []).map((t) => el('button', { type: 'button', class: 'tag', text: t, title: `show the jobs tagged ${t}`,
        onclick: () => { const s = $('#job-search'); s.value = t; s.dispatchEvent(new Event('input')); } })));
      refs.tags.hidden = !tags;
    }
    const diff = paramDiff(j);
    setText(refs.params, last, 'params', diff ? diff.map(fmtParam).join(' · ') || 'defaults' : '');
    if (refs.pick.checked !== selection.has(j.id)) refs.pick.checked = selection.has(j.id);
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
  $('#job-count').textContent = filtered ? `${sorted.length} of ${jobs.size}` : `${jobs.size}`;
  updateSortChoices();
}

// The sort's choices: newest, name, and every parameter some job of the list changes.
let sortKeys = '';
function updateSortChoices() {
  const ptrs = new Set();
  for (const j of jobs.values()) for (const d of paramDiff(j) || []) ptrs.add(d.pointer);
  if (filter.sort && filter.sort !== 'name') ptrs.add(filter.sort);
  const keys = [...ptrs].join(' ');
  if (keys === sortKeys) return;
  sortKeys = keys;
  const sel = $('#job-sort');
  sel.replaceChildren(el('option', { value: '', text: 'newest' }), el('option', { value: 'name', text: 'name' }),
    ...[...ptrs].map((p) => el('option', { value: p, text: p.split('/').pop(), title: p })));
  sel.value = filter.sort;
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
