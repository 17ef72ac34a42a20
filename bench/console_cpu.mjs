// console_cpu.mjs: what the browser console costs the machine it is open on: the share of one
// core that the page's main thread takes (Chromium's Performance.getMetrics TaskDuration over
// the wall time) while a job runs, with the job's view open and with the list alone.
//
//   node bench/console_cpu.mjs [DEMD_BIN] [SECONDS]     (default build/server/demd, 15 s each)
//
// Starts demd on a free loopback port with a temporary data folder and one job that runs for
// minutes (the default earth-pressure job on one thread), opens the page in headless Chromium
// (/usr/bin/chromium, playwright-core from tests/web/node_modules) and measures each view for
// SECONDS. Prints one line per view: main-thread seconds per second, and the layouts and style
// recalculations per second.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const REPO = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const DEMD = process.argv[2] || path.join(REPO, 'build/server/demd');
const SECONDS = Number(process.argv[3] || 15);
const { chromium } = await import(path.join(REPO, 'tests/web/node_modules/playwright-core/index.mjs'));

const port = await new Promise((resolve, reject) => {
  const s = net.createServer();
  s.once('error', reject);
  s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => resolve(p)); });
});
const base = `http://127.0.0.1:${port}`;
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'demd-console-cpu-'));
const demd = spawn(DEMD, ['--listen', `127.0.0.1:${port}`, '--data', path.join(tmp, 'data'),
  '--web', path.join(REPO, 'web'), '--workers', '1', '--threads-per-job', '1'], { stdio: 'ignore' });
for (let i = 0; ; i++) {
  try { if ((await fetch(`${base}/api/v1/health`)).ok) break; } catch { /* not yet */ }
  if (i > 100) throw new Error('demd did not start');
  await new Promise((r) => setTimeout(r, 100));
}
const r = await fetch(`${base}/api/v1/jobs`, { method: 'POST', headers: { 'Content-Type': 'application/json' },
  body: JSON.stringify({ scene: 'earth_pressure', numerics: { threads: 1, preset: 'reference' } }) });
const id = (await r.json()).id;

const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox', '--disable-gpu'] });
const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
const cdp = await page.context().newCDPSession(page);
await cdp.send('Performance.enable');
const metrics = async () => Object.fromEntries((await cdp.send('Performance.getMetrics')).metrics.map((m) => [m.name, m.value]));

async function measure(label, url) {
  await page.goto(url);
  await page.waitForTimeout(3000);  // the page loaded and following the job
  const a = await metrics();
  const t0 = Date.now();
  await page.waitForTimeout(SECONDS * 1000);
  const b = await metrics();
  const wall = (Date.now() - t0) / 1000;
  const d = (k) => (b[k] - a[k]) / wall;
  console.log(`${label.padEnd(22)} main thread ${d('TaskDuration').toFixed(3)} s/s (script ${d('ScriptDuration').toFixed(3)}), ` +
    `${d('LayoutCount').toFixed(1)} layouts/s, ${d('RecalcStyleCount').toFixed(1)} style recalcs/s`);
}

await measure('running job, its view', `${base}/#/job/${id}`);
await measure('running job, the list', `${base}/#/`);
await browser.close();
demd.kill('SIGTERM');
await new Promise((res) => demd.once('exit', res));
fs.rmSync(tmp, { recursive: true, force: true });
console.log(`machine: ${os.cpus().length} cores, ${os.cpus()[0].model}; ${SECONDS} s per view`);
