// The view of a tuning (design "optimize") in a real browser against a real `nonholo serve`: the
// convergence of each controller drawn, the best gains beside the starting ones, the validation
// study's paired rates, and "Edit as new run" of the tuned scenario opening New run.
import assert from 'node:assert/strict';
import { after, before, describe, test } from 'node:test';
import {
  assertFiguresDrawn,
  launchBrowser,
  screenshot,
  waitForStudy as waitForStudyOf,
  startServer,
  watchedPagePerTest,
} from './harness.mjs';
import { paperTuning } from './fixtures.mjs';

describe('tuning view', () => {
  let server;
  let browser;
  let page;

  const waitForStudy = (id, timeoutMs) => waitForStudyOf(server, id, timeoutMs);

  before(async () => {
    server = await startServer();
    browser = await launchBrowser();
  });
  after(async () => {
    await browser?.close();
    await server?.stop();
  });
  watchedPagePerTest(
    () => browser,
    (p) => {
      page = p;
    },
  );

  test('convergence, best gains, validation and Edit as new run', async () => {
    const preset = await server.get('/api/presets/paper-cdc2022');
    const base = {
      ...preset,
      simulation: { ...preset.simulation, duration: 1, metrics_rate: 1000, record_rate: 200 },
    };
    const res = await server.api('/api/studies', {
      method: 'POST',
      body: paperTuning('ui-tuning', base, {
        evaluations: 30,
        objective: [{ metric: 'e_q.table_norm' }, { metric: 'tau.table_norm', weight: 0.1 }],
        inner_samples: 2,
        validation_samples: 5,
      }),
    });
    assert.equal(res.status, 202, JSON.stringify(res.body));
    const study = await waitForStudy(res.body.id);
    assert.equal(study.status, 'succeeded');
    assert.notEqual(study.validation_study_id, null);
    await waitForStudy(study.validation_study_id);

    await page.setViewportSize({ width: 1400, height: 900 });
    await page.goto(`${server.base}/studies/${study.id}`);
    await page.waitForSelector('.study-view[data-ready="true"]');
    await page.waitForSelector('[data-figure="tuning"] [data-chart="convergence"] canvas');
    await assertFiguresDrawn(page, ['tuning']);
    const tuning = study.statistics.tuning;
    // The best gains of both controllers beside their starting ones.
    const gains = page.locator('[data-table="gains"] tbody tr');
    assert.equal(await gains.count(), 2);
    const best = await page
      .locator('[data-best="/controllers/1/k/0"]')
      .innerText();
    assert.equal(Number(best).toPrecision(3), tuning[1].best_gains[0].toPrecision(3));
    // The validation study, with its paired rates.
    const validation = page.locator('[data-action="validation"]');
    await validation.waitFor();
    assert.equal(await validation.getAttribute('href'), `/studies/${study.validation_study_id}`);
    await page.locator('[data-figure="comparisons"] [data-table="paired"]').waitFor();
    // No paired comparison of the evaluations themselves: sample k is other gains for each.
    assert.equal(await page.locator('[data-figure="paired"]').count(), 0);
    await screenshot(page, 'tuning-view');
    // Edit as new run: New run with the tuned scenario.
    await page.locator('[data-figure="comparisons"] [data-action="edit"]').click();
    await page.waitForURL(/\/new\?from=\d+/);
  });
});
