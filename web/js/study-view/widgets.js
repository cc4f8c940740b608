// What the panels of the study view share: labelled selects and checkboxes, the card of a
// panel with its title and controls, lists of facts, the key of the controllers' colours, and
// the study's statistics, metrics and parameters as the panels read them.
import { h } from '../dom.js';
import {
  TABLE1_METRICS,
  controllerColor,
  controllerLabel,
  metricInfo,
  metricSets,
  prettyUnit,
} from '../study-metrics.js';

/** Charts that fetch (scatter plots, samples) refresh at most this often while a study runs. */
export const REFETCH_MS = 3000;
export const ECDF_HEIGHT = 230;

export function select(label, options, value, onchange) {
  return h(
    'label',
    { class: 'inline-select' },
    label,
    ' ',
    h(
      'select',
      { onchange: (e) => onchange(e.target.value) },
      options.map(([v, text]) => h('option', { value: v, selected: v === value }, text)),
    ),
  );
}

/** A labelled checkbox; `onchange(checked)`. */
export function toggle(name, label, checked, onchange, cls = 'toggle') {
  return h(
    'label',
    { class: cls },
    h('input', {
      type: 'checkbox',
      name,
      checked,
      onchange: (e) => onchange(e.target.checked),
    }),
    ` ${label}`,
  );
}

/** A parameter's unit for reading, or '' for none (dimensionless: "1"). */
export const unitOf = (p) => (p?.unit && p.unit !== '1' ? prettyUnit(p.unit) : '');

export function card(title, ...children) {
  return h('section', { class: 'card' }, h('h2', {}, title), ...children);
}

/**
 * A section of the study view: a title with `controls` (nodes, or null) at its right, a note
 * under it (text or a node), then `body`.
 */
export function panel(attrs, title, controls, note, ...body) {
  return h(
    'section',
    { class: 'card', ...attrs },
    h(
      'div',
      { class: 'figure-head' },
      h('h2', {}, title),
      h('div', { class: 'controls' }, controls),
    ),
    typeof note === 'string' ? h('p', { class: 'figure-note' }, note) : note,
    ...body,
  );
}

export function facts(items) {
  return h(
    'dl',
    { class: 'facts' },
    items.filter(Boolean).flatMap(([k, v]) => [h('dt', {}, k), h('dd', {}, v)]),
  );
}

/** The controllers of the study with their colours: the key of every chart of the page. */
export function controllerKey(controllers) {
  return h(
    'ul',
    { class: 'controller-key', 'aria-label': 'controllers' },
    controllers.map((c) =>
      h(
        'li',
        { 'data-controller': c.index },
        h('span', { class: 'swatch', style: `background:${controllerColor(c.index)}` }),
        controllerLabel(c),
      ),
    ),
  );
}

/** A study's statistics (empty ones before its first samples). */
export const statisticsOf = (study) =>
  study.statistics ?? { metrics: [], controllers: [], paired: [] };
/** The metric names the study's statistics have (the Table I norms before any). */
export const metricNamesOf = (study) =>
  statisticsOf(study).metrics?.length ? statisticsOf(study).metrics : TABLE1_METRICS;
export const setsOf = (study) => metricSets(metricNamesOf(study));
/** The metrics of set `key` (the first set for an unknown key). */
export const setMetricsOf = (study, key) =>
  (setsOf(study).find((s) => s.key === key) ?? setsOf(study)[0])?.metrics ?? [];
/** [[name, "label — what"]...]: the options of a metric picker. */
export const metricOptionsOf = (study) =>
  metricNamesOf(study).map((m) => [m, `${metricInfo(m).label} — ${metricInfo(m).what}`]);
