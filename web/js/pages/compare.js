// Compare view ("/compare?runs=1,2"): the paper's figures with every run overlaid (one fixed
// style per run, by its place in the URL), a Table I style metrics table and the parameters
// that differ. Runs that are still queued or running fill in as they finish; runs of the URL
// that do not exist (deleted since the link was made) are named, and the others shown.
import { api } from '../api.js';
import { STYLE_COUNT, runStyle } from '../colors.js';
import { h, replace } from '../dom.js';
import { FigureBoard } from '../figures.js';
import { paperRows } from '../paper.js';
import {
  MAX_COMPARE,
  coverageText,
  editLink,
  failureText,
  hasSeries,
  isActive,
  runChip,
  statusCell,
} from '../runs.js';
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

function runList(entries, ids) {
  return h(
    'ul',
    { class: 'run-list' },
    entries.map(({ run, style }) =>
      h(
        'li',
        { 'data-run': run.id },
        runChip(run, style),
        statusCell(run),
        h('span', { class: 'coverage', 'data-coverage': run.id }, coverageText(run)),
        run.error && h('span', { class: 'failure' }, failureText(run)),
        editLink(run, ids),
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
    withWarnings.map((e) => h('div', {}, runChip(e.run, e.style), assumptionReport(e.run))),
  );
}

/** What is left out: runs that do not exist, and ids beyond what a comparison holds. */
function missingNote(gone, extra) {
  const list = (ids) => ids.map((id) => `#${id}`).join(', ');
  return [
    gone.length > 0 &&
      h(
        'p',
        { class: 'warning', 'data-gone': gone.join(',') },
        `${gone.length > 1 ? 'Runs' : 'Run'} ${list(gone)} ${gone.length > 1 ? 'do' : 'does'} ` +
          'not exist (deleted, or never created); the others are shown.',
      ),
    extra.length > 0 &&
      h(
        'p',
        { class: 'warning' },
        `A comparison holds at most ${MAX_COMPARE} runs: ${list(extra)} left out.`,
      ),
  ];
}

/**
 * The study and sample the runs re-simulate ("?study=3&sample=17", set by the study view), as a
 * link back to the study, or null.
 */
function studyLink(query) {
  const [study, sample] = ['study', 'sample'].map((k) => Number(query.get(k) ?? NaN));
  if (!Number.isInteger(study) || study < 1 || !Number.isInteger(sample) || sample < 0) return null;
  return h(
    'p',
    { class: 'study-link', 'data-study-link': study },
    `Sample #${sample} of `,
    h('a', { href: `/studies/${study}` }, `study #${study}`),
    ', re-simulated with full series.',
  );
}

export async function comparePage(ctx) {
  const named = parseIds(ctx.query.get('runs'));
  const ids = named.slice(0, MAX_COMPARE);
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
  const gone = new Set();
  ctx.onLeave(() => board?.destroy());
  // One style per place in the URL, so that a run keeps its colour when another is deleted.
  const styleOf = (id) => runStyle(ids.indexOf(id) % STYLE_COUNT);

  /** Reads runs one by one: ended ones are kept (they never change), missing ones noted. */
  async function check(list) {
    await Promise.all(
      list.map(async (id) => {
        try {
          const run = await api.run(id, { signal: ctx.signal });
          if (!isActive(run)) ended.set(id, run);
        } catch (err) {
          if (err.status !== 404) throw err;
          gone.add(id);
        }
      }),
    );
  }

  // The compare summaries carry no scenario or series description: read each ended run in full
  // (once; it never changes).
  async function details(runs) {
    const stale = runs.filter((r) => !isActive(r) && ended.get(r.id)?.status !== r.status);
    await check(stale.map((r) => r.id));
    return runs.map((r) => (isActive(r) ? r : (ended.get(r.id) ?? r)));
  }

  function renderHead(entries) {
    const present = entries.map((e) => e.run.id);
    const done = entries.filter((e) => !isActive(e.run));
    replace(
      head,
      h(
        'div',
        { class: 'page-head' },
        h('h1', {}, entries.length === 1 ? 'One run' : `Compare ${entries.length} runs`),
      ),
      studyLink(ctx.query),
      runList(entries, present),
      done.length < entries.length &&
        h('p', { class: 'card muted' }, 'The figures and metrics fill in as the runs finish.'),
    );
    document.title = `Compare ${present.map((id) => `#${id}`).join(', ')} · nonholo`;
  }

  async function render({ runs, parameters }) {
    const byId = new Map(runs.map((r) => [r.id, r]));
    const entries = ids
      .filter((id) => byId.has(id))
      .map((id) => ({ run: byId.get(id), style: styleOf(id) }));
    replace(notice, missingNote([...gone], named.slice(MAX_COMPARE)));
    renderHead(entries);
    const done = entries.filter((e) => !isActive(e.run));
    const key = done.map((e) => `${e.run.id}:${e.run.status}`).join(',');
    if (key === plotted) return;
    plotted = key;
    delete tables.dataset.paperChecked;
    board?.destroy();
    figures.replaceChildren();
    const drawable = done.filter((e) => hasSeries(e.run));
    if (drawable.length) {
      board = new FigureBoard(figures, drawable, { signal: ctx.signal });
      board.ready.catch((err) => err.name !== 'AbortError' && figures.append(errorBox(err)));
    }
    const showTables = () =>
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
    showTables();
    // The paper's columns once the figures have their data (the preset is one more request).
    await board?.ready.catch(() => {});
    const papers = await paperRows(entries.map((e) => e.run));
    if (ctx.signal.aborted || key !== plotted) return;
    entries.forEach((e, i) => {
      e.paper = papers[i];
    });
    if (papers.some(Boolean)) showTables();
    tables.dataset.paperChecked = 'true';
  }

  function renderNone() {
    board?.destroy();
    figures.replaceChildren();
    tables.replaceChildren();
    replace(head, h('div', { class: 'page-head' }, h('h1', {}, 'Compare runs')));
    replace(
      notice,
      missingNote([...gone], named.slice(MAX_COMPARE)),
      h(
        'p',
        { class: 'empty card' },
        'None of these runs exist. ',
        h('a', { href: '/' }, 'Go to the runs.'),
      ),
    );
  }

  /** The comparison of the runs that exist; a 404 (one was deleted) reads them one by one. */
  async function compare(first) {
    const present = ids.filter((id) => !gone.has(id));
    const [res, checked] = await Promise.allSettled([
      api.compare(present, { signal: ctx.signal }),
      first && check(present),
    ]);
    if (checked.status === 'rejected') throw checked.reason;
    if (res.status === 'fulfilled') return res.value;
    if (res.reason.status !== 404) throw res.reason;
    // The first time the runs were read alongside; later, one has gone since.
    if (!first) await check(present);
    if (!present.some((id) => gone.has(id))) throw res.reason;
    return ids.some((id) => !gone.has(id)) ? compare(false) : null;
  }

  let first = true;
  await poll(
    ctx,
    POLL_MS,
    async () => {
      const res = await compare(first);
      first = false;
      if (!res) {
        renderNone();
        return false;
      }
      await render({ runs: await details(res.runs), parameters: res.parameters });
      return res.runs.some(isActive);
    },
    (err) => replace(notice, errorBox(err)),
  )();
}
