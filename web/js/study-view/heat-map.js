// The heat map of a metric over a two-parameter grid, one map per controller, with the
// |T| = Tbar boundary where it applies; a click on a cell of a grid design re-simulates it.
import { h } from '../dom.js';
import { num } from '../format.js';
import { exportBar } from '../figure-export.js';
import { COLORMAP_CSS, HeatMap, boundarySegments } from '../study-charts.js';
import {
  controllerColor,
  controllerLabel,
  metricAxis,
  metricInfo,
  numberAxis,
} from '../study-metrics.js';
import { metricOptionsOf, panel, select, statisticsOf, toggle } from './widgets.js';

/** Entry (i, j) of a grid table: a matrix [i][j], or a flat list in grid order. */
function gridAt(table, i, j, ny) {
  if (!table) return null;
  return Array.isArray(table[0]) ? table[i]?.[j] : table[i * ny + j];
}

/** The colour scale {lo, hi, log} of `values` (finite ones; positive ones on a log scale). */
function colorScale(values, logMetric) {
  const finite = values.filter((v) => v != null && Number.isFinite(v));
  const positive = finite.filter((v) => v > 0);
  const log = logMetric && positive.length > 0;
  const used = log ? positive : finite;
  if (!used.length) return { lo: 0, hi: 1, log };
  return { lo: Math.min(...used), hi: Math.max(...used), log };
}

/**
 * The heat map panel, or null for a study without a two-parameter grid. `view`: {pick(k),
 * logMetric} of the page.
 */
export function heatMapPanel(view, study) {
  const grid0 = statisticsOf(study).grid;
  if (!grid0 || grid0.parameters?.length !== 2) return null;
  let current = study;
  let heatMetric = 'e_q.table_norm';
  let sharedScale = false;
  let charts = [];
  /** The metrics the grid table has cells for (the server may keep to a few). */
  const heatOptions = () =>
    metricOptionsOf(current).filter(([m]) => statisticsOf(current).grid?.cells?.[m] !== undefined);
  const body = h('div', {
    class: 'heat-maps',
    style: `--n:${Math.min(3, statisticsOf(study).controllers.length)}`,
  });
  const note = h('p', { class: 'figure-note' });
  const node = panel(
    { class: 'figure card', 'data-figure': 'heatmap' },
    'Heat map over the grid',
    [
      toggle('shared-scale', 'one colour scale for all controllers', sharedScale, (on) => {
        sharedScale = on;
        draw();
      }),
      select('metric', heatOptions(), heatMetric, (v) => {
        heatMetric = v;
        draw(true);
      }),
    ],
    note,
    body,
  );

  function draw(rebuild = false) {
    const grid = statisticsOf(current).grid;
    if (!grid) return;
    const parameters = current.parameters ?? [];
    const [px, py] = grid.parameters;
    const [xs, ys] = grid.values;
    const axisOf = (ptr) =>
      numberAxis(parameters.find((p) => p.pointer === ptr) ?? { pointer: ptr });
    const cells = grid.cells?.[heatMetric] ?? [];
    const flat = (m) => (Array.isArray(m) ? m.flat() : []);
    const all = colorScale(cells.flatMap(flat), view.logMetric);
    const pickable = current.document?.design?.type === 'grid';
    const boundary = boundarySegments(grid.tbar_boundary ?? [], xs, ys);
    note.textContent =
      'Median of the metric at each grid point (darker is lower). Grey crossed cells: every ' +
      'run there failed; a white dot: some did. ' +
      (boundary.length
        ? 'Dashed: where |T| = T̄ (Assumption 2 holds on the side of the smaller |T|). '
        : '') +
      (pickable ? 'Click a cell to re-simulate that sample.' : '');
    if (rebuild || !charts.length) {
      for (const c of charts) c.chart.destroy();
      body.replaceChildren();
      charts = statisticsOf(current).controllers.map((c, ci) => {
        const holder = h('div', { class: 'chart heat', 'data-controller': c.index });
        const readout = h('p', { class: 'readout muted' });
        const bar = h(
          'div',
          { class: 'colorbar', 'data-colorbar': '' },
          h('span', { class: 'end lo' }),
          h('span', { class: 'ramp', style: `background:${COLORMAP_CSS}` }),
          h('span', { class: 'end hi' }),
          h('span', { class: 'what' }),
        );
        body.append(
          h(
            'div',
            { class: 'heat-cell' },
            h(
              'h4',
              {},
              h('span', { class: 'swatch', style: `background:${controllerColor(c.index)}` }),
              controllerLabel(c),
            ),
            holder,
            bar,
            readout,
          ),
        );
        const entry = { holder, readout, bar, ci, chart: null };
        holder.after(
          exportBar(() => ({
            chart: entry.chart,
            title: `Median ${metricAxis(heatMetric)} over the grid, ${controllerLabel(c)}, study #${current.id}`,
            name: `study-${current.id}-heatmap-${heatMetric}-controller-${c.index}`,
          })),
        );
        return entry;
      });
    }
    for (const entry of charts) {
      const matrix = cells[entry.ci];
      const failed = grid.failed?.[entry.ci];
      const scale = sharedScale ? all : colorScale(flat(matrix), view.logMetric);
      entry.bar.querySelector('.lo').textContent = num(scale.lo);
      entry.bar.querySelector('.hi').textContent = num(scale.hi);
      entry.bar.querySelector('.what').textContent =
        `median ${metricAxis(heatMetric)}${scale.log ? ', log scale' : ''}`;
      const opts = {
        scale,
        valueLabel: `median ${metricAxis(heatMetric)}`,
        boundary,
        value: (i, j) => gridAt(matrix, i, j, ys.length),
        failed: (i, j) => gridAt(failed, i, j, ys.length) ?? 0,
      };
      const say = (cell) => {
        if (!cell) {
          entry.readout.textContent = 'Hover a cell for its value.';
          return;
        }
        const v = opts.value(cell.i, cell.j);
        const nf = opts.failed(cell.i, cell.j);
        entry.readout.textContent =
          `${axisOf(px).name} = ${num(xs[cell.i])}, ${axisOf(py).name} = ${num(ys[cell.j])}: ` +
          `${metricInfo(heatMetric).label} ${v == null ? 'none (failed)' : num(v)}` +
          (nf ? ` · ${nf} failed` : '') +
          (pickable ? ` · sample #${cell.i * ys.length + cell.j}` : '');
      };
      say(null);
      if (entry.chart) {
        entry.chart.update(opts);
        continue;
      }
      const width = entry.holder.clientWidth;
      entry.chart = new HeatMap(entry.holder, {
        ...opts,
        width,
        height: Math.round(Math.min(0.8 * width, 420)),
        x: { label: axisOf(px).label, values: xs },
        y: { label: axisOf(py).label, values: ys },
        onHover: say,
        onPick: pickable ? (cell) => view.pick(cell.i * ys.length + cell.j) : null,
      });
    }
  }

  return {
    node,
    update(s) {
      current = s;
      draw();
    },
    destroy() {
      for (const c of charts) c.chart?.destroy();
    },
  };
}
