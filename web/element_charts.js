// element_charts.js: the element tests' charts (scenes triaxial and biaxial): the job page's
// first two charts show the stress ratio q/p and the volumetric strain against the axial strain,
// and a chart of its own, added after them, the Mohr circle of the peak (sigma_1, sigma_3) with
// its failure line tau = sigma tan(phi_peak) (docs/physics.md, "Element tests").
import { LineChart } from './chart.js';

export function isElementScene(job) {
  return !!job && (job.scene === 'triaxial' || job.scene === 'biaxial');
}

// The row of the largest mobilised friction angle, sin phi = (s1 - s3) / (s1 + s3), with the
// lateral stress s3 of the scene: the layer's sigma_3, a triaxial's mean of sigma_2 and sigma_3.
export function peakOf(series, planar) {
  const c = (name) => series.columns.indexOf(name);
  const i1 = c('sigma_1'), i2 = c('sigma_2'), i3 = c('sigma_3'), ie = c('axial_strain');
  if (i1 < 0 || i3 < 0) return null;
  let best = null;
  for (const r of series.rows) {
    const s1 = r[i1], s3 = planar || i2 < 0 ? r[i3] : 0.5 * (r[i2] + r[i3]);
    if (!(s1 + s3 > 0)) continue;
    const phi = Math.asin(Math.max(-1, Math.min(1, (s1 - s3) / (s1 + s3)))) * 180 / Math.PI;
    if (!best || phi > best.phi_deg) best = { s1, s3, phi_deg: phi, eps: ie >= 0 ? r[ie] : NaN };
  }
  return best;
}

// The circle through (s3, 0) and (s1, 0), upper half, and the failure line from the origin to
// its tangent point and beyond, as chart lines in kPa.
export function mohrLines(s1, s3, phiDeg, points = 64) {
  const c = 0.5 * (s1 + s3) / 1e3, r = 0.5 * (s1 - s3) / 1e3;
  const xs = new Float64Array(points + 1), ys = new Float64Array(points + 1);
  for (let k = 0; k <= points; k++) {
    const t = Math.PI * k / points;
    xs[k] = c + r * Math.cos(t);
    ys[k] = r * Math.sin(t);
  }
  const tan = Math.tan(phiDeg * Math.PI / 180), xe = 1.1 * (c + r);
  return [
    { xs, ys, color: '#1f5fbf', width: 2 },
    { xs: [0, xe], ys: [0, xe * tan], color: '#c0392b', width: 1.5 },
  ];
}

export class ElementCharts {
  // after: the figure the Mohr chart's figure follows
  constructor(after) {
    this.figure = document.createElement('figure');
    this.figure.id = 'element-mohr';
    this.figure.hidden = true;
    this.caption = document.createElement('figcaption');
    this.caption.textContent = 'Mohr circle at the peak';
    const canvas = document.createElement('canvas');
    canvas.className = 'chart';
    canvas.setAttribute('aria-label', 'Mohr circle at the peak');
    this.figure.append(this.caption, canvas);
    after.after(this.figure);
    this.mohr = new LineChart(canvas, { xLabel: 'σ (kPa)', yLabel: 'τ (kPa)' });
    // the first two charts' captions, and what they say for the element tests
    this.captions = ['#chart-k', '#chart-c'].map((sel) => document.querySelector(sel)?.closest('figure')?.querySelector('figcaption'));
    this.defaults = this.captions.map((c) => c && c.textContent);
    this.texts = ['Stress ratio q/p against the axial strain', 'Volumetric strain ε_v (compression +) against the axial strain'];
  }

  captionsFor(on) {
    this.captions.forEach((c, k) => { if (c) c.textContent = on ? this.texts[k] : this.defaults[k]; });
  }

  // With a job of an element scene and its series: the stress ratio and the volumetric strain
  // into the view's first two charts and the Mohr circle here; true where it drew them.
  update(view, series, job) {
    const on = isElementScene(job) && !!series && series.columns.includes('axial_strain');
    this.figure.hidden = !on;
    this.captionsFor(on);
    if (!on) {
      view.chartK.setLabels({ yLabel: 'K (–)' });
      view.chartC.setLabels({ yLabel: 'contacts (–)' });
      return false;
    }
    const col = (name) => {
      const k = series.columns.indexOf(name);
      return k < 0 ? [] : series.rows.map((r) => r[k]);
    };
    const x = col('axial_strain'), n = x.length;
    const xl = 'axial strain (–)';
    view.chartK.setData(x, col('stress_ratio'), n, { xLabel: xl, yLabel: 'q/p (–)' });
    view.chartC.setData(x, col('volumetric_strain'), n, { xLabel: xl, yLabel: 'ε_v (–)' });
    const peak = peakOf(series, job.scene === 'biaxial');
    if (!peak) {
      this.mohr.setSeries([], { message: 'no stresses in the series' });
      return true;
    }
    this.caption.textContent = `Mohr circle at the peak: φ = ${peak.phi_deg.toFixed(1)}° at axial strain ${peak.eps.toFixed(4)}`;
    this.mohr.setSeries(mohrLines(peak.s1, peak.s3, peak.phi_deg));
    return true;
  }
}
