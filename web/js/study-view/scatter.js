// Each metric of a set against each varied parameter: one scatter plot per pair, fetched from
// the server (thinned points) when it comes near the window, the others one after another.
import { h, replace } from '../dom.js';
import { isActive } from '../runs.js';
import { num } from '../format.js';
import { exportBar } from '../figure-export.js';
import { studyApi } from '../study-api.js';
import { ScatterChart } from '../study-charts.js';
import {
  controllerColor,
  controllerLabel,
  logScaled,
  metricAxis,
  metricInfo,
  parameterAxis,
} from '../study-metrics.js';
import { errorBox } from '../ui.js';
import {
  REFETCH_MS,
  controllerKey,
  panel,
  select,
  setMetricsOf,
  setsOf,
  statisticsOf,
  toggle,
} from './widgets.js';

const SCATTER_HEIGHT = 240;

/** `view`: {id, ctx, pick(k), logMetric} of the page. */
export function scatterPanel(view, study) {
  const { id, ctx } = view;
  let current = study;
  let scatterSet = 'table1';
  /** Each controller's values divided by its median: one y scale for controllers far apart. */
  let normalised = false;
  let charts = [];
  let observer = null;
  let lastFetch = Date.now();
  const body = h('div');
  const node = panel(
    { class: 'figure card', 'data-figure': 'scatter' },
    'Each metric against each varied parameter',
    [
      toggle('normalise', 'each controller ÷ its median', normalised, (on) => {
        normalised = on;
        build();
        prefetch();
      }),
      select(
        'metrics',
        setsOf(study).map((x) => [x.key, x.label]),
        scatterSet,
        (v) => {
          scatterSet = v;
          build();
          prefetch();
        },
      ),
    ],
    'One point per sample and controller; failed samples are crosses in the band at the top. ' +
      'Divided by each controller’s median, controllers far apart share one y scale. ' +
      'Hover a point for its sample, click it to re-simulate that sample; drag to zoom, ' +
      'double-click to reset.',
    controllerKey(statisticsOf(study).controllers),
    body,
  );

  const yLabelOf = (metric) =>
    normalised ? `${metricInfo(metric).label} ÷ the controller's median` : metricAxis(metric);

  async function load(entry) {
    const seq = ++entry.seq;
    const width = entry.holder.clientWidth;
    const res = await studyApi.scatter(
      id,
      {
        x: entry.parameter.pointer,
        y: entry.metric,
        maxPoints: Math.max(400, Math.min(2000, 2 * width)),
      },
      { signal: ctx.signal },
    );
    if (seq !== entry.seq) return;
    const series = res.controllers.map((c) => {
      const stats = statisticsOf(current).controllers.find((s) => s.index === c.index);
      const median = stats?.metrics?.[entry.metric]?.median;
      return {
        ...c,
        y: normalised ? c.y.map((v) => (v == null || !median ? null : v / median)) : c.y,
        controller: c.index,
        label: c.label || controllerLabel(stats ?? c),
        color: controllerColor(c.index),
      };
    });
    if (entry.chart) entry.chart.update(series, view.logMetric);
    else
      entry.chart = new ScatterChart(entry.holder, {
        width,
        height: SCATTER_HEIGHT,
        xLabel: parameterAxis(entry.parameter),
        yLabel: yLabelOf(entry.metric),
        logX: logScaled(
          (current.document?.parameters ?? []).find((d) => d.pointer === entry.parameter.pointer),
        ),
        logY: view.logMetric,
        series,
        onPick: ({ sample }) => view.pick(sample),
        format: (pt) =>
          `sample #${pt.sample} · ${pt.label}: ${entry.parameter.pointer} = ${num(pt.x)}, ` +
          (pt.failed
            ? 'failed'
            : `${metricInfo(entry.metric).label}${normalised ? ' ÷ median' : ''} = ${num(pt.y)}`),
      });
    // Under the chart, which a change of scale draws again at the end of its holder.
    entry.holder.append(entry.bar);
    entry.holder.dataset.loaded = 'true';
  }

  function request(entry) {
    entry.requested = true;
    return load(entry).catch((err) => {
      if (err.name !== 'AbortError') replace(entry.holder, errorBox(err));
    });
  }

  /** Fetches the scatter plots not requested yet, one after another. */
  async function prefetch() {
    const list = charts;
    for (const entry of list) {
      if (list !== charts || ctx.signal.aborted) return;
      if (!entry.requested) await request(entry);
    }
  }

  function build() {
    for (const c of charts) c.chart?.destroy();
    observer?.disconnect();
    body.replaceChildren();
    const params = current.parameters ?? [];
    const cols = Math.min(params.length, 3);
    charts = setMetricsOf(current, scatterSet).flatMap((metric) => {
      const grid = h('div', { class: `chart-grid cols-${cols}` });
      body.append(
        h(
          'h4',
          { class: 'metric-row' },
          metricInfo(metric).label,
          ' ',
          h('span', { class: 'muted' }, metricInfo(metric).what),
        ),
        grid,
      );
      return params.map((p) => {
        const holder = h('div', {
          class: 'chart scatter',
          'data-metric': metric,
          'data-parameter': p.pointer,
          style: `min-height:${SCATTER_HEIGHT}px`,
        });
        grid.append(holder);
        const entry = { metric, parameter: p, holder, chart: null, seq: 0, requested: false };
        entry.bar = exportBar(() => ({
          chart: entry.chart,
          title: `${yLabelOf(metric)} against ${parameterAxis(p)}, study #${id}`,
          name: `study-${id}-scatter-${metric}-${p.pointer}`,
        }));
        return entry;
      });
    });
    // A chart is fetched when it comes near the window, so that the first requests are for
    // what the reader sees; the others follow one at a time once the page is ready.
    observer = new IntersectionObserver(
      (items) => {
        for (const item of items) {
          const entry = charts.find((c) => c.holder === item.target);
          if (entry && item.isIntersecting && !entry.requested) request(entry);
        }
      },
      { rootMargin: '300px 0px' },
    );
    for (const c of charts) observer.observe(c.holder);
  }

  build();
  return {
    node,
    /** Fetches the plots not requested yet (once the page is ready). */
    prefetch,
    /** New samples: the fetched plots again, at most every REFETCH_MS while the study runs. */
    update(s) {
      current = s;
      if (isActive(s) && Date.now() - lastFetch <= REFETCH_MS) return Promise.resolve();
      lastFetch = Date.now();
      return Promise.all(charts.filter((c) => c.requested).map((c) => load(c)));
    },
    /** The metric scale changed: the fetched plots again. */
    relog() {
      for (const c of charts) if (c.requested) request(c);
    },
    destroy() {
      observer?.disconnect();
      for (const c of charts) c.chart?.destroy();
    },
  };
}
