// What the study pages say about metrics, parameters and controllers: names with units, the
// controller colours (the run views' palette, so controller i of a study has the colour of the
// i-th run of its re-simulated compare view) and intervals.
import { num } from './format.js';
import { runStyle } from './colors.js';

/** Controller i's colour on every chart and table of a study. */
export const controllerColor = (index) => runStyle(index).color;

const SIGNALS = {
  e_q: { symbol: 'e_q', what: 'position error', unit: 'm, rad', l2: 'm s^½, rad s^½' },
  e_u: { symbol: 'e_u', what: 'velocity error', unit: 'm/s, rad/s', l2: 'm s^-½, rad s^-½' },
  tau: { symbol: 'τ', what: 'input', unit: 'N m', l2: 'N m s^½' },
};
const KINDS = {
  table_norm: { label: (s) => `‖${s}‖`, what: 'Table I norm', unit: (s) => s.unit },
  l2: { label: (s) => `‖${s}‖₂`, what: 'L2 norm', unit: (s) => s.l2 },
  rms: { label: (s) => `rms ${s}`, what: 'RMS', unit: (s) => s.unit },
  max: { label: (s) => `max |${s}|`, what: 'max', unit: (s) => s.unit },
  final: { label: (s) => `|${s}(T)|`, what: 'final value', unit: (s) => s.unit },
  settling_time: { label: (s) => `t_s(${s})`, what: 'settling time', unit: () => 's' },
  ultimate_bound: { label: (s) => `ub(${s})`, what: 'ultimate bound', unit: (s) => s.unit },
};

/** Every metric of a sample row, in the engine's order (signal by signal, then the effort). */
export const ALL_METRICS = [
  ...Object.keys(SIGNALS).flatMap((signal) => Object.keys(KINDS).map((k) => `${signal}.${k}`)),
  'effort',
];

/** The Table I norms, the metrics every study view shows first. */
export const TABLE1_METRICS = ['e_q.table_norm', 'e_u.table_norm', 'tau.table_norm'];

/**
 * {label, what, unit} of a metric name of the engine's list ("e_q.table_norm", "effort"); an
 * unknown name is shown as it is.
 */
export function metricInfo(name) {
  if (name === 'effort') return { label: '∫|τ|² dt', what: 'control effort', unit: 'N² m² s' };
  const [signal, kind] = name.split('.');
  const s = SIGNALS[signal];
  const k = KINDS[kind];
  if (!s || !k) return { label: name, what: name, unit: '' };
  return { label: k.label(s.symbol), what: `${s.what}, ${k.what}`, unit: k.unit(s) };
}

/** "‖e_q‖ (m, rad)": an axis title. */
export function metricAxis(name) {
  const m = metricInfo(name);
  return m.unit ? `${m.label} (${m.unit})` : m.label;
}

/** A unit as the server writes it ("kg m^2", "m s^1/2") for reading: "kg m²", "m s^½". */
export const prettyUnit = (unit) =>
  (unit ?? '').replaceAll('^2', '²').replaceAll('^-1/2', '^-½').replaceAll('^1/2', '^½');

/**
 * A described plant's parameter pointer: {nominal, name} of /plant/parameters/NAME or
 * /nominal/parameters/NAME, else null.
 */
function plantParameter(pointer) {
  const m = /^\/(plant|nominal)\/parameters\/([^/]+)$/.exec(pointer);
  const name = m?.[2].replaceAll('~1', '/').replaceAll('~0', '~');
  return m && { nominal: m[1] === 'nominal', name };
}

/**
 * A parameter's axis title from its pointer, unit and doc: "/nominal/R (m)"; a described plant's
 * parameter by its name, "m1 (kg), trailer mass", "nominal R (m), wheel radius".
 */
export function parameterAxis(p) {
  const unit = p.unit && p.unit !== '1' ? ` (${prettyUnit(p.unit)})` : '';
  const named = plantParameter(p.pointer);
  if (!named) return `${p.pointer}${unit}`;
  return `${named.nominal ? 'nominal ' : ''}${named.name}${unit}${p.doc ? `, ${p.doc}` : ''}`;
}

/**
 * `parameters` ([{pointer, unit}], a study's) with the doc and unit of each described plant's
 * parameter from `description` (the plant's description, or null): what parameterAxis shows.
 */
export function withPlantFacts(parameters, description) {
  const facts = new Map((description?.parameters ?? []).map((q) => [q.name, q]));
  return parameters.map((p) => {
    const fact = facts.get(plantParameter(p.pointer)?.name);
    return fact ? { ...p, unit: p.unit || fact.unit, doc: p.doc ?? fact.doc } : p;
  });
}

/**
 * A parameter's numbers (the grid's axes): {name, label}; for a ratio (relative_to) the
 * numbers are the ratios: "/nominal/R ÷ /plant/R".
 */
export function numberAxis(p) {
  if (!p.relative_to) return { name: p.pointer, label: parameterAxis(p) };
  const name =
    p.relative_to === p.pointer
      ? `${p.pointer} ÷ its base value`
      : `${p.pointer} ÷ ${p.relative_to}`;
  return { name, label: name };
}

/**
 * Decimals that write the interval [lo, hi] around `value` to two significant digits of its
 * width (of the value itself for a zero width), 0 to 6.
 */
function intervalDecimals(value, lo, hi) {
  const width = Math.abs(hi - lo) || Math.abs(value);
  if (!(width > 0)) return 1;
  return Math.min(6, Math.max(0, 1 - Math.floor(Math.log10(width))));
}

/**
 * "0.31 [0.22, 0.41]": a value with its 95 % interval, all three with one precision (that of
 * the interval's width, at least `minDecimals`), `scale`d and followed by `suffix`; exponent
 * form beyond 1e6, or for a width under 1e-5.
 */
export function withInterval(value, lo, hi, { scale = 1, suffix = '', minDecimals = 0 } = {}) {
  if (value == null) return '—';
  if (lo == null || hi == null) return `${num(scale * value)}${suffix}`;
  const [v, a, b] = [value, lo, hi].map((x) => scale * x);
  const d = Math.max(minDecimals, intervalDecimals(v, a, b));
  const big = Math.max(Math.abs(a), Math.abs(b));
  const tiny = Math.abs(b - a) > 0 && Math.abs(b - a) < 1e-5;
  const f = big >= 1e6 || tiny ? (x) => x.toExponential(2) : (x) => x.toFixed(d);
  return `${f(v)}${suffix} [${f(a)}${suffix}, ${f(b)}${suffix}]`;
}

/** The options of withInterval for a proportion written as a percentage. */
export const PERCENT = { scale: 100, suffix: ' %', minDecimals: 1 };

/** A proportion as a percentage: "31.0 %". */
export function percent(p) {
  if (p == null) return '—';
  const v = 100 * p;
  // Small ones keep two significant digits (0.038 % is not 0 %).
  return `${v > 0 && v < 1 ? v.toPrecision(2) : v.toFixed(1)} %`;
}

/** A controller's display label: its label, or its type. */
export const controllerLabel = (c) => c.label || c.type || `controller ${c.index}`;

/** A number of a document, without the zeros of num's exponent form: "1e+7", not "1.000e+7". */
const short = (x) => num(x).replace(/\.?0+e/, 'e');
const list = (xs) =>
  xs.length > 6
    ? `${xs.slice(0, 5).map(short).join(', ')}, … (${xs.length})`
    : xs.map(short).join(', ');

/** How a parameter of a study document takes its values, in words. */
export function describeParameter(p) {
  const d = p.distribution;
  let text;
  if (p.values) text = `values ${list(p.values)}`;
  else if (p.linspace)
    text = `linspace ${short(p.linspace[0])} → ${short(p.linspace[1])}, ${p.linspace[2]} points`;
  else if (p.geomspace || p.logspace) {
    const [a, b, n] = p.geomspace ?? p.logspace;
    text = `${p.geomspace ? 'geomspace' : 'logspace'} ${short(a)} → ${short(b)}, ${n} points`;
  }
  else if (d?.type === 'normal')
    text = `normal(mean ${short(d.mean)}, sd ${short(d.sd)}) on [${short(d.min)}, ${short(d.max)}]`;
  else if (d?.type === 'lognormal')
    text = `lognormal(μ ${short(d.mu)}, σ ${short(d.sigma)}) on [${short(d.min)}, ${short(d.max)}]`;
  else if (d) text = `${d.type} on [${short(d.min)}, ${short(d.max)}]`;
  else text = '—';
  return p.relative_to ? `${text}, times ${p.relative_to}` : text;
}

/**
 * Whether a parameter of a study document is best read on a log axis: a geometric grid
 * (geomspace, or logspace, which the engine spaces geometrically from a to b) or a log-uniform
 * or lognormal distribution.
 */
export function logScaled(p) {
  return Boolean(
    p?.geomspace || p?.logspace || ['loguniform', 'lognormal'].includes(p?.distribution?.type),
  );
}

/** The metric sets a reader can choose to show in tables and charts. */
export function metricSets(names) {
  const of = (signal) => names.filter((n) => n.startsWith(`${signal}.`));
  return [
    {
      key: 'table1',
      label: 'Table I norms',
      metrics: TABLE1_METRICS.filter((n) => names.includes(n)),
    },
    { key: 'e_q', label: 'position error e_q: every metric', metrics: of('e_q') },
    { key: 'e_u', label: 'velocity error e_u: every metric', metrics: of('e_u') },
    { key: 'tau', label: 'input τ: every metric', metrics: of('tau') },
    { key: 'effort', label: 'control effort', metrics: names.filter((n) => n === 'effort') },
  ].filter((s) => s.metrics.length);
}
