// router.js: the page's routes in the location hash: #/ (the list), #/submit, #/job/ID.
import { scheduleRender } from './store.js';
import { $ } from './ui.js';

let route = { name: 'list' };

// the id of the job the page shows, or null
export function selectedJob() { return route.name === 'job' ? route.id : null; }

function parseRoute() {
  const h = location.hash.replace(/^#\/?/, '');
  const m = /^job\/([A-Za-z0-9_-]+)/.exec(h);
  if (m) return { name: 'job', id: m[1] };
  if (h.startsWith('submit')) return { name: 'submit' };
  return { name: 'list' };
}

function applyRoute(view) {
  route = parseRoute();
  document.body.dataset.route = route.name;
  $('#submit-view').hidden = route.name === 'job';
  $('#job-view').hidden = route.name !== 'job';
  for (const a of document.querySelectorAll('nav a')) a.classList.toggle('active', a.getAttribute('href') === `#/${route.name === 'list' ? '' : route.name}`);
  if (route.name === 'job') view.open(route.id);
  else view.close();
  scheduleRender();
}

// Shows the route of the hash now and on each change; view is the JobView.
export function startRouter(view) {
  window.addEventListener('hashchange', () => applyRoute(view));
  applyRoute(view);
}
