// Studies side by side ("/studies/compare?ids=1,2&metric=e_q.table_norm"): the ECDF of one
// metric with every (study, controller) overlaid (the controller's colour, one dash pattern
// per study), the median and counts of each, and the paired win rates where the studies share
// their samples; where they do not, the server's reason. The URL holds the studies and the
// metric, so the page can be shared and reloaded.
import { swatch } from '../colors.js';
import { h, replace } from '../dom.js';
import { exportBar } from '../figure-export.js';
import { num } from '../format.js';
import { studyApi } from '../study-api.js';
import { EcdfChart } from '../study-charts.js';
import {
  ALL_METRICS,
  PERCENT,
  controllerColor,
  controllerLabel,
  metricAxis,
  metricInfo,
  withInterval,
} from '../study-metrics.js';
import { select } from '../study-view/widgets.js';
import { errorBox } from '../ui.js';

const ECDF_HEIGHT = 320;
/** A dash pattern per study, in the order of the URL: the first solid. */
const STUDY_DASHES = [[], [10, 5], [2, 3], [12, 4, 2, 4]];

const dashOf = (k) => STUDY_DASHES[k % STUDY_DASHES.length];

function parseIds(text) {
  return (text ?? '')
    .split(',')
    .map(Number)
    .filter((n) => Number.isInteger(n) && n > 0);
}

/** Every (study, controller) of the comparison: {key, label, color, dash, study, c}. */
function linesOf(comparison) {
  return comparison.studies.flatMap((st, k) =>
    st.controllers.map((c) => ({
      key: `${st.id}:${c.index}`,
      label: `#${st.id} ${st.name}: ${controllerLabel(c)}`,
      color: controllerColor(c.index),
      dash: dashOf(k),
      study: st,
      c,
    })),
  );
}

function countsTable(lines, metric) {
  return h(
    'div',
    { class: 'table-wrap' },
    h(
      'table',
      { class: 'data', 'data-table': 'study-medians' },
      h(
        'thead',
        {},
        h(
          'tr',
          {},
          ['study and controller', 'runs', 'succeeded', 'failed', `median ${metricAxis(metric)}`].map(
            (t, i) => h('th', { scope: 'col', class: i ? 'num' : null }, t),
          ),
        ),
      ),
      h(
        'tbody',
        {},
        lines.map((l) =>
          h(
            'tr',
            { 'data-line': l.key },
            h('th', { scope: 'row' }, swatch(l), ' ', l.label),
            h('td', { class: 'num' }, String(l.c.n)),
            h('td', { class: 'num' }, String(l.c.n_succeeded)),
            h('td', { class: `num${l.c.n_failed ? ' bad' : ''}` }, String(l.c.n_failed)),
            h('td', { class: 'num', 'data-stat': 'median' }, num(l.c.median)),
          ),
        ),
      ),
    ),
  );
}

function pairedSection(comparison, lines) {
  if (!comparison.paired) {
    return h(
      'p',
      { class: 'refusal card', 'data-refusal': '' },
      h('strong', {}, 'No paired comparison: '),
      comparison.reason ?? 'the studies do not share their samples.',
    );
  }
  const byKey = new Map(lines.map((l) => [l.key, l]));
  const named = (ref) => {
    const l = byKey.get(`${ref.study}:${ref.controller}`);
    return l ? [swatch(l), ' ', l.label] : `#${ref.study} controller ${ref.controller}`;
  };
  return h(
    'div',
    { class: 'table-wrap' },
    h(
      'table',
      { class: 'paired', 'data-table': 'study-paired' },
      h(
        'thead',
        {},
        h(
          'tr',
          {},
          ['a', 'b', 'P(J_a < J_b) [95 % Wilson]', 'wins / losses / ties', 'median J_a / J_b'].map(
            (t, i) => h('th', { scope: 'col', class: i > 1 ? 'num' : null }, t),
          ),
        ),
      ),
      h(
        'tbody',
        {},
        comparison.paired.map((p) =>
          h(
            'tr',
            { 'data-pair': `${p.a.study}:${p.a.controller}-${p.b.study}:${p.b.controller}` },
            h('td', {}, named(p.a)),
            h('td', {}, named(p.b)),
            h(
              'td',
              { class: 'num', 'data-stat': 'win_rate' },
              p.statistics.win_rate == null && p.statistics.ties > 0
                ? 'all ties'
                : withInterval(p.statistics.win_rate, p.statistics.lo, p.statistics.hi, PERCENT),
            ),
            h(
              'td',
              { class: 'num' },
              `${p.statistics.wins} / ${p.statistics.losses} / ${p.statistics.ties}`,
            ),
            h('td', { class: 'num' }, num(p.statistics.median_ratio, 3)),
          ),
        ),
      ),
    ),
  );
}

export async function studiesComparePage(ctx) {
  const ids = parseIds(ctx.query.get('ids'));
  let metric = ctx.query.get('metric') || 'e_q.table_norm';
  const root = h('div', { class: 'studies-compare' });
  let chart = null;
  ctx.onLeave(() => chart?.destroy());
  replace(ctx.outlet, root);

  async function load() {
    chart?.destroy();
    chart = null;
    delete root.dataset.ready;
    let comparison;
    try {
      comparison = await studyApi.compare(ids, metric, { signal: ctx.signal });
    } catch (err) {
      if (err.name === 'AbortError') return;
      replace(
        root,
        h('h1', {}, 'Compare studies'),
        errorBox(err),
        h(
          'p',
          { class: 'muted' },
          'Pick two to eight studies on the ',
          h('a', { href: '/studies' }, 'Studies'),
          ' page and press Compare selected.',
        ),
      );
      root.dataset.ready = 'error';
      return;
    }
    const lines = linesOf(comparison);
    document.title = `Compare studies ${ids.map((id) => `#${id}`).join(', ')} · nonholo`;
    const holder = h('div', { class: 'chart', 'data-chart': 'study-ecdf' });
    replace(
      root,
      h(
        'div',
        { class: 'page-head' },
        h('h1', {}, `Compare ${comparison.studies.length} studies`),
        select(
          'metric',
          ALL_METRICS.map((m) => [m, `${metricInfo(m).label} — ${metricInfo(m).what}`]),
          metric,
          (v) => {
            metric = v;
            ctx.setQuery({ ids: ids.join(','), metric });
            load();
          },
        ),
      ),
      h(
        'ul',
        { class: 'study-list' },
        comparison.studies.map((st, k) =>
          h(
            'li',
            { 'data-study': st.id },
            swatch({ color: '#374151', dash: dashOf(k) }),
            ' ',
            h('a', { href: `/studies/${st.id}` }, `#${st.id} ${st.name}`),
            h(
              'span',
              { class: 'muted' },
              ` · ${st.design}, ${st.samples_done} of ${st.samples} samples, ${st.state}`,
            ),
          ),
        ),
      ),
      h(
        'section',
        { class: 'card figure', 'data-figure': 'study-ecdf' },
        h('h2', {}, `Empirical CDF of ${metricAxis(metric)}`),
        h(
          'p',
          { class: 'figure-note' },
          'Fraction of each controller’s runs in each study with a value at most x (colour: ' +
            'the controller, dashes: the study). Failed runs have no value, so a line ends at ' +
            '1 − the failure rate. Further left and higher is better.',
        ),
        h(
          'ul',
          { class: 'controller-key', 'aria-label': 'studies and controllers' },
          lines.map((l) => h('li', { 'data-line': l.key }, swatch(l), ' ', l.label)),
        ),
        holder,
      ),
      h('section', { class: 'card' }, h('h2', {}, 'Medians and counts'), countsTable(lines, metric)),
      h(
        'section',
        { class: 'card', 'data-section': 'study-paired' },
        h('h2', {}, 'Paired comparison'),
        h(
          'p',
          { class: 'figure-note' },
          'Where the studies share their samples (sample k the same plant, initial state, ' +
            'reference and horizon in each): how often a has the lower value on the same ' +
            'sample (a failed run loses to a succeeded one; both failed, both not settled ' +
            'within T, or equal values are ties and left out).',
        ),
        pairedSection(comparison, lines),
      ),
    );
    chart = new EcdfChart(holder, {
      width: holder.clientWidth,
      height: ECDF_HEIGHT,
      label: metricAxis(metric),
      logX: false,
      series: lines.map((l) => ({ label: l.label, color: l.color, dash: l.dash, ...l.c.ecdf })),
    });
    holder.append(
      exportBar(() => ({
        chart,
        title: `Empirical CDF of ${metricAxis(metric)}, studies ${ids.map((id) => `#${id}`).join(', ')}`,
        name: `studies-${ids.join('-')}-ecdf-${metric}`,
      })),
    );
    root.dataset.ready = 'true';
  }

  await load();
}
