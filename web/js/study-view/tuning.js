// A tuning (design "optimize"): the convergence of each controller's objective, its best
// gains beside the starting ones, the tuned job and the validation study on fresh plants.
import { h, replace } from '../dom.js';
import { api } from '../api.js';
import { exportBar } from '../figure-export.js';
import { num } from '../format.js';
import { editLink, isActive } from '../runs.js';
import { studyApi } from '../study-api.js';
import { ConvergenceChart } from '../study-charts.js';
import { TABLE1_METRICS, controllerColor } from '../study-metrics.js';
import { pairedTable } from '../study-tables.js';
import { ECDF_HEIGHT, controllerKey, panel, statisticsOf, toggle } from './widgets.js';

const POLL_MS = 1000;

/** `view`: {ctx} of the page; `load()` fetches the comparisons. */
export function tuningPanel(view, study) {
  const { ctx } = view;
  let current = study;
  let chart = null;
  let logTuning = false;
  const tuningChart = h('div', { class: 'chart', 'data-chart': 'convergence' });
  const tuningGains = h('div');
  const comparisons = h('div', { 'data-figure': 'comparisons' });

  function draw() {
    const tuning = statisticsOf(current).tuning;
    if (!tuning) return;
    chart?.destroy();
    tuningChart.replaceChildren();
    chart = new ConvergenceChart(tuningChart, {
      width: Math.floor(tuningChart.clientWidth) || 640,
      height: ECDF_HEIGHT + 40,
      logY: logTuning,
      series: tuning.map((t) => ({
        label: t.label,
        color: controllerColor(t.index),
        evaluation: t.evaluation,
        objective: t.objective,
        best: t.best_so_far,
      })),
    });
    const rows = tuning.flatMap((t) =>
      t.parameters.map((pointer, i) =>
        h(
          'tr',
          { 'data-controller': t.index },
          i === 0
            ? h(
                'td',
                { rowspan: t.parameters.length },
                h('span', { class: 'swatch', style: `background:${controllerColor(t.index)}` }),
                t.label,
                h('br'),
                h(
                  'span',
                  { class: 'muted' },
                  `best J ${num(t.best_objective)} at evaluation `,
                  t.best_evaluation ?? '–',
                ),
              )
            : null,
          h('td', {}, h('code', {}, pointer)),
          h('td', { class: 'num' }, num(t.start_gains[i])),
          h(
            'td',
            { class: 'num', 'data-best': pointer },
            t.best_gains ? num(t.best_gains[i]) : '–',
          ),
        ),
      ),
    );
    replace(
      tuningGains,
      h(
        'table',
        { class: 'data', 'data-table': 'gains' },
        h(
          'thead',
          {},
          h(
            'tr',
            {},
            ...['controller', 'tuned field', 'start', 'best'].map((t) =>
              h('th', { scope: 'col' }, t),
            ),
          ),
        ),
        h('tbody', {}, rows),
      ),
    );
  }

  /** The tuned job (compare view, Edit as new run) and the validation study's paired rates. */
  async function load() {
    if (!statisticsOf(current).tuning) return;
    const parts = [];
    if (current.tuned_job_id != null) {
      const job = await api.job(current.tuned_job_id, { signal: ctx.signal });
      const ids = job.run_ids ?? [];
      parts.push(
        h(
          'p',
          { class: 'actions' },
          h(
            'a',
            {
              class: 'button',
              href: `/compare?runs=${ids.join(',')}`,
              'data-action': 'tuned-compare',
            },
            'Compare the tuned controllers',
          ),
          ' ',
          ids.length ? editLink({ id: ids[0] }, ids) : null,
        ),
      );
    }
    let pending = false;
    if (current.validation_study_id != null) {
      const v = await studyApi.get(current.validation_study_id, { signal: ctx.signal });
      pending = isActive(v);
      parts.push(
        h(
          'p',
          {},
          h('a', { href: `/studies/${v.id}`, 'data-action': 'validation' }, `Validation study #${v.id}`),
          ` on ${v.samples} fresh plants: ${v.status} (${v.samples_done} of ${v.samples})`,
        ),
        v.statistics?.paired?.length ? pairedTable(v.statistics, TABLE1_METRICS) : null,
      );
    }
    if (!parts.length) {
      parts.push(
        h(
          'p',
          { class: 'muted' },
          isActive(current)
            ? 'When the tuning ends, the tuned controllers run on the base scenario and on ' +
                'fresh plants.'
            : 'No comparisons.',
        ),
      );
    }
    replace(comparisons, h('div', {}, ...parts));
    if (pending && !ctx.signal?.aborted) setTimeout(() => load().catch(() => {}), POLL_MS);
  }

  const node = panel(
    { 'data-figure': 'tuning' },
    'Tuning',
    toggle('log-tuning', 'log scale', logTuning, (on) => {
      logTuning = on;
      draw();
    }),
    'Every controller tuned by the same algorithm, budget, seed and objective: J of each ' +
      'evaluation (points) and the best so far (line); the best gains beside the starting ones.',
    controllerKey(study.controllers ?? []),
    tuningChart,
    exportBar(() => ({
      chart,
      title: `Tuning of study #${view.id}: objective J per evaluation`,
      name: `study-${view.id}-tuning`,
    })),
    tuningGains,
    h('h3', {}, 'The tuned controllers'),
    comparisons,
  );

  let lastStatus = study.status;
  return {
    node,
    load,
    update(s) {
      current = s;
      draw();
      if (s.status !== lastStatus) load().catch(() => {});
      lastStatus = s.status;
    },
    destroy() {
      chart?.destroy();
    },
  };
}
