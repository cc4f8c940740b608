// Tables of the study view: the statistics of each metric with the controllers side by side,
// the paired win rates with their intervals, and samples (the worst ones by a metric). Every
// sample index is a button that re-simulates that sample (`pick(k)`).
import { h } from './dom.js';
import { num } from './format.js';
import {
  controllerColor,
  controllerLabel,
  metricInfo,
  PERCENT,
  percent,
  withInterval,
} from './study-metrics.js';

const swatch = (index) =>
  h('span', { class: 'swatch', style: `background:${controllerColor(index)}` });

/** A controller's name with its colour, for table headers. */
const controllerHead = (c) =>
  h('th', { scope: 'col', 'data-controller': c.index }, swatch(c.index), controllerLabel(c));

/** A button naming sample k that re-simulates it. */
function sampleButton(k, pick, text = `#${k}`) {
  if (k == null) return '—';
  return h(
    'button',
    {
      type: 'button',
      class: 'link sample',
      'data-sample': k,
      title: `Re-simulate sample ${k} with every controller and compare the runs`,
      onclick: (e) => {
        e.stopPropagation();
        pick(k);
      },
    },
    text,
  );
}

function reasons(byReason) {
  const parts = Object.entries(byReason ?? {}).map(([r, n]) => `${r} ${n}`);
  return parts.length ? parts.join(', ') : null;
}

/** A table in its scrolling frame: the table's attributes, its header cells and its bodies. */
function framed(attrs, header, ...bodies) {
  return h(
    'div',
    { class: 'table-wrap' },
    h('table', attrs, h('thead', {}, h('tr', {}, header)), ...bodies),
  );
}

function sectionRow(text, columns, attrs = {}) {
  return h(
    'tr',
    { class: 'section', ...attrs },
    h('th', { colspan: columns + 1, scope: 'colgroup' }, text),
  );
}

/**
 * The statistics of `metrics` (names) per controller: the runs (n, failures with their Wilson
 * interval and reasons, Assumption 2), then per metric the mean with its t interval, median,
 * p5 and p95, the min and max with the samples they come from, and Spearman's rho with each
 * varied parameter.
 */
export function statisticsTable(statistics, metrics, parameters, pick) {
  const cs = statistics.controllers;
  const row = (label, cell, attrs = {}) =>
    h(
      'tr',
      attrs,
      h('th', { scope: 'row' }, label),
      cs.map((c) =>
        h('td', { 'data-controller': c.index, style: `--c:${controllerColor(c.index)}` }, cell(c)),
      ),
    );
  const metricRows = (name) => {
    const m = metricInfo(name);
    const s = (c) => c.metrics?.[name] ?? {};
    const settling = name.endsWith('.settling_time');
    // Succeeded runs whose settling time is +infinity never settled within the horizon T.
    const unsettled = (c) => (settling ? (s(c).n_infinite ?? 0) : 0);
    const none = (c) =>
      unsettled(c) > 0
        ? h(
            'span',
            { class: 'muted', 'data-unsettled': '' },
            `not settled within T (${unsettled(c)} of ${c.n_succeeded})`,
          )
        : '—';
    const value = (c, text) => (s(c).median == null ? none(c) : text);
    const extreme = (c, key, arg) =>
      s(c)[key] == null
        ? none(c)
        : h('span', {}, num(s(c)[key]), ' ', sampleButton(s(c)[arg], pick));
    return [
      sectionRow(
        h(
          'span',
          {},
          m.label,
          ' ',
          h('span', { class: 'muted' }, `${m.what}${m.unit ? ` (${m.unit})` : ''}`),
        ),
        cs.length,
        { 'data-metric': name },
      ),
      settling &&
        row(
          'not settled within T',
          (c) => `${unsettled(c)} of ${c.n_succeeded ?? 0} succeeded runs`,
          { 'data-stat': 'unsettled', 'data-metric': name },
        ),
      row(
        'mean [95 % t interval]',
        (c) => value(c, withInterval(s(c).mean, s(c).mean_lo, s(c).mean_hi)),
        { 'data-stat': 'mean', 'data-metric': name },
      ),
      row('median', (c) => value(c, num(s(c).median)), {
        'data-stat': 'median',
        'data-metric': name,
      }),
      row('p5 – p95', (c) => value(c, `${num(s(c).p5)} – ${num(s(c).p95)}`), {
        'data-stat': 'p5-p95',
        'data-metric': name,
      }),
      row('min (sample)', (c) => extreme(c, 'min', 'argmin'), {
        'data-stat': 'min',
        'data-metric': name,
      }),
      row('max (sample)', (c) => extreme(c, 'max', 'argmax'), {
        'data-stat': 'max',
        'data-metric': name,
      }),
      // Only the parameters with a rank correlation for some controller (none for a constant
      // parameter, a tuning's gains, or too few runs).
      ...parameters
        .filter((p) => cs.some((c) => s(c).spearman?.[p.pointer] != null))
        .map((p) =>
          row(
            h('span', {}, 'Spearman ρ with ', h('code', {}, p.pointer)),
            (c) => num(s(c).spearman?.[p.pointer], 2),
            { 'data-stat': 'spearman', 'data-metric': name },
          ),
        ),
    ];
  };
  return framed(
    { class: 'study-stats', 'data-table': 'statistics', style: `--n:${cs.length}` },
    [h('th', { scope: 'col' }, 'statistic'), cs.map(controllerHead)],
    h(
      'tbody',
      {},
      sectionRow('Runs (failed runs are counted, never dropped)', cs.length),
      row('samples run (n)', (c) => String(c.n ?? '—'), { 'data-stat': 'n' }),
      row('succeeded', (c) => String(c.n_succeeded ?? '—'), { 'data-stat': 'succeeded' }),
      row(
        'failed [95 % Wilson interval]',
        (c) =>
          h(
            'span',
            { class: c.n_failed ? 'bad' : null },
            `${c.n_failed ?? 0} · `,
            withInterval(c.failure_rate?.p, c.failure_rate?.lo, c.failure_rate?.hi, PERCENT),
            reasons(c.failed_by_reason) &&
              h('span', { class: 'muted' }, ` (${reasons(c.failed_by_reason)})`),
          ),
        { 'data-stat': 'failed' },
      ),
      row(
        'Assumption 2 holds (|T| ≤ T̄)',
        (c) =>
          c.assumption2_fraction == null
            ? h('span', { class: 'muted' }, 'not applicable')
            : `${percent(c.assumption2_fraction)} of runs`,
        { 'data-stat': 'assumption2' },
      ),
      metrics.flatMap(metricRows),
    ),
  );
}

/** A 0..1 track with the interval [lo, hi] and the point p marked. */
function intervalBar(p, lo, hi) {
  if (p == null) return null;
  const pct = (x) => `${(100 * Math.min(1, Math.max(0, x))).toFixed(1)}%`;
  return h(
    'span',
    { class: 'interval-bar', 'aria-hidden': 'true' },
    h('span', { class: 'half' }),
    lo != null && h('span', { class: 'range', style: `left:${pct(lo)};width:${pct(hi - lo)}` }),
    h('span', { class: 'point', style: `left:${pct(p)}` }),
  );
}

/**
 * For each pair of controllers (a, b) and metric: how often a did better than b (J_a < J_b; a
 * failed run loses to a succeeded one, ties left out) with its Wilson interval, and the median
 * of J_a / J_b over the samples where both succeeded.
 */
export function pairedTable(statistics, metrics) {
  const byIndex = new Map(statistics.controllers.map((c) => [c.index, c]));
  const pairs = statistics.paired ?? [];
  if (!pairs.length) return h('p', { class: 'muted' }, 'One controller: nothing to pair.');
  const named = (index) => [swatch(index), controllerLabel(byIndex.get(index) ?? { index })];
  return framed(
    { class: 'paired', 'data-table': 'paired' },
    [
      'metric',
      'P(J_a < J_b) [95 % Wilson]',
      '0 – 50 % – 100 %',
      'wins / n',
      'median J_a / J_b',
    ].map((t, i) => h('th', { scope: 'col', class: i === 0 ? null : 'num' }, t)),
    pairs.map((pair) =>
      h(
        'tbody',
        { 'data-pair': `${pair.a}-${pair.b}` },
        sectionRow(
          h(
            'span',
            {},
            'a = ',
            named(pair.a),
            h('span', { class: 'muted' }, ' against b = '),
            named(pair.b),
          ),
          4,
        ),
        metrics.map((name) => {
          const m = pair.metrics?.[name] ?? {};
          return h(
            'tr',
            { 'data-metric': name },
            h('th', { scope: 'row' }, metricInfo(name).label),
            h(
              'td',
              { class: 'num', 'data-stat': 'win_rate' },
              withInterval(m.win_rate, m.lo, m.hi, PERCENT),
            ),
            h('td', { class: 'bar' }, intervalBar(m.win_rate, m.lo, m.hi)),
            h(
              'td',
              { class: 'num', 'data-stat': 'wins', 'data-label': 'wins / n' },
              m.wins == null ? '—' : `${m.wins} / ${m.n}`,
            ),
            h(
              'td',
              { class: 'num', 'data-stat': 'median_ratio', 'data-label': 'median J_a / J_b' },
              num(m.median_ratio, 3),
            ),
          );
        }),
      ),
    ),
  );
}

/**
 * A sample's value of metric m: a failed run's metrics cover only [0, t_reached], so it reads
 * "failed" (the partial value in its title); a run that never settled says so.
 */
function metricCell(s, m) {
  if (s.status !== 'succeeded') {
    const partial = s.partial_metrics?.[m];
    return h(
      'span',
      {
        class: 'bad',
        'data-failed': '',
        title:
          partial == null
            ? 'failed: no value'
            : `failed: ${num(partial)} over [0, ${num(s.t_reached, 3)} s] only`,
      },
      'failed',
    );
  }
  const v = s.metrics?.[m];
  if (v == null && m.endsWith('.settling_time'))
    return h('span', { class: 'muted' }, 'not settled within T');
  return num(v);
}

/**
 * Samples as rows (one per sample and controller): index, controller, status, the parameter
 * values and metrics. A click on a row re-simulates its sample.
 */
export function samplesTable(page, metrics, controllers, pick) {
  const byIndex = new Map(controllers.map((c) => [c.index, c]));
  const params = page.parameters ?? [];
  return framed(
    { class: 'samples', 'data-table': 'samples' },
    [
      h('th', { scope: 'col' }, 'sample'),
      h('th', { scope: 'col' }, 'controller'),
      h('th', { scope: 'col' }, 'status'),
      params.map((p) => h('th', { scope: 'col', class: 'num' }, h('code', {}, p))),
      metrics.map((m) => h('th', { scope: 'col', class: 'num' }, metricInfo(m).label)),
      h('th', { scope: 'col', class: 'num' }, '|T|'),
    ],
    h(
      'tbody',
      {},
      page.samples.map((s) => {
        const c = byIndex.get(s.controller) ?? { index: s.controller, label: s.label };
        return h(
          'tr',
          {
            class: 'pick',
            'data-sample': s.sample,
            'data-controller': s.controller,
            'data-status': s.status,
            title: `Re-simulate sample ${s.sample} and compare its runs`,
            onclick: () => pick(s.sample),
          },
          h('td', { class: 'sample' }, sampleButton(s.sample, pick)),
          h('td', { class: 'controller nowrap' }, swatch(c.index), controllerLabel(c)),
          h(
            'td',
            { class: 'status' },
            h('span', { class: `badge status-${s.status}` }, s.status),
            s.reason && h('span', { class: 'failure' }, ` ${s.reason}`),
            s.status !== 'succeeded' &&
              Number.isFinite(s.t_reached) &&
              h('span', { class: 'muted' }, ` at ${num(s.t_reached, 3)} s`),
          ),
          (s.parameters ?? []).map((v, i) =>
            h('td', { class: 'num', 'data-label': params[i] }, num(v)),
          ),
          metrics.map((m) =>
            h(
              'td',
              { class: 'num', 'data-metric': m, 'data-label': metricInfo(m).label },
              metricCell(s, m),
            ),
          ),
          h('td', { class: 'num', 'data-label': '|T|' }, num(s.t_norm, 3)),
        );
      }),
    ),
  );
}
