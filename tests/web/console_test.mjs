// console_test.mjs: end-to-end test of the browser console (web/) in headless Chromium.
//
//   node tests/web/console_test.mjs [DEMD_BIN] [OUT_DIR]
//   (or DEMD_BIN=... DEMD_WEB_TEST_OUT=... node tests/web/console_test.mjs)
//
// Starts demd on a free loopback port with a temporary data folder, drives the page through
// playwright-core with the system's /usr/bin/chromium (never a downloaded browser), and saves
// screenshots under OUT_DIR. Exits 0 when every check passes, 1 when one fails, 77 (skipped)
// when chromium, playwright-core or the demd binary is missing.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const REPO = path.resolve(HERE, '../..');
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const DEMD = process.argv[2] || process.env.DEMD_BIN || path.join(REPO, 'build-web/server/demd');
const OUT = path.resolve(process.argv[3] || process.env.DEMD_WEB_TEST_OUT || path.join(path.dirname(path.dirname(DEMD)), 'web-test'));
const WEB = process.env.DEMD_WEB_DIR || path.join(REPO, 'web');
const DEADLINE_MS = 170_000;

function skip(why) { console.log(`SKIP: ${why}`); process.exit(77); }
if (!fs.existsSync(CHROMIUM)) skip(`no ${CHROMIUM} (apt-get install -y chromium)`);
if (!fs.existsSync(DEMD)) skip(`no demd binary at ${DEMD} (pass it as argv[1] or DEMD_BIN)`);
let chromium;
try {
  ({ chromium } = await import('playwright-core'));
} catch {
  skip('playwright-core is not installed (cd tests/web && npm install)');
}

// ---- tiny runner --------------------------------------------------------------------------
let passed = 0, failed = 0;
const failures = [];
async function check(name, fn) {
  const t0 = Date.now();
  try {
    await fn();
    passed++;
    console.log(`ok - ${name} (${Date.now() - t0} ms)`);
  } catch (e) {
    failed++;
    failures.push(name);
    console.log(`not ok - ${name}: ${e && e.message ? e.message.split('\n')[0] : e}`);
    // what the page showed then, for the one who reads the failure
    try { await page.screenshot({ path: path.join(OUT, `failed-${failed}.png`) }); } catch { /* no page */ }
  }
}
function assert(cond, msg) { if (!cond) throw new Error(msg); }

// ---- demd ---------------------------------------------------------------------------------
function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => resolve(p)); });
  });
}

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'demd-web-test-'));
fs.mkdirSync(OUT, { recursive: true });
const port = await freePort();
const base = `http://127.0.0.1:${port}`;
const demdLog = fs.openSync(path.join(OUT, 'demd.log'), 'w');
const demd = spawn(DEMD, ['--listen', `127.0.0.1:${port}`, '--data', path.join(tmp, 'data'), '--web', WEB,
  '--workers', '2', '--threads-per-job', '1'], { stdio: ['ignore', demdLog, demdLog] });
let demdExit = null;
demd.on('exit', (code, sig) => { demdExit = code ?? sig; });

let context = null;
async function cleanup() {
  try { if (context) await context.close(); } catch { /* already gone */ }
  if (demdExit === null) {
    demd.kill('SIGTERM');
    await new Promise((r) => { const t = setTimeout(() => { demd.kill('SIGKILL'); r(); }, 5000); demd.once('exit', () => { clearTimeout(t); r(); }); });
  }
  fs.rmSync(tmp, { recursive: true, force: true });
}
const watchdog = setTimeout(async () => {
  console.log(`not ok - the test ran past ${DEADLINE_MS / 1000} s`);
  console.log(`${passed} passed, ${failed + 1} failed`);
  await cleanup();
  process.exit(1);
}, DEADLINE_MS);

async function api(method, p, body) {
  const r = await fetch(base + '/api/v1' + p, { method, headers: body ? { 'Content-Type': 'application/json' } : {}, body: body ? JSON.stringify(body) : undefined });
  const text = await r.text();
  return { status: r.status, data: text ? JSON.parse(text) : null };
}

for (let i = 0; ; i++) {
  try { if ((await fetch(base + '/api/v1/health')).ok) break; } catch { /* not yet */ }
  if (demdExit !== null || i > 100) { console.log(`demd did not start (exit ${demdExit}); see ${OUT}/demd.log`); await cleanup(); process.exit(1); }
  await new Promise((r) => setTimeout(r, 100));
}

// ---- browser ------------------------------------------------------------------------------
const profile = fs.mkdtempSync(path.join(tmp, 'chromium-'));
context = await chromium.launchPersistentContext(profile, {
  executablePath: CHROMIUM,
  headless: true,
  viewport: { width: 1400, height: 1000 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const pageErrors = [];
const page = context.pages()[0] || await context.newPage();
page.on('pageerror', (e) => pageErrors.push(e.message));
page.on('console', (m) => { if (m.type() === 'error') console.log(`  [page console] ${m.text()}`); });
page.setDefaultTimeout(30_000);
const shot = (name, p = page) => p.screenshot({ path: path.join(OUT, name), fullPage: false });

// Non-background pixels of a canvas (background: white; near-white counts as background).
const inkPixels = (sel, p = page) => p.evaluate((s) => {
  const c = document.querySelector(s);
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let k = 0; k < d.length; k += 4) if (d[k] < 235 || d[k + 1] < 235 || d[k + 2] < 235) n++;
  return n;
}, sel);
// Pixels of a canvas close to an RGB colour.
const colourPixels = (sel, rgb, tol = 40) => page.evaluate(([s, [r, g, b], t]) => {
  const c = document.querySelector(s);
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let k = 0; k < d.length; k += 4) if (Math.abs(d[k] - r) + Math.abs(d[k + 1] - g) + Math.abs(d[k + 2] - b) < t) n++;
  return n;
}, [sel, rgb, tol]);

const inp = (ptr) => `#form-root :is(input, select)[data-pointer="${ptr}"]`;
const QUICK = {
  '/params/count': '400', '/params/d50': '0.005', '/params/length': '0.1', '/params/height': '0.06',
  '/params/wall_velocity': '0.05', '/params/u_over_h_end': '0.06', '/params/settle_max_time': '0.3',
  '/output/frames_at': '0.02', '/output/frame_every': '0.02', '/numerics/threads': '1',
};
async function fillForm(values) {
  await page.goto(`${base}/#/submit`);
  await page.waitForSelector('#submit-job');
  await page.click('#form-root button:text("Reset to defaults")');
  await page.$$eval('#form-root details.group:not(.preview)', (ds) => ds.forEach((d) => { d.open = true; }));
  for (const [ptr, v] of Object.entries(values)) await page.fill(inp(ptr), v);
}

let quickId = null;

await check('page loads, the form is generated from /api/v1/scenes and the event stream opens', async () => {
  await page.goto(base + '/');
  await page.waitForSelector('#conn[data-state="sse"]', { timeout: 10_000 });
  await page.waitForSelector('#scene-select option[value="earth_pressure"]', { state: 'attached' });
  const nFields = await page.locator('#form-root .field').count();
  const scenes = (await api('GET', '/scenes')).data.scenes;
  const ep = scenes.find((s) => s.name === 'earth_pressure');
  assert(nFields === ep.fields.filter((f) => f.pointer !== '/version').length, `form has ${nFields} fields`);
  const hint = await page.textContent('.field[data-pointer="/params/d50"] .hint');
  assert(/default 0\.005 m/.test(hint) && /0\.0001/.test(hint), `d50 hint shows default, unit and range: ${hint}`);
  // the d50 presets fill d50 and count
  await page.click('button[data-preset="d50_2mm"]');
  assert(await page.inputValue(inp('/params/d50')) === '0.002', 'preset sets d50');
  assert(await page.inputValue(inp('/params/count')) === '15600', 'preset sets count');
  assert(await page.inputValue(inp('/params/preset')) === 'd50_2mm', 'preset select follows');
  // an accuracy preset fills its settings and shows its measured error (from GET /scenes)
  await page.$$eval('#form-root details.group', (ds) => ds.forEach((d) => { d.open = true; }));
  await page.selectOption(inp('/numerics/preset'), 'fast');
  const fast = ep.accuracy_presets.fast;
  assert(await page.inputValue(inp('/params/wall_velocity')) === String(fast.wall_velocity), 'fast sets the wall velocity');
  assert(await page.inputValue(inp('/numerics/dt_safety')) === String(fast.dt_safety), 'fast sets dt_safety');
  const note = await page.textContent('.field[data-pointer="/numerics/preset"] .accuracy-note');
  assert(note.includes(`+${fast.error.K_max_pct}%`), `the preset's measured error is shown: ${note}`);
  assert(note.includes(`against the quasi-static limit (${fast.error.against_limit.seeds} packings) K_max +${fast.error.against_limit.K_max_pct}%`),
    `the error against the limit is shown: ${note}`);
  assert(note.includes(`d50 = 2 mm (${fast.error.at_d50_2mm.seeds} packing`) && note.includes(`K_max +${fast.error.at_d50_2mm.K_max_pct}%, residual K +${fast.error.at_d50_2mm.K_residual_pct}%`),
         `and its error at d50 = 2 mm: ${note}`);
});

await check('submit a small earth-pressure job through the form; its bar reaches 100% from the event stream', async () => {
  await fillForm(QUICK);
  await page.click('#submit-job');
  await page.waitForURL(/#\/job\/[0-9a-f]+/);
  quickId = page.url().split('/').pop();
  // the job opens at its top: its title and bar on screen, not the form's scroll position
  await page.waitForSelector('#view-title');
  const top = await page.evaluate(() => ({ y: window.scrollY, t: document.querySelector('#view-title').getBoundingClientRect().top }));
  assert(top.y === 0 && top.t >= 0 && top.t < 300, `the job view opened scrolled: scrollY ${top.y}, title at ${top.t} px`);
  const bar = `li.job[data-id="${quickId}"] .bar`;
  await page.waitForSelector(bar);
  const seen = new Set();
  const t0 = Date.now();
  for (;;) {
    const v = await page.getAttribute(bar, 'aria-valuenow');
    seen.add(v);
    if (v === '100') break;
    assert(Date.now() - t0 < 60_000, `progress stuck at ${v}%`);
    await page.waitForTimeout(100);
  }
  await page.waitForSelector(`li.job[data-id="${quickId}"][data-state="succeeded"]`, { timeout: 10_000 });
  const stats = await page.evaluate(() => window.demdConsole.stats);
  assert(stats.transport === 'sse' && stats.polls === 0, `updates came by ${stats.transport} (${stats.polls} polls)`);
  assert(stats.progressEvents > 0, 'no progress events arrived');
  const nums = [...seen].filter((v) => v !== null).map(Number);
  assert(nums.every((v, k) => k === 0 || v >= nums[k - 1]), `the bar went backwards: ${nums.join(' ')}`);
  const mid = [...seen].filter((v) => v !== null && Number(v) > 0 && Number(v) < 100);
  assert(mid.length > 0, `no intermediate progress seen (${[...seen].join(',')})`);
  console.log(`  progress values seen: ${[...seen].join(' ')}; ${stats.progressEvents} progress events`);
  // the open job view drew K and contacts live from the same events
  const live = await page.evaluate((id) => { const h = window.demdConsole.histories.get(id); return h ? h.n : 0; }, quickId);
  assert(live > 0, 'no live K samples were recorded from progress events');
  const rowText = await page.textContent(`li.job[data-id="${quickId}"]`);
  assert(/K \d/.test(rowText), `the row shows K: ${rowText}`);
  assert(/\d+:\d\d/.test(rowText), `the row shows the elapsed time: ${rowText}`);
});

await check('the finished job shows K and contacts against u/h, the grains and the heat maps', async () => {
  await page.goto(`${base}/#/job/${quickId}`);
  await page.waitForSelector('#view-state.state-succeeded');
  await page.waitForFunction(() => /samples/.test(document.querySelector('#series-note').textContent));
  await page.waitForFunction(() => /grains/.test(document.querySelector('#grain-info').textContent));
  await page.waitForTimeout(300);
  const kLine = await colourPixels('#chart-k', [0xc0, 0x39, 0x2b]);
  const cLine = await colourPixels('#chart-c', [0x1f, 0x5f, 0xbf]);
  const grains = await inkPixels('#grain-canvas');
  const heatW = await inkPixels('#heat-rotation');
  const heatE = await inkPixels('#heat-void');
  console.log(`  K line ${kLine} px, contacts line ${cLine} px, grain view ${grains} px, heat maps ${heatW} / ${heatE} px`);
  assert(kLine > 100, `the K chart has ${kLine} line pixels`);
  assert(cLine > 100, `the contacts chart has ${cLine} line pixels`);
  assert(grains > 5000, `the grain view has ${grains} non-background pixels`);
  assert(heatE > 1000, `the void-ratio map has ${heatE} non-background pixels`);
  // the void-ratio scale: the 2nd and 98th percentiles of the non-empty cells, written on it
  const sc = await page.evaluate(() => {
    const h = window.demdConsole.view.heatE, g = h.grid;
    const v = [];
    for (let k = 0; k < g.values.length; k++) if (isFinite(g.values[k]) && !(g.counts && g.counts[k] === 0)) v.push(g.values[k]);
    v.sort((a, b) => a - b);
    return { lo: h.lo, hi: h.hi, text: h.limitText, v };
  });
  const q = (p) => { const f = p * (sc.v.length - 1), i = Math.floor(f); return sc.v[i] + ((sc.v[i + 1] ?? sc.v[i]) - sc.v[i]) * (f - i); };
  assert(sc.v.length >= 10, `the void-ratio grid has ${sc.v.length} cells with grains`);
  assert(Math.abs(sc.lo - q(0.02)) < 1e-9 && Math.abs(sc.hi - q(0.98)) < 1e-9, `scale ${sc.lo}..${sc.hi}, percentiles ${q(0.02)}..${q(0.98)}`);
  assert(sc.hi < sc.v[sc.v.length - 1] && sc.lo > sc.v[0], `the scale is the grid's min/max (${sc.lo}..${sc.hi})`);
  assert(sc.text.every((t, k) => Math.abs(Number(t) - [sc.lo, sc.hi][k]) <= 0.01 * Math.abs([sc.lo, sc.hi][k])), `limits written: ${sc.text}`);
  // hovering a cell reads out its position (m) and value
  const hb = await page.locator('#heat-void').boundingBox();
  await page.locator('#heat-void').hover({ position: { x: hb.width * 0.4, y: hb.height * 0.5 } });
  await page.waitForFunction(() => /^x -?[\d.e-]+ m, y -?[\d.e-]+ m · e (no grains|-?[\d.]+)/.test(document.querySelector('#heat-void + .heat-hover').textContent), null, { timeout: 3000 });
  const info = await page.textContent('#grain-info');
  const n = Number((/([\d,]+) grains/.exec(info) || [0, '0'])[1].replace(/,/g, ''));
  assert(n > 50 && n <= 400, `grain info: ${info}`);
  // other series on demand
  await page.selectOption('#series-select', 'kinetic_energy');
  await page.waitForTimeout(200);
  assert(await colourPixels('#chart-x', [0x2c, 0x7a, 0x3f]) > 50, 'the selected series is drawn');
  // downloads
  const h5 = await page.getAttribute('#dl-h5', 'href');
  const xdmf = await page.getAttribute('#dl-xdmf', 'href');
  assert(h5 === `/api/v1/jobs/${quickId}/result` && xdmf === `/api/v1/jobs/${quickId}/result?format=xdmf`, `download links ${h5} ${xdmf}`);
  const r = await fetch(base + xdmf);
  assert(r.ok && (await r.text()).includes('Xdmf'), 'the XDMF download works');
  // the frame slider steps through frames
  const max = Number(await page.getAttribute('#frame-slider', 'max'));
  assert(max >= 1, `frames 0..${max}`);
  const cursorAt = () => page.evaluate(() => {
    const c = window.demdConsole.view.chartK;
    return { x: c.cursor, px: c.drawn && c.drawn.cursor, label: document.querySelector('#frame-label').textContent };
  });
  const uhOf = (label) => Number((/u\/h = ([-\d.e]+)/.exec(label) || [0, NaN])[1]);
  const c0 = await cursorAt();
  await page.click('#frame-prev');
  await page.waitForFunction((m) => document.querySelector('#frame-label').textContent.startsWith(`frame ${m - 1} `), max);
  await page.waitForTimeout(100);
  const c1 = await cursorAt();
  for (const c of [c0, c1]) assert(Math.abs(c.x - uhOf(c.label)) <= 0.01 * Math.abs(c.x) + 1e-12, `the K chart's frame line at u/h ${c.x}, the slider at "${c.label}"`);
  assert(c1.x < c0.x && c1.px < c0.px, `the frame line follows the slider back (${c0.x} at ${c0.px} px -> ${c1.x} at ${c1.px} px)`);
  await shot('job.png');
  await page.evaluate(() => document.querySelector('#chart-k').scrollIntoView({ block: 'center' }));
  await page.locator('#chart-k').screenshot({ path: path.join(OUT, 'job-k.png') });
  // the paper's results as numbers in the header, the summary as a table
  const sum = (await api('GET', `/jobs/${quickId}`)).data.summary;
  // the K chart marks K_max at its u/h and the residual K; this short push ends before the
  // residual window (u/h 0.10-0.15), so that level is checked with a residual K added to it
  const km = await page.evaluate(() => { const c = window.demdConsole.view.chartK; return { marks: c.marks, levels: c.levels, drawn: c.drawn }; });
  assert(km.marks.length === 1 && km.marks[0].x === sum.u_over_h_at_K_max && km.marks[0].y === sum.K_max && km.drawn.marks.length === 1,
    `K_max mark ${JSON.stringify(km.marks)} for ${sum.K_max} at ${sum.u_over_h_at_K_max}`);
  assert(typeof sum.K_residual === 'number' ? km.levels[0].y === sum.K_residual : km.levels.length === 0, `residual level ${JSON.stringify(km.levels)} for ${sum.K_residual}`);
  const lv = await page.evaluate((s) => new Promise((resolve) => {
    const v = window.demdConsole.view, c = v.chartK;
    v.kMarks({ summary: { ...s, K_residual: s.K_max / 2 } });
    requestAnimationFrame(() => requestAnimationFrame(() => { const r = { levels: c.levels, py: c.drawn.levels, mark: c.drawn.marks[0] }; v.kMarks({ summary: s }); resolve(r); }));
  }), sum);
  assert(lv.levels.length === 1 && lv.levels[0].y === sum.K_max / 2 && lv.py.length === 1 && lv.py[0] > lv.mark[1],
    `residual level drawn below K_max: ${JSON.stringify(lv)}`);
  const meta = await page.textContent('#view-meta');
  assert(meta.includes('K_max') && /contact fall\s*-?\d/.test(meta), `the header lacks K_max or the contact fall: ${meta}`);
  const kRow = await page.$$eval('#view-summary table.summary-table tr', (trs) =>
    trs.map((tr) => [tr.firstChild.textContent, tr.lastChild.textContent]).find(([k]) => k === 'K_max'));
  assert(kRow && Math.abs(Number(kRow[1]) - sum.K_max) <= 0.01 * Math.abs(sum.K_max), `the summary table's K_max: ${kRow}`);
});

await check('each frame lists its shear zones, force chains and vortices, also on a page that saw none of its frame events', async () => {
  await page.reload();  // a fresh page: the frames' figures must come from the frames' index
  await page.goto(`${base}/#/job/${quickId}`);
  await page.waitForSelector('#view-state.state-succeeded');
  await page.waitForSelector('#frame-metrics:not([hidden])', { timeout: 10_000 });
  const index = (await api('GET', `/jobs/${quickId}/frames`)).data;
  assert(Array.isArray(index) && index.length > 1, `the frames' index: ${JSON.stringify(index).slice(0, 80)}`);
  const shown = async () => Number((/^frame (\d+)/.exec(await page.textContent('#frame-label')) || [0, -1])[1]);
  const agrees = async (f) => {
    const sh = index.find((e) => e.frame === f).shear;
    const text = await page.textContent('#frame-metrics');
    assert(text.includes('curved zone') && text.includes('radial zone') && text.includes('rotation ridges'), `frame ${f}: ${text}`);
    const chains = `force chains${sh.force_chains.count.toLocaleString()} · ${sh.force_chains.grains_in_chains.toLocaleString()} grains`;
    assert(text.includes(chains), `frame ${f}: "${chains}" not in "${text}"`);
    assert(text.includes(`vortices${sh.vortices.count.toLocaleString()} (`), `frame ${f}: vortices of ${JSON.stringify(sh.vortices)} not in "${text}"`);
    const incl = `${sh.curved.inclination_deg.toFixed(1)}°`;
    assert(text.includes(incl), `frame ${f}: the curved zone's ${incl} not in "${text}"`);
  };
  const f0 = await shown();
  assert(f0 >= 1, `shown frame ${f0}`);
  await agrees(f0);
  await page.click('#frame-prev');
  await page.waitForFunction((m) => document.querySelector('#frame-label').textContent.startsWith(`frame ${m - 1} `), f0);
  await page.waitForFunction((m) => window.demdConsole.view.shownFrame === m - 1, f0);
  await agrees(f0 - 1);
});

await check('colour modes, force network, fluctuation arrows, zoom and pan redraw the grain view', async () => {
  const before = await page.evaluate(() => window.demdConsole.view.grains.draws);
  for (const mode of ['void', 'speed', 'rotation']) {
    await page.selectOption('#color-mode', mode);
    await page.waitForTimeout(100);
    assert(await inkPixels('#grain-canvas') > 5000, `mode ${mode} draws grains`);
  }
  await page.check('#ov-forces');
  await page.waitForTimeout(100);
  const green = await colourPixels('#grain-canvas', [0x2c, 0xa0, 0x2c], 60);
  const red = await colourPixels('#grain-canvas', [0xd6, 0x27, 0x28], 60);
  assert(green + red > 20, `force network drawn (${red} red, ${green} green px)`);
  await page.uncheck('#ov-forces');
  // vortices: off by default (the overlay and its checkbox), drawn in magenta/violet when ticked
  assert(await page.evaluate(() => window.demdConsole.view.grains.overlays.vortices) === false, 'vortices on by default');
  assert(!(await page.isChecked('#ov-vortices')), 'the vortices checkbox is ticked by default');
  const magenta = [0xe0, 0x11, 0x9d];
  assert(await colourPixels('#grain-canvas', magenta, 60) === 0, 'vortex colour drawn while the overlay is off');
  await page.evaluate(() => {   // a small job may find none: give it one clockwise vortex at its centre
    const g = window.demdConsole.view.grains;
    if (!g.vortices().length) {
      const [x0, y0, x1, y1] = g.bounds;
      g.vortexList = [{ x: (x0 + x1) / 2, y: (y0 + y1) / 2, radius: (y1 - y0) / 4, sense: 'clockwise' }];
    }
  });
  await page.check('#ov-vortices');
  await page.waitForTimeout(100);
  const vortexPx = await colourPixels('#grain-canvas', magenta, 60) + await colourPixels('#grain-canvas', [0x8e, 0x44, 0xff], 60);
  assert(vortexPx > 20, `vortices drawn when ticked (${vortexPx} px)`);
  await page.uncheck('#ov-vortices');
  await page.check('#ov-arrows');
  await page.waitForTimeout(100);
  assert(await colourPixels('#grain-canvas', [0x0b, 0x3d, 0x91], 60) > 20, 'fluctuation arrows drawn');
  const box = await page.locator('#grain-canvas').boundingBox();
  const s0 = await page.evaluate(() => window.demdConsole.view.grains.scale);
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.wheel(0, -400);
  await page.waitForTimeout(100);
  const s1 = await page.evaluate(() => window.demdConsole.view.grains.scale);
  assert(s1 > s0 * 1.3, `wheel zooms in (${s0} -> ${s1})`);
  const tx0 = await page.evaluate(() => window.demdConsole.view.grains.tx);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 80, box.y + box.height / 2, { steps: 4 });
  await page.mouse.up();
  const tx1 = await page.evaluate(() => window.demdConsole.view.grains.tx);
  assert(Math.abs(tx1 - tx0 - 80) < 2, `drag pans (${tx0} -> ${tx1})`);
  await page.dblclick('#grain-canvas');
  await page.uncheck('#ov-arrows');
  const after = await page.evaluate(() => window.demdConsole.view.grains.draws);
  assert(after > before, 'redrawn');
});

await check('62,600 grains and 120,000 contacts draw in one batched pass without stutter', async () => {
  const r = await page.evaluate(async () => {
    const { GrainView } = await import('/grains.js');
    const c = document.createElement('canvas');
    c.style.cssText = 'width:1000px;height:500px;position:fixed;left:0;top:0;';
    document.body.append(c);
    const n = 62600, m = 120000;
    const P = { n, id: new Int32Array(n), x: new Float32Array(n), y: new Float32Array(n), r: new Float32Array(n),
      vx: new Float32Array(n), vy: new Float32Array(n), omega: new Float32Array(n), dx: new Float32Array(n), dy: new Float32Array(n) };
    const cols = 313;
    for (let k = 0; k < n; k++) {
      P.id[k] = k; P.x[k] = (k % cols) * 0.001 + 0.0005; P.y[k] = Math.floor(k / cols) * 0.001 + 0.0005;
      P.r[k] = 0.0004 + 0.0001 * Math.sin(k); P.omega[k] = 60 * Math.sin(k * 0.37); P.vx[k] = Math.cos(k); P.vy[k] = Math.sin(k);
      P.dx[k] = 1e-5 * Math.cos(k * 0.1); P.dy[k] = 1e-5 * Math.sin(k * 0.1);
    }
    const C = { m, i: new Int32Array(m), j: new Int32Array(m), fn: new Float32Array(m), mean: 1 };
    for (let k = 0; k < m; k++) { C.i[k] = k % n; C.j[k] = (k + 1) % n; C.fn[k] = 1 + Math.sin(k); }
    const v = new GrainView(c, null);
    v.setData({ particles: P, contacts: C });
    const time = (f) => { const t = []; for (let k = 0; k < 5; k++) { const t0 = performance.now(); f(); t.push(performance.now() - t0); } t.sort((a, b) => a - b); return t[2]; };
    const discs = time(() => v.draw());
    v.overlays.forces = true; const forces = time(() => v.draw());
    v.overlays.forces = false; v.overlays.arrows = true; const arrows = time(() => v.draw());
    v.overlays.arrows = false; v.zoomAt(500, 250, 8); const zoomed = time(() => v.draw());
    c.remove();
    return { discs, forces, arrows, zoomed };
  });
  console.log(`  median draw: discs ${r.discs.toFixed(1)} ms, +forces ${r.forces.toFixed(1)} ms, +arrows ${r.arrows.toFixed(1)} ms, zoomed x8 ${r.zoomed.toFixed(1)} ms (software rendering)`);
  assert(r.discs < 400 && r.zoomed < 100, `draws too slow: ${JSON.stringify(r)}`);
});

await check('an invalid value (d50 = -1) shows the server\'s message beside that field', async () => {
  const before = (await api('GET', '/jobs')).data.jobs.length;
  await fillForm({ '/params/d50': '-1', '/numerics/damping': '2' });
  await page.click('#submit-job');
  const err = page.locator('.field[data-pointer="/params/d50"] .field-error');
  await err.waitFor({ state: 'visible' });
  const msg = await err.textContent();
  assert(/must be in \[0\.0001, 0\.05\] m/.test(msg), `d50 error: ${msg}`);
  // the error sits right under that field's input, not somewhere else
  const inRow = await page.evaluate(() => {
    const input = document.querySelector('.field[data-pointer="/params/d50"] input');
    const e = document.querySelector('.field[data-pointer="/params/d50"] .field-error');
    return input.closest('.field') === e.closest('.field') && input.getAttribute('aria-invalid') === 'true';
  });
  assert(inRow, 'error and input share the field');
  // a field in a collapsed group is opened and marked too
  const damp = await page.textContent('.field[data-pointer="/numerics/damping"] .field-error');
  assert(/must be in/.test(damp), `damping error: ${damp}`);
  assert(await page.locator('.field[data-pointer="/numerics/damping"]').isVisible(), 'the numerics group is open');
  assert(/2 problems/.test(await page.textContent('.form-errors')), 'the summary counts the problems');
  assert((await page.locator('.field-error:visible').count()) === 2, 'only the two bad fields are marked');
  await shot('invalid.png');
  const after = (await api('GET', '/jobs')).data.jobs.length;
  assert(after === before, 'no job was created');
  // fixing the value clears its message
  await page.fill(inp('/params/d50'), '0.005');
  assert(!(await err.isVisible()), 'editing clears the message');
});

await check('cancel a running job from the list; its state changes to cancelled; retry and cancel again', async () => {
  await fillForm({ '/numerics/threads': '1' });   // the default job: 2600 grains, runs for minutes
  await page.click('#submit-job');
  await page.waitForURL(/#\/job\/[0-9a-f]+/);
  const id = page.url().split('/').pop();
  const row = `li.job[data-id="${id}"]`;
  await page.waitForSelector(`${row}[data-state="running"]`, { timeout: 20_000 });
  await page.waitForFunction((s) => Number(document.querySelector(s).getAttribute('aria-valuenow')) > 0, `${row} .bar`, { timeout: 20_000 });
  await page.click(`${row} button.cancel`);
  await page.waitForSelector(`${row}[data-state="cancelled"]`, { timeout: 20_000 });
  assert(await page.isVisible(`${row} button.retry`), 'a cancelled job offers retry');
  assert(!(await page.isVisible(`${row} button.cancel`)), 'and no cancel');
  await page.waitForSelector('#view-state.state-cancelled');
  const j = (await api('GET', `/jobs/${id}`)).data;
  assert(j.state === 'cancelled', `server says ${j.state}`);
  // retry brings it back (a second attempt); the view's own cancel button stops it again
  await page.click(`${row} button.retry`);
  await page.waitForSelector(`${row}:is([data-state="queued"], [data-state="running"])`);
  assert((await api('GET', `/jobs/${id}`)).data.attempts === 2, 'retry made a second attempt');
  await page.waitForSelector(`${row}[data-state="running"]`, { timeout: 20_000 });
  await page.click('#view-cancel');
  await page.waitForSelector(`${row}[data-state="cancelled"]`, { timeout: 20_000 });
  await page.goto(`${base}/#/`);
  await page.waitForSelector(`${row}[data-state="cancelled"]`);
  await shot('jobs.png');
});

await check('when the event stream drops, the page falls back to polling', async () => {
  const p2 = await context.newPage();
  p2.on('pageerror', (e) => pageErrors.push(e.message));
  await p2.route('**/api/v1/events**', (route) => route.abort());
  await p2.goto(base + '/');
  await p2.waitForSelector('#conn[data-state="polling"]', { timeout: 10_000 });
  const r = await api('POST', '/jobs', { scene: 'earth_pressure', params: { count: 300, d50: 0.005, length: 0.1, height: 0.06, wall_velocity: 0.2, u_over_h_end: 0.03, settle_max_time: 0.2 }, output: { frames_at: [], frame_every: 0 }, numerics: { threads: 1 } });
  assert(r.status === 201, `submit ${r.status}`);
  await p2.waitForSelector(`li.job[data-id="${r.data.id}"][data-state="succeeded"]`, { timeout: 40_000 });
  const st = await p2.evaluate(() => window.demdConsole.stats);
  assert(st.polls > 0 && st.events === 0, `polls ${st.polls}, events ${st.events}`);
  await p2.close();
});

await check('a narrow window shows one column without horizontal scrolling', async () => {
  await page.setViewportSize({ width: 400, height: 860 });
  await page.goto(`${base}/#/`);
  await page.waitForSelector(`li.job[data-id="${quickId}"]`);
  const wide = await page.evaluate(() => document.documentElement.scrollWidth);
  assert(wide <= 401, `page is ${wide} px wide`);
  assert(!(await page.isVisible('#detail')), 'the list alone on #/');
  await shot('narrow-jobs.png');
  await page.goto(`${base}/#/job/${quickId}`);
  await page.waitForFunction(() => /grains/.test(document.querySelector('#grain-info').textContent));
  await page.waitForTimeout(300);
  assert(await page.evaluate(() => document.documentElement.scrollWidth) <= 401, 'job view fits');
  const ink = await inkPixels('#grain-canvas');
  assert(ink > 2000, `grains drawn in the narrow view (${ink} px)`);
  await page.screenshot({ path: path.join(OUT, 'narrow-job.png'), fullPage: true });
  await page.setViewportSize({ width: 1400, height: 1000 });
});

await check('with a token, the downloads send it and save as result.h5 and result.xdmf', async () => {
  const tport = await freePort();
  const tbase = `http://127.0.0.1:${tport}`;
  const tokFile = path.join(tmp, 'token');
  fs.writeFileSync(tokFile, 'test-token-42\n');
  const tlog = fs.openSync(path.join(OUT, 'demd-token.log'), 'w');
  const td = spawn(DEMD, ['--listen', `127.0.0.1:${tport}`, '--data', path.join(tmp, 'data-token'), '--web', WEB,
    '--workers', '1', '--threads-per-job', '1', '--token-file', tokFile], { stdio: ['ignore', tlog, tlog] });
  const auth = { Authorization: 'Bearer test-token-42' };
  const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
  try {
    for (let i = 0; ; i++) {
      try { if ((await fetch(tbase + '/api/v1/health', { headers: auth })).ok) break; } catch { /* not yet */ }
      if (i > 100) throw new Error('the daemon with a token did not start');
      await sleep(100);
    }
    const sub = await fetch(tbase + '/api/v1/jobs', { method: 'POST', headers: { ...auth, 'Content-Type': 'application/json' },
      body: JSON.stringify({ scene: 'box_settle', params: { count: 50 } }) });
    assert(sub.status === 201, `submit with the token: ${sub.status}`);
    const id = (await sub.json()).id;
    for (let i = 0; ; i++) {
      const j = await (await fetch(`${tbase}/api/v1/jobs/${id}`, { headers: auth })).json();
      if (j.state === 'succeeded') break;
      if (i > 600 || j.state === 'failed') throw new Error(`the job is ${j.state}`);
      await sleep(100);
    }
    assert((await fetch(`${tbase}/api/v1/jobs/${id}/result`)).status === 401, 'a plain link gets 401');
    const p2 = await context.newPage();
    await p2.goto(`${tbase}/`);
    await p2.evaluate(() => sessionStorage.setItem('demd-token', 'test-token-42'));
    await p2.goto(`${tbase}/#/job/${id}`);
    await p2.waitForFunction(() => !document.querySelector('#dl-h5').classList.contains('disabled'));
    for (const [sel, name, magic] of [['#dl-h5', 'result.h5', 'HDF'], ['#dl-xdmf', 'result.xdmf', 'Xdmf']]) {
      const [dl] = await Promise.all([p2.waitForEvent('download'), p2.click(sel)]);
      assert(dl.suggestedFilename() === name, `saved as ${dl.suggestedFilename()}`);
      const head = fs.readFileSync(await dl.path()).subarray(0, 300).toString('latin1');
      assert(head.includes(magic), `${name} begins ${JSON.stringify(head.slice(0, 16))}`);
    }
    await p2.close();
  } finally {
    td.kill('SIGTERM');
  }
});

await check('a stale copy of a job never overwrites its newer state or start time', async () => {
  const r = await page.evaluate(() => {
    const u = window.demdConsole.upsert;
    u({ id: 'stale0000000000', state: 'running', attempts: 1, started_at: '2026-01-01T00:00:00.000Z' });
    // the submit response (queued, no start time) arriving after the running event
    u({ id: 'stale0000000000', state: 'queued', attempts: 1, started_at: null });
    const a = { ...window.demdConsole.jobs.get('stale0000000000') };
    // a retry (a new attempt) does start afresh
    u({ id: 'stale0000000000', state: 'queued', attempts: 2, started_at: null });
    const b = { ...window.demdConsole.jobs.get('stale0000000000') };
    window.demdConsole.jobs.delete('stale0000000000');
    return { a, b };
  });
  assert(r.a.state === 'running' && r.a.started_at, `the stale queued copy won: ${JSON.stringify(r.a)}`);
  assert(r.b.state === 'queued' && r.b.attempts === 2 && !r.b.started_at, `a new attempt was refused: ${JSON.stringify(r.b)}`);
});

await check('a job id that does not exist says so, and nothing of the job before stays on screen', async () => {
  await page.goto(`${base}/#/job/${quickId}`);
  await page.waitForSelector('#view-state.state-succeeded');
  await page.waitForFunction(() => /grains/.test(document.querySelector('#grain-info').textContent));
  await page.goto(`${base}/#/job/deadbeefdeadbeef`);
  await page.waitForSelector('#view-state.state-missing', { timeout: 10_000 });
  assert((await page.textContent('#view-title')).includes('No job deadbeefdeadbeef'), 'the title names the missing id');
  assert(!(await page.isVisible('#view-cancel')) && !(await page.isVisible('#view-retry')), 'no cancel or retry for a missing job');
  for (const sel of ['#dl-h5', '#dl-xdmf']) {
    assert(await page.getAttribute(sel, 'aria-disabled') === 'true', `${sel} looks active`);
    assert(await page.getAttribute(sel, 'href') === null, `${sel} still links the previous job`);
  }
  assert((await page.textContent('#view-meta')).trim() === '', 'the previous job\'s fields stay');
  assert(await page.evaluate(() => window.demdConsole.view.grains.message) === 'no such job', 'the grain view does not say so');
  assert(!(await page.textContent('#grain-info')).includes('grains'), 'the previous job\'s grains stay');
});

await check('a job that reuses a settled packing says from which job', async () => {
  const job = (v) => ({ scene: 'earth_pressure', params: { count: 150, d50: 0.01, length: 0.15, height: 0.1, wall_velocity: v, u_over_h_end: 0.005, settle_max_time: 1.0 }, output: { frames_at: [], frame_every: 0 }, numerics: { threads: 1 } });
  const a = await api('POST', '/jobs', job(0.2));
  assert(a.status === 201, `submit ${a.status}`);
  for (let i = 0; (await api('GET', `/jobs/${a.data.id}`)).data.state !== 'succeeded'; i++) {
    assert(i < 300, 'the first job did not finish');
    await page.waitForTimeout(100);
  }
  const b = await api('POST', '/jobs', job(0.1));
  await page.goto(`${base}/#/job/${b.data.id}`);
  await page.waitForSelector('#view-state.state-succeeded', { timeout: 30_000 });
  await page.waitForFunction((id) => document.querySelector('#view-meta').textContent.includes(`reused from job ${id}`), a.data.id, { timeout: 10_000 });
});

await check('the list filter counts what it shows and lives in the URL', async () => {
  await page.goto(`${base}/#/`);
  await page.waitForSelector(`li.job[data-id="${quickId}"]`);
  await page.selectOption('#state-filter', 'succeeded');
  await page.waitForFunction(() => / of /.test(document.querySelector('#job-count').textContent));
  const shown = await page.locator('#job-list li.job').count();
  const count = await page.textContent('#job-count');
  assert(count.startsWith(`${shown} of `), `count "${count}" with ${shown} rows shown`);
  assert(page.url().includes('state=succeeded'), `the filter is not in the URL: ${page.url()}`);
  await page.reload();
  await page.waitForSelector(`li.job[data-id="${quickId}"]`);
  assert(await page.inputValue('#state-filter') === 'succeeded', 'the filter is lost on reload');
  const states = await page.$$eval('#job-list li.job', (ls) => ls.map((l) => l.dataset.state));
  assert(states.length > 0 && states.every((x) => x === 'succeeded'), `rows shown: ${states.join(',')}`);
  await page.selectOption('#state-filter', '');
  await page.waitForFunction(() => !/ of /.test(document.querySelector('#job-count').textContent));
});

await check('a failed job shows its error in the list; an unreachable daemon stops a running job\'s clock', async () => {
  await page.goto(`${base}/#/`);
  await page.evaluate(() => window.demdConsole.upsert({ id: 'failed0000000000', scene: 'earth_pressure', state: 'failed', attempts: 1,
    error: 'push: the simulation became unstable', created_at: new Date().toISOString() }) && window.demdConsole.scheduleRender());
  const err = 'li.job[data-id="failed0000000000"] .job-error';
  await page.waitForSelector(err);
  assert(await page.isVisible(err) && (await page.textContent(err)).includes('unstable'), 'the error is not on the row');
  await page.evaluate(() => { window.demdConsole.jobs.delete('failed0000000000'); window.demdConsole.scheduleRender(); });
  // a page whose event stream and then whose polls fail: the daemon is unreachable
  const p2 = await context.newPage();
  p2.on('pageerror', (e) => pageErrors.push(e.message));
  await p2.route('**/api/v1/events**', (route) => route.abort());
  await p2.goto(base + '/');
  await p2.waitForSelector('#conn[data-state="polling"]', { timeout: 10_000 });
  await p2.evaluate(() => window.demdConsole.upsert({ id: 'running000000000', scene: 'earth_pressure', state: 'running', attempts: 1,
    started_at: new Date(Date.now() - 60_000).toISOString(), created_at: new Date().toISOString(), eta_s: 100 }) && window.demdConsole.scheduleRender());
  const row = 'li.job[data-id="running000000000"]';
  await p2.waitForSelector(row);
  await p2.route('**/api/v1/jobs**', (route) => route.abort());
  await p2.waitForSelector('#conn[data-state="offline"]', { timeout: 10_000 });
  await p2.waitForTimeout(1300);   // (a redraw since: the clock then stands)
  const a = await p2.textContent(`${row} .elapsed`);
  await p2.waitForTimeout(2200);
  const b = await p2.textContent(`${row} .elapsed`);
  assert(a === b, `the elapsed time ticks on while the daemon is unreachable: ${a} -> ${b}`);
  assert((await p2.textContent(`${row} .eta`)).trim() === '', 'an ETA counts down while the daemon is unreachable');
  assert((await p2.textContent(`${row} .state`)) === 'running?', 'the state reads as known');
  await p2.close();
});

await check('a study: the members\' states, the table sorted by a column, every member\'s K curve on one chart', async () => {
  const base_job = { scene: 'earth_pressure',
    params: { d50: 0.01, count: 150, length: 0.15, height: 0.1, wall_velocity: 0.2, u_over_h_end: 0.01, settle_max_time: 1.0 },
    output: { frames_at: [], frame_every: 0.0 } };
  const sub = await api('POST', '/studies', { name: 'web speeds', base: base_job, grid: { '/params/wall_velocity': [0.1, 0.2] }, replicas: 2 });
  assert(sub.status === 201, `study submitted: ${sub.status}`);
  const sid = sub.data.id;
  await page.goto(`${base}/#/studies`);
  await page.waitForSelector(`#studies-table tr[data-id="${sid}"]`);
  await page.click(`#studies-table tr[data-id="${sid}"] a`);
  await page.waitForURL(new RegExp(`#/study/${sid}`));
  await page.waitForSelector('#study-state.state-succeeded', { timeout: 60_000 });
  await page.waitForFunction(() => document.querySelectorAll('#study-legend .legend-item').length === 2);
  assert(await page.locator('#study-table tbody tr').count() === 4, 'one row per member');
  const col = await page.$$eval('#study-table th', (ths) => ths.findIndex((th) => th.firstChild.textContent === 'K_max'));
  assert(col >= 0, 'a K_max column');
  const kmax = () => page.$$eval(`#study-table tbody tr td:nth-child(${col + 1})`, (tds) => tds.map((td) => Number(td.textContent)));
  await page.click(`#study-table th[data-col="${col}"]`);
  const up = await kmax();
  assert(up.every((v, k) => k === 0 || v >= up[k - 1]), `ascending: ${up.join(' ')}`);
  await page.click(`#study-table th[data-col="${col}"]`);
  const down = await kmax();
  assert(down.every((v, k) => k === 0 || v <= down[k - 1]), `descending: ${down.join(' ')}`);
  await page.waitForTimeout(300);
  const red = await colourPixels('#study-chart', [192, 57, 43]), blue = await colourPixels('#study-chart', [31, 95, 191]);
  assert(red > 100 && blue > 100, `both groups' curves drawn (${red}, ${blue} px)`);
  // each group's two replicas: its mean over the band of its 95% interval
  const bands = await page.evaluate(() => window.demdConsole.studyView.chart.lastBands);
  assert(bands === 2, `${bands} interval bands drawn for two groups`);
  assert((await page.getAttribute('#study-csv', 'href')).endsWith(`/studies/${sid}/table.csv`), 'the CSV link');
  assert(await page.isHidden('#study-cancel') && await page.isHidden('#study-retry'), 'nothing to cancel or retry');
  await shot('study.png');
});

await check('a triaxial job shows q/p and the volumetric strain against the axial strain, and the Mohr circle at its peak', async () => {
  const r = await api('POST', '/jobs', { scene: 'triaxial', params: { count: 150, axial_strain_end: 0.02 }, output: { frames_at: [], frame_every: 0 }, numerics: { threads: 1 } });
  assert(r.status === 201, `submit ${r.status}`);
  await page.goto(`${base}/#/job/${r.data.id}`);
  await page.waitForSelector('#view-state.state-succeeded', { timeout: 60_000 });
  await page.waitForSelector('#element-mohr:not([hidden])', { timeout: 10_000 });
  const caps = await page.$$eval('.charts figcaption', (fs) => fs.map((f) => f.textContent));
  assert(caps.some((c) => c.startsWith('Stress ratio q/p')), `captions: ${caps.join(' | ')}`);
  assert(caps.some((c) => c.startsWith('Volumetric strain')), `captions: ${caps.join(' | ')}`);
  // the caption's angle is the summary's phi_peak_deg
  const phi = (await api('GET', `/jobs/${r.data.id}`)).data.summary.element_test.phi_peak_deg;
  const mohr = await page.textContent('#element-mohr figcaption');
  assert(mohr.includes(`φ = ${phi.toFixed(1)}°`), `${mohr} (summary ${phi})`);
  // the header gives the element test's figures, not the earth pressure's
  const head = await page.$$eval('#view-meta > div', (ds) => Object.fromEntries(ds.map((d) => [d.firstChild.textContent, d.lastChild.textContent])));
  assert(!('K_max' in head) && !('u/h' in head), `no earth-pressure fields: ${Object.keys(head).join(', ')}`);
  assert(Math.abs(parseFloat(head['phi peak']) - phi) < 0.01 * Math.abs(phi) + 1e-3, `phi peak ${head['phi peak']} (summary ${phi})`);
  const eEnd = (await api('GET', `/jobs/${r.data.id}`)).data.summary.element_test.e_end;
  assert(Math.abs(parseFloat(head['e at the end']) - eEnd) < 0.01 * eEnd, `e at the end ${head['e at the end']} (summary ${eEnd})`);
  assert(/^[0-9.]+$/.test(head['axial strain']), `axial strain ${head['axial strain']}`);
  await shot('triaxial.png');
  // an earth-pressure job's page has its own charts back, without the Mohr circle
  await page.goto(`${base}/#/job/${quickId}`);
  await page.waitForSelector('#element-mohr[hidden]', { state: 'attached', timeout: 10_000 });
  const back = await page.$$eval('.charts figcaption', (fs) => fs.map((f) => f.textContent));
  assert(back.some((c) => c.startsWith('Earth-pressure coefficient K')), `captions: ${back.join(' | ')}`);
});

const TINY_BOX = (extra = {}) => ({ scene: 'box_settle', params: { count: 60, box: [0.02, 0.04, 0.02], duration: 0.01, ...extra },
  output: { frames_at: [], frame_every: 0 }, numerics: { threads: 1 } });
async function waitState(id, state, ms = 60_000) {
  for (const t0 = Date.now(); ;) {
    const j = (await api('GET', `/jobs/${id}`)).data;
    if (j.state === state) return j;
    assert(Date.now() - t0 < ms, `job ${id} is ${j.state}, not ${state}`);
    await page.waitForTimeout(100);
  }
}

await check('a job\'s name and tags: set in the form, shown in the list and the header, searched from a box kept in the URL', async () => {
  await fillForm({ ...QUICK, '/name': 'Loose sand A', '/tags': 'sweep, d50:5mm' });
  await page.click('#submit-job');
  await page.waitForURL(/#\/job\/[0-9a-f]+/);
  const id = page.url().split('/').pop();
  const j = (await api('GET', `/jobs/${id}`)).data;
  assert(j.name === 'Loose sand A' && JSON.stringify(j.tags) === '["sweep","d50:5mm"]', `the job has ${j.name} ${JSON.stringify(j.tags)}`);
  await page.waitForFunction(() => document.querySelector('#view-title').textContent === 'Loose sand A');
  const tags = await page.$$eval('#view-tags .tag', (ts) => ts.map((t) => t.textContent));
  assert(tags.join(' ') === 'sweep d50:5mm', `the header's tags: ${tags}`);
  const row = `li.job[data-id="${id}"]`;
  assert((await page.textContent(`${row} .job-name`)) === 'Loose sand A', 'the row lacks the name');
  assert((await page.$$eval(`${row} .job-tags .tag`, (ts) => ts.length)) === 2, 'the row lacks the tags');
  await page.goto(`${base}/#/`);
  await page.waitForSelector(row);
  await page.fill('#job-search', 'LOOSE');
  await page.waitForFunction(() => / of /.test(document.querySelector('#job-count').textContent));
  let ids = await page.$$eval('#job-list li.job', (ls) => ls.map((l) => l.dataset.id));
  assert(ids.length === 1 && ids[0] === id, `search shows ${ids.join(',')}`);
  assert(page.url().includes('q=LOOSE'), `the search is not in the URL: ${page.url()}`);
  await page.reload();
  await page.waitForSelector(row);
  assert(await page.inputValue('#job-search') === 'LOOSE', 'the search is lost on reload');
  ids = await page.$$eval('#job-list li.job', (ls) => ls.map((l) => l.dataset.id));
  assert(ids.length === 1, `after the reload ${ids.length} rows`);
  // a tag of a row searches for it; the id searches too
  await page.fill('#job-search', '');
  await page.click(`${row} .job-tags .tag:text("d50:5mm")`);
  assert(await page.inputValue('#job-search') === 'd50:5mm', 'clicking a tag does not search for it');
  await page.fill('#job-search', quickId.slice(2, 10));
  await page.waitForFunction((q) => document.querySelectorAll('#job-list li.job').length === 1 && document.querySelector(`#job-list li.job[data-id="${q}"]`), quickId);
  await page.fill('#job-search', '');
  await page.waitForFunction(() => !/ of /.test(document.querySelector('#job-count').textContent));
  await waitState(id, 'succeeded');
});

let cloneSrc = null;
await check('the list shows what differs from the defaults, sorted by a parameter; the job lists its parameters, those first; clone into the form resubmits them', async () => {
  const a = await api('POST', '/jobs', TINY_BOX({ count: 80, seed: 3 }));
  const b = await api('POST', '/jobs', TINY_BOX({ count: 60, seed: 2 }));
  assert(a.status === 201 && b.status === 201, `submits ${a.status} ${b.status}`);
  cloneSrc = a.data.id;
  await page.goto(`${base}/#/`);
  const ra = `li.job[data-id="${a.data.id}"]`, rb = `li.job[data-id="${b.data.id}"]`;
  await page.waitForFunction((s) => /count 80/.test(document.querySelector(s)?.textContent || ''), `${ra} .job-params`, { timeout: 15_000 })
    .catch(async () => { throw new Error(`the row's parameters: ${await page.evaluate((s) => document.querySelector(s)?.textContent, `${ra} .job-params`)}`); });
  const pa = await page.textContent(`${ra} .job-params`);
  assert(/^count 80 · seed 3 · /.test(pa) && pa.includes('duration 0.01') && !pa.includes('r_min'), `the row's parameters: ${pa}`);
  await page.selectOption('#job-sort', '/params/count');
  await page.waitForFunction(() => location.hash.includes('sort=%2Fparams%2Fcount'));
  await page.waitForTimeout(500);   // (the next redraw)
  const order = await page.$$eval('#job-list li.job', (ls) => ls.map((l) => l.dataset.id));
  assert(order.indexOf(b.data.id) < order.indexOf(a.data.id), 'count 60 is not before count 80');
  const counts = await page.evaluate(() => [...document.querySelectorAll('#job-list li.job')].map((l) => window.demdConsole.jobs.get(l.dataset.id).job?.params?.count ?? null).filter((c) => c != null));
  assert(counts.every((c, k) => k === 0 || c >= counts[k - 1]), `sorted by count: ${counts.join(' ')}`);
  await page.selectOption('#job-sort', '');
  // the job's parameters, those that differ first
  await page.goto(`${base}/#/job/${a.data.id}`);
  await page.waitForSelector('#view-params tr.changed', { state: 'attached' });
  assert(/^7 changed: count 80 · seed 3 · /.test(await page.textContent('#view-params-count')), `the parameters' summary: ${await page.textContent('#view-params-count')}`);
  const rows = await page.$$eval('#view-params tr', (trs) => trs.map((tr) => [tr.dataset.pointer, tr.classList.contains('changed')]));
  const firstPlain = rows.findIndex(([, c]) => !c);
  assert(rows[0][0] === '/params/count' && rows[1][0] === '/params/seed', `first rows: ${rows.slice(0, 3).join(' ')}`);
  assert(firstPlain > 0 && rows.slice(firstPlain).every(([, c]) => !c), 'the changed parameters are not all first');
  assert(rows.some(([p]) => p === '/params/r_min') && rows.length > 15, `${rows.length} parameters`);
  // clone: the form holds the job's values; one edited, the new job has them all
  await page.click('#view-clone');
  await page.waitForURL(new RegExp(`#/submit\\?from=${a.data.id}`));
  await page.waitForFunction(() => document.querySelector('#form-root input[data-pointer="/params/seed"]')?.value === '3');
  assert(await page.inputValue(inp('/params/count')) === '80', 'count not cloned');
  assert(await page.inputValue('#scene-select') === 'box_settle', 'scene not cloned');
  await page.fill(inp('/params/seed'), '5');
  await page.click('#submit-job');
  await page.waitForURL(/#\/job\/[0-9a-f]+/);
  const cid = page.url().split('/').pop();
  assert(cid !== a.data.id, 'no new job');
  const c = (await api('GET', `/jobs/${cid}`)).data.job;
  assert(c.params.count === 80 && c.params.seed === 5 && c.params.duration === 0.01 && JSON.stringify(c.params.box) === '[0.02,0.04,0.02]' && c.output.frame_every === 0,
    `the resubmitted job: ${JSON.stringify(c.params)}`);
  // opened again, the form is fresh: the defaults, no errors
  await page.goto(`${base}/#/`);
  await page.goto(`${base}/#/submit`);
  await page.waitForFunction(() => document.querySelector('#scene-select')?.value === 'earth_pressure');
});

await check('play animates the frames and pause stops them', async () => {
  await page.goto(`${base}/#/job/${quickId}`);
  await page.waitForFunction(() => /grains/.test(document.querySelector('#grain-info').textContent));
  const max = Number(await page.getAttribute('#frame-slider', 'max'));
  assert(max >= 2, `only frames 0..${max}`);
  assert(!(await page.isDisabled('#frame-play')), 'play is disabled');
  await page.click('#frame-play');   // at the last frame: from the first
  assert(await page.getAttribute('#frame-play', 'aria-pressed') === 'true', 'not playing');
  const seen = new Set();
  for (const t0 = Date.now(); seen.size < 3 && Date.now() - t0 < 8000;) {
    seen.add(await page.inputValue('#frame-slider'));
    await page.waitForTimeout(50);
  }
  const idx = [...seen].map(Number);
  assert(idx.length >= 3 && idx.every((v, k) => k === 0 || v > idx[k - 1]), `frames shown while playing: ${idx.join(' ')}`);
  // it stops at the last frame
  await page.waitForFunction(() => document.querySelector('#frame-play').getAttribute('aria-pressed') === 'false', null, { timeout: 20_000 });
  assert(Number(await page.inputValue('#frame-slider')) === max, 'it did not play to the last frame');
  await page.waitForFunction((m) => document.querySelector('#frame-label').textContent.startsWith(`frame ${m} `), max);
  // played again it starts from the first; paused, it stays there
  await page.click('#frame-play');
  await page.click('#frame-play');
  const v = await page.inputValue('#frame-slider');
  await page.waitForTimeout(1200);
  assert(v === '0' && await page.inputValue('#frame-slider') === v && await page.getAttribute('#frame-play', 'aria-pressed') === 'false', `pause does not stop (${v})`);
});

await check('a job that fails after some frames shows its curves and frames up to the failure, not "pending"', async () => {
  const fport = await freePort();
  const fbase = `http://127.0.0.1:${fport}`;
  const flog = fs.openSync(path.join(OUT, 'demd-timeout.log'), 'w');
  const fd = spawn(DEMD, ['--listen', `127.0.0.1:${fport}`, '--data', path.join(tmp, 'data-timeout'), '--web', WEB,
    '--workers', '1', '--threads-per-job', '1', '--job-timeout-s', '3'], { stdio: ['ignore', flog, flog] });
  const p2 = await context.newPage();
  p2.on('pageerror', (e) => pageErrors.push(e.message));
  try {
    for (let i = 0; ; i++) {
      try { if ((await fetch(fbase + '/api/v1/health')).ok) break; } catch { /* not yet */ }
      assert(i < 100, 'the daemon with a job timeout did not start');
      await new Promise((r) => setTimeout(r, 100));
    }
    // a push far longer than the daemon's 3 s limit, a frame every 0.002 u/h
    const job = { scene: 'earth_pressure', params: { count: 400, d50: 0.005, length: 0.1, height: 0.06, wall_velocity: 0.01, u_over_h_end: 0.5, settle_max_time: 0.3 },
      output: { frames_at: [], frame_every: 0.002 }, numerics: { threads: 1 } };
    const r = await fetch(fbase + '/api/v1/jobs', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(job) });
    const id = (await r.json()).id;
    await p2.goto(`${fbase}/#/job/${id}`);
    await p2.waitForSelector('#view-state.state-failed', { timeout: 30_000 });
    // and opened afresh, after the failure
    await p2.goto(`${fbase}/#/`);
    await p2.goto(`${fbase}/#/job/${id}`);
    await p2.waitForSelector('#view-state.state-failed');
    await p2.waitForFunction(() => /samples/.test(document.querySelector('#series-note').textContent), null, { timeout: 10_000 });
    await p2.waitForFunction(() => /grains/.test(document.querySelector('#grain-info').textContent), null, { timeout: 10_000 });
    await p2.waitForTimeout(300);
    const kLine = await p2.evaluate(() => { const c = document.querySelector('#chart-k'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0; for (let k = 0; k < d.length; k += 4) if (Math.abs(d[k] - 0xc0) + Math.abs(d[k + 1] - 0x39) + Math.abs(d[k + 2] - 0x2b) < 40) n++; return n; });
    assert(kLine > 50, `the failed job's K curve has ${kLine} px`);
    const label = await p2.textContent('#frame-label');
    assert(/^frame \d+ of 0–\d+/.test(label), `the frame label reads "${label}"`);
    assert((await p2.textContent('#view-error')).includes('--job-timeout-s'), 'the error is not shown');
    // a job that failed before the wall moved (no series, no frame) says so, not that they will come
    await p2.evaluate(() => window.demdConsole.upsert({ id: 'settlefail000000', scene: 'earth_pressure', state: 'failed', attempts: 1,
      error: 'settle: unstable', created_at: new Date().toISOString(), summary: null }));
    await p2.goto(`${fbase}/#/job/settlefail000000`);
    await p2.waitForFunction(() => /before the wall moved/.test(window.demdConsole.view.chartK.message), null, { timeout: 10_000 });
    await p2.waitForFunction(() => document.querySelector('#frame-label').textContent === 'no frames');
    assert(/failed without one/.test(await p2.evaluate(() => window.demdConsole.view.grains.message)), 'the grain view says frames will come');
  } finally {
    await p2.close();
    fd.kill('SIGTERM');
  }
});

await check('elapsed counts every attempt a job continues after a daemon restart', async () => {
  await page.goto(`${base}/#/`);
  const t = await page.evaluate(() => {
    window.demdConsole.upsert({ id: 'resumed000000000', scene: 'earth_pressure', state: 'running', attempts: 2, elapsed_before_s: 100,
      started_at: new Date(Date.now() - 20_000).toISOString(), created_at: new Date().toISOString() });
    window.demdConsole.scheduleRender();
    return true;
  });
  assert(t, 'upsert');
  await page.waitForSelector('li.job[data-id="resumed000000000"]');
  await page.waitForTimeout(300);
  const el = await page.textContent('li.job[data-id="resumed000000000"] .elapsed');
  await page.evaluate(() => { window.demdConsole.jobs.delete('resumed000000000'); window.demdConsole.scheduleRender(); });
  assert(/^2:0\d$/.test(el), `elapsed reads ${el}, not 100 s + 20 s`);
});

await check('the system view shows the queue and the workers; a watched job that ends sends a notification', async () => {
  await page.goto(`${base}/#/system`);
  await page.waitForSelector('#system-meta [data-key="workers"]');
  const w = await page.textContent('#system-meta [data-key="workers"] dd');
  assert(/^\d+ of 2 busy$/.test(w), `workers: ${w}`);
  assert(await page.locator('#system-workers tbody tr').count() >= 2, 'one row per worker');
  assert(/\d+ succeeded/.test(await page.textContent('#system-meta [data-key="jobs"] dd')), 'the jobs by state');
  // a stubbed Notification: granted on the click, recording what is sent
  const p2 = await context.newPage();
  p2.on('pageerror', (e) => pageErrors.push(e.message));
  await p2.addInitScript(() => {
    window.sentNotifications = [];
    window.Notification = class { constructor(title, opts) { window.sentNotifications.push({ title, body: opts && opts.body }); }
      static requestPermission() { window.Notification.permission = 'granted'; window.Notification.asked = (window.Notification.asked || 0) + 1; return Promise.resolve('granted'); } };
    window.Notification.permission = 'default';
  });
  const r = await api('POST', '/jobs', { scene: 'earth_pressure', name: 'watched run', output: { frames_at: [], frame_every: 0 }, numerics: { threads: 1 },
    params: { count: 400, seed: 11, d50: 0.005, length: 0.1, height: 0.06, wall_velocity: 0.05, u_over_h_end: 0.4, settle_max_time: 0.3 } });
  await p2.goto(`${base}/#/job/${r.data.id}`);
  await p2.waitForSelector('#view-notify:not([hidden])');
  assert(await p2.evaluate(() => !window.Notification.asked), 'the permission was asked before a click');
  await p2.click('#view-notify');
  await p2.waitForFunction(() => document.querySelector('#view-notify').getAttribute('aria-pressed') === 'true');
  await p2.waitForFunction(() => window.sentNotifications.length === 1, null, { timeout: 30_000 });
  const sent = await p2.evaluate(() => window.sentNotifications[0]);
  assert(sent.title === 'demd: watched run succeeded', `notification: ${JSON.stringify(sent)}`);
  await p2.waitForTimeout(500);
  assert(await p2.evaluate(() => window.sentNotifications.length) === 1, 'notified more than once');
  await p2.close();
});

await check('timestamps read local with UTC in a title; % labels contrast; 24 px checkboxes at 390 px; Submit on screen; no 404 before a first frame', async () => {
  await page.goto(`${base}/#/job/${quickId}`);
  await page.waitForSelector('#view-state.state-succeeded');
  const [text, title] = await page.$eval('#view-meta', (dl) => { const dd = [...dl.children].find((d) => d.firstChild.textContent === 'created').lastChild; return [dd.textContent, dd.title]; });
  assert(!/T\d\d:/.test(text) && /\d{4}/.test(text) && /UTC/.test(title) && /Z/.test(title), `created: "${text}" (${title})`);
  // the % label: dark text on its own near-white pill
  const contrast = await page.evaluate(() => {
    const pct = document.querySelector('#view-pct');
    const cs = getComputedStyle(pct);
    const rgb = (s) => s.match(/[\d.]+/g).map(Number);
    const lum = ([r, g, b]) => { const f = (c) => { c /= 255; return c <= 0.03928 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4; }; return 0.2126 * f(r) + 0.7152 * f(g) + 0.0722 * f(b); };
    const bg = rgb(cs.backgroundColor), fg = rgb(cs.color);
    // the pill over the darkest fill (the bar's blue): its colour composited with alpha
    const a = bg.length > 3 ? bg[3] : 1, fill = [0x1f, 0x5f, 0xbf];
    const eff = [0, 1, 2].map((k) => a * bg[k] + (1 - a) * fill[k]);
    const L1 = lum(eff), L2 = lum(fg);
    return (Math.max(L1, L2) + 0.05) / (Math.min(L1, L2) + 0.05);
  });
  assert(contrast >= 4.5, `the % label's contrast is ${contrast.toFixed(2)}`);
  // the Submit button in view on a 1000 px window, with the form's groups open
  await page.goto(`${base}/#/submit`);
  await page.waitForSelector('#submit-job');
  await page.$$eval('#form-root details.group', (ds) => ds.forEach((d) => { d.open = true; }));
  const sb = await page.evaluate(() => { const r = document.querySelector('#submit-job').getBoundingClientRect(); return { top: r.top, bottom: r.bottom, h: window.innerHeight }; });
  assert(sb.top >= 0 && sb.bottom <= sb.h, `Submit at ${sb.top}-${sb.bottom} of ${sb.h} px`);
  // errors on blur; the form opened again is fresh
  await page.fill(inp('/params/d50'), 'abc');
  await page.focus(inp('/params/count'));
  await page.waitForSelector('.field[data-pointer="/params/d50"] .field-error:not([hidden])');
  await page.fill(inp('/params/count'), '5');
  await page.focus(inp('/params/d50'));
  assert(/must be in \[10/.test(await page.textContent('.field[data-pointer="/params/count"] .field-error')), 'count out of range not marked on blur');
  // submitted: the server's problems and the local one together
  await page.fill(inp('/params/seed'), '-4');
  await page.click('#submit-job');
  await page.waitForSelector('.field[data-pointer="/params/seed"] .field-error:not([hidden])');
  const errs = await page.$$eval('.field-error:not([hidden])', (es) => es.map((e) => e.closest('.field').dataset.pointer));
  assert(['/params/d50', '/params/count', '/params/seed'].every((p) => errs.includes(p)), `errors shown: ${errs.join(' ')}`);
  await page.goto(`${base}/#/`);
  await page.goto(`${base}/#/submit`);
  await page.waitForFunction(() => document.querySelector('#form-root input[data-pointer="/params/d50"]')?.value === '0.005' &&
    !document.querySelector('#form-root .field-error:not([hidden])'), null, { timeout: 5000 }).catch(() => { throw new Error('the form kept its old values or errors'); });
  // 390 px: checkboxes are at least 24 px
  await page.setViewportSize({ width: 390, height: 800 });
  try {
    await page.goto(`${base}/#/`);
    await page.waitForSelector('#job-list li.job input.pick');
    const box = await page.locator('#job-list li.job input.pick').first().boundingBox();
    assert(box.width >= 24 && box.height >= 24, `a checkbox of ${box.width}x${box.height} px`);
  } finally { await page.setViewportSize({ width: 1400, height: 1000 }); }
  // a job opened before its first frame asks for none
  const bad = [];
  const onResp = (res) => { if (res.status() === 404 && res.url().includes('/fields/particles')) bad.push(res.url()); };
  page.on('response', onResp);
  const r = await api('POST', '/jobs', TINY_BOX({ count: 70 }));
  await page.goto(`${base}/#/job/${r.data.id}`);
  await page.waitForSelector('#view-state.state-succeeded', { timeout: 30_000 });
  await page.waitForTimeout(500);
  page.off('response', onResp);
  assert(bad.length === 0, `404s: ${bad.join(' ')}`);
});

await check('runs compared: jobs ticked in the list, their K and contacts overlaid, hover values, a chart as CSV and PNG', async () => {
  await page.goto(`${base}/#/`);
  // (a job of other parameters: its curves differ from the first's)
  const other = (await api('GET', '/jobs?state=succeeded&limit=100')).data.jobs.find((j) => j.scene === 'earth_pressure' && j.job.params.count === 150);
  assert(other, 'a second earth-pressure job');
  for (const id of [quickId, other.id]) await page.check(`li.job[data-id="${id}"] input.pick`);
  await page.waitForSelector('#compare-bar:not([hidden])');
  assert((await page.textContent('#compare-count')) === '2 selected', 'the count');
  await page.click('#compare-open');
  await page.waitForURL(/#\/compare/);
  await page.waitForFunction(() => document.querySelectorAll('#compare-legend .legend-item').length === 2, null, { timeout: 10_000 });
  await page.waitForTimeout(300);
  const red = await colourPixels('#compare-k', [192, 57, 43]), blue = await colourPixels('#compare-k', [31, 95, 191]);
  assert(red > 100 && blue > 100, `both K curves drawn (${red}, ${blue} px)`);
  assert(await colourPixels('#compare-c', [192, 57, 43]) > 100, 'contacts drawn');
  const bx = await page.locator('#compare-k').boundingBox();
  await page.mouse.move(bx.x + bx.width * 0.6, bx.y + bx.height / 2);
  await page.waitForFunction(() => /u\/h [\d.]+ · .+ · .+/.test(document.querySelector('#compare-k-hover').textContent));
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#compare-csv-k')]);
  const csv = fs.readFileSync(await dl.path(), 'utf8').trim().split('\n');
  assert(csv[0] === 'series,u_over_h,K' && csv.length > 20, `CSV: ${csv[0]} (${csv.length} lines)`);
  const names = new Set(csv.slice(1).map((l) => l.split(',')[0]));
  assert(names.size === 2, `CSV series: ${[...names].join(' ')}`);
  const [pg] = await Promise.all([page.waitForEvent('download'), page.click('#compare-png-c')]);
  const head = fs.readFileSync(await pg.path()).subarray(0, 8);
  assert(pg.suggestedFilename() === 'compare-contacts.png' && head.toString('latin1', 1, 4) === 'PNG', `the PNG: ${pg.suggestedFilename()}`);
  await shot('compare.png');
  await page.click('#compare-clear');
  await page.waitForSelector('#compare-bar', { state: 'hidden' });
});

await check('replicas compared: jobs equal but for the seed get their mean K(u/h) over its 95% band', async () => {
  const job = (seed) => ({ scene: 'earth_pressure', name: `replica ${seed}`,
    params: { d50: 0.01, count: 120, length: 0.15, height: 0.1, wall_velocity: 0.2, u_over_h_end: 0.02, settle_max_time: 1.0, seed },
    output: { frames_at: [], frame_every: 0 }, numerics: { threads: 1 } });
  const ids = [];
  for (const seed of [11, 12]) {
    const r = await api('POST', '/jobs', job(seed));
    assert(r.status === 201, `submit ${r.status}`);
    ids.push(r.data.id);
  }
  for (const id of ids) await waitState(id, 'succeeded');
  await page.goto(`${base}/#/`);
  for (const id of ids) await page.check(`li.job[data-id="${id}"] input.pick`);
  await page.click('#compare-open');
  await page.waitForURL(/#\/compare/);
  await page.waitForFunction(() => document.querySelectorAll('#compare-legend .legend-item').length === 3, null, { timeout: 10_000 });
  const legend = await page.textContent('#compare-legend');
  assert(legend.includes('mean of 2 replicas'), `legend: ${legend}`);
  const bands = await page.evaluate(() => window.demdConsole.compare.chartK.lastBands);
  assert(bands >= 1, `${bands} bands on the K chart`);
  const note = await page.textContent('#compare-note');
  assert(note.startsWith('2 of 2 jobs drawn'), `note: ${note}`);
  // the mean line is the mean of the two curves (checked at the first member's abscissae)
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#compare-csv-k')]);
  const rows = fs.readFileSync(await dl.path(), 'utf8').trim().split('\n').slice(1).map((l) => l.split(','));
  const byName = (n) => rows.filter((r) => r[0].replace(/"/g, '') === n).map((r) => [Number(r[1]), Number(r[2])]);
  const a = byName('replica 11'), b = byName('replica 12'), m = byName('mean of 2 replicas');
  assert(a.length > 5 && b.length > 5 && m.length > 5, `CSV lines ${a.length} ${b.length} ${m.length}`);
  const interp = (c, x) => { let i = 1; while (i < c.length - 1 && c[i][0] < x) i++; const [x0, y0] = c[i - 1], [x1, y1] = c[i]; return x1 > x0 ? y0 + (x - x0) / (x1 - x0) * (y1 - y0) : y0; };
  const [x, y] = m[Math.floor(m.length / 2)];
  const want = (interp(a, x) + interp(b, x)) / 2;
  assert(Math.abs(y - want) <= 1e-9 * Math.max(1, Math.abs(want)), `mean at u/h ${x}: ${y} against ${want}`);
  await page.click('#compare-clear');
});

await check('no uncaught errors in the page', async () => {
  assert(pageErrors.length === 0, pageErrors.join(' | '));
});

clearTimeout(watchdog);
await cleanup();
console.log(`screenshots in ${OUT}`);
if (failures.length) console.log(`failed: ${failures.join('; ')}`);
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
