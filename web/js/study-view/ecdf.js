// The ECDF of each Table I norm with the controllers overlaid.
import { h } from '../dom.js';
import { exportBar } from '../figure-export.js';
import { EcdfChart } from '../study-charts.js';
import { TABLE1_METRICS, controllerColor, controllerLabel, metricAxis } from '../study-metrics.js';
import { ECDF_HEIGHT, controllerKey, metricNamesOf, panel, statisticsOf } from './widgets.js';

/** Each controller's ECDF of `metric`: the fraction of its runs (that ran) with J <= x. */
function ecdfSeries(statistics, metric) {
  return statistics.controllers.map((c) => {
    const e = c.metrics?.[metric]?.ecdf ?? { x: [], p: [] };
    return { label: controllerLabel(c), color: controllerColor(c.index), x: e.x, p: e.p };
  });
}

/** `view.logMetric`: whether the metrics are on a log scale. */
export function ecdfPanel(view, study) {
  const grid = h('div', { class: 'chart-grid cols-3' });
  const node = panel(
    { class: 'figure card', 'data-figure': 'ecdf' },
    'Empirical CDF of each Table I norm',
    null,
    'Fraction of each controller’s runs with a norm at most x. Failed runs have no value, ' +
      'so a line ends at 1 − the failure rate. Further left and higher is better.',
    controllerKey(statisticsOf(study).controllers),
    grid,
  );
  const charts = TABLE1_METRICS.filter((m) => metricNamesOf(study).includes(m)).map((metric) => {
    const holder = h('div', {
      class: 'chart',
      'data-metric': metric,
      style: `min-height:${ECDF_HEIGHT + 40}px`,
    });
    grid.append(holder);
    const entry = { metric, holder, chart: null };
    entry.bar = exportBar(() => ({
      chart: entry.chart,
      title: `Empirical CDF of ${metricAxis(metric)}, study #${view.id}`,
      name: `study-${view.id}-ecdf-${metric}`,
    }));
    return entry;
  });

  function update(s) {
    for (const entry of charts) {
      const series = ecdfSeries(statisticsOf(s), entry.metric);
      if (entry.chart) entry.chart.update(series, view.logMetric);
      else
        entry.chart = new EcdfChart(entry.holder, {
          width: entry.holder.clientWidth,
          height: ECDF_HEIGHT,
          label: metricAxis(entry.metric),
          logX: view.logMetric,
          series,
        });
      // Under the chart, which a change of scale draws again at the end of its holder.
      entry.holder.append(entry.bar);
    }
  }

  return {
    node,
    update,
    destroy() {
      for (const c of charts) c.chart?.destroy();
    },
  };
}
