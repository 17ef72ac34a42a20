// form.js: the job form, generated from GET /api/v1/scenes (each scene's `fields`: pointer, type,
// default, unit, help, range, minimum/maximum, enum). Validation is the server's: a 422
// problem+json `errors: [{pointer, message}]` is shown beside the field each pointer names.
import { el } from './api.js';
import { valueAt } from './store.js';

const GROUPS = [
  { only: ['/name', '/tags'], title: 'Name and tags', open: true },
  { prefix: '/params/material/', title: 'Material', open: false },
  { prefix: '/params/', title: 'Scene parameters', open: true },
  { prefix: '/output/', title: 'Output (frames and series)', open: true },
  { prefix: '/numerics/', title: 'Numerics', open: false },
  { prefix: '/', title: 'Queue', open: false },
];
const HIDDEN = new Set(['/version']);

const idFor = (pointer) => 'f' + pointer.replace(/[^a-zA-Z0-9]+/g, '-');
const nameOf = (pointer) => pointer.split('/').pop();

function fmtDefault(f) {
  const d = f.default;
  if (Array.isArray(d)) return d.length ? d.join(', ') : '(none)';
  if (typeof d === 'number') return Math.abs(d) >= 1e6 ? d.toExponential() : String(d);
  if (d === '') return '(empty)';
  return String(d);
}

export class JobForm {
  constructor(root, { onSubmit }) {
    this.root = root;
    this.onSubmit = onSubmit;
    this.catalog = null;
    this.scene = null;
    this.inputs = new Map();   // pointer -> {field, input, error, row}
  }

  setCatalog(catalog) {
    this.catalog = catalog;
    const scenes = catalog.scenes || [];
    const want = this.scene ? this.scene.name : 'earth_pressure';
    this.render((scenes.find((s) => s.name === want) || scenes[0] || null));
  }

  render(scene) {
    this.scene = scene;
    this.inputs.clear();
    const scenes = (this.catalog && this.catalog.scenes) || [];
    const form = el('form', { class: 'job-form', novalidate: true, autocomplete: 'off' });
    form.addEventListener('submit', (e) => { e.preventDefault(); this.submit(); });

    const sceneSel = el('select', { id: 'scene-select', name: 'scene' });
    for (const s of scenes) sceneSel.append(el('option', { value: s.name, text: s.name, selected: scene && s.name === scene.name }));
    sceneSel.addEventListener('change', () => {
      this.render(scenes.find((s) => s.name === sceneSel.value));
    });
    const head = el('div', { class: 'form-head' },
      el('label', { for: 'scene-select', text: 'Scene template' }), sceneSel,
      el('p', { class: 'scene-desc', text: scene ? scene.description || '' : 'no scenes' }));
    form.append(head);
    this.formError = el('div', { class: 'form-errors', role: 'alert', hidden: true });
    form.append(this.formError);
    if (!scene) { this.root.replaceChildren(form); return; }

    // d50 presets of the paper (earth_pressure): quick buttons that fill d50 and count
    const presets = scene.presets && Object.keys(scene.presets).length ? scene.presets : null;
    if (presets) {
      const bar = el('div', { class: 'preset-bar' }, el('span', { text: 'Grain-size presets: ' }));
      for (const [name, vals] of Object.entries(presets)) {
        const txt = Object.entries(vals).map(([k, v]) => `${k} ${v}`).join(', ');
        bar.append(el('button', {
          type: 'button', class: 'preset', 'data-preset': name, title: txt, text: name,
          onclick: () => this.applyPreset(name),
        }));
      }
      form.append(bar);
    }

    const groups = GROUPS.map((g) => ({ ...g, fields: [] }));
    for (const f of scene.fields || []) {
      if (HIDDEN.has(f.pointer)) continue;
      groups.find((g) => (g.only ? g.only.includes(f.pointer) : f.pointer.startsWith(g.prefix))).fields.push(f);
    }
    for (const g of groups) {
      if (!g.fields.length) continue;
      const box = el('details', { class: 'group', open: g.open },
        el('summary', { text: `${g.title} (${g.fields.length})` }));
      const grid = el('div', { class: 'fields' });
      for (const f of g.fields) grid.append(this.fieldRow(f, scene));
      box.append(grid);
      form.append(box);
    }
    const preview = el('pre', { class: 'json-preview' });
    const previewBox = el('details', { class: 'group preview' }, el('summary', { text: 'Job JSON' }), preview);
    previewBox.addEventListener('toggle', () => { if (previewBox.open) preview.textContent = JSON.stringify(this.collect().job, null, 2); });
    form.addEventListener('input', () => { if (previewBox.open) preview.textContent = JSON.stringify(this.collect().job, null, 2); });
    form.append(previewBox);
    this.submitBtn = el('button', { type: 'submit', class: 'primary', id: 'submit-job', text: 'Submit job' });
    this.status = el('span', { class: 'submit-status', role: 'status' });
    // the actions stay on screen at the bottom of the window however long the form is
    form.append(el('div', { class: 'form-actions' }, this.submitBtn,
      el('button', { type: 'button', text: 'Reset to defaults', onclick: () => this.render(this.scene) }), this.status));
    this.form = form;
    this.root.replaceChildren(form);
  }

  // The value a field shows initially: the scene's normalised defaults (presets applied).
  initial(f, scene) {
    let v = scene.defaults;
    for (const part of f.pointer.split('/').slice(1)) v = v == null ? undefined : v[part];
    return v === undefined ? f.default : v;
  }

  fieldRow(f, scene) {
    const id = idFor(f.pointer);
    const value = this.preset && this.preset.scene === scene.name ? (valueAt(this.preset, f.pointer) ?? this.initial(f, scene)) : this.initial(f, scene);
    let input;
    if (f.type === 'boolean') {
      input = el('input', { type: 'checkbox', id, checked: !!value });
    } else if (Array.isArray(f.enum)) {
      input = el('select', { id });
      for (const c of f.enum) input.append(el('option', { value: c, text: c, selected: c === value }));
      if (f.pointer === '/params/preset') input.addEventListener('change', () => this.applyPreset(input.value));
      if (f.pointer === '/numerics/preset') input.addEventListener('change', () => this.applyAccuracy(input.value));
    } else {
      const numeric = f.type === 'number' || f.type === 'integer';
      input = el('input', {
        type: 'text', id, inputmode: numeric ? (f.type === 'integer' ? 'numeric' : 'decimal') : null,
        value: Array.isArray(value) ? value.join(', ') : value == null ? '' : String(value),
        placeholder: fmtDefault(f), spellcheck: 'false',
      });
    }
    input.dataset.pointer = f.pointer;
    const unit = f.unit && f.unit !== '-' ? f.unit : '';
    const errId = id + '-error';
    input.setAttribute('aria-describedby', `${id}-hint ${errId}`);
    const error = el('div', { class: 'field-error', id: errId, role: 'alert', hidden: true });
    const hint = el('small', { class: 'hint', id: `${id}-hint` },
      f.help || '', el('br'), `default ${fmtDefault(f)}${unit ? ' ' + unit : ''}`, f.range && !['string', 'boolean'].includes(f.type) && !Array.isArray(f.enum) ? ` · range ${f.range}` : '');
    const row = el('div', { class: `field type-${f.type}`, 'data-pointer': f.pointer },
      el('label', { for: id, title: f.pointer }, nameOf(f.pointer)),
      el('div', { class: 'control' }, input, unit ? el('span', { class: 'unit', text: unit }) : null),
      hint, error);
    input.addEventListener('input', () => this.clearError(f.pointer));
    // a value that cannot be right is marked as soon as the field is left
    input.addEventListener('blur', () => {
      if (this.inputs.get(f.pointer)?.input !== input) return;  // a form rendered anew since
      const m = localProblem(f, input);
      if (m) this.markError(f.pointer, m);
    });
    this.inputs.set(f.pointer, { field: f, input, error, row });
    if (f.pointer === '/numerics/preset') {
      this.accuracyNote = el('small', { class: 'hint accuracy-note', id: `${id}-accuracy` });
      row.append(this.accuracyNote);
      this.showAccuracy(value);
    }
    return row;
  }

  // The measured error of an accuracy preset (GET /scenes: bench/accuracy/run_sweep.sh against the
  // reference, bench/accuracy/joint_limit.py against the quasi-static limit).
  showAccuracy(name) {
    const a = this.scene && this.scene.accuracy_presets && this.scene.accuracy_presets[name];
    if (!this.accuracyNote) return;
    const e = a && a.error;
    if (!e) { this.accuracyNote.textContent = ''; return; }
    const f = e.at_d50_2mm;  // the same setting at d50 = 2 mm (no less error there)
    const l = e.against_limit;  // against the quasi-static limit (bench/accuracy/joint_limit.py)
    const sign = (x) => (x >= 0 ? `+${x}` : `${x}`);
    const limit = l && l.K_max_pct != null
      ? `; against the quasi-static limit (${l.seeds} packings) K_max ${sign(l.K_max_pct)}%, residual K ${sign(l.K_residual_pct)}%`
      : '';
    this.accuracyNote.textContent = e.K_max_pct != null
      ? `measured against the reference (${e.seeds} packings): K_max +${e.K_max_pct}%, residual K +${e.K_residual_pct}%, push ${e.push_s_d50_5mm_1_thread} s at d50 = 5 mm` +
        (f ? `; at d50 = 2 mm (${f.seeds} packing${f.seeds > 1 ? 's' : ''}) K_max +${f.K_max_pct}%, residual K +${f.K_residual_pct}%` : '') + limit
      : (e.note ? `${name}: ${e.note}${limit}` : limit.slice(2));
  }

  // Selecting an accuracy preset fills the settings it stands for (the form sends every field,
  // so they must show the preset's values).
  applyAccuracy(name) {
    const a = this.scene && this.scene.accuracy_presets && this.scene.accuracy_presets[name];
    this.showAccuracy(name);
    if (!a) return;
    const map = { dt_safety: '/numerics/dt_safety', wall_velocity: '/params/wall_velocity', mass_scaling: '/numerics/mass_scaling',
      damping: '/numerics/damping', contact_damping: '/numerics/contact_damping' };
    for (const [k, ptr] of Object.entries(map)) {
      const e = this.inputs.get(ptr);
      if (e && a[k] != null) { e.input.value = String(a[k]); this.clearError(ptr); }
    }
  }

  applyPreset(name) {
    const p = this.scene && this.scene.presets && this.scene.presets[name];
    if (!p) return;
    const sel = this.inputs.get('/params/preset');
    if (sel) sel.input.value = name;
    for (const [k, v] of Object.entries(p)) {
      const e = this.inputs.get(`/params/${k}`);
      if (e) { e.input.value = String(v); this.clearError(e.field.pointer); }
    }
  }

  // The form filled with a job's values (a job's normalised job: "clone into the form"); the
  // name gets " (copy)" so that the two can be told apart.
  fill(job) {
    const scene = ((this.catalog && this.catalog.scenes) || []).find((s) => s.name === job.scene);
    if (!scene) return false;
    this.preset = { ...JSON.parse(JSON.stringify(job)), scene: job.scene };
    if (job.name) this.preset.name = `${job.name} (copy)`;
    try { this.render(scene); } finally { this.preset = null; }
    return true;
  }

  // A fresh form (each time the form is opened anew): the first scene's defaults, no errors.
  reset() {
    const scenes = (this.catalog && this.catalog.scenes) || [];
    if (scenes.length) this.render(scenes.find((s) => s.name === 'earth_pressure') || scenes[0]);
  }

  // The job the form describes, and the problems found before sending (unparsable numbers);
  // a value that does not parse goes in as typed, for the daemon to report with the rest.
  collect() {
    const job = { scene: this.scene.name };
    const local = [];
    for (const [pointer, { field: f, input }] of this.inputs) {
      let v;
      if (f.type === 'boolean') v = input.checked;
      else if (Array.isArray(f.enum)) v = input.value;
      else if (f.type === 'tags') {
        v = input.value.split(/[\s,;]+/).filter((s) => s !== '');
        if (!v.length) continue;
      } else if (f.type === 'array' || f.type === 'number' || f.type === 'integer') {
        const m = localProblem(f, input);
        if (m) local.push({ pointer, message: m });
        const t = input.value.trim();
        if (f.type === 'array') {
          v = t.split(/[\s,;]+/).filter((x) => x !== '').map(Number);
          if (v.some((x) => !isFinite(x))) v = input.value;
        } else {
          if (t === '') continue;                // the default
          v = isFinite(Number(t)) ? Number(t) : input.value;
        }
      } else {
        v = input.value;
        if (v === '' && f.default === '') continue;
      }
      setPointer(job, pointer, v);
    }
    return { job, local };
  }

  markError(pointer, message) {
    const e = this.inputs.get(pointer);
    if (!e) return;
    e.error.textContent = message;
    e.error.hidden = false;
    e.row.classList.add('invalid');
    e.input.setAttribute('aria-invalid', 'true');
  }

  clearError(pointer) {
    const e = this.inputs.get(pointer);
    if (!e) return;
    e.error.hidden = true;
    e.error.textContent = '';
    e.row.classList.remove('invalid');
    e.input.removeAttribute('aria-invalid');
  }

  clearErrors() {
    for (const p of this.inputs.keys()) this.clearError(p);
    this.formError.hidden = true;
    this.formError.replaceChildren();
  }

  // errors: [{pointer, message}] (RFC 6901 pointers; /output/frames_at/2 goes to frames_at).
  showErrors(errors, title) {
    this.clearErrors();
    const loose = [];
    let first = null;
    for (const { pointer = '', message = '' } of errors || []) {
      let p = pointer;
      while (p && !this.inputs.has(p)) p = p.slice(0, p.lastIndexOf('/'));
      const e = p && this.inputs.get(p);
      if (!e) { loose.push(`${pointer || 'job'}: ${message}`); continue; }
      const sub = pointer !== p ? ` (${pointer.slice(p.length + 1)})` : '';
      e.error.textContent = e.error.textContent ? `${e.error.textContent}; ${message}${sub}` : `${message}${sub}`;
      e.error.hidden = false;
      e.row.classList.add('invalid');
      e.input.setAttribute('aria-invalid', 'true');
      const det = e.row.closest('details');
      if (det) det.open = true;
      if (!first) first = e.input;
    }
    const n = (errors || []).length;
    this.formError.replaceChildren(el('strong', { text: title || `The job has ${n} problem${n === 1 ? '' : 's'}` }));
    if (loose.length) {
      const ul = el('ul');
      for (const m of loose) ul.append(el('li', { text: m }));
      this.formError.append(ul);
    }
    this.formError.hidden = false;
    if (first) first.focus({ preventScroll: false });
  }

  async submit() {
    if (!this.scene) return;
    // Problems found here do not stop the request: the daemon's answer names every problem
    // (those found here among them), so none of its own is hidden behind a local one.
    const { job, local } = this.collect();
    this.clearErrors();
    this.submitBtn.disabled = true;
    this.status.textContent = 'submitting…';
    try {
      await this.onSubmit(job, this);
      this.status.textContent = '';
    } catch (e) {
      this.status.textContent = '';
      const p = e.problem;
      if (p && Array.isArray(p.errors)) {
        // the daemon's message for a field found here too is the one shown (it states the range)
        const seen = new Set(p.errors.map((x) => x.pointer));
        const errs = [...p.errors, ...local.filter((x) => !seen.has(x.pointer))];
        this.showErrors(errs, errs.length === p.errors.length ? p.detail || p.title : undefined);
      } else this.showErrors([...local, { pointer: '', message: e.message }], 'The job was not accepted');
    } finally {
      this.submitBtn.disabled = false;
    }
  }
}

// What is wrong with a number, integer or list field's text, checked against the field's range
// as the daemon checks it; '' when nothing is (an empty number field takes the default).
function localProblem(f, input) {
  const t = input.value.trim();
  const inRange = (v) => isFinite(v) && (f.minimum == null || (f.exclusive_minimum ? v > f.minimum : v >= f.minimum)) &&
    (f.maximum == null || (f.exclusive_maximum ? v < f.maximum : v <= f.maximum));
  if (f.type === 'array') {
    const parts = t.split(/[\s,;]+/).filter((s) => s !== '');
    if (parts.some((s) => !isFinite(Number(s)))) return 'must be a list of numbers separated by commas';
    if (parts.some((s) => !inRange(Number(s)))) return `must be numbers in ${f.range}`;
    return '';
  }
  if (f.type !== 'number' && f.type !== 'integer') return '';
  if (t === '') return '';
  const v = Number(t);
  if (!isFinite(v)) return `must be a number${f.range ? ' in ' + f.range : ''}`;
  if (f.type === 'integer' && !Number.isInteger(v)) return `must be an integer in ${f.range}`;
  if (!inRange(v)) return `must be in ${f.range}`;
  return '';
}

export function setPointer(obj, pointer, value) {
  const parts = pointer.split('/').slice(1).map((s) => s.replace(/~1/g, '/').replace(/~0/g, '~'));
  let o = obj;
  for (let k = 0; k < parts.length - 1; k++) {
    if (o[parts[k]] == null || typeof o[parts[k]] !== 'object') o[parts[k]] = {};
    o = o[parts[k]];
  }
  o[parts[parts.length - 1]] = value;
}
