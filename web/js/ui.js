// Small interface pieces shared by pages: error boxes, dialogs (confirmation, access token).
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

/**
 * A modal dialog of `content` (nodes) and two buttons; resolves to `result(dialog)` when the
 * reader presses `confirmLabel`, to null otherwise (Cancel, Escape).
 */
function modal(content, confirmLabel, { danger = false, result = () => true } = {}) {
  return new Promise((resolve) => {
    const dialog = h(
      'dialog',
      { class: 'confirm' },
      h(
        'form',
        { method: 'dialog' },
        content,
        h(
          'div',
          { class: 'actions' },
          h('button', { value: 'cancel', type: 'submit', formnovalidate: true }, 'Cancel'),
          h(
            'button',
            { value: 'confirm', type: 'submit', class: danger ? 'danger' : 'primary' },
            confirmLabel,
          ),
        ),
      ),
    );
    dialog.addEventListener('close', () => {
      resolve(dialog.returnValue === 'confirm' ? result(dialog) : null);
      dialog.remove();
    });
    document.body.append(dialog);
    dialog.showModal();
  });
}

/** A modal yes/no question; resolves true when the reader confirms. */
export async function confirmDialog(question, detail, confirmLabel) {
  const content = [
    h('p', { class: 'question' }, question),
    detail && h('p', { class: 'muted' }, detail),
  ];
  return (await modal(content, confirmLabel, { danger: true })) === true;
}

/**
 * Asks for the access token of a server started with --token; `refused` says that the last
 * one was wrong. Resolves to the token, or null.
 */
export function tokenDialog({ refused }) {
  const input = h('input', {
    type: 'password',
    name: 'token',
    required: true,
    autocomplete: 'off',
    'aria-label': 'access token',
  });
  const content = [
    h(
      'p',
      { class: 'question' },
      refused ? 'The server refused that access token' : 'This server needs its access token',
    ),
    refused &&
      h(
        'p',
        { class: 'warning', role: 'alert' },
        'HTTP 401: the token sent is not the one the server was started with. Enter it again.',
      ),
    h(
      'p',
      { class: 'muted' },
      'It was started with --token (or NONHOLO_TOKEN): submitting, cancelling and deleting ' +
        'need that token. It is kept for this tab only, until you close it.',
    ),
    h('label', { class: 'token-field' }, 'Token ', input),
  ];
  return modal(content, 'Send', { result: () => input.value.trim() || null });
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
