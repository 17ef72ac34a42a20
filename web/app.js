// app.js: the demd browser console's entry: it wires the store (store.js), the event feed
// (feed.js), the job list (job_list.js), the job view (job_view.js), the studies
// (study_view.js), the runs compared (compare.js), the system (system_view.js), the
// notifications (notify.js) and the router (router.js).
import { request, getJSON, newIdempotencyKey } from './api.js';
import { Feed } from './feed.js';
import { JobForm } from './form.js';
import { CompareView } from './compare.js';
import { currentFilter, loadJobs, renderList, setFilter, setSelectionHook } from './job_list.js';
import { checkWatched } from './notify.js';
import { SystemView } from './system_view.js';
import { JobView } from './job_view.js';
import { selectedJob, startRouter } from './router.js';
import { StudyView } from './study_view.js';
import { fetchJob, jobs, scheduleRender, setCatalog, setRenderer, upsert } from './store.js';
import { $, toast } from './ui.js';

let scenesLoaded = null;
function loadScenes(form) {
  scenesLoaded = (async () => {
    try {
      const c = await getJSON('/scenes');
      setCatalog(c);
      form.setCatalog(c);
      scheduleRender();
    } catch (e) {
      $('#form-root').textContent = `Cannot load the scene templates: ${e.message}`;
    }
  })();
  return scenesLoaded;
}

// The form opened: afresh, or filled with job `from`'s normalised job ("clone into the form").
async function openForm(form, from) {
  await scenesLoaded;
  if (!from) { form.reset(); return; }
  if (!jobs.get(from)?.job) await fetchJob(from);
  const j = jobs.get(from);
  if (j && j.job && form.fill(j.job)) toast(`The form holds job ${from.slice(0, 8)}'s parameters`, 'info');
  else { toast(`Cannot clone job ${from.slice(0, 8)}`); form.reset(); }
}

async function submitJob(job) {
  const r = await request('POST', '/jobs', job, { 'Idempotency-Key': newIdempotencyKey() });
  const rec = upsert(r.data);
  toast(`Submitted job ${rec.id.slice(0, 8)}`, 'info');
  scheduleRender();
  location.hash = `#/job/${rec.id}`;
}

function init() {
  const jobView = new JobView();
  window.demdConsole.view = jobView;
  const form = new JobForm($('#form-root'), { onSubmit: submitJob });
  setRenderer(() => { renderList(selectedJob()); jobView.render(); checkWatched(); });
  const feed = new Feed({
    onEvent: (type, id, data) => jobView.onEvent(type, id, data),
    onPoll: () => jobView.onPoll(),
    onReconnect: () => loadJobs(),
  });
  $('#more').addEventListener('click', () => loadJobs(true));
  // the list's filter, search and sort live in the location (#/?state=failed&q=sand): a reload
  // or a shared link keeps them
  const wanted = new URLSearchParams(location.hash.split('?')[1] || '');
  const state = wanted.get('state') || '';
  if ([...$('#state-filter').options].some((o) => o.value === state)) $('#state-filter').value = state;
  $('#job-search').value = wanted.get('q') || '';
  setFilter({ state: $('#state-filter').value, q: $('#job-search').value.trim(), sort: wanted.get('sort') || '' });
  const filterChanged = () => {
    setFilter({ state: $('#state-filter').value, q: $('#job-search').value.trim(), sort: $('#job-sort').value });
    const onList = /^(#\/?)?(\?.*)?$/.test(location.hash);  // #/, #/?state=..., or none
    if (onList) {
      const f = currentFilter();
      const q = new URLSearchParams(Object.entries(f).filter(([, v]) => v)).toString();
      history.replaceState(null, '', q ? `#/?${q}` : '#/');
    }
    scheduleRender();
  };
  $('#state-filter').addEventListener('change', filterChanged);
  $('#job-search').addEventListener('input', filterChanged);
  $('#job-sort').addEventListener('change', filterChanged);
  const studyView = new StudyView();
  window.demdConsole.studyView = studyView;
  const compare = new CompareView();
  setSelectionHook(() => compare.selectionChanged());
  const system = new SystemView();
  loadScenes(form);
  startRouter(jobView, studyView, {
    onSubmit: (from) => openForm(form, from),
    onCompare: (shown) => (shown ? compare.open() : compare.close()),
    onSystem: (shown) => (shown ? system.open() : system.close()),
  });
  loadJobs().then(() => feed.start());
  // elapsed and ETA tick once a second
  setInterval(() => { for (const j of jobs.values()) if (j.state === 'running' || j.state === 'queued') { scheduleRender(); break; } }, 1000);
}

init();
