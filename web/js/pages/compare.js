// Compare view ("/compare?runs=1,2"): the paper's figures with every run overlaid (one fixed
// colour per run, in the order of the URL), a Table I style metrics table and the parameters
// that differ. Runs that are still queued or running fill in as they finish.
import { api } from '../api.js';
import { h, replace } from '../dom.js';
import { FigureBoard } from '../figures.js';
import { failureText, hasSeries, isActive, runChip, runColor, statusCell } from '../runs.js';
import { assumptionReport, metricsTable, parameterTable } from '../tables.js';
import { errorBox, poll } from '../ui.js';

const POLL_MS = 700;

function parseIds(text) {
  return [
    ...new Set(
      (text || '')
        .split(',')
        .map(Number)
        .filter((n) => Number.isInteger(n) && n > 0),
    ),
  ];
}

function runList(entries) {
  return h(
    'ul',
    { class: 'run-list' },
    entries.map(({ run, color }) =>
      h(
        'li',
        { 'data-run': run.id },
        runChip(run, color),
        ' ',
        statusCell(run),
        run.error && h('span', { class: 'failure' }, failureText(run)),
      ),
    ),
  );
}

function warnings(entries) {
  const withWarnings = entries.filter((e) => e.run.assumptions?.warnings?.length);
  if (!withWarnings.length) return null;
  return h(
    'section',
    { class: 'card' },
    h('h2', {}, 'Assumption warnings'),
    withWarnings.map((e) => h('div', {}, runChip(e.run, e.color), assumptionReport(e.run))),
  );
}

export async function comparePage(ctx) {
  const ids = parseIds(ctx.query.get('runs'));
  if (!ids.length) {
    replace(
      ctx.outlet,
      h('h1', {}, 'Compare runs'),
      h(
        'p',
        { class: 'empty card' },
        'No runs named. Select runs on the ',
        h('a', { href: '/' }, 'Runs'),
        ' page and press Compare, ' + 'or open /compare?runs=1,2.',
      ),
    );
    return;
  }
  const head = h('div');
  const notice = h('div');
  const figures = h('div', { class: 'figures' });
  const tables = h('div');
  replace(ctx.outlet, head, notice, figures, tables);
  let board = null;
  let plotted = '';
  const ended = new Map();
  ctx.onLeave(() => board?.destroy());

  // The compare summaries carry no scenario or series description: read each run in full
  // (once it has ended it never changes). The first time, alongside the comparison.
  async function details(runs) {
    const stale = runs.filter((r) => !isActive(r) && ended.get(r.id)?.status !== r.status);
    await Promise.all(
      stale.map(async (r) => ended.set(r.id, await api.run(r.id, { signal: ctx.signal }))),
    );
    return runs.map((r) => (isActive(r) ? r : ended.get(r.id)));
  }
  const prefetch = (id) =>
    api.run(id, { signal: ctx.signal }).then((run) => {
      if (!isActive(run)) ended.set(id, run);
    });

  function render({ runs, parameters }) {
    const byId = new Map(runs.map((r) => [r.id, r]));
    const entries = ids
      .filter((id) => byId.has(id))
      .map((id, i) => ({ run: byId.get(id), color: runColor(i) }));
    const done = entries.filter((e) => !isActive(e.run));
    replace(
      head,
      h('div', { class: 'page-head' }, h('h1', {}, `Compare ${entries.length} runs`)),
      runList(entries),
      done.length < entries.length &&
        h('p', { class: 'card muted' }, 'The figures and metrics fill in as the runs finish.'),
    );
    document.title = `Compare ${entries.map((e) => `#${e.run.id}`).join(', ')} · nonholo`;
    const key = done.map((e) => `${e.run.id}:${e.run.status}`).join(',');
    if (key === plotted) return;
    plotted = key;
    board?.destroy();
    figures.replaceChildren();
    const drawable = done.filter((e) => hasSeries(e.run));
    if (drawable.length) {
      board = new FigureBoard(figures, drawable, { signal: ctx.signal });
      board.ready.catch((err) => err.name !== 'AbortError' && figures.append(errorBox(err)));
    }
    replace(
      tables,
      h('section', { class: 'card' }, h('h2', {}, 'Metrics'), metricsTable(entries)),
      warnings(done),
      h(
        'section',
        { class: 'card' },
        h('h2', {}, 'Parameters'),
        parameterTable(entries, parameters ?? []),
      ),
    );
  }

  let first = true;
  await poll(
    ctx,
    POLL_MS,
    async () => {
      const [{ runs, parameters }] = await Promise.all([
        api.compare(ids, { signal: ctx.signal }),
        ...(first ? ids.map(prefetch) : []),
      ]);
      first = false;
      notice.replaceChildren();
      render({ runs: await details(runs), parameters });
      return runs.some(isActive);
    },
    (err) => replace(notice, errorBox(err)),
  )();
}
