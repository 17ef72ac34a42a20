// frame_metrics.js: the shown frame's micro-structure figures as a short list beside the grains:
// the shear zones (the curved and radial zones of the paper's passive mechanism and the ridges
// of the rotation field wherever they form), the force chains and the vortices, from the frame's
// index entry (`shear`, written by api/frame_output.cc; docs/analysis.md defines each figure).
const fixed = (v, n, unit) => (Number.isFinite(v) ? `${v.toFixed(n)}${unit}` : '–');
const deg = (v) => fixed(v, 1, '°');
const d50 = (v) => fixed(v, 1, ' d50');
const m = (v) => fixed(v, 3, ' m');
const count = (v) => (Number.isFinite(v) ? Math.round(v).toLocaleString() : '–');

// [label, value] rows for an index entry (none when it has no shear analysis).
export function frameMetricRows(entry) {
  const sh = entry && entry.shear;
  if (!sh || typeof sh !== 'object') return [];
  const rows = [];
  const c = sh.curved;
  if (c) {
    rows.push(['curved zone', c.found
      ? `${deg(c.inclination_deg)} · ${d50(c.thickness_d50)} thick`
      : `not found (best path ${deg(c.inclination_deg)})`]);
  }
  const r = sh.radial;
  if (r) rows.push(['radial zone', r.found ? `${deg(r.inclination_to_vertical_deg)} to the vertical` : 'not found']);
  if (Array.isArray(sh.zones)) {
    rows.push(['rotation ridges', sh.zones.length
      ? sh.zones.slice(0, 3).map((z) => `${deg(z.inclination_deg)} from (${m(z.start?.[0])}, ${m(z.start?.[1])}), ${d50(z.thickness_d50)}`).join('; ')
        + (sh.zones.length > 3 ? `; ${sh.zones.length - 3} more` : '')
      : 'none']);
  }
  if (Number.isFinite(sh.grains_in_shear)) rows.push(['grains in shear', count(sh.grains_in_shear)]);
  const f = sh.force_chains;
  if (f) rows.push(['force chains', `${count(f.count)} · ${count(f.grains_in_chains)} grains · mean ${fixed(f.mean_length, 1, '')} grains long`]);
  const v = sh.vortices;
  if (v) rows.push(['vortices', `${count(v.count)} (${count(v.anticlockwise)} anticlockwise)`]);
  return rows;
}

// Fills the <dl> with the rows (cleared when there are none).
export function renderFrameMetrics(dl, entry) {
  if (!dl) return;
  const rows = frameMetricRows(entry);
  dl.replaceChildren(...rows.flatMap(([k, val]) => {
    const dt = document.createElement('dt');
    dt.textContent = k;
    const dd = document.createElement('dd');
    dd.textContent = val;
    return [dt, dd];
  }));
  dl.hidden = rows.length === 0;
}
