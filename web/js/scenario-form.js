// The scenario form of the New run page: the parameters users change most, each bound to the
// JSON pointer of its field in the scenario document, so that the API's validation errors
// ({pointer, message}) can be shown beside the field they name. A number field whose text is
// not a number keeps that text, is shown invalid and leaves the document unchanged; `invalid()`
// lists such fields, so that the page can refuse to submit. Each number's unit, the values it
// allows and what it is (its tooltip) are the engine's field table's, as /api/scenario-fields
// serves them (setFields); the form only lays the fields out.
import { pretty } from './channels.js';
import { h } from './dom.js';
import { checkNumber, numberInput } from './number-field.js';

const decode = (token) => token.replaceAll('~1', '/').replaceAll('~0', '~');
const tokens = (pointer) => pointer.split('/').slice(1).map(decode);

function getAt(doc, pointer) {
  return tokens(pointer).reduce((node, t) => (node == null ? undefined : node[t]), doc);
}

/** Sets the field at `pointer`, creating containers on the way; undefined removes it. */
function setAt(doc, pointer, value) {
  const path = tokens(pointer);
  const last = path.pop();
  let node = doc;
  path.forEach((t, i) => {
    if (node[t] == null || typeof node[t] !== 'object')
      node[t] = /^\d+$/.test(path[i + 1] ?? last) ? [] : {};
    node = node[t];
  });
  if (value !== undefined) node[last] = value;
  else if (Array.isArray(node)) node[last] = null;
  else delete node[last];
}

const number = (pointer, label) => ({ kind: 'number', pointer, label });
const vector = (pointer, label, parts) => ({ kind: 'vector', pointer, label, parts });
const choice = (pointer, label, options) => ({ kind: 'select', pointer, label, options });
const flag = (pointer, label) => ({ kind: 'checkbox', pointer, label });
const text = (pointer, label) => ({ kind: 'text', pointer, label });

const XYPHI = ['x', 'y', 'φ'];
const REFERENCE_FIELDS = {
  circle: [
    vector('/reference/center', 'centre', ['x', 'y']),
    number('/reference/radius', 'radius'),
    number('/reference/rate', 'angular rate'),
  ],
  line: [
    vector('/reference/start', 'start', ['x', 'y']),
    number('/reference/heading', 'heading'),
    number('/reference/speed', 'speed'),
  ],
  figure_eight: [
    vector('/reference/center', 'centre', ['x', 'y']),
    number('/reference/size', 'half width a'),
    number('/reference/period', 'period'),
  ],
  sinusoid: [
    number('/reference/amplitude', 'amplitude'),
    number('/reference/wavelength', 'wavelength'),
    number('/reference/speed', 'forward speed'),
  ],
};
/** The robot's names, as plantNames gives a described plant's. */
const ROBOT_NAMES = { q: XYPHI, u: ['ν', 'ω'] };

const CONTROLLER_FIELDS = {
  single_stage: (p, names) => [
    vector(`${p}/K`, 'K (diagonal)', names.u),
    vector(`${p}/P`, 'P (diagonal)', names.q),
    vector(`${p}/alpha`, 'α', ['α₀', 'α₁']),
    number(`${p}/eps0`, 'ε₀'),
    number(`${p}/eps1`, 'ε₁'),
    number(`${p}/eps`, 'ε (saturation width)'),
    number(`${p}/Tbar`, 'T̄ (bound of Assumption 2)'),
    vector(`${p}/theta0`, 'θ̂(0)', ['θ̂₀', 'θ̂₁']),
    number(`${p}/gamma0`, 'γ(0)'),
  ],
  double_stage: (p, names) => [
    vector(`${p}/k`, 'k (kinematic gains)', ['k₁', 'k₂', 'k₃']),
    vector(`${p}/K4`, 'K₄ (diagonal)', names.u),
    choice(`${p}/knowledge`, 'model knowledge', [
      ['nominal', 'nominal values'],
      ['exact', 'exact (true plant)'],
    ]),
  ],
};

/** The robot's body parameters under `p` ("/plant", "/nominal"), their symbols marked `mark`. */
const bodyFields = (p, mark) => [
  number(`${p}/m`, `mass m${mark}`),
  number(`${p}/Ic`, `inertia I${mark}_c`),
  number(`${p}/d`, `mass-centre offset d${mark}`),
  number(`${p}/R`, `wheel radius R${mark}`),
  number(`${p}/L`, `half axle L${mark}`),
];

/** A described plant's names: {q, u} labels. */
function plantNames(plant) {
  return {
    q: (plant.coordinates ?? []).map((c) => pretty(c.name)),
    u: (plant.velocities ?? []).map((c) => pretty(c.name)),
  };
}

/** The fields a described plant sizes: their facts are the description's, not the robot's. */
const SIZED_BY_PLANT =
  /^\/(initial\/(q|qdot)|disturbance\/(amplitude|phase)|controllers\/\d+\/(K|P|K4|kj))\//;

/** Force units of the generalized coordinates (SPEC 9.1): N per m, N m per rad. */
const forceUnit = (unit) => ({ m: 'N', rad: 'N m' })[unit] ?? '';

/**
 * The facts of the fields a described plant sizes, from its description: q_j(0) and q_d,j(0) in
 * the unit of coordinate j, q'_j(0) in it per second, the disturbance on it in its force unit.
 */
function describedFacts(plant) {
  const facts = new Map();
  const put = (pointer, unit) => facts.set(pointer, { unit, allowed: { text: 'finite' } });
  (plant.coordinates ?? []).forEach((c, j) => {
    put(`/initial/q/${j}`, c.unit);
    put(`/initial/qdot/${j}`, c.unit ? `${c.unit}/s` : '');
    put(`/disturbance/amplitude/${j}`, forceUnit(c.unit));
    put(`/disturbance/phase/${j}`, 'rad');
    put(`/reference/initial/${c.name}`, c.unit);
  });
  return facts;
}

/**
 * The reference's own fields of a described plant: the initial value of each coordinate outside
 * its pose, and each other velocity's reference as an expression of t (SPEC 9.4).
 */
function describedReferenceFields(plant) {
  const pose = plant.pose ?? {};
  const posed = new Set([pose.x, pose.y, pose.heading, pose.speed, pose.turn_rate]);
  return [
    ...(plant.coordinates ?? [])
      .filter((c) => !posed.has(c.name))
      .map((c) => number(`/reference/initial/${c.name}`, `${pretty(c.name)}_d(0)`)),
    ...(plant.velocities ?? [])
      .filter((c) => !posed.has(c.name))
      .map((c) => text(`/reference/velocities/${c.name}`, `${pretty(c.name)}_d(t) (${c.unit})`)),
  ];
}

/** The sections of the plant itself: the robot's body fields, or a description's parameters. */
function plantSections(plant) {
  if (!plant) {
    return [
      {
        title: 'True plant (what is simulated)',
        fields: [
          ...bodyFields('/plant', ''),
          vector(
            '/plant/friction',
            'friction F = [c_x (x′ + sin x), c_y y′, c_φ (φ′ − sin φ)]',
            ['c_x', 'c_y', 'c_φ'],
          ),
        ],
      },
      // U+0302, the combining circumflex: m̂ is the nominal value of m.
      {
        title: 'Nominal values (what the controllers are told)',
        fields: bodyFields('/nominal', '\u0302'),
      },
    ];
  }
  return [
    {
      title: `Parameters of ${plant.name ?? 'the plant'} (true plant and nominal values)`,
      fields: [{ kind: 'parameters', pointer: '/plant/parameters', label: 'parameters', plant }],
    },
  ];
}

/** The form's sections for `model`, a scenario; `plant` its described plant, or null. */
function sections(model, plant) {
  const sim = model.simulation ?? {};
  const reference = model.reference?.type ?? 'circle';
  const names = plant ? plantNames(plant) : ROBOT_NAMES;
  return [
    { title: 'Scenario', fields: [text('/name', 'name'), text('/description', 'description')] },
    {
      title: 'Simulation',
      fields: [
        number('/simulation/duration', 'duration'),
        choice('/simulation/integrator', 'integrator', [
          ['dopri5', 'dopri5 (adaptive)'],
          ['rk4', 'rk4 (fixed step)'],
        ]),
        sim.integrator === 'rk4'
          ? number('/simulation/dt', 'step h')
          : number('/simulation/rtol', 'relative tolerance'),
        number('/simulation/record_rate', 'record rate'),
        number('/simulation/metrics_rate', 'metrics rate f_s'),
      ],
    },
    {
      title: 'Initial conditions',
      fields: [
        vector('/initial/q', 'q(0)', names.q),
        vector('/initial/qdot', 'q′(0)', names.q),
      ],
    },
    {
      title: 'Reference',
      fields: [
        choice('/reference/type', 'shape', [
          ['circle', 'circle'],
          ['line', 'line'],
          ['figure_eight', 'figure-eight'],
          ['sinusoid', 'sinusoid'],
        ]),
        ...(REFERENCE_FIELDS[reference] ?? []),
        ...(plant ? describedReferenceFields(plant) : []),
      ],
    },
    {
      title: 'Disturbance τ_d,i = a_i sin(ω t + p_i)',
      fields: [
        flag('/disturbance/enabled', 'enabled'),
        vector('/disturbance/amplitude', 'amplitude a', names.q),
        number('/disturbance/omega', 'angular frequency ω'),
        vector('/disturbance/phase', 'phase p', names.q),
      ],
    },
    ...plantSections(plant),
  ];
}

/**
 * A number field of the form; `typed` is text the reader left that is not a number; `fact` the
 * field's facts from /api/scenario-fields (what it is as the tooltip, the values it allows as
 * data-allowed), if served; `attrs` more attributes (a placeholder other than "default", the
 * bounds data-min and data-max that the input itself enforces).
 */
function numberField(pointer, value, label, typed, fact, attrs = {}) {
  const input = numberInput(typed ?? value, label, {
    'data-pointer': pointer,
    placeholder: 'default',
    ...(fact && { title: fact.description, 'data-allowed': fact.allowed.text }),
    ...attrs,
  });
  if (typed != null) checkNumber(input);
  return input;
}

/**
 * The parameter table of a described plant, generated from its description: per parameter its
 * name, the true value (/plant/parameters/NAME) and the nominal one (/nominal/parameters/NAME),
 * each empty for the description's value (its placeholder), its unit, bounds and doc. An entry
 * outside [min, max] is marked invalid.
 */
function parameterTable(plant, model, typed, facts) {
  const nominal = plant.nominal ?? {};
  const cell = (pointer, p, what, placeholder) =>
    h(
      'td',
      { 'data-field': pointer },
      numberField(
        pointer,
        getAt(model, pointer),
        `${p.name} (${what})`,
        typed.get(pointer),
        facts.get(pointer),
        { placeholder, 'data-min': p.min, 'data-max': p.max },
      ),
      h('div', { class: 'field-error' }),
    );
  const bounds = (p) =>
    p.min == null && p.max == null ? '' : `[${p.min ?? '−∞'}, ${p.max ?? '∞'}]`;
  return h(
    'table',
    { class: 'parameter-table', 'data-plant': plant.name },
    h(
      'thead',
      {},
      h(
        'tr',
        {},
        ['parameter', 'value (true)', 'nominal', 'unit', 'range', 'doc'].map((t) =>
          h('th', { scope: 'col' }, t),
        ),
      ),
    ),
    h(
      'tbody',
      {},
      (plant.parameters ?? []).map((p) =>
        h(
          'tr',
          { 'data-parameter': p.name },
          h('th', { scope: 'row' }, h('code', {}, p.name)),
          cell(`/plant/parameters/${p.name}`, p, 'true value', String(p.value)),
          cell(`/nominal/parameters/${p.name}`, p, 'nominal', String(nominal[p.name] ?? p.value)),
          h('td', {}, p.unit ?? ''),
          h('td', {}, bounds(p)),
          h('td', { class: 'doc' }, p.doc ?? ''),
        ),
      ),
    ),
  );
}

function control(spec, model, typed, facts) {
  const value = getAt(model, spec.pointer);
  switch (spec.kind) {
    case 'parameters':
      return parameterTable(spec.plant, model, typed, facts);
    case 'number':
      return numberField(
        spec.pointer,
        value,
        spec.label,
        typed.get(spec.pointer),
        facts.get(spec.pointer),
      );
    case 'vector':
      return h(
        'div',
        { class: 'vector' },
        spec.parts.map((part, i) =>
          h(
            'label',
            { class: 'part' },
            h('span', {}, part),
            numberField(
              `${spec.pointer}/${i}`,
              value?.[i],
              `${spec.label} ${part}`,
              typed.get(`${spec.pointer}/${i}`),
              facts.get(`${spec.pointer}/${i}`),
            ),
          ),
        ),
      );
    case 'select':
      return h(
        'select',
        { 'data-pointer': spec.pointer, 'data-rerender': true, 'aria-label': spec.label },
        spec.options.map(([v, t]) => h('option', { value: v, selected: v === value }, t)),
      );
    case 'checkbox':
      return h('input', {
        type: 'checkbox',
        'data-pointer': spec.pointer,
        checked: value !== false,
        'aria-label': spec.label,
      });
    default:
      return h('input', {
        type: 'text',
        'data-pointer': spec.pointer,
        value: value ?? '',
        'aria-label': spec.label,
      });
  }
}

/**
 * The served facts of a number field, or of each entry of a vector field (as many as the
 * document has, at least the form's parts).
 */
function factsOf(spec, model, facts) {
  if (spec.kind === 'number') return [facts.get(spec.pointer)].filter(Boolean);
  if (spec.kind !== 'vector') return [];
  const count = Math.max(spec.parts.length, getAt(model, spec.pointer)?.length ?? 0);
  const entries = Array.from({ length: count }, (_, i) => facts.get(`${spec.pointer}/${i}`));
  return entries.filter(Boolean);
}

/** "kg", or one per entry "m, m, rad" (the same for each entry once); none without units. */
function unitText(entries) {
  const units = entries.map((f) => (f.unit === '1' ? '' : f.unit));
  if (units.every((u) => u === '')) return '';
  return units.every((u) => u === units[0]) ? units[0] : units.map((u) => u || '–').join(', ');
}

/** "> 0", when every entry allows the same and it says more than "finite". */
function allowedText(entries) {
  const texts = [...new Set(entries.map((f) => f.allowed.text))];
  return texts.length === 1 && texts[0] !== 'finite' ? texts[0] : '';
}

/** A field: its label, its control and its error messages (those of typed text first). */
function field(spec, model, typed, facts) {
  const entries = factsOf(spec, model, facts);
  const unit = unitText(entries);
  const allowed = allowedText(entries);
  const el = h(
    'div',
    { class: `field field-${spec.kind}`, 'data-field': spec.pointer },
    h(
      'span',
      { class: 'field-label' },
      spec.label,
      unit && h('span', { class: 'unit' }, ` (${unit})`),
      allowed && h('span', { class: 'allowed muted' }, ` ${allowed}`),
    ),
    control(spec, model, typed, facts),
    h('div', { class: 'field-error' }),
  );
  for (const input of el.querySelectorAll('[data-number][aria-invalid]')) showTypo(input);
  return el;
}

/** Where the messages about `input` go: its field's, or its parameter table cell's. */
const cellOf = (input) => input.closest('td[data-field], .field');
const errorsOf = (cell) => cell?.querySelector(':scope > .field-error');

/** Shows beside a number input why its text is not a number (or removes that message). */
function showTypo(input) {
  const holder = errorsOf(cellOf(input));
  const pointer = input.dataset.pointer;
  holder?.querySelector(`[data-typo-for="${CSS.escape(pointer)}"]`)?.remove();
  if (input.validationMessage && holder) {
    holder.append(h('p', { 'data-typo-for': pointer }, input.validationMessage));
  }
}

/**
 * `el` is the form; `set(doc)` loads a scenario; `scenario()` is the document to submit (the
 * controllers the reader left out removed); `showErrors(errors)` places each error beside its
 * field and returns those that name no field of the form.
 */
export class ScenarioForm {
  /** `onChange(pointer)` follows every edit (`pointer` null for a controller ticked or not). */
  constructor({ onChange }) {
    this.onChange = onChange;
    this.model = {};
    /** The plant's description, whose names and parameters shape the form (null: the robot). */
    this.plant = null;
    this.excluded = new Set();
    /** Texts of number fields that are not numbers, by pointer. */
    this.typed = new Map();
    /** The facts of each numeric field served by /api/scenario-fields, by pointer. */
    this.facts = new Map();
    this.el = h('div', { class: 'scenario-form' });
    this.el.addEventListener('input', (e) => this.edit(e.target));
    this.el.addEventListener('change', (e) => {
      if (e.target.dataset.rerender !== undefined || e.target.dataset.include !== undefined)
        this.render();
    });
  }

  /** Loads `doc`; `excluded` lists the indices of controllers left out. */
  set(doc, excluded = []) {
    this.model = structuredClone(doc);
    this.excluded = new Set(excluded);
    this.typed.clear();
    this.render();
  }

  /**
   * Takes the facts of `fields` (/api/scenario-fields' answer) by pointer, beside those of
   * earlier answers (a field of another reference shape keeps its facts), and draws again.
   */
  setFields(fields) {
    for (const f of fields) this.facts.set(f.pointer, f);
    this.render();
  }

  /** Shapes the form for `plant` (a description; null: the robot) and draws it again. */
  setPlant(plant) {
    this.plant = plant;
    this.render();
  }

  edit(input) {
    const { pointer } = input.dataset;
    if (input.dataset.include !== undefined) {
      const i = Number(input.dataset.include);
      if (input.checked) this.excluded.delete(i);
      else this.excluded.add(i);
      this.onChange(null);
      return;
    }
    if (!pointer) return;
    // The server's messages about this field were about its previous value.
    for (const el of cellOf(input)?.querySelectorAll('[data-error-for]') ?? [])
      el.remove();
    input.removeAttribute('aria-invalid');
    if (input.dataset.number !== undefined) {
      const { value, error } = checkNumber(input);
      showTypo(input);
      if (error) {
        this.typed.set(pointer, input.value);
        this.onChange(pointer);
        return;
      }
      this.typed.delete(pointer);
      setAt(this.model, pointer, value);
    } else {
      setAt(this.model, pointer, input.type === 'checkbox' ? input.checked : input.value);
    }
    this.onChange(pointer);
  }

  /** The number fields whose text is not a number: [{pointer, text}]. */
  invalid() {
    return [...this.typed].map(([pointer, text]) => ({ pointer, text }));
  }

  /** Indices in the model of the controllers that are submitted. */
  included() {
    return (this.model.controllers ?? []).map((_, i) => i).filter((i) => !this.excluded.has(i));
  }

  scenario() {
    const doc = structuredClone(this.model);
    if (Array.isArray(doc.controllers))
      doc.controllers = this.included().map((i) => doc.controllers[i]);
    return doc;
  }

  /** The facts the form shows: the served ones, a described plant's own for what it sizes. */
  shownFacts() {
    if (!this.plant) return this.facts;
    const facts = new Map([...this.facts].filter(([pointer]) => !SIZED_BY_PLANT.test(pointer)));
    for (const [pointer, fact] of describedFacts(this.plant)) facts.set(pointer, fact);
    return facts;
  }

  render() {
    const names = this.plant ? plantNames(this.plant) : ROBOT_NAMES;
    const facts = this.shownFacts();
    const controllers = (this.model.controllers ?? []).map((c, i) => {
      const p = `/controllers/${i}`;
      const off = this.excluded.has(i);
      return h(
        'fieldset',
        { class: `section controller${off ? ' off' : ''}`, 'data-controller': c.type },
        h(
          'legend',
          {},
          h(
            'label',
            {},
            h('input', {
              type: 'checkbox',
              checked: !off,
              'data-include': i,
              'aria-label': `run controller ${i + 1}`,
            }),
            ` Controller ${i + 1}: ${c.type}`,
          ),
        ),
        [text(`${p}/label`, 'label'), ...(CONTROLLER_FIELDS[c.type]?.(p, names) ?? [])].map((s) =>
          field(s, this.model, this.typed, facts),
        ),
      );
    });
    this.el.replaceChildren(
      ...sections(this.model, this.plant).map((s) =>
        h(
          'fieldset',
          { class: 'section' },
          h('legend', {}, s.title),
          s.fields.map((f) => field(f, this.model, this.typed, facts)),
        ),
      ),
      ...controllers,
    );
  }

  /** Removes the server's messages (those about typed text that is no number stay). */
  clearErrors() {
    for (const el of this.el.querySelectorAll('[data-error-for]')) el.remove();
    for (const el of this.el.querySelectorAll('[aria-invalid]')) {
      if (!el.validationMessage) el.removeAttribute('aria-invalid');
    }
  }

  /** Errors of the submitted document, whose controller indices differ when some are left out. */
  showErrors(errors) {
    const included = this.included();
    const unplaced = [];
    for (const error of errors) {
      const pointer = (error.pointer ?? '').replace(
        /^\/controllers\/(\d+)/,
        (m, j) => `/controllers/${included[Number(j)] ?? j}`,
      );
      if (!this.place(pointer, error.message)) unplaced.push(error);
    }
    return unplaced;
  }

  /** Shows `message` beside the input of `pointer`, or of its nearest parent on the form. */
  place(pointer, message) {
    for (let p = pointer; p; p = p.slice(0, p.lastIndexOf('/'))) {
      const input = this.el.querySelector(`[data-pointer="${CSS.escape(p)}"]`);
      const holder =
        (input && cellOf(input)) ?? this.el.querySelector(`[data-field="${CSS.escape(p)}"]`);
      if (!holder) continue;
      input?.setAttribute('aria-invalid', 'true');
      errorsOf(holder).append(h('p', { 'data-error-for': pointer }, message));
      return true;
    }
    return false;
  }
}
