// Two studies side by side, in a real browser against a real `nonholo serve`: picked on the
// studies list, the ECDFs of one metric overlaid across studies and controllers, the medians,
// the paired win rates where the studies share their samples (the same draws, other gains) and
// the server's reason where they do not (another N).
import assert from 'node:assert/strict';
import { describe, test } from 'node:test';
import {
  PHONE,
  assertFiguresDrawn,
  assertNoHorizontalOverflow,
  browserSuite,
  screenshot,
  waitForStudy,
} from './harness.mjs';

describe('studies compare', () => {
  let page;
  const suite = browserSuite({}, (p) => {
    page = p;
  });

  async function study(name, base, samples) {
    const res = await suite.server.api('/api/studies', {
      method: 'POST',
      body: {
        name,
        base,
        design: { type: 'monte_carlo', samples, seed: 11 },
        parameters: [
          { pointer: '/plant/m', distribution: { type: 'uniform', min: 2.4, max: 3.6 } },
        ],
      },
    });
    assert.equal(res.status, 202, JSON.stringify(res.body));
    const done = await waitForStudy(suite.server, res.body.id);
    assert.equal(done.status, 'succeeded');
    return done.id;
  }

  test('studies that share their samples: ECDFs overlaid, medians and paired rates', async () => {
    const preset = await suite.server.get('/api/presets/paper-cdc2022');
    const base = {
      ...preset,
      simulation: { ...preset.simulation, duration: 1, metrics_rate: 1000, record_rate: 200 },
    };
    // The same draws with other gains of the single-stage controller.
    const other = structuredClone(base);
    other.controllers[0].K = other.controllers[0].K.map((k) => 2 * k);
    const a = await study('paper gains', base, 8);
    const b = await study('doubled K', other, 8);
    const c = await study('fewer samples', base, 5);

    // Picked on the studies list.
    await page.goto(`${suite.server.base}/studies`);
    await page.locator(`tr[data-study="${a}"] input[type="checkbox"]`).check();
    const button = page.locator('[data-action="compare-studies"]');
    assert.ok(await button.isDisabled(), 'two studies are needed');
    await page.locator(`tr[data-study="${b}"] input[type="checkbox"]`).check();
    await button.click();
    await page.waitForURL(new RegExp(`/studies/compare\\?ids=(${a},${b}|${b},${a})$`));
    await page.goto(`${suite.server.base}/studies/compare?ids=${a},${b}`);
    await page.waitForSelector('.studies-compare[data-ready="true"]');
    const api = await suite.server.get(`/api/studies/compare?ids=${a},${b}&metric=e_q.table_norm`);
    assert.ok(api.paired?.length, 'the API pairs them');
    // Two studies of two controllers: four lines, and a median of each.
    assert.equal(await page.locator('[data-figure="study-ecdf"] .controller-key li').count(), 4);
    await assertFiguresDrawn(page, ['study-ecdf']);
    const medians = await page.locator('[data-table="study-medians"] td[data-stat="median"]').allInnerTexts();
    assert.equal(medians.length, 4);
    const expected = api.studies.flatMap((s) => s.controllers.map((x) => x.median));
    medians.forEach((t, i) =>
      assert.ok(Math.abs(Number(t) - expected[i]) <= 1e-3 * expected[i], `${t} ${expected[i]}`),
    );
    const pairs = page.locator('[data-table="study-paired"] tbody tr');
    assert.equal(await pairs.count(), api.paired.length);
    await screenshot(page, 'studies-compare');
    // Another metric: the URL follows, the page shows it.
    await page.selectOption('.page-head select', 'tau.table_norm');
    await page.waitForURL(/metric=tau\.table_norm/);
    await page.waitForSelector('.studies-compare[data-ready="true"]');
    assert.match(await page.locator('[data-figure="study-ecdf"] h2').innerText(), /‖τ‖/);
    await page.setViewportSize(PHONE);
    await assertNoHorizontalOverflow(page);
    await screenshot(page, 'studies-compare-phone');
    await page.setViewportSize({ width: 1280, height: 800 });

    // Another N: no pairing, and the server's reason.
    await page.goto(`${suite.server.base}/studies/compare?ids=${a},${c}`);
    await page.waitForSelector('.studies-compare[data-ready="true"]');
    const refused = await suite.server.get(`/api/studies/compare?ids=${a},${c}`);
    assert.equal(refused.paired, null);
    assert.equal(
      await page.locator('[data-refusal]').innerText(),
      `No paired comparison: ${refused.reason}`,
    );
    assert.equal(await page.locator('[data-table="study-paired"]').count(), 0);
    await screenshot(page, 'studies-compare-refused');
  });
});
