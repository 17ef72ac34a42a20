// feed.js: the one EventSource (/api/v1/events) that feeds the whole page; while it is down,
// or when a bearer token is needed (EventSource cannot send one), the page polls /api/v1/jobs.
import { ApiError, API, getJSON, token } from './api.js';
import { frameEntries, fetchJob, histories, jobs, pushHistory, scheduleRender, stats, upsert } from './store.js';
import { $, askToken } from './ui.js';

const POLL_MS = 2000;

// An event into the store, then to the view (hooks.onEvent).
function apply(hooks, type, data) {
  stats.events++;
  const id = data.job_id;
  if (!id) return;
  if (type === 'state') {
    const rec = { ...data, id };
    delete rec.job_id;
    const known = jobs.get(id);
    upsert(rec);
    // a job first heard of here (submitted elsewhere): its record (its name, tags, parameters)
    if (!known || !known.job) fetchJob(id);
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
  hooks.onEvent(type, id, data);
}

// hooks: onEvent(type, id, data) after each event, onPoll() after each poll, onReconnect() when
// the stream is back after polling (the list is then loaded again).
export class Feed {
  constructor(hooks) { this.hooks = hooks; this.es = null; this.pollTimer = null; this.retryTimer = null; this.first = true; }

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
        apply(this.hooks, type, d);
      });
    }
    es.onopen = () => {
      const wasPolling = this.pollTimer != null;
      this.stopPolling();
      setTransport('sse');
      if (wasPolling) this.hooks.onReconnect();   // whatever happened while the page polled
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
        this.hooks.onPoll();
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

function setTransport(t) {
  stats.transport = t;
  // when the daemon was last heard of, while it cannot be reached (job_list.js: elapsedOf)
  if (t === 'offline') stats.offlineSince = stats.offlineSince || Date.now();
  else stats.offlineSince = 0;
  const c = $('#conn');
  c.dataset.state = t;
  c.textContent = t === 'sse' ? 'live' : t === 'polling' ? 'polling (stream lost)' : t === 'offline' ? 'offline' : 'connecting…';
  c.title = t === 'sse' ? 'updates arrive from the server-sent event stream /api/v1/events' : 'the event stream is down: the page polls /api/v1/jobs every 2 s';
}
