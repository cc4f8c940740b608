// Run view ("/runs/{id}"): the paper's figures for one run, its metrics, the assumption report,
// the resolved scenario and downloads. A failed run shows why and plots what it recorded.
import { api, downloads } from '../api.js';
import { h, replace } from '../dom.js';
import { dateTime, duration, num } from '../format.js';
import { FigureBoard } from '../figures.js';
import { controllerName, failureText, hasSeries, isActive, runColor, statusCell } from '../runs.js';
import { assumptionReport, metricsTable, scenarioBlock } from '../tables.js';
import { confirmDialog, errorBox, poll } from '../ui.js';

const POLL_MS = 700;

function timings(run) {
  const t = run.timings ?? {};
  const items = [
    ['created', dateTime(run.created_at)],
    ['started', dateTime(run.started_at)],
    ['finished', dateTime(run.finished_at)],
    ['time in queue', duration(t.queued_s)],
    ['time running', duration(t.run_s)],
    ['steps (rejected)', t.steps == null ? '—' : `${t.steps} (${t.rejected_steps ?? 0})`],
    ['right-hand-side evaluations', t.rhs_evals ?? '—'],
    ['recorded samples', run.series ? `${run.series.rows} at ${num(run.series.rate)} Hz` : '—'],
  ];
  return h(
    'dl',
    { class: 'facts' },
    items.flatMap(([k, v]) => [h('dt', {}, k), h('dd', {}, v)]),
  );
}

export async function runPage(ctx) {
  const id = Number(ctx.params[0]);
  const head = h('div', { class: 'page-head' });
  const body = h('div');
  const notice = h('div');
  replace(ctx.outlet, head, notice, body);
  let board = null;
  let shownStatus = null;
  ctx.onLeave(() => board?.destroy());

  let jobRuns = null;
  const actions = (run) =>
    h(
      'div',
      { class: 'actions' },
      jobRuns?.length > 1 &&
        h(
          'a',
          { class: 'button', href: `/compare?runs=${jobRuns.join(',')}` },
          `Compare the ${jobRuns.length} runs of its job`,
        ),
      h(
        'a',
        { class: 'button', href: downloads.csv(run.id), download: `run-${run.id}.csv` },
        'CSV',
      ),
      h(
        'a',
        { class: 'button', href: downloads.json(run.id), download: `run-${run.id}.json` },
        'JSON',
      ),
      isActive(run) && h('button', { type: 'button', onclick: () => cancel(run) }, 'Cancel'),
      h('button', { type: 'button', class: 'danger', onclick: () => remove(run) }, 'Delete'),
    );

  function renderHead(run) {
    replace(
      head,
      h(
        'div',
        {},
        h('h1', {}, `#${run.id} ${run.name}`),
        h('p', { class: 'subtitle' }, controllerName(run), ' · ', statusCell(run)),
      ),
      actions(run),
    );
  }

  function renderBody(run) {
    board?.destroy();
    board = null;
    const failure = failureText(run);
    const figures = h('div', { class: 'figures' });
    replace(
      body,
      failure &&
        h(
          'div',
          { class: 'error-box', role: 'alert', 'data-failure': run.error.reason },
          h(
            'strong',
            {},
            `This run ${run.status === 'failed' ? 'failed' : `was ${run.status}`}: ${failure}.`,
          ),
          run.error.message && h('p', {}, run.error.message),
          hasSeries(run) && h('p', {}, 'The figures show what was recorded up to that time.'),
        ),
      isActive(run) &&
        h(
          'p',
          { class: 'card muted' },
          `This run is ${run.status}; its figures and metrics appear when it finishes.`,
        ),
      figures,
      h(
        'section',
        { class: 'card' },
        h('h2', {}, 'Metrics'),
        run.metrics
          ? metricsTable([{ run, color: runColor(0) }])
          : h('p', { class: 'muted' }, 'No metrics for this run.'),
      ),
      h(
        'div',
        { class: 'columns' },
        h('section', { class: 'card' }, h('h2', {}, 'Assumptions'), assumptionReport(run)),
        h('section', { class: 'card' }, h('h2', {}, 'Timings'), timings(run)),
      ),
      h('section', { class: 'card' }, scenarioBlock(run)),
    );
    if (hasSeries(run)) {
      board = new FigureBoard(figures, [{ run, color: runColor(0) }], { signal: ctx.signal });
      board.ready.catch((err) => err.name !== 'AbortError' && figures.append(errorBox(err)));
    }
  }

  async function cancel(run) {
    try {
      await api.cancel(run.id, { signal: ctx.signal });
      refresh();
    } catch (err) {
      if (err.name !== 'AbortError') replace(notice, errorBox(err));
    }
  }

  async function remove(run) {
    if (
      !(await confirmDialog(
        `Delete run #${run.id} ${run.name}?`,
        'Its samples, metrics and scenario are removed from the database.',
        'Delete',
      ))
    )
      return;
    try {
      await api.remove(run.id, { signal: ctx.signal });
      ctx.navigate('/');
    } catch (err) {
      if (err.name !== 'AbortError') replace(notice, errorBox(err));
    }
  }

  const refresh = poll(
    ctx,
    POLL_MS,
    async () => {
      const run = await api.run(id, { signal: ctx.signal });
      jobRuns ??= (await api.job(run.job_id, { signal: ctx.signal })).runs.map((r) => r.id);
      document.title = `#${run.id} ${run.name} · nonholo`;
      renderHead(run);
      if (run.status !== shownStatus) {
        shownStatus = run.status;
        renderBody(run);
      }
      return isActive(run);
    },
    (err) => replace(notice, errorBox(err)),
  );
  await refresh();
}
