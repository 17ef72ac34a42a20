// compare.js: runs compared (#/compare): the jobs ticked in the list, their K and contacts
// against u/h overlaid on two charts (study_view.js's curves and colours), with the values
// under the pointer and each chart as CSV (its lines) or PNG (its picture).
import { el, getJSON } from './api.js';
import { LineChart } from './chart.js';
import { selection } from './job_list.js';
import { TERMINAL, jobs } from './store.js';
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
    const msg = ids.length ? 'no K curve among the selected jobs yet (they appear once a job has ended)' : 'tick jobs in the list to compare them';
    this.chartK.setSeries(k, { message: msg });
    this.chartC.setSeries(c, { message: msg });
    $('#compare-legend').replaceChildren(...legend);
    $('#compare-note').textContent = `${k.length} of ${ids.length} jobs drawn` + (without.length ? ` (no K curve: ${without.join(', ')})` : '');
  }
}

function save(text, name) { saveBlob(new Blob([text], { type: 'text/csv' }), name); }
