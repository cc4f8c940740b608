// Run view ("/runs/{id}"): the paper's figures for one run, its metrics, the assumption report,
// the resolved scenario and downloads. A failed run shows why and plots what it recorded; a run
// that does not exist (deleted, perhaps while this page was open) says so and nothing else.
import { api, downloads } from '../api.js';
import { runStyle } from '../colors.js';
import { h, replace } from '../dom.js';
import { dateTime, duration, num, timeOfDay } from '../format.js';
import { FigureBoard } from '../figures.js';
import { paperRows } from '../paper.js';
import {
  controllerName,
  coverageText,
  editLink,
  failureText,
  hasSeries,
  isActive,
  statusCell,
} from '../runs.js';
import { assumptionReport, metricsTable, scenarioBlock } from '../tables.js';
import { confirmDialog, errorBox, poll } from '../ui.js';

const POLL_MS = 700;
/** Runs shorter than this (s, from creation to the end) get their times to the millisecond. */
const SHORT_RUN_S = 10;

function timings(run) {
  const t = run.timings ?? {};
  const ms = (t.queued_s ?? 0) + (t.run_s ?? Infinity) < SHORT_RUN_S;
  const items = [
    ['created', dateTime(run.created_at)],
    ['started', timeOfDay(run.started_at, { ms })],
    ['finished', timeOfDay(run.finished_at, { ms })],
    ['time in queue', duration(t.queued_s)],
    ['time running (wall clock)', duration(t.run_s)],
    ['simulated time', coverageText(run)],
    ['steps (rejected)', t.steps == null ? '—' : `${t.steps} (${t.rejected_steps ?? 0})`],
    ['right-hand-side evaluations', t.rhs_evals ?? '—'],
    ['recorded samples', run.series ? `${run.series.rows} at ${num(run.series.rate)} Hz` : '—'],
  ];
  return h(
    'dl',
    { class: 'facts', 'data-facts': 'timings' },
    items.flatMap(([k, v]) => [h('dt', {}, k), h('dd', {}, v)]),
  );
}

export async function runPage(ctx) {
  const id = Number(ctx.params[0]);
  const head = h('div', { class: 'page-head' });
  const body = h('div');
  const notice = h('div');
  const trouble = h('div');
  replace(ctx.outlet, head, trouble, notice, body);
  let board = null;
  let shownStatus = null;
  ctx.onLeave(() => board?.destroy());

  let jobRuns = null;
  const actions = (run) =>
    h(
      'div',
      { class: 'actions' },
      editLink(run),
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

  /** The page of a run that does not exist (any more). */
  function renderGone() {
    board?.destroy();
    board = null;
    document.title = `Run #${id} not found · nonholo`;
    replace(
      head,
      h('div', {}, h('h1', {}, `Run #${id} does not exist`)),
      h('div', { class: 'actions' }, h('a', { class: 'button', href: '/' }, 'Go to the runs')),
    );
    trouble.replaceChildren();
    notice.replaceChildren();
    replace(
      body,
      h(
        'p',
        { class: 'card', 'data-gone': id },
        `There is no run #${id} in the database: it was deleted, or never existed. Its ` +
          'figures and metrics are gone with it.',
      ),
    );
  }

  async function renderBody(run) {
    board?.destroy();
    board = null;
    const failure = failureText(run);
    const figures = h('div', { class: 'figures' });
    const metrics = h('section', { class: 'card' }, h('h2', {}, 'Metrics'));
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
      metrics,
      h(
        'div',
        { class: 'columns' },
        h('section', { class: 'card' }, h('h2', {}, 'Assumptions'), assumptionReport(run)),
        h('section', { class: 'card' }, h('h2', {}, 'Timings'), timings(run)),
      ),
      h('section', { class: 'card' }, scenarioBlock(run)),
    );
    const style = runStyle(0);
    if (hasSeries(run)) {
      board = new FigureBoard(figures, [{ run, style }], { signal: ctx.signal });
      board.ready.catch((err) => err.name !== 'AbortError' && figures.append(errorBox(err)));
    }
    if (!run.metrics) {
      metrics.append(h('p', { class: 'muted' }, 'No metrics for this run.'));
      return;
    }
    const table = metricsTable([{ run, style }]);
    metrics.append(table);
    // The paper's column once the figures have their data (the preset is one more request).
    await board?.ready.catch(() => {});
    const [paper] = await paperRows([run]);
    if (ctx.signal.aborted) return;
    if (paper) table.replaceWith(metricsTable([{ run, style, paper }]));
    metrics.dataset.paperChecked = 'true';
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
      let run;
      try {
        run = await api.run(id, { signal: ctx.signal });
        jobRuns ??= (await api.job(run.job_id, { signal: ctx.signal })).runs.map((r) => r.id);
      } catch (err) {
        if (err.status !== 404) throw err;
        renderGone();
        return false;
      }
      document.title = `#${run.id} ${run.name} · nonholo`;
      trouble.replaceChildren();
      renderHead(run);
      if (run.status !== shownStatus) {
        shownStatus = run.status;
        await renderBody(run);
      }
      return isActive(run);
    },
    (err) => replace(trouble, errorBox(err)),
  );
  await refresh();
}
