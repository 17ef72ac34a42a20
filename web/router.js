// router.js: the page's routes in the location hash: #/ (the list), #/submit (#/submit?from=ID:
// the form filled with job ID's parameters), #/job/ID, #/studies, #/study/ID, #/compare (the
// jobs ticked in the list, their curves overlaid), #/system (the queue and the workers).
import { scheduleRender } from './store.js';
import { $ } from './ui.js';

let route = { name: 'list' };

// the id of the job the page shows, or null
export function selectedJob() { return route.name === 'job' ? route.id : null; }

function parseRoute(hash) {
  const h = hash.replace(/^#\/?/, '');
  const m = /^job\/([A-Za-z0-9_-]+)/.exec(h);
  if (m) return { name: 'job', id: m[1] };
  const st = /^study\/([A-Za-z0-9_-]+)/.exec(h);
  if (st) return { name: 'study', id: st[1] };
  if (h.startsWith('studies')) return { name: 'studies' };
  if (h.startsWith('submit')) return { name: 'submit', from: new URLSearchParams(h.split('?')[1] || '').get('from') || '' };
  if (h.startsWith('compare')) return { name: 'compare' };
  if (h.startsWith('system')) return { name: 'system' };
  return { name: 'list' };
}

// hash: the one the event names (two quick changes both find location.hash at the second)
function applyRoute(view, studies, hooks, hash = location.hash) {
  const before = route;
  route = parseRoute(hash);
  document.body.dataset.route = route.name;
  $('#submit-view').hidden = route.name !== 'list' && route.name !== 'submit';
  $('#job-view').hidden = route.name !== 'job';
  $('#studies-view').hidden = route.name !== 'studies';
  $('#study-view').hidden = route.name !== 'study';
  $('#compare-view').hidden = route.name !== 'compare';
  $('#system-view').hidden = route.name !== 'system';
  const nav = route.name === 'list' ? '' : route.name === 'study' ? 'studies' : route.name;
  for (const a of document.querySelectorAll('nav a')) a.classList.toggle('active', a.getAttribute('href') === `#/${nav}`);
  if (route.name === 'job') view.open(route.id);
  else view.close();
  if (route.name === 'study') studies.open(route.id);
  else studies.close();
  if (route.name === 'studies') studies.showList();
  // the form opened anew starts afresh (no values or errors of its last use), or from a job
  if (route.name === 'submit' && (before.name !== 'submit' || before.from !== route.from)) hooks.onSubmit(route.from);
  if (route.name === 'compare') hooks.onCompare(true);
  else if (before.name === 'compare') hooks.onCompare(false);
  if (route.name === 'system') hooks.onSystem(true);
  else if (before.name === 'system') hooks.onSystem(false);
  scheduleRender();
}

// Shows the route of the hash now and on each change; view is the JobView, studies the
// StudyView; hooks.onSubmit(fromId) when the form is opened, hooks.onCompare(shown) and
// hooks.onSystem(shown).
export function startRouter(view, studies, hooks) {
  window.addEventListener('hashchange', (e) => applyRoute(view, studies, hooks, new URL(e.newURL).hash));
  applyRoute(view, studies, hooks);
}
