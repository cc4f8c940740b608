// Small interface pieces shared by pages: error boxes and the confirmation dialog.
import { h } from './dom.js';

/**
 * An error box for an ApiError (problem+json) or any other error; `errors` are the field
 * problems to list (all of them unless given).
 */
export function errorBox(err, errors = err.problem?.errors ?? []) {
  const p = err.problem;
  return h(
    'div',
    { class: 'error-box', role: 'alert' },
    h('strong', {}, p?.title || 'Something went wrong'),
    (p?.detail || !p) && h('p', {}, p?.detail || err.message),
    errors.length > 0 &&
      h(
        'ul',
        {},
        errors.map((e) => h('li', {}, e.pointer && h('code', {}, e.pointer), ' ', e.message)),
      ),
  );
}

/** A modal yes/no question; resolves true when the reader confirms. */
export function confirmDialog(question, detail, confirmLabel) {
  return new Promise((resolve) => {
    const dialog = h(
      'dialog',
      { class: 'confirm' },
      h(
        'form',
        { method: 'dialog' },
        h('p', { class: 'question' }, question),
        detail && h('p', { class: 'muted' }, detail),
        h(
          'div',
          { class: 'actions' },
          h('button', { value: 'cancel', type: 'submit' }, 'Cancel'),
          h('button', { value: 'confirm', type: 'submit', class: 'danger' }, confirmLabel),
        ),
      ),
    );
    dialog.addEventListener('close', () => {
      resolve(dialog.returnValue === 'confirm');
      dialog.remove();
    });
    document.body.append(dialog);
    dialog.showModal();
  });
}

/**
 * Repeats `step` every `ms` milliseconds for as long as it resolves true, until the page is
 * left; errors other than an abort go to `onError`. Returns a function that runs `step` now
 * and restarts the schedule from there.
 */
export function poll(ctx, ms, step, onError) {
  let timer = null;
  let generation = 0;
  const tick = async () => {
    const mine = ++generation;
    clearTimeout(timer);
    try {
      const again = await step();
      if (again && mine === generation && !ctx.signal.aborted) timer = setTimeout(tick, ms);
    } catch (err) {
      if (err.name !== 'AbortError') onError(err);
    }
  };
  ctx.onLeave(() => clearTimeout(timer));
  return tick;
}
