// screenshots.mjs BASE_URL OUT_DIR: submits a job to the demd at BASE_URL through the page,
// waits until it has succeeded, and saves OUT_DIR/jobs.png (the job list), OUT_DIR/job.png
// (the finished job) and OUT_DIR/compare.png (it and a second job, retried, compared). Used by
// scripts/screenshots.sh.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';

const [base, out] = process.argv.slice(2);
if (!base || !out) { console.error('usage: node screenshots.mjs BASE_URL OUT_DIR'); process.exit(2); }
fs.mkdirSync(out, { recursive: true });
const JOB = JSON.parse(process.env.DEMD_SCREENSHOT_JOB || JSON.stringify({
  scene: 'earth_pressure', name: 'passive, 1200 grains', tags: ['screenshot', 'd50:5mm'],
  params: { count: 1200, d50: 0.005, length: 0.2, height: 0.1, wall_velocity: 0.1, u_over_h_end: 0.08 },
  output: { frames_at: [0.02, 0.05], frame_every: 0.02 },
  numerics: { threads: 2 },
}));

const api = async (method, p, body) => {
  const r = await fetch(`${base}/api/v1${p}`, { method, headers: { 'Content-Type': 'application/json' }, body: body && JSON.stringify(body) });
  if (!r.ok) throw new Error(`${method} ${p}: HTTP ${r.status} ${await r.text()}`);
  return r.json();
};

const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'demd-shots-'));
const ctx = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  viewport: { width: 1440, height: 900 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
try {
  const page = ctx.pages()[0] || await ctx.newPage();
  await page.goto(`${base}/#/`);
  await page.waitForSelector('#conn[data-state="sse"]');
  const job = await api('POST', '/jobs', JOB);
  // a second job, cancelled, and a third one waiting, so that the list shows several states
  const other = await api('POST', '/jobs', { ...JOB, name: 'seed 2', params: { ...JOB.params, seed: 2 } });
  console.log(`jobs ${job.id} and ${other.id} submitted; waiting for ${job.id}`);
  await page.waitForSelector(`li.job[data-id="${job.id}"][data-state="running"]`, { timeout: 60_000 });
  await page.waitForFunction((id) => {
    const b = document.querySelector(`li.job[data-id="${id}"] .bar`);
    return b && Number(b.getAttribute('aria-valuenow')) > 40;
  }, job.id, { timeout: 600_000, polling: 500 });
  await api('DELETE', `/jobs/${other.id}`);
  await page.waitForTimeout(500);
  await page.screenshot({ path: path.join(out, 'jobs.png') });
  console.log(`saved ${path.join(out, 'jobs.png')}`);
  await page.waitForSelector(`li.job[data-id="${job.id}"][data-state="succeeded"]`, { timeout: 900_000, polling: 1000 });
  await page.goto(`${base}/#/job/${job.id}`);
  await page.waitForFunction(() => /samples/.test(document.querySelector('#series-note').textContent));
  await page.waitForFunction(() => /grains/.test(document.querySelector('#grain-info').textContent));
  await page.check('#ov-forces');
  await page.waitForTimeout(800);
  await page.screenshot({ path: path.join(out, 'job.png'), fullPage: true });
  console.log(`saved ${path.join(out, 'job.png')}`);
  // the two runs compared (the cancelled one retried to its end)
  await api('POST', `/jobs/${other.id}/retry`);
  await page.goto(`${base}/#/`);
  await page.waitForSelector(`li.job[data-id="${other.id}"][data-state="succeeded"]`, { timeout: 900_000, polling: 1000 });
  for (const id of [job.id, other.id]) await page.check(`li.job[data-id="${id}"] input.pick`);
  await page.goto(`${base}/#/compare`);
  await page.waitForFunction(() => document.querySelectorAll('#compare-legend .legend-item').length >= 2, null, { timeout: 30_000 });
  await page.waitForTimeout(500);
  await page.screenshot({ path: path.join(out, 'compare.png') });
  console.log(`saved ${path.join(out, 'compare.png')}`);
} finally {
  await ctx.close();
  fs.rmSync(profile, { recursive: true, force: true });
}
