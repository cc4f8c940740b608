// The runs list with three pages of runs: pages and filters as history entries (Back, Forward,
// reload, Newer after a reload), wall-clock time beside simulated time, norms of a run that
// ended early marked with the time they cover, and a selection that stops at the 20 runs a
// comparison holds.
import assert from 'node:assert/strict';
import { before, describe, test } from 'node:test';
import {
  PHONE,
  assertNoHorizontalOverflow,
  browserSuite,
  divergingScenario,
  screenshot,
} from './harness.mjs';

const PAGE = 20;

describe('runs list', () => {
  let server;
  let page;
  let runs; // newest first, as listed
  let failed;

  const suite = browserSuite({}, (p) => {
    page = p;
  });
  before(async () => {
    ({ server } = suite);
    const preset = await server.get('/api/presets/paper-cdc2022');
    const short = { ...preset, simulation: { ...preset.simulation, duration: 0.05 } };
    for (let i = 0; i < 23; i++) await server.runJob({ ...short, name: `short-${i}` });
    [failed] = await server.runJob(divergingScenario(preset));
    assert.equal(failed.status, 'failed');
    runs = (await server.get('/api/runs?limit=200')).runs;
    assert.equal(runs.length, 47);
  });

  const shown = () =>
    page.$$eval('tbody tr[data-run]', (rows) => rows.map((r) => Number(r.dataset.run)));
  /** Waits until the table lists the runs of page `k` (1-based). */
  async function onPage(k) {
    const want = runs.slice((k - 1) * PAGE, k * PAGE).map((r) => r.id);
    await page.waitForFunction(
      (ids) =>
        JSON.stringify(
          [...document.querySelectorAll('tbody tr[data-run]')].map((r) => +r.dataset.run),
        ) === JSON.stringify(ids),
      want,
    );
    assert.equal(await page.locator('[data-page]').getAttribute('data-page'), String(k));
  }
  const older = () => page.getByRole('button', { name: 'Older →' }).click();
  const newer = () => page.getByRole('button', { name: '← Newer' }).click();

  test('each page and each filter is a history entry that reloads as it was', async () => {
    await page.goto(`${server.base}/`);
    await onPage(1);
    await older();
    await onPage(2);
    await older();
    await onPage(3);
    assert.equal((await shown()).length, 7);
    await page.goBack();
    await onPage(2);
    await page.goBack();
    await onPage(1);
    assert.equal(new URL(page.url()).search, '');
    await page.goForward();
    await onPage(2);
    await page.goForward();
    await onPage(3);
    // A reload of the third page shows it, and Newer goes to the second, not the first.
    await page.reload();
    await onPage(3);
    await newer();
    await onPage(2);
    await page.reload();
    await onPage(2);
    await newer();
    await onPage(1);

    // A filter is an entry too: Back undoes it, and the form shows what is filtered.
    await page.selectOption('select[name="status"]', 'failed');
    await page.waitForFunction((id) => {
      const rows = document.querySelectorAll('tbody tr[data-run]');
      return rows.length === 1 && rows[0].dataset.run === String(id);
    }, failed.id);
    await page.fill('input[name="q"]', 'short-2');
    await page.locator('.empty', { hasText: 'No runs match' }).waitFor();
    await page.goBack();
    await page.locator(`tr[data-run="${failed.id}"]`).waitFor();
    assert.equal(await page.inputValue('input[name="q"]'), '');
    assert.equal(await page.inputValue('select[name="status"]'), 'failed');
    await page.goBack();
    await onPage(1);
    assert.equal(await page.inputValue('select[name="status"]'), '');
    await page.goForward();
    await page.locator(`tr[data-run="${failed.id}"]`).waitFor();
    assert.match(page.url(), /status=failed/);
  });

  test('wall-clock time and simulated time are two columns; early ends are marked', async () => {
    await page.setViewportSize({ width: 1400, height: 900 });
    await page.goto(`${server.base}/`);
    await onPage(1);
    const heads = await page.$$eval('table.runs thead th', (ths) => ths.map((th) => th.innerText));
    assert.ok(heads.includes('simulated time') && heads.includes('wall-clock time'), heads.join());
    assert.ok(!heads.includes('duration'));

    const t = failed.error.t_reached;
    const row = page.locator(`tr[data-run="${failed.id}"]`);
    assert.equal(
      await row.locator('td.horizon').innerText(),
      `0–${Number(t.toPrecision(4))} s of 4 s`,
    );
    assert.match(await row.locator('td.horizon').getAttribute('class'), /partial/);
    for (const key of ['e_q', 'e_u', 'tau']) {
      const cell = row.locator(`[data-metric="table1.${key}"]`);
      assert.match(await cell.getAttribute('class'), /partial/);
      const text = await cell.innerText();
      assert.ok(text.startsWith(failed.metrics.table1[key].toFixed(2)), text);
      assert.ok(text.includes(`to ${Number(t.toPrecision(4))} s`), text);
    }
    const complete = page.locator(`tr[data-run="${runs[1].id}"]`);
    assert.equal(await complete.locator('td.horizon').innerText(), '0–0.05 s');
    assert.match(await complete.locator('td.duration').innerText(), /^\d+ ms$/);
    assert.equal(await complete.locator('.partial').count(), 0);
    await screenshot(page, 'runs-partial');

    await page.setViewportSize(PHONE);
    await assertNoHorizontalOverflow(page);
    // Each run is a card there: both times named in it.
    const labels = await row.evaluate((tr) =>
      ['td.horizon', 'td.duration'].map(
        (sel) => getComputedStyle(tr.querySelector(sel), '::before').content,
      ),
    );
    assert.deepEqual(labels, ['"simulated "', '"wall clock "']);
    await screenshot(page, 'runs-partial-phone');
  });

  test('a selection stops at the 20 runs a comparison holds', async () => {
    await page.goto(`${server.base}/`);
    await onPage(1);
    for (const box of await page.locator('tbody input[type="checkbox"]').all()) await box.check();
    const button = page.getByRole('button', { name: /^Compare selected \(20/ });
    assert.match(await button.innerText(), /the most a comparison holds/);
    await older();
    await onPage(2);
    const boxes = page.locator('tbody input[type="checkbox"]');
    assert.equal(await boxes.count(), PAGE);
    for (const box of await boxes.all()) {
      assert.ok(await box.isDisabled());
      assert.match(await box.getAttribute('title'), /at most 20 runs/);
    }
    await newer();
    await onPage(1);
    await page.locator(`tr[data-run="${runs[0].id}"] input[type="checkbox"]`).uncheck();
    await older();
    await onPage(2);
    assert.ok(await boxes.first().isEnabled());
    await boxes.first().check();
    assert.ok(await boxes.nth(1).isDisabled());
    await page.getByRole('button', { name: /^Compare selected \(20/ }).click();
    await page.waitForURL(/\/compare\?runs=/);
    const ids = new URL(page.url()).searchParams.get('runs').split(',').map(Number);
    assert.deepEqual(
      ids.sort((a, b) => a - b),
      [...runs.slice(1, PAGE + 1).map((r) => r.id)].sort((a, b) => a - b),
    );
    await page.locator('h1', { hasText: 'Compare 20 runs' }).waitFor();
  });
});
