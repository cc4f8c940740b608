// The study pages in a real browser against a real `nonholo serve`: the studies list, the New
// study page (form and JSON in sync, errors beside the fields), small real studies run to
// completion and their views (every chart drawn, failed samples marked), the click-through
// from a sample to the compare view of its re-simulated runs, and the page of a 10,000-sample
// study (live while it runs; its time to interactive printed, every response under 1 MB).
import assert from 'node:assert/strict';
import { after, before, beforeEach, describe, test } from 'node:test';
import {
  PHONE,
  assertFiguresDrawn,
  assertNoHorizontalOverflow,
  launchBrowser,
  screenshot,
  sleep,
  waitForStudy as waitForStudyOf,
  startServer,
  watchedPagePerTest,
} from './harness.mjs';

const DESKTOP = { width: 1400, height: 900 };
const MAX_RESPONSE = 1000 * 1000;
const TABLE1 = ['e_q.table_norm', 'e_u.table_norm', 'tau.table_norm'];

describe('study pages', () => {
  let server;
  let browser;
  let page;
  let watcher;
  /** The paper scenario over a short horizon: a sample's two runs take milliseconds. */
  let base;
  const studies = {};

  const waitForStudy = (id, timeoutMs) => waitForStudyOf(server, id, timeoutMs);

  async function submitStudy(doc) {
    const res = await server.api('/api/studies', { method: 'POST', body: doc });
    assert.equal(res.status, 202, JSON.stringify(res.body));
    return res.body.id;
  }

  /** Scrolls through the page so that every lazily fetched chart comes into view. */
  async function scrollThrough() {
    const height = await page.evaluate(() => document.documentElement.scrollHeight);
    for (let y = 0; y < height; y += 500) {
      await page.evaluate((top) => window.scrollTo(0, top), y);
      await sleep(30);
    }
    await page.waitForFunction(() =>
      [...document.querySelectorAll('.chart.scatter')].every((c) => c.dataset.loaded === 'true'),
    );
    await page.evaluate(() => window.scrollTo(0, 0));
  }

  async function openStudy(id) {
    await page.goto(`${server.base}/studies/${id}`);
    await page.waitForSelector('.study-view[data-ready="true"]');
  }

  before(async () => {
    server = await startServer();
    browser = await launchBrowser();
    const preset = await server.get('/api/presets/paper-cdc2022');
    base = {
      ...preset,
      simulation: { ...preset.simulation, duration: 1, metrics_rate: 1000, record_rate: 200 },
    };
  });
  after(async () => {
    await browser?.close();
    await server?.stop();
  });
  watchedPagePerTest(
    () => browser,
    (p, w) => {
      page = p;
      watcher = w;
    },
  );
  beforeEach(() => page.setViewportSize(DESKTOP));

  test('an empty list says what a study is and links to New study', async () => {
    await page.goto(`${server.base}/studies`);
    const empty = page.locator('.empty');
    await empty.waitFor();
    assert.match(await empty.innerText(), /No studies yet/);
    assert.equal(
      await empty.getByRole('link', { name: 'New study' }).getAttribute('href'),
      '/studies/new',
    );
    assert.equal(await page.locator('nav a.current').innerText(), 'Studies');
  });

  test('New study: the form and the JSON stay in sync, and the errors appear beside the fields', async () => {
    watcher.allow(/HTTP 422 POST .*\/api\/studies$|status of 422/);
    await page.goto(`${server.base}/studies/new`);
    const raw = page.locator('textarea.raw-json');
    const json = async () => JSON.parse(await raw.inputValue());
    await page.waitForSelector('[data-parameter="0"]');
    await raw.fill(
      JSON.stringify({
        name: 'ui-lhs',
        base: { preset: 'paper-cdc2022' },
        design: { type: 'grid' },
        parameters: [{ pointer: '/plant/m', linspace: [2, 4, 3] }],
      }),
    );
    await page.waitForSelector('[data-parameter="0"] option[value="/controllers/0/K/0"]', {
      state: 'attached',
    });
    // The fields of the base, with their units and offered ranges, are the parameter choices.
    const options = await page.$$eval(
      '[data-parameter="0"] select[aria-label$="field"] option',
      (os) => os.map((o) => o.value),
    );
    for (const p of ['/plant/m', '/nominal/R', '/controllers/0/K/0', '/simulation/duration'])
      assert.ok(options.includes(p), `${p} is offered`);

    // Form -> JSON.
    await page.selectOption('[data-pointer="/design/type"]', 'latin_hypercube');
    await page.fill('[data-pointer="/design/samples"]', '40');
    await page.fill('[data-pointer="/name"]', 'ui-lhs-2');
    let doc = await json();
    assert.equal(doc.name, 'ui-lhs-2');
    assert.deepEqual(doc.design, { ...doc.design, type: 'latin_hypercube', samples: 40 });
    // A grid's list becomes a distribution over the same range in a random design.
    assert.deepEqual(doc.parameters[0], {
      pointer: '/plant/m',
      distribution: { type: 'uniform', min: 2, max: 4 },
    });
    // Another field: its offered range (and unit) replace the values.
    await page.selectOption('[data-parameter="0"] select[aria-label$="field"]', '/plant/Ic');
    const offered = await page.locator('[data-parameter="0"] .offered').innerText();
    assert.match(offered, /kg m/, offered);
    doc = await json();
    assert.equal(doc.parameters[0].pointer, '/plant/Ic');
    assert.ok(
      doc.parameters[0].distribution.min < 5.625 && doc.parameters[0].distribution.max > 5.625,
    );
    await page.getByRole('button', { name: '+ Add a parameter' }).click();
    doc = await json();
    assert.equal(doc.parameters.length, 2);
    assert.match(await page.locator('[data-count]').innerText(), /N = 40 samples, 80 runs/);

    // JSON -> form.
    doc.parameters[1] = {
      pointer: '/nominal/R',
      relative_to: '/plant/R',
      distribution: { type: 'uniform', min: 0.8, max: 1.2 },
    };
    doc.name = 'from-the-json';
    await raw.fill(JSON.stringify(doc, null, 2));
    assert.equal(await page.inputValue('[data-pointer="/name"]'), 'from-the-json');
    assert.equal(
      await page.inputValue('[data-parameter="1"] select[aria-label$="field"]'),
      '/nominal/R',
    );
    assert.ok(await page.isChecked('[data-parameter="1"] input[aria-label$="as a ratio"]'));
    assert.equal(await page.inputValue('[data-pointer="/parameters/1/distribution/max"]'), '1.2');

    // A number field that is not a number blocks the submission, in the form's words.
    const submit = page.getByRole('button', { name: 'Run study' });
    await page.fill('[data-pointer="/parameters/0/distribution/min"]', '1e');
    assert.equal(
      await page.getAttribute('[data-pointer="/parameters/0/distribution/min"]', 'aria-invalid'),
      'true',
    );
    assert.ok(await submit.isDisabled());
    await page.fill('[data-pointer="/parameters/0/distribution/min"]', '2.5');
    assert.ok(await submit.isEnabled());
    assert.equal((await json()).parameters[0].distribution.min, 2.5);

    // The server's errors: beside the fields they name, and nothing is stored.
    doc = await json();
    doc.parameters[0].distribution.max = 1;
    doc.parameters[1].pointer = '/plant/type';
    await raw.fill(JSON.stringify(doc, null, 2));
    const before = (await server.get('/api/studies')).studies.length;
    await submit.click();
    await page.waitForSelector('.field-error [data-error-for]');
    const placed = await page.$$eval('[data-error-for]', (ps) =>
      ps.map((p) => ({
        pointer: p.dataset.errorFor,
        text: p.innerText,
        field: p.closest('[data-field]')?.dataset.field,
      })),
    );
    const at = (pointer) => placed.find((p) => p.pointer.startsWith(pointer));
    assert.ok(at('/parameters/0/distribution'), JSON.stringify(placed));
    assert.ok(at('/parameters/1/pointer'), JSON.stringify(placed));
    assert.match(at('/parameters/1/pointer').field, /^\/parameters\/1/);
    assert.equal((await server.get('/api/studies')).studies.length, before);
    await screenshot(page, 'study-new-invalid');
    // Editing the JSON again clears the errors.
    doc.parameters[0].distribution.max = 3.5;
    doc.parameters[1].pointer = '/nominal/R';
    await raw.fill(JSON.stringify(doc, null, 2));
    assert.equal(await page.locator('[data-error-for]').count(), 0);
    assert.equal(await page.locator('.error-box').count(), 0);
  });

  test('a small grid study submitted from New study runs to completion; its view draws every chart', async () => {
    await page.goto(`${server.base}/studies/new`);
    const raw = page.locator('textarea.raw-json');
    await page.waitForSelector('[data-field="/base"] select');
    const doc = {
      name: 'ui-mismatch-grid',
      description: 'nominal wheel radius and axle length against the true ones',
      base,
      design: { type: 'grid' },
      parameters: [
        { pointer: '/nominal/R', relative_to: '/plant/R', linspace: [0.6, 1.4, 3] },
        { pointer: '/nominal/L', relative_to: '/plant/L', linspace: [0.6, 1.4, 3] },
      ],
    };
    await raw.fill(JSON.stringify(doc, null, 2));
    assert.match(await page.locator('[data-count]').innerText(), /N = 9 samples, 18 runs/);
    await screenshot(page, 'study-new');
    await page.getByRole('button', { name: 'Run study' }).click();
    await page.waitForURL(/\/studies\/\d+$/);
    const id = Number(new URL(page.url()).pathname.split('/').pop());
    studies.grid = id;
    // The page follows the study until it ends.
    await page.waitForSelector('.study-view[data-status="succeeded"]', { timeout: 120000 });
    const study = await server.get(`/api/studies/${id}`);
    assert.equal(study.samples_done, 9);
    await page.waitForFunction(
      () => document.querySelector('[data-progress]')?.innerText === '9 of 9 samples',
    );

    // Statistics with both controllers side by side, from the same numbers as the API.
    const stats = study.statistics;
    for (const c of stats.controllers) {
      const n = await page
        .locator(`table.study-stats tr[data-stat="n"] td[data-controller="${c.index}"]`)
        .innerText();
      assert.equal(n, String(c.n));
    }
    assert.equal(
      await page.locator('[data-figure="paired"] table.paired tbody tr[data-metric]').count(),
      3,
    );

    // Every chart has data: 3 ECDFs, a heat map per controller, each Table I norm against
    // each of the 2 parameters.
    await scrollThrough();
    await assertFiguresDrawn(page, ['ecdf', 'heatmap', 'scatter']);
    assert.equal(await page.locator('[data-figure="ecdf"] .chart').count(), 3);
    assert.equal(
      await page.locator('[data-figure="heatmap"] .chart.heat').count(),
      stats.controllers.length,
    );
    assert.equal(await page.locator('.chart.scatter').count(), 3 * 2);
    const cells = await page.$$eval('.chart.heat', (cs) => cs.map((c) => Number(c.dataset.cells)));
    assert.ok(
      cells.every((n) => n > 0),
      `heat map cells ${cells}`,
    );
    const points = await page.$$eval('.chart.scatter', (cs) =>
      cs.map((c) => Number(c.dataset.points) + Number(c.dataset.failed)),
    );
    assert.ok(
      points.every((n) => n === 9 * stats.controllers.length),
      `scatter points ${points}`,
    );
    if (stats.grid?.tbar_boundary)
      assert.match(
        await page.locator('[data-figure="heatmap"] .figure-note').innerText(),
        /\|T\| = T̄/,
      );
    assert.ok((await page.locator('table.samples tbody tr').count()) > 0);
    await screenshot(page, 'study-grid');
    await page.setViewportSize(PHONE);
    await assertNoHorizontalOverflow(page);
    await screenshot(page, 'study-grid-phone');
  });

  test('failed samples are counted and marked, not hidden', async () => {
    // Half the samples have a right-hand-side budget no run can finish within.
    const id = await submitStudy({
      name: 'ui-budget',
      base,
      design: { type: 'monte_carlo', samples: 12, seed: 3 },
      parameters: [
        { pointer: '/simulation/max_rhs_evals', values: [50, 10000000] },
        { pointer: '/plant/m', distribution: { type: 'uniform', min: 2.1, max: 3.9 } },
      ],
    });
    studies.budget = id;
    const study = await waitForStudy(id);
    assert.equal(study.status, 'succeeded', JSON.stringify(study.error));
    const stats = study.statistics;
    assert.ok(
      stats.controllers.every((c) => c.n_failed === 12),
      JSON.stringify(stats.controllers.map((c) => c.n_failed)),
    );
    await openStudy(id);
    const failed = await page
      .locator('table.study-stats tr[data-stat="failed"] td')
      .first()
      .innerText();
    assert.match(failed, /^12 · 50\.0 %/, failed);
    await scrollThrough();
    const marks = await page.$$eval('.chart.scatter', (cs) =>
      cs.map((c) => Number(c.dataset.failed)),
    );
    assert.ok(
      marks.every((n) => n === 12 * stats.controllers.length),
      `failed marks ${marks}`,
    );
    await page.selectOption('[data-section="worst"] label:has-text("status") select', 'failed');
    await page.waitForFunction(() => {
      const rows = [...document.querySelectorAll('table.samples tbody tr')];
      return rows.length > 0 && rows.every((r) => r.dataset.status === 'failed');
    });
    await screenshot(page, 'study-failures');
  });

  test('a click on a sample re-simulates it and opens the compare view of its runs', async () => {
    await openStudy(studies.grid);
    const colors = await page.$$eval('[data-figure="ecdf"] .controller-key li', (lis) =>
      lis.map((li) => getComputedStyle(li.querySelector('.swatch')).backgroundColor),
    );
    // A row of the worst samples.
    const row = page.locator('table.samples tbody tr').first();
    const k = Number(await row.getAttribute('data-sample'));
    await row.click();
    await page.waitForURL(new RegExp(`/compare\\?runs=\\d+,\\d+&study=${studies.grid}&sample=${k}$`));
    await page.waitForSelector('.figures[data-ready="true"]', { timeout: 60000 });
    // The compare view says which sample of which study it shows, with a link back.
    const back = page.locator('[data-study-link] a');
    assert.equal(await back.getAttribute('href'), `/studies/${studies.grid}`);
    assert.match(await page.locator('[data-study-link]').innerText(), new RegExp(`^Sample #${k} of study #${studies.grid}`));
    const runs = new URL(page.url()).searchParams.get('runs').split(',').map(Number);
    assert.equal(runs.length, 2);
    const run = await server.get(`/api/runs/${runs[0]}`);
    const sample = (
      await server.get(`/api/studies/${studies.grid}/samples?sort=sample&limit=100`)
    ).samples.find((s) => s.sample === k && s.controller === 0);
    // The re-simulated run is that sample: the same parameters, the same norm.
    assert.ok(
      Math.abs(run.metrics.table1.e_q - sample.metrics['e_q.table_norm']) <
        1e-9 * run.metrics.table1.e_q,
    );
    // The same colour for a controller in the study and in its compare view.
    const compareColors = await page.$$eval('.run-list li .swatch line', (lines) =>
      lines.map((l) => getComputedStyle(l).stroke),
    );
    assert.deepEqual(compareColors, colors);
    await screenshot(page, 'study-sample-compare');

    // A point of a scatter plot: hover names its sample, a click opens its runs.
    await openStudy(studies.grid);
    const chart = page.locator(`.chart.scatter[data-metric="${TABLE1[0]}"]`).first();
    await chart.scrollIntoViewIfNeeded();
    await page.waitForSelector(`.chart.scatter[data-metric="${TABLE1[0]}"][data-loaded="true"]`);
    const x = encodeURIComponent(await chart.getAttribute('data-parameter'));
    const res = await server.get(`/api/studies/${studies.grid}/scatter?x=${x}&y=${TABLE1[0]}`);
    const c0 = res.controllers[0];
    const i = c0.failed.indexOf(false);
    const [x0, x1] = (await chart.getAttribute('data-x-range')).split(',').map(Number);
    const [y0, y1] = (await chart.getAttribute('data-y-range')).split(',').map(Number);
    const box = await chart.locator('.u-over').boundingBox();
    const px = box.x + ((c0.x[i] - x0) / (x1 - x0)) * box.width;
    const py = box.y + (1 - (c0.y[i] - y0) / (y1 - y0)) * box.height;
    await page.mouse.move(px, py);
    await page.waitForSelector('.chart-tip:not([hidden])');
    const tip = await chart.locator('.chart-tip').innerText();
    assert.match(tip, /^sample #\d+/, tip);
    const picked = Number(tip.match(/#(\d+)/)[1]);
    assert.ok(res.controllers.some((c) => c.sample.includes(picked)));
    const posted = page.waitForRequest(
      (r) =>
        r.method() === 'POST' &&
        r.url().endsWith(`/api/studies/${studies.grid}/samples/${picked}/runs`),
    );
    await page.mouse.click(px, py);
    await posted;
    await page.waitForURL(new RegExp(`/compare\\?runs=\\d+,\\d+&study=${studies.grid}&sample=${picked}$`));
  });

  test('a 10,000-sample study: live while it runs, then interactive with no response over 1 MB', async () => {
    const id = await submitStudy({
      name: 'ui-plant-monte-carlo',
      description: 'true mass, inertia and friction within +-30 %',
      base: { ...base, simulation: { ...base.simulation, duration: 0.2, record_rate: 100 } },
      design: { type: 'sobol', samples: 10000, seed: 11 },
      parameters: [
        {
          pointer: '/plant/m',
          relative_to: '/plant/m',
          distribution: { type: 'uniform', min: 0.7, max: 1.3 },
        },
        {
          pointer: '/plant/Ic',
          relative_to: '/plant/Ic',
          distribution: { type: 'uniform', min: 0.7, max: 1.3 },
        },
        {
          pointer: '/plant/friction/0',
          relative_to: '/plant/friction/0',
          distribution: { type: 'uniform', min: 0.7, max: 1.3 },
        },
      ],
    });
    studies.big = id;
    // Live: the page follows the study's progress without a reload.
    await openStudy(id);
    const progress = page.locator('[data-progress]');
    const first = await progress.innerText();
    await page.waitForFunction(
      (text) => document.querySelector('[data-progress]').innerText !== text,
      first,
      { timeout: 120000 },
    );
    await screenshot(page, 'study-live');
    const study = await waitForStudy(id, 600000);
    assert.equal(study.status, 'succeeded', JSON.stringify(study.error));
    await page.waitForSelector('.study-view[data-status="succeeded"]');

    // As a reader would: the dashboard is open, then the study's URL. Every response's size is
    // recorded; the time to interactive (statistics, ECDFs, the first scatter row) printed.
    await page.goto(`${server.base}/studies`);
    await page.locator(`tr[data-study="${id}"]`).waitFor();
    assert.match(
      await page.locator(`tr[data-study="${id}"] .progress`).innerText(),
      /10000 \/ 10000/,
    );
    await screenshot(page, 'studies-list');
    const times = [];
    let sizes = [];
    for (let visit = 0; visit < 3; visit++) {
      const seen = [];
      const onResponse = async (r) => {
        if (!r.url().startsWith(server.base)) return;
        const body = await r.body().catch(() => Buffer.alloc(0));
        seen.push({ url: r.url().replace(server.base, ''), bytes: body.length });
      };
      page.on('response', onResponse);
      await page.goto(`${server.base}/studies/${id}${visit ? `?visit=${visit}` : ''}`);
      await page.waitForSelector('.study-view[data-ready="true"]');
      const ready = await page.evaluate(
        () => performance.getEntriesByName('nonholo:study-ready')[0].startTime,
      );
      // The scatter plots follow, fetched one after another (or at once when scrolled to).
      await page.waitForFunction(
        () =>
          [...document.querySelectorAll('.chart.scatter')].every(
            (c) => c.dataset.loaded === 'true',
          ),
        null,
        { timeout: 60000 },
      );
      times.push({ ready, all: await page.evaluate(() => performance.now()) });
      await scrollThrough();
      await sleep(200);
      page.off('response', onResponse);
      if (visit === 0) sizes = seen;
    }
    const ms = (key) => {
      const xs = times.map((t) => t[key]);
      const median = [...xs].sort((a, b) => a - b)[1];
      return `${xs.map((t) => t.toFixed(0)).join(', ')} ms (median ${median.toFixed(0)} ms)`;
    };
    const largest = sizes.reduce((a, b) => (b.bytes > a.bytes ? b : a));
    const total = sizes.reduce((n, s) => n + s.bytes, 0);
    console.log(
      `study page, 10,000 samples x 2 controllers: statistics, ECDFs and worst samples shown ` +
        `${ms('ready')} after navigation, every chart (9 scatter plots) after ${ms('all')}; ` +
        `${sizes.length} responses, ${total} bytes in all, the largest ${largest.bytes} bytes ` +
        `(${largest.url})`,
    );
    for (const s of sizes) assert.ok(s.bytes <= MAX_RESPONSE, `${s.url}: ${s.bytes} bytes`);
    await assertFiguresDrawn(page, ['ecdf', 'scatter']);
    await screenshot(page, 'study-10000');
    await page.setViewportSize(PHONE);
    await assertNoHorizontalOverflow(page);
    await screenshot(page, 'study-10000-phone');
  });

  test('a running study is cancelled and deleted from its page', async () => {
    const id = await submitStudy({
      name: 'ui-to-cancel',
      base,
      design: { type: 'monte_carlo', samples: 20000, seed: 5 },
      parameters: [{ pointer: '/plant/m', distribution: { type: 'uniform', min: 2.1, max: 3.9 } }],
    });
    await openStudy(id);
    await page.getByRole('button', { name: 'Cancel' }).click();
    await page.waitForSelector('.study-view[data-status="cancelled"]', { timeout: 60000 });
    assert.equal(await page.getByRole('button', { name: 'Cancel' }).count(), 0);
    const study = await server.get(`/api/studies/${id}`);
    assert.equal(study.status, 'cancelled');
    assert.ok(study.samples_done < study.samples, `${study.samples_done} of ${study.samples}`);
    assert.match(await page.locator('[data-progress]').innerText(), /of 20000 samples/);

    await page.getByRole('button', { name: 'Delete' }).click();
    await page.locator('dialog.confirm').getByRole('button', { name: 'Delete' }).click();
    await page.waitForURL(/\/studies$/);
    await page.locator('tr[data-study]').first().waitFor();
    assert.equal(await page.locator(`tr[data-study="${id}"]`).count(), 0);
    assert.equal((await server.api(`/api/studies/${id}`)).status, 404);
  });

  test('every study page reads at phone width', async () => {
    await page.setViewportSize(PHONE);
    for (const [name, path] of [
      ['studies-list-phone', '/studies'],
      ['study-new-phone', '/studies/new'],
    ]) {
      await page.goto(server.base + path);
      await page.waitForSelector(
        name.startsWith('studies-list') ? 'tr[data-study]' : '[data-parameter="0"]',
      );
      await assertNoHorizontalOverflow(page);
      await screenshot(page, name);
    }
  });
});
