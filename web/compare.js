// compare.js: runs compared (#/compare): the jobs ticked in the list, their K and contacts
// against u/h overlaid on two charts (study_view.js's curves and colours), with the values
// under the pointer and each chart as CSV (its lines) or PNG (its picture). Ticked jobs that
// differ in nothing but their seed are replicas: their mean K(u/h) is drawn over the band of its
// Student-t 95% interval (as a study's replica groups are, server/study_aggregate.cc).
import { el, getJSON } from './api.js';
import { LineChart } from './chart.js';
import { selection } from './job_list.js';
import { TERMINAL, jobs, leaves } from './store.js';
import { GROUP_COLOURS, curveOf } from './study_view.js';
import { $, saveBlob, toast } from './ui.js';

export class CompareView {
  constructor() {
    this.series = new Map();   // job id -> series.json (null: none)
    this.ended = new Set();    // ids whose series was fetched after their job had ended
    this.chartK = new LineChart($('#compare-k'), { xLabel: 'u/h (–)', yLabel: 'K (–)', message: 'tick jobs in the list to compare them' });
    this.chartC = new LineChart($('#compare-c'), { xLabel: 'u/h (–)', yLabel: 'contacts (–)', message: 'tick jobs in the list to compare them' });
    this.chartK.enableHover($('#compare-k-hover'), { xName: 'u/h' });
    this.chartC.enableHover($('#compare-c-hover'), { xName: 'u/h' });
    this.shown = false;
    $('#compare-csv-k').addEventListener('click', () => save(this.chartK.toCSV('u_over_h', 'K'), 'compare-K.csv'));
    $('#compare-csv-c').addEventListener('click', () => save(this.chartC.toCSV('u_over_h', 'contacts'), 'compare-contacts.csv'));
    const png = (chart, name) => chart.canvas.toBlob((b) => b && saveBlob(b, name), 'image/png');
    $('#compare-png-k').addEventListener('click', () => png(this.chartK, 'compare-K.png'));
    $('#compare-png-c').addEventListener('click', () => png(this.chartC, 'compare-contacts.png'));
    $('#compare-clear').addEventListener('click', () => { selection.clear(); this.selectionChanged(); });
    window.demdConsole.compare = this;
  }

  // The bar under the list: how many jobs are ticked, and the link here.
  selectionChanged() {
    const n = selection.size;
    $('#compare-bar').hidden = n === 0;
    $('#compare-count').textContent = `${n} selected`;
    for (const cb of document.querySelectorAll('#job-list input.pick')) cb.checked = selection.has(cb.closest('li').dataset.id);
    if (this.shown) this.load();
  }

  open() { this.shown = true; this.load(); }
  close() { this.shown = false; }

  async load() {
    const ids = [...selection];
    for (const id of ids) {
      // a series is kept once its job has ended (a running job's grows: fetched again)
      if (this.series.has(id) && this.ended.has(id)) continue;
      const j = jobs.get(id);
      if (j && TERMINAL.has(j.state)) this.ended.add(id); else this.ended.delete(id);
      try { this.series.set(id, await getJSON(`/jobs/${id}/series`)); } catch (e) {
        if (e.status !== 404) toast(`Compare: ${e.message}`);
        this.series.set(id, null);
      }
    }
    if (this.shown) this.draw(ids);
  }

  // A job's curves come once it has a series (it has ended); one colour per job.
  draw(ids) {
    const k = [], c = [], legend = [], without = [];
    ids.forEach((id, n) => {
      const j = jobs.get(id);
      const name = j && j.name ? j.name : id.slice(0, 8);
      const color = GROUP_COLOURS[n % GROUP_COLOURS.length];
      const s = this.series.get(id);
      const ck = curveOf(s, 'K'), cc = curveOf(s, 'contacts');
      if (!ck || !ck.xs.length) { without.push(name); return; }
      k.push({ ...ck, color, name, width: 1.8 });
      if (cc) c.push({ ...cc, color, name, width: 1.8 });
      legend.push(el('span', { class: 'legend-item', 'data-id': id }, el('i', { style: `background:${color}` }), name));
    });
    const groups = replicaGroups(ids.filter((id) => curveOf(this.series.get(id), 'K')?.xs.length));
    groups.forEach((g, n) => {
      const color = GROUP_COLOURS[(ids.length + n) % GROUP_COLOURS.length];
      for (const [name, out] of [['K', k], ['contacts', c]]) {
        const m = meanBand(g.map((id) => curveOf(this.series.get(id), name)));
        if (!m) continue;
        // the band of a few replicas is wide (t = 12.7 for two): the axes follow the curves
        out.unshift({ xs: m.xs, lo: m.lo, hi: m.hi, color, fit: false });
        out.push({ xs: m.xs, ys: m.mean, color, name: `mean of ${g.length} replicas`, width: 3 });
      }
      legend.push(el('span', { class: 'legend-item replicas' }, el('i', { style: `background:${color}` }), `mean of ${g.length} replicas (95% band, cut at the curves' range)`));
    });
    this.groups = groups.length;
    const msg = ids.length ? 'no K curve among the selected jobs yet (they appear once a job has ended)' : 'tick jobs in the list to compare them';
    this.chartK.setSeries(k, { message: msg });
    this.chartC.setSeries(c, { message: msg });
    $('#compare-legend').replaceChildren(...legend);
    $('#compare-note').textContent = `${ids.length - without.length} of ${ids.length} jobs drawn` + (without.length ? ` (no K curve: ${without.join(', ')})` : '');
  }
}

function save(text, name) { saveBlob(new Blob([text], { type: 'text/csv' }), name); }

// The ticked jobs in groups of replicas: two or more jobs whose normalised jobs are equal but for
// the seed (and the name, tags and thread count, which change no result).
const NOT_COMPARED = new Set(['/params/seed', '/name', '/tags', '/numerics/threads', '/version']);
export function replicaGroups(ids) {
  const byKey = new Map();
  for (const id of ids) {
    const j = jobs.get(id);
    if (!j || !j.job) continue;
    const key = JSON.stringify(leaves(j.job).filter(([p]) => !NOT_COMPARED.has(p)).sort(([a], [b]) => (a < b ? -1 : 1)));
    if (!byKey.has(key)) byKey.set(key, []);
    byKey.get(key).push(id);
  }
  return [...byKey.values()].filter((g) => g.length >= 2);
}

// Two-sided Student-t quantiles at 95% for 1..10 degrees of freedom (beyond: 1.96).
const T95 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228];

// The mean of curves {xs, ys} on the first one's abscissae where every curve covers them
// (linear interpolation), and mean -/+ t s / sqrt(n).
export function meanBand(curves) {
  const cs = curves.filter((c) => c && c.xs && c.xs.length > 1);
  if (cs.length < 2) return null;
  const lo = Math.max(...cs.map((c) => c.xs[0])), hi = Math.min(...cs.map((c) => c.xs[c.xs.length - 1]));
  const xs = cs[0].xs.filter((x) => x >= lo && x <= hi);
  const at = (c, x) => {
    let a = 0, b = c.xs.length - 1;
    while (b - a > 1) { const m = (a + b) >> 1; if (c.xs[m] <= x) a = m; else b = m; }
    const f = c.xs[b] > c.xs[a] ? (x - c.xs[a]) / (c.xs[b] - c.xs[a]) : 0;
    return c.ys[a] + f * (c.ys[b] - c.ys[a]);
  };
  const n = cs.length, t = T95[n - 2] ?? 1.96;
  const mean = [], los = [], his = [];
  for (const x of xs) {
    const v = cs.map((c) => at(c, x));
    const mu = v.reduce((p, q) => p + q, 0) / n;
    const sd = Math.sqrt(v.reduce((p, q) => p + (q - mu) * (q - mu), 0) / (n - 1));
    mean.push(mu); los.push(mu - t * sd / Math.sqrt(n)); his.push(mu + t * sd / Math.sqrt(n));
  }
  return { xs, mean, lo: los, hi: his };
}
