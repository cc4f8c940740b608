// Number, time and status formatting shared by every page.

/** A number with about `digits` significant digits; exponent form for very large or small. */
export function num(x, digits = 4) {
  if (x == null || Number.isNaN(x)) return '—';
  if (!Number.isFinite(x)) return x > 0 ? '∞' : '−∞';
  if (x === 0) return '0';
  const a = Math.abs(x);
  if (a >= 1e6 || a < 1e-3) return x.toExponential(digits - 1);
  return String(Number(x.toPrecision(digits)));
}

/**
 * The fewest significant digits (at least `least`) with which num writes every one of `values`
 * apart from the others and within a twentieth of the smallest gap between them of its value.
 */
export function digitsApart(values, least = 4) {
  const sorted = [...values].filter(Number.isFinite).sort((a, b) => a - b);
  const gaps = sorted.slice(1).map((v, i) => v - sorted[i]).filter((g) => g > 0);
  if (!gaps.length) return least;
  const gap = Math.min(...gaps);
  const top = Math.max(0, ...sorted.map(Math.abs));
  for (let d = least; d < 15; d++) {
    const error = top > 0 ? 0.5 * 10 ** (Math.floor(Math.log10(top)) - d + 1) : 0;
    const labels = sorted.map((v) => num(v, d));
    if (new Set(labels).size === new Set(sorted).size && error <= gap / 20) return d;
  }
  return 15;
}

/** A number with a fixed count of decimals (Table I norms use 2, like the paper). */
export function fixed(x, decimals = 2) {
  return x == null || !Number.isFinite(x) ? '—' : x.toFixed(decimals);
}

/** A wall-clock duration in seconds: "850 ms", "12.3 s", "4 min 05 s". */
export function duration(s) {
  if (s == null || !Number.isFinite(s)) return '—';
  if (s < 1) return `${Math.round(s * 1000)} ms`;
  if (s < 60) return `${s.toFixed(1)} s`;
  const m = Math.floor(s / 60);
  return `${m} min ${String(Math.round(s - 60 * m)).padStart(2, '0')} s`;
}

/** A simulated time in seconds: "4 s", "0.0921 s". */
export function seconds(x) {
  return x == null || !Number.isFinite(x) ? '—' : `${num(x)} s`;
}

function parsed(iso) {
  const d = iso ? new Date(iso) : null;
  return d && !Number.isNaN(d.getTime()) ? d : null;
}

/** An ISO timestamp in the reader's locale, to the second: "15 Dec 2026, 13:48:43". */
export function dateTime(iso) {
  const d = parsed(iso);
  if (!d) return iso || '—';
  return d.toLocaleString(undefined, {
    year: 'numeric',
    month: 'short',
    day: 'numeric',
    hour: '2-digit',
    minute: '2-digit',
    second: '2-digit',
  });
}

/** The time of day of an ISO timestamp, to the second or, with `ms`, the millisecond. */
export function timeOfDay(iso, { ms = false } = {}) {
  const d = parsed(iso);
  if (!d) return iso || '—';
  return d.toLocaleTimeString(undefined, {
    hour: '2-digit',
    minute: '2-digit',
    second: '2-digit',
    fractionalSecondDigits: ms ? 3 : undefined,
  });
}

/** Seconds between two ISO timestamps (to now when `to` is missing). */
export function secondsBetween(from, to) {
  if (!from) return null;
  return ((to ? new Date(to) : new Date()) - new Date(from)) / 1000;
}
