// Figures to take away: any chart of the dashboard as a PNG, an SVG and the data it draws as
// CSV, each with the figure's title, axis labels (with units) and legend. A chart describes what
// it draws through `figure()`: its layers in data coordinates (lines, stepped lines, points,
// crosses, filled cells, markers), its legend and its data as a table. The SVG is built from
// those layers on the chart's own scales and ticks (vector paths and text, no picture inside);
// the PNG is the chart's canvas with the title above and the legend below drawn in.
import { h } from './dom.js';

const { uPlot } = window;

const FONT_FAMILY = 'system-ui, -apple-system, "Segoe UI", sans-serif';
const TITLE_HEIGHT = 26;
const LEGEND_ROW = 18;
const TEXT = '#1f2937';
const AXIS_STROKE = '#374151';
const GRID_STROKE = '#e5e7eb';

/** The layers a chart's `figure()` may return, each in data coordinates of its scales. */
export const LAYER = {
  /** {type, x: [...], y: [...], color, width, dash, step}: null y values break the line. */
  line: 'line',
  /** {type, x, y, color, r, opacity}: filled dots. */
  points: 'points',
  /** {type, x, y, color, r}: crosses (failed samples). */
  crosses: 'crosses',
  /** {type, cells: [{x0, x1, y0, y1, fill}]}: filled rectangles (heat map cells). */
  cells: 'cells',
  /** {type, shape: 'star' | 'diamond', x, y, color}: one marker. */
  marker: 'marker',
  /** {type, x, y, text}: a label centred at (x, y), dark on a white halo. */
  text: 'text',
};

/** A CSV field: quoted when it holds a comma, quote or line break; numbers in full precision. */
function field(v) {
  if (v == null || (typeof v === 'number' && !Number.isFinite(v))) return '';
  const s = String(v);
  return /[",\n\r]/.test(s) ? `"${s.replaceAll('"', '""')}"` : s;
}

/** The CSV text of a table {columns: [names with units], rows: [[...]]}. */
export function csvText({ columns, rows }) {
  return [columns, ...rows].map((r) => r.map(field).join(',')).join('\r\n').concat('\r\n');
}

/**
 * The long (tidy) table of named series: one row per point, columns "series", the x axis label
 * and the y axis label (both with their units); points without a y value are left out.
 */
export function seriesTable(xLabel, yLabel, series) {
  const rows = [];
  for (const s of series) {
    s.x.forEach((x, i) => {
      if (x != null && s.y[i] != null) rows.push([s.label, x, s.y[i]]);
    });
  }
  return { columns: ['series', xLabel, yLabel], rows };
}

const escape = (s) =>
  String(s)
    .replaceAll('&', '&amp;')
    .replaceAll('<', '&lt;')
    .replaceAll('>', '&gt;')
    .replaceAll('"', '&quot;');

/** The plotting area of `u` in CSS pixels: {left, top, width, height}. */
function plotBox(u) {
  const r = uPlot.pxRatio;
  const { left, top, width, height } = u.bbox;
  return { left: left / r, top: top / r, width: width / r, height: height / r };
}

const TITLE_FONT = `600 14px ${FONT_FAMILY}`;

/** The width of a figure: the chart's, or the title's when that is wider (it is not cut). */
function figureWidth(u, title) {
  const ctx = document.createElement('canvas').getContext('2d');
  ctx.font = TITLE_FONT;
  return Math.max(u.width, Math.ceil(ctx.measureText(title).width) + 24);
}

/** A legend item's swatch: a line of its colour, or a colour ramp ({ramp: [colours]}). */
const swatchWidth = (item) => (item.ramp ? 64 : 20);

/** Legend entries laid out in rows across `width`: [{item, x, row}] and the number of rows. */
function legendLayout(legend, width) {
  const placed = [];
  let x = 8;
  let row = 0;
  for (const item of legend) {
    const w = swatchWidth(item) + 6 + 6.6 * String(item.label).length + 14;
    if (x + w > width && x > 8) {
      x = 8;
      row++;
    }
    placed.push({ item, x, row });
    x += w;
  }
  return { placed, rows: legend.length ? row + 1 : 0 };
}

/** The ticks uPlot drew on axis `k` of `u`: [{value, text}] inside the scale's range. */
function ticksOf(u, k) {
  const axis = u.axes[k];
  const scale = u.scales[axis.scale];
  const splits = axis._splits ?? [];
  const values = axis._values ?? [];
  const lo = Math.min(scale.min, scale.max);
  const hi = Math.max(scale.min, scale.max);
  const eps = 1e-9 * (hi - lo || 1);
  return splits
    .map((value, i) => ({ value, text: values[i] == null ? '' : String(values[i]) }))
    .filter((t) => t.value != null && t.value >= lo - eps && t.value <= hi + eps);
}

const STAR = Array.from({ length: 10 }, (_, k) => {
  const a = -Math.PI / 2 + (k * Math.PI) / 5;
  const r = k % 2 ? 0.45 : 1;
  return [r * Math.cos(a), r * Math.sin(a)];
});
const DIAMOND = [
  [0, -1],
  [0.75, 0],
  [0, 1],
  [-0.75, 0],
];

/** SVG elements of one layer; `px`, `py` map data to SVG coordinates. */
function layerSvg(layer, px, py) {
  const f = (v) => v.toFixed(2);
  switch (layer.type) {
    case LAYER.line: {
      const parts = [];
      let open = false;
      let last = null;
      layer.x.forEach((x, i) => {
        const y = layer.y[i];
        if (x == null || y == null || !Number.isFinite(y)) {
          if (!layer.spanGaps) open = false;
          return;
        }
        const X = px(x);
        const Y = py(y);
        if (!open) parts.push(`M${f(X)} ${f(Y)}`);
        else if (layer.step) parts.push(`H${f(X)}V${f(Y)}`);
        else parts.push(`L${f(X)} ${f(Y)}`);
        open = true;
        last = [X, Y];
      });
      if (!last) return '';
      const dash = layer.dash?.length ? ` stroke-dasharray="${layer.dash.join(' ')}"` : '';
      return (
        `<path d="${parts.join('')}" fill="none" stroke="${layer.color}" ` +
        `stroke-width="${layer.width ?? 1.5}" stroke-linejoin="round"${dash}/>`
      );
    }
    case LAYER.points:
      return (
        `<g fill="${layer.color}" fill-opacity="${layer.opacity ?? 0.8}">` +
        layer.x
          .map((x, i) =>
            x == null || layer.y[i] == null || !Number.isFinite(layer.y[i])
              ? ''
              : `<circle cx="${f(px(x))}" cy="${f(py(layer.y[i]))}" r="${layer.r ?? 3}"/>`,
          )
          .join('') +
        '</g>'
      );
    case LAYER.crosses: {
      const r = layer.r ?? 3.5;
      const d = layer.x
        .map((x, i) => {
          const X = px(x);
          const Y = py(layer.y[i]) + (layer.dy ?? 0);
          return `M${f(X - r)} ${f(Y - r)}L${f(X + r)} ${f(Y + r)}M${f(X + r)} ${f(Y - r)}L${f(X - r)} ${f(Y + r)}`;
        })
        .join('');
      return `<path d="${d}" stroke="${layer.color}" stroke-width="1.6" fill="none"/>`;
    }
    case LAYER.cells:
      return layer.cells
        .map((c) => {
          const x0 = Math.min(px(c.x0), px(c.x1));
          const y0 = Math.min(py(c.y0), py(c.y1));
          const w = Math.abs(px(c.x1) - px(c.x0));
          const hh = Math.abs(py(c.y1) - py(c.y0));
          return `<rect x="${f(x0)}" y="${f(y0)}" width="${f(w)}" height="${f(hh)}" fill="${c.fill}" stroke="${c.fill}" stroke-width="0.5"/>`;
        })
        .join('');
    case LAYER.marker: {
      const shape = layer.shape === 'star' ? STAR : DIAMOND;
      const X = px(layer.x);
      const Y = py(layer.y);
      const pts = shape.map(([a, b]) => `${f(X + 7 * a)},${f(Y + 7 * b)}`).join(' ');
      return `<polygon points="${pts}" fill="${layer.color}" stroke="#ffffff" stroke-width="1.5"/>`;
    }
    case LAYER.text:
      return (
        `<text x="${f(px(layer.x))}" y="${f(py(layer.y) + 4)}" text-anchor="middle" ` +
        `font-weight="600" font-size="11" fill="${TEXT}" stroke="#ffffff" stroke-width="3" ` +
        `paint-order="stroke">${escape(layer.text)}</text>`
      );
    default:
      return '';
  }
}

/**
 * The SVG document of chart `u` (a uPlot instance) drawing `figure` ({layers, legend}) under
 * `title`: the chart's plotting area, grid and ticks, its axis labels, the title and the legend.
 */
export function svgText(u, title, figure) {
  const width = figureWidth(u, title);
  const box = plotBox(u);
  const { placed, rows } = legendLayout(figure.legend ?? [], width);
  const top = TITLE_HEIGHT;
  const height = top + u.height + rows * LEGEND_ROW + (rows ? 6 : 0);
  const left = box.left;
  const plotTop = top + box.top;
  const px = (v) => u.valToPos(v, u.axes[0].scale) + left;
  const py = (v) => u.valToPos(v, u.axes[1].scale) + plotTop;
  const bottom = plotTop + box.height;
  const out = [
    `<svg xmlns="http://www.w3.org/2000/svg" width="${width}" height="${height}" ` +
      `viewBox="0 0 ${width} ${height}" font-family='${FONT_FAMILY}' font-size="12">`,
    `<title>${escape(title)}</title>`,
    `<rect width="${width}" height="${height}" fill="#ffffff"/>`,
    `<text x="${width / 2}" y="18" text-anchor="middle" font-weight="600" font-size="14" ` +
      `fill="${TEXT}">${escape(title)}</text>`,
    `<defs><clipPath id="plot"><rect x="${left}" y="${plotTop}" width="${box.width}" ` +
      `height="${box.height}"/></clipPath></defs>`,
  ];
  const xTicks = ticksOf(u, 0);
  const yTicks = ticksOf(u, 1);
  out.push(`<g stroke="${GRID_STROKE}" stroke-width="1">`);
  for (const t of xTicks) out.push(`<line x1="${px(t.value)}" x2="${px(t.value)}" y1="${plotTop}" y2="${bottom}"/>`);
  for (const t of yTicks) out.push(`<line x1="${left}" x2="${left + box.width}" y1="${py(t.value)}" y2="${py(t.value)}"/>`);
  out.push('</g>');
  out.push(`<g clip-path="url(#plot)">`);
  for (const layer of figure.layers) out.push(layerSvg(layer, px, py));
  out.push('</g>');
  out.push(
    `<rect x="${left}" y="${plotTop}" width="${box.width}" height="${box.height}" fill="none" ` +
      `stroke="${AXIS_STROKE}" stroke-width="1"/>`,
  );
  out.push(`<g fill="${AXIS_STROKE}">`);
  for (const t of xTicks)
    out.push(`<text x="${px(t.value)}" y="${bottom + 16}" text-anchor="middle">${escape(t.text)}</text>`);
  for (const t of yTicks)
    out.push(
      `<text x="${left - 6}" y="${py(t.value) + 4}" text-anchor="end">${escape(t.text)}</text>`,
    );
  out.push('</g>');
  out.push(
    `<text class="x-label" x="${left + box.width / 2}" y="${top + u.height - 4}" ` +
      `text-anchor="middle" font-weight="600" fill="${TEXT}">${escape(u.axes[0].label ?? '')}</text>`,
    `<text class="y-label" transform="translate(13 ${plotTop + box.height / 2}) rotate(-90)" ` +
      `text-anchor="middle" font-weight="600" fill="${TEXT}">${escape(u.axes[1].label ?? '')}</text>`,
  );
  const legendTop = top + u.height + 4;
  placed.forEach(({ item, x, row }, k) => {
    const y = legendTop + row * LEGEND_ROW + 9;
    const w = swatchWidth(item);
    if (item.ramp) {
      const stops = item.ramp
        .map((c, i) => `<stop offset="${i / (item.ramp.length - 1)}" stop-color="${c}"/>`)
        .join('');
      out.push(
        `<defs><linearGradient id="ramp${k}">${stops}</linearGradient></defs>`,
        `<rect x="${x}" y="${y - 5}" width="${w}" height="10" fill="url(#ramp${k})"/>`,
      );
    } else {
      const dash = item.dash?.length ? ` stroke-dasharray="${item.dash.join(' ')}"` : '';
      out.push(
        `<line x1="${x}" x2="${x + w}" y1="${y}" y2="${y}" stroke="${item.color}" ` +
          `stroke-width="3"${dash}/>`,
      );
    }
    out.push(`<text x="${x + w + 6}" y="${y + 4}" fill="${TEXT}">${escape(item.label)}</text>`);
  });
  out.push('</svg>');
  return out.join('\n');
}

/** A PNG of chart `u`: its canvas with `title` above and the legend of `figure` below. */
export function pngBlob(u, title, figure) {
  const r = uPlot.pxRatio;
  const width = figureWidth(u, title);
  const { placed, rows } = legendLayout(figure.legend ?? [], width);
  const height = TITLE_HEIGHT + u.height + rows * LEGEND_ROW + (rows ? 6 : 0);
  const canvas = document.createElement('canvas');
  canvas.width = Math.round(width * r);
  canvas.height = Math.round(height * r);
  const ctx = canvas.getContext('2d');
  ctx.scale(r, r);
  ctx.fillStyle = '#ffffff';
  ctx.fillRect(0, 0, width, height);
  ctx.drawImage(u.ctx.canvas, 0, TITLE_HEIGHT, u.width, u.height);
  ctx.fillStyle = TEXT;
  ctx.textAlign = 'center';
  ctx.font = TITLE_FONT;
  ctx.fillText(title, width / 2, 18);
  ctx.textAlign = 'left';
  ctx.font = `12px ${FONT_FAMILY}`;
  const legendTop = TITLE_HEIGHT + u.height + 4;
  for (const { item, x, row } of placed) {
    const y = legendTop + row * LEGEND_ROW + 9;
    const w = swatchWidth(item);
    if (item.ramp) {
      const ramp = ctx.createLinearGradient(x, 0, x + w, 0);
      item.ramp.forEach((c, i) => ramp.addColorStop(i / (item.ramp.length - 1), c));
      ctx.fillStyle = ramp;
      ctx.fillRect(x, y - 5, w, 10);
      ctx.fillStyle = TEXT;
    } else {
      ctx.strokeStyle = item.color;
      ctx.lineWidth = 3;
      ctx.setLineDash(item.dash ?? []);
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(x + w, y);
      ctx.stroke();
      ctx.setLineDash([]);
    }
    ctx.fillText(item.label, x + w + 6, y + 4);
  }
  return new Promise((resolve) => {
    canvas.toBlob(resolve, 'image/png');
  });
}

/** Saves `blob` as `filename` through a link the browser follows (no blob: an error). */
function download(blob, filename) {
  if (!blob) throw new Error(`the browser made no ${filename} (an empty canvas?)`);
  const url = URL.createObjectURL(blob);
  const a = h('a', { href: url, download: filename, hidden: true });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

/** A file name of letters, digits, '_', '.' and '-': "Fig. 2 — e_x" -> "fig-2-e_x". */
export const slug = (text) =>
  String(text)
    .toLowerCase()
    .replace(/[^\p{L}\p{N}_.]+/gu, '-')
    .replace(/^[-.]+|[-.]+$/g, '')
    .replace(/\.(?=-)/g, '')
    .slice(0, 100) || 'figure';

/**
 * The PNG, SVG and CSV buttons of a chart. `source()` -> {chart, title, name}: `chart` has `u`
 * (its uPlot instance) and `figure()` -> {layers, legend, table}; `name` the file name without
 * its extension (the title when missing), made safe by `slug`.
 */
export function exportBar(source) {
  const status = h('span', { class: 'figure-export-status', role: 'status' });
  const save = (kind) => async () => {
    const { chart, title, name } = source();
    status.textContent = '';
    try {
      // A chart not drawn yet has nothing to export: say so rather than do nothing.
      if (!chart?.u) throw new Error('the chart has not been drawn yet; try again once it shows');
      const figure = chart.figure();
      const base = slug(name ?? title);
      if (kind === 'png') download(await pngBlob(chart.u, title, figure), `${base}.png`);
      else if (kind === 'svg')
        download(
          new Blob([svgText(chart.u, title, figure)], { type: 'image/svg+xml' }),
          `${base}.svg`,
        );
      else download(new Blob([csvText(figure.table)], { type: 'text/csv' }), `${base}.csv`);
    } catch (err) {
      status.textContent = `No ${kind.toUpperCase()}: ${err.message}`;
      status.classList.add('bad');
      console.error(`export of "${title}" as ${kind}:`, err);
    }
  };
  return h(
    'div',
    { class: 'figure-export', role: 'group', 'aria-label': 'download this chart' },
    status,
    ['png', 'svg', 'csv'].map((kind) =>
      h(
        'button',
        {
          type: 'button',
          class: 'link',
          'data-export': kind,
          title:
            kind === 'csv'
              ? 'Download the data this chart draws (CSV, columns with units)'
              : `Download this chart as ${kind.toUpperCase()}, with its title, labels and legend`,
          onclick: save(kind),
        },
        kind.toUpperCase(),
      ),
    ),
  );
}

/**
 * The figure of named series on chart `u`: `series` [{label, color, dash, width, x, y, step,
 * points}] (points: dots of radius `points` instead of a line), its legend and its long table.
 */
export function seriesFigure(u, series) {
  return {
    layers: series.map((s) =>
      s.points
        ? { type: LAYER.points, x: s.x, y: s.y, color: s.color, r: s.points, opacity: 0.6 }
        : {
            type: LAYER.line,
            x: s.x,
            y: s.y,
            color: s.color,
            dash: s.dash,
            width: s.width,
            step: s.step,
            spanGaps: true,
          },
    ),
    legend: series.map((s) => ({ label: s.label, color: s.color, dash: s.dash })),
    table: seriesTable(u.axes[0].label, u.axes[1].label, series),
  };
}
