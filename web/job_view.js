// job_view.js: one job's page: its charts (K, contacts, a chosen series), the frame slider with
// the grains and the fields, the downloads and the summary.
import { getJSON, fmtDuration, fmtNum, fmtTime, el, API } from './api.js';
import { LineChart } from './chart.js';
import { ElementCharts, isElementScene } from './element_charts.js';
import { GrainView } from './grains.js';
import { HeatMap } from './heatmap.js';
import { FrameLoader } from './frame_loader.js';
import { renderFrameMetrics } from './frame_metrics.js';
import { cancelJob, elapsedOf, etaOf, retryJob } from './job_list.js';
import { TERMINAL, fetchJob, fmtParam, frameEntries, histories, jobs, leaves, missing, paramDiff, progressOf } from './store.js';
import { watchJob, watching } from './notify.js';
import { $, downloadWithToken, toast } from './ui.js';

export class JobView {
  constructor() {
    this.id = null;
    this.loader = new FrameLoader();
    this.chartK = new LineChart($('#chart-k'), { xLabel: 'u/h (–)', yLabel: 'K (–)', color: '#c0392b', message: 'K appears once the wall moves' });
    this.chartC = new LineChart($('#chart-c'), { xLabel: 'u/h (–)', yLabel: 'contacts (–)', color: '#1f5fbf' });
    this.chartX = new LineChart($('#chart-x'), { xLabel: 'u/h (–)', yLabel: '', color: '#2c7a3f' });
    this.element = new ElementCharts($('#chart-x').closest('figure'));
    this.grains = new GrainView($('#grain-canvas'), $('#grain-legend'));
    this.heatW = new HeatMap($('#heat-rotation'), { palette: 'diverging', symmetric: true, label: 'ωᶜ (deg)', quantity: 'ωᶜ (deg)' });
    // 2nd-98th percentiles: the free surface's sparse windows would stretch a min/max scale
    this.heatE = new HeatMap($('#heat-void'), { palette: 'viridis', label: 'void ratio e (–)', robust: 0.02, quantity: 'e' });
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
    $('#frame-play').addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    $('#view-notify').addEventListener('click', () => watchJob(this.id).then(() => this.render()));
    $('#frame-prev').addEventListener('click', () => this.step(-1));
    $('#frame-next').addEventListener('click', () => this.step(1));
    $('#frame-follow').addEventListener('change', (e) => { this.follow = e.target.checked; if (this.follow) this.loadFrame('latest'); });
    $('#view-cancel').addEventListener('click', () => cancelJob(this.id));
    $('#view-retry').addEventListener('click', () => retryJob(this.id));
    $('#grain-canvas').addEventListener('pointermove', (e) => this.hover(e));
  }

  // Plays the frames from the one shown (from the first when at the last), one every
  // PLAY_MS at most (each once it has loaded), and stops at the last.
  play() {
    if (this.latestFrame < 1) return;
    const s = $('#frame-slider');
    if (Number(s.value) >= this.latestFrame) { s.value = '0'; this.loadFrame(0); }
    this.playing = true;
    this.follow = false;
    $('#frame-follow').checked = false;
    this.playButton();
    const tick = async () => {
      if (!this.playing) return;
      const v = Number($('#frame-slider').value);
      if (v >= this.latestFrame) { this.pause(); return; }
      const t0 = performance.now();
      this.step(1);
      await this.frameDone;
      if (this.playing) this.playTimer = setTimeout(tick, Math.max(0, PLAY_MS - (performance.now() - t0)));
    };
    this.playTimer = setTimeout(tick, PLAY_MS);
  }

  pause() {
    this.playing = false;
    clearTimeout(this.playTimer);
    this.playButton();
  }

  playButton() {
    const b = $('#frame-play');
    b.textContent = this.playing ? 'Pause' : 'Play';
    b.setAttribute('aria-pressed', String(!!this.playing));
    b.setAttribute('aria-label', this.playing ? 'pause' : 'play the frames');
    b.disabled = this.latestFrame < 1;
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
    this.pause();
    this.id = id;
    // a job opens at its top (its title, bar and charts), whatever the page showed before
    window.scrollTo(0, 0);
    $('#detail').scrollTop = 0;
    this.clearHeader();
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
    $('#view-params').replaceChildren();
    this.paramsOf = null;
    this.playButton();
    $('#grain-info').textContent = '';
    $('#grain-hover').textContent = '';
    if (!jobs.has(id)) fetchJob(id).then(() => this.afterOpen(id));
    else this.afterOpen(id);
    this.render();
  }

  // The header as for a job not known yet: no state, no actions, no downloads, empty charts;
  // nothing of the job shown before stays on screen.
  clearHeader() {
    const id = this.id;
    $('#view-title').textContent = `Job ${id}`;
    const st = $('#view-state');
    st.textContent = '';
    st.className = 'state';
    delete $('#job-view').dataset.state;
    $('#view-fill').style.width = '0%';
    $('#view-bar').setAttribute('aria-valuenow', '0');
    $('#view-pct').textContent = '';
    $('#view-cancel').hidden = true;
    $('#view-retry').hidden = true;
    $('#view-clone').hidden = true;
    $('#view-notify').hidden = true;
    $('#view-name').hidden = true;
    for (const sel of ['#dl-h5', '#dl-xdmf']) {
      const a = $(sel);
      a.removeAttribute('href');
      a.classList.add('disabled');
      a.setAttribute('aria-disabled', 'true');
      a.tabIndex = -1;
    }
    $('#view-meta').replaceChildren();
    $('#view-error').hidden = true;
    $('#frame-label').textContent = '';
    for (const c of [this.chartK, this.chartC, this.chartX]) c.setData([], [], 0, { message: 'loading…' });
    this.chartK.setMarks({ marks: [], levels: [] });
    this.chartK.setCursor(null);
  }

  // The daemon has no job of this id (404): said so, in place of the job's views.
  showMissing(id) {
    $('#view-title').textContent = `No job ${id}`;
    const st = $('#view-state');
    st.textContent = 'not found';
    st.className = 'state state-missing';
    $('#job-view').dataset.state = 'missing';
    this.grains.p = null;
    this.grains.message = 'no such job';
    this.grains.request();
    this.heatW.setGrid(null, 'no such job');
    this.heatE.setGrid(null, 'no such job');
    for (const c of [this.chartK, this.chartC, this.chartX]) c.setData([], [], 0, { message: 'no such job' });
    this.chartK.setMarks({ marks: [], levels: [] });
    this.chartK.setCursor(null);
    $('#series-note').textContent = '';
  }

  afterOpen(id) {
    if (this.id !== id) return;
    const j = jobs.get(id);
    if (!j) {
      if (missing.has(id)) this.showMissing(id);
      return;
    }
    if (TERMINAL.has(j.state)) this.loadSeries();
    if (this.mayHaveFrames(j)) this.loadFrame('latest');
    else this.noFrames(j);
    this.drawCharts();
  }

  // What the grain view says while the job has no frame to show.
  noFrames(j) {
    const msg = j && TERMINAL.has(j.state) ? `no frames (the job ${j.state} without one)` : 'no frames yet';
    this.grains.message = msg;
    this.grains.request();
    this.heatW.setGrid(null, msg);
    this.heatE.setGrid(null, msg);
    this.updateFrameLabel(0);
  }

  close() { this.pause(); this.id = null; }

  // Whether the job has a frame to ask for: one announced by a frame event, or it has ended
  // with frames (or with none known to be missing). Asking before the first frame is a 404.
  mayHaveFrames(j) {
    if (frameEntries.get(this.id)?.size) return true;
    if (!j || !TERMINAL.has(j.state)) return false;
    const f = j.summary && j.summary.frames;
    return f == null || (typeof f === 'number' ? f > 0 : true);
  }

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
      const j = jobs.get(id);
      if (this.mayHaveFrames(j)) this.loadFrame('latest');
      else this.noFrames(j);
    }
  }

  onPoll() {
    if (!this.id) return;
    const j = jobs.get(this.id);
    this.scheduleCharts();
    if (j && j.state === 'running' && this.follow && this.mayHaveFrames(j)) this.loadFrame('latest', true);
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
      if (id === this.id) { this.seriesMissing = true; this.drawCharts(); }
    }
  }

  xColumn() {
    const j = jobs.get(this.id);
    return j && j.scene === 'box_settle' ? 'time' : isElementScene(j) ? 'axial_strain' : 'u_over_h';
  }

  drawCharts() {
    const id = this.id;
    if (!id) return;
    const xcol = this.xColumn();
    const xl = xcol === 'time' ? 'time (s)' : xcol === 'axial_strain' ? 'axial strain (–)' : 'u/h (–)';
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
      this.kMarks(jobs.get(id));
      this.chartC.setData(x, C || [], C ? x.length : 0, { xLabel: xl });
      this.element.update(this, s, jobs.get(id));  // triaxial, biaxial: their own two charts
      const name = $('#series-select').value;
      const Y = name ? col(name) : null;
      const k = s.columns.indexOf(name);
      const unit = k >= 0 && s.units && s.units[k] && s.units[k] !== '-' ? ` (${s.units[k]})` : '';
      this.chartX.setData(x, Y || [], Y ? x.length : 0, { xLabel: xl, yLabel: name ? name + unit : '', message: 'pick a series' });
      $('#series-note').textContent = `${s.rows.length} samples`;
    } else {
      const h = histories.get(id);
      const n = h ? h.n : 0;
      // an ended job without rows: it says so, not that they are still to come
      const j = jobs.get(id);
      const ended = j && TERMINAL.has(j.state);
      const none = ended ? (this.seriesMissing || s ? `no K: the job ${j.state} before the wall moved` : 'loading…') : null;
      this.chartK.setData(h ? h.u : [], h ? h.K : [], n, { xLabel: xl, message: none || 'K appears once the wall moves' });
      this.kMarks(j);
      this.chartC.setData(h ? h.u : [], h ? h.C : [], n, { xLabel: xl, message: none ? none.replace('no K', 'no contacts') : 'contacts appear once the wall moves' });
      this.chartX.setData([], [], 0, { xLabel: xl, yLabel: '', message: ended ? (none || 'loading…').replace('no K', 'no series') : 'other series once the job has ended' });
      this.element.update(this, null, jobs.get(id));
      $('#series-note').textContent = n ? `live: ${n} progress samples` : '';
    }
  }

  // K_max at its u/h and the residual K (the summary's K_max, u_over_h_at_K_max, K_residual)
  kMarks(j) {
    const sm = (j && j.summary) || {};
    const fin = (v) => typeof v === 'number' && isFinite(v);
    this.chartK.setMarks({
      marks: fin(sm.K_max) && fin(sm.u_over_h_at_K_max) ? [{ x: sm.u_over_h_at_K_max, y: sm.K_max, label: `K_max ${fmtNum(sm.K_max)}` }] : [],
      levels: fin(sm.K_residual) ? [{ y: sm.K_residual, label: `residual K ${fmtNum(sm.K_residual)}` }] : [],
    });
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
    // the frame's u/h as a vertical line on the K chart (redraws that chart only when it moves)
    this.chartK.setCursor(e && this.xColumn() === 'u_over_h' ? e.u_over_h : null);
    const j = jobs.get(this.id);
    const none = j && TERMINAL.has(j.state) ? 'no frames' : 'no frames yet';
    $('#frame-label').textContent = this.latestFrame < 0 ? none : `frame ${f} of 0–${this.latestFrame}${uh}`;
    if (!this.playing) this.playButton();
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
    let done;
    this.frameDone = new Promise((r) => { done = r; });
    try {
      const p = await this.loader.load(id, 'particles', frame);
      if (seq !== this.loadingSeq || id !== this.id) return;
      const n = p.frame;
      if (frame === 'latest' && n === this.shownFrame) return;
      this.setLatestFrame(n);
      // the fields the frame's event names (when it came by one); else each is tried
      const known = frameEntries.get(id)?.get(n);
      const has = (kind) => !known || !Array.isArray(known.fields) || known.fields.includes(kind);
      const opt = (kind) => (has(kind) ? this.loader.load(id, kind, n).then((r) => r.data, () => null) : Promise.resolve(null));
      const [c, w, e, v] = await Promise.all([opt('contacts'), opt('rotation'), opt('void_ratio'), opt('vortices')]);
      if (seq !== this.loadingSeq || id !== this.id) return;
      this.shownFrame = n;
      const s = $('#frame-slider');
      if (Number(s.value) !== n && (this.follow || frame !== 'latest')) s.value = String(n);
      this.updateFrameLabel(n);
      const entry = frameEntries.get(id)?.get(n) || null;
      this.grains.setData({ particles: p.data, contacts: c, grid: e, entry, vortices: v });
      renderFrameMetrics($('#frame-metrics'), entry);
      if (!entry) this.loadFrameIndex(id, n);
      this.heatW.setGrid(w, 'no rotation grid in this frame');
      this.heatE.setGrid(e, 'no void-ratio grid in this frame');
      const nv = this.grains.vortices().length;
      $('#grain-info').textContent = `${p.data.n.toLocaleString()} grains · ${c ? c.m.toLocaleString() : 0} contacts${nv ? ` · ${nv} vortices` : ''}`;
    } catch (err) {
      if (seq !== this.loadingSeq || id !== this.id) return;
      if (err.status === 404) {
        if (this.shownFrame < 0) this.noFrames(jobs.get(id));
      } else toast(`Frame: ${err.message}`);
    } finally {
      if (seq === this.loadingSeq) this.loading = false;
      done();
    }
  }

  // The frames' index (frames/index.json: each frame's u/h and its analyses' figures) of a job
  // whose frame events this page did not see (opened after they came): once per job opened.
  async loadFrameIndex(id, n) {
    if (this.indexAsked === id) return;
    this.indexAsked = id;
    let index;
    try { index = await getJSON(`/jobs/${id}/frames`); } catch { return; }
    if (!Array.isArray(index) || id !== this.id) return;
    let m = frameEntries.get(id);
    if (!m) { m = new Map(); frameEntries.set(id, m); }
    for (const e of index) if (e && Number.isInteger(e.frame) && !m.has(e.frame)) m.set(e.frame, e);
    if (this.shownFrame === n) {
      renderFrameMetrics($('#frame-metrics'), m.get(n) || null);
      this.updateFrameLabel(n);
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

  // The job's normalised parameters, those that differ from the scene's defaults first (marked,
  // with the default beside them).
  renderParams(j) {
    const diff = paramDiff(j);
    if (!j.job || !diff || this.paramsOf === j.job) return;
    this.paramsOf = j.job;
    const changed = new Map(diff.map((d) => [d.pointer, d]));
    const fmt = (v) => (Array.isArray(v) ? v.join(', ') : typeof v === 'number' ? String(v) : v === '' ? '(empty)' : String(v));
    const rest = leaves(j.job).filter(([p]) => !changed.has(p) && !['/scene', '/name', '/tags', '/version'].includes(p));
    const rows = [
      ...diff.map((d) => el('tr', { class: 'changed', 'data-pointer': d.pointer }, el('th', { text: d.pointer }), el('td', { text: fmt(d.value) }),
        el('td', { class: 'default', text: `default ${d.default === undefined ? '–' : fmt(d.default)}` }))),
      ...rest.map(([p, v]) => el('tr', { 'data-pointer': p }, el('th', { text: p }), el('td', { text: fmt(v) }), el('td'))),
    ];
    $('#view-params').replaceChildren(el('tbody', {}, ...rows));
    $('#view-params-count').textContent = diff.length ? `${diff.length} changed: ${diff.slice(0, 4).map(fmtParam).join(' · ')}${diff.length > 4 ? ' …' : ''}` : 'the scene\'s defaults';
  }

  render() {
    const id = this.id;
    if (!id) return;
    const j = jobs.get(id);
    if (!j) return;
    $('#view-title').textContent = j.name ? j.name : `Job ${id}`;
    $('#view-title').title = `job ${id}`;
    $('#view-name').hidden = false;
    const nameLine = j.name ? `job ${id}` : '';
    if ($('#view-name-text').textContent !== nameLine) $('#view-name-text').textContent = nameLine;
    const tags = (j.tags || []).join(' ');
    if ($('#view-tags').dataset.tags !== tags) {
      $('#view-tags').dataset.tags = tags;
      $('#view-tags').replaceChildren(...(j.tags || []).map((t) => el('a', { class: 'tag', href: `#/?q=${encodeURIComponent(t)}`, text: t })));
    }
    const clone = $('#view-clone');
    clone.hidden = !j.job;
    clone.href = `#/submit?from=${id}`;
    const nb = $('#view-notify');
    nb.hidden = TERMINAL.has(j.state) || typeof Notification === 'undefined';
    nb.textContent = watching.has(id) ? 'Will notify' : 'Notify me';
    nb.setAttribute('aria-pressed', String(watching.has(id)));
    this.renderParams(j);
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
    const contacts = j.latest && j.latest.contacts != null ? Number(j.latest.contacts).toLocaleString() : '–';
    const element = isElementTest(j.scene);
    const meta = [
      ['scene', j.scene], ['phase', j.phase || '–'], ['step', j.step != null ? j.step.toLocaleString() : '–'],
      // an element test's progress is its axial strain and stresses, the earth pressure's u/h and K
      ...(element
        ? [['axial strain', fmtNum(j.latest && j.latest.axial_strain)],
           ['sigma_1 [kPa]', kPa(j.latest && j.latest.sigma_1)], ['sigma_3 [kPa]', kPa(j.latest && j.latest.sigma_3)]]
        : [['u/h', fmtNum(j.u_over_h)], ['K', fmtNum(j.latest && j.latest.K)]]),
      ['contacts', contacts],
      ['elapsed', fmtDuration(elapsedOf(j))], ['ETA', eta == null ? '–' : fmtDuration(eta)],
      ['particle-steps/s', pstepsOf(j)], ['attempts', String(j.attempts ?? '–')],
      ['created', fmtTime(j.created_at), j.created_at], ['finished', fmtTime(j.finished_at), j.finished_at],
      ['packing', packingOf(j)],
      // the scene's results, once the job has them (its summary)
      ...(element ? elementResults(j) : [
        ['K_max', summaryNum(j, 'K_max')], ['u/h at K_max', summaryNum(j, 'u_over_h_at_K_max')],
        // the benchmark's K_max (K averaged over 0.005 of u/h), the one K_error judges
        ['K_max averaged', summaryNum(j, 'K_max_averaged')],
        ['residual K', summaryNum(j, 'K_residual')], ['e0', summaryNum(j, 'e0')],
        ['contact fall', contactFall(j)],
        ['K_max averaged, quasi-static', kErrorOf(j, 'K_max')], ['residual K, quasi-static', kErrorOf(j, 'K_residual')]]),
    ];
    const dl = $('#view-meta');
    if (dl.childElementCount !== meta.length) {
      dl.replaceChildren(...meta.map(([k]) => el('div', {}, el('dt', { text: k }), el('dd'))));
    }
    meta.forEach(([, v, title], k) => {
      const dd = dl.children[k].lastChild;
      if (dd.textContent !== v) dd.textContent = v;
      const t = title ? `${title} (UTC)` : '';
      if (dd.title !== t) dd.title = t;
    });
    const err = $('#view-error');
    err.hidden = !j.error;
    err.textContent = j.error ? `Error: ${j.error}` : '';
    this.kMarks(j);
    if (j.summary && !$('#view-summary').childElementCount) {
      // every value of the summary, nested names dotted, as a table; the JSON below it
      const rows = flatten(j.summary).map(([k, v]) => el('tr', {}, el('th', { text: k }), el('td', { text: v })));
      $('#view-summary').append(el('table', { class: 'summary-table' }, el('tbody', {}, ...rows)),
        el('details', {}, el('summary', { text: 'JSON' }), el('pre', { text: JSON.stringify(j.summary, null, 2) })));
    }
  }
}

const PLAY_MS = 500;   // the frames' pace while playing [ms per frame]

// Where the job's settled packing came from (the summary's settled_packing, or while the job
// runs the progress event that announced a reuse): 'reused from job ID', 'settled here'.
function packingOf(j) {
  const sp = (j.summary && j.summary.settled_packing) || (j.latest && j.latest.settled_packing);
  if (!sp) return '–';
  if (sp.reused) return `reused from job ${sp.from_job}`;
  return sp.stored ? 'settled here (cached for reuse)' : 'settled here';
}

// A K of the summary with what is known of its error (the summary's K_error, api/k_error.h):
// 'value → quasi-static estimate [95% interval] (bias, packing scatter)', or why none is known.
function kErrorOf(j, metric) {
  const ke = j.summary && j.summary.K_error;
  if (!ke) return '–';
  if (!ke.applies) return 'no measured error for this setting';
  const m = ke[metric];
  if (!m || m.value == null) return '–';
  const iv = m.interval_95 || [];
  return `${fmtNum(m.value)} → ${fmtNum(m.quasi_static)} [${fmtNum(iv[0])}, ${fmtNum(iv[1])}] ` +
    `(bias ${m.bias_pct >= 0 ? "+" : ""}${m.bias_pct}%, packing scatter ${m.packing_scatter_pct}%` +
    (m.limit_uncertainty_pct != null ? `, limit known to ${m.limit_uncertainty_pct}%)` : ')');
}

// The throughput: live while the job runs, the run's own (its summary) once it has ended.
function pstepsOf(j) {
  const v = TERMINAL.has(j.state) && j.summary && j.summary.particle_steps_per_s != null
    ? j.summary.particle_steps_per_s : j.particle_steps_per_s;
  return v ? Math.round(v).toLocaleString() : '–';
}

// The element-test scenes (api/scene_element_test_driver.cc), whose summary is element_test.
function isElementTest(scene) { return scene === 'triaxial' || scene === 'biaxial'; }

function kPa(v) { return typeof v === 'number' && Number.isFinite(v) ? fmtNum(v / 1000) : '–'; }

// An element test's header figures: its summary's element_test block (friction and dilatancy
// angles in degrees, void ratios, Rankine's K_p of the angles).
function elementResults(j) {
  const b = (j.summary && j.summary.element_test) || {};
  const num = (v, unit = '') => (typeof v === 'number' && Number.isFinite(v) ? `${fmtNum(v)}${unit}` : '–');
  const kp = b.K_p_rankine || {};
  return [
    ['phi peak', num(b.phi_peak_deg, '°')], ['phi residual', num(b.phi_residual_deg, '°')],
    ['dilatancy at peak', num(b.dilatancy_deg_at_peak, '°')], ['axial strain at peak', num(b.axial_strain_at_peak)],
    ['e0', num(b.e0)], ['e at the end', num(b.e_end)],
    ['K_p (Rankine) peak / residual', kp.phi_peak != null ? `${num(kp.phi_peak)} / ${num(kp.phi_residual)}` : '–'],
  ];
}

// A number of the summary, or '–' before the job has one.
function summaryNum(j, key) {
  const v = j.summary && j.summary[key];
  return typeof v === 'number' ? fmtNum(v) : '–';
}

// The fall of the grain contacts over the push, (start - end) / start, as the paper reports it.
function contactFall(j) {
  const s = j.summary;
  if (!s || !(s.contacts_start > 0) || typeof s.contacts_end !== 'number') return '–';
  return `${fmtNum(100 * (s.contacts_start - s.contacts_end) / s.contacts_start)}% (${Number(s.contacts_start).toLocaleString()} → ${Number(s.contacts_end).toLocaleString()})`;
}

// [name, text] for every leaf of a summary, nested objects' names joined by dots: counts with
// thousands separators, other numbers to 5 significant digits, arrays and strings as text.
function flatten(obj, prefix = '', out = []) {
  for (const [k, v] of Object.entries(obj || {})) {
    const name = prefix ? `${prefix}.${k}` : k;
    if (v && typeof v === 'object' && !Array.isArray(v)) flatten(v, name, out);
    else if (typeof v === 'number') out.push([name, Number.isInteger(v) ? v.toLocaleString() : fmtNum(v, 5)]);
    else out.push([name, Array.isArray(v) ? JSON.stringify(v) : String(v)]);
  }
  return out;
}
