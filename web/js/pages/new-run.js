// New run ("/new?preset=NAME" or "/new?from=RUN&compare=IDS"): start from a preset or from a
// run's scenario, change the common parameters in the form or anything in the raw JSON, submit;
// validation errors appear beside the fields they name. A successful submission opens the
// compare view of the new runs (beside the runs named by `compare`). The draft is kept in the
// page's history entry, so Back from the results, Forward and reload find it as it was left.
// Until the reader names it, an edited scenario is named "<its base's name> (edited)".
import { api } from '../api.js';
import { h, replace } from '../dom.js';
import { MAX_COMPARE } from '../runs.js';
import { ScenarioForm } from '../scenario-form.js';
import { controllerNumbers, sharedNumbers } from '../scenarios.js';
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

/** What is wrong with a document to submit, or null: it must be a JSON object. */
function notAScenario(doc) {
  if (doc !== null && typeof doc === 'object' && !Array.isArray(doc)) return null;
  const what = doc === null ? 'null' : Array.isArray(doc) ? 'an array' : `a ${typeof doc}`;
  return `Not a scenario: a scenario is a JSON object ({"name": …, "controllers": […], …}), not ${what}.`;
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
  const origin = h('p', { class: 'muted' });
  const description = h('p', { class: 'muted' });
  const beside = h('label', { class: 'toggle', hidden: true });
  let jsonError = null;

  /**
   * The draft: the base it started from ({name, doc, preset?, run?}), whether the reader named
   * it, the runs to compare the new ones with, and the form's document and left-out controllers.
   */
  let draft = null;

  const form = new ScenarioForm({
    onChange: (pointer) => {
      if (pointer === '/name') draft.named = true;
      else autoName();
      raw.value = JSON.stringify(form.scenario(), null, 2);
      jsonError = null;
      changed();
    },
  });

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
    const [res, kept] = await Promise.all([
      api.presets({ signal: ctx.signal }),
      ctx.state?.draft ??
        (ctx.query.get('from')
          ? fromRun(Number(ctx.query.get('from')), parseIds(ctx.query.get('compare')))
          : null),
    ]);
    const names = (Array.isArray(res) ? res : (res.presets ?? [])).map(presetName);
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
