// Runs list ("/"): newest first, paginated, filtered by status, controller and name; select runs
// to compare; delete with confirmation. Queued and running runs update in place.
import { api } from '../api.js';
import { h, replace } from '../dom.js';
import { dateTime, duration, fixed, secondsBetween } from '../format.js';
import { CONTROLLERS, STATUSES, controllerName, isActive, statusCell } from '../runs.js';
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

export async function runsListPage(ctx) {
  const filters = {
    status: ctx.query.get('status') || '',
    controller: ctx.query.get('controller') || '',
    q: ctx.query.get('q') || '',
  };
  const selected = new Set();
  const newer = [];
  let cursor = ctx.query.get('cursor') || '';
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
          ['run', 'controller', 'status', 'created', 'duration'].map((t) =>
            h('th', { scope: 'col' }, t),
          ),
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

  function updateCompare() {
    compareButton.disabled = selected.size < 1;
    compareButton.textContent = selected.size
      ? `Compare selected (${selected.size})`
      : 'Compare selected';
  }

  function row(run) {
    const t1 = run.metrics?.table1;
    const box = h('input', {
      type: 'checkbox',
      checked: selected.has(run.id),
      'aria-label': `select run ${run.id}`,
      onchange: (e) => {
        if (e.target.checked) selected.add(run.id);
        else selected.delete(run.id);
        updateCompare();
      },
    });
    return h(
      'tr',
      { 'data-run': run.id, 'data-status': run.status },
      h('td', { class: 'select' }, box),
      h('td', { class: 'name' }, h('a', { href: `/runs/${run.id}` }, `#${run.id} ${run.name}`)),
      h('td', { class: 'controller' }, controllerName(run)),
      h('td', { class: 'status' }, statusCell(run)),
      h('td', { class: 'created nowrap' }, dateTime(run.created_at)),
      h('td', { class: 'duration nowrap' }, duration(runDuration(run))),
      NORMS.map(([k, label]) =>
        h(
          'td',
          { class: 'num', 'data-metric': `table1.${k}`, 'data-label': label },
          fixed(t1?.[k]),
        ),
      ),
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
        'button',
        { type: 'button', disabled: !cursor, onclick: () => goTo(newer.pop() ?? '') },
        '← Newer',
      ),
      h(
        'button',
        {
          type: 'button',
          disabled: !nextCursor,
          onclick: () => {
            newer.push(cursor);
            goTo(nextCursor);
          },
        },
        'Older →',
      ),
    );
  }

  const load = poll(
    ctx,
    POLL_MS,
    async () => {
      const page = await api.runs({ ...filters, cursor, limit: PAGE_SIZE }, { signal: ctx.signal });
      runs = page.runs;
      nextCursor = page.next_cursor;
      render();
      return runs.some(isActive);
    },
    (err) => replace(message, errorBox(err)),
  );

  function goTo(c) {
    cursor = c || '';
    ctx.replaceQuery({ ...filters, cursor });
    load();
  }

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
        newer.length = 0;
        goTo('');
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
