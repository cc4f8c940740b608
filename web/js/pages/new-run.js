// New run ("/new?preset=NAME"): start from a preset, change the common parameters in the form
// or anything in the raw JSON, submit; validation errors appear beside the fields they name.
// A successful submission opens the compare view of the new runs.
import { api } from '../api.js';
import { h, replace } from '../dom.js';
import { ScenarioForm } from '../scenario-form.js';
import { errorBox } from '../ui.js';

const presetName = (p) => (typeof p === 'string' ? p : p.name);

export async function newRunPage(ctx) {
  const general = h('div');
  const jsonStatus = h('p', { class: 'json-status' });
  const raw = h('textarea', {
    class: 'raw-json',
    spellcheck: 'false',
    rows: 24,
    'aria-label': 'scenario JSON',
  });
  const submit = h('button', { type: 'submit', class: 'primary' }, 'Run simulation');
  const presetSelect = h('select', { name: 'preset', 'aria-label': 'preset' });
  const description = h('p', { class: 'muted' });
  let jsonValid = true;

  const form = new ScenarioForm({
    onChange: () => {
      raw.value = JSON.stringify(form.scenario(), null, 2);
      setJsonValid(true);
    },
  });

  function setJsonValid(ok, message) {
    jsonValid = ok;
    submit.disabled = !ok;
    jsonStatus.textContent = ok ? '' : `Not valid JSON: ${message}`;
    jsonStatus.classList.toggle('bad', !ok);
  }

  function load(doc) {
    form.set(doc);
    raw.value = JSON.stringify(form.scenario(), null, 2);
    description.textContent = doc.description ?? '';
    setJsonValid(true);
    general.replaceChildren();
  }

  raw.addEventListener('input', () => {
    try {
      form.set(JSON.parse(raw.value));
      setJsonValid(true);
    } catch (err) {
      setJsonValid(false, err.message);
    }
  });

  async function choosePreset(name) {
    try {
      const res = await api.preset(name, { signal: ctx.signal });
      load(res.scenario ?? res);
      ctx.replaceQuery({ preset: name });
    } catch (err) {
      if (err.name !== 'AbortError') replace(general, errorBox(err));
    }
  }
  presetSelect.addEventListener('change', () => choosePreset(presetSelect.value));

  const page = h(
    'form',
    {
      class: 'new-run',
      novalidate: true,
      onsubmit: async (e) => {
        e.preventDefault();
        if (!jsonValid) return;
        form.clearErrors();
        general.replaceChildren();
        submit.disabled = true;
        try {
          const job = await api.submit(form.scenario(), { signal: ctx.signal });
          ctx.navigate(job.compare ?? `/compare?runs=${job.run_ids.join(',')}`);
        } catch (err) {
          if (err.name === 'AbortError') return;
          submit.disabled = false;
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
      h('span', { class: 'muted' }, 'One run per controller; you will see them side by side.'),
    ),
  );
  replace(ctx.outlet, page);

  try {
    const res = await api.presets({ signal: ctx.signal });
    const names = (Array.isArray(res) ? res : (res.presets ?? [])).map(presetName);
    const wanted = names.includes(ctx.query.get('preset')) ? ctx.query.get('preset') : names[0];
    presetSelect.replaceChildren(
      ...names.map((n) => h('option', { value: n, selected: n === wanted }, n)),
    );
    if (wanted) await choosePreset(wanted);
  } catch (err) {
    if (err.name !== 'AbortError') replace(general, errorBox(err));
  }
}
