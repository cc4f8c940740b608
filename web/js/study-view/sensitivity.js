// Sensitivity at a glance: per controller, Spearman's rank correlation rho of a metric with
// every varied parameter, as bars on [-1, 1] (how strongly and in which direction the metric
// follows each parameter, whatever the shape of the dependence); for a sobol_indices design also
// the first-order and total Sobol indices of each input with their bootstrap 95 % intervals
// (the share of the metric's variance an input explains alone, and with its interactions).
import { lighter } from '../colors.js';
import { h } from '../dom.js';
import { exportBar } from '../figure-export.js';
import { BarChart } from '../study-charts.js';
import { controllerColor, controllerLabel, metricInfo } from '../study-metrics.js';
import { metricOptionsOf, panel, select, statisticsOf } from './widgets.js';

const BAR_HEIGHT = 220;

/**
 * A controller's Sobol bars of `metric`: S_i (its colour) and ST_i (lighter), with intervals;
 * null without indices (another design, fewer than 2 complete rows, a constant metric).
 */
function sobolSeries(c, metric) {
  const m = c.sensitivity?.sobol?.metrics?.[metric];
  if (!m) return null;
  const color = controllerColor(c.index);
  return [
    { label: 'first order S_i', color, values: m.first, lo: m.first_lo, hi: m.first_hi },
    {
      label: 'total ST_i',
      color: lighter(color, 0.45),
      values: m.total,
      lo: m.total_lo,
      hi: m.total_hi,
    },
  ];
}

/** [lo, hi] of the Sobol axis: [0, 1] widened to the intervals (sampling error leaves it). */
function sobolRange(series) {
  const all = series.flatMap((s) => [...s.lo, ...s.hi, ...s.values]).filter(Number.isFinite);
  return [Math.min(0, ...all), Math.max(1, ...all)];
}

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
    'Sensitivity to the varied parameters',
    select('metric', metricOptionsOf(study), metric, (v) => {
      metric = v;
      draw();
    }),
    'Per controller, the rank correlation of the metric with each parameter over its ' +
      'succeeded runs: +1 the metric rises with the parameter, −1 it falls, 0 no monotone ' +
      'relation. No bar: too few runs, or a parameter that did not vary. For a sobol_indices ' +
      'design also the Sobol indices: the share of the metric’s variance an input explains ' +
      'alone (first order S_i) and with its interactions (total ST_i).',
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
    // A sobol_indices design: each controller's indices beside its rho.
    for (const c of statisticsOf(current).controllers) {
      const series = sobolSeries(c, metric);
      if (!series) continue;
      const inputs = c.sensitivity.sobol.parameters;
      const holder = h('div', { class: 'chart', 'data-sobol': c.index });
      const n = c.sensitivity.sobol.metrics[metric].n;
      grid.append(
        h(
          'div',
          {},
          h(
            'h4',
            {},
            h('span', { class: 'swatch', style: `background:${controllerColor(c.index)}` }),
            `${controllerLabel(c)}: Sobol indices `,
            h('span', { class: 'muted' }, `(${n} rows, 95 % bootstrap intervals)`),
          ),
          holder,
        ),
      );
      const yLabel = `Sobol index of ${metricInfo(metric).label}`;
      const chart = new BarChart(holder, {
        width: holder.clientWidth,
        height: BAR_HEIGHT,
        categories: inputs,
        yLabel,
        range: sobolRange(series),
        series,
      });
      holder.append(
        exportBar(() => ({
          chart,
          title: `${yLabel}, ${controllerLabel(c)}, study #${view.id}`,
          name: `study-${view.id}-sobol-${metric}-controller-${c.index}`,
        })),
      );
      charts.push({ chart, sobol: c.index });
    }
  }

  return {
    node,
    update(s) {
      current = s;
      const cs = statisticsOf(s).controllers;
      const sobol = cs.filter((c) => sobolSeries(c, metric)).length;
      if (cs.length + sobol !== charts.length) return draw();
      return charts.forEach((entry) => {
        const c = cs.find((x) => x.index === (entry.sobol ?? entry.index));
        entry.chart.update(entry.sobol == null ? seriesOf(c) : sobolSeries(c, metric));
      });
    },
    destroy() {
      for (const c of charts) c.chart.destroy();
    },
  };
}
