// Tables shared by the run view and the compare view: metrics (Table I style, one column per
// run), the assumption report, the parameter differences and the resolved scenario.
import { swatch } from './colors.js';
import { h } from './dom.js';
import { fixed, num, seconds } from './format.js';
import {
  controllerName,
  coverageText,
  failureText,
  horizon,
  isPartial,
  reached,
  runTitle,
} from './runs.js';

const TABLE1_ROWS = [
  { key: 'e_q', label: 'norm of position error ‖e_q‖' },
  { key: 'e_u', label: 'norm of velocity error ‖e_u‖' },
  { key: 'tau', label: 'norm of input ‖τ‖' },
];
const SIGNAL_ROWS = [
  { key: 'l2', label: 'L2 norm √∫|·|² dt' },
  { key: 'rms', label: 'RMS' },
  { key: 'max', label: 'max |·|' },
  { key: 'final', label: 'final |·|' },
  { key: 'settling_time', label: 'settling time (s)', settles: true },
  { key: 'ultimate_bound', label: 'ultimate bound (last 20 %)' },
];
// A settling time is that of an error into a tube; the input has none worth reading.
const SIGNALS = [
  { key: 'e_q', label: 'Position error e_q (m, m, rad)', settles: true },
  { key: 'e_u', label: 'Velocity error e_u (m/s, rad/s)', settles: true },
  { key: 'tau', label: 'Input τ (N m)', settles: false },
];

const settlingTol = (run) => run.scenario?.simulation?.settling_tol;

/** A run's column head: its style, id and title; `note` below (what its metrics cover). */
function headerCell({ run, style }, note) {
  return h(
    'th',
    { scope: 'col', 'data-run': run.id },
    h(
      'a',
      { href: `/runs/${run.id}`, title: runTitle(run) },
      style && swatch(style),
      h(
        'span',
        {},
        h('span', { class: 'run-id' }, `#${run.id}`),
        ' ',
        h('span', { class: 'run-title' }, `${run.name} · ${controllerName(run)}`),
      ),
    ),
    note,
  );
}

/** Why a column's numbers cover less than its run's horizon, or null. */
function partialNote(run) {
  if (!isPartial(run) || !run.metrics) return null;
  const t = reached(run);
  return `${run.status}: covers 0–${t == null ? '?' : seconds(t)} of ${seconds(horizon(run))}`;
}

/** The tolerance each settling time is measured with, in the row label when all agree. */
function settlingLabel(entries) {
  const tols = [...new Set(entries.map((e) => settlingTol(e.run)).filter((t) => t != null))];
  return tols.length === 1
    ? `settling time into |·| ≤ ${num(tols[0])} (s)`
    : 'settling time (s) into |·| ≤ tolerance';
}

/**
 * Metrics with one column per run; beside each run of the paper preset, the paper's own Table I
 * values. `entries`: [{run, style, paper}], `paper` the paper's Table I row or null (paper.js).
 * Columns of runs that ended early are marked with the part of the horizon they cover.
 */
export function metricsTable(entries) {
  const columns = entries.flatMap((e) => (e.paper ? [e, { paperOf: e }] : [e]));
  const tols = new Set(entries.map((e) => settlingTol(e.run)));
  const head = h(
    'tr',
    {},
    h('th', { scope: 'col', class: 'corner' }, 'metric'),
    columns.map((c) => {
      if (c.paperOf) return h('th', { scope: 'col', class: 'paper' }, 'paper, Table I');
      const note = partialNote(c.run);
      return headerCell(c, note && h('span', { class: 'partial-badge' }, note));
    }),
  );
  const rate = entries.find((e) => e.run.metrics)?.run.metrics.rate;
  const section = (title) =>
    h('tr', { class: 'group' }, h('th', { colspan: columns.length + 1, scope: 'colgroup' }, title));
  const cell = (run, metric, text) =>
    h(
      'td',
      {
        'data-run': run.id,
        'data-metric': metric,
        class: isPartial(run) && run.metrics ? 'partial' : null,
        title: isPartial(run) && run.metrics ? partialNote(run) : null,
      },
      text,
    );
  const row = (label, metric, value, paperValue, format) =>
    h(
      'tr',
      {},
      h('th', { scope: 'row' }, label),
      columns.map((c) =>
        c.paperOf
          ? h('td', { class: 'paper' }, paperValue ? format(paperValue(c.paperOf.paper)) : '')
          : cell(c.run, metric, c.run.metrics ? format(value(c.run.metrics), c.run) : '—'),
      ),
    );
  const settling = (x, run) => {
    if (x != null) return tols.size > 1 ? `${num(x)} (≤ ${num(settlingTol(run))})` : num(x);
    return `not within ${num(settlingTol(run))}`;
  };
  const rows = [
    h(
      'tr',
      { class: 'horizon' },
      h('th', { scope: 'row' }, 'simulated time covered'),
      columns.map((c) =>
        c.paperOf
          ? h('td', { class: 'paper' }, '0–4 s')
          : cell(c.run, 'horizon', coverageText(c.run)),
      ),
    ),
    section(`Table I norms: √Σ|e(t_k)|² over the grid${rate ? ` at ${rate} Hz` : ''}`),
    ...TABLE1_ROWS.map((r) =>
      row(
        r.label,
        `table1.${r.key}`,
        (m) => m.table1?.[r.key],
        (p) => p[r.key],
        (x) => fixed(x, 2),
      ),
    ),
    ...SIGNALS.flatMap((s) => [
      section(s.label),
      ...SIGNAL_ROWS.filter((r) => s.settles || !r.settles).map((r) =>
        r.settles
          ? row(
              settlingLabel(entries),
              `${s.key}.${r.key}`,
              (m) => m[s.key]?.[r.key],
              null,
              settling,
            )
          : row(
              r.label,
              `${s.key}.${r.key}`,
              (m) => m[s.key]?.[r.key],
              null,
              (x) => num(x),
            ),
      ),
    ]),
    section('Control effort'),
    row(
      '∫|τ|² dt',
      'effort',
      (m) => m.effort,
      null,
      (x) => num(x),
    ),
  ];
  return h(
    'div',
    {},
    metricsNotes(entries),
    h(
      'div',
      { class: 'table-wrap' },
      h(
        'table',
        {
          class: 'metrics side-by-side',
          'data-table': 'metrics',
          style: `--cols:${columns.length}`,
        },
        h('thead', {}, head),
        h('tbody', {}, rows),
      ),
    ),
  );
}

/** What a reader must know before comparing the columns: partial runs, mixed horizons. */
function metricsNotes(entries) {
  const partial = entries.filter((e) => isPartial(e.run) && e.run.metrics);
  const horizons = [...new Set(entries.map((e) => horizon(e.run)).filter((T) => T != null))];
  return [
    partial.length > 0 &&
      h(
        'p',
        { class: 'warning', 'data-note': 'partial' },
        `${partial.map((e) => `#${e.run.id}`).join(', ')} ended early: ` +
          `${partial.length > 1 ? 'their' : 'its'} metrics cover only the simulated time ` +
          'reached (marked), not the whole horizon.',
      ),
    horizons.length > 1 &&
      h(
        'p',
        { class: 'warning', 'data-note': 'horizons' },
        `These runs simulate different horizons (${horizons.map(seconds).join(', ')}): ` +
          'their norms are sums over different times.',
      ),
  ];
}

/** The assumption report of one run, with its warnings shown as such. */
export function assumptionReport(run) {
  const a = run.assumptions;
  if (!a) return h('p', { class: 'muted' }, 'No assumption report for this run.');
  // Assumption 2 bounds |T| by the controller's T̄: without one (the double-stage) it is null.
  const holds = a.assumption2_holds;
  const items = [
    ['|T| = |B̄ B̂⁻¹ − I|', num(a.t_norm)],
    ['T̄ (the controller’s bound)', a.tbar == null ? 'none: this controller has no T̄' : num(a.tbar)],
    [
      'Assumption 2 (|T| ≤ T̄ < 1)',
      holds == null ? 'not applicable (no T̄)' : holds ? 'holds' : 'does not hold',
    ],
    ['rank B̄ (r)', `${a.bbar_rank ?? '—'} (r = ${a.r ?? '—'})`],
    ['Property 3′ residual max |xᵀ(M̄′ − 2C̄)x| / |x|²', num(a.property3_residual)],
    ['constraint residual max |A(q) q′| (m/s)', num(a.constraint_residual)],
  ];
  // Mbar's eigenvalue range and condition number seen in the run (SPEC 9.3), where reported.
  if (a.mbar_min_eigenvalue != null) {
    items.push(
      [
        'eigenvalues of M̄ seen (min … max)',
        `${num(a.mbar_min_eigenvalue)} … ${num(a.mbar_max_eigenvalue)}`,
      ],
      ['condition number of M̄ (max)', num(a.mbar_condition)],
    );
  }
  // A run that left a declared domain of its plant (a trailer's jack-knife) ended there.
  if (run.error?.reason === 'domain') {
    items.push(['domain that ended the run', run.error.message || failureText(run)]);
  }
  const warnings = a.warnings ?? [];
  return h(
    'div',
    { class: 'assumptions', 'data-run': run.id },
    warnings.map((w) => h('p', { class: 'warning', role: 'alert' }, '⚠ ', w)),
    h(
      'dl',
      { class: 'facts' },
      items.flatMap(([k, v]) => [h('dt', {}, k), h('dd', {}, v)]),
    ),
  );
}

/**
 * Scenario parameters side by side ({pointer, values, differs} from /api/compare); only the
 * ones that differ unless the reader asks for all, or all of them for a single run.
 */
export function parameterTable(entries, parameters) {
  const single = entries.length === 1;
  const differing = parameters.filter((p) => p.differs);
  const value = (v) => (v == null ? '—' : typeof v === 'object' ? JSON.stringify(v) : String(v));
  const body = h('tbody');
  const toggle = h('input', { type: 'checkbox', name: 'all-parameters' });
  const render = () => {
    const shown = single || toggle.checked ? parameters : differing;
    body.replaceChildren(
      ...(shown.length
        ? shown.map((p) =>
            h(
              'tr',
              { class: p.differs ? 'differs' : null, 'data-pointer': p.pointer },
              h('th', { scope: 'row' }, h('code', {}, p.pointer)),
              p.values.map((v) => h('td', {}, value(v))),
            ),
          )
        : [
            h(
              'tr',
              {},
              h(
                'td',
                { colspan: entries.length + 1, class: 'muted' },
                'These runs have the same parameters.',
              ),
            ),
          ]),
    );
  };
  toggle.addEventListener('change', render);
  render();
  return h(
    'div',
    {},
    single
      ? h(
          'p',
          { class: 'muted' },
          `A single run: all ${parameters.length} of its parameters. Compare it with other ` +
            'runs to see what differs.',
        )
      : h(
          'label',
          { class: 'toggle' },
          toggle,
          ` show all ${parameters.length} parameters (${differing.length} differ)`,
        ),
    h(
      'div',
      { class: 'table-wrap' },
      h(
        'table',
        {
          class: 'parameters side-by-side',
          'data-table': 'parameters',
          style: `--cols:${entries.length}`,
        },
        h(
          'thead',
          {},
          h(
            'tr',
            {},
            h('th', { scope: 'col', class: 'corner' }, 'parameter'),
            entries.map((e) => headerCell(e)),
          ),
        ),
        body,
      ),
    ),
  );
}

/** The resolved scenario the engine ran, folded. */
export function scenarioBlock(run) {
  return h(
    'details',
    { class: 'scenario' },
    h('summary', {}, 'Resolved scenario (every default applied)'),
    h('pre', {}, JSON.stringify(run.scenario, null, 2)),
  );
}
