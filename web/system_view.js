// system_view.js: the queue and the workers (#/system), from GET /api/v1/health and
// /api/v1/metrics, polled every 2 s while shown; the running jobs are the store's.
import { el, fmtDuration, fmtNum, request } from './api.js';
import { elapsedOf } from './job_list.js';
import { jobs, progressOf } from './store.js';
import { $, toast } from './ui.js';

const POLL_MS = 2000;

// The samples of a Prometheus text exposition: [{name, labels, value}].
export function parseMetrics(text) {
  const out = [];
  for (const line of text.split('\n')) {
    const m = /^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{[^}]*\})?\s+(\S+)/.exec(line);
    if (!m || line.startsWith('#')) continue;
    const labels = {};
    for (const [, k, v] of (m[2] || '').matchAll(/(\w+)="([^"]*)"/g)) labels[k] = v;
    out.push({ name: m[1], labels, value: Number(m[3]) });
  }
  return out;
}

export class SystemView {
  constructor() { this.timer = 0; this.shown = false; this.polls = 0; window.demdConsole.system = this; }

  open() { this.shown = true; this.poll(); }
  close() { this.shown = false; clearTimeout(this.timer); }

  async poll() {
    clearTimeout(this.timer);
    if (!this.shown) return;
    try {
      const [h, m] = await Promise.all([request('GET', '/health'), fetch('/api/v1/metrics').then((r) => r.text())]);
      this.polls++;
      this.render(h.data, parseMetrics(m));
    } catch (e) { toast(`System: ${e.message}`); }
    if (this.shown) this.timer = setTimeout(() => this.poll(), POLL_MS);
  }

  render(h, metrics) {
    const metric = (name, label) => metrics.find((s) => s.name === name && (!label || Object.entries(label).every(([k, v]) => s.labels[k] === v)));
    const val = (name, label) => { const s = metric(name, label); return s ? s.value : null; };
    const byState = ['queued', 'running', 'succeeded', 'failed', 'cancelled'].map((st) => `${val('demd_jobs', { state: st }) ?? 0} ${st}`).join(' · ');
    const st = h.storage;
    const rows = [
      ['status', h.status], ['workers', `${h.running} of ${h.workers} busy`],
      ['queue', `${h.queued} waiting (room for ${val('demd_queue_capacity') ?? '–'})`],
      ['jobs', byState],
      ['particle-steps/s', Math.round(val('demd_particle_steps_per_second') || 0).toLocaleString()],
      ['event streams', String(val('demd_event_streams') ?? '–')],
      ['HTTP requests', (val('demd_http_requests_total') ?? 0).toLocaleString()],
      ['up for', fmtDuration(h.uptime_s)],
      ['disk free', st ? `${fmtNum(st.free_bytes / 1e9)} GB (data ${fmtNum(st.data_bytes / 1e9)} GB)` : '–'],
    ];
    $('#system-meta').replaceChildren(...rows.map(([k, v]) => el('div', { 'data-key': k }, el('dt', { text: k }), el('dd', { text: v }))));
    // one row per worker: the job it runs (the store's running jobs), or idle
    const running = [...jobs.values()].filter((j) => j.state === 'running').sort((a, b) => (a.started_at || '').localeCompare(b.started_at || ''));
    const body = [];
    for (let w = 0; w < Math.max(h.workers, running.length); w++) {
      const j = running[w];
      body.push(j ? el('tr', { 'data-id': j.id }, el('td', { text: `worker ${w + 1}` }),
        el('td', {}, el('a', { href: `#/job/${j.id}`, text: j.name || j.id.slice(0, 8), title: j.id })),
        el('td', { text: j.phase || '–' }), el('td', { class: 'num', text: `${(100 * progressOf(j)).toFixed(1)}%` }),
        el('td', { class: 'num', text: fmtDuration(elapsedOf(j)) }))
        : el('tr', {}, el('td', { text: `worker ${w + 1}` }), el('td', { text: 'idle' }), el('td'), el('td'), el('td')));
    }
    $('#system-workers').replaceChildren(
      el('thead', {}, el('tr', {}, ...['worker', 'job', 'phase', 'progress', 'elapsed'].map((t) => el('th', { scope: 'col', text: t })))),
      el('tbody', {}, ...body));
  }
}
