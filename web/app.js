// app.js: the demd browser console's entry: it wires the store (store.js), the event feed
// (feed.js), the job list (job_list.js), the job view (job_view.js), the studies
// (study_view.js) and the router (router.js).
import { request, getJSON, newIdempotencyKey } from './api.js';
import { Feed } from './feed.js';
import { JobForm } from './form.js';
import { loadJobs, renderList, setFilter } from './job_list.js';
import { JobView } from './job_view.js';
import { selectedJob, startRouter } from './router.js';
import { StudyView } from './study_view.js';
import { jobs, scheduleRender, setRenderer, upsert } from './store.js';
import { $, toast } from './ui.js';

async function loadScenes(form) {
  try {
    form.setCatalog(await getJSON('/scenes'));
  } catch (e) {
    $('#form-root').textContent = `Cannot load the scene templates: ${e.message}`;
  }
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
  setRenderer(() => { renderList(selectedJob()); jobView.render(); });
  const feed = new Feed({
    onEvent: (type, id, data) => jobView.onEvent(type, id, data),
    onPoll: () => jobView.onPoll(),
    onReconnect: () => loadJobs(),
  });
  $('#more').addEventListener('click', () => loadJobs(true));
  // the list's filter lives in the location (#/?state=failed): a reload or a shared link keeps it
  const wanted = new URLSearchParams(location.hash.split('?')[1] || '').get('state') || '';
  if ([...$('#state-filter').options].some((o) => o.value === wanted)) {
    $('#state-filter').value = wanted;
    setFilter(wanted);
  }
  $('#state-filter').addEventListener('change', (e) => {
    setFilter(e.target.value);
    const onList = /^(#\/?)?(\?.*)?$/.test(location.hash);  // #/, #/?state=..., or none
    if (onList)
      history.replaceState(null, '', e.target.value ? `#/?state=${e.target.value}` : '#/');
    scheduleRender();
  });
  const studyView = new StudyView();
  window.demdConsole.studyView = studyView;
  startRouter(jobView, studyView);
  loadScenes(form);
  loadJobs().then(() => feed.start());
  // elapsed and ETA tick once a second
  setInterval(() => { for (const j of jobs.values()) if (j.state === 'running' || j.state === 'queued') { scheduleRender(); break; } }, 1000);
}

init();
