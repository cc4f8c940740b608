// Where each value of a JSON text is: the JSON pointer of every value with its offsets in the
// text, so that an error the server reports at a pointer (and a column inside an expression
// string) can be shown at its place in the text the reader wrote.

const escapeToken = (key) => key.replaceAll('~', '~0').replaceAll('/', '~1');

/**
 * Map pointer -> {start, end} (offsets of the value's first character and one past its last)
 * of every value of `text`, which must be valid JSON (JSON.parse accepts it).
 */
export function locate(text) {
  const places = new Map();
  let i = 0;
  const space = () => {
    while (/\s/.test(text[i] ?? '')) i++;
  };
  const string = () => {
    const start = i++;
    while (text[i] !== '"') i += text[i] === '\\' ? 2 : 1;
    i++;
    return JSON.parse(text.slice(start, i));
  };
  const value = (pointer) => {
    space();
    const start = i;
    const c = text[i];
    if (c === '{') {
      i++;
      space();
      while (text[i] !== '}') {
        const key = string();
        space();
        i++; // ':'
        value(`${pointer}/${escapeToken(key)}`);
        space();
        if (text[i] === ',') i++;
        space();
      }
      i++;
    } else if (c === '[') {
      i++;
      space();
      for (let k = 0; text[i] !== ']'; k++) {
        value(`${pointer}/${k}`);
        space();
        if (text[i] === ',') i++;
        space();
      }
      i++;
    } else if (c === '"') {
      string();
    } else {
      while (i < text.length && !/[\s,\]}]/.test(text[i])) i++;
    }
    places.set(pointer, { start, end: i });
  };
  value('');
  return places;
}

/** {line, column} (both from 1) of offset `offset` of `text`. */
export function lineColumn(text, offset) {
  const before = text.slice(0, offset);
  const line = before.split('\n').length;
  return { line, column: offset - before.lastIndexOf('\n') };
}

/** The pointer prefix of a description inlined in a scenario, as a check of one may name it. */
const INLINE = /^\/plant\/model(?=\/|$)/;

/** The column (from 1) inside the expression that an error names, or null. */
function expressionColumn(error) {
  if (Number.isInteger(error.column)) return error.column;
  const m = /\bcolumn (\d+)/.exec(error.message ?? '');
  return m ? Number(m[1]) : null;
}

/**
 * Where in `text` (whose values are at `places`, from locate) `error` is: {offset, end, line,
 * column, pointer} for the deepest value its pointer names; inside a string at the expression's
 * column when the error gives one.
 */
export function errorPlace(text, places, error) {
  const pointer = (error.pointer ?? '').replace(INLINE, '');
  let p = pointer;
  while (p && !places.has(p)) p = p.slice(0, p.lastIndexOf('/'));
  const place = places.get(p) ?? { start: 0, end: 0 };
  const column = p === pointer && text[place.start] === '"' ? expressionColumn(error) : null;
  const offset = column == null ? place.start : Math.min(place.start + column, place.end - 1);
  return { offset, end: place.end, pointer, ...lineColumn(text, offset) };
}
