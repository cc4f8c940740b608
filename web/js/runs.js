// What every page says about a run: its display name, status badge, progress, the part of its
// horizon it covers, and its chip (its style from colors.js and its title).
import { swatch } from './colors.js';
import { h } from './dom.js';
import { seconds } from './format.js';

export const CONTROLLERS = {
  single_stage: 'single-stage (proposed)',
  double_stage: 'double-stage (Fierro-Lewis)',
};

/** The most runs /api/compare takes, and so a comparison holds. */
export const MAX_COMPARE = 20;

export const STATUSES = ['queued', 'running', 'succeeded', 'failed', 'cancelled', 'interrupted'];

export const isActive = (run) => run.status === 'queued' || run.status === 'running';
export const hasSeries = (run) => (run.series?.rows ?? 0) > 0;

export function controllerName(run) {
  return run.label || CONTROLLERS[run.controller] || run.controller;
}

/** "#7 paper-cdc2022 · proposed single-stage": used in legends and table headers. */
export function runTitle(run) {
  return `#${run.id} ${run.name} · ${controllerName(run)}`;
}

export function statusBadge(run) {
  return h('span', { class: `badge status-${run.status}`, 'data-status': run.status }, run.status);
}

/** The status badge, with a progress bar while the run is queued or running. */
export function statusCell(run) {
  if (!isActive(run)) return statusBadge(run);
  const pct = Math.round(100 * (run.progress ?? 0));
  return h(
    'span',
    { class: 'status-live' },
    statusBadge(run),
    h('progress', { max: 100, value: pct, 'aria-label': `progress ${pct}%` }),
    h('span', { class: 'pct' }, `${pct}%`),
  );
}

/** A sample of the run's line style followed by its title, linking to its run view. */
export function runChip(run, style) {
  return h('a', { class: 'run-chip', href: `/runs/${run.id}` }, swatch(style), runTitle(run));
}

/** "/new?from=7&compare=7": a new run from this one's scenario, then both side by side. */
export function editLink(run, compareWith = [run.id]) {
  return h(
    'a',
    {
      class: 'button',
      'data-action': 'edit',
      href: `/new?from=${run.id}&compare=${compareWith.join(',')}`,
      title: `Open New run with the scenario of #${run.id}`,
    },
    'Edit as new run',
  );
}

/** Why a run ended early and how far it got ("diverged at t = 0.0920 s"), or null. */
export function failureText(run) {
  if (!run.error) return null;
  const { reason, t_reached: t } = run.error;
  return `${reason || run.status}${Number.isFinite(t) ? ` at t = ${t.toFixed(4)} s` : ''}`;
}

/** The simulated horizon T of the run's scenario (s). */
export const horizon = (run) => run.horizon ?? run.scenario?.simulation?.duration ?? null;

/**
 * Whether the run ended before its horizon (failed, cancelled, interrupted): its metrics then
 * cover [0, t_reached] only.
 */
export const isPartial = (run) => !isActive(run) && run.status !== 'succeeded';

/** The simulated time the run's samples and metrics cover, up to (s); null when unknown. */
export function reached(run) {
  if (run.status === 'succeeded') return horizon(run);
  return Number.isFinite(run.error?.t_reached) ? run.error.t_reached : null;
}

/**
 * The simulated time a run covers, for tables: "0–4 s" for a finished run, "0–0.092 s of 4 s"
 * for one that ended early, "4 s" before it has run.
 */
export function coverageText(run) {
  const T = horizon(run);
  if (!isPartial(run)) return isActive(run) ? seconds(T) : `0–${seconds(T)}`;
  const t = reached(run);
  return `0–${t == null ? '?' : seconds(t)} of ${seconds(T)}`;
}
