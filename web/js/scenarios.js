// Scenario documents compared by what changes the numbers a run computes: the scenario's name
// and description and the controllers' labels change none, and one controller's run does not
// depend on the other controllers of its job.

/** JSON of `value` with the keys of every object sorted, so that key order does not matter. */
function canonical(value) {
  if (Array.isArray(value)) return `[${value.map(canonical).join(',')}]`;
  if (value && typeof value === 'object') {
    const keys = Object.keys(value).sort();
    return `{${keys.map((k) => `${JSON.stringify(k)}:${canonical(value[k])}`).join(',')}}`;
  }
  return JSON.stringify(value ?? null);
}

/** The shared part of a scenario (all but name, description and controllers), canonical. */
export function sharedNumbers(doc) {
  const { name, description, controllers, ...rest } = doc ?? {};
  return canonical(rest);
}

/** A controller without its label, canonical. */
export function controllerNumbers(controller) {
  const { label, ...rest } = controller ?? {};
  return canonical(rest);
}

/**
 * Whether controller `index` of `scenario` computes what `reference` computes for a controller
 * of the same type: the same shared part, and an equal controller in `reference`.
 */
export function sameRun(scenario, index, reference) {
  const mine = controllerNumbers(scenario?.controllers?.[index]);
  return (
    sharedNumbers(scenario) === sharedNumbers(reference) &&
    (reference?.controllers ?? []).some((c) => controllerNumbers(c) === mine)
  );
}
