// The head of the study view: its name, status and progress (with the Slurm shards), and its
// actions (cancel, resume, a new study from this one, the CSV and JSON, delete).
import { h, replace } from '../dom.js';
import { isActive, statusCell } from '../runs.js';
import { studyApi, studyDownloads } from '../study-api.js';
import { confirmDialog, errorBox } from '../ui.js';

/** Statuses from which POST /api/studies/{id}/resume runs the missing samples again. */
const RESUMABLE = new Set(['incomplete', 'failed', 'cancelled', 'interrupted']);

/** A study on Slurm: one cell per shard (array task) with its state and samples. */
function shardsLine(study) {
  if (!study.shards) return null;
  return h(
    'p',
    { class: 'shards', 'data-shards': '' },
    h('span', { class: 'muted' }, 'Slurm shards: '),
    study.shards.map((s) =>
      h(
        'span',
        {
          class: `shard shard-${s.state}`,
          'data-shard': s.index,
          'data-state': s.state,
          title: `task ${s.job ?? '-'}`,
        },
        `${s.index}: ${s.state} ${s.samples_done}/${s.samples} `,
      ),
    ),
  );
}

/**
 * The head panel. `view`: {id, ctx, act(action), notify(node)} of the page: `act` POSTs a
 * study action and refreshes the page, `notify` shows an error above the panels.
 */
export function headPanel(view) {
  const { id, ctx } = view;
  const node = h('div', { class: 'page-head' });

  async function remove(study) {
    const ok = await confirmDialog(
      `Delete study #${id} ${study.name}?`,
      `Its ${study.samples_done ?? 0} stored samples and its document are removed from the ` +
        'database.',
      'Delete',
    );
    if (!ok) return;
    try {
      await studyApi.remove(id, { signal: ctx.signal });
      ctx.navigate('/studies');
    } catch (err) {
      if (err.name !== 'AbortError') view.notify(errorBox(err));
    }
  }

  function update(study) {
    const done = study.samples_done ?? 0;
    replace(
      node,
      h(
        'div',
        {},
        h('h1', {}, `Study #${study.id} ${study.name}`),
        h(
          'p',
          { class: 'subtitle' },
          statusCell(study),
          h('span', { 'data-progress': '' }, `${done} of ${study.samples} samples`),
          study.counts &&
            h(
              'span',
              { class: 'muted' },
              ` · ${study.counts.succeeded ?? 0} runs succeeded, ` +
                `${study.counts.failed ?? 0} failed`,
            ),
        ),
        shardsLine(study),
      ),
      h(
        'div',
        { class: 'actions' },
        isActive(study) &&
          h('button', { type: 'button', onclick: () => view.act(studyApi.cancel) }, 'Cancel'),
        RESUMABLE.has(study.status) &&
          h(
            'button',
            { type: 'button', onclick: () => view.act(studyApi.resume), 'data-resume': '' },
            'Resume',
          ),
        h('a', { class: 'button', href: `/studies/new?from=${id}` }, 'New study from this one'),
        h(
          'a',
          { class: 'button', href: studyDownloads.csv(id), download: `study-${id}.csv` },
          'CSV',
        ),
        h(
          'a',
          { class: 'button', href: studyDownloads.json(id), download: `study-${id}.json` },
          'JSON',
        ),
        h('button', { type: 'button', class: 'danger', onclick: () => remove(study) }, 'Delete'),
      ),
    );
  }

  return { node, update, destroy() {} };
}
