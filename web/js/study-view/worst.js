// The worst samples by a metric (for one controller or all, of a status or any): one page of
// the samples, sorted by the server; a click on a row re-simulates its sample.
import { h, replace } from '../dom.js';
import { isActive } from '../runs.js';
import { studyApi } from '../study-api.js';
import { TABLE1_METRICS, controllerLabel } from '../study-metrics.js';
import { samplesTable } from '../study-tables.js';
import { errorBox } from '../ui.js';
import { REFETCH_MS, metricOptionsOf, panel, select, statisticsOf } from './widgets.js';

const WORST_ROWS = 15;

/** `view`: {id, ctx, pick(k)} of the page; `load()` fetches the first page. */
export function worstPanel(view, study) {
  const { id, ctx } = view;
  let current = study;
  let lastFetch = 0;
  const worst = { metric: 'e_q.table_norm', controller: '', status: '' };
  const body = h('div');

  async function load() {
    lastFetch = Date.now();
    const page = await studyApi.samples(
      id,
      {
        sort: `-${worst.metric}`,
        controller: worst.controller,
        status: worst.status,
        limit: WORST_ROWS,
      },
      { signal: ctx.signal },
    );
    const shown = [worst.metric, ...TABLE1_METRICS.filter((m) => m !== worst.metric)];
    replace(
      body,
      page.samples.length
        ? samplesTable(page, shown, statisticsOf(current).controllers, view.pick)
        : h('p', { class: 'muted' }, 'No samples match.'),
    );
  }

  const reload = () =>
    load().catch((err) => err.name !== 'AbortError' && replace(body, errorBox(err)));
  const controllers = statisticsOf(study).controllers;
  const node = panel(
    { 'data-section': 'worst' },
    'Worst samples',
    [
      select('by', metricOptionsOf(study), worst.metric, (v) => {
        worst.metric = v;
        reload();
      }),
      select(
        'controller',
        [['', 'all'], ...controllers.map((c) => [String(c.index), controllerLabel(c)])],
        worst.controller,
        (v) => {
          worst.controller = v;
          reload();
        },
      ),
      select(
        'status',
        [
          ['', 'any'],
          ['succeeded', 'succeeded'],
          ['failed', 'failed'],
        ],
        worst.status,
        (v) => {
          worst.status = v;
          reload();
        },
      ),
    ],
    'Sorted by the metric, largest first. Click a row to re-simulate its sample and compare ' +
      'the runs.',
    body,
  );

  return {
    node,
    load,
    /** New samples: the page again, at most every REFETCH_MS while the study runs. */
    update(s) {
      current = s;
      if (isActive(s) && Date.now() - lastFetch <= REFETCH_MS) return Promise.resolve();
      return load();
    },
    destroy() {},
  };
}
