// One legend for a group of charts (a figure, a page): a row per series with its line style
// and name, and, when it has value columns, the values under the cursor with their units.
// Pressing a row hides or shows that series wherever the owner draws it.
import { swatch } from './colors.js';
import { h } from './dom.js';

/** Rows of one legend table; more rows are split into tables side by side. */
const ROWS_PER_TABLE = 8;

export class Legend {
  /**
   * @param rows [{label, style: {color, dash}, width?, title?}] one per series, in order
   * @param columns [{label, unit?}] the quantities whose values are shown (none: names only)
   * @param onToggle (rowIndex, shown) => void, called when a row is pressed
   */
  constructor({ rows, columns = [], onToggle }) {
    this.onToggle = onToggle;
    this.shown = rows.map(() => true);
    this.values = rows.map(() => columns.map(() => h('td', { class: 'value' })));
    const name = (row, i) =>
      h(
        'button',
        {
          type: 'button',
          class: 'legend-name',
          title: `${row.title ?? row.label} (press to hide or show)`,
          'aria-pressed': 'true',
          onclick: (e) => this.toggle(i, e.currentTarget),
        },
        swatch(row.style, { width: row.width }),
        h('span', { class: 'legend-label' }, row.label),
      );
    if (!columns.length) {
      this.el = h(
        'ul',
        { class: 'legend legend-names', 'data-legend': true },
        rows.map((row, i) => h('li', { 'data-row': i }, name(row, i))),
      );
      return;
    }
    // Many runs: the rows in several tables side by side where there is room (one below the
    // other on a phone), each with the column heads, so that a legend stays low.
    const tables = Math.ceil(rows.length / ROWS_PER_TABLE);
    const size = Math.ceil(rows.length / tables);
    this.cursors = [];
    this.el = h(
      'div',
      { class: 'legend-wrap', 'data-legend': true },
      Array.from({ length: tables }, (_, k) => {
        const cursor = h('span', { class: 'legend-cursor', title: 'the values under the cursor' });
        this.cursors.push(cursor);
        return h(
          'table',
          { class: 'legend' },
          h(
            'thead',
            {},
            h(
              'tr',
              {},
              h('th', { scope: 'col', class: 'legend-head' }, cursor),
              columns.map((c) =>
                h(
                  'th',
                  { scope: 'col', class: 'value' },
                  c.unit ? `${c.label} (${c.unit})` : c.label,
                ),
              ),
            ),
          ),
          h(
            'tbody',
            {},
            rows.slice(k * size, (k + 1) * size).map((row, j) => {
              const i = k * size + j;
              return h(
                'tr',
                { 'data-row': i },
                h('th', { scope: 'row' }, name(row, i)),
                this.values[i],
              );
            }),
          ),
        );
      }),
    );
    this.setCursor(null);
  }

  toggle(i, button) {
    this.shown[i] = !this.shown[i];
    button.setAttribute('aria-pressed', String(this.shown[i]));
    button.closest('[data-row]').classList.toggle('off', !this.shown[i]);
    this.onToggle?.(i, this.shown[i]);
  }

  /** What the values are read at ("t = 1.250 s"), or null when the cursor is on no chart. */
  setCursor(text) {
    for (const cursor of this.cursors) {
      cursor.textContent = text ?? 't = —';
      cursor.classList.toggle('muted', text == null);
    }
  }

  /** Marks the cell of row `row` in column `column` as a quantity that series does not have. */
  setAbsent(row, column) {
    const cell = this.values[row][column];
    cell.textContent = 'not recorded';
    cell.classList.add('absent');
  }

  /** Shows `text` as the value of row `row` in column `column` ('' clears it). */
  setValue(row, column, text) {
    this.values[row][column].textContent = text;
  }
}
