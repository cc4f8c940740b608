// Number fields that never guess: what is typed is a decimal number ("2.5", "-3", "1e-3") or it
// is shown as invalid, with what is wrong, and the owner blocks submitting. (A browser's
// type="number" field reports "1e" as empty, and some locales read "2,5" as 25.)
import { h } from './dom.js';

const NUMBER = /^[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$/i;

/**
 * Reads a number field's text: {value} for a number, {value: undefined} for an empty field
 * (the owner's default applies), {error} for anything else.
 */
export function parseNumber(text) {
  const t = String(text ?? '').trim();
  if (t === '') return { value: undefined };
  if (/^[+-]?\d*,\d+$/.test(t)) {
    return { error: `“${t}”: write the decimal point as a point, e.g. ${t.replace(',', '.')}` };
  }
  if (!NUMBER.test(t)) {
    return { error: `“${t}” is not a number: write e.g. 2.5, -3 or 1e-3` };
  }
  const value = Number(t);
  if (!Number.isFinite(value)) return { error: `“${t}” is too large` };
  return { value };
}

/**
 * `result` of parseNumber checked against the bounds `min` and `max` (strings, when given: a
 * described plant's parameter's): {error} naming the bound a number breaks.
 */
function withinBounds(result, { min, max }) {
  const { value } = result;
  if (value === undefined) return result;
  if (min != null && value < Number(min)) {
    return { error: `must be at least ${min} (got ${value})` };
  }
  if (max != null && value > Number(max)) {
    return { error: `must be at most ${max} (got ${value})` };
  }
  return result;
}

/**
 * A text input for a number: `value` its initial number (or text), `label` its accessible name,
 * `attrs` more attributes (data-pointer, placeholder...). `check(input)` validates it.
 */
export function numberInput(value, label, attrs = {}) {
  return h('input', {
    type: 'text',
    autocomplete: 'off',
    spellcheck: 'false',
    value: value ?? '',
    'aria-label': label,
    'data-number': true,
    ...attrs,
  });
}

/**
 * Validates a number input made by numberInput: marks it invalid (aria-invalid, the
 * constraint-validation message) or valid, and returns parseNumber's result.
 */
export function checkNumber(input) {
  const result = withinBounds(parseNumber(input.value), input.dataset);
  input.setCustomValidity(result.error ?? '');
  if (result.error) input.setAttribute('aria-invalid', 'true');
  else input.removeAttribute('aria-invalid');
  return result;
}
