// What the study is: its error (when it ended without all its samples), its design and
// controllers, its varied parameters with their units and how they vary, and its times.
import { h, replace } from '../dom.js';
import { dateTime, duration, secondsBetween } from '../format.js';
import { describeParameter } from '../study-metrics.js';
import { card, controllerKey, facts, unitOf } from './widgets.js';

/** What ended the study in words: "This study was cancelled.", "This study failed: diverged". */
function errorTitle(status, reason) {
  const how = { cancelled: 'was cancelled', interrupted: 'was interrupted' }[status] ?? status;
  const same = !reason || reason === status;
  return same ? `This study ${how}.` : `This study ${how}: ${reason.replaceAll('_', ' ')}`;
}

export function summaryPanel() {
  const node = h('div');

  function update(study) {
    const doc = study.document ?? {};
    const design = doc.design ?? { type: study.design };
    const parameters = study.parameters ?? [];
    const error = study.error;
    const wall = secondsBetween(study.started_at, study.finished_at);
    replace(
      node,
      error &&
        h(
          'div',
          { class: 'error-box', role: 'alert' },
          h('strong', {}, errorTitle(study.status, error.reason)),
          error.message && h('p', {}, error.message),
        ),
      study.statistics_error &&
        h(
          'div',
          { class: 'error-box', role: 'alert', 'data-statistics-error': '' },
          h('strong', {}, 'Its statistics cannot be computed from what is stored: '),
          study.statistics_error,
        ),
      h(
        'div',
        { class: 'columns' },
        card(
          'Design',
          study.description && h('p', { class: 'muted' }, study.description),
          facts([
            ['design', design.type ?? study.design],
            design.samples != null && ['samples per grid point', String(design.samples)],
            design.seed != null && ['seed', String(design.seed)],
            ['samples N', String(study.samples)],
            ['controllers', controllerKey(study.controllers ?? [])],
          ]),
        ),
        card(
          'Varied parameters',
          h(
            'ul',
            { class: 'parameter-list' },
            (doc.parameters ?? parameters).map((p, i) =>
              h(
                'li',
                { 'data-pointer': p.pointer },
                h('code', {}, p.pointer),
                unitOf(parameters[i]) &&
                  h('span', { class: 'muted' }, ` (${unitOf(parameters[i])})`),
                p.values || p.linspace || p.logspace || p.geomspace || p.distribution
                  ? `: ${describeParameter(p)}`
                  : '',
              ),
            ),
          ),
          facts([
            ['created', dateTime(study.created_at)],
            ['started', dateTime(study.started_at)],
            ['finished', dateTime(study.finished_at)],
            ['wall time', duration(wall)],
          ]),
        ),
      ),
    );
  }

  return { node, update, destroy() {} };
}
