// The compare view opened directly from its URL, for two 20 s single-stage runs recorded at
// 1 kHz that differ only in the gain K: time to interactive (printed, not judged: timing stays
// out of pass/fail tests), request sizes, legends, the metrics and parameter tables, zoom with
// refetch, and resizing.
import assert from 'node:assert/strict';
import { before, describe, test } from 'node:test';
import {
  PHONE,
  assertFiguresDrawn,
  assertNoHorizontalOverflow,
  figuresReady,
  screenshot,
  browserSuite,
} from './harness.mjs';

const MAX_TRANSFER = 500 * 1000;
const TIME_FIGURES = ['fig2', 'fig3', 'fig4', 'gains', 'xi'];

describe('compare view', () => {
  let server;
  let page;
  let watcher;
  let runs;
  let url;

  const suite = browserSuite({}, (p, w) => {
    page = p;
    watcher = w;
  });
  before(async () => {
    ({ server } = suite);
    const preset = await server.get('/api/presets/long-20s');
    const [single] = preset.controllers;
    assert.equal(preset.simulation.duration, 20);
    assert.equal(preset.simulation.record_rate, 1000);
    const job = await server.api('/api/runs', {
      method: 'POST',
      body: {
        ...preset,
        name: 'gains-20s',
        controllers: [
          { ...single, label: 'single-stage' },
          { ...single, label: 'single-stage', K: [7.25, 72.5] },
        ],
      },
    });
    assert.equal(job.status, 202, JSON.stringify(job.body));
    runs = await Promise.all(job.body.run_ids.map((id) => server.waitForRun(id)));
    for (const run of runs) assert.equal(run.status, 'succeeded', JSON.stringify(run.error));
    url = `${server.base}/compare?runs=${runs.map((r) => r.id).join(',')}`;
  });

  test('becomes interactive (the time is printed) and no request transfers over 500 kB', async () => {
    // As a reader would: the dashboard is open (the browser has started), then the compare URL
    // is opened. Three navigations, all printed with their median.
    await page.goto(`${server.base}/`);
    await page.locator('tbody tr[data-run]').first().waitFor();
    const times = [];
    let entries = [];
    for (let i = 0; i < 3; i++) {
      await page.goto(`${url}${i ? `&visit=${i}` : ''}`);
      await figuresReady(page);
      const measured = await page.evaluate(() => ({
        interactive: performance.getEntriesByName('nonholo:figures-ready')[0].startTime,
        entries: [
          ...performance.getEntriesByType('navigation'),
          ...performance.getEntriesByType('resource'),
        ].map((e) => ({ url: e.name, transfer: e.transferSize, body: e.decodedBodySize })),
      }));
      times.push(measured.interactive);
      if (i === 0) ({ entries } = measured);
    }
    const median = [...times].sort((a, b) => a - b)[1];
    const size = (e) => Math.max(e.transfer, e.body);
    const largest = entries.reduce((a, b) => (size(b) > size(a) ? b : a));
    console.log(
      `compare page, two 20 s runs at 1 kHz: interactive ${times.map((t) => t.toFixed(0)).join(', ')} ms ` +
        `after navigation (median ${median.toFixed(0)} ms); ${entries.length} requests; the largest ` +
        `${largest.transfer} bytes transferred, ${largest.body} decoded (${largest.url.replace(server.base, '')})`,
    );
    for (const e of entries)
      assert.ok(size(e) <= MAX_TRANSFER, `${e.url}: ${e.transfer} / ${e.body} bytes`);
  });

  test('names both runs in the one legend of each figure and the metrics table; shows only the differing gains', async () => {
    await page.goto(url);
    await figuresReady(page);
    await assertFiguresDrawn(page, [...TIME_FIGURES, 'fig5']);
    const legends = await page.$$eval('.figures [data-legend]', (ls) => ls.map((l) => l.innerText));
    assert.equal(legends.length, 6, 'one legend per figure: five of time charts and the path');
    for (const legend of legends) {
      for (const run of runs)
        assert.ok(legend.includes(`#${run.id} gains-20s · single-stage`), legend);
    }
    for (const run of runs) {
      assert.equal(await page.locator(`table.metrics th[data-run="${run.id}"]`).count(), 1);
      assert.equal(
        await page
          .locator(`table.metrics td[data-run="${run.id}"][data-metric="table1.e_q"]`)
          .innerText(),
        run.metrics.table1.e_q.toFixed(2),
      );
    }
    const pointers = () =>
      page.$$eval('table.parameters tbody tr[data-pointer]', (rows) =>
        rows.map((r) => r.dataset.pointer),
      );
    assert.deepEqual(await pointers(), ['/controller/K/0', '/controller/K/1']);
    const values = await page.$$eval(
      'table.parameters tr[data-pointer="/controller/K/0"] td',
      (tds) => tds.map((td) => td.innerText),
    );
    assert.deepEqual(values, ['14.5', '7.25']);
    await screenshot(page, 'compare-gains');
    await page.check('input[name="all-parameters"]');
    const all = await pointers();
    assert.ok(all.includes('/plant/m') && all.length > 30, `all parameters: ${all.length}`);
  });

  test('dragging zooms every time chart and fetches full detail; double-click resets', async () => {
    await page.goto(url);
    await figuresReady(page);
    const over = page.locator('[data-figure="fig2"] .u-over').first();
    const box = await over.boundingBox();
    const zoomed = [];
    page.on('response', async (r) => {
      if (/\/series\?.*t0=/.test(r.url())) zoomed.push(await r.json());
    });
    const y = box.y + box.height / 2;
    await page.mouse.move(box.x + 0.2 * box.width, y);
    await page.mouse.down();
    await page.mouse.move(box.x + 0.215 * box.width, y, { steps: 4 });
    await page.mouse.up();
    await page.waitForFunction(() => document.querySelector('.figures').dataset.range);
    const [t0, t1] = (await page.locator('.figures').getAttribute('data-range'))
      .split(',')
      .map(Number);
    assert.ok(t0 > 3 && t1 < 5 && t1 > t0, `zoomed to [${t0}, ${t1}]`);
    // Every time figure refetches each run for the range, at full detail this narrow.
    await page.waitForFunction(
      (n) =>
        performance.getEntriesByType('resource').filter((e) => /\/series\?.*t0=/.test(e.name))
          .length >= n,
      TIME_FIGURES.length * runs.length,
    );
    await figuresReady(page);
    assert.ok(zoomed.length >= TIME_FIGURES.length * runs.length);
    assert.ok(
      zoomed.every((res) => res.decimated === false && res.t0 >= t0 - 1e-3 && res.t1 <= t1 + 1e-3),
    );
    await screenshot(page, 'compare-zoomed');

    await over.dblclick();
    await page.waitForFunction(() => !document.querySelector('.figures').dataset.range);
  });

  test('charts follow the window down to phone width', async () => {
    await page.goto(url);
    await figuresReady(page);
    const wide = await page
      .locator('[data-figure="fig3"] canvas')
      .first()
      .evaluate((c) => c.clientWidth);
    await page.setViewportSize(PHONE);
    await page.waitForFunction((w) => {
      const c = document.querySelector('[data-figure="fig3"] canvas');
      return c.clientWidth < w && c.getBoundingClientRect().right <= window.innerWidth;
    }, wide);
    await assertNoHorizontalOverflow(page);
    await assertFiguresDrawn(page, ['fig3', 'fig5']);
    await screenshot(page, 'compare-gains-phone');
  });
});
