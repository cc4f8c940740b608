// The Scenario schema of the OpenAPI document against the server's scenario codec and
// validation, case by case: Ajv and the running server must agree on every case.
//   usage: node scenario_schema.mjs OPENAPI.json NONHOLO BASE-URL PRESETS-DIR
// 1. Every preset validates against the schema.
// 2. The resolved scenario (`nonholo simulate --print-scenario`, the document the server stores
//    and returns) of every preset and of a minimal document per reference type validates, has
//    exactly the properties the schema lists at every level (for the wmr's sizes the Scenario's
//    allOf laid over it; the optional plant-sized members only when given; a described plant's
//    model as its author wrote it), and takes the schema's defaults.
// 3. From the resolved documents, for every field the schema describes: an unknown member in
//    every object, a missing required member, a removed optional member, a wrong type, every
//    numeric bound just outside and just inside (and a non-integer value inside), array sizes
//    one short and one over, enum values and a value outside. Each case is validated by Ajv and
//    POSTed to the server, with an extra unknown top-level member so that nothing is ever
//    stored: the server must answer 422 and report an issue at the case's pointer exactly when
//    Ajv does.
// Prints the cases that disagree; exits 1 if any does.
import { execFileSync } from 'node:child_process';
import { readdirSync, readFileSync } from 'node:fs';
import { isDeepStrictEqual } from 'node:util';
import { loadOpenApi, token } from './openapi.mjs';

const [documentPath, nonholo, base, presetsDir] = process.argv.slice(2);
const api = loadOpenApi(documentPath);
const failures = [];
const fail = (message) => failures.push(message);

/** The schema at `schema`, $ref resolved (a $ref's siblings, e.g. a default, kept). */
function resolve(schema) {
  if (!schema.$ref) return schema;
  const { $ref, ...siblings } = schema;
  return { ...resolve(api.resolve($ref)), ...siblings };
}

const typeOf = (s) => (Array.isArray(s.type) ? s.type[0] : s.type);
const jsonType = (v) => (Array.isArray(v) ? 'array' : v === null ? 'null' : typeof v === 'object' ? 'object' : typeof v);

/** Whether `value` could be of schema `b` (a branch without a discriminator): the JSON type, and
 * for an object its members all listed and its required ones present. */
function fits(b, value) {
  if (typeOf(b) !== jsonType(value)) return false;
  if (typeOf(b) !== 'object') return true;
  return Object.keys(value).every((k) => k in b.properties) && (b.required ?? []).every((k) => k in value);
}

/** The branch of a oneOf that `value` selects (by the discriminator, else the one it fits), or
 * the schema itself. */
function branch(schema, value) {
  const s = resolve(schema);
  if (!s.oneOf) return s;
  const branches = s.oneOf.map(resolve);
  const tag = s.discriminator?.propertyName;
  const chosen = tag ? branches.find((b) => b.properties[tag].const === value?.[tag]) : branches.find((b) => fits(b, value));
  if (!chosen) throw new Error(`no branch for ${JSON.stringify(tag ? value?.[tag] : value)}`);
  return chosen;
}

/** `schema` with `extra` laid over it: `extra`'s keywords replace the schema's, its properties
 * and items recursively, through $refs and into every branch of a oneOf. */
function overlay(schema, extra) {
  const s = resolve(schema);
  if (s.oneOf) return { ...s, oneOf: s.oneOf.map((b) => overlay(b, extra)) };
  const out = { ...s };
  for (const [key, v] of Object.entries(extra)) {
    if (key === 'properties') {
      out.properties = Object.fromEntries(Object.entries(s.properties).map(([k, sub]) => [k, k in v ? overlay(sub, v[k]) : sub]));
    } else if (key === 'items') out.items = overlay(s.items, v);
    else out[key] = v;
  }
  return out;
}

/** The Scenario schema for `doc`: each `allOf` entry's `then` whose `if` holds laid over it (the
 * wmr's exact vector sizes). */
function scenarioFor(doc) {
  let s = resolve(scenarioSchema);
  for (const c of scenarioSchema.allOf ?? []) if (api.ajv.validate(c.if, doc)) s = overlay(s, c.then);
  return s;
}

/** The resolved document, as `nonholo simulate` prints it from the project's top folder (where a
 * described plant's model name is looked up, in data/plants). */
function resolved(doc) {
  const top = `${presetsDir}/../..`;
  return JSON.parse(execFileSync(nonholo, ['simulate', '-', '--print-scenario'], { input: JSON.stringify(doc), cwd: top }));
}

// --- 1 and 2: presets and resolved documents ---------------------------------------------------

const scenarioSchema = api.doc.components.schemas.Scenario;
const presets = readdirSync(presetsDir).filter((f) => f.endsWith('.json')).sort();
const bases = [];
for (const file of presets) {
  const doc = JSON.parse(readFileSync(`${presetsDir}/${file}`, 'utf8'));
  for (const e of api.check('Scenario', doc)) fail(`preset ${file}: ${e.pointer} ${e.message}`);
  bases.push({ name: `resolved ${file}`, doc: resolved(doc) });
}
const referenceTypes = Object.keys(resolve(scenarioSchema.properties.reference).discriminator.mapping);
const controllerTypes = Object.keys(resolve(api.doc.components.schemas.Controller).discriminator.mapping);
// What a reference type needs besides its type (the kinematic one has no shape to default to).
const referenceNeeds = { kinematic: { initial: { x: 0, y: -2, phi: 0 }, velocities: { nu: '2', omega: '1' } } };
for (const type of referenceTypes) {
  const reference = { type, ...referenceNeeds[type] };
  const minimal = { plant: { type: 'wmr' }, reference, controllers: controllerTypes.map((t) => ({ type: t })) };
  bases.push({ name: `resolved minimal ${type}`, doc: resolved(minimal), minimal: true });
}

/** Every property of every object in `value` is in the schema and vice versa; defaults match.
 * A described plant's model is its author's document, validated as it is: not resolved with
 * defaults. */
function checkResolved(name, schema, value, pointer, minimal) {
  if (pointer === '/plant/model') return;
  const s = branch(schema, value);
  if (minimal && 'default' in s && !isDeepStrictEqual(value, s.default)) {
    fail(`${name}: ${pointer} resolves to ${JSON.stringify(value)}, the schema's default is ${JSON.stringify(s.default)}`);
  }
  if (typeOf(s) === 'object' && s.properties) {
    // (An object without properties is a map by name, e.g. reference.initial: Ajv checks it.)
    // Every member the schema lists, except the optional ones without a default that only a
    // plant with more than the robot uses (kj, reference.initial, reference.velocities: an array
    // or a map by name): the resolved document holds those only when given.
    const optional = (k) => {
      const sub = resolve(s.properties[k]);
      return !(s.required ?? []).includes(k) && !('default' in sub) && (typeOf(sub) === 'array' || !sub.properties);
    };
    const have = Object.keys(value).sort();
    const want = Object.keys(s.properties).filter((k) => k in value || !optional(k)).sort();
    if (!isDeepStrictEqual(have, want)) fail(`${name}: ${pointer || '/'} has [${have}], the schema lists [${want}]`);
    for (const key of have) if (s.properties[key]) checkResolved(name, s.properties[key], value[key], `${pointer}/${token(key)}`, minimal);
  } else if (typeOf(s) === 'array' && typeOf(resolve(s.items)) !== 'number') {
    value.forEach((v, i) => checkResolved(name, s.items, v, `${pointer}/${i}`, minimal));
  }
}
for (const { name, doc, minimal } of bases) {
  for (const e of api.check('Scenario', doc)) fail(`${name}: ${e.pointer} ${e.message}`);
  checkResolved(name, scenarioFor(doc), doc, '', minimal);
  if (minimal) {
    for (const [i, c] of doc.controllers.entries()) if (c.label !== c.type) fail(`${name}: /controllers/${i}/label is ${c.label}`);
  }
}

// --- 3: generated cases ---------------------------------------------------------------------------

/** The double next to x towards +inf (up) or -inf. */
function nextDouble(x, up) {
  if (x === 0) return up ? Number.MIN_VALUE : -Number.MIN_VALUE;
  const view = new DataView(new ArrayBuffer(8));
  view.setFloat64(0, x);
  const bits = view.getBigUint64(0);
  view.setBigUint64(0, (x > 0) === up ? bits + 1n : bits - 1n);
  return view.getFloat64(0);
}

/** Values just outside and just inside the bounds of a number schema. */
function numberCases(s) {
  const outside = [], inside = [];
  if ('minimum' in s) outside.push(nextDouble(s.minimum, false)), inside.push(s.minimum);
  if ('exclusiveMinimum' in s) outside.push(s.exclusiveMinimum), inside.push(nextDouble(s.exclusiveMinimum, true));
  if ('maximum' in s) outside.push(nextDouble(s.maximum, true)), inside.push(s.maximum);
  if ('exclusiveMaximum' in s) outside.push(s.exclusiveMaximum), inside.push(nextDouble(s.exclusiveMaximum, false));
  if (s.not && 'const' in s.not) outside.push(s.not.const);
  const lo = s.minimum ?? s.exclusiveMinimum;
  const hi = s.maximum ?? s.exclusiveMaximum;
  if (lo === undefined && hi === undefined) inside.push(-1.5, 1e300);
  else {
    // A value that is no integer, inside the bounds (integer-only fields need type integer).
    const from = lo ?? hi - 1, to = hi ?? from + 1;
    const middle = (from + to) / 2;
    inside.push(!Number.isInteger(middle) ? middle : middle + 0.5 < to ? middle + 0.5 : middle - 0.5);
  }
  return { outside, inside };
}

// Constraints between fields that JSON Schema cannot state (the Simulation schema's description
// names them): a case that changes one of these fields sets its partner alike.
const partners = {
  '/simulation/record_rate': (doc, v) => (doc.simulation.metrics_rate = v),
  '/simulation/metrics_rate': (doc, v) => (doc.simulation.record_rate = v),
};

const cases = [];
/** A case: `change` applied to a copy of `doc`; `valid` says whether the field at `pointer` is. */
function addCase(doc, pointer, what, valid, change) {
  const copy = structuredClone(doc);
  change(copy);
  cases.push({ doc: copy, pointer, what, valid });
}
/** Sets the value at `pointer` (parent object or array, key) in `doc`. */
function setter(pointer, v, remove = false) {
  return (doc) => {
    const keys = pointer.split('/').slice(1).map((t) => t.replaceAll('~1', '/').replaceAll('~0', '~'));
    const last = keys.pop();
    const parent = keys.reduce((at, k) => at[k], doc);
    if (remove) delete parent[last];
    else parent[last] = typeof v === 'function' ? v(parent[last]) : v;
    if (typeof v === 'number') partners[pointer]?.(doc, v);
  };
}

function walk(doc, schema, value, pointer) {
  const s = branch(schema, value);
  const type = typeOf(s);
  if (pointer) addCase(doc, pointer, 'a value of another type', false, setter(pointer, type === 'string' ? 7 : 'text'));
  if (type === 'object') {
    // A map by name (no properties) takes the plant's names, which only the server knows.
    if (s.properties) addCase(doc, `${pointer}/unknown_member`, 'an unknown member', false, setter(`${pointer}/unknown_member`, 1));
    for (const [key, sub] of Object.entries(s.properties ?? {})) {
      const at = `${pointer}/${token(key)}`;
      const required = (s.required ?? []).includes(key);
      addCase(doc, at, required ? 'a required member removed' : 'an optional member removed', !required, setter(at, null, true));
      if (key in value) walk(doc, sub, value[key], at);
    }
  } else if (type === 'array') {
    const sized = (n) => (a) => (n <= a.length ? a.slice(0, n) : [...a, ...Array(n - a.length).fill(a[0])]);
    for (const [n, valid] of [[s.minItems - 1, false], [s.minItems, true], [s.maxItems, true], [s.maxItems + 1, false]]) {
      if (n >= 0) addCase(doc, pointer, `${n} items`, valid, setter(pointer, sized(n)));
    }
    if (typeOf(resolve(s.items)) === 'number') walk(doc, s.items, value[0], `${pointer}/0`);
    else value.forEach((v, i) => walk(doc, s.items, v, `${pointer}/${i}`));
  } else if (type === 'number') {
    const { outside, inside } = numberCases(s);
    for (const v of outside) addCase(doc, pointer, `${v}`, false, setter(pointer, v));
    for (const v of inside) addCase(doc, pointer, `${v}`, true, setter(pointer, v));
  } else if (type === 'string') {
    const values = s.enum ?? ('const' in s ? [] : null);
    if (values) {
      addCase(doc, pointer, 'a value outside the enum', false, setter(pointer, 'no_such_value'));
      for (const v of values) addCase(doc, pointer, v, true, setter(pointer, v));
    } else {
      const n = s.maxLength ?? 5000;
      addCase(doc, pointer, `${n} characters`, true, setter(pointer, 'x'.repeat(n)));
      if ('maxLength' in s) addCase(doc, pointer, `${n + 1} characters`, false, setter(pointer, 'x'.repeat(n + 1)));
    }
  } else if (type === 'boolean') {
    addCase(doc, pointer, `${!value}`, true, setter(pointer, !value));
  }
}
// The first resolved document in full; the others' references (their other types).
const seen = new Set();
for (const [i, { doc }] of bases.entries()) {
  if (i === 0) walk(doc, scenarioFor(doc), doc, '');
  else if (!seen.has(doc.reference.type)) walk(doc, scenarioSchema.properties.reference, doc.reference, '/reference');
  seen.add(doc.reference.type);
}

/** The server's issues for `doc` (POSTed with an unknown top-level member, so never stored). */
async function serverIssues(doc) {
  const res = await fetch(`${base}/api/runs`, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ ...doc, never_stored: true }),
  });
  const body = await res.json();
  const answer = { method: 'POST', path: '/api/runs', status: res.status, headers: Object.fromEntries(res.headers), body: JSON.stringify(body) };
  for (const v of api.checkAnswer(answer)) fail(`answer: ${v}`);
  if (res.status !== 422 || !body.errors?.some((e) => e.pointer === '/never_stored')) {
    throw new Error(`the guarded POST was answered ${res.status}: ${JSON.stringify(body)}`);
  }
  return body.errors;
}

let agreed = 0;
for (const c of cases) {
  const ajv = api.check('Scenario', c.doc);
  const server = await serverIssues(c.doc);
  const under = (p) => p === c.pointer || p.startsWith(c.pointer + '/');
  const ajvSays = c.valid ? ajv.length === 0 : ajv.some((e) => e.pointer === c.pointer);
  const serverSays = c.valid ? !server.some((e) => under(e.pointer)) : server.some((e) => e.pointer === c.pointer);
  if (ajvSays && serverSays) {
    agreed++;
    continue;
  }
  const expected = c.valid ? 'accepted' : 'refused';
  if (!ajvSays) fail(`${c.pointer} = ${c.what}: should be ${expected}; Ajv says ${JSON.stringify(ajv)}`);
  if (!serverSays) fail(`${c.pointer} = ${c.what}: should be ${expected}; the server says ${JSON.stringify(server)}`);
}

for (const f of failures) console.log(`disagreement: ${f}`);
console.log(`${presets.length} presets, ${bases.length} resolved documents, ${cases.length} cases: ` +
  `${agreed} agreed between the schema (Ajv) and the server, ${failures.length} disagreement(s)`);
process.exit(failures.length ? 1 : 0);
