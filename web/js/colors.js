// The one palette of the dashboard: a style (colour and dash pattern) per position of a run on
// a page, distinct for the 20 runs a comparison may hold and safe for colour-blind readers.
// Colours are Okabe and Ito's (yellow left out: too pale on white); after seven runs the same
// colours come back dashed, after fourteen dotted, so no two of 21 styles are alike.
const SVG = 'http://www.w3.org/2000/svg';
const COLORS = ['#0072b2', '#d55e00', '#009e73', '#cc79a7', '#e69f00', '#56b4e9', '#1a1a1a'];
const DASHES = [[], [10, 5], [2, 3]];

/** How many runs get distinct styles. */
export const STYLE_COUNT = COLORS.length * DASHES.length;

/** Grey for what several runs share (a desired path common to all of them). */
export const SHARED_COLOR = '#7b8494';

/** `color` mixed with white: `amount` 0 keeps it, 1 gives white. */
export function lighter(color, amount = 0.55) {
  const n = parseInt(color.slice(1), 16);
  const mix = (c) => Math.round(c + (255 - c) * amount);
  const rgb = [(n >> 16) & 255, (n >> 8) & 255, n & 255].map(mix);
  return `#${rgb.map((c) => c.toString(16).padStart(2, '0')).join('')}`;
}

/**
 * The style of the run at position `index` (0-based) of a page: {color, dash, light}, `dash` a
 * canvas dash array (empty: solid) and `light` the colour for what belongs to the run without
 * being it (its desired path).
 */
export function runStyle(index) {
  const color = COLORS[index % COLORS.length];
  const dash = DASHES[Math.floor(index / COLORS.length) % DASHES.length];
  return { color, dash, light: lighter(color) };
}

/**
 * A small sample of a line in `style` ({color, dash}), for legends and table headers; `width`
 * is the line width in pixels.
 */
export function swatch(style, { width = 2.5 } = {}) {
  const svg = document.createElementNS(SVG, 'svg');
  svg.setAttribute('class', 'swatch');
  svg.setAttribute('viewBox', '0 0 24 10');
  svg.setAttribute('aria-hidden', 'true');
  const line = document.createElementNS(SVG, 'line');
  for (const [k, v] of Object.entries({ x1: 1, y1: 5, x2: 23, y2: 5 })) line.setAttribute(k, v);
  line.setAttribute('stroke', style.color);
  line.setAttribute('stroke-width', String(width));
  if (style.dash?.length) line.setAttribute('stroke-dasharray', style.dash.join(' '));
  svg.append(line);
  svg.dataset.color = style.color;
  return svg;
}
