// Charts of the study view, on uPlot's axes: the empirical CDF of a metric with the controllers
// overlaid, a metric against a varied parameter (one point per sample and controller; failed
// samples in a band of their own above the plot), and the heat map of a metric over a
// two-parameter grid with the |T| = Tbar boundary. uPlot is loaded as a classic script.
import { AXIS, axisSize, followWidth, tickValues } from './charts.js';
import { LAYER, seriesFigure } from './figure-export.js';
import { num } from './format.js';

const { uPlot } = window;

/** Tick labels of a log axis (uPlot leaves some splits out as null). */
const logTicks = (u, splits) => splits.map((v) => (v == null ? '' : num(v, 3)));

function axis(label, log) {
  return { ...AXIS, label, values: log ? logTicks : tickValues };
}

/** The finite values of `xs` (positive ones on a log scale). */
const usable = (log) => (v) => v != null && Number.isFinite(v) && (!log || v > 0);

/** [lo, hi] of `values` padded by `pad` of the span (in log space on a log scale). */
function paddedRange(values, log, pad = 0.05) {
  const f = log ? Math.log10 : (v) => v;
  const inv = log ? (v) => 10 ** v : (v) => v;
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of values) {
    lo = Math.min(lo, f(v));
    hi = Math.max(hi, f(v));
  }
  if (!Number.isFinite(lo)) return log ? [1, 10] : [0, 1];
  const span = hi - lo || Math.abs(hi) * 0.1 || 1;
  return [inv(lo - pad * span), inv(hi + pad * span)];
}

/** What every chart here does with its uPlot instance and its ResizeObserver. */
class StudyChart {
  constructor(el, width, height) {
    this.el = el;
    this.height = height;
    this.observer = followWidth(el, width, (w) =>
      this.u?.setSize({ width: w, height: this.height }),
    );
  }

  destroy() {
    this.observer.disconnect();
    this.u?.destroy();
  }
}

/**
 * The empirical CDF of one metric, one stepped line per controller: the fraction of all its
 * samples with J <= x. Failed samples count as worse than any, so a controller's line ends at
 * 1 - its failure rate.
 */
export class EcdfChart extends StudyChart {
  /**
   * @param opts {width, height, label (the x axis title), logX,
   *   series: [{label, color, dash, x: [...ascending], p: [...]}]} with p the fraction of all
   *   samples (dash: a canvas dash array, empty or missing for a solid line)
   */
  constructor(el, { width, height, label, logX, series }) {
    super(el, width, height);
    this.label = label;
    this.labels = series.map((s) => s.label);
    this.readout = document.createElement('p');
    this.readout.className = 'readout muted';
    this.build(width, logX, series);
  }

  /** Under the chart: each controller's fraction at the cursor's x. */
  say(u) {
    const { idx } = u.cursor;
    if (idx == null) {
      this.readout.textContent = 'Hover the chart for the fractions at a value; drag to zoom.';
      return;
    }
    // Joined lines have gaps where another line has a point: a step holds its last value.
    const at = (ys) => {
      for (let i = idx; i >= 0; i--) if (ys[i] != null) return ys[i];
      return 0;
    };
    const parts = this.labels.map((l, i) => `${l} ${(100 * at(u.data[i + 1])).toFixed(1)} %`);
    this.readout.textContent = `at ${num(u.data[0][idx])}: ${parts.join(' · ')}`;
  }

  data(series) {
    const keep = usable(this.logX);
    const tables = series.map((s) => {
      const xs = [];
      const ps = [];
      s.x.forEach((x, i) => {
        if (keep(x)) {
          xs.push(x);
          ps.push(s.p[i]);
        }
      });
      return [xs, ps];
    });
    if (tables.every(([xs]) => !xs.length))
      return [[this.logX ? 1 : 0], ...series.map(() => [null])];
    return uPlot.join(tables);
  }

  /** Each controller's stepped ECDF (the values shown on the scale). */
  figure() {
    const keep = usable(this.logX);
    return seriesFigure(
      this.u,
      this.series.map((s) => {
        const at = s.x.map((x, i) => i).filter((i) => keep(s.x[i]));
        return {
          label: s.label,
          color: s.color,
          dash: s.dash,
          width: 2,
          step: true,
          x: at.map((i) => s.x[i]),
          y: at.map((i) => s.p[i]),
        };
      }),
    );
  }

  build(width, logX, series) {
    this.u?.destroy();
    this.logX = logX;
    this.series = series;
    this.count = series.length;
    this.u = new uPlot(
      {
        width,
        height: this.height,
        scales: { x: { time: false, distr: logX ? 3 : 1 }, y: { auto: false, range: [0, 1.02] } },
        series: [
          {},
          ...series.map((s) => ({
            stroke: s.color,
            dash: s.dash,
            width: 2,
            spanGaps: true,
            paths: uPlot.paths.stepped({ align: 1 }),
            points: { show: false },
          })),
        ],
        axes: [
          { ...axis(this.label, logX), size: 34 },
          { ...axis('fraction of samples', false), size: axisSize },
        ],
        // The figure has one key of the controllers; the values at the cursor go below.
        legend: { show: false },
        cursor: { drag: { x: true, y: false }, points: { show: false } },
        hooks: { setCursor: [(u) => this.say(u)] },
      },
      this.data(series),
      this.el,
    );
    this.el.append(this.readout);
    this.say(this.u);
    this.el.dataset.points = String(series.reduce((n, s) => n + s.x.length, 0));
  }

  /** New lines (same controllers) or another x scale. */
  update(series, logX) {
    if (logX !== this.logX || series.length !== this.count) {
      this.build(Math.floor(this.el.clientWidth) || this.u.width, logX, series);
    } else {
      this.series = series;
      this.u.setData(this.data(series));
      this.el.dataset.points = String(series.reduce((n, s) => n + s.x.length, 0));
    }
  }
}

function cross(ctx, x, y, r) {
  ctx.moveTo(x - r, y - r);
  ctx.lineTo(x + r, y + r);
  ctx.moveTo(x + r, y - r);
  ctx.lineTo(x - r, y + r);
}

/** A colour with an opacity: "#1f6fd1" -> "rgba(31, 111, 209, a)". */
function alpha(color, a) {
  const n = parseInt(color.slice(1), 16);
  return `rgba(${(n >> 16) & 255}, ${(n >> 8) & 255}, ${n & 255}, ${a})`;
}

/**
 * A metric (y) against a parameter (x): a dot per succeeded sample and controller, a cross per
 * failed one in the band "failed" above the succeeded ones (a failed run has no comparable
 * value). Hovering a point names its sample; clicking it calls `onPick({sample, controller})`.
 * Drag zooms a box, double-click shows everything again.
 */
export class ScatterChart extends StudyChart {
  /**
   * @param opts {width, height, xLabel, yLabel, logX, logY, onPick,
   *   series: [{label, color, controller, sample: [k...], x: [...], y: [...], failed: [bool...]}],
   *   format: (point) => text for the tooltip}
   */
  constructor(el, opts) {
    super(el, opts.width, opts.height);
    this.opts = opts;
    this.tip = document.createElement('div');
    this.tip.className = 'chart-tip';
    this.tip.hidden = true;
    this.build(opts.width, opts.series, opts.logY);
  }

  /** Splits the points into succeeded and failed ones and sets the ranges. */
  prepare(series, logY) {
    const { logX } = this.opts;
    const keepX = usable(logX);
    const keepY = usable(logY);
    this.points = series.map((s) => {
      const ok = [];
      const failed = [];
      s.x.forEach((x, i) => {
        if (!keepX(x)) return;
        if (s.failed[i] || s.y[i] == null || !Number.isFinite(s.y[i])) failed.push(i);
        else if (keepY(s.y[i])) ok.push(i);
      });
      return { s, ok, failed };
    });
    const xs = this.points.flatMap(({ s, ok, failed }) => [...ok, ...failed].map((i) => s.x[i]));
    const ys = this.points.flatMap(({ s, ok }) => ok.map((i) => s.y[i]));
    this.anyFailed = this.points.some((p) => p.failed.length);
    this.full = { x: paddedRange(xs, logX), y: paddedRange(ys, logY) };
    // The band of failed samples above the succeeded ones: 16 % of the height, in scale space.
    const f = logY ? Math.log10 : (v) => v;
    const inv = logY ? (v) => 10 ** v : (v) => v;
    const [y0, y1] = this.full.y.map(f);
    const span = y1 - y0;
    this.band = this.anyFailed
      ? { from: y1, mid: inv(y1 + 0.1 * span), top: inv(y1 + 0.2 * span) }
      : null;
    if (this.band) this.band.from = inv(this.band.from);
  }

  build(width, series, logY) {
    this.u?.destroy();
    this.logY = logY;
    this.view = null;
    this.prepare(series, logY);
    const { logX, xLabel, yLabel } = this.opts;
    this.u = new uPlot(
      {
        width,
        height: this.height,
        scales: {
          x: { time: false, auto: false, distr: logX ? 3 : 1, range: () => this.range('x') },
          y: { auto: false, distr: logY ? 3 : 1, range: () => this.range('y') },
        },
        series: [{}, { paths: () => null, points: { show: false } }],
        axes: [
          { ...axis(xLabel, logX), size: 34 },
          { ...axis(yLabel, logY), size: axisSize, values: this.yTicks(logY) },
        ],
        legend: { show: false },
        cursor: {
          x: false,
          y: false,
          points: { show: false },
          drag: { x: true, y: true, setScale: false },
          bind: {
            dblclick: () => () => {
              this.view = null;
              this.redraw();
              return null;
            },
          },
        },
        hooks: {
          draw: [(u) => this.drawPoints(u)],
          setSelect: [(u) => this.zoom(u)],
          setCursor: [(u) => this.hover(u)],
        },
      },
      [this.full.x, this.full.y],
      this.el,
    );
    this.u.over.append(this.tip);
    this.u.over.addEventListener('click', () => this.click());
    this.u.over.addEventListener('mouseleave', () => {
      this.tip.hidden = true;
    });
    this.el.dataset.points = String(this.points.reduce((n, p) => n + p.ok.length, 0));
    this.el.dataset.failed = String(this.points.reduce((n, p) => n + p.failed.length, 0));
    this.el.dataset.logX = String(Boolean(logX));
  }

  /** The y ticks leave the failed band unlabelled but for its name. */
  yTicks(logY) {
    const base = logY ? logTicks : tickValues;
    return (u, splits, ...rest) => {
      const labels = base(u, splits, ...rest);
      return this.band ? labels.map((t, i) => (splits[i] > this.band.from ? '' : t)) : labels;
    };
  }

  range(key) {
    if (this.view) return this.view[key];
    if (key === 'y' && this.band) return [this.full.y[0], this.band.top];
    return this.full[key];
  }

  redraw() {
    this.u.batch(() => {
      this.u.setScale('x', { min: this.range('x')[0], max: this.range('x')[1] });
      this.u.setScale('y', { min: this.range('y')[0], max: this.range('y')[1] });
    });
    const [x0, x1] = this.range('x');
    const [y0, y1] = this.range('y');
    Object.assign(this.el.dataset, { xRange: `${x0},${x1}`, yRange: `${y0},${y1}` });
  }

  zoom(u) {
    const { left, top, width, height } = u.select;
    u.setSelect({ left: 0, top: 0, width: 0, height: 0 }, false);
    if (width < 4 || height < 4) return;
    this.view = {
      x: [u.posToVal(left, 'x'), u.posToVal(left + width, 'x')],
      y: [u.posToVal(top + height, 'y'), u.posToVal(top, 'y')],
    };
    this.redraw();
  }

  drawPoints(u) {
    const { ctx } = u;
    const { left, top, width, height } = u.bbox;
    const px = uPlot.pxRatio;
    const [x0, x1] = this.range('x');
    const [y0, y1] = this.range('y');
    Object.assign(this.el.dataset, { xRange: `${x0},${x1}`, yRange: `${y0},${y1}` });
    this.hits = [];
    ctx.save();
    ctx.beginPath();
    ctx.rect(left, top, width, height);
    ctx.clip();
    if (this.band) {
      const yb = u.valToPos(this.band.from, 'y', true);
      ctx.fillStyle = '#fbeaea';
      ctx.fillRect(left, top, width, yb - top);
    }
    const n = this.points.length;
    // Few points are drawn larger and more opaque than many, which overlap.
    const total = this.points.reduce((sum, p) => sum + p.ok.length, 0);
    const few = total < 400;
    this.points.forEach(({ s, ok, failed }, c) => {
      ctx.fillStyle = alpha(s.color, few ? 0.8 : 0.55);
      ctx.beginPath();
      const r = (few ? 4 : 2.6) * px;
      for (const i of ok) {
        const x = u.valToPos(s.x[i], 'x', true);
        const y = u.valToPos(s.y[i], 'y', true);
        ctx.moveTo(x + r, y);
        ctx.arc(x, y, r, 0, 2 * Math.PI);
        this.hits.push({ x: x / px, y: y / px, s, i, failed: false });
      }
      ctx.fill();
      if (!failed.length) return;
      const yb = u.valToPos(this.band.mid, 'y', true) + (c - (n - 1) / 2) * 7 * px;
      ctx.strokeStyle = s.color;
      ctx.lineWidth = 1.6 * px;
      ctx.beginPath();
      for (const i of failed) {
        const x = u.valToPos(s.x[i], 'x', true);
        cross(ctx, x, yb, 3.5 * px);
        this.hits.push({ x: x / px, y: yb / px, s, i, failed: true });
      }
      ctx.stroke();
    });
    ctx.restore();
    // The band's name, where the y axis has no ticks.
    const mid = this.band && u.valToPos(this.band.mid, 'y', true);
    if (mid >= top && mid <= top + height) {
      ctx.save();
      ctx.fillStyle = '#a52020';
      ctx.font = `600 ${11 * px}px system-ui, sans-serif`;
      ctx.textBaseline = 'middle';
      ctx.textAlign = 'right';
      ctx.fillText('failed', left - 6 * px, mid);
      ctx.restore();
    }
  }

  /**
   * A dot per succeeded sample and controller, a cross per failed one in the band above (in the
   * order of the controllers, as drawn); the table has every point with its sample and status.
   */
  figure() {
    const n = this.points.length;
    const layers = [];
    const rows = [];
    this.points.forEach(({ s, ok, failed }, c) => {
      layers.push({
        type: LAYER.points,
        color: s.color,
        r: 3,
        opacity: 0.7,
        x: ok.map((i) => s.x[i]),
        y: ok.map((i) => s.y[i]),
      });
      if (failed.length)
        layers.push({
          type: LAYER.crosses,
          color: s.color,
          dy: (c - (n - 1) / 2) * 7,
          x: failed.map((i) => s.x[i]),
          y: failed.map(() => this.band.mid),
        });
      for (const i of ok) rows.push([s.label, s.sample[i], s.x[i], s.y[i], 'succeeded']);
      for (const i of failed) rows.push([s.label, s.sample[i], s.x[i], null, 'failed']);
    });
    return {
      layers,
      legend: this.points.map(({ s }) => ({ label: s.label, color: s.color })),
      table: {
        columns: ['controller', 'sample', this.opts.xLabel, this.opts.yLabel, 'status'],
        rows,
      },
    };
  }

  /** The point nearest to the cursor, within 8 px. */
  nearest() {
    const { left, top } = this.u.cursor;
    if (left == null || left < 0 || !this.hits) return null;
    const x = left + this.u.bbox.left / uPlot.pxRatio;
    const y = top + this.u.bbox.top / uPlot.pxRatio;
    let best = null;
    let bestD = 64;
    for (const hit of this.hits) {
      const d = (hit.x - x) ** 2 + (hit.y - y) ** 2;
      if (d < bestD) {
        bestD = d;
        best = hit;
      }
    }
    return best;
  }

  hover() {
    const hit = this.nearest();
    this.over = hit;
    this.u.over.style.cursor = hit ? 'pointer' : '';
    if (!hit) {
      this.tip.hidden = true;
      return;
    }
    const { s, i } = hit;
    this.tip.textContent = this.opts.format({
      sample: s.sample[i],
      controller: s.controller,
      label: s.label,
      x: s.x[i],
      y: s.y[i],
      failed: hit.failed,
    });
    this.tip.hidden = false;
    const ox = hit.x - this.u.bbox.left / uPlot.pxRatio;
    const oy = hit.y - this.u.bbox.top / uPlot.pxRatio;
    const w = this.u.over.clientWidth;
    this.tip.style.left = `${Math.min(ox + 10, Math.max(0, w - this.tip.offsetWidth))}px`;
    this.tip.style.top = `${oy > 40 ? oy - 34 : oy + 12}px`;
  }

  click() {
    const hit = this.over;
    if (hit) this.opts.onPick?.({ sample: hit.s.sample[hit.i], controller: hit.s.controller });
  }

  /** New points (a study that is still running) or another y scale; keeps a zoomed view. */
  update(series, logY) {
    if (logY !== this.logY) {
      this.build(Math.floor(this.el.clientWidth) || this.u.width, series, logY);
      return;
    }
    this.prepare(series, logY);
    this.u.setData([this.full.x, this.full.y], false);
    this.redraw();
    this.el.dataset.points = String(this.points.reduce((n, p) => n + p.ok.length, 0));
    this.el.dataset.failed = String(this.points.reduce((n, p) => n + p.failed.length, 0));
  }
}

/** Viridis (perceptually uniform, readable by colour-blind readers), dark = low. */
const VIRIDIS = [
  '#440154',
  '#482475',
  '#414487',
  '#355f8d',
  '#2a788e',
  '#21918c',
  '#22a884',
  '#44bf70',
  '#7ad151',
  '#bddf26',
  '#fde725',
];

const NO_VALUE = '#d7dbe0';
const FAILED = '#a52020';
const BOUNDARY = '#111827';

/** The colour of t in [0, 1]. */
function colorAt(t) {
  const x = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(x));
  const f = x - i;
  const a = parseInt(VIRIDIS[i].slice(1), 16);
  const b = parseInt(VIRIDIS[i + 1].slice(1), 16);
  const mix = (shift) => Math.round(((a >> shift) & 255) * (1 - f) + ((b >> shift) & 255) * f);
  return `rgb(${mix(16)}, ${mix(8)}, ${mix(0)})`;
}

/** CSS gradient of the colour map, left (low) to right (high). */
export const COLORMAP_CSS = `linear-gradient(to right, ${VIRIDIS.join(', ')})`;

/** Whether `values` (ascending, positive) are geometrically spaced: a log axis suits them. */
function geometric(values) {
  if (values.length < 3 || values[0] <= 0) return false;
  const r = values[1] / values[0];
  return values.every((v, i) => i === 0 || Math.abs(v / values[i - 1] / r - 1) < 1e-6) && r > 1.5;
}

/** Cell edges around each grid value: midpoints (geometric ones on a log axis). */
function edges(values, log) {
  if (values.length === 1) {
    const v = values[0];
    return log ? [v / 1.5, v * 1.5] : [v - (Math.abs(v) || 1) * 0.1, v + (Math.abs(v) || 1) * 0.1];
  }
  const mid = (a, b) => (log ? Math.sqrt(a * b) : (a + b) / 2);
  const inner = values.slice(1).map((v, i) => mid(values[i], v));
  const first = log ? values[0] ** 2 / inner[0] : 2 * values[0] - inner[0];
  const last = log ? values.at(-1) ** 2 / inner.at(-1) : 2 * values.at(-1) - inner.at(-1);
  return [first, ...inner, last];
}

/**
 * A metric over a two-parameter grid: cell (i, j) at x = xs[i], y = ys[j], coloured by its
 * value on the shared colour scale `scale` ({lo, hi, log}); a cell where every run failed is
 * grey and crossed, one where some failed gets a small cross. `boundary`: polylines
 * [[[x, y]...]...] of |T| = Tbar, drawn over the cells; `sides`: [{i, j, text}] labels written
 * at grid point (i, j) (which side of the boundary is which).
 */
export class HeatMap extends StudyChart {
  /**
   * @param opts {width, height, x: {label, values}, y: {label, values}, value(i, j),
   *   failed(i, j) -> runs that failed there, scale, valueLabel, boundary, sides,
   *   onHover(cell|null), onPick(cell)}
   */
  constructor(el, opts) {
    super(el, opts.width, opts.height);
    this.opts = opts;
    this.logX = geometric(opts.x.values);
    this.logY = geometric(opts.y.values);
    this.ex = edges(opts.x.values, this.logX);
    this.ey = edges(opts.y.values, this.logY);
    this.lines = this.toEdges(opts.boundary);
    const xr = [this.ex[0], this.ex.at(-1)];
    const yr = [this.ey[0], this.ey.at(-1)];
    this.u = new uPlot(
      {
        width: opts.width,
        height: opts.height,
        scales: {
          x: { time: false, auto: false, distr: this.logX ? 3 : 1, range: () => xr },
          y: { auto: false, distr: this.logY ? 3 : 1, range: () => yr },
        },
        series: [{}, { paths: () => null, points: { show: false } }],
        axes: [
          {
            ...axis(opts.x.label, this.logX),
            size: 34,
            splits: thinned(opts.x.values, 'width', 48),
            values: valuesOf,
          },
          {
            ...axis(opts.y.label, this.logY),
            size: axisSize,
            splits: thinned(opts.y.values, 'height', 20),
            values: valuesOf,
          },
        ],
        legend: { show: false },
        cursor: { x: false, y: false, points: { show: false }, drag: { x: false, y: false } },
        hooks: { draw: [(u) => this.drawCells(u)], setCursor: [() => this.hover()] },
      },
      [xr, yr],
      this.el,
    );
    this.u.over.addEventListener('click', () => {
      if (this.cell) opts.onPick?.(this.cell);
    });
    this.u.over.addEventListener('mouseleave', () => opts.onHover?.(null));
  }

  /** New values (a study that is still running) on a new colour scale. */
  update(opts) {
    Object.assign(this.opts, opts);
    this.lines = this.toEdges(this.opts.boundary);
    this.u.redraw(false);
  }

  /**
   * The boundary's polylines carried on to the map's edge: a line that ends on an outer grid
   * line (the outermost grid values, the centres of the outer cells) continues straight across
   * its half cell, so that it meets the edge instead of stopping short of it.
   */
  toEdges(lines) {
    const xs = this.opts.x.values;
    const ys = this.opts.y.values;
    const near = (a, b) => Math.abs(a - b) <= 1e-9 * Math.max(1, Math.abs(a), Math.abs(b));
    const out = (p) => {
      if (near(p[0], xs[0])) return [this.ex[0], p[1]];
      if (near(p[0], xs.at(-1))) return [this.ex.at(-1), p[1]];
      if (near(p[1], ys[0])) return [p[0], this.ey[0]];
      if (near(p[1], ys.at(-1))) return [p[0], this.ey.at(-1)];
      return null;
    };
    return (lines ?? []).map((line) => {
      const closed = line.length > 2 && line[0] === line.at(-1);
      if (closed) return line;
      const head = out(line[0]);
      const tail = out(line.at(-1));
      return [...(head ? [head] : []), ...line, ...(tail ? [tail] : [])];
    });
  }

  /** The colour of value v on the scale, or null for a cell without one (grey). */
  colorOf(v) {
    const { scale } = this.opts;
    if (v == null || !Number.isFinite(v) || (scale.log && v <= 0)) return null;
    const f = scale.log ? Math.log10 : (x) => x;
    const lo = f(scale.lo);
    return colorAt((f(v) - lo) / (f(scale.hi) - lo || 1));
  }

  drawCells(u) {
    const { ctx } = u;
    const px = uPlot.pxRatio;
    const { x, y, value, failed, sides } = this.opts;
    let drawn = 0;
    ctx.save();
    for (let i = 0; i < x.values.length; i++) {
      const x0 = u.valToPos(this.ex[i], 'x', true);
      const x1 = u.valToPos(this.ex[i + 1], 'x', true);
      for (let j = 0; j < y.values.length; j++) {
        const y0 = u.valToPos(this.ey[j], 'y', true);
        const y1 = u.valToPos(this.ey[j + 1], 'y', true);
        const color = this.colorOf(value(i, j));
        const nf = failed(i, j);
        // The cell, half a pixel larger on each side so that neighbours leave no hairline.
        const rx = Math.min(x0, x1) - 0.5;
        const ry = Math.min(y0, y1) - 0.5;
        const rw = Math.abs(x1 - x0) + 1;
        const rh = Math.abs(y1 - y0) + 1;
        if (!color) {
          ctx.fillStyle = NO_VALUE;
          ctx.fillRect(rx, ry, rw, rh);
          if (nf > 0) {
            ctx.strokeStyle = FAILED;
            ctx.lineWidth = 1.2 * px;
            ctx.beginPath();
            cross(ctx, rx + rw / 2, ry + rh / 2, Math.min(rw, rh) * 0.3);
            ctx.stroke();
          }
          continue;
        }
        drawn++;
        ctx.fillStyle = color;
        ctx.fillRect(rx, ry, rw, rh);
        if (nf > 0) {
          ctx.fillStyle = '#ffffff';
          ctx.beginPath();
          ctx.arc(rx + rw * 0.8, ry + rh * 0.2, 2.2 * px, 0, 2 * Math.PI);
          ctx.fill();
        }
      }
    }
    for (const line of this.lines) {
      if (line.length < 2) continue;
      const path = new Path2D();
      line.forEach(([bx, by], k) => {
        const cx = u.valToPos(bx, 'x', true);
        const cy = u.valToPos(by, 'y', true);
        if (k === 0) path.moveTo(cx, cy);
        else path.lineTo(cx, cy);
      });
      ctx.lineWidth = 4 * px;
      ctx.strokeStyle = 'rgba(255, 255, 255, 0.9)';
      ctx.stroke(path);
      ctx.lineWidth = 2 * px;
      ctx.setLineDash([6 * px, 4 * px]);
      ctx.strokeStyle = BOUNDARY;
      ctx.stroke(path);
      ctx.setLineDash([]);
    }
    // Which side of the boundary is which, written in the cells where it was found.
    ctx.font = `600 ${11 * px}px system-ui, sans-serif`;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    ctx.lineJoin = 'round';
    for (const side of sides ?? []) {
      const cx = u.valToPos(x.values[side.i], 'x', true);
      const cy = u.valToPos(y.values[side.j], 'y', true);
      ctx.lineWidth = 3 * px;
      ctx.strokeStyle = 'rgba(255, 255, 255, 0.9)';
      ctx.strokeText(side.text, cx, cy);
      ctx.fillStyle = BOUNDARY;
      ctx.fillText(side.text, cx, cy);
    }
    ctx.restore();
    this.el.dataset.cells = String(drawn);
    this.el.dataset.sides = (sides ?? []).map((t) => `${t.i},${t.j}:${t.text}`).join(';');
  }

  /**
   * The cells in their colours (grey, crossed where every run failed), the boundary dashed, the
   * colour ramp in the legend with its ends; the table has every cell's value and failures.
   */
  figure() {
    const { x, y, value, failed, sides, scale, valueLabel } = this.opts;
    const cells = [];
    const crossed = { type: LAYER.crosses, color: FAILED, x: [], y: [] };
    const rows = [];
    x.values.forEach((xv, i) => {
      y.values.forEach((yv, j) => {
        const v = value(i, j);
        const nf = failed(i, j);
        const cell = { x0: this.ex[i], x1: this.ex[i + 1], y0: this.ey[j], y1: this.ey[j + 1] };
        cells.push({ ...cell, fill: this.colorOf(v) ?? NO_VALUE });
        if (!this.colorOf(v) && nf > 0) {
          crossed.x.push(xv);
          crossed.y.push(yv);
        }
        rows.push([xv, yv, v, nf]);
      });
    });
    const lines = this.lines.map((line) => ({
      type: LAYER.line,
      color: BOUNDARY,
      width: 2,
      dash: [6, 4],
      x: line.map((p) => p[0]),
      y: line.map((p) => p[1]),
    }));
    const legend = [
      {
        label: `${valueLabel}: ${num(scale.lo, scale.digits)} to ${num(scale.hi, scale.digits)}` +
          `${scale.log ? ' (log scale)' : ''}`,
        ramp: VIRIDIS,
      },
    ];
    if (lines.length) legend.push({ label: '|T| = T̄', color: BOUNDARY, dash: [6, 4] });
    return {
      layers: [
        { type: LAYER.cells, cells },
        crossed,
        ...lines,
        ...(sides ?? []).map((t) => ({
          type: LAYER.text,
          x: x.values[t.i],
          y: y.values[t.j],
          text: t.text,
        })),
      ],
      legend,
      table: { columns: [x.label, y.label, valueLabel, 'failed runs'], rows },
    };
  }

  hover() {
    const { left, top } = this.u.cursor;
    if (left == null || left < 0) {
      this.cell = null;
      this.opts.onHover?.(null);
      return;
    }
    const xv = this.u.posToVal(left, 'x');
    const yv = this.u.posToVal(top, 'y');
    const find = (e, v) =>
      e.findIndex(
        (_, k) =>
          k < e.length - 1 && v >= Math.min(e[k], e[k + 1]) && v <= Math.max(e[k], e[k + 1]),
      );
    const i = find(this.ex, xv);
    const j = find(this.ey, yv);
    this.cell = i >= 0 && j >= 0 ? { i, j } : null;
    this.u.over.style.cursor = this.cell && this.opts.onPick ? 'pointer' : '';
    this.opts.onHover?.(this.cell);
  }
}

/**
 * The curve through `points` [[x, y]...], crossings of a level on the edges of the grid xs x ys
 * (as marching squares finds them), as segments: the crossings on the edges of one grid square
 * are joined in their order around it (two make a segment; four, a saddle, two segments).
 */
export function boundarySegments(points, xs, ys) {
  const near = (a, b) => Math.abs(a - b) <= 1e-9 * Math.max(1, Math.abs(a), Math.abs(b));
  const squares = new Map();
  const add = (i, j, t, p) => {
    if (i < 0 || j < 0 || i >= xs.length - 1 || j >= ys.length - 1) return;
    const key = i * ys.length + j;
    if (!squares.has(key)) squares.set(key, []);
    squares.get(key).push({ t, p });
  };
  // t runs around square (i, j) counter-clockwise from its lower left corner.
  const along = (v, a, b) => (v - a) / (b - a);
  const seen = new Set();
  for (const p of points) {
    const [x, y] = p;
    if (seen.has(`${x},${y}`)) continue;
    seen.add(`${x},${y}`);
    const i = xs.findIndex((v) => near(v, x));
    const j = ys.findIndex((v) => near(v, y));
    if (i >= 0 && j >= 0) {
      // On a grid point: a corner of the four squares around it.
      add(i, j, 0, p);
      add(i - 1, j, 1, p);
      add(i - 1, j - 1, 2, p);
      add(i, j - 1, 3, p);
    } else if (i >= 0) {
      const jj = ys.findIndex((v, k) => k < ys.length - 1 && y >= v && y <= ys[k + 1]);
      add(i, jj, 3 + along(ys[jj + 1] - y + ys[jj], ys[jj], ys[jj + 1]), p);
      add(i - 1, jj, 1 + along(y, ys[jj], ys[jj + 1]), p);
    } else if (j >= 0) {
      const ii = xs.findIndex((v, k) => k < xs.length - 1 && x >= v && x <= xs[k + 1]);
      add(ii, j, along(x, xs[ii], xs[ii + 1]), p);
      add(ii, j - 1, 2 + along(xs[ii + 1] - x + xs[ii], xs[ii], xs[ii + 1]), p);
    }
  }
  const segments = [];
  for (const list of squares.values()) {
    list.sort((a, b) => a.t - b.t);
    if (list.length === 3) segments.push([list[0].p, list[1].p], [list[1].p, list[2].p]);
    else for (let k = 0; k + 1 < list.length; k += 2) segments.push([list[k].p, list[k + 1].p]);
  }
  return segments;
}

/**
 * Segments [[p, q]...] joined into polylines where they share an end point (each polyline is
 * then one dashed line, not dashes restarting at every grid square); closed curves end where
 * they start.
 */
export function chainSegments(segments) {
  const key = (p) => `${p[0]},${p[1]}`;
  const ends = new Map();
  segments.forEach((seg, k) => {
    for (const p of seg) {
      if (!ends.has(key(p))) ends.set(key(p), []);
      ends.get(key(p)).push(k);
    }
  });
  const used = new Set();
  const next = (p) => (ends.get(key(p)) ?? []).find((k) => !used.has(k));
  const grow = (line) => {
    for (let k = next(line.at(-1)); k !== undefined; k = next(line.at(-1))) {
      used.add(k);
      const [a, b] = segments[k];
      line.push(key(a) === key(line.at(-1)) ? b : a);
    }
  };
  const lines = [];
  // Open curves first, from an end point that only one segment touches.
  const order = [...segments.keys()].sort(
    (a, b) =>
      Math.min(...segments[a].map((p) => ends.get(key(p)).length)) -
      Math.min(...segments[b].map((p) => ends.get(key(p)).length)),
  );
  for (const k of order) {
    if (used.has(k)) continue;
    used.add(k);
    const [a, b] = segments[k];
    const line = [a, b];
    grow(line);
    line.reverse();
    grow(line);
    lines.push(line);
  }
  return lines;
}

/** Ticks at every k-th grid value, k such that labels are at least `spacing` px apart. */
function thinned(values, side, spacing) {
  return (u) => {
    const length = u.bbox[side] / uPlot.pxRatio || 300;
    const k = Math.max(1, Math.ceil((values.length * spacing) / length));
    return values.filter((_, i) => i % k === 0);
  };
}

/** Tick labels at the grid values themselves, with the digits that tell them apart (3 or more). */
function valuesOf(u, splits) {
  for (let d = 3; d < 15; d++) {
    const labels = splits.map((v) => num(v, d));
    if (new Set(labels).size === labels.length) return labels;
  }
  return splits.map((v) => num(v, 15));
}

/**
 * The convergence of a tuning (design "optimize"): per controller the objective J of the
 * evaluations the server sent (points; a failed evaluation is left out; beyond 2,000 of them the
 * lowest and highest J of each run of evaluations) and the best J so far (a stepped line),
 * against the evaluation number.
 */
export class ConvergenceChart extends StudyChart {
  /**
   * @param opts {width, height, logY, series: [{label, color, evaluation: [...],
   *   objective: [...], best: [...]}]}, objective[i] and best[i] those of evaluation[i]
   */
  constructor(el, { width, height, logY, series }) {
    super(el, width, height);
    const xs = [...new Set(series.flatMap((s) => s.evaluation))].sort((a, b) => a - b);
    if (!xs.length) xs.push(0);
    const pad = (s, ys) => {
      const at = new Map(s.evaluation.map((e, i) => [e, ys[i]]));
      return xs.map((e) => (usable(logY)(at.get(e)) ? at.get(e) : null));
    };
    const data = [xs];
    const lines = [{}];
    this.series = series;
    for (const s of series) {
      data.push(pad(s, s.objective), pad(s, s.best));
      lines.push(
        { label: `${s.label}: J`, stroke: alpha(s.color, 0.55), width: 0, paths: () => null,
          points: { show: true, size: 4, fill: alpha(s.color, 0.55) } },
        { label: `${s.label}: best so far`, stroke: s.color, width: 2, spanGaps: true,
          paths: uPlot.paths.stepped({ align: 1 }), points: { show: false } },
      );
    }
    const finite = data.slice(1).flat().filter(usable(logY));
    this.u = new uPlot(
      {
        width,
        height,
        scales: {
          x: { time: false },
          y: { auto: false, distr: logY ? 3 : 1, range: paddedRange(finite, logY) },
        },
        series: lines,
        axes: [
          { ...axis('evaluation', false), size: 34 },
          { ...axis('objective J', logY), size: axisSize },
        ],
        legend: { show: false },
        cursor: { drag: { x: true, y: false }, points: { show: false } },
      },
      data,
      el,
    );
    el.dataset.points = String(finite.length);
  }

  /** Each controller's J per evaluation (dots) and best J so far (stepped line). */
  figure() {
    return seriesFigure(
      this.u,
      this.series.flatMap((s) => [
        { label: `${s.label}: J`, color: s.color, points: 2.5, x: s.evaluation, y: s.objective },
        { label: `${s.label}: best so far`, color: s.color, width: 2, step: true, x: s.evaluation, y: s.best },
      ]),
    );
  }
}

/**
 * Bars by category: for each category (a varied parameter) one bar per series (Spearman's rho,
 * or Sobol's first-order and total indices), with its interval as a whisker where given, on a
 * fixed value range (rho in [-1, 1], an index in [0, 1]).
 */
export class BarChart extends StudyChart {
  /**
   * @param opts {width, height, categories: [names], yLabel, range: [lo, hi],
   *   series: [{label, color, values: [...], lo: [...] | null, hi: [...] | null}]}
   */
  constructor(el, opts) {
    super(el, opts.width, opts.height);
    this.opts = opts;
    const n = opts.categories.length;
    const xr = [-0.5, n - 0.5];
    this.u = new uPlot(
      {
        width: opts.width,
        height: opts.height,
        scales: {
          x: { time: false, auto: false, range: () => xr },
          y: { auto: false, range: () => opts.range },
        },
        series: [{}, { paths: () => null, points: { show: false } }],
        axes: [
          {
            ...axis('varied parameter', false),
            size: 34,
            splits: () => opts.categories.map((_, i) => i),
            values: (u, splits) => splits.map((i) => opts.categories[i] ?? ''),
            grid: { show: false },
          },
          { ...axis(opts.yLabel, false), size: axisSize },
        ],
        legend: { show: false },
        cursor: { show: false },
        hooks: { draw: [(u) => this.drawBars(u)] },
      },
      [xr, opts.range],
      el,
    );
  }

  /** New values of the same series (a study that is still running). */
  update(series) {
    this.opts.series = series;
    this.u.redraw(false);
  }

  /** The bars as [{x0, x1, y0, y1, fill}] and whiskers [{x, lo, hi}], in data coordinates. */
  bars() {
    const { series, categories } = this.opts;
    const width = 0.8 / series.length;
    const rects = [];
    const whiskers = [];
    categories.forEach((_, i) => {
      series.forEach((s, k) => {
        const v = s.values[i];
        if (v == null || !Number.isFinite(v)) return;
        const x0 = i - 0.4 + k * width;
        rects.push({ x0, x1: x0 + width * 0.9, y0: 0, y1: v, fill: s.color });
        if (s.lo?.[i] != null && s.hi?.[i] != null)
          whiskers.push({ x: x0 + width * 0.45, lo: s.lo[i], hi: s.hi[i] });
      });
    });
    return { rects, whiskers };
  }

  drawBars(u) {
    const { ctx } = u;
    const px = uPlot.pxRatio;
    const { rects, whiskers } = this.bars();
    const X = (v) => u.valToPos(v, 'x', true);
    const Y = (v) => u.valToPos(v, 'y', true);
    ctx.save();
    for (const r of rects) {
      ctx.fillStyle = r.fill;
      ctx.fillRect(X(r.x0), Math.min(Y(r.y0), Y(r.y1)), X(r.x1) - X(r.x0), Math.abs(Y(r.y1) - Y(r.y0)));
    }
    ctx.strokeStyle = '#111827';
    ctx.lineWidth = 1.2 * px;
    ctx.beginPath();
    for (const w of whiskers) {
      ctx.moveTo(X(w.x), Y(w.lo));
      ctx.lineTo(X(w.x), Y(w.hi));
      ctx.moveTo(X(w.x) - 3 * px, Y(w.lo));
      ctx.lineTo(X(w.x) + 3 * px, Y(w.lo));
      ctx.moveTo(X(w.x) - 3 * px, Y(w.hi));
      ctx.lineTo(X(w.x) + 3 * px, Y(w.hi));
    }
    // The zero line.
    ctx.moveTo(u.bbox.left, Y(0));
    ctx.lineTo(u.bbox.left + u.bbox.width, Y(0));
    ctx.stroke();
    ctx.restore();
    this.el.dataset.bars = String(rects.length);
  }

  /** The bars, whiskers and zero line; the table has every bar with its interval. */
  figure() {
    const { series, categories, yLabel } = this.opts;
    const { rects, whiskers } = this.bars();
    const rows = [];
    categories.forEach((name, i) => {
      for (const s of series) rows.push([name, s.label, s.values[i], s.lo?.[i], s.hi?.[i]]);
    });
    const tick = (x, y) => ({ type: LAYER.line, color: '#111827', width: 1.2, x, y });
    return {
      layers: [
        { type: LAYER.cells, cells: rects },
        ...whiskers.map((w) => tick([w.x, w.x], [w.lo, w.hi])),
        tick([-0.5, categories.length - 0.5], [0, 0]),
      ],
      legend: series.map((s) => ({ label: s.label, color: s.color })),
      table: {
        columns: ['parameter', 'series', yLabel, '95 % interval low', '95 % interval high'],
        rows,
      },
    };
  }
}
