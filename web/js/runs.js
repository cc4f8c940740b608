// What every page says about a run: its display name, status badge, progress and colour.
import { h } from './dom.js';

export const CONTROLLERS = {
  single_stage: 'single-stage (proposed)',
  double_stage: 'double-stage (Fierro-Lewis)',
};

export const STATUSES = ['queued', 'running', 'succeeded', 'failed', 'cancelled', 'interrupted'];

/** One fixed colour per run of a page, by its position (blue, red, then a readable palette). */
const PALETTE = [
  '#1f6fd1',
  '#d62f2f',
  '#8e44ad',
  '#e08a00',
  '#0f9fb0',
  '#8c5a3c',
  '#d6458f',
  '#5f6b7a',
];
export const DESIRED_COLOR = '#2a9d3a';
export const runColor = (index) => PALETTE[index % PALETTE.length];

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

/** A coloured swatch followed by the run's title, linking to its run view. */
export function runChip(run, color) {
  return h(
    'a',
    { class: 'run-chip', href: `/runs/${run.id}` },
    h('span', { class: 'swatch', style: `background:${color}` }),
    runTitle(run),
  );
}

/** Why a run ended early and how far it got ("diverged at t = 0.0920 s"), or null. */
export function failureText(run) {
  if (!run.error) return null;
  const { reason, t_reached: t } = run.error;
  return `${reason || run.status}${Number.isFinite(t) ? ` at t = ${t.toFixed(4)} s` : ''}`;
}
