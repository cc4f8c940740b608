// The dashboard in a real browser against a real `nonholo serve`: the empty runs list, the
// paper preset submitted from the New run page, an invalid field, a failed run, the runs list
// (filters, live progress, compare selection, delete) and every page at phone width.
import assert from 'node:assert/strict';
import { before, describe, test } from 'node:test';
import {
  PHONE,
  assertFiguresDrawn,
  assertNoHorizontalOverflow,
  figuresReady,
  paperChecked,
  screenshot,
  browserSuite,
} from './harness.mjs';

const PAPER_FIGURES = ['fig2', 'fig3', 'fig4', 'fig5', 'gains'];

describe('dashboard', () => {
  let server;
  let page;
  let watcher;
  const ids = {};

  const suite = browserSuite({}, (p, w) => {
    page = p;
    watcher = w;
  });
  before(async () => {
    ({ server } = suite);
  });

  async function openNewRun(preset = 'paper-cdc2022') {
    await page.goto(`${server.base}/new?preset=${preset}`);
    await page.waitForFunction(
      (name) => document.querySelector('[data-pointer="/name"]')?.value === name,
      preset,
    );
  }

  test('an empty database shows how to start', async () => {
    await page.goto(`${server.base}/`);
    const empty = page.locator('.empty');
    await empty.waitFor();
    assert.match(await empty.innerText(), /No runs yet/);
    assert.equal(await empty.getByRole('link', { name: 'New run' }).getAttribute('href'), '/new');
    await screenshot(page, 'runs-empty');
    // index.html preloads every module the dashboard loads, so they arrive in one round.
    const { loaded, preloaded } = await page.evaluate(() => ({
      loaded: performance
        .getEntriesByType('resource')
        .map((e) => new URL(e.name).pathname)
        .filter((p) => p.startsWith('/js/') && p !== '/js/main.js')
        .sort(),
      preloaded: [...document.querySelectorAll('link[rel="modulepreload"]')]
        .map((l) => new URL(l.href).pathname)
        .sort(),
    }));
    assert.deepEqual(loaded, preloaded);
  });

  test('the paper preset submitted from New run: figures, metrics and the assumption warning', async () => {
    await openNewRun();
    await screenshot(page, 'new-run');
    await page.getByRole('button', { name: 'Run simulation' }).click();
    await page.waitForURL(/\/compare\?runs=\d+,\d+$/);
    const [single, double] = new URL(page.url()).searchParams.get('runs').split(',').map(Number);
    Object.assign(ids, { single, double });

    // The compare view fills in as the runs finish.
    await page.waitForFunction(
      () => document.querySelectorAll('.run-list [data-status="succeeded"]').length === 2,
      null,
      { timeout: 180000 },
    );
    await figuresReady(page);
    await assertFiguresDrawn(page, PAPER_FIGURES);
    for (const id of [single, double]) {
      const run = await server.get(`/api/runs/${id}`);
      assert.equal(run.status, 'succeeded');
      for (const key of ['e_q', 'e_u', 'tau']) {
        const shown = await page
          .locator(`td[data-run="${id}"][data-metric="table1.${key}"]`)
          .innerText();
        assert.equal(shown, run.metrics.table1[key].toFixed(2), `run ${id} ${key}`);
      }
    }
    await paperChecked(page);
    assert.equal(await page.locator('th.paper').count(), 2, 'paper Table I beside each paper run');
    assert.match(
      await page.locator('.assumptions .warning').first().innerText(),
      /Assumption 2 does not hold/,
    );
    await screenshot(page, 'compare-paper');

    // The run view of the single-stage run: the same figures, metrics and the warning.
    await page.locator(`.run-list [data-run="${single}"] a.run-chip`).click();
    await page.waitForURL(new RegExp(`/runs/${single}$`));
    await figuresReady(page);
    await assertFiguresDrawn(page, [...PAPER_FIGURES, 'xi']);
    const warning = page.locator('.assumptions .warning');
    assert.ok(await warning.isVisible());
    assert.match(await warning.innerText(), /Assumption 2 does not hold/);
    const run = await server.get(`/api/runs/${single}`);
    assert.equal(
      await page.locator(`td[data-metric="table1.e_q"]`).innerText(),
      run.metrics.table1.e_q.toFixed(2),
    );
    assert.equal(
      await page.locator('a', { hasText: 'CSV' }).getAttribute('href'),
      `/api/runs/${single}/series?format=csv`,
    );
    await screenshot(page, 'run-single-stage');

    // Reloading a shared URL shows the same page.
    await page.reload();
    await figuresReady(page);
    assert.match(await page.locator('h1').innerText(), new RegExp(`#${single} paper-cdc2022`));
  });

  test('an invalid field is reported beside it and nothing is created', async () => {
    watcher.allow(/HTTP 422 POST .*\/api\/runs$|status of 422/);
    const before = (await server.get('/api/runs?limit=200')).runs.length;
    await openNewRun();
    // The raw JSON editor and the form edit the same document.
    await page.locator('details.advanced summary').click();
    const raw = page.locator('textarea.raw-json');
    const doc = JSON.parse(await raw.inputValue());
    await raw.fill('{"name": ');
    assert.match(await page.locator('.json-status').innerText(), /Not valid JSON/);
    assert.ok(await page.getByRole('button', { name: 'Run simulation' }).isDisabled());
    await raw.fill(JSON.stringify({ ...doc, name: 'edited-as-json' }));
    assert.equal(await page.inputValue('[data-pointer="/name"]'), 'edited-as-json');
    await page.fill('[data-pointer="/nominal/m"]', '-3');
    assert.equal(JSON.parse(await raw.inputValue()).nominal.m, -3);
    await page.getByRole('button', { name: 'Run simulation' }).click();
    const error = page.locator('[data-field="/nominal/m"] .field-error');
    await error.locator('p').waitFor();
    assert.match(await error.innerText(), /\S/);
    assert.equal(
      await page.locator('[data-pointer="/nominal/m"]').getAttribute('aria-invalid'),
      'true',
    );
    assert.match(page.url(), /\/new/);
    assert.equal((await server.get('/api/runs?limit=200')).runs.length, before);
    await screenshot(page, 'new-run-invalid');
  });

  test('a failed run (RK4 at h = 2e-3) shows its reason and what it recorded', async () => {
    await openNewRun();
    await page.fill('[data-pointer="/name"]', 'rk4-h2e-3');
    await page.selectOption('[data-pointer="/simulation/integrator"]', 'rk4');
    await page.fill('[data-pointer="/simulation/dt"]', '0.002');
    await page.uncheck('[data-include="1"]');
    await page.getByRole('button', { name: 'Run simulation' }).click();
    await page.waitForURL(/\/compare\?runs=\d+$/);
    const id = Number(new URL(page.url()).searchParams.get('runs'));
    ids.failed = id;
    await page.locator('.run-list [data-status="failed"]').waitFor({ timeout: 120000 });
    const run = await server.get(`/api/runs/${id}`);
    assert.equal(run.status, 'failed');
    assert.equal(run.scenario.simulation.integrator, 'rk4');

    await page.goto(`${server.base}/runs/${id}`);
    const failure = page.locator('[data-failure]');
    await failure.waitFor();
    const text = await failure.innerText();
    assert.ok(text.includes(run.error.reason), `shows the reason: ${text}`);
    assert.ok(
      text.includes(`t = ${run.error.t_reached.toFixed(4)} s`),
      `shows the time reached: ${text}`,
    );
    if (run.series?.rows > 1) {
      await figuresReady(page);
      await assertFiguresDrawn(page, ['fig2', 'fig4']);
    }
    await screenshot(page, 'run-failed');
  });

  test('the runs list: metrics, filters, live progress, compare selection and delete', async () => {
    // A run submitted now is shown while it runs and updates in place: RK4 at h = 5 us (4
    // million steps) keeps it running for a few seconds.
    const preset = await server.get('/api/presets/long-20s');
    const job = await server.api('/api/runs', {
      method: 'POST',
      body: {
        ...preset,
        name: 'live-progress',
        controllers: [preset.controllers[0]],
        simulation: { ...preset.simulation, integrator: 'rk4', dt: 5e-6 },
      },
    });
    assert.equal(job.status, 202);
    const live = job.body.run_ids[0];
    await page.goto(`${server.base}/`);
    await page.evaluate(() => {
      window.sameDocument = true;
    });
    await page.locator(`tr[data-run="${live}"] progress`).waitFor();
    await screenshot(page, 'runs-live');
    await page
      .locator(`tr[data-run="${live}"][data-status="succeeded"]`)
      .waitFor({ timeout: 180000 });
    assert.ok(await page.evaluate(() => window.sameDocument), 'updated without a reload');

    const runs = (await server.get('/api/runs?limit=200')).runs;
    assert.equal(await page.locator('tbody tr[data-run]').count(), runs.length);
    const single = runs.find((r) => r.id === ids.single);
    assert.equal(
      await page.locator(`tr[data-run="${ids.single}"] [data-metric="table1.tau"]`).innerText(),
      single.metrics.table1.tau.toFixed(2),
    );
    await screenshot(page, 'runs');

    // Filters are part of the URL.
    await page.selectOption('select[name="status"]', 'failed');
    await page.waitForFunction(() =>
      [...document.querySelectorAll('tbody tr[data-run]')].every(
        (tr) => tr.dataset.status === 'failed',
      ),
    );
    assert.match(page.url(), /status=failed/);
    await page.reload();
    await page.locator(`tr[data-run="${ids.failed}"]`).waitFor();
    assert.equal(await page.locator('tbody tr[data-run]').count(), 1);
    await page.selectOption('select[name="status"]', '');
    await page.fill('input[name="q"]', 'live-prog');
    await page.waitForFunction((id) => {
      const rows = document.querySelectorAll('tbody tr[data-run]');
      return rows.length === 1 && rows[0].dataset.run === String(id);
    }, live);
    await page.fill('input[name="q"]', '');
    await page.locator(`tr[data-run="${ids.single}"]`).waitFor();

    // Select two runs and compare them.
    await page.check(`tr[data-run="${ids.single}"] input[type="checkbox"]`);
    await page.check(`tr[data-run="${ids.double}"] input[type="checkbox"]`);
    await page.getByRole('button', { name: 'Compare selected (2)' }).click();
    await page.waitForURL(
      new RegExp(`/compare\\?runs=(${ids.single},${ids.double}|${ids.double},${ids.single})$`),
    );
    await figuresReady(page);
    await page.goBack();

    // Delete asks first.
    await page.locator(`tr[data-run="${ids.failed}"] button`, { hasText: 'Delete' }).click();
    const dialog = page.locator('dialog.confirm');
    assert.match(await dialog.innerText(), new RegExp(`Delete run #${ids.failed}`));
    await dialog.getByRole('button', { name: 'Delete' }).click();
    await page.locator(`tr[data-run="${ids.failed}"]`).waitFor({ state: 'detached' });
    assert.equal((await server.api(`/api/runs/${ids.failed}`)).status, 404);
  });

  test('every page fits a phone screen', async () => {
    await page.setViewportSize(PHONE);
    const pages = [
      ['/', 'runs'],
      ['/new', 'new-run'],
      [`/runs/${ids.single}`, 'run-single-stage'],
      [`/compare?runs=${ids.single},${ids.double}`, 'compare-paper'],
    ];
    for (const [route, name] of pages) {
      await page.goto(server.base + route);
      if (route.startsWith('/runs/') || route.startsWith('/compare')) await figuresReady(page);
      else await page.locator('main h1').waitFor();
      await assertNoHorizontalOverflow(page);
      await screenshot(page, `${name}-phone`);
    }
  });
});
