// The statistics of each metric with the controllers side by side and, but for a tuning, the
// paired comparison of the controllers on the same samples; one picker of the metrics for both.
import { h, replace } from '../dom.js';
import { pairedTable, statisticsTable } from '../study-tables.js';
import { panel, select, setMetricsOf, setsOf, statisticsOf } from './widgets.js';

/** `view.pick(k)` re-simulates sample k; `tuned`: the study is a tuning (design "optimize"). */
export function statisticsPanel(view, study, tuned) {
  const statsBody = h('div');
  const pairedBody = h('div');
  let metricSet = 'table1';
  let current = study;

  function update(s) {
    current = s;
    const stats = statisticsOf(s);
    const shown = setMetricsOf(s, metricSet);
    replace(
      statsBody,
      stats.controllers.length
        ? statisticsTable(stats, shown, s.parameters ?? [], view.pick)
        : h('p', { class: 'muted' }, 'No samples yet.'),
    );
    replace(pairedBody, stats.controllers.length ? pairedTable(stats, shown) : null);
  }

  const node = h(
    'div',
    { class: 'study-tables' },
    panel(
      {},
      'Statistics per controller',
      select(
        'metrics',
        setsOf(study).map((x) => [x.key, x.label]),
        metricSet,
        (v) => {
          metricSet = v;
          update(current);
        },
      ),
      tuned
        ? 'Over the succeeded evaluations of each controller (sample k: its evaluation k, ' +
            'each with other gains); click a sample number to re-simulate it.'
        : 'Over the succeeded runs of each controller; click a sample number to re-simulate it.',
      statsBody,
    ),
    // A tuning's samples are its evaluations: sample k of two controllers are unrelated gains,
    // so no paired comparison of them (the tuned controllers' comes from the validation study).
    tuned
      ? null
      : panel(
          { 'data-figure': 'paired' },
          'Paired comparison',
          null,
          'On the same samples: how often controller a has the lower value (a failed run ' +
            'loses to a succeeded one; both failed, both not settled within T, or equal values ' +
            'are ties and left out).',
          pairedBody,
        ),
  );
  update(study);
  return { node, update, destroy() {} };
}
