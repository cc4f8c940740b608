// The form of the New study page, a view of the study document that is submitted: name and
// description, the design (type, samples, seed) and the varied parameters, each picked from
// the base scenario's numeric fields (their units and offered ranges from /api/scenario-fields)
// with its values (linspace, logspace, a list, or a distribution). Every input carries the JSON
// pointer of what it sets in the document, so that the server's errors ({pointer, message})
// appear beside it.
import { h } from './dom.js';
import { num } from './format.js';
import { prettyUnit } from './study-metrics.js';

const DESIGNS = [
  ['grid', 'grid (every combination of the lists)'],
  ['monte_carlo', 'Monte Carlo (independent draws)'],
  ['latin_hypercube', 'Latin hypercube (one draw per stratum)'],
  ['sobol', 'Sobol (scrambled quasi-random points)'],
];
const MODES = [
  ['linspace', 'evenly spaced (linspace)', true],
  ['logspace', 'geometric (logspace)', true],
  ['values', 'a list of values', true],
  ['uniform', 'uniform distribution', false],
  ['loguniform', 'log-uniform distribution', false],
  ['normal', 'truncated normal', false],
  ['lognormal', 'truncated log-normal', false],
];
const isList = (mode) => MODES.find(([m]) => m === mode)?.[2] ?? true;
/** The range offered for a parameter given as a ratio (relative_to): +-30 %. */
const RATIO_RANGE = [0.7, 1.3];
const DEFAULT_COUNT = 5;
export const DEFAULT_SAMPLES = 100;

const NUMBER = /^[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$/i;

/** The number typed in `text`: undefined when empty, NaN when it is not a number. */
function parseNumber(text) {
  const t = text.trim();
  if (!t) return undefined;
  return NUMBER.test(t) ? Number(t) : NaN;
}

function modeOf(p) {
  if (p.values) return 'values';
  if (p.linspace) return 'linspace';
  if (p.logspace) return 'logspace';
  return p.distribution?.type ?? 'linspace';
}

/** [low, high] of a parameter's values, whatever their form. */
function rangeOf(p) {
  const d = p.distribution;
  if (p.linspace || p.logspace) return (p.linspace ?? p.logspace).slice(0, 2);
  if (p.values?.length) return [Math.min(...p.values), Math.max(...p.values)];
  if (d && d.min != null && d.max != null) return [d.min, d.max];
  return null;
}

const round = (x) => Number(x.toPrecision(6));

/** Sets the values of `p` to `mode` over [a, b] (count points for the lists). */
function setValues(p, mode, [a, b], count) {
  delete p.values;
  delete p.linspace;
  delete p.logspace;
  delete p.distribution;
  switch (mode) {
    case 'linspace':
    case 'logspace':
      p[mode] = [a, b, count];
      break;
    case 'values':
      p.values = count > 2 ? [a, round((a + b) / 2), b] : [a, b];
      break;
    case 'normal':
      p.distribution = {
        type: mode,
        mean: round((a + b) / 2),
        sd: round((b - a) / 4),
        min: a,
        max: b,
      };
      break;
    case 'lognormal':
      p.distribution = {
        type: mode,
        mu: round(Math.log(Math.sqrt(a * b))),
        sigma: round(Math.log(b / a) / 4),
        min: a,
        max: b,
      };
      break;
    default:
      p.distribution = { type: mode, min: a, max: b };
  }
}

/** The scenario field a parameter is a ratio of by default: the true plant's for a nominal one. */
function ratioSource(pointer, fields) {
  const plant = pointer.replace(/^\/nominal\//, '/plant/');
  return fields.some((f) => f.pointer === plant) ? plant : pointer;
}

/** Grid points times inner samples, or null when a part is unknown. */
function sampleCount(doc) {
  let grid = 1;
  for (const p of doc.parameters ?? []) {
    const spacing = p.linspace ?? p.logspace;
    if (spacing) grid *= Number(spacing[2]);
    else if (Array.isArray(p.values)) grid *= p.values.length;
  }
  const random = doc.design?.type && doc.design.type !== 'grid';
  const n = grid * (random ? Number(doc.design.samples) : 1);
  return Number.isFinite(n) ? n : null;
}

function label(text, unit) {
  return h(
    'span',
    { class: 'field-label' },
    text,
    unit && h('span', { class: 'unit' }, ` (${unit})`),
  );
}

function fieldRow(pointer, text, control, unit) {
  return h(
    'div',
    { class: 'field', 'data-field': pointer },
    label(text, unit),
    control,
    h('div', { class: 'field-error' }),
  );
}

/** The section a field belongs to, from its pointer: "plant", "controllers/0", ... */
const groupOf = (pointer) => {
  const [first, second] = pointer.split('/').slice(1);
  return first === 'controllers' ? `controllers/${second}` : first;
};

export class StudyForm {
  /** `onChange()` after every edit of the document. */
  constructor({ onChange }) {
    this.onChange = onChange;
    this.doc = { parameters: [] };
    this.fields = [];
    this.invalid = new Set();
    this.presets = [];
    this.el = h('div', { class: 'study-form' });
  }

  /** The names of the scenario presets a base may be. */
  setPresets(names) {
    this.presets = names;
    this.render();
  }

  /** The base: a scenario preset by name, or the scenario written in the JSON. */
  baseField() {
    const base = this.doc.base;
    const custom = !base?.preset;
    const select = h(
      'select',
      { 'data-pointer': '/base/preset', 'aria-label': 'base scenario' },
      this.presets.map((n) => h('option', { value: n, selected: n === base?.preset }, n)),
      custom && h('option', { value: '', selected: true }, 'the scenario in the JSON'),
    );
    select.addEventListener('change', () => {
      if (!select.value) return;
      this.doc.base = { preset: select.value };
      this.render();
      this.changed();
    });
    return h(
      'div',
      { class: 'field', 'data-field': '/base' },
      label('base scenario'),
      select,
      h('div', { class: 'field-error' }),
    );
  }

  /** Shows `doc` (the form edits it in place). */
  set(doc) {
    this.doc = doc;
    this.invalid.clear();
    this.render();
  }

  /** The numeric fields of the base (from /api/scenario-fields). */
  setFields(fields) {
    this.fields = fields;
    this.render();
  }

  /** Controllers of the base, from its fields (/controllers/i/...). */
  controllerCount() {
    return new Set(
      this.fields.map((f) => f.pointer.match(/^\/controllers\/(\d+)\//)?.[1]).filter(Boolean),
    ).size;
  }

  changed() {
    this.onChange();
  }

  /** A number input bound to `get`/`set` on the document, at `pointer`. */
  number(pointer, text, value, set, { unit, integer, placeholder } = {}) {
    const input = h('input', {
      type: 'text',
      inputmode: integer ? 'numeric' : 'decimal',
      'data-pointer': pointer,
      value: value ?? '',
      placeholder: placeholder ?? '',
      'aria-label': text,
      autocomplete: 'off',
    });
    input.addEventListener('input', () => {
      const v = parseNumber(input.value);
      const bad = Number.isNaN(v) || (integer && v != null && !Number.isInteger(v));
      const error = input.closest('.field, .cell')?.querySelector('.field-error');
      if (bad) {
        this.invalid.add(pointer);
        input.setAttribute('aria-invalid', 'true');
        if (error)
          error.replaceChildren(
            h('p', { 'data-error-for': pointer }, integer ? 'a whole number' : 'not a number'),
          );
      } else {
        this.invalid.delete(pointer);
        input.removeAttribute('aria-invalid');
        error?.replaceChildren();
        set(v);
      }
      this.changed();
    });
    return fieldRow(pointer, text, input, unit);
  }

  render() {
    const d = this.doc;
    d.design ??= { type: 'grid' };
    d.parameters ??= [];
    const random = d.design.type !== 'grid';
    const designType = h(
      'select',
      { 'data-pointer': '/design/type', 'aria-label': 'design' },
      DESIGNS.map(([v, t]) => h('option', { value: v, selected: v === d.design.type }, t)),
    );
    designType.addEventListener('change', () => this.setDesign(designType.value));
    const text = (pointer, key, what) => {
      const input = h('input', {
        type: 'text',
        'data-pointer': pointer,
        value: d[key] ?? '',
        'aria-label': what,
      });
      input.addEventListener('input', () => {
        d[key] = input.value;
        this.changed();
      });
      return fieldRow(pointer, what, input);
    };
    this.el.replaceChildren(
      h(
        'fieldset',
        { class: 'section' },
        h('legend', {}, 'Study'),
        text('/name', 'name', 'name'),
        text('/description', 'description', 'description'),
        this.baseField(),
      ),
      h(
        'fieldset',
        { class: 'section', 'data-field': '/design' },
        h('legend', {}, 'Design'),
        fieldRow('/design/type', 'design', designType),
        random &&
          this.number(
            '/design/samples',
            'samples per grid point',
            d.design.samples,
            (v) => {
              d.design.samples = v;
            },
            { integer: true },
          ),
        random &&
          this.number(
            '/design/seed',
            'seed',
            d.design.seed,
            (v) => {
              if (v === undefined) delete d.design.seed;
              else d.design.seed = v;
            },
            { integer: true, placeholder: '0' },
          ),
        h('p', { class: 'muted count', 'data-count': '' }),
        h('div', { class: 'field-error' }),
      ),
      h(
        'fieldset',
        { class: 'section parameters', 'data-field': '/parameters' },
        h('legend', {}, 'Varied parameters'),
        d.parameters.map((p, i) => this.parameter(p, i)),
        h('div', { class: 'field-error' }),
        h(
          'button',
          {
            type: 'button',
            class: 'add',
            onclick: () => this.addParameter(),
            disabled: !this.fields.length,
          },
          '+ Add a parameter',
        ),
      ),
    );
    this.updateCount();
  }

  /** "N = 11 × 11 = 121 samples; 242 runs (2 controllers)". */
  updateCount() {
    const el = this.el.querySelector('[data-count]');
    if (!el) return;
    const n = sampleCount(this.doc);
    const c = this.controllerCount();
    const count = (x) => x.toLocaleString('en');
    const runs = c ? `, ${count(n * c)} runs (${c} controllers on each)` : '';
    el.textContent = n == null ? 'N: fill in every count.' : `N = ${count(n)} samples${runs}.`;
  }

  setDesign(type) {
    const d = this.doc;
    const wasGrid = d.design.type === 'grid';
    d.design.type = type;
    if (type === 'grid') {
      delete d.design.samples;
      delete d.design.seed;
      // A grid takes lists only: each distribution becomes evenly spaced points over its range.
      for (const p of d.parameters) {
        if (!isList(modeOf(p))) setValues(p, 'linspace', rangeOf(p) ?? [0, 1], DEFAULT_COUNT);
      }
    } else {
      d.design.samples ??= DEFAULT_SAMPLES;
      d.design.seed ??= 1;
      // From a grid: the spaced lists become distributions over their range (lists given as
      // values stay: they form an outer grid).
      if (wasGrid) {
        for (const p of d.parameters) {
          if (p.linspace) setValues(p, 'uniform', rangeOf(p), 0);
          if (p.logspace) setValues(p, 'loguniform', rangeOf(p), 0);
        }
      }
    }
    this.render();
    this.changed();
  }

  field(pointer) {
    return this.fields.find((f) => f.pointer === pointer);
  }

  /** The range to offer for `p`: ratios around 1, else the field's. */
  offered(p) {
    if (p.relative_to) return RATIO_RANGE;
    const f = this.field(p.pointer);
    return f ? [f.min, f.max] : null;
  }

  addParameter() {
    const used = new Set(this.doc.parameters.map((p) => p.pointer));
    const f = this.fields.find((x) => !used.has(x.pointer)) ?? this.fields[0];
    const p = { pointer: f.pointer };
    const mode = this.doc.design.type === 'grid' ? 'linspace' : 'uniform';
    setValues(p, mode, [f.min, f.max], DEFAULT_COUNT);
    this.doc.parameters.push(p);
    this.render();
    this.changed();
  }

  parameter(p, i) {
    const base = `/parameters/${i}`;
    const mode = modeOf(p);
    const random = this.doc.design.type !== 'grid';
    const f = this.field(p.pointer);
    const refresh = () => {
      this.render();
      this.changed();
    };
    const groups = new Map();
    for (const x of this.fields) {
      const g = groupOf(x.pointer);
      if (!groups.has(g)) groups.set(g, []);
      groups.get(g).push(x);
    }
    const pointer = h(
      'select',
      { 'data-pointer': `${base}/pointer`, 'aria-label': `parameter ${i + 1} field` },
      !f &&
        h(
          'option',
          { value: p.pointer, selected: true },
          `${p.pointer} (not a numeric field of the base)`,
        ),
      [...groups].map(([g, list]) =>
        h(
          'optgroup',
          { label: g },
          list.map((x) =>
            h('option', { value: x.pointer, selected: x.pointer === p.pointer }, fieldText(x)),
          ),
        ),
      ),
    );
    pointer.addEventListener('change', () => {
      p.pointer = pointer.value;
      if (p.relative_to) p.relative_to = ratioSource(p.pointer, this.fields);
      const range = this.offered(p);
      if (range) setValues(p, mode, range, countOf(p));
      refresh();
    });
    const modeSelect = h(
      'select',
      { 'aria-label': `parameter ${i + 1} values`, 'data-mode': mode },
      MODES.map(([m, t, list]) =>
        h(
          'option',
          { value: m, selected: m === mode, disabled: !list && !random },
          t + (!list && !random ? ' (random designs)' : ''),
        ),
      ),
    );
    modeSelect.addEventListener('change', () => {
      const range = rangeOf(p) ?? this.offered(p) ?? [0, 1];
      setValues(p, modeSelect.value, range, countOf(p));
      refresh();
    });
    const ratio = h('input', {
      type: 'checkbox',
      checked: Boolean(p.relative_to),
      'aria-label': `parameter ${i + 1} as a ratio`,
    });
    ratio.addEventListener('change', () => {
      const wasRange = this.offered(p);
      if (ratio.checked) p.relative_to = ratioSource(p.pointer, this.fields);
      else delete p.relative_to;
      // Keep the parameter's order of keys: pointer, relative_to, then its values.
      const { pointer: ptr, relative_to: rel, ...rest } = p;
      for (const k of Object.keys(p)) delete p[k];
      Object.assign(p, { pointer: ptr }, rel ? { relative_to: rel } : {}, rest);
      const range = this.offered(p);
      if (range && wasRange !== range) setValues(p, mode, range, countOf(p));
      refresh();
    });
    const relative = h(
      'select',
      {
        'data-pointer': `${base}/relative_to`,
        'aria-label': `parameter ${i + 1} ratio of`,
        disabled: !p.relative_to,
      },
      this.fields.map((x) =>
        h('option', { value: x.pointer, selected: x.pointer === p.relative_to }, x.pointer),
      ),
    );
    relative.addEventListener('change', () => {
      p.relative_to = relative.value;
      this.changed();
    });
    const unit = p.relative_to ? '×' : f?.unit && f.unit !== '1' ? prettyUnit(f.unit) : '';
    const offered = this.offered(p);
    return h(
      'div',
      { class: 'parameter', 'data-field': base, 'data-parameter': i },
      h(
        'div',
        { class: 'parameter-head' },
        h('strong', {}, `Parameter ${i + 1}`),
        h(
          'button',
          {
            type: 'button',
            class: 'danger small',
            onclick: () => {
              this.doc.parameters.splice(i, 1);
              refresh();
            },
          },
          'Remove',
        ),
      ),
      fieldRow(`${base}/pointer`, 'field', pointer),
      h(
        'div',
        { class: 'field ratio', 'data-field': `${base}/relative_to` },
        h('label', { class: 'field-label' }, ratio, ' as a ratio of'),
        relative,
        h('div', { class: 'field-error' }),
      ),
      fieldRow(`${base}/mode`, 'values', modeSelect),
      offered &&
        h(
          'p',
          { class: 'offered muted' },
          p.relative_to
            ? `Values are ratios: times ${p.relative_to} in each sample; ` +
                `offered ${num(offered[0])} – ${num(offered[1])}.`
            : `Offered range ${num(offered[0])} – ${num(offered[1])}${unit ? ` ${unit}` : ''}` +
                (f ? ` (the base has ${num(f.value)}).` : '.'),
          ' ',
          h(
            'button',
            {
              type: 'button',
              class: 'link',
              onclick: () => {
                setValues(p, mode, offered, countOf(p));
                refresh();
              },
            },
            'use it',
          ),
        ),
      this.valueFields(p, base, mode, unit, f?.integer),
      h('div', { class: 'field-error' }),
    );
  }

  valueFields(p, base, mode, unit, integer) {
    const num3 = (key, labels) =>
      h(
        'div',
        { class: 'field-grid' },
        labels.map(([text, k, opts]) =>
          this.number(
            `${base}/${key}/${k}`,
            text,
            p[key][k],
            (v) => {
              p[key][k] = v;
            },
            opts,
          ),
        ),
      );
    if (mode === 'linspace' || mode === 'logspace') {
      return num3(mode, [
        ['from', 0, { unit, integer }],
        ['to', 1, { unit, integer }],
        ['points', 2, { integer: true }],
      ]);
    }
    if (mode === 'values') {
      const input = h('input', {
        type: 'text',
        'data-pointer': `${base}/values`,
        value: p.values.map(String).join(', '),
        'aria-label': 'values',
        autocomplete: 'off',
      });
      input.addEventListener('input', () => {
        const parts = input.value
          .split(/[\s,;]+/)
          .filter(Boolean)
          .map(parseNumber);
        const error = input.closest('.field').querySelector('.field-error');
        if (parts.some((v) => Number.isNaN(v))) {
          this.invalid.add(`${base}/values`);
          input.setAttribute('aria-invalid', 'true');
          error.replaceChildren(h('p', {}, 'numbers separated by commas'));
        } else {
          this.invalid.delete(`${base}/values`);
          input.removeAttribute('aria-invalid');
          error.replaceChildren();
          p.values = parts;
        }
        this.changed();
      });
      return fieldRow(`${base}/values`, 'values (comma separated)', input, unit);
    }
    const d = p.distribution;
    const keys =
      {
        uniform: [
          ['min', 'min'],
          ['max', 'max'],
        ],
        loguniform: [
          ['min', 'min'],
          ['max', 'max'],
        ],
        normal: [
          ['mean', 'mean'],
          ['sd', 'sd'],
          ['min', 'min'],
          ['max', 'max'],
        ],
        lognormal: [
          ['μ of ln x', 'mu'],
          ['σ of ln x', 'sigma'],
          ['min', 'min'],
          ['max', 'max'],
        ],
      }[mode] ?? [];
    return h(
      'div',
      { class: 'field-grid', 'data-field': `${base}/distribution` },
      keys.map(([text, k]) =>
        this.number(
          `${base}/distribution/${k}`,
          text,
          d[k],
          (v) => {
            d[k] = v;
          },
          { unit: ['mu', 'sigma'].includes(k) ? '' : unit },
        ),
      ),
    );
  }

  clearErrors() {
    for (const el of this.el.querySelectorAll('.field-error')) el.replaceChildren();
    for (const el of this.el.querySelectorAll('[aria-invalid]')) el.removeAttribute('aria-invalid');
    this.invalid.clear();
  }

  /**
   * Places each error beside the input of its pointer (or of its nearest parent); returns the
   * others.
   */
  showErrors(errors) {
    return errors.filter((e) => !this.place(e.pointer ?? '', e.message));
  }

  place(pointer, message) {
    for (let p = pointer; p; p = p.slice(0, p.lastIndexOf('/'))) {
      const input = this.el.querySelector(`[data-pointer="${CSS.escape(p)}"]`);
      const holder =
        input?.closest('.field') ?? this.el.querySelector(`[data-field="${CSS.escape(p)}"]`);
      const box =
        holder?.querySelector(':scope > .field-error') ?? holder?.querySelector('.field-error');
      if (!box) continue;
      input?.setAttribute('aria-invalid', 'true');
      box.append(
        h(
          'p',
          { 'data-error-for': pointer },
          p === pointer ? message : h('span', {}, h('code', {}, pointer), ' ', message),
        ),
      );
      return true;
    }
    return false;
  }
}

const countOf = (p) => Number((p.linspace ?? p.logspace)?.[2]) || DEFAULT_COUNT;
const unitText = (unit) => (unit && unit !== '1' ? ` ${prettyUnit(unit)}` : '');

/** "/plant/m — true mass m = 3 kg": a field as the parameter choices name it. */
const fieldText = (x) =>
  `${x.pointer}${x.description ? ` — ${x.description}` : ''} = ${num(x.value)}${unitText(x.unit)}`;
