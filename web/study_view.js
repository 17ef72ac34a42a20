// study_view.js: the studies (GET /api/v1/studies) and one study's page: its members' states,
// its table (sortable by any column), the members' K(u/h) curves on one chart (coloured by
// replica group, each group's mean curve drawn thicker) and its exports; cancel and retry of the
// whole study. A study's page polls the study every 2 s until every member has ended.
import { request, getJSON, fmtNum, el, API } from './api.js';
import { LineChart } from './chart.js';
import { $, downloadWithToken, toast } from './ui.js';

const POLL_MS = 2000;
export const GROUP_COLOURS = ['#c0392b', '#1f5fbf', '#2c7a3f', '#8e44ad', '#d35400', '#16a085', '#7f8c8d', '#b7950b'];
const ENDED = new Set(['succeeded', 'failed', 'cancelled']);

// The rows of a series.json as {xs, ys} of u/h and a column (K unless told), or null when it
// has no such columns.
export function curveOf(series, column = 'K') {
  const cols = series && series.columns;
  if (!Array.isArray(cols)) return null;
  const iu = cols.indexOf('u_over_h'), ik = cols.indexOf(column);
  if (iu < 0 || ik < 0) return null;
  const xs = [], ys = [];
  for (const r of series.rows || []) { xs.push(r[iu]); ys.push(r[ik]); }
  return { xs, ys };
}

function cellText(v) {
  if (v == null) return '–';
  if (typeof v === 'number') return fmtNum(v, 4);
  return typeof v === 'string' ? v : JSON.stringify(v);
}

// Ascending by value, numbers before text, absent values last.
function compareCells(a, b) {
  if (a == null || b == null) return a == null ? (b == null ? 0 : 1) : -1;
  if (typeof a === 'number' && typeof b === 'number') return a - b;
  return String(a).localeCompare(String(b));
}

export class StudyView {
  constructor() {
    this.id = null;
    this.study = null;
    this.curves = new Map();  // job id -> {xs, ys}
    this.sort = { col: 0, dir: 1 };
    this.timer = 0;
    this.chart = new LineChart($('#study-chart'), { xLabel: 'u/h (–)', yLabel: 'K (–)', message: 'the curves appear as members succeed' });
    $('#study-cancel').addEventListener('click', () => this.act('DELETE', ''));
    $('#study-retry').addEventListener('click', () => this.act('POST', '/retry'));
  }

  open(id) {
    if (this.id !== id) {
      this.id = id;
      this.study = null;
      this.curves.clear();
      this.sort = { col: 0, dir: 1 };
      $('#study-table').replaceChildren();
      $('#study-title').textContent = `Study ${id}`;
    }
    this.poll();
  }

  close() {
    this.id = null;
    clearTimeout(this.timer);
  }

  async poll() {
    clearTimeout(this.timer);
    const id = this.id;
    if (!id) return;
    try {
      const s = await getJSON(`/studies/${id}`);
      if (id !== this.id) return;
      this.study = s;
      this.render();
      await this.loadCurves();
    } catch (e) {
      if (id === this.id) toast(`Study: ${e.message}`);
    }
    if (id === this.id && !(this.study && ENDED.has(this.study.state))) this.timer = setTimeout(() => this.poll(), POLL_MS);
  }

  async loadCurves() {
    const want = this.study.members.filter((m) => m.state === 'succeeded' && !this.curves.has(m.job_id));
    for (const m of want) {
      try {
        const c = curveOf(await getJSON(`/jobs/${m.job_id}/series`));
        this.curves.set(m.job_id, c);
      } catch { this.curves.set(m.job_id, null); }
    }
    if (want.length) this.drawChart();
  }

  async act(method, tail) {
    try {
      const r = await request(method, `/studies/${this.id}${tail}`);
      toast(`${r.data.changed} member${r.data.changed === 1 ? '' : 's'} ${method === 'DELETE' ? 'cancelled' : 'requeued'}`, 'info');
    } catch (e) {
      toast(`Study: ${e.message}`);
    }
    this.poll();
  }

  // the group (replicas of one point) of each member, by the study's aggregates
  groupOf() {
    const g = new Map();
    const groups = (this.study.aggregates && this.study.aggregates.groups) || [];
    groups.forEach((gr, k) => { for (const i of gr.members) g.set(i, k); });
    return { g, groups };
  }

  drawChart() {
    if (!this.study) return;
    const { g, groups } = this.groupOf();
    const lines = [];
    for (const m of this.study.members) {
      const c = this.curves.get(m.job_id);
      if (c) lines.push({ ...c, color: GROUP_COLOURS[(g.get(m.index) || 0) % GROUP_COLOURS.length], width: 1 });
    }
    groups.forEach((gr, k) => {
      const c = gr.K_curve;
      const colour = GROUP_COLOURS[k % GROUP_COLOURS.length];
      if (c && c.n > 1) {
        // the replicas' mean curve over its 95% interval of the mean (Student t), as a band
        if (c.ci95_lo && c.ci95_hi) lines.push({ xs: c.u_over_h, lo: c.ci95_lo.map(nullToNaN), hi: c.ci95_hi.map(nullToNaN), color: colour });
        lines.push({ xs: c.u_over_h, ys: c.mean, color: colour, width: 3 });
      }
    });
    this.chart.setSeries(lines);
    $('#study-legend').replaceChildren(...groups.map((gr, k) => el('span', { class: 'legend-item' },
      el('i', { style: `background:${GROUP_COLOURS[k % GROUP_COLOURS.length]}` }),
      Object.entries(gr.varied).map(([p, v]) => `${p} = ${cellText(v)}`).join(', ') || 'all members',
      ` (${gr.succeeded} of ${gr.members.length})`, quasiStatic(gr))));
  }

  render() {
    const s = this.study;
    $('#study-title').textContent = `Study ${s.name ? `${s.name} · ` : ''}${s.id}`;
    const st = $('#study-state');
    st.textContent = s.state;
    st.className = `state state-${s.state}`;
    $('#study-view').dataset.state = s.state;
    const c = s.counts;
    $('#study-counts').textContent = ['queued', 'running', 'succeeded', 'failed', 'cancelled']
      .map((k) => `${c[k]} ${k}`).join(' · ') + ` — ${c.total} members`;
    $('#study-cancel').hidden = c.queued + c.running === 0;
    $('#study-retry').hidden = c.failed + c.cancelled === 0;
    for (const [sel, file] of [['#study-csv', 'table.csv'], ['#study-h5', 'table.h5']]) {
      const a = $(sel);
      a.href = `${API}/studies/${s.id}/${file}`;
      a.download = `study-${s.id}-${file}`;
      a.onclick = (ev) => downloadWithToken(ev, a.href, a.download);
    }
    this.renderTable();
    this.drawChart();
  }

  renderTable() {
    const t = this.study.table;
    const { col, dir } = this.sort;
    const rows = t.rows.slice().sort((a, b) => dir * compareCells(a[col], b[col]) || a[0] - b[0]);
    const head = el('tr', {}, ...t.columns.map((c, k) => el('th', {
      scope: 'col', 'data-col': String(k), title: `sort by ${c.name}`,
      'aria-sort': k === col ? (dir > 0 ? 'ascending' : 'descending') : 'none',
      onclick: () => { this.sort = { col: k, dir: k === col ? -dir : 1 }; this.renderTable(); },
    }, c.name, c.unit ? el('small', { text: ` [${c.unit}]` }) : null)));
    const body = rows.map((r) => el('tr', { 'data-member': String(r[0]) }, ...r.map((v, k) => {
      const name = t.columns[k].name;
      if (name === 'job_id') return el('td', {}, el('a', { href: `#/job/${v}`, title: v, text: String(v).slice(0, 8) }));
      if (name === 'state') return el('td', {}, el('span', { class: `state state-${v}`, text: v || 'gone' }));
      return el('td', { class: typeof v === 'number' ? 'num' : null, text: cellText(v) });
    })));
    $('#study-table').replaceChildren(el('thead', {}, head), el('tbody', {}, ...body));
  }

  // the list of studies (#/studies)
  async showList() {
    try {
      const { studies } = await getJSON('/studies?limit=100');
      const rows = studies.map((s) => el('tr', { 'data-id': s.id },
        el('td', {}, el('a', { href: `#/study/${s.id}`, text: s.name || s.id.slice(0, 8), title: s.id })),
        el('td', {}, el('span', { class: `state state-${s.state}`, text: s.state })),
        el('td', { class: 'num', text: `${s.counts.succeeded} / ${s.counts.total}` }),
        el('td', { text: s.varied.join(', ') }),
        el('td', { text: s.created_at || '' })));
      $('#studies-table').replaceChildren(
        el('thead', {}, el('tr', {}, ...['study', 'state', 'succeeded', 'varied', 'created'].map((h) => el('th', { scope: 'col', text: h })))),
        el('tbody', {}, ...rows));
      $('#studies-empty').hidden = studies.length > 0;
    } catch (e) {
      toast(`Studies: ${e.message}`);
    }
  }
}

function nullToNaN(v) { return v == null ? NaN : v; }

// The group's mean K_max with its error bar (aggregates' K_error, server/study_aggregate.h):
// ' · K_max 12.3 → quasi-static 8.2 [6.1, 10.3]', or nothing where the setting has none.
function quasiStatic(gr) {
  const e = gr.K_error && gr.K_error.K_max;
  const v = gr.values && gr.values.K_max;
  if (!e || !v || v.mean == null) return '';
  const iv = e.interval_95 ? ` [${fmtNum(e.interval_95[0])}, ${fmtNum(e.interval_95[1])}]` : '';
  return ` · K_max ${fmtNum(v.mean)} → quasi-static ${fmtNum(e.quasi_static_mean)}${iv}`;
}
