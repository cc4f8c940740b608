// "Your own plant" on the New run page: the plant's description (SPEC 9.1) as JSON in an
// editor, checked by the server (POST /api/plants/check) a moment after each edit. Each error is
// shown at its expression: the line of the text it names with a caret under the column the
// server reports, its JSON pointer and the message; pressing its place selects it in the text.
// A description that passes shows the server's load-time report (SPEC 9.3).
import { api } from './api.js';
import { h, replace } from './dom.js';
import { num } from './format.js';
import { errorPlace, locate } from './json-locate.js';
import { errorBox } from './ui.js';

/** How long the editor waits after the last keystroke before it asks for a check (ms). */
const CHECK_MS = 400;
/** The line of `text` holding `place` with a caret under its column. */
function excerpt(text, place) {
  const line = text.split('\n')[place.line - 1] ?? '';
  return `${line}\n${' '.repeat(place.column - 1)}^`;
}

/**
 * A check's sample point {point, q, q_dot} as a reader names it, each coordinate and velocity
 * of `description` by its name: "point 3: x = 0.1, th0 = 0; x_dot = -0.96, th0_dot = 0".
 */
function pointText(at, description) {
  const name = (i) => description?.coordinates?.[i]?.name ?? `q${i + 1}`;
  const named = (values, suffix) =>
    values.map((v, i) => `${name(i)}${suffix} = ${num(v)}`).join(', ');
  return `point ${at.point}: ${named(at.q, '')}; ${named(at.q_dot, '_dot')}`;
}

/**
 * The load-time report as facts and tables: scalars as a list, lists of objects as tables; a
 * check's sample point named after the coordinates of `description`.
 */
function reportView(report, description) {
  const scalar = (v) => v == null || typeof v !== 'object';
  const show = (v) => (typeof v === 'number' ? num(v) : String(v));
  const cell = (key, v) => {
    if (scalar(v)) return show(v ?? '—');
    if (key === 'at') return pointText(v, description);
    return JSON.stringify(v);
  };
  const facts = Object.entries(report).filter(([, v]) => scalar(v));
  const nested = Object.entries(report).filter(([, v]) => !scalar(v));
  return h(
    'div',
    { class: 'plant-report', 'data-plant-report': true },
    h(
      'dl',
      { class: 'facts' },
      facts.flatMap(([k, v]) => [h('dt', {}, k.replaceAll('_', ' ')), h('dd', {}, show(v))]),
    ),
    nested.map(([k, v]) => {
      const rows = Array.isArray(v) ? v : [v];
      const keys = [...new Set(rows.flatMap((r) => (scalar(r) ? [] : Object.keys(r))))];
      return h(
        'table',
        { class: 'plant-report-table', 'data-report': k },
        h('caption', {}, k.replaceAll('_', ' ')),
        keys.length > 0 && h('thead', {}, h('tr', {}, keys.map((c) => h('th', {}, c)))),
        h(
          'tbody',
          {},
          rows.map((r) =>
            h(
              'tr',
              {},
              scalar(r)
                ? h('td', {}, show(r))
                : keys.map((c) => h('td', { 'data-key': c }, cell(c, r[c]))),
            ),
          ),
        ),
      );
    }),
  );
}

export class PlantEditor {
  /**
   * `onChange(description)` follows every edit whose text is a JSON object; `signal` aborts
   * the checks when the page is left.
   */
  constructor({ onChange, signal }) {
    this.onChange = onChange;
    this.signal = signal;
    this.seq = 0;
    this.timer = null;
    this.text = h('textarea', {
      class: 'plant-json',
      spellcheck: 'false',
      rows: 22,
      'aria-label': 'plant description JSON',
      'data-plant-editor': true,
    });
    this.status = h('p', { class: 'plant-status', role: 'status', 'data-plant-status': true });
    this.errors = h('ol', { class: 'plant-errors', 'data-plant-errors': true });
    this.report = h('div');
    this.el = h(
      'section',
      { class: 'card plant-editor', 'data-plant-own': true },
      h('h2', {}, 'Your own plant: its description'),
      h(
        'p',
        { class: 'muted' },
        'Coordinates, velocities and inputs with units, parameters, T (or the inertia), V, F, ' +
          'B, A and S as expressions (SPEC 9.1). It is checked as you type: errors appear at ' +
          'their expression, a description that passes shows its load-time report.',
      ),
      this.text,
      this.status,
      this.errors,
      this.report,
    );
    this.text.addEventListener('input', () => this.edited());
  }

  /** Loads `description` (an object) into the editor and checks it soon. */
  set(description) {
    this.text.value = JSON.stringify(description, null, 2);
    this.status.textContent = 'Checking…';
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.check(), CHECK_MS);
  }

  edited() {
    clearTimeout(this.timer);
    let doc;
    try {
      doc = JSON.parse(this.text.value);
    } catch (err) {
      this.seq++;
      this.show(`Not valid JSON: ${err.message}`, [], true);
      return;
    }
    if (doc === null || typeof doc !== 'object' || Array.isArray(doc)) {
      this.seq++;
      this.show('A plant description is a JSON object ({"name": …, …}).', [], true);
      return;
    }
    this.onChange(doc);
    this.status.textContent = 'Checking…';
    this.timer = setTimeout(() => this.check(), CHECK_MS);
  }

  /** Asks the server to check the text; shows its report or its errors (the latest ask wins). */
  async check() {
    clearTimeout(this.timer);
    const seq = ++this.seq;
    const text = this.text.value;
    try {
      const report = await api.checkPlant(JSON.parse(text), { signal: this.signal });
      if (seq !== this.seq) return;
      this.show('The description passes every check.', []);
      replace(this.report, reportView(report, JSON.parse(text)));
    } catch (err) {
      if (err.name === 'AbortError' || seq !== this.seq) return;
      const errors = err.problem?.errors ?? [];
      if (err.status === 422 && errors.length) {
        this.show(`${errors.length === 1 ? 'One problem' : `${errors.length} problems`}:`, errors);
      } else {
        this.show('', []);
        replace(this.report, errorBox(err));
      }
    }
  }

  /** Shows `message` (`bad`: as a problem) and `errors` ([{pointer, message, column?}]). */
  show(message, errors, bad = errors.length > 0) {
    const text = this.text.value;
    const places = errors.length ? locate(text) : null;
    this.status.textContent = message;
    this.status.classList.toggle('bad', bad);
    this.report.replaceChildren();
    if (errors.length) this.text.setAttribute('aria-invalid', 'true');
    else this.text.removeAttribute('aria-invalid');
    replace(
      this.errors,
      errors.map((error) => {
        const place = errorPlace(text, places, error);
        return h(
          'li',
          { class: 'plant-error', 'data-pointer': place.pointer, 'data-line': place.line },
          h(
            'button',
            {
              type: 'button',
              class: 'link',
              onclick: () => {
                this.text.focus();
                this.text.setSelectionRange(place.offset, place.end);
              },
            },
            `line ${place.line}, column ${place.column}`,
          ),
          ' ',
          h('code', {}, place.pointer || '/'),
          ': ',
          error.message,
          h('pre', { class: 'plant-error-excerpt' }, excerpt(text, place)),
        );
      }),
    );
  }
}
