// New study ("/studies/new", "?preset=STUDY_PRESET", "?from=STUDY_ID"): start from a study
// preset, an earlier study or a draft; choose the base scenario (a scenario preset), pick the
// varied parameters from its numeric fields, the design, samples and seed. The raw JSON beside
// the form is always exactly the document that is submitted (edits on either side update the
// other). Validation errors appear beside the fields they name; the draft survives leaving the
// page (session storage).
import { api } from '../api.js';
import { h, replace } from '../dom.js';
import { studyApi } from '../study-api.js';
import { DEFAULT_SAMPLES, StudyForm } from '../study-form.js';
import { errorBox } from '../ui.js';

const DRAFT_KEY = 'nonholo:study-draft';
const presetNames = (res) =>
  (Array.isArray(res) ? res : (res.presets ?? [])).map((p) => (typeof p === 'string' ? p : p.name));
const isObject = (x) => x != null && typeof x === 'object' && !Array.isArray(x);

function saveDraft(doc) {
  try {
    sessionStorage.setItem(DRAFT_KEY, JSON.stringify(doc));
  } catch {
    // Storage full or disabled: the draft is only a convenience.
  }
}

function readDraft() {
  try {
    const doc = JSON.parse(sessionStorage.getItem(DRAFT_KEY) ?? 'null');
    return isObject(doc) ? doc : null;
  } catch {
    return null;
  }
}

/** A Monte Carlo study over the base preset `base`, to start from. */
const starter = (base) => ({
  name: `${base}-study`,
  description: '',
  base: { preset: base },
  design: { type: 'monte_carlo', samples: DEFAULT_SAMPLES, seed: 1 },
  parameters: [],
});

/** The study document of a study preset (the response may wrap it). */
const presetDocument = (res) => structuredClone(res.document ?? res);

export async function newStudyPage(ctx) {
  const general = h('div');
  const jsonStatus = h('p', { class: 'json-status' });
  const raw = h('textarea', {
    class: 'raw-json',
    spellcheck: 'false',
    rows: 30,
    'aria-label': 'study JSON',
  });
  const submit = h('button', { type: 'submit', class: 'primary' }, 'Run study');
  const blocked = h('span', { class: 'blocked' });
  const presetSelect = h('select', { name: 'preset', 'aria-label': 'study preset' });
  const fieldsNote = h('p', { class: 'muted fields-note' });
  let jsonError = null;
  let studyPresets = [];
  let fieldsKey = null;
  let fieldsSeq = 0;
  // A fresh study gets its first parameter once the base's fields are known.
  let addFirst = false;

  // An edit makes the document the reader's own: no longer the study preset it started from.
  const form = new StudyForm({
    onChange: () => {
      presetSelect.value = '';
      edited(true);
    },
  });

  function updateBlocked() {
    const reasons = [];
    if (jsonError) reasons.push('the JSON is not a study document');
    if (form.invalid.size) reasons.push('a field marked in red is not a valid number');
    submit.disabled = reasons.length > 0;
    blocked.textContent = reasons.length ? `Cannot submit: ${reasons.join(' and ')}.` : '';
  }

  function setJsonError(message) {
    jsonError = message;
    jsonStatus.textContent = message ? `Not a study document: ${message}` : '';
    jsonStatus.classList.toggle('bad', Boolean(message));
    updateBlocked();
  }

  function renderPresetSelect(chosen) {
    replace(
      presetSelect,
      h('option', { value: '', selected: !chosen }, '—'),
      studyPresets.map((n) => h('option', { value: n, selected: n === chosen }, n)),
    );
  }

  /** The numeric fields of the current base, fetched when the base changes. */
  async function loadFields() {
    const { base } = form.doc;
    const key = base?.preset ? `preset:${base.preset}` : JSON.stringify(base ?? null);
    if (key === fieldsKey) return;
    fieldsKey = key;
    const seq = ++fieldsSeq;
    if (!isObject(base)) {
      form.setFields([]);
      fieldsNote.textContent = 'The document has no base scenario.';
      return;
    }
    fieldsNote.textContent = 'Reading the numeric fields of the base…';
    try {
      const res = await studyApi.fields(base.preset ?? base, { signal: ctx.signal });
      if (seq !== fieldsSeq) return;
      const fields = Array.isArray(res) ? res : (res.fields ?? []);
      form.setFields(fields);
      fieldsNote.textContent = `${fields.length} numeric fields of the base can be varied.`;
      if (addFirst && fields.length && !form.doc.parameters?.length) form.addParameter();
      addFirst = false;
    } catch (err) {
      if (err.name === 'AbortError' || seq !== fieldsSeq) return;
      form.setFields([]);
      fieldsNote.textContent = 'The base scenario is not valid, so its fields are not known:';
      const errors = err.problem?.errors ?? [];
      const rest = form.showErrors(
        errors.length
          ? errors.map((e) => ({ ...e, pointer: `/base${e.pointer ?? ''}` }))
          : [{ pointer: '/base', message: err.message }],
      );
      if (rest.length) replace(general, errorBox(err, rest));
    }
  }

  /** After an edit of the form (`fromForm`) or of the JSON. */
  function edited(fromForm) {
    if (fromForm) {
      raw.value = JSON.stringify(form.doc, null, 2);
      setJsonError(null);
    }
    general.replaceChildren();
    form.updateCount();
    updateBlocked();
    saveDraft(form.doc);
    loadFields();
  }

  function load(doc) {
    form.set(doc);
    raw.value = JSON.stringify(doc, null, 2);
    setJsonError(null);
    edited(false);
  }

  raw.addEventListener('input', () => {
    let doc;
    try {
      doc = JSON.parse(raw.value);
    } catch (err) {
      setJsonError(err.message);
      return;
    }
    if (!isObject(doc)) {
      setJsonError('it must be a JSON object');
      return;
    }
    setJsonError(null);
    presetSelect.value = '';
    form.set(doc);
    edited(false);
  });

  presetSelect.addEventListener('change', async () => {
    if (!presetSelect.value) return;
    try {
      load(presetDocument(await studyApi.preset(presetSelect.value, { signal: ctx.signal })));
    } catch (err) {
      if (err.name !== 'AbortError') replace(general, errorBox(err));
    }
  });

  async function send() {
    form.clearErrors();
    general.replaceChildren();
    submit.disabled = true;
    try {
      const study = await studyApi.submit(form.doc, { signal: ctx.signal });
      ctx.navigate(`/studies/${study.id}`);
    } catch (err) {
      if (err.name === 'AbortError') return;
      updateBlocked();
      const errors = (err.problem?.errors ?? []).map((x) =>
        x.sample != null && !/sample/.test(x.message)
          ? { ...x, message: `sample ${x.sample}: ${x.message}` }
          : x,
      );
      const unplaced = form.showErrors(errors);
      replace(
        general,
        errorBox(err, unplaced),
        unplaced.length < errors.length &&
          h('p', { class: 'muted' }, 'The problems with fields of the form are shown beside them.'),
      );
      (form.el.querySelector('.field-error:not(:empty)') ?? general).scrollIntoView({
        block: 'center',
      });
    }
  }

  const page = h(
    'form',
    {
      class: 'new-study',
      novalidate: true,
      onsubmit: (e) => {
        e.preventDefault();
        if (!submit.disabled) send();
      },
    },
    h(
      'div',
      { class: 'page-head' },
      h('h1', {}, 'New study'),
      h('label', { class: 'preset' }, 'Start from study preset ', presetSelect),
    ),
    h(
      'p',
      { class: 'muted' },
      'Every controller of the base runs on every sample (the same plant, start and disturbance ' +
        'for all), so their results are compared pairwise.',
    ),
    fieldsNote,
    h(
      'div',
      { class: 'new-study-layout' },
      form.el,
      h(
        'section',
        { class: 'card json-card' },
        h('h2', {}, 'The study document (exactly what is submitted)'),
        h(
          'p',
          { class: 'muted' },
          'Edits here update the form and the other way round; any field of the document ' +
            '(a whole scenario as the base, too) can be set here.',
        ),
        raw,
        jsonStatus,
      ),
    ),
    general,
    h('div', { class: 'submit-bar' }, submit, blocked),
  );
  replace(ctx.outlet, page);

  try {
    const [studies, scenarios] = await Promise.all([
      studyApi.presets({ signal: ctx.signal }),
      api.presets({ signal: ctx.signal }),
    ]);
    studyPresets = presetNames(studies);
    const scenarioPresets = presetNames(scenarios);
    form.setPresets(scenarioPresets);
    const from = ctx.query.get('from');
    let preset = ctx.query.get('preset');
    let doc = null;
    if (from) {
      doc = structuredClone((await studyApi.get(from, { signal: ctx.signal })).document);
    } else if (preset) {
      doc = presetDocument(await studyApi.preset(preset, { signal: ctx.signal }));
    } else {
      doc = readDraft();
    }
    if (!doc && studyPresets.length) {
      [preset] = studyPresets;
      doc = presetDocument(await studyApi.preset(preset, { signal: ctx.signal }));
    }
    if (!doc) {
      doc = starter(scenarioPresets[0] ?? 'paper-cdc2022');
      addFirst = true;
    }
    renderPresetSelect(preset);
    load(doc);
  } catch (err) {
    if (err.name !== 'AbortError') replace(general, errorBox(err));
  }
}
