// router.js: the page's routes in the location hash: #/ (the list), #/submit, #/job/ID,
// #/studies, #/study/ID.
import { scheduleRender } from './store.js';
import { $ } from './ui.js';

let route = { name: 'list' };

// the id of the job the page shows, or null
export function selectedJob() { return route.name === 'job' ? route.id : null; }

function parseRoute() {
  const h = location.hash.replace(/^#\/?/, '');
  const m = /^job\/([A-Za-z0-9_-]+)/.exec(h);
  if (m) return { name: 'job', id: m[1] };
  const st = /^study\/([A-Za-z0-9_-]+)/.exec(h);
  if (st) return { name: 'study', id: st[1] };
  if (h.startsWith('studies')) return { name: 'studies' };
  if (h.startsWith('submit')) return { name: 'submit' };
  return { name: 'list' };
}

function applyRoute(view, studies) {
  route = parseRoute();
  document.body.dataset.route = route.name;
  $('#submit-view').hidden = route.name !== 'list' && route.name !== 'submit';
  $('#job-view').hidden = route.name !== 'job';
  $('#studies-view').hidden = route.name !== 'studies';
  $('#study-view').hidden = route.name !== 'study';
  const nav = route.name === 'list' ? '' : route.name === 'study' ? 'studies' : route.name;
  for (const a of document.querySelectorAll('nav a')) a.classList.toggle('active', a.getAttribute('href') === `#/${nav}`);
  if (route.name === 'job') view.open(route.id);
  else view.close();
  if (route.name === 'study') studies.open(route.id);
  else studies.close();
  if (route.name === 'studies') studies.showList();
  scheduleRender();
}

// Shows the route of the hash now and on each change; view is the JobView, studies the
// StudyView.
export function startRouter(view, studies) {
  window.addEventListener('hashchange', () => applyRoute(view, studies));
  applyRoute(view, studies);
}
