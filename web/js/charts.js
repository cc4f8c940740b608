// uPlot wrappers: time charts that share a cursor and a zoom range, and an XY path chart with
// equal axis scales and start/end markers. uPlot is loaded as a classic script (window.uPlot).
// Each chart describes what it draws (`figure()`) for its PNG, SVG and CSV (figure-export.js).
import { LAYER, seriesFigure } from './figure-export.js';

const { uPlot } = window;

const FONT = '12px system-ui, -apple-system, "Segoe UI", sans-serif';
const LABEL_FONT = `600 ${FONT}`;
export const AXIS = {
  stroke: '#374151',
  font: FONT,
  labelFont: LABEL_FONT,
  labelSize: 20,
  grid: { stroke: '#e5e7eb', width: 1 },
  ticks: { stroke: '#d1d5db', width: 1, size: 4 },
};

/**
 * Tick labels with as many decimals as the tick spacing needs (uPlot's default shows tiny
 * errors such as 3e-7 as "0"), in exponent form for very small or large values.
 */
export function tickValues(u, splits, axisIdx, space, incr) {
  const top = Math.max(...splits.map(Math.abs));
  if (incr > 0 && (incr < 1e-4 || top >= 1e5)) {
    const mantissaStep = incr / 10 ** Math.floor(Math.log10(top));
    const digits = Math.max(0, Math.min(6, -Math.floor(Math.log10(mantissaStep) + 1e-9)));
    return splits.map((v) => (v === 0 ? '0' : v.toExponential(digits)));
  }
  const exact = (d) => Math.abs(incr * 10 ** d - Math.round(incr * 10 ** d)) < 1e-6;
  let decimals = incr > 0 ? Math.max(0, -Math.floor(Math.log10(incr) + 1e-9)) : 0;
  while (decimals < 8 && !exact(decimals)) decimals++;
  return splits.map((v) => v.toFixed(decimals).replace(/^-(0\.?0*)$/, '$1'));
}

/** Y axis width that fits its longest tick label (uPlot passes the formatted ticks). */
export function axisSize(u, values) {
  if (!values) return 40;
  const longest = values.reduce((n, v) => Math.max(n, String(v ?? '').length), 0);
  return Math.max(36, Math.ceil(longest * 7) + 18);
}

/** Keeps a chart as wide as its container, created `width` pixels wide. */
export function followWidth(el, width, resize) {
  let current = width;
  const observer = new ResizeObserver(([entry]) => {
    const w = Math.floor(entry.contentRect.width);
    if (w > 0 && w !== current) {
      current = w;
      resize(w);
    }
  });
  observer.observe(el);
  return observer;
}

let groups = 0;

/**
 * The time range shared by the time charts of a page: a drag on any chart zooms all of them,
 * a double-click on any chart resets all of them. Cursors are synced through uPlot.sync(key).
 */
export class TimeGroup {
  constructor() {
    this.key = `nonholo-time-${++groups}`;
    this.listeners = new Set();
  }

  subscribe(fn) {
    this.listeners.add(fn);
    return () => this.listeners.delete(fn);
  }

  zoom(t0, t1) {
    for (const fn of this.listeners) fn([t0, t1]);
  }

  reset() {
    for (const fn of this.listeners) fn(null);
  }
}

/**
 * The x range of a time chart: as asked, unless the data spans less than `span` seconds (a run
 * that recorded a single sample), which then gets `span` seconds from its start rather than
 * uPlot's 0 to 100.
 */
function timeRange(span) {
  return (u, min, max) => {
    const t = u.data[0];
    return t.length && t[t.length - 1] - t[0] < span ? [t[0], t[0] + span] : [min, max];
  };
}

/** What both kinds of chart do with their uPlot instance `u` and their ResizeObserver. */
class Chart {
  /** The shown series [{label, color, dash, width}] with their index in the data. */
  shownSeries() {
    return this.series
      .map((s, i) => ({ ...s, i: i + 1 }))
      .filter((s) => this.u.series[s.i].show);
  }

  /** Shows or hides series `i` (0-based, as in opts.series). */
  show(i, shown) {
    this.u.setSeries(i + 1, { show: shown });
  }

  destroy() {
    this.observer.disconnect();
    this.u.destroy();
  }
}

/** One quantity against simulated time; one series per run. */
export class TimeChart extends Chart {
  /**
   * @param el container; the chart follows its width
   * @param opts {width, height, group, label, unit, span, series: [{label, color, dash}],
   *   data: [t, ...ys],
   *   onCursor}: `span` the shortest x range shown (s), `onCursor(u)` called when the cursor
   *   moves (here or on a synced chart; u.cursor.idx is null when it is off the chart)
   */
  constructor(el, { width, height, group, label, unit, span, series, data, onCursor }) {
    super();
    this.height = height;
    this.series = series;
    const opts = {
      width,
      height,
      scales: { x: { time: false, range: timeRange(span) } },
      series: [
        {},
        ...series.map((s) => ({
          stroke: s.color,
          dash: s.dash,
          width: 1.5,
          spanGaps: true,
          points: { size: 6 },
        })),
      ],
      axes: [
        { ...AXIS, label: 'time (s)', size: 32, values: tickValues },
        { ...AXIS, label: unit ? `${label} (${unit})` : label, size: axisSize, values: tickValues },
      ],
      // One legend per figure (legend.js) shows the values under the cursor instead.
      legend: { show: false },
      cursor: {
        // Cursor positions are shared; zoom and reset go through the group instead, so that
        // every chart refetches its data for the new range.
        sync: { key: group.key, filters: { pub: (type) => type === 'mousemove' } },
        drag: { x: true, y: false, setScale: false },
        bind: { dblclick: () => () => group.reset() },
      },
      hooks: {
        setCursor: onCursor ? [onCursor] : [],
        // The time range shown, in the page (data-x-range="t0,t1") for whoever reads it.
        setScale: [
          (u, key) => {
            if (key === 'x') el.dataset.xRange = `${u.scales.x.min},${u.scales.x.max}`;
          },
        ],
        setSelect: [
          (u) => {
            const { left, width } = u.select;
            if (width < 3) return;
            const t0 = u.posToVal(left, 'x');
            const t1 = u.posToVal(left + width, 'x');
            u.setSelect({ left: 0, top: 0, width: 0, height: 0 }, false);
            group.zoom(t0, t1);
          },
        ],
      },
    };
    this.u = new uPlot(opts, data, el);
    this.observer = followWidth(el, width, (w) =>
      this.u.setSize({ width: w, height: this.height }),
    );
  }

  /** Width of the plotting area in CSS pixels. */
  get plotWidth() {
    return this.u.bbox.width / uPlot.pxRatio;
  }

  /** Each shown run's line over the time it was fetched for. */
  figure() {
    const [t] = this.u.data;
    return seriesFigure(
      this.u,
      this.shownSeries().map((s) => ({ ...s, width: 1.5, x: t, y: this.u.data[s.i] })),
    );
  }

  /** Shows `data` ([t, ...ys]); over `range` [t0, t1] when zoomed, over all of t otherwise. */
  setData(data, range) {
    this.u.setData(data, !range);
    if (range) this.u.setScale('x', { min: range[0], max: range[1] });
  }
}

/** Expands [x0, x1] x [y0, y1] so that one metre spans as many pixels on both axes. */
function equalAspect([x0, x1, y0, y1], width, height) {
  const perPx = Math.max((x1 - x0) / width, (y1 - y0) / height) || 1 / Math.min(width, height);
  const cx = (x0 + x1) / 2;
  const cy = (y0 + y1) / 2;
  return [
    cx - (perPx * width) / 2,
    cx + (perPx * width) / 2,
    cy - (perPx * height) / 2,
    cy + (perPx * height) / 2,
  ];
}

function extentOf(data) {
  const box = [Infinity, -Infinity, Infinity, -Infinity];
  for (const [xs, ys] of data.slice(1)) {
    for (let i = 0; i < xs.length; i++) {
      if (xs[i] == null || ys[i] == null) continue;
      box[0] = Math.min(box[0], xs[i]);
      box[1] = Math.max(box[1], xs[i]);
      box[2] = Math.min(box[2], ys[i]);
      box[3] = Math.max(box[3], ys[i]);
    }
  }
  if (!Number.isFinite(box[0])) return [-1, 1, -1, 1];
  // A path that hardly moved (a run that stopped at once) still gets axes of tens of centimetres.
  const pad = 0.05 * Math.max(box[1] - box[0], box[3] - box[2], 1);
  return [box[0] - pad, box[1] + pad, box[2] - pad, box[3] + pad];
}

function star(ctx, x, y, r) {
  ctx.beginPath();
  for (let k = 0; k < 10; k++) {
    const a = -Math.PI / 2 + (k * Math.PI) / 5;
    const rk = k % 2 ? r * 0.45 : r;
    ctx.lineTo(x + rk * Math.cos(a), y + rk * Math.sin(a));
  }
  ctx.closePath();
}

function diamond(ctx, x, y, r) {
  ctx.beginPath();
  ctx.moveTo(x, y - r);
  ctx.lineTo(x + r * 0.75, y);
  ctx.lineTo(x, y + r);
  ctx.lineTo(x - r * 0.75, y);
  ctx.closePath();
}

/**
 * uPlot paths builder of a plain polyline through every point of an XY series in data order.
 * uPlot's own linear builder merges points that share a pixel column once a series has four
 * times as many points as the plot has pixels, which assumes x sorted: on a path that turns
 * back it would draw x's running maximum.
 */
function polyline(u, seriesIdx) {
  const [xs, ys] = u.data[seriesIdx];
  const stroke = new Path2D();
  let open = false;
  for (let i = 0; i < xs.length; i++) {
    if (xs[i] == null || ys[i] == null) {
      open = false;
      continue;
    }
    const X = u.valToPos(xs[i], 'x', true);
    const Y = u.valToPos(ys[i], 'y', true);
    if (open) stroke.lineTo(X, Y);
    else stroke.moveTo(X, Y);
    open = true;
  }
  return { stroke, fill: null, clip: null, band: null, gaps: null, flags: 0 };
}

/**
 * Paths in the plane (uPlot mode 2): y against x with equal scales on both axes; series marked
 * `markers` get a star at their first point and a diamond at their last. Drag zooms a box,
 * double-click shows everything again.
 */
export class PathChart extends Chart {
  /**
   * @param opts {width, maxSize, series: [{label, color, dash, width, markers}]
   *   data: [null, [xs, ys], ...] in the order of the series, xLabel, yLabel (with units),
   *   overlay: {draw(u), layers()} what is marked over the paths (drawn after them, and
   *   exported as figure layers), or undefined}
   */
  constructor(el, { width, maxSize, series, data, xLabel = 'x (m)', yLabel = 'y (m)', overlay }) {
    super();
    this.series = series;
    this.overlay = overlay;
    this.maxSize = maxSize;
    this.markers = series.map((s) => (s.markers ? s.color : null));
    this.extent = extentOf(data);
    this.view = null;
    const size = Math.min(width, maxSize);
    const opts = {
      mode: 2,
      width: size,
      height: size,
      scales: { x: { time: false, auto: false }, y: { auto: false } },
      series: [
        {},
        ...series.map((s) => ({
          stroke: s.color,
          width: s.width,
          dash: s.dash,
          points: { show: false },
          paths: polyline,
        })),
      ],
      axes: [
        { ...AXIS, label: xLabel, size: 32, values: tickValues },
        { ...AXIS, label: yLabel, size: axisSize, values: tickValues },
      ],
      legend: { show: false },
      cursor: {
        drag: { x: true, y: true, setScale: false },
        points: { show: false },
        bind: {
          dblclick: () => () => {
            this.view = null;
            this.fit();
          },
        },
      },
      hooks: {
        setSelect: [(u) => this.zoomToSelection(u)],
        // The plotting area changes with the window and with the width of the tick labels.
        setSize: [() => this.fit(true)],
        draw: [(u) => this.overlay?.draw(u), (u) => this.drawMarkers(u)],
      },
    };
    this.u = new uPlot(opts, data, el);
    this.fit();
    this.observer = followWidth(el, width, (w) => {
      const s = Math.min(w, this.maxSize);
      this.u.setSize({ width: s, height: s });
    });
  }

  /**
   * Sets both scales for equal aspect. New ranges can change the tick labels and so the plotting
   * area; a few passes settle it. `onResize` skips the work when the area is unchanged.
   */
  fit(onResize = false) {
    if (!this.u || this.fitting) return;
    this.fitting = true;
    for (let pass = 0; pass < 3; pass++) {
      const { width, height } = this.u.bbox;
      const size = `${width}x${height}`;
      if (!width || !height || ((onResize || pass > 0) && size === this.fitted)) break;
      this.fitted = size;
      const [x0, x1, y0, y1] = equalAspect(this.view || this.extent, width, height);
      this.u.batch(() => {
        this.u.setScale('x', { min: x0, max: x1 });
        this.u.setScale('y', { min: y0, max: y1 });
      });
    }
    this.fitting = false;
  }

  zoomToSelection(u) {
    const { left, top, width, height } = u.select;
    if (width < 3 || height < 3) return;
    this.view = [
      u.posToVal(left, 'x'),
      u.posToVal(left + width, 'x'),
      u.posToVal(top + height, 'y'),
      u.posToVal(top, 'y'),
    ];
    u.setSelect({ left: 0, top: 0, width: 0, height: 0 }, false);
    this.fit();
  }

  /** The shown paths, with a star at the start and a diamond at the end of the marked ones. */
  figure() {
    const shown = this.shownSeries().map((s) => {
      const [x, y] = this.u.data[s.i];
      return { ...s, x, y };
    });
    const fig = seriesFigure(this.u, shown);
    for (const s of shown.filter((p) => p.markers && p.x.length)) {
      fig.layers.push(
        { type: LAYER.marker, shape: 'star', x: s.x[0], y: s.y[0], color: s.color },
        { type: LAYER.marker, shape: 'diamond', x: s.x.at(-1), y: s.y.at(-1), color: s.color },
      );
    }
    fig.layers.push(...(this.overlay?.layers() ?? []));
    return fig;
  }

  /** Draws the overlay again (after what it marks has changed). */
  redraw() {
    this.u.redraw(false);
  }

  drawMarkers(u) {
    const { ctx } = u;
    const r = 7 * uPlot.pxRatio;
    ctx.save();
    ctx.lineWidth = 1.5 * uPlot.pxRatio;
    ctx.strokeStyle = '#ffffff';
    u.series.forEach((s, i) => {
      const color = this.markers[i - 1];
      if (i === 0 || !s.show || !color) return;
      const [xs, ys] = u.data[i];
      if (!xs.length) return;
      const last = xs.length - 1;
      ctx.fillStyle = color;
      for (const [shape, k] of [
        [star, 0],
        [diamond, last],
      ]) {
        shape(ctx, u.valToPos(xs[k], 'x', true), u.valToPos(ys[k], 'y', true), r);
        ctx.fill();
        ctx.stroke();
      }
    });
    ctx.restore();
  }
}
