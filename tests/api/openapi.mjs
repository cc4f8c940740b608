// The OpenAPI document as a validator for the API tests: its schemas compiled by Ajv (OpenAPI
// 3.1 schemas are JSON Schema 2020-12), and the check of one answer against the operation it
// belongs to (status documented, media type, body, headers).
import Ajv2020 from 'ajv/dist/2020.js';
import addFormats from 'ajv-formats';
import { readFileSync } from 'node:fs';

const BASE = 'https://nonholo.invalid/openapi.json';
// Members of the OpenAPI document that are not JSON Schema keywords; Ajv reaches the schemas
// under them through JSON pointers only.
const DOCUMENT_MEMBERS = ['openapi', 'info', 'servers', 'security', 'tags', 'paths', 'components'];

/** JSON pointer token (RFC 6901). */
export const token = (key) => String(key).replaceAll('~', '~0').replaceAll('/', '~1');

/** Where each Ajv error points in the instance: the member a `required`, `additionalProperties`
 * or `discriminator` error is about, otherwise the value itself. */
export function errorPointers(errors) {
  return (errors ?? []).map((e) => {
    const p = e.params ?? {};
    const member = p.missingProperty ?? p.additionalProperty ?? (e.keyword === 'discriminator' ? p.tag : undefined);
    return { pointer: e.instancePath + (member === undefined ? '' : '/' + token(member)), message: e.message };
  });
}

export class OpenApi {
  /** @param {object} doc the OpenAPI document (parsed JSON) */
  constructor(doc) {
    this.doc = doc;
    const copy = structuredClone(doc);
    // Ajv takes the discriminator without its mapping; check here that the mapping names, for
    // each value, the branch whose `type` is that constant.
    for (const [name, schema] of Object.entries(copy.components.schemas)) {
      const mapping = schema.discriminator?.mapping;
      if (!mapping) continue;
      for (const [value, ref] of Object.entries(mapping)) {
        const branch = this.resolve(ref);
        const tag = branch.properties?.[schema.discriminator.propertyName];
        if (tag?.const !== value) throw new Error(`${name}: mapping ${value} -> ${ref} has another const`);
      }
      if (Object.keys(mapping).length !== schema.oneOf.length) throw new Error(`${name}: mapping is not every branch`);
      delete schema.discriminator.mapping;
    }
    this.ajv = new Ajv2020({ strict: true, allErrors: true, discriminator: true });
    addFormats(this.ajv);
    for (const member of DOCUMENT_MEMBERS) this.ajv.addKeyword(member);
    this.ajv.addSchema({ ...copy, $id: BASE });
    this.compiled = new Map();
  }

  /** The value at a local reference "#/a/b" of the document. */
  resolve(ref) {
    if (!ref.startsWith('#/')) throw new Error(`not a local reference: ${ref}`);
    let at = this.doc;
    for (const t of ref.slice(2).split('/')) at = at?.[t.replaceAll('~1', '/').replaceAll('~0', '~')];
    if (at === undefined) throw new Error(`unresolved reference ${ref}`);
    return at;
  }

  /** The compiled validator of the schema at JSON pointer `pointer` of the document. */
  validator(pointer) {
    if (!this.compiled.has(pointer)) this.compiled.set(pointer, this.ajv.compile({ $ref: BASE + '#' + pointer }));
    return this.compiled.get(pointer);
  }

  /** Validates `value` against components/schemas/`name`; returns the errors (empty: valid). */
  check(name, value) {
    const validate = this.validator('/components/schemas/' + token(name));
    return validate(value) ? [] : errorPointers(validate.errors);
  }

  /**
   * The operation of METHOD and a concrete path (no query), or null: {template, operation}. As
   * OpenAPI says, a concrete path matches before a templated one (POST /api/plants/check is not
   * /api/plants/{name}); of the templates that match, the first with an operation for METHOD.
   */
  operation(method, path) {
    const have = path.split('/');
    const templated = (template) => template.split('/').filter((w) => /^\{.+\}$/.test(w)).length;
    const found = Object.entries(this.doc.paths)
      .filter(([template]) => {
        const want = template.split('/');
        return want.length === have.length && want.every((w, i) =>
          w === '{name}' ? /^[A-Za-z0-9_-]+$/.test(have[i])
            : /^\{.+\}$/.test(w) ? /^[0-9]{1,18}$/.test(have[i]) // {id}, {k}: as the server matches them
            : w === have[i]);
      })
      .sort(([a], [b]) => templated(a) - templated(b))
      .map(([template, item]) => ({ template, operation: item[method.toLowerCase()] ?? null }));
    if (found.length === 0) return null;
    return found.find((f) => f.operation) ?? found[0];
  }

  /**
   * Checks one answer: {method, path (may carry a query), status, headers (lower-case names),
   * body (text)}. Returns the violations (empty: it conforms). Outside the document, an answer
   * must be a problem document: 404 for an unknown /api path, 405 for a method the document does
   * not list on a path, 404 or 405 for the dashboard's (read-only) files.
   */
  checkAnswer({ method, path, status, headers, body }) {
    const where = `${method} ${path} -> ${status}`;
    const type = (headers['content-type'] ?? '').split(';')[0].trim().toLowerCase();
    const found = this.operation(method === 'HEAD' ? 'GET' : method, path.split('?')[0]);
    if (!found?.operation) {
      const api = path === '/api' || path.startsWith('/api/');
      const expected = found ? [405] : api ? [404] : [404, 405];
      if (!expected.includes(status)) return [`${where}: not an operation of the document, so ${expected} is expected`];
      if (type !== 'application/problem+json') return [`${where}: not a problem document (${type})`];
      return this.checkBody(where, '/components/schemas/Problem', body, status);
    }
    let response = found.operation.responses[String(status)];
    let pointer = `/paths/${token(found.template)}/${method.toLowerCase()}/responses/${status}`;
    if (!response) return [`${where}: status ${status} is not documented for ${method} ${found.template}`];
    if (response.$ref) {
      pointer = response.$ref.slice(1);
      response = this.resolve(response.$ref);
    }
    const violations = [];
    for (const [name, header] of Object.entries(response.headers ?? {})) {
      const value = headers[name.toLowerCase()];
      if (value === undefined) continue;
      const schema = header.$ref ? this.resolve(header.$ref).schema : header.schema;
      const validate = this.ajv.compile(schema);
      if (!validate(value)) violations.push(`${where}: header ${name}: ${value} ${validate.errors[0].message}`);
    }
    if (!response.content) {
      if (method !== 'HEAD' && body.length > 0) violations.push(`${where}: a body where the document has none`);
      return violations;
    }
    if (!response.content[type]) return [...violations, `${where}: media type ${type} is not documented`];
    if (method === 'HEAD') return violations;
    return [...violations, ...this.checkBody(where, `${pointer}/content/${token(type)}/schema`, body, status, type)];
  }

  checkBody(where, schemaPointer, body, status, type = 'application/json') {
    let value = body;
    if (type.endsWith('json')) {
      try {
        value = JSON.parse(body);
      } catch (e) {
        return [`${where}: the body is not JSON: ${e.message}`];
      }
      if (type === 'application/problem+json' && value.status !== status) {
        return [`${where}: the problem's status is ${value.status}`];
      }
    }
    const validate = this.validator(schemaPointer);
    if (validate(value)) return [];
    return errorPointers(validate.errors).map((e) => `${where}: ${e.pointer || '(body)'} ${e.message}`);
  }
}

/** The document in file `path`. */
export function loadOpenApi(path) {
  return new OpenApi(JSON.parse(readFileSync(path, 'utf8')));
}
