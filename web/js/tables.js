// Tables shared by the run view and the compare view: metrics (Table I style, one column per
// run), the assumption report, the parameter differences and the resolved scenario.
import { h } from './dom.js';
import { fixed, num } from './format.js';
import { runTitle } from './runs.js';

/** Table I of the paper, for runs of the paper preset. */
const PAPER_PRESET = 'paper-cdc2022';
const PAPER_TABLE1 = {
  single_stage: { e_q: 209.17, e_u: 172.52, tau: 63.5 },
  double_stage: { e_q: 298.06, e_u: 116.18, tau: 294.17 },
};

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
  { key: 'settling_time', label: 'settling time (s)' },
  { key: 'ultimate_bound', label: 'ultimate bound (last 20 %)' },
];
const SIGNALS = [
  { key: 'e_q', label: 'Position error e_q (m, m, rad)' },
  { key: 'e_u', label: 'Velocity error e_u (m/s, rad/s)' },
  { key: 'tau', label: 'Input τ (N m)' },
];

const paperRow = (run) => (run.name === PAPER_PRESET ? PAPER_TABLE1[run.controller] : null);

function headerCell(run, color) {
  return h(
    'th',
    { scope: 'col', 'data-run': run.id },
    color && h('span', { class: 'swatch', style: `background:${color}` }),
    h('a', { href: `/runs/${run.id}` }, runTitle(run)),
  );
}

/**
 * Metrics with one column per run; beside each run of the paper preset, the paper's own Table I
 * values. `entries`: [{run, color}].
 */
export function metricsTable(entries) {
  const withPaper = entries.map((e) => ({ ...e, paper: paperRow(e.run) }));
  const columns = withPaper.flatMap((e) => (e.paper ? [e, { paperOf: e }] : [e]));
  const head = h(
    'tr',
    {},
    h('th', { scope: 'col' }, 'metric'),
    columns.map((c) =>
      c.paperOf
        ? h('th', { scope: 'col', class: 'paper' }, 'paper, Table I')
        : headerCell(c.run, c.color),
    ),
  );
  const rate = entries.find((e) => e.run.metrics)?.run.metrics.rate;
  const section = (title) =>
    h(
      'tr',
      { class: 'section' },
      h('th', { colspan: columns.length + 1, scope: 'colgroup' }, title),
    );
  const row = (label, metric, value, paperValue, format) =>
    h(
      'tr',
      {},
      h('th', { scope: 'row' }, label),
      columns.map((c) =>
        c.paperOf
          ? h('td', { class: 'paper' }, paperValue ? format(paperValue(c.paperOf.paper)) : '')
          : h(
              'td',
              { 'data-run': c.run.id, 'data-metric': metric },
              c.run.metrics ? format(value(c.run.metrics)) : '—',
            ),
      ),
    );
  const rows = [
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
      ...SIGNAL_ROWS.map((r) =>
        row(r.label, `${s.key}.${r.key}`, (m) => m[s.key]?.[r.key], null, num),
      ),
    ]),
    section('Control effort'),
    row('∫|τ|² dt', 'effort', (m) => m.effort, null, num),
  ];
  return h(
    'div',
    { class: 'table-wrap' },
    h(
      'table',
      { class: 'metrics', 'data-table': 'metrics' },
      h('thead', {}, head),
      h('tbody', {}, rows),
    ),
  );
}

/** The assumption report of one run, with its warnings shown as such. */
export function assumptionReport(run) {
  const a = run.assumptions;
  if (!a) return h('p', { class: 'muted' }, 'No assumption report for this run.');
  const holds = a.assumption2_holds;
  const items = [
    ['|T| = |B̄ B̂⁻¹ − I|', num(a.t_norm)],
    ['T̄ (the controller’s bound)', a.tbar == null ? 'not used by this controller' : num(a.tbar)],
    [
      'Assumption 2 (|T| ≤ T̄ < 1)',
      holds == null ? 'not applicable (no T̄)' : holds ? 'holds' : 'does not hold',
    ],
    ['rank B̄ (r)', `${a.bbar_rank ?? '—'} (r = ${a.r ?? '—'})`],
    ['Property 3′ residual max |xᵀ(M̄′ − 2C̄)x| / |x|²', num(a.property3_residual)],
    ['constraint residual max |A(q) q′| (m/s)', num(a.constraint_residual)],
  ];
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
 * ones that differ unless the reader asks for all.
 */
export function parameterTable(entries, parameters) {
  const differing = parameters.filter((p) => p.differs);
  const value = (v) => (v == null ? '—' : typeof v === 'object' ? JSON.stringify(v) : String(v));
  const body = h('tbody');
  const toggle = h('input', { type: 'checkbox', name: 'all-parameters' });
  const render = () => {
    const shown = toggle.checked ? parameters : differing;
    body.replaceChildren(
      ...(shown.length
        ? shown.map((p) =>
            h(
              'tr',
              {
                class: p.differs ? 'differs' : null,
                'data-pointer': p.pointer,
              },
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
    h(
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
        { class: 'parameters', 'data-table': 'parameters' },
        h(
          'thead',
          {},
          h(
            'tr',
            {},
            h('th', { scope: 'col' }, 'parameter'),
            entries.map((e) => headerCell(e.run, e.color)),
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
