// Checks recorded answers against the OpenAPI document with Ajv, for the requests that Prism's
// proxy would refuse before they reach the server (the bad-request suite).
//   usage: node check_answers.mjs OPENAPI.json ANSWERS.jsonl
// Each line of ANSWERS.jsonl: {"method", "url", "status", "headers" (the raw header block(s) as
// curl -D writes them), "body" (text)}. Prints every violation; exits 1 if there is any.
import { readFileSync } from 'node:fs';
import { loadOpenApi } from './openapi.mjs';

const [documentPath, answersPath] = process.argv.slice(2);
const api = loadOpenApi(documentPath);

/** The header fields of the last response in curl's -D output (after any 100 Continue). */
function parseHeaders(raw) {
  const blocks = raw.split(/\r?\n\r?\n/).filter((b) => b.startsWith('HTTP/'));
  const fields = {};
  for (const line of (blocks.at(-1) ?? '').split(/\r?\n/).slice(1)) {
    const colon = line.indexOf(':');
    if (colon > 0) fields[line.slice(0, colon).trim().toLowerCase()] = line.slice(colon + 1).trim();
  }
  return fields;
}

const lines = readFileSync(answersPath, 'utf8').split('\n').filter(Boolean);
const violations = [];
for (const line of lines) {
  const answer = JSON.parse(line);
  const url = new URL(answer.url);
  violations.push(...api.checkAnswer({
    method: answer.method,
    path: url.pathname + url.search,
    status: Number(answer.status),
    headers: parseHeaders(answer.headers),
    body: answer.body,
  }));
}
for (const v of violations) console.log(`violation: ${v}`);
console.log(`${lines.length} answers checked against the OpenAPI document: ${violations.length} violation(s)`);
process.exit(violations.length ? 1 : 0);
