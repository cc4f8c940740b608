// New run ("/new?preset=NAME" or "/new?from=RUN&compare=IDS"): start from a preset or from a
// run's scenario, change the common parameters in the form or anything in the raw JSON, submit;
// validation errors appear beside the fields they name. A successful submission opens the
// compare view of the new runs (beside the runs named by `compare`). The draft is kept in the
// page's history entry, so Back from the results, Forward and reload find it as it was left.
// Until the reader names it, an edited scenario is named "<its base's name> (edited)".
// The plant picker chooses the compiled robot, a built-in description (GET /api/plants; its
// preset when there is one) or "Your own": the description inline, in an editor that checks it
// as the reader types; the form's sizes, names and parameter table follow the plant.
import { api } from '../api.js';
import { h, replace } from '../dom.js';
import { PlantEditor } from '../plant-editor.js';
import { MAX_COMPARE } from '../runs.js';
import { ScenarioForm } from '../scenario-form.js';
import { controllerNumbers, sharedNumbers } from '../scenarios.js';
import { studyApi } from '../study-api.js';
import { errorBox } from '../ui.js';

const presetName = (p) => (typeof p === 'string' ? p : p.name);
const EDITED = ' (edited)';
/** Saves of the draft into the history entry at most this often (ms). */
const SAVE_MS = 150;

function parseIds(text) {
  return (text || '')
    .split(',')
    .map(Number)
    .filter((n) => Number.isInteger(n) && n > 0);
}

/** "4 coordinates (x, y, th0, th1), 2 velocities, 2 inputs": a description's sizes. */
function sizesText(description) {
  if (!description) return '';
  const names = (list) => (list ?? []).map((c) => c.name).join(', ');
  const count = (list, what) => `${(list ?? []).length} ${what} (${names(list)})`;
  return (
    `${count(description.coordinates, 'coordinates')}, ` +
    `${count(description.velocities, 'velocities')}, ${count(description.inputs, 'inputs')}.`
  );
}

/** What is wrong with a document to submit, or null: it must be a JSON object. */
function notAScenario(doc) {
  if (doc !== null && typeof doc === 'object' && !Array.isArray(doc)) return null;
  const what = doc === null ? 'null' : Array.isArray(doc) ? 'an array' : `a ${typeof doc}`;
  return `Not a scenario: a scenario is a JSON object ({"name": …, "controllers": […], …}), not ${what}.`;
}

/** The picker's values for the compiled robot and for a description of the reader's own. */
const ROBOT = '#wmr';
const OWN = '#own';

/** What the picker shows for scenario `doc`: ROBOT, a built-in's name, or OWN (inline). */
function plantChoice(doc) {
  const plant = doc?.plant ?? {};
  if (plant.type !== 'described') return ROBOT;
  return typeof plant.model === 'string' ? plant.model : OWN;
}

/** The robot's sizes, as sizedTo reads a description's, and its flat body fields. */
const ROBOT_SHAPE = {
  coordinates: [{ name: 'x' }, { name: 'y' }, { name: 'phi' }],
  velocities: [{ name: 'nu' }, { name: 'omega' }],
};
const ROBOT_FIELDS = ['m', 'Ic', 'd', 'R', 'L'];

const SHAPES = ['circle', 'line', 'figure_eight', 'sinusoid'];

/**
 * The document whose /api/scenario-fields give the form its fields' facts (units, the values
 * allowed, what each is): the robot with the reference shape and the controller types of `doc`,
 * everything else at its default, so that it is valid whatever the draft holds. (The fields a
 * described plant sizes take their facts from its description: see ScenarioForm.)
 */
function factsDocument(doc) {
  const shape = SHAPES.includes(doc.reference?.type) ? doc.reference.type : 'circle';
  const list = Array.isArray(doc.controllers) && doc.controllers.length ? doc.controllers : [{}];
  return {
    plant: { type: 'wmr' },
    reference: { type: shape },
    controllers: list.map((c) => ({
      type: c?.type === 'double_stage' ? 'double_stage' : 'single_stage',
    })),
  };
}

/** Scenario pointers of the vectors sized by the plant: n entries (`q`) or r entries (`u`). */
const SIZED = [
  ['/initial/q', 'q'],
  ['/initial/qdot', 'q'],
  ['/disturbance/amplitude', 'q'],
  ['/disturbance/phase', 'q'],
];
const CONTROLLER_SIZED = [
  ['P', 'q'],
  ['K', 'u'],
  ['K4', 'u'],
];

/**
 * `doc` for a plant of `description`: its vectors of another size removed (their defaults, the
 * placeholders of the form, apply) and its plant overrides of another plant's names dropped.
 */
function sizedTo(doc, description) {
  const size = { q: description.coordinates?.length, u: description.velocities?.length };
  const drop = (parent, key, kind) => {
    if (Array.isArray(parent?.[key]) && parent[key].length !== size[kind]) delete parent[key];
  };
  for (const [pointer, kind] of SIZED) {
    const [, a, b] = pointer.split('/');
    drop(doc[a], b, kind);
  }
  for (const c of doc.controllers ?? []) {
    for (const [key, kind] of CONTROLLER_SIZED) drop(c, key, kind);
  }
  const names = new Set((description.parameters ?? []).map((p) => p.name));
  for (const part of [doc.plant, doc.nominal]) {
    for (const name of Object.keys(part?.parameters ?? {}))
      if (!names.has(name)) delete part.parameters[name];
  }
  return doc;
}

export async function newRunPage(ctx) {
  const general = h('div');
  const jsonStatus = h('p', { class: 'json-status', role: 'status' });
  const raw = h('textarea', {
    class: 'raw-json',
    spellcheck: 'false',
    rows: 24,
    'aria-label': 'scenario JSON',
  });
  const submit = h('button', { type: 'submit', class: 'primary' }, 'Run simulation');
  const blocked = h('p', { class: 'blocked', role: 'status' });
  const presetSelect = h('select', { name: 'preset', 'aria-label': 'preset' });
  const plantSelect = h('select', {
    name: 'plant',
    'aria-label': 'plant',
    'data-plant-picker': true,
  });
  const plantInfo = h('p', { class: 'muted', 'data-plant-info': true });
  /** The preset names (a built-in plant with a preset of its name starts from it). */
  let presetNames = [];
  let plantSeq = 0;
  const origin = h('p', { class: 'muted' });
  const description = h('p', { class: 'muted' });
  const beside = h('label', { class: 'toggle', hidden: true });
  let jsonError = null;

  /**
   * The draft: the base it started from ({name, doc, preset?, run?}), whether the reader named
   * it, the runs to compare the new ones with, and the form's document and left-out controllers.
   */
  let draft = null;

  /** The facts document last asked for (its JSON), so that each is asked for once. */
  let factsAsked = '';
  /** Gives the form the facts of its fields for the scenario's shape and controllers. */
  function refreshFields(doc) {
    const asked = JSON.stringify(factsDocument(doc));
    if (asked === factsAsked) return;
    factsAsked = asked;
    studyApi
      .fields(JSON.parse(asked), { signal: ctx.signal })
      .then((fields) => {
        if (asked === factsAsked) form.setFields(fields);
      })
      .catch((err) => {
        if (err.name !== 'AbortError') replace(general, errorBox(err));
      });
  }

  const form = new ScenarioForm({
    onChange: (pointer) => {
      if (pointer === '/name') draft.named = true;
      else autoName();
      if (pointer === '/reference/type') refreshFields(form.model);
      raw.value = JSON.stringify(form.scenario(), null, 2);
      jsonError = null;
      changed();
    },
  });

  const editor = new PlantEditor({
    signal: ctx.signal,
    onChange: (model) => {
      form.model.plant = { ...form.model.plant, type: 'described', model };
      form.setPlant(model);
      raw.value = JSON.stringify(form.scenario(), null, 2);
      autoName();
      changed();
    },
  });
  editor.el.hidden = true;

  /** Shapes the picker, the editor and the form for the plant of `doc`. */
  async function showPlant(doc) {
    refreshFields(doc);
    const seq = ++plantSeq;
    const choice = plantChoice(doc);
    const model = doc.plant?.model;
    let plantDoc = null;
    if (choice === OWN) plantDoc = model;
    else if (choice !== ROBOT) plantDoc = await api.plant(choice, { signal: ctx.signal });
    if (seq !== plantSeq) return;
    if (![...plantSelect.options].some((o) => o.value === choice))
      plantSelect.append(h('option', { value: choice }, choice));
    plantSelect.value = choice;
    const own = choice === OWN;
    if (own && editor.text.value.trim() === '') editor.set(model);
    editor.el.hidden = !own;
    plantInfo.textContent =
      choice === ROBOT
        ? 'The wheeled mobile robot of the paper (SPEC section 1), compiled.'
        : [plantDoc?.description, sizesText(plantDoc)].filter(Boolean).join(' ');
    form.setPlant(plantDoc);
  }

  /**
   * The picker moved: a built-in's preset where there is one, else the current scenario with
   * the chosen plant (its vectors of other sizes and other plants' parameters dropped).
   */
  async function pickPlant(choice) {
    if (presetNames.includes(choice)) {
      load(await fromPreset(choice));
      ctx.setQuery({ preset: choice });
      presetSelect.value = choice;
      return;
    }
    const current = plantChoice(form.model);
    const builtin = (name) => api.plant(name, { signal: ctx.signal });
    let plantDoc = ROBOT_SHAPE;
    if (choice === OWN) {
      // Your own starts from the plant shown: its description, to edit.
      const shown = current === ROBOT ? 'wmr' : current;
      plantDoc = structuredClone(current === OWN ? form.model.plant.model : await builtin(shown));
    } else if (choice !== ROBOT) {
      plantDoc = await builtin(choice);
    }
    const doc = sizedTo(structuredClone(form.scenario()), plantDoc);
    if (choice === ROBOT) {
      doc.plant = { type: 'wmr' };
      if (doc.nominal) delete doc.nominal.parameters;
    } else {
      doc.plant = { parameters: doc.plant?.parameters, type: 'described' };
      doc.plant.model = choice === OWN ? plantDoc : choice;
      for (const key of ROBOT_FIELDS) if (doc.nominal) delete doc.nominal[key];
    }
    if (choice === OWN) editor.set(plantDoc);
    form.set(doc, [...form.excluded]);
    raw.value = JSON.stringify(form.scenario(), null, 2);
    autoName();
    changed();
    await showPlant(doc);
  }

  plantSelect.addEventListener('change', () =>
    pickPlant(plantSelect.value).catch((err) => {
      if (err.name !== 'AbortError') replace(general, errorBox(err));
    }),
  );

  /** Whether the form computes other numbers than the base (name, labels aside). */
  function edited() {
    const base = draft.base.doc;
    const model = form.model;
    const controllers = model.controllers ?? [];
    return (
      sharedNumbers(model) !== sharedNumbers(base) ||
      controllers.length !== (base.controllers ?? []).length ||
      form
        .included()
        .some((i) => controllerNumbers(controllers[i]) !== controllerNumbers(base.controllers[i]))
    );
  }

  /** "<base> (edited)" while the scenario differs from its base, unless the reader named it. */
  function autoName() {
    if (draft.named) return;
    const plain = draft.base.name.endsWith(EDITED)
      ? draft.base.name.slice(0, -EDITED.length)
      : draft.base.name;
    const name = edited() ? `${plain}${EDITED}` : draft.base.name;
    if (form.model.name === name) return;
    form.model.name = name;
    const input = form.el.querySelector('[data-pointer="/name"]');
    if (input) input.value = name;
  }

  let saveTimer = null;
  let lastSave = 0;
  function save() {
    clearTimeout(saveTimer);
    saveTimer = null;
    lastSave = Date.now();
    ctx.saveState({ draft: { ...draft, doc: form.model, excluded: [...form.excluded] } });
  }
  ctx.onLeave(() => clearTimeout(saveTimer));

  /** After any change: what blocks submitting, and the draft saved soon. */
  function changed() {
    const typos = form.invalid();
    const problems = [
      jsonError && 'The JSON editor holds no scenario to submit (its message says why).',
      typos.length > 0 &&
        `${typos.length === 1 ? 'A number field holds' : `${typos.length} number fields hold`} ` +
          `text that is not a number (${typos.map((t) => `“${t.text}”`).join(', ')}): ` +
          'correct or empty it to submit.',
    ].filter(Boolean);
    submit.disabled = problems.length > 0 || !draft;
    blocked.textContent = problems.join(' ');
    jsonStatus.textContent = jsonError ?? '';
    jsonStatus.classList.toggle('bad', jsonError != null);
    if (!draft || saveTimer) return;
    const wait = Math.max(0, lastSave + SAVE_MS - Date.now());
    saveTimer = setTimeout(save, wait);
  }

  /** Loads a draft into the page (a new one, or one kept in the history entry). */
  function load(next) {
    draft = next;
    form.set(next.doc, next.excluded);
    raw.value = JSON.stringify(form.scenario(), null, 2);
    jsonError = null;
    description.textContent = next.doc.description ?? '';
    origin.textContent = next.base.run
      ? `Starting from the scenario of run #${next.base.run} (${next.base.name}); ` +
        'only its controller is ticked.'
      : '';
    const compare = next.compare ?? [];
    beside.hidden = !compare.length;
    replace(
      beside,
      h('input', { type: 'checkbox', name: 'beside', checked: true }),
      ` open the new runs beside ${compare.map((id) => `#${id}`).join(', ')}`,
    );
    general.replaceChildren();
    changed();
    editor.text.value = '';
    showPlant(next.doc).catch((err) => {
      if (err.name !== 'AbortError') replace(general, errorBox(err));
    });
  }

  raw.addEventListener('input', () => {
    let doc;
    try {
      doc = JSON.parse(raw.value);
    } catch (err) {
      jsonError = `Not valid JSON: ${err.message}`;
      changed();
      return;
    }
    jsonError = notAScenario(doc);
    if (!jsonError) {
      if (doc.name !== form.model.name) draft.named = true;
      form.set(doc);
      if (plantChoice(doc) === OWN) editor.set(doc.plant.model);
      showPlant(doc).catch((err) => {
        if (err.name !== 'AbortError') replace(general, errorBox(err));
      });
      // Errors of a rejected submission were about the JSON it replaced.
      general.replaceChildren();
    }
    changed();
  });

  async function fromPreset(name) {
    const doc = await api.preset(name, { signal: ctx.signal });
    return { base: { name: doc.name ?? name, doc, preset: name }, named: false, doc, excluded: [] };
  }

  async function fromRun(id, compare) {
    const run = await api.run(id, { signal: ctx.signal });
    const doc = run.scenario;
    const excluded = doc.controllers.map((_, i) => i).filter((i) => i !== run.controller_index);
    return { base: { name: doc.name, doc, run: id }, named: false, doc, excluded, compare };
  }

  presetSelect.addEventListener('change', async () => {
    if (!presetSelect.value) return;
    try {
      load(await fromPreset(presetSelect.value));
      ctx.setQuery({ preset: presetSelect.value });
      save();
    } catch (err) {
      if (err.name !== 'AbortError') replace(general, errorBox(err));
    }
  });

  const page = h(
    'form',
    {
      class: 'new-run',
      novalidate: true,
      onsubmit: async (e) => {
        e.preventDefault();
        if (submit.disabled) return;
        // Edits made in the JSON name the scenario too, unless the reader named it.
        autoName();
        raw.value = JSON.stringify(form.scenario(), null, 2);
        form.clearErrors();
        general.replaceChildren();
        submit.disabled = true;
        save();
        try {
          const job = await api.submit(form.scenario(), { signal: ctx.signal });
          const besides = beside.hidden || !beside.querySelector('input').checked;
          const before = besides ? [] : draft.compare.filter((id) => !job.run_ids.includes(id));
          const ids = [...before, ...job.run_ids].slice(-MAX_COMPARE);
          ctx.navigate(before.length ? `/compare?runs=${ids.join(',')}` : job.compare);
        } catch (err) {
          if (err.name === 'AbortError') return;
          changed();
          const errors = err.problem?.errors ?? [];
          const unplaced = form.showErrors(errors);
          replace(
            general,
            errorBox(err, unplaced),
            unplaced.length < errors.length &&
              h(
                'p',
                { class: 'muted' },
                'The problems with fields of the form are shown beside them.',
              ),
          );
          (form.el.querySelector('[aria-invalid]') ?? general).scrollIntoView({ block: 'center' });
        }
      },
    },
    h(
      'div',
      { class: 'page-head' },
      h('h1', {}, 'New run'),
      h('label', { class: 'preset' }, 'Start from preset ', presetSelect),
    ),
    origin,
    description,
    h(
      'div',
      { class: 'card plant-picker' },
      h('label', { class: 'preset' }, 'Plant ', plantSelect),
      plantInfo,
    ),
    editor.el,
    form.el,
    h(
      'details',
      { class: 'card advanced' },
      h('summary', {}, 'Advanced: the full scenario as JSON (what is submitted)'),
      h(
        'p',
        { class: 'muted' },
        'Edits here update the form and the other way round. Any field of ' +
          'the scenario document can be set; leave one out to get its default.',
      ),
      raw,
      jsonStatus,
    ),
    general,
    h(
      'div',
      { class: 'submit-bar' },
      submit,
      h(
        'span',
        { class: 'muted' },
        'One run per ticked controller; you will see them side by side.',
      ),
      beside,
    ),
    blocked,
  );
  replace(ctx.outlet, page);
  changed();

  try {
    const [res, kept, plants] = await Promise.all([
      api.presets({ signal: ctx.signal }),
      ctx.state?.draft ??
        (ctx.query.get('from')
          ? fromRun(Number(ctx.query.get('from')), parseIds(ctx.query.get('compare')))
          : null),
      // A server without described plants (null) offers the robot only.
      api.plants({ signal: ctx.signal }).catch((err) => {
        if (err.status === 404) return null;
        throw err;
      }),
    ]);
    const names = (Array.isArray(res) ? res : (res.presets ?? [])).map(presetName);
    presetNames = names;
    const builtins = Array.isArray(plants) ? plants : (plants?.plants ?? []);
    replace(
      plantSelect,
      h('option', { value: ROBOT }, 'the paper’s robot (compiled)'),
      builtins.map((p) =>
        h('option', { value: p.name }, `${p.name} (n = ${p.n}, r = ${p.r})`),
      ),
      h(
        'option',
        { value: OWN, disabled: plants == null },
        plants == null
          ? 'Your own (this server does not describe plants)'
          : 'Your own (a description as JSON)…',
      ),
    );
    const asked = ctx.query.get('preset');
    const next = kept ?? (await fromPreset(names.includes(asked) ? asked : names[0]));
    const chosen = next.base.preset;
    replace(
      presetSelect,
      !chosen && h('option', { value: '', selected: true }, `run #${next.base.run}`),
      names.map((n) => h('option', { value: n, selected: n === chosen }, n)),
    );
    load(next);
  } catch (err) {
    if (err.name !== 'AbortError') replace(general, errorBox(err));
  }
}
