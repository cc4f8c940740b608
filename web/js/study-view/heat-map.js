// The heat map of a metric over a two-parameter grid, one map per controller, with the
// |T| = Tbar boundary where it applies; a click on a cell of a grid design re-simulates it.
import { h } from '../dom.js';
import { num } from '../format.js';
import { exportBar } from '../figure-export.js';
import { studyApi } from '../study-api.js';
import { COLORMAP_CSS, HeatMap, boundarySegments, chainSegments } from '../study-charts.js';
import {
  controllerColor,
  controllerLabel,
  metricAxis,
  metricInfo,
  numberAxis,
} from '../study-metrics.js';
import { errorBox } from '../ui.js';
import { metricOptionsOf, panel, select, statisticsOf, toggle } from './widgets.js';

/** Entry (i, j) of a grid table: a matrix [i][j], or a flat list in grid order. */
function gridAt(table, i, j, ny) {
  if (!table) return null;
  return Array.isArray(table[0]) ? table[i]?.[j] : table[i * ny + j];
}

/** Below this relative spread (hi - lo) / max(|lo|, |hi|) the colours exaggerate: a warning. */
const TINY_SPREAD = 0.01;

/**
 * The fewest significant digits (at least 4) that write lo and hi apart and each within a
 * twentieth of hi - lo of its value.
 */
export function distinctDigits(lo, hi) {
  const top = Math.max(Math.abs(lo), Math.abs(hi));
  for (let d = 4; d < 15; d++) {
    const error = top > 0 ? 0.5 * 10 ** (Math.floor(Math.log10(top)) - d + 1) : 0;
    if (num(lo, d) !== num(hi, d) && error <= (hi - lo) / 20) return d;
  }
  return 15;
}

/**
 * The colour scale {lo, hi, log, digits, spread} of `values` (finite ones; positive ones on a
 * log scale); `fromZero`: a linear scale starts at 0 (values against their size, not only
 * against each other). `spread` is (hi - lo) / max(|lo|, |hi|) of the values themselves.
 */
export function colorScale(values, logMetric, fromZero = false) {
  const finite = values.filter((v) => v != null && Number.isFinite(v));
  const positive = finite.filter((v) => v > 0);
  const log = logMetric && positive.length > 0;
  const used = log ? positive : finite;
  if (!used.length) return { lo: 0, hi: 1, log, digits: 4, spread: null };
  const lo = Math.min(...used);
  const hi = Math.max(...used);
  const size = Math.max(Math.abs(lo), Math.abs(hi));
  const spread = size > 0 ? (hi - lo) / size : 0;
  const shownLo = fromZero && !log ? Math.min(0, lo) : lo;
  return { lo: shownLo, hi, log, digits: distinctDigits(shownLo, hi), spread, min: lo };
}

/** "0.013 %": a relative spread with two significant digits. */
const spreadText = (r) => `${num(100 * r, 2)} %`;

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
  let fromZero = false;
  let charts = [];
  /** [{controller, i, j, text}]: where the reader is told which side of |T| = T̄ is which. */
  let sides = [];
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
      toggle('from-zero', 'colour scale from 0', fromZero, (on) => {
        fromZero = on;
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
    const all = colorScale(cells.flatMap(flat), view.logMetric, fromZero);
    const pickable = current.document?.design?.type === 'grid';
    const boundary = chainSegments(boundarySegments(grid.tbar_boundary ?? [], xs, ys));
    note.textContent =
      'Median of the metric at each grid point (darker is lower). Grey crossed cells: every ' +
      'run there failed; a white dot: some did. ' +
      (boundary.length
        ? 'Dashed: where |T| = T̄ (Assumption 2, |T| ≤ T̄, holds on the side so labelled). '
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
          h('span', { class: 'spread', 'data-spread': '' }),
        );
        const warning = h('p', { class: 'spread-warning', 'data-spread-warning': '', hidden: true });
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
            warning,
            readout,
          ),
        );
        const entry = { holder, readout, bar, warning, ci, controller: c.index, chart: null };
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
      const own = colorScale(flat(matrix), view.logMetric, fromZero);
      const scale = sharedScale ? all : own;
      entry.bar.querySelector('.lo').textContent = num(scale.lo, scale.digits);
      entry.bar.querySelector('.hi').textContent = num(scale.hi, scale.digits);
      entry.bar.querySelector('.what').textContent =
        `median ${metricAxis(heatMetric)}${scale.log ? ', log scale' : ''}`;
      entry.bar.querySelector('.spread').textContent =
        own.spread == null ? '' : `values spread over ${spreadText(own.spread)} of their size`;
      // The colours exaggerate when the scale they span is tiny against the values.
      const tiny = scale.spread != null && scale.spread < TINY_SPREAD && !(fromZero && !scale.log);
      entry.warning.hidden = !tiny;
      entry.warning.textContent = tiny
        ? `The colours span values that differ by only ${spreadText(scale.spread)} ` +
          `(${num(scale.min, scale.digits)} to ${num(scale.hi, scale.digits)}): small ` +
          'differences look large here. Tick “colour scale from 0” to see them against their ' +
          'size.'
        : '';
      const opts = {
        scale,
        valueLabel: `median ${metricAxis(heatMetric)}`,
        boundary,
        sides: sides.filter((t) => t.controller === entry.controller),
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

  /**
   * Finds which side of |T| = T̄ is which from the samples of a grid design of one sample per
   * grid point (sample k at grid point (k div ny, k mod ny)): the grid point farthest from the boundary among those where
   * Assumption 2 holds is labelled "Assumption 2 holds", and likewise one where it does not.
   */
  async function findSides() {
    const grid = statisticsOf(current).grid;
    const design = current.document?.design;
    if (!grid?.tbar_boundary?.length || design?.type !== 'grid' || (design.samples ?? 1) !== 1)
      return;
    const [xs, ys] = grid.values;
    const page = await studyApi.samples(
      current.id,
      { status: 'succeeded', limit: 500 },
      { signal: view.ctx.signal },
    );
    const rows = page.samples.filter((r) => r.assumption2_holds != null);
    const points = grid.tbar_boundary;
    // Distance in grid steps, so that both axes weigh alike whatever their units.
    const step = (vs, v) => {
      const k = vs.findIndex((w, n) => n === vs.length - 1 || v <= vs[n + 1]);
      const next = vs[Math.min(k + 1, vs.length - 1)];
      return k + (next === vs[k] ? 0 : (v - vs[k]) / (next - vs[k]));
    };
    const far = (i, j) =>
      Math.min(...points.map(([x, y]) => Math.hypot(step(xs, x) - i, step(ys, y) - j)));
    const best = new Map();
    for (const r of rows) {
      const i = Math.floor(r.sample / ys.length);
      const j = r.sample % ys.length;
      if (i >= xs.length) continue;
      const key = `${r.controller}:${r.assumption2_holds}`;
      const d = far(i, j);
      if (!best.has(key) || d > best.get(key).d)
        best.set(key, {
          controller: r.controller,
          i,
          j,
          d,
          text: r.assumption2_holds ? 'Assumption 2 holds' : '|T| > T̄',
        });
    }
    // Each controller's map shows the sides of the controller whose |T| the boundary follows.
    const source = [...best.values()].map((b) => b.controller)[0];
    const found = [...best.values()].filter((b) => b.controller === source);
    sides = statisticsOf(current).controllers.flatMap((c) =>
      found.map((b) => ({ ...b, controller: c.index })),
    );
    draw();
  }

  return {
    node,
    /** Labels the sides of the boundary (once the page is ready). */
    load: () => findSides().catch((err) => err.name !== 'AbortError' && view.notify(errorBox(err))),
    update(s) {
      current = s;
      draw();
    },
    destroy() {
      for (const c of charts) c.chart?.destroy();
    },
  };
}
