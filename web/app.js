// app.js: the demd browser console. One EventSource (/api/v1/events) feeds the whole page;
// when it drops, the page polls /api/v1/jobs until the stream is back.
import { request, getJSON, ApiError, authHeaders, newIdempotencyKey, fmtDuration, fmtNum, parseTime, overallProgress, el, API, setToken, token } from './api.js';
import { JobForm } from './form.js';
import { LineChart } from './chart.js';
import { GrainView } from './grains.js';
import { HeatMap } from './heatmap.js';

// A plain link sends no Authorization header: with a token (demd --token-file) a download is
// fetched with it and saved from memory instead.
async function downloadWithToken(ev, href, name) {
  if (!token() || ev.currentTarget.classList.contains('disabled')) return;
  ev.preventDefault();
  try {
    const res = await fetch(href, { headers: authHeaders() });
    if (!res.ok) throw new ApiError(res.status, null, `download failed: HTTP ${res.status}`);
    const url = URL.createObjectURL(await res.blob());
    const tmp = document.createElement('a');
    tmp.href = url;
    tmp.download = name;
    document.body.appendChild(tmp);
    tmp.click();
    tmp.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
  } catch (e) {
    toast(`Download: ${e.message}`);
  }
}

const $ = (sel) => document.querySelector(sel);
const TERMINAL = new Set(['succeeded', 'failed', 'cancelled']);
const POLL_MS = 2000;
const LIST_MIN_INTERVAL_MS = 200;   // the job list is redrawn at most 5 times a second

// ---- state --------------------------------------------------------------------------------

const jobs = new Map();          // id -> record (the API's job object, kept up to date)
const received = new Map();      // id -> performance.now() of the last record/progress update
const histories = new Map();     // id -> live series from progress events {n, u, K, C}
const frameEntries = new Map();  // id -> Map(frame -> index entry from frame events)
let nextCursor = null;

const stats = { transport: 'connecting', events: 0, progressEvents: 0, polls: 0, listRenders: 0 };
window.demdConsole = { stats, jobs, histories };

function toast(msg, kind = 'error') {
  const t = el('div', { class: `toast ${kind}`, role: kind === 'error' ? 'alert' : 'status', text: msg });
  $('#toasts').append(t);
  setTimeout(() => t.remove(), 6000);
}

function upsert(rec) {
  if (!rec || !rec.id) return null;
  const old = jobs.get(rec.id);
  const merged = old ? { ...old, ...rec } : { ...rec };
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

function progressOf(j) {
  return j.state === 'running' ? Math.max(j.maxProgress || 0, overallProgress(j)) : overallProgress(j);
}

function history(id) {
  let h = histories.get(id);
  if (!h) { h = { n: 0, u: new Float64Array(256), K: new Float64Array(256), C: new Float64Array(256) }; histories.set(id, h); }
  return h;
}

function pushHistory(id, u, K, C) {
  const h = history(id);
  if (h.n && u <= h.u[h.n - 1]) return;        // only forward in u/h (replays, polls)
  if (h.n === h.u.length) {
    for (const k of ['u', 'K', 'C']) { const a = new Float64Array(h.n * 2); a.set(h[k]); h[k] = a; }
  }
  h.u[h.n] = u; h.K[h.n] = K; h.C[h.n] = C; h.n++;
}

// ---- events -------------------------------------------------------------------------------

function onEvent(type, data) {
  stats.events++;
  const id = data.job_id;
  if (!id) return;
  if (type === 'state') {
    const rec = { ...data, id };
    delete rec.job_id;
    upsert(rec);
    if (rec.state === 'queued' && rec.attempts > 1) histories.delete(id);   // a retry starts over
  } else if (type === 'progress') {
    stats.progressEvents++;
    const old = jobs.get(id);
    if (!old) { fetchJob(id); return; }
    const upd = { id, progress: data.progress, phase: data.phase, step: data.step, overall: data.overall,
      eta_s: data.eta_s, particle_steps_per_s: data.particle_steps_per_s, elapsed_s: data.elapsed_s,
      latest: { ...(old.latest || {}), ...(data.K != null ? { K: data.K } : {}), ...(data.contacts != null ? { contacts: data.contacts } : {}) } };
    if (data.u_over_h != null) upd.u_over_h = data.u_over_h;
    if (old.state === 'queued') upd.state = 'running';
    upsert(upd);
    if (data.phase === 'push' && data.u_over_h != null) pushHistory(id, data.u_over_h, data.K, data.contacts);
  } else if (type === 'frame') {
    let m = frameEntries.get(id);
    if (!m) { m = new Map(); frameEntries.set(id, m); }
    m.set(data.frame, data);
  }
  scheduleRender();
  jobView.onEvent(type, id, data);
}

const pendingFetch = new Set();
async function fetchJob(id) {
  if (pendingFetch.has(id)) return;
  pendingFetch.add(id);
  try { upsert(await getJSON(`/jobs/${id}`)); scheduleRender(); } catch { /* gone */ } finally { pendingFetch.delete(id); }
}

class Feed {
  constructor() { this.es = null; this.pollTimer = null; this.retryTimer = null; this.first = true; }

  start() {
    if (token()) { this.startPolling(); return; }   // EventSource cannot send a bearer token
    this.connect();
  }

  connect() {
    clearTimeout(this.retryTimer);
    // The first connection replays what the daemon's event ring still holds (live charts of
    // jobs that were running before the page opened); reconnects send Last-Event-ID.
    const es = new EventSource(`${API}/events${this.first ? '?last_event_id=0' : ''}`);
    this.first = false;
    this.es = es;
    for (const type of ['state', 'progress', 'frame']) {
      es.addEventListener(type, (e) => {
        let d;
        try { d = JSON.parse(e.data); } catch { return; }
        onEvent(type, d);
      });
    }
    es.onopen = () => {
      const wasPolling = this.pollTimer != null;
      this.stopPolling();
      setTransport('sse');
      if (wasPolling) loadJobs();   // whatever happened while we polled
    };
    es.onerror = () => {
      // Still CONNECTING: the browser retries by itself; poll meanwhile. CLOSED: it gave up.
      this.startPolling();
      if (es.readyState === EventSource.CLOSED) {
        es.close();
        this.retryTimer = setTimeout(() => this.connect(), 5000);
      }
    };
  }

  startPolling() {
    if (this.pollTimer != null) return;
    setTransport('polling');
    const tick = async () => {
      stats.polls++;
      try {
        const r = await getJSON('/jobs?limit=100');
        for (const j of r.jobs) {
          upsert(j);
          if (j.state === 'running' && j.phase === 'push' && j.latest && j.latest.K != null) pushHistory(j.id, j.u_over_h, j.latest.K, j.latest.contacts);
        }
        setTransport(this.es && this.es.readyState === EventSource.OPEN ? 'sse' : 'polling');
        scheduleRender();
        jobView.onPoll();
      } catch (e) {
        setTransport('offline');
        if (e instanceof ApiError && e.status === 401) askToken();
      }
    };
    tick();
    this.pollTimer = setInterval(tick, POLL_MS);
  }

  stopPolling() {
    if (this.pollTimer != null) clearInterval(this.pollTimer);
    this.pollTimer = null;
  }
}
const feed = new Feed();

function setTransport(t) {
  stats.transport = t;
  const c = $('#conn');
  c.dataset.state = t;
  c.textContent = t === 'sse' ? 'live' : t === 'polling' ? 'polling (stream lost)' : t === 'offline' ? 'offline' : 'connecting…';
  c.title = t === 'sse' ? 'updates arrive from the server-sent event stream /api/v1/events' : 'the event stream is down: the page polls /api/v1/jobs every 2 s';
}

function askToken() {
  const t = prompt('This demd needs a bearer token (see its --token-file):');
  if (t) { setToken(t.trim()); location.reload(); }
}

// ---- job list -----------------------------------------------------------------------------

const rows = new Map();   // id -> {li, refs}
let renderQueued = false, lastRender = 0;
let filter = '';

function scheduleRender() {
  if (renderQueued) return;
  renderQueued = true;
  const wait = Math.max(0, LIST_MIN_INTERVAL_MS - (performance.now() - lastRender));
  setTimeout(() => requestAnimationFrame(() => { renderQueued = false; lastRender = performance.now(); renderAll(); }), wait);
}

function renderAll() {
  renderList();
  jobView.render();
}

function elapsedOf(j) {
  const now = Date.now() / 1000;
  const st = parseTime(j.started_at), fin = parseTime(j.finished_at);
  if (j.state === 'queued') return null;
  if (!st) return null;
  return (fin || now) - st;
}

function etaOf(j) {
  if (j.state !== 'running' || j.eta_s == null) return null;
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
  const li = el('li', { class: 'job', 'data-id': id },
    el('div', { class: 'job-line' }, refs.link, refs.scene, refs.state),
    refs.bar,
    el('div', { class: 'job-line meta' }, refs.elapsed, refs.eta, refs.k, el('span', { class: 'spacer' }), refs.cancel, refs.retry));
  return { li, refs, last: {} };
}

function setText(node, cache, key, text) {
  if (cache[key] !== text) { cache[key] = text; node.textContent = text; }
}

function renderList() {
  stats.listRenders++;
  const list = $('#job-list');
  const sorted = [...jobs.values()].filter((j) => !filter || j.state === filter)
    .sort((a, b) => (b.created_at || '').localeCompare(a.created_at || '') || b.id.localeCompare(a.id));
  const selected = route.name === 'job' ? route.id : null;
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
    setText(refs.state, last, 'state', j.state);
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
    r.li.title = j.error ? `error: ${j.error}` : '';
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
  $('#job-count').textContent = `${jobs.size}`;
}

async function loadJobs(more = false) {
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

async function cancelJob(id) {
  try {
    const r = await request('DELETE', `/jobs/${id}`);
    upsert(r.data);
    if (r.status === 202) toast(`Job ${id.slice(0, 8)} is being cancelled`, 'info');
  } catch (e) { toast(`Cancel: ${e.message}`); }
  scheduleRender();
}

async function retryJob(id) {
  try {
    const r = await request('POST', `/jobs/${id}/retry`);
    histories.delete(id);
    frameEntries.delete(id);
    upsert(r.data);
  } catch (e) { toast(`Retry: ${e.message}`); }
  scheduleRender();
}

// ---- job view -----------------------------------------------------------------------------

class FrameLoader {
  constructor() {
    this.worker = new Worker(new URL('./frame-worker.js', import.meta.url));
    this.seq = 0;
    this.waiting = new Map();
    this.worker.onmessage = (e) => {
      const w = this.waiting.get(e.data.req);
      if (!w) return;
      this.waiting.delete(e.data.req);
      e.data.ok ? w.resolve(e.data) : w.reject(Object.assign(new Error(e.data.error), { status: e.data.status }));
    };
  }
  load(jobId, kind, frame) {
    const req = ++this.seq;
    const url = new URL(`${API}/jobs/${jobId}/fields/${kind}?frame=${frame}`, location.href).href;
    return new Promise((resolve, reject) => {
      this.waiting.set(req, { resolve, reject });
      this.worker.postMessage({ req, url, kind, headers: authHeaders() });
    });
  }
}

class JobView {
  constructor() {
    this.id = null;
    this.loader = new FrameLoader();
    this.chartK = new LineChart($('#chart-k'), { xLabel: 'u/h (–)', yLabel: 'K (–)', color: '#c0392b', message: 'K appears once the wall moves' });
    this.chartC = new LineChart($('#chart-c'), { xLabel: 'u/h (–)', yLabel: 'contacts (–)', color: '#1f5fbf' });
    this.chartX = new LineChart($('#chart-x'), { xLabel: 'u/h (–)', yLabel: '', color: '#2c7a3f' });
    this.grains = new GrainView($('#grain-canvas'), $('#grain-legend'));
    this.heatW = new HeatMap($('#heat-rotation'), { palette: 'diverging', symmetric: true, label: 'ωᶜ (deg)' });
    this.heatE = new HeatMap($('#heat-void'), { palette: 'viridis', label: 'void ratio e (–)' });
    this.series = null;          // series.json of a finished job
    this.latestFrame = -1;       // highest frame number known
    this.shownFrame = -1;
    this.loadingSeq = 0;
    this.follow = true;
    this.chartTimer = 0;
    this._bind();
  }

  _bind() {
    $('#series-select').addEventListener('change', () => this.drawCharts());
    $('#color-mode').addEventListener('change', (e) => this.grains.setMode(e.target.value));
    for (const name of ['forces', 'arrows', 'vortices']) {
      const cb = $(`#ov-${name}`);
      cb.addEventListener('change', () => { this.grains.overlays[name] = cb.checked; this.grains.setMode(this.grains.mode); });
      this.grains.overlays[name] = cb.checked;
    }
    $('#grain-fit').addEventListener('click', () => this.grains.fit());
    const slider = $('#frame-slider');
    let t = 0;
    slider.addEventListener('input', () => {
      this.follow = Number(slider.value) >= this.latestFrame;
      $('#frame-follow').checked = this.follow;
      this.updateFrameLabel(Number(slider.value));
      clearTimeout(t);
      t = setTimeout(() => this.loadFrame(Number(slider.value)), 120);
    });
    $('#frame-prev').addEventListener('click', () => this.step(-1));
    $('#frame-next').addEventListener('click', () => this.step(1));
    $('#frame-follow').addEventListener('change', (e) => { this.follow = e.target.checked; if (this.follow) this.loadFrame('latest'); });
    $('#view-cancel').addEventListener('click', () => cancelJob(this.id));
    $('#view-retry').addEventListener('click', () => retryJob(this.id));
    $('#grain-canvas').addEventListener('pointermove', (e) => this.hover(e));
  }

  step(d) {
    const s = $('#frame-slider');
    const v = Math.max(0, Math.min(this.latestFrame, Number(s.value) + d));
    s.value = String(v);
    this.follow = v >= this.latestFrame;
    $('#frame-follow').checked = this.follow;
    this.loadFrame(v);
  }

  open(id) {
    if (this.id === id) { this.render(); return; }
    this.id = id;
    this.series = null;
    this.latestFrame = -1;
    this.shownFrame = -1;
    this.follow = true;
    $('#frame-follow').checked = true;
    this.grains.p = null; this.grains.fitted = false; this.grains.message = 'loading…'; this.grains.request();
    this.heatW.setGrid(null, 'loading…');
    this.heatE.setGrid(null, 'loading…');
    $('#series-select').replaceChildren(el('option', { value: '', text: 'other series…' }));
    $('#view-summary').replaceChildren();
    $('#grain-info').textContent = '';
    $('#grain-hover').textContent = '';
    if (!jobs.has(id)) fetchJob(id).then(() => this.afterOpen(id));
    else this.afterOpen(id);
    this.render();
  }

  afterOpen(id) {
    if (this.id !== id) return;
    const j = jobs.get(id);
    if (!j) { $('#view-title').textContent = `No job ${id}`; return; }
    if (TERMINAL.has(j.state)) this.loadSeries();
    this.loadFrame('latest');
    this.drawCharts();
  }

  close() { this.id = null; }

  onEvent(type, id, data) {
    if (id !== this.id) return;
    if (type === 'progress') this.scheduleCharts();
    else if (type === 'frame') {
      this.setLatestFrame(data.frame);
      if (this.follow) this.loadFrame(data.frame);
    } else if (type === 'state' && data.state === 'queued' && (data.attempts || 1) > 1) {
      this.id = null;          // retried: the old attempt's outputs are gone, start the view afresh
      this.open(id);
    } else if (type === 'state' && TERMINAL.has(data.state)) {
      this.loadSeries();
      this.loadFrame('latest');
    }
  }

  onPoll() {
    if (!this.id) return;
    const j = jobs.get(this.id);
    this.scheduleCharts();
    if (j && j.state === 'running' && this.follow) this.loadFrame('latest', true);
    if (j && TERMINAL.has(j.state) && !this.series && !this.seriesMissing) this.loadSeries();
  }

  scheduleCharts() {
    if (this.chartTimer) return;
    this.chartTimer = setTimeout(() => { this.chartTimer = 0; this.drawCharts(); }, 500);
  }

  async loadSeries() {
    const id = this.id;
    try {
      const s = await getJSON(`/jobs/${id}/series`);
      if (id !== this.id) return;
      this.series = s;
      this.seriesMissing = false;
      const sel = $('#series-select');
      const prevSel = sel.value;
      sel.replaceChildren();
      const xcol = this.xColumn();
      (s.columns || []).forEach((c, k) => {
        if (c === xcol) return;
        const unit = s.units && s.units[k] && s.units[k] !== '-' ? ` (${s.units[k]})` : '';
        sel.append(el('option', { value: c, text: `${c}${unit}` }));
      });
      sel.value = prevSel && s.columns.includes(prevSel) ? prevSel : (s.columns.includes('wall_force_x') ? 'wall_force_x' : sel.options[0]?.value || '');
      this.drawCharts();
    } catch (e) {
      if (id === this.id) this.seriesMissing = true;
    }
  }

  xColumn() {
    const j = jobs.get(this.id);
    return j && j.scene === 'box_settle' ? 'time' : 'u_over_h';
  }

  drawCharts() {
    const id = this.id;
    if (!id) return;
    const xcol = this.xColumn();
    const xl = xcol === 'time' ? 'time (s)' : 'u/h (–)';
    const s = this.series;
    if (s && s.rows && s.rows.length) {
      const col = (name) => {
        const k = s.columns.indexOf(name);
        if (k < 0) return null;
        const a = new Float64Array(s.rows.length);
        for (let r = 0; r < s.rows.length; r++) a[r] = s.rows[r][k];
        return a;
      };
      const x = col(xcol);
      const K = col('K'), C = col('contacts');
      this.chartK.setData(x, K || [], K ? x.length : 0, { xLabel: xl, message: 'no K in this scene' });
      this.chartC.setData(x, C || [], C ? x.length : 0, { xLabel: xl });
      const name = $('#series-select').value;
      const Y = name ? col(name) : null;
      const k = s.columns.indexOf(name);
      const unit = k >= 0 && s.units && s.units[k] && s.units[k] !== '-' ? ` (${s.units[k]})` : '';
      this.chartX.setData(x, Y || [], Y ? x.length : 0, { xLabel: xl, yLabel: name ? name + unit : '', message: 'pick a series' });
      $('#series-note').textContent = `${s.rows.length} samples`;
    } else {
      const h = histories.get(id);
      const n = h ? h.n : 0;
      this.chartK.setData(h ? h.u : [], h ? h.K : [], n, { xLabel: xl, message: 'K appears once the wall moves' });
      this.chartC.setData(h ? h.u : [], h ? h.C : [], n, { xLabel: xl, message: 'contacts appear once the wall moves' });
      this.chartX.setData([], [], 0, { xLabel: xl, yLabel: '', message: 'other series once the job has ended' });
      $('#series-note').textContent = n ? `live: ${n} progress samples` : '';
    }
  }

  setLatestFrame(f) {
    if (!(f > this.latestFrame)) return;
    this.latestFrame = f;
    const s = $('#frame-slider');
    s.max = String(f);
    s.disabled = false;
    if (this.follow) s.value = String(f);
    this.updateFrameLabel(Number(s.value));
  }

  updateFrameLabel(f) {
    const m = frameEntries.get(this.id);
    const e = m && m.get(f);
    const uh = e && e.u_over_h != null ? ` · u/h = ${fmtNum(e.u_over_h)}` : '';
    $('#frame-label').textContent = this.latestFrame < 0 ? 'no frames yet' : `frame ${f} of 0–${this.latestFrame}${uh}`;
  }

  // frame: a number or 'latest'. Loads particles first (its X-Demd-Frame header tells which
  // frame 'latest' is), then contacts and the grids of that same frame.
  async loadFrame(frame, quiet = false) {
    const id = this.id;
    if (!id) return;
    if (frame !== 'latest' && frame === this.shownFrame) return;
    if (this.loading && quiet) return;
    const seq = ++this.loadingSeq;
    this.loading = true;
    try {
      const p = await this.loader.load(id, 'particles', frame);
      if (seq !== this.loadingSeq || id !== this.id) return;
      const n = p.frame;
      if (frame === 'latest' && n === this.shownFrame) return;
      this.setLatestFrame(n);
      const opt = (kind) => this.loader.load(id, kind, n).then((r) => r.data, () => null);
      const known = frameEntries.get(id)?.get(n);
      const hasVort = !known || !Array.isArray(known.fields) || known.fields.includes('vortices');
      const [c, w, e, v] = await Promise.all([opt('contacts'), opt('rotation'), opt('void_ratio'),
        hasVort ? opt('vortices') : Promise.resolve(null)]);
      if (seq !== this.loadingSeq || id !== this.id) return;
      this.shownFrame = n;
      const s = $('#frame-slider');
      if (Number(s.value) !== n && (this.follow || frame !== 'latest')) s.value = String(n);
      this.updateFrameLabel(n);
      const entry = frameEntries.get(id)?.get(n) || null;
      this.grains.setData({ particles: p.data, contacts: c, grid: e, entry, vortices: v });
      this.heatW.setGrid(w, 'no rotation grid in this frame');
      this.heatE.setGrid(e, 'no void-ratio grid in this frame');
      const nv = this.grains.vortices().length;
      $('#grain-info').textContent = `${p.data.n.toLocaleString()} grains · ${c ? c.m.toLocaleString() : 0} contacts${nv ? ` · ${nv} vortices` : ''}`;
    } catch (err) {
      if (seq !== this.loadingSeq || id !== this.id) return;
      if (err.status === 404) {
        if (this.shownFrame < 0) {
          this.grains.message = 'no frames yet';
          this.grains.request();
          this.heatW.setGrid(null, 'no frames yet');
          this.heatE.setGrid(null, 'no frames yet');
          this.updateFrameLabel(0);
        }
      } else toast(`Frame: ${err.message}`);
    } finally {
      if (seq === this.loadingSeq) this.loading = false;
    }
  }

  hover(e) {
    if (this.hoverQueued) return;
    this.hoverQueued = true;
    requestAnimationFrame(() => {
      this.hoverQueued = false;
      const r = e.target.getBoundingClientRect();
      const k = this.grains.pick(e.clientX - r.left, e.clientY - r.top);
      const p = this.grains.p;
      $('#grain-hover').textContent = k < 0 || !p ? '' :
        `grain ${p.id[k]}: r ${fmtNum(p.r[k] * 1000)} mm · ω ${fmtNum(p.omega[k])}° · |v| ${fmtNum(Math.hypot(p.vx[k], p.vy[k]))} m/s`;
    });
  }

  render() {
    const id = this.id;
    if (!id) return;
    const j = jobs.get(id);
    if (!j) return;
    $('#view-title').textContent = `Job ${id}`;
    $('#job-view').dataset.state = j.state;
    const st = $('#view-state');
    st.textContent = j.state;
    st.className = `state state-${j.state}`;
    const pct = Math.round(progressOf(j) * 1000) / 10;
    $('#view-fill').style.width = `${pct}%`;
    $('#view-bar').setAttribute('aria-valuenow', String(pct));
    $('#view-pct').textContent = `${pct.toFixed(pct >= 100 ? 0 : 1)}%`;
    $('#view-cancel').hidden = !(j.state === 'queued' || j.state === 'running');
    $('#view-retry').hidden = !(j.state === 'failed' || j.state === 'cancelled');
    const done = j.state === 'succeeded';
    for (const [sel, q, name] of [['#dl-h5', '', 'result.h5'], ['#dl-xdmf', '?format=xdmf', 'result.xdmf']]) {
      const a = $(sel);
      a.href = `${API}/jobs/${id}/result${q}`;
      // saved under the names the XDMF refers to, so ParaView opens the pair as downloaded
      a.download = name;
      a.onclick = (ev) => downloadWithToken(ev, a.href, name);
      a.classList.toggle('disabled', !done);
      a.setAttribute('aria-disabled', String(!done));
      a.tabIndex = done ? 0 : -1;
    }
    const eta = etaOf(j);
    const meta = [
      ['scene', j.scene], ['phase', j.phase || '–'], ['step', j.step != null ? j.step.toLocaleString() : '–'],
      ['u/h', fmtNum(j.u_over_h)], ['K', fmtNum(j.latest && j.latest.K)], ['contacts', j.latest && j.latest.contacts != null ? String(j.latest.contacts) : '–'],
      ['elapsed', fmtDuration(elapsedOf(j))], ['ETA', eta == null ? '–' : fmtDuration(eta)],
      ['particle-steps/s', fmtNum(j.particle_steps_per_s)], ['attempts', String(j.attempts ?? '–')],
      ['created', j.created_at || '–'], ['finished', j.finished_at || '–'],
    ];
    const dl = $('#view-meta');
    if (dl.childElementCount !== meta.length) {
      dl.replaceChildren(...meta.map(([k]) => el('div', {}, el('dt', { text: k }), el('dd'))));
    }
    meta.forEach(([, v], k) => { const dd = dl.children[k].lastChild; if (dd.textContent !== v) dd.textContent = v; });
    const err = $('#view-error');
    err.hidden = !j.error;
    err.textContent = j.error ? `Error: ${j.error}` : '';
    if (j.summary && !$('#view-summary').childElementCount) {
      $('#view-summary').append(el('pre', { text: JSON.stringify(j.summary, null, 2) }));
    }
  }
}

// ---- routing ------------------------------------------------------------------------------

let route = { name: 'list' };
let jobView;
let form;

function parseRoute() {
  const h = location.hash.replace(/^#\/?/, '');
  const m = /^job\/([A-Za-z0-9_-]+)/.exec(h);
  if (m) return { name: 'job', id: m[1] };
  if (h.startsWith('submit')) return { name: 'submit' };
  return { name: 'list' };
}

function applyRoute() {
  route = parseRoute();
  document.body.dataset.route = route.name;
  $('#submit-view').hidden = route.name === 'job';
  $('#job-view').hidden = route.name !== 'job';
  for (const a of document.querySelectorAll('nav a')) a.classList.toggle('active', a.getAttribute('href') === `#/${route.name === 'list' ? '' : route.name}`);
  if (route.name === 'job') jobView.open(route.id);
  else jobView.close();
  scheduleRender();
}

// ---- start --------------------------------------------------------------------------------

async function loadScenes() {
  try {
    form.setCatalog(await getJSON('/scenes'));
  } catch (e) {
    $('#form-root').textContent = `Cannot load the scene templates: ${e.message}`;
  }
}

async function submitJob(job) {
  const r = await request('POST', '/jobs', job, { 'Idempotency-Key': newIdempotencyKey() });
  const rec = upsert(r.data);
  toast(`Submitted job ${rec.id.slice(0, 8)}`, 'info');
  scheduleRender();
  location.hash = `#/job/${rec.id}`;
}

function init() {
  jobView = new JobView();
  window.demdConsole.view = jobView;
  form = new JobForm($('#form-root'), { onSubmit: submitJob });
  $('#more').addEventListener('click', () => loadJobs(true));
  $('#state-filter').addEventListener('change', (e) => { filter = e.target.value; scheduleRender(); });
  window.addEventListener('hashchange', applyRoute);
  applyRoute();
  loadScenes();
  loadJobs().then(() => feed.start());
  // elapsed and ETA tick once a second
  setInterval(() => { for (const j of jobs.values()) if (j.state === 'running' || j.state === 'queued') { scheduleRender(); break; } }, 1000);
}

init();
