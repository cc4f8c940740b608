// Sensitivity at a glance: per controller, Spearman's rank correlation rho of a metric with
// every varied parameter, as bars on [-1, 1] (how strongly and in which direction the metric
// follows each parameter, whatever the shape of the dependence).
import { h } from '../dom.js';
import { exportBar } from '../figure-export.js';
import { BarChart } from '../study-charts.js';
import { controllerColor, controllerLabel, metricInfo } from '../study-metrics.js';
import { metricOptionsOf, panel, select, statisticsOf } from './widgets.js';

const BAR_HEIGHT = 220;

/** The panel, or null for a study without varied parameters. */
export function sensitivityPanel(view, study) {
  const pointers = (study.parameters ?? []).map((p) => p.pointer);
  if (!pointers.length) return null;
  let current = study;
  let metric = 'e_q.table_norm';
  let charts = [];
  const grid = h('div', { class: 'chart-grid cols-3' });
  const node = panel(
    { class: 'figure card', 'data-figure': 'sensitivity' },
    'Sensitivity: Spearman’s ρ with each varied parameter',
    select('metric', metricOptionsOf(study), metric, (v) => {
      metric = v;
      draw();
    }),
    'Per controller, the rank correlation of the metric with each parameter over its ' +
      'succeeded runs: +1 the metric rises with the parameter, −1 it falls, 0 no monotone ' +
      'relation. No bar: too few runs, or a parameter that did not vary.',
    grid,
  );

  /** Each controller's bars of `metric`. */
  const seriesOf = (c) => [
    {
      label: `${controllerLabel(c)}: ρ`,
      color: controllerColor(c.index),
      values: pointers.map((p) => c.metrics?.[metric]?.spearman?.[p] ?? null),
    },
  ];

  function draw() {
    for (const c of charts) c.chart.destroy();
    grid.replaceChildren();
    const label = `Spearman ρ of ${metricInfo(metric).label}`;
    charts = statisticsOf(current).controllers.map((c) => {
      const holder = h('div', { class: 'chart', 'data-controller': c.index });
      grid.append(
        h(
          'div',
          {},
          h(
            'h4',
            {},
            h('span', { class: 'swatch', style: `background:${controllerColor(c.index)}` }),
            controllerLabel(c),
          ),
          holder,
        ),
      );
      const chart = new BarChart(holder, {
        width: holder.clientWidth,
        height: BAR_HEIGHT,
        categories: pointers,
        yLabel: label,
        range: [-1, 1],
        series: seriesOf(c),
      });
      holder.append(
        exportBar(() => ({
          chart,
          title: `${label}, ${controllerLabel(c)}, study #${view.id}`,
          name: `study-${view.id}-spearman-${metric}-controller-${c.index}`,
        })),
      );
      return { chart, index: c.index };
    });
  }

  return {
    node,
    update(s) {
      current = s;
      const cs = statisticsOf(s).controllers;
      if (cs.length !== charts.length) return draw();
      return cs.forEach((c, i) => charts[i].chart.update(seriesOf(c)));
    },
    destroy() {
      for (const c of charts) c.chart.destroy();
    },
  };
}
