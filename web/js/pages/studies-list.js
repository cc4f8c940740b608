// Studies list ("/studies"): newest first, paginated, filtered by status and name, with each
// study's progress; queued and running studies update in place.
import { h, replace } from '../dom.js';
import { dateTime } from '../format.js';
import { isActive, statusCell } from '../runs.js';
import { studyApi } from '../study-api.js';
import { controllerColor, controllerLabel } from '../study-metrics.js';
import { confirmDialog, errorBox, poll } from '../ui.js';

const PAGE_SIZE = 20;
const POLL_MS = 1000;
/** The most studies GET /api/studies/compare takes. */
const MAX_COMPARE = 8;
const STATUSES = [
  'queued',
  'running',
  'succeeded',
  'failed',
  'cancelled',
  'interrupted',
  'incomplete',
];

function controllers(study) {
  return h(
    'span',
    { class: 'controllers' },
    (study.controllers ?? []).map((c) =>
      h(
        'span',
        { class: 'nowrap' },
        h('span', { class: 'swatch', style: `background:${controllerColor(c.index)}` }),
        controllerLabel(c),
      ),
    ),
  );
}

function progress(study) {
  const done = study.samples_done ?? 0;
  return `${done} / ${study.samples}`;
}

function counts(study) {
  const c = study.counts;
  if (!c) return '—';
  return h(
    'span',
    {},
    `${c.succeeded ?? 0} runs succeeded`,
    c.failed ? h('span', { class: 'failure' }, ` · ${c.failed} failed`) : '',
  );
}

export async function studiesListPage(ctx) {
  const filters = { status: ctx.query.get('status') || '', q: ctx.query.get('q') || '' };
  // The cursors of the newer pages, kept in the history entry so that Newer works after a
  // reload; every page and filter is an entry of its own (Back goes back to it).
  const older = [...(history.state?.newerCursors ?? [])];
  let cursor = ctx.query.get('cursor') || '';
  let nextCursor = null;
  let studies = [];
  const selected = new Set();

  const message = h('div');
  const compareButton = h(
    'button',
    {
      type: 'button',
      disabled: true,
      'data-action': 'compare-studies',
      onclick: () => ctx.navigate(`/studies/compare?ids=${[...selected].join(',')}`),
    },
    'Compare selected',
  );
  function updateCompare() {
    compareButton.disabled = selected.size < 2;
    compareButton.textContent =
      selected.size < 2
        ? 'Compare selected (pick 2 to 8)'
        : `Compare selected (${selected.size})`;
    for (const box of tbody.querySelectorAll('input[type="checkbox"]')) {
      box.disabled = selected.size >= MAX_COMPARE && !box.checked;
    }
  }
  const tbody = h('tbody');
  const pager = h('div', { class: 'pager' });
  const form = h(
    'form',
    { class: 'filters', role: 'search', onsubmit: (e) => e.preventDefault() },
    h(
      'label',
      {},
      'Status',
      h(
        'select',
        { name: 'status' },
        h('option', { value: '' }, 'any'),
        STATUSES.map((s) => h('option', { value: s, selected: s === filters.status }, s)),
      ),
    ),
    h(
      'label',
      {},
      'Name',
      h('input', {
        type: 'search',
        name: 'q',
        value: filters.q,
        placeholder: 'e.g. mismatch',
        autocomplete: 'off',
      }),
    ),
  );
  const table = h(
    'div',
    { class: 'table-wrap' },
    h(
      'table',
      { class: 'runs studies', 'data-table': 'studies' },
      h(
        'thead',
        {},
        h(
          'tr',
          {},
          h('th', { scope: 'col' }, h('span', { class: 'sr-only' }, 'select')),
          ['study', 'design', 'status', 'samples done', 'runs', 'controllers', 'created'].map((t) =>
            h('th', { scope: 'col' }, t),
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
      h('h1', {}, 'Studies'),
      h(
        'div',
        { class: 'actions' },
        compareButton,
        h('a', { class: 'button primary', href: '/studies/new' }, 'New study'),
      ),
    ),
    form,
    message,
    table,
    pager,
  );

  function row(s) {
    return h(
      'tr',
      { 'data-study': s.id, 'data-status': s.status },
      h(
        'td',
        { class: 'select' },
        h('input', {
          type: 'checkbox',
          checked: selected.has(s.id),
          disabled: selected.size >= MAX_COMPARE && !selected.has(s.id),
          'aria-label': `select study ${s.id}`,
          onchange: (e) => {
            if (e.target.checked) selected.add(s.id);
            else selected.delete(s.id);
            updateCompare();
          },
        }),
      ),
      h('td', { class: 'name' }, h('a', { href: `/studies/${s.id}` }, `#${s.id} ${s.name}`)),
      h('td', { class: 'design' }, s.design ?? '—'),
      h('td', { class: 'status' }, statusCell(s)),
      h('td', { class: 'num progress', 'data-label': 'samples' }, progress(s)),
      h('td', { class: 'counts' }, counts(s)),
      h('td', { class: 'controller' }, controllers(s)),
      h('td', { class: 'created nowrap' }, dateTime(s.created_at)),
      h(
        'td',
        { class: 'actions' },
        isActive(s) &&
          h('button', { type: 'button', class: 'small', onclick: () => cancel(s) }, 'Cancel'),
        h('button', { type: 'button', class: 'danger small', onclick: () => remove(s) }, 'Delete'),
      ),
    );
  }

  function render() {
    if (!studies.length) {
      table.hidden = true;
      replace(
        message,
        filters.status || filters.q || cursor
          ? h('p', { class: 'empty' }, 'No studies match these filters.')
          : h(
              'div',
              { class: 'empty card' },
              h('h2', {}, 'No studies yet'),
              h(
                'p',
                {},
                'A study runs every controller on many sampled scenarios (a grid, Monte ' +
                  'Carlo, Latin hypercube or Sobol design) and compares them. Start one from ',
                h('a', { href: '/studies/new' }, 'New study'),
                '.',
              ),
            ),
      );
    } else {
      table.hidden = false;
      message.replaceChildren();
      tbody.replaceChildren(...studies.map(row));
    }
    updateCompare();
    replace(
      pager,
      h(
        'button',
        { type: 'button', disabled: !cursor, onclick: () => goTo(older.pop() ?? '') },
        '← Newer',
      ),
      h(
        'button',
        {
          type: 'button',
          disabled: !nextCursor,
          onclick: () => {
            older.push(cursor);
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
      const page = await studyApi.list(
        { ...filters, cursor, limit: PAGE_SIZE },
        { signal: ctx.signal },
      );
      studies = page.studies;
      nextCursor = page.next_cursor;
      render();
      return studies.some(isActive);
    },
    (err) => replace(message, errorBox(err)),
  );

  function goTo(c) {
    cursor = c || '';
    const q = new URLSearchParams(Object.entries({ ...filters, cursor }).filter(([, v]) => v));
    history.pushState({ newerCursors: [...older] }, '', `/studies${q.size ? `?${q}` : ''}`);
    load();
  }

  async function cancel(s) {
    try {
      await studyApi.cancel(s.id, { signal: ctx.signal });
      await load();
    } catch (err) {
      if (err.name !== 'AbortError') replace(message, errorBox(err));
    }
  }

  async function remove(s) {
    const ok = await confirmDialog(
      `Delete study #${s.id} ${s.name}?`,
      'Its samples and document are removed from the database.',
      'Delete',
    );
    if (!ok) return;
    try {
      await studyApi.remove(s.id, { signal: ctx.signal });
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
        older.length = 0;
        goTo('');
      },
      e.target.type === 'search' ? 250 : 0,
    );
  });
  ctx.onLeave(() => clearTimeout(typing));
  await load();
}
