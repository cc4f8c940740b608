// Entry point: routes of the dashboard (history API; the server answers index.html for each),
// and the question for the access token of a server started with --token.
import { onTokenNeeded } from './api.js';
import { h } from './dom.js';
import { createRouter } from './router.js';
import { comparePage } from './pages/compare.js';
import { newRunPage } from './pages/new-run.js';
import { runPage } from './pages/run.js';
import { runsListPage } from './pages/runs-list.js';
import { tokenDialog } from './ui.js';

/** A page whose modules load on its first visit: the run pages never wait for the study pages. */
const onDemand = (load, name) => async (ctx) => (await load())[name](ctx);
const studiesListPage = onDemand(() => import('./pages/studies-list.js'), 'studiesListPage');
const newStudyPage = onDemand(() => import('./pages/studies-new.js'), 'newStudyPage');
const studyPage = onDemand(() => import('./pages/studies-view.js'), 'studyPage');
const studiesComparePage = onDemand(
  () => import('./pages/studies-compare.js'),
  'studiesComparePage',
);

async function notFound(ctx) {
  ctx.outlet.append(
    h('h1', {}, 'Page not found'),
    h('p', {}, 'Nothing lives at this address. ', h('a', { href: '/' }, 'Go to the runs.')),
  );
}

const routes = [
  { pattern: /^\/$/, page: runsListPage, nav: 'runs', title: 'Runs' },
  { pattern: /^\/new$/, page: newRunPage, nav: 'new', title: 'New run' },
  { pattern: /^\/runs\/(\d+)$/, page: runPage, nav: 'runs', title: 'Run' },
  { pattern: /^\/compare$/, page: comparePage, nav: 'runs', title: 'Compare' },
  { pattern: /^\/studies$/, page: studiesListPage, nav: 'studies', title: 'Studies' },
  { pattern: /^\/studies\/new$/, page: newStudyPage, nav: 'new-study', title: 'New study' },
  {
    pattern: /^\/studies\/compare$/,
    page: studiesComparePage,
    nav: 'studies',
    title: 'Compare studies',
  },
  { pattern: /^\/studies\/(\d+)$/, page: studyPage, nav: 'studies', title: 'Study' },
  { pattern: /^/, page: notFound, title: 'Not found' },
];

onTokenNeeded(tokenDialog);

createRouter(routes, document.getElementById('app'), {
  onChange(url, route) {
    document.title = `${route.title} · nonholo`;
    for (const a of document.querySelectorAll('[data-nav]')) {
      a.classList.toggle('current', a.dataset.nav === route.nav);
    }
  },
}).start();
