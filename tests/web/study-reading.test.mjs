// Reading a study's results without being misled, in a real browser against a real `nonholo
// serve`: the heat map of a tiny spread says how tiny it is (ends that differ, the relative
// spread, a warning, a scale from 0), the |T| = Tbar boundary says on which side Assumption 2
// holds, failed samples are never ranked as the best, settling times that were never reached
// say so, a log-uniform parameter gets a log axis, and the tuning page fits a phone.
import assert from 'node:assert/strict';
import { describe, test } from 'node:test';
import {
  PHONE,
  browserSuite,
  downloadOf,
  screenshot,
  screenshotOf,
  waitForStudy,
} from './harness.mjs';
import { paperTuning } from './fixtures.mjs';

describe('reading a study', () => {
  let page;
  const suite = browserSuite({}, (p) => {
    page = p;
  });
  async function base(duration = 1) {
    const preset = await suite.server.get('/api/presets/paper-cdc2022');
    return {
      ...preset,
      simulation: { ...preset.simulation, duration, metrics_rate: 1000, record_rate: 200 },
    };
  }
  async function run(doc) {
    const res = await suite.server.api('/api/studies', { method: 'POST', body: doc });
    assert.equal(res.status, 202, JSON.stringify(res.body));
    const study = await waitForStudy(suite.server, res.body.id);
    assert.equal(study.status, 'succeeded', JSON.stringify(study.error));
    return study;
  }
  async function open(id) {
    await page.setViewportSize({ width: 1400, height: 900 });
    await page.goto(`${suite.server.base}/studies/${id}`);
    await page.waitForSelector('.study-view[data-ready="true"]');
  }

  test('a heat map of a tiny spread labels its ends apart, prints the spread and warns', async () => {
    // The true mass and inertia within 0.1 %: the norms hardly move.
    const study = await run({
      name: 'tiny-spread',
      base: await base(),
      design: { type: 'grid' },
      parameters: [
        { pointer: '/plant/m', linspace: [3.0, 3.003, 3] },
        { pointer: '/plant/Ic', linspace: [5.625, 5.63, 3] },
      ],
    });
    const medians = study.statistics.grid.cells['e_q.table_norm'][0].flat();
    const lo = Math.min(...medians);
    const hi = Math.max(...medians);
    const spread = (hi - lo) / hi;
    assert.ok(spread > 0 && spread < 0.01, `the study's spread is tiny: ${spread}`);
    await open(study.id);
    const cell = page.locator('[data-figure="heatmap"] .heat-cell').first();
    const ends = await cell.locator('.colorbar .end').allInnerTexts();
    assert.notEqual(ends[0], ends[1], `the ends differ: ${ends}`);
    // Each end within a twentieth of the spread of its value.
    assert.ok(Math.abs(Number(ends[0]) - lo) <= 0.05 * (hi - lo), `lo ${ends[0]} is ${lo}`);
    assert.ok(Math.abs(Number(ends[1]) - hi) <= 0.05 * (hi - lo), `hi ${ends[1]} is ${hi}`);
    const spreadText = await cell.locator('[data-spread]').innerText();
    const printed = Number(spreadText.match(/([\d.e+-]+) %/)[1]) / 100;
    assert.ok(Math.abs(printed - spread) <= 0.05 * spread, `${spreadText} for ${spread}`);
    const warning = cell.locator('[data-spread-warning]');
    assert.ok(await warning.isVisible(), 'a warning on the tiny spread');
    assert.match(await warning.innerText(), /differ by only [\d.e+-]+ %/);
    // The grid's tick labels differ too (3, 3.0015, 3.003 kg, not 3, 3, 3): read in the SVG,
    // which writes the ticks the chart draws.
    const svg = (await downloadOf(page, cell.locator('[data-export="svg"]'))).body.toString();
    const texts = [...svg.matchAll(/<text[^>]*>([^<]*)<\/text>/g)].map((m) => m[1]);
    for (const tick of ['3', '3.0015', '3.003', '5.625', '5.63'])
      assert.ok(texts.includes(tick), `tick ${tick} in ${texts.join(' | ')}`);
    await screenshotOf(page.locator('[data-figure="heatmap"]'), 'heatmap-tiny-spread');
    // From 0 the colours show the values against their size: no warning then.
    await page.locator('[data-figure="heatmap"] input[name="from-zero"]').check();
    assert.equal(await cell.locator('.colorbar .end.lo').innerText(), '0');
    assert.ok(!(await warning.isVisible()));
    await screenshotOf(page.locator('[data-figure="heatmap"]'), 'heatmap-tiny-spread-from-zero');
  });

  test('the |T| = Tbar boundary says on which side Assumption 2 holds', async () => {
    const preset = await suite.server.get('/api/study-presets/mismatch-grid');
    const study = await run({
      ...preset,
      name: 'boundary',
      base: await base(),
      parameters: preset.parameters.map((p) => ({ ...p, linspace: [0.5, 1.5, 7] })),
    });
    assert.ok(study.statistics.grid.tbar_boundary?.length, 'the grid crosses |T| = Tbar');
    await open(study.id);
    const heat = page.locator('[data-figure="heatmap"] .chart.heat').first();
    await page.waitForFunction(() =>
      document.querySelector('[data-figure="heatmap"] .chart.heat')?.dataset.sides,
    );
    const sides = (await heat.getAttribute('data-sides')).split(';').map((t) => {
      const [at, text] = t.split(':');
      const [i, j] = at.split(',').map(Number);
      return { i, j, text };
    });
    const holds = sides.find((t) => t.text === 'Assumption 2 holds');
    assert.ok(holds, JSON.stringify(sides));
    // The label sits on a grid point where the API says Assumption 2 holds, and the other
    // label where it does not.
    const ny = study.statistics.grid.values[1].length;
    const rows = (await suite.server.get(`/api/studies/${study.id}/samples?controller=0&limit=500`))
      .samples;
    const at = (t) => rows.find((r) => r.sample === t.i * ny + t.j);
    assert.equal(at(holds).assumption2_holds, true);
    const fails = sides.find((t) => t.text !== 'Assumption 2 holds');
    if (fails) assert.equal(at(fails).assumption2_holds, false);
    await screenshotOf(page.locator('[data-figure="heatmap"]'), 'heatmap-boundary');
  });

  test('failed samples rank as the worst, never the best, and read as failed', async () => {
    const study = await run({
      name: 'budget',
      base: await base(),
      design: { type: 'monte_carlo', samples: 12, seed: 3 },
      parameters: [
        { pointer: '/simulation/max_rhs_evals', values: [50, 10000000] },
        { pointer: '/plant/m', distribution: { type: 'uniform', min: 2.1, max: 3.9 } },
      ],
    });
    assert.ok(study.statistics.controllers.every((c) => c.n_failed > 0 && c.n_succeeded > 0));
    await open(study.id);
    const rows = page.locator('[data-section="worst"] table.samples tbody tr');
    await rows.first().waitFor();
    const statuses = await rows.evaluateAll((rs) => rs.map((r) => r.dataset.status));
    const firstSucceeded = statuses.indexOf('succeeded');
    assert.ok(statuses[0] === 'failed', statuses.join(' '));
    assert.ok(
      firstSucceeded < 0 || statuses.slice(firstSucceeded).every((s) => s === 'succeeded'),
      `failures first: ${statuses.join(' ')}`,
    );
    // A failed row has no metric value to mistake for a small error.
    const cells = await page
      .locator('[data-section="worst"] tr[data-status="failed"] td[data-metric]')
      .allInnerTexts();
    assert.ok(cells.length > 0 && cells.every((t) => t === 'failed'), cells.join(' '));
    await screenshotOf(page.locator('[data-section="worst"]'), 'worst-samples-failed');
  });

  test('settling never reached reads "not settled within T (n of N)"; a log-uniform parameter has a log axis', async () => {
    const study = await run({
      name: 'never-settles',
      // A settling tolerance no run reaches.
      base: { ...(await base(0.3)), simulation: { ...(await base(0.3)).simulation, settling_tol: 1e-12 } },
      design: { type: 'monte_carlo', samples: 6, seed: 5 },
      parameters: [{ pointer: '/plant/m', distribution: { type: 'loguniform', min: 1, max: 10 } }],
    });
    const c0 = study.statistics.controllers[0];
    const never = c0.metrics['e_q.settling_time'].n_infinite;
    assert.ok(never > 0, 'some runs never settle');
    await open(study.id);
    await page.selectOption('label:has-text("metrics") select >> nth=0', 'e_q');
    const cell = page.locator(
      'tr[data-stat="median"][data-metric="e_q.settling_time"] td[data-controller="0"]',
    );
    if (c0.metrics['e_q.settling_time'].median === null)
      assert.equal(await cell.innerText(), `not settled within T (${never} of ${c0.n_succeeded})`);
    assert.equal(
      await page
        .locator('tr[data-stat="unsettled"][data-metric="e_q.settling_time"] td[data-controller="0"]')
        .innerText(),
      `${never} of ${c0.n_succeeded} succeeded runs`,
    );
    const scatter = page.locator('.chart.scatter[data-parameter="/plant/m"]').first();
    await scatter.scrollIntoViewIfNeeded();
    await page.waitForSelector('.chart.scatter[data-parameter="/plant/m"][data-loaded="true"]');
    assert.equal(await scatter.getAttribute('data-log-x'), 'true');
    await screenshotOf(scatter, 'scatter-log-parameter');
    // Divided by each controller's median: the median of each controller's points is 1.
    await page.locator('[data-figure="scatter"] input[name="normalise"]').check();
    const normalised = page.locator('.chart.scatter[data-metric="e_q.table_norm"][data-parameter="/plant/m"]');
    await page.waitForSelector('.chart.scatter[data-metric="e_q.table_norm"][data-parameter="/plant/m"][data-loaded="true"]');
    const { body } = await downloadOf(page, normalised.locator('[data-export="csv"]'));
    const lines = body.toString().trim().split('\r\n');
    assert.equal(lines[0], "controller,sample,/plant/m (kg),‖e_q‖ ÷ the controller's median,status");
    for (const c of study.statistics.controllers) {
      const ys = lines
        .slice(1)
        .map((l) => l.split(','))
        .filter((f) => f[0] === c.label && f[4] === 'succeeded')
        .map((f) => Number(f[3]))
        .sort((x, y) => x - y);
      const mid = ys.length % 2 ? ys[(ys.length - 1) / 2] : (ys[ys.length / 2 - 1] + ys[ys.length / 2]) / 2;
      assert.ok(Math.abs(mid - 1) < 1e-12, `${c.label}: median ${mid}`);
    }
  });

  test('a sobol_indices study draws each controller’s first-order and total indices', async () => {
    const study = await run({
      name: 'sobol-indices',
      base: await base(),
      design: { type: 'sobol_indices', samples: 16, seed: 1 },
      parameters: [
        { pointer: '/plant/m', distribution: { type: 'uniform', min: 2.4, max: 3.6 } },
        { pointer: '/plant/Ic', distribution: { type: 'uniform', min: 4.5, max: 6.7 } },
      ],
    });
    await open(study.id);
    const c0 = study.statistics.controllers[0];
    const indices = c0.sensitivity.sobol.metrics['e_q.table_norm'];
    assert.ok(indices, 'the API has the indices');
    const chart = page.locator('[data-figure="sensitivity"] .chart[data-sobol="0"]');
    await chart.waitFor();
    assert.equal(await chart.getAttribute('data-bars'), String(2 * indices.first.length));
    // The bars are the API's indices, with their intervals.
    const { body } = await downloadOf(page, chart.locator('[data-export="csv"]'));
    const rows = body.toString().trim().split('\r\n').slice(1).map((l) => l.split(','));
    c0.sensitivity.sobol.parameters.forEach((p, i) => {
      const first = rows.find((r) => r[0] === p && r[1] === 'first order S_i').map(Number);
      const total = rows.find((r) => r[0] === p && r[1] === 'total ST_i').map(Number);
      assert.deepEqual(first.slice(2), [indices.first[i], indices.first_lo[i], indices.first_hi[i]]);
      assert.deepEqual(total.slice(2), [indices.total[i], indices.total_lo[i], indices.total_hi[i]]);
    });
    await screenshotOf(page.locator('[data-figure="sensitivity"]'), 'sensitivity-sobol');
  });

  test('a cancelled study says so in words', async () => {
    const res = await suite.server.api('/api/studies', {
      method: 'POST',
      body: {
        name: 'to-cancel',
        base: await base(4),
        design: { type: 'monte_carlo', samples: 5000, seed: 1 },
        parameters: [{ pointer: '/plant/m', distribution: { type: 'uniform', min: 2, max: 4 } }],
      },
    });
    assert.equal(res.status, 202, JSON.stringify(res.body));
    const cancel = await suite.server.api(`/api/studies/${res.body.id}/cancel`, { method: 'POST' });
    assert.ok(cancel.status < 300, JSON.stringify(cancel.body));
    const study = await waitForStudy(suite.server, res.body.id);
    assert.equal(study.status, 'cancelled');
    await open(study.id);
    assert.equal(
      await page.locator('.study-view .error-box strong').first().innerText(),
      study.error?.reason && study.error.reason !== 'cancelled'
        ? `This study was cancelled: ${study.error.reason.replaceAll('_', ' ')}`
        : 'This study was cancelled.',
    );
  });

  test('the tuning page shows only meaningful rows and fits a phone', async () => {
    const study = await run(
      paperTuning('phone-tuning', await base(), {
        evaluations: 12,
        inner_samples: 1,
        validation_samples: 3,
      }),
    );
    await waitForStudy(suite.server, study.validation_study_id);
    await open(study.id);
    await page.waitForSelector('[data-table="gains"] tbody tr');
    // No Spearman row where no controller has a rho.
    const rhos = await page
      .locator('tr[data-stat="spearman"]')
      .evaluateAll((rs) => rs.map((r) => [...r.querySelectorAll('td')].map((td) => td.innerText)));
    assert.ok(rhos.every((cells) => cells.some((t) => t !== '—')), JSON.stringify(rhos));
    await page.setViewportSize(PHONE);
    await page.waitForFunction(() => {
      const t = document.querySelector('[data-table="gains"]');
      return t && t.parentElement.clientWidth <= 390;
    });
    const fit = await page.evaluate(() =>
      ['[data-table="gains"]', '[data-figure="tuning"]'].map((sel) => {
        const el = document.querySelector(sel);
        const box = el.parentElement;
        return { sel, scroll: el.scrollWidth, width: el.clientWidth, box: box.clientWidth, right: el.getBoundingClientRect().right };
      }),
    );
    for (const f of fit) {
      assert.ok(f.scroll <= f.box, `${f.sel}: ${f.scroll} px of content in ${f.box} px`);
      assert.ok(f.right <= 390, `${f.sel} ends at ${f.right} px`);
    }
    await screenshot(page, 'tuning-phone');
    await screenshotOf(page.locator('[data-figure="tuning"]'), 'tuning-phone-gains');
  });
});
