// Runs list ("/"): newest first, paginated, filtered by status, controller and name; select runs
// to compare (at most as many as a comparison holds); delete with confirmation. Queued and
// running runs update in place. Each page and each filter is a history entry: its URL holds the
// filters, the page's cursor and the cursors of the newer pages, so Back, Forward, reload and a
// shared link all show the same page, and Newer goes one page up from there.
import { api } from '../api.js';
import { h, replace } from '../dom.js';
import { dateTime, duration, fixed, secondsBetween, seconds } from '../format.js';
import {
  CONTROLLERS,
  MAX_COMPARE,
  STATUSES,
  controllerName,
  coverageText,
  isActive,
  isPartial,
  reached,
  statusCell,
} from '../runs.js';
import { confirmDialog, errorBox, poll } from '../ui.js';

const PAGE_SIZE = 20;
const POLL_MS = 1000;
const NORMS = [
  ['e_q', '‖e_q‖'],
  ['e_u', '‖e_u‖'],
  ['tau', '‖τ‖'],
];

function runDuration(run) {
  return run.timings?.run_s ?? secondsBetween(run.started_at, run.finished_at);
}

function select(name, label, options, value) {
  return h(
    'label',
    {},
    label,
    h(
      'select',
      { name },
      h('option', { value: '' }, 'any'),
      options.map(([v, text]) => h('option', { value: v, selected: v === value }, text)),
    ),
  );
}

/** The norm of a run's Table I column, marked with the time it covers when it ended early. */
function normCell(run, key, label) {
  const partial = isPartial(run) && run.metrics;
  const t = reached(run);
  return h(
    'td',
    {
      class: partial ? 'num partial' : 'num',
      'data-metric': `table1.${key}`,
      'data-label': label,
      title: partial ? `over 0–${seconds(t)} only: the run was ${run.status}` : null,
    },
    fixed(run.metrics?.table1?.[key]),
    partial && h('span', { class: 'partial-mark' }, `to ${t == null ? '?' : seconds(t)}`),
  );
}

export async function runsListPage(ctx) {
  const filters = {};
  let newer = [];
  let cursor = '';
  /** Reads filters, cursor and the newer pages' cursors from a query. */
  function fromQuery(query) {
    for (const k of ['status', 'controller', 'q']) filters[k] = query.get(k) || '';
    cursor = query.get('cursor') || '';
    newer = cursor ? (query.get('newer') || '').split(',').filter(Boolean) : [];
  }
  fromQuery(ctx.query);
  const selected = new Set();
  let runs = [];
  let nextCursor = null;

  const message = h('div');
  const tbody = h('tbody');
  const compareButton = h(
    'button',
    { type: 'button', class: 'primary', disabled: true },
    'Compare selected',
  );
  const pager = h('div', { class: 'pager' });
  const form = h(
    'form',
    { class: 'filters', role: 'search' },
    select(
      'status',
      'Status',
      STATUSES.map((s) => [s, s]),
      filters.status,
    ),
    select('controller', 'Controller', Object.entries(CONTROLLERS), filters.controller),
    h(
      'label',
      {},
      'Name',
      h('input', {
        type: 'search',
        name: 'q',
        value: filters.q,
        placeholder: 'e.g. paper',
        autocomplete: 'off',
      }),
    ),
  );
  const table = h(
    'div',
    { class: 'table-wrap' },
    h(
      'table',
      { class: 'runs', 'data-table': 'runs' },
      h(
        'thead',
        {},
        h(
          'tr',
          {},
          h('th', { scope: 'col' }, h('span', { class: 'sr-only' }, 'select')),
          ['run', 'controller', 'status', 'created'].map((t) => h('th', { scope: 'col' }, t)),
          h('th', { scope: 'col', title: 'the part of the horizon T simulated' }, 'simulated time'),
          h('th', { scope: 'col', title: 'how long the simulation took' }, 'wall-clock time'),
          NORMS.map(([, label]) =>
            h('th', { scope: 'col', class: 'num', title: 'Table I norm' }, label),
          ),
          h('th', { scope: 'col' }, h('span', { class: 'sr-only' }, 'actions')),
        ),
      ),
      tbody,
    ),
  );

  replace(
    ctx.outlet,
    h(
      'div',
      { class: 'page-head' },
      h('h1', {}, 'Runs'),
      h(
        'div',
        { class: 'actions' },
        compareButton,
        h('a', { class: 'button', href: '/new' }, 'New run'),
      ),
    ),
    form,
    message,
    table,
    pager,
  );

  const full = () => selected.size >= MAX_COMPARE;
  const boxTitle = (box) =>
    box.disabled ? `a comparison holds at most ${MAX_COMPARE} runs: untick one first` : null;

  function updateCompare() {
    compareButton.disabled = selected.size < 1;
    compareButton.textContent = selected.size
      ? `Compare selected (${selected.size}${full() ? `, the most a comparison holds` : ''})`
      : 'Compare selected';
    for (const box of tbody.querySelectorAll('input[type="checkbox"]')) {
      box.disabled = full() && !box.checked;
      box.title = boxTitle(box) ?? '';
    }
  }

  function row(run) {
    const box = h('input', {
      type: 'checkbox',
      checked: selected.has(run.id),
      disabled: full() && !selected.has(run.id),
      'aria-label': `select run ${run.id}`,
      onchange: (e) => {
        if (e.target.checked) selected.add(run.id);
        else selected.delete(run.id);
        updateCompare();
      },
    });
    box.title = boxTitle(box) ?? '';
    return h(
      'tr',
      { 'data-run': run.id, 'data-status': run.status },
      h('td', { class: 'select' }, box),
      h('td', { class: 'name' }, h('a', { href: `/runs/${run.id}` }, `#${run.id} ${run.name}`)),
      h('td', { class: 'controller' }, controllerName(run)),
      h('td', { class: 'status' }, statusCell(run)),
      h('td', { class: 'created nowrap' }, dateTime(run.created_at)),
      h(
        'td',
        { class: `horizon nowrap${isPartial(run) ? ' partial' : ''}`, 'data-label': 'simulated' },
        coverageText(run),
      ),
      h('td', { class: 'duration nowrap', 'data-label': 'wall clock' }, duration(runDuration(run))),
      NORMS.map(([k, label]) => normCell(run, k, label)),
      h(
        'td',
        { class: 'actions' },
        h(
          'button',
          {
            type: 'button',
            class: 'danger small',
            onclick: () => removeRun(run),
          },
          'Delete',
        ),
      ),
    );
  }

  // Rows whose run has not changed are kept, so that a poll does not swap a row under the
  // reader's pointer; those of running runs are drawn again.
  const rows = new Map();
  function currentRow(run) {
    const key = JSON.stringify([run.status, run.progress, run.metrics?.table1, run.timings]);
    const kept = rows.get(run.id);
    if (kept?.key === key) return kept.el;
    const el = row(run);
    rows.set(run.id, { key, el });
    return el;
  }

  function render() {
    const filtered = Object.values(filters).some(Boolean);
    if (!runs.length) {
      table.hidden = true;
      replace(
        message,
        filtered || cursor
          ? h('p', { class: 'empty' }, 'No runs match these filters.')
          : h(
              'div',
              { class: 'empty card' },
              h('h2', {}, 'No runs yet'),
              h(
                'p',
                {},
                'Start one from ',
                h('a', { href: '/new' }, 'New run'),
                ': pick the paper preset and press “Run simulation”. From a terminal:',
              ),
              h(
                'pre',
                {},
                `curl -X POST ${window.location.origin}/api/runs \\\n` +
                  '  -H "Content-Type: application/json" -d @data/presets/paper-cdc2022.json',
              ),
            ),
      );
    } else {
      table.hidden = false;
      message.replaceChildren();
      tbody.replaceChildren(...runs.map(currentRow));
    }
    replace(
      pager,
      h(
        'span',
        { class: 'muted', 'data-page': cursor ? newer.length + 2 : 1 },
        `page ${cursor ? newer.length + 2 : 1}`,
      ),
      h(
        'button',
        {
          type: 'button',
          disabled: !cursor,
          onclick: () => {
            cursor = newer.pop() ?? '';
            goTo();
          },
        },
        '← Newer',
      ),
      h(
        'button',
        {
          type: 'button',
          disabled: !nextCursor,
          onclick: () => {
            if (cursor) newer.push(cursor);
            cursor = nextCursor;
            goTo();
          },
        },
        'Older →',
      ),
    );
    updateCompare();
  }

  const load = poll(
    ctx,
    POLL_MS,
    async () => {
      const asked = JSON.stringify([filters, cursor]);
      const page = await api.runs({ ...filters, cursor, limit: PAGE_SIZE }, { signal: ctx.signal });
      if (asked !== JSON.stringify([filters, cursor])) return false; // another page was asked for
      runs = page.runs;
      nextCursor = page.next_cursor;
      render();
      return runs.some(isActive);
    },
    (err) => replace(message, errorBox(err)),
  );

  /** Shows the page `cursor` of `filters`, as a new history entry. */
  function goTo() {
    ctx.setQuery({ ...filters, cursor, newer: newer.join(',') }, { push: true });
    load();
  }

  // Back and Forward between pages and filters of this list.
  ctx.onQueryChange((query) => {
    fromQuery(query);
    for (const [k, v] of Object.entries(filters)) form.elements[k].value = v;
    load();
  });

  async function removeRun(run) {
    const ok = await confirmDialog(
      `Delete run #${run.id} ${run.name} (${controllerName(run)})?`,
      'Its samples, metrics and scenario are removed from the database.',
      'Delete',
    );
    if (!ok) return;
    try {
      await api.remove(run.id, { signal: ctx.signal });
      selected.delete(run.id);
      updateCompare();
      await load();
    } catch (err) {
      if (err.name !== 'AbortError') replace(message, errorBox(err));
    }
  }

  let typing = null;
  form.addEventListener('input', (e) => {
    filters[e.target.name] = e.target.value.trim();
    clearTimeout(typing);
    typing = setTimeout(
      () => {
        newer = [];
        cursor = '';
        goTo();
      },
      e.target.type === 'search' ? 250 : 0,
    );
  });
  form.addEventListener('submit', (e) => e.preventDefault());
  compareButton.addEventListener('click', () =>
    ctx.navigate(`/compare?runs=${[...selected].join(',')}`),
  );
  ctx.onLeave(() => clearTimeout(typing));
  await load();
}
