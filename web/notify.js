// notify.js: a browser notification when a watched job ends. The permission is asked for only
// on the user's click ("Notify me" on a job's page); the watched ids are kept for the tab
// (sessionStorage), and each is told of once.
import { TERMINAL, jobs } from './store.js';
import { toast } from './ui.js';

const KEY = 'demd-watched';
export const watching = new Set(load());
export const notifyStats = { sent: 0 };

function load() {
  try { return JSON.parse(sessionStorage.getItem(KEY) || '[]'); } catch { return []; }
}
function save() {
  try { sessionStorage.setItem(KEY, JSON.stringify([...watching])); } catch { /* private mode */ }
}

// Asks for the permission (on a click), then watches the job; resolves once decided.
export async function watchJob(id) {
  if (!id || typeof Notification === 'undefined') return;
  let p = Notification.permission;
  if (p === 'default') p = await Notification.requestPermission();
  if (p !== 'granted') { toast('Notifications are blocked for this page (the browser\'s site settings allow them)'); return; }
  if (watching.has(id)) watching.delete(id); else watching.add(id);
  save();
}

// After each change of the store: a notification for every watched job that has ended.
export function checkWatched() {
  if (!watching.size) return;
  for (const id of [...watching]) {
    const j = jobs.get(id);
    if (!j || !TERMINAL.has(j.state)) continue;
    watching.delete(id);
    save();
    if (typeof Notification === 'undefined' || Notification.permission !== 'granted') continue;
    const k = j.summary && typeof j.summary.K_max === 'number' ? ` · K_max ${j.summary.K_max.toPrecision(4)}` : '';
    const n = new Notification(`demd: ${j.name || `job ${id.slice(0, 8)}`} ${j.state}`, {
      body: j.error ? j.error : `${j.scene || ''}${k}`, tag: `demd-${id}` });
    n.onclick = () => { window.focus(); location.hash = `#/job/${id}`; };
    notifyStats.sent++;
  }
}
window.demdConsole.notifyStats = notifyStats;
